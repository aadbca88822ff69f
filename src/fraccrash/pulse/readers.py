"""Reading crash-test channels: CSV with a header, ISO/TS 13499 (ISO-MME) test folders, NHTSA X-Y files.

Every reader returns a :class:`Pulse`: one channel on a uniform time grid, converted to SI (m/s^2, m/s
or m), with whatever the file says about the impact speed and the vehicle mass. Every problem with the
input is an :class:`~fraccrash.errors.InputError` naming the file, so the CLI prints one line and exits 2.

Formats (chosen by :func:`read_pulse` from the path):

* **CSV** (``*.csv``, or any text file whose first row is a header): one time column, ``time_s`` or
  ``time_ms``, and at least one value column, ``accel_g``, ``accel_m_s2``, ``velocity_m_s`` or
  ``displacement_m``; when several are present, acceleration is used, else velocity, else
  displacement. Other columns are ignored, except that a column starting with ``time_``, ``accel_``,
  ``velocity_`` or ``displacement_`` in any other unit is an error (an unknown unit is never guessed).
  Leading lines starting with ``#`` may carry metadata as ``# key: value``; ``v0_m_s`` and ``mass_kg``
  are understood. Time must increase strictly and be uniform (the CFC filter needs a uniform step).
* **ISO-MME** (a test folder, its ``.mme`` file, or one ``Channel/*.NNN`` data file): the ``.mme`` test
  file (``Velocity test object 1`` in m/s unless a unit follows, ``Mass test object 1`` in kg), the
  ``Channel/*.chn`` channel list and the ``.NNN`` data files (``key :value`` header lines, then one
  value per line; time from ``Time of first sample`` and ``Sampling interval``). The channel is picked
  by its 16-character ISO code: ``--channel`` (exact, ``?`` matches any character), else the vehicle's
  longitudinal acceleration: test object 1, main location ``VEHC``, physical dimension ``AC``,
  direction ``X`` (pattern ``1?VEHC??????ACX?``), preferring fine location ``CG`` and then the
  unfiltered class ``0``. Anything else ambiguous is an error listing the candidates.
* **NHTSA EV5 ASCII X-Y** (any other text file): one sample per line, time in s, a tab (or spaces),
  the value. The file carries no unit: it comes from ``unit=`` (``--unit``), else from the test's
  ``*.EV5`` header next to it (the INSTRUMENTATION row of this curve number), else it is an error.
"""

from __future__ import annotations

import csv
import fnmatch
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError

G0 = 9.80665
"""Standard gravity, m/s^2: the value of 1 g for unit conversions (ISO 80000-3)."""

QUANTITIES = ("acceleration", "velocity", "displacement")

_UNITS: dict[str, tuple[str, float]] = {}
for _names, _q, _f in (
    (("g", "g's", "gs", "g0", "gn"), "acceleration", G0),
    (("m/s^2", "m/s**2", "m/s2", "m/(s*s)", "m/(s^2)", "m/(s**2)", "m/s/s", "m*s^-2", "m*s**-2",
      "m/s²", "ms-2", "m_s2"), "acceleration", 1.0),
    (("m/s", "m_s"), "velocity", 1.0),
    (("km/h", "kph", "kmh", "km_h"), "velocity", 1.0 / 3.6),
    (("m",), "displacement", 1.0),
    (("mm",), "displacement", 1.0e-3),
):
    for _n in _names:
        _UNITS[_n] = (_q, _f)

UNIT_NAMES = ("g", "m/s^2", "m/s", "km/h", "m", "mm")
"""Units accepted by ``unit=`` (``--unit``); ISO-MME and EV5 spellings of the same units are accepted too."""

CSV_COLUMNS = {"accel_g": ("acceleration", G0), "accel_m_s2": ("acceleration", 1.0),
               "velocity_m_s": ("velocity", 1.0), "displacement_m": ("displacement", 1.0)}
"""Value columns of the CSV format: name -> (quantity, factor to SI)."""

CSV_TIME_COLUMNS = {"time_s": 1.0, "time_ms": 1.0e-3}
"""Time columns of the CSV format: name -> factor to s."""

