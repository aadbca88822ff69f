"""What every reader shares: the :class:`Pulse`, units, number parsing and the uniform-grid check."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import InputError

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
    time_unit: str = "s"
    """The unit the file writes its times in (``s`` or ``ms``; :attr:`t` is in s whatever it is): the unit
    of a user's times about this file, such as ``fit --window``."""
    time_field: str | None = None
    """The field of the file that sets its time axis, and so its ``t = 0`` (a CSV time column, an ISO-MME
    ``Time of first sample`` or time channel), for messages about the file's time zero."""

    def describe(self) -> str:
        """A short label: path and channel."""
        return f"{self.path} [{self.channel}]" if self.channel else self.path


# -- helpers -----------------------------------------------------------------------------------------


UTF8_BOM = b"\xef\xbb\xbf"
"""The UTF-8 byte-order mark some Windows programs (Excel's 'CSV UTF-8', Notepad) put before the text."""


def decode_text(raw: bytes) -> str:
    """Text of a pulse file's bytes: UTF-8, else ISO-8859-1; a leading UTF-8 byte-order mark is dropped
    (it would otherwise stick to the first header key, column name or number)."""
    if raw.startswith(UTF8_BOM):
        raw = raw[len(UTF8_BOM):]
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        # ISO-MME files are commonly ISO-8859-1 (their degree signs and umlauts)
        return raw.decode("iso-8859-1")


def _read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError("", "file not found", str(path)) from None
    except (IsADirectoryError, PermissionError) as exc:
        raise InputError("", f"cannot read ({exc.__class__.__name__})", str(path)) from None
    return decode_text(raw)


def head_lines(path: Path, n: int) -> list[str]:
    """The first ``n`` lines of a file, decoded like :func:`_read_text` (for recognising formats); [] if
    it cannot be read."""
    try:
        with path.open("rb") as fh:
            raw = b"".join(fh.readline() for _ in range(n))
    except OSError:
        return []
    return decode_text(raw).splitlines()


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
    if text == "" or text.upper() in ("NOVALUE", "NONE"):   # the formats' own words for "not measured"
        return None
    m = re.fullmatch(r"([-+0-9.eE]+|[-+]?(?:nan|inf|infinity))\s*(.*)", text, flags=re.IGNORECASE)
    if not m:
        raise InputError(where, f"{text!r} is not a number", source)
    value = _float(m.group(1), where, source)
    if not math.isfinite(value) or value <= 0:
        # the file's own field, not the option that could replace it, is what is wrong
        raise InputError(where, f"must be a finite number > 0, got {text!r}", source)
    unit = m.group(2).strip() or default_unit
    if default_unit == "kg":
        if unit.lower() not in ("kg", "kilogram", "kilograms"):
            raise InputError(where, f"unknown mass unit {unit!r} (kg)", source)
        return value
    quantity, factor = parse_unit(unit, where)
    if quantity != "velocity":
        raise InputError(where, f"{unit!r} is not a velocity unit", source)
    return value * factor
