"""The plastic slider in scheme gl, against references that share no code with it.

* the independent alpha = 1 hybrid reference (tests/references/hybrid_slider.py: solve_ivp segments with
  event functions) for one and two rods, with and without friction: x, the yield / yield-end times, the
  plastic sets and the plastic work converge at order 1 (log-log slope fits);
* alpha < 1 has no closed form or hybrid reference: gl and pt2 (a different discretisation: product
  trapezoidal, events as nodes, fast memory) converge toward each other, the gl error against pt2 at a
  fine step falling at order ~1, on random admissible fractional models with sliders;
* f_y -> infinity (1e300) reproduces gl without a slider bit for bit: tests/schemes/test_slider.py
  (``test_infinite_yield_force_is_today_bit_for_bit`` runs for both schemes).
"""

from __future__ import annotations


import numpy as np
import pytest
from eoc import EOCRecorder
from references.hybrid_slider import solve
from slider_cases import CASES, ONE, ref_rods

from fraccrash.events import EventKind
from fraccrash.model import Friction, Model, Rod, Simulation
from fraccrash.simulate import simulate

STEPS = (2e-3, 1e-3, 5e-4, 2.5e-4)
# Largest error / dt over STEPS, measured: x, the yield / yield-end times, the final plastic sets; the asserts
# allow 1.3 times.
MEASURED_X = {"one-rod": 0.075, "one-rod-friction": 0.091, "two-rods": 0.123, "two-rods-friction": 0.057}
MEASURED_EVENTS = 0.153
MEASURED_P = {"one-rod": 0.067, "one-rod-friction": 0.067, "two-rods": 0.020, "two-rods-friction": 0.020}


@pytest.mark.parametrize("case", sorted(CASES))
def test_order_one_against_hybrid_reference(case):
    rods, friction = CASES[case]
    model = Model(rods=rods, friction=friction, simulation=Simulation(3.0, 1e-3))
    eoc_x = EOCRecorder("max |x - x_ref|")
    eoc_ev = EOCRecorder("max |t_yield - t_ref|")
    eoc_p = EOCRecorder("max |p_end - p_ref|")
    for dt in STEPS:
        r = simulate(model, scheme="gl", dt=dt)
        assert r.invariants.ok, r.status
        ref = solve(ref_rods(model), friction.mu, friction.active, 3.0, t_eval=np.array(r.t))
        eoc_x.add(dt, np.max(np.abs(r.x - ref.x)))
        mine = [(e.t, e.kind.value, e.rod) for e in r.events if e.kind in (EventKind.YIELD, EventKind.YIELD_END)]
        theirs = [(t, k, model.rods[i].name) for t, k, i in ref.events if k in ("yield", "yield-end")]
        assert theirs, "the case must yield"
        assert [m[1:] for m in mine] == [t[1:] for t in theirs]
        eoc_ev.add(dt, max(abs(a[0] - b[0]) for a, b in zip(mine, theirs)))
        eoc_p.add(dt, max(abs(r.plastic[rod.name][-1] - ref.p[i][-1]) for i, rod in enumerate(rods)))
        for i, rod in enumerate(rods):
            assert np.all(np.diff(r.plastic[rod.name]) >= 0.0)
            # the plastic work int f dp (the shared energy account) against the reference's (measured <= 0.12 dt)
            assert abs(r.energy.plastic[rod.name][-1] - ref.Wp[i][-1]) < 0.16 * dt
        # first order: the account closes to O(dt) (measured |residual| <= 0.019 dt)
        assert abs(r.energy.residual[-1]) < 0.05 * dt
    assert 0.85 < eoc_x.order < 1.35, eoc_x.table()
    assert max(e / h for e, h in zip(eoc_x.errors, eoc_x.steps)) < 1.3 * MEASURED_X[case], eoc_x.table()
    assert 0.9 < eoc_ev.order < 1.2, eoc_ev.table()
    assert max(e / h for e, h in zip(eoc_ev.errors, eoc_ev.steps)) < 1.3 * MEASURED_EVENTS, eoc_ev.table()
    assert eoc_p.order > 0.85, eoc_p.table()
    assert max(e / h for e, h in zip(eoc_p.errors, eoc_p.steps)) < 1.3 * MEASURED_P[case], eoc_p.table()