VEHICLE_ACCEL_X = "1?VEHC??????ACX?"
"""ISO-MME code pattern of the vehicle's longitudinal acceleration (test object 1)."""

_UNIFORM_TOL = 0.01  # fraction of a step a sample time may deviate from the uniform grid


def parse_unit(text: str, where: str) -> tuple[str, float]:
    """(quantity, factor to SI) of a unit string; InputError if the unit is unknown."""
    key = re.sub(r"\s+", "", str(text)).lower()
    if key not in _UNITS:
        raise InputError(where, f"unknown unit {text!r} (known: {', '.join(UNIT_NAMES)})")
    return _UNITS[key]


@dataclass(frozen=True)
class Pulse:
    """One measured channel on a uniform grid, in SI, as it was recorded (no processing yet)."""

    t: np.ndarray
    """Sample times in s, on the file's own time axis (ISO-MME and NHTSA: 0 = first contact)."""
    values: np.ndarray
    """Channel values in SI: m/s^2, m/s or m."""
    quantity: str
    """``acceleration``, ``velocity`` or ``displacement``."""
    dt: float
    """Sample period, s."""
    unit: str
    """The unit as the file wrote it."""
    fmt: str
    """``csv``, ``iso-mme`` or ``nhtsa-xy``."""
    path: str
    """The file or folder read."""
    channel: str | None = None
    """The ISO-MME channel code (or the CSV column) the values come from."""
    v0: float | None = None
    """Impact speed from the file's metadata, m/s."""
    mass: float | None = None
    """Vehicle mass from the file's metadata, kg."""
    offset_window: tuple[float, float] | None = None
    """The channel's own zero-offset interval (file time, s), when the file gives one."""
    metadata: dict = field(default_factory=dict)
    """Everything else the file said, as strings."""

    def describe(self) -> str:
        """A short label: path and channel."""
        return f"{self.path} [{self.channel}]" if self.channel else self.path


# -- helpers -----------------------------------------------------------------------------------------


def _read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError("", "file not found", str(path)) from None
    except (IsADirectoryError, PermissionError) as exc:
        raise InputError("", f"cannot read ({exc.__class__.__name__})", str(path)) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        # ISO-MME files are commonly ISO-8859-1 (their degree signs and umlauts)
        return raw.decode("iso-8859-1")


