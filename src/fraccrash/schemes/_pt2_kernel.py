"""The compiled stepping loop of scheme ``pt2`` (see :mod:`fraccrash.schemes.pt2` for the numerics).

Runs as plain Python under ``NUMBA_DISABLE_JIT=1`` (same numbers, tested).

The kernel's state is named: the Python wrapper allocates a few arrays (settings ``cfg``, rod parameters
and state ``rp`` / ``ri``, memory modes ``soe``, memory variables ``mem``, the grid ``nodes``, rod
outputs ``rout``, event candidates, the tentative step ``wk``) whose rows or columns are the module
constants below (``RP_EPS``, ``ND_T``, ...). Every function here is compiled without numba's reference
counting (``refcount=False``, see ``fraccrash._jit.HAVE_NO_REFCOUNT``): they only read and write arrays the
wrapper owns, and the atomic count updates for every array argument and view were about a quarter of a
run's time. ``run_pt2`` keeps the per-step work (what every step does) in its own body and
calls helpers for what happens at events: a rod's contact (``_engage``), re-contact (``_recontact``),
the graded steps after them (``_grade_layer``, ``_kv_grade_start``), the event search (``_illinois``),
an event at the step's start (``_event_at_node``), the located events (``_apply_hits``) and a stop of the
block (``_stop``). Helpers only called from compiled code are built without Python entry points
(``njit(helper=True)``), which cut the first run's compilation from 10.7 s to 8.6 s CPU; see
``SIGNATURES`` at the end for how the first run compiles on two cores.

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
from ..fractional.soe import decay, phi_coeffs


ST_NODE_OVERFLOW = 4

KIND_ZENER = 0
KIND_KV = 1
KIND_ZENER1 = 2

GRADE_FLOOR = 1e-9
EVENT_AT_NODE = 1e-12
"""An event located within this fraction of dt after a node is applied at the node (no step that short)."""
RHO_TRAP = 1e3
BE_MAX = 1e-3
KV_GRADE_T = 0.01
"""Length of the algebraically graded mesh t_k = t_c + T (k/M)^r after a fractional Kelvin-Voigt contact."""
NOISE_FLOOR = 2.2e-10
"""Rounding (2.2e-16) over the force error allowed (1e-6), relative: sets an unresolved layer's first step."""
BE_MAX_ADAPTIVE = 1e-6
"""Error-controlled runs: an unresolved layer's L-stable steps end when its graded step passes this times dt.
Their first-order error does not fall with the tolerance; ended at BE_MAX dt (as with fixed steps) a slider
slipping through the layer was 0.05 / 0.24 / 0.81 times the tolerance off at rtol 1e-7 / 1e-8 / 1e-9
(rising), at 1e-6 dt 0.00-0.01; over 450 randomized models the largest ratio stays 2.53 (seed 334 at 1e-9:
0.42 -> 0.08), and 200 harsher ones keep every invariant."""
RHO_EXP = 1e4
"""The finest graded step, relative to dt: a layer thinner than this is integrated inside one step."""

# -- the kernel's named state: column / row indices of its packed arrays (compile-time constants) ---------
# cfg: the run's settings (float64), filled by the Python wrapper
CF_H = 0            # nominal step dt
CF_T_END = 1
CF_MU = 2           # friction coefficient
CF_FRICTION = 3     # friction mode (FR_*)
CF_USE_SOE = 4      # 1: sum-of-exponentials memory, 0: direct sums
CF_N_DIRECT = 5     # nodes of a rod's history summed directly before it is compressed
CF_THETA = 6        # first graded step after a contact, relative to t_r
CF_RATIO = 7        # ratio of the graded steps
CF_KV_T = 8         # length of the algebraic grading after a fractional Kelvin-Voigt contact (0: none)
CF_RTOL = 9         # error-controlled stepping: relative and absolute tolerance (both 0: fixed steps)
CF_ATOL = 10
CF_WIN = 11         # history younger than this is summed directly, older is folded into the SOE modes (fixed: h)
N_CF = 12
# sp[:]: what an error-controlled run did (filled by the kernel)
SP_REJECTED = 0     # rejected steps
SP_ERR_X = 1        # sum of the accepted steps' local error estimates in x
N_SP = 2
# rp[i, :]: rod i's float parameters (filled by the wrapper) and state (the kernel's)
RP_KIND = 0         # KIND_*
RP_KA = 1           # order of the integral carried: alpha (Zener) or 1 - alpha (Kelvin-Voigt)
RP_RGA = 2          # 1 / Gamma(ka)
RP_NOMEM = 3        # 1: no memory (alpha = 1 Zener, alpha = 1 Kelvin-Voigt)
RP_TAU_X = 4
RP_TAU_F = 5
RP_EPS = 6
RP_GREF = 7         # reference position of the rod's end (its gap, or x where it engaged at a time)
RP_Y = 8            # viscoelastic compression y at node n
RP_W2L = 9          # product-trapezoidal weights of the uniform interval [t - 2h, t - h] (left, right) ...
RP_W2R = 10
RP_W1L = 11         # ... and of [t - h, t]
RP_W1R = 12
RP_F = 13           # force at node n (as _trial reads it)
RP_CONTACT = 14     # 1: in contact at node n (as _trial reads it)
RP_UNRESOLVED = 15  # n + 1 for the first step after a contact no graded step resolves (see _history), else 0
RP_FY = 16          # slider yield force f_y (inf: no slider)
RP_HARD = 17        # slider hardening H
RP_P = 18           # plastic set p_n
RP_SLIPPING = 19    # 1: the slider slips at node n
RP_PDOT = 20        # p' over the last step
RP_SLIP_STEP = 21   # length of the last step if the slider slipped through it, else 0
RP_GAP = 22         # gap (NaN: engaged at a time)
RP_ENGAGE = 23      # engage_time (NaN: engaged by its gap)
RP_TREL = 24        # relaxation time t_r = tau_f^(1/alpha) for the graded layer (< 0: no grading)
RP_ALPHA = 25
RP_GAPN = 26        # free-end gap (the separation / re-contact event function) at node n
RP_GR_STEP = 27     # current graded step after a contact / friction switch
RP_GR_NEXT = 28     # the next graded node (error-controlled steps: the layer's start)
RP_AG_TC = 29       # algebraic grading t_c + T (k/M)^r of a fractional Kelvin-Voigt rod: t_c, r, T
RP_AG_R = 30
RP_AG_T = 31
RP_HU = 32          # the uniform step the weights RP_W2L..RP_W1R and SOE_EW2..SOE_P1 are for (fixed steps: h)
RP_GR_RATIO = 33    # ratio of the current layer's graded steps (see _grade_layer)
RP_PDOT_NODE = 34   # p' at node n, second order (an alpha = 1 Zener step starts from y_ve' = v - p')
N_RP = 35
# ri[i, :]: rod i's integer state
RI_ENGAGED = 0
RI_START = 1        # node of the rod's first contact (its memory starts there)
RI_PIDX = 2         # first node of the history still summed directly (older is in the SOE modes)
RI_CONTACT = 3      # 1: in contact now
RI_K = 4            # number of SOE modes
RI_GR_ON = 5        # 1: geometric grading active
RI_AG_ON = 6        # 1: algebraic grading active
RI_AG_K = 7         # its node counter k and node count M
RI_AG_M = 8
RI_HAS_SL = 9       # 1: the rod has a slider
RI_KV_FRAC = 10     # 1: fractional Kelvin-Voigt rod (alpha < 1, tau_f = 0)
RI_K_UNI = 11       # modes 0 .. RI_K_UNI - 1 hold every SOE_EW2 != 0 (the uniform path sums only those, _history)
RI_K_E = 12         # modes 0 .. RI_K_E - 1 hold every SOE_E != 0 (the uniform fold updates only those, run_pt2)
RI_LAZY = 13        # p + 1: modes RI_K_E .. are left at their fold over [t_p, t_p+1] (0: none is, see _materialize)
N_RI = 14
# wk[:, i]: rod i's values in the tentative step (_trial)
WK_A = 0            # f = A y + B over the step
WK_B = 1
WK_BP = 2           # x at which f = 0
WK_F = 3            # force, viscoelastic compression, memory variable m at the step's end
WK_Y = 4
WK_M = 5
WK_OGAP = 6         # free-end gap at the step's end
WK_P = 7            # plastic set at the step's end
WK_YLD = 8          # yield function f_trial - (f_y + H p_n)
WK_BY = 9           # x at which the slider starts to slip
N_WK = 10
# soe[:, i, l]: rod i's sum-of-exponentials mode l
SOE_LAM = 0         # rate and weight of the mode (filled by the wrapper)
SOE_W = 1
SOE_U = 2           # the mode's state (the compressed history)
SOE_EW2 = 3         # w exp(-2 lambda h), E = exp(-lambda h), h P0, h P1: its update over a nominal step
SOE_E = 4
SOE_P0 = 5
SOE_P1 = 6
N_SOE = 7
# soe[N_SOE + N_LV j + LV_*, i, :] (error-controlled runs only): the exact update of rod i's modes over the step
# of the ladder's level j, h 2^(-j / LV_PER_OCTAVE) (see _level); LV_P0 of mode 0 is 0 until it is filled
LV_E = 0            # exp(-lambda L)
LV_P0 = 1           # L phi0(lambda L), L phi1(lambda L)
LV_P1 = 2
N_LV = 3
LV_PER_OCTAVE = 8
N_LEVELS = 256
"""Levels of the step ladder (down to h 2^-32): error-controlled steps are levels, so each step's exact SOE
update is computed once per run and level instead of once per step (issue 14)."""
LEVEL_FACTORS = np.array([2.0 ** (-j / LV_PER_OCTAVE) for j in range(N_LEVELS)])
"""2^(-j / LV_PER_OCTAVE), j < N_LEVELS (a constant of the compiled code)."""
# mem[:, i, n]: the memory variable m of rod i at node n, left and right of the node
MEM_L = 0
MEM_R = 1
# nodes[:, n]: the grid and the block's state
ND_T = 0
ND_X = 1
ND_V = 2
ND_A = 3
ND_Q = 4            # friction acting on [t_n, t_{n+1}]
N_ND = 5
# rout[:, i, n]: rod outputs
RO_F = 0            # force (right of the node)
RO_FL = 1           # force, left limit at the node
RO_P = 2            # plastic set
N_RO = 3
# cand[:, c]: event candidates of a step (cpsi[c]: their event function at the step's start)
CA_TYPE = 0         # _C_*
CA_ROD = 1          # rod, -1 for a stop
CA_HIT = 2          # 1: happened in the step taken
N_CA = 3

