"""The problem: a rigid block with N parallel viscoelastic rods against a rigid wall (section 2).

All quantities are dimensionless (eqs. 6-9 and 16): the block has unit mass and unit initial velocity,
x'' = -sum_i f_i - q  (eqs. 7, 17, 19 with the sign of q set by the Coulomb law, eq. 14).
A model loaded from an SI file keeps its :class:`~fraccrash.units.SIUnits` so results can be given in SI.

Parameters are addressed by dotted names, ``<rod name>.<field>`` or ``friction.mu``, both in model files
and in :meth:`Model.with_values`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import re
from dataclasses import dataclass, field

from .errors import InputError
from .rheology import ZenerLaw, check_finite, distinct, validate_law
from .units import SIUnits

FRICTION_MODES = ("after-approach", "always", "never")
"""When the dry friction of the blocked wheels acts (section 2.2: from the end of the approach, T2)."""

_NAME_RULE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_RESERVED = {"friction", "simulation", "units", "rods"}


@dataclass(frozen=True)
class Rod:
    """One viscoelastic rod, eq. (8) or (18), with its engagement rule."""

    name: str
    """Identifier used in dotted parameter names and output columns (letters, digits, underscore)."""
    alpha: float
    """Derivative order, 0 < alpha <= 1."""
    tau_x: float
    """Retardation time of the compression (dimensionless), tau_x > tau_f."""
    tau_f: float
    """Relaxation time of the force (dimensionless), tau_f >= 0."""
    eps: float
    """Dimensionless stiffness, eps > 0."""
    gap: float | None = None
    """Block displacement at which the rod touches the wall (0 for the front rod); excludes engage_time."""
    engage_time: float | None = None
    """Time at which the rod touches the wall (the paper fixes T1 = 0.046); excludes gap."""
    yield_force: float | None = None
    """Yield force f_y > 0 of a plastic slider in series with the Zener element; None: no slider."""
    hardening: float | None = None
    """Hardening stiffness H >= 0 of the slider (the yield force grows as f_y + H p); needs yield_force."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME_RULE.match(self.name) or self.name in _RESERVED:
            raise InputError("rods.name", f"must be an identifier (letters, digits, _) and not one of "
                             f"{sorted(_RESERVED)}, got {self.name!r}")
        validate_law(self.alpha, self.tau_x, self.tau_f, self.eps, prefix=self.name)
        for key in ("alpha", "tau_x", "tau_f", "eps"):
            object.__setattr__(self, key, float(getattr(self, key)))
        if (self.gap is None) == (self.engage_time is None):
            raise InputError(f"{self.name}.gap", "give exactly one of gap and engage_time")
        if self.gap is not None:
            gap = check_finite(f"{self.name}.gap", self.gap)
            if gap < 0:
                raise InputError(f"{self.name}.gap", f"must be >= 0, got {gap:g}")
            object.__setattr__(self, "gap", gap)
        else:
            t = check_finite(f"{self.name}.engage_time", self.engage_time)
            if t < 0:
                raise InputError(f"{self.name}.engage_time", f"must be >= 0, got {t:g}")
            object.__setattr__(self, "engage_time", t)
        _check_slider(self)

    @property
    def has_slider(self) -> bool:
        """True when the rod carries a plastic slider (a yield force)."""
        return self.yield_force is not None

    @property
    def law(self) -> ZenerLaw:
        """The rod's constitutive law."""
        return ZenerLaw(self.alpha, self.tau_x, self.tau_f, self.eps)


@dataclass(frozen=True)
class Friction:
    """Set-valued Coulomb dry friction of the blocked wheels, eq. (14)."""

    mu: float = 0.0
    """Friction coefficient (q = mu m g; dimensionless q = mu), mu >= 0."""
    active: str = "never"
    """``after-approach`` (from the end of the approach, as in the paper), ``always`` or ``never``."""

    def __post_init__(self) -> None:
        mu = check_finite("friction.mu", self.mu)
        if mu < 0:
            raise InputError("friction.mu", f"must be >= 0, got {mu:g}")
        object.__setattr__(self, "mu", mu)
        if self.active not in FRICTION_MODES:
            raise InputError("friction.active", f"must be one of {', '.join(FRICTION_MODES)}, got {self.active!r}")


