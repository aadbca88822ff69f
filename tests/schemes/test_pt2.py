"""Scheme ``pt2``: observed order 2 over whole impacts against independent references.

* alpha = 1, the paper's classical two-rod model (stiff short rod, engagement at T1, friction from the
  approach end, separation): against the hybrid ODE reference (scipy solve_ivp with events),
  x(t) and the event times;
* one fractional rod: against the numerical Laplace inversion (mpmath), before the rod separates;
* the paper's two-rod fractional model has no closed form: Richardson-style self-convergence
  (successive differences x_h - x_{h/2} fall by 2^p, p ~ 2), and its event sequence;
* the fast memory (SOE) against the exact product-trapezoidal sums; the interpreted path
  (NUMBA_DISABLE_JIT=1) against the compiled one.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

import fraccrash
from fraccrash.model import Model, Rod, Simulation
from fraccrash.schemes import SCHEMES
from fraccrash.schemes.pt2 import PT2Scheme, integrate_pt2

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from references.hybrid_ode import reference_solution
from references.laplace import one_rod_laplace

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _fit_order(steps, errors) -> float:
    return float(np.polyfit(np.log(steps), np.log(errors), 1)[0])


def _x_at(raw, tt):
    """Dense x(t) from the nodal x, v (cubic Hermite: O(h^4), below the scheme's error)."""
    return CubicHermiteSpline(raw.t, raw.x, raw.v)(tt)


def test_registered_with_order_two():
    assert SCHEMES["pt2"] is PT2Scheme and PT2Scheme.order == 2


@pytest.fixture(scope="module")
def classical():
    m = fraccrash.load_model(EXAMPLES / "paper-two-rod-classical.toml")
    rods = [dict(eps=r.eps, tau_x=r.tau_x, tau_f=r.tau_f, gap=r.gap, engage_time=r.engage_time) for r in m.rods]
    tt = np.linspace(0.0, 0.151, 152)
    ref = reference_solution(rods, m.friction.mu, m.friction.active, 0.151, t_eval=tt, method="Radau",
                             rtol=1e-11, atol=1e-13)
    return m, ref


def test_classical_two_rod_order_two_against_ode_reference(classical):
    m, ref = classical
    steps = [4e-4, 2e-4, 1e-4, 5e-5]
    errors = []
    for dt in steps:
        raw = integrate_pt2(m, dt, 0.151)
        assert raw.status == "reached t_end"
        errors.append(np.max(np.abs(_x_at(raw, ref.t) - ref.x)))
    p = _fit_order(steps, errors)
    assert 1.8 <= p <= 2.3, (p, errors)
    assert errors[-1] < 1e-8


def test_classical_event_times_second_order(classical):
    m, ref = classical
    want = {("contact", 1): ref.first("contact", 1), ("approach-end", None): ref.first("approach-end"),
            ("separation", 1): ref.first("separation", 1)}
    names = [r.name for r in m.rods]
    errs = []
    steps = [2e-4, 1e-4, 5e-5]
    for dt in steps:
        raw = integrate_pt2(m, dt, 0.151)
        got = {(e.kind.value, names.index(e.rod) if e.rod else None): e.t for e in raw.events}
        assert set(want) <= set(got)
        errs.append(max(abs(got[k] - want[k]) for k in want))
    assert errs[-1] < 1e-7
    assert _fit_order(steps, errs) > 1.6, errs


@pytest.mark.parametrize("alpha,tau_x,tau_f,times", [
    (0.328, 36.696, 0.103, (0.01, 0.046, 0.07)),     # the paper's phase-1 rod
    (0.95, 98.373, 1e-4, (0.01, 0.03, 0.046)),        # the paper's short rod: stiff, graded steps
    (0.5, 30.0, 1e-3, (0.01, 0.046, 0.07)),
])
def test_one_rod_order_two_against_laplace(alpha, tau_x, tau_f, times):
    m = Model(rods=(Rod("rod", alpha, tau_x, tau_f, 1.0, gap=0.0),), simulation=Simulation(t_end=0.08, dt=1e-4))
    tt = np.array(times)
    ref = np.array([float(one_rod_laplace(t, alpha, 1.0, tau_x, tau_f)) for t in tt])
    steps = [4e-4, 2e-4, 1e-4, 5e-5]
    errors = []
    for dt in steps:
        raw = integrate_pt2(m, dt, 0.08)
        sep = [e.t for e in raw.events if e.kind.value == "separation"]
        assert not sep or sep[0] > tt[-1]       # the reference holds while the rod is in contact
        errors.append(np.max(np.abs(_x_at(raw, tt) - ref)))
    p = _fit_order(steps, errors)
    assert 1.8 <= p <= 3.2, (p, errors)
    assert errors[-1] < 5e-9


def test_two_rod_fractional_self_convergence():
    """No closed form: successive differences d(h) = |x_h - x_{h/2}| must fall by ~4 per halving."""
    m = fraccrash.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    tt = np.linspace(0.0, 0.151, 76)
    xs = []
    kinds = None
    for dt in [4e-4, 2e-4, 1e-4, 5e-5]:
        raw = integrate_pt2(m, dt, 0.151)
        xs.append(_x_at(raw, tt))
        k = [(e.kind.value, e.rod) for e in raw.events]
        assert kinds is None or k == kinds
        kinds = k
    d = [np.max(np.abs(xs[i] - xs[i + 1])) for i in range(3)]
    ratios = np.log2(np.array(d[:-1]) / np.array(d[1:]))
    assert np.all(ratios > 1.7) and np.all(ratios < 2.5), (d, ratios)
    assert kinds == [("contact", "long"), ("contact", "short"), ("approach-end", None), ("separation", "short")]


def test_soe_memory_matches_direct_sums():
    m = fraccrash.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    # the options through the public path: a configured scheme object, as solve_ivp takes a method
    fast = fraccrash.simulate(m, scheme=PT2Scheme(memory="soe", soe_tol=1e-12), dt=2e-4, t_end=0.151)
    exact = fraccrash.simulate(m, scheme=PT2Scheme(memory="direct"), dt=2e-4, t_end=0.151)
    assert fast.t.shape == exact.t.shape and np.max(np.abs(fast.t - exact.t)) < 1e-12
    assert np.max(np.abs(fast.x - exact.x)) < 1e-12
    loose = fraccrash.simulate(m, scheme=PT2Scheme(soe_tol=1e-6), dt=2e-4, t_end=0.151)
    err = np.max(np.abs(loose.x - exact.x))
    assert 1e-16 < err < 1e-7  # the tolerance controls the memory error


def test_kelvin_voigt_limit_runs_and_converges():
    """tau_f = 0 (fractional Kelvin-Voigt): derivative form; order limited to about 2 - alpha."""
    for alpha in (0.5, 1.0):
        m = Model(rods=(Rod("rod", alpha, 20.0, 0.0, 1.0, gap=0.0),), simulation=Simulation(t_end=0.3, dt=1e-3))
        tt = np.linspace(0.0, 0.12, 25)
        xs = []
        for dt in [4e-4, 2e-4, 1e-4, 5e-5]:
            raw = integrate_pt2(m, dt, 0.3)
            assert np.all(raw.forces >= 0.0)
            assert raw.events[0].kind.value == "contact"
            xs.append(_x_at(raw, tt))
        d = [np.max(np.abs(xs[i] - xs[i + 1])) for i in range(3)]
        p = np.log2(d[0] / d[2]) / 2
        assert p > (2.0 - alpha) - 0.25, (alpha, d)


def test_kelvin_voigt_alpha_one_against_ode():
    m = Model(rods=(Rod("rod", 1.0, 20.0, 0.0, 1.0, gap=0.0),), simulation=Simulation(t_end=0.3, dt=1e-3))
    from scipy.integrate import solve_ivp

    # x'' = -eps (x + tau_x x') while in contact (independent closed system)
    sol = solve_ivp(lambda t, z: [z[1], -(z[0] + 20.0 * z[1])], (0, 0.1), [0.0, 1.0], rtol=1e-12, atol=1e-14,
                    dense_output=True)
    tt = np.linspace(0.0, 0.1, 11)
    errs = []
    steps = [4e-4, 2e-4, 1e-4]
    for dt in steps:
        raw = integrate_pt2(m, dt, 0.3)
        errs.append(np.max(np.abs(_x_at(raw, tt) - sol.sol(tt)[0])))
    assert _fit_order(steps, errs) > 1.8, errs


def test_friction_always_capture_and_scripts_match_gl():
    """Same model, same script: the capture-approach script with strong friction, separation without."""
    m = fraccrash.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    strong = m.with_values({"friction.mu": 40.0})
    for model in (strong, m.with_values({"friction.mu": 0.0})):
        a = fraccrash.simulate(model, scheme="gl", dt=2e-5, t_end=0.6)
        b = fraccrash.simulate(model, scheme="pt2", dt=1e-4, t_end=0.6)
        assert a.script == b.script
        for kind in ("approach-end", "capture", "impact-end"):
            ta, tb = a.event_time(kind), b.event_time(kind)
            assert (ta is None) == (tb is None)
            if ta is not None:
                assert abs(ta - tb) < 5e-4


def test_deterministic_and_nonnegative_forces():
    m = fraccrash.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    r1 = integrate_pt2(m, 1e-4, 0.151)
    r2 = integrate_pt2(m, 1e-4, 0.151)
    assert np.array_equal(r1.x, r2.x) and r1.events == r2.events
    assert np.all(r1.forces >= 0.0) and np.all(np.diff(r1.t) > 0)


def test_interpreted_path_gives_the_same_numbers():
    code = (
        "import json, fraccrash, fraccrash.schemes.pt2 as P;"
        f"m = fraccrash.load_model({str(EXAMPLES / 'paper-two-rod-fractional.toml')!r});"
        "r = P.integrate_pt2(m, 2e-3, 0.151);"
        "print(json.dumps({'x': r.x.tolist(), 'ev': [e.t for e in r.events]}))"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    py = json.loads(out.stdout)
    m = fraccrash.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    r = integrate_pt2(m, 2e-3, 0.151)
    assert np.allclose(py["x"], r.x, rtol=0, atol=1e-13)
    assert np.allclose(py["ev"], [e.t for e in r.events], rtol=0, atol=1e-12)
