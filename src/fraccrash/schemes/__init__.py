"""Time-stepping schemes, registered by name.

``paper``  the paper's algorithm as printed (first order, events on the grid).
``gl``     the same Grünwald-Letnikov discretisation made consistent (first order).
``pt2``    product-trapezoidal integral form on an event-fitted grid with fast memory (second order).
"""

from .base import (SCHEMES, DEFAULT_SCHEME, RawTrajectory, Scheme, check_slider_support, check_tolerance_support,
                   get_scheme, register_scheme)
from .gl import GLScheme
from .paper import PaperScheme
from .pt2 import PT2Scheme

__all__ = ["SCHEMES", "DEFAULT_SCHEME", "RawTrajectory", "Scheme", "check_slider_support", "check_tolerance_support",
           "get_scheme", "register_scheme", "GLScheme", "PaperScheme", "PT2Scheme"]
