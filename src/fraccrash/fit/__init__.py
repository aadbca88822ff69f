"""Parameter identification: least squares of the simulated block displacement against measured points.

Modules: :mod:`.evaluation` (the model at the data times), :mod:`.space` (the parameter box and its
reparametrisation), :mod:`.search` (:func:`fit`), :mod:`.uncertainty` (covariance and profiles),
:mod:`.result` (:class:`FitResult`).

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
correlation = Cov_ij / (stderr_i stderr_j), computed in the Jacobian's columns scaled to unit length (so
that neither the rank test nor the inverse depends on a parameter's unit). dof = (number of informative
points) - (free parameters): a displacement or velocity point at t = 0 is fixed by the initial conditions
x(0) = 0, v(0) = 1 (eq. 9) and carries no information; an acceleration point at t = 0 does (a(0) = -sum f(0)).
These are linearised (Wald) estimates; the optional profile likelihood checks them.

Goodness of fit: NRMSE = RMSE / (max(x_data) - min(x_data)) with RMSE = sqrt(SSE / n) over all n points;
AIC = n ln(SSE / n) + 2 k and BIC = n ln(SSE / n) + k ln n (Gaussian errors of unknown common variance,
additive constants dropped; k = number of free parameters), AICc = AIC + 2 k (k + 1) / (n - k - 1).
"""

from .evaluation import (FIT_SCHEME, NRMSE_DEFINITION, Evaluation, evaluate, model_displacement, model_series,
                         series_values)
from .result import FitResult, Profile, information_criteria
from .search import fit
from .space import DEFAULT_BOUNDS

__all__ = ["DEFAULT_BOUNDS", "FIT_SCHEME", "NRMSE_DEFINITION", "Evaluation", "FitResult", "Profile", "evaluate", "fit",
           "information_criteria", "model_displacement", "model_series", "series_values"]
