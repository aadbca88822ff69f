"""What the compiled kernels and their Python wrappers share: integer codes, rod arrays, event decoding.

The kernels work on plain numbers and arrays; the codes below are how they report events, phases and
why they stopped (module-level ints, compile-time constants for numba).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..events import EVENT_CODES, Event
from ..model import Model
from ..result import Status

# Event kinds: indices into fraccrash.events.EVENT_CODES
EV_CONTACT = 0
EV_APPROACH_END = 1
EV_SEPARATION = 2
EV_RECONTACT = 3
EV_CAPTURE = 4
EV_IMPACT_END = 5
EV_YIELD = 6
EV_YIELD_END = 7

# Phase codes: indices into fraccrash.events.PHASES
PH_FREE = 0
PH_APPROACH = 1
PH_REBOUND = 2
PH_CAPTURE = 3
PH_SEPARATED = 4

# Friction activation
FR_NEVER = 0
FR_ALWAYS = 1
FR_AFTER_APPROACH = 2

# Why a kernel stopped
ST_T_END = 0
ST_CAPTURE = 1
ST_SEPARATION = 2
ST_EVENT_OVERFLOW = 3

FRICTION_CODES = {"never": FR_NEVER, "always": FR_ALWAYS, "after-approach": FR_AFTER_APPROACH}
"""Model friction modes -> kernel codes."""
STATUS = {ST_T_END: Status.T_END, ST_CAPTURE: Status.CAPTURE, ST_SEPARATION: Status.SEPARATION,
          ST_EVENT_OVERFLOW: Status.EVENT_OVERFLOW}
"""Kernel stop codes -> the result's :class:`~fraccrash.result.Status`."""


@njit(helper=True, refcount=False)
def record_event(ev_t, ev_kind, ev_rod, count, t, kind, rod):
    """Append an event to the kernel's buffers (counting past their end, so overflow is detectable)."""
    if count < ev_t.size:
        ev_t[count] = t
        ev_kind[count] = kind
        ev_rod[count] = rod
    return count + 1


@njit(helper=True)
def phase_code(any_contact, approach_ended):
    """The phase of a step that did not end the impact: no rod on the wall, approach, or rebound."""
    if not any_contact:
        return PH_FREE
    return PH_REBOUND if approach_ended else PH_APPROACH


def rod_arrays(model: Model) -> tuple[np.ndarray, ...]:
    """(alpha, tau_x, tau_f, eps, gap, engage_time) per rod; NaN where a rod has no gap / engage_time."""
    rods = model.rods
    return (np.array([r.alpha for r in rods]), np.array([r.tau_x for r in rods]),
            np.array([r.tau_f for r in rods]), np.array([r.eps for r in rods]),
            np.array([np.nan if r.gap is None else r.gap for r in rods]),
            np.array([np.nan if r.engage_time is None else r.engage_time for r in rods]))


def slider_arrays(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(f_y, H) per rod; f_y = inf and H = 0 for a rod without a plastic slider (issue 11)."""
    rods = model.rods
    return (np.array([np.inf if r.yield_force is None else r.yield_force for r in rods]),
            np.array([0.0 if r.hardening is None else r.hardening for r in rods]))


def decode_events(model: Model, ev_t: np.ndarray, ev_kind: np.ndarray, ev_rod: np.ndarray,
                  count: int) -> tuple[Event, ...]:
    """The kernel's event buffers as :class:`~fraccrash.events.Event` objects in time order."""
    names = [r.name for r in model.rods]
    ts, kinds, rods = ev_t[:count].tolist(), ev_kind[:count].tolist(), ev_rod[:count].tolist()
    if all(a <= b for a, b in zip(ts, ts[1:])):
        order = range(count)   # recorded in time order, as usual (a stable sort would keep this order)
    else:
        order = np.argsort(ev_t[:count], kind="stable").tolist()
    return tuple(Event(ts[k], EVENT_CODES[kinds[k]], names[rods[k]] if rods[k] >= 0 else None) for k in order)
