"""Model files (TOML): reading with strict validation, and writing.

Schema (dimensionless unless ``[units] system = "SI"``)::

    [simulation]            t_end (required), dt (required), scheme (optional)
    [[rods]]                name, alpha, tau_x, tau_f, eps, and exactly one of gap / engage_time;
                            optional yield_force and hardening (a plastic slider)
    [friction]              mu (required unless active = "never"), active = "after-approach" | "always" | "never"
    [units]                 system = "SI", mass [kg], v0 [m/s], g [m/s^2] (default 9.81)

In SI files a rod gives ``stiffness`` (N/m) instead of ``eps``, tau_x and tau_f are in s^alpha, t_end,
dt and engage_time in s, gaps in m,
yield_force in N and hardening in N/m; they are converted with eqs. (6) and (16) on loading.
Unknown keys are errors: they are typos until proven otherwise.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from .errors import InputError
from .model import Friction, Model, Rod, Simulation, check_settings
from .rheology import check_finite, validate_law
from .units import SIUnits

_TOP = {"simulation", "rods", "friction", "units"}
_SIM = {"t_end": True, "dt": True, "scheme": False, "rtol": False, "atol": False}
_ROD_COMMON = ("name", "alpha", "tau_x", "tau_f")
_FRICTION = {"mu": True, "active": False}
MAX_MODEL_BYTES = 1_000_000
"""The largest model file read (a model of 200 rods is ~30 kB): anything larger is refused unread."""
_UNITS = {"system": True, "mass": True, "v0": True, "g": False}


def load_model(path: str | Path) -> Model:
    """Read a model file; raise :class:`InputError` (one line, naming the field) on any problem.

    Parameters
    ----------
    path
        A TOML model file (schema in the module docstring; UTF-8, a byte-order mark is accepted).

    Returns
    -------
    Model
        The validated model, dimensionless; an SI file's scales are kept in ``model.units``.
    """
    path = Path(path)
    source = str(path)
    if str(path) in ("", "."):
        raise InputError("", "no model file given (an empty path)", "model file")
    try:
        # a model file is a small regular file: a device or FIFO (/dev/zero) would be read without end
        if path.exists() and not path.is_dir() and not path.is_file():
            raise InputError("", "not a regular file (a device, FIFO or socket)", source)
        if path.is_file() and path.stat().st_size > MAX_MODEL_BYTES:
            raise InputError("", f"{path.stat().st_size:,} bytes: a model file is at most {MAX_MODEL_BYTES:,} bytes "
                             "(is this the right file?)", source)
        # utf-8-sig: a byte-order mark (as some Windows editors write) is accepted and dropped
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError("", "model file not found", source) from None
    except UnicodeDecodeError as exc:
        raise InputError("", f"not UTF-8 text (byte {exc.start}); save the model file as UTF-8", source) from None
    except OSError as exc:
        raise InputError("", f"cannot read model file ({exc.strerror or exc.__class__.__name__})", source) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("", f"TOML syntax error: {exc}", source) from None
    try:
        return model_from_dict(data, name=path.stem)
    except InputError as exc:
        raise exc.with_source(source) from None


def model_from_dict(data: dict[str, Any], name: str = "model") -> Model:
    """Build a :class:`Model` from the parsed TOML tables (same rules as :func:`load_model`).

    Parameters
    ----------
    data
        The tables, as :func:`tomllib.loads` returns them.
    name
        The model's label.

    Returns
    -------
    Model
    """
    _check_keys("", data, {k: False for k in _TOP})
    units = _units(data.get("units"))
    sim_t = _table(data, "simulation", required=True)
    _check_keys("simulation", sim_t, _SIM)
    tscale = units.time if units else 1.0
    # checked in the file's units first, so that an SI file's errors quote its own values
    t_end_file, dt_file = check_settings(sim_t["t_end"], sim_t["dt"], " s" if units else "")
    t_end = t_end_file / tscale
    dt = dt_file / tscale
    # the tolerances are dimensionless in every file (relative to the model's length unit for atol)
    simulation = Simulation(t_end=t_end, dt=dt, scheme=sim_t.get("scheme"), rtol=sim_t.get("rtol"),
                            atol=sim_t.get("atol"))

    rods_t = data.get("rods")
    if rods_t is None:
        raise InputError("rods", "missing: at least one [[rods]] table is required")
    if not isinstance(rods_t, list) or not all(isinstance(r, dict) for r in rods_t):
        raise InputError("rods", "must be an array of tables ([[rods]])")
    rods = tuple(_rod(i, r, units) for i, r in enumerate(rods_t, start=1))

    fr_t = data.get("friction")
    if fr_t is None:
        friction = Friction()
    else:
        if not isinstance(fr_t, dict):
            raise InputError("friction", "must be a table ([friction])")
        active = fr_t.get("active", "after-approach")
        # mu is required unless the friction never acts (then it may be left out, or given as 0)
        _check_keys("friction", fr_t, _FRICTION if active != "never" else {**_FRICTION, "mu": False})
        friction = Friction(mu=_num("friction.mu", fr_t.get("mu", 0.0)), active=active)
        if friction.active == "never" and friction.mu != 0:
            raise InputError("friction.mu", f"has no effect with active = \"never\" (got mu = {friction.mu:g}): "
                             "set active to after-approach or always, or remove the [friction] table")
    model = Model(rods=rods, friction=friction, simulation=simulation, units=units, name=name)
    model.check_engagement(simulation.t_end, "simulation.t_end")
    return model


def _rod(index: int, table: dict[str, Any], units: SIUnits | None) -> Rod:
    label = table.get("name") if isinstance(table.get("name"), str) else f"rods[{index}]"
    stiff_key = "stiffness" if units else "eps"
    allowed = {k: True for k in (*_ROD_COMMON, stiff_key)} | {"gap": False, "engage_time": False,
                                                               "yield_force": False, "hardening": False}
    if units is None and "stiffness" in table:
        raise InputError(f"{label}.stiffness", "only SI model files ([units] system = \"SI\") take stiffness; use eps")
    if units is not None and "eps" in table:
        raise InputError(f"{label}.eps", "SI model files give stiffness in N/m instead of eps")
    _check_keys(label, table, allowed)
    if not isinstance(table["name"], str):
        raise InputError(f"rods[{index}].name", f"must be a string, got {table['name']!r}")
    if "gap" in table and "engage_time" in table:
        raise InputError(f"{label}.gap", "give exactly one of gap and engage_time, not both")
    if "gap" not in table and "engage_time" not in table:
        raise InputError(f"{label}.gap", "missing: give exactly one of gap and engage_time")
    alpha = _num(f"{label}.alpha", table["alpha"])
    tau_x = _num(f"{label}.tau_x", table["tau_x"])
    tau_f = _num(f"{label}.tau_f", table["tau_f"])
    stiffness = _num(f"{label}.{stiff_key}", table[stiff_key])
    gap = _num(f"{label}.gap", table["gap"]) if "gap" in table else None
    engage = _num(f"{label}.engage_time", table["engage_time"]) if "engage_time" in table else None
    fy = _num(f"{label}.yield_force", table["yield_force"]) if "yield_force" in table else None
    hard = _num(f"{label}.hardening", table["hardening"]) if "hardening" in table else None
    if units is not None:
        # checked in SI first, so that the messages quote the file's values (s^alpha, N/m, m, s)
        validate_law(alpha, tau_x, tau_f, stiffness, prefix=label, stiffness_field="stiffness")
        if gap is not None and gap < 0:
            raise InputError(f"{label}.gap", f"must be >= 0, got {gap:g} m")
        if engage is not None and engage < 0:
            raise InputError(f"{label}.engage_time", f"must be >= 0, got {engage:g} s")
        tau_x = units.tau_to_dimensionless(tau_x, alpha)
        tau_f = units.tau_to_dimensionless(tau_f, alpha)
        stiffness = units.stiffness_to_eps(stiffness)
        gap = None if gap is None else gap / units.length
        engage = None if engage is None else engage / units.time
        # the slider's force with the force scale m g, its hardening stiffness like the rod's (eq. 6)
        fy = None if fy is None else fy / units.force
        hard = None if hard is None else units.stiffness_to_eps(hard)
        # a finite SI value whose dimensionless one over- or underflows: named by the file's own field (it was
        # reported as "long.eps: must be finite, got inf", a field an SI file does not have)
        for key, si_value, value in (("tau_x", table["tau_x"], tau_x), ("tau_f", table["tau_f"], tau_f),
                                     ("stiffness", table[stiff_key], stiffness)):
            if not math.isfinite(value) or (value == 0.0 and float(si_value) != 0.0):
                raise InputError(f"{label}.{key}", f"{float(si_value):g} in SI is {value:g} dimensionless (eq. 6 "
                                 f"with this file's [units]): outside the range of double precision")
    return Rod(name=table["name"], alpha=alpha, tau_x=tau_x, tau_f=tau_f, eps=stiffness, gap=gap,
               engage_time=engage, yield_force=fy, hardening=hard)


def _units(table: Any) -> SIUnits | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise InputError("units", "must be a table ([units])")
    _check_keys("units", table, _UNITS)
    if table["system"] != "SI":
        raise InputError("units.system",
                         f"must be \"SI\" (omit [units] for dimensionless files), got {table['system']!r}")
    return SIUnits(mass=_num("units.mass", table["mass"]), v0=_num("units.v0", table["v0"]),
                   g=_num("units.g", table.get("g", 9.81)))


def _table(data: dict[str, Any], key: str, required: bool) -> dict[str, Any]:
    t = data.get(key)
    if t is None:
        if required:
            raise InputError(key, f"missing: a [{key}] table is required")
        return {}
    if not isinstance(t, dict):
        raise InputError(key, f"must be a table ([{key}])")
    return t


def _check_keys(where: str, table: dict[str, Any], spec: dict[str, bool]) -> None:
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in spec:
            raise InputError(f"{prefix}{key}", f"unknown key (allowed here: {', '.join(spec)})")
    for key, required in spec.items():
        if required and key not in table:
            raise InputError(f"{prefix}{key}", "missing (required)")


def _num(field: str, value: Any) -> float:
    return check_finite(field, value)


def dump_model(model: Model, *, dt: float | None = None, scheme: str | None = None) -> str:
    """The model as a TOML model file that round-trips through :func:`load_model`.

    A model with :class:`~fraccrash.units.SIUnits` is written as an SI file (its ``[units]``, tau in
    s^alpha, stiffness in N/m, gaps in m, times in s); others as dimensionless files. ``dt`` and
    ``scheme`` (dimensionless step, scheme name) replace the model's run settings, e.g. with the ones a
    fit used, so that simulating the file reproduces that fit's curve.

    Parameters
    ----------
    model
        The model to write.
    dt, scheme
        Run settings written instead of the model's own (None: the model's).

    Returns
    -------
    str
        The file's text.
    """
    sim = model.simulation
    u = model.units
    ts = u.time if u else 1.0
    step = sim.dt if dt is None else float(dt)
    name = sim.scheme if scheme is None else scheme
    lines = []
    if u is not None:
        lines += ["[units]", 'system = "SI"', f"mass = {_fmt(u.mass)}", f"v0 = {_fmt(u.v0)}", f"g = {_fmt(u.g)}", ""]
    lines += ["[simulation]", f"t_end = {_fmt(sim.t_end * ts)}", f"dt = {_fmt(step * ts)}"]
    if name:
        lines.append(f'scheme = "{name}"')
    if sim.rtol is not None:
        lines += [f"rtol = {_fmt(sim.rtol)}", f"atol = {_fmt(sim.atol)}"]
    for r in model.rods:
        lines += ["", "[[rods]]", f'name = "{r.name}"', f"alpha = {_fmt(r.alpha)}"]
        if u is None:
            lines += [f"tau_x = {_fmt(r.tau_x)}", f"tau_f = {_fmt(r.tau_f)}", f"eps = {_fmt(r.eps)}"]
            lines.append(f"gap = {_fmt(r.gap)}" if r.gap is not None else f"engage_time = {_fmt(r.engage_time)}")
            lines += [f"{k} = {_fmt(getattr(r, k))}" for k in ("yield_force", "hardening")
                      if getattr(r, k) is not None]
        else:
            lines += [f"tau_x = {_fmt(u.tau_to_si(r.tau_x, r.alpha))}  # s^alpha",
                      f"tau_f = {_fmt(u.tau_to_si(r.tau_f, r.alpha))}  # s^alpha",
                      f"stiffness = {_fmt(u.eps_to_stiffness(r.eps))}  # N/m"]
            lines.append(f"gap = {_fmt(r.gap * u.length)}  # m" if r.gap is not None
                         else f"engage_time = {_fmt(r.engage_time * u.time)}  # s")
            if r.yield_force is not None:  # the slider in N and N/m, as load_model reads them
                lines.append(f"yield_force = {_fmt(r.yield_force * u.force)}  # N")
            if r.hardening is not None:
                lines.append(f"hardening = {_fmt(u.eps_to_stiffness(r.hardening))}  # N/m")
    if model.friction.active != "never":
        lines += ["", "[friction]", f"mu = {_fmt(model.friction.mu)}", f'active = "{model.friction.active}"']
    return "\n".join(lines) + "\n"


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        raise InputError("model", f"cannot write a non-finite value ({v}) to a model file")
    return repr(float(v))
