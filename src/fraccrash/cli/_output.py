"""What every command shares about its outputs: the --out check, the writing, the final line.

Each command owns a known set of file names (its ``OUTPUTS``). Before any work, :func:`check_out_dir`
checks ``--out`` in one place: not empty, no path component is a regular file, the nearest existing
directory accepts new entries (a probe directory is made and removed: this is what catches ``/proc/x``
and ``/sys/x``, where permissions say yes and the kernel says no), and an existing directory holds no
regular file that the command does not write (sub-directories are left alone: ``out/`` may hold
``out/sim/``). After the work, :func:`write_outputs` replaces exactly the command's set:

* a new directory is built complete under a temporary name beside it and renamed into place, so it
  appears with all of its files or not at all;
* an existing directory gets every new file staged (written and fsync'd under a temporary name) first,
  then the renames in one burst, then the command's files that this run did not produce are removed
  (an SI ``simulate`` followed by a dimensionless one leaves no ``metrics.json``).

Every number is checked to be finite before anything is written (:func:`csv_bytes`, :func:`json_bytes`).
"""

from __future__ import annotations

import os
import secrets
import shutil
import sys
from collections.abc import Collection, Mapping
from pathlib import Path

from .._files import atomic_write, fsync_dir, is_temporary, write_temporary
from ..errors import InputError


# -- --out ----------------------------------------------------------------------------------------------
def _exists(p: Path) -> bool:
    try:
        return p.exists()
    except OSError:  # e.g. a component is a file (ENOTDIR) or unreadable
        return False


def check_out_dir(out: str | Path, owned: Collection[str] = (), command: str = "") -> Path:
    """Validate ``--out`` before any work is done (see the module docstring). Writes nothing."""
    if out is None or str(out).strip() == "":
        raise InputError("--out", "must name a directory, got an empty string")
    path = Path(out)
    absolute = Path(os.path.abspath(path))
    if os.path.lexists(absolute) and not _exists(absolute):
        raise InputError("--out", f"{path} is a broken symbolic link")
    existing = absolute
    while not _exists(existing):
        existing = existing.parent
    if not existing.is_dir():
        if existing == absolute:
            raise InputError("--out", f"{path} exists and is not a directory")
        raise InputError("--out", f"{path} cannot be created: {existing} is a file, not a directory")
    probe = existing / f".fraccrash-probe-{secrets.token_hex(6)}"
    try:
        os.mkdir(probe, 0o700)
        os.rmdir(probe)
    except OSError as exc:
        what = f"{path} is not writable" if existing == absolute else f"{path} cannot be created in {existing}"
        raise InputError("--out", f"{what} ({exc.strerror or exc.__class__.__name__})") from None
    if existing == absolute and owned is not None:
        _check_contents(absolute, path, set(owned), command)
    return path


def _check_contents(directory: Path, shown: Path, owned: set[str], command: str) -> None:
    foreign, blocked = [], []
    try:
        entries = sorted(os.scandir(directory), key=lambda e: e.name)
    except OSError as exc:
        raise InputError("--out", f"{shown} cannot be listed ({exc.strerror or exc.__class__.__name__})") from None
    for entry in entries:
        if is_temporary(entry.name):
            continue
        if entry.is_dir(follow_symlinks=False):
            if entry.name in owned:
                blocked.append(entry.name)
            continue
        if entry.name not in owned:
            foreign.append(entry.name)
    who = f"fraccrash {command}" if command else "this command"
    if blocked:
        raise InputError("--out", f"{shown}/{blocked[0]} is a directory where {who} writes a file")
    if foreign:
        shown_names = ", ".join(foreign[:4]) + (f" and {len(foreign) - 4} more" if len(foreign) > 4 else "")
        raise InputError("--out", f"{shown} holds files that {who} does not write ({shown_names}): give a new "
                                  "or empty directory, or one this command wrote")


