"""The outcome of a fit: :class:`FitResult` (immutable, plain data) and the profile likelihoods.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType

import numpy as np

from ..model import Model
from ..units import SIUnits
from .evaluation import NRMSE_DEFINITION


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
        # "quantity" names what was profiled: a tau_f fitted through its ratio to a free tau_x is profiled in
        # that ratio, and its values and ci95 are the ratio's (fit.json gave them under tau_f's name alone)
        return {"quantity": self.name, "values": list(self.values), "sse": list(self.sse), "delta": list(self.delta),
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
    """Informative points (those with t > 0; every point of acceleration data) minus free parameters."""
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
    data_values: np.ndarray
    """The data's values (read-only): displacement, velocity or acceleration (:attr:`quantity`)."""
    fit_values: np.ndarray
    """The fitted model's values of the same quantity at the data times (read-only)."""
    profiles: Mapping[str, Profile] | None = None
    """Profile likelihoods, when requested."""
    data_source: str = ""
    """Where the data came from."""
    quantity: str = "displacement"
    """What was fitted: the block's displacement, velocity or acceleration (``data_values``/``fit_values``)."""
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
        for name in ("t", "data_values", "fit_values"):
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
        si_free = [_si_value(n, 0.0, self.model, u)[0] for n in self.free]
        stderr, ci95 = self._si_uncertainty(si_free, params)
        return {"si": {"params": params, "free": si_free, "stderr": stderr, "ci95": ci95,
                       "sse": self.sse * scale**2, "rmse": math.sqrt(self.sse / self.n) * scale, "unit": unit,
                       "mass_kg": u.mass, "v0_m_s": u.v0, "g_m_s2": u.g}}

    def _si_uncertainty(self, si_free: list[str], params: dict) -> tuple[dict, dict]:
        """Standard errors and 95 % intervals of the free parameters in SI, by the delta method: each SI value
        is a scale times the dimensionless one, and a tau in s^alpha also depends on its rod's alpha
        (tau_si = tau (v0 / g)^alpha), so a free alpha enters its tau's error through the covariance."""
        p = len(self.free)
        se = np.array([self.stderr[k] for k in self.free], dtype=float)
        corr = np.array([[self.correlation[a][b] for b in self.free] for a in self.free], dtype=float)
        cov = corr * np.outer(se, se)
        G = np.zeros((p, p))
        log_time = math.log(self.data_units.time)
        for i, name in enumerate(self.free):
            owner, key = name.split(".")
            G[i, i] = _si_value(name, 1.0, self.model, self.data_units)[1]   # each SI value is linear in its own
            alpha = f"{owner}.alpha"
            if key in ("tau_x", "tau_f") and alpha in self.free:
                G[i, self.free.index(alpha)] = params[si_free[i]] * log_time   # d/d alpha of tau (v0/g)^alpha
        with np.errstate(invalid="ignore"):
            se_si = np.sqrt(np.diag(G @ cov @ G.T))
        half = [(self.ci95[k][1] - self.ci95[k][0]) / 2 / se[i] if se[i] > 0 else math.nan
                for i, k in enumerate(self.free)]
        stderr = {n: _none(float(v)) for n, v in zip(si_free, se_si)}
        ci95 = {n: [_none(params[n] - h * v), _none(params[n] + h * v)] for n, v, h in zip(si_free, se_si, half)}
        return stderr, ci95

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
            "residuals": {"t": self.t.tolist(), "x_data": self.data_values.tolist(), "x_fit": self.fit_values.tolist()},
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
    """(AIC, AICc, BIC) of a least-squares fit (see the module docstring).

    Parameters
    ----------
    sse
        Sum of squared residuals.
    n
        Number of points.
    k
        Number of free parameters.

    Returns
    -------
    tuple of float
        AIC, AICc (NaN when n - k - 1 <= 0) and BIC.
    """
    ll = n * math.log(max(sse, 1e-300) / n)
    aic = ll + 2 * k
    aicc = aic + 2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.nan
    return aic, aicc, ll + k * math.log(n)


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
