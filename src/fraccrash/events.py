"""Events of an impact and the impact script they add up to (section 2.2)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from enum import Enum


class EventKind(str, Enum):
    """What happened. Values are the strings written to summary.json."""

    CONTACT = "contact"
    """A rod touches the wall for the first time (T0 for the front rod, T1 for the shorter one)."""
    APPROACH_END = "approach-end"
    """The block stops for the first time, v = 0 (T2)."""
    SEPARATION = "separation"
    """A rod's force falls to zero while unloading: it leaves the wall."""
    RECONTACT = "recontact"
    """A separated rod's free end meets the wall again."""
    CAPTURE = "capture"
    """The block sticks: v = 0 with the net rod force within the friction bound mu."""
    IMPACT_END = "impact-end"
    """The impact is over (T_f): capture, or every rod separated while the block moves away."""
    YIELD = "yield"
    """A rod's plastic slider starts to slip: its force reached f_y + H p while it is compressed further."""
    YIELD_END = "yield-end"
    """A slipping slider locks again: the rod starts to unload (its plastic set p stays)."""


EVENT_CODES = (EventKind.CONTACT, EventKind.APPROACH_END, EventKind.SEPARATION, EventKind.RECONTACT,
               EventKind.CAPTURE, EventKind.IMPACT_END, EventKind.YIELD, EventKind.YIELD_END)
"""Kernel event codes 0..7 in order."""

PHASES = ("free", "approach", "rebound", "capture", "separated")
"""Phase labels by kernel code: no rod in contact before the impact; v > 0; after T2; stuck; left the wall."""


class Script(str, Enum):
    """How the impact ends (the classification of section 2.2 and refs. [13, 18])."""

    CAPTURE_APPROACH = "capture-approach"
    """The block sticks at the end of the approach: there is no rebound."""
    CAPTURE_REBOUND_ALL = "capture-rebound-all"
    """The block sticks during the rebound with every engaged rod still in contact."""
    CAPTURE_REBOUND_PARTIAL = "capture-rebound-partial"
    """The block sticks during the rebound after some rods separated."""
    SEPARATION = "separation"
    """Every rod left the wall: the block moves away."""
    UNFINISHED = "unfinished"
    """None of the above by t_end."""


@dataclass(frozen=True)
class Event:
    """One event of the impact."""

    t: float
    """Time (dimensionless)."""
    kind: EventKind
    """What happened."""
    rod: str | None = None
    """The rod concerned, or None for events of the block."""

    def as_dict(self) -> dict:
        return {"t": self.t, "kind": self.kind.value, "rod": self.rod}


def in_contact_after(events) -> Iterator[tuple[Event, frozenset[str]]]:
    """Each event with the rods in contact right after it: a contact or re-contact adds its rod, a
    separation removes it (the replay :func:`classify` makes, for code that reads the contact sets)."""
    touching: set[str] = set()
    for ev in events:
        if ev.kind in (EventKind.CONTACT, EventKind.RECONTACT):
            touching.add(ev.rod)
        elif ev.kind is EventKind.SEPARATION:
            touching.discard(ev.rod)
        yield ev, frozenset(touching)


def classify(events: tuple[Event, ...], rod_names: tuple[str, ...]) -> Script:
    """The impact script from the event sequence."""
    in_contact: set[str] = set()
    engaged: set[str] = set()
    approach_end_t = None
    for ev in events:
        if ev.kind is EventKind.CONTACT:
            engaged.add(ev.rod)
            in_contact.add(ev.rod)
        elif ev.kind is EventKind.RECONTACT:
            in_contact.add(ev.rod)
        elif ev.kind is EventKind.SEPARATION:
            in_contact.discard(ev.rod)
        elif ev.kind is EventKind.APPROACH_END:
            approach_end_t = ev.t
        elif ev.kind is EventKind.CAPTURE:
            if approach_end_t is None or ev.t <= approach_end_t:
                return Script.CAPTURE_APPROACH
            if in_contact == engaged:
                return Script.CAPTURE_REBOUND_ALL
            return Script.CAPTURE_REBOUND_PARTIAL
        elif ev.kind is EventKind.IMPACT_END:
            return Script.SEPARATION
    return Script.UNFINISHED
