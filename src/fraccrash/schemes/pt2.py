"""Scheme ``pt2``: second-order product-trapezoidal integration on an event-fitted grid, fast memory.

The same model as ``gl`` (section 2; per-rod memory from the rod's own contact t_c, unilateral
contact as a complementarity problem at every node, a separated rod relaxing under its own law with
its memory kept and re-contacting, set-valued Coulomb friction (14), the run ending at capture or
when every rod has left the wall after the approach), discretised at second order:

* **Rod law, integral form.** Applying the Riemann-Liouville integral I^alpha (from t_c, where
  y = f = 0, so RL = Caputo) to eq. (8) gives the second-kind Volterra equation
  ``tau_f f = eps tau_x y + I^alpha (eps y - f)`` (tau_f > 0). I^alpha is taken by product-trapezoidal
  quadrature: the integrand is linear between grid nodes and integrated exactly against the kernel
  (t - s)^(alpha-1)/Gamma(alpha), on any nonuniform grid. At a new node this is
  (tau_f + c0) f = eps (tau_x + c0) y + H, c0 = h^alpha/Gamma(alpha + 2), H the known history
  (0 < alpha < 1).
* **Standard Zener (alpha = 1, tau_f > 0).** The ODE f + tau_f f' = eps (y + tau_x y'), no memory. In
  contact, while dt / tau_f <= 1e3, by the trapezoidal rule (with the trapezoidal mechanics it is the
  trapezoidal rule of the whole linear system); for dt / tau_f >= 1e4 by exact integration of the
  relaxation within the step for the compression the mechanics implies (y' linear, y quadratic): an
  exponential integrator, L-stable, tending to the Kelvin-Voigt law as tau_f -> 0; in between the two are
  blended smoothly, so x is continuous in tau_f and dt. Separated, by the trapezoidal rule.
* **Fractional Kelvin-Voigt (tau_f = 0).** The integral form degenerates into a first-kind Abel
  equation, whose trapezoidal discretisation has a parasitic root at -1 (undamped for alpha = 1, an
  oscillating force that would fake separations). The law is used in derivative form instead,
  f = eps (y + tau_x I^(1-alpha) y'), with y' = v (the Newmark velocity) while in contact, the
  trapezoidal derivative of y while separated, and I^(1-alpha) by the same product rule (nothing at all
  for alpha = 1). For alpha < 1 the force behaves like (t - t_c)^(1-alpha) after each contact and
  re-contact; the steps follow t_c + T (k/M)^r there (T = KV_GRADE_T, r = 2/(2 - alpha), every step
  <= dt), which keeps x second order.
* **Mechanics**: trapezoidal / average-acceleration Newmark (beta = 1/4, gamma = 1/2), implicit:
  with f_i = max(0, A_i (x_{n+1} - g_i) + B_i) (complementarity, eq. 26/32 in integral form) the
  equation for x_{n+1} is piecewise linear and increasing; it is solved exactly by sorting the rods'
  breakpoints. Coulomb friction is constant between events. With trapezoidal work integrals the energy
  account closes to rounding.
* **Events on the grid.** Each step is taken tentatively; the event functions (gap x - g for a rod
  not yet engaged; the free-end gap of every engaged rod, whose sign change is separation or
  re-contact; the velocity for approach end, stick and reversal, and -s v / tau in a step that starts at
  rest and slips along s) are evaluated on the step map tau -> state(t_n + tau), and the earliest sign
  change is located by the Illinois method to 1e-13 of the step; the step is then re-taken to that
  instant (an event within EVENT_AT_NODE = 1e-12 dt of the step's start happens at its node: a shorter step is
  rounding), so every event time is a grid node (engage_time is a node by construction) and friction
  never acts along the motion. At a velocity zero the static condition |F| <= mu decides capture (the
  run stops) or slip in the direction of -F.
* **Plastic sliders** (issue 11; ``Rod.yield_force``, ``Rod.hardening``): a rod's compression is
  y = y_ve + p, the Zener law acting on y_ve. Within a step the locked trial f_tr = A (x - g - p_n) + B
  gives the slip dp = max(0, f_tr - f_y - H p_n)/(A + H), so each rod's force stays a monotone piecewise-
  linear function of x_{n+1} (one more breakpoint, at its yield force) and the step is solved exactly as
  above. Yield onset (f_tr reaching f_y + H p) and yield end (p' = 0, from the quadratic through p_{n-1},
  p_n, p_{n+1}; bisection) are events located like the others, so both are grid nodes; order 2 (tested
  against an independent alpha = 1 hybrid reference). A stiff rod whose slider can yield inside its
  contact layer gets graded steps that scale with dt (below), so the yield there converges too.
* **Stiff rods.** A rod whose relaxation time t_r = tau_f^(1/alpha) is below the step (the paper's
  short rod, tau_f = 1e-4 at beta = 0.95; 5e-7 in the classical model) has a boundary layer after each
  contact, re-contact and friction switch; the steps there grow geometrically from
  max(theta t_r, GRADE_FLOOR dt) (ratio ``grade_ratio``) to the nominal step. For a rod with a slider that
  can yield in the layer (theta t_r < dt < t_r; a bound on the force the layer can reach, _yield_in_layer) they
  grow from theta dt with ratio 1 + (ratio - 1) dt / t_r instead: a yield inside the layer turns the layer's
  error into a plastic set that stays, so that error must fall with dt. Every rod keeps its own law
  whatever t_r (no switch to the tau_f -> 0 limit: for small alpha the "layer" has a t^-alpha tail and
  the limit is a different law). An alpha = 1 Kelvin-Voigt rod damps the block at the rate eps tau_x: its
  layers are graded the same way with t_r = 1 / (eps tau_x) (in a step with eps tau_x tau > 2 the
  trapezoidal mechanics flips the velocity's sign and the damper's force would fake a separation).
* **Fast memory** (:mod:`fraccrash.fractional.soe`): history older than one nominal step is carried
  by a sum-of-exponentials compression of the kernel (relative error ``soe_tol`` on [dt, t_end]),
  updated exactly for the piecewise-linear integrand: O(K) per step, K ~ 40, O(N K) per run.
  ``memory="direct"`` keeps the exact product-trapezoidal sums (O(N^2)).

* **Error-controlled stepping** (``rtol``, ``atol``): the step is accepted when the trapezoidal mechanics'
  local error in x, tau^3 a' / 12 with a' = (a_{n+1} - a_n) / tau, is at most (atol + rtol |x|) tau (per
  unit time, so that the global error is proportional to the tolerance), the velocity's local error
  tau^3 a'' / 12 times how long it stays in x (min(1, 1/omega), omega the block's natural frequency on the
  rods in contact; a'' over equal steps, outside stiff rods' graded layers: _pt2_kernel._v_error) too, and a
  slipping slider's plastic set its own local error tau^2 |dp'| / 6 (x is smooth while it slips); a rejected
  step is redone shorter (and the next step does not grow),
  dt is the first and largest step, every step lies on the ladder dt 2^(-j/8) (each mode's update over a
  ladder step is computed once, and kept for later runs: LADDER_CACHE_SIZE), the events are nodes as with
  fixed steps and the graded steps after a stiff contact cap the step (docs/numerics.md, "Error-controlled
  stepping", has the measured errors).

Order 2 in dt for x(t) over the whole impact, events included, for every admissible rod
(docs/numerics.md has the measured orders). For a rod whose layer no step resolves
(theta t_r < GRADE_FLOOR dt), the graded steps shorter than BE_MAX dt take m constant over the step, the
history keeps those intervals constant, and the first product-trapezoidal step after them starts from m
extrapolated to its node (``_pt2_kernel._commit_l_stable``), so an unresolved contact does not excite the
product-trapezoidal relaxation's parasitic root near -alpha (its force is second order too); such a
layer that starts loaded (a friction switch or re-contact, y != 0) starts at the step where rounding in
f = A y + B is 1e-6 of the force (NOISE_FLOOR), not at GRADE_FLOOR dt, where it faked separations.
After a contact the solution has (t - t_c)^(1+alpha) terms; the
product-trapezoidal error for them is O(h^2 t^(2 alpha - 1)), singular in f but integrable, so x keeps
order 2. Output: the grid is the nominal grid k dt plus the event and grading nodes; v, a are nodal
values (a is the value right after the node where friction or a Kelvin-Voigt force jumps;
``forces_left`` holds the forces' left limits there).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict

import numpy as np

from .._jit import compile_on_two_cores
from ..errors import InputError
from ..fractional.soe import soe_kernel
from ..model import Model, expected_steps
from . import _pt2_kernel as K
from ._codes import FRICTION_CODES, STATUS, decode_events
from .base import RawTrajectory, Scheme, register_scheme

MAX_EVENTS = 4096
MEMORY_MODES = ("soe", "direct")
ADAPTIVE_WINDOW = 2.0 ** -20
"""Error-controlled runs fold history older than this times dt into the SOE modes (fixed steps: dt), so the
directly summed window stays a step or two long when the steps are short (docs/numerics.md has the measured
trade-off: more modes, 3-7 % per run, against 0.2 ms a step in a long window)."""
LADDER_CACHE_SIZE = 8
"""Error-controlled runs keep the SOE array of this many (dt, rods' kernels) per thread between runs: its
step-ladder rows (the modes' exact update over each level's step, filled as levels are used) are the same
for every run with the same dt, kernels and window, so a sweep or a fit over other parameters computes them
once (issue 14). The run's own rows (the first N_SOE) are zeroed before each run."""
_LADDER = threading.local()


def _ladder_soe(key: tuple, shape: tuple[int, int, int]) -> np.ndarray:
    """The SOE array (``shape``) of an error-controlled run with ``key``, kept for the next such run (per
    thread, so no two runs share one; the last LADDER_CACHE_SIZE keys)."""
    cache = getattr(_LADDER, "arrays", None)
    if cache is None:
        cache = _LADDER.arrays = OrderedDict()
    arr = cache.get(key)
    if arr is None or arr.shape != shape:
        arr = np.zeros(shape)
        cache[key] = arr
        while len(cache) > LADDER_CACHE_SIZE:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return arr


_PARAM_COLUMNS = [K.RP_KIND, K.RP_KA, K.RP_RGA, K.RP_NOMEM, K.RP_TAU_X, K.RP_TAU_F, K.RP_EPS, K.RP_FY, K.RP_HARD,
                  K.RP_GAP, K.RP_ENGAGE, K.RP_TREL, K.RP_ALPHA]
"""The rp columns the wrapper fills, in the order of its per-rod parameter rows."""
_RI_COLUMNS = [K.RI_K, K.RI_HAS_SL, K.RI_KV_FRAC]
"""The ri columns the wrapper fills: SOE modes, slider, fractional Kelvin-Voigt."""
_CF_COLUMNS = [K.CF_H, K.CF_T_END, K.CF_MU, K.CF_FRICTION, K.CF_USE_SOE, K.CF_N_DIRECT, K.CF_THETA, K.CF_RATIO,
               K.CF_KV_T, K.CF_RTOL, K.CF_ATOL, K.CF_WIN]
"""The settings the wrapper fills, in its order (every one of the kernel's N_CF)."""


def _event_buffers() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's event buffers (times, kinds, rods; MAX_EVENTS long), kept per thread: the kernel writes
    events 0 .. count - 1 and reads none, and the wrapper decodes those before the next run, so they need
    neither allocating nor zeroing for every run (a fit makes thousands)."""
    bufs = getattr(_LADDER, "events", None)
    if bufs is None:
        bufs = _LADDER.events = (np.zeros(MAX_EVENTS), np.zeros(MAX_EVENTS, dtype=np.int64),
                                 np.zeros(MAX_EVENTS, dtype=np.int64))
    return bufs


def integrate_pt2(model: Model, dt: float, t_end: float, *, memory: str = "soe", soe_tol: float = 1e-12,
                  n_direct: int = 16, grade: bool = True, grade_theta: float = 0.1,
                  grade_ratio: float = 1.3, rtol: float = 0.0, atol: float = 0.0) -> RawTrajectory:
    """Run scheme ``pt2`` on ``model`` (see the module docstring for the method and the options).

    ``memory``: ``"soe"`` (fast, default) or ``"direct"`` (exact product-trapezoidal sums);
    ``soe_tol``: relative kernel tolerance of the fast memory; ``n_direct``: nodes of a rod's
    history summed directly before its memory is compressed; ``grade``: graded steps after contacts
    of stiff rods, from ``grade_theta`` t_r with ratio ``grade_ratio``; ``rtol``, ``atol`` (both 0: fixed
    steps): error-controlled steps, ``dt`` the first and the largest (checked by the caller,
    :func:`fraccrash.model.check_tolerances`).

    The first call in a process whose numba cache holds no compiled kernel compiles it, part of it in a
    short-lived child process on a second core (``fraccrash._jit.compile_on_two_cores``); later calls and
    processes load it from the cache.
    """
    if memory not in MEMORY_MODES:
        raise InputError("memory", f"must be one of {', '.join(MEMORY_MODES)}, got {memory!r}")
    if not 1e-15 < soe_tol < 1e-2:
        raise InputError("soe_tol", f"must be in (1e-15, 1e-2), got {soe_tol!r}")
    if not grade_ratio > 1.0 or not grade_theta > 0.0:
        raise InputError("grade_ratio", "need grade_ratio > 1 and grade_theta > 0")
    dt = float(dt)
    t_end = float(t_end)
    rods = model.rods
    R = len(rods)
    # history older than win is folded into the SOE modes: one nominal step with fixed steps; with error-
    # controlled steps (shorter than dt) ADAPTIVE_WINDOW dt, so the directly summed window stays a few steps
    adaptive = rtol > 0.0 or atol > 0.0
    win = ADAPTIVE_WINDOW * dt if adaptive else dt
    # one pass over the rods, in Python scalars (a call's set-up is part of every fit and atlas evaluation)
    params, soes, rod_ints = [], [], []
    fine_steps = 0.0
    for r in rods:
        alpha, tau_f = r.alpha, r.tau_f
        # Every rod is integrated with its own law. tau_f > 0, alpha = 1: the exact relaxation within the step
        # (KIND_ZENER1); tau_f > 0, alpha < 1: the product-trapezoidal integral form (KIND_ZENER); tau_f = 0:
        # the Kelvin-Voigt derivative form (KIND_KV). No rod is switched to another law (issue 9).
        kind = (K.KIND_ZENER1 if alpha == 1.0 else K.KIND_ZENER) if tau_f > 0.0 else K.KIND_KV
        ka = alpha if kind == K.KIND_ZENER else 1.0 - alpha
        # Kelvin-Voigt with 1 - alpha < 1e-10: I^(1-alpha) is the identity to that accuracy (and its kernel
        # could not be compressed): the alpha = 1 form. The alpha = 1 Zener rod has no memory either.
        nomem = (kind == K.KIND_KV and 1.0 - alpha < 1e-10) or kind == K.KIND_ZENER1
        if not grade or (kind == K.KIND_KV and not nomem):
            trel = -1.0   # no grading, or a fractional Kelvin-Voigt rod (its own algebraic grading, KV_GRADE_T)
        elif kind == K.KIND_KV:
            # an alpha = 1 Kelvin-Voigt rod damps the block at the rate eps tau_x (unit mass): in a step with
            # eps tau_x tau > 2 the trapezoidal mechanics flips the velocity's sign (its factor
            # (1 - c tau / 2) / (1 + c tau / 2)), so the damper's force eps tau_x v turned negative and logged a
            # separation and a re-contact at the contact instant. The contact layer is graded on 1 / (eps tau_x)
            trel = 1.0 / (r.eps * r.tau_x)
        else:
            trel = tau_f ** (1.0 / alpha)
        fy = math.inf if r.yield_force is None else float(r.yield_force)
        params.append([kind, ka, 0.0 if nomem else 1.0 / math.gamma(ka), float(nomem), r.tau_x, tau_f, r.eps, fy,
                       0.0 if r.hardening is None else r.hardening, math.nan if r.gap is None else r.gap,
                       math.nan if r.engage_time is None else r.engage_time, trel, alpha])
        sk = None if nomem else soe_kernel(float(ka), win * (1.0 - 1e-8), t_end + 2 * dt, soe_tol)
        soes.append(sk)
        rod_ints.append((0 if sk is None else sk.size, int(fy < math.inf), int(kind == K.KIND_KV and not nomem)))
        if fy < math.inf and trel > dt and grade_theta * trel < dt:
            # a slider rod's dt-scaled graded layer (_grade_layer) has ~ln(1/theta) t_r / ((ratio - 1) dt) steps
            fine_steps += math.log(1.0 / grade_theta) * trel / ((grade_ratio - 1.0) * dt)
    Kmax = max([1] + [k[0] for k in rod_ints])
    # the kernel's named arrays (layouts at the top of _pt2_kernel): settings, rod parameters, SOE modes
    cfg = np.zeros(K.N_CF)
    cfg[_CF_COLUMNS] = (dt, t_end, float(model.friction.mu), FRICTION_CODES[model.friction.active],
                        float(memory == "soe"), int(n_direct), float(grade_theta), float(grade_ratio),
                        K.KV_GRADE_T if grade else 0.0, float(rtol), float(atol), win)
    nsteps = max(1, int(math.ceil(t_end / dt - 1e-9)))
    extra = 256 + 64 * R + int(8 * fine_steps)
    if adaptive:
        # error-controlled steps are shorter than dt: room for model.expected_steps, so that the run is rarely
        # redone with a larger grid (at most 2e6 nodes ahead: beyond, the grid grows on overflow)
        extra += int(min(expected_steps(dt, t_end, rtol, atol) - t_end / dt, 2e6))
    compile_on_two_cores(K.run_pt2, K.__name__, K.SIGNATURES, K.CHILD_HELPERS, K.OWN_HELPERS)
    while True:
        cap = nsteps + 2 + extra
        # zeros: the kernel's state starts at zero and is changed by the run, so every attempt starts afresh
        rp = np.zeros((R, K.N_RP))
        rp[:, _PARAM_COLUMNS] = params
        ri = np.zeros((R, K.N_RI), dtype=np.int64)
        ri[:, _RI_COLUMNS] = rod_ints
        if adaptive and memory == "soe":
            # error-controlled runs: the SOE array with the step ladder's rows (see _ladder_soe)
            ladder_key = (dt, win, t_end, soe_tol, tuple(None if sk is None else p[1] for sk, p in zip(soes, params)))
            soe = _ladder_soe(ladder_key, (K.N_SOE + K.N_LV * K.N_LEVELS, R, Kmax))
            soe[: K.N_SOE] = 0.0
        else:
            soe = np.zeros((K.N_SOE, R, Kmax))
        for i, sk in enumerate(soes):
            if sk is not None:
                soe[K.SOE_LAM, i, : sk.size] = sk.lam
                soe[K.SOE_W, i, : sk.size] = sk.w
        wk = np.zeros((K.N_WK, R))
        wk[K.WK_BY] = np.inf
        nodes = np.zeros((K.N_ND, cap))
        rout = np.zeros((K.N_RO, R, cap))
        phase = np.zeros(cap, dtype=np.int8)
        ev_t, ev_kind, ev_rod = _event_buffers()
        sp = np.zeros(K.N_SP)
        last, nev, status = K.run_pt2(cfg, rp, ri, soe, np.zeros((2, R, cap)), wk, np.zeros(2 * R, dtype=np.int64),
                                      np.zeros((K.N_CA, 3 * R + 1), dtype=np.int64), np.zeros(3 * R + 1),
                                      nodes, rout, phase, ev_t, ev_kind, ev_rod, sp)
        if status != K.ST_NODE_OVERFLOW:
            break
        extra *= 4
    m = last + 1
    # two copies of the run's part of the grid (each array a contiguous row of one), not one copy per array
    t, x, v, a, q = nodes[:, :m].copy()
    f, fl, pl = rout[:, :, :m].copy()
    events = decode_events(model, ev_t, ev_kind, ev_rod, nev)
    return RawTrajectory(t=t, x=x, v=v, a=a, forces=f, forces_left=fl, friction=q, phase=phase[:m].copy(),
                         events=events, status=STATUS[status], plastic=pl if any(k[1] for k in rod_ints) else None,
                         rejected=int(sp[K.SP_REJECTED]),
                         error_estimate=float(sp[K.SP_ERR_X]) if adaptive else math.nan)


@register_scheme
class PT2Scheme(Scheme):
    """Second-order product-trapezoidal scheme with events on the grid and fast memory (module docstring)."""

    name = "pt2"
    order = 2.0
    description = "second-order product-trapezoidal + Newmark, events located inside the step, SOE fast memory"
    # trapezoidal mechanics and trapezoidal work integrals conserve the account to rounding (<= 1.1e-13 measured)
    energy_tolerance = 1e-9
    supports_slider = True
    supports_tolerance = True

    def __init__(self, memory: str = "soe", soe_tol: float = 1e-12, grade: bool = True, *, n_direct: int = 16,
                 grade_theta: float = 0.1, grade_ratio: float = 1.3) -> None:
        # the options of integrate_pt2, reachable through simulate(model, scheme=PT2Scheme(...))
        self.memory = memory
        self.soe_tol = soe_tol
        self.grade = grade
        self.n_direct = n_direct
        self.grade_theta = grade_theta
        self.grade_ratio = grade_ratio

    def integrate(self, model: Model, dt: float, t_end: float, *, rtol: float = 0.0,
                  atol: float = 0.0) -> RawTrajectory:
        return integrate_pt2(model, dt, t_end, memory=self.memory, soe_tol=self.soe_tol, grade=self.grade,
                             n_direct=self.n_direct, grade_theta=self.grade_theta, grade_ratio=self.grade_ratio,
                             rtol=rtol, atol=atol)
