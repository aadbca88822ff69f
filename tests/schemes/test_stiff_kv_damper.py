"""A stiff Kelvin-Voigt damper (alpha = 1, tau_f = 0, eps tau_x dt >> 1) against the exact solution.

Such a rod damps the block at the rate c = eps tau_x (unit mass). Without a graded contact layer, the first
step after its contact had c tau > 2, where the trapezoidal mechanics flips the velocity's sign: the damper's
force eps (y + tau_x v) turned negative and the run logged a separation and a re-contact at the contact
instant, with x 13 % off on the examples below. The reference is the linear ODE x'' = -eps (x + tau_x x')
integrated by scipy's DOP853 to its separation (f = 0), which shares no code with fraccrash.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fraccrash as fc
from fraccrash.model import Model, Rod, Simulation

EXPECTED = ["contact", "approach-end", "separation", "impact-end"]


def _exact(eps: float, tau_x: float):
    def rhs(t, s):
        return [s[1], -eps * (s[0] + tau_x * s[1])]

    def sep(t, s):
        return eps * (s[0] + tau_x * s[1])

    sep.terminal, sep.direction = True, -1
    return solve_ivp(rhs, (0.0, 50.0), [0.0, 1.0], method="DOP853", rtol=1e-13, atol=1e-16, events=sep,
                     dense_output=True)


def _draw(seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    eps = 10 ** rng.uniform(-1.0, 3.0)
    c = 10 ** rng.uniform(2.5, 6.0)            # c dt from 0.3 to 1000 at dt = 1e-3
    return eps, c / eps


@pytest.mark.parametrize("seed", range(8))
def test_stiff_damper_contact_has_no_false_separation_and_x_matches_the_exact_solution(seed):
    eps, tau_x = _draw(seed)
    model = Model(rods=(Rod("kv", 1.0, tau_x, 0.0, eps, gap=0.0),), simulation=Simulation(t_end=1.0, dt=1e-3))
    ref = _exact(eps, tau_x)
    for kw, bound in (({}, 1e-2), ({"rtol": 1e-6}, 5e-6), ({"rtol": 1e-8}, 5e-8)):
        r = fc.simulate(model, **kw)
        assert [e.kind.value for e in r.events] == EXPECTED, (kw, r.events)
        keep = r.t <= min(ref.t[-1], r.t[-1])
        x_ref = ref.sol(r.t[keep])[0]
        # relative to the motion (about 1/c): fixed steps keep the graded layer's error (it does not scale with
        # dt, 3.6e-3 measured), error-controlled steps scale with the tolerance (0.55 rtol measured)
        assert np.max(np.abs(r.x[keep] - x_ref)) <= bound * np.max(np.abs(x_ref)), kw


@pytest.mark.parametrize("rtol", [None, 1e-6, 1e-7])
def test_stiff_damper_engaged_later_has_no_false_separation(rtol):
    """The randomized sweep's case: a stiff damper engaged by its gap while a softer rod already pushes (the
    error-controlled run at rtol = 1e-7 logged a separation and a re-contact at its contact instant)."""
    model = Model(rods=(Rod("soft", 1.0, 49.3, 1.44, 0.376, gap=0.0), Rod("damper", 1.0, 124.2, 0.0, 470.4, gap=0.015)),
                  simulation=Simulation(t_end=1.0, dt=5e-4))
    r = fc.simulate(model) if rtol is None else fc.simulate(model, rtol=rtol)
    contact = r.event_time(fc.EventKind.CONTACT, "damper")
    assert contact is not None
    same_instant = [e for e in r.events if e.rod == "damper" and e.kind is not fc.EventKind.CONTACT
                    and abs(e.t - contact) < 1e-9]
    assert not same_instant, r.events
    assert r.invariants.ok


def _slider_reference(eps, tau_x, fy, hard, t_max=5.0):
    """A Kelvin-Voigt damper with a plastic slider in series, integrated by DOP853 phase by phase: state
    (x, v, p); locked, p' = 0 and f = eps (x - p + tau_x v); slipping, f = fy + H p and
    p' = v + (eps (x - p) - fy - H p) / (eps tau_x) (the damper's law solved for the slip rate); yield when f
    reaches fy + H p, yield end when p' falls to 0, separation when a locked f falls to 0. The damper's force
    jumps to eps tau_x at the contact (v = 1), so a slider weaker than that slips from the start."""
    segs = []
    t0, s0 = 0.0, np.array([0.0, 1.0, 0.0])
    mode = "slip" if eps * tau_x >= fy else "locked"
    while t0 < t_max:
        if mode == "locked":
            def force(s):
                return eps * (s[0] - s[2] + tau_x * s[1])

            def yield_ev(t, s):
                return force(s) - (fy + hard * s[2])

            def sep(t, s):
                return force(s)

            yield_ev.terminal, yield_ev.direction = True, 1
            sep.terminal, sep.direction = True, -1
            sol = solve_ivp(lambda t, s: [s[1], -force(s), 0.0], (t0, t_max), s0, method="DOP853", rtol=1e-12,
                            atol=1e-15, events=(yield_ev, sep), dense_output=True)
            segs.append(sol)
            if sol.t_events[0].size and (not sol.t_events[1].size or sol.t_events[0][0] < sol.t_events[1][0]):
                t0, s0, mode = sol.t_events[0][0], sol.y_events[0][0], "slip"
                continue
            break

        def pdot(s):
            return s[1] + (eps * (s[0] - s[2]) - fy - hard * s[2]) / (eps * tau_x)

        def end(t, s):
            return pdot(s)

        end.terminal, end.direction = True, -1
        sol = solve_ivp(lambda t, s: [s[1], -(fy + hard * s[2]), max(pdot(s), 0.0)], (t0, t_max), s0,
                        method="DOP853", rtol=1e-12, atol=1e-15, events=(end,), dense_output=True)
        segs.append(sol)
        if not sol.t_events[0].size:
            break   # still slipping at t_max (a weak slider that the block's deceleration fy never stops by then)
        t0, s0, mode = sol.t_events[0][0], sol.y_events[0][0], "locked"

    def x_of(t):
        return np.array([next(sg.sol(tt)[0] for sg in segs if tt <= sg.t[-1] + 1e-15) for tt in t])

    return x_of, segs[-1].t[-1], segs[-1].y[2, -1]


@pytest.mark.parametrize("seed", range(5))
def test_stiff_damper_with_a_slider_against_the_hybrid_reference(seed):
    """A stiff damper with a slider (c dt from 0.16 to 30 at dt = 1e-3): where 0.1 t_r < dt < t_r the layer's
    grading asks whether the slider can yield in it, which divided by tau_f = 0 (ZeroDivisionError) before
    the damper had a bound of its own. x and the final plastic set against the phase-by-phase reference."""
    rng = np.random.default_rng(100 + seed)
    eps = 10 ** rng.uniform(0.0, 2.0)
    c = 10 ** rng.uniform(2.2, 4.5)
    tau_x = c / eps
    fy = 0.05 + rng.uniform(0.2, 0.9) * 1e-3 * c
    hard = float(rng.choice([0.0, 10 ** rng.uniform(-1.0, 1.0)]))
    model = Model(rods=(Rod("kv", 1.0, tau_x, 0.0, eps, gap=0.0, yield_force=fy, hardening=hard or None),),
                  simulation=Simulation(t_end=5.0, dt=1e-3))
    x_ref, t_sep, p_ref = _slider_reference(eps, tau_x, fy, hard)
    for kw, bound in (({}, 5e-6), ({"rtol": 1e-6}, 5e-6), ({"rtol": 1e-8}, 5e-8)):
        r = fc.simulate(model, **kw)
        keep = r.t <= min(t_sep, r.t[-1])
        xr = x_ref(r.t[keep])
        assert np.max(np.abs(r.x[keep] - xr)) <= bound * np.max(np.abs(xr)), kw
        assert abs(r.plastic["kv"][-1] - p_ref) <= 1e-7 * p_ref, kw
        assert r.invariants.ok, (kw, r.invariants.violations)