def _float(text: str, where: str, source: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(where, f"{text.strip()!r} is not a number", source) from None
    if not math.isfinite(value):
        raise InputError(where, f"{text.strip()!r} is not a finite number", source)
    return value


def check_uniform(t: np.ndarray, source: str) -> float:
    """The sample period of explicit sample times; InputError unless they increase and are uniform."""
    if t.size < 3:
        raise InputError("time", f"at least 3 samples are needed, got {t.size}", source)
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        k = int(bad[0])
        raise InputError("time", f"not increasing at sample {k + 2} ({t[k]:g} then {t[k + 1]:g} s)", source)
    dt = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(t - (t[0] + dt * np.arange(t.size)))
    k = int(np.argmax(dev))
    if dev[k] > _UNIFORM_TOL * dt:
        raise InputError("time", f"non-uniform time step (sample {k + 1} at {t[k]:g} s is off the uniform "
                         f"{dt:g} s grid by {dev[k]:.3g} s); the CFC filter needs a uniform step", source)
    return float(dt)


def _metadata_number(meta: dict, key: str, default_unit: str, where: str, source: str) -> float | None:
    """A metadata value like ``13.9``, ``50 km/h`` or ``NOVALUE`` -> SI number or None."""
    text = meta.get(key)
    if text is None:
        return None
    text = str(text).strip()
    if text == "" or text.upper() in ("NOVALUE", "NONE", "NAN"):
        return None
    m = re.fullmatch(r"([-+0-9.eE]+)\s*(.*)", text)
    if not m:
        raise InputError(where, f"{text!r} is not a number", source)
    value = _float(m.group(1), where, source)
    unit = m.group(2).strip() or default_unit
    if default_unit == "kg":
        if unit.lower() not in ("kg", "kilogram", "kilograms"):
            raise InputError(where, f"unknown mass unit {unit!r} (kg)", source)
        return value
    quantity, factor = parse_unit(unit, where)
    if quantity != "velocity":
        raise InputError(where, f"{unit!r} is not a velocity unit", source)
    return value * factor


# -- CSV ---------------------------------------------------------------------------------------------


def read_csv(path: str | Path) -> Pulse:
    """Read a CSV pulse (see the module docstring)."""
    path = Path(path)
    source = str(path)
    text = _read_text(path)
    meta: dict[str, str] = {}
    lines = text.splitlines()
    body_start = 0
    for i, line in enumerate(lines):
        s = line.strip()
        if s.startswith("#"):
            m = re.fullmatch(r"#\s*([A-Za-z0-9_ .-]+?)\s*[:=]\s*(.*)", s)
            if m:
                meta[m.group(1).strip().lower()] = m.group(2).strip()
            continue
        if s == "":
            continue
        body_start = i
        break
    else:
        raise InputError("", "no header row (expected time_s or time_ms and a value column)", source)
    rows = list(csv.reader(io.StringIO("\n".join(lines[body_start:]))))
    header = [h.strip().lower() for h in rows[0]]
    known_prefix = ("time_", "accel_", "velocity_", "displacement_")
    for h in header:
        if h.startswith(known_prefix) and h not in CSV_COLUMNS and h not in CSV_TIME_COLUMNS:
            raise InputError(h, f"unknown unit in column name (known columns: "
                             f"{', '.join(list(CSV_TIME_COLUMNS) + list(CSV_COLUMNS))})", source)
    dup = {h for h in header if h and header.count(h) > 1}
    if dup:
        raise InputError(", ".join(sorted(dup)), "repeated column", source)
    tcols = [h for h in header if h in CSV_TIME_COLUMNS]
    if len(tcols) != 1:
        raise InputError("time", "need exactly one time column, time_s or time_ms"
                         + (f" (found {', '.join(tcols)})" if tcols else ""), source)
    chosen = None
    for quantity in QUANTITIES:
        cols = [h for h in header if h in CSV_COLUMNS and CSV_COLUMNS[h][0] == quantity]
        if len(cols) > 1:
            raise InputError(", ".join(cols), f"two {quantity} columns: keep one", source)
        if cols:
            chosen = cols[0]
            break
    if chosen is None:
        raise InputError("columns", "no value column (accel_g, accel_m_s2, velocity_m_s or displacement_m)", source)
    it, iv = header.index(tcols[0]), header.index(chosen)
    tv, vv = [], []
    for r, row in enumerate(rows[1:], start=body_start + 2):
        if not row or all(c.strip() == "" for c in row):
            continue
        if len(row) != len(header):
            raise InputError(f"line {r}", f"has {len(row)} fields, the header has {len(header)}", source)
        tv.append(_float(row[it], f"line {r}, {tcols[0]}", source))
        vv.append(_float(row[iv], f"line {r}, {chosen}", source))
    t = np.array(tv) * CSV_TIME_COLUMNS[tcols[0]]
    dt = check_uniform(t, source)
    quantity, factor = CSV_COLUMNS[chosen]
    return Pulse(t=t, values=np.array(vv) * factor, quantity=quantity, dt=dt, unit=chosen.split("_", 1)[1],
                 fmt="csv", path=source, channel=chosen,
                 v0=_metadata_number(meta, "v0_m_s", "m/s", "v0_m_s", source),
                 mass=_metadata_number(meta, "mass_kg", "kg", "mass_kg", source), metadata=meta)


# -- ISO-MME -----------------------------------------------------------------------------------------


def _parse_header_lines(lines: list[str]) -> tuple[dict[str, str], list[tuple[str, str]], int]:
    """``key :value`` lines -> (first value per key, all pairs, index of the first non-header line)."""
    first: dict[str, str] = {}
    pairs: list[tuple[str, str]] = []
    for i, line in enumerate(lines):
        s = line.strip()
        if s == "":
            continue
        if ":" not in s:
            return first, pairs, i
        key, value = s.split(":", 1)
        key = key.strip()
        pairs.append((key, value.strip()))
        first.setdefault(key.lower(), value.strip())
    return first, pairs, len(lines)


def _find_one(folder: Path, pattern: str, what: str, source: str) -> Path:
    hits = sorted(p for p in folder.iterdir() if p.is_file() and fnmatch.fnmatch(p.name.lower(), pattern))
    if not hits:
        raise InputError("", f"no {what} in {folder}", source)
    if len(hits) > 1:
        raise InputError("", f"several {what} files: {', '.join(p.name for p in hits)}", source)
    return hits[0]


def _channel_dir(folder: Path, source: str) -> Path:
    for p in folder.iterdir():
        if p.is_dir() and p.name.lower() == "channel":
            return p
    raise InputError("", "ISO-MME folder has no Channel/ subfolder", source)


def _iso_channels(chan_dir: Path, stem: str | None, source: str) -> dict[str, Path]:
    """Channel code -> data file, from the .chn list (or the data files' own headers)."""
    data_files = {p.suffix[1:]: p for p in chan_dir.iterdir()
                  if p.is_file() and re.fullmatch(r"\.\d{3}", p.suffix)
                  and (stem is None or p.stem.lower() == stem.lower())}
    chn = [p for p in chan_dir.iterdir() if p.is_file() and p.suffix.lower() == ".chn"
           and (stem is None or p.stem.lower() == stem.lower())]
    out: dict[str, Path] = {}
    if chn:
        first, pairs, _ = _parse_header_lines(_read_text(chn[0]).splitlines())
        for key, value in pairs:
            m = re.fullmatch(r"name of channel\s+(\d+)", key.strip().lower())
            if not m:
                continue
            code = value.split("/", 1)[0].strip()
            num = f"{int(m.group(1)):03d}"
            if num not in data_files:
                raise InputError("", f"channel {num} ({code}) listed in {chn[0].name} has no data file", source)
            if code.upper() in out:
                raise InputError(chn[0].name, f"channel code {code} is listed twice (channels "
                                 f"{out[code.upper()].suffix[1:]} and {num}): each channel code must be unique",
                                 source)
            out[code.upper()] = data_files[num]
        if "number of channels" in first:
            declared = first["number of channels"].strip()
            if declared.isdigit() and int(declared) != len(out):
                raise InputError(chn[0].name, f"declares {declared} channels but lists {len(out)}", source)
    else:
        for _num, p in sorted(data_files.items()):
            head, _, _ = _parse_header_lines(_read_text(p).splitlines()[:80])
            code = head.get("channel code")
            if code:
                out[code.strip().upper()] = p
    if not out:
        raise InputError("", f"no channels found in {chan_dir}", source)
    return out


def pick_vehicle_channel(codes: list[str], channel: str | None, source: str) -> str:
    """The channel to read: ``channel`` (``?`` wildcards) or the vehicle's longitudinal acceleration."""
    if channel is not None:
        pat = channel.strip().upper()
        hits = [c for c in codes if fnmatch.fnmatchcase(c, pat)]
        if len(hits) != 1:
            what = "no channel matches" if not hits else f"{len(hits)} channels match"
            listing = ", ".join(hits or codes[:12]) + (" ..." if not hits and len(codes) > 12 else "")
            raise InputError("--channel", f"{what} {channel!r} ({'matches' if hits else 'channels'}: {listing})",
                             source)
        return hits[0]
    cands = [c for c in codes if len(c) == 16 and fnmatch.fnmatchcase(c, VEHICLE_ACCEL_X)]
    if not cands:
        listing = ", ".join(codes[:12]) + (" ..." if len(codes) > 12 else "")
        raise InputError("channel", f"no vehicle longitudinal acceleration channel ({VEHICLE_ACCEL_X}) among "
                         f"{len(codes)} channels ({listing}); choose one with --channel", source)
    for narrow in (lambda c: c[6:8] == "CG", lambda c: c[15] == "0"):
        sub = [c for c in cands if narrow(c)]
        if sub:
            cands = sub
    if len(cands) > 1:
        raise InputError("channel", f"several vehicle longitudinal acceleration channels: {', '.join(cands)}; "
                         "choose one with --channel", source)
    return cands[0]


def _read_iso_data_file(path: Path, source: str) -> tuple[dict[str, str], np.ndarray]:
    lines = _read_text(path).splitlines()
    head, _, start = _parse_header_lines(lines)
    values = []
    for k, line in enumerate(lines[start:], start=start + 1):
        s = line.strip()
        if s == "":
            continue
        values.append(_float(s, f"{path.name} line {k}", source))
    return head, np.array(values, dtype=float)


def read_iso_mme(path: str | Path, channel: str | None = None) -> Pulse:
    """Read one channel of an ISO-MME test (folder, ``.mme`` file or one ``.NNN`` data file)."""
    path = Path(path)
    source = str(path)
    if not path.exists():
        raise InputError("", "not found", source)
    data_file = None
    if path.is_dir():
        folder = path
    elif path.suffix.lower() == ".mme":
        folder = path.parent
    elif path.suffix.lower() == ".chn":
        folder = path.parent.parent
    else:
        data_file, folder = path, path.parent.parent
    mme_meta: dict[str, str] = {}
    stem = None
    mme_files = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() == ".mme"] if folder.is_dir() else []
    if data_file is None or mme_files:
        mme = path if path.suffix.lower() == ".mme" else _find_one(folder, "*.mme", "ISO-MME .mme test file", source)
        mme_meta, _, _ = _parse_header_lines(_read_text(mme).splitlines())
        if not mme_meta:
            raise InputError(mme.name, "not an ISO-MME test file (no 'key :value' lines)", source)
        stem = mme.stem
    if data_file is None:
        codes = _iso_channels(_channel_dir(folder, source), stem, source)
        code = pick_vehicle_channel(sorted(codes), channel, source)
        data_file = codes[code]
    head, values = _read_iso_data_file(data_file, source)
    code = (head.get("channel code") or "").strip().upper() or None
    if channel is not None and code is not None and not fnmatch.fnmatchcase(code, channel.strip().upper()):
        raise InputError("--channel", f"{data_file.name} holds {code}, not {channel}", source)
    where = data_file.name
    for key in ("sampling interval", "time of first sample", "unit"):
        if key not in head or head[key].strip().upper() in ("", "NOVALUE"):
            raise InputError(where, f"missing '{key}' in the channel header", source)
    dt = _float(head["sampling interval"], f"{where}: Sampling interval", source)
    if dt <= 0:
        raise InputError(where, f"Sampling interval must be > 0, got {dt:g}", source)
    t_first = _float(head["time of first sample"], f"{where}: Time of first sample", source)
    if "number of samples" in head and head["number of samples"].strip().upper() != "NOVALUE":
        declared = _float(head["number of samples"], f"{where}: Number of samples", source)
        if int(declared) != values.size:
            raise InputError(where, f"declares {int(declared)} samples but holds {values.size}", source)
    if values.size < 3:
        raise InputError(where, f"at least 3 samples are needed, got {values.size}", source)
    unit = head["unit"].strip()
    quantity, factor = parse_unit(unit, f"{where}: Unit")
    window = None
    lo, hi = head.get("start offset interval"), head.get("end offset interval")
    if lo and hi and lo.strip().upper() != "NOVALUE" and hi.strip().upper() != "NOVALUE":
        lo_v = _float(lo, f"{where}: Start offset interval", source)
        hi_v = _float(hi, f"{where}: End offset interval", source)
        if hi_v > lo_v:
            window = (lo_v, hi_v)
    return Pulse(t=t_first + dt * np.arange(values.size), values=values * factor, quantity=quantity, dt=dt,
                 unit=unit, fmt="iso-mme", path=source, channel=code,
                 v0=_metadata_number(mme_meta, "velocity test object 1", "m/s", "Velocity test object 1", source),
                 mass=_metadata_number(mme_meta, "mass test object 1", "kg", "Mass test object 1", source),
                 offset_window=window, metadata={**mme_meta, **{f"channel.{k}": v for k, v in head.items()}})


