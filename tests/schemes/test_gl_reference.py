"""Scheme `gl` against independent references: order 1 through every event.

alpha = 1: the hybrid ODE system integrated by scipy's DOP853 at rtol 1e-12 with event functions
(tests/references/hybrid_ode.py). One fractional rod: numerical Laplace inversion (mpmath Talbot,
tests/references/laplace.py).
"""

import numpy as np
import pytest
from eoc import EOCRecorder
from references.hybrid_ode import reference_solution
from references.laplace import one_rod_laplace

import fraccrash as fc

R1 = dict(eps=1.0, tau_x=75.575, tau_f=0.58, gap=0.0)   # the paper's classical longer rod
R2 = dict(eps=1.0, tau_x=77.9, tau_f=0.01, gap=0.02)    # engaged by gap, off the grid for every dt below

CASES = {
    # name: (rods, mu, t_end, expected script, events of the reference to compare: (kind, rod index))
    "capture-rebound-all": ([R1, R2], 20.0, 0.2, "capture-rebound-all", [("contact", 1), ("approach-end", None),
                                                                         ("capture", None)]),
    "capture-rebound-partial": ([R1, R2], 5.0, 1.0, "capture-rebound-partial",
                                [("contact", 1), ("approach-end", None), ("separation", 1), ("capture", None)]),
    "separation": ([R1, R2], 1.0, 1.0, "separation", [("contact", 1), ("approach-end", None), ("separation", 1),
                                                      ("separation", 0)]),
    "recontact": ([dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.0), dict(eps=2.5, tau_x=4.0, tau_f=0.07, gap=0.02)],
                  1.0, 0.5, "capture-rebound-all", [("contact", 1), ("approach-end", None), ("separation", 0),
                                                    ("recontact", 0), ("capture", None)]),
    "by-time": ([R1, dict(R2, gap=None, engage_time=0.0201)], 5.0, 1.0, "capture-rebound-partial",
                [("approach-end", None), ("separation", 1), ("capture", None)]),
}
STEPS = (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4)
# Largest |error| / dt over STEPS, measured: x, and each compared event time; the asserts allow 1.3 times.
MEASURED_X = {"capture-rebound-all": 0.216, "capture-rebound-partial": 0.438, "separation": 0.570,
              "recontact": 0.187, "by-time": 0.410}
MEASURED_EVENTS = {
    "capture-rebound-all": {("contact", 1): 0.001, ("approach-end", None): 0.199, ("capture", None): 1.13},
    "capture-rebound-partial": {("contact", 1): 0.001, ("approach-end", None): 0.199, ("separation", 1): 0.755,
                                ("capture", None): 3.64},
    "separation": {("contact", 1): 0.001, ("approach-end", None): 0.199, ("separation", 1): 0.629,
                   ("separation", 0): 1.96},
    "recontact": {("contact", 1): 0.009, ("approach-end", None): 0.119, ("separation", 0): 0.599,
                  ("recontact", 0): 4.42, ("capture", None): 1.35},
    "by-time": {("approach-end", None): 0.199, ("separation", 1): 0.743, ("capture", None): 3.49},
}


def model_of(rods, mu):
    return fc.Model(rods=tuple(fc.Rod(name=f"r{i}", alpha=1.0, tau_x=r["tau_x"], tau_f=r["tau_f"], eps=r["eps"],
                                      gap=r.get("gap"), engage_time=r.get("engage_time"))
                               for i, r in enumerate(rods)),
                    friction=fc.Friction(mu=mu, active="after-approach"))


def first_event(events, kind, rod):
    for e in events:
        if e[0] == kind and e[1] == rod:
            return e[2]
    return None


@pytest.mark.parametrize("name", list(CASES))
def test_alpha_one_hybrid_system_converges_at_first_order(name):
    rods, mu, t_end, script, compared = CASES[name]
    ref_rods = [{k: v for k, v in r.items() if v is not None} for r in rods]
    ref = reference_solution(ref_rods, mu, "after-approach", t_end)
    ref_events = [(e.kind, e.rod, e.t) for e in ref.events]
    model = model_of(rods, mu)
    eoc_x = EOCRecorder("max |x - x_ref|")
    eoc_ev = EOCRecorder("max |t_event - t_ref|")
    for dt in STEPS:
        r = fc.simulate(model, scheme="gl", dt=dt, t_end=t_end)
        assert r.script.value == script
        eoc_x.add(dt, np.abs(r.x - ref.x_at(r.t)).max())
        ours = [(e.kind.value, None if e.rod is None else int(e.rod[1:]), e.t) for e in r.events]
        errs = [abs(first_event(ours, k, i) - first_event(ref_events, k, i)) for k, i in compared]
        eoc_ev.add(dt, max(errs))
        for (k, i), e in zip(compared, errs):
            # each event on its own: the slow crossings (capture, re-contact) must not hide the others
            assert e < 1.3 * max(MEASURED_EVENTS[name][k, i], 0.01) * dt, (k, i, dt, e / dt)
    assert 0.9 < eoc_x.order < 1.1, eoc_x.table()
    assert max(e / h for e, h in zip(eoc_x.errors, eoc_x.steps)) < 1.3 * MEASURED_X[name], eoc_x.table()
    # Event times are first order with a larger constant: a force reaching zero while the block barely
    # moves, or a capture at small rebound speed, is a slow crossing.
    assert eoc_ev.order > 0.6 and eoc_ev.errors[-1] < eoc_ev.errors[0] / 4, eoc_ev.table()


@pytest.mark.parametrize("scheme", ["gl", "paper"])
@pytest.mark.parametrize("alpha,tau_x,tau_f", [(0.328, 36.696, 0.103), (0.7, 5.0, 0.5), (1.0, 24.886, 0.047)])
def test_one_fractional_rod_against_laplace_inversion(scheme, alpha, tau_x, tau_f):
    t_end = 0.1
    grid = np.linspace(0.01, t_end, 10)
    exact = one_rod_laplace(grid, alpha, 1.0, tau_x, tau_f)
    model = fc.Model(rods=(fc.Rod("rod", alpha, tau_x, tau_f, 1.0, gap=0.0),))
    eoc = EOCRecorder("max |x - x_laplace|")
    for dt in (1e-3, 5e-4, 2.5e-4, 1.25e-4):
        r = fc.simulate(model, scheme=scheme, dt=dt, t_end=t_end)
        assert r.script is fc.Script.UNFINISHED  # still in contact: the linear problem holds
        eoc.add(dt, np.abs(np.interp(grid, r.t, r.x) - exact).max())
    assert 0.85 < eoc.order < 1.15, eoc.table()
