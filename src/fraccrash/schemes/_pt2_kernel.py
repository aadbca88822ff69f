"""The compiled stepping loop of scheme ``pt2`` (see :mod:`fraccrash.schemes.pt2` for the numerics).

Runs as plain Python under ``NUMBA_DISABLE_JIT=1`` (same numbers, tested).

Rod kinds: ``KIND_ZENER`` (tau_f > 0) carries m = eps y - f and solves
(tau_f + c0) f = eps (tau_x + c0) y + H, the product-trapezoidal form of
tau_f f = eps tau_x y + I^alpha (eps y - f); ``KIND_KV`` (tau_f = 0) carries m = y' (trapezoidal
derivative, its value right after the node) and solves f = eps (y + tau_x (c0 y'_{n+1} + H)), the
product-trapezoidal form of f = eps (y + tau_x I^(1-alpha) y'). In both, c0 is the weight of the new
node and H the known part of the history, so each rod's force is f = A y + B for the step.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ._codes import (EV_APPROACH_END, EV_CAPTURE, EV_CONTACT, EV_IMPACT_END, EV_RECONTACT,  # noqa: F401
                     EV_SEPARATION, EV_YIELD, EV_YIELD_END, FR_ALWAYS, FR_AFTER_APPROACH, FR_NEVER,
                     PH_APPROACH, PH_CAPTURE,
                     PH_FREE, PH_REBOUND, PH_SEPARATED, ST_CAPTURE, ST_EVENT_OVERFLOW, ST_SEPARATION,
                     ST_T_END)
from ._codes import phase_code
from ._codes import record_event as _record
from ..fractional.soe import phi_coeffs


ST_NODE_OVERFLOW = 4

KIND_ZENER = 0
KIND_KV = 1
KIND_ZENER1 = 2

GRADE_FLOOR = 1e-9
RHO_TRAP = 1e3
BE_MAX = 1e-3
KV_GRADE_T = 0.01
"""Length of the algebraically graded mesh t_k = t_c + T (k/M)^r after a fractional Kelvin-Voigt contact."""
RHO_EXP = 1e4
"""The finest graded step, relative to dt: a layer thinner than this is integrated inside one step."""

# event candidate types inside a step
_C_CONTACT = 0
_C_SEPARATION = 1
_C_RECONTACT = 2
_C_STOP = 3
_C_STOP0 = 4     # a stop in a step that starts at v = 0 (slip from rest): psi = -s v / tau
_C_YIELD = 5     # a locked slider starts to slip: psi = f_trial - (f_y + H p)
_C_YIELD_END = 6  # a slipping slider locks (the rod unloads): psi = -p' at the step's end (see _psi)


@njit
def pt_weights(ka, rga, a, b):
    """Product-trapezoidal weights (w_left, w_right) of the interval [t - a, t - b] for I^ka at t.

    int_{t-a}^{t-b} (t - s)^(ka-1)/Gamma(ka) l(s) ds with l the linear hat of each end; ``rga`` is
    1/Gamma(ka). Written through r = (a - b)/a with expm1/log1p and a series so that far intervals
    (a >> a - b) lose no digits to cancellation.
    """
    d = a - b
    if d <= 0.0:
        return 0.0, 0.0  # an empty interval (a repeated node) contributes nothing
    if b <= 0.0:
        c = d ** ka * rga / (ka * (ka + 1.0))
        return ka * c, c
    r = d / a
    aa = a ** ka
    i0 = -aa * math.expm1(ka * math.log1p(-r)) / ka
    if r < 0.5:
        # J(r) = int_0^r (1 - s)^(ka-1) s ds = sum_k c_k r^(k+2)/(k+2), c_k = c_{k-1} (k - ka)/k
        s = 0.0
        c = 1.0
        rk = r * r
        k = 0
        while True:
            term = c * rk / (k + 2.0)
            s += term
            k += 1
            if abs(term) <= 1e-17 * abs(s) or k > 120:
                break
            c *= (k - ka) / k
            rk *= r
        j = s
    else:
        om = b / a
        j = (1.0 - om ** ka) / ka - (1.0 - om ** (ka + 1.0)) / (ka + 1.0)
    wr = aa * a * j / d * rga
    wl = i0 * rga - wr
    return wl, wr


@njit
def _history(i, tnew, n, h, use_soe, t, rp, ri, soe, mem):
    """(H, c0): the known part of I^ka m at tnew and the weight of the new node, rod i."""
    if rp[i, 3] != 0.0:
        return 0.0, 1.0
    mL = mem[0]
    mR = mem[1]
    ka = rp[i, 1]
    rga = rp[i, 2]
    tau = tnew - t[n]
    st = ri[i, 1]
    p = ri[i, 2]
    K = ri[i, 4]
    tolh = 1e-10 * h   # nominal steps k h - (k-1) h differ from h by rounding only
    if use_soe and p == n - 1 and p > st and abs(tau - h) <= tolh and abs(t[n] - t[n - 1] - h) <= tolh:
        ew2 = soe[3, i]
        U = soe[2, i]
        acc = 0.0
        for l in range(K):
            acc += ew2[l] * U[l]
        acc += rp[i, 9] * mR[i, n - 1] + rp[i, 10] * mL[i, n] + rp[i, 11] * mR[i, n]
        return acc, rp[i, 12]
    acc = 0.0
    if use_soe and p > st:
        lag = tnew - t[p]
        for l in range(K):
            acc += soe[1, i, l] * math.exp(-soe[0, i, l] * lag) * soe[2, i, l]
    for j in range(p, n):
        wl, wr = pt_weights(ka, rga, tnew - t[j], tnew - t[j + 1])
        acc += wl * mR[i, j] + wr * mL[i, j + 1]
    wl, wr = pt_weights(ka, rga, tau, 0.0)
    if rp[i, 15] != 0.0 and (rp[i, 15] == n + 1.0 or tau <= BE_MAX * h):
        # first step after a (re-)contact of a rod whose layer no step resolves: m constant (= its new
        # value) over the step, an L-stable start that does not excite the trapezoid's parasitic root
        return acc, wl + wr
    acc += wl * mR[i, n]
    return acc, wr


@njit
def _relax_moments(rho):
    """M_k = int_0^1 rho exp(-rho (1 - w)) w^k dw for k = 0, 1, 2 (stable for every rho > 0)."""
    if rho < 0.5:
        # M_k = rho k! sum_j (-rho)^j / (j + k + 1)!
        m0 = -math.expm1(-rho)
        s1 = 0.0
        s2 = 0.0
        term1 = 0.5         # (-rho)^j / (j + 2)!
        term2 = 1.0 / 6.0   # (-rho)^j / (j + 3)!
        for j in range(30):
            s1 += term1
            s2 += term2
            term1 *= -rho / (j + 3.0)
            term2 *= -rho / (j + 4.0)
            if abs(term1) < 1e-18 * abs(s1):
                break
        return m0, rho * s1, 2.0 * rho * s2
    m0 = -math.expm1(-rho)
    m1 = 1.0 - m0 / rho
    m2 = 1.0 - 2.0 * m1 / rho
    return m0, m1, m2


@njit
def _zener1_step(tau, tx, tf, ep, y0, yd0, f0, in_contact):
    """(A, B) with f_{n+1} = A y_{n+1} + B for a standard (alpha = 1) Zener rod over a step tau.

    In contact, the relaxation f + tau_f f' = eps (y + tau_x y') is integrated exactly within the step
    for the compression the trapezoidal mechanics implies: y' linear from y'_n = v_n to
    y'_{n+1} = 2 (y_{n+1} - y_n)/tau - y'_n, y quadratic (an exponential integrator: L-stable and exact
    for any tau / tau_f, so an unresolved layer tau_f << tau is neither switched to another law nor left
    ringing; as tau / tau_f -> infinity it tends to the Kelvin-Voigt law f = eps (y + tau_x y')).
    Separated (f = 0 at the step's start; the step ends at re-contact at the latest), the same ODE by the
    trapezoidal rule: the free end relaxes by the trapezoidal rule for y' = -y / tau_x.

    The trapezoidal rule is also used in contact while rho = tau / tau_f <= RHO_TRAP: together with the
    trapezoidal mechanics it is the trapezoidal rule of the whole linear system, whose error constant is
    far smaller there; between RHO_TRAP and RHO_EXP the two (A, B) are blended by a C^1 smoothstep in
    log rho, so the result stays continuous in tau_f and dt.
    """
    den = tf + 0.5 * tau
    At = ep * (tx + 0.5 * tau) / den
    Bt = (f0 * (tf - 0.5 * tau) - ep * (tx - 0.5 * tau) * y0) / den
    rho = tau / tf
    if not in_contact or rho <= RHO_TRAP:
        return At, Bt
    e = math.exp(-rho)
    m0, m1, m2 = _relax_moments(rho)
    Ae = ep * (m2 + 2.0 * tx * m1 / tau)
    Be = e * f0 + ep * (y0 * (m0 - m2 - 2.0 * tx * m1 / tau) + yd0 * (tau * (m1 - m2) + tx * (m0 - 2.0 * m1)))
    if rho >= RHO_EXP:
        return Ae, Be
    u = math.log(rho / RHO_TRAP) / math.log(RHO_EXP / RHO_TRAP)
    b = u * u * (3.0 - 2.0 * u)
    return (1.0 - b) * At + b * Ae, (1.0 - b) * Bt + b * Be


@njit
def _trial(tau, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so):
    """One tentative step of size tau from node n (nothing committed). Returns (x1, v1, a1).

    Packed arrays (few arguments keep the call cheap): nodes = (t, x, v, a); rp[i] = (kind, ka,
    1/Gamma(ka), no-memory, tau_x, tau_f, eps, g_i, y_n, uniform weights x4, f_n, contact_n); ri[i] = (engaged, start,
    merged index, sort slot, K); soe = (lambda, w, U, w exp(-2 lambda h)); mem = (m left, m right);
    wk = (A, B, breakpoint, f, y, m, free-end gap, p, yield function, yield breakpoint) of the step.
    rp[i, 13:15] = (f, in contact) at node n.

    Plastic slider (issue 11): rp[i, 16:22] = (f_y (inf: none), H, p_n, slipping at n, p' on the last
    step, length of the last step if the slider slipped through it, else 0). y is the
    viscoelastic part y_ve = x - g - p; with the locked trial f_tr = A (x - g - p_n) + B and
    fY = f_y + H p_n the slider slips by dp = max(0, f_tr - fY)/(A + H) (then f = fY + H dp), so each rod's
    force is monotone piecewise linear in x_{n+1} with breakpoints at f = 0 and at f = fY (slope A, then
    A H/(A + H)); ``so`` (2R) holds the sorted breakpoints (k < R: f = 0 of rod k; R + k: yield of rod k).
    """
    R = rp.shape[0]
    t = nodes[0]
    xn = nodes[1, n]
    vn = nodes[2, n]
    an = nodes[3, n]
    mR = mem[1]
    A = wk[0]
    B = wk[1]
    bp = wk[2]
    by = wk[9]
    tnew = t[n] + tau
    for i in range(R):
        if ri[i, 0] == 0:
            continue
        tx = rp[i, 4]
        ep = rp[i, 6]
        if rp[i, 0] == 2.0:
            # y_ve' = v - p' at the node (p' = 0 unless the slider slips; only the exponential branch uses it)
            A[i], B[i] = _zener1_step(tau, tx, rp[i, 5], ep, rp[i, 8], vn - rp[i, 20], rp[i, 13], rp[i, 14] != 0.0)
            bp[i] = _gref(rp, i) - B[i] / A[i]
            if rp[i, 16] < math.inf:
                by[i] = bp[i] + (rp[i, 16] + rp[i, 17] * rp[i, 18]) / A[i]
            continue
        H, c0 = _history(i, tnew, n, h, use_soe, t, rp, ri, soe, mem)
        if rp[i, 0] == 0.0:
            den = rp[i, 5] + c0
            A[i] = ep * (tx + c0) / den
            B[i] = H / den
        else:
            A[i] = ep * (1.0 + 2.0 * tx * c0 / tau)
            B[i] = ep * tx * (H - c0 * (2.0 * rp[i, 8] / tau + mR[i, n]))
        bp[i] = _gref(rp, i) - B[i] / A[i]
        if rp[i, 16] < math.inf:
            by[i] = bp[i] + (rp[i, 16] + rp[i, 17] * rp[i, 18]) / A[i]
    if stuck:
        x1 = xn
    else:
        cc = 0.25 * tau * tau
        r = xn + tau * vn + cc * (an - q_now)
        # x1 + cc sum_i f_i(x1) = r, each f_i monotone piecewise linear (slope A_i from bp_i; A_i H_i/(A_i + H_i)
        # from by_i with a slider): piecewise linear and increasing, solved exactly over the sorted breakpoints
        m = 0
        # insertion sort (stable) of rod i's f = 0 breakpoint (entry i) then its yield breakpoint (R + i), written
        # out here: a helper taking the arrays cost ~0.1 us a step in reference counting (issue 11 perf)
        for i in range(R):
            if ri[i, 0] == 0:
                continue
            for e in (i, R + i):
                if e >= R and not rp[i, 16] < math.inf:
                    break
                key = bp[i] if e < R else by[i]
                k = m
                while k > 0:
                    o = so[k - 1]
                    ko = bp[o] if o < R else by[o - R]
                    if not ko > key:
                        break
                    so[k] = o
                    k -= 1
                so[k] = e
                m += 1
        S = 0.0
        T = 0.0
        x1 = r
        done = False
        for k in range(m):
            e = so[k]
            if e < R:
                b = bp[e]
                d = A[e]
            else:
                e -= R
                b = by[e]
                d = -A[e] * A[e] / (A[e] + rp[e, 17])
            x1 = (r + cc * T) / (1.0 + cc * S)
            if x1 <= b:
                done = True
                break
            S += d
            T += d * b
        if not done:
            x1 = (r + cc * T) / (1.0 + cc * S)
    F = 0.0
    for i in range(R):
        if ri[i, 0] == 0:
            wk[3, i] = 0.0
            continue
        g = _gref(rp, i)
        y = x1 - g
        tr = A[i] * y + B[i]
        wk[6, i] = y - (bp[i] - g)
        wk[7, i] = rp[i, 18]
        if rp[i, 16] < math.inf:
            fY = rp[i, 16] + rp[i, 17] * rp[i, 18]
            wk[8, i] = tr - fY
            if tr > fY:
                dp = (tr - fY) / (A[i] + rp[i, 17])
                tr = fY + rp[i, 17] * dp
                y -= dp
                wk[7, i] = rp[i, 18] + dp
        if tr > 0.0:
            wk[3, i] = tr
        else:
            wk[3, i] = 0.0
            y = bp[i] - g
        wk[4, i] = y
        if rp[i, 0] == 2.0:
            wk[5, i] = 0.0
        elif rp[i, 0] == 0.0:
            wk[5, i] = rp[i, 6] * y - wk[3, i]
        else:
            wk[5, i] = 2.0 * (y - rp[i, 8]) / tau - mR[i, n]
        F += wk[3, i]
    if stuck:
        return x1, 0.0, 0.0
    a1 = -(F + q_now)
    v1 = vn + 0.5 * tau * (an + a1)
    # Only a Kelvin-Voigt rod in contact at node n (rp[i, 14]) is in contact over the step. A rod separated
    # at node n that the trial puts in contact is at its re-contact instant (the event search cuts the step
    # there, and whether A y + B lands at +1e-17 or -1e-17 is rounding): its values at the step's end are
    # left limits (f ~ 0, the separated y'), the jump to eps (y + tau_x v) is applied at the node after the
    # step. Giving it y' = v and the jumped force here would push the whole step with the post-jump force
    # (v off by tau f / 2, erratic in dt) and make the re-contact event function jump.
    smooth = False
    for i in range(R):
        # an alpha = 1 Kelvin-Voigt rod in contact over the step (at node n, rp[i, 14], and pushing at its end)
        # whose slider, if any, did not slip (tested inline: a helper taking the arrays cost ~40 ns a call)
        if (ri[i, 0] != 0 and rp[i, 0] == 1.0 and rp[i, 3] != 0.0 and rp[i, 14] != 0.0 and wk[3, i] > 0.0
                and wk[7, i] == rp[i, 18]):
            smooth = True
    if smooth:
        # alpha = 1 Kelvin-Voigt rods in contact (their slider, if any, locked): f = eps (y + tau_x v1) from the
        # smooth v1 rather than A y + B (A ~ 2 eps tau_x / tau makes that lose ~1e-11 to cancellation); a1 and
        # v1 follow, so the acceleration carried to the next step is the one of the stored forces
        F = 0.0
        for i in range(R):
            if (ri[i, 0] != 0 and rp[i, 0] == 1.0 and rp[i, 3] != 0.0 and rp[i, 14] != 0.0 and wk[3, i] > 0.0
                    and wk[7, i] == rp[i, 18]):
                F += max(rp[i, 6] * (wk[4, i] + rp[i, 4] * v1), 0.0)
            else:
                F += wk[3, i]
        a1 = -(F + q_now)
        v1 = vn + 0.5 * tau * (an + a1)
    for i in range(R):
        if ri[i, 0] != 0 and rp[i, 0] == 1.0 and rp[i, 14] != 0.0 and wk[3, i] > 0.0 and wk[7, i] == rp[i, 18]:
            # a Kelvin-Voigt rod in contact (since node n at least): y' = v. The trapezoidal derivative
            # 2 (y1 - y_n)/tau - y'_n equals
            # v1 algebraically, but its parasitic root -1 would carry the rounding of the difference on
            # undamped (a +-1e-9 force ringing that spoils slow separation crossings): keep v1 itself
            wk[5, i] = v1
            if rp[i, 3] != 0.0:
                # alpha = 1: f = eps (y + tau_x v1) from the smooth v1, not A y + B (A ~ 2 eps tau_x / tau makes
                # that difference lose ~1e-11 to cancellation); the free-end gap f / A follows it
                fs = max(rp[i, 6] * (wk[4, i] + rp[i, 4] * v1), 0.0)
                wk[3, i] = fs
                wk[6, i] = fs / A[i]
    return x1, v1, a1


@njit
def _kv_grade_start(i, tc, h, t_end, alpha, kv_t, ag_on, ag_tc, ag_k, ag_M, ag_r, ag_T):
    """Start the graded mesh t_k = tc + T (k/M)^r, r = 2/(2 - alpha), after a contact of a fractional
    Kelvin-Voigt rod (force ~ (t - tc)^(1 - alpha)): its first step is O(h^r), so the trapezoidal
    mechanics' local error O(step^(2 - alpha)) is O(h^2); M = ceil(r T / h) keeps every step <= h."""
    T = min(kv_t, t_end - tc)
    if kv_t <= 0.0 or T <= h:
        return
    r = 2.0 / (2.0 - alpha)
    ag_on[i] = True
    ag_tc[i] = tc
    ag_k[i] = 0
    ag_M[i] = int(math.ceil(r * T / h))
    ag_r[i] = r
    ag_T[i] = T


@njit
def _kv_cap(i, f, y, yd, eps, tau_x, rp):
    """An alpha = 1 Kelvin-Voigt rod's force jump at a contact or re-contact, f = eps (y + tau_x y'), against
    its slider: above f_y + H p the slider slips from that node on, so the force is capped there and
    y_ve' = (f/eps - y)/tau_x. Returns (f, y_ve', slips)."""
    if rp[i, 16] < math.inf:
        fY = rp[i, 16] + rp[i, 17] * rp[i, 18]
        if f > fY:
            return fY, (fY / eps - y) / tau_x, True
    return f, yd, False


@njit
def _gref(rp, i):
    """The reference position of rod i's viscoelastic part: its gap, plus its plastic set with a slider."""
    if rp[i, 16] < math.inf:
        return rp[i, 7] + rp[i, 18]
    return rp[i, 7]


@njit
def _psi(ctype, s, dx, v1, ogap, fyl, d2, pd1, h1, tau, h):
    """Event functions, normalised so that the event has happened when psi > 0.

    Scalars only, read by the caller for the candidate's rod: dx = x1 - gap (contact), ogap = the free-end
    gap wk[6] (separation / re-contact), fyl = the yield function wk[8], d2 = p_{n+1} - p_n, pd1 = p' on the
    last step and h1 its length (yield-end). With the arrays as arguments numba did not inline this function
    and each of its ~5 calls a step paid the call and the arrays' reference counting (pt2 1.55x slower on
    models without sliders after issue 11).

    The slider's end of slip (yield-end) is p' = 0: p' at the step's end is taken from the quadratic through
    p_{n-1}, p_n and the trial's p_{n+1} (second order, so the event time is); in the first step after the
    onset, where p' jumped, the locked trial falling back below the yield force (f_y + H p_n) instead.
    In a step shorter than 1e-6 dt the quadratic's p' is rounding noise and the locked trial decides; in one
    shorter than 1e-12 dt both are, and the slider keeps slipping through it.
    """
    if ctype == _C_CONTACT:
        return dx
    if ctype == _C_SEPARATION:
        return -ogap
    if ctype == _C_RECONTACT:
        return ogap
    if ctype == _C_YIELD:
        return fyl
    if ctype == _C_YIELD_END:
        if h1 <= 0.0 or tau < 1e-6 * h:
            if tau < 1e-12 * h:
                return -1.0
            return -fyl
        d1 = pd1 * h1
        return -(d2 * (2.0 * tau + h1) / (tau * (h1 + tau)) - d1 * tau / (h1 * (h1 + tau)))
    if ctype == _C_STOP0:
        return -s * v1 / tau
    return -s * v1


@njit
def run_pt2(h, t_end, alpha, tau_x, tau_f, eps, gap, engage_time, kind, ka, rga, nomem, trel,
            mu, friction_mode, use_soe, n_direct, grade_theta, grade_ratio, kv_t,
            lam, wts, Ks, nodes, f, fl, q, phase, ev_t, ev_kind, ev_rod, fy, hard, pl):
    """Integrate from t = 0 to t_end or the end of the impact on an event-fitted grid.

    ``nodes`` (4, cap) receives t, x, v, a; q, phase and f (rods, cap) too, up to the returned last
    index; ``fl`` (rods, cap) the left limits of the forces at the nodes (they differ from f where a
    Kelvin-Voigt force jumps, at a contact or re-contact). q[n] is the friction acting on [t_n, t_{n+1}].
    ``fy``, ``hard`` (rods): each rod's slider (f_y = inf: none); ``pl`` (rods, cap) receives the plastic sets.
    Returns (last index, number of events, status).
    """
    R = alpha.size
    cap = nodes.shape[1]
    Kmax = lam.shape[1]
    t = nodes[0]
    x = nodes[1]
    v = nodes[2]
    a = nodes[3]
    mem = np.zeros((2, R, cap))
    mL = mem[0]
    mR = mem[1]
    soe = np.zeros((4, R, Kmax))
    for i in range(R):  # element loops: a whole-array assignment makes numba compile its shape-error path
        for k in range(Kmax):
            soe[0, i, k] = lam[i, k]
            soe[1, i, k] = wts[i, k]
    U = soe[2]
    uni_ew2 = soe[3]
    rp = np.zeros((R, 22))
    ri = np.zeros((R, 5), dtype=np.int64)
    wk = np.zeros((10, R))
    so = np.zeros(2 * R, dtype=np.int64)
    has_sl = np.zeros(R, dtype=np.bool_)
    for i in range(R):
        rp[i, 0] = kind[i]
        rp[i, 1] = ka[i]
        rp[i, 2] = rga[i]
        rp[i, 3] = 1.0 if nomem[i] else 0.0
        rp[i, 4] = tau_x[i]
        rp[i, 5] = tau_f[i]
        rp[i, 6] = eps[i]
        rp[i, 16] = fy[i]
        rp[i, 17] = hard[i]
        has_sl[i] = fy[i] < math.inf
        wk[9, i] = math.inf
        ri[i, 4] = Ks[i]
    uni_E = np.zeros((R, Kmax))
    uni_P0 = np.zeros((R, Kmax))
    uni_P1 = np.zeros((R, Kmax))
    for i in range(R):
        if nomem[i]:
            continue
        wl, wr = pt_weights(ka[i], rga[i], 2.0 * h, h)
        rp[i, 9] = wl
        rp[i, 10] = wr
        wl, wr = pt_weights(ka[i], rga[i], h, 0.0)
        rp[i, 11] = wl
        rp[i, 12] = wr
        for l in range(Ks[i]):
            z = lam[i, l] * h
            p0, p1 = phi_coeffs(z)
            uni_E[i, l] = math.exp(-z)
            uni_P0[i, l] = h * p0
            uni_P1[i, l] = h * p1
            uni_ew2[i, l] = wts[i, l] * math.exp(-2.0 * z)

    engaged = ri[:, 0]
    contact = np.zeros(R, dtype=np.bool_)
    start = ri[:, 1]
    pidx = ri[:, 2]
    gref = rp[:, 7]
    ycur = rp[:, 8]
    gapn = np.zeros(R)          # event function value (gap of the free rod end) at the current node
    gr_on = np.zeros(R, dtype=np.bool_)
    ag_on = np.zeros(R, dtype=np.bool_)     # algebraic grading after a fractional Kelvin-Voigt contact
    ag_tc = np.zeros(R)
    ag_k = np.zeros(R, dtype=np.int64)
    ag_M = np.zeros(R, dtype=np.int64)
    ag_r = np.zeros(R)
    ag_T = np.zeros(R)
    kv_frac = np.zeros(R, dtype=np.bool_)
    for i in range(R):
        kv_frac[i] = kind[i] == KIND_KV and not nomem[i]
    gr_step = np.zeros(R)
    gr_next = np.zeros(R)
    o_f = wk[3]
    o_y = wk[4]
    o_m = wk[5]
    o_gap = wk[6]
    c_type = np.zeros(3 * R + 1, dtype=np.int64)
    c_rod = np.zeros(3 * R + 1, dtype=np.int64)
    c_psi0 = np.zeros(3 * R + 1)
    c_hit = np.zeros(3 * R + 1, dtype=np.bool_)

    nev = 0
    s = 1.0                                   # direction of motion
    activated = friction_mode == FR_ALWAYS
    approach_ended = False
    ever_contact = False
    stuck = False
    status = ST_T_END
    tol_t = 1e-12 * h

    n = 0
    t[0] = 0.0
    x[0] = 0.0
    v[0] = 1.0
    q_now = mu * s if activated else 0.0
    for i in range(R):
        f[i, 0] = 0.0
        fl[i, 0] = 0.0
        if (not math.isnan(gap[i]) and gap[i] <= 0.0) or (not math.isnan(engage_time[i]) and engage_time[i] <= 0.0):
            engaged[i] = 1
            contact[i] = True
            ever_contact = True
            gref[i] = 0.0
            if kind[i] == KIND_KV:
                mR[i, 0] = v[0]
                if nomem[i] and kind[i] == KIND_KV:
                    f[i, 0] = eps[i] * tau_x[i] * v[0]
            nev = _record(ev_t, ev_kind, ev_rod, nev, 0.0, EV_CONTACT, i)
            if has_sl[i] and nomem[i] and kind[i] == KIND_KV:
                f[i, 0], mR[i, 0], slips = _kv_cap(i, f[i, 0], 0.0, mR[i, 0], eps[i], tau_x[i], rp)
                if slips:
                    rp[i, 19] = 1.0
                    nev = _record(ev_t, ev_kind, ev_rod, nev, 0.0, EV_YIELD, i)
            if kv_frac[i]:
                _kv_grade_start(i, 0.0, h, t_end, alpha[i], kv_t, ag_on, ag_tc, ag_k, ag_M, ag_r, ag_T)
            if trel[i] >= 0.0 and grade_theta * trel[i] < h:
                gr_on[i] = True
                gr_step[i] = max(grade_theta * trel[i], GRADE_FLOOR * h)
                gr_next[i] = gr_step[i]
                if kind[i] == KIND_ZENER and grade_theta * trel[i] < GRADE_FLOOR * h:
                    rp[i, 15] = 1.0      # the step from node 0 starts unresolved (see _history)
    F0 = 0.0
    for i in range(R):
        F0 += f[i, 0]
        rp[i, 13] = f[i, 0]
        rp[i, 14] = 1.0 if contact[i] else 0.0
    q[0] = q_now
    a[0] = -(F0 + q_now)
    phase[0] = PH_APPROACH if ever_contact else PH_FREE

    while True:
        if t[n] >= t_end - tol_t:
            status = ST_T_END
            break
        if n + 2 >= cap:
            status = ST_NODE_OVERFLOW
            break
        k = math.floor(t[n] / h + 1e-9) + 1
        target = k * h
        if target - t[n] < 1e-9 * h:
            target = (k + 1) * h
        target = min(target, t_end)
        for i in range(R):
            if not engaged[i] and not math.isnan(engage_time[i]) and engage_time[i] > t[n] + tol_t:
                target = min(target, engage_time[i])
            if gr_on[i] and gr_next[i] > t[n] + tol_t and gr_next[i] < target:
                target = gr_next[i]
            if ag_on[i]:
                tg = ag_tc[i] + ag_T[i] * ((ag_k[i] + 1.0) / ag_M[i]) ** ag_r[i]
                if tg > t[n] + tol_t and tg < target:
                    target = tg
        tau = target - t[n]
        x1, v1, a1 = _trial(tau, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so)
        # -- event candidates in this step ------------------------------------------------------
        nc = 0
        for i in range(R):
            if not engaged[i]:
                if not math.isnan(gap[i]):
                    c_type[nc] = _C_CONTACT
                    c_rod[nc] = i
                    c_psi0[nc] = x[n] - gap[i]
                    nc += 1
            elif contact[i]:
                if has_sl[i]:
                    # the slider's events come before a separation at the same instant (it must lock first)
                    c_rod[nc] = i
                    if rp[i, 19] == 0.0:
                        c_type[nc] = _C_YIELD
                        c_psi0[nc] = min(rp[i, 13] - (rp[i, 16] + rp[i, 17] * rp[i, 18]), 0.0)
                    else:
                        c_type[nc] = _C_YIELD_END
                        c_psi0[nc] = -1.0   # f = fY at a slipping node: a sign marker (located by bisection)
                    nc += 1
                c_type[nc] = _C_SEPARATION
                c_rod[nc] = i
                c_psi0[nc] = -gapn[i]
                nc += 1
            else:
                c_type[nc] = _C_RECONTACT
                c_rod[nc] = i
                c_psi0[nc] = gapn[i]
                nc += 1
        if not stuck and v[n] != 0.0:
            c_type[nc] = _C_STOP
            c_rod[nc] = -1
            c_psi0[nc] = -s * v[n]
            nc += 1
        elif not stuck and -s * a[n] < 0.0:
            # the step starts at rest and slips along s: the block may stop again inside it (near the
            # stick threshold the rods relax within the first step); -s v / tau -> -s a_n < 0 as tau -> 0
            c_type[nc] = _C_STOP0
            c_rod[nc] = -1
            c_psi0[nc] = -s * a[n]
            nc += 1
        best = tau
        best_c = -1
        immediate = -1
        for c in range(nc):
            rc = max(c_rod[c], 0)   # a stop has no rod (-1); its psi reads none of the rod values
            p1 = _psi(c_type[c], s, x1 - gap[rc], v1, wk[6, rc], wk[8, rc], wk[7, rc] - rp[rc, 18], rp[rc, 20],
                      rp[rc, 21], tau, h)
            p0 = c_psi0[c]
            if p1 > 0.0 and p0 <= 0.0:
                if p0 == 0.0:
                    immediate = c
                    break
                # Illinois (modified regula falsi) on the step map psi(tau); keeps the event side
                lo = 0.0
                flo = p0
                hi = tau
                fhi = p1
                side = 0
                for _ in range(200):
                    if hi - lo <= 1e-13 * tau:
                        break
                    cpt = (lo * fhi - hi * flo) / (fhi - flo)
                    if c_type[c] == _C_YIELD_END or not (cpt > lo and cpt < hi):
                        cpt = 0.5 * (lo + hi)
                    xc, vc, ac = _trial(cpt, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so)
                    fc = _psi(c_type[c], s, xc - gap[rc], vc, wk[6, rc], wk[8, rc], wk[7, rc] - rp[rc, 18],
                              rp[rc, 20], rp[rc, 21], cpt, h)
                    if fc > 0.0:
                        hi = cpt
                        fhi = fc
                        if side == -1:
                            flo *= 0.5
                        side = -1
                    else:
                        lo = cpt
                        flo = fc
                        if side == 1:
                            fhi *= 0.5
                        side = 1
                if hi < best:
                    best = hi
                    best_c = c
        if immediate >= 0:
            # the event happens at node n itself (e.g. a rod engaged while the block moves away)
            c = immediate
            i = c_rod[c]
            if c_type[c] == _C_YIELD:
                # the rod is at its yield force at node n and loads further: it slips from here
                rp[i, 19] = 1.0
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n], EV_YIELD, i)
                continue
            if c_type[c] == _C_SEPARATION:
                contact[i] = False
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n], EV_SEPARATION, i)
            elif c_type[c] == _C_RECONTACT:
                contact[i] = True
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n], EV_RECONTACT, i)
            elif c_type[c] == _C_CONTACT:
                c_psi0[c] = -1.0
                # x_n == gap exactly: engage now, then redo the step
                engaged[i] = 1
                contact[i] = True
                ever_contact = True
                start[i] = n
                pidx[i] = n
                gref[i] = gap[i]
                ycur[i] = 0.0
                mL[i, n] = 0.0
                mR[i, n] = v[n] if kind[i] == KIND_KV else 0.0
                slips = False
                if nomem[i] and kind[i] == KIND_KV:
                    f[i, n] = eps[i] * tau_x[i] * v[n]
                    if has_sl[i]:
                        f[i, n], mR[i, n], slips = _kv_cap(i, f[i, n], 0.0, mR[i, n], eps[i], tau_x[i], rp)
                    a[n] -= f[i, n]
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n], EV_CONTACT, i)
                if slips:
                    rp[i, 19] = 1.0
                    nev = _record(ev_t, ev_kind, ev_rod, nev, t[n], EV_YIELD, i)
                if kv_frac[i]:
                    _kv_grade_start(i, t[n], h, t_end, alpha[i], kv_t, ag_on, ag_tc, ag_k, ag_M, ag_r, ag_T)
            gapn[i] = 0.0
            rp[i, 13] = f[i, n]
            rp[i, 14] = 1.0 if contact[i] else 0.0
            continue
        if best_c >= 0:
            tau = best
            target = t[n] + tau
            x1, v1, a1 = _trial(tau, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so)
        for c in range(nc):
            rc = max(c_rod[c], 0)   # a stop has no rod (-1); its psi reads none of the rod values
            c_hit[c] = (c == best_c) or (_psi(c_type[c], s, x1 - gap[rc], v1, wk[6, rc], wk[8, rc],
                                              wk[7, rc] - rp[rc, 18], rp[rc, 20], rp[rc, 21], tau, h) > 0.0
                                         and c_psi0[c] <= 0.0)
        # -- commit node n + 1 ----------------------------------------------------------------------
        n1 = n + 1
        t[n1] = target
        x[n1] = x1
        v[n1] = v1
        a[n1] = a1
        q[n1] = q_now
        for i in range(R):
            f[i, n1] = o_f[i]
            fl[i, n1] = o_f[i]
            if has_sl[i] and engaged[i]:
                if tau > 1e-9 * h:
                    dpi = wk[7, i] - rp[i, 18]
                    rp[i, 20] = dpi / tau
                    rp[i, 21] = tau if (rp[i, 19] != 0.0 and dpi > 0.0) else 0.0
                rp[i, 18] = wk[7, i]
            pl[i, n1] = rp[i, 18]
            if engaged[i]:
                mL[i, n1] = o_m[i]
                mR[i, n1] = o_m[i]
                ycur[i] = o_y[i]
                gapn[i] = o_gap[i]
        changed = False
        # -- events at the new node -------------------------------------------------------------------
        for i in range(R):
            hit = False
            if not engaged[i]:
                if not math.isnan(engage_time[i]):
                    hit = abs(t[n1] - engage_time[i]) <= tol_t or t[n1] > engage_time[i]
                    gref[i] = x[n1]
                else:
                    for c in range(nc):
                        if c_type[c] == _C_CONTACT and c_rod[c] == i and c_hit[c]:
                            hit = True
                    gref[i] = gap[i]
            if hit:
                engaged[i] = 1
                contact[i] = True
                ever_contact = True
                start[i] = n1
                pidx[i] = n1
                ycur[i] = 0.0
                gapn[i] = 0.0
                mL[i, n1] = 0.0
                mR[i, n1] = v[n1] if kind[i] == KIND_KV else 0.0
                f[i, n1] = 0.0
                slips = False
                if nomem[i] and kind[i] == KIND_KV:
                    # the jump f = eps tau_x y' with y = 0; a rod engaged (at its engage_time) while the block
                    # moves away pushes nothing: contact is unilateral, f = max(0, .), and it separates at once
                    f[i, n1] = max(eps[i] * tau_x[i] * v[n1], 0.0)
                    if has_sl[i]:
                        f[i, n1], mR[i, n1], slips = _kv_cap(i, f[i, n1], 0.0, mR[i, n1], eps[i], tau_x[i], rp)
                    changed = True
                for l in range(Kmax):
                    U[i, l] = 0.0
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_CONTACT, i)
                if slips:
                    rp[i, 19] = 1.0
                    nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_YIELD, i)
                if kv_frac[i]:
                    _kv_grade_start(i, t[n1], h, t_end, alpha[i], kv_t, ag_on, ag_tc, ag_k, ag_M, ag_r, ag_T)
                if trel[i] >= 0.0 and grade_theta * trel[i] < h:
                    gr_on[i] = True
                    gr_step[i] = max(grade_theta * trel[i], GRADE_FLOOR * h)
                    gr_next[i] = t[n1] + gr_step[i]
                    if kind[i] == KIND_ZENER and grade_theta * trel[i] < GRADE_FLOOR * h:
                        rp[i, 15] = n1 + 1.0     # the step from node n1 starts unresolved (see _history)
        stop_hit = False
        for c in range(nc):
            if not c_hit[c]:
                continue
            i = c_rod[c]
            if c_type[c] == _C_SEPARATION:
                contact[i] = False
                gapn[i] = 0.0
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_SEPARATION, i)
            elif c_type[c] == _C_RECONTACT:
                contact[i] = True
                gapn[i] = 0.0
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_RECONTACT, i)
                if kind[i] == KIND_KV:
                    mR[i, n1] = v[n1]        # y' jumps to the block velocity: right-hand value
                    if nomem[i]:
                        f[i, n1] = max(eps[i] * (ycur[i] + tau_x[i] * v[n1]), 0.0)  # the Kelvin-Voigt jump
                        changed = True
                        if has_sl[i]:
                            f[i, n1], mR[i, n1], slips = _kv_cap(i, f[i, n1], ycur[i], mR[i, n1], eps[i],
                                                                 tau_x[i], rp)
                            if slips:
                                rp[i, 19] = 1.0
                                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_YIELD, i)
                    elif kv_frac[i]:
                        _kv_grade_start(i, t[n1], h, t_end, alpha[i], kv_t, ag_on, ag_tc, ag_k, ag_M, ag_r, ag_T)
                if trel[i] >= 0.0 and grade_theta * trel[i] < h:
                    gr_on[i] = True
                    gr_step[i] = max(grade_theta * trel[i], GRADE_FLOOR * h)
                    gr_next[i] = t[n1] + gr_step[i]
                    if kind[i] == KIND_ZENER and grade_theta * trel[i] < GRADE_FLOOR * h:
                        rp[i, 15] = n1 + 1.0     # the step from node n1 starts unresolved (see _history)
            elif c_type[c] == _C_YIELD:
                rp[i, 19] = 1.0
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_YIELD, i)
            elif c_type[c] == _C_YIELD_END:
                rp[i, 19] = 0.0
                rp[i, 20] = 0.0
                rp[i, 21] = 0.0
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_YIELD_END, i)
            elif c_type[c] == _C_STOP or c_type[c] == _C_STOP0:
                stop_hit = True
        F = 0.0
        for i in range(R):
            F += f[i, n1]
        done = False
        if stop_hit:
            v[n1] = 0.0
            changed = True
            if not approach_ended and ever_contact and s > 0.0:
                approach_ended = True
                nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_APPROACH_END, -1)
                if friction_mode == FR_AFTER_APPROACH:
                    activated = True
            if activated and abs(F) <= mu:
                if ever_contact:
                    nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_CAPTURE, -1)
                    nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_IMPACT_END, -1)
                    status = ST_CAPTURE
                    done = True
                else:
                    stuck = True
                q_now = -F
            else:
                if F > 0.0:
                    s = -1.0
                elif F < 0.0:
                    s = 1.0
                else:
                    s = -s
                q_now = mu * s if activated else 0.0
            if activated:
                # friction switches on or flips: the acceleration jumps, and a stiff rod's force
                # follows within t_r; resolve that layer like a contact
                for i in range(R):
                    if engaged[i] and contact[i] and trel[i] >= 0.0 and grade_theta * trel[i] < h:
                        gr_on[i] = True
                        gr_step[i] = max(grade_theta * trel[i], GRADE_FLOOR * h)
                        gr_next[i] = t[n1] + gr_step[i]
        elif stuck and ever_contact:
            # a rod engaged while the block rests before any contact: it stays (|F| = 0 <= mu)
            nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_CAPTURE, -1)
            nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_IMPACT_END, -1)
            status = ST_CAPTURE
            done = True
        if stuck:
            q_now = -F
        if changed or stuck:
            q[n1] = q_now
            a[n1] = 0.0 if stuck else -(F + q_now)
        any_contact = False
        for i in range(R):
            any_contact = any_contact or contact[i]
        if done:
            phase[n1] = PH_CAPTURE
            n = n1
            break
        if approach_ended and ever_contact and not any_contact:
            nev = _record(ev_t, ev_kind, ev_rod, nev, t[n1], EV_IMPACT_END, -1)
            phase[n1] = PH_SEPARATED
            status = ST_SEPARATION
            n = n1
            break
        phase[n1] = phase_code(any_contact, approach_ended)
        for i in range(R):
            rp[i, 13] = f[i, n1]
            rp[i, 14] = 1.0 if contact[i] else 0.0
        # -- fast memory: fold intervals older than h into the exponential modes -----------------------
        if use_soe:
            for i in range(R):
                if not engaged[i] or nomem[i] or n1 - start[i] < n_direct:
                    continue
                while pidx[i] + 1 <= n1 and t[n1] - t[pidx[i] + 1] >= h * (1.0 - 1e-9):
                    p = pidx[i]
                    dtp = t[p + 1] - t[p]
                    g0 = mR[i, p]
                    g1 = mL[i, p + 1]
                    if abs(dtp - h) <= 1e-10 * h:
                        for l in range(Ks[i]):
                            U[i, l] = uni_E[i, l] * U[i, l] + uni_P0[i, l] * g0 + uni_P1[i, l] * g1
                    else:
                        for l in range(Ks[i]):
                            z = lam[i, l] * dtp
                            p0, p1 = phi_coeffs(z)
                            U[i, l] = math.exp(-z) * U[i, l] + dtp * (p0 * g0 + p1 * g1)
                    pidx[i] = p + 1
        # -- graded steps after a contact -----------------------------------------------------------
        for i in range(R):
            while ag_on[i] and ag_tc[i] + ag_T[i] * ((ag_k[i] + 1.0) / ag_M[i]) ** ag_r[i] <= t[n1] + tol_t:
                ag_k[i] += 1
                if ag_k[i] >= ag_M[i]:
                    ag_on[i] = False
            if gr_on[i] and t[n1] >= gr_next[i] - tol_t:
                gr_step[i] *= grade_ratio
                if gr_step[i] >= h:
                    gr_on[i] = False
                    rp[i, 15] = 0.0
                else:
                    gr_next[i] = t[n1] + gr_step[i]
        n = n1
    if nev > ev_t.size:
        status = ST_EVENT_OVERFLOW
    return n, min(nev, ev_t.size), status
