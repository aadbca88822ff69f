"""The alpha = 1 slider cases shared by the pt2 and gl slider tests, and the hybrid reference's rods for a model."""

from __future__ import annotations

import math

from fraccrash.model import Friction, Rod
from references.hybrid_slider import SliderRod

ONE = (Rod("a", 1.0, 0.5, 0.05, 10.0, gap=0.0, yield_force=1.5, hardening=2.0),)
TWO = (Rod("a", 1.0, 0.5, 0.05, 10.0, gap=0.0, yield_force=1.5, hardening=2.0),
       Rod("b", 1.0, 0.8, 0.1, 20.0, gap=0.05, yield_force=2.0, hardening=0.0))
CASES = {
    "one-rod": (ONE, Friction()),
    "one-rod-friction": (ONE, Friction(0.4, "after-approach")),
    "two-rods": (TWO, Friction()),
    "two-rods-friction": (TWO, Friction(0.3, "after-approach")),
}
"""name: (rods, friction) of the hybrid-reference cases; each one yields."""


def ref_rods(model) -> list[SliderRod]:
    """The rods of ``model`` as the hybrid reference takes them."""
    return [SliderRod(r.tau_x, r.tau_f, r.eps, r.gap, r.engage_time,
                      math.inf if r.yield_force is None else r.yield_force,
                      0.0 if r.hardening is None else r.hardening) for r in model.rods]
