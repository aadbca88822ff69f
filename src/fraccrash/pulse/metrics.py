"""Crash metrics of a vehicle pulse, measured or simulated, in SI.

With a(t) the vehicle's longitudinal acceleration (forward positive, so negative while it is pushed back),
v(t) = v0 + integral of a, and the dynamic crush C(t) = integral of v from first contact (t = 0):

* **Maximum dynamic crush** C_max = max C(t), reached at t_m (where v crosses zero).
* **Separation** t_s, made robust to the ringing of real accelerometers (real pulses ring by hundreds
  of m/s^2 around zero when the contact ends, so "the first a >= 0 after t_m" would stop at the first
  ringing cycle). Two steps: (1) the contact is known to have *ended* once the acceleration, low-passed
  with the SAE J211 CFC 60 filter whatever class the metrics use (:data:`SEPARATION_CFC`; ringing lies
  far above its 100 Hz), is back at >= 0 after t_m, at t_60; (2) t_s is the sample of the smallest
  velocity v (of the class the metrics use) in [t_m, t_60 + 10 ms] (:data:`SEPARATION_WINDOW_S`: the
  low-passed crossing may lead or lag the end of the force by a few ms). v integrates a, so ringing at
  frequency f and amplitude A moves the minimum by at most about A / (2 pi f); on NHTSA test 7504 v_r
  ranges from 1.045 m/s (CFC 60) to 1.077 m/s (unfiltered). A record that ends before t_60 + 10 ms (the
  filter's end padding can fake a crossing near the end), or whose smallest velocity is its last sample,
  has not separated: the rebound metrics are then null. A simulation that stopped at its separation or
  capture event holds the whole impact: the same rule applies, the window cut at its end.
* **Rebound velocity** v_r = max(0, -v(t_s)): the vehicle's largest rearward speed after maximum crush
  (m/s, positive away from the barrier).
* **Coefficient of restitution** e = v_r / v0: the rebound velocity over the impact velocity.
* **Delta-v** = v0 - v(t_s) = v0 + v_r: the velocity change of the impact (not the velocity change
  over the whole record).
* **ESW**, equivalent square wave, deceleration form: the constant deceleration that stops the vehicle
  from v0 within the same crush, ESW_a = v0^2 / (2 C_max) (m/s^2). Speed form (``esw_m_s``): the barrier
  speed of the crush energy, the impact speed at which a perfectly plastic impact (no rebound) would
  absorb the same energy per unit mass, ESW_v = sqrt(2 E/m) = sqrt(v0^2 - v_r^2) = v0 sqrt(1 - e^2).
* **Effective stiffness** k = m v0^2 / C_max^2: the linear spring that stores the impact energy
  (1/2) m v0^2 at the maximum crush (needs the mass).
* **Energy absorbed** E = (1/2) m (v0^2 - v(t_s)^2) = -m * integral of a v dt over [0, t_s]: the work of
  the contact force (and of any ground friction, which an accelerometer cannot tell apart) over the
  impact (needs the mass).
* **OLC**, occupant load criterion (Euro NCAP Technical Bulletin TB 027, MPDB; also in TB 021): a virtual
  occupant keeps moving at v0 until it has moved 65 mm relative to the vehicle (t1: v0 t1 - C(t1) =
  0.065 m); it is then restrained with a constant deceleration, its velocity a straight line from v0 at
  t1 to the vehicle's velocity v(t2) at t2, where t2 is the first instant at which it has moved a
  further 235 mm relative to the vehicle, (v0 + v(t2)) (t2 - t1) / 2 - (C(t2) - C(t1)) = 0.235 m. The
  OLC is that deceleration, (v0 - v(t2)) / (t2 - t1), reported in g.
* **ASI**, acceleration severity index, longitudinal axis only, as in EN 1317-1:1998: the vehicle
  acceleration averaged over a moving 50 ms window, a_bar(t) = (v(t + 0.05 s) - v(t)) / 0.05 s, over
  the limit acceleration 12 g, ASI = max_t |a_bar(t)| / (12 g). (EN 1317-1:2010 replaced the moving
  average by a 13 Hz four-pole phaseless Butterworth filter; that edition is not what is computed here.)
  Windows lie within the processed record; a record after contact shorter than 50 ms gives none.

``g`` is standard gravity, 9.80665 m/s^2.

**What the record cannot support is null, never invented.** The vehicle must stop inside the record
(v <= 1e-6 v0 at some sample after contact) for C_max, t_m, the ESW, the stiffness and everything after
(a record cut during the crush, or an all-zero pulse, has no maximum crush); it must separate (above)
for v_r, e, delta-v, ESW_v, the energy and the ASI (whose largest 50 ms average may lie in the part
the record lacks: the record must go on 50 ms past separation); the OLC needs both of its end points.
Each null metric carries its reason in :attr:`PulseMetrics.unsupported`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .processing import ProcessedPulse, cumulative_trapezoid
from .readers import G0

OLC_FREE_FLIGHT_M = 0.065
"""Relative displacement of the unrestrained virtual occupant (Euro NCAP OLC), m."""
OLC_RESTRAINT_M = 0.235
"""Further relative displacement of the restrained virtual occupant (Euro NCAP OLC), m."""
ASI_WINDOW_S = 0.050
"""Moving-average window of EN 1317-1:1998, s."""
ASI_LIMIT_X_G = 12.0
"""Limit acceleration of the longitudinal axis in the ASI, g."""
SEPARATION_CFC = 60
"""CFC class of the low-pass acceleration that tells when the contact has ended (any class used)."""
SEPARATION_WINDOW_S = 0.010
"""How far past the CFC 60 end of contact the velocity minimum is searched, s."""
STOP_TOL = 1e-6
"""The vehicle has stopped when v <= STOP_TOL v0."""
SEPARATION_RULE = ("t_s = sample of the smallest v in [t_m, t_60 + 10 ms], t_60 = first instant after t_m at which "
                   "the CFC 60 acceleration is >= 0; v_r = max(0, -v(t_s))")
"""The separation rule, as reported in processing.json."""

METRIC_KEYS = ("delta_v_m_s", "max_crush_m", "time_of_max_crush_s", "rebound_velocity_m_s", "restitution",
               "esw_m_s", "effective_stiffness_n_m", "energy_absorbed_j", "olc_g", "asi")
"""The keys of metrics.json (the two mass-dependent ones only when a mass is known)."""


@dataclass(frozen=True)
class PulseMetrics:
    """The metrics of one pulse (definitions in the module docstring)."""

    v0_m_s: float
    """Impact speed used, m/s."""
    delta_v_m_s: float | None
    """v0 - v(t_s), m/s (None without separation)."""
    max_crush_m: float | None
    """C_max, m (None if the vehicle does not stop within the record)."""
    time_of_max_crush_s: float | None
    """t_m, s after first contact."""
    separation_time_s: float | None
    """t_s, s after first contact (None without separation)."""
    separated: bool
    """Whether the vehicle separated from the barrier within the record (see the module docstring)."""
    rebound_velocity_m_s: float | None
    """v_r = max(0, -v(t_s)), m/s."""
    restitution: float | None
    """e = v_r / v0."""
    esw_m_s: float | None
    """Speed form of the ESW, sqrt(v0^2 - v_r^2), m/s."""
    esw_m_s2: float | None
    """Deceleration form of the ESW, v0^2 / (2 C_max), m/s^2."""
    mass_kg: float | None
    """Vehicle mass used, kg, or None."""
    effective_stiffness_n_m: float | None
    """m v0^2 / C_max^2, N/m (None without a mass)."""
    energy_absorbed_j: float | None
    """(1/2) m (v0^2 - v(t_s)^2), J (None without a mass)."""
    olc_g: float | None
    """Occupant load criterion, g (None if the virtual occupant does not finish within the record)."""
    olc_t1_s: float | None
    """End of the OLC free flight, s."""
    olc_t2_s: float | None
    """End of the OLC restraint phase, s."""
    asi: float | None
    """Longitudinal ASI (EN 1317-1:1998 averaging), or None for a record shorter than the window."""
    unsupported: dict = field(default_factory=dict)
    """metric key -> why the record cannot support it (that metric is None)."""
    separation_detect_time_s: float | None = None
    """t_60: when the CFC 60 acceleration is back at >= 0 after t_m (None if it never is)."""

    def as_dict(self) -> dict:
        """The content of metrics.json: exactly the keys of :data:`METRIC_KEYS` (mass ones when known)."""
        out = {k: getattr(self, k) for k in METRIC_KEYS}
        if self.mass_kg is None:
            del out["effective_stiffness_n_m"], out["energy_absorbed_j"]
        return {k: (None if v is None else float(v)) for k, v in out.items()}

    def details(self) -> dict:
        """Intermediate figures worth reporting next to the metrics."""
        return {"v0_m_s": self.v0_m_s, "mass_kg": self.mass_kg, "separation_time_s": self.separation_time_s,
                "separated": self.separated, "separation_detect_time_s": self.separation_detect_time_s,
                "separation_rule": SEPARATION_RULE, "esw_deceleration_m_s2": self.esw_m_s2,
                "esw_deceleration_g": None if self.esw_m_s2 is None else self.esw_m_s2 / G0,
                "olc_t1_s": self.olc_t1_s, "olc_t2_s": self.olc_t2_s,
                "asi_edition": "EN 1317-1:1998 (50 ms moving average, x only, limit 12 g)",
                "g_m_s2": G0, "null_metrics": dict(self.unsupported)}

    def warnings(self) -> list[str]:
        """One sentence per metric the record cannot support."""
        return [f"{k} is null: {why}" for k, why in self.unsupported.items()]


def separation(t: np.ndarray, v: np.ndarray, a_sep: np.ndarray, i_max: int,
               window: float = SEPARATION_WINDOW_S,
               ends_at_separation: bool = False) -> tuple[int | None, float | None, str | None]:
    """(index of t_s, t_60, reason if not separated) after the maximum crush at sample ``i_max``.

    ``a_sep`` is the acceleration that tells when the contact has ended (the CFC 60 one for measured data,
    see the module docstring); ``v`` the velocity whose minimum is the rebound. ``ends_at_separation``:
    the record is known to hold the whole impact (a simulation that stopped at its separation or capture
    event): the same rule applies, with the search window cut at the record's end, which also closes it
    when the acceleration never returns to >= 0 (the run stopped first).
    """
    after = np.flatnonzero(a_sep[i_max + 1:] >= 0.0)
    if ends_at_separation:
        t60 = float(t[i_max + 1 + int(after[0])]) if after.size else None
        end = t.size if t60 is None else int(np.searchsorted(t, t60 + window, side="right"))
        return i_max + int(np.argmin(v[i_max:end])), t60, None
    if after.size == 0:
        return None, None, (f"the record ends before separation: the CFC {SEPARATION_CFC} acceleration is still "
                            f"negative at its end (t = {t[-1]:.4g} s)")
    k = i_max + 1 + int(after[0])
    t60 = float(t[k])
    if t60 + window > t[-1] + 1e-9 * window:
        # the end of the record is within reach of the filter's end padding and of the search window
        return None, t60, (f"the record ends before separation can be confirmed: the CFC {SEPARATION_CFC} "
                           f"acceleration returns to >= 0 only {1e3 * (t[-1] - t60):.3g} ms before its end (at "
                           f"t = {t60:.4g} s), and {1e3 * window:g} ms of record after that are needed")
    end = int(np.searchsorted(t, t60 + window, side="right"))
    j = i_max + int(np.argmin(v[i_max:end]))
    if j == t.size - 1:
        return None, t60, (f"the velocity is still decreasing at the end of the record (t = {t[-1]:.4g} s): "
                           "no separation within it")
    return j, t60, None


def olc(t: np.ndarray, v: np.ndarray, crush: np.ndarray, v0: float, *, free: float = OLC_FREE_FLIGHT_M,
        restraint: float = OLC_RESTRAINT_M) -> tuple[float | None, float | None, float | None]:
    """(OLC in m/s^2, t1, t2) of a pulse from first contact (t[0] = 0); Nones if not reached."""
    s_rel = v0 * t - crush
    k = np.flatnonzero(s_rel >= free)
    if k.size == 0 or k[0] == 0:
        return None, None, None
    i = int(k[0])
    w = (free - s_rel[i - 1]) / (s_rel[i] - s_rel[i - 1])
    t1 = float(t[i - 1] + w * (t[i] - t[i - 1]))
    c1 = float(crush[i - 1] + w * (crush[i] - crush[i - 1]))
    g = 0.5 * (v0 + v) * (t - t1) - (crush - c1)
    g = np.where(t > t1, g, -np.inf)
    k = np.flatnonzero(g >= restraint)
    if k.size == 0:
        return None, t1, None
    j = int(k[0])
    gj0 = g[j - 1] if t[j - 1] > t1 else 0.0
    tj0 = max(t1, t[j - 1])
    vj0 = v[j - 1] if t[j - 1] > t1 else np.interp(t1, t, v)
    w = (restraint - gj0) / (g[j] - gj0)
    t2 = float(tj0 + w * (t[j] - tj0))
    v2 = float(vj0 + w * (v[j] - vj0))
    return (v0 - v2) / (t2 - t1), t1, t2


def asi_x(t: np.ndarray, v: np.ndarray, *, window: float = ASI_WINDOW_S) -> float | None:
    """Longitudinal ASI, EN 1317-1:1998 averaging, from sampled velocity (None if too short).

    The window's far end v(t + 50 ms) is interpolated linearly, so any increasing sample times work (on a
    uniform grid this is the usual moving average with a fractional last sample).
    """
    starts = t[t + window <= t[-1] + 1e-12 * window]
    if starts.size == 0:
        return None
    avg = (np.interp(starts + window, t, v) - v[:starts.size]) / window
    return float(np.max(np.abs(avg)) / (ASI_LIMIT_X_G * G0))


def compute_metrics(t: np.ndarray, a: np.ndarray, v: np.ndarray, crush: np.ndarray, v0: float,
                    mass: float | None = None, a_sep: np.ndarray | None = None,
                    ends_at_separation: bool = False) -> PulseMetrics:
    """Metrics of a pulse given from first contact on (``t[0] = 0``, increasing times); see the module
    docstring. ``mass`` in kg enables the effective stiffness and the energy absorbed. ``a_sep`` is the
    acceleration that locates the end of contact (default ``a``; measured data pass the CFC 60 one).
    ``ends_at_separation`` says that the record stops at the separation (simulations).
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(a, dtype=float)
    v = np.asarray(v, dtype=float)
    crush = np.asarray(crush, dtype=float)
    a_sep = a if a_sep is None else np.asarray(a_sep, dtype=float)
    if not (t.size == a.size == v.size == crush.size == a_sep.size) or t.size < 3:
        raise InputError("pulse", "t, a, v and crush must be arrays of the same length >= 3")
    if not math.isfinite(v0) or v0 <= 0:
        raise InputError("v0", f"must be > 0, got {v0:g}")
    if mass is not None and not (math.isfinite(mass) and mass > 0):
        raise InputError("mass", f"must be > 0, got {mass:g}")
    if v[-1] > v0 + 1e-6 * v0:
        raise InputError("pulse", f"the velocity ends above v0 ({v[-1]:.3g} > {v0:.3g} m/s): the channel must be "
                         "the vehicle's X acceleration, forward positive (an impact makes it negative)")
    if float(np.max(crush)) <= 0:
        raise InputError("pulse", "the crush never becomes positive: is v0 or the sign of the acceleration right?")
    why: dict[str, str] = {}
    c_max = t_m = ts = t60 = v_r = None
    separated = False
    if not np.any(v <= STOP_TOL * v0):
        reason = ("the acceleration is zero throughout the record: there is no impact in it"
                  if not np.any(a) else
                  f"the vehicle is still moving forward at the end of the record (v = {v[-1]:.4g} m/s at "
                  f"t = {t[-1]:.4g} s): no maximum crush inside the record")
        for key in ("max_crush_m", "time_of_max_crush_s", "rebound_velocity_m_s", "restitution", "delta_v_m_s",
                    "esw_m_s", "effective_stiffness_n_m", "energy_absorbed_j"):
            why[key] = reason
    else:
        top = float(np.max(crush))
        i_max = int(np.flatnonzero(crush >= top - 1e-12 * abs(top))[0])  # the first sample of a flat top
        c_max, t_m = top, float(t[i_max])
        j, t60, reason = separation(t, v, a_sep, i_max, ends_at_separation=ends_at_separation)
        if j is None:
            for key in ("rebound_velocity_m_s", "restitution", "delta_v_m_s", "esw_m_s", "energy_absorbed_j"):
                why[key] = reason
        else:
            separated = True
            ts = float(t[j])
            v_r = max(0.0, -float(v[j]))
    olc_v, t1, t2 = olc(t, v, crush, v0)
    if olc_v is None:
        why["olc_g"] = ("the virtual occupant does not complete its 65 mm free flight within the record" if t1 is None
                        else "the virtual occupant does not complete its 235 mm restraint phase within the record")
    asi = asi_x(t, v)
    if asi is None:
        why["asi"] = "the record after contact is shorter than the 50 ms ASI window"
    elif not separated:  # the largest 50 ms average may lie in the part of the impact the record lacks
        asi = None
        why["asi"] = "the record ends before the impact does: the 50 ms averages over its rest are missing"
    elif t[-1] < ts + ASI_WINDOW_S and not ends_at_separation:
        asi = None
        why["asi"] = (f"the record ends {1e3 * (t[-1] - ts):.3g} ms after separation: the 50 ms averages that "
                      "overlap the end of the impact are not all inside it")
    if mass is None:
        why.pop("effective_stiffness_n_m", None)
        why.pop("energy_absorbed_j", None)
    return PulseMetrics(
        v0_m_s=float(v0), delta_v_m_s=None if v_r is None else v0 + v_r, max_crush_m=c_max,
        time_of_max_crush_s=t_m, separation_time_s=ts, separated=separated, rebound_velocity_m_s=v_r,
        restitution=None if v_r is None else v_r / v0,
        esw_m_s=None if v_r is None else math.sqrt(max(v0 ** 2 - v_r ** 2, 0.0)),
        esw_m_s2=None if c_max is None else v0 ** 2 / (2.0 * c_max), mass_kg=mass,
        effective_stiffness_n_m=None if (mass is None or c_max is None) else mass * v0 ** 2 / c_max ** 2,
        energy_absorbed_j=None if (mass is None or v_r is None) else 0.5 * mass * (v0 ** 2 - v_r ** 2),
        olc_g=None if olc_v is None else olc_v / G0, olc_t1_s=t1, olc_t2_s=t2, asi=asi, unsupported=why,
        separation_detect_time_s=t60)


