"""Crash-test pulses as fit data: one SI channel becomes a dimensionless :class:`~fraccrash.data.Dataset`.

The channel is processed as for the metrics (:func:`~fraccrash.pulse.processing.process`: time zero at
first contact, zero offset, CFC filter, integration from v0), and the quantity to fit is taken from
first contact on: the crush C(t) as displacement, v(t), or the filtered a(t). Integration is trusted,
differentiation is not: an acceleration channel can be fitted on any of the three, a velocity channel
on velocity or displacement, a displacement channel on displacement only.
Scaling (eq. 6): t = t_s g / v0, x = C g / v0^2, v = v_m_s / v0, a = a_m_s2 / g.
"""

from __future__ import annotations

import numpy as np

from ..data import QUANTITIES, Dataset
from ..errors import InputError
from ..units import SIUnits
from .processing import ProcessedPulse

USABLE = {"acceleration": QUANTITIES, "velocity": ("displacement", "velocity"), "displacement": ("displacement",)}
"""For each measured quantity, the quantities a fit may use (obtained by integration, never by
differentiation)."""


def dataset_from_pulse(p: ProcessedPulse, on: str, units: SIUnits) -> Dataset:
    """The samples of ``p`` from first contact on, as dimensionless ``on`` data (displacement, velocity,
    acceleration) scaled with ``units``."""
    if on not in QUANTITIES:
        raise InputError("on", f"must be one of {', '.join(QUANTITIES)}, got {on!r}")
    if on not in USABLE[p.quantity]:
        raise InputError("on", f"a {p.quantity} channel can be fitted on {' or '.join(USABLE[p.quantity])} "
                         f"(differentiating measured data is not done), not {on}", p.source)
    s = p.after_contact()
    t = np.asarray(p.t[s], dtype=float)
    values = {"displacement": p.crush, "velocity": p.v, "acceleration": p.a}[on][s]
    scale = {"displacement": units.length, "velocity": units.velocity, "acceleration": units.acceleration}[on]
    return Dataset(t / units.time, np.asarray(values, dtype=float) / scale, source=p.source, units=units,
                   quantity=on)


def fit_units(p: ProcessedPulse, model_units: SIUnits | None, mass: float | None = None) -> SIUnits:
    """The scales of a pulse fit: the model's [units], which must agree with the pulse's impact speed, or
    else the pulse's own v0 and mass (g = 9.81 m/s^2)."""
    if model_units is not None:
        if abs(p.v0 - model_units.v0) > 5e-3 * model_units.v0:
            raise InputError("units.v0", f"the model's impact speed {model_units.v0:g} m/s and the pulse's "
                             f"{p.v0:g} m/s ({p.v0_source}) differ by more than 0.5 %: the dimensionless model "
                             f"starts at unit speed, so they must be the same impact (give `v0`)", p.source)
        return model_units if mass is None else SIUnits(mass=mass, v0=model_units.v0, g=model_units.g)
    m = mass if mass is not None else p.mass
    if m is None:
        m = 1.0  # the dimensionless dynamics do not depend on m; SI stiffnesses are then per kg
    return SIUnits(mass=m, v0=p.v0)