def check_settings(t_end: float, dt: float, unit: str = "") -> tuple[float, float]:
    """The rule of the run settings, t_end > 0 and 0 < dt < t_end, with the values as floats.

    ``unit`` is appended to the values quoted in a message (a model file checks its own values first,
    in seconds for an SI file).
    """
    t_end = check_finite("simulation.t_end", t_end)
    dt = check_finite("simulation.dt", dt)
    if t_end <= 0:
        raise InputError("simulation.t_end", f"must be > 0, got {t_end:g}{unit}")
    if not 0 < dt < t_end:
        raise InputError("simulation.dt", f"must satisfy 0 < dt < t_end, got dt={dt:g}{unit}, t_end={t_end:g}{unit}")
    return t_end, dt


TOLERANCE_RANGE = (1e-13, 0.1)
"""Admissible tolerances: below 1e-13 the error estimate is rounding; above 0.1 it is not an estimate."""


def check_tolerances(rtol: float | None, atol: float | None, prefix: str = "") -> tuple[float, float] | None:
    """The rule of the error-control tolerances (dimensionless): each given one a number in TOLERANCE_RANGE;
    a missing one takes the other's value. Returns (rtol, atol), or None when neither is given (fixed
    steps). ``prefix`` is put before the field names in messages (``"simulation."`` for a model file)."""
    if rtol is None and atol is None:
        return None
    out = []
    for name, value in (("rtol", rtol), ("atol", atol)):
        if value is None:
            out.append(None)
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(prefix + name, f"must be a finite number, got {value!r}")
        lo, hi = TOLERANCE_RANGE
        if not lo <= value <= hi:
            raise InputError(prefix + name, f"must be in [{lo:g}, {hi:g}], got {value!r}")
        out.append(float(value))
    r, a = out
    return (a if r is None else r), (r if a is None else a)


@dataclass(frozen=True)
class Simulation:
    """Default run settings stored in a model file (overridable per call)."""

    t_end: float
    """Final time (dimensionless); the run stops earlier when the impact ends."""
    dt: float
    """Time step (dimensionless), 0 < dt < t_end."""
    scheme: str | None = None
    """Scheme name; ``None`` means the library default."""
    rtol: float | None = None
    """Relative tolerance of error-controlled stepping (scheme ``pt2``); None (with ``atol``): fixed steps."""
    atol: float | None = None
    """Absolute tolerance (dimensionless); a missing one of the two takes the other's value."""

    def __post_init__(self) -> None:
        t_end, dt = check_settings(self.t_end, self.dt)
        from .schemes import check_tolerance_support, get_scheme  # the registry's rules, named as these fields

        if self.scheme is not None:
            if not isinstance(self.scheme, str):
                raise InputError("simulation.scheme", f"must be a string, got {self.scheme!r}")
            try:
                get_scheme(self.scheme)
            except InputError as exc:
                raise InputError("simulation.scheme", exc.rule) from None
        tols = check_tolerances(self.rtol, self.atol, "simulation.")
        check_tolerance_support(get_scheme(self.scheme), None if tols is None else "simulation.rtol")
        object.__setattr__(self, "t_end", t_end)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "rtol", None if tols is None else tols[0])
        object.__setattr__(self, "atol", None if tols is None else tols[1])


