"""CSV pulses: a header row, a time column and a value column (see :mod:`fraccrash.pulse.readers`)."""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from ...errors import InputError
from ._common import G0, QUANTITIES, UNIT_NAMES, Pulse, _float, _metadata_number, _read_text, check_uniform, parse_unit

CSV_COLUMNS = {"accel_g": ("acceleration", G0), "accel_m_s2": ("acceleration", 1.0),
               "velocity_m_s": ("velocity", 1.0), "displacement_m": ("displacement", 1.0)}
"""Value columns of the CSV format: name -> (quantity, factor to SI)."""

CSV_TIME_COLUMNS = {"time_s": 1.0, "time_ms": 1.0e-3}
"""Time columns of the CSV format: name -> factor to s."""


TIME_UNITS = {"s": 1.0, "ms": 1.0e-3}
"""Units accepted by ``time_unit=`` (``--time-unit``): name -> factor to s."""


CSV_DELIMITERS = (",", ";", "\t")
"""Field delimiters of CSV pulses, told apart by the header row (which holds exactly one of them)."""


_META_KEYS = ("v0_m_s", "mass_kg")
"""The metadata the CSV reader takes from ``# key: value`` comment lines (other comments are comments)."""


def csv_delimiter(header_line: str, source: str = "") -> str:
    """The field delimiter of a CSV file from its header row: ',', ';' or a tab (',' for one column);
    InputError when the header holds more than one of them."""
    found = [d for d in CSV_DELIMITERS if d in header_line]
    if len(found) > 1:
        names = {",": "','", ";": "';'", "\t": "tab"}
        raise InputError("header", f"mixes the delimiters {' and '.join(names[d] for d in found)}: separate the "
                         "columns with one of them", source)
    return found[0] if found else ","


def _unit_in_name(name: str) -> tuple[str, str, float] | None:
    """(unit text, quantity, factor to SI) of the unit a column name ends in (``accel_g``, ``a_m_s2``,
    ``v [km/h]``, ``accel (m/s^2)``), or None when the name states no known unit."""
    from ._common import _UNITS

    s = name.strip()
    m = re.search(r"[\[(]\s*([^\[\]()]+?)\s*[\])]\s*$", s)
    candidates = [m.group(1)] if m else []
    parts = s.split("_")
    candidates += ["_".join(parts[k:]) for k in range(1, len(parts))]  # accel_m_s2: m_s2, then s2
    for c in candidates:
        key = re.sub(r"\s+", "", c).lower()
        if key in _UNITS:
            return (c, *_UNITS[key])
        if key in _NAME_ONLY_UNITS:
            return (c, *_NAME_ONLY_UNITS[key])
    return None


_NAME_ONLY_UNITS = {"mps2": ("acceleration", 1.0), "mps": ("velocity", 1.0)}
"""Unit spellings seen in column names (the NHTSA CSV's ``accel_mps2``), not accepted as ``unit=``."""


def _time_unit_in_name(name: str) -> str | None:
    """``s`` or ``ms`` when a time column's name ends in that unit (``time_ms``, ``t [s]``), else None."""
    m = re.search(r"(?:_|[\[(]\s*)(ms|s)\s*[\])]?\s*$", name.strip().lower())
    return m.group(1) if m else None


