"""Writing pulses as an ISO-MME test folder or as CSV, so that simulated impacts can travel like tests.

The writers build the files in memory (``relative path -> bytes``), so a caller can check everything
first and then write; :func:`write_files` writes such a mapping under a folder. The layouts are the
ones :mod:`fraccrash.pulse.readers` reads:

* ISO-MME: ``<test>.mme`` (``Velocity test object 1`` in m/s, ``Mass test object 1`` in kg),
  ``Channel/<test>.chn`` (one channel) and ``Channel/<test>.001`` (header, then one value per line),
  channel code ``10VEHCCG0000ACX0``: test object 1, vehicle CG, acceleration, X, unfiltered.
* CSV: ``# v0_m_s:`` and ``# mass_kg:`` comment lines, then ``time_s,accel_m_s2``.

Time zero is the first contact in both, as the readers assume.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..errors import InputError
from .readers import Pulse, check_uniform

SIM_CHANNEL_CODE = "10VEHCCG0000ACX0"
"""Channel code written for a simulated vehicle pulse (unfiltered: filter class 0)."""

_KEY_WIDTH = 28


def _line(key: str, value) -> str:
    return f"{key:<{_KEY_WIDTH}}:{value}\n"


def _num(x: float | None) -> str:
    return "NOVALUE" if x is None else format(float(x), ".10g")


def result_pulse(result) -> tuple[np.ndarray, np.ndarray]:
    """The SI pulse of a simulated impact on a uniform grid: (t in s from first contact, acceleration in
    m/s^2)."""
    units = getattr(result, "units", None)
    if units is None:
        raise InputError("result", "an SI result is needed: the model file has no [units] table")
    # on the run's nominal uniform step: event-fitted schemes add nodes, test-data formats cannot
    uniform = result.resample()
    t = uniform["t"] * units.time
    a = uniform["a"] * units.acceleration
    return t - t[0], a


def pulse_from_result(result, name: str = "simulation") -> Pulse:
    """A simulated impact's SI pulse as a :class:`~fraccrash.pulse.readers.Pulse` (v0 and mass from the
    model's units), ready for :func:`~fraccrash.pulse.processing.process` and the figures.

    Parameters
    ----------
    result
        A simulation of a model with SI units.
    name
        The pulse's source label.

    Returns
    -------
    Pulse
    """
    t, a = result_pulse(result)
    u = result.units
    return Pulse(t=t, values=a, quantity="acceleration", dt=float(result.dt) * u.time, unit="m/s^2",
                 fmt="simulation", path=name, v0=u.v0, mass=u.mass)


def iso_mme_files(t: np.ndarray, a: np.ndarray, *, v0: float | None = None, mass: float | None = None,
                  test_number: str = "fraccrash", channel_code: str = SIM_CHANNEL_CODE,
                  title: str = "fraccrash simulated impact") -> dict[str, bytes]:
    """An ISO-MME test with one acceleration channel (m/s^2) on the uniform grid ``t`` (s)."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(a, dtype=float)
    if t.shape != a.shape or t.ndim != 1:
        raise InputError("pulse", "t and a must be 1-D arrays of the same length")
    dt = check_uniform(t, test_number)
    if len(channel_code) != 16:
        raise InputError("channel_code", f"an ISO-MME channel code has 16 characters, got {channel_code!r}")
    mme = io.StringIO()
    for key, value in (("Data format", "ISO-MME"), ("Version", "1.6"), ("Laboratory name", "fraccrash"),
                       ("Customer name", "NOVALUE"), ("Test number", test_number),
                       ("Title", title), ("Type of the test", "simulation"),
                       ("Subtype of the test", "rigid wall, full overlap"), ("Regulation", "NOVALUE"),
                       ("Number of test objects", 1), ("Name of test object 1", "vehicle"),
                       ("Velocity test object 1", _num(v0)), ("Mass test object 1", _num(mass)),
                       ("Comments", "Time zero: first contact with the wall"),
                       ("Comments", "Velocity test object 1 in m/s, mass in kg")):
        mme.write(_line(key, value))
    chn = io.StringIO()
    chn.write(_line("Instrumentation standard", "NOVALUE"))
    chn.write(_line("Number of channels", 1))
    chn.write(_line("Name of channel 001", f"{channel_code} / Vehicle CG acceleration X"))
    dat = io.StringIO()
    for key, value in (("Channel code", channel_code), ("Laboratory channel code", channel_code),
                       ("Customer channel code", channel_code), ("Reference channel", "implicit"),
                       ("Data source", "calculation"), ("Test object number", 1),
                       ("Name of the channel", "Vehicle CG acceleration X"), ("Location", channel_code[2:12]),
                       ("Direction", "X"), ("Channel frequency class", "NOVALUE"),
                       ("Cut off frequency", "NOVALUE"), ("Reference system", "local"),
                       ("Unit", "m/(s*s)"), ("Sampling interval", _num(dt)),
                       ("Time of first sample", _num(t[0])), ("Number of samples", t.size),
                       ("First global maximum value", f"{a.max():.6E}"),
                       ("Time of maximum value", f"{t[int(np.argmax(a))]:.6E}"),
                       ("First global minimum value", f"{a.min():.6E}"),
                       ("Time of minimum value", f"{t[int(np.argmin(a))]:.6E}"),
                       ("Dimension", "AC"), ("Start offset interval", "NOVALUE"),
                       ("End offset interval", "NOVALUE"), ("Data status", "ok")):
        dat.write(_line(key, value))
    dat.write("".join(f"{x:.9E}\n" for x in a))
    enc = "iso-8859-1"
    return {f"{test_number}.mme": mme.getvalue().encode(enc), f"Channel/{test_number}.chn": chn.getvalue().encode(enc),
            f"Channel/{test_number}.001": dat.getvalue().encode(enc)}