@dataclass(frozen=True)
class Model:
    """A block with parallel rods, dry friction and default run settings. Immutable."""

    rods: tuple[Rod, ...]
    """The rods, in file order (the first is usually the front rod, gap 0)."""
    friction: Friction = field(default_factory=Friction)
    """Dry friction of the blocked wheels."""
    simulation: Simulation = field(default_factory=lambda: Simulation(t_end=0.151, dt=1e-4))
    """Default run settings."""
    units: SIUnits | None = None
    """SI scales when the model came from an SI file (results then carry SI columns)."""
    name: str = "model"
    """A label for reports (the file stem when loaded from a file)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "rods", tuple(self.rods))
        if not self.rods:
            raise InputError("rods", "at least one [[rods]] entry is required")
        names = [r.name for r in self.rods]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise InputError("rods.name", f"must be unique, repeated: {', '.join(sorted(dup))}")
        check_column_names(names)

    def check_engagement(self, t_end: float, field: str = "t_end") -> None:
        """Raise :class:`InputError` unless every rod's ``engage_time`` is before ``t_end`` (dimensionless;
        the message quotes seconds for an SI model): a rod engaged after the run would have no effect.

        Parameters
        ----------
        t_end
            The run's final time (dimensionless).
        field
            How the message names ``t_end`` (``simulation.t_end`` for a model file's own setting).
        """
        ts, unit = (self.units.time, " s") if self.units is not None else (1.0, "")
        for r in self.rods:
            if r.engage_time is not None and r.engage_time >= t_end:
                shown_e, shown_t = distinct(r.engage_time * ts, t_end * ts)
                raise InputError(f"{r.name}.engage_time", f"must be < {field}, got {shown_e}{unit} >= {shown_t}{unit}")

    def rod(self, name: str) -> Rod:
        """The rod called ``name``."""
        for r in self.rods:
            if r.name == name:
                return r
        raise InputError(name, f"no rod of that name (rods: {', '.join(r.name for r in self.rods)})")

    # -- dotted parameter access -------------------------------------------------------------------
    def parameter_names(self) -> list[str]:
        """Every dotted name that has an effect on this model (the names a fit or an atlas may vary).

        ``friction.mu`` is one only when the friction can act (``friction.active`` is not ``never``); a
        rod has ``gap`` or ``engage_time``, whichever engages it.
        """
        names = []
        for r in self.rods:
            names += [f"{r.name}.{k}" for k in ("alpha", "tau_x", "tau_f", "eps")]
            names.append(f"{r.name}.gap" if r.gap is not None else f"{r.name}.engage_time")
            if r.yield_force is not None:   # a slider: its hardening acts too (none given is H = 0)
                names += [f"{r.name}.yield_force", f"{r.name}.hardening"]
        return names + (["friction.mu"] if self.friction.active != "never" else [])

    def check_effective(self, dotted: str, field: str = "", given: tuple[str, ...] | list[str] = ()) -> None:
        """Raise :class:`InputError` (naming ``field``, default the name) unless ``dotted`` has an effect.

        The one rule the fit (``free``) and the atlas (``vary``) share: an unknown name, a rod field the
        rod does not use (``gap`` on a rod engaged at ``engage_time``, or the reverse) and
        ``friction.mu`` on a model whose friction never acts are errors, not silent no-ops or switches.
        ``given``: the other names given with it (a rod's ``hardening`` acts when its ``yield_force`` is
        given too, adding the slider).
        """
        field = field or dotted
        if dotted in self.parameter_names():
            return
        owner, key = _split(dotted)
        if owner == "friction":
            if key == "mu":
                raise InputError(field, "friction.mu has no effect: the model's friction never acts (no "
                                 "[friction] table, or active = \"never\"); add a [friction] table to vary it")
            raise InputError(field, f"{dotted!r}: the only numeric friction parameter is friction.mu")
        rod = self.rod(owner) if owner in {r.name for r in self.rods} else None
        if rod is None:
            raise InputError(field, f"{dotted!r}: no rod {owner!r} (rods: {', '.join(r.name for r in self.rods)})")
        if key == "yield_force":  # a rod without a slider: giving it a yield force adds one
            return
        if key == "hardening" and f"{owner}.yield_force" in given:
            return
        if key == "hardening":
            raise InputError(field, f"{dotted} has no effect: rod {owner!r} has no slider (no yield_force); "
                             "give it a yield_force too")
        if key in ("gap", "engage_time"):
            used = "gap" if rod.gap is not None else "engage_time"
            raise InputError(field, f"{dotted} has no effect: rod {owner!r} is engaged by {used}, not {key} "
                             f"(change the model file to switch it)")
        raise InputError(field, f"{dotted!r}: unknown rod parameter {key!r} (one of {', '.join(_ROD_NUMERIC)})")

    def value(self, dotted: str) -> float:
        """The value of a dotted parameter, e.g. ``long.alpha`` or ``friction.mu``."""
        owner, key = _split(dotted)
        if owner == "friction":
            if key != "mu":
                raise InputError(dotted, "the only numeric friction parameter is friction.mu")
            return self.friction.mu
        rod = self.rod(owner)
        if key not in _ROD_NUMERIC:
            raise InputError(dotted, f"unknown rod parameter {key!r} (one of {', '.join(_ROD_NUMERIC)})")
        v = getattr(rod, key)
        if v is None and key == "hardening" and rod.yield_force is not None:
            return 0.0   # a slider without hardening given: H = 0
        if v is None and key in ("yield_force", "hardening"):
            raise InputError(dotted, f"rod {owner!r} has no {key} (no slider; set it in the model file)")
        if v is None:
            other = "engage_time" if key == "gap" else "gap"
            raise InputError(dotted, f"rod {owner!r} is engaged by {other}, not {key}")
        return v

    def with_values(self, values: dict[str, float]) -> Model:
        """A new model with the dotted parameters replaced (validated like a model file).

        Setting ``<rod>.gap`` on a rod engaged by time (or the reverse) switches its engagement rule.
        """
        # shallow field copies (every field is a scalar or a string); the rods not named keep their object
        rods = {r.name: r for r in self.rods}
        changed: dict[str, dict] = {}
        friction = None
        for dotted, v in values.items():
            owner, key = _split(dotted)
            if owner == "friction":
                if key != "mu":
                    raise InputError(dotted, "the only numeric friction parameter is friction.mu")
                friction = v
                continue
            if owner not in rods:
                raise InputError(dotted, f"no rod {owner!r} (rods: {', '.join(rods)})")
            if key not in _ROD_NUMERIC:
                raise InputError(dotted, f"unknown rod parameter {key!r} (one of {', '.join(_ROD_NUMERIC)})")
            d = changed.setdefault(owner, {})
            d[key] = v
            if key == "gap":
                d["engage_time"] = None
            elif key == "engage_time":
                d["gap"] = None
        new_rods = tuple(dataclasses.replace(r, **changed[r.name]) if r.name in changed else r for r in self.rods)
        new_friction = self.friction if friction is None else dataclasses.replace(self.friction, mu=friction)
        # the changed rods and friction are validated above (their __post_init__); the model's own rules (rod
        # names: unique, no colliding columns) hold already, as no name changed: a copy, not a new check
        new = copy.copy(self)
        object.__setattr__(new, "rods", new_rods)
        object.__setattr__(new, "friction", new_friction)
        return new

    @property
    def steps(self) -> int:
        """Number of steps of the default run."""
        return int(math.ceil(self.simulation.t_end / self.simulation.dt - 1e-9))


_ROD_NUMERIC = ("alpha", "tau_x", "tau_f", "eps", "gap", "engage_time", "yield_force", "hardening")


def _check_slider(rod: Rod) -> None:
    """The slider's rules: f_y > 0 finite, 0 <= H finite, hardening only with a yield force."""
    if rod.yield_force is not None:
        fy = check_finite(f"{rod.name}.yield_force", rod.yield_force)
        if not fy > 0:
            raise InputError(f"{rod.name}.yield_force", f"must be > 0, got {fy:g}")
        object.__setattr__(rod, "yield_force", fy)
    if rod.hardening is not None:
        hh = check_finite(f"{rod.name}.hardening", rod.hardening)
        if rod.yield_force is None:
            raise InputError(f"{rod.name}.hardening", "needs yield_force (hardening of a slider the rod does not have)")
        if hh < 0:
            raise InputError(f"{rod.name}.hardening", f"must be >= 0, got {hh:g}")
        object.__setattr__(rod, "hardening", hh)

ROD_COLUMNS = ("f_{}", "f_{}_N", "p_{}", "p_{}_m", "t_contact_{}", "t_separation_{}")
"""Every output column named after a rod (trajectory.csv, its SI columns, atlas.csv)."""
FIXED_COLUMNS = ("t", "x", "v", "a", "q", "phase", "t_s", "x_m", "v_m_s", "a_m_s2", "q_N", "index", "script",
                 "t_approach_end", "t_capture", "t_impact_end", "max_crush", "t_max_crush", "v_final",
                 "t_final", "error")
"""The other output columns (a rod-derived name must not equal one of them)."""


def check_column_names(names) -> None:
    """Refuse rod names whose output columns would collide (rods ``long`` and ``long_N`` both give
    ``f_long_N``), in any output: the one place this is checked, when a model is built."""
    owner: dict[str, str] = {c: "" for c in FIXED_COLUMNS}
    for name in names:
        for template in ROD_COLUMNS:
            col = template.format(name)
            if col in owner:
                other = owner[col]
                with_what = f"rod {other!r}'s column" if other else "a column of every run"
                raise InputError("rods.name", f"rod {name!r} would write column {col!r}, which is also "
                                 f"{with_what}: rename one of them")
            owner[col] = name


# -- how much memory a run needs ------------------------------------------------------------------------
def run_memory(n_rods: int, steps: float, extra_per_step: float = 0.0) -> float:
    """Bytes a run of ``steps`` steps needs, estimated: 8 bytes x (14 + 6 per rod) per step (the kernel's
    arrays, the result and its energy account; measured ~170-200 B/step for two rods with pt2), plus
    ``extra_per_step`` (e.g. a caller's text output)."""
    return float(steps) * (8.0 * (14 + 6 * n_rods) + extra_per_step)


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable; else physical memory)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except (OSError, ValueError, IndexError):
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return None


