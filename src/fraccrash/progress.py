"""Progress of long library calls (atlas points, fit starts, the reproduction's fits), one record for all.

The library prints nothing: :func:`~fraccrash.atlas.run_atlas`, :func:`~fraccrash.fit.fit` and
:func:`~fraccrash.paper.reproduce` pass a :class:`Progress` to the ``progress`` callback they are
given, after each unit of work; the command line draws it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Progress:
    """How far a call has got, with its rate and the time remaining."""

    done: int
    """Units done (for a resumed atlas: points on disk, earlier runs included)."""
    total: int
    """Units in all."""
    elapsed: float = 0.0
    """Seconds since this call started working."""
    note: str = ""
    """The unit just finished, when it has a name (a fit's label)."""
    resumed: int = 0
    """Units that were already done when the call started (an atlas resumed from disk)."""
    warm_done: int = 0
    """Units done by this call when its first task completed (that task carries the workers' start-up)."""
    warm_elapsed: float = 0.0
    """Seconds elapsed when the first task completed."""

    @property
    def computed(self) -> int:
        """Units done by this call."""
        return self.done - self.resumed

    @property
    def to_compute(self) -> int:
        """Units this call has to do (those missing when it started)."""
        return self.total - self.resumed

    @property
    def rate(self) -> float:
        """Units per second of this call, measured after the first task when possible (0 before any)."""
        n, t = self.computed - self.warm_done, self.elapsed - self.warm_elapsed
        if n > 0 and t > 0:
            return n / t
        return self.computed / self.elapsed if self.elapsed > 0 and self.computed else 0.0

    @property
    def eta(self) -> float | None:
        """Estimated seconds remaining (None before the first unit)."""
        r = self.rate
        return (self.to_compute - self.computed) / r if r > 0 else None


ProgressCallback = Callable[[Progress], None]
"""What the ``progress`` arguments take."""