# event candidate types inside a step
_C_CONTACT = 0
_C_SEPARATION = 1
_C_RECONTACT = 2
_C_STOP = 3
_C_STOP0 = 4     # a stop in a step that starts at v = 0 (slip from rest): psi = -s v / tau
_C_YIELD = 5     # a locked slider starts to slip: psi = f_trial - (f_y + H p)
_C_YIELD_END = 6  # a slipping slider locks (the rod unloads): psi = -p' at the step's end (see _psi)


@njit(inline="always", refcount=False)
def _level_len(j, h):
    """The step of level j of the ladder: h 2^(-j / LV_PER_OCTAVE) (always computed this way, so equal bits)."""
    return h * LEVEL_FACTORS[j]


@njit(inline="always", refcount=False)
def _level(L, h):
    """The level j whose step is L (to 1e-10 relative: t_{n+1} - t_n rounds a level step), else -1."""
    if not L > 0.0:
        return -1
    j = int(math.floor(LV_PER_OCTAVE * math.log2(h / L) + 0.5))
    if j < 0 or j >= N_LEVELS or abs(_level_len(j, h) - L) > 1e-10 * L:
        return -1
    return j


LEVEL_LATER = -2
"""_history's level arguments when they are to be looked up there, off its uniform path (error-controlled runs)."""


@njit(inline="always", refcount=False)
def _level_below(tau, h):
    """The largest ladder step <= tau (tau itself below the ladder's last level)."""
    j = int(math.ceil(LV_PER_OCTAVE * math.log2(h / tau) - 1e-9))
    if j < 0:
        return h
    if j >= N_LEVELS:
        return tau
    return _level_len(j, h)


@njit(inline="always", refcount=False)
def _graded_start(tn, step, cfg):
    """RP_GR_NEXT of a layer that starts at tn with the graded step ``step``: its first node tn + step, or with
    error-controlled steps the layer's start tn (there the graded step caps the step, see run_pt2)."""
    if cfg[CF_RTOL] > 0.0 or cfg[CF_ATOL] > 0.0:
        return tn
    return tn + step


@njit(helper=True, refcount=False)
def _level_row(i, j, h, ri, soe):
    """The first soe row of level j's update for rod i (LV_* added to it), filled on first use."""
    row = N_SOE + N_LV * j
    if soe[row + LV_P0, i, 0] == 0.0:
        L = _level_len(j, h)
        for l in range(ri[i, RI_K]):
            z = soe[SOE_LAM, i, l] * L
            p0, p1 = phi_coeffs(z)
            soe[row + LV_E, i, l] = decay(z)
            soe[row + LV_P0, i, l] = L * p0
            soe[row + LV_P1, i, l] = L * p1
    return row


@njit(helper=True, refcount=False)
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


@njit(inline="always", refcount=False)
def _l_stable_step(i, n, tau, h, rp):
    """Is the step of length tau from node n one where rod i's m is constant (its new value) over the step?
    The first step of a (re-)contact layer no step resolves, and the layer's steps up to BE_MAX dt."""
    return rp[i, RP_UNRESOLVED] != 0.0 and (rp[i, RP_UNRESOLVED] == n + 1.0 or tau <= BE_MAX * h)


@njit(helper=True, refcount=False)
def _commit_l_stable(i, n, tau, h, m1, t, rp, mem):
    """Rod i's memory variable after an L-stable step (see _l_stable_step) from node n, m1 its new value.

    The step took m constant at m1, so the history does too (m's right value at node n): counted as linear
    from then on, the interval would inject tau (m1 - m_n) / 2 into I^alpha m at every such step. And m1 is,
    to second order, m at the step's midpoint, not at its end: m's right value at node n + 1, where the next
    step starts if it is a product-trapezoidal one, is extrapolated through the last two midpoints. Started
    from the midpoint value instead, the trapezoid's parasitic root near -1 carried the difference (about
    tau m' / 2, 1e-3 of a stiff rod's force) undamped through the whole contact, and it faked separations.
    The first step of a layer, or one after a product-trapezoidal step, has no midpoint value before it: m1
    is kept there."""
    mL = mem[MEM_L]
    mR = mem[MEM_R]
    mR[i, n] = m1
    if rp[i, RP_UNRESOLVED] != n + 1.0 and n >= 1 and _l_stable_step(i, n - 1, t[n] - t[n - 1], h, rp):
        tp = t[n] - t[n - 1]
        mR[i, n + 1] = m1 + (m1 - mL[i, n]) * tau / (tp + tau)


@njit(helper=True, refcount=False)
def _history(i, tnew, n, h, use_soe, t, rp, ri, soe, mem, ja, jb):
    """(H, c0): the known part of I^ka m at tnew and the weight of the new node, rod i. ``ja``, ``jb``: the
    ladder levels of the step and of the one before it (-1: none, or fixed steps; LEVEL_LATER: looked up here;
    see _level)."""
    if rp[i, RP_NOMEM] != 0.0:
        return 0.0, 1.0
    mL = mem[MEM_L]
    mR = mem[MEM_R]
    ka = rp[i, RP_KA]
    rga = rp[i, RP_RGA]
    tau = tnew - t[n]
    st = ri[i, RI_START]
    p = ri[i, RI_PIDX]
    K = ri[i, RI_K]
    hu = rp[i, RP_HU]
    tolh = 1e-10 * hu   # nominal steps k h - (k-1) h differ from h by rounding only
    if use_soe and p == n - 1 and p > st and abs(tau - hu) <= tolh and abs(t[n] - t[n - 1] - hu) <= tolh:
        ew2 = soe[SOE_EW2, i]
        U = soe[SOE_U, i]
        acc = 0.0
        # the modes past RI_K_UNI have ew2 = 0 exactly (decayed over two steps below the smallest double: a
        # quarter to a third of them with error-controlled steps, whose SOE reaches down to ADAPTIVE_WINDOW dt)
        for l in range(ri[i, RI_K_UNI]):
            acc += ew2[l] * U[l]
        acc += rp[i, RP_W2L] * mR[i, n - 1] + rp[i, RP_W2R] * mL[i, n] + rp[i, RP_W1L] * mR[i, n]
        return acc, rp[i, RP_W1R]
    acc = 0.0
    if use_soe and p > st:
        _materialize(i, mem, ri, soe)
        if ja == LEVEL_LATER:
            ja = _level(tau, h)
            jb = _level(t[n] - t[n - 1], h)
        if ja >= 0 and jb >= 0 and p == n - 1:
            # error-controlled: the modes (at t_p) decay over two ladder steps, from their cached updates
            ra = _level_row(i, ja, h, ri, soe) + LV_E
            rb = _level_row(i, jb, h, ri, soe) + LV_E
            for l in range(K):
                acc += soe[SOE_W, i, l] * soe[ra, i, l] * soe[rb, i, l] * soe[SOE_U, i, l]
        else:
            lag = tnew - t[p]
            for l in range(K):
                acc += soe[SOE_W, i, l] * decay(soe[SOE_LAM, i, l] * lag) * soe[SOE_U, i, l]
    for j in range(p, n):
        wl, wr = pt_weights(ka, rga, tnew - t[j], tnew - t[j + 1])
        acc += wl * mR[i, j] + wr * mL[i, j + 1]
    wl, wr = pt_weights(ka, rga, tau, 0.0)
    if _l_stable_step(i, n, tau, h, rp):
        # a step of a (re-)contact layer of a rod whose layer no step resolves: m constant (= its new value)
        # over the step, an L-stable start that does not excite the trapezoid's parasitic root (the commit
        # keeps the interval constant in the history too, see run_pt2)
        return acc, wl + wr
    acc += wl * mR[i, n]
    return acc, wr


@njit(inline="always", refcount=False)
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


@njit(helper=True, refcount=False)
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
    e = decay(rho)
    m0, m1, m2 = _relax_moments(rho)
    Ae = ep * (m2 + 2.0 * tx * m1 / tau)
    Be = e * f0 + ep * (y0 * (m0 - m2 - 2.0 * tx * m1 / tau) + yd0 * (tau * (m1 - m2) + tx * (m0 - 2.0 * m1)))
    if rho >= RHO_EXP:
        return Ae, Be
    u = math.log(rho / RHO_TRAP) / math.log(RHO_EXP / RHO_TRAP)
    b = u * u * (3.0 - 2.0 * u)
    return (1.0 - b) * At + b * Ae, (1.0 - b) * Bt + b * Be


@njit(inline="always", refcount=False)
def _kv_pushing(engaged, kind, contact_n, f1, p1, pn):
    """A Kelvin-Voigt rod in contact over the whole step (at node n and pushing at its end) whose slider,
    if any, did not slip (scalars: a helper taking the arrays cost ~40 ns a call)."""
    return engaged != 0 and kind == KIND_KV and contact_n != 0.0 and f1 > 0.0 and p1 == pn


