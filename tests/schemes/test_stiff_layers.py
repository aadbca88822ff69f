"""Stiff relaxation layers: every rod integrated with its own law, continuous in parameters and dt (issue 9,
item 2). References: numerical Laplace inversion (tests/references/laplace.py, mpmath) and, for
tau_f = 1e-12 at alpha = 1 (a layer no grid can resolve), the Kelvin-Voigt ODE by scipy, which differs
from the Zener law by O(tau_f) = 1e-12 here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc
from fraccrash.model import Model, Rod, Simulation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from references.laplace import one_rod_laplace  # noqa: E402

T = 0.3


def one_rod(alpha, tau_x=2.0, tau_f=0.1, eps=2.0, t_end=T):
    return Model(rods=(Rod("r0", alpha, tau_x, tau_f, eps, gap=0.0),), simulation=Simulation(t_end=t_end, dt=1e-4))


def x_end(model, dt):
    r = fc.simulate(model, dt=dt)
    assert not r.events_of("separation") and r.invariants.ok
    return float(r.x[-1])


@pytest.mark.parametrize("alpha", [0.05, 0.111, 0.2, 0.35])
def test_small_alpha_against_laplace(alpha):
    """t_r = tau_f^(1/alpha) is 1e-20 ... 1e-3: below the old switch's threshold for alpha <= 0.111."""
    ref = float(one_rod_laplace(T, alpha, 2.0, 2.0, 0.1))
    assert abs(x_end(one_rod(alpha), 1e-4) - ref) <= 1e-6


def test_no_jump_in_alpha_or_dt():
    """The issue's example: x(0.3) at alpha = 0.111 and 0.1112 (the old switch lay between them)."""
    a0, a1 = 0.111, 0.1112
    r0, r1 = (float(one_rod_laplace(T, a, 2.0, 2.0, 0.1)) for a in (a0, a1))
    assert r0 == pytest.approx(0.2720343643, abs=1e-10)
    x0, x1 = x_end(one_rod(a0), 1e-4), x_end(one_rod(a1), 1e-4)
    # the change in x follows the change in the true solution, to far below the scheme's error
    assert abs((x1 - x0) - (r1 - r0)) < 1e-9
    for a in (a0, a1, 0.05):
        xs = [x_end(one_rod(a), dt) for dt in (1e-4, 1.0001e-4, 0.9999e-4)]
        assert max(xs) - min(xs) < 1e-9, (a, xs)


def test_small_alpha_order_two_against_laplace():
    alpha = 0.111
    ref = float(one_rod_laplace(T, alpha, 2.0, 2.0, 0.1))
    steps = [4e-4, 2e-4, 1e-4, 5e-5]
    errs = [abs(x_end(one_rod(alpha), dt) - ref) for dt in steps]
    p = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 1.8 <= p <= 2.4, (p, errs)


def kv_alpha_one(tau_x, eps, tt):
    sol = solve_ivp(lambda t, z: [z[1], -eps * (z[0] + tau_x * z[1])], (0, tt[-1]), [0.0, 1.0], rtol=1e-12,
                    atol=1e-14, dense_output=True)
    return sol.sol(tt)[0]


@pytest.mark.parametrize("tau_f", [1e-12, 1e-20])
def test_unresolvable_layer_alpha_one_order_two(tau_f):
    """alpha = 1, tau_f far below the finest graded step: the exact relaxation within the step, order 2,
    no ringing (one contact event, no separation) and no law switch."""
    tt = np.linspace(0.0, 0.05, 11)
    ref = kv_alpha_one(20.0, 1.0, tt)
    m = one_rod(1.0, tau_x=20.0, tau_f=tau_f, eps=1.0, t_end=0.06)
    steps = [4e-4, 2e-4, 1e-4, 5e-5]
    errs = []
    for dt in steps:
        r = fc.simulate(m, dt=dt)
        assert [e.kind.value for e in r.events] == ["contact"] and r.invariants.ok
        errs.append(np.max(np.abs(CubicHermiteSpline(r.t, r.x, r.v)(tt) - ref)))
    p = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 1.8 <= p <= 2.3, (p, errs)
    assert errs[-1] < 3e-9


