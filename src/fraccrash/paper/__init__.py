"""The paper's section 4, redone and checked: its cases, the plan of fits that reproduces them and
the report: :mod:`.cases` (the models and the five cases), :mod:`.plan` (the fits and their
execution), :mod:`.report` (:func:`reproduce`, :class:`Reproduction`, the Markdown report; its module
docstring says what is done)."""

from .cases import DT, EXPLORE_DT, T1, T_END, Case, case_by_id, cases, one_rod_model, two_rod_model
from .report import Reproduction, report_markdown, reproduce, slider_conclusion

__all__ = ["DT", "EXPLORE_DT", "T1", "T_END", "Case", "Reproduction", "case_by_id", "cases", "one_rod_model",
           "report_markdown", "reproduce", "slider_conclusion", "two_rod_model"]
