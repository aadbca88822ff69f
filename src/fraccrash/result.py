"""The answer: an immutable simulation result with events, script, energy account and SI view."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from ._jit import njit
from .events import PHASES, Event, EventKind, Script
from .units import SIUnits


class Status(enum.StrEnum):
    """Why a run stopped, as scipy's status codes or diffrax's ``RESULTS``: each member's value is its
    message (and it compares equal to it: ``result.status == "reached t_end"``)."""

    T_END = "reached t_end"
    """The run reached its final time before the impact ended (script ``unfinished``)."""
    CAPTURE = "impact ended: capture"
    """The block came to rest against the wall with ``|sum f| <= mu``."""
    SEPARATION = "impact ended: separation"
    """Every rod left the wall after the approach."""
    EVENT_OVERFLOW = "event buffer overflow"
    """More events than the scheme's buffer holds: the run was cut short."""

    @property
    def message(self) -> str:
        """The sentence."""
        return self.value

    @property
    def success(self) -> bool:
        """True unless the scheme gave up (an event overflow)."""
        return self is not Status.EVENT_OVERFLOW


class MaxCrush(NamedTuple):
    """The maximum displacement of the block and when it is reached."""

    t: float
    """Time (dimensionless)."""
    x: float
    """Displacement (dimensionless)."""


class FinalState(NamedTuple):
    """The block at the last step of a run."""

    t: float
    """Time (dimensionless)."""
    x: float
    """Displacement (dimensionless)."""
    v: float
    """Velocity (dimensionless)."""


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def cumulative_work(force: np.ndarray, x: np.ndarray, force_left: np.ndarray | None = None) -> np.ndarray:
    """W(t_n) = integral of force dx along the trajectory (trapezoidal rule), W(0) = 0.

    ``force_left`` holds the left limits at the nodes where the force jumps (a Kelvin-Voigt rod's
    contact): the interval [t_n, t_{n+1}] then uses force[n] and force_left[n + 1], so a jump at a node
    adds no spurious half of f_jump times the step's dx.
    """
    w = np.zeros_like(x, dtype=float)
    if x.size > 1:
        right = force[1:] if force_left is None else force_left[1:]
        w[1:] = np.cumsum(0.5 * (force[:-1] + right) * np.diff(x))
    return w


