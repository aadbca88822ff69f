"""Parameter sweeps ("atlases"): many independent simulations, each classified by its impact script.

The paper (section 5) asks to "numerically recover all possible scripts for the system with two
viscoelastic rods"; an atlas does so over a grid of one to three dotted parameters.

Pieces, each usable on its own:

* :func:`parse_vary` / :func:`make_spec`: grid axes ``NAME=START:STOP:COUNT`` (linear or log spacing)
  and the :class:`AtlasSpec` that fixes a run (model, axes, scheme, dt, t_end).
* :func:`evaluate_point` / :func:`evaluate_batch`: one grid point -> one plain-dict row (the columns of
  :meth:`AtlasSpec.columns`). Inadmissible points (e.g. tau_f >= tau_x, eq. 5) give a row with an
  ``error`` message instead of a result; they never stop the sweep.
* Executors: anything with the :class:`concurrent.futures.Executor` interface. :func:`make_executor`
  builds the three the CLI offers: :class:`InProcessExecutor`, a local process pool, and a Dask
  distributed cluster (through ``Client.get_executor``). Work is shipped in batches of grid points so
  that the per-task overhead (pickling, scheduling, the numba cache load on a fresh worker) is shared.
* :class:`AtlasStore`: the resumable on-disk store. ``DIR/manifest.json`` fixes the run's identity;
  ``DIR/partial.csv`` is append-only, one fsync'd write per completed batch, rows in completion order
  with their grid index; ``DIR/atlas.csv`` is written atomically at the end, rows in grid index order.
  A run killed at any moment and started again computes only the missing points.
* :func:`run_atlas`: the loop joining them, reporting :class:`Progress` (rate, time remaining) through a
  callback. The library prints nothing.

Parameters are the model's dimensionless values (as in :meth:`fraccrash.model.Model.with_values`),
for SI model files too, and so are every time and figure in the rows.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import io
import json
import math
import os
import re
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._files import atomic_write
from ..errors import InputError
from ..events import EventKind, Script
from ..model import Model, Simulation, available_memory, check_run_memory, format_bytes
from ..schemes import DEFAULT_SCHEME, get_scheme
from ..simulate import simulate

MAX_AXES = 3
"""An atlas varies one to three parameters."""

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

_ROW_BYTES = 80
"""Memory per cell of a stored row (a str of ~20 characters in a list), for the grid-size check."""

_SPEC_RE = re.compile(r"^\s*([^=\s]+)\s*=\s*([^:]+):([^:]+):([^:]+)\s*$")


# -- grid -----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Axis:
    """One varied parameter: ``count`` values from ``start`` to ``stop`` inclusive."""

    name: str
    """Dotted parameter name, e.g. ``friction.mu`` or ``short.engage_time``."""
    start: float
    """First value."""
    stop: float
    """Last value (may be below ``start``: the axis then descends)."""
    count: int
    """Number of values, >= 1 (1 requires start == stop)."""
    log: bool = False
    """Geometric instead of arithmetic spacing (start and stop > 0)."""

    def values(self) -> np.ndarray:
        """The grid values along this axis."""
        if self.log:
            return np.geomspace(self.start, self.stop, self.count)
        return np.linspace(self.start, self.stop, self.count)

    def as_dict(self) -> dict:
        """The axis as stored in the manifest."""
        return {"name": self.name, "start": self.start, "stop": self.stop, "count": self.count, "log": self.log}


def parse_vary(text: str, log: bool = False) -> Axis:
    """Parse ``NAME=START:STOP:COUNT`` (the ``--vary`` syntax) into an :class:`Axis`.

    Only the syntax and the numbers are checked here; :func:`make_spec` checks the name against a model.
    """
    m = _SPEC_RE.match(text) if isinstance(text, str) else None
    if not m:
        raise InputError("--vary", f"expected NAME=START:STOP:COUNT (e.g. friction.mu=0:10:21), got {text!r}")
    name, a, b, c = m.groups()
    try:
        start, stop = float(a), float(b)
    except ValueError:
        raise InputError("--vary", f"{name}: START and STOP must be numbers, got {a!r}:{b!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError("--vary", f"{name}: START and STOP must be finite, got {a.strip()}:{b.strip()}")
    try:
        count = int(c)
    except ValueError:
        raise InputError("--vary", f"{name}: COUNT must be a whole number, got {c!r}") from None
    if count < 1:
        raise InputError("--vary", f"{name}: COUNT must be >= 1, got {count}")
    if count == 1 and start != stop:
        raise InputError("--vary", f"{name}: COUNT 1 needs START = STOP, got {start:g}:{stop:g}")
    if log and not (start > 0 and stop > 0):
        raise InputError("--log", f"{name}: log spacing needs START and STOP > 0, got {start:g}:{stop:g}")
    return Axis(name=name, start=start, stop=stop, count=count, log=log)


@dataclass(frozen=True)
class AtlasSpec:
    """Everything that determines an atlas's rows: the run's identity (see :meth:`manifest`)."""

    model: Model
    """The base model; every grid point changes only the varied parameters."""
    axes: tuple[Axis, ...]
    """The varied parameters, slowest-varying first (grid index order is C order)."""
    scheme: str
    """Scheme name, resolved (never None)."""
    dt: float
    """Time step (dimensionless)."""
    t_end: float
    """Final time (dimensionless); each run stops earlier when its impact ends."""

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape, one entry per axis."""
        return tuple(a.count for a in self.axes)

    @property
    def size(self) -> int:
        """Number of grid points."""
        return int(math.prod(self.shape))

    @property
    def names(self) -> tuple[str, ...]:
        """Varied parameter names."""
        return tuple(a.name for a in self.axes)

    def point(self, index: int) -> dict[str, float]:
        """Parameter values of grid point ``index`` (C order: the last axis varies fastest)."""
        if not 0 <= index < self.size:
            raise IndexError(index)
        multi = np.unravel_index(index, self.shape)
        return {a.name: float(v[k]) for a, v, k in zip(self.axes, self._values, multi)}

    @cached_property
    def _values(self) -> tuple[np.ndarray, ...]:
        return tuple(a.values() for a in self.axes)

    def columns(self) -> list[str]:
        """The columns of a row, in file order."""
        rods = [r.name for r in self.model.rods]
        return ([*self.names, "script"] + [f"t_contact_{r}" for r in rods] + ["t_approach_end"]
                + [f"t_separation_{r}" for r in rods]
                + ["t_capture", "t_impact_end", "max_crush", "t_max_crush", "v_final", "t_final", "invariants",
                   "error"])

    def model_point(self) -> dict[str, float] | None:
        """The base model's own values of the varied parameters (None if it has no value for one)."""
        try:
            return {a.name: self.model.value(a.name) for a in self.axes}
        except InputError:
            return None

    def manifest(self) -> dict:
        """The run's identity as stored in ``manifest.json``: resuming requires an equal one.

        The model enters by its rods and friction only; dt, t_end and the scheme are entries of their own,
        so that giving t_end (say) on the command line or in the model file makes no difference.
        """
        model = {"rods": [dataclasses.asdict(r) for r in self.model.rods],
                 "friction": dataclasses.asdict(self.model.friction)}
        return {"format": FORMAT, "model": model, "axes": [a.as_dict() for a in self.axes],
                "scheme": self.scheme, "dt": self.dt, "t_end": self.t_end, "columns": self.columns()}


