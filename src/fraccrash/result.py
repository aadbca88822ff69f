"""The answer: an immutable simulation result with events, script, energy account and SI view."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from collections.abc import Mapping

import numpy as np

from .events import PHASES, Event, EventKind, Script
from .units import SIUnits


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

    @property
    def initial_kinetic(self) -> float:
        return float(self.kinetic[0])

    def final(self) -> dict:
        """The account at the last step, as written to summary.json."""
        return {"initial_kinetic": float(self.kinetic[0]), "kinetic": float(self.kinetic[-1]),
                "absorbed": {k: float(v[-1]) for k, v in self.rods.items()},
                "friction": float(self.friction[-1]), "residual": float(self.residual[-1])}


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
    status: str
    """Why the integration stopped (a sentence)."""
    units: SIUnits | None = None
    """SI scales, when the model had them."""
    forces_left: Mapping[str, np.ndarray] | None = None
    """Left limits of the rod forces at the nodes, where a force jumps (see :func:`cumulative_work`)."""
    energy: EnergyAccount = field(init=False)
    """Energy account over time."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", np.asarray(self.a) + 0.0)  # no "-0" in outputs
        for name in ("t", "x", "v", "a", "friction", "phase"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "forces", MappingProxyType({k: _frozen(v) for k, v in self.forces.items()}))
        object.__setattr__(self, "events", tuple(self.events))
        ke = 0.5 * self.v**2
        ke0 = 0.5  # v(0) = 1 exactly (eq. 9)
        left = self.forces_left or {}
        rods = {k: cumulative_work(f, self.x, left.get(k)) for k, f in self.forces.items()}
        wq = friction_work(self.friction, self.x)
        residual = ke0 - ke - wq - sum(rods.values(), np.zeros_like(ke))
        object.__setattr__(self, "energy", EnergyAccount(
            kinetic=_frozen(ke), rods=MappingProxyType({k: _frozen(v) for k, v in rods.items()}),
            friction=_frozen(wq), residual=_frozen(residual)))

    # -- derived figures ------------------------------------------------------------------------------
    @property
    def max_crush(self) -> tuple[float, float]:
        """(time, x) of the maximum displacement."""
        i = int(np.argmax(self.x))
        return float(self.t[i]), float(self.x[i])

    @property
    def final(self) -> tuple[float, float, float]:
        """(t, x, v) at the last step."""
        return float(self.t[-1]), float(self.x[-1]), float(self.v[-1])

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
        out = {"scheme": self.scheme, "dt": self.dt, "script": self.script.value, "status": self.status,
               "events": [e.as_dict() for e in self.events],
               "max_crush": {"t": tm, "x": xm}, "final": {"t": tf, "x": xf, "v": vf},
               "forces_final": self.forces_final, "energy": self.energy.final()}
        if self.units is not None:
            u = self.units
            out["si"] = {"mass_kg": u.mass, "v0_m_s": u.v0, "g_m_s2": u.g,
                         "max_crush": {"t_s": tm * u.time, "x_m": xm * u.length},
                         "final": {"t_s": tf * u.time, "x_m": xf * u.length, "v_m_s": vf * u.velocity},
                         "forces_final_N": {k: v * u.force for k, v in self.forces_final.items()},
                         "energy_J": {"initial_kinetic": 0.5 * u.mass * u.v0**2,
                                      "absorbed": {k: float(w[-1]) * u.mass * u.v0**2
                                                   for k, w in self.energy.rods.items()},
                                      "friction": float(self.energy.friction[-1]) * u.mass * u.v0**2}}
        return out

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
        cols["q"] = self.friction
        cols["phase"] = self.phase
        if self.units is not None:
            u = self.units
            cols.update({"t_s": self.t * u.time, "x_m": self.x * u.length, "v_m_s": self.v * u.velocity,
                         "a_m_s2": self.a * u.acceleration})
            cols.update({f"f_{k}_N": v * u.force for k, v in self.forces.items()})
            cols["q_N"] = self.friction * u.force
        return cols


_PHASE_LABELS = np.array(PHASES)


def phase_labels(codes: np.ndarray) -> np.ndarray:
    """Kernel phase codes -> labels (a fixed-width string array: indexing, no per-element conversion)."""
    return _PHASE_LABELS[codes]