@njit(helper=True, refcount=False)
def _trial(tau, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so):
    """One tentative step of size tau from node n (nothing committed). Returns (x1, v1, a1).

    The arrays are the kernel's named state (layouts at the top of this module: ``nodes`` ND_*, ``rp`` RP_*,
    ``ri`` RI_*, ``soe`` SOE_*, ``mem`` MEM_*); the step's values go to ``wk`` (WK_*); each array is passed
    whole, as few arguments keep the call cheap.

    Plastic slider: with RP_FY < inf (RP_HARD, RP_P, RP_SLIPPING, RP_PDOT, RP_SLIP_STEP), y is the
    viscoelastic part y_ve = x - g - p; with the locked trial f_tr = A (x - g - p_n) + B and
    fY = f_y + H p_n the slider slips by dp = max(0, f_tr - fY)/(A + H) (then f = fY + H dp), so each rod's
    force is monotone piecewise linear in x_{n+1} with breakpoints at f = 0 and at f = fY (slope A, then
    A H/(A + H)); ``so`` (2R) holds the sorted breakpoints (k < R: f = 0 of rod k; R + k: yield of rod k).
    """
    R = rp.shape[0]
    t = nodes[ND_T]
    xn = nodes[ND_X, n]
    vn = nodes[ND_V, n]
    an = nodes[ND_A, n]
    mR = mem[MEM_R]
    A = wk[WK_A]
    B = wk[WK_B]
    bp = wk[WK_BP]
    by = wk[WK_BY]
    tnew = t[n] + tau
    # error-controlled: the ladder levels of this step and the last, looked up by _history off the uniform
    # path only (LEVEL_LATER); two log2 per trial were 6 % of an error-controlled run's samples
    ja = LEVEL_LATER if soe.shape[0] > N_SOE and n > 0 else -1
    jb = ja
    for i in range(R):
        if ri[i, RI_ENGAGED] == 0:
            continue
        tx = rp[i, RP_TAU_X]
        ep = rp[i, RP_EPS]
        if rp[i, RP_KIND] == KIND_ZENER1:
            # y_ve' = v - p' at the node (p' = 0 unless the slider slips; only the exponential branch uses it)
            A[i], B[i] = _zener1_step(tau, tx, rp[i, RP_TAU_F], ep, rp[i, RP_Y], vn - rp[i, RP_PDOT_NODE], rp[i, RP_F],
                                      rp[i, RP_CONTACT] != 0.0)
            bp[i] = _gref(rp, i) - B[i] / A[i]
            if rp[i, RP_FY] < math.inf:
                by[i] = bp[i] + (rp[i, RP_FY] + rp[i, RP_HARD] * rp[i, RP_P]) / A[i]
            continue
        H, c0 = _history(i, tnew, n, h, use_soe, t, rp, ri, soe, mem, ja, jb)
        if rp[i, RP_KIND] == KIND_ZENER:
            den = rp[i, RP_TAU_F] + c0
            A[i] = ep * (tx + c0) / den
            B[i] = H / den
        else:
            A[i] = ep * (1.0 + 2.0 * tx * c0 / tau)
            B[i] = ep * tx * (H - c0 * (2.0 * rp[i, RP_Y] / tau + mR[i, n]))
        bp[i] = _gref(rp, i) - B[i] / A[i]
        if rp[i, RP_FY] < math.inf:
            by[i] = bp[i] + (rp[i, RP_FY] + rp[i, RP_HARD] * rp[i, RP_P]) / A[i]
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
            if ri[i, RI_ENGAGED] == 0:
                continue
            for e in (i, R + i):
                if e >= R and not rp[i, RP_FY] < math.inf:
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
                d = -A[e] * A[e] / (A[e] + rp[e, RP_HARD])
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
        if ri[i, RI_ENGAGED] == 0:
            wk[WK_F, i] = 0.0
            continue
        g = _gref(rp, i)
        y = x1 - g
        tr = A[i] * y + B[i]
        wk[WK_OGAP, i] = y - (bp[i] - g)
        wk[WK_P, i] = rp[i, RP_P]
        if rp[i, RP_FY] < math.inf:
            fY = rp[i, RP_FY] + rp[i, RP_HARD] * rp[i, RP_P]
            wk[WK_YLD, i] = tr - fY
            if tr > fY:
                dp = (tr - fY) / (A[i] + rp[i, RP_HARD])
                tr = fY + rp[i, RP_HARD] * dp
                y -= dp
                wk[WK_P, i] = rp[i, RP_P] + dp
        if tr > 0.0:
            wk[WK_F, i] = tr
        else:
            wk[WK_F, i] = 0.0
            y = bp[i] - g
        wk[WK_Y, i] = y
        if rp[i, RP_KIND] == KIND_ZENER1:
            wk[WK_M, i] = 0.0
        elif rp[i, RP_KIND] == KIND_ZENER:
            wk[WK_M, i] = rp[i, RP_EPS] * y - wk[WK_F, i]
        else:
            wk[WK_M, i] = 2.0 * (y - rp[i, RP_Y]) / tau - mR[i, n]
        F += wk[WK_F, i]
    if stuck:
        return x1, 0.0, 0.0
    a1 = -(F + q_now)
    v1 = vn + 0.5 * tau * (an + a1)
    # Only a Kelvin-Voigt rod in contact at node n (rp[i, RP_CONTACT]) is in contact over the step. A rod separated
    # at node n that the trial puts in contact is at its re-contact instant (the event search cuts the step
    # there, and whether A y + B lands at +1e-17 or -1e-17 is rounding): its values at the step's end are
    # left limits (f ~ 0, the separated y'), the jump to eps (y + tau_x v) is applied at the node after the
    # step. Giving it y' = v and the jumped force here would push the whole step with the post-jump force
    # (v off by tau f / 2, erratic in dt) and make the re-contact event function jump.
    smooth = False
    for i in range(R):
        # an alpha = 1 Kelvin-Voigt rod in contact over the step whose slider, if any, did not slip
        if rp[i, RP_NOMEM] != 0.0 and _kv_pushing(ri[i, RI_ENGAGED], rp[i, RP_KIND], rp[i, RP_CONTACT], wk[WK_F, i],
                                                  wk[WK_P, i], rp[i, RP_P]):
            smooth = True
    if smooth:
        # alpha = 1 Kelvin-Voigt rods in contact (their slider, if any, locked): f = eps (y + tau_x v1) from the
        # smooth v1 rather than A y + B (A ~ 2 eps tau_x / tau makes that lose ~1e-11 to cancellation); a1 and
        # v1 follow, so the acceleration carried to the next step is the one of the stored forces
        F = 0.0
        for i in range(R):
            if rp[i, RP_NOMEM] != 0.0 and _kv_pushing(ri[i, RI_ENGAGED], rp[i, RP_KIND], rp[i, RP_CONTACT],
                                                      wk[WK_F, i], wk[WK_P, i], rp[i, RP_P]):
                F += max(rp[i, RP_EPS] * (wk[WK_Y, i] + rp[i, RP_TAU_X] * v1), 0.0)
            else:
                F += wk[WK_F, i]
        a1 = -(F + q_now)
        v1 = vn + 0.5 * tau * (an + a1)
    for i in range(R):
        if _kv_pushing(ri[i, RI_ENGAGED], rp[i, RP_KIND], rp[i, RP_CONTACT], wk[WK_F, i], wk[WK_P, i], rp[i, RP_P]):
            # a Kelvin-Voigt rod in contact (since node n at least): y' = v. The trapezoidal derivative
            # 2 (y1 - y_n)/tau - y'_n equals
            # v1 algebraically, but its parasitic root -1 would carry the rounding of the difference on
            # undamped (a +-1e-9 force ringing that spoils slow separation crossings): keep v1 itself
            wk[WK_M, i] = v1
            if rp[i, RP_NOMEM] != 0.0:
                # alpha = 1: f = eps (y + tau_x v1) from the smooth v1, not A y + B (A ~ 2 eps tau_x / tau makes
                # that difference lose ~1e-11 to cancellation); the free-end gap f / A follows it
                fs = max(rp[i, RP_EPS] * (wk[WK_Y, i] + rp[i, RP_TAU_X] * v1), 0.0)
                wk[WK_F, i] = fs
                wk[WK_OGAP, i] = fs / A[i]
    return x1, v1, a1


@njit(helper=True, refcount=False)
def _kv_grade_start(i, tc, h, t_end, kv_t, rp, ri):
    """Start the graded mesh t_k = tc + T (k/M)^r, r = 2/(2 - alpha), after a contact of a fractional
    Kelvin-Voigt rod (force ~ (t - tc)^(1 - alpha)): its first step is O(h^r), so the trapezoidal
    mechanics' local error O(step^(2 - alpha)) is O(h^2); M = ceil(r T / h) keeps every step <= h."""
    T = min(kv_t, t_end - tc)
    if kv_t <= 0.0 or T <= h:
        return
    r = 2.0 / (2.0 - rp[i, RP_ALPHA])
    ri[i, RI_AG_ON] = 1
    rp[i, RP_AG_TC] = tc
    ri[i, RI_AG_K] = 0
    ri[i, RI_AG_M] = int(math.ceil(r * T / h))
    rp[i, RP_AG_R] = r
    rp[i, RP_AG_T] = T


@njit(helper=True, refcount=False)
def _yield_in_layer(i, n, h, f, cfg, nodes, rp, ri):
    """Can rod i's slider reach its yield force f_y + H p inside the layer that starts at node n (its force
    f there)? Asked only where the layer would be graded from theta t_r and dt does not resolve it
    (theta t_r < h < t_r): there those steps do not shrink with h. The layer lasts about L = 3 t_r (the fine
    grading of _grade_layer: (1 - theta) / (ratio - 1) t_r); over it the compression grows by at most
    dy = 2 L (|v_n| + L (|a_n| + 2 mu)) (twice the estimate with the acceleration at n, or after a friction
    flip, held), and a Zener rod's force by at most its glassy modulus G(0) = eps max(1, tau_x / tau_f) times
    that (its relaxation modulus decreases from G(0)). An alpha = 1 Kelvin-Voigt rod (t_r = 1 / (eps tau_x),
    the damping of its contact layer) has no glassy modulus: its force eps (y + tau_x y') grows by at most
    eps (dy + tau_x dy / L) over the layer, i.e. G = eps (1 + tau_x / L). This ignores the recovery of an
    earlier unloading, which can raise the force after a re-contact or a friction switch. (A fractional
    Kelvin-Voigt rod has no t_r and no graded layer: never asked.)"""
    if ri[i, RI_HAS_SL] == 0:
        return False
    trel = rp[i, RP_TREL]
    if not (trel > h and cfg[CF_THETA] * trel < h):
        return False
    L = 3.0 * trel
    dy = 2.0 * L * (abs(nodes[ND_V, n]) + L * (abs(nodes[ND_A, n]) + 2.0 * cfg[CF_MU]))
    tf = rp[i, RP_TAU_F]
    g0 = rp[i, RP_EPS] * (max(1.0, rp[i, RP_TAU_X] / tf) if tf > 0.0 else 1.0 + rp[i, RP_TAU_X] / L)
    return f + g0 * dy >= rp[i, RP_FY] + rp[i, RP_HARD] * rp[i, RP_P]