def friction_work(q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """W_q(t_n) = integral of q dx with q[n] acting on [t_n, t_{n+1}] (Coulomb friction is constant
    while the block slides): non-decreasing whenever friction opposes the motion."""
    w = np.zeros_like(x, dtype=float)
    if x.size > 1:
        w[1:] = np.cumsum(q[:-1] * np.diff(x))
    return w


@njit(refcount=False)
def _account(x, v, F, FL, q, ke, W, wq, res):
    """The energy account's arrays in one pass, the same arithmetic as :func:`cumulative_work` and
    :func:`friction_work` (sequential sums, as numpy's cumsum): ``F`` / ``FL`` (rods, nodes) the forces and
    their left limits; ``ke``, ``W`` (rods, nodes), ``wq``, ``res`` are filled (KE(0) = 1/2)."""
    R = F.shape[0]
    for k in range(x.size):
        ke[k] = 0.5 * (v[k] * v[k])
        if k == 0:
            wq[0] = 0.0
            for i in range(R):
                W[i, 0] = 0.0
        else:
            dx = x[k] - x[k - 1]
            wq[k] = wq[k - 1] + q[k - 1] * dx
            for i in range(R):
                W[i, k] = W[i, k - 1] + 0.5 * (F[i, k - 1] + FL[i, k]) * dx
        tot = 0.0
        for i in range(R):
            tot = tot + W[i, k]
        res[k] = 0.5 - ke[k] - wq[k] - tot


def energy_arrays(x: np.ndarray, v: np.ndarray, forces: np.ndarray, forces_left: np.ndarray | None,
                  friction: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The energy account's arrays of a run: (kinetic, work on each rod (rods, nodes), friction work, residual).

    ``forces`` and ``forces_left`` are (rods, nodes) arrays (``forces_left`` None: continuous forces); the
    arithmetic is :func:`cumulative_work`'s and :func:`friction_work`'s (KE(0) = 1/2 for v(0) = 1, eq. 9).
    :attr:`SimulationResult.energy` is built from them; the atlas reads them from a run directly."""
    n = x.size
    ke, wq, residual = np.empty(n), np.empty(n), np.empty(n)
    W = np.empty((forces.shape[0], n))
    _account(np.asarray(x, dtype=float), np.asarray(v, dtype=float), forces,
             forces if forces_left is None else forces_left, np.asarray(friction, dtype=float), ke, W, wq, residual)
    return ke, W, wq, residual


@njit(refcount=False)
def _max_abs_outside_contact(t, F, rod, lo, hi):
    """max |F[rod[j], k]| over the nodes with lo[j] < t[k] < hi[j] (the intervals a rod is out of contact)."""
    out = 0.0
    for j in range(rod.size):
        for k in range(t.size):
            if t[k] > lo[j] and t[k] < hi[j]:
                out = max(out, abs(F[rod[j], k]))
    return out


@njit(refcount=False)
def _work_along_motion(q, x, mixed):
    """sum of min(0, q_n (x_{n+1} - x_n)) over the steps not ``mixed``: friction work done along the motion (<= 0).

    ``mixed[n]``: the Coulomb force changed direction inside step n (where v = 0: +mu s before, -mu s after) and
    q_n is such a mix, |q_n| <= mu (see _mixed_steps). Such a step has no work along the motion, and q_n times
    its net displacement is not its work (a reversal step in ``gl`` has q_n (x_{n+1} - x_n) < 0 when the block
    turned before the step's middle).
    """
    out = 0.0
    for k in range(x.size - 1):
        if not mixed[k]:
            out += min(q[k] * (x[k + 1] - x[k]), 0.0)
    return out


def _mixed_steps(q: np.ndarray, switch: tuple[int, ...], mu: float | None) -> np.ndarray:
    """The steps of ``switch`` whose friction is a mix of the two Coulomb values, |q_n| <= mu (a listed step
    with |q_n| > mu, or any step when mu is unknown, is checked like the others)."""
    mixed = np.zeros(q.size, dtype=np.bool_)
    if switch and mu is not None:
        k = np.asarray(switch, dtype=np.int64)
        mixed[k] = np.abs(q[k]) <= mu * (1.0 + 1e-12)
    return mixed


@dataclass(frozen=True)
class EnergyAccount:
    """Energy over time (dimensionless, unit mass: initial kinetic energy 1/2).

    From m v dv = -(sum f + q) dx: KE(t) + sum_i W_i(t) + W_q(t) = KE(0); ``residual`` is what the
    discrete trajectory leaves unbalanced (computed by quadrature of the output arrays, independent of
    how the scheme stepped), and it vanishes at the scheme's order as dt -> 0.
    """

    kinetic: np.ndarray
    """v^2 / 2 at each step."""
    rods: Mapping[str, np.ndarray]
    """Work done on each rod, integral of f_i dx (energy it absorbed; recoverable part included)."""
    friction: np.ndarray
    """Work of friction, integral of q dx (>= 0: dissipated)."""
    residual: np.ndarray
    """KE(0) - KE - sum W_i - W_q."""
    plastic: Mapping[str, np.ndarray] = field(default_factory=lambda: MappingProxyType({}))
    """Plastic work of each rod with a slider, integral of f_i dp_i (trapezoidal rule): the part of
    W_i dissipated in its slider (W_i = int f_i dy_ve + int f_i dp_i, so the balance above still closes)."""

    @property
    def initial_kinetic(self) -> float:
        return float(self.kinetic[0])

    def final(self) -> dict:
        """The account at the last step, as written to summary.json."""
        return {"initial_kinetic": float(self.kinetic[0]), "kinetic": float(self.kinetic[-1]),
                "absorbed": {k: float(v[-1]) for k, v in self.rods.items()},
                "friction": float(self.friction[-1]), "residual": float(self.residual[-1]),
                **({"plastic": {k: float(v[-1]) for k, v in self.plastic.items()}} if self.plastic else {})}


FORCE_TOL = 1e-12
"""Relative tolerance (to the largest rod force) of the force checks."""
FRICTION_TOL = 1e-9
"""Negative friction work allowed, relative to the initial kinetic energy (rounding and root location)."""
CAPTURE_TOL = 1e-9
"""Relative tolerance of the static condition |F| <= mu at a capture."""


@dataclass(frozen=True)
class Check:
    """One physics invariant of a run: the measured value against its threshold."""

    name: str
    """Identifier (a key of summary.json's ``invariants.checks``)."""
    value: float
    """The measured quantity (dimensionless; see :class:`Invariants` for each definition)."""
    threshold: float
    """The largest admissible value."""
    rule: str
    """What the invariant says, in words."""

    @property
    def ok(self) -> bool:
        return bool(self.value <= self.threshold)

    def as_dict(self) -> dict:
        return {"value": self.value, "threshold": self.threshold, "ok": self.ok, "rule": self.rule}


@dataclass(frozen=True)
class Invariants:
    """The physics a run must respect, checked on every result.

    * ``negative_force``: -min f_i / max f_i over every rod and node (rods only push);
    * ``force_while_separated``: ``max |f_i| / max f_i`` at nodes where rod i is not in contact (before its
      contact, between a separation and the next re-contact);
    * ``friction_along_motion``: -sum of min(0, q_n (x_{n+1} - x_n)) / KE(0) (friction never pushes the
      block along its motion; it is constant on each step, see :func:`friction_work`, except on the steps
      in ``friction_switch``, where it changed direction at v = 0 and only ``abs(q_n) <= mu`` is asked);
    * ``rod_work_negative``: -min W_i / KE(0) (a passive rod, starting undeformed, absorbs work >= 0);
    * ``energy_created``: -min residual / KE(0) (no energy beyond KE(0) leaves the account; the
      threshold is the scheme's ``energy_tolerance``);
    * ``capture_outside_friction_cone``: ``(|F| - mu) / max(mu, 1)`` at a capture (a capture needs ``|F| <= mu``);
    * ``plastic_set_decreasing``: -min(p_{n+1} - p_n) / max p over the rods with a slider (the
      plastic set never decreases; 0 without sliders).
    """

    checks: tuple[Check, ...]
    """Every check, in the order above."""

    @property
    def ok(self) -> bool:
        """True when every invariant holds."""
        return all(c.ok for c in self.checks)

    @property
    def violations(self) -> tuple[str, ...]:
        """One sentence per violated invariant."""
        return tuple(f"{c.name}: {c.rule} ({c.value:.3g} > {c.threshold:.3g})" for c in self.checks if not c.ok)

    def as_dict(self) -> dict:
        """The record written to summary.json."""
        return {"ok": self.ok, "violations": list(self.violations),
                "checks": {c.name: c.as_dict() for c in self.checks}}


def check_invariants(t: np.ndarray, x: np.ndarray, forces: Mapping[str, np.ndarray], friction: np.ndarray,
                     events: tuple[Event, ...], energy: EnergyAccount, mu: float | None,
                     energy_tolerance: float, plastic: Mapping[str, np.ndarray] | None = None,
                     friction_switch: tuple[int, ...] = ()) -> Invariants:
    """Evaluate :class:`Invariants` on a run's arrays (``mu``: the friction bound, None when unknown;
    ``friction_switch``: the steps where the Coulomb force changed direction, see _work_along_motion)."""
    ke0 = energy.initial_kinetic if energy.initial_kinetic > 0 else 1.0
    F = np.vstack(list(forces.values())) if forces else np.zeros((0, t.size))
    fmax = max(float(F.max()) if F.size else 0.0, 1e-300)
    fmin = min(float(F.min()) if F.size else 0.0, 0.0)
    # the intervals where each rod is out of contact: before its first contact, between a separation and the
    # next (re-)contact, after a last separation (ends excluded: the force jumps there)
    rod, lo, hi = [], [], []
    for i, name in enumerate(forces):
        t_sep = -np.inf                            # out of contact until the first contact
        for ev in events:
            if ev.rod != name:
                continue
            if ev.kind in (EventKind.CONTACT, EventKind.RECONTACT) and t_sep is not None:
                rod.append(i)
                lo.append(t_sep)
                hi.append(ev.t)
                t_sep = None
            elif ev.kind is EventKind.SEPARATION and t_sep is None:
                t_sep = ev.t
        if t_sep is not None:
            rod.append(i)
            lo.append(t_sep)
            hi.append(np.inf)
    sep = _max_abs_outside_contact(np.asarray(t, dtype=float), F, np.array(rod, dtype=np.int64),
                                   np.array(lo, dtype=float), np.array(hi, dtype=float)) if rod else 0.0
    q = np.asarray(friction, dtype=float)
    along = -_work_along_motion(q, np.asarray(x, dtype=float), _mixed_steps(q, friction_switch, mu)) / ke0
    wneg = max([0.0] + [float(-w.min()) for w in energy.rods.values()]) / ke0
    created = max(0.0, float(-energy.residual.min())) / ke0
    cap = 0.0
    if mu is not None and any(e.kind is EventKind.CAPTURE for e in events):
        F = sum(float(f[-1]) for f in forces.values())
        cap = max(0.0, (abs(F) - mu) / max(mu, 1.0))
    pdec = 0.0
    for p in (plastic or {}).values():
        if p.size > 1 and float(np.max(p)) > 0.0:
            pdec = max(pdec, float(-np.min(np.diff(p))) / float(np.max(p)))
    return Invariants(checks=(
        Check("negative_force", max(0.0, -fmin) / fmax, FORCE_TOL, "rod forces are >= 0"),
        Check("force_while_separated", sep / fmax, FORCE_TOL, "a rod out of contact carries no force"),
        Check("friction_along_motion", along, FRICTION_TOL, "friction never acts along the motion"),
        Check("rod_work_negative", wneg, energy_tolerance, "rods are passive: the work done on each is >= 0"),
        Check("energy_created", created, energy_tolerance,
              "no energy is created beyond the scheme's error (residual / KE(0))"),
        Check("capture_outside_friction_cone", cap, CAPTURE_TOL, "a capture needs |sum f| <= mu"),
        Check("plastic_set_decreasing", max(pdec, 0.0), FORCE_TOL, "a slider's plastic set never decreases"),
    ))


@dataclass(frozen=True)
class Stepping:
    """What the run's stepping did: how many steps, how long, and (error-controlled runs) the control."""

    accepted: int
    """Steps taken (grid intervals of the result)."""
    rejected: int
    """Steps redone shorter because their error estimate exceeded the tolerance (0 with fixed steps)."""
    min_step: float
    """Shortest step (event and grading nodes included)."""
    max_step: float
    """Longest step."""
    rtol: float | None = None
    """Relative tolerance; None: fixed steps."""
    atol: float | None = None
    """Absolute tolerance (dimensionless); None: fixed steps."""
    error_estimate: float = float("nan")
    """Sum of the accepted steps' local error estimates in x (it ignores how errors propagate; the error
    actually achieved is measured in docs/numerics.md); NaN with fixed steps."""

    def as_dict(self) -> dict:
        """The record for summary.json (None for a missing estimate)."""
        est = None if math.isnan(self.error_estimate) else self.error_estimate
        return {"accepted": self.accepted, "rejected": self.rejected, "min_step": self.min_step,
                "max_step": self.max_step, "rtol": self.rtol, "atol": self.atol, "error_estimate": est}


@dataclass(frozen=True)
class SimulationResult:
    """A simulation of one model by one scheme. All arrays are read-only and dimensionless."""

    scheme: str
    """Name of the scheme used."""
    dt: float
    """Time step."""
    t: np.ndarray
    """Grid times."""
    x: np.ndarray
    """Block displacement = crush of a rod engaged at gap 0."""
    v: np.ndarray
    """Block velocity."""
    a: np.ndarray
    """Block acceleration."""
    forces: Mapping[str, np.ndarray]
    """Rod force by rod name."""
    friction: np.ndarray
    """Friction force q (x'' = -sum f - q)."""
    phase: np.ndarray
    """Phase label per step: one of :data:`fraccrash.events.PHASES`."""
    events: tuple[Event, ...]
    """Every event, in time order."""
    script: Script
    """How the impact ended."""
    status: Status
    """Why the integration stopped (:class:`Status`; :attr:`message` adds any invariant violation)."""
    units: SIUnits | None = None
    """SI scales, when the model had them."""
    forces_left: Mapping[str, np.ndarray] | None = None
    """Left limits of the rod forces at the nodes, where a force jumps (see :func:`cumulative_work`)."""
    mu: float | None = None
    """The friction bound of the model (for the capture check); None: not checked."""
    energy_tolerance: float = 1e-9
    """The scheme's bound on energy created, relative to KE(0) (``Scheme.energy_tolerance``)."""
    plastic: Mapping[str, np.ndarray] | None = None
    """Plastic set p of each rod by rod name (y = y_ve + p, p never decreases); None: no slider."""
    stepping: Stepping | None = None
    """What the stepping did (:class:`Stepping`)."""
    friction_switch: tuple[int, ...] = ()
    """Steps in which the Coulomb force changed direction (the block reversed inside the step, ``gl``): there
    ``friction`` is the step's mean friction (``RawTrajectory.friction_switch``)."""
    warnings: tuple[str, ...] = ()
    """Remarks on the run that are not violated invariants, each a sentence: a fixed step that does not resolve
    a contact (:func:`fraccrash.simulate.unresolved_contact`), a rod that will touch the wall again after the
    impact's end, where the run stops (:func:`fraccrash.simulate.recontact_after_end`). In summary.json; the
    CLI prints them."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", np.asarray(self.a) + 0.0)  # no "-0" in outputs
        for name in ("t", "x", "v", "a", "friction", "phase"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "forces", MappingProxyType({k: _frozen(v) for k, v in self.forces.items()}))
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "status", Status(self.status))
        if self.plastic is not None:
            object.__setattr__(self, "plastic", MappingProxyType({k: _frozen(v) for k, v in self.plastic.items()}))

    # -- computed when first asked for (a fit reads none of them) ----------------------------------------
    @cached_property
    def energy(self) -> EnergyAccount:
        """Energy account over time (computed on first access, then kept)."""
        left = self.forces_left or {}
        names = list(self.forces)
        n = self.x.size
        F = np.vstack([self.forces[k] for k in names]) if names else np.zeros((0, n))
        FL = np.vstack([left.get(k, self.forces[k]) for k in names]) if names and left else None
        ke, W, wq, residual = energy_arrays(self.x, self.v, F, FL, self.friction)
        wp = {}
        if self.plastic is not None:
            wp = {k: _frozen(cumulative_work(self.forces[k], p, left.get(k))) for k, p in self.plastic.items()}
        rods = MappingProxyType({k: _frozen(W[i]) for i, k in enumerate(names)})
        return EnergyAccount(kinetic=_frozen(ke), rods=rods, friction=_frozen(wq), residual=_frozen(residual),
                             plastic=MappingProxyType(wp))

    @cached_property
    def invariants(self) -> Invariants:
        """The physics invariants of this run (checked on first access, then kept); a violation is also
        stated in :attr:`message` and in :meth:`summary`."""
        return check_invariants(self.t, self.x, self.forces, self.friction, self.events, self.energy, self.mu,
                                self.energy_tolerance, self.plastic, self.friction_switch)

    @property
    def message(self) -> str:
        """Why the run stopped, with every violated invariant appended (``...; invariant violated: ...``)."""
        inv = self.invariants
        if inv.ok:
            return self.status.message
        return f"{self.status.message}; invariant violated: " + "; ".join(inv.violations)

    # -- derived figures ------------------------------------------------------------------------------
    @property
    def max_crush(self) -> MaxCrush:
        """The maximum displacement ``x`` and its time ``t`` (a named pair: ``t, x = result.max_crush``)."""
        i = int(np.argmax(self.x))
        return MaxCrush(float(self.t[i]), float(self.x[i]))

    @property
    def permanent_crush(self) -> tuple[str | None, float]:
        """(rod, p) for the front rod, the first one to touch the wall: its final plastic set is the
        permanent crush a tape measure finds after the test; p = 0 without a slider."""
        first = next((e.rod for e in self.events if e.kind is EventKind.CONTACT), None)
        if first is None or self.plastic is None:
            return first, 0.0
        return first, float(self.plastic[first][-1])

    @property
    def final(self) -> FinalState:
        """The block at the last step: ``t``, ``x``, ``v`` (a named triple)."""
        return FinalState(float(self.t[-1]), float(self.x[-1]), float(self.v[-1]))

    @property
    def forces_final(self) -> dict[str, float]:
        return {k: float(v[-1]) for k, v in self.forces.items()}

    def events_of(self, kind: EventKind | str, rod: str | None = None) -> tuple[Event, ...]:
        """The events of one kind (optionally of one rod)."""
        kind = EventKind(kind)
        return tuple(e for e in self.events if e.kind is kind and (rod is None or e.rod == rod))

    def event_time(self, kind: EventKind | str, rod: str | None = None) -> float | None:
        """Time of the first event of a kind, or None."""
        evs = self.events_of(kind, rod)
        return evs[0].t if evs else None

    def summary(self) -> dict:
        """The content of summary.json."""
        tm, xm = self.max_crush
        tf, xf, vf = self.final
        out = {"scheme": self.scheme, "dt": self.dt, "script": self.script.value, "status": self.message,
               "events": [e.as_dict() for e in self.events],
               "max_crush": {"t": tm, "x": xm}, "final": {"t": tf, "x": xf, "v": vf},
               **self._plastic_summary(),
               "forces_final": self.forces_final, "energy": self.energy.final(),
               "invariants": self.invariants.as_dict(), "warnings": list(self.warnings)}
        if self.stepping is not None:
            out["stepping"] = self.stepping.as_dict()
        if self.units is not None:
            u = self.units
            out["si"] = {"mass_kg": u.mass, "v0_m_s": u.v0, "g_m_s2": u.g,
                         "max_crush": {"t_s": tm * u.time, "x_m": xm * u.length},
                         **({"permanent_crush": {"rod": self.permanent_crush[0],
                                                 "x_m": self.permanent_crush[1] * u.length},
                             "plastic_set_final_m": {k: float(p[-1]) * u.length for k, p in self.plastic.items()}}
                            if self.plastic is not None else {}),
                         "final": {"t_s": tf * u.time, "x_m": xf * u.length, "v_m_s": vf * u.velocity},
                         "forces_final_N": {k: v * u.force for k, v in self.forces_final.items()},
                         "energy_J": {"initial_kinetic": 0.5 * u.mass * u.v0**2,
                                      "absorbed": {k: float(w[-1]) * u.mass * u.v0**2
                                                   for k, w in self.energy.rods.items()},
                                      "friction": float(self.energy.friction[-1]) * u.mass * u.v0**2}}
        return out

    def _plastic_summary(self) -> dict:
        """summary.json's permanent crush (beside the maximum dynamic crush) and plastic sets, with sliders."""
        if self.plastic is None:
            return {}
        rod, p = self.permanent_crush
        return {"permanent_crush": {"rod": rod, "x": p},
                "plastic_set_final": {k: float(v[-1]) for k, v in self.plastic.items()}}

    def resample(self, dt: float | None = None) -> dict[str, np.ndarray]:
        """t, x, v, a, q and the forces on the uniform grid k*dt (default: the run's nominal step).

        Schemes with event-fitted grids (``pt2``) add nodes at events; filters and test-data formats
        want a uniform grid. A result already on that grid is returned as it is. Otherwise x, v, q and
        the forces are interpolated linearly between nodes, and ``a`` is the mean acceleration over each
        sample's interval, (v(t + h/2) - v(t - h/2)) / h (what an ideal integrating accelerometer
        records): point samples would miss force rises shorter than h, which the nodes resolve.
        """
        h = self.dt if dt is None else float(dt)
        t = np.arange(int(np.floor(self.t[-1] / h + 1e-9)) + 1) * h
        if t.size == self.t.size and np.allclose(self.t, t, rtol=0.0, atol=1e-9 * h):
            return {"t": self.t, "x": self.x, "v": self.v, "a": self.a, "friction": self.friction,
                    "forces": dict(self.forces)}
        out = {"t": t}
        for name in ("x", "v", "friction"):
            out[name] = np.interp(t, self.t, getattr(self, name))
        edges = np.clip(np.r_[t[0], t[:-1] + 0.5 * h, t[-1]], self.t[0], self.t[-1])
        v_edges = np.interp(edges, self.t, self.v)
        out["a"] = np.diff(v_edges) / np.diff(edges)
        out["forces"] = {k: np.interp(t, self.t, f) for k, f in self.forces.items()}
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """The trajectory as named columns (the layout of trajectory.csv)."""
        cols: dict[str, np.ndarray] = {"t": self.t, "x": self.x, "v": self.v, "a": self.a}
        cols.update({f"f_{k}": v for k, v in self.forces.items()})
        if self.plastic is not None:
            cols.update({f"p_{k}": v for k, v in self.plastic.items()})
        cols["q"] = self.friction
        cols["phase"] = self.phase
        if self.units is not None:
            u = self.units
            cols.update({"t_s": self.t * u.time, "x_m": self.x * u.length, "v_m_s": self.v * u.velocity,
                         "a_m_s2": self.a * u.acceleration})
            cols.update({f"f_{k}_N": v * u.force for k, v in self.forces.items()})
            if self.plastic is not None:
                cols.update({f"p_{k}_m": v * u.length for k, v in self.plastic.items()})
            cols["q_N"] = self.friction * u.force
        return cols


_PHASE_LABELS = np.array(PHASES)


def phase_labels(codes: np.ndarray) -> np.ndarray:
    """Kernel phase codes -> labels (a fixed-width string array: indexing, no per-element conversion)."""
    return _PHASE_LABELS[codes]
