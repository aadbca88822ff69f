"""SI <-> dimensionless scaling, eqs. (6) and (16).

    t = t_s g / v0,   x = x_m g / v0^2,   f = f_N / (m g),   tau = tau_s (g / v0)^alpha,
    eps = k v0^2 / (m g^2)   with k = E A / l the rod's stiffness in N/m.

The dry friction coefficient mu is dimensionless in both systems (q = mu m g).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .rheology import check_finite


@dataclass(frozen=True)
class SIUnits:
    """The scales that turn the dimensionless model into SI quantities."""

    mass: float
    """Vehicle mass m in kg."""
    v0: float
    """Impact speed v0 in m/s."""
    g: float = 9.81
    """Gravitational acceleration in m/s^2 (sets the friction normal force and the time scale)."""

    def __post_init__(self) -> None:
        for name in ("mass", "v0", "g"):
            value = check_finite(f"units.{name}", getattr(self, name))
            if value <= 0:
                raise InputError(f"units.{name}", f"must be > 0, got {value:g}")
        # the scales (time v0/g, length v0^2/g, force m g, stiffness m g^2/v0^2) must be finite, non-zero numbers
        with np.errstate(all="ignore"):
            scales = np.array([self.v0, self.g, self.mass], dtype=float)
            derived = np.array([scales[0] / scales[1], scales[0] ** 2 / scales[1], scales[2] * scales[1],
                                scales[2] * scales[1] ** 2 / scales[0] ** 2])
        if not (np.all(np.isfinite(derived)) and np.all(derived > 0)):
            raise InputError("units.v0" if not 1e-100 < self.v0 < 1e100 else "units.g" if not 1e-100 < self.g < 1e100
                             else "units.mass", f"mass = {self.mass:g} kg, v0 = {self.v0:g} m/s and g = {self.g:g} "
                             "m/s^2 give a time, length, force or stiffness scale that is 0 or overflows")

    @property
    def time(self) -> float:
        """Seconds per dimensionless time unit, v0 / g."""
        return self.v0 / self.g

    @property
    def length(self) -> float:
        """Metres per dimensionless length unit, v0^2 / g."""
        return self.v0**2 / self.g

    @property
    def force(self) -> float:
        """Newtons per dimensionless force unit, m g."""
        return self.mass * self.g

    @property
    def velocity(self) -> float:
        """m/s per dimensionless velocity unit, v0."""
        return self.v0

    @property
    def acceleration(self) -> float:
        """m/s^2 per dimensionless acceleration unit, g."""
        return self.g

    def tau_to_dimensionless(self, tau_s: float, alpha: float) -> float:
        """tau in s^alpha -> dimensionless, eq. (6)."""
        return tau_s * (self.g / self.v0) ** alpha

    def tau_to_si(self, tau: float, alpha: float) -> float:
        """Dimensionless tau -> s^alpha."""
        return tau * (self.v0 / self.g) ** alpha

    def stiffness_to_eps(self, k: float) -> float:
        """Stiffness k = E A / l in N/m -> eps, eq. (6)."""
        return k * self.v0**2 / (self.mass * self.g**2)

    def eps_to_stiffness(self, eps: float) -> float:
        """eps -> stiffness in N/m."""
        return eps * self.mass * self.g**2 / self.v0**2
