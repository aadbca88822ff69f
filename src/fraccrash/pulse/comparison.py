"""Which rod law does a crash test support? One rod and two rods, Kelvin-Voigt, standard and fractional
Zener, fitted to the same residuals of one measured pulse and compared by RMSE and AICc.

The six candidates (each with the dry friction of the blocked wheels, ``friction.mu``, active after the
approach as in the paper's section 2.2):

=======================  ====================================================  ====================
candidate                law of each rod (eq. 8)                               free parameters k
=======================  ====================================================  ====================
one rod, Kelvin-Voigt    alpha = 1, tau_f = 0:  f = eps (y + tau_x y')           eps, tau_x, mu (3)
one rod, standard Zener  alpha = 1                                             + tau_f (4)
one rod, fractional      fractional Zener                                      + alpha (5)
two rods, Kelvin-Voigt   the second rod touches at engage_time T (free)        2 x 2 + T + mu (6)
two rods, standard       alpha = 1                                             + 2 tau_f (8)
two rods, fractional     fractional Zener                                      + 2 alpha (10)
=======================  ====================================================  ====================

**Data.** The processed pulse's velocity (:mod:`fraccrash.pulse.fitdata`: integrated, never
differentiated) from first contact to the separation t_s of the metrics (the impact; after it the
vehicle rolls off under forces the model does not describe), or to the end of the record without one,
sampled every ``spacing_s`` (default 1 ms: filtered samples closer than the filter's time scale are not
independent, and AICc counts them as if they were). The same points for every candidate, so the SSE,
RMSE and AICc compare (AICc = n ln(SSE/n) + 2k + 2k(k+1)/(n-k-1), :func:`fraccrash.fit.information_criteria`).

**Fits.** :func:`fraccrash.fit.fit` (multi-start bounded least squares, ``starts`` starts with
``seed``); starting values from the metrics: eps = (v0^2 / g / C_max)^2 (the linear spring that stops
the car within C_max; split between two rods), tau_x = 0.01, tau_f = tau_x / 10, alpha = 0.7, the
second rod's engagement at t_m / 2, mu = 0.3. eps is bounded in [1e-2, 1e6] (the default [1e-3, 1e3]
of the fits is too narrow for a stiff car front). Every Zener candidate also starts from the best fit done
before it of a model it nests (as many rods, standard before fractional Zener, no sliders before sliders, a
tighter friction rule), so a richer model never ends above a simpler one it contains.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..data import Dataset
from ..errors import InputError
from ..model import Friction, Model, Rod, Simulation
from ..units import SIUnits
from .fitdata import dataset_from_pulse
from .metrics import PulseMetrics
from .processing import ProcessedPulse

CANDIDATES = (
    ("one rod, Kelvin-Voigt", 1, "kelvin-voigt"),
    ("one rod, standard Zener", 1, "standard-zener"),
    ("one rod, fractional Zener", 1, "fractional-zener"),
    ("two rods, Kelvin-Voigt", 2, "kelvin-voigt"),
    ("two rods, standard Zener", 2, "standard-zener"),
    ("two rods, fractional Zener", 2, "fractional-zener"),
)
"""(name, number of rods, law) of the compared models, in the order they are fitted."""

SLIDER_CANDIDATES = tuple(
    (f"{('one rod', 'two rods')[n - 1]}, standard Zener{' + slider' + ('s' if n == 2 else '') if sl else ''}, {mu}",
     n, "standard-zener", sl, mu)
    for n in (1, 2) for sl, mus in ((False, ("mu <= 1", "mu = 0")), (True, ("mu free", "mu <= 1", "mu = 0")))
    for mu in mus)
"""Issue 11 (``sliders=True``): standard Zener rods with a plastic slider each (yield force and hardening
free) at mu free, mu <= 1 and mu = 0, and the same rods without sliders at mu <= 1 and mu = 0:
(name, rods, law, sliders, friction rule)."""

FRACTIONAL_SLIDER_CANDIDATES = tuple(
    (f"two rods, fractional Zener{' + sliders' if sl else ''}, {mu}", 2, "fractional-zener", sl, mu)
    for sl, mus in ((False, ("mu = 0", "mu <= 1")), (True, ("mu = 0", "mu <= 1", "mu free"))) for mu in mus)
"""``fractional_sliders=True``: the same for two fractional Zener rods (alpha free per rod), whose fits are
the slowest (14 free parameters with sliders). Each also starts from the best fit done before it of a model
it nests (see ``_nested_starts``; the tighter friction rules come first for that)."""

EPS_BOUNDS = (1e-2, 1e6)
"""Bounds of every rod's dimensionless stiffness in the comparison."""
SPACING_S = 1e-3
"""Default spacing of the fitted samples, s."""
DT_S = 2.5e-4
"""Default simulation step of the fits, s (made dimensionless with the pulse's v0 / g)."""