@njit(helper=True, refcount=False)
def _grade_layer(i, n1, tn, h, cfg, unresolved, fine, rp, ri):
    """Start the geometric grading at node n1 (time tn) for a stiff rod i (theta t_r < h): steps from
    max(theta t_r, GRADE_FLOOR h), growing by the grading ratio to h (see _advance_grading). With
    ``unresolved`` (a contact or re-contact) a Zener rod whose layer no step resolves starts with an
    L-stable step (RP_UNRESOLVED, see _history). Such a layer that starts loaded (y != 0: a re-contact or a
    friction switch) starts no finer than NOISE_FLOOR allows (below).

    ``fine`` (a slider rod that may yield in the layer, see _yield_in_layer; then h < t_r): the steps scale
    with h instead, from theta h with ratio 1 + (ratio - 1) h / t_r, over the same ~3 t_r. A yield inside
    the layer turns the layer's error into a plastic set that stays, so it must fall with h: with the
    t_r-scaled steps it does not (measured on bench_slider's model, docs/permanent-crush.md)."""
    theta = cfg[CF_THETA]
    trel = rp[i, RP_TREL]
    if fine:
        ri[i, RI_GR_ON] = 1
        rp[i, RP_GR_STEP] = theta * h
        rp[i, RP_GR_RATIO] = 1.0 + (cfg[CF_RATIO] - 1.0) * h / trel
        rp[i, RP_GR_NEXT] = _graded_start(tn, rp[i, RP_GR_STEP], cfg)
        return
    if not (trel >= 0.0 and theta * trel < h):
        return
    ri[i, RI_GR_ON] = 1
    no_step_resolves = theta * trel < GRADE_FLOOR * h
    first = max(theta * trel, GRADE_FLOOR * h)
    if no_step_resolves and rp[i, RP_Y] != 0.0:
        # a Zener rod whose layer no step resolves: in a step tau its force A y + B is the difference of terms
        # ~ eps tau_x y / c0, c0 = tau^alpha / Gamma(alpha + 2) (alpha = 1: 2 eps tau_x y / tau), so rounding
        # leaves it a relative error ~ 2.2e-16 tau_x / c0. Steps of 1e-9 dt made that error as large as the
        # force (tau_x = 65: 4e-3 of 1e-2) and faked separations and re-contacts by the thousand, each of which
        # restarted the layer; the first step is therefore at least the one where that error is 1e-6. A first
        # contact (y = 0) keeps the fine start: there A y + B has no large terms
        al = rp[i, RP_ALPHA]
        first = max(first, min((math.gamma(al + 2.0) * NOISE_FLOOR * rp[i, RP_TAU_X]) ** (1.0 / al), h))
    rp[i, RP_GR_STEP] = first
    rp[i, RP_GR_RATIO] = cfg[CF_RATIO]
    rp[i, RP_GR_NEXT] = _graded_start(tn, rp[i, RP_GR_STEP], cfg)
    if unresolved and rp[i, RP_KIND] == KIND_ZENER and no_step_resolves:
        rp[i, RP_UNRESOLVED] = n1 + 1.0


@njit(inline="always", refcount=False)
def _kv_cap(i, f, y, yd, rp):
    """An alpha = 1 Kelvin-Voigt rod's force jump at a contact or re-contact, f = eps (y + tau_x y'), against
    its slider: above f_y + H p the slider slips from that node on, so the force is capped there and
    y_ve' = (f/eps - y)/tau_x. Returns (f, y_ve', slips)."""
    if rp[i, RP_FY] < math.inf:
        fY = rp[i, RP_FY] + rp[i, RP_HARD] * rp[i, RP_P]
        if f > fY:
            return fY, (fY / rp[i, RP_EPS] - y) / rp[i, RP_TAU_X], True
    return f, yd, False


@njit(inline="always", refcount=False)
def _gref(rp, i):
    """The reference position of rod i's viscoelastic part: its gap, plus its plastic set with a slider."""
    if rp[i, RP_FY] < math.inf:
        return rp[i, RP_GREF] + rp[i, RP_P]
    return rp[i, RP_GREF]


@njit(inline="always", refcount=False)
def _end_slope(d1, h1, d2, tau):
    """The slope at the last of three values, d1 and d2 apart over steps h1 and tau: the quadratic through them
    (second order). A slipping slider's p' at a step's end: the yield-end event function and RP_PDOT_NODE."""
    return d2 * (2.0 * tau + h1) / (tau * (h1 + tau)) - d1 * tau / (h1 * (h1 + tau))


