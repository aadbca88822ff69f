"""Crash-test data: the paper's Tables 1 and 2 as a package dataset, and a CSV loader for user data.

The paper (section 4) takes the block displacement of the car-to-pole test of its ref. [6]
(v0 = 35 km/h, T2 = 76 ms, T = 150 ms) and gives it in dimensionless form (eq. 6):

* Table 1: five points of the first phase, t in [0, T1 = 0.046], used to fit the longer rod;
* Table 2: ten points of the second and third phases, t in [0.046, 0.151], used to fit the shorter rod
  and the friction. Its first point (0.046, 0.0440) is Table 1's last.

:func:`paper_data` ``("all")`` is their union, 14 distinct points: the one-rod fit of Fig. 3 uses "K = 15"
points, which counts the shared point twice; we count it once.
The SI files hold the same points scaled with v0 = 35 km/h and g = 9.81 m/s^2:
t_s = t v0 / g, x_m = x v0^2 / g.

CSV files are read by header name: either dimensionless ``t,x`` or SI ``time_s,displacement_m`` (any column
order, nothing else). SI data are made dimensionless with the scales of an :class:`~fraccrash.units.SIUnits`
(the model file's ``[units]``). Every defect (empty file, missing or unknown column, a value that is not a
finite number, time not strictly increasing or negative, too few rows) raises
:class:`~fraccrash.errors.InputError` with a one-line message.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..units import SIUnits

PAPER_V0 = 35.0 / 3.6
"""Impact speed of the paper's test, 35 km/h in m/s."""
PAPER_G = 9.81
"""Gravitational acceleration used to scale the paper's data, m/s^2."""
PAPER_UNITS = SIUnits(mass=1.0, v0=PAPER_V0, g=PAPER_G)
"""The paper's scales (the mass does not enter t or x; 1 kg is a placeholder)."""
PAPER_TABLES = ("table1", "table2", "all")
"""Names accepted by :func:`paper_data` (and ``paper:<name>`` by the CLI's ``--data``)."""

QUANTITIES = ("displacement", "velocity", "acceleration")
"""What a dataset measures: the block's displacement (crush) x, its velocity v or its acceleration a."""
_SI_SCALE = {"displacement": "length", "velocity": "velocity", "acceleration": "acceleration"}
_SI_NAME = {"displacement": "displacement_m", "velocity": "velocity_m_s", "acceleration": "accel_m_s2"}

_DIMLESS = ("t", "x")
_SI = ("time_s", "displacement_m")


@dataclass(frozen=True)
class Dataset:
    """A measured quantity of the block against time, dimensionless (eq. 6). Immutable.

    Usually the displacement (the paper's tables); crash-test pulses give velocity or acceleration too
    (:attr:`quantity`). The measured values are in :attr:`values`, dimensionless: x = x_m g / v0^2,
    v = v_m_s / v0, a = a_m_s2 / g.
    """

    t: np.ndarray
    """Times, strictly increasing, >= 0 (read-only)."""
    values: np.ndarray
    """The measured values at those times (read-only): displacement unless :attr:`quantity` says else."""
    source: str
    """Where the data came from (a file name or ``paper:table1`` ...)."""
    units: SIUnits | None = None
    """The scales used to make SI data dimensionless, or None if the data were dimensionless."""
    window: tuple[float, float] | None = field(default=None)
    """The dimensionless time window the points were selected with, if any."""
    quantity: str = "displacement"
    """What :attr:`values` holds: one of :data:`QUANTITIES`."""

    def __post_init__(self) -> None:
        if self.quantity not in QUANTITIES:
            raise InputError("quantity", f"must be one of {', '.join(QUANTITIES)}, got {self.quantity!r}")
        t = np.array(self.t, dtype=float)
        x = np.array(self.values, dtype=float)
        if t.ndim != 1 or t.shape != x.shape:
            raise InputError("data", "t and values must be 1-D arrays of the same length")
        _check_values(t, x, self.source)
        t.setflags(write=False)
        x.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", x)

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def value_range(self) -> float:
        """max(values) - min(values): the normaliser of the NRMSE."""
        return float(self.values.max() - self.values.min()) if self.t.size else 0.0

    def select(self, t0: float, t1: float) -> Dataset:
        """The points with t0 <= t <= t1 (dimensionless), as a new dataset."""
        if not (math.isfinite(t0) and math.isfinite(t1)) or t1 < t0:
            raise InputError("window", f"must be T0:T1 with finite T0 <= T1, got {t0:g}:{t1:g}")
        keep = (self.t >= t0 - 1e-12) & (self.t <= t1 + 1e-12)
        if not keep.any():
            raise InputError("window", f"no data point in [{t0:g}, {t1:g}]", self.source)
        return Dataset(self.t[keep], self.values[keep], self.source, self.units, (t0, t1), self.quantity)

    def merged(self, other: Dataset, source: str | None = None) -> Dataset:
        """Union of two datasets; a time present in both must carry the same value and is kept once."""
        if other.quantity != self.quantity:
            raise InputError("data", f"cannot merge {self.quantity} with {other.quantity} data")
        t = np.concatenate([self.t, other.t])
        x = np.concatenate([self.values, other.values])
        order = np.argsort(t, kind="stable")
        t, x = t[order], x[order]
        dup = np.flatnonzero(np.diff(t) <= 1e-12)
        if np.any(np.abs(x[dup] - x[dup + 1]) > 1e-12):
            raise InputError("data", "the two datasets disagree at a shared time")
        keep = np.ones(t.size, dtype=bool)
        keep[dup + 1] = False
        return Dataset(t[keep], x[keep], source or f"{self.source}+{other.source}", self.units,
                       quantity=self.quantity)

    def as_si(self, units: SIUnits) -> dict[str, np.ndarray]:
        """The points in SI (``time_s`` and ``displacement_m``, ``velocity_m_s`` or ``accel_m_s2``)."""
        scale = getattr(units, _SI_SCALE[self.quantity])
        return {"time_s": self.t * units.time, _SI_NAME[self.quantity]: self.values * scale}


