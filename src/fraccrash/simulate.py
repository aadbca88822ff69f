"""``simulate``: the model, a scheme and the run settings in, a :class:`SimulationResult` out."""

from __future__ import annotations

from .errors import InputError
from .events import classify
from .model import Model, Simulation
from .result import SimulationResult, phase_labels
from .schemes import get_scheme


def simulate(model: Model, *, scheme: str | None = None, dt: float | None = None,
             t_end: float | None = None) -> SimulationResult:
    """Simulate the impact of ``model``.

    Keyword arguments override the model file's ``[simulation]`` settings; ``scheme=None`` takes the
    model file's scheme, else the library default. Times are dimensionless. The run stops at ``t_end``
    or when the impact ends (capture or separation), whichever comes first. The physics invariants are
    checked on every run (``result.invariants``); a violation is stated in ``result.status`` and in
    the summary, never hidden.
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a fraccrash.Model, got {type(model).__name__}")
    sim = model.simulation
    settings = Simulation(t_end=sim.t_end if t_end is None else t_end, dt=sim.dt if dt is None else dt,
                          scheme=scheme if scheme is not None else sim.scheme)
    for r in model.rods:
        if r.engage_time is not None and r.engage_time >= settings.t_end:
            raise InputError(f"{r.name}.engage_time", "must be < t_end")
    method = get_scheme(settings.scheme)
    for r in model.rods:
        if r.has_slider and not method.supports_slider:
            raise InputError(f"{r.name}.yield_force", f"scheme {method.name!r} has no plastic slider; use scheme "
                             "'pt2' (the default) for rods that yield, or remove yield_force")
    raw = method.integrate(model, settings.dt, settings.t_end)
    names = tuple(r.name for r in model.rods)
    return SimulationResult(scheme=method.name, dt=settings.dt, t=raw.t, x=raw.x, v=raw.v, a=raw.a,
                            forces={n: raw.forces[i] for i, n in enumerate(names)}, friction=raw.friction,
                            phase=phase_labels(raw.phase), events=raw.events,
                            script=classify(raw.events, names), status=raw.status, units=model.units,
                            forces_left=None if raw.forces_left is None else
                            {n: raw.forces_left[i] for i, n in enumerate(names)},
                            mu=model.friction.mu, energy_tolerance=method.energy_tolerance,
                            plastic=None if raw.plastic is None else
                            {n: raw.plastic[i] for i, n in enumerate(names)})
