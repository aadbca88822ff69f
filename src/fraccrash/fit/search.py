"""The search: multi-start bounded least squares (see :mod:`fraccrash.fit` for the stages).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import optimize, stats

from ..data import Dataset
from ..errors import InputError
from ..model import Model
from ..progress import Progress, ProgressCallback
from ..rheology import check_finite
from ..schemes import Scheme, get_scheme
from .evaluation import FIT_SCHEME, series_values
from .result import FitResult, information_criteria
from .space import _Space
from .uncertainty import _bound_warnings, _covariance, _jacobian, _profile, informative


CORRELATION_WARN = 0.95
"""|correlation| above which a pair of parameters is reported as strongly correlated."""
MU_PLAUSIBLE = 1.0
"""The largest dimensionless friction (q / (m g)) that tyre-road contact can give, roughly."""

EXPLORE_ITERATIONS = 10
"""Iterations of the exploration stage from each start."""
KEEP = 3
"""How many of the best explored starts are run to convergence before the polish."""
FINE_KEEP = 2
"""With a coarse ``explore_dt``: how many of the converged coarse fits are converged again at ``dt``."""
GRID_SNAPPED = frozenset({"paper"})
"""Schemes that snap an engagement time to the grid: fits blend two grid-aligned runs for them."""


# -- the fit ------------------------------------------------------------------------------------------
def fit(model: Model, data: Dataset, free: Sequence[str], *, scheme: str | Scheme | None = FIT_SCHEME,
        dt: float | None = None, bounds: Mapping[str, tuple[float, float]] | None = None, seed: int = 0,
        starts: int = 8, profile: bool = False, extra_starts: Sequence[Mapping[str, float]] = (),
        explore_dt: float | None = None, progress: ProgressCallback | None = None) -> FitResult:
    """Fit the ``free`` parameters of ``model`` to ``data`` (dimensionless) by bounded least squares.

    ``starts`` is the number of multi-start points (the model's own values are the first; the others
    are drawn with ``seed``); ``extra_starts`` adds given points (dotted values) to them. Returns the
    polished best fit with its Jacobian statistics and, with ``profile=True``, a profile likelihood
    per free parameter. ``explore_dt`` runs the exploration stage with a coarser step (cheaper; the
    continuation and the polish always use ``dt``). The fit never ends above the SSE of the model's own
    values, nor of any of ``extra_starts``.

    Parameters
    ----------
    model
        The starting model; its other parameters stay fixed.
    data
        The measured points (:class:`~fraccrash.data.Dataset`): displacement, velocity or acceleration.
    free
        Dotted names of the fitted parameters, e.g. ``("short.tau_x", "friction.mu")``.
    scheme
        Name, class or configured scheme of every evaluation (default ``pt2``).
    dt
        Time step (dimensionless); None: the model's.
    bounds
        ``{name: (lo, hi)}`` replacing the default bounds of free parameters.
    seed
        Seed of the drawn starts (the same seed gives the same fit).
    starts
        Number of starts, the model's own values included (>= 1).
    profile
        Also compute a profile likelihood per free parameter.
    extra_starts
        Further starting points, as dotted values.
    explore_dt
        A coarser step for the exploration stage only.
    progress
        Called with a :class:`~fraccrash.progress.Progress` after each stage's unit of work.

    Returns
    -------
    FitResult
        The fitted values, their uncertainty, the goodness of fit and the warnings.
    """
    method = get_scheme(scheme)  # a name, a class or a configured scheme object
    scheme = method.name
    h = model.simulation.dt if dt is None else check_finite("dt", dt)
    if not h > 0:
        raise InputError("dt", f"must be > 0, got {h:g}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError("seed", f"must be a whole number >= 0, got {seed!r}")
    if not isinstance(starts, int) or starts < 1:
        raise InputError("starts", f"must be an integer >= 1, got {starts!r}")
    space = _Space(model, data, free, bounds)
    n, p = len(data), len(space.free)
    if n < p:
        raise InputError("data", f"{n} rows for {p} free parameters: need at least as many rows", data.source)
    counter = [0]
    h_explore = h if explore_dt is None else check_finite("explore_dt", explore_dt)

    engage = [name for name in space.free if name.endswith(".engage_time")] if scheme in GRID_SNAPPED else []

    def residual(theta: np.ndarray, step: float = h) -> np.ndarray:
        counter[0] += 1
        values = space.values(theta)
        m = model.with_values(values)
        if not engage:
            return series_values(m, data.t, data.quantity, scheme=method, dt=step) - data.values
        return _blend_engagement(m, values, engage, data.t, method, step, data.quantity) - data.values

    def coarse(theta: np.ndarray) -> np.ndarray:
        return residual(theta, h_explore)

    rng = np.random.default_rng(seed)
    theta0 = space.theta({})
    pts = [theta0] + [space.theta(s) for s in extra_starts] + space.sample(theta0, starts - 1, rng)
    n_profile = 16 * p if profile else 0
    keep = min(KEEP, len(pts))
    total = len(pts) + keep + n_profile
    done = 0

    t0 = time.perf_counter()

    def tick(k: int = 1) -> None:
        nonlocal done
        done += k
        if progress:
            progress(Progress(min(done, total), total, time.perf_counter() - t0))

    def solve(x0: np.ndarray, iters: int, tol: float, fun=residual) -> optimize.OptimizeResult:
        # max_nfev counts iterations here: the finite-difference Jacobian's evaluations are not included
        return optimize.least_squares(fun, x0, bounds=(space.lo, space.hi), method="trf", x_scale="jac",
                                      diff_step=1e-7, ftol=tol, xtol=tol, gtol=tol, max_nfev=iters)

    runs = []
    for pt in pts:  # exploration: a few iterations from every start
        runs.append(solve(pt, EXPLORE_ITERATIONS, 1e-8, coarse))
        tick()
    order = sorted(range(len(runs)), key=lambda k: runs[k].cost)
    cont = []
    for k in order[:keep]:  # the most promising are run to convergence
        r = runs[k] if runs[k].status > 0 else solve(runs[k].x, 100, 1e-10, coarse)
        cont.append(r if r.cost <= runs[k].cost else runs[k])
        tick()
    if h_explore != h:  # the best converged coarse fits are converged again at dt
        cont = [solve(r.x, 100, 1e-10) for r in sorted(cont, key=lambda r: r.cost)[:FINE_KEEP]]
    best = min(cont, key=lambda r: r.cost)
    given = pts[:1 + len(extra_starts)]
    given_sse = [float(np.sum(residual(g) ** 2)) for g in given]
    if min(given_sse) < 2 * best.cost:  # never end above a given start (the coarse stage may mislead)
        r = solve(given[int(np.argmin(given_sse))], 100, 1e-10)
        if r.cost < best.cost:
            best = r
    pol = solve(best.x, 30, 1e-14)
    theta = pol.x if pol.cost <= best.cost else best.x
    k_given = int(np.argmin(given_sse))
    if given_sse[k_given] < 2 * min(pol.cost, best.cost):
        # the search from a given start can end above it: trf moves a start on a bound (a Kelvin-Voigt start's
        # tau_f = 0) strictly inside first, and descends from there to a worse point (a two-rod Zener fit ended
        # 3.5 times above the Kelvin-Voigt values it was given): the given start itself is kept then
        theta = given[k_given]
    start_sse = [2 * float(r.cost) for r in runs]
    if h_explore == h:
        for i, k in enumerate(order[:keep]):
            start_sse[k] = 2 * float(cont[i].cost)

    r_opt = residual(theta)
    sse = float(r_opt @ r_opt)
    J = _jacobian(residual, theta, space.lo, space.hi, r_opt)
    D = space.jacobian_to_natural(theta)
    Jn = J @ np.linalg.inv(D)
    values = space.values(theta)
    dof = informative(data) - p
    warnings: list[str] = []
    cov = _covariance(Jn, sse, dof, warnings, data, space.free)
    with np.errstate(invalid="ignore"):
        se = np.sqrt(np.clip(np.diag(cov), 0, None)) if cov is not None else np.full(p, math.nan)
    tq = float(stats.t.ppf(0.975, dof)) if dof > 0 else math.nan
    names = space.free
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se) if cov is not None else np.full((p, p), math.nan)
    np.fill_diagonal(corr, 1.0)
    corr = np.clip(corr, -1.0, 1.0)
    _bound_warnings(space, theta, warnings)
    for i in range(p):
        for j in range(i + 1, p):
            if math.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_WARN:
                warnings.append(f"{names[i]} and {names[j]} are strongly correlated (r = {corr[i, j]:+.3f}): the "
                                f"data determine a combination of them, not each one.")
    for name, v in values.items():
        if name == "friction.mu" and v > MU_PLAUSIBLE:
            warnings.append(f"friction.mu = {v:.3g} is physically implausible: a dimensionless friction force "
                            f"of {v:.3g} m g exceeds what tyre-road contact can give (mu <~ 1); the friction "
                            f"term is absorbing something else (e.g. structural dissipation).")

    profiles = None
    if profile:
        profiles = {}
        for j in range(p):
            prof, best_seen, nf = _profile(residual, space, theta, j, sse, n)
            profiles[names[j]] = prof
            tick(16)
            if prof.flat:
                warnings.append(f"{names[j]} is not identifiable: its profile likelihood stays below the 95% "
                                f"threshold over the whole bound range (flat profile).")
            elif None in prof.ci95:
                side = "lower" if prof.ci95[0] is None else "upper"
                warnings.append(f"{names[j]} is bounded from one side only: its profile stays below the 95% "
                                f"threshold towards the {side} bound.")
            if best_seen < sse * (1 - 1e-6) - 1e-18:
                warnings.append(f"the profile of {names[j]} found a lower SSE ({best_seen:.6g} < {sse:.6g}): "
                                f"the fit is a local optimum; try more starts.")
        tick(total)

    fitted = model.with_values(values)
    fit_values = r_opt + data.values
    aic, aicc, bic = information_criteria(sse, n, p)
    rmse = math.sqrt(sse / n)
    return FitResult(
        free=names, params={k: float(values[k]) for k in names},
        stderr={k: float(se[i]) for i, k in enumerate(names)},
        ci95={k: (values[k] - tq * se[i], values[k] + tq * se[i]) for i, k in enumerate(names)},
        correlation={a: {b: float(corr[i, j]) for j, b in enumerate(names)} for i, a in enumerate(names)},
        sse=sse, nrmse=rmse / data.value_range if data.value_range > 0 else math.nan, aic=aic, aicc=aicc, bic=bic,
        n=n, dof=dof, nfev=counter[0], warnings=tuple(warnings), model=fitted,
        scheme=scheme, dt=h, seed=seed, start_sse=tuple(start_sse),
        t=data.t, data_values=data.values, fit_values=fit_values, profiles=profiles, data_source=data.source,
        quantity=data.quantity, data_units=data.units)


def _blend_engagement(model: Model, values: Mapping[str, float], engage: list[str], t: np.ndarray,
                      scheme: str | Scheme | None, h: float, quantity: str = "displacement") -> np.ndarray:
    """x(t) made continuous in the free engagement times by interpolating between grid-aligned ones.

    For schemes in :data:`GRID_SNAPPED` a contact is processed at the first grid point after it, so
    x(t_i) jumps each time an engagement time crosses a grid point and is flat in between. Evaluating
    at the neighbouring grid times T_n = n h and T_n + h and interpolating linearly (multilinearly for
    several rods) gives an objective that is continuous and exact at grid points, at twice the cost.
    """
    corners: list[tuple[float, dict[str, float]]] = [(1.0, {})]
    for name in engage:
        T = values[name]
        n = math.floor(T / h + 1e-9)
        w = min(max(T / h - n, 0.0), 1.0)
        nxt = []
        for weight, fixed in corners:
            if w < 1.0 - 1e-12:
                nxt.append((weight * (1.0 - w), fixed | {name: n * h}))
            if w > 1e-12:
                nxt.append((weight * w, fixed | {name: (n + 1) * h}))
        corners = nxt
    x = np.zeros_like(t, dtype=float)
    for weight, fixed in corners:
        x += weight * series_values(model.with_values(fixed), t, quantity, scheme=scheme, dt=h)
    return x