def test_alpha_one_continuous_in_tau_f_across_the_blend():
    """The in-contact step blends trapezoid and exact relaxation for 1e3 < dt/tau_f < 1e4: no jump. Pairs
    0.1 % apart in tau_f change x exactly as the true solution does (Laplace inversion at alpha = 1)."""
    tt = np.array([0.02, 0.05])
    for tf in (1e-6, 1e-7, 3e-8, 1e-8, 1e-9):
        pair = []
        for t_f in (tf, tf * 1.001):
            r = fc.simulate(one_rod(1.0, tau_x=20.0, tau_f=t_f, eps=1.0, t_end=0.06), dt=1e-4)
            # overdamped (no oscillatory pole): the Talbot degree is set, not the fallback bound
            ref = np.array([float(one_rod_laplace(t, 1.0, 1.0, 20.0, t_f, degree=100)) for t in tt])
            pair.append((CubicHermiteSpline(r.t, r.x, r.v)(tt), ref))
        (x0, r0), (x1, r1) = pair
        assert np.max(np.abs(x0 - r0)) < 3e-8, (tf, x0 - r0)
        assert np.max(np.abs((x1 - x0) - (r1 - r0))) < 1e-12, (tf, x1 - x0, r1 - r0)


@pytest.mark.parametrize("alpha,tau_f", [(0.5, 1e-20), (0.95, 1e-14)])
def test_unresolvable_layer_fractional_against_laplace(alpha, tau_f):
    tt = np.array([0.01, 0.03, 0.05])
    # tau_f -> 0 puts a pole far out on the negative axis; Talbot's degree is set, not derived from it
    ref = np.array([float(one_rod_laplace(t, alpha, 1.0, 20.0, tau_f, degree=120)) for t in tt])
    m = one_rod(alpha, tau_x=20.0, tau_f=tau_f, eps=1.0, t_end=0.06)
    errs = []
    steps = [2e-4, 1e-4, 5e-5]
    for dt in steps:
        r = fc.simulate(m, dt=dt)
        assert [e.kind.value for e in r.events] == ["contact"] and r.invariants.ok
        errs.append(np.max(np.abs(CubicHermiteSpline(r.t, r.x, r.v)(tt) - ref)))
    p = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 1.8 <= p <= 2.4, (p, errs)


@pytest.mark.parametrize("alpha", [0.5, 0.8, 0.999])
def test_fractional_kelvin_voigt_order_two_on_the_graded_mesh(alpha):
    """tau_f = 0, alpha < 1: f ~ (t - t_c)^(1 - alpha); the graded mesh t_c + T (k/M)^r restores order 2
    (without it the order is 2 - alpha: 1.49, 1.20, 1.00 measured). Reference: Laplace inversion of
    X(s) = 1/(s^2 + eps (1 + tau_x s^alpha))."""
    tt = np.array([0.005, 0.02, 0.05, 0.1])
    ref = np.array([float(one_rod_laplace(t, alpha, 1.0, 20.0, 0.0, degree=120)) for t in tt])
    m = one_rod(alpha, tau_x=20.0, tau_f=0.0, eps=1.0, t_end=0.12)
    steps = [4e-4, 2e-4, 1e-4, 5e-5]
    errs = []
    for dt in steps:
        r = fc.simulate(m, dt=dt)
        assert r.invariants.ok
        errs.append(np.max(np.abs(CubicHermiteSpline(r.t, r.x, r.v)(tt) - ref)))
    p = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 1.8 <= p <= 2.3, (p, errs)
    assert errs[-1] < 5e-8


