"""Sum-of-exponentials (SOE) compression of the Riemann-Liouville kernel, for fast memory.

The fractional integral I^alpha g(t) = int_0^t k(t - s) g(s) ds has the kernel
k(t) = t^(alpha-1) / Gamma(alpha). For t in [delta, T] it is replaced by

    k(t) ~ sum_l w_l exp(-lambda_l t),        |k(t) - sum| <= tol k(t)   (relative, verified),

so the part of the history older than delta is carried by K modes
U_l(t) = int_0^t exp(-lambda_l (t - s)) g(s) ds, each updated in O(1) per step on any grid (nonuniform
included): O(N K) per run instead of O(N^2).

Construction (the integral representation k(t) = sin(pi alpha)/pi int_0^inf exp(-t s) s^(-alpha) ds,
with s = e^u):

* u > u_L = ln(c/T): the trapezoidal rule in u, exponentially convergent (the integrand is analytic in
  the strip |Im u| < pi/2); truncated where exp(-delta e^u) is below the tolerance;
* u <= u_L: the (infinite, geometric) trapezoidal tail is a discrete measure on [0, c/T] whose modes
  are nearly constant on [0, T]; it is replaced by its Gauss quadrature (Lanczos on the measure),
  a handful of modes, exact up to exp(-t lambda) ~ polynomial degree 2m - 1.

The step Delta u and the number of Gauss modes are chosen by checking the relative error on a dense
logarithmic grid of [delta, T] (the tolerance is met there, not just estimated). alpha = 1 is exact
with one mode (lambda = 0, w = 1). Typical size: 30-60 modes for tol = 1e-12 and T/delta = 1e3..1e6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._jit import njit


@dataclass(frozen=True)
class SOE:
    """A sum-of-exponentials approximation of t^(alpha-1)/Gamma(alpha) on [delta, T]."""

    alpha: float
    """Order of the fractional integral."""
    delta: float
    """Smallest argument for which the approximation holds."""
    T: float
    """Largest argument for which the approximation holds."""
    tol: float
    """Requested relative tolerance."""
    lam: np.ndarray
    """Exponents lambda_l >= 0."""
    w: np.ndarray
    """Weights w_l > 0."""
    error: float
    """Maximum relative error measured on the check grid."""

    @property
    def size(self) -> int:
        """Number of modes K."""
        return int(self.lam.size)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """The approximation at ``t``."""
        t = np.asarray(t, dtype=float)
        return np.exp(-np.multiply.outer(t, self.lam)) @ self.w


def rl_kernel(alpha: float, t: np.ndarray) -> np.ndarray:
    """The exact kernel t^(alpha-1)/Gamma(alpha)."""
    return np.asarray(t, dtype=float) ** (alpha - 1.0) / math.gamma(alpha)


class _Lanczos:
    """Gauss quadratures of the discrete measure sum_k w_k delta(x_k), by Lanczos (reorthogonalised), extended
    on demand: the m-point rule needs the first m steps, which do not depend on how many follow, so trying
    m = 4, 6, 8, ... costs the largest m's steps once instead of every m's from the start."""

    def __init__(self, x: np.ndarray, w: np.ndarray, m_max: int) -> None:
        self.x = x
        self.total = w.sum()
        self.m_max = min(m_max, x.size)
        self.Q = np.zeros((self.m_max, x.size))
        self.Q[0] = np.sqrt(w / self.total)
        self.a = np.zeros(self.m_max)
        self.b = np.zeros(max(self.m_max - 1, 0))
        self.done = 0       # steps taken: a[:done], and b[:done] where a next row was built
        self.stop = None    # the step count where the measure's support ran out (b ~ 0)

    def gauss(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        """The m-point rule (nodes, weights) (fewer points if the support has fewer)."""
        m = min(m, self.x.size)
        Q, a, b = self.Q, self.a, self.b
        j = self.done
        while j < m and self.stop is None:
            z = self.x * Q[j]
            a[j] = Q[j] @ z
            z -= Q[: j + 1].T @ (Q[: j + 1] @ z)
            z -= Q[: j + 1].T @ (Q[: j + 1] @ z)
            if j + 1 < self.m_max:
                b[j] = np.linalg.norm(z)
                if b[j] < 1e-300:
                    self.stop = j + 1
                else:
                    Q[j + 1] = z / b[j]
            j += 1
        self.done = j
        if self.stop is not None and self.stop < m:
            m = self.stop
        J = np.diag(a[:m]) + np.diag(b[: m - 1], 1) + np.diag(b[: m - 1], -1)
        nodes, vecs = np.linalg.eigh(J)
        return np.clip(nodes, 0.0, None), self.total * vecs[0] ** 2


def _measure(alpha: float, delta: float, T: float, du: float, c: float, tol: float):
    """The trapezoidal rule's modes at step du: (lam_lo, w_lo), the discrete measure of u <= u_L that the Gauss
    rule replaces, and (lam_hi, w_hi), the modes kept as they are."""
    beta = 1.0 - alpha  # exact in floating point for alpha in [1/2, 1]
    # sin(pi alpha) = sin(pi beta): take the argument nearer 0, which keeps full relative precision
    # (alpha -> 1 and alpha -> 0 both occur: Zener rods with alpha ~ 1, Kelvin-Voigt kernels of order 1 - alpha)
    pref = math.sin(math.pi * min(alpha, beta)) / math.pi
    uL = math.log(c / T)
    umax = math.log((math.log(1.0 / tol) + 8.0) / delta)
    n_hi = max(1, int(math.ceil((umax - uL) / du)))
    u_hi = uL + du * np.arange(1, n_hi + 1)
    lam_hi = np.exp(u_hi)
    w_hi = pref * du * np.exp(beta * u_hi)
    # trapezoidal tail u_L, u_L - du, ...: geometric weights, truncated where they are negligible
    nk = int(math.ceil((math.log(1.0 / tol) + 20.0) / (beta * du))) + 2
    # ... or where the rates are negligible: modes with lambda T <= 1e-3 tol act as constants on [delta, T],
    # so lumping the rest at the last node costs <= 1e-3 tol relative. Without this cap nk grows like
    # 1/(1 - alpha): alpha = 1 - 1e-6 would need ~1e8 nodes (a fit driving alpha to its bound 1 did that).
    nk = min(nk, int(math.ceil((math.log(c / (1e-3 * tol))) / du)) + 2)
    u_lo = uL - du * np.arange(0, nk)
    lam_lo = np.exp(u_lo)
    w_lo = pref * du * np.exp(beta * u_lo)
    # the remaining infinite tail sum_{k>=nk}: lumped at lambda ~ its smallest node (negligible size)
    rest = pref * du * math.exp(beta * (uL - du * nk)) / -math.expm1(-beta * du)  # no cancellation as beta -> 0
    w_lo[-1] += rest
    return lam_lo, w_lo, lam_hi, w_hi


GAUSS_SIZES = (4, 6, 8, 10, 12, 16)
"""The Gauss rule sizes tried for the slow modes, smallest first."""


@lru_cache(maxsize=64)
def _check_grid(delta: float, T: float) -> np.ndarray:
    """The dense logarithmic grid of [delta, T] on which the tolerance is checked (read-only, shared)."""
    n = int(60 * max(1.0, math.log10(T / delta))) + 60
    grid = np.geomspace(delta, T, n)
    grid.flags.writeable = False
    return grid


@lru_cache(maxsize=256)
def _soe_cached(alpha: float, delta: float, T: float, tol: float) -> SOE:
    if alpha == 1.0:
        return SOE(alpha, delta, T, tol, np.zeros(1), np.ones(1), 0.0)
    tt = _check_grid(delta, T)
    exact = rl_kernel(alpha, tt)
    best = None
    du = math.pi**2 / (math.log(1.0 / tol) + 3.0)
    for _ in range(40):
        lam_lo, w_lo, lam_hi, w_hi = _measure(alpha, delta, T, du, 2.0, tol)
        lanczos = _Lanczos(lam_lo, w_lo, GAUSS_SIZES[-1])
        e_hi = np.exp(-np.multiply.outer(tt, lam_hi))   # the same for every Gauss size
        for m in GAUSS_SIZES:
            lam_g, w_g = lanczos.gauss(m)
            lam, w = np.concatenate([lam_g, lam_hi]), np.concatenate([w_g, w_hi])
            E = np.concatenate([np.exp(-np.multiply.outer(tt, lam_g)), e_hi], axis=1)
            err = float(np.max(np.abs(E @ w - exact) / exact))
            if err <= tol:
                best = SOE(alpha, delta, T, tol, lam, w, err)
                break
        if best is not None:
            break
        du *= 0.85
    if best is None:  # pragma: no cover - tolerances below ~1e-14 are not reachable in double precision
        raise ValueError(f"cannot reach SOE tolerance {tol:g} for alpha={alpha}, [{delta:g}, {T:g}]")
    # drop modes that are dead on [delta, T] and too small ever to matter
    keep = best.w * np.exp(-best.lam * delta) > 1e-3 * tol * float(rl_kernel(alpha, T))
    lam, w = best.lam[keep], best.w[keep]
    # the kept modes' columns of the check matrix, not recomputed (nothing dropped: the error just measured)
    err = best.error if keep.all() else float(np.max(np.abs(E[:, keep] @ w - exact) / exact))
    if err > tol:
        lam, w, err = best.lam, best.w, best.error
    order = np.argsort(lam)
    return SOE(alpha, delta, T, tol, lam[order].copy(), w[order].copy(), err)


def soe_kernel(alpha: float, delta: float, T: float, tol: float = 1e-12) -> SOE:
    """SOE approximation of t^(alpha-1)/Gamma(alpha) on [delta, T] with max relative error <= tol.

    ``0 < alpha <= 1``, ``0 < delta < T``, ``1e-15 < tol < 1``. Results are cached.
    """
    if not 0.0 < alpha <= 1.0:
        raise ValueError(f"alpha must be in (0, 1], got {alpha}")
    if not 0.0 < delta < T:
        raise ValueError(f"need 0 < delta < T, got delta={delta}, T={T}")
    if not 1e-15 < tol < 1.0:
        raise ValueError(f"tol must be in (1e-15, 1), got {tol}")
    return _soe_cached(float(alpha), float(delta), float(T), float(tol))


# -- numerics shared with the stepping kernel (compiled) -------------------------------------------------


EXP_ZERO = 100.0
""":func:`decay` returns exp(-z) as 0.0 for z > EXP_ZERO: a mode decayed that far (e^-100 ~ 3.7e-44) is 27
orders of magnitude below what a double resolves in the sums it enters (2^-53 ~ 1.1e-16), so it changes no
bit of them, and the kernel then skips it (RI_K_UNI, RI_K_E in ``schemes._pt2_kernel``). Before: the fast
modes' exp(-lambda tau) underflowed at nearly every off-ladder step, taking glibc's slow error path (errno,
the SVID handler: 7 % of a run's samples under perf), and the ones between e^-708 and e^-372 made
subnormal products (w e^2, e U), each ~100 cycles: an error-controlled run's uniform steps cost 1.4 times
a fixed-step run's. The runs compared bit for bit with the exact exp (the examples, 80 random models, fixed
and error-controlled steps: see the commit)."""


@njit(inline="always")
def decay(z: float) -> float:
    """exp(-z), z >= 0, without the underflow path (:data:`EXP_ZERO`)."""
    return 0.0 if z > EXP_ZERO else math.exp(-z)


@njit
def phi_coeffs(z: float) -> tuple[float, float]:
    """(phi0, phi1): int_0^1 exp(-z (1 - r)) (1 - r, r) dr, the exact update for a linear interpolant."""
    if z < 0.2:
        # Taylor series: phi0 = sum (-z)^k (k+1) / (k+2)!, phi1 = sum (-z)^k / (k+2)!
        p0 = 0.0
        p1 = 0.0
        term = 0.5
        for k in range(14):
            p0 += term * (k + 1)
            p1 += term
            term *= -z / (k + 3)
        return p0, p1
    e = decay(z)
    p1 = (z - 1.0 + e) / (z * z)
    p0 = (1.0 - e) / z - p1
    return p0, p1


@njit
def soe_merge(U: np.ndarray, lam: np.ndarray, K: int, dt: float, g0: float, g1: float) -> None:
    """Advance the modes U_l over one interval of length dt on which g is linear from g0 to g1."""
    for l in range(K):
        z = lam[l] * dt
        p0, p1 = phi_coeffs(z)
        U[l] = decay(z) * U[l] + dt * (p0 * g0 + p1 * g1)


@njit
def soe_eval(U: np.ndarray, lam: np.ndarray, w: np.ndarray, K: int, lag: float) -> float:
    """sum_l w_l exp(-lambda_l lag) U_l: the SOE history seen ``lag`` after the modes' time."""
    acc = 0.0
    for l in range(K):
        acc += w[l] * decay(lam[l] * lag) * U[l]
    return acc


def soe_history(soe: SOE, t: np.ndarray, g: np.ndarray, t_new: float) -> float:
    """int_{t_0}^{t_last} k(t_new - s) g_lin(s) ds through the SOE (g linear between the nodes ``t``).

    Reference implementation used by the tests; needs t_new - t[-1] >= soe.delta.
    """
    U = np.zeros(soe.size)
    for j in range(len(t) - 1):
        soe_merge(U, soe.lam, soe.size, float(t[j + 1] - t[j]), float(g[j]), float(g[j + 1]))
    return soe_eval(U, soe.lam, soe.w, soe.size, float(t_new - t[-1]))
