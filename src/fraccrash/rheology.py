"""Constitutive laws of the rods.

The fractional Zener law, eq. (2) of the paper and its dimensionless form eq. (8),

    f + tau_f D^alpha f = eps (y + tau_x D^alpha y),        0 < alpha <= 1,

with the thermodynamic restrictions eq. (5): eps > 0 and tau_x > tau_f >= 0. ``alpha = 1`` is the
standard Zener (standard linear solid) law; ``tau_f = 0`` is the fractional Kelvin-Voigt limit.
D^alpha is the Riemann-Liouville derivative eq. (4), taken from the rod's own first contact, where
both y and f vanish (so it coincides with the Caputo derivative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError


def check_finite(field: str, value: object) -> float:
    """Return ``value`` as a float, or raise :class:`InputError` if it is not a finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(field, f"must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(field, f"must be finite, got {value}")
    return value


def distinct(value: float, bound: float, digits: int = 6) -> tuple[str, str]:
    """``value`` and the ``bound`` it breaks as an error message shows them: with ``digits`` significant
    digits, or as many more as it takes for two different numbers not to look alike (alpha = 1.0000001
    against the bound 1 showed "got 1")."""
    for k in range(digits, 18):
        a, b = f"{float(value):.{k}g}", f"{float(bound):.{k}g}"
        if a != b or float(value) == float(bound):
            return a, b
    return repr(float(value)), repr(float(bound))


@dataclass(frozen=True)
class ZenerLaw:
    """Fractional Zener law, eq. (8), in dimensionless form."""

    alpha: float
    """Derivative order, 0 < alpha <= 1 (1: standard Zener)."""
    tau_x: float
    """Retardation time of the compression, tau_x > tau_f (eq. 5)."""
    tau_f: float
    """Relaxation time of the force, 0 <= tau_f < tau_x (0: fractional Kelvin-Voigt)."""
    eps: float
    """Dimensionless stiffness eps = E A v0^2 / (m g^2 l), eq. (6), eps > 0."""

    def __post_init__(self) -> None:
        validate_law(self.alpha, self.tau_x, self.tau_f, self.eps)

    def modulus(self, s: complex) -> complex:
        """Laplace-domain modulus ``F(s)/Y(s) = eps (1 + tau_x s^alpha) / (1 + tau_f s^alpha)``."""
        sa = s**self.alpha
        return self.eps * (1 + self.tau_x * sa) / (1 + self.tau_f * sa)

    @property
    def instantaneous_stiffness(self) -> float:
        """eps tau_x / tau_f, the glassy modulus (infinite for tau_f = 0)."""
        return math.inf if self.tau_f == 0 else self.eps * self.tau_x / self.tau_f


def validate_law(alpha: float, tau_x: float, tau_f: float, eps: float, prefix: str = "",
                 stiffness_field: str = "eps") -> None:
    """Raise :class:`InputError` unless the parameters satisfy 0 < alpha <= 1 and restrictions (5).

    ``stiffness_field`` names the last argument in messages (``stiffness`` for an SI file's N/m value:
    the rules are the same in both systems, as the scaling is positive).
    """
    p = f"{prefix}." if prefix else ""
    alpha = check_finite(f"{p}alpha", alpha)
    tau_x = check_finite(f"{p}tau_x", tau_x)
    tau_f = check_finite(f"{p}tau_f", tau_f)
    eps = check_finite(f"{p}{stiffness_field}", eps)
    if not 0.0 < alpha <= 1.0:
        raise InputError(f"{p}alpha", f"must be in (0, 1], got {distinct(alpha, 1.0 if alpha > 0.5 else 0.0)[0]}")
    if tau_f < 0.0:
        raise InputError(f"{p}tau_f", f"must be >= 0 (eq. 5), got {distinct(tau_f, 0.0)[0]}")
    if not tau_x > tau_f:
        shown_f, shown_x = distinct(tau_f, tau_x)
        raise InputError(f"{p}tau_f", f"must be < tau_x (eq. 5: tau_x > tau_f), got tau_f={shown_f} >= tau_x={shown_x}")
    if not eps > 0.0:
        raise InputError(f"{p}{stiffness_field}", f"must be > 0 (eq. 5), got {distinct(eps, 0.0)[0]}")


def contact_frequency(laws) -> float:
    """The natural frequency of the unit block pressed by ``laws`` in parallel.

    The fixed point of

        omega^2 = sum_i k_i(omega),     k_i(w) = eps_i (1 + tau_x_i w^alpha_i) / (1 + tau_f_i w^alpha_i),

    each law's modulus (eq. 8 in the Laplace domain) at s = w. 1 / omega is the time the block takes to
    respond to those rods: for a stiff elastic rod about sqrt(eps tau_x / tau_f), for a damper-like one
    (Kelvin-Voigt, alpha = 1) about eps tau_x, its damping rate. Found by fixed-point iteration from 1 (k grows
    like w^alpha with alpha <= 1, so w -> sqrt(sum k(w)) contracts). The compiled ``pt2`` kernel uses the same
    definition for the horizon of a velocity error (``_v_horizon``).

    Parameters
    ----------
    laws
        Rods (:class:`~fraccrash.Rod`) or laws (:class:`~fraccrash.ZenerLaw`): anything with ``alpha``,
        ``tau_x``, ``tau_f`` and ``eps`` (dimensionless).

    Returns
    -------
    float
        omega (dimensionless); 0 for no laws.
    """
    laws = list(laws)
    if not laws:
        return 0.0
    w = 1.0
    for _ in range(200):
        total = 0.0
        for law in laws:
            wa = w ** law.alpha
            total += law.eps * (1.0 + law.tau_x * wa) / (1.0 + law.tau_f * wa)
        w_new = math.sqrt(total)
        if abs(w_new - w) <= 1e-9 * w:
            return w_new
        w = w_new
    return w