def read_csv(path: str | Path, *, time_column: str | None = None, time_unit: str | None = None,
             value_column: str | None = None, unit: str | None = None) -> Pulse:
    """Read a CSV pulse (see the module docstring). ``time_column`` with ``time_unit`` (s or ms) and
    ``value_column`` with ``unit`` name columns whose names are not in the CSV vocabulary."""
    path = Path(path)
    source = str(path)
    if time_unit is not None and time_column is None:
        raise InputError("time_unit", "gives the unit of `time_column`: name the column too", source)
    if unit is not None and value_column is None:
        raise InputError("unit", "for a CSV file it gives the unit of `value_column`: name the column too", source)
    text = _read_text(path)
    meta: dict[str, str] = {}
    lines = text.splitlines()
    body_start = 0
    for i, line in enumerate(lines):
        s = line.strip()
        if s.startswith("#"):
            m = re.fullmatch(r"#\s*([A-Za-z0-9_ .-]+?)\s*[:=]\s*(.*)", s)
            if m:
                key = m.group(1).strip().lower()
                if key in meta and key in _META_KEYS:
                    raise InputError(key, f"given twice (lines with # {key}:), give it once", source)
                meta[key] = m.group(2).strip()
            continue
        if s == "":
            continue
        body_start = i
        break
    else:
        raise InputError("", "no header row (expected time_s or time_ms and a value column)", source)
    delim = csv_delimiter(lines[body_start], source)
    rows = list(csv.reader(io.StringIO("\n".join(lines[body_start:])), delimiter=delim))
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
                             "`value_column`/`time_column` and give its unit)", source)
    columns = ", ".join(raw_header)
    if time_column is not None:
        tname = time_column.strip().lower()
        if tname not in header:
            raise InputError("time_column", f"no column {time_column!r} in the header ({columns})", source)
        if time_unit is None:
            if tname not in CSV_TIME_COLUMNS:
                raise InputError("time_unit", f"give the unit of column {time_column!r}: "
                                 f"{' or '.join(TIME_UNITS)}", source)
            tfactor = CSV_TIME_COLUMNS[tname]
        else:
            if time_unit.strip().lower() not in TIME_UNITS:
                raise InputError("time_unit", f"must be {' or '.join(TIME_UNITS)}, got {time_unit!r}", source)
            tfactor = TIME_UNITS[time_unit.strip().lower()]
            named_t = _time_unit_in_name(time_column)
            if named_t is not None and TIME_UNITS[named_t] != tfactor:
                raise InputError("time_unit", f"{time_unit!r} contradicts the unit {named_t!r} in the name of "
                                 f"column {time_column!r}: drop `time_unit` or give the column's unit", source)
    else:
        tcols = [h for h in header if h in CSV_TIME_COLUMNS]
        if len(tcols) != 1:
            raise InputError("time", "need exactly one time column, time_s or time_ms"
                             + (f" (found {', '.join(tcols)})" if tcols else
                                f" (header: {columns}; name another with `time_column` and `time_unit`)"), source)
        tname, tfactor = tcols[0], CSV_TIME_COLUMNS[tcols[0]]
    if value_column is not None:
        chosen = value_column.strip().lower()
        if chosen not in header:
            raise InputError("value_column", f"no column {value_column!r} in the header ({columns})", source)
        if chosen == tname:
            raise InputError("value_column", f"{value_column!r} is the time column", source)
        if unit is None:
            if chosen not in CSV_COLUMNS:
                raise InputError("unit", f"give the unit of column {value_column!r} "
                                 f"({', '.join(UNIT_NAMES)})", source)
            quantity, factor = CSV_COLUMNS[chosen]
            unit_text = chosen.split("_", 1)[1]
        else:
            quantity, factor = parse_unit(unit, "unit")
            unit_text = unit
            named = _unit_in_name(raw_header[header.index(chosen)])
            if named is not None and named[1:] != (quantity, factor):
                raise InputError("unit", f"{unit!r} contradicts the unit {named[0]!r} in the name of column "
                                 f"{value_column!r}: drop `unit` or give the column's unit", source)
    else:
        chosen = None
        for quantity in QUANTITIES:
            cols = [h for h in header if h in CSV_COLUMNS and CSV_COLUMNS[h][0] == quantity]
            if len(cols) > 1:
                raise InputError(", ".join(cols), f"two {quantity} columns: keep one (or pick one with "
                                 "`value_column`)", source)
            if cols:
                chosen = cols[0]
                break
        if chosen is None:
            raise InputError("columns", "no value column (accel_g, accel_m_s2, velocity_m_s or displacement_m; "
                             f"header: {columns}): name one with `value_column` and `unit`", source)
        quantity, factor = CSV_COLUMNS[chosen]
        unit_text = chosen.split("_", 1)[1]
    it, iv = header.index(tname), header.index(chosen)
    tv, vv, bad = [], [], []
    for r, row in enumerate(rows[1:], start=body_start + 2):
        if not row or all(c.strip() == "" for c in row):
            continue
        if len(row) != len(header):
            hint = (" (decimal commas? with ',' between fields the numbers need decimal points)"
                    if delim == "," and len(row) > len(header) else "")
            raise InputError(f"line {r}", f"has {len(row)} fields, the header has {len(header)}{hint}", source)
        if delim != ",":
            for k in (it, iv):
                if "," in row[k]:
                    raise InputError(f"line {r}, {raw_header[k]}", f"{row[k].strip()!r} has a decimal comma: write "
                                     "decimal points (a comma may also group thousands, so it is never guessed)",
                                     source)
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
                 mass=_metadata_number(meta, "mass_kg", "kg", "mass_kg", source), metadata=meta,
                 time_field=f"time column {raw_header[it]}", time_unit="ms" if tfactor == 1.0e-3 else "s")
