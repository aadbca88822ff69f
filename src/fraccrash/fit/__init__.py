"""Parameter identification: least squares of a simulated quantity against measured points.

See :mod:`fraccrash.fit.search` for the objective, the reparametrisation, the search and the uncertainty.
"""

from .search import (
    DEFAULT_BOUNDS,
    FIT_SCHEME,
    NRMSE_DEFINITION,
    Evaluation,
    FitResult,
    Profile,
    evaluate,
    fit,
    information_criteria,
    model_displacement,
    model_series,
)

__all__ = ["DEFAULT_BOUNDS", "FIT_SCHEME", "NRMSE_DEFINITION", "Evaluation", "FitResult", "Profile", "evaluate", "fit",
           "information_criteria", "model_displacement", "model_series"]