@njit(helper=True, refcount=False)
def _psi(ctype, s, dx, v1, ogap, fyl, d2, pd1, h1, tau, h):
    """Event functions, normalised so that the event has happened when psi > 0.

    Scalars only, read by the caller for the candidate's rod: dx = x1 - gap (contact), ogap = the free-end
    gap wk[WK_OGAP] (separation / re-contact), fyl = the yield function wk[WK_YLD], d2 = p_{n+1} - p_n,
    pd1 = p' on the last step and h1 its length (yield-end). With the arrays as arguments numba did not
    inline this function and each of its ~5 calls a step paid the call and the arrays' reference counting
    (pt2 1.55x slower on models without sliders).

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
        return -_end_slope(pd1 * h1, h1, d2, tau)
    if ctype == _C_STOP0:
        return -s * v1 / tau
    return -s * v1


@njit(inline="always", refcount=False)
def _psi_of(c, s, x1, v1, tau, h, rp, wk, cand):
    """Event function of candidate c for the tentative step in ``wk`` ending at (x1, v1)."""
    rc = max(cand[CA_ROD, c], 0)   # a stop has no rod (-1); its psi reads none of the rod values
    return _psi(cand[CA_TYPE, c], s, x1 - rp[rc, RP_GAP], v1, wk[WK_OGAP, rc], wk[WK_YLD, rc],
                wk[WK_P, rc] - rp[rc, RP_P], rp[rc, RP_PDOT], rp[rc, RP_SLIP_STEP], tau, h)


STEP_SAFETY = 0.9
STEP_GROW = 5.0
STEP_SHRINK = 0.2
STEP_KEEP = 1.5
"""An accepted step that could grow by less than this factor is kept as it is (its weights are reused)."""
STEP_PER_UNIT_TIME = 1.0
"""The local error in x allowed per unit (dimensionless) time, relative to the tolerance."""
V_KEEP = 3
"""Steps for which the velocity's last error estimate is reused while the steps change (see _v_error). A limit,
not a tuned value: with an estimate over four equal steps only, one kept for good pinned the steps at the
floor (seed 171 of the randomized generator); with the estimate of _v_error, keeping it for good changes
little there (110 rejected steps at rtol = 1e-9 instead of 64) and the limit is a guard."""


@njit(inline="always", refcount=False)
def _step_error(tau, xn, x1, an, a1, rtol, atol):
    """Error-controlled stepping: (err, le_x, bound) for the tentative step of size tau from node n.

    The mechanics are the trapezoidal rule for (x, v); its local error in x is tau^3 a' / 12, with a' taken
    from the step itself, (a1 - an) / tau (an is the value right after node n, so the estimate never spans
    an event at the step's start). ``err`` is le_x relative to ``bound`` = STEP_PER_UNIT_TIME (atol + rtol |x|) tau: per
    unit time, so that the global error (the sum of the local ones) is proportional to the tolerance; err <= 1
    accepts the step, and since err ~ tau^2 the next step scales as err^(-1/2). The local error in v
    (tau^3 a'' / 12) is held to the same bound by run_pt2 after weighting it by how long it stays in x
    (_v_horizon, _v_error): without it the achieved error grew with log(1/tol), to 7 times the tolerance.
    """
    le_x = abs(a1 - an) * tau * tau / 12.0
    bound = (atol + rtol * max(abs(xn), abs(x1))) * STEP_PER_UNIT_TIME * tau
    return le_x / bound, le_x, bound


@njit(helper=True, refcount=False)
def _v_horizon(rp, ri):
    """How long a velocity error stays in x, for the rods in contact now: min(1, 1/omega), omega the natural
    frequency of the (unit) block on them, omega^2 = sum_i k_i(omega) with each rod law's dynamic stiffness
    k_i(w) = eps (1 + tau_x w^alpha) / (1 + tau_f w^alpha) (a slipping slider in series with its hardening H:
    k H / (k + H)). A velocity error dv moves x by about dv min(t, 1/omega) (an oscillation of amplitude
    dv / omega), and 1 is the horizon of x's own criterion (STEP_PER_UNIT_TIME). Found by fixed-point
    iteration (k grows like w^alpha, alpha <= 1, so w -> sqrt(sum k(w)) contracts); computed at each event."""
    R = rp.shape[0]
    w = 1.0
    for _ in range(30):
        S = 0.0
        for i in range(R):
            if ri[i, RI_ENGAGED] == 0 or ri[i, RI_CONTACT] == 0:
                continue
            wa = w ** rp[i, RP_ALPHA]
            k = rp[i, RP_EPS] * (1.0 + rp[i, RP_TAU_X] * wa) / (1.0 + rp[i, RP_TAU_F] * wa)
            if rp[i, RP_SLIPPING] != 0.0:
                k = k * rp[i, RP_HARD] / (k + rp[i, RP_HARD])
            S += k
        if S <= 1.0:
            return 1.0
        w_new = math.sqrt(S)
        if abs(w_new - w) <= 1e-3 * w:
            return 1.0 / w_new
        w = w_new
    return 1.0 / w


@njit(inline="always", refcount=False)
def _v_error(n, tau, a1, t, a, t_ev, tol_t):
    """|a''| over the step of length tau from node n, or -1 (the velocity's local error is tau^3 a'' / 12).

    Taken over steps of tau's length after the last event (t_ev) only: with the last three steps,
    (a_{n+1} - a_n - a_{n-1} + a_{n-2}) / (2 tau^2), differences over two steps, in which a force ringing from
    step to step (the trapezoid's parasitic root near -1 against a stiff damper) cancels; else with the last
    one, (a_{n+1} - 2 a_n + a_{n-1}) / tau^2. Over unequal steps an error of the rods' quadrature that depends
    on the step's length (an unresolved rod's force) does not cancel: differences there saw it as a'' ~ 1e5 and
    shrank the steps to 1e-7 where x's error allowed 1e-5 (seed 15 of the randomized generator)."""
    if n < 1 or t[n - 1] < t_ev - tol_t or abs(t[n] - t[n - 1] - tau) > 1e-12 * tau:
        return -1.0
    if n >= 2 and t[n - 2] >= t_ev - tol_t and abs(t[n - 1] - t[n - 2] - tau) <= 1e-12 * tau:
        return abs(a1 - a[n] - a[n - 1] + a[n - 2]) / (2.0 * tau * tau)
    return abs(a1 - 2.0 * a[n] + a[n - 1]) / (tau * tau)


@njit(inline="always", refcount=False)
def _ag_node(tc, T, k, M, r):
    """Node k of the algebraically graded mesh tc + T (k/M)^r (see _kv_grade_start)."""
    return tc + T * (k / M) ** r


@njit(inline="always", refcount=False)
def _uniform_pt_weights(i, h, rp):
    """Rod i's product-trapezoidal weights of a uniform step h (RP_W2L..RP_W1R, RP_HU = h); False for a rod
    without memory (nothing else to set)."""
    rp[i, RP_HU] = h
    if rp[i, RP_NOMEM] != 0.0:
        return False
    ka = rp[i, RP_KA]
    rga = rp[i, RP_RGA]
    wl, wr = pt_weights(ka, rga, 2.0 * h, h)
    rp[i, RP_W2L] = wl
    rp[i, RP_W2R] = wr
    wl, wr = pt_weights(ka, rga, h, 0.0)
    rp[i, RP_W1L] = wl
    rp[i, RP_W1R] = wr
    return True


@njit(helper=True, refcount=False)
def _materialize(i, mem, ri, soe):
    """Rod i's modes RI_K_E .. that the uniform fold left out (RI_LAZY), brought up to date.

    Over a uniform step their exp(-lambda h_u) is 0 exactly, so the fold's value is h P0 g0 + h P1 g1 of the
    last folded interval alone, whatever came before: the fold skips them (a quarter to a third of the modes
    with error-controlled steps, whose SOE reaches down to ADAPTIVE_WINDOW dt), and this computes that value,
    with the same arithmetic, before anything reads them with a nonzero weight (a fold or a history evaluation
    off the uniform path) or changes the uniform step's SOE_E .. SOE_P1 (_init_uniform, _init_level)."""
    p = ri[i, RI_LAZY] - 1
    if p < 0:
        return
    g0 = mem[MEM_R, i, p]
    g1 = mem[MEM_L, i, p + 1]
    for l in range(ri[i, RI_K_E], ri[i, RI_K]):
        soe[SOE_U, i, l] = soe[SOE_E, i, l] * soe[SOE_U, i, l] + soe[SOE_P0, i, l] * g0 + soe[SOE_P1, i, l] * g1
    ri[i, RI_LAZY] = 0


@njit(inline="always", refcount=False)
def _count_live_modes(i, ri, soe):
    """RI_K_UNI and RI_K_E of rod i, from the uniform step's SOE_EW2 and SOE_E just set."""
    k_uni = 0
    k_e = 0
    for l in range(ri[i, RI_K]):
        if soe[SOE_EW2, i, l] != 0.0:
            k_uni = l + 1
        if soe[SOE_E, i, l] != 0.0:
            k_e = l + 1
    ri[i, RI_K_UNI] = k_uni
    ri[i, RI_K_E] = k_e


@njit(helper=True, refcount=False)
def _init_uniform(h, rp, ri, soe, mem):
    """The weights of a uniform step h that every such step reuses: the product-trapezoidal weights
    of the last two intervals (RP_W2L..RP_W1R) and the exact SOE update over h (SOE_EW2..SOE_P1); RP_HU = h.
    Fixed steps: the nominal step, once; error-controlled steps: again whenever the step changes."""
    for i in range(rp.shape[0]):
        if not _uniform_pt_weights(i, h, rp):
            continue
        _materialize(i, mem, ri, soe)   # the modes the old uniform step left out, before its update goes
        for l in range(ri[i, RI_K]):
            z = soe[SOE_LAM, i, l] * h
            p0, p1 = phi_coeffs(z)
            soe[SOE_E, i, l] = decay(z)
            soe[SOE_P0, i, l] = h * p0
            soe[SOE_P1, i, l] = h * p1
            soe[SOE_EW2, i, l] = soe[SOE_W, i, l] * decay(2.0 * z)
        _count_live_modes(i, ri, soe)


@njit(helper=True, refcount=False)
def _init_level(j, h, rp, ri, soe, mem):
    """_init_uniform for the ladder's level j (error-controlled steps), its SOE update from the level's rows."""
    L = _level_len(j, h)
    for i in range(rp.shape[0]):
        if not _uniform_pt_weights(i, L, rp):
            continue
        row = _level_row(i, j, h, ri, soe)
        _materialize(i, mem, ri, soe)
        for l in range(ri[i, RI_K]):
            e = soe[row + LV_E, i, l]
            soe[SOE_E, i, l] = e
            soe[SOE_P0, i, l] = soe[row + LV_P0, i, l]
            soe[SOE_P1, i, l] = soe[row + LV_P1, i, l]
            soe[SOE_EW2, i, l] = soe[SOE_W, i, l] * e * e
        _count_live_modes(i, ri, soe)


@njit(helper=True, refcount=False)
def _engage(i, n, cfg, nodes, rp, ri, soe, mem, rout, ev_t, ev_kind, ev_rod, nev, grade):
    """Rod i touches the wall at node n (its RP_GREF set by the caller): its memory starts here (y = 0,
    m = 0, or y' = v for a Kelvin-Voigt rod); an alpha = 1 Kelvin-Voigt rod's force jumps to
    eps tau_x v (unilateral: nothing while the block moves away), against its slider if it has one;
    events contact (and yield); the graded steps of its contact layer start (``grade``: the geometric
    ones too). Returns the event count."""
    h = cfg[CF_H]
    v = nodes[ND_V, n]
    tn = nodes[ND_T, n]
    ri[i, RI_ENGAGED] = 1
    ri[i, RI_CONTACT] = 1
    ri[i, RI_START] = n
    ri[i, RI_PIDX] = n
    rp[i, RP_Y] = 0.0
    rp[i, RP_GAPN] = 0.0
    mem[MEM_L, i, n] = 0.0
    mem[MEM_R, i, n] = v if rp[i, RP_KIND] == KIND_KV else 0.0
    for l in range(ri[i, RI_K]):
        soe[SOE_U, i, l] = 0.0
    ri[i, RI_LAZY] = 0
    f = 0.0
    slips = False
    if rp[i, RP_NOMEM] != 0.0 and rp[i, RP_KIND] == KIND_KV:
        # the jump f = eps tau_x y' with y = 0; a rod engaged (at its engage_time) while the block moves away
        # pushes nothing: contact is unilateral, f = max(0, .), and it separates at once
        f = max(rp[i, RP_EPS] * rp[i, RP_TAU_X] * v, 0.0)
        if ri[i, RI_HAS_SL] != 0:
            f, mem[MEM_R, i, n], slips = _kv_cap(i, f, 0.0, mem[MEM_R, i, n], rp)
    rout[RO_F, i, n] = f
    nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_CONTACT, i)
    if slips:
        rp[i, RP_SLIPPING] = 1.0
        nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_YIELD, i)
    if ri[i, RI_KV_FRAC] != 0:
        _kv_grade_start(i, tn, h, cfg[CF_T_END], cfg[CF_KV_T], rp, ri)
    if grade:
        _grade_layer(i, n, tn, h, cfg, True, _yield_in_layer(i, n, h, f, cfg, nodes, rp, ri), rp, ri)
    return nev


@njit(helper=True, refcount=False)
def _recontact(i, n1, cfg, nodes, rp, ri, mem, rout, ev_t, ev_kind, ev_rod, nev):
    """Rod i's free end meets the wall again at node n1: a Kelvin-Voigt rod's y' jumps to the block
    velocity (an alpha = 1 one's force to eps (y + tau_x v), against its slider); the contact layer is
    graded again. Returns the event count."""
    h = cfg[CF_H]
    v = nodes[ND_V, n1]
    tn = nodes[ND_T, n1]
    ri[i, RI_CONTACT] = 1
    rp[i, RP_GAPN] = 0.0
    nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_RECONTACT, i)
    if rp[i, RP_KIND] == KIND_KV:
        mem[MEM_R, i, n1] = v        # y' jumps to the block velocity: right-hand value
        if rp[i, RP_NOMEM] != 0.0:
            y = rp[i, RP_Y]
            f = max(rp[i, RP_EPS] * (y + rp[i, RP_TAU_X] * v), 0.0)  # the Kelvin-Voigt jump
            if ri[i, RI_HAS_SL] != 0:
                f, mem[MEM_R, i, n1], slips = _kv_cap(i, f, y, mem[MEM_R, i, n1], rp)
                if slips:
                    rp[i, RP_SLIPPING] = 1.0
                    nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_YIELD, i)
            rout[RO_F, i, n1] = f
        elif ri[i, RI_KV_FRAC] != 0:
            _kv_grade_start(i, tn, h, cfg[CF_T_END], cfg[CF_KV_T], rp, ri)
    _grade_layer(i, n1, tn, h, cfg, True, _yield_in_layer(i, n1, h, rout[RO_F, i, n1], cfg, nodes, rp, ri), rp, ri)
    return nev


@njit(helper=True, refcount=False)
def _illinois(c, p0, p1, tau, n, q_now, stuck, s, cfg, nodes, rp, ri, soe, mem, wk, so, cand):
    """The instant in the step where candidate c's event function (p0 <= 0 at node n, p1 > 0 after tau)
    turns positive: the Illinois method (modified regula falsi, keeping the event side) on the step map,
    to 1e-13 of the step (bisection for a yield end). Leaves ``wk`` holding the last trial."""
    h = cfg[CF_H]
    use_soe = cfg[CF_USE_SOE] != 0.0
    lo = 0.0
    flo = p0
    hi = tau
    fhi = p1
    side = 0
    for _ in range(200):
        if hi - lo <= 1e-13 * tau:
            break
        cpt = (lo * fhi - hi * flo) / (fhi - flo)
        if cand[CA_TYPE, c] == _C_YIELD_END or not (cpt > lo and cpt < hi):
            cpt = 0.5 * (lo + hi)
        xc, vc, ac = _trial(cpt, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so)
        fc = _psi_of(c, s, xc, vc, cpt, h, rp, wk, cand)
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
    return hi


