"""A standard Zener rod (alpha = 1) with a slipping slider where no step resolves tau_f (dt / tau_f from 2e3 to
2e6), against a phase-by-phase reference integrated by scipy (Radau while locked, DOP853 while slipping).

There pt2 integrates the rod's relaxation exactly within the step (the exponential branch of _zener1_step), from
the viscoelastic rate y_ve' = v - p' at the step's start. That rate was the last step's mean slip rate, first
order: p was 1e-4 to 2e-3 off at dt = 2e-3 and fell only like dt (4e-5 to 6e-4 even at rtol = 1e-9, whose steps
never shrink for it: x is smooth while the slider slips). It is now p' at the node, from the quadratic through
the last three p.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fraccrash as fc
from fraccrash.model import Model, Rod, Simulation


def _reference(eps, tau_x, tau_f, fy, hard, t_max):
    """Locked: (x, v, f, p), x'' = -f, tau_f f' = eps (x - p + tau_x v) - f, p' = 0; yield when f reaches
    fy + H p. Slipping: (x, v, p), f = fy + H p, x'' = -f, and the law solved for the slip rate,
    p' = (eps (x - p) + eps tau_x v - fy - H p) / (eps tau_x + tau_f H); yield end when p' falls to 0."""
    segs, t0, mode = [], 0.0, "locked"
    locked0 = np.array([0.0, 1.0, 0.0, 0.0])
    while t0 < t_max:
        if mode == "locked":
            p = locked0[3]

            def yield_ev(t, s):
                return s[2] - (fy + hard * s[3])

            yield_ev.terminal, yield_ev.direction = True, 1
            sol = solve_ivp(lambda t, s, p=p: [s[1], -s[2], (eps * (s[0] - p + tau_x * s[1]) - s[2]) / tau_f, 0.0],
                            (t0, t_max), locked0, method="Radau", rtol=1e-11, atol=1e-14, events=yield_ev,
                            dense_output=True)
            segs.append((0, sol))
            if not sol.t_events[0].size:
                break
            t0, y = sol.t_events[0][0], sol.y_events[0][0]
            slip0, mode = np.array([y[0], y[1], y[3]]), "slip"
            continue

        def pdot(s):
            return (eps * (s[0] - s[2]) + eps * tau_x * s[1] - fy - hard * s[2]) / (eps * tau_x + tau_f * hard)

        def end(t, s):
            return pdot(s)

        end.terminal, end.direction = True, -1
        sol = solve_ivp(lambda t, s: [s[1], -(fy + hard * s[2]), max(pdot(s), 0.0)], (t0, t_max), slip0,
                        method="DOP853", rtol=1e-12, atol=1e-15, events=end, dense_output=True)
        segs.append((1, sol))
        if not sol.t_events[0].size:
            break
        t0, y = sol.t_events[0][0], sol.y_events[0][0]
        locked0, mode = np.array([y[0], y[1], fy + hard * y[2], y[2]]), "locked"

    def x_of(t):
        return np.array([next(sg.sol(tt)[0] for _, sg in segs if tt <= sg.t[-1] + 1e-15) for tt in t])

    kind, last = segs[-1]
    return x_of, last.t[-1], last.y[3 if kind == 0 else 2, -1]


@pytest.mark.parametrize("seed", range(5))
def test_slipping_slider_on_an_unresolved_zener_rod_against_the_reference(seed):
    rng = np.random.default_rng(seed)
    tau_f = 10 ** rng.uniform(-9.0, -6.0)
    tau_x = 10 ** rng.uniform(1.0, 2.5)
    eps = 10 ** rng.uniform(-1.3, 0.3)
    fy = 0.05 + rng.uniform(0.1, 0.9) * 0.02 * eps * tau_x
    hard = float(rng.choice([0.0, 10 ** rng.uniform(-2.0, 0.0)]))
    model = Model(rods=(Rod("r", 1.0, tau_x, tau_f, eps, gap=0.0, yield_force=fy, hardening=hard or None),),
                  simulation=Simulation(t_end=2.0, dt=2e-3))
    x_ref, t_ref, p_ref = _reference(eps, tau_x, tau_f, fy, hard, 2.0)
    # measured on these draws: x within 3e-7 and p within 7e-7 at dt = 2e-3, 1e-8 / 3e-8 at dt = 5e-4, 5e-10 /
    # 4e-9 at rtol = 1e-9 (before: p 1e-4 to 2e-3, and 4e-5 to 6e-4 at rtol = 1e-9)
    for kw, bound in (({"dt": 2e-3}, 3e-6), ({"dt": 5e-4}, 2e-7), ({"rtol": 1e-9}, 3e-8)):
        r = fc.simulate(model, **kw)
        keep = r.t <= min(t_ref, r.t[-1])
        xr = x_ref(r.t[keep])
        assert np.max(np.abs(r.x[keep] - xr)) <= bound * np.max(np.abs(xr)), kw
        assert abs(r.plastic["r"][-1] - p_ref) <= bound * p_ref, kw
