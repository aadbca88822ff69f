"""The resumable on-disk store of an atlas and the table it holds.

``DIR/manifest.json`` fixes the run's identity; ``DIR/partial.csv`` is append-only, one fsync'd write per
completed batch, rows in completion order with their grid index; ``DIR/atlas.csv`` is written atomically
at the end, rows in grid index order. A run killed at any moment and started again computes only the
missing points.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any
from collections.abc import Sequence

import numpy as np

from .. import __version__
from .._files import atomic_write, is_temporary
from ..errors import InputError
from ..events import Script

if TYPE_CHECKING:
    from .spec import AtlasSpec

FORMAT = "fraccrash-atlas/1"
"""Identifier of the on-disk layout, stored in the manifest."""

MANIFEST = "manifest.json"
PARTIAL = "partial.csv"
ATLAS = "atlas.csv"
LOCK = ".lock"

ERROR_SCRIPT = "inadmissible"
"""Category used in figures and counts for rows with an error (their ``script`` cell is empty)."""

SCRIPT_ORDER = tuple(s.value for s in Script) + (ERROR_SCRIPT,)
"""Every category an atlas row can fall into, in legend order."""



def format_row(spec: AtlasSpec, row: dict[str, Any]) -> list[str]:
    """A row as CSV cells: numbers with 12 significant digits, None as an empty cell."""
    out = []
    for c in spec.columns():
        v = row[c]
        if v is None:
            out.append("")
        elif isinstance(v, str):
            out.append(v)
        else:
            out.append(format(float(v), ".12g"))
    return out

_TEXT_COLUMNS = ("invariants", "error")


def _cell_ok(kind: str, cell: str) -> bool:
    """Whether a stored cell is what its column holds: a script name (or empty), text, or a number (or empty: a
    missing event). A line with the right number of cells may still be damaged ("xyz" for a time was copied
    into atlas.csv, and broke the figure)."""
    if kind == "text":
        return True
    if kind == "script":
        return cell == "" or cell in _SCRIPTS
    if cell == "":
        return True
    try:
        return math.isfinite(float(cell))
    except ValueError:
        return False


_SCRIPTS = frozenset(s.value for s in Script)


# -- store ----------------------------------------------------------------------------------------------
def _csv_line(cells: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


class AtlasStore:
    """The resumable on-disk store of one atlas in a directory (see the module docstring).

    Use :meth:`check` before any work (it writes nothing), then :meth:`open`, :meth:`append` per batch,
    :meth:`finish` and :meth:`close`. One run at a time per directory (an advisory lock, released by the
    kernel even on kill -9).
    """

    def __init__(self, directory: str | Path, spec: AtlasSpec):
        self.dir = Path(directory)
        self.spec = spec
        self.header = ["index", *spec.columns()]
        self._kinds = ["script" if c == "script" else "text" if c in _TEXT_COLUMNS else "number"
                       for c in spec.columns()]
        self.cells: list[list[str] | None] = [None] * spec.size
        """Stored cells per grid index (None while missing)."""
        self.done = 0
        """Number of grid points on disk."""
        self._fd: int | None = None
        self._lock_fd: int | None = None

    # the manifest compares as JSON so that float formatting or tuple/list differences cannot matter
    def _wanted_manifest(self) -> dict:
        return json.loads(json.dumps(self.spec.manifest()))

    def check(self) -> None:
        """Raise :class:`InputError` if the directory cannot hold this atlas. Writes nothing."""
        d = self.dir
        if d.exists() and not d.is_dir():
            raise InputError("out", f"{d} exists and is not a directory")
        if not d.exists():
            return
        mpath = d / MANIFEST
        if not mpath.exists():
            # a kill during the first manifest write leaves its temporary: the run may go on over it
            if any(p.name != LOCK and not is_temporary(p.name) for p in d.iterdir()):
                raise InputError("out", f"{d} is not empty and holds no atlas ({MANIFEST} missing); "
                                          "give a new or empty directory")
            return
        try:
            stored = json.loads(mpath.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError("out", f"{mpath} is unreadable ({exc.__class__.__name__})") from None
        wanted = self._wanted_manifest()
        if not isinstance(stored, dict) or stored.get("format") != FORMAT:
            raise InputError("out", f"{mpath} is not a {FORMAT} manifest")
        keys = list(wanted) + [k for k in stored if k not in wanted]   # an entry on one side only differs too
        diff = [k for k in keys if k not in ("format", "fraccrash") and stored.get(k) != wanted.get(k)]
        if diff:
            raise InputError("out", f"{d} holds an atlas made with different arguments ({', '.join(diff)} "
                                      "differ); resuming needs the same model, `vary`, `log`, `scheme`, `dt`, "
                                      "`t_end` and tolerances: use another directory or delete this one")

    def open(self) -> None:
        """Create or reopen the directory, take the lock and load the rows already on disk."""
        self.check()
        self.dir.mkdir(parents=True, exist_ok=True)
        self._lock_fd = os.open(self.dir / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            import fcntl

            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # pragma: no cover - not POSIX: no protection against two runs
            pass
        except OSError:
            os.close(self._lock_fd)
            self._lock_fd = None
            raise InputError("out", f"{self.dir} is in use by another atlas run") from None
        mpath = self.dir / MANIFEST
        if not mpath.exists():
            manifest = self._wanted_manifest() | {"fraccrash": __version__}
            atomic_write(mpath, (json.dumps(manifest, indent=2) + "\n").encode())
        self._load_partial()
        self._fd = os.open(self.dir / PARTIAL, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if os.fstat(self._fd).st_size == 0:
            self._write(_csv_line(self.header).encode())

    def _load_partial(self) -> None:
        path = self.dir / PARTIAL
        if not path.exists():
            return
        data = path.read_bytes()
        # A kill can leave at most the last write unfinished: drop everything after the last newline.
        end = data.rfind(b"\n") + 1
        if end < len(data):
            with open(path, "r+b") as fh:
                fh.truncate(end)
                fh.flush()
                os.fsync(fh.fileno())
            data = data[:end]
        if not data:
            return
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            lineno = data.count(b"\n", 0, exc.start) + 1
            raise InputError("out", f"{path} line {lineno} is damaged (not UTF-8 text); delete that line to "
                                    "resume") from None
        lines = text.splitlines()
        header = next(csv.reader([lines[0]]))
        if header != self.header:
            raise InputError("out", f"{path} has other columns than this atlas; delete the directory")
        width = len(self.header)
        for lineno, cells in enumerate(csv.reader(lines[1:]), start=2):
            try:
                index = int(cells[0])
                ok = len(cells) == width and 0 <= index < self.spec.size
            except (ValueError, IndexError):
                ok = False
            if ok:
                ok = all(_cell_ok(kind, cell) for kind, cell in zip(self._kinds, cells[1:]))
            if not ok:
                raise InputError("out", f"{path} line {lineno} is damaged; delete that line to resume")
            if self.cells[index] is None:  # the first copy wins; a duplicate cannot differ (same inputs)
                self.cells[index] = cells[1:]
                self.done += 1

    def _write(self, data: bytes) -> None:
        assert self._fd is not None
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
        os.fsync(self._fd)

    def missing(self) -> list[int]:
        """Grid indices not yet on disk, in grid order."""
        return [i for i, c in enumerate(self.cells) if c is None]

    def append(self, rows: Sequence[tuple[int, dict[str, Any]]]) -> None:
        """Store a completed batch: one append and one fsync."""
        lines = []
        for index, row in rows:
            if self.cells[index] is not None:
                continue
            cells = format_row(self.spec, row)
            self.cells[index] = cells
            self.done += 1
            lines.append(_csv_line([str(index), *cells]))
        if lines:
            self._write("".join(lines).encode())

    def table(self) -> AtlasTable:
        """The complete atlas (every point stored), rows in grid index order."""
        if self.done != self.spec.size:
            raise RuntimeError(f"atlas incomplete: {self.done} of {self.spec.size} points stored")
        return AtlasTable(self.spec.columns(), [c for c in self.cells if c is not None])

    def finish(self) -> AtlasTable:
        """Write ``atlas.csv`` atomically from the stored rows and return them."""
        table = self.table()
        atomic_write(self.dir / ATLAS, table.csv_bytes())
        return table

    def close(self) -> None:
        """Close the partial file and release the lock."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing releases the flock
            self._lock_fd = None