@njit(helper=True, refcount=False)
def _event_at_node(c, n, cfg, nodes, rp, ri, soe, mem, rout, cand, ev_t, ev_kind, ev_rod, nev):
    """Candidate c happens at node n itself (e.g. x_n equals a rod's gap, or a rod is at its yield force
    and loads further): apply it there; the caller re-takes the step. Returns the event count."""
    i = cand[CA_ROD, c]
    tn = nodes[ND_T, n]
    ctype = cand[CA_TYPE, c]
    if ctype == _C_YIELD:
        # the rod is at its yield force at node n and loads further: it slips from here
        rp[i, RP_SLIPPING] = 1.0
        return _record(ev_t, ev_kind, ev_rod, nev, tn, EV_YIELD, i)
    if ctype == _C_SEPARATION:
        ri[i, RI_CONTACT] = 0
        nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_SEPARATION, i)
    elif ctype == _C_RECONTACT:
        # the free end is at the wall at node n and moves into it: re-contact here, as after a step (a
        # Kelvin-Voigt rod's y' and an alpha = 1 one's force jump, the layer is graded), then redo the step
        nev = _recontact(i, n, cfg, nodes, rp, ri, mem, rout, ev_t, ev_kind, ev_rod, nev)
        nodes[ND_A, n] -= rout[RO_F, i, n]   # 0 unless the force jumped (the rod was separated until now)
    elif ctype == _C_CONTACT:
        # x_n == gap exactly: engage now (its layer graded as after a step), then redo the step
        rp[i, RP_GREF] = rp[i, RP_GAP]
        nev = _engage(i, n, cfg, nodes, rp, ri, soe, mem, rout, ev_t, ev_kind, ev_rod, nev, True)
        nodes[ND_A, n] -= rout[RO_F, i, n]
    rp[i, RP_GAPN] = 0.0
    rp[i, RP_F] = rout[RO_F, i, n]
    rp[i, RP_CONTACT] = 1.0 if ri[i, RI_CONTACT] != 0 else 0.0
    return nev


@njit(helper=True, refcount=False)
def _apply_hits(n1, nc, cfg, nodes, rp, ri, mem, rout, cand, ev_t, ev_kind, ev_rod, nev):
    """The located events of the step that ended at node n1 (contacts excepted): separation, re-contact,
    yield onset and end, the block's stop. Returns (event count, a force jumped at n1, the block stopped)."""
    tn = nodes[ND_T, n1]
    changed = False
    stop_hit = False
    for c in range(nc):
        if cand[CA_HIT, c] == 0:
            continue
        i = cand[CA_ROD, c]
        ctype = cand[CA_TYPE, c]
        if ctype == _C_SEPARATION:
            ri[i, RI_CONTACT] = 0
            rp[i, RP_GAPN] = 0.0
            nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_SEPARATION, i)
        elif ctype == _C_RECONTACT:
            nev = _recontact(i, n1, cfg, nodes, rp, ri, mem, rout, ev_t, ev_kind, ev_rod, nev)
            changed = changed or (rp[i, RP_NOMEM] != 0.0 and rp[i, RP_KIND] == KIND_KV)
        elif ctype == _C_YIELD:
            rp[i, RP_SLIPPING] = 1.0
            nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_YIELD, i)
        elif ctype == _C_YIELD_END:
            rp[i, RP_SLIPPING] = 0.0
            rp[i, RP_PDOT] = 0.0
            rp[i, RP_PDOT_NODE] = 0.0
            rp[i, RP_SLIP_STEP] = 0.0
            nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_YIELD_END, i)
        elif ctype == _C_STOP or ctype == _C_STOP0:
            stop_hit = True
    return nev, changed, stop_hit


@njit(helper=True, refcount=False)
def _stop(n1, F, s, activated, approach_ended, ever_contact, cfg, nodes, rout, rp, ri, ev_t, ev_kind, ev_rod,
          nev):
    """The block stops at node n1 (rods' total force F there): the approach ends at the first stop after a
    contact (and after-approach friction switches on); with friction on and |F| <= mu it is captured
    (or, before any contact, stays at rest), else it slips in the direction of -F. Returns (event count,
    direction s, friction q, friction on, approach ended, at rest, captured)."""
    h = cfg[CF_H]
    mu = cfg[CF_MU]
    tn = nodes[ND_T, n1]
    nodes[ND_V, n1] = 0.0
    stuck = False
    done = False
    if not approach_ended and ever_contact and s > 0.0:
        approach_ended = True
        nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_APPROACH_END, -1)
        if int(cfg[CF_FRICTION]) == FR_AFTER_APPROACH:
            activated = True
    if activated and abs(F) <= mu:
        if ever_contact:
            nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_CAPTURE, -1)
            nev = _record(ev_t, ev_kind, ev_rod, nev, tn, EV_IMPACT_END, -1)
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
        for i in range(rp.shape[0]):
            if ri[i, RI_ENGAGED] != 0 and ri[i, RI_CONTACT] != 0:
                _grade_layer(i, n1, tn, h, cfg, False, _yield_in_layer(i, n1, h, rout[RO_F, i, n1], cfg, nodes, rp, ri),
                             rp, ri)
    return nev, s, q_now, activated, approach_ended, stuck, done