def _check_values(t: np.ndarray, x: np.ndarray, source: str) -> None:
    if t.size == 0:
        raise InputError("data", "no data rows", source)
    bad = ~(np.isfinite(t) & np.isfinite(x))
    if bad.any():
        raise InputError("data", f"row {int(np.flatnonzero(bad)[0]) + 1}: values must be finite numbers", source)
    if t[0] < 0:
        raise InputError("data", f"row 1: time must be >= 0 (the impact starts at t = 0), got {t[0]:g}", source)
    steps = np.flatnonzero(np.diff(t) <= 0)
    if steps.size:
        i = int(steps[0]) + 2
        raise InputError("data", f"row {i}: time must be strictly increasing ({t[i - 1]:g} after {t[i - 2]:g})",
                         source)


def paper_data(name: str = "all", si: bool = False) -> Dataset:
    """The paper's data: ``table1``, ``table2`` or ``all`` (their union, 14 points), dimensionless.

    ``si=True`` reads the shipped SI files instead (and converts them back with :data:`PAPER_UNITS`):
    the result agrees with the dimensionless tables to the 10 digits the SI files carry.

    Parameters
    ----------
    name
        ``table1``, ``table2`` or ``all``.
    si
        Read the SI copies of the tables.

    Returns
    -------
    Dataset
        Displacement against time, dimensionless.
    """
    if name not in PAPER_TABLES:
        raise InputError("data", f"unknown paper table {name!r} (one of {', '.join(PAPER_TABLES)})")
    if name == "all":
        return paper_data("table1", si).merged(paper_data("table2", si), source="paper:all")
    fname = f"{name}_si.csv" if si else f"{name}.csv"
    text = resources.files(__name__).joinpath(fname).read_text(encoding="utf-8")
    ds = parse_csv(text, source=f"paper:{name}", units=PAPER_UNITS if si else None)
    return ds


def paper_file(name: str, si: bool = False) -> str:
    """The text of a shipped data file (``table1`` or ``table2``), e.g. to copy it as a template."""
    if name not in ("table1", "table2"):
        raise InputError("data", f"unknown paper table {name!r} (table1 or table2)")
    return resources.files(__name__).joinpath(f"{name}_si.csv" if si else f"{name}.csv").read_text(encoding="utf-8")


def load_csv(path: str | Path, units: SIUnits | None = None, min_rows: int = 1) -> Dataset:
    """Read a CSV data file by header name (see the module docstring).

    ``units`` makes SI files dimensionless (required for them); ``min_rows`` is the least number of
    rows accepted (the fit passes its number of free parameters).

    Parameters
    ----------
    path
        The CSV file (columns ``t,x`` or ``time_s,displacement_m``).
    units
        The SI scales, for an SI file.
    min_rows
        The least number of rows accepted.

    Returns
    -------
    Dataset
    """
    path = Path(path)
    source = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError("", "data file not found", source) from None
    except (IsADirectoryError, PermissionError) as exc:
        raise InputError("", f"cannot read data file ({exc.__class__.__name__})", source) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError("", "data file is not UTF-8 text", source) from None
    return parse_csv(text, source=source, units=units, min_rows=min_rows)