def make_spec(model: Model, vary: Sequence[str | Axis], log: Iterable[str] = (), *, scheme: str | None = None,
              dt: float | None = None, t_end: float | None = None) -> AtlasSpec:
    """Validate the axes against ``model`` and resolve the run settings into an :class:`AtlasSpec`.

    ``vary`` holds ``NAME=START:STOP:COUNT`` strings or :class:`Axis` objects; ``log`` names the axes
    with geometric spacing. ``scheme``, ``dt`` and ``t_end`` (dimensionless) default to the model's.
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a fraccrash.Model, got {type(model).__name__}")
    log = set(log)
    if not 1 <= len(vary) <= MAX_AXES:
        raise InputError("--vary", f"give 1 to {MAX_AXES} parameters to vary, got {len(vary)}")
    axes = []
    for v in vary:
        if isinstance(v, Axis):
            # re-parsed so that an Axis built by hand gets the same checks as the --vary text
            axes.append(parse_vary(f"{v.name}={v.start!r}:{v.stop!r}:{v.count}", log=v.log or v.name in log))
        else:
            m = _SPEC_RE.match(v) if isinstance(v, str) else None
            axes.append(parse_vary(v, log=bool(m) and m.group(1) in log))
    names = [a.name for a in axes]
    for n in names:  # the rule fit's free names follow too: a name with no effect is an error
        try:
            model.check_effective(n, "--vary")
        except InputError as exc:
            raise InputError("--vary", f"{exc.rule} (parameters of this model: "
                             f"{', '.join(model.parameter_names())})") from None
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError("--vary", f"each parameter may be varied once, repeated: {', '.join(dup)}")
    for n in sorted(log):
        if n not in names:
            raise InputError("--log", f"{n!r} is not one of the varied parameters ({', '.join(names)})")
    sim = model.simulation
    settings_dt = sim.dt if dt is None else dt
    settings_t_end = sim.t_end if t_end is None else t_end
    Simulation(t_end=settings_t_end, dt=settings_dt)  # validates dt and t_end like a model file
    check_run_memory(len(model.rods), settings_dt, settings_t_end, field="dt")
    method = get_scheme(scheme if scheme is not None else sim.scheme)
    name = method.name
    slider = [r.name for r in model.rods if r.has_slider] + [n for n in names if n.endswith(".yield_force")]
    if slider and not method.supports_slider:
        raise InputError("--scheme", f"scheme {name!r} has no plastic slider ({slider[0].split('.')[0]} yields): "
                         "use pt2")
    size = math.prod(a.count for a in axes)
    need = size * _ROW_BYTES * (len(model.rods) * 2 + 12 + len(axes))
    have = available_memory()
    if have is not None and need > have:
        raise InputError("--vary", f"a grid of {size:.3g} points needs about {format_bytes(need)} of memory for "
                         f"its rows and {format_bytes(have)} is available: use fewer points")
    return AtlasSpec(model=model, axes=tuple(axes), scheme=name or DEFAULT_SCHEME, dt=float(settings_dt),
                     t_end=float(settings_t_end))


# -- one point ------------------------------------------------------------------------------------------
def evaluate_point(spec: AtlasSpec, index: int) -> dict[str, Any]:
    """Simulate grid point ``index`` and return its row (keys: :meth:`AtlasSpec.columns`).

    Missing events are None; an inadmissible point (any :class:`InputError` from the model or the run)
    gives ``script = ""``, None figures and the error message. Other exceptions propagate: they are
    faults, not properties of the point, and must not be stored as results.
    """
    values = spec.point(index)
    row: dict[str, Any] = dict.fromkeys(spec.columns())
    row.update(values)
    row["script"] = ""
    row["invariants"] = ""
    row["error"] = ""
    try:
        model = spec.model.with_values(values)
        result = simulate(model, scheme=spec.scheme, dt=spec.dt, t_end=spec.t_end)
    except InputError as exc:
        row["error"] = " ".join(str(exc).split())  # one line, whatever the message
        return row
    series = {"x": result.x, "v": result.v, "a": result.a, "the kinetic energy": result.energy.kinetic,
              "the energy residual": result.energy.residual}
    bad = next((k for k, arr in series.items() if not np.isfinite(arr).all()), None)
    if bad is not None:  # no NaN or infinity reaches atlas.csv: the point is outside the scheme's range
        t_bad = float(result.t[np.flatnonzero(~np.isfinite(series[bad]))[0]])
        row["error"] = (f"scheme {spec.scheme} overflowed: {bad} is not finite from t = {t_bad:.6g} (parameters "
                        "outside the range it can integrate at this dt)")
        return row
    row["script"] = result.script.value
    # the physics checked on every run (result.invariants): the names of those violated, '' when all hold
    row["invariants"] = " ".join(c.name for c in result.invariants.checks if not c.ok)
    for r in model.rods:
        row[f"t_contact_{r.name}"] = result.event_time(EventKind.CONTACT, r.name)
        row[f"t_separation_{r.name}"] = result.event_time(EventKind.SEPARATION, r.name)
    row["t_approach_end"] = result.event_time(EventKind.APPROACH_END)
    row["t_capture"] = result.event_time(EventKind.CAPTURE)
    row["t_impact_end"] = result.event_time(EventKind.IMPACT_END)
    row["t_max_crush"], row["max_crush"] = result.max_crush
    row["t_final"], _, row["v_final"] = result.final
    return row


def evaluate_batch(spec: AtlasSpec, indices: Sequence[int]) -> list[tuple[int, dict[str, Any]]]:
    """Rows of several grid points: the unit of work shipped to an executor."""
    return [(int(i), evaluate_point(spec, int(i))) for i in indices]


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


# -- executors ------------------------------------------------------------------------------------------
class InProcessExecutor(cf.Executor):
    """A :class:`concurrent.futures.Executor` that runs each task at submission, in this process."""

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        """Run ``fn(*args, **kwargs)`` now; return a completed future."""
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # KeyboardInterrupt is left to propagate
            fut.set_exception(exc)
        return fut


@dataclass
class ExecutorHandle:
    """An executor and what the sweep loop needs to know about it."""

    executor: cf.Executor
    """Where batches run."""
    slots: int
    """How many batches it runs at once (workers x threads)."""
    description: str
    """One line for the user, e.g. ``process pool, 2 workers``."""
    _close: Callable[[], None] = field(default=lambda: None, repr=False)
    """Releases what the executor holds (a pool's processes, a Dask client)."""

    def close(self) -> None:
        """Release the executor (and the Dask client, if any)."""
        self._close()

    def __enter__(self) -> ExecutorHandle:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def make_executor(workers: int | None = None, scheduler: str | None = None,
                  connect_timeout: float = 10.0) -> ExecutorHandle:
    """In-process (default), a local process pool (``workers``) or a Dask cluster (``scheduler``).

    Process-pool workers are started with ``spawn``: forking a process that runs threads (a Dask client,
    a test harness) can deadlock, and each worker loads the numba cache once anyway. A Dask cluster's
    workers need fraccrash installed; each runs a batch per thread.
    """
    if workers is not None and scheduler is not None:
        raise InputError("--workers", "give --workers (local processes) or --scheduler (Dask), not both")
    if scheduler is not None:
        check_scheduler_address(scheduler, probe_timeout=min(connect_timeout, 3.0))
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler", "needs Dask: pip install 'fraccrash[dask]'") from None
        try:
            client = Client(scheduler, timeout=connect_timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:  # unreachable, or not an address
            raise InputError("--scheduler", f"cannot reach a Dask scheduler at {scheduler}: {exc}") from None
        slots = sum(client.nthreads().values())  # threads per worker, summed
        executor = client.get_executor(pure=False)

        def close() -> None:
            executor.shutdown(wait=False)
            client.close()

        return ExecutorHandle(executor, max(1, slots), f"Dask cluster at {scheduler}, {slots} threads", close)
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise InputError("--workers", f"must be a whole number >= 1, got {workers!r}")
        import multiprocessing

        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                      initializer=_exit_with_parent, initargs=(os.getpid(),))

        def close_pool() -> None:
            pool.shutdown(wait=True, cancel_futures=True)

        return ExecutorHandle(pool, workers, f"process pool, {workers} workers", close_pool)
    return ExecutorHandle(InProcessExecutor(), 1, "in-process")


_SCHEDULER_RE = re.compile(r"^(?:(tcp|tls|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})/?$")


def check_scheduler_address(address: str, probe_timeout: float | None = 3.0) -> None:
    """Raise :class:`InputError` at once unless ``address`` is a Dask scheduler address that answers.

    The form is ``[tcp|tls|ws|wss://]HOST:PORT``; with ``probe_timeout`` a TCP connection is tried first,
    so an address where nothing listens is refused in at most that many seconds rather than after the
    client's own retries.
    """
    m = _SCHEDULER_RE.match(address.strip()) if isinstance(address, str) else None
    if not m:
        raise InputError("--scheduler", f"must be a Dask scheduler address [tcp://]HOST:PORT (e.g. "
                         f"tcp://127.0.0.1:8786), got {address!r}")
    host, port = m.group(2).strip("[]"), int(m.group(3))
    if not 0 < port < 65536:
        raise InputError("--scheduler", f"port must be in 1..65535, got {port}")
    if probe_timeout is None:
        return
    import socket

    try:
        socket.create_connection((host, port), timeout=probe_timeout).close()
    except OSError as exc:
        reason = exc.strerror or exc.__class__.__name__
        raise InputError("--scheduler", f"no Dask scheduler answers at {address} ({reason})") from None


def _exit_with_parent(parent: int) -> None:
    """Process-pool initializer: end this worker once its parent is gone.

    A pool worker blocks on its task queue forever if the parent is killed (kill -9 runs no clean-up), so
    without this each killed run would leave its idle workers behind.
    """
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="fraccrash-exit-with-parent", daemon=True).start()


