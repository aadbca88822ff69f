"""Our pulse pipeline against a peer library written independently: crashmetrics 0.6.0 (issue 10, item 4).

crashmetrics implements the SAE J211 filter (``signals.cfc_filter``), the integration
(``energy.integrate_acceleration``), the OLC (``pulse.olc``, with g = 9.81 m/s^2) and a pulse summary
(``pulse.pulse_summary``: maximum displacement, rebound = the largest rearward velocity) on its own. The
reference pipeline here: our zero offset (a processing rule, not a metric), then crashmetrics' filter
over the whole record and its integration from first contact at the nominal v0. Ours integrates from
the start of the 10 ms pre-impact window (where the phaseless filter spreads a little of the pulse), so
the two differ most at CFC 60. Tolerances are set from the differences measured on NHTSA 7504 (in the
comments), with a margin.

Definitions that differ, on purpose: crashmetrics' ``delta_v`` is v0 - v at the end of the record; ours
is the impact delta-v, v0 + v_r (docs/pulses.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

crashmetrics = pytest.importorskip("crashmetrics", minversion="0.6.0", reason="test extra: crashmetrics")
from crashmetrics import energy as cm_energy  # noqa: E402
from crashmetrics import pulse as cm_pulse  # noqa: E402
from crashmetrics import signals as cm_signals  # noqa: E402

from fraccrash.data import nhtsa_7504  # noqa: E402
from fraccrash.pulse import G0, Pulse, cfc_filter, metrics_of, process  # noqa: E402

CM_G = 9.81  # crashmetrics.pulse.OLC_GRAVITY


def _reference(pp, cfc, v0, mass, t_s):
    """crashmetrics on our offset-free raw channel: its filter, its integration from first contact."""
    a = np.array(pp.raw) if cfc is None else cm_signals.cfc_filter(pp.t, pp.raw, cfc)
    t, a = pp.t[pp.i0:], a[pp.i0:]
    summary = cm_pulse.pulse_summary(t, a, v0)
    olc = cm_pulse.olc(t, a, v0, gravity=CM_G)
    _, crush = cm_energy.integrate_acceleration(t, a, v0)
    js = int(np.searchsorted(t, t_s + 1e-12))
    work = cm_energy.absorbed_energy(crush[:js], -mass * a[:js])[-1]
    return summary, olc, work


@pytest.fixture(scope="module")
def nhtsa():
    return nhtsa_7504()


@pytest.mark.parametrize("cfc", [60, 180, 600, 1000])
def test_cfc_filter_agrees_with_crashmetrics_on_nhtsa_7504(nhtsa, cfc):
    """Same J211 recursion, same point-reflection padding (10 ms at 10 kHz = 100 samples): round-off only
    (measured: 3e-13 .. 8e-12 m/s^2 on a peak of 500-1000 m/s^2)."""
    pp = process(nhtsa, cfc=None)
    ours = cfc_filter(pp.raw, pp.dt, cfc)
    ref = cm_signals.cfc_filter(pp.t, pp.raw, cfc)
    assert np.max(np.abs(ours - ref)) <= 1e-11 * np.max(np.abs(ref))


@pytest.mark.parametrize("cfc", [None, 60, 180, 600, 1000])
def test_metrics_agree_with_crashmetrics_on_nhtsa_7504(nhtsa, cfc):
    """Measured differences (ours vs crashmetrics): crush <= 3.5e-4 m (6.5e-4 relative, CFC 60), rebound
    <= 0.0057 m/s (CFC 60), OLC <= 2.1e-4 relative, energy <= 5e-5 relative."""
    pp = process(nhtsa, cfc=cfc)
    m = metrics_of(pp)
    summary, olc, work = _reference(pp, cfc, nhtsa.v0, nhtsa.mass, m.separation_time_s)
    assert m.max_crush_m == pytest.approx(summary.max_displacement, rel=1e-3)
    assert m.time_of_max_crush_s == pytest.approx(summary.time_of_max_displacement, abs=2e-4)
    assert m.rebound_velocity_m_s == pytest.approx(summary.rebound_velocity, abs=0.01)
    assert m.restitution == pytest.approx(summary.restitution, abs=0.01 / nhtsa.v0)
    # the OLC in our g (9.80665) against crashmetrics' (9.81)
    assert m.olc_g * G0 / CM_G == pytest.approx(olc.value, rel=5e-4)
    # t1, t2 within a sample (measured: <= 3.2e-5 s, CFC 60)
    assert m.olc_t1_s == pytest.approx(olc.t1, abs=1e-4) and m.olc_t2_s == pytest.approx(olc.t2, abs=1e-4)
    assert m.energy_absorbed_j == pytest.approx(work, rel=2e-4)
    # delta-v differs by definition: ours is v0 + v_r, crashmetrics' v0 - v(end of record)
    assert m.delta_v_m_s == pytest.approx(nhtsa.v0 + summary.rebound_velocity, abs=0.01)
    assert summary.delta_v == pytest.approx(nhtsa.v0 - summary.final_velocity, abs=1e-12)
    assert summary.delta_v < m.delta_v_m_s - 0.5   # the car slows its rebound after separation


def _kelvin_with_ringing(rng, fs):
    """A Kelvin impact (random m, k, zeta, v0) with a smooth onset (a measured force cannot jump; the
    damper's jump at contact would let the CFC 60 filter spread 1-2 % of the crush to before contact,
    where the two pipelines integrate differently) plus structural ringing: a decaying sine of random
    frequency (400-1500 Hz) and amplitude (10-60 % of the peak)."""
    m = rng.uniform(900, 2200)
    k = rng.uniform(4e5, 1.6e6)
    zeta = rng.uniform(0.1, 0.5)
    v0 = rng.uniform(9.0, 17.0)
    wn = math.sqrt(k / m)
    wd = wn * math.sqrt(1 - zeta ** 2)
    s = zeta * wn
    psi = math.acos(zeta)
    t_sep = 2 * psi / wd
    t = np.arange(int(-0.02 * fs), int(0.25 * fs)) / fs
    tau = np.clip(t, 0, t_sep)
    A = v0 / wd
    a = A * np.exp(-s * tau) * ((s ** 2 - wd ** 2) * np.sin(wd * tau) - 2 * s * wd * np.cos(wd * tau))
    onset = 1.0 - np.exp(-np.clip(t, 0, None) / 0.003)
    a = np.where((t < 0) | (t >= t_sep), 0.0, a)
    peak = float(np.max(np.abs(a)))
    f = rng.uniform(400, 1500)
    ring = rng.uniform(0.1, 0.6) * peak * np.sin(2 * np.pi * f * t) * np.exp(-np.clip(t, 0, None) / 0.08)
    a = (a + np.where(t >= 0, ring, 0.0)) * onset
    pulse = Pulse(t=t, values=a, quantity="acceleration", dt=1.0 / fs, unit="m/s^2", fmt="test",
                  path="<kelvin+ringing>", v0=v0, mass=m)
    return pulse, v0


@pytest.mark.parametrize("seed", range(6))
def test_metrics_agree_with_crashmetrics_on_random_pulses_with_ringing(seed):
    """Measured over the six seeds and five classes: crush <= 1.7e-3 relative, rebound <= 0.0087 m/s,
    OLC <= 5.6e-4 relative, energy <= 7.1e-4 relative (largest at CFC 60: the integration start)."""
    rng = np.random.default_rng(seed)
    fs = float(rng.choice([10_000.0, 20_000.0]))
    pulse, v0 = _kelvin_with_ringing(rng, fs)
    for cfc in (None, 60, 180, 600, 1000):
        pp = process(pulse, cfc=cfc)
        m = metrics_of(pp)
        assert m.separated, (seed, cfc)
        summary, olc, work = _reference(pp, cfc, v0, pulse.mass, m.separation_time_s)
        assert m.max_crush_m == pytest.approx(summary.max_displacement, rel=3e-3), (seed, cfc)
        assert m.rebound_velocity_m_s == pytest.approx(summary.rebound_velocity, abs=0.03), (seed, cfc)
        assert m.olc_g * G0 / CM_G == pytest.approx(olc.value, rel=2e-3), (seed, cfc)
        assert m.energy_absorbed_j == pytest.approx(work, rel=2e-3), (seed, cfc)
        if cfc is not None:
            ours = cfc_filter(pp.raw, pp.dt, cfc)
            ref = cm_signals.cfc_filter(pp.t, pp.raw, cfc)
            assert np.max(np.abs(ours - ref)) <= 1e-11 * np.max(np.abs(ref))