OnFit = Callable[[int, int, str, object, float], None]
"""Called after each fit: (index from 1, number of fits, candidate name, FitResult, seconds)."""


@dataclass(frozen=True)
class CandidateFit:
    """One candidate's fit."""

    name: str
    """Candidate name (see :data:`CANDIDATES`)."""
    rods: int
    """Number of rods."""
    law: str
    """``kelvin-voigt``, ``standard-zener`` or ``fractional-zener``."""
    result: object
    """The :class:`~fraccrash.fit.FitResult`."""
    rmse_si: float
    """RMSE of the velocity residuals, m/s."""
    seconds: float
    """Wall time of the fit, s."""
    permanent_crush_m: float | None = None
    """With sliders: the front rod's plastic set at the end of the simulated impact, m (the crush a tape
    measure finds after the test; the fit never saw it)."""

    @property
    def k(self) -> int:
        """Number of free parameters."""
        return len(self.result.free)


@dataclass(frozen=True)
class Comparison:
    """The six fits on the same data; :meth:`table` is the comparison table."""

    fits: tuple[CandidateFit, ...]
    """In the order of :data:`CANDIDATES`."""
    data: Dataset
    """The fitted points (dimensionless velocity)."""
    units: SIUnits
    """Scales of the data."""
    window_s: tuple[float, float]
    """Fitted time window, s after first contact."""
    spacing_s: float
    """Spacing of the fitted points, s."""

    @property
    def best(self) -> CandidateFit:
        """The candidate with the smallest AICc."""
        return min(self.fits, key=lambda f: f.result.aicc)

    def table(self) -> list[dict]:
        """One row per candidate: n, k, RMSE (m/s), SSE, AICc, delta AICc to the best, mu, alphas, BIC and
        (with sliders) the predicted permanent crush."""
        best = self.best.result.aicc
        rows = []
        for f in self.fits:
            r = f.result
            alphas = [r.model.rod(n).alpha for n in ("r1", "r2")[:f.rods]]
            rows.append({"model": f.name, "rods": f.rods, "law": f.law, "n": r.n, "k": f.k,
                         "rmse_m_s": f.rmse_si, "sse_m2_s2": r.sse * self.units.v0 ** 2, "aicc": r.aicc,
                         "delta_aicc": r.aicc - best, "mu": r.model.friction.mu,
                         "alpha": alphas, "seconds": f.seconds, "warnings": list(r.warnings), "bic": r.bic,
                         "permanent_crush_m": f.permanent_crush_m})
        return rows


def _start(rods: int, law: str, eps0: float, t_engage: float, t_end: float, dt: float,
           rtol: float | None = None, atol: float | None = None) -> tuple[Model, list[str]]:
    alpha = 0.7 if law == "fractional-zener" else 1.0
    tau_f = 0.0 if law == "kelvin-voigt" else 1e-3
    share = eps0 / rods
    rod_list = [Rod(name="r1", alpha=alpha, tau_x=0.01, tau_f=tau_f, eps=share, gap=0.0)]
    if rods == 2:
        rod_list.append(Rod(name="r2", alpha=alpha, tau_x=0.01, tau_f=tau_f, eps=share, engage_time=t_engage))
    model = Model(rods=tuple(rod_list), friction=Friction(mu=0.3, active="after-approach"),
                  simulation=Simulation(t_end=t_end, dt=dt, rtol=rtol, atol=atol))
    free = []
    for r in rod_list:
        free += [f"{r.name}.eps", f"{r.name}.tau_x"]
        if law != "kelvin-voigt":
            free.append(f"{r.name}.tau_f")
        if law == "fractional-zener":
            free.append(f"{r.name}.alpha")
        if r.engage_time is not None:
            free.append(f"{r.name}.engage_time")
    return model, free + ["friction.mu"]