def separation_acceleration(a: np.ndarray, dt: float) -> np.ndarray:
    """The CFC 60 low-pass of a uniformly sampled acceleration (the end-of-contact detector); ``a`` itself
    when the sample rate is too low for CFC 60."""
    from .processing import cfc_filter

    if 1.0 / dt <= 2 * 2.0775 * SEPARATION_CFC:
        return np.asarray(a, dtype=float)
    return cfc_filter(np.asarray(a, dtype=float), dt, SEPARATION_CFC)


def metrics_of(p: ProcessedPulse, mass: float | None = None) -> PulseMetrics:
    """Metrics of a processed pulse; ``mass`` (kg) overrides the file's, if it gave one.

    The ASI windows may start in the pre-impact part of the record, where the velocity is known too.

    Parameters
    ----------
    p
        A processed pulse.
    mass
        Vehicle mass (kg).

    Returns
    -------
    PulseMetrics
    """
    mass = p.mass if mass is None else mass
    s = p.after_contact()
    # the end of contact from the low-passed acceleration of the whole record (any class used)
    base = p.raw if p.quantity == "acceleration" else p.a
    a_sep = separation_acceleration(base, p.dt)[s]
    m = compute_metrics(p.t[s], p.a[s], p.v[s], p.crush[s], p.v0, mass, a_sep=a_sep)
    why = dict(m.unsupported)
    asi = m.asi
    if m.separated and p.t[-1] >= m.separation_time_s + ASI_WINDOW_S:
        asi = asi_x(p.t, p.v)  # the windows may start before contact, where v is known too
        why.pop("asi", None)
    return PulseMetrics(**{**m.__dict__, "asi": asi, "unsupported": why})