@dataclass(frozen=True)
class AtlasTable:
    """An atlas's rows as CSV cells, in grid index order."""

    columns: list[str]
    """Column names."""
    rows: list[list[str]]
    """Cells of each row."""

    def csv_bytes(self) -> bytes:
        """The content of ``atlas.csv``."""
        return "".join(_csv_line(r) for r in [self.columns, *self.rows]).encode()

    def column(self, name: str) -> np.ndarray:
        """A numeric column as floats (NaN for empty cells)."""
        k = self.columns.index(name)
        return np.array([float(r[k]) if r[k] != "" else np.nan for r in self.rows])

    def categories(self) -> np.ndarray:
        """Each row's script, or :data:`ERROR_SCRIPT` for rows with an error."""
        ks, ke = self.columns.index("script"), self.columns.index("error")
        return np.array([ERROR_SCRIPT if r[ke] else r[ks] for r in self.rows], dtype=object)

    def counts(self) -> dict[str, int]:
        """Number of rows per category (only categories that occur), in :data:`SCRIPT_ORDER`."""
        cats = list(self.categories())
        return {s: cats.count(s) for s in SCRIPT_ORDER if s in cats}


def read_atlas(path: str | Path) -> AtlasTable:
    """Read an ``atlas.csv``.

    Parameters
    ----------
    path
        An ``atlas.csv``.

    Returns
    -------
    AtlasTable
    """
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise InputError(str(path), "empty atlas file")
    return AtlasTable(rows[0], rows[1:])
