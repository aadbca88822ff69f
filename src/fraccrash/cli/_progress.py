"""The one progress display of the command line (atlas points, fit starts, reproduction fits).

On a terminal it is a tqdm bar, redrawn in place with its rate and time remaining; in a log (stderr not a
terminal) it is one plain line at every tenth of the work and at the end, so logs stay readable. The
library reports progress through callbacks and prints nothing; the commands pass :meth:`update` (or
an adapter of it) as that callback.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..progress import Progress


class ProgressBar:
    """Progress of ``total`` units of work on ``stream`` (stderr by default).

    ``unit`` names the work (``sim``, ``fit``, ...). ``update(done, total, note)`` may be called with
    ``done`` already > 0 on its first call (an atlas resumed from disk): the rate then counts only the
    work done by this run.
    """

    def __init__(self, label: str, unit: str = "it", stream=None, enabled: bool = True):
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar = None
        self._decile = -1
        self._t0 = time.perf_counter()

    def update(self, done: int, total: int, note: str = "") -> None:
        """The progress callback: ``done`` of ``total`` units, with an optional note (the current task)."""
        if not self.enabled:
            return
        if self.tty:
            if self._bar is None:
                from tqdm import tqdm

                # a terminal that reports no size (a fresh pty, some CI consoles) gets 80 x 24: tqdm would
                # otherwise take 0 rows and 0 columns and draw nothing at all
                sized = self._columns() > 0
                self._bar = tqdm(total=total, initial=done, desc=self.label, unit=self.unit, file=self.stream,
                                 dynamic_ncols=sized, ncols=None if sized else 80, nrows=None if sized else 24,
                                 leave=True, mininterval=0.1)
            if total != self._bar.total:
                self._bar.total = total
            if note:
                self._bar.set_postfix_str(note, refresh=False)
            self._bar.update(done - self._bar.n)
            return
        decile = int(10 * done / total) if total else 10
        if decile > self._decile:
            self._decile = decile
            pct = 100.0 * done / total if total else 100.0
            tail = f" {note}" if note else ""
            self.stream.write(f"{self.label}: {done}/{total} {self.unit}s ({pct:.0f}%, "
                              f"{time.perf_counter() - self._t0:.1f} s){tail}\n")
            self.stream.flush()

    def _columns(self) -> int:
        import os

        try:
            return os.get_terminal_size(self.stream.fileno()).columns
        except (AttributeError, OSError, ValueError):
            return 0

    def __call__(self, progress: Progress) -> None:
        """The library's progress callback (:class:`fraccrash.progress.Progress`)."""
        self.update(progress.done, progress.total, progress.note)

    def close(self) -> None:
        """End the display (the bar's line stays on screen)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
