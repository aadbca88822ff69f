"""pt2 over a harsher random parameter range than test_randomized.py's (issue 14, item 3).

Up to five rods; alpha from 0.01 to 1 (and within 1e-9 of 1); tau_f from 0 to 0.99 tau_x; eps from 1e-2 to 1e3;
sliders with and without hardening; rods engaged by gap or by time; friction of every mode up to mu = 20;
t_end up to 5 and dt from 5e-4 to 2e-3. A sweep of 1000 such models found two ways the kernel raised
ZeroDivisionError (a step shrunk to length 0 after an event located 1.5e-19 after its node; a stiff damper's
slider bound dividing by tau_f = 0) and the false separations of stiff Kelvin-Voigt dampers. Asserted here on
200 of them: fixed and error-controlled runs complete, their events are in time order and every rod's events
follow its contact, and the error-controlled runs (rtol = 1e-7) keep every invariant.

Not asserted, because it does not hold on every model yet: on the 1000 models, two fixed-step runs at the
model's dt report a force while separated (4.4e-5 and 2e-4 of the peak force, where a stiff damper with a
slider separates and re-contacts at the approach end's instant), two at dt / 4 (the first of them, and one at
1e-6), and one at dt reports energy created (1.6e-7 of KE(0)); all pass at dt / 16. One error-controlled run at
rtol = 1e-7 (seed 807, outside the 200 here) reports energy created 1.8e-9 > 1e-9 and passes at rtol = 1e-9.
The invariants report them, as they should. One run at the model's dt (seed 794, an impact of 0.003 time
units at dt = 2e-3) ends in another script than at dt / 4 and with error control: it is not resolved.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.model import Friction, Model, Rod, Simulation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_randomized import check_event_order  # noqa: E402


def harsh_model(seed: int) -> Model:
    rng = np.random.default_rng(10_000 + seed)
    rods = []
    for i in range(int(rng.integers(1, 6))):
        alpha = float(rng.choice([1.0, 1 - 10 ** rng.uniform(-9, -2), rng.uniform(0.02, 1.0),
                                  10 ** rng.uniform(-2, -0.5)]))
        tau_x = float(10 ** rng.uniform(-1, 3))
        ratio = float(rng.choice([0.0, 10 ** rng.uniform(-9, -1), rng.uniform(0, 0.99)]))
        eps = float(10 ** rng.uniform(-2, 3))
        kw: dict = {}
        if rng.random() < 0.3:
            kw["yield_force"] = float(10 ** rng.uniform(-1, 2))
            if rng.random() < 0.5:
                kw["hardening"] = float(10 ** rng.uniform(-2, 2))
        if i == 0:
            kw["gap"] = 0.0
        elif rng.random() < 0.5:
            kw["gap"] = float(rng.uniform(0, 0.3))
        else:
            kw["engage_time"] = float(rng.uniform(0, 0.5))
        rods.append(Rod(f"r{i}", alpha, tau_x, ratio * tau_x, eps, **kw))
    mu = float(rng.choice([0.0, 10 ** rng.uniform(-3, 1.3)]))
    friction = Friction(mu=mu, active=str(rng.choice(["never", "always", "after-approach"])))
    return Model(rods=tuple(rods), friction=friction,
                 simulation=Simulation(t_end=float(rng.uniform(0.5, 5.0)), dt=float(rng.choice([1e-3, 2e-3, 5e-4]))))


@pytest.mark.parametrize("block", range(4))
def test_harsh_models_run_with_ordered_events_and_error_controlled_invariants(block):
    for seed in range(50 * block, 50 * block + 50):
        model = harsh_model(seed)
        fixed = fc.simulate(model)
        adaptive = fc.simulate(model, rtol=1e-7)
        for r in (fixed, adaptive):
            check_event_order(r)
        assert adaptive.invariants.ok, (seed, adaptive.invariants.violations)