def write_outputs(out: str | Path, files: Mapping[str, bytes], owned: Collection[str] | None = None) -> list[str]:
    """Write ``files`` (name -> bytes) into ``out``, replacing the command's set ``owned`` (default: just
    these names): owned files this run did not produce are removed. Returns the names written."""
    out = Path(out)
    owned = set(files) if owned is None else set(owned)
    extra = set(files) - owned
    if extra:  # a programming error, not user input
        raise RuntimeError(f"files outside the command's declared outputs: {sorted(extra)}")
    if not _exists(out):
        parent = out.parent if str(out.parent) else Path(".")
        parent.mkdir(parents=True, exist_ok=True)
        staging = parent / f".{out.name}.{secrets.token_hex(6)}.tmp"
        os.mkdir(staging, 0o777)  # the kernel applies the umask
        try:
            for name, data in files.items():
                atomic_write(staging / name, data, sync_dir=False)
            fsync_dir(staging)
            try:
                os.rename(staging, out)  # the whole set appears at once
            except OSError:  # created meanwhile: fall back to replacing in place
                _replace_in(out, {n: staging / n for n in files}, owned - set(files))
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)
        fsync_dir(parent)
        return list(files)
    staged = {}
    try:
        for name, data in files.items():
            staged[name] = write_temporary(out, name, data)
        _replace_in(out, staged, owned - set(files))
    except BaseException:
        for tmp in staged.values():
            tmp.unlink(missing_ok=True)
        raise
    return list(files)


