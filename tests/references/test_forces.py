"""Rod forces and block velocity (not only x) against the independent references, pt2 and gl.

* one fractional rod in contact: numerical Laplace inversion (mpmath Talbot, tests/references/laplace.py)
  of V(s) = s X(s) and F(s) = E(s) X(s);
* two alpha = 1 rods through contact, approach end, separation and capture: the hybrid ODE reference
  (tests/references/hybrid_ode.py), whose f and v are states of the integration.

The acceleration check a = -(sum f + q) in test_result.py repeats how the kernels build a; these
compare each rod's force with a solution that shares no code with them.
"""

import numpy as np
import pytest
from eoc import EOCRecorder
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc

from .hybrid_ode import reference_solution
from .laplace import one_rod_force_laplace, one_rod_laplace, one_rod_velocity_laplace

TIMES = np.array([0.01, 0.03, 0.05, 0.07])   # grid nodes of every step below
# pt2 at alpha = 0.328 is pre-asymptotic above dt = 1e-4 in v and f (local orders 1.5 ... 1.8 there, from
# the (t - t_c)^(1 + alpha) terms after contact); from 1e-4 down it is 2.00
PT2_STEPS = (1e-4, 5e-5, 2.5e-5)


def _at_nodes(r, arr, tt):
    idx = [int(np.argmin(np.abs(r.t - t))) for t in tt]
    assert np.all(np.abs(r.t[idx] - tt) < 1e-12)
    return np.asarray(arr)[idx]


@pytest.mark.parametrize("alpha,tau_x,tau_f", [(0.328, 36.696, 0.103), (0.7, 5.0, 0.5)])
def test_one_fractional_rod_force_and_velocity_against_laplace(alpha, tau_x, tau_f):
    model = fc.Model(rods=(fc.Rod("rod", alpha, tau_x, tau_f, 1.0, gap=0.0),))
    v_ref = one_rod_velocity_laplace(TIMES, alpha, 1.0, tau_x, tau_f)
    f_ref = one_rod_force_laplace(TIMES, alpha, 1.0, tau_x, tau_f)
    for scheme, steps, lo, hi in (("pt2", PT2_STEPS, 1.95, 2.05), ("gl", (1e-3, 5e-4, 2.5e-4), 0.9, 1.1)):
        ev, ef = EOCRecorder(f"{scheme} |v - v_ref|"), EOCRecorder(f"{scheme} |f - f_ref|")
        for dt in steps:
            r = fc.simulate(model, scheme=scheme, dt=dt, t_end=0.08)
            assert r.script is fc.Script.UNFINISHED
            ev.add(dt, np.abs(_at_nodes(r, r.v, TIMES) - v_ref).max())
            ef.add(dt, np.abs(_at_nodes(r, r.forces["rod"], TIMES) - f_ref).max())
        for e in (ev, ef):
            # gl's force at alpha = 0.7 is still pre-asymptotic (local orders 0.84, 0.88; fitted 0.86)
            assert (0.8 if scheme == "gl" else lo) < e.order < hi, e.table()
            assert e.errors[-1] < BOUND[scheme, alpha, e.name.split()[1]] * 1.5, e.table()


# errors at the finest step, measured (asserts allow 1.5 times)
BOUND = {("pt2", 0.328, "|v"): 3.72e-9, ("pt2", 0.328, "|f"): 1.81e-7,
         ("pt2", 0.7, "|v"): 1.21e-10, ("pt2", 0.7, "|f"): 2.86e-10,
         ("gl", 0.328, "|v"): 6.72e-4, ("gl", 0.328, "|f"): 9.28e-4,
         ("gl", 0.7, "|v"): 1.06e-4, ("gl", 0.7, "|f"): 5.55e-4}

R1 = dict(eps=1.0, tau_x=75.575, tau_f=0.58, gap=0.0)
R2 = dict(eps=1.0, tau_x=77.9, tau_f=0.01, gap=0.02)


@pytest.mark.parametrize("scheme", ["pt2", "gl"])
def test_two_rods_force_and_velocity_against_the_hybrid_reference(scheme):
    mu, t_end = 5.0, 0.3
    ref = reference_solution([R1, R2], mu, "after-approach", t_end)
    t_cap = ref.first("capture")
    model = fc.Model(rods=(fc.Rod("r0", 1.0, 75.575, 0.58, 1.0, gap=0.0), fc.Rod("r1", 1.0, 77.9, 0.01, 1.0, gap=0.02)),
                     friction=fc.Friction(mu=mu, active="after-approach"))
    steps = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
    rec = {k: EOCRecorder(k) for k in ("v", "f0", "f1")}
    for dt in steps:
        r = fc.simulate(model, scheme=scheme, dt=dt, t_end=t_end)
        assert r.script is fc.Script.CAPTURE_REBOUND_PARTIAL
        k = r.t < t_cap - 2 * dt
        z = ref.state(r.t[k])
        rec["v"].add(dt, np.abs(r.v[k] - z[1]).max())
        rec["f0"].add(dt, np.abs(r.forces["r0"][k] - z[2]).max())
        rec["f1"].add(dt, np.abs(r.forces["r1"][k] - z[3]).max())
    lo, hi = (1.9, 2.1) if scheme == "pt2" else (0.9, 1.1)
    for key, e in rec.items():
        assert lo < e.order < hi, e.table()
        assert e.errors[-1] < 1.5 * HYBRID[scheme][key], e.table()


# measured at dt = 1.25e-4 (asserts allow 1.5 times)
HYBRID = {"pt2": dict(v=6.42e-6, f0=3.46e-5, f1=7.11e-4), "gl": dict(v=1.76e-3, f0=7.16e-3, f1=0.138)}


def test_fractional_kelvin_voigt_rod_against_laplace():
    """tau_f = 0 at alpha = 0.7: E(s) = eps (1 + tau_x s^alpha). pt2 uses the law in derivative form with
    I^(1 - alpha). The force behaves like t^(1 - alpha) after contact; the graded mesh pt2 lays after each
    Kelvin-Voigt contact (t_c + T (k/M)^r, r = 2/(2 - alpha)) restores order 2 in x (without it: 2 - alpha)."""
    alpha, tau_x = 0.7, 20.0
    tt = np.array([0.02, 0.05, 0.08])
    # the Talbot degree is given (the automatic choice needs tau_f > 0); doubling it changes nothing
    ref = one_rod_laplace(tt, alpha, 1.0, tau_x, 0.0, degree=70)
    assert np.abs(one_rod_laplace(tt, alpha, 1.0, tau_x, 0.0, degree=140) - ref).max() < 1e-13
    model = fc.Model(rods=(fc.Rod("rod", alpha, tau_x, 0.0, 1.0, gap=0.0),))
    eoc = EOCRecorder("pt2 |x - x_laplace|")
    for dt in (4e-4, 2e-4, 1e-4, 5e-5):
        r = fc.simulate(model, scheme="pt2", dt=dt, t_end=0.1)
        assert r.script is fc.Script.UNFINISHED
        eoc.add(dt, np.abs(CubicHermiteSpline(r.t, r.x, r.v)(tt) - ref).max())
    assert eoc.order > 1.8, eoc.table()                      # measured 1.88 (1.30 = 2 - alpha without the mesh)
    assert eoc.errors[-1] < 1.5 * 2.23e-8, eoc.table()         # measured 2.23e-8 at dt = 5e-5