def parse_csv(text: str, source: str = "data", units: SIUnits | None = None, min_rows: int = 1) -> Dataset:
    """Parse CSV text with the rules of :func:`load_csv`."""
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError("", "data file is empty (expected a header t,x or time_s,displacement_m)", source)
    header = [c.strip() for c in rows[0]]
    cols = set(header)
    if len(cols) != len(header):
        raise InputError("header", f"repeated column in {','.join(header)}", source)
    for kind in (_DIMLESS, _SI):
        if cols == set(kind):
            break
    else:
        known = set(_DIMLESS) | set(_SI)
        unknown = [c for c in header if c not in known]
        if unknown:
            raise InputError("header", f"unknown column {unknown[0]!r} (expected t,x or time_s,displacement_m)",
                             source)
        want = _SI if cols & set(_SI) and not cols & set(_DIMLESS) else _DIMLESS
        if cols & set(_SI) and cols & set(_DIMLESS):
            raise InputError("header", "mixes dimensionless (t,x) and SI (time_s,displacement_m) columns", source)
        missing = [c for c in want if c not in cols]
        raise InputError("header", f"missing column {missing[0]!r} (expected {','.join(want)})", source)
    it, ix = header.index(kind[0]), header.index(kind[1])
    body = rows[1:]
    if not body:
        raise InputError("data", "no data rows after the header", source)
    t = np.empty(len(body))
    x = np.empty(len(body))
    for k, row in enumerate(body):
        if len(row) != len(header):
            raise InputError("data", f"row {k + 1}: {len(row)} fields, the header has {len(header)}", source)
        for arr, j, name in ((t, it, kind[0]), (x, ix, kind[1])):
            cell = row[j].strip()
            try:
                arr[k] = float(cell)
            except ValueError:
                raise InputError("data", f"row {k + 1}: {name} = {cell!r} is not a number", source) from None
            if not math.isfinite(arr[k]):
                raise InputError("data", f"row {k + 1}: {name} = {cell!r} is not a finite number", source)
    if len(body) < min_rows:
        raise InputError("data", f"{len(body)} rows for {min_rows} free parameters: need at least as many rows",
                         source)
    if kind is _SI:
        if units is None:
            raise InputError("data", "SI columns (time_s, displacement_m) need the scales v0 and g: use a model "
                             "file with a [units] table, or dimensionless t,x", source)
        t, x = t / units.time, x / units.length
    return Dataset(t, x, source, units if kind is _SI else None)


__all__ = ["QUANTITIES", "Dataset", "PAPER_G", "PAPER_TABLES", "PAPER_UNITS", "PAPER_V0", "load_csv", "paper_data",
           "paper_file", "parse_csv"]


# -- example crash tests -------------------------------------------------------------------------------

EXAMPLE_TESTS = ("nhtsa-7504",)
"""Real crash tests shipped as package data (see each folder's README.md for its provenance)."""


def example_path(name: str = "nhtsa-7504", file: str = "pulse.csv") -> Path:
    """The path of a file of a shipped crash test: ``pulse.csv``, ``test.meta`` or ``README.md``."""
    if name not in EXAMPLE_TESTS:
        raise InputError("example", f"unknown example test {name!r} (one of {', '.join(EXAMPLE_TESTS)})")
    if file not in ("pulse.csv", "test.meta", "README.md"):
        raise InputError("example", f"unknown file {file!r} (pulse.csv, test.meta or README.md)")
    return Path(str(resources.files(__name__).joinpath(name.replace("-", "_"), file)))


def example_meta(name: str = "nhtsa-7504") -> dict[str, str]:
    """The ``key = value`` lines of a shipped test's ``test.meta``."""
    out = {}
    for line in example_path(name, "test.meta").read_text(encoding="utf-8").splitlines():
        key, sep, value = line.partition("=")
        if sep:
            out[key.strip()] = value.strip()
    return out


def nhtsa_7504():
    """NHTSA test 7504 as a :class:`~fraccrash.pulse.readers.Pulse`: the right rear seat crossmember X
    acceleration in m/s^2, with the impact speed (56.2 km/h) and the test mass (1,330 kg) of its
    test.meta."""
    import dataclasses

    from ..pulse.readers import read_pulse

    meta = example_meta("nhtsa-7504")
    p = read_pulse(example_path("nhtsa-7504"), time_column="t_s", time_unit="s", value_column="accel_mps2",
                   unit="m/s^2")
    return dataclasses.replace(p, v0=float(meta["speed_kmh"]) / 3.6, mass=float(meta["mass_kg"]),
                               channel="10FORARIRE00ACXP (accel_mps2)", metadata={**p.metadata, **meta})
