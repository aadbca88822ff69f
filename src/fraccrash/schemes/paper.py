"""Scheme ``paper``: the algorithm of section 3 exactly as printed.

Eqs. (23)-(27) for the front rod, (32)-(33) once the shorter rod engages and (36) for the rebound:
first-order Grünwald-Letnikov with the full history and a fixed step. As printed, and unlike ``gl``:

* events are taken at grid points: a rod engages at the first grid point at or after its contact
  (T1/h rounded, for a given engage_time), the approach ends at n2, the first step with
  x_{n+1} - x_n <= 0, and the friction of eq. (36) acts from n2 + 1 on;
* the source term of eq. (32) is the Riemann-Liouville derivative of v1 (t - t1) taken from t = 0,
  v1 [t^{1-b}/Gamma(2-b) - t1 t^{-b}/Gamma(1-b)], although the shorter rod is undeformed before t1;
  the consistent term is v1 (t - t1)^{1-b}/Gamma(2-b) (scheme ``gl``);
* once a rod's force would become negative after loading, it is set to zero for good (the rod never
  relaxes or re-contacts).

The paper prints no rule for v = 0 in the rebound; the set-valued law (14) is applied then (capture).
Order 1 for a single rod; with a rod engaged at t1 > 0 it converges to the solution of a different
problem (the printed source term), not to the model of section 2.
"""

from __future__ import annotations

from ..model import Model
from .base import RawTrajectory, Scheme, register_scheme
from .gl import run_gl_family


@register_scheme
class PaperScheme(Scheme):
    """The paper's printed algorithm (see module docstring)."""

    name = "paper"
    order = 1.0
    description = "the paper's algorithm as printed: eqs. (23)-(27), (32), (33), (36); events on the grid"
    energy_tolerance = 0.1  # as gl

    def integrate(self, model: Model, dt: float, t_end: float) -> RawTrajectory:
        return run_gl_family(model, dt, t_end, paper=True)
