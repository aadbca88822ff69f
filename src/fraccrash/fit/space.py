"""The parameter space the optimiser sees: a box of coordinates and the map back to dotted parameters.

Restrictions (5) hold by construction (see :mod:`fraccrash.fit`): log coordinates for ``tau_x``,
``eps``, ``yield_force``; the ratio r = tau_f / tau_x for ``tau_f``; linear ones for the rest.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..data import Dataset
from ..errors import InputError
from ..model import Model
from ..rheology import check_finite

RATIO_MAX = 0.999
"""Upper bound of r = tau_f / tau_x: restriction (5) wants tau_f < tau_x strictly."""

DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "alpha": (0.05, 1.0),
    "tau_x": (1e-3, 1e4),
    "eps": (1e-3, 1e3),
    "mu": (0.0, 20.0),
    "yield_force": (1e-2, 1e3),
    "hardening": (0.0, 1e3),
}
"""Default bounds by field; ``tau_f`` is bounded through r in [0, RATIO_MAX], ``gap`` by [0, max x_data],
``engage_time`` by [0, max t_data]."""


@dataclass(frozen=True)
class _Coord:
    name: str
    kind: str          # "lin", "log" or "ratio"
    lo: float          # coordinate bounds
    hi: float
    ref: str | None = None   # ratio: the tau_x it multiplies


class _Space:
    """The box the optimiser sees, and the map back to dotted parameters."""

    def __init__(self, model: Model, data: Dataset, free: Sequence[str],
                 bounds: Mapping[str, tuple[float, float]] | None):
        names = model.parameter_names()
        free = list(free)
        if not free:
            raise InputError("free", "give at least one free parameter")
        seen = set()
        for name in free:
            if name in seen:
                raise InputError("free", f"{name} given twice")
            seen.add(name)
            if name not in names:  # the rule atlas's `vary` follows too: a name with no effect is an error
                try:
                    model.check_effective(name, "free", free)
                except InputError as exc:
                    raise InputError("free", f"{exc.rule} (parameters of this model: {', '.join(names)})") from None
        user = dict(bounds or {})
        for key, b in user.items():
            if key not in free:
                raise InputError("bounds", f"{key} is not a free parameter")
            if len(b) != 2:
                raise InputError("bounds", f"{key}: give (lo, hi)")
            lo, hi = (check_finite(f"bounds {key}", v) for v in b)
            if not lo < hi:
                raise InputError("bounds", f"{key}: need lo < hi, got {lo:g}:{hi:g}")
            user[key] = (lo, hi)
        self.model = model
        self.free = tuple(free)
        coords = []
        for name in free:
            owner, key = name.split(".")
            if key == "tau_f":
                ref = f"{owner}.tau_x"
                lo, hi = 0.0, RATIO_MAX
                if name in user:
                    if ref in seen:
                        raise InputError("bounds", f"{name} cannot be bounded while {ref} is free too: it is "
                                         f"fitted as the ratio tau_f/tau_x in [0, {RATIO_MAX}] (restriction 5)")
                    tx = model.value(ref)
                    lo, hi = max(0.0, user[name][0] / tx), min(RATIO_MAX, user[name][1] / tx)
                    if not lo < hi:
                        raise InputError("bounds", f"{name}: the range must lie in [0, tau_x) = [0, {tx:g})")
                coords.append(_Coord(name, "ratio", lo, hi, ref))
                continue
            if key in ("alpha", "tau_x", "eps", "mu", "yield_force", "hardening"):
                lo, hi = user.get(name, DEFAULT_BOUNDS[key])
            elif key == "gap":
                lo, hi = user.get(name, (0.0, float(data.values.max())))
            else:  # engage_time
                lo, hi = user.get(name, (0.0, float(data.t.max())))
            if key == "alpha" and not (0 < lo and hi <= 1):
                raise InputError("bounds", f"{name}: alpha bounds must lie in (0, 1]")
            if key in ("mu", "gap", "engage_time", "hardening") and lo < 0:
                raise InputError("bounds", f"{name}: must be >= 0")
            if key in ("tau_x", "eps", "yield_force") and name in user and lo <= 0:
                raise InputError("bounds", f"{name}: must be > 0, got {lo:g}:{hi:g}")   # before any raise of lo
            if key == "tau_x" and f"{owner}.tau_f" not in seen:
                lo = max(lo, model.value(f"{owner}.tau_f") / RATIO_MAX)
                if not lo < hi:
                    raise InputError("bounds", f"{name}: must exceed tau_f = {model.value(owner + '.tau_f'):g}")
            if key in ("tau_x", "eps", "yield_force"):
                if lo <= 0:
                    raise InputError("bounds", f"{name}: must be > 0")
                coords.append(_Coord(name, "log", math.log(lo), math.log(hi)))
            else:
                coords.append(_Coord(name, "lin", lo, hi))
        self.coords = tuple(coords)
        self.lo = np.array([c.lo for c in coords])
        self.hi = np.array([c.hi for c in coords])

    def values(self, theta: np.ndarray) -> dict[str, float]:
        """Dotted parameter values of a coordinate vector."""
        out: dict[str, float] = {}
        for c, th in zip(self.coords, theta):
            if c.kind == "log":
                out[c.name] = math.exp(th)
            elif c.kind == "lin":
                out[c.name] = float(th)
        for c, th in zip(self.coords, theta):
            if c.kind == "ratio":
                out[c.name] = float(th) * out.get(c.ref, self.model.value(c.ref))
        return out

    def theta(self, values: Mapping[str, float]) -> np.ndarray:
        """Coordinates of dotted values (clipped into the box)."""
        full = {n: self.model.value(n) for n in self.free} | dict(values)
        th = []
        for c in self.coords:
            v = full[c.name]
            if c.kind == "log":
                th.append(math.log(v))
            elif c.kind == "lin":
                th.append(v)
            else:
                th.append(v / full.get(c.ref, self.model.value(c.ref)))
        return np.clip(np.array(th, dtype=float), self.lo, self.hi)

    def jacobian_to_natural(self, theta: np.ndarray) -> np.ndarray:
        """D with D[i, j] = d p_i / d theta_j (invertible in the box)."""
        vals = self.values(theta)
        p = len(self.coords)
        D = np.zeros((p, p))
        index = {c.name: j for j, c in enumerate(self.coords)}
        for i, c in enumerate(self.coords):
            if c.kind == "log":
                D[i, i] = vals[c.name]
            elif c.kind == "lin":
                D[i, i] = 1.0
            else:
                tx = vals.get(c.ref, self.model.value(c.ref))
                D[i, i] = tx
                if c.ref in index:  # tau_f = r exp(theta_x)
                    D[i, index[c.ref]] = theta[i] * tx
        return D

    def sample(self, theta0: np.ndarray, k: int, rng: np.random.Generator) -> list[np.ndarray]:
        """k start points: a Latin hypercube in a box around theta0 (log coordinates: a decade each way)."""
        if k <= 0:
            return []
        lo, hi = self.lo.copy(), self.hi.copy()
        logr = np.zeros(len(self.coords), dtype=bool)
        for j, c in enumerate(self.coords):
            if c.kind == "log":
                lo[j] = max(lo[j], theta0[j] - math.log(10.0))
                hi[j] = min(hi[j], theta0[j] + math.log(10.0))
            elif c.kind == "ratio" and hi[j] > max(lo[j], 1e-4):
                logr[j] = True   # tiny ratios matter as much as large ones: sample log r
                lo[j], hi[j] = math.log(max(lo[j], 1e-4)), math.log(hi[j])
            elif c.name == "friction.mu":
                hi[j] = min(hi[j], max(2.0 * theta0[j], 5.0))
        u = stats.qmc.LatinHypercube(d=len(self.coords), seed=rng).random(k)
        pts = lo + u * (hi - lo)
        pts[:, logr] = np.exp(pts[:, logr])
        return [np.clip(p, self.lo, self.hi) for p in pts]