def _replace_in(out: Path, staged: Mapping[str, Path], stale: Collection[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, tmp in staged.items():
        os.replace(tmp, out / name)
    for name in stale:
        (out / name).unlink(missing_ok=True)
    fsync_dir(out)


def wrote(command: str, names: Collection[str], out: str | Path, extra: str = "") -> None:
    """The final line of a command: what it wrote and where (on stderr, with the other status lines:
    stdout carries only results, such as fit's parameter table)."""
    tail = f"; {extra}" if extra else ""
    print(f"{command}: wrote {', '.join(names)} to {Path(out)}{os.sep}{tail}", file=sys.stderr, flush=True)


# -- file contents --------------------------------------------------------------------------------------
def _bad_number(field: str, file: str, value) -> InputError:
    return InputError(f"{file}: {field}", f"the computation gave {value}, which no output file may hold; "
                                          "nothing was written")


def csv_bytes(columns: Mapping[str, object], file: str = "csv") -> bytes:
    """Columns as CSV text: numbers with 12 significant digits, strings as they are (finite numbers only)."""
    import csv
    import io

    import numpy as np

    cols = [np.asarray(c) for c in columns.values()]
    for name, c in zip(columns, cols):
        if c.dtype.kind in "fc" and not np.isfinite(c).all():
            k = int(np.flatnonzero(~np.isfinite(c))[0])
            raise _bad_number(f"column {name} (row {k + 1})", file, c[k])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(columns))
    fmt = [(lambda v: format(float(v), ".12g")) if c.dtype.kind in "fiu" else str for c in cols]
    for row in zip(*cols):
        w.writerow([f(v) for f, v in zip(fmt, row)])
    return buf.getvalue().encode()


def _check_json(obj, where: str, file: str) -> None:
    import math

    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise _bad_number(where or "value", file, obj)
    elif isinstance(obj, Mapping):
        for k, v in obj.items():
            _check_json(v, f"{where}.{k}" if where else str(k), file)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _check_json(v, f"{where}[{i}]", file)


def json_bytes(obj, file: str = "json") -> bytes:
    """``obj`` as indented JSON; a NaN or an infinity anywhere is an error naming its key."""
    import json

    _check_json(obj, "", file)
    return (json.dumps(obj, indent=2, allow_nan=False) + "\n").encode()


def figure_bytes(fig) -> bytes:
    """A figure as PNG bytes (the figure is closed)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130)
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:  # a figure made through pyplot is registered there until closed
        plt.close(fig)
    return buf.getvalue()


# -- run settings ---------------------------------------------------------------------------------------
def add_run_options(p) -> None:
    """--scheme, --dt and --t-end: the run settings a command may override."""
    p.add_argument("--scheme", help="scheme name: paper, gl or pt2 (overrides the model file)")
    p.add_argument("--dt", type=float, help="time step, in the model file's units: s for SI files "
                   "(overrides the model file)")
    p.add_argument("--t-end", type=float, help="final time, in the model file's units: s for SI files "
                   "(overrides the model file)")


def add_tolerance_options(p) -> None:
    """--rtol and --atol: error-controlled steps (scheme pt2) instead of the fixed step --dt."""
    p.add_argument("--rtol", type=float, help="relative tolerance: error-controlled steps (scheme pt2), --dt "
                   "the first and largest step (overrides the model file; --atol defaults to it)")
    p.add_argument("--atol", type=float, help="absolute tolerance, dimensionless (x in the model's length "
                   "unit; --rtol defaults to it)")


def tolerance_field(args) -> str:
    """Where a run's tolerance came from, for messages: the flag given (--rtol before --atol), else the model
    file's field."""
    if getattr(args, "rtol", None) is not None:
        return "--rtol"
    if getattr(args, "atol", None) is not None:
        return "--atol"
    return "simulation.rtol"


def tolerance_overrides(args, model, scheme: str | None):
    """The model with --rtol / --atol as its ``[simulation] rtol / atol`` (checked, and refused for a scheme
    with fixed steps only, before any work); the model unchanged without them."""
    import dataclasses

    from ..model import check_tolerances
    from ..schemes import check_tolerance_support, get_scheme

    tols = check_tolerances(args.rtol, args.atol)
    if tols is None:
        return model
    name = scheme if scheme is not None else model.simulation.scheme
    check_tolerance_support(get_scheme(name), tolerance_field(args))
    sim = dataclasses.replace(model.simulation, scheme=name, rtol=tols[0], atol=tols[1])
    return dataclasses.replace(model, simulation=sim)


def time_unit(model) -> str:
    """' s' for SI models, '' for dimensionless ones (appended to times in messages)."""
    return " s" if model.units is not None else ""


def run_overrides(args, model, text_columns: int = 0) -> tuple[float | None, float | None]:
    """(dt, t_end) from --dt / --t-end, checked in the model file's units, then made dimensionless
    (None: not given). The memory the run needs is estimated and refused if it cannot fit; a command that
    writes the trajectory as text gives its number of columns (~20 characters each, held three times while
    the file is built)."""
    from ..model import check_run_memory
    from ..rheology import check_finite

    scale = model.units.time if model.units else 1.0
    u = time_unit(model)
    dt_user = model.simulation.dt * scale if args.dt is None else check_finite("--dt", args.dt)
    t_end_user = (model.simulation.t_end * scale if getattr(args, "t_end", None) is None
                  else check_finite("--t-end", args.t_end))
    flag_t = "--t-end" if getattr(args, "t_end", None) is not None else "simulation.t_end"
    flag_dt = "--dt" if args.dt is not None else "simulation.dt"
    if t_end_user <= 0:
        raise InputError(flag_t, f"must be > 0, got {t_end_user:g}{u}")
    if not 0 < dt_user < t_end_user:
        raise InputError(flag_dt, f"must satisfy 0 < dt < t_end, got dt={dt_user:g}{u}, t_end={t_end_user:g}{u}")
    sim = model.simulation
    check_run_memory(len(model.rods), dt_user / scale, t_end_user / scale, field=flag_dt,
                     shown=(dt_user, t_end_user, u), extra_per_step=60.0 * text_columns, rtol=sim.rtol,
                     atol=sim.atol, tol_field=tolerance_field(args))
    dt = None if args.dt is None else dt_user / scale
    t_end = None if getattr(args, "t_end", None) is None else t_end_user / scale
    return dt, t_end


def check_seed(seed: int) -> int:
    """--seed: a whole number >= 0 (numpy's generators refuse negative seeds)."""
    if seed < 0:
        raise InputError("--seed", f"must be a whole number >= 0, got {seed}")
    return seed


def comma_list(flag: str, text: str) -> list[str]:
    """The items of a comma-separated option (--schemes, --dt, --free): an empty item (``a,,b``, ``a,``) or an
    item given twice is an error, not dropped or run twice."""
    items = [s.strip() for s in text.split(",")]
    if any(not s for s in items):
        raise InputError(flag, f"an empty item in {text!r} (items are separated by single commas)")
    twice = next((s for i, s in enumerate(items) if s in items[:i]), None)
    if twice is not None:
        raise InputError(flag, f"{twice} given twice in {text!r}")
    return items


def positive_int(flag: str, value: int | None) -> None:
    """A count flag (--workers, --starts, --jobs, --batch-size): >= 1 when given."""
    if value is not None and value < 1:
        raise InputError(flag, f"must be >= 1, got {value}")


# -- the numba compile notice ---------------------------------------------------------------------------
_ANNOUNCED = False
_LISTENER = None


def announce_compilation(stream=None) -> None:
    """Print one line on stderr when the numerical kernels start compiling (cache misses only), once per
    command: the listener stays until :func:`end_compilation_notice`."""
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return
    try:
        from numba.core import event
    except ImportError:  # pragma: no cover - numba is a dependency; the kernels then run interpreted
        return

    class _Notice(event.Listener):
        def on_start(self, ev) -> None:
            global _ANNOUNCED
            if not _ANNOUNCED:
                _ANNOUNCED = True
                print("fraccrash: compiling the numerical kernels, first run only (about 10 s)...",
                      file=stream or sys.stderr, flush=True)

        def on_end(self, ev) -> None:
            pass

    global _LISTENER, _ANNOUNCED
    if _LISTENER is None:
        _ANNOUNCED = False
        _LISTENER = _Notice()
        event.register("numba:compile", _LISTENER)


def end_compilation_notice() -> None:
    """Remove the listener of :func:`announce_compilation` (``main`` calls this when a command ends)."""
    global _LISTENER
    if _LISTENER is not None:
        from numba.core import event

        event.unregister("numba:compile", _LISTENER)
        _LISTENER = None


DIVERGED_SPEED = 1e3
"""|v| above this (dimensionless: times the impact speed) is a diverged run, refused like an overflow. A
passive model never exceeds 1; a run between 1 and this is written with its violated invariants flagged
(gl at eps = 1e8, dt = 1e-4 reaches 19.6 and creates 404 KE(0): docs/numerics.md), one beyond it holds no
simulation any more (pt2 at eps = 1e200 wrote v = -6.7e14)."""


def check_finite_result(result, model) -> None:
    """Refuse a run whose trajectory holds a NaN or an infinity (the scheme overflowed): one line naming
    where it happened and the stiffest rod, before anything is written."""
    import numpy as np

    series = {"x": result.x, "v": result.v, "a": result.a, "q": result.friction,
              **{f"f_{k}": f for k, f in result.forces.items()},
              "the kinetic energy": result.energy.kinetic, "the energy residual": result.energy.residual}
    for name, arr in series.items():
        bad = ~np.isfinite(arr)
        if name == "v":
            # a passive model never moves faster than it hit (|v| <= 1, its kinetic energy can only fall): far
            # beyond that a scheme diverged without overflowing (see DIVERGED_SPEED)
            bad |= np.abs(np.nan_to_num(arr)) > DIVERGED_SPEED
        if bad.any():
            scale = model.units.time if model.units else 1.0
            u = time_unit(model)
            t_bad = float(result.t[int(np.flatnonzero(bad)[0])]) * scale
            beyond = f" or |v| > {DIVERGED_SPEED:g} times the impact speed" if name == "v" else ""
            stiff = max(model.rods, key=lambda r: r.eps)
            field = "stiffness" if model.units else "eps"
            value = model.units.eps_to_stiffness(stiff.eps) if model.units else stiff.eps
            raise InputError(f"{stiff.name}.{field}",
                             f"scheme {result.scheme} overflowed: {name} is not finite{beyond} from t = {t_bad:.6g}{u} "
                             f"(dt = {result.dt * scale:g}{u}); the parameters are outside the range it can "
                             f"integrate (stiffest rod {stiff.name!r}: {field} = {value:g}); nothing was written")


def warm_up(model, scheme: str | None, dt: float | None = None, t_end: float | None = None) -> None:
    """Compile the kernels in this process (with the notice) before worker processes start: the workers
    then load them from numba's cache instead of each compiling its own copy, in silence."""
    from ..errors import InputError
    from ..simulate import simulate

    announce_compilation()
    try:
        simulate(model, scheme=scheme, dt=dt, t_end=t_end)
    except InputError:  # a base model the run settings do not admit: the workers will say so per point
        pass


def check_scheme(name: str | None, flag: str = "--scheme") -> str | None:
    """A scheme flag names a registered scheme (the error names the flag); None passes (the default)."""
    if name is None:
        return None
    from ..schemes import get_scheme

    try:
        return get_scheme(name).name
    except InputError as exc:
        raise InputError(flag, exc.rule) from None