def test_slow_separation_crossing_kelvin_voigt():
    """alpha = 1, tau_f = 0 (tau_x = 90.9724, eps = 1.364): the force reaches zero with slope ~1e-4. The
    force is eps (x + tau_x v) at every node (no ringing), and the separation time converges at order 2
    to the closed form (roots of s^2 + eps tau_x s + eps; 30-digit root finding)."""
    import mpmath as mp

    tx, eps = 90.9724, 1.364
    with mp.workdps(30):
        e, t_x = mp.mpf(eps), mp.mpf(tx)
        d = mp.sqrt((e * t_x) ** 2 - 4 * e)
        s1, s2 = (-e * t_x + d) / 2, (-e * t_x - d) / 2
        f = lambda t: (s1 * mp.e ** (s1 * t) - s2 * mp.e ** (s2 * t)) * t_x + mp.e ** (s1 * t) - mp.e ** (s2 * t)
        t_sep = float(mp.findroot(f, 0.1504))
    m = Model(rods=(Rod("r0", 1.0, tx, 0.0, eps, gap=0.0),), simulation=Simulation(t_end=0.699, dt=1e-4))
    steps = [4e-4, 2e-4, 1e-4]
    errs = []
    for dt in steps:
        r = fc.simulate(m, dt=dt)
        k = r.t < r.event_time("separation")
        assert np.max(np.abs(r.forces["r0"][k] - eps * (r.x[k] + tx * r.v[k]))) < 1e-12
        errs.append(abs(r.event_time("separation") - t_sep))
    assert np.polyfit(np.log(steps), np.log(errs), 1)[0] > 1.8, errs
    assert errs[-1] < 2.5e-6


@pytest.mark.parametrize("alpha", [0.999, 0.9999, 0.999999])
@pytest.mark.parametrize("tau_f", [1e-17, 1e-20])
def test_no_force_ringing_for_alpha_near_one_and_unresolvable_layers(alpha, tau_f):
    """The product-trapezoidal relaxation has a parasitic root near -alpha; an unresolved contact used to
    excite it into contact chatter (about 1,200 separation / re-contact events for alpha = 0.9999). The
    steps below 1e-3 dt of such a layer take m constant over the step (an L-stable start)."""
    tt = np.array([0.01, 0.03, 0.05])
    ref = np.array([float(one_rod_laplace(t, alpha, 1.0, 20.0, tau_f, degree=120)) for t in tt])
    r = fc.simulate(one_rod(alpha, tau_x=20.0, tau_f=tau_f, eps=1.0, t_end=0.06), dt=1e-4)
    assert [e.kind.value for e in r.events] == ["contact"] and r.invariants.ok
    assert np.max(np.abs(CubicHermiteSpline(r.t, r.x, r.v)(tt) - ref)) < 1e-8


# measured max force errors over (0, 10 ms] at dt = 1e-3 (graded from theta t_r): 1.06e-4, 7.19e-4, 1.07e-5;
# without the grading (t_r taken as tau_f, so theta t_r > dt) they were 7.4e-4, 7.6e-3, 1.4e-4
@pytest.mark.parametrize("alpha,tau_f,bound", [(0.5, 0.05, 3e-4), (0.7, 0.01, 2e-3), (0.2, 0.1, 3e-5)])
def test_contact_layer_force_against_laplace(alpha, tau_f, bound):
    """The force in the layer after contact, t_r = tau_f^(1/alpha) around or below dt: the graded steps
    start from theta t_r, so the force there is as accurate as the mechanics (nodes compared with Laplace)."""
    from references.laplace import one_rod_force_laplace

    dt = 1e-3
    r = fc.simulate(one_rod(alpha, tau_f=tau_f, t_end=0.05), dt=dt)
    k = (r.t > 0.0) & (r.t <= 0.01)
    ref = np.array([float(one_rod_force_laplace(t, alpha, 2.0, 2.0, tau_f)) for t in r.t[k]])
    err = float(np.abs(r.forces["r0"][k] - ref).max())
    assert err < bound, (err, bound)
    assert k.sum() > 12   # graded nodes beyond the 10 nominal ones
