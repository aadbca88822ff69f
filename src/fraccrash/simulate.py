"""``simulate``: the model, a scheme and the run settings in, a :class:`SimulationResult` out."""

from __future__ import annotations

from .errors import InputError
from .events import classify
from .model import Model, check_settings, check_tolerances
from .result import SimulationResult, Stepping, phase_labels
from .schemes import RawTrajectory, Scheme, check_slider_support, check_tolerance_support, get_scheme


def simulate(model: Model, *, scheme: str | Scheme | type[Scheme] | None = None, dt: float | None = None,
             t_end: float | None = None, rtol: float | None = None, atol: float | None = None) -> SimulationResult:
    """Simulate the impact of ``model``.

    The run stops at ``t_end`` or when the impact ends (capture or separation), whichever comes first.
    The physics invariants are checked on the run (``result.invariants``, computed when first asked
    for); a violation is stated in ``result.message`` and in the summary, never hidden.

    Parameters
    ----------
    model
        The model (section 2 of the paper).
    scheme
        The method, as :func:`scipy.integrate.solve_ivp` takes one: a registered name (``"pt2"``,
        ``"gl"``, ``"paper"``), a configured scheme such as ``PT2Scheme(memory="direct")``, or a
        :class:`~fraccrash.schemes.Scheme` subclass. None: the model file's scheme, else the default.
    dt
        Time step (dimensionless); None: the model file's.
    t_end
        Final time (dimensionless); None: the model file's.
    rtol, atol
        Error-controlled stepping (scheme ``pt2``): the step is chosen so that each step's local error
        estimate in x, per unit time, stays below ``atol + rtol |x|`` (the error in v is not controlled:
        see docs/numerics.md); ``dt`` is then the first and the largest step. Given one, the other
        defaults to the same value; neither: the model file's (``[simulation] rtol / atol``), else fixed
        steps.

    Returns
    -------
    SimulationResult
        The immutable result: trajectory, forces, events, script, status.
    """
    method, raw, run_dt, tols = run_checked(model, scheme=scheme, dt=dt, t_end=t_end, rtol=rtol, atol=atol)
    return make_result(model, method, raw, run_dt, tols)


def run_checked(model: Model, *, scheme: str | Scheme | type[Scheme] | None = None, dt: float | None = None,
                t_end: float | None = None, rtol: float | None = None,
                atol: float | None = None) -> tuple[Scheme, RawTrajectory, float, tuple[float, float] | None]:
    """:func:`simulate`'s checks and run, without the result: (scheme, its raw trajectory, dt, (rtol, atol) or
    None). For inner loops that read a few arrays of each run (a fit's residual); the arguments are
    :func:`simulate`'s and are checked the same way."""
    if not isinstance(model, Model):
        raise InputError("model", f"must be a fraccrash.Model, got {type(model).__name__}")
    sim = model.simulation
    if t_end is None and dt is None:
        run_t_end, run_dt = sim.t_end, sim.dt   # checked when the model was made
    else:
        run_t_end, run_dt = check_settings(sim.t_end if t_end is None else t_end, sim.dt if dt is None else dt)
    model.check_engagement(run_t_end)
    method = get_scheme(scheme if scheme is not None else sim.scheme)
    check_slider_support(method, [r.name for r in model.rods if r.has_slider])
    tols = check_tolerances(rtol, atol)
    field = None if tols is None else "rtol"
    if tols is None and sim.rtol is not None:
        tols = (sim.rtol, sim.atol)
        field = "simulation.rtol"
    check_tolerance_support(method, field)
    if tols is None:
        raw = method.integrate(model, run_dt, run_t_end)
    else:
        raw = method.integrate(model, run_dt, run_t_end, rtol=tols[0], atol=tols[1])
    return method, raw, run_dt, tols


def make_result(model: Model, method: Scheme, raw: RawTrajectory, run_dt: float,
                tols: tuple[float, float] | None) -> SimulationResult:
    """The :class:`SimulationResult` of a run of :func:`run_checked`."""
    steps = raw.t[1:] - raw.t[:-1]
    stepping = Stepping(accepted=int(steps.size), rejected=raw.rejected,
                        min_step=float(steps.min()) if steps.size else 0.0,
                        max_step=float(steps.max()) if steps.size else 0.0,
                        rtol=None if tols is None else tols[0], atol=None if tols is None else tols[1],
                        error_estimate=raw.error_estimate)
    names = tuple(r.name for r in model.rods)
    return SimulationResult(scheme=method.name, dt=run_dt, t=raw.t, x=raw.x, v=raw.v, a=raw.a,
                            forces={n: raw.forces[i] for i, n in enumerate(names)}, friction=raw.friction,
                            phase=phase_labels(raw.phase), events=raw.events,
                            script=classify(raw.events, names), status=raw.status, units=model.units,
                            forces_left=None if raw.forces_left is None else
                            {n: raw.forces_left[i] for i, n in enumerate(names)},
                            mu=model.friction.mu, energy_tolerance=method.energy_tolerance,
                            plastic=None if raw.plastic is None else
                            {n: raw.plastic[i] for i, n in enumerate(names)}, stepping=stepping,
                            friction_switch=tuple(raw.friction_switch))