@njit(refcount=False)
def run_pt2(cfg, rp, ri, soe, mem, wk, so, cand, cpsi, nodes, rout, phase, ev_t, ev_kind, ev_rod, sp):
    """Integrate from t = 0 to t_end or the end of the impact on an event-fitted grid.

    Every array is allocated (zeros) by the caller, with the layouts named at the top of this module:
    ``cfg`` (N_CF) the run's settings; ``rp`` (rods, N_RP) and ``ri`` (rods, N_RI) the rods' parameters
    (filled) and state; ``soe`` (N_SOE, rods, K) the SOE modes (SOE_LAM, SOE_W filled); ``mem``
    (2, rods, cap) the memory variables; ``wk`` (N_WK, rods) the tentative step, with wk[WK_BY] = inf;
    ``so`` (2 rods) its sorted breakpoints; ``cand`` (N_CA, 3 rods + 1) and ``cpsi`` the event candidates.
    Outputs up to the returned last index: ``nodes`` (N_ND, cap) t, x, v, a, q (q[n] the friction acting
    on [t_n, t_{n+1}]); ``rout`` (N_RO, rods, cap) the forces, their left limits at the nodes (they differ
    where a Kelvin-Voigt force jumps, at a contact or re-contact) and the plastic sets; ``phase``; the
    events in ``ev_t``, ``ev_kind``, ``ev_rod``; ``sp`` (N_SP) what an error-controlled run did. Returns
    (last index, number of events, status).

    With cfg[CF_RTOL] or cfg[CF_ATOL] > 0 the step is error-controlled (``_step_error`` for x, ``_v_error``
    and ``_v_horizon`` for the velocity's share, a slipping slider's plastic set): h is the first and the
    largest step, a step whose error exceeds the tolerance is redone shorter (and the next one does not grow),
    and the step after an event starts from at most STEP_GROW times the step that ended at it. Otherwise the
    steps are the nominal grid k h plus the event and grading nodes.
    """
    R = rp.shape[0]
    cap = nodes.shape[1]
    h = cfg[CF_H]
    t_end = cfg[CF_T_END]
    mu = cfg[CF_MU]
    friction_mode = int(cfg[CF_FRICTION])
    use_soe = cfg[CF_USE_SOE] != 0.0
    n_direct = int(cfg[CF_N_DIRECT])
    win = cfg[CF_WIN]
    t = nodes[ND_T]
    x = nodes[ND_X]
    v = nodes[ND_V]
    a = nodes[ND_A]
    q = nodes[ND_Q]
    f = rout[RO_F]
    fl = rout[RO_FL]
    pl = rout[RO_P]
    mL = mem[MEM_L]
    mR = mem[MEM_R]
    lam = soe[SOE_LAM]
    U = soe[SOE_U]
    uni_E = soe[SOE_E]
    uni_P0 = soe[SOE_P0]
    uni_P1 = soe[SOE_P1]
    _init_uniform(h, rp, ri, soe, mem)

    nev = 0
    s = 1.0                                   # direction of motion
    activated = friction_mode == FR_ALWAYS
    approach_ended = False
    ever_contact = False
    stuck = False
    status = ST_T_END
    tol_t = 1e-12 * h
    rtol = cfg[CF_RTOL]
    atol = cfg[CF_ATOL]
    adaptive = rtol > 0.0 or atol > 0.0
    levels = soe.shape[0] > N_SOE   # the step ladder's SOE updates (error-controlled runs, see _level)
    tau_next = h          # error-controlled stepping: the next step to try
    no_grow = False       # a step was rejected: the next accepted one proposes no longer step
    t_ev = 0.0            # the last event's node (the velocity's error estimate spans none, see _v_error)
    a2_last = -1.0        # the last |a''| estimate (-1: none since t_ev) and the steps since it was made
    a2_age = 0

    n = 0
    v[0] = 1.0
    q_now = mu * s if activated else 0.0
    for i in range(R):
        if rp[i, RP_GAP] <= 0.0 or rp[i, RP_ENGAGE] <= 0.0:   # (False for NaN)
            ever_contact = True
            nev = _engage(i, 0, cfg, nodes, rp, ri, soe, mem, rout, ev_t, ev_kind, ev_rod, nev, True)
    F0 = 0.0
    for i in range(R):
        F0 += f[i, 0]
        rp[i, RP_F] = f[i, 0]
        rp[i, RP_CONTACT] = 1.0 if ri[i, RI_CONTACT] != 0 else 0.0
    q[0] = q_now
    a[0] = -(F0 + q_now)
    theta_v = _v_horizon(rp, ri) if adaptive else 1.0   # how long a velocity error stays in x (_v_horizon)
    phase[0] = PH_APPROACH if ever_contact else PH_FREE

    while True:
        if t[n] >= t_end - tol_t:
            status = ST_T_END
            break
        if n + 2 >= cap:
            status = ST_NODE_OVERFLOW
            break
        # -- the step's end before events: the next nominal node, or an earlier engage_time or graded node --
        if adaptive:
            target = min(t[n] + tau_next, t_end)
        else:
            k = math.floor(t[n] / h + 1e-9) + 1
            target = k * h
            if target - t[n] < 1e-9 * h:
                target = (k + 1) * h
            target = min(target, t_end)
        for i in range(R):
            if ri[i, RI_ENGAGED] == 0 and not math.isnan(rp[i, RP_ENGAGE]) and rp[i, RP_ENGAGE] > t[n] + tol_t:
                target = min(target, rp[i, RP_ENGAGE])
            if ri[i, RI_GR_ON] != 0:
                if adaptive:
                    # error-controlled: the graded step (on the ladder) caps the step; it grows by the ratio each
                    # time a step of the layer reaches it, so two rods' layers never leave remainders between them
                    if t[n] >= rp[i, RP_GR_NEXT] - tol_t:
                        target = min(target, t[n] + _level_below(rp[i, RP_GR_STEP], h))
                elif rp[i, RP_GR_NEXT] > t[n] + tol_t and rp[i, RP_GR_NEXT] < target:
                    target = rp[i, RP_GR_NEXT]
            if ri[i, RI_AG_ON] != 0:
                tg = _ag_node(rp[i, RP_AG_TC], rp[i, RP_AG_T], ri[i, RI_AG_K] + 1.0, ri[i, RI_AG_M], rp[i, RP_AG_R])
                if tg > t[n] + tol_t and tg < target:
                    target = tg
        tau = target - t[n]
        x1, v1, a1 = _trial(tau, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so)
        # -- event candidates of this step, with their event functions at node n -----------------------
        nc = 0
        for i in range(R):
            if ri[i, RI_ENGAGED] == 0:
                if not math.isnan(rp[i, RP_GAP]):
                    cand[CA_TYPE, nc] = _C_CONTACT
                    cand[CA_ROD, nc] = i
                    cpsi[nc] = x[n] - rp[i, RP_GAP]
                    nc += 1
            elif ri[i, RI_CONTACT] != 0:
                if ri[i, RI_HAS_SL] != 0:
                    # the slider's events come before a separation at the same instant (it must lock first)
                    if rp[i, RP_SLIPPING] == 0.0:
                        cand[CA_TYPE, nc] = _C_YIELD
                        cand[CA_ROD, nc] = i
                        cpsi[nc] = min(rp[i, RP_F] - (rp[i, RP_FY] + rp[i, RP_HARD] * rp[i, RP_P]), 0.0)
                        nc += 1
                    else:
                        # f = fY at a slipping node: a sign marker (located by bisection)
                        cand[CA_TYPE, nc] = _C_YIELD_END
                        cand[CA_ROD, nc] = i
                        cpsi[nc] = -1.0
                        nc += 1
                cand[CA_TYPE, nc] = _C_SEPARATION
                cand[CA_ROD, nc] = i
                cpsi[nc] = -rp[i, RP_GAPN]
                nc += 1
            else:
                cand[CA_TYPE, nc] = _C_RECONTACT
                cand[CA_ROD, nc] = i
                cpsi[nc] = rp[i, RP_GAPN]
                nc += 1
        if not stuck and v[n] != 0.0:
            cand[CA_TYPE, nc] = _C_STOP
            cand[CA_ROD, nc] = -1
            cpsi[nc] = -s * v[n]
            nc += 1
        elif not stuck and -s * a[n] < 0.0:
            # the step starts at rest and slips along s: the block may stop again inside it (near the
            # stick threshold the rods relax within the first step); -s v / tau -> -s a_n < 0 as tau -> 0
            cand[CA_TYPE, nc] = _C_STOP0
            cand[CA_ROD, nc] = -1
            cpsi[nc] = -s * a[n]
            nc += 1
        # -- the earliest event in the step -----------------------------------------------------------
        best = tau
        best_c = -1
        immediate = -1
        for c in range(nc):
            rc = max(cand[CA_ROD, c], 0)   # a stop has no rod (-1); its psi reads none of the rod values
            p1 = _psi(cand[CA_TYPE, c], s, x1 - rp[rc, RP_GAP], v1, wk[WK_OGAP, rc], wk[WK_YLD, rc],
                      wk[WK_P, rc] - rp[rc, RP_P], rp[rc, RP_PDOT], rp[rc, RP_SLIP_STEP], tau, h)
            p0 = cpsi[c]
            if p1 > 0.0 and p0 <= 0.0:
                if p0 == 0.0:
                    immediate = c
                    break
                hi = _illinois(c, p0, p1, tau, n, q_now, stuck, s, cfg, nodes, rp, ri, soe, mem, wk, so, cand)
                if hi < best:
                    best = hi
                    best_c = c
        if (immediate < 0 and best_c >= 0 and best <= EVENT_AT_NODE * h
                and cand[CA_TYPE, best_c] in (_C_CONTACT, _C_SEPARATION, _C_RECONTACT, _C_YIELD)):
            # located within EVENT_AT_NODE dt of node n: it happens at the node. A step that short is rounding:
            # a rod's force A y + B over it has terms ~ 1 / tau (2.8e-17 made a slider slip by 3e3)
            immediate = best_c
        if immediate >= 0:
            # the event happens at node n itself (e.g. a rod engaged while the block moves away)
            nev = _event_at_node(immediate, n, cfg, nodes, rp, ri, soe, mem, rout, cand, ev_t, ev_kind, ev_rod,
                                 nev)
            if adaptive:
                t_ev = t[n]
                a2_last = -1.0
                theta_v = _v_horizon(rp, ri)
            ever_contact = ever_contact or cand[CA_TYPE, immediate] == _C_CONTACT
            continue
        if best_c >= 0:
            tau = best
            target = t[n] + tau
            x1, v1, a1 = _trial(tau, n, h, q_now, stuck, use_soe, nodes, rp, ri, soe, mem, wk, so)
        if adaptive:
            err, le_x, x_bound = _step_error(tau, x[n], x1, a[n], a1, rtol, atol)
            for i in range(R):
                # a slider slipping through this step and the last: its plastic set's local error, like x's
                # from the change of its rate over the step (p' at the node, second order, to the step's mean
                # rate; tau^2 |dp'| / 6). x is smooth while a slider slips, so without it the steps never
                # shortened for the slip: a yield end was located 4e-4 late at rtol = 1e-5
                h1 = rp[i, RP_SLIP_STEP]
                dpi = wk[WK_P, i] - rp[i, RP_P]
                if ri[i, RI_HAS_SL] != 0 and h1 > 0.0 and dpi > 0.0 and rp[i, RP_SLIPPING] != 0.0:
                    le_p = abs(dpi / tau - rp[i, RP_PDOT_NODE]) * tau * tau / 6.0
                    err = max(err, le_p / ((atol + rtol * abs(wk[WK_P, i])) * STEP_PER_UNIT_TIME * tau))
            # the velocity's local error tau^3 a'' / 12 reaches x as theta_v times it (see _v_horizon), held to
            # the same (atol + rtol |x|) tau. Not in a stiff rod's graded layer: there a'' ~ a' / t_r is large
            # but a' decays, so the velocity's errors add up to ~ tau^2 |delta a'| / 12, which x's criterion
            # bounds already (with it the paper's two-rod model took 2.1 times the steps, for nothing)
            layer = False
            for i in range(R):
                layer = layer or ri[i, RI_GR_ON] != 0
            le_vx = 0.0
            a2_fresh = -1.0 if layer else _v_error(n, tau, a1, t, a, t_ev, tol_t)
            if not layer:
                a2 = a2_fresh if a2_fresh >= 0.0 or a2_age >= V_KEEP else a2_last
                if a2 >= 0.0:
                    le_vx = theta_v * a2 * tau * tau * tau / 12.0
                    err = max(err, le_vx / x_bound)
            if err > 1.0 and tau > GRADE_FLOOR * h:
                # rejected: nothing is committed; redo the step shorter
                tau_next = _level_below(tau * max(STEP_SHRINK, STEP_SAFETY / math.sqrt(err)), h)
                no_grow = True
                sp[SP_REJECTED] += 1.0
                continue
            sp[SP_ERR_X] += max(le_x, le_vx)
            if a2_fresh >= 0.0:
                a2_last = a2_fresh
                a2_age = 0
            else:
                a2_age += 1
            grow = STEP_GROW if err <= (STEP_SAFETY / STEP_GROW) ** 2 else STEP_SAFETY / math.sqrt(err)
            if no_grow:
                # the step after a rejection does not grow (it would be rejected again)
                grow = min(grow, 1.0)
                no_grow = False
            # a step of the ladder (see _level), grown from at least GRADE_FLOOR h: a step cut at an event just
            # after its node can be far shorter (1e-19 was seen), and five times that, five times again, ... fell
            # below the time's rounding, a step of length 0 (a division by zero in the trial)
            prop = _level_below(min(h, max(tau, GRADE_FLOOR * h) * grow), h)
            if not (prop >= tau_next and prop < STEP_KEEP * tau_next):
                tau_next = prop   # else keep the step: its uniform weights are computed (see _init_uniform)
        any_hit = False
        for c in range(nc):
            rc = max(cand[CA_ROD, c], 0)
            hit = c == best_c or (_psi(cand[CA_TYPE, c], s, x1 - rp[rc, RP_GAP], v1, wk[WK_OGAP, rc], wk[WK_YLD, rc],
                                       wk[WK_P, rc] - rp[rc, RP_P], rp[rc, RP_PDOT], rp[rc, RP_SLIP_STEP], tau, h)
                                  > 0.0 and cpsi[c] <= 0.0)
            cand[CA_HIT, c] = 1 if hit else 0
            any_hit = any_hit or hit
        # -- commit node n + 1 (the trial in wk) ------------------------------------------------------
        n1 = n + 1
        t[n1] = target
        x[n1] = x1
        v[n1] = v1
        a[n1] = a1
        q[n1] = q_now
        for i in range(R):
            f[i, n1] = wk[WK_F, i]
            fl[i, n1] = wk[WK_F, i]
            engaged = ri[i, RI_ENGAGED] != 0
            if ri[i, RI_HAS_SL] != 0 and engaged:
                if tau > 1e-9 * h:
                    dpi = wk[WK_P, i] - rp[i, RP_P]
                    h1 = rp[i, RP_SLIP_STEP]
                    if rp[i, RP_SLIPPING] != 0.0 and dpi > 0.0 and h1 > 0.0:
                        # p' at the new node from the quadratic through the last three p (both steps slipped):
                        # second order, where the last step's mean rate is first order (it made the exponential
                        # alpha = 1 Zener step, which starts from y_ve' = v - p', first order with a slipping slider)
                        rp[i, RP_PDOT_NODE] = _end_slope(rp[i, RP_PDOT] * h1, h1, dpi, tau)
                    else:
                        rp[i, RP_PDOT_NODE] = dpi / tau
                    rp[i, RP_PDOT] = dpi / tau
                    rp[i, RP_SLIP_STEP] = tau if (rp[i, RP_SLIPPING] != 0.0 and dpi > 0.0) else 0.0
                rp[i, RP_P] = wk[WK_P, i]
            pl[i, n1] = rp[i, RP_P]
            if engaged:
                mL[i, n1] = wk[WK_M, i]
                mR[i, n1] = wk[WK_M, i]
                if rp[i, RP_NOMEM] == 0.0 and _l_stable_step(i, n, tau, h, rp):
                    _commit_l_stable(i, n, tau, h, wk[WK_M, i], t, rp, mem)
                rp[i, RP_Y] = wk[WK_Y, i]
                rp[i, RP_GAPN] = wk[WK_OGAP, i]
        # -- events at the new node: contacts (by gap or at engage_time), then the located ones ----------
        nev0 = nev
        changed = False
        for i in range(R):
            if ri[i, RI_ENGAGED] != 0:
                continue
            hit = False
            if not math.isnan(rp[i, RP_ENGAGE]):
                hit = abs(t[n1] - rp[i, RP_ENGAGE]) <= tol_t or t[n1] > rp[i, RP_ENGAGE]
                rp[i, RP_GREF] = x[n1]
            else:
                for c in range(nc):
                    if cand[CA_TYPE, c] == _C_CONTACT and cand[CA_ROD, c] == i and cand[CA_HIT, c] != 0:
                        hit = True
                rp[i, RP_GREF] = rp[i, RP_GAP]
            if hit:
                nev = _engage(i, n1, cfg, nodes, rp, ri, soe, mem, rout, ev_t, ev_kind, ev_rod, nev, True)
                ever_contact = True
                changed = changed or (rp[i, RP_NOMEM] != 0.0 and rp[i, RP_KIND] == KIND_KV)
        stop_hit = False
        if any_hit:
            nev, jumped, stop_hit = _apply_hits(n1, nc, cfg, nodes, rp, ri, mem, rout, cand, ev_t, ev_kind, ev_rod, nev)
            changed = changed or jumped
        F = 0.0
        for i in range(R):
            F += f[i, n1]
        done = False
        if stop_hit:
            changed = True
            nev, s, q_now, activated, approach_ended, stuck, done = _stop(n1, F, s, activated, approach_ended,
                                                                          ever_contact, cfg, nodes, rout, rp,
                                                                          ri, ev_t, ev_kind, ev_rod, nev)
            if done:
                status = ST_CAPTURE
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
        if adaptive and (any_hit or changed or stuck or nev != nev0):
            # an event at node n1 (a contact, a located event, a jump of a or a stop): the velocity's error
            # estimate starts afresh after it, with the horizon of the rods now in contact
            t_ev = t[n1]
            a2_last = -1.0
            theta_v = _v_horizon(rp, ri)
        any_contact = False
        for i in range(R):
            any_contact = any_contact or ri[i, RI_CONTACT] != 0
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
            rp[i, RP_F] = f[i, n1]
            rp[i, RP_CONTACT] = 1.0 if ri[i, RI_CONTACT] != 0 else 0.0
        # -- fast memory: fold intervals older than h into the exponential modes -------------------------
        if use_soe:
            for i in range(R):
                if ri[i, RI_ENGAGED] == 0 or rp[i, RP_NOMEM] != 0.0 or n1 - ri[i, RI_START] < n_direct:
                    continue
                while ri[i, RI_PIDX] + 1 <= n1 and t[n1] - t[ri[i, RI_PIDX] + 1] >= win * (1.0 - 1e-9):
                    p = ri[i, RI_PIDX]
                    dtp = t[p + 1] - t[p]
                    g0 = mR[i, p]
                    g1 = mL[i, p + 1]
                    jd = -1
                    uniform = abs(dtp - rp[i, RP_HU]) <= 1e-10 * rp[i, RP_HU]
                    if levels and not uniform:
                        jd = _level(dtp, h)   # a ladder step other than the current one
                    if uniform:
                        # the modes past RI_K_E wait (_materialize): their value is this interval's alone
                        for l in range(ri[i, RI_K_E]):
                            U[i, l] = uni_E[i, l] * U[i, l] + uni_P0[i, l] * g0 + uni_P1[i, l] * g1
                        if ri[i, RI_K_E] < ri[i, RI_K]:
                            ri[i, RI_LAZY] = p + 1
                    elif jd >= 0:
                        _materialize(i, mem, ri, soe)
                        # its update from the level's rows
                        row = _level_row(i, jd, h, ri, soe)
                        for l in range(ri[i, RI_K]):
                            U[i, l] = (soe[row + LV_E, i, l] * U[i, l] + soe[row + LV_P0, i, l] * g0
                                       + soe[row + LV_P1, i, l] * g1)
                    else:
                        _materialize(i, mem, ri, soe)
                        for l in range(ri[i, RI_K]):
                            z = lam[i, l] * dtp
                            p0, p1 = phi_coeffs(z)
                            U[i, l] = decay(z) * U[i, l] + dtp * (p0 * g0 + p1 * g1)
                    ri[i, RI_PIDX] = p + 1
        # -- graded steps after a contact: move each rod's graded mesh past node n1 ----------------------
        for i in range(R):
            while ri[i, RI_AG_ON] != 0 and (_ag_node(rp[i, RP_AG_TC], rp[i, RP_AG_T], ri[i, RI_AG_K] + 1.0,
                                                     ri[i, RI_AG_M], rp[i, RP_AG_R]) <= t[n1] + tol_t):
                ri[i, RI_AG_K] += 1
                if ri[i, RI_AG_K] >= ri[i, RI_AG_M]:
                    ri[i, RI_AG_ON] = 0
            if ri[i, RI_GR_ON] == 0:
                continue
            if adaptive:
                # a step of the layer (not the one that ended where the layer starts) reached the graded step
                # (t_n + tau - t_n rounds tau by ~1e-16 t_n: a fine step far from t = 0 is only equal to tol_t)
                g_step = _level_below(rp[i, RP_GR_STEP], h)
                reached = t[n] >= rp[i, RP_GR_NEXT] - tol_t and tau >= g_step * (1.0 - 1e-9) - tol_t
            else:
                reached = t[n1] >= rp[i, RP_GR_NEXT] - tol_t
            if reached:
                rp[i, RP_GR_STEP] *= rp[i, RP_GR_RATIO]
            if adaptive:
                # ... and at least the graded step a fixed-step layer has at this time, first + (ratio - 1) (t - t0):
                # steps shorter than the cap (held short by the tolerance) never reached it, so the layer never
                # ended, and an unresolved rod kept its first-order L-stable steps (tau <= BE_MAX dt) for good
                rp[i, RP_GR_STEP] = max(rp[i, RP_GR_STEP], (rp[i, RP_GR_RATIO] - 1.0) * (t[n1] - rp[i, RP_GR_NEXT]))
            if reached or adaptive:
                if rp[i, RP_GR_STEP] >= h:
                    ri[i, RI_GR_ON] = 0
                    rp[i, RP_UNRESOLVED] = 0.0
                elif not adaptive:
                    rp[i, RP_GR_NEXT] = t[n1] + rp[i, RP_GR_STEP]
            if (adaptive and rp[i, RP_UNRESOLVED] != 0.0 and rp[i, RP_UNRESOLVED] != n1 + 1.0
                    and rp[i, RP_GR_STEP] > BE_MAX_ADAPTIVE * h):
                # the layer's graded step has passed BE_MAX_ADAPTIVE dt: its L-stable steps (m constant, first
                # order) are over, however short the tolerance holds the steps (_l_stable_step reads the step,
                # tau <= BE_MAX dt: a slider slipping through the layer kept every step that short and x drifted
                # by 90 times the tolerance at rtol = 1e-9)
                rp[i, RP_UNRESOLVED] = 0.0
        if adaptive and use_soe and tau_next != rp[0, RP_HU] and tau_next >= win:
            # error-controlled steps: the next steps are tau_next long; their uniform weights, once (a level's
            # SOE update from its rows)
            jn = _level(tau_next, h) if levels else -1
            if jn >= 0:
                _init_level(jn, h, rp, ri, soe, mem)
            else:
                _init_uniform(tau_next, rp, ri, soe, mem)
        n = n1
    if nev > ev_t.size:
        status = ST_EVENT_OVERFLOW
    return n, min(nev, ev_t.size), status


