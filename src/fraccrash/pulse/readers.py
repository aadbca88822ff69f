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
  Any other header is read with ``time_column`` + ``time_unit`` (s or ms) and ``value_column`` + ``unit``
  (``--time-column``, ``--time-unit``, ``--value-column``, ``--unit``). Leading lines starting with
  ``#`` may carry metadata as ``# key: value``; ``v0_m_s`` and ``mass_kg`` are understood. Time must
  increase strictly and be uniform (the CFC filter needs a uniform step). Empty or NaN values
  (dropouts) are refused, never filled in.
* **ISO-MME** (a test folder, its ``.zip`` archive, its ``.mme`` file, or one ``Channel/*.NNN`` data
  file, recognised by a ``Channel code`` line anywhere in its header): the ``.mme`` test file
  (``Velocity test object 1`` in m/s unless a unit follows, ``Mass test object 1`` in kg), the
  ``Channel/*.chn`` channel list and the ``.NNN`` data files (``key :value`` header lines, then one
  value per line; time from ``Time of first sample`` and ``Sampling interval``, or from an explicit
  time channel named by ``Reference channel name``). The channel is picked by its 16-character ISO
  code: ``--channel`` (exact, ``?`` matches any character), else among the vehicle's structure
  channels (:func:`pick_vehicle_channel`). The code's filter class (A, B, C, D = CFC 1000, 600, 180,
  60) says the data are already filtered (:attr:`Pulse.filtered_cfc`); ``0`` and ``P`` (prefilter
  only) are data as measured. Dropouts are refused.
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
    filter_class: str | None = None
    """ISO-MME filter class of the channel (``0``, ``P``, ``A`` ... ``D``), when the file gives one."""
    filtered_cfc: int | None = None
    """The CFC the data already carry (filter class A, B, C, D or a stated channel frequency class), or
    None for data as measured: such data are never filtered again."""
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


TIME_UNITS = {"s": 1.0, "ms": 1.0e-3}
"""Units accepted by ``time_unit=`` (``--time-unit``): name -> factor to s."""


def read_csv(path: str | Path, *, time_column: str | None = None, time_unit: str | None = None,
             value_column: str | None = None, unit: str | None = None) -> Pulse:
    """Read a CSV pulse (see the module docstring). ``time_column`` with ``time_unit`` (s or ms) and
    ``value_column`` with ``unit`` name columns whose names are not in the CSV vocabulary."""
    path = Path(path)
    source = str(path)
    if time_unit is not None and time_column is None:
        raise InputError("--time-unit", "gives the unit of --time-column: name the column too", source)
    if unit is not None and value_column is None:
        raise InputError("--unit", "for a CSV file it gives the unit of --value-column: name the column too", source)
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
    raw_header = [h.strip() for h in rows[0]]
    header = [h.lower() for h in raw_header]
    dup = {h for h in header if h and header.count(h) > 1}
    if dup:
        raise InputError(", ".join(sorted(dup)), "repeated column", source)
    # a column of our vocabulary's shape in an unknown unit is never guessed, unless a flag names the
    # columns to use (then the others are not read)
    known_prefix = (() if time_column else ("time_",)) + (() if value_column else ("accel_", "velocity_",
                                                                                   "displacement_"))
    for h in header:
        if known_prefix and h.startswith(known_prefix) and h not in CSV_COLUMNS and h not in CSV_TIME_COLUMNS:
            raise InputError(h, f"unknown unit in column name (known columns: "
                             f"{', '.join(list(CSV_TIME_COLUMNS) + list(CSV_COLUMNS))}; or name it with "
                             "--value-column/--time-column and give its unit)", source)
    columns = ", ".join(raw_header)
    if time_column is not None:
        tname = time_column.strip().lower()
        if tname not in header:
            raise InputError("--time-column", f"no column {time_column!r} in the header ({columns})", source)
        if time_unit is None:
            if tname not in CSV_TIME_COLUMNS:
                raise InputError("--time-unit", f"give the unit of column {time_column!r}: "
                                 f"{' or '.join(TIME_UNITS)}", source)
            tfactor = CSV_TIME_COLUMNS[tname]
        else:
            if time_unit.strip().lower() not in TIME_UNITS:
                raise InputError("--time-unit", f"must be {' or '.join(TIME_UNITS)}, got {time_unit!r}", source)
            tfactor = TIME_UNITS[time_unit.strip().lower()]
    else:
        tcols = [h for h in header if h in CSV_TIME_COLUMNS]
        if len(tcols) != 1:
            raise InputError("time", "need exactly one time column, time_s or time_ms"
                             + (f" (found {', '.join(tcols)})" if tcols else
                                f" (header: {columns}; name another with --time-column and --time-unit)"), source)
        tname, tfactor = tcols[0], CSV_TIME_COLUMNS[tcols[0]]
    if value_column is not None:
        chosen = value_column.strip().lower()
        if chosen not in header:
            raise InputError("--value-column", f"no column {value_column!r} in the header ({columns})", source)
        if chosen == tname:
            raise InputError("--value-column", f"{value_column!r} is the time column", source)
        if unit is None:
            if chosen not in CSV_COLUMNS:
                raise InputError("--unit", f"give the unit of column {value_column!r} "
                                 f"({', '.join(UNIT_NAMES)})", source)
            quantity, factor = CSV_COLUMNS[chosen]
            unit_text = chosen.split("_", 1)[1]
        else:
            quantity, factor = parse_unit(unit, "--unit")
            unit_text = unit
    else:
        chosen = None
        for quantity in QUANTITIES:
            cols = [h for h in header if h in CSV_COLUMNS and CSV_COLUMNS[h][0] == quantity]
            if len(cols) > 1:
                raise InputError(", ".join(cols), f"two {quantity} columns: keep one (or pick one with "
                                 "--value-column)", source)
            if cols:
                chosen = cols[0]
                break
        if chosen is None:
            raise InputError("columns", "no value column (accel_g, accel_m_s2, velocity_m_s or displacement_m; "
                             f"header: {columns}): name one with --value-column and --unit", source)
        quantity, factor = CSV_COLUMNS[chosen]
        unit_text = chosen.split("_", 1)[1]
    it, iv = header.index(tname), header.index(chosen)
    tv, vv, bad = [], [], []
    for r, row in enumerate(rows[1:], start=body_start + 2):
        if not row or all(c.strip() == "" for c in row):
            continue
        if len(row) != len(header):
            raise InputError(f"line {r}", f"has {len(row)} fields, the header has {len(header)}", source)
        tv.append(_float(row[it], f"line {r}, {raw_header[it]}", source))
        cell = row[iv].strip()
        if cell.lower() in ("", "nan", "-nan", "na", "null", "inf", "-inf"):
            bad.append(r)
            vv.append(math.nan)
            continue
        vv.append(_float(cell, f"line {r}, {raw_header[iv]}", source))
    if bad:
        raise InputError(raw_header[iv], f"{len(bad)} missing or non-finite values (dropouts; the first on line "
                         f"{bad[0]}): they are not filled in; repair the file", source)
    t = np.array(tv) * tfactor
    dt = check_uniform(t, source)
    return Pulse(t=t, values=np.array(vv) * factor, quantity=quantity, dt=dt, unit=unit_text,
                 fmt="csv", path=source, channel=raw_header[iv],
                 v0=_metadata_number(meta, "v0_m_s", "m/s", "v0_m_s", source),
                 mass=_metadata_number(meta, "mass_kg", "kg", "mass_kg", source), metadata=meta)


# -- ISO-MME -----------------------------------------------------------------------------------------

FILTER_CLASSES = {"A": 1000, "B": 600, "C": 180, "D": 60}
"""ISO-MME filter class (16th character of the channel code) -> the CFC the data already carry."""
UNFILTERED_CLASSES = ("0", "P")
"""Filter classes of data as measured: ``0`` (no filter) and ``P`` (only the laboratory's prefilter)."""
VEHICLE_STRUCTURE_ACCEL_X = "10??????????ACX?"
"""ISO-MME code pattern of a vehicle structure longitudinal acceleration: test object 1, position 0
(the structure, not an occupant position), any main and fine location, dimension AC, direction X."""


class _Tree:
    """The files of an ISO-MME test, in a folder or in a .zip archive, by path relative to its root."""

    def __init__(self, root: Path, source: str):
        self.root, self.source = root, source
        self.zip = None
        if root.is_file() and root.suffix.lower() == ".zip":
            import zipfile

            try:
                self.zip = zipfile.ZipFile(root)
                names = [n.replace("\\", "/") for n in self.zip.namelist()]
            except (zipfile.BadZipFile, OSError) as exc:
                raise InputError("", f"not a readable .zip archive ({exc})", source) from None
            self._members = {n: orig for n, orig in zip(names, self.zip.namelist()) if not n.endswith("/")}
            self.files = sorted(self._members)
        else:  # the test's own files only: its top level and its Channel/ folder (never a deep walk)
            files = []
            if root.is_dir():
                for q in root.iterdir():
                    if q.is_file():
                        files.append(q.name)
                    elif q.is_dir() and q.name.lower() == "channel":
                        files += [f"{q.name}/{c.name}" for c in q.iterdir() if c.is_file()]
            self.files = sorted(files)

    def read(self, rel: str) -> str:
        if self.zip is not None:
            raw = self.zip.read(self._members[rel])
            try:
                return raw.decode("utf-8")
            except UnicodeDecodeError:
                return raw.decode("iso-8859-1")
        return _read_text(self.root / rel)

    def label(self, rel: str) -> str:
        return rel.rsplit("/", 1)[-1]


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


def _no(value: str | None) -> bool:
    return value is None or value.strip().upper() in ("", "NOVALUE")


def _test_files(tree: _Tree, mme_rel: str | None) -> tuple[str, str, list[str]]:
    """(.mme file, the folder holding it, its Channel/ data files) within the tree."""
    mmes = [f for f in tree.files if f.lower().endswith(".mme")]
    if mme_rel is None:
        if not mmes:
            hint = (" (an NHTSA EV5 archive holds X-Y curve files: extract one and pass it with --unit)"
                    if any(f.lower().endswith(".ev5") for f in tree.files) else "")
            raise InputError("", f"no ISO-MME .mme test file in {tree.root.name}{hint}", tree.source)
        if len(mmes) > 1:
            raise InputError("", f"several ISO-MME .mme test files: {', '.join(mmes)}", tree.source)
        mme_rel = mmes[0]
    base = mme_rel.rsplit("/", 1)[0] + "/" if "/" in mme_rel else ""
    stem = mme_rel.rsplit("/", 1)[-1].rsplit(".", 1)[0].lower()
    chan = [f for f in tree.files if f.lower().startswith((base + "channel/").lower())]
    if not chan:
        raise InputError("", "ISO-MME test has no Channel/ subfolder", tree.source)
    mine = [f for f in chan if f.rsplit("/", 1)[-1].rsplit(".", 1)[0].lower() == stem]
    return mme_rel, base, mine or chan


def _iso_channels(tree: _Tree, chan_files: list[str]) -> dict[str, str]:
    """Channel code -> data file, from the .chn list (or the data files' own headers)."""
    data_files = {f.rsplit(".", 1)[1]: f for f in chan_files if re.fullmatch(r".*\.\d{3}", f)}
    chn = [f for f in chan_files if f.lower().endswith(".chn")]
    out: dict[str, str] = {}
    if chn:
        first, pairs, _ = _parse_header_lines(tree.read(chn[0]).splitlines())
        for key, value in pairs:
            m = re.fullmatch(r"name of channel\s+(\d+)", key.strip().lower())
            if not m:
                continue
            code = value.split("/", 1)[0].strip()
            num = f"{int(m.group(1)):03d}"
            if num not in data_files:
                raise InputError("", f"channel {num} ({code}) listed in {tree.label(chn[0])} has no data file",
                                 tree.source)
            out[code.upper()] = data_files[num]
        if "number of channels" in first:
            declared = first["number of channels"].strip()
            if declared.isdigit() and int(declared) != len(out):
                raise InputError(tree.label(chn[0]), f"declares {declared} channels but lists {len(out)}",
                                 tree.source)
    else:
        for _num, f in sorted(data_files.items()):
            head, _, _ = _parse_header_lines(tree.read(f).splitlines()[:80])
            code = head.get("channel code")
            if code:
                out[code.strip().upper()] = f
    if not out:
        raise InputError("", "no channels found in the test's Channel/ folder", tree.source)
    return out


def pick_vehicle_channel(codes: list[str], channel: str | None, source: str) -> str:
    """The channel to read: ``channel`` (``?`` wildcards) or the vehicle's longitudinal acceleration.

    Default: among the vehicle's structure channels (:data:`VEHICLE_STRUCTURE_ACCEL_X`: test object 1,
    position 0, AC, X; the dummies' channels have positions 1-9), the CG (main location ``VEHC``, fine
    location ``CG``) if there is one, then the data as measured (filter class ``0`` or ``P``) over
    filtered copies. Still more than one is an error listing them.
    """
    if channel is not None:
        pat = channel.strip().upper()
        hits = [c for c in codes if fnmatch.fnmatchcase(c, pat)]
        if len(hits) != 1:
            what = "no channel matches" if not hits else f"{len(hits)} channels match"
            listing = ", ".join(hits or codes[:12]) + (" ..." if not hits and len(codes) > 12 else "")
            raise InputError("--channel", f"{what} {channel!r} ({'matches' if hits else 'channels'}: {listing})",
                             source)
        return hits[0]
    cands = [c for c in codes if len(c) == 16 and fnmatch.fnmatchcase(c, VEHICLE_STRUCTURE_ACCEL_X)]
    if not cands:
        listing = ", ".join(codes[:12]) + (" ..." if len(codes) > 12 else "")
        raise InputError("channel", f"no vehicle structure longitudinal acceleration channel "
                         f"({VEHICLE_STRUCTURE_ACCEL_X}) among {len(codes)} channels ({listing}); choose one with "
                         "--channel", source)
    at_cg = [c for c in cands if c[2:8] == "VEHCCG"]
    cands = at_cg or cands
    cands = [c for c in cands if c[15] in UNFILTERED_CLASSES] or cands
    if len(cands) > 1:
        where = "at the CG" if at_cg else "and none at the CG"
        raise InputError("channel", f"several vehicle structure longitudinal acceleration channels {where}: "
                         f"{', '.join(cands)}; choose one with --channel", source)
    return cands[0]


def _values(lines: list[str], start: int, where: str, source: str) -> np.ndarray:
    """The data lines of a channel; dropouts (NaN, NOVALUE, empty fields) are refused, never filled in."""
    values, bad = [], []
    for k, line in enumerate(lines[start:], start=start + 1):
        s = line.strip()
        if s == "":
            continue
        try:
            x = float(s)
        except ValueError:
            if s.upper() not in ("NAN", "NOVALUE", "-NAN", "NULL", "INF", "-INF"):
                raise InputError(f"{where} line {k}", f"{s[:40]!r} is not a number", source) from None
            x = math.nan
        if not math.isfinite(x):
            bad.append((len(values), k))
        values.append(x)
    if bad:
        i, k = bad[0]
        raise InputError(where, f"{len(bad)} missing or non-finite samples (dropouts; the first is sample {i + 1}, "
                         f"line {k}): they are not filled in; repair the channel or choose another with --channel",
                         source)
    return np.array(values, dtype=float)


def channel_filter_class(code: str | None, head: dict[str, str], where: str,
                         source: str) -> tuple[str | None, int | None]:
    """(filter class letter, CFC the data already carry or None) from the channel code and header."""
    letter = code[15] if code and len(code) == 16 else None
    cfc = FILTER_CLASSES.get(letter) if letter else None
    stated = head.get("channel frequency class")
    if not _no(stated):
        value = _float(stated, f"{where}: Channel frequency class", source)
        if cfc is not None and int(value) != cfc:
            raise InputError(where, f"Channel frequency class {value:g} contradicts the filter class {letter} "
                             f"(CFC {cfc}) of {code}", source)
        if letter in UNFILTERED_CLASSES:
            raise InputError(where, f"Channel frequency class {value:g} contradicts the filter class {letter} "
                             f"(data as measured) of {code}", source)
        cfc = int(value)
    return letter, cfc


def read_iso_mme(path: str | Path, channel: str | None = None) -> Pulse:
    """Read one channel of an ISO-MME test: its folder, its ``.zip`` archive, its ``.mme`` file, or one
    ``Channel/*.NNN`` data file."""
    path = Path(path)
    source = str(path)
    if not path.exists():
        raise InputError("", "not found", source)
    single = None
    mme_rel = None
    if path.is_dir() or path.suffix.lower() == ".zip":
        tree = _Tree(path, source)
    elif path.suffix.lower() == ".mme":
        tree, mme_rel = _Tree(path.parent, source), path.name
    elif path.suffix.lower() == ".chn":
        tree = _Tree(path.parent.parent, source)
    else:
        single = path
        # a data file inside a test's Channel/ folder sees the test; elsewhere it stands alone
        inside = path.parent.name.lower() == "channel"
        tree = _Tree(path.parent.parent if inside else path.parent, source)
    mme_meta: dict[str, str] = {}
    codes: dict[str, str] = {}
    has_mme = (path.parent.name.lower() == "channel" and any(f.lower().endswith(".mme") and "/" not in f
                                                             for f in tree.files)) if single else True
    if has_mme:
        mme_rel, base, chan_files = _test_files(tree, mme_rel)
        mme_meta, _, _ = _parse_header_lines(tree.read(mme_rel).splitlines())
        if not mme_meta:
            raise InputError(tree.label(mme_rel), "not an ISO-MME test file (no 'key :value' lines)", source)
        if single is None:
            codes = _iso_channels(tree, chan_files)
    if single is None:
        code = pick_vehicle_channel(sorted(codes), channel, source)
        rel = codes[code]
        text, where = tree.read(rel), tree.label(rel)
    else:
        text, where = _read_text(single), single.name
    lines = text.splitlines()
    head, _, start = _parse_header_lines(lines)
    code = (head.get("channel code") or "").strip().upper() or None
    if single is not None and channel is not None and code is not None and not fnmatch.fnmatchcase(
            code, channel.strip().upper()):
        raise InputError("--channel", f"{where} holds {code}, not {channel}", source)
    values = _values(lines, start, where, source)
    ref = head.get("reference channel")
    explicit = not _no(ref) and ref.strip().lower() != "implicit"
    for key in ("unit",) + (() if explicit else ("sampling interval", "time of first sample")):
        if _no(head.get(key)):
            raise InputError(where, f"missing '{key}' in the channel header", source)
    if "number of samples" in head and not _no(head["number of samples"]):
        declared = _float(head["number of samples"], f"{where}: Number of samples", source)
        if int(declared) != values.size:
            raise InputError(where, f"declares {int(declared)} samples but holds {values.size}", source)
    if values.size < 3:
        raise InputError(where, f"at least 3 samples are needed, got {values.size}", source)
    if explicit:
        t = _explicit_time(tree, codes, head, where, values.size, source, single is not None)
        dt = check_uniform(t, f"{source} [{where}]")
    else:
        dt = _float(head["sampling interval"], f"{where}: Sampling interval", source)
        if dt <= 0:
            raise InputError(where, f"Sampling interval must be > 0, got {dt:g}", source)
        t_first = _float(head["time of first sample"], f"{where}: Time of first sample", source)
        t = t_first + dt * np.arange(values.size)
    unit = head["unit"].strip()
    quantity, factor = parse_unit(unit, f"{where}: Unit")
    letter, cfc = channel_filter_class(code, head, where, source)
    window = None
    lo, hi = head.get("start offset interval"), head.get("end offset interval")
    if not _no(lo) and not _no(hi):
        lo_v = _float(lo, f"{where}: Start offset interval", source)
        hi_v = _float(hi, f"{where}: End offset interval", source)
        if hi_v > lo_v:
            window = (lo_v, hi_v)
    return Pulse(t=t, values=values * factor, quantity=quantity, dt=dt,
                 unit=unit, fmt="iso-mme", path=source, channel=code,
                 v0=_metadata_number(mme_meta, "velocity test object 1", "m/s", "Velocity test object 1", source),
                 mass=_metadata_number(mme_meta, "mass test object 1", "kg", "Mass test object 1", source),
                 offset_window=window, filter_class=letter, filtered_cfc=cfc,
                 metadata={**mme_meta, **{f"channel.{k}": v for k, v in head.items()}})


def _explicit_time(tree: _Tree, codes: dict[str, str], head: dict[str, str], where: str, n: int, source: str,
                   single: bool) -> np.ndarray:
    """Sample times from the channel's explicit reference (time) channel, in s."""
    name = head.get("reference channel name")
    if single or _no(name):
        raise InputError(where, "Reference channel is explicit: its time channel "
                         + ("is not named (Reference channel name)" if _no(name) else
                            f"{name.strip()} is in another file; read the test folder or archive instead"), source)
    key = name.strip().upper()
    rel = codes.get(key) or next((f for f in tree.files if f.rsplit("/", 1)[-1].upper() == key), None)
    if rel is None:
        raise InputError(where, f"its explicit time channel {name.strip()!r} is not in the test", source)
    tlines = tree.read(rel).splitlines()
    thead, _, tstart = _parse_header_lines(tlines)
    t = _values(tlines, tstart, tree.label(rel), source)
    unit = (thead.get("unit") or "s").strip().lower()
    factor = {"s": 1.0, "sec": 1.0, "ms": 1e-3}.get(unit)
    if factor is None:
        raise InputError(tree.label(rel), f"time channel unit must be s or ms, got {unit!r}", source)
    if t.size != n:
        raise InputError(where, f"holds {n} samples but its time channel {name.strip()} holds {t.size}", source)
    return t * factor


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
    """An ISO-MME data file: its header (``key :value`` lines, in any order) names a channel code."""
    try:
        with path.open("r", encoding="iso-8859-1") as fh:
            for _ in range(80):
                line = fh.readline()
                if not line:
                    return False
                key, sep, _ = line.partition(":")
                if not sep:
                    return False
                if key.strip().lower() == "channel code":
                    return True
    except OSError:
        return False
    return False


def read_pulse(path: str | Path, *, channel: str | None = None, unit: str | None = None,
               time_column: str | None = None, time_unit: str | None = None,
               value_column: str | None = None) -> Pulse:
    """Read a pulse from a CSV file, an ISO-MME test (folder, .zip, .mme or .NNN) or an NHTSA X-Y file.

    ``channel`` selects an ISO-MME channel by code; ``unit`` gives the unit of an X-Y file or of a CSV
    ``value_column``; ``time_column``/``time_unit`` and ``value_column`` name CSV columns outside the
    CSV vocabulary. Each is an error for the formats it does not apply to (they state their own).
    """
    path = Path(path)
    source = str(path)
    if not path.exists():
        raise InputError("", "file not found", source)
    if path.is_dir() or path.suffix.lower() in (".mme", ".chn", ".zip") or (
            re.fullmatch(r"\.\d{3}", path.suffix) and _looks_like_iso_data(path)):
        fmt = "iso-mme"
    elif path.suffix.lower() == ".csv" or _looks_like_csv(path):
        fmt = "csv"
    else:
        fmt = "nhtsa-xy"
    csv_only = {"--time-column": time_column, "--time-unit": time_unit, "--value-column": value_column}
    for flag, value in csv_only.items():
        if value is not None and fmt != "csv":
            raise InputError(flag, f"only for CSV files, not for a{'n' if fmt[0] in 'ie' else ''} {fmt} file",
                             source)
    if unit is not None and fmt == "iso-mme":
        raise InputError("--unit", "an ISO-MME channel states its unit", source)
    if unit is not None and fmt == "csv" and value_column is None:
        raise InputError("--unit", "for a CSV file it gives the unit of --value-column: name the column too", source)
    if channel is not None and fmt != "iso-mme":
        raise InputError("--channel", f"only for ISO-MME tests, not for a {fmt} file", source)
    if fmt == "iso-mme":
        return read_iso_mme(path, channel=channel)
    if fmt == "csv":
        return read_csv(path, time_column=time_column, time_unit=time_unit, value_column=value_column, unit=unit)
    return read_xy(path, unit=unit)
