"""The energy account against the exact work of the alpha = 1 hybrid solution, for pt2 and gl.

``EnergyAccount.residual`` is KE(0) minus the other terms, so asserting that it closes cannot catch a
wrong work integral. Here each term is compared with the reference's own work integrals
W_i = int f_i dx and W_q = int q dx, which tests/references/hybrid_ode.py carries as extra ODE states
(solve_ivp at rtol 1e-12; no fraccrash import): a quadrature of the scheme's output that is only first
order (e.g. the rectangle rule) or that drops a term fails the order and the error bound.
"""

import numpy as np
import pytest
from eoc import EOCRecorder
from references.hybrid_ode import reference_solution

import fraccrash as fc

CASES = {
    # name: rods, mu, friction mode, t_end, expected script
    "separation-then-capture": ([dict(eps=1.0, tau_x=75.575, tau_f=0.58, gap=0.0),
                                 dict(eps=1.0, tau_x=77.9, tau_f=0.01, gap=0.02)], 5.0, "after-approach", 0.3,
                                "capture-rebound-partial"),
    "recontact": ([dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.0), dict(eps=2.5, tau_x=4.0, tau_f=0.07, gap=0.02)],
                  1.0, "after-approach", 0.5, "capture-rebound-all"),
    "friction-always": ([dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.01)], 1.0, "always", 0.5, "capture-approach"),
}


def model_of(rods, mu, mode):
    return fc.Model(rods=tuple(fc.Rod(f"r{i}", 1.0, r["tau_x"], r["tau_f"], r["eps"], gap=r["gap"])
                               for i, r in enumerate(rods)), friction=fc.Friction(mu=mu, active=mode))


def work_errors(name, scheme, steps):
    """max over the run of |W_rod - W_rod,ref| (all rods), |W_q - W_q,ref| and |KE - KE_ref|."""
    rods, mu, mode, t_end, script = CASES[name]
    ref = reference_solution(rods, mu, mode, t_end)
    n = len(rods)
    model = model_of(rods, mu, mode)
    rec = {k: EOCRecorder(k) for k in ("rods", "friction", "kinetic")}
    for dt in steps:
        r = fc.simulate(model, scheme=scheme, dt=dt, t_end=t_end)
        assert r.script.value == script
        z = ref.state(r.t)
        w_ref, wq_ref = z[2 + 2 * n: 2 + 3 * n], z[2 + 3 * n]
        rec["rods"].add(dt, max(np.abs(r.energy.rods[f"r{i}"] - w_ref[i]).max() for i in range(n)))
        rec["friction"].add(dt, np.abs(r.energy.friction - wq_ref).max())
        rec["kinetic"].add(dt, np.abs(r.energy.kinetic - 0.5 * z[1] ** 2).max())
    return rec


# Error constants measured at dt = 1.25e-4 (error / dt^2 for pt2, error / dt for gl); asserts allow 1.5 times.
PT2 = {"separation-then-capture": dict(rods=280, friction=111, kinetic=287),
       # friction work is sum q_n (x_{n+1} - x_n) with q constant on each step (non-decreasing by construction)
       "recontact": dict(rods=9.34, friction=0.538, kinetic=9.34),
       "friction-always": dict(rods=9.01, friction=0.133, kinetic=9.10)}
GL = {"separation-then-capture": dict(rods=6.15, friction=3.22, kinetic=11.3),
      "recontact": dict(rods=1.12, friction=0.125, kinetic=1.29),
      "friction-always": dict(rods=1.16, friction=0.0633, kinetic=1.48)}
STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)


@pytest.mark.parametrize("name", list(CASES))
def test_pt2_work_terms_are_second_order_against_the_exact_work(name):
    rec = work_errors(name, "pt2", STEPS)
    for key, e in rec.items():
        assert 1.95 < e.order < 2.1, e.table()
        assert e.errors[-1] < 1.5 * PT2[name][key] * STEPS[-1] ** 2, e.table()


@pytest.mark.parametrize("name", list(CASES))
def test_gl_work_terms_are_first_order_against_the_exact_work(name):
    rec = work_errors(name, "gl", STEPS)
    for key, e in rec.items():
        assert 0.9 < e.order < 1.1, e.table()
        assert e.errors[-1] < 1.5 * GL[name][key] * STEPS[-1], e.table()


def test_rod_work_is_the_integral_of_its_force_over_the_crush():
    """A single rod without friction (the default scheme): W = int f dx, no friction work."""
    m = fc.Model(rods=(fc.Rod("rod", 1.0, 24.886, 0.047, 1.0, gap=0.0),))
    ref = reference_solution([dict(eps=1.0, tau_x=24.886, tau_f=0.047, gap=0.0)], 0.0, "never", 0.1)
    r = fc.simulate(m, dt=1e-4, t_end=0.1)
    z = ref.state(r.t)
    np.testing.assert_allclose(r.energy.rods["rod"], z[4], rtol=0, atol=3e-7)   # measured 2.1e-7
    assert np.all(r.energy.friction == 0.0)