# -- NHTSA X-Y ---------------------------------------------------------------------------------------


def _ev5_unit(path: Path) -> str | None:
    """The y unit of this curve from an ``*.EV5`` header in the same folder (best effort), or None."""
    if not re.fullmatch(r"\.\d{3}", path.suffix):
        return None
    curve = int(path.suffix[1:])
    for ev5 in path.parent.glob("*"):
        if not (ev5.is_file() and ev5.suffix.lower() == ".ev5"):
            continue
        in_instr = False
        for line in _read_text(ev5).splitlines():
            if line.strip().startswith("---"):
                in_instr = "INSTRUMENTATION" in line.upper()
                continue
            if not in_instr:
                continue
            fields = [f.strip() for f in line.split("|")]
            if len(fields) > 7 and fields[1].isdigit() and int(fields[1]) == curve:
                return fields[7] or None
    return None


def read_xy(path: str | Path, unit: str | None = None) -> Pulse:
    """Read an NHTSA EV5 ASCII X-Y file: time in s, a tab, the value; the unit as described above."""
    path = Path(path)
    source = str(path)
    text = _read_text(path)
    tv, vv = [], []
    for k, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if s == "":
            continue
        parts = s.split("\t") if "\t" in s else s.split()
        if len(parts) != 2:
            raise InputError(f"line {k}", f"expected 'time<TAB>value', got {s[:40]!r}", source)
        tv.append(_float(parts[0], f"line {k}, time", source))
        vv.append(_float(parts[1], f"line {k}, value", source))
    t = np.array(tv)
    dt = check_uniform(t, source)
    if unit is None:
        unit = _ev5_unit(path)
        if unit is None:
            raise InputError("--unit", "an X-Y file carries no unit and no .EV5 header next to it gives one: "
                             f"pass --unit ({', '.join(UNIT_NAMES)})", source)
    quantity, factor = parse_unit(unit, "--unit")
    return Pulse(t=t, values=np.array(vv) * factor, quantity=quantity, dt=dt, unit=unit, fmt="nhtsa-xy",
                 path=source)


