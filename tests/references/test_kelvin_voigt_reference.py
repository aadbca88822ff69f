"""Self-checks of tests/references/kelvin_voigt.py (no fraccrash import)."""

import numpy as np
from scipy.integrate import solve_ivp

from .hybrid_ode import reference_solution
from .kelvin_voigt import kv_reference

ZENER = [dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.0), dict(eps=2.5, tau_x=4.0, tau_f=0.07, gap=0.02)]


def test_zener_rods_reproduce_the_hybrid_reference_up_to_capture():
    a = kv_reference(ZENER, 1.0, "after-approach", 0.5)
    b = reference_solution(ZENER, 1.0, "after-approach", 0.5)
    assert [(k, i) for _, k, i in a.events] == [(e.kind, e.rod) for e in b.events]
    assert max(abs(t - e.t) for (t, _, _), e in zip(a.events, b.events)) < 1e-11
    tt = np.linspace(0.0, a.first("capture"), 400)
    x, v, f = a.state(tt)
    assert np.abs(x - b.x_at(tt)).max() < 1e-11 and np.abs(v - b.v_at(tt)).max() < 1e-10
    assert np.abs(f - b.f_at(tt)).max() < 1e-9


def test_kelvin_voigt_rod_in_contact_is_the_damped_oscillator():
    rods = [dict(eps=4.0, tau_x=0.5, tau_f=0.0, gap=0.0)]
    a = kv_reference(rods, 0.0, "always", 0.3)
    sol = solve_ivp(lambda t, z: [z[1], -4.0 * (z[0] + 0.5 * z[1])], (0, 0.3), [0.0, 1.0], rtol=1e-12,
                    atol=1e-14, dense_output=True)
    tt = np.linspace(0.0, 0.3, 50)
    x, v, f = a.state(tt)
    assert np.abs(x - sol.sol(tt)[0]).max() < 1e-11
    np.testing.assert_allclose(f[0], 4.0 * (sol.sol(tt)[0] + 0.5 * sol.sol(tt)[1]), atol=1e-11)


def test_kelvin_voigt_force_jumps_at_recontact():
    rods = [dict(ZENER[0], tau_f=0.0), ZENER[1]]
    a = kv_reference(rods, 1.0, "after-approach", 0.5)
    assert [(k, i) for _, k, i in a.events] == [("contact", 0), ("contact", 1), ("approach-end", None),
                                               ("separation", 0), ("recontact", 0), ("capture", None)]
    t_rec = a.first("recontact", 0)
    _, v, f = a.state([t_rec - 1e-9, t_rec + 1e-9])
    assert f[0, 0] == 0.0 and f[0, 1] > 0.0
