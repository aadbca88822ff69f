"""Parameter identification: least squares of the simulated block displacement against measured points.

The objective is the paper's, eqs. (28) and (37): SSE = sum_i (x(t_i; p) - x_i)^2, unweighted. A dataset
may measure the velocity or the acceleration instead (crash-test pulses, :mod:`fraccrash.pulse.fitdata`):
the same sum over that quantity (:func:`model_series`).

Model evaluation at the data times (:func:`model_displacement`). The simulation runs on its grid up to
the last data time and x is interpolated linearly between grid points (an O(dt^2) error, below the
scheme's own O(dt)). The core stops at the end of the impact; beyond it we continue honestly:

* after a capture the block is at rest and stays there (x held);
* after a separation no rod touches the wall and the block moves freely under the dry friction if it is
  active (x'' = mu for v < 0, until it stops, then rest), else at constant speed. A separated rod is
  not allowed to catch up with the wall again (the core ends the impact there too).

Admissible parameters (restrictions (5): tau_x > tau_f >= 0, eps > 0; 0 < alpha <= 1; mu >= 0) are
enforced by reparametrisation, so the optimiser works in a box:

* ``tau_x``, ``eps``: log coordinates within bounds;
* ``tau_f``: the ratio r = tau_f / tau_x in [0, 0.999], so tau_f < tau_x whatever tau_x becomes;
* ``alpha``, ``mu``, ``gap``, ``engage_time``: linear coordinates within bounds.

Search, with :func:`scipy.optimize.least_squares` (trust-region reflective, finite-difference Jacobian):

1. exploration: :data:`EXPLORE_ITERATIONS` iterations from every start: the model's own values, any
   given ``extra_starts``, and Latin-hypercube points around them drawn from
   ``numpy.random.default_rng(seed)`` (the same seed gives the same fit), optionally at a coarser step
   ``explore_dt`` (the landscape's shape barely depends on dt; the cost falls with dt^2);
2. continuation: the :data:`KEEP` best run to convergence (then the :data:`FINE_KEEP` best again at
   ``dt`` if the exploration was coarse);
3. a tight polish of the best. The result is never above the SSE of the given starting points.
Default scheme ``pt2`` (:data:`FIT_SCHEME`): second order, and it puts a grid node at every event, so
x(t_i) is continuous in a free ``engage_time``; ``gl`` (first order) is continuous too. The ``paper``
scheme snaps the engagement to the grid, which makes x(t_i) a staircase in it (flat within a step, a jump
at each grid point) on which a gradient-based fit stalls; with ``paper`` the fit therefore interpolates
linearly between the solutions at the two neighbouring grid-aligned engagement times
(:func:`_blend_engagement`): continuous, exact on the grid, at twice the cost. A free ``gap`` gets no
such treatment.

Uncertainty, from the Jacobian J of the residuals in the natural parameters at the optimum:
sigma^2 = SSE / dof, Cov = sigma^2 (J^T J)^-1, stderr = sqrt(diag Cov), ci95 = p +- t_{0.975,dof} stderr,
correlation = Cov_ij / (stderr_i stderr_j). dof = (number of points with t > 0) - (free parameters):
a point at t = 0 is fixed by the initial condition x(0) = 0 (eq. 9) and carries no information.
These are linearised (Wald) estimates; the optional profile likelihood checks them.

Goodness of fit: NRMSE = RMSE / (max(x_data) - min(x_data)) with RMSE = sqrt(SSE / n) over all n points;
AIC = n ln(SSE / n) + 2 k and BIC = n ln(SSE / n) + k ln n (Gaussian errors of unknown common variance,
additive constants dropped; k = number of free parameters), AICc = AIC + 2 k (k + 1) / (n - k - 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from types import MappingProxyType
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy import optimize, stats

from ..data import QUANTITIES, Dataset
from ..errors import InputError
from ..events import EventKind, Script, classify
from ..model import Model
from ..result import SimulationResult
from ..units import SIUnits
from ..rheology import check_finite
from ..schemes import get_scheme
from ..simulate import simulate

Progress = Callable[[int, int], None]
"""Progress callback: (units done, units in total)."""

RATIO_MAX = 0.999
"""Upper bound of r = tau_f / tau_x: restriction (5) wants tau_f < tau_x strictly."""
CORRELATION_WARN = 0.95
"""|correlation| above which a pair of parameters is reported as strongly correlated."""
MU_PLAUSIBLE = 1.0
"""The largest dimensionless friction (q / (m g)) that tyre-road contact can give, roughly."""
PROFILE_THRESHOLD = float(stats.chi2.ppf(0.95, 1))
"""Likelihood-ratio threshold of a 95% profile interval, chi2_1(0.95) = 3.84."""

DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "alpha": (0.05, 1.0),
    "tau_x": (1e-3, 1e4),
    "eps": (1e-3, 1e3),
    "mu": (0.0, 20.0),
    "yield_force": (1e-2, 1e3),
    "hardening": (0.0, 1e3),
}
"""Default bounds by field; ``tau_f`` is bounded through r in [0, RATIO_MAX], ``gap`` by [0, max x_data],
``engage_time`` by [0, max t_data]."""

EXPLORE_ITERATIONS = 10
"""Iterations of the exploration stage from each start."""
KEEP = 3
"""How many of the best explored starts are run to convergence before the polish."""
FINE_KEEP = 2
"""With a coarse ``explore_dt``: how many of the converged coarse fits are converged again at ``dt``."""

FIT_SCHEME = "pt2"
"""The fits' default scheme: the library's most accurate, second order with every event a grid node, so
x(t_i) is smooth in a free engage_time or gap (see the module docstring)."""
GRID_SNAPPED = frozenset({"paper"})
"""Schemes that snap an engagement time to the grid: fits blend two grid-aligned runs for them."""

NRMSE_DEFINITION = "NRMSE = RMSE / (max(x_data) - min(x_data)), RMSE = sqrt(SSE / n)"
"""The definition of the NRMSE, repeated wherever it is shown."""


# -- model evaluation at data times -------------------------------------------------------------------
def model_displacement(model: Model, t: np.ndarray, *, scheme: str | None = FIT_SCHEME,
                       dt: float | None = None) -> tuple[np.ndarray, SimulationResult]:
    """x(t) of ``model`` at the times ``t`` (see the module docstring for what happens after the impact)."""
    return model_series(model, t, "displacement", scheme=scheme, dt=dt)


def model_series(model: Model, t: np.ndarray, quantity: str = "displacement", *,
                 scheme: str | None = FIT_SCHEME, dt: float | None = None) -> tuple[np.ndarray, SimulationResult]:
    """The block's displacement, velocity or acceleration (dimensionless) at the times ``t``."""
    t = np.asarray(t, dtype=float)
    h = model.simulation.dt if dt is None else dt
    res = simulate(model, scheme=scheme, dt=h, t_end=_t_end(model, t, h))
    approach_ended = res.event_time(EventKind.APPROACH_END) is not None
    if quantity not in QUANTITIES:
        raise InputError("quantity", f"must be one of {', '.join(QUANTITIES)}, got {quantity!r}")
    return _extend(model, t, res.t, res.x, res.a, res.script, approach_ended, quantity), res