def metrics_from_result(result, mass: float | None = None, *, cfc: int | None = None) -> PulseMetrics:
    """Metrics of a simulated impact: an SI :class:`~fraccrash.result.SimulationResult` (a model with
    ``[units]``). ``mass`` (kg) overrides the model's; ``cfc`` filters the simulated acceleration like a
    measured one (default: the exact model output, unfiltered).

    The pulse is the block's acceleration a_n = -(sum f + q) at the result's nodes, its crush the block
    displacement x_n, and its velocity the second-order finite difference of x over the (possibly
    nonuniform) nodes, v = v0 at t = 0: the Grünwald-Letnikov schemes' own velocity array is the forward
    difference of eq. (23)_1. With ``cfc`` the pulse is first put on the run's uniform nominal step
    (:meth:`~fraccrash.result.SimulationResult.resample`) and the velocity and crush are integrated from
    the filtered acceleration.

    Parameters
    ----------
    result
        A simulation of a model with SI units.
    mass
        Vehicle mass (kg) instead of the model's.
    cfc
        Filter the simulated acceleration at this class.

    Returns
    -------
    PulseMetrics
    """
    units = getattr(result, "units", None)
    if units is None:
        raise InputError("result", "metrics need an SI result: the model file has no [units] table")
    mass = units.mass if mass is None else float(mass)
    h = float(result.dt) * units.time
    t = np.asarray(result.t, dtype=float) * units.time
    a = np.asarray(result.a, dtype=float) * units.acceleration
    x = np.asarray(result.x, dtype=float) * units.length
    v0 = units.v0
    if t.size < 3:
        raise InputError("result", f"too short a run for metrics ({t.size} steps)")
    from ..events import Script

    # a finished run stops at the end of its impact (separation or capture): the record holds the whole
    # rebound, whose largest rearward speed is found by the measured-pulse rule (friction may have
    # slowed it before a capture; v at the last sample is then ~0, not the rebound)
    sep_end = getattr(result, "script", Script.UNFINISHED) is not Script.UNFINISHED
    if cfc is None:
        # from the grid displacements, whatever instant the scheme's velocity array refers to; the nodes
        # need not be uniform (event-fitted schemes)
        v = np.gradient(x, t, edge_order=2)
        v[0] = v0
        crush = x
    else:
        from .processing import cfc_filter

        uniform = result.resample()  # the filter is defined on a uniform step
        t = uniform["t"] * units.time
        a = uniform["a"] * units.acceleration
        a_sep = separation_acceleration(a, h)
        a = cfc_filter(a, h, int(cfc))
        v = v0 + cumulative_trapezoid(a, h)
        crush = cumulative_trapezoid(v, h)
        return compute_metrics(t - t[0], a, v, crush, v0, mass, a_sep=a_sep, ends_at_separation=sep_end)
    # the exact model output: no ringing, the contact ends where a >= 0
    return compute_metrics(t - t[0], a, v, crush, v0, mass, ends_at_separation=sep_end)