def _random_fractional_model(rng):
    """One or two fractional rods (0.3 <= alpha <= 0.95, Zener or Kelvin-Voigt), each with a slider, H = 0 or
    not, friction after the approach or none."""
    rods = []
    for i in range(int(rng.integers(1, 3))):
        alpha = float(rng.uniform(0.3, 0.95))
        tf = float(rng.choice([0.0, 10 ** rng.uniform(-2, -0.5)]))
        tx = (tf if tf > 0 else 10 ** rng.uniform(-2, -1)) * rng.uniform(2, 20)
        rods.append(Rod(f"r{i}", alpha, tx, tf, 10 ** rng.uniform(0.5, 1.5),
                        gap=0.0 if i == 0 else float(rng.uniform(0.01, 0.1)), yield_force=float(rng.uniform(0.3, 3.0)),
                        hardening=float(rng.choice([0.0, rng.uniform(0.1, 5.0)]))))
    friction = Friction(float(rng.uniform(0.05, 0.5)), "after-approach") if rng.random() < 0.5 else Friction()
    return Model(rods=tuple(rods), friction=friction, simulation=Simulation(3.0, 1e-3))


@pytest.mark.parametrize("seed", range(4))
def test_gl_and_pt2_converge_toward_each_other_on_fractional_rods(seed):
    """alpha < 1 with sliders: max |x_gl - x_pt2| (pt2 at dt = 1e-4, its own error ~1e-8) over the run falls
    at order ~1 as gl's dt falls. Measured on 60 random models like these: fitted slopes 0.60-1.80 (median
    1.0; the low ones still pre-asymptotic), error at dt = 1.25e-4 <= 0.48 dt, final plastic sets within
    0.61 dt (0.62 dt on the seeds below), the same events in the same order, every invariant held
    (docs/scripts/permanent_crush.py, gl_verification(), prints these figures)."""
    model = _random_fractional_model(np.random.default_rng(1111 + seed))
    ref = simulate(model, dt=1e-4)
    assert ref.invariants.ok, ref.status
    grid = np.linspace(0.0, ref.t[-1], 500)
    eoc = EOCRecorder("max |x_gl - x_pt2|")
    for dt in (1e-3, 5e-4, 2.5e-4, 1.25e-4):
        r = simulate(model, scheme="gl", dt=dt)
        assert r.invariants.ok, r.status
        assert [(e.kind, e.rod) for e in r.events] == [(e.kind, e.rod) for e in ref.events]
        k = grid <= r.t[-1]
        eoc.add(dt, np.max(np.abs(np.interp(grid[k], r.t, r.x) - np.interp(grid[k], ref.t, ref.x))))
        for name, p in r.plastic.items():
            assert np.all(np.diff(p) >= 0.0)
            assert abs(p[-1] - ref.plastic[name][-1]) < 1.0 * dt
    assert eoc.order > 0.5 and eoc.errors[-1] < eoc.errors[0] / 2.5, eoc.table()
    assert eoc.errors[-1] < 1.0 * 1.25e-4, eoc.table()


def test_paper_kernel_refuses_a_slider_even_when_called_directly():
    """The fits call a scheme's ``integrate`` without ``simulate``: the printed algorithm, which has no slider,
    must refuse one there too rather than drop it."""
    from fraccrash.data import paper_data
    from fraccrash.errors import InputError
    from fraccrash.fit import fit
    from fraccrash.schemes.gl import run_gl_family

    model = Model(rods=ONE, simulation=Simulation(0.151, 1e-3))
    with pytest.raises(InputError, match=r"a\.yield_force: the paper's printed algorithm has no plastic slider"):
        run_gl_family(model, 1e-3, 0.151, paper=True)
    with pytest.raises(InputError, match=r"a\.yield_force"):
        fit(model, paper_data("table1"), ["a.tau_x"], scheme="paper", starts=1)
