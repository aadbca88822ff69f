"""The compiled stepping loop of the first-order Grünwald-Letnikov family (schemes ``paper`` and ``gl``).

One loop serves both schemes; they differ in exactly the three policies the paper's printed algorithm
fixes (see :mod:`fraccrash.schemes.paper`):

* ``paper=True``: events snapped to grid points; the source term of eq. (32) as printed (the
  Riemann-Liouville derivative of v_c (t - t_c) taken from t = 0); a rod that separates keeps f = 0 for
  good; friction from the step after the approach ends (eq. 36 is used for n >= n2 + 1).
* ``paper=False`` (``gl``): contact, separation, approach end and capture located inside the step by
  linear interpolation; each rod's memory and source term start at its own contact instant t_c; a
  separated rod relaxes under its own law and re-engages; friction from the end of the approach; rods
  may carry a plastic slider (below).

Per rod, with eta = y - v_c (t - t_c) and the analytic derivative of the linear part, eq. (8) at t_n is
f_n = A y_n + B_n with A = eps (1 + tau_x h^-a) / (1 + tau_f h^-a). Contact is the complementarity
problem f_n >= 0, y_n >= x_n - g, f_n (y_n - x_n + g) = 0, whose solution is f_n = max(0, A (x_n - g) + B_n)
(eq. 26 for the front rod, eq. 32 for a rod engaged later). Motion, eqs. (23)2, (26)2, (32)2, (36): the
central difference v_{n+1/2} = v_{n-1/2} - h (F_n + q_n), with the Coulomb law (14) taken implicitly:
the block sticks in the step when |v_{n-1/2} - h F_n| <= h mu.

Plastic slider (``gl`` only; f_y = inf: none): the rod's compression is y = y_ve + p and eq. (8) acts on
the viscoelastic part y_ve (its history z is that of y_ve). At t_n the locked trial
f_tr = A (x_n - g - p_{n-1}) + B_n is compared with fY = f_y + H p_{n-1}; above it the slider slips by
dp = (f_tr - fY) / (A + H) (the return map of the complementarity dp >= 0, f <= f_y + H p,
dp (f - f_y - H p) = 0 at t_n), so f_n = fY + H dp and y_ve = x_n - g - p_n. Yield (the yield function
phi = f_tr - fY turning positive) and yield-end (phi falling back to <= 0 while it slipped, or the rod
separating) are located by linear interpolation of phi, like the other events: yield inside the step,
yield-end between the midpoints of the last two steps (see ``_slip_end_time``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ._codes import (EV_APPROACH_END, EV_CAPTURE, EV_CONTACT, EV_IMPACT_END, EV_RECONTACT,  # noqa: F401
                     EV_SEPARATION, EV_YIELD, EV_YIELD_END, FR_ALWAYS, FR_AFTER_APPROACH, FR_NEVER,
                     PH_APPROACH, PH_CAPTURE, PH_FREE, PH_REBOUND, PH_SEPARATED, ST_CAPTURE, ST_EVENT_OVERFLOW,
                     ST_SEPARATION, ST_T_END)
from ._codes import phase_code
from ._codes import record_event as _record
from ..fractional.weights import gl_weights_into, history_sum


@njit
def _record_ordered(ev_t, ev_kind, ev_rod, count, t, kind, rod, last):
    """Record an event no earlier than what must precede it: a rod's event not before that rod's previous
    event (its contact), a block event (approach end, capture, impact end) not before any recorded event.

    Interpolated times inside one step can otherwise invert the causal order (a separation before the
    rod's own contact at an engage_time inside the step, a capture before a later rod's contact).
    ``last`` holds each rod's last event time and, at index -1, the latest of all.
    """
    if rod >= 0:
        t = max(t, last[rod])
        last[rod] = t
    else:
        t = max(t, last[last.size - 1])
    last[last.size - 1] = max(last[last.size - 1], t)
    return _record(ev_t, ev_kind, ev_rod, count, t, kind, rod)


@njit
def _slip_end_time(t, h, phi, prev_phi):
    """The time a slipping slider locks, found at node t (the first node where it is locked).

    While it slips f_{n-1} = f_y + H p_{n-1}, so the yield function phi_n = f_tr,n - f_{n-1} is the locked
    force increment over the step, h times the locked force rate at the step's midpoint: its sign change
    (prev_phi > 0 >= phi) is interpolated between the midpoints t - 3h/2 and t - h/2 (interpolating at the
    nodes put the event ~0.5 h late; clamping it to the step made its error erratic in h).
    """
    if not phi < prev_phi:
        return t
    return t - 0.5 * h - h * phi / (phi - prev_phi)


@njit
def _coulomb(vstar, h, mu, on):
    """Implicit set-valued friction (14): returns (v_{n+1/2}, q_n, stuck)."""
    if not on:
        return vstar, 0.0, False
    if abs(vstar) <= h * mu:
        return 0.0, vstar / h, True
    s = 1.0 if vstar > 0 else -1.0
    return vstar - h * mu * s, mu * s, False


@njit
def run_gl(h, nsteps, alpha, tau_x, tau_f, eps, gap, engage_time, mu, friction_mode, paper,
           x, v, a, f, q, phase, ev_t, ev_kind, ev_rod, fy, hard, pl, split):
    """Integrate from t = 0 to t = nsteps*h or the end of the impact.

    Arrays x, v, a, q, phase, split have nsteps + 2 entries, f and pl are (rods, nsteps + 2); they are filled
    up to the returned last index (split[n] = 1: the Coulomb force changed direction inside step n, whose q[n]
    is then the step's mean friction, see the reversal below). ``gap``/``engage_time`` hold NaN where unused.
    ``fy``, ``hard``: each rod's slider (f_y = inf: none; ``paper`` ignores them); ``pl`` receives the plastic
    sets. Returns (last index, number of events, status code).
    """
    R = alpha.size
    W = np.empty((R, nsteps + 2))
    z = np.zeros((R, nsteps + 2))
    hma = np.empty(R)
    A = np.empty(R)
    den = np.empty(R)
    rg1 = np.empty(R)
    rg2 = np.empty(R)
    for i in range(R):
        gl_weights_into(alpha[i], W[i])
        hma[i] = h ** (-alpha[i])
        den[i] = 1.0 + tau_f[i] * hma[i]
        A[i] = eps[i] * (1.0 + tau_x[i] * hma[i]) / den[i]
        rg2[i] = 1.0 / math.gamma(2.0 - alpha[i])
        rg1[i] = 0.0 if alpha[i] == 1.0 else 1.0 / math.gamma(1.0 - alpha[i])

    engaged = np.zeros(R, dtype=np.bool_)
    contact = np.zeros(R, dtype=np.bool_)
    gone = np.zeros(R, dtype=np.bool_)       # paper: separated for good
    loaded = np.zeros(R, dtype=np.bool_)
    pending = np.zeros(R, dtype=np.bool_)    # v_c still to be read from the first step after contact
    start = np.zeros(R, dtype=np.int64)
    tc = np.zeros(R)                         # origin of each rod's history and source term
    vc = np.zeros(R)
    gref = np.zeros(R)
    prev_trial = np.zeros(R)
    last_ev = np.full(R + 1, -np.inf)       # last event time per rod, and of all (index R)
    has_sl = np.zeros(R, dtype=np.bool_)     # plastic slider (gl only)
    any_sl = False
    for i in range(R):
        has_sl[i] = (not paper) and fy[i] < math.inf
        any_sl = any_sl or has_sl[i]
    p = np.zeros(R)                          # plastic set p_n
    slipping = np.zeros(R, dtype=np.bool_)   # the slider slipped at the last step
    prev_phi = np.zeros(R)                   # yield function f_tr - fY at the last step

    nev = 0
    x[0] = 0.0
    vm = 1.0                                  # v_{-1/2}: the block arrives with unit speed (eq. 9)
    approach_ended = False
    activated = friction_mode == FR_ALWAYS
    n2 = -1
    t_rest = 0.0
    ever_contact = False
    status = ST_T_END
    last = nsteps

    for n in range(nsteps + 1):
        t = n * h
        xn = x[n]
        # -- engagement ---------------------------------------------------------------------------
        for i in range(R):
            if engaged[i]:
                continue
            hit = False
            later = False                     # gl: a contact after t = 0 (see below)
            if not math.isnan(gap[i]):
                if xn >= gap[i]:
                    hit = True
                    if paper or n == 0:
                        tc[i] = t
                        gref[i] = xn if paper else gap[i]
                        pending[i] = True
                    else:
                        tc[i] = t - (xn - gap[i]) / vm      # in (t_{n-1}, t_n]
                        gref[i] = gap[i]
                        later = True
            else:
                if paper:
                    hit = n >= int(round(engage_time[i] / h))
                else:
                    hit = t >= engage_time[i]               # exact: t_c <= t_n always
                if hit:
                    if paper or n == 0:
                        tc[i] = t
                        gref[i] = xn
                        pending[i] = True
                    else:
                        tc[i] = engage_time[i]
                        gref[i] = xn - vm * (t - engage_time[i])   # x(t_c), linear in the step
                        later = True
            if hit:
                engaged[i] = True
                contact[i] = True
                ever_contact = True
                prev_phi[i] = -fy[i]              # f = 0 at contact
                start[i] = n
                t_contact = tc[i]
                if later:
                    # gl, contact at t_c in (t_{n-1}, t_n]: the history starts at t_{n-1}, where y = f = 0
                    # hold exactly, and GL acts on y itself (v_c = 0, no analytic linear part). One rule for
                    # every t_c keeps the solution continuous in t_c across grid points (a fit can move an
                    # engage_time or gap smoothly). The analytic part (eq. 26) is kept for contact at t = 0,
                    # the paper's front rod, where the initial data are exact on the grid.
                    start[i] = n - 1
                    tc[i] = (n - 1) * h
                    vc[i] = 0.0
                nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, t_contact, EV_CONTACT, i, last_ev)
        # -- rod forces ---------------------------------------------------------------------------
        F = 0.0
        for i in range(R):
            f[i, n] = 0.0
            if not engaged[i] or gone[i]:
                continue
            if n == start[i] and pending[i]:
                z[i, n] = 0.0                 # on-grid contact: y = f = 0 (eqs. 9, 12)
                prev_trial[i] = 0.0
                continue
            dtc = t - tc[i]
            vci = 0.0 if pending[i] else vc[i]
            if paper and tc[i] > 0.0:
                # eq. (32) as printed: D^beta of v_c (t - t_c) taken from t = 0
                src = vci * (t ** (1.0 - alpha[i]) * rg2[i] - tc[i] * t ** (-alpha[i]) * rg1[i])
            else:
                src = vci * dtc ** (1.0 - alpha[i]) * rg2[i]
            H = history_sum(W[i], z[i], start[i], n)
            B = (eps[i] * tau_x[i] * (src - hma[i] * vci * dtc) + hma[i] * H) / den[i]
            y0 = xn - gref[i]                 # locked: y_ve = y - p_{n-1}
            if has_sl[i]:
                y0 -= p[i]
            trial = A[i] * y0 + B
            if paper:
                if trial < 0.0 and loaded[i]:
                    gone[i] = True
                    contact[i] = False
                    nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, t, EV_SEPARATION, i, last_ev)
                    continue
                fi = trial
                y = xn - gref[i]
            elif trial >= 0.0:
                fi = trial
                y = y0
                if not contact[i]:
                    contact[i] = True
                    te = t - h * trial / (trial - prev_trial[i]) if trial > prev_trial[i] else t
                    nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, te, EV_RECONTACT, i, last_ev)
            else:
                fi = 0.0
                y = -B / A[i]
                if slipping[i]:
                    # unloaded to separation within one step: the slip ends first (phi falls through 0
                    # before the trial does)
                    slipping[i] = False
                    te = _slip_end_time(t, h, trial - fy[i] - hard[i] * p[i], prev_phi[i])
                    nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, te, EV_YIELD_END, i, last_ev)
                if contact[i]:
                    contact[i] = False
                    te = t - h * trial / (trial - prev_trial[i]) if trial < prev_trial[i] else t
                    nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, te, EV_SEPARATION, i, last_ev)
            if has_sl[i]:
                fY = fy[i] + hard[i] * p[i]
                phi = trial - fY
                if phi > 0.0:
                    # the slider slips: the return map dp = phi / (A + H), f = fY + H dp
                    dp = phi / (A[i] + hard[i])
                    if not slipping[i]:
                        slipping[i] = True
                        te = t - h * phi / (phi - prev_phi[i]) if phi > prev_phi[i] else t
                        nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, te, EV_YIELD, i, last_ev)
                    p[i] += dp
                    fi = fY + hard[i] * dp
                    y = y0 - dp
                elif slipping[i]:
                    slipping[i] = False
                    te = _slip_end_time(t, h, phi, prev_phi[i])
                    nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, te, EV_YIELD_END, i, last_ev)
                prev_phi[i] = phi
            prev_trial[i] = trial
            if fi > 0.0:
                loaded[i] = True
            f[i, n] = fi
            F += fi
            z[i, n] = eps[i] * tau_x[i] * (y - vci * dtc) - tau_f[i] * fi
        if any_sl:
            for i in range(R):
                pl[i, n] = p[i]
        # -- motion with friction ---------------------------------------------------------------------
        vstar = vm - h * F
        fric_on = activated and (not paper or friction_mode == FR_ALWAYS or n > n2)
        vnew, qn, stick = _coulomb(vstar, h, mu, fric_on)
        theta = -1.0
        if fric_on and not stick and not paper and vm != 0.0 and (vnew > 0.0) != (vm > 0.0):
            # gl: the velocity changes sign inside the step while friction acts (a reversal); the
            # Coulomb force flips there, at the fraction theta of the step where v reaches 0 under the
            # old direction's law, so its impulse is split, not charged to the new direction for the
            # whole step (that gave an error constant depending on where in the step the zero fell)
            s0 = 1.0 if vm > 0.0 else -1.0
            theta = vm / (vm - (vstar - h * mu * s0))
            qn = mu * s0 * (2.0 * theta - 1.0)
            vnew = vstar - h * qn
            split[n] = 1
        if stick and vm != 0.0:
            # the block comes to rest inside the step; whether it stays is decided by the static
            # condition |F| <= mu at the next step (a one-step hold at reversal is not a capture)
            vslip = vstar - h * mu * (1.0 if vm > 0 else -1.0)
            t_rest = t if paper else min(max(t - 0.5 * h + h * vm / (vm - vslip), t - 0.5 * h), t + 0.5 * h)
        if not approach_ended and vm > 0.0 and vnew <= 0.0 and ever_contact:
            approach_ended = True
            n2 = n
            if paper:
                t_ae = t
            elif stick:
                t_ae = t_rest
            else:
                t_ae = t - 0.5 * h + (theta * h if theta >= 0.0 else h * vm / (vm - vnew))
            nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, t_ae, EV_APPROACH_END, -1, last_ev)
            if friction_mode == FR_AFTER_APPROACH and not activated:
                activated = True
                if not paper:
                    vnew, qn, stick = _coulomb(vstar, h, mu, True)
                    if stick:
                        t_rest = t_ae  # friction switches on as the block stops: it rests from T2
        for i in range(R):
            if pending[i] and engaged[i] and n == start[i]:
                vc[i] = vnew                  # v_c = (x_{n_c+1} - x_{n_c}) / h, as in eq. (32)
                pending[i] = False
        v[n] = vnew
        q[n] = qn
        a[n] = 0.0 - (F + qn)
        x[n + 1] = xn + h * vnew
        any_contact = False
        for i in range(R):
            any_contact = any_contact or contact[i]
        if stick and vm == 0.0 and ever_contact:
            nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, t_rest, EV_CAPTURE, -1, last_ev)
            nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, t_rest, EV_IMPACT_END, -1, last_ev)
            phase[n] = PH_CAPTURE
            status = ST_CAPTURE
            last = n
            break
        if approach_ended and ever_contact and not any_contact:
            te = ev_t[nev - 1] if nev > 0 and nev <= ev_t.size else t
            nev = _record_ordered(ev_t, ev_kind, ev_rod, nev, te, EV_IMPACT_END, -1, last_ev)
            phase[n] = PH_SEPARATED
            status = ST_SEPARATION
            last = n
            break
        phase[n] = phase_code(any_contact, approach_ended)
        vm = vnew
    if nev > ev_t.size:
        status = ST_EVENT_OVERFLOW
    return last, min(nev, ev_t.size), status
