"""A model's misfit on a dataset: the simulated quantity at the data times, continued after the impact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..data import QUANTITIES, Dataset
from ..errors import InputError
from ..events import EventKind, Script, classify
from ..model import Model
from ..result import SimulationResult
from ..schemes import RawTrajectory, Scheme
from ..simulate import make_result, run_checked

FIT_SCHEME = "pt2"
"""The fits' default scheme: the library's most accurate, second order with every event a grid node, so
x(t_i) is smooth in a free engage_time or gap (see the module docstring)."""

NRMSE_DEFINITION = "NRMSE = RMSE / (max(x_data) - min(x_data)), RMSE = sqrt(SSE / n)"
"""The definition of the NRMSE, repeated wherever it is shown."""

# -- model evaluation at data times -------------------------------------------------------------------
def model_displacement(model: Model, t: np.ndarray, *, scheme: str | Scheme | None = FIT_SCHEME,
                       dt: float | None = None) -> tuple[np.ndarray, SimulationResult]:
    """x(t) of ``model`` at the times ``t`` (see the module docstring for what happens after the impact).

    Parameters
    ----------
    model, t, scheme, dt
        As for :func:`model_series`.

    Returns
    -------
    x : numpy.ndarray
        The displacement at ``t``.
    result : SimulationResult
        The simulation behind it.
    """
    return model_series(model, t, "displacement", scheme=scheme, dt=dt)


def model_series(model: Model, t: np.ndarray, quantity: str = "displacement", *,
                 scheme: str | Scheme | None = FIT_SCHEME,
                 dt: float | None = None) -> tuple[np.ndarray, SimulationResult]:
    """The block's displacement, velocity or acceleration (dimensionless) at the times ``t``.

    Parameters
    ----------
    model
        The model.
    t
        Times (dimensionless), >= 0, possibly beyond the end of the impact (the continuation is the
        module docstring's).
    quantity
        ``displacement``, ``velocity`` or ``acceleration``.
    scheme
        Name, class or configured scheme (default ``pt2``).
    dt
        Time step (dimensionless); None: the model's.

    Returns
    -------
    values : numpy.ndarray
        The quantity at ``t``.
    result : SimulationResult
        The simulation behind it.
    """
    values, run = _series(model, t, quantity, scheme, dt)
    return values, make_result(model, *run)


def _series(model: Model, t: np.ndarray, quantity: str, scheme: str | Scheme | None,
            dt: float | None) -> tuple[np.ndarray, tuple[Scheme, RawTrajectory, float, tuple[float, float] | None]]:
    """:func:`model_series`'s values and the run behind them, without building its result (a fit's residual
    reads only the values: the result's construction was 8 % of ``fraccrash reproduce``)."""
    if quantity not in QUANTITIES:
        raise InputError("quantity", f"must be one of {', '.join(QUANTITIES)}, got {quantity!r}")
    t = np.asarray(t, dtype=float)
    h = model.simulation.dt if dt is None else dt
    method, raw, h, tols = run_checked(model, scheme=scheme, dt=h, t_end=_t_end(model, t, h))
    script = classify(raw.events, tuple(r.name for r in model.rods))
    approach_ended = any(e.kind is EventKind.APPROACH_END for e in raw.events)
    return _extend(model, t, raw.t, raw.x, raw.a, script, approach_ended, quantity), (method, raw, h, tols)


def series_values(model: Model, t: np.ndarray, quantity: str = "displacement", *,
                  scheme: str | Scheme | None = FIT_SCHEME, dt: float | None = None) -> np.ndarray:
    """:func:`model_series`'s values alone, without the :class:`SimulationResult` (the fits' inner loop).

    Parameters
    ----------
    model, t, quantity, scheme, dt
        As for :func:`model_series`.

    Returns
    -------
    numpy.ndarray
        The quantity at ``t``, equal to ``model_series(...)[0]``.
    """
    return _series(model, t, quantity, scheme, dt)[0]


def _t_end(model: Model, t: np.ndarray, h: float) -> float:
    return max(float(t.max()), *(r.engage_time or 0.0 for r in model.rods)) + 2.0 * h


def _extend(model: Model, t: np.ndarray, tg: np.ndarray, xg: np.ndarray, ag: np.ndarray, script: Script,
            approach_ended: bool, quantity: str = "displacement") -> np.ndarray:
    """The grid solution's displacement, velocity or acceleration at ``t``, continued after the impact.

    The velocity is the second-order difference of x over the nodes (the Grünwald-Letnikov schemes'
    own ``v`` is the forward difference, eq. 23_1, half a step off); x and a are interpolated linearly.
    Only the requested quantity is computed (this is the fit's inner loop).
    """
    keep = np.empty(tg.size, dtype=bool)   # a repeated node (an event at a node) would divide by zero
    keep[0] = True
    np.greater(tg[1:], tg[:-1], out=keep[1:])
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


@dataclass(frozen=True)
class Evaluation:
    """A model's misfit on a dataset."""

    sse: float
    """Sum of squared residuals, eqs. (28)/(37)."""
    nrmse: float
    """RMSE / (max(x_data) - min(x_data))."""
    rmse: float
    """sqrt(SSE / n)."""
    model_values: np.ndarray
    """The model's values of the data's quantity at the data times."""
    result: SimulationResult
    """The simulation behind it."""


def evaluate(model: Model, data: Dataset, *, scheme: str | Scheme | None = FIT_SCHEME,
             dt: float | None = None) -> Evaluation:
    """SSE and NRMSE of ``model`` on ``data`` (no fitting).

    Parameters
    ----------
    model
        The model, with the values to evaluate.
    data
        The measured points.
    scheme, dt
        As for :func:`model_series`.

    Returns
    -------
    Evaluation
        SSE, NRMSE, RMSE, the model's values at the data times and the simulation.
    """
    xm, res = model_series(model, data.t, data.quantity, scheme=scheme, dt=dt)
    sse = float(np.sum((xm - data.values) ** 2))
    rmse = math.sqrt(sse / len(data))
    return Evaluation(sse=sse, nrmse=rmse / data.value_range if data.value_range > 0 else math.nan, rmse=rmse,
                      model_values=xm, result=res)
