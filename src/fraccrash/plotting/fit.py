"""The figure of a fit: data, fitted curve (and the starting model's) and the residuals."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..fit import model_series
from ..pulse.readers import G0

if TYPE_CHECKING:
    from ..fit import FitResult
    from ..model import Model

_SYMBOL = {"displacement": "x", "velocity": "v", "acceleration": "a"}


def fit_figure(result: FitResult, start: Model | None = None, title: str = "") -> Figure:
    """Data, fitted curve (and the starting model's, if given) and residuals of ``result``.

    Parameters
    ----------
    result
        The fit (:func:`fraccrash.fit.fit`).
    start
        The model the fit started from, drawn dashed; None: not drawn.
    title
        Prefix of the figure's title (which gives the SSE or RMSE, the NRMSE and the scheme).

    Returns
    -------
    matplotlib.figure.Figure
        Dimensionless axes for dimensionless data; for SI data (``result.data_units``) the data's own
        time axis from first contact in ms, and the quantity in m, m/s or g.
    """
    u = result.data_units
    q = result.quantity
    if u is None:
        scale, t_scale = 1.0, 1.0
    else:
        scale, unit = {"displacement": (u.length, "m"), "velocity": (u.v0, "m/s"),
                       "acceleration": (u.acceleration / G0, "g")}[q]
        t_scale = u.time * 1e3
    fig = Figure(figsize=(7.5, 6.5), layout="constrained")
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    tt = np.linspace(0.0, float(result.t.max()), 400)
    if start is not None:
        ys, _ = model_series(start, tt, q, scheme=result.scheme, dt=result.dt)
        ax.plot(tt * t_scale, ys * scale, color="gray", ls="--", lw=1, label="start (model file)")
    yf, _ = model_series(result.model, tt, q, scheme=result.scheme, dt=result.dt)
    ax.plot(tt * t_scale, yf * scale, color="tab:blue", label="fit")
    marker = "o" if result.t.size <= 200 else "."
    td = result.t * t_scale
    ax.plot(td, result.data_values * scale, marker, color="black", ms=4 if marker == "o" else 2, label="data")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    res = (result.fit_values - result.data_values) * scale
    axr.axhline(0, color="gray", lw=0.6)
    axr.grid(alpha=0.3)
    if u is None:
        ax.set_ylabel(_SYMBOL[q] + " (dimensionless)")
        axr.vlines(td, 0, res, color="tab:red")
        axr.plot(td, res, "o", color="tab:red", ms=3)
        axr.set_ylabel("residual fit - data")
        axr.set_xlabel("t (dimensionless)")
        fig.suptitle(f"{title}  SSE = {result.sse:.4g}, NRMSE = {100 * result.nrmse:.2f}% "
                     f"(RMSE / data range), scheme {result.scheme}", fontsize=9)
        return fig
    ax.set_ylabel(f"{q} [{unit}]")
    axr.plot(td, res, marker, color="tab:red", ms=3 if marker == "o" else 2)
    axr.set_ylabel(f"fit - data [{unit}]")
    axr.set_xlabel("time since first contact [ms]")
    rmse = math.sqrt(result.sse / result.n) * scale
    fig.suptitle(f"{title}  RMSE = {rmse:.4g} {unit}, NRMSE = {100 * result.nrmse:.2f}% (RMSE / data range), "
                 f"scheme {result.scheme}".strip(), fontsize=9)
    return fig