def format_bytes(n: float) -> str:
    """1.5e11 -> '140 GiB'."""
    for unit, size in (("TiB", 2.0**40), ("GiB", 2.0**30), ("MiB", 2.0**20), ("KiB", 2.0**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


ADAPTIVE_STEPS = 8.0
"""An error-controlled run takes at most about ADAPTIVE_STEPS t_end / sqrt(min(rtol, atol)) steps beyond
t_end / dt (measured 0.7 ... 5.5 on the paper's and the randomized models, docs/numerics.md)."""


def _tightest(rtol: float | None, atol: float | None) -> float | None:
    """min(rtol, atol) over the tolerances given (None or 0: not given); None with fixed steps."""
    tols = [v for v in (rtol, atol) if v is not None and v > 0.0]
    return min(tols) if tols else None


def expected_steps(dt: float, t_end: float, rtol: float | None = None, atol: float | None = None) -> float:
    """Steps a run is expected to take at most: t_end / dt with fixed steps; with a tolerance (both
    dimensionless; a missing one takes the other's value) t_end / dt + ADAPTIVE_STEPS t_end / sqrt(min(rtol,
    atol)). The memory check and pt2's node reserve both use it."""
    tol = _tightest(rtol, atol)
    return t_end / dt + (0.0 if tol is None else ADAPTIVE_STEPS * t_end / math.sqrt(tol))


def check_run_memory(n_rods: int, dt: float, t_end: float, field: str = "dt",
                     shown: tuple[float, float, str] | None = None, extra_per_step: float = 0.0,
                     rtol: float | None = None, atol: float | None = None, tol_field: str = "rtol") -> None:
    """Refuse a run whose estimated memory (:func:`run_memory` of :func:`expected_steps`) exceeds what the
    machine has available.

    ``dt`` and ``t_end`` are dimensionless; ``shown`` = (dt, t_end, unit) as the user gave them, for the
    message; ``rtol``, ``atol``: an error-controlled run's tolerances (its steps are shorter than dt), named
    ``tol_field`` in the message when they, not dt, make the run too large.
    """
    steps = expected_steps(dt, t_end, rtol, atol)
    need = run_memory(n_rods, steps, extra_per_step)
    have = available_memory()
    if have is not None and need > have:
        sdt, st, u = shown if shown is not None else (dt, t_end, "")
        tol = _tightest(rtol, atol)
        if tol is not None:
            raise InputError(tol_field, f"a run to t_end = {st:g}{u} with tolerance {tol:g} takes up to about "
                             f"{steps:.3g} steps and needs about {format_bytes(need)} of memory; "
                             f"{format_bytes(have)} is available: use a larger tolerance or a smaller t_end")
        raise InputError(field, f"a run of t_end / dt = {st:g}{u} / {sdt:g}{u} = {steps:.3g} steps needs about "
                         f"{format_bytes(need)} of memory and {format_bytes(have)} is available: use a larger "
                         "dt or a smaller t_end")


def _split(dotted: str) -> tuple[str, str]:
    if not isinstance(dotted, str) or dotted.count(".") != 1:
        raise InputError(str(dotted), "a parameter name has the form <rod>.<field> or friction.mu")
    owner, key = dotted.split(".")
    return owner, key
