"""The paper's models and its five cases (section 4), addressed by id.

See :mod:`fraccrash.paper.report` for what is done with them.
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Mapping

from ..errors import InputError
from ..model import Friction, Model, Rod, Simulation

T_END = 0.151
"""Duration of the test, T = 150 ms (dimensionless 0.151)."""
T1 = 0.046
"""The engagement time of the shorter rod the paper reads off Fig. 3."""
DT = 1e-4
"""Time step of the reproduction (the examples' step)."""
EXPLORE_DT = 3e-4
"""Step of the exploration stage of the many-parameter (global) fits; they converge at DT."""


# -- the paper's models -------------------------------------------------------------------------------
def _sim() -> Simulation:
    return Simulation(t_end=T_END, dt=DT)


def one_rod_model(alpha: float = 0.999, tau_x: float = 24.886, tau_f: float = 0.047, eps: float = 1.0) -> Model:
    """The one-rod model of Fig. 1 (paper values of Fig. 3 by default)."""
    return Model(rods=(Rod("rod", alpha, tau_x, tau_f, eps, gap=0.0),), simulation=_sim(), name="one-rod")


def two_rod_model(classical: bool = False) -> Model:
    """The two-rod model of Fig. 2 with the paper's reported values (Figs. 5a/6, or 5b if ``classical``)."""
    if classical:
        long = Rod("long", 1.0, 75.575, 0.58, 1.0, gap=0.0)
        short = Rod("short", 1.0, 77.941, 5e-7, 1.0, engage_time=T1)
        mu = 5.048
    else:
        long = Rod("long", 0.328, 36.696, 0.103, 1.0, gap=0.0)
        short = Rod("short", 0.95, 98.373, 1e-4, 1.0, engage_time=T1)
        mu = 2.723
    return Model(rods=(long, short), friction=Friction(mu=mu, active="after-approach"), simulation=_sim(),
                 name="two-rod-classical" if classical else "two-rod-fractional")


_LONG_F = ("long.alpha", "long.tau_x", "long.tau_f")
_LONG_C = ("long.tau_x", "long.tau_f")
_SHORT_F = ("short.alpha", "short.tau_x", "short.tau_f", "friction.mu")
_SHORT_C = ("short.tau_x", "short.tau_f", "friction.mu")
_MU1 = (("friction.mu", (0.0, 1.0)),)
"""A friction tyre-road contact can give: the plausible-friction variants of the comparison."""
_ALL_TWO = ("long.alpha", "long.tau_x", "long.tau_f", "long.eps", "short.alpha", "short.tau_x", "short.tau_f",
            "short.eps", "short.engage_time", "friction.mu")


@dataclass(frozen=True)
class Case:
    """One of the paper's fits."""

    id: str
    """Identifier in summary.json."""
    title: str
    """What is fitted."""
    figure: str
    """The paper's figure."""
    model: Model
    """The model with the paper's reported values."""
    data: str
    """Paper table: ``table1``, ``table2`` or ``all``."""
    free: tuple[str, ...]
    """Parameters the paper fitted in this case."""
    params: tuple[str, ...]
    """Parameters reported in summary.json (free ones and the ones the case fixes)."""
    stage1: str | None = None
    """Case whose refit supplies the longer rod (staged fits)."""
    reported: Mapping[str, float] | None = None
    """Figures the paper reports for the case besides the parameters."""


def cases() -> tuple[Case, ...]:
    """The paper's five cases.

    Returns
    -------
    tuple of Case
        In the paper's order (Figs. 3 to 5b).
    """
    frac, clas = two_rod_model(False), two_rod_model(True)
    two = ("long.alpha", "long.tau_x", "long.tau_f", "long.eps", "short.alpha", "short.tau_x", "short.tau_f",
           "short.eps", "short.engage_time", "friction.mu")
    reported = {"T1": T1, "T2": 0.077, "separation_short": 0.088, "f_long_T": 2.4646, "v_T": -0.0294,
                "nrmse": 0.01}
    return (
        Case("one-rod-fractional", "one fractional rod, all 14 points (eps = 1)", "Fig. 3", one_rod_model(), "all",
             ("rod.alpha", "rod.tau_x", "rod.tau_f"), ("rod.alpha", "rod.tau_x", "rod.tau_f", "rod.eps")),
        Case("phase1-fractional", "longer rod, fractional, Table 1 (eps = 1)", "Fig. 4", frac, "table1", _LONG_F,
             ("long.alpha", "long.tau_x", "long.tau_f", "long.eps")),
        Case("phase1-classical", "longer rod, standard Zener, Table 1 (eps = 1)", "Fig. 4", clas, "table1",
             _LONG_C, ("long.alpha", "long.tau_x", "long.tau_f", "long.eps")),
        Case("two-rod-fractional", "two fractional rods, Table 2 (staged)", "Figs. 5a, 6", frac, "table2",
             _SHORT_F, two, stage1="phase1-fractional", reported=reported),
        Case("two-rod-classical", "two standard Zener rods, Table 2 (staged)", "Fig. 5b", clas, "table2", _SHORT_C,
             two, stage1="phase1-classical", reported={"nrmse": 0.01}),
    )


def case_by_id(case_id: str) -> Case:
    """The paper's case called ``case_id`` (one of the ids of :func:`cases`).

    Parameters
    ----------
    case_id
        E.g. ``two-rod-fractional``.

    Returns
    -------
    Case
    """
    for c in cases():
        if c.id == case_id:
            return c
    raise InputError("case", f"unknown case {case_id!r} (one of {', '.join(c.id for c in cases())})")
