"""The grid of an atlas and what one grid point gives.

:func:`parse_vary` / :func:`make_spec`: grid axes ``NAME=START:STOP:COUNT`` (linear or log spacing) and the
:class:`AtlasSpec` that fixes a run (model, axes, scheme, dt, t_end). :func:`evaluate_point` /
:func:`evaluate_batch`: one grid point -> one plain-dict row (the columns of :meth:`AtlasSpec.columns`).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from ..errors import InputError
from ..events import EventKind, classify
from ..model import Model, Simulation, available_memory, check_run_memory, format_bytes
from ..schemes import DEFAULT_SCHEME, check_slider_support, check_tolerance_support, get_scheme
from ..result import EnergyAccount, check_invariants, energy_arrays
from ..simulate import run_checked
from .store import FORMAT

MAX_AXES = 3
"""An atlas varies one to three parameters."""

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

    def __post_init__(self) -> None:
        # the rules of an axis, whether it was built by hand or parsed from NAME=START:STOP:COUNT
        name = self.name
        if not isinstance(name, str) or not name:
            raise InputError("vary", f"an axis needs a dotted parameter name, got {name!r}")
        if any(isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating))
               for v in (self.start, self.stop)):
            raise InputError("vary", f"{name}: START and STOP must be numbers, got {self.start!r}:{self.stop!r}")
        start, stop = float(self.start), float(self.stop)
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise InputError("vary", f"{name}: START and STOP must be finite, got {start:g}:{stop:g}")
        count = self.count
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)):
            raise InputError("vary", f"{name}: COUNT must be a whole number, got {count!r}")
        if count < 1:
            raise InputError("vary", f"{name}: COUNT must be >= 1, got {count}")
        if count == 1 and start != stop:
            raise InputError("vary", f"{name}: COUNT 1 needs START = STOP, got {start:g}:{stop:g}")
        if self.log and not (start > 0 and stop > 0):
            raise InputError("log", f"{name}: log spacing needs START and STOP > 0, got {start:g}:{stop:g}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "stop", stop)
        object.__setattr__(self, "count", int(count))
        object.__setattr__(self, "log", bool(self.log))

    def values(self) -> np.ndarray:
        """The grid values along this axis."""
        if self.log:
            return np.geomspace(self.start, self.stop, self.count)
        return np.linspace(self.start, self.stop, self.count)

    def as_dict(self) -> dict:
        """The axis as stored in the manifest."""
        return {"name": self.name, "start": self.start, "stop": self.stop, "count": self.count, "log": self.log}


def parse_vary(text: str, log: bool = False) -> Axis:
    """Parse ``NAME=START:STOP:COUNT`` into an :class:`Axis` (which checks the numbers).

    Only the syntax and the numbers are checked here; :func:`make_spec` checks the name against a model.

    Parameters
    ----------
    text
        ``NAME=START:STOP:COUNT``, e.g. ``friction.mu=0:10:21``.
    log
        Geometric spacing (START and STOP > 0).

    Returns
    -------
    Axis
    """
    m = _SPEC_RE.match(text) if isinstance(text, str) else None
    if not m:
        raise InputError("vary", f"expected NAME=START:STOP:COUNT (e.g. friction.mu=0:10:21), got {text!r}")
    name, a, b, c = m.groups()
    try:
        start, stop = float(a), float(b)
    except ValueError:
        raise InputError("vary", f"{name}: START and STOP must be numbers, got {a!r}:{b!r}") from None
    try:
        count = int(c)
    except ValueError:
        raise InputError("vary", f"{name}: COUNT must be a whole number, got {c!r}") from None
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
        so that giving t_end (say) on the command line or in the model file makes no difference. An atlas
        with error-controlled steps (the model's ``simulation.rtol``) also records rtol and atol, so its rows
        never mix with fixed-step ones (a fixed-step manifest has no such entries, as before they existed).
        """
        model = {"rods": [dataclasses.asdict(r) for r in self.model.rods],
                 "friction": dataclasses.asdict(self.model.friction)}
        out = {"format": FORMAT, "model": model, "axes": [a.as_dict() for a in self.axes],
               "scheme": self.scheme, "dt": self.dt, "t_end": self.t_end}
        if self.model.simulation.rtol is not None:
            out |= {"rtol": self.model.simulation.rtol, "atol": self.model.simulation.atol}
        return out | {"columns": self.columns()}