def _slider_start(model: Model, free: list[str], rods: int, sliders: bool, mu: str, f_mean: float,
                  eps0: float) -> tuple[Model, list[str], dict]:
    """Issue 11: a candidate with sliders (f_y from the mean force that stops the car within C_max) and its
    friction rule; returns the model, the free parameters and extra bounds."""
    bounds: dict = {}
    if sliders:
        values = {}
        for j in range(1, rods + 1):
            values |= {f"r{j}.yield_force": f_mean / rods, f"r{j}.hardening": 0.1 * eps0 / rods}
            free = free + [f"r{j}.yield_force", f"r{j}.hardening"]
            bounds[f"r{j}.hardening"] = (0.0, 10.0 * eps0)
        model = model.with_values(values)
    if mu == "mu = 0":
        model = model.with_values({"friction.mu": 0.0})
        free = [p for p in free if p != "friction.mu"]
    elif mu == "mu <= 1":
        bounds["friction.mu"] = (0.0, 1.0)
    return model, free, bounds


def comparison_data(p: ProcessedPulse, m: PulseMetrics, units: SIUnits, spacing_s: float = SPACING_S) -> Dataset:
    """The velocity points every candidate is fitted to (see the module docstring)."""
    if not (math.isfinite(spacing_s) and spacing_s > 0):
        raise InputError("spacing_s", f"must be > 0, got {spacing_s:g}")
    if m.max_crush_m is None:
        raise InputError("data", "the record has no maximum crush (" + m.unsupported["max_crush_m"] + "): "
                         "there is no impact to fit", p.source)
    step = max(1, int(round(spacing_s / p.dt)))
    full = dataset_from_pulse(p, "velocity", units)
    keep = np.arange(0, len(full), step)
    data = Dataset(full.t[keep], full.values[keep], source=full.source, units=units, quantity="velocity")
    t_end = (m.separation_time_s if m.separation_time_s is not None else float(p.t[-1])) / units.time
    return data.select(0.0, t_end)


_MU_RULES = ("mu = 0", "mu <= 1", "mu free")
"""The friction rules of the candidates, each nesting the ones before it."""


def _nested_starts(done: dict, rods: int, slide: bool, mu: str, free: list[str], dt: float,
                   t_end: float) -> list[dict]:
    """Extra starting points of a Zener candidate's fit: of the fits done so far of models it
    nests (as many rods, Kelvin-Voigt, standard or fractional Zener rods, the same or a tighter friction rule,
    sliders only if it has them), the best one with sliders and the best one without, so that it never ends
    above them. A fit without sliders enters with each rod's yield force at that rod's peak force in the fit and
    no hardening (the sliders at the edge of slipping, so the fit sees them)."""
    from ..simulate import simulate

    best: dict[bool, tuple] = {}
    for (n, _law, sl, rule), r in done.items():
        # Kelvin-Voigt rods too: a Zener rod with tau_f = 0 is one (they were left out, and on a pulse made by two
        # Kelvin-Voigt rods both Zener candidates ended 3.5-4.5 times above the Kelvin-Voigt SSE)
        if (n == rods and (slide or not sl) and _MU_RULES.index(rule) <= _MU_RULES.index(mu)
                and (sl not in best or r.sse < best[sl][0].sse)):
            best[sl] = (r, rule)
    starts = []
    for sl, (r, _rule) in sorted(best.items()):
        values = {}
        if slide and not sl:
            res = simulate(r.model, dt=dt, t_end=t_end)
            for rod in r.model.rods:
                values |= {f"{rod.name}.yield_force": max(float(np.max(res.forces[rod.name])), 1e-2),
                           f"{rod.name}.hardening": 0.0}
        starts.append({k: values[k] if k in values else r.model.value(k) for k in free})
    return starts