def _t_end(model: Model, t: np.ndarray, h: float) -> float:
    return max(float(t.max()), *(r.engage_time or 0.0 for r in model.rods)) + 2.0 * h


def _extend(model: Model, t: np.ndarray, tg: np.ndarray, xg: np.ndarray, ag: np.ndarray, script: Script,
            approach_ended: bool, quantity: str = "displacement") -> np.ndarray:
    """The grid solution's displacement, velocity or acceleration at ``t``, continued after the impact.

    The velocity is the second-order difference of x over the nodes (the Grünwald-Letnikov schemes'
    own ``v`` is the forward difference, eq. 23_1, half a step off); x and a are interpolated linearly.
    Only the requested quantity is computed (this is the fit's inner loop).
    """
    keep = np.r_[True, np.diff(tg) > 0]  # a repeated node (an event at a node) would divide by zero
    tg, xg, ag = tg[keep], xg[keep], ag[keep]
    tl = float(tg[-1])
    after = t > tl
    free_flight = bool(after.any()) and script is Script.SEPARATION
    vg = None
    if quantity == "velocity" or free_flight:
        vg = np.gradient(xg, tg, edge_order=2) if tg.size > 2 else np.full_like(xg, 1.0)
    out = np.interp(t, tg, {"displacement": xg, "velocity": vg, "acceleration": ag}[quantity])
    if not after.any():
        return out
    s = t[after] - tl
    if not free_flight:  # capture: at rest for good (an unfinished run always covers t: t_end > max t)
        out[after] = float(xg[-1]) if quantity == "displacement" else 0.0
        return out
    xl, vl = float(xg[-1]), float(vg[-1])
    fr = model.friction
    on = fr.active == "always" or (fr.active == "after-approach" and approach_ended)
    decel = math.copysign(fr.mu, vl) if (on and fr.mu > 0 and vl != 0) else 0.0  # sliding until it stops
    stop = abs(vl) / fr.mu if decel else math.inf
    sm = np.minimum(s, stop)
    if quantity == "displacement":
        out[after] = xl + vl * sm - 0.5 * decel * sm**2
    elif quantity == "velocity":
        out[after] = vl - decel * sm
    else:
        out[after] = np.where(s < stop, -decel, 0.0)
    return out