def make_spec(model: Model, vary: Sequence[str | Axis], log: Iterable[str] = (), *, scheme: str | None = None,
              dt: float | None = None, t_end: float | None = None) -> AtlasSpec:
    """Validate the axes against ``model`` and resolve the run settings into an :class:`AtlasSpec`.

    ``vary`` holds ``NAME=START:STOP:COUNT`` strings or :class:`Axis` objects; ``log`` names the axes
    with geometric spacing. ``scheme``, ``dt`` and ``t_end`` (dimensionless) default to the model's.

    Parameters
    ----------
    model
        The base model.
    vary
        One to three axes: ``NAME=START:STOP:COUNT`` strings or :class:`Axis` objects.
    log
        Names of the axes with geometric spacing.
    scheme
        Scheme name; None: the model's, else the default.
    dt, t_end
        Run settings (dimensionless); None: the model's.

    Returns
    -------
    AtlasSpec
        Everything that fixes the atlas's rows.
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a fraccrash.Model, got {type(model).__name__}")
    for name, given in (("vary", vary), ("log", log)):
        if isinstance(given, str):   # a lone string would be read letter by letter ("got 17", "i given twice")
            raise InputError(name, f"must be a list of names or specs, got the string {given!r}: wrap it in a list")
    log = list(log)
    twice = next((n for i, n in enumerate(log) if n in log[:i]), None)
    if twice is not None:
        raise InputError("log", f"{twice} given twice")
    log = set(log)
    if not 1 <= len(vary) <= MAX_AXES:
        raise InputError("vary", f"give 1 to {MAX_AXES} parameters to vary, got {len(vary)}")
    axes = []
    for v in vary:
        if isinstance(v, Axis):  # checked when it was built; log may be asked for here too
            axes.append(dataclasses.replace(v, log=True) if v.name in log and not v.log else v)
        else:
            m = _SPEC_RE.match(v) if isinstance(v, str) else None
            axes.append(parse_vary(v, log=bool(m) and m.group(1) in log))
    names = [a.name for a in axes]
    for n in names:  # the rule fit's free names follow too: a name with no effect is an error
        try:
            model.check_effective(n, "vary", names)
        except InputError as exc:
            raise InputError("vary", f"{exc.rule} (parameters of this model: "
                             f"{', '.join(model.parameter_names())})") from None
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError("vary", f"each parameter may be varied once, repeated: {', '.join(dup)}")
    for n in sorted(log):
        if n not in names:
            raise InputError("log", f"{n!r} is not one of the varied parameters ({', '.join(names)})")
    sim = model.simulation
    settings_dt = sim.dt if dt is None else dt
    settings_t_end = sim.t_end if t_end is None else t_end
    Simulation(t_end=settings_t_end, dt=settings_dt)  # validates dt and t_end like a model file
    # a t_end before a rod's engage_time fails every point alike unless an engagement time is varied: refused
    # here, as simulate refuses it, instead of a grid of error rows
    varied_rods = {n.split(".")[0] for n in names if n.endswith(".engage_time")}
    for r in model.rods:
        if r.name not in varied_rods and r.engage_time is not None and r.engage_time >= settings_t_end:
            model.check_engagement(settings_t_end, "t_end" if t_end is not None else "simulation.t_end")
    check_run_memory(len(model.rods), settings_dt, settings_t_end, field="dt", rtol=sim.rtol, atol=sim.atol,
                     tol_field="simulation.rtol")
    method = get_scheme(scheme if scheme is not None else sim.scheme)
    name = method.name
    check_slider_support(method, [r.name for r in model.rods if r.has_slider]
                         + [n.split(".")[0] for n in names if n.endswith(".yield_force")])
    check_tolerance_support(method, None if sim.rtol is None else "simulation.rtol")
    size = math.prod(a.count for a in axes)
    need = size * _ROW_BYTES * (len(model.rods) * 2 + 12 + len(axes))
    have = available_memory()
    if have is not None and need > have:
        raise InputError("vary", f"a grid of {size:.3g} points needs about {format_bytes(need)} of memory for "
                         f"its rows and {format_bytes(have)} is available: use fewer points")
    return AtlasSpec(model=model, axes=tuple(axes), scheme=name or DEFAULT_SCHEME, dt=float(settings_dt),
                     t_end=float(settings_t_end))


# -- one point ------------------------------------------------------------------------------------------
def evaluate_point(spec: AtlasSpec, index: int) -> dict[str, Any]:
    """Simulate grid point ``index`` and return its row (keys: :meth:`AtlasSpec.columns`).

    Missing events are None; an inadmissible point (any :class:`InputError` from the model or the run)
    gives ``script = ""``, None figures and the error message. Other exceptions propagate: they are
    faults, not properties of the point, and must not be stored as results.

    Parameters
    ----------
    spec
        The atlas.
    index
        Grid index, 0 <= index < ``spec.size`` (C order).

    Returns
    -------
    dict
        The row, keyed by column name.
    """
    values = spec.point(index)
    row: dict[str, Any] = dict.fromkeys(spec.columns())
    row.update(values)
    row["script"] = ""
    row["invariants"] = ""
    row["error"] = ""
    try:
        model = spec.model.with_values(values)
        method, raw, _, _ = run_checked(model, scheme=spec.scheme, dt=spec.dt, t_end=spec.t_end)
    except InputError as exc:
        row["error"] = " ".join(str(exc).split())  # one line, whatever the message
        return row
    # what simulate's SimulationResult would give (its energy, invariants, events, max crush, final state), read
    # from the run's arrays: the result's construction was 12-21 % of a point (one test compares the two)
    names = tuple(r.name for r in model.rods)
    ke, W, wq, residual = energy_arrays(raw.x, raw.v, raw.forces, raw.forces_left, raw.friction)
    series = {"x": raw.x, "v": raw.v, "a": raw.a, "the kinetic energy": ke, "the energy residual": residual}
    bad = next((k for k, arr in series.items() if not np.isfinite(arr).all()), None)
    if bad is not None:  # no NaN or infinity reaches atlas.csv: the point is outside the scheme's range
        t_bad = float(raw.t[np.flatnonzero(~np.isfinite(series[bad]))[0]])
        row["error"] = (f"scheme {spec.scheme} overflowed: {bad} is not finite from t = {t_bad:.6g} (parameters "
                        "outside the range it can integrate at this dt)")
        return row
    row["script"] = classify(raw.events, names).value
    # the physics checked on every run (as result.invariants): the names of those violated, '' when all hold
    energy = EnergyAccount(kinetic=ke, rods={k: W[i] for i, k in enumerate(names)}, friction=wq, residual=residual)
    invariants = check_invariants(raw.t, raw.x, {k: raw.forces[i] for i, k in enumerate(names)}, raw.friction,
                                  raw.events, energy, model.friction.mu, method.energy_tolerance,
                                  None if raw.plastic is None else {k: raw.plastic[i] for i, k in enumerate(names)},
                                  tuple(raw.friction_switch))
    row["invariants"] = " ".join(c.name for c in invariants.checks if not c.ok)
    first: dict[tuple[EventKind, str | None], float] = {}
    for ev in raw.events:
        first.setdefault((ev.kind, ev.rod), ev.t)
    for r in names:
        row[f"t_contact_{r}"] = first.get((EventKind.CONTACT, r))
        row[f"t_separation_{r}"] = first.get((EventKind.SEPARATION, r))
    row["t_approach_end"] = first.get((EventKind.APPROACH_END, None))
    row["t_capture"] = first.get((EventKind.CAPTURE, None))
    row["t_impact_end"] = first.get((EventKind.IMPACT_END, None))
    k = int(np.argmax(raw.x))
    row["t_max_crush"], row["max_crush"] = float(raw.t[k]), float(raw.x[k])
    row["t_final"], row["v_final"] = float(raw.t[-1]), float(raw.v[-1])
    return row


def evaluate_batch(spec: AtlasSpec, indices: Sequence[int]) -> list[tuple[int, dict[str, Any]]]:
    """Rows of several grid points: the unit of work shipped to an executor."""
    return [(int(i), evaluate_point(spec, int(i))) for i in indices]