def pulse_csv_bytes(t: np.ndarray, a: np.ndarray, *, v0: float | None = None, mass: float | None = None) -> bytes:
    """A CSV pulse: metadata comments, then ``time_s,accel_m_s2`` rows (12 significant digits)."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(a, dtype=float)
    if t.shape != a.shape or t.ndim != 1:
        raise InputError("pulse", "t and a must be 1-D arrays of the same length")
    buf = io.StringIO()
    buf.write("# fraccrash pulse: time zero at first contact\n")
    if v0 is not None:
        buf.write(f"# v0_m_s: {float(v0):.12g}\n")
    if mass is not None:
        buf.write(f"# mass_kg: {float(mass):.12g}\n")
    buf.write("time_s,accel_m_s2\n")
    buf.write("".join(f"{ti:.12g},{ai:.12g}\n" for ti, ai in zip(t, a)))
    return buf.getvalue().encode()


def write_files(folder: str | Path, files: Mapping[str, bytes]) -> Path:
    """Write ``relative path -> bytes`` under ``folder`` (created, with subfolders); returns the folder.

    Parameters
    ----------
    folder
        Where to write.
    files
        Relative path -> content.

    Returns
    -------
    pathlib.Path
        The folder.
    """
    folder = Path(folder)
    for rel, data in files.items():
        p = folder / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(p, data)
    return folder


def write_result_iso_mme(result, folder: str | Path, *, test_number: str = "fraccrash") -> Path:
    """Write a simulated impact's SI pulse as an ISO-MME test folder (v0 and mass from the model's units)."""
    t, a = result_pulse(result)
    u = result.units
    return write_files(folder, iso_mme_files(t, a, v0=u.v0, mass=u.mass, test_number=test_number))


def write_result_csv(result, path: str | Path) -> Path:
    """Write a simulated impact's SI pulse as a CSV file (v0 and mass in its comment lines)."""
    t, a = result_pulse(result)
    u = result.units
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, pulse_csv_bytes(t, a, v0=u.v0, mass=u.mass))
    return path