def _displacement_fast(model: Model, t: np.ndarray, scheme: str | None, h: float,
                       quantity: str = "displacement") -> np.ndarray:
    """:func:`model_series` without building a SimulationResult (the fit's inner loop).

    Calls the scheme directly through the scheme interface (:mod:`fraccrash.schemes.base`), skipping
    the energy account and the phase labels nobody reads here.
    """
    raw = get_scheme(scheme).integrate(model, h, _t_end(model, t, h))
    script = classify(raw.events, tuple(r.name for r in model.rods))
    approach_ended = any(e.kind is EventKind.APPROACH_END for e in raw.events)
    return _extend(model, t, raw.t, raw.x, raw.a, script, approach_ended, quantity)


@dataclass(frozen=True)
class Evaluation:
    """A model's misfit on a dataset."""

    sse: float
    """Sum of squared residuals, eqs. (28)/(37)."""
    nrmse: float
    """RMSE / (max(x_data) - min(x_data))."""
    rmse: float
    """sqrt(SSE / n)."""
    x_model: np.ndarray
    """Model displacement at the data times."""
    result: SimulationResult
    """The simulation behind it."""


def evaluate(model: Model, data: Dataset, *, scheme: str | None = FIT_SCHEME,
             dt: float | None = None) -> Evaluation:
    """SSE and NRMSE of ``model`` on ``data`` (no fitting)."""
    xm, res = model_series(model, data.t, data.quantity, scheme=scheme, dt=dt)
    sse = float(np.sum((xm - data.x) ** 2))
    rmse = math.sqrt(sse / len(data))
    return Evaluation(sse=sse, nrmse=rmse / data.x_range if data.x_range > 0 else math.nan, rmse=rmse,
                      x_model=xm, result=res)


# -- parametrisation ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Coord:
    name: str
    kind: str          # "lin", "log" or "ratio"
    lo: float          # coordinate bounds
    hi: float
    ref: str | None = None   # ratio: the tau_x it multiplies


