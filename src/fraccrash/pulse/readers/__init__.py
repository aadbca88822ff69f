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
  ``#`` may carry metadata as ``# key: value``; ``v0_m_s`` and ``mass_kg`` are understood. Fields are
  separated by ``,``, ``;`` or a tab, whichever the header row holds; numbers take decimal points (a
  decimal comma is an error naming it). Time must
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

import re
from pathlib import Path

from ...errors import InputError
from ._common import G0, QUANTITIES, UNIT_NAMES, Pulse, check_uniform, head_lines, parse_unit
from .csvfile import CSV_COLUMNS, CSV_TIME_COLUMNS, TIME_UNITS, read_csv
from .iso_mme import (
    FILTER_CLASSES,
    UNFILTERED_CLASSES,
    VEHICLE_STRUCTURE_ACCEL_X,
    channel_filter_class,
    pick_vehicle_channel,
    read_iso_mme,
)
from .nhtsa_xy import read_xy

__all__ = ["CSV_COLUMNS", "CSV_TIME_COLUMNS", "FILTER_CLASSES", "G0", "QUANTITIES", "TIME_UNITS",
           "UNFILTERED_CLASSES", "UNIT_NAMES", "VEHICLE_STRUCTURE_ACCEL_X", "Pulse", "channel_filter_class",
           "check_uniform", "parse_unit", "pick_vehicle_channel", "read_csv", "read_iso_mme", "read_pulse",
           "read_xy"]


def _looks_like_csv(path: Path) -> bool:
    for line in head_lines(path, 200):
        s = line.strip()
        if s and not s.startswith("#"):
            return any(d in s for d in (",", ";", "\t")) and re.search(r"[A-Za-z_]", s) is not None
    return False


def _looks_like_iso_data(path: Path) -> bool:
    """An ISO-MME data file: its header (``key :value`` lines, in any order) names a channel code."""
    for line in head_lines(path, 80):
        key, sep, _ = line.partition(":")
        if not sep:
            return False
        if key.strip().lower() == "channel code":
            return True
    return False


def read_pulse(path: str | Path, *, channel: str | None = None, unit: str | None = None,
               time_column: str | None = None, time_unit: str | None = None,
               value_column: str | None = None) -> Pulse:
    """Read a pulse from a CSV file, an ISO-MME test (folder, .zip, .mme or .NNN) or an NHTSA X-Y file.

    ``channel`` selects an ISO-MME channel by code; ``unit`` gives the unit of an X-Y file or of a CSV
    ``value_column``; ``time_column``/``time_unit`` and ``value_column`` name CSV columns outside the
    CSV vocabulary. Each is an error for the formats it does not apply to (they state their own).

    Parameters
    ----------
    path
        The file, folder or archive.
    channel
        ISO-MME channel code (``?`` matches any character).
    unit
        Unit of an X-Y file, or of a CSV ``value_column``.
    time_column, time_unit, value_column
        CSV columns outside the vocabulary and the time column's unit.

    Returns
    -------
    Pulse
        The channel as recorded, with what the file says about it.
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
    csv_only = {"time_column": time_column, "time_unit": time_unit, "value_column": value_column}
    for flag, value in csv_only.items():
        if value is not None and fmt != "csv":
            raise InputError(flag, f"only for CSV files, not for a{'n' if fmt[0] in 'ie' else ''} {fmt} file",
                             source)
    if unit is not None and fmt == "iso-mme":
        raise InputError("unit", "an ISO-MME channel states its unit", source)
    if unit is not None and fmt == "csv" and value_column is None:
        raise InputError("unit", "for a CSV file it gives the unit of `value_column`: name the column too", source)
    if channel is not None and fmt != "iso-mme":
        raise InputError("channel", f"only for ISO-MME tests, not for a {fmt} file", source)
    if fmt == "iso-mme":
        return read_iso_mme(path, channel=channel)
    if fmt == "csv":
        return read_csv(path, time_column=time_column, time_unit=time_unit, value_column=value_column, unit=unit)
    return read_xy(path, unit=unit)
