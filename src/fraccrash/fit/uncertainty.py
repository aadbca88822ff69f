"""Uncertainty of a fit: the Jacobian, the covariance and its warnings, and the profile likelihoods.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import optimize, stats

from ..data import Dataset
from .result import Profile
from .space import RATIO_MAX, _Space

PROFILE_THRESHOLD = float(stats.chi2.ppf(0.95, 1))
"""Likelihood-ratio threshold of a 95% profile interval, chi2_1(0.95) = 3.84."""
NULL_SPACE_RTOL = 1e-10
"""A singular value of the Jacobian (its columns scaled to unit length) at most this fraction of the largest
spans a direction that does not change the fit (the Jacobian's null space)."""
NULL_COMPONENT_TOL = 1e-6
"""A parameter whose component along a null direction exceeds this is undetermined: NaN standard error."""

def _jacobian(fun, theta, lo, hi, f0) -> np.ndarray:
    """Central differences in the coordinates (one-sided at a bound)."""
    J = np.empty((f0.size, theta.size))
    for j in range(theta.size):
        h = 1e-6 * max(1.0, abs(theta[j]))
        up, dn = theta.copy(), theta.copy()
        up[j] = min(theta[j] + h, hi[j])
        dn[j] = max(theta[j] - h, lo[j])
        if up[j] == dn[j]:
            J[:, j] = 0.0
            continue
        fu = fun(up) if up[j] != theta[j] else f0
        fd = fun(dn) if dn[j] != theta[j] else f0
        J[:, j] = (fu - fd) / (up[j] - dn[j])
    return J


def informative(data: Dataset) -> int:
    """The points that carry information about the parameters: x(0) = 0 and v(0) = 1 are the initial
    conditions (eq. 9) whatever the parameters, so a displacement or velocity point at t = 0 does not; an
    acceleration point does (a(0) = -sum f(0) - q(0): -eps tau_x for a Kelvin-Voigt rod)."""
    return len(data) if data.quantity == "acceleration" else int(np.count_nonzero(data.t > 0))


def _covariance(J: np.ndarray, sse: float, dof: int, warnings: list[str], data: Dataset,
                names: Sequence[str] | None = None) -> np.ndarray | None:
    if informative(data) < len(data):
        initial = "v(0) = 1" if data.quantity == "velocity" else "x(0) = 0"
        warnings.append(f"the data point at t = 0 is fixed by the initial condition {initial} (eq. 9) and carries "
                        "no information about the parameters; it is not counted in the degrees of freedom.")
    if dof <= 0:
        warnings.append(f"no degrees of freedom left (dof = {dof}): the fit interpolates the data and no "
                        f"uncertainty can be estimated.")
        return None
    # in columns scaled to unit length: the test and the inverse then do not depend on each parameter's unit or
    # coordinate (in natural units a tau_x of 1837 made its column 1e6 times another's, so the pseudo-inverse
    # cut the direction tau_x and eps share: tau_x NaN, eps +-0.6 %, where both are undetermined)
    norms = np.linalg.norm(J, axis=0)
    dead = ~(norms > 0)
    norms = np.where(dead, 1.0, norms)
    Js = J / norms
    _, s, vt = np.linalg.svd(Js, full_matrices=False)
    cov = sse / dof * np.linalg.pinv(Js.T @ Js, rcond=1e-15) / np.outer(norms, norms)
    cov[dead, :] = math.nan
    cov[:, dead] = math.nan
    if s.size == 0 or s[-1] <= NULL_SPACE_RTOL * s[0] or dead.any():
        # a parameter with a component along a null direction of J can move without changing the fit: the
        # pseudo-inverse would give it a variance of 0 (stderr 0, ci95 [p, p]); it has none, so NaN
        null = s <= NULL_SPACE_RTOL * s[0] if s.size and s[0] > 0 else np.ones(s.size, dtype=bool)
        undetermined = np.any(np.abs(vt[null]) > NULL_COMPONENT_TOL, axis=0) | dead
        cov[undetermined, :] = math.nan
        cov[:, undetermined] = math.nan
        which = (f" ({', '.join(n for n, u in zip(names, undetermined) if u)} undetermined: standard error and "
                 "interval null)" if names is not None and undetermined.any() else "")
        warnings.append("the Jacobian is (nearly) rank-deficient: some parameter combination does not change the "
                        f"fit at all (not identifiable); standard errors are unreliable{which}.")
    return cov


def _bound_warnings(space: _Space, theta: np.ndarray, warnings: list[str]) -> None:
    vals = space.values(theta)
    for j, c in enumerate(space.coords):
        span = c.hi - c.lo
        for side, b in (("lower", c.lo), ("upper", c.hi)):
            if abs(theta[j] - b) <= 1e-6 * max(span, 1e-300):
                if c.kind == "ratio":
                    what = ("tau_f = 0 (the Kelvin-Voigt limit)" if side == "lower"
                            else f"tau_f = {RATIO_MAX} tau_x (restriction 5: tau_f < tau_x)")
                    warnings.append(f"{c.name} = {vals[c.name]:.4g} is at its {side} bound: {what}.")
                else:
                    bound = math.exp(b) if c.kind == "log" else b
                    warnings.append(f"{c.name} = {vals[c.name]:.4g} is at its {side} bound {bound:g}: the optimum "
                                    f"may lie beyond it and the standard error means little.")


def _profile(residual, space: _Space, theta: np.ndarray, j: int, sse_min: float, n: int):
    """Profile of coordinate j: 8 values on each side between the optimum and the bound; each side's 95 %
    crossing is then located by Brent's method between the two sampled values that bracket it (refitting the
    other coordinates at each trial), not interpolated linearly: the profile is far from linear between the
    optimum and a first sample 2 % of the way to a bound, and linear interpolation gave intervals 2 to 3
    times too narrow (coverage 0.77 where the Wald interval had 0.99, found by a tester)."""
    fracs = (0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)
    others = [k for k in range(theta.size) if k != j]
    pts: list[tuple[float, float]] = []
    warm_at: dict[float, np.ndarray] = {float(theta[j]): theta[others].copy()}
    best = sse_min
    nf = 0
    floor = max(sse_min, 1e-30)

    def refit(th_j: float, warm: np.ndarray) -> tuple[float, np.ndarray]:
        nonlocal nf
        if not others:
            full = theta.copy()
            full[j] = th_j
            res = residual(full)
            return float(res @ res), warm

        def sub(z):
            full = np.empty_like(theta)
            full[j] = th_j
            full[others] = z
            return residual(full)
        r = optimize.least_squares(sub, warm, bounds=(space.lo[others], space.hi[others]), method="trf",
                                   x_scale="jac", diff_step=1e-7, ftol=1e-10, xtol=1e-10, max_nfev=50 * len(others))
        nf += r.nfev
        return 2 * float(r.cost), r.x

    for bound in (space.lo[j], space.hi[j]):
        warm = theta[others].copy()
        for fr in fracs:
            th_j = theta[j] + fr * (bound - theta[j])
            if th_j == theta[j]:
                continue
            s, warm = refit(th_j, warm)
            warm_at[float(th_j)] = warm.copy()
            best = min(best, s)
            pts.append((th_j, s))
            if n * math.log(max(s, floor) / floor) > 4 * PROFILE_THRESHOLD:
                break
    pts.append((theta[j], sse_min))
    pts.sort()
    c = space.coords[j]
    nat = [(_natural(space, theta, j, th), s) for th, s in pts]
    delta = [n * math.log(max(s, floor) / floor) for _, s in nat]
    i0 = [k for k, (th, _) in enumerate(pts) if th == theta[j]][0]
    ci = []
    for rng in (range(i0, -1, -1), range(i0, len(pts))):
        cross = None
        prev = i0
        for k in rng:
            if delta[k] >= PROFILE_THRESHOLD:
                a, b = pts[prev][0], pts[k][0]
                warm = warm_at[float(a)]

                def excess(th, warm=warm):
                    nonlocal best
                    s, _ = refit(th, warm)
                    best = min(best, s)
                    return n * math.log(max(s, floor) / floor) - PROFILE_THRESHOLD
                try:
                    th_cross = optimize.brentq(excess, a, b, xtol=1e-4 * abs(b - a), maxiter=30)
                except ValueError:   # the refits disagree with the samples at the ends: keep their bracket
                    th_cross = a + (PROFILE_THRESHOLD - delta[prev]) * (b - a) / (delta[k] - delta[prev])
                cross = _natural(space, theta, j, th_cross)
                break
            prev = k
        ci.append(cross)
    label = f"{c.name}/tau_x" if _profiles_ratio(space, j) else c.name
    prof = Profile(name=label, values=tuple(v for v, _ in nat), sse=tuple(s for _, s in nat),
                   delta=tuple(delta), ci95=(ci[0], ci[1]))
    return prof, best, nf


def _natural(space: _Space, theta: np.ndarray, j: int, th_j: float) -> float:
    if _profiles_ratio(space, j):
        return float(th_j)
    full = theta.copy()
    full[j] = th_j
    return space.values(full)[space.free[j]]


def _profiles_ratio(space: _Space, j: int) -> bool:
    """tau_f fitted as r = tau_f/tau_x with tau_x free: its profile is that of the ratio."""
    c = space.coords[j]
    return c.kind == "ratio" and c.ref in space.free