class _Space:
    """The box the optimiser sees, and the map back to dotted parameters."""

    def __init__(self, model: Model, data: Dataset, free: Sequence[str],
                 bounds: Mapping[str, tuple[float, float]] | None):
        names = model.parameter_names()
        free = list(free)
        if not free:
            raise InputError("--free", "give at least one free parameter")
        seen = set()
        for name in free:
            if name in seen:
                raise InputError("--free", f"{name} given twice")
            seen.add(name)
            if name not in names:  # the rule atlas's --vary follows too: a name with no effect is an error
                try:
                    model.check_effective(name, "--free")
                except InputError as exc:
                    raise InputError("--free", f"{exc.rule} (parameters of this model: {', '.join(names)})") from None
        user = dict(bounds or {})
        for key, b in user.items():
            if key not in free:
                raise InputError("--bound", f"{key} is not a free parameter")
            if len(b) != 2:
                raise InputError("--bound", f"{key}: give (lo, hi)")
            lo, hi = (check_finite(f"--bound {key}", v) for v in b)
            if not lo < hi:
                raise InputError("--bound", f"{key}: need lo < hi, got {lo:g}:{hi:g}")
            user[key] = (lo, hi)
        self.model = model
        self.free = tuple(free)
        coords = []
        for name in free:
            owner, key = name.split(".")
            if key == "tau_f":
                ref = f"{owner}.tau_x"
                lo, hi = 0.0, RATIO_MAX
                if name in user:
                    if ref in seen:
                        raise InputError("--bound", f"{name} cannot be bounded while {ref} is free too: it is "
                                         f"fitted as the ratio tau_f/tau_x in [0, {RATIO_MAX}] (restriction 5)")
                    tx = model.value(ref)
                    lo, hi = max(0.0, user[name][0] / tx), min(RATIO_MAX, user[name][1] / tx)
                    if not lo < hi:
                        raise InputError("--bound", f"{name}: the range must lie in [0, tau_x) = [0, {tx:g})")
                coords.append(_Coord(name, "ratio", lo, hi, ref))
                continue
            if key in ("alpha", "tau_x", "eps", "mu", "yield_force", "hardening"):
                lo, hi = user.get(name, DEFAULT_BOUNDS[key])
            elif key == "gap":
                lo, hi = user.get(name, (0.0, float(data.x.max())))
            else:  # engage_time
                lo, hi = user.get(name, (0.0, float(data.t.max())))
            if key == "alpha" and not (0 < lo and hi <= 1):
                raise InputError("--bound", f"{name}: alpha bounds must lie in (0, 1]")
            if key in ("mu", "gap", "engage_time", "hardening") and lo < 0:
                raise InputError("--bound", f"{name}: must be >= 0")
            if key == "tau_x" and f"{owner}.tau_f" not in seen:
                lo = max(lo, model.value(f"{owner}.tau_f") / RATIO_MAX)
                if not lo < hi:
                    raise InputError("--bound", f"{name}: must exceed tau_f = {model.value(owner + '.tau_f'):g}")
            if key in ("tau_x", "eps", "yield_force"):
                if lo <= 0:
                    raise InputError("--bound", f"{name}: must be > 0")
                coords.append(_Coord(name, "log", math.log(lo), math.log(hi)))
            else:
                coords.append(_Coord(name, "lin", lo, hi))
        self.coords = tuple(coords)
        self.lo = np.array([c.lo for c in coords])
        self.hi = np.array([c.hi for c in coords])

    def values(self, theta: np.ndarray) -> dict[str, float]:
        """Dotted parameter values of a coordinate vector."""
        out: dict[str, float] = {}
        for c, th in zip(self.coords, theta):
            if c.kind == "log":
                out[c.name] = math.exp(th)
            elif c.kind == "lin":
                out[c.name] = float(th)
        for c, th in zip(self.coords, theta):
            if c.kind == "ratio":
                out[c.name] = float(th) * out.get(c.ref, self.model.value(c.ref))
        return out

    def theta(self, values: Mapping[str, float]) -> np.ndarray:
        """Coordinates of dotted values (clipped into the box)."""
        full = {n: self.model.value(n) for n in self.free} | dict(values)
        th = []
        for c in self.coords:
            v = full[c.name]
            if c.kind == "log":
                th.append(math.log(v))
            elif c.kind == "lin":
                th.append(v)
            else:
                th.append(v / full.get(c.ref, self.model.value(c.ref)))
        return np.clip(np.array(th, dtype=float), self.lo, self.hi)

    def jacobian_to_natural(self, theta: np.ndarray) -> np.ndarray:
        """D with D[i, j] = d p_i / d theta_j (invertible in the box)."""
        vals = self.values(theta)
        p = len(self.coords)
        D = np.zeros((p, p))
        index = {c.name: j for j, c in enumerate(self.coords)}
        for i, c in enumerate(self.coords):
            if c.kind == "log":
                D[i, i] = vals[c.name]
            elif c.kind == "lin":
                D[i, i] = 1.0
            else:
                tx = vals.get(c.ref, self.model.value(c.ref))
                D[i, i] = tx
                if c.ref in index:  # tau_f = r exp(theta_x)
                    D[i, index[c.ref]] = theta[i] * tx
        return D

    def sample(self, theta0: np.ndarray, k: int, rng: np.random.Generator) -> list[np.ndarray]:
        """k start points: a Latin hypercube in a box around theta0 (log coordinates: a decade each way)."""
        if k <= 0:
            return []
        lo, hi = self.lo.copy(), self.hi.copy()
        logr = np.zeros(len(self.coords), dtype=bool)
        for j, c in enumerate(self.coords):
            if c.kind == "log":
                lo[j] = max(lo[j], theta0[j] - math.log(10.0))
                hi[j] = min(hi[j], theta0[j] + math.log(10.0))
            elif c.kind == "ratio" and hi[j] > max(lo[j], 1e-4):
                logr[j] = True   # tiny ratios matter as much as large ones: sample log r
                lo[j], hi[j] = math.log(max(lo[j], 1e-4)), math.log(hi[j])
            elif c.name == "friction.mu":
                hi[j] = min(hi[j], max(2.0 * theta0[j], 5.0))
        u = stats.qmc.LatinHypercube(d=len(self.coords), seed=rng).random(k)
        pts = lo + u * (hi - lo)
        pts[:, logr] = np.exp(pts[:, logr])
        return [np.clip(p, self.lo, self.hi) for p in pts]