def compare_models(p: ProcessedPulse, m: PulseMetrics, units: SIUnits, *, spacing_s: float = SPACING_S,
                   dt_s: float = DT_S, starts: int = 8, seed: int = 0, on_fit: OnFit | None = None,
                   sliders: bool = False, fractional_sliders: bool = False, rtol: float | None = None,
                   atol: float | None = None) -> Comparison:
    """Fit the six :data:`CANDIDATES` to the velocity of ``p`` (with its metrics ``m``); see the module
    docstring. ``on_fit`` reports each finished fit (the library prints nothing). ``sliders`` adds the
    :data:`SLIDER_CANDIDATES` (rods that yield; ten more fits), ``fractional_sliders`` the
    :data:`FRACTIONAL_SLIDER_CANDIDATES` (five more). ``rtol``, ``atol``: every simulation with
    error-controlled steps (scheme pt2; ``dt_s`` the first and largest step); None: fixed steps of ``dt_s``."""
    from ..fit import fit
    from ..model import check_tolerances

    if not (math.isfinite(dt_s) and dt_s > 0):
        raise InputError("dt_s", f"must be > 0, got {dt_s:g}")
    check_tolerances(rtol, atol)   # named as the arguments (a Simulation would say simulation.rtol)
    data = comparison_data(p, m, units, spacing_s)
    if len(data) < 12:
        raise InputError("data", f"only {len(data)} points in the impact at {spacing_s * 1e3:g} ms spacing: the "
                         "two-rod fractional model has 10 free parameters", p.source)
    t_last = float(data.t[-1])
    dt = dt_s / units.time
    eps0 = (units.length / m.max_crush_m) ** 2
    t_engage = 0.5 * m.time_of_max_crush_s / units.time
    f_mean = 0.5 * units.length / m.max_crush_m   # v0^2 / (2 C_max), in units of m g
    plan = [(name, rods, law, False, "mu free") for name, rods, law in CANDIDATES]
    plan += list(SLIDER_CANDIDATES) if sliders else []
    plan += list(FRACTIONAL_SLIDER_CANDIDATES) if fractional_sliders else []
    fits = []
    done: dict[tuple, object] = {}
    for i, (name, rods, law, slide, mu) in enumerate(plan, start=1):
        model, free = _start(rods, law, eps0, t_engage, t_last, dt, rtol, atol)
        model, free, extra = _slider_start(model, free, rods, slide, mu, f_mean, eps0)
        bounds = {f"r{j}.eps": EPS_BOUNDS for j in range(1, rods + 1)} | extra
        # every Zener candidate also starts from the best fit done so far of a model it nests (as many rods,
        # standard before fractional Zener, sliders and looser friction only if it has them), so a richer
        # model never ends above a simpler one it contains
        nested = _nested_starts(done, rods, slide, mu, free, dt, t_last) if law != "kelvin-voigt" else []
        t0 = time.perf_counter()
        r = fit(model, data, free, dt=dt, bounds=bounds, starts=starts, seed=seed, extra_starts=nested)
        done[(rods, law, slide, mu)] = r
        sec = time.perf_counter() - t0
        perm = None
        if slide:
            from ..simulate import simulate

            # the whole impact: the set stays once the block has left the wall or stopped
            perm = simulate(r.model, dt=dt, t_end=10.0 * t_last).permanent_crush[1] * units.length
        fits.append(CandidateFit(name=name, rods=rods, law=law, result=r,
                                 rmse_si=math.sqrt(r.sse / r.n) * units.v0, seconds=sec, permanent_crush_m=perm))
        if on_fit is not None:
            on_fit(i, len(plan), name, r, sec)
    return Comparison(fits=tuple(fits), data=data, units=units,
                      window_s=(float(data.t[0]) * units.time, t_last * units.time), spacing_s=spacing_s)


def model_force_crush(model: Model, units: SIUnits, t_end_s: float, dt_s: float = DT_S) -> dict[str, np.ndarray]:
    """A fitted model's SI curves up to ``t_end_s``: time (s), crush (m), velocity (m/s) and contact force
    -m a (N; the friction force included, as an accelerometer sees it)."""
    from ..simulate import simulate

    r = simulate(model, dt=dt_s / units.time, t_end=t_end_s / units.time)
    keep = np.r_[True, np.diff(r.t) > 0]
    t, x, a = r.t[keep], r.x[keep], r.a[keep]
    v = np.gradient(x, t, edge_order=2)
    return {"t_s": t * units.time, "crush_m": x * units.length, "v_m_s": v * units.v0,
            "force_n": -a * units.acceleration * units.mass}
