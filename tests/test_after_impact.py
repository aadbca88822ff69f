"""The run stops at the impact's end (T_f of the paper); a rod that will touch the wall again after it is
reported in ``result.warnings``. Reference: the alpha = 1 hybrid ODE (tests/references/hybrid_ode.py, scipy),
which follows the motion past T_f: the warning is given exactly where the reference re-contacts."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.model import Friction, Model, Rod, Simulation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from references.hybrid_ode import reference_solution  # noqa: E402

R1 = Rod("a", 1.0, 75.575, 0.58, 1.0, gap=0.0)
R2 = Rod("b", 1.0, 77.9, 0.01, 1.0, gap=0.02)
FAST = Rod("r", 1.0, 0.3, 0.03, 20.0, gap=0.0)   # recovers within ~tau_x = 0.3


def _reference_recontacts_after(rods, mu, active, t_stop, horizon):
    ref = reference_solution([dict(eps=r.eps, tau_x=r.tau_x, tau_f=r.tau_f, gap=r.gap) for r in rods], mu, active,
                             horizon, t_eval=np.linspace(0.0, horizon, 5))
    return any(e.kind == "recontact" and e.t > t_stop + 1e-9 for e in ref.events)


@pytest.mark.parametrize("rods, mu, active, horizon", [
    ((FAST,), 0.5, "after-approach", 3.0),     # separation; friction stops the block within the rod's reach
    ((FAST,), 0.05, "after-approach", 12.0),   # separation; the block slides out of its reach
    ((FAST,), 0.5, "never", 3.0),              # separation without friction: the block leaves
    ((R1, R2), 10.0, "after-approach", 3.0),   # capture with rod b separated, inside its reach: back at t ~ 1
    ((R1, R2), 5.0, "after-approach", 300.0),  # the same, rod b (tau_x = 77.9) back only after t ~ 70
    ((R1, R2), 1.0, "after-approach", 12.0),   # both rods separate, the block slides to rest away from them
    ((R1, R2), 20.0, "after-approach", 3.0),   # capture with both rods in contact
])
def test_warning_iff_the_reference_touches_again_after_the_end(rods, mu, active, horizon):
    r = fc.simulate(Model(rods=rods, friction=Friction(mu=mu, active=active),
                          simulation=Simulation(t_end=horizon, dt=1e-4)))
    assert r.status.value.startswith("impact ended")
    warned = [w for w in r.warnings if "will touch the wall again" in w]
    assert len(warned) == (1 if _reference_recontacts_after(rods, mu, active, float(r.t[-1]), horizon) else 0), \
        (r.script, r.warnings)
    if warned:
        assert r.summary()["warnings"] == list(r.warnings)


def test_no_warning_while_the_impact_goes_on():
    m = fc.load_model(Path(__file__).resolve().parents[1] / "examples" / "paper-two-rod-fractional.toml")
    r = fc.simulate(m)
    assert r.script.value == "unfinished" and r.warnings == ()


def test_randomized_warning_iff_the_reference_touches_again():
    """Random alpha = 1 models (1-3 rods, friction after the approach or always, seed 4): the warning is given
    exactly where the hybrid ODE, followed past the impact's end, re-contacts (79 of 79 in a wider draw, tau_x up
    to 100 followed to t = 500, while this was written; 14 of them warned). Here tau_x <= 3, followed to t = 20."""
    rng = np.random.default_rng(4)
    seen = warned = 0
    for k in range(8):
        rods, gap = [], 0.0
        for i in range(int(rng.integers(1, 4))):
            tx = 10 ** rng.uniform(-1, 0.5)
            rods.append(Rod(f"r{i}", 1.0, tx, tx * 10 ** rng.uniform(-4, -0.3), 10 ** rng.uniform(-0.5, 2), gap=gap))
            gap += rng.uniform(0.005, 0.04)
        mu, active = 10 ** rng.uniform(-1.5, 1), ("after-approach", "always")[int(rng.integers(2))]
        r = fc.simulate(Model(rods=tuple(rods), friction=Friction(mu=mu, active=active),
                              simulation=Simulation(t_end=20.0, dt=1e-4)))
        if not r.status.value.startswith("impact ended"):
            continue
        seen += 1
        back = _reference_recontacts_after(rods, mu, active, float(r.t[-1]), 20.0)
        w = any("will touch the wall again" in s for s in r.warnings)
        warned += w
        assert w == back, (k, r.script, r.warnings)
    assert seen >= 5 and warned >= 1, (seen, warned)