# -- results ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Profile:
    """Profile likelihood of one free parameter: the others refitted at each fixed value."""

    name: str
    """The profiled quantity: the parameter, or ``<rod>.tau_f/tau_x`` (the ratio r) when tau_f is fitted
    through r with tau_x free."""
    values: tuple[float, ...]
    """Fixed values (natural units), increasing."""
    sse: tuple[float, ...]
    """Refitted SSE at each value."""
    delta: tuple[float, ...]
    """n ln(SSE / SSE_min): the likelihood-ratio statistic (chi2_1 under the usual asymptotics)."""
    ci95: tuple[float | None, float | None]
    """Where delta crosses chi2_1(0.95) = 3.84 on each side; None where it never does within the bounds."""

    @property
    def flat(self) -> bool:
        """True when the profile never rises above the threshold on either side: not identifiable."""
        return self.ci95[0] is None and self.ci95[1] is None

    def as_dict(self) -> dict:
        """Plain JSON-ready data (the ``profile`` entries of fit.json)."""
        return {"values": list(self.values), "sse": list(self.sse), "delta": list(self.delta),
                "ci95": list(self.ci95), "flat": self.flat}


@dataclass(frozen=True)
class FitResult:
    """The outcome of :func:`fit`. Immutable; mappings are read-only and hold plain floats."""

    free: tuple[str, ...]
    """Free parameters, dotted names, in the order given."""
    params: Mapping[str, float]
    """Fitted values of the free parameters (dimensionless)."""
    stderr: Mapping[str, float]
    """Standard errors from the Jacobian (NaN when dof <= 0 or J^T J is singular)."""
    ci95: Mapping[str, tuple[float, float]]
    """Wald 95% intervals p +- t_{0.975,dof} stderr."""
    correlation: Mapping[str, Mapping[str, float]]
    """Correlation matrix of the estimates."""
    sse: float
    """Sum of squared residuals at the optimum."""
    nrmse: float
    """RMSE / (max(x_data) - min(x_data))."""
    aic: float
    """n ln(SSE/n) + 2k."""
    aicc: float
    """AIC + 2k(k+1)/(n-k-1) (NaN when n - k - 1 <= 0)."""
    bic: float
    """n ln(SSE/n) + k ln n."""
    n: int
    """Number of data points."""
    dof: int
    """Points with t > 0 minus free parameters."""
    nfev: int
    """Model evaluations in total (Jacobians included)."""
    warnings: tuple[str, ...]
    """Sentences about bounds, correlations, identifiability and plausibility."""
    model: Model
    """The model with the fitted values."""
    scheme: str
    """Scheme used."""
    dt: float
    """Time step used."""
    seed: int
    """Seed of the multi-start stage."""
    start_sse: tuple[float, ...]
    """SSE reached from each start (the model's own values first, then ``extra_starts``, then the drawn
    points): after the exploration stage at ``explore_dt`` if given, else after the exploration or, for
    the starts that were continued, after convergence."""
    t: np.ndarray
    """Data times (read-only)."""
    x_data: np.ndarray
    """Data displacement (read-only)."""
    x_fit: np.ndarray
    """Fitted displacement at the data times (read-only)."""
    profiles: Mapping[str, Profile] | None = None
    """Profile likelihoods, when requested."""
    data_source: str = ""
    """Where the data came from."""
    quantity: str = "displacement"
    """What was fitted: the block's displacement, velocity or acceleration (``x_data``/``x_fit`` hold it)."""
    data_units: SIUnits | None = None
    """The SI scales of the data, when it came in SI (SSE and parameters are then also given in SI)."""

    def __post_init__(self) -> None:
        # accept plain dicts and arrays; store read-only views (and rebuild them after unpickling)
        ro = lambda m: MappingProxyType(dict(m))  # noqa: E731
        object.__setattr__(self, "free", tuple(self.free))
        for name in ("params", "stderr", "ci95"):
            object.__setattr__(self, name, ro(getattr(self, name)))
        object.__setattr__(self, "correlation", ro({k: ro(v) for k, v in self.correlation.items()}))
        if self.profiles is not None:
            object.__setattr__(self, "profiles", ro(self.profiles))
        for name in ("t", "x_data", "x_fit"):
            object.__setattr__(self, name, _ro(np.array(getattr(self, name), dtype=float)))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "start_sse", tuple(self.start_sse))

    def _si(self) -> dict:
        """The SI view of fit.json: parameters (a tau in s^alpha, a stiffness in N/m, ...) and the SSE."""
        u = self.data_units
        scale = {"displacement": u.length, "velocity": u.velocity, "acceleration": u.acceleration}[self.quantity]
        unit = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}[self.quantity]
        names = list(self.model.parameter_names())
        params = dict(_si_value(n, self.model.value(n), self.model, u) for n in names)
        return {"si": {"params": params, "free": [_si_value(n, 0.0, self.model, u)[0] for n in self.free],
                       "sse": self.sse * scale**2, "rmse": math.sqrt(self.sse / self.n) * scale, "unit": unit,
                       "mass_kg": u.mass, "v0_m_s": u.v0, "g_m_s2": u.g}}

    def __reduce__(self):
        state = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in ("params", "stderr", "ci95"):
            state[name] = dict(state[name])
        state["correlation"] = {k: dict(v) for k, v in self.correlation.items()}
        state["profiles"] = None if self.profiles is None else dict(self.profiles)
        return (_rebuild_fit, (state,))

    def as_dict(self) -> dict:
        """Plain JSON-ready data (NaN -> None); the content of fit.json."""
        return {
            "params": dict(self.params),
            "stderr": {k: _none(v) for k, v in self.stderr.items()},
            "ci95": {k: [_none(a), _none(b)] for k, (a, b) in self.ci95.items()},
            "correlation": {k: {j: _none(r) for j, r in row.items()} for k, row in self.correlation.items()},
            "sse": self.sse, "nrmse": _none(self.nrmse), "nrmse_definition": NRMSE_DEFINITION,
            "aic": _none(self.aic), "aicc": _none(self.aicc), "bic": _none(self.bic),
            "n": self.n, "dof": self.dof, "nfev": self.nfev, "warnings": list(self.warnings),
            "free": list(self.free), "scheme": self.scheme, "dt": self.dt, "seed": self.seed,
            "start_sse": list(self.start_sse), "data": self.data_source, "units": "dimensionless",
            "quantity": self.quantity,
            **(self._si() if self.data_units is not None else {}),
            "residuals": {"t": self.t.tolist(), "x_data": self.x_data.tolist(), "x_fit": self.x_fit.tolist()},
            **({"profile": {k: p.as_dict() for k, p in self.profiles.items()}} if self.profiles else {}),
        }


