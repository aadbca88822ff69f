"""The energy account closes at the scheme's order: KE + sum W_rod + W_friction = 1/2."""

import sys
from pathlib import Path

import numpy as np
import pytest
from eoc import EOCRecorder

import fraccrash as fc
from fraccrash.result import cumulative_work, friction_work

sys.path.insert(0, str(Path(__file__).resolve().parent / "schemes"))
from test_randomized import random_model  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("example,values", [
    ("paper-two-rod-fractional.toml", {"friction.mu": 3.0}),        # separation, then capture
    ("paper-two-rod-classical.toml", {"short.tau_f": 0.01}),
])
def test_energy_residual_falls_at_first_order(example, values):
    model = fc.load_model(EXAMPLES / example).with_values(values)
    eoc = EOCRecorder("max |residual|")
    for dt in (4e-4, 2e-4, 1e-4, 5e-5):
        r = fc.simulate(model, scheme="gl", dt=dt, t_end=0.3)
        eoc.add(dt, np.abs(r.energy.residual).max())
    assert 0.9 < eoc.order < 1.1, eoc.table()
    assert eoc.errors[-1] < 2e-3


def test_energy_terms_have_the_right_signs():
    model = fc.load_model(EXAMPLES / "paper-two-rod-fractional.toml").with_values({"friction.mu": 3.0})
    r = fc.simulate(model, dt=1e-4, t_end=0.3)
    e = r.energy
    assert e.initial_kinetic == 0.5
    # friction only dissipates, at every step (q[n] is the friction of [t_n, t_{n+1}]; issue 9)
    assert np.all(np.diff(e.friction) >= -1e-15) and e.friction[-1] > 0
    assert e.kinetic[-1] == 0.0  # captured
    summary = r.summary()["energy"]
    total = summary["kinetic"] + sum(summary["absorbed"].values()) + summary["friction"] + summary["residual"]
    assert total == pytest.approx(0.5, abs=1e-12)


def test_pt2_energy_account_closes_to_rounding():
    """Trapezoidal mechanics with trapezoidal work integrals conserve KE + sum W + W_q exactly."""
    for example in ("paper-two-rod-fractional.toml", "paper-two-rod-classical.toml", "paper-one-rod.toml"):
        model = fc.load_model(EXAMPLES / example).with_values({"friction.mu": 3.0})
        r = fc.simulate(model, dt=1e-4, t_end=0.3)
        assert np.abs(r.energy.residual).max() < 1e-12, example
        assert r.invariants.checks[4].name == "energy_created" and r.invariants.checks[4].value < 1e-12


@pytest.mark.parametrize("seed", range(12))
def test_compiled_account_is_the_documented_quadrature(seed):
    # the account is computed in one compiled pass (result._account); it must equal, bit for bit, the
    # documented definitions cumulative_work / friction_work applied to the result's own arrays, for every
    # rod kind and both schemes (random admissible models, random friction modes)
    model = random_model(seed)
    for scheme in ("pt2", "gl"):
        r = fc.simulate(model, scheme=scheme, dt=2e-3, t_end=min(model.simulation.t_end, 1.0))
        left = r.forces_left or {}
        rods = {k: cumulative_work(f, r.x, left.get(k)) for k, f in r.forces.items()}
        wq = friction_work(r.friction, r.x)
        ke = 0.5 * r.v**2
        residual = 0.5 - ke - wq - sum(rods.values(), np.zeros_like(ke))
        e = r.energy
        assert np.array_equal(e.kinetic, ke) and np.array_equal(e.friction, wq), scheme
        assert np.array_equal(e.residual, residual), scheme
        for k in rods:
            assert np.array_equal(e.rods[k], rods[k]), (scheme, k)