# -- dispatch ----------------------------------------------------------------------------------------


def _looks_like_csv(path: Path) -> bool:
    try:
        with path.open("r", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                s = line.strip()
                if s and not s.startswith("#"):
                    return "," in s and re.search(r"[A-Za-z_]", s) is not None
    except OSError:
        return False
    return False


def _looks_like_iso_data(path: Path) -> bool:
    try:
        with path.open("r", encoding="iso-8859-1") as fh:
            first = fh.readline()
    except OSError:
        return False
    return first.lower().startswith("channel code")


def read_pulse(path: str | Path, *, channel: str | None = None, unit: str | None = None) -> Pulse:
    """Read a pulse from a CSV file, an ISO-MME test (folder, .mme or .NNN) or an NHTSA X-Y file.

    ``channel`` selects an ISO-MME channel by code; ``unit`` gives the unit of an X-Y file (and is an
    error for the other formats, whose units are in the file).
    """
    path = Path(path)
    source = str(path)
    if not path.exists():
        raise InputError("", "file not found", source)
    if path.is_dir() or path.suffix.lower() in (".mme", ".chn") or (
            re.fullmatch(r"\.\d{3}", path.suffix) and _looks_like_iso_data(path)):
        fmt = "iso-mme"
    elif path.suffix.lower() == ".csv" or _looks_like_csv(path):
        fmt = "csv"
    else:
        fmt = "nhtsa-xy"
    if unit is not None and fmt != "nhtsa-xy":
        raise InputError("--unit", f"only for X-Y files: this {fmt} file states its units", source)
    if channel is not None and fmt != "iso-mme":
        raise InputError("--channel", f"only for ISO-MME tests, not for a {fmt} file", source)
    if fmt == "iso-mme":
        return read_iso_mme(path, channel=channel)
    if fmt == "csv":
        return read_csv(path)
    return read_xy(path, unit=unit)
