"""``simulate``: the model, a scheme and the run settings in, a :class:`SimulationResult` out."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import InputError
from .events import Event, EventKind, classify, in_contact_after
from .model import Model, check_settings, check_tolerances
from .rheology import contact_frequency, distinct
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


RESOLVE_LIMIT = 0.1
"""The largest omega dt at which a fixed step resolves a contact (omega: :func:`~fraccrash.rheology.contact_frequency`
of the rods in contact). Measured against the alpha = 1 hybrid ODE on stiff contacts (docs/numerics.md,
"Contacts the step does not resolve"): pt2's error in x falls at its order 2 from omega dt ~ 0.1 down; above it the
error stalls (7 % of the maximum crush at omega dt = 1 and 2 on a two-rod model, 0.7 % at 0.1)."""


def unresolved_contact(model: Model, events: Sequence[Event], dt: float) -> str | None:
    """The warning a fixed-step run gets when ``dt`` does not resolve one of its contacts.

    At each contact and re-contact of the run, omega is the :func:`~fraccrash.rheology.contact_frequency` of
    the rods then in contact; the largest omega dt is compared with :data:`RESOLVE_LIMIT`. :func:`simulate`
    puts the sentence in ``result.warnings`` (fixed steps only: error-controlled steps resolve a contact by
    their error estimate).

    Parameters
    ----------
    model
        The model that was run (its rods' laws; its units, for a sentence in seconds).
    events
        The run's events, in time order.
    dt
        The run's fixed step (dimensionless).

    Returns
    -------
    str or None
        One sentence naming the contact, omega, omega dt and the step that would resolve it; None when every
        contact is resolved.
    """
    # each rod's modulus k(w) rises from eps to its glassy eps tau_x / tau_f, so the frequency on any set of
    # rods is at most sqrt of the sum of those: when even that is resolved, no contact needs the fixed point
    # (19 us a run otherwise; the paper's models stop here)
    bound = math.sqrt(sum(r.eps * max(1.0, r.tau_x / r.tau_f) if r.tau_f > 0 else math.inf for r in model.rods))
    if bound * dt <= RESOLVE_LIMIT:
        return None
    laws = {r.name: r for r in model.rods}
    worst = (0.0, None, ())
    for ev, touching in in_contact_after(events):
        if ev.kind in (EventKind.CONTACT, EventKind.RECONTACT):
            w = contact_frequency(laws[k] for k in sorted(touching))
            if w > worst[0]:
                worst = (w, ev.t, tuple(k for k in laws if k in touching))
    w, t, rods = worst
    if w * dt <= RESOLVE_LIMIT:
        return None
    shown_wdt = distinct(w * dt, RESOLVE_LIMIT, digits=3)[0]
    scale, unit = (model.units.time, " s") if model.units is not None else (1.0, "")
    advice = RESOLVE_LIMIT / w * scale
    step = 10.0 ** math.floor(math.log10(advice) - 1)   # advice rounded down to 2 significant digits
    advice = math.floor(advice / step) * step
    return (f"dt = {dt * scale:g}{unit} does not resolve the contact at t = {t * scale:.6g}{unit} (rods in contact: "
            f"{', '.join(rods)}): the block's natural frequency on them is omega = {w / scale:.4g}"
            f"{' rad/s' if unit else ''}, omega dt = {shown_wdt} > {RESOLVE_LIMIT:g}, where fixed steps have "
            f"not reached their order and x can be off by percents of the crush; use dt <= {advice:.2g}{unit} or "
            f"error-controlled steps (rtol, scheme pt2)")


def recontact_after_end(model: Model, raw: RawTrajectory) -> str | None:
    """The warning a run gets when a rod will touch the wall again after the impact has ended.

    The run stops at the end of the impact, T_f as the paper defines it (section 4: "either contact forces or
    the velocity of the block becomes zero"), and the model's motion after it is not followed. A separated
    rod recovers towards its free length (its compression relaxes to its plastic set p, 0 without a slider):
    its free end comes back to x = reference + p (the reference: its gap, or x where it engaged at its
    ``engage_time``). If the block comes to rest beyond that (x_rest > reference + p) the rod must touch the
    wall again: after a capture x_rest is where the block stands; after a separation with friction on (μ > 0)
    the block slides to rest at x_rest = x - v^2 / (2 μ). Without friction a separated block leaves for good.

    Parameters
    ----------
    model
        The model that was run.
    raw
        The run (:class:`~fraccrash.schemes.RawTrajectory`): events, final state, plastic sets.

    Returns
    -------
    str or None
        One sentence naming the rods and where the block comes to rest; None when no rod can come back.
    """
    kinds = [e.kind for e in raw.events]
    if EventKind.IMPACT_END not in kinds:
        return None
    x, v = float(raw.x[-1]), float(raw.v[-1])
    mu = model.friction.mu
    on = mu > 0.0 and (model.friction.active == "always" or
                       (model.friction.active == "after-approach" and EventKind.APPROACH_END in kinds))
    captured = EventKind.CAPTURE in kinds
    if captured:
        x_rest = x
    elif on and v < 0.0:
        x_rest = x - v * v / (2.0 * mu)
    else:
        return None
    states = list(in_contact_after(raw.events))
    touching = states[-1][1]   # the run ended with an impact-end event, so there are states
    # where each rod first touched: its reference when it engaged at a time
    contact_x = {ev.rod: float(np.interp(ev.t, raw.t, raw.x)) for ev, _ in states if ev.kind is EventKind.CONTACT}
    back = []
    for i, rod in enumerate(model.rods):
        if rod.name in touching or rod.name not in contact_x:
            continue
        ref = rod.gap if rod.gap is not None else contact_x[rod.name]
        p = 0.0 if raw.plastic is None else float(raw.plastic[i][-1])
        if x_rest > ref + p:
            back.append(f"{rod.name} (free end back at x = {ref + p:.6g})")
    if not back:
        return None
    t_end = float(raw.t[-1])
    how = (f"the block is captured at x = {x_rest:.6g}" if captured else
           f"friction stops the block at x = {x_rest:.6g} after it")
    return (f"the impact ended at t = {t_end:.6g} ({'capture' if captured else 'separation'}; the run stops at T_f as "
            f"the paper defines it) but the model's motion goes on: {how}, and rod{'s' if len(back) > 1 else ''} "
            f"{', '.join(back)}, recovering towards {'their' if len(back) > 1 else 'its'} free length, will touch "
            f"the wall again")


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
    unresolved = None if tols is not None else unresolved_contact(model, raw.events, run_dt)
    warnings = tuple(w for w in (unresolved, recontact_after_end(model, raw)) if w is not None)
    return SimulationResult(scheme=method.name, dt=run_dt, t=raw.t, x=raw.x, v=raw.v, a=raw.a,
                            forces={n: raw.forces[i] for i, n in enumerate(names)}, friction=raw.friction,
                            phase=phase_labels(raw.phase), events=raw.events,
                            script=classify(raw.events, names), status=raw.status, units=model.units,
                            forces_left=None if raw.forces_left is None else
                            {n: raw.forces_left[i] for i, n in enumerate(names)},
                            mu=model.friction.mu, energy_tolerance=method.energy_tolerance,
                            plastic=None if raw.plastic is None else
                            {n: raw.plastic[i] for i, n in enumerate(names)}, stepping=stepping,
                            friction_switch=tuple(raw.friction_switch), warnings=warnings)