def default_batch_size(pending: int, slots: int) -> int:
    """Points per task: at most 128, and about 16 tasks per slot (load balance, progress, little lost on a kill).

    A two-rod run at dt = 1e-4 takes ~1 ms, so 128 points make ~0.1 s of work per task: a Dask task's
    ~1-3 ms of overhead stays near 2 %, and a kill loses at most 2 batches per slot.
    """
    return max(1, min(128, math.ceil(pending / (16 * max(1, slots)))))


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
            raise InputError("--out", f"{d} exists and is not a directory")
        if not d.exists():
            return
        mpath = d / MANIFEST
        if not mpath.exists():
            if any(p.name != LOCK for p in d.iterdir()):
                raise InputError("--out", f"{d} is not empty and holds no atlas ({MANIFEST} missing); "
                                          "give a new or empty directory")
            return
        try:
            stored = json.loads(mpath.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError("--out", f"{mpath} is unreadable ({exc.__class__.__name__})") from None
        wanted = self._wanted_manifest()
        if not isinstance(stored, dict) or stored.get("format") != FORMAT:
            raise InputError("--out", f"{mpath} is not a {FORMAT} manifest")
        diff = [k for k in wanted if k not in ("format", "fraccrash") and stored.get(k) != wanted[k]]
        if diff:
            raise InputError("--out", f"{d} holds an atlas made with different arguments ({', '.join(diff)} "
                                      "differ); resuming needs the same model, --vary, --log, --scheme, --dt "
                                      "and --t-end: use another directory or delete this one")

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
            raise InputError("--out", f"{self.dir} is in use by another atlas run") from None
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
        lines = data.decode("utf-8").splitlines()
        header = next(csv.reader([lines[0]]))
        if header != self.header:
            raise InputError("--out", f"{path} has other columns than this atlas; delete the directory")
        width = len(self.header)
        for lineno, cells in enumerate(csv.reader(lines[1:]), start=2):
            try:
                index = int(cells[0])
                ok = len(cells) == width and 0 <= index < self.spec.size
            except (ValueError, IndexError):
                ok = False
            if not ok:
                raise InputError("--out", f"{path} line {lineno} is damaged; delete that line to resume")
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
    """Read an ``atlas.csv``."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise InputError(str(path), "empty atlas file")
    return AtlasTable(rows[0], rows[1:])


# -- the loop -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Progress:
    """The state of a running atlas, passed to the progress callback after every batch."""

    done: int
    """Points on disk, earlier runs included."""
    total: int
    """Points in the grid."""
    computed: int
    """Points computed by this run so far."""
    to_compute: int
    """Points this run has to compute (missing when it started)."""
    elapsed: float
    """Seconds since this run started computing."""
    warm_computed: int = 0
    """Points computed when the first batch completed (that batch carries the workers' start-up)."""
    warm_elapsed: float = 0.0
    """Seconds elapsed when the first batch completed."""

    @property
    def rate(self) -> float:
        """Points per second of this run, measured after the first batch when possible (0 before it)."""
        n, t = self.computed - self.warm_computed, self.elapsed - self.warm_elapsed
        if n > 0 and t > 0:
            return n / t
        return self.computed / self.elapsed if self.elapsed > 0 and self.computed else 0.0

    @property
    def eta(self) -> float | None:
        """Estimated seconds remaining (None before the first batch)."""
        r = self.rate
        return (self.to_compute - self.computed) / r if r > 0 else None


@dataclass(frozen=True)
class AtlasRun:
    """What :func:`run_atlas` returns."""

    table: AtlasTable
    """Every row, in grid index order (the content of atlas.csv)."""
    resumed: int
    """Points that were already on disk when the run started."""
    computed: int
    """Points this run computed."""
    elapsed: float
    """Seconds spent computing."""


def run_atlas(spec: AtlasSpec, out: str | Path, *, executor: ExecutorHandle | None = None,
              batch_size: int | None = None, progress: Callable[[Progress], None] | None = None) -> AtlasRun:
    """Compute every grid point missing from ``out`` and write ``out/atlas.csv``.

    Rows reach ``out/partial.csv`` as their batch completes (in any order); ``atlas.csv`` is written at
    the end in grid index order. An existing ``out`` made with other arguments is an :class:`InputError`.
    ``executor`` defaults to in-process (it is not closed here: the caller owns it).
    """
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                   or batch_size < 1):
        raise InputError("--batch-size", f"must be a whole number >= 1, got {batch_size!r}")
    handle = executor or make_executor()
    store = AtlasStore(out, spec)
    store.open()
    try:
        todo = store.missing()
        resumed = store.done
        size = batch_size or default_batch_size(len(todo), handle.slots)
        batches = iter([todo[k:k + size] for k in range(0, len(todo), size)])
        window = max(1, 2 * handle.slots) if not isinstance(handle.executor, InProcessExecutor) else 1
        t0 = time.perf_counter()
        computed = 0
        warm: tuple[int, float] = (0, 0.0)

        def report() -> None:
            if progress is not None:
                progress(Progress(store.done, spec.size, computed, len(todo), time.perf_counter() - t0, *warm))

        report()
        inflight: set[cf.Future] = set()
        try:
            while True:
                while len(inflight) < window:
                    batch = next(batches, None)
                    if batch is None:
                        break
                    inflight.add(handle.executor.submit(evaluate_batch, spec, batch))
                if not inflight:
                    break
                finished, inflight = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    rows = fut.result()
                    store.append(rows)
                    computed += len(rows)
                if warm == (0, 0.0):
                    warm = (computed, time.perf_counter() - t0)
                report()
        except BaseException:
            for fut in inflight:
                fut.cancel()
            raise
        elapsed = time.perf_counter() - t0
        table = store.finish()
    finally:
        store.close()
    return AtlasRun(table=table, resumed=resumed, computed=computed, elapsed=elapsed)
