"""Friction ``always`` (the wheels blocked from t = 0) against the exact alpha = 1 hybrid solution.

The reference is tests/references/hybrid_ode.py (scipy DOP853 at rtol 1e-12 with event functions; no
fraccrash import). With friction acting before the approach ends, the approach end is a reversal: the
Coulomb force flips sign at v = 0 inside a step, which the other modes never exercise.
"""

import numpy as np
import pytest
from eoc import EOCRecorder
from references.hybrid_ode import reference_solution

import fraccrash as fc

R1 = dict(eps=1.0, tau_x=75.575, tau_f=0.58, gap=0.0)   # the paper's classical longer rod
R2 = dict(eps=1.0, tau_x=77.9, tau_f=0.01, gap=0.02)    # engaged by gap, off the grid

CASES = {
    # name: rods, mu, t_end, script, compared events (kind, rod index)
    "reversal-then-capture": ([R1, R2], 5.0, 0.3, "capture-rebound-partial",
                              [("contact", 1), ("approach-end", None), ("separation", 1), ("capture", None)]),
    "capture-at-approach-end": ([dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.01)], 1.0, 0.5, "capture-approach",
                                [("contact", 0), ("approach-end", None), ("capture", None)]),
}
# Error constants measured (largest over the steps below); the asserts allow 1.5 times. x: at the finest
# step; events: each on its own (error / dt^2 for pt2, error / dt for gl).
PT2_X = {"reversal-then-capture": 13.5, "capture-at-approach-end": 0.133}      # measured 13.47, 0.133
GL_X = {"reversal-then-capture": 0.30, "capture-at-approach-end": 0.064}      # measured 0.295, 0.0633
EVENTS = {
    ("pt2", "reversal-then-capture"): {"contact": 0.222, "approach-end": 2.16, "separation": 3.04, "capture": 126.9},
    ("gl", "reversal-then-capture"): {"contact": 0.0616, "approach-end": 0.262, "separation": 0.677, "capture": 2.90},
    ("pt2", "capture-at-approach-end"): {"contact": 0.01, "approach-end": 0.299, "capture": 0.299},
    ("gl", "capture-at-approach-end"): {"contact": 0.01, "approach-end": 0.387, "capture": 0.387},
}


def model_of(rods, mu):
    return fc.Model(rods=tuple(fc.Rod(f"r{i}", 1.0, r["tau_x"], r["tau_f"], r["eps"], gap=r["gap"])
                               for i, r in enumerate(rods)), friction=fc.Friction(mu=mu, active="always"))


def _errors(name, scheme, steps):
    rods, mu, t_end, script, compared = CASES[name]
    ref = reference_solution(rods, mu, "always", t_end)
    model = model_of(rods, mu)
    ex, ee = EOCRecorder("max |x - x_ref|"), EOCRecorder("max |t_ev - t_ref|")
    bounds = EVENTS[scheme, name]
    for dt in steps:
        r = fc.simulate(model, scheme=scheme, dt=dt, t_end=t_end)
        assert r.script.value == script
        ex.add(dt, np.abs(r.x - ref.x_at(r.t)).max())
        errs = [abs(r.event_time(k, None if i is None else f"r{i}") - ref.first(k, i)) for k, i in compared]
        ee.add(dt, max(errs))
        scale = dt**2 if scheme == "pt2" else dt
        for (k, _), e in zip(compared, errs):
            assert e < 1.5 * bounds[k] * scale, (scheme, k, dt, e / scale)
    return ex, ee


@pytest.mark.parametrize("name", list(CASES))
def test_pt2_is_second_order_with_friction_from_the_start(name):
    ex, ee = _errors(name, "pt2", (1e-3, 5e-4, 2.5e-4, 1.25e-4))
    assert 1.95 < ex.order < 2.05, ex.table()
    assert 1.95 < ee.order < 2.05, ee.table()
    assert ex.errors[-1] < 1.5 * PT2_X[name] * ex.steps[-1] ** 2, ex.table()


@pytest.mark.parametrize("name", list(CASES))
def test_gl_is_first_order_with_friction_from_the_start(name):
    # gl's error constant must not depend on where in a step the reversal falls: before the reversal was
    # split inside the step, x stalled (3.8e-5 at dt = 2.5e-4, 3.7e-5 at 1.25e-4; fitted slope 0.87)
    ex, ee = _errors(name, "gl", (1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5))
    assert 0.97 < ex.order < 1.03, ex.table()
    assert 0.97 < ee.order < 1.03, ee.table()
    ratios = np.array(ex.errors) / np.array(ex.steps)
    assert ratios.max() < 1.1 * ratios.min(), ex.table()   # measured: 0.289 ... 0.295 (reversal case)
    assert ex.errors[-1] < 1.5 * GL_X[name] * ex.steps[-1], ex.table()