SIGNATURES = {
    "_illinois": "i8 f8 f8 f8 i8 f8 b1 f8 F1 F2 F2 I2 F3 F3 F2 I1 I2",
    "_zener1_step": "f8 f8 f8 f8 f8 f8 f8 b1",
    "_history": "i8 f8 i8 f8 b1 F1 F2 I2 F3 F3 i8 i8",
    "_init_uniform": "f8 F2 I2 F3 F3",
    "_init_level": "i8 f8 F2 I2 F3 F3",
    "_commit_l_stable": "i8 i8 f8 f8 f8 F1 F2 F3",
    "_level_row": "i8 i8 f8 I2 F3",
    "_engage": "i8 i8 F1 F2 F2 I2 F3 F3 F3 F1 I1 I1 i8 b1",
    "_event_at_node": "i8 i8 F1 F2 F2 I2 F3 F3 F3 I2 F1 I1 I1 i8",
    "_apply_hits": "i8 i8 F1 F2 F2 I2 F3 F3 I2 F1 I1 I1 i8",
    "_stop": "i8 f8 f8 b1 b1 b1 F1 F2 F3 F2 I2 F1 I1 I1 i8",
    "_psi": "i8 f8 f8 f8 f8 f8 f8 f8 f8 f8 f8",
    "_v_horizon": "F2 I2",
    "_materialize": "i8 F3 I2 F3",
}
"""The argument types run_pt2 calls its helpers with (``fraccrash._jit.signature`` codes), for compiling
them ahead of it: a wrong entry only costs a second compilation (the test suite checks there is none)."""
CHILD_HELPERS = ["_illinois"]
"""Compiled by a child process the first time (about half the helpers' compilation, with _trial inside
_illinois); the others (``OWN_HELPERS``) meanwhile in the calling process."""
OWN_HELPERS = ["_materialize", "_zener1_step", "_level_row", "_history", "_init_uniform", "_init_level", "_engage",
               "_event_at_node", "_apply_hits", "_stop", "_psi", "_commit_l_stable", "_v_horizon"]
"""Compiled first here: _trial's two callees, which the child then finds in the cache (it needs them only
after starting up and typing part of _trial; if it gets there first it compiles them itself)."""
