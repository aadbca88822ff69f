"""The paper's section 4, redone and checked: its cases, the plan of fits that reproduces them and
the report (see :mod:`fraccrash.paper.report`)."""

from .report import (
    DT,
    EXPLORE_DT,
    T1,
    T_END,
    Case,
    Reproduction,
    case_by_id,
    cases,
    one_rod_model,
    report_markdown,
    reproduce,
    slider_conclusion,
    two_rod_model,
)

__all__ = ["DT", "EXPLORE_DT", "T1", "T_END", "Case", "Reproduction", "case_by_id", "cases", "one_rod_model",
           "report_markdown", "reproduce", "slider_conclusion", "two_rod_model"]