def _si_value(name: str, value: float, model: Model, units: SIUnits) -> tuple[str, float]:
    """A dotted dimensionless parameter in SI (eqs. 6, 16): (SI name, value)."""
    owner, key = name.split(".")
    if owner == "friction":
        return name, value
    alpha = model.rod(owner).alpha
    if key in ("tau_x", "tau_f"):
        return f"{name}_s^alpha", units.tau_to_si(value, alpha)
    if key == "eps":
        return f"{owner}.stiffness_n_m", units.eps_to_stiffness(value)
    if key == "gap":
        return f"{name}_m", value * units.length
    if key == "engage_time":
        return f"{name}_s", value * units.time
    if key == "yield_force":
        return f"{name}_n", value * units.force
    if key == "hardening":
        return f"{name}_n_m", units.eps_to_stiffness(value)
    return name, value


def _rebuild_fit(state: dict) -> FitResult:
    return FitResult(**state)


def _none(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def information_criteria(sse: float, n: int, k: int) -> tuple[float, float, float]:
    """(AIC, AICc, BIC) of a least-squares fit (see the module docstring)."""
    ll = n * math.log(max(sse, 1e-300) / n)
    aic = ll + 2 * k
    aicc = aic + 2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.nan
    return aic, aicc, ll + k * math.log(n)


# -- the fit ------------------------------------------------------------------------------------------
def fit(model: Model, data: Dataset, free: Sequence[str], *, scheme: str | None = FIT_SCHEME,
        dt: float | None = None, bounds: Mapping[str, tuple[float, float]] | None = None, seed: int = 0,
        starts: int = 8, profile: bool = False, extra_starts: Sequence[Mapping[str, float]] = (),
        explore_dt: float | None = None, progress: Progress | None = None) -> FitResult:
    """Fit the ``free`` parameters of ``model`` to ``data`` (dimensionless) by bounded least squares.

    ``starts`` is the number of multi-start points (the model's own values are the first; the others
    are drawn with ``seed``); ``extra_starts`` adds given points (dotted values) to them. Returns the
    polished best fit with its Jacobian statistics and, with ``profile=True``, a profile likelihood
    per free parameter. ``explore_dt`` runs the exploration stage with a coarser step (cheaper; the
    continuation and the polish always use ``dt``). The fit never ends above the SSE of the model's own
    values.
    """
    scheme = get_scheme(scheme).name
    h = model.simulation.dt if dt is None else check_finite("dt", dt)
    if not h > 0:
        raise InputError("dt", f"must be > 0, got {h:g}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError("seed", f"must be a whole number >= 0, got {seed!r}")
    if not isinstance(starts, int) or starts < 1:
        raise InputError("--starts", f"must be an integer >= 1, got {starts!r}")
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
            return _displacement_fast(m, data.t, scheme, step, data.quantity) - data.x
        return _blend_engagement(m, values, engage, data.t, scheme, step, data.quantity) - data.x

    def coarse(theta: np.ndarray) -> np.ndarray:
        return residual(theta, h_explore)

    rng = np.random.default_rng(seed)
    theta0 = space.theta({})
    pts = [theta0] + [space.theta(s) for s in extra_starts] + space.sample(theta0, starts - 1, rng)
    n_profile = 16 * p if profile else 0
    keep = min(KEEP, len(pts))
    total = len(pts) + keep + n_profile
    done = 0

    def tick(k: int = 1) -> None:
        nonlocal done
        done += k
        if progress:
            progress(min(done, total), total)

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
    informative = int(np.count_nonzero(data.t > 0))
    dof = informative - p
    warnings: list[str] = []
    cov = _covariance(Jn, sse, dof, warnings, data)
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
    x_fit = r_opt + data.x
    aic, aicc, bic = information_criteria(sse, n, p)
    rmse = math.sqrt(sse / n)
    return FitResult(
        free=names, params={k: float(values[k]) for k in names},
        stderr={k: float(se[i]) for i, k in enumerate(names)},
        ci95={k: (values[k] - tq * se[i], values[k] + tq * se[i]) for i, k in enumerate(names)},
        correlation={a: {b: float(corr[i, j]) for j, b in enumerate(names)} for i, a in enumerate(names)},
        sse=sse, nrmse=rmse / data.x_range if data.x_range > 0 else math.nan, aic=aic, aicc=aicc, bic=bic,
        n=n, dof=dof, nfev=counter[0], warnings=tuple(warnings), model=fitted,
        scheme=scheme, dt=h, seed=seed, start_sse=tuple(start_sse),
        t=data.t, x_data=data.x, x_fit=x_fit, profiles=profiles, data_source=data.source, quantity=data.quantity,
        data_units=data.units)


def _blend_engagement(model: Model, values: Mapping[str, float], engage: list[str], t: np.ndarray,
                      scheme: str | None, h: float, quantity: str = "displacement") -> np.ndarray:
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
        x += weight * _displacement_fast(model.with_values(fixed), t, scheme, h, quantity)
    return x


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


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


def _covariance(J: np.ndarray, sse: float, dof: int, warnings: list[str], data: Dataset) -> np.ndarray | None:
    if np.any(data.t <= 0):
        warnings.append("the data point at t = 0 is fixed by the initial condition x(0) = 0 (eq. 9) and carries "
                        "no information about the parameters; it is not counted in the degrees of freedom.")
    if dof <= 0:
        warnings.append(f"no degrees of freedom left (dof = {dof}): the fit interpolates the data and no "
                        f"uncertainty can be estimated.")
        return None
    JtJ = J.T @ J
    s = np.linalg.svd(J, compute_uv=False)
    if s.size == 0 or s[-1] <= 1e-10 * s[0]:
        warnings.append("the Jacobian is (nearly) rank-deficient: some parameter combination does not change the "
                        "fit at all (not identifiable); standard errors are unreliable.")
    return sse / dof * np.linalg.pinv(JtJ, rcond=1e-15)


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
    """Profile of coordinate j: 8 values on each side between the optimum and the bound."""
    fracs = (0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)
    others = [k for k in range(theta.size) if k != j]
    pts: list[tuple[float, float]] = []
    best = sse_min
    nf = 0
    floor = max(sse_min, 1e-30)
    for bound in (space.lo[j], space.hi[j]):
        warm = theta.copy()
        for fr in fracs:
            th_j = theta[j] + fr * (bound - theta[j])
            if th_j == theta[j]:
                continue
            if others:
                def sub(z, th_j=th_j):
                    full = np.empty_like(theta)
                    full[j] = th_j
                    full[others] = z
                    return residual(full)
                r = optimize.least_squares(sub, warm[others], bounds=(space.lo[others], space.hi[others]),
                                           method="trf", x_scale="jac", diff_step=1e-7, ftol=1e-10, xtol=1e-10,
                                           max_nfev=50 * len(others))
                nf += r.nfev
                warm[others] = r.x
                s = 2 * float(r.cost)
            else:
                full = theta.copy()
                full[j] = th_j
                res = residual(full)
                s = float(res @ res)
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
                a, b = nat[prev][0], nat[k][0]
                da, db = delta[prev], delta[k]
                cross = a + (PROFILE_THRESHOLD - da) * (b - a) / (db - da) if db != da else b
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


__all__ = ["DEFAULT_BOUNDS", "Evaluation", "FitResult", "NRMSE_DEFINITION", "Profile", "evaluate", "fit",
           "information_criteria", "model_displacement", "model_series"]
