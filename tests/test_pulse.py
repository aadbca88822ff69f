"""Pulse processing and crash metrics (issue 5): the SAE J211 CFC filter against its defining design,
the metrics against closed forms (Kelvin spring-damper impact, constant-deceleration pulse), and a round
trip of the paper's two-rod model through ISO-MME and CSV files.

References share no code with fraccrash.pulse: scipy.signal.butter for the filter design, a direct loop
of the J211 difference equation, analytic solutions of the Kelvin impact, root finding (scipy brentq)
for the OLC instants, and the simulator's own state for the round trip.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar
from scipy.signal import butter

import fraccrash as fc
from fraccrash.pulse import (
    CFC_CLASSES,
    Pulse,
    cfc_filter,
    j211_coefficients,
    metrics_from_result,
    metrics_of,
    process,
    pulse_from_result,
    read_pulse,
    write_result_csv,
    write_result_iso_mme,
)

G0 = 9.80665


# -- the CFC filter ------------------------------------------------------------------------------------

@pytest.mark.parametrize("cfc", CFC_CLASSES)
@pytest.mark.parametrize("fs", [10_000.0, 20_000.0, 100_000.0])
def test_j211_coefficients_are_the_prewarped_butterworth(cfc, fs):
    """J211-1 Appendix C equations == scipy's digital 2-pole Butterworth with its -3 dB at 2.0775 CFC."""
    b, a = j211_coefficients(cfc, 1.0 / fs)
    b_ref, a_ref = butter(2, 2.0775 * cfc, btype="low", fs=fs)
    np.testing.assert_allclose(b, b_ref, rtol=1e-11, atol=1e-15)
    np.testing.assert_allclose(a, a_ref, rtol=1e-11, atol=1e-15)


def _frequency_response(cfc: float, fs: float, freqs: np.ndarray) -> np.ndarray:
    """Complex response of cfc_filter from its impulse response (impulse in the middle, far from the ends)."""
    n = 1 << 14
    x = np.zeros(n)
    c = n // 2
    x[c] = 1.0
    h = cfc_filter(x, 1.0 / fs, cfc)
    k = np.arange(n) - c
    return np.array([np.sum(h * np.exp(-2j * np.pi * f * k / fs)) for f in freqs])


def _design_gain(f, cfc, fs):
    """|H|^2 of the bilinear (prewarped) 2-pole Butterworth at f: the gain of the forward-backward pair."""
    r = np.tan(np.pi * f / fs) / np.tan(np.pi * 2.0775 * cfc / fs)
    return 1.0 / (1.0 + r ** 4)


@pytest.mark.parametrize("cfc,fs", [(60, 10_000.0), (180, 10_000.0), (600, 10_000.0), (1000, 10_000.0),
                                    (1000, 20_000.0)])
def test_cfc_filter_response_is_phaseless_and_inside_the_j211_corridor(cfc, fs):
    fd = 2.0775 * cfc
    # the phaseless -3 dB point: |H|^2 = 1/sqrt(2)  <=>  r^4 = sqrt(2) - 1
    f3 = fs / np.pi * np.arctan((math.sqrt(2.0) - 1.0) ** 0.25 * np.tan(np.pi * fd / fs))
    freqs = np.array([0.0, cfc, 1.65 * cfc, f3, fd, 0.3 * cfc])
    H = _frequency_response(cfc, fs, freqs)
    assert np.max(np.abs(H.imag)) < 1e-9, "zero phase"
    gain = H.real
    np.testing.assert_allclose(gain, _design_gain(freqs, cfc, fs), rtol=1e-6, atol=1e-9)
    db = 20 * np.log10(gain)
    assert abs(db[0]) < 1e-9                       # unit DC gain
    # the response corridor at F_H = CFC (+0.5 / -1 dB) and F_N = 1.65 CFC (+0.5 / -4 dB), as recalled
    # from J211-1 Figure 1 / ISO 6487 (the -3 dB at F_N is confirmed by the CFC tables: 100, 300, 1000,
    # 1650 Hz for CFC 60 ... 1000); the design identities below are the exact checks
    assert -1.0 <= db[1] <= 0.5
    assert -4.0 <= db[2] <= 0.5
    assert db[3] == pytest.approx(-3.0103, abs=1e-3)    # the -3 dB point of the phaseless filter
    assert db[4] == pytest.approx(-6.0206, abs=1e-3)    # design frequency: -3 dB per pass, two passes
    assert -0.01 < db[5] <= 0.0                    # flat passband


@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_phaseless_minus_3db_point_is_five_thirds_cfc_when_well_sampled(cfc):
    """With fs >> CFC the -3 dB point of the forward-backward filter is 2.0775 (sqrt 2 - 1)^(1/4) CFC = 1.665 CFC."""
    fs = 400.0 * cfc
    grid = np.linspace(1.60, 1.72, 121) * cfc
    db = 20 * np.log10(_frequency_response(cfc, fs, grid).real)
    f3 = np.interp(-3.0103, db[::-1], grid[::-1])
    assert f3 / cfc == pytest.approx(2.0775 * (math.sqrt(2.0) - 1.0) ** 0.25, rel=2e-4)
    assert 1.65 <= f3 / cfc <= 5.0 / 3.0 + 0.01


def _j211_loop(x, dt, cfc):
    """Direct transcription of J211-1 eq. C1 with the stated padding (point reflection, start at rest)."""
    wd = 2 * math.pi * cfc * 2.0775
    wa = math.sin(wd * dt / 2) / math.cos(wd * dt / 2)
    den = 1 + math.sqrt(2) * wa + wa ** 2
    a0 = wa ** 2 / den
    a1, a2 = 2 * a0, a0
    b1 = -2 * (wa ** 2 - 1) / den
    b2 = (-1 + math.sqrt(2) * wa - wa ** 2) / den
    n = len(x)
    p = min(max(100, math.ceil(0.010 / dt - 1e-9)), n - 1)
    ext = [2 * x[0] - x[k] for k in range(p, 0, -1)] + list(x) + [2 * x[-1] - x[n - 1 - k] for k in range(1, p + 1)]

    def one_pass(seq):
        y = [seq[0], seq[0]]
        xm1 = xm2 = seq[0]
        out = []
        for xi in seq:
            yi = a0 * xi + a1 * xm1 + a2 * xm2 + b1 * y[-1] + b2 * y[-2]
            out.append(yi)
            y.append(yi)
            xm2, xm1 = xm1, xi
        return out

    fwd = one_pass(ext)
    back = one_pass(fwd[::-1])[::-1]
    return np.array(back[p:p + n])


def test_cfc_filter_is_the_j211_difference_equation():
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.normal(size=700)) + 3.0
    for cfc in (60, 1000):
        np.testing.assert_allclose(cfc_filter(x, 1e-4, cfc), _j211_loop(x, 1e-4, cfc), rtol=0, atol=1e-9)


def test_end_padding_passes_constants_and_straight_lines():
    """A constant passes exactly; a line too, but for what is left of the start-up transient after the
    10 ms of padding: without padding the ends would be off by about slope x group delay."""
    t = np.arange(3000) * 1e-4
    slope = -40.0
    ramp = 3.0 + slope * t
    for cfc in CFC_CLASSES:
        np.testing.assert_allclose(cfc_filter(np.full(t.size, 7.5), 1e-4, cfc), 7.5, rtol=0, atol=1e-12)
        err = np.abs(cfc_filter(ramp, 1e-4, cfc) - ramp)
        lag = abs(slope) * math.sqrt(2.0) / (2 * math.pi * 2.0775 * cfc)   # one pass's lag behind a ramp
        assert err.max() < 0.01 * lag
        assert err[500:-500].max() < 1e-9


def test_sample_rate_too_low_for_the_class_is_an_input_error():
    with pytest.raises(fc.InputError, match="sample rate"):
        j211_coefficients(1000, 1.0 / 4000.0)


# -- closed forms --------------------------------------------------------------------------------------

class Kelvin:
    """m x'' + c x' + k x = 0 from x = 0, x' = v0 while the contact force k x + c x' is positive.

    x = (v0/wd) e^{-s t} sin(wd t), s = zeta wn, wd = wn sqrt(1 - zeta^2). With psi = arccos(zeta):
    v = 0 at t_m = psi/wd (max crush), the force k x + c v = -m x'' vanishes at t_s = 2 psi/wd, where
    v(t_s) = -v0 exp(-2 zeta psi / sqrt(1 - zeta^2)), so e = exp(-2 zeta psi / sqrt(1 - zeta^2)) and
    C_max = (v0/wn) exp(-zeta psi / sqrt(1 - zeta^2)). After t_s the block moves off at v(t_s).
    """

    def __init__(self, m, k, zeta, v0):
        self.m, self.k, self.zeta, self.v0 = m, k, zeta, v0
        self.wn = math.sqrt(k / m)
        self.wd = self.wn * math.sqrt(1 - zeta ** 2)
        self.s = zeta * self.wn
        psi = math.acos(zeta)
        q = zeta * psi / math.sqrt(1 - zeta ** 2)
        self.t_max = psi / self.wd
        self.t_sep = 2 * psi / self.wd
        self.c_max = v0 / self.wn * math.exp(-q)
        self.e = math.exp(-2 * q)
        self.v_sep = -self.e * v0
        self.x_sep = self._x(self.t_sep)

    def _x(self, t):
        return self.v0 / self.wd * np.exp(-self.s * t) * np.sin(self.wd * t)

    def _v(self, t):
        return self.v0 * np.exp(-self.s * t) * (np.cos(self.wd * t) - self.s / self.wd * np.sin(self.wd * t))

    def _a(self, t):
        A = self.v0 / self.wd
        return A * np.exp(-self.s * t) * ((self.s ** 2 - self.wd ** 2) * np.sin(self.wd * t)
                                           - 2 * self.s * self.wd * np.cos(self.wd * t))

    def x(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t < 0, 0.0, np.where(t < self.t_sep, self._x(t), self.x_sep + self.v_sep * (t - self.t_sep)))

    def v(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t < 0, self.v0, np.where(t < self.t_sep, self._v(t), self.v_sep))

    def a(self, t):
        t = np.asarray(t, dtype=float)
        return np.where((t < 0) | (t >= self.t_sep), 0.0, self._a(t))

    def olc(self):
        """OLC by root finding on the closed forms (m/s^2), with t1 and t2."""
        f1 = lambda t: self.v0 * t - float(self.x(t)) - 0.065
        t1 = brentq(f1, 1e-9, 1.0, xtol=1e-14)
        x1 = float(self.x(t1))
        f2 = lambda t: 0.5 * (self.v0 + float(self.v(t))) * (t - t1) - (float(self.x(t)) - x1) - 0.235
        grid = np.linspace(t1 + 1e-9, 1.0, 20001)
        vals = np.array([f2(t) for t in grid])
        j = int(np.flatnonzero(vals >= 0)[0])
        t2 = brentq(f2, grid[j - 1], grid[j], xtol=1e-14)
        return (self.v0 - float(self.v(t2))) / (t2 - t1), t1, t2

    def asi(self, t_end, window=0.05):
        """max |v(t + window) - v(t)| / window / 12 g over [0, t_end - window]."""
        f = lambda t: -abs(float(self.v(t + window)) - float(self.v(t))) / window
        grid = np.linspace(0.0, t_end - window, 3001)
        i = int(np.argmin([f(t) for t in grid]))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        best = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        return -min(best.fun, f(grid[i])) / (12 * G0)


def _pulse(t, a, v0=None, mass=None):
    t = np.asarray(t, dtype=float)
    return Pulse(t=t, values=np.asarray(a, dtype=float), quantity="acceleration", dt=float(t[1] - t[0]),
                 unit="m/s^2", fmt="test", path="<synthetic>", v0=v0, mass=mass)


KELVINS = [Kelvin(1000.0, 1.0e6, 0.2, 15.6), Kelvin(1400.0, 0.8e6, 0.45, 13.9)]


@pytest.mark.parametrize("kv", KELVINS, ids=["zeta0.2", "zeta0.45"])
def test_metrics_of_a_kelvin_pulse_match_the_closed_forms(kv):
    fs = 10_000.0
    t = np.arange(0, int(0.3 * fs) + 1) / fs
    p = process(_pulse(t, kv.a(t), v0=kv.v0), cfc=None)
    m = metrics_of(p, mass=kv.m)
    assert m.separated
    assert m.max_crush_m == pytest.approx(kv.c_max, rel=2e-5)
    assert abs(m.time_of_max_crush_s - kv.t_max) <= 0.5 / fs + 1e-12
    assert abs(m.separation_time_s - kv.t_sep) <= 1.0 / fs   # first sample with a >= 0 (a = 0 from t_s on)
    assert m.restitution == pytest.approx(kv.e, abs=2e-5)
    assert m.rebound_velocity_m_s == pytest.approx(-kv.v_sep, abs=2e-5 * kv.v0)
    assert m.delta_v_m_s == pytest.approx(kv.v0 * (1 + kv.e), abs=2e-5 * kv.v0)
    assert m.esw_m_s2 == pytest.approx(kv.v0 ** 2 / (2 * kv.c_max), rel=2e-5)
    assert m.esw_m_s == pytest.approx(kv.v0 * math.sqrt(1 - kv.e ** 2), rel=2e-5)
    assert m.effective_stiffness_n_m == pytest.approx(kv.m * kv.v0 ** 2 / kv.c_max ** 2, rel=5e-5)
    assert m.energy_absorbed_j == pytest.approx(0.5 * kv.m * kv.v0 ** 2 * (1 - kv.e ** 2), rel=5e-5)
    olc_ref, t1, t2 = kv.olc()
    assert m.olc_t1_s == pytest.approx(t1, abs=1e-6)
    assert m.olc_t2_s == pytest.approx(t2, abs=1e-6)
    assert m.olc_g == pytest.approx(olc_ref / G0, rel=1e-4)
    assert m.asi == pytest.approx(kv.asi(t[-1]), rel=1e-4)
    d = m.as_dict()
    assert set(d) == {"delta_v_m_s", "max_crush_m", "time_of_max_crush_s", "rebound_velocity_m_s", "restitution",
                      "esw_m_s", "effective_stiffness_n_m", "energy_absorbed_j", "olc_g", "asi"}
    assert "energy_absorbed_j" not in metrics_of(p).as_dict()


def test_kelvin_pulse_with_pre_impact_offset_and_cfc180_stays_close_to_the_closed_forms():
    """The default processing path: 50 ms of pre-impact samples with a zero offset, CFC 180.

    The contact force jumps at t = 0 (the damper); the sample there takes the mid value of the step, as
    a band-limited recording would show it (taking either side would shift v by dt a(0)/2, 4e-4 of dv).
    """
    kv = KELVINS[0]
    fs = 10_000.0
    t = np.arange(int(-0.05 * fs), int(0.3 * fs) + 1) / fs
    a = kv.a(t)
    a[np.argmin(np.abs(t))] *= 0.5
    p = process(_pulse(t, a + 0.8, v0=kv.v0), cfc=180)   # a sensor offset of 0.08 g
    assert p.offset == pytest.approx(0.8, abs=1e-12)
    assert p.offset_samples == 100                       # the last 10 ms before contact
    m = metrics_of(p, mass=kv.m)
    assert m.delta_v_m_s == pytest.approx(kv.v0 * (1 + kv.e), rel=1e-4)
    assert m.max_crush_m == pytest.approx(kv.c_max, rel=1e-4)
    assert m.restitution == pytest.approx(kv.e, abs=1e-4)
    assert m.olc_g == pytest.approx(kv.olc()[0] / G0, rel=1e-4)
    assert m.asi == pytest.approx(kv.asi(t[-1]), rel=1e-4)


def test_constant_deceleration_pulse_olc_and_asi():
    """Square wave a = -A until rest: OLC = A (1 + 0.13/0.47) = 60/47 A (t2 before the stop), ASI = A / 12 g."""
    A, fs, nT = 10 * G0, 10_000.0, 2000
    T = nT / fs                      # the stop on a sample, where the sampled step takes its mid value
    v0 = A * T
    t = np.arange(0, int(0.4 * fs) + 1) / fs
    a = np.where(np.arange(t.size) < nT, -A, 0.0)
    a[nT] = -A / 2
    m = metrics_of(process(_pulse(t, a, v0=v0), cfc=None))
    t1 = math.sqrt(0.13 / A)
    t2 = t1 + 0.47 / (A * t1)
    assert t2 < T
    # linear interpolation between samples: O(h^2) in t1, t2
    assert m.olc_t1_s == pytest.approx(t1, rel=1e-5)
    assert m.olc_t2_s == pytest.approx(t2, rel=1e-5)
    assert m.olc_g == pytest.approx(60.0 / 47.0 * A / G0, rel=1e-5)
    assert m.asi == pytest.approx(A / (12 * G0), rel=1e-9)
    assert m.max_crush_m == pytest.approx(v0 ** 2 / (2 * A), rel=1e-6)
    assert m.esw_m_s2 == pytest.approx(A, rel=1e-6)          # the ESW of a square wave is the square wave
    assert m.restitution == 0.0 and m.rebound_velocity_m_s == 0.0


def test_metrics_from_result_of_a_kelvin_rod_model():
    """A one-rod model with alpha = 1, tau_f = 0 is a Kelvin body: f = eps (x + tau_x x') (eq. 8)."""
    kv = KELVINS[0]
    u = fc.SIUnits(mass=kv.m, v0=kv.v0)
    c = 2 * kv.zeta * math.sqrt(kv.k * kv.m)
    rod = fc.Rod(name="kv", alpha=1.0, tau_x=u.tau_to_dimensionless(c / kv.k, 1.0), tau_f=0.0,
                 eps=u.stiffness_to_eps(kv.k), gap=0.0)
    model = fc.Model(rods=(rod,), units=u, simulation=fc.Simulation(t_end=0.2 / u.time, dt=1e-5 / u.time))
    r = fc.simulate(model)
    assert r.script is fc.Script.SEPARATION
    m = metrics_from_result(r)
    # the gl scheme is first order for alpha = 1 (errors measured at h wn = 3e-4: 2e-5 .. 1e-4)
    assert m.max_crush_m == pytest.approx(kv.c_max, rel=1e-4)
    assert m.time_of_max_crush_s == pytest.approx(kv.t_max, abs=1e-5)
    assert m.restitution == pytest.approx(kv.e, abs=1e-4)
    assert m.delta_v_m_s == pytest.approx(kv.v0 * (1 + kv.e), rel=1e-4)
    assert m.energy_absorbed_j == pytest.approx(0.5 * kv.m * kv.v0 ** 2 * (1 - kv.e ** 2), rel=2e-4)
    assert m.olc_g == pytest.approx(kv.olc()[0] / G0, rel=3e-4)
    heavier = metrics_from_result(r, mass=2 * kv.m)
    assert heavier.effective_stiffness_n_m == pytest.approx(2 * m.effective_stiffness_n_m, rel=1e-12)


def test_metrics_from_result_needs_si_units():
    r = fc.simulate(fc.load_model("examples/paper-two-rod-fractional.toml"))
    with pytest.raises(fc.InputError, match="SI"):
        metrics_from_result(r)


# -- round trip of the paper's two-rod model ----------------------------------------------------------

@pytest.fixture(scope="module")
def two_rod_si():
    model = fc.load_model("examples/paper-two-rod-fractional-si.toml")
    assert model.units.v0 == pytest.approx(35 / 3.6)
    return fc.simulate(model)


def test_round_trip_iso_mme_and_csv_recover_crush_and_delta_v(two_rod_si, tmp_path):
    """Tolerances: unfiltered, 1e-5 relative (file precision, and the trapezoidal integration against the
    scheme's own central-difference update); CFC 180, 0.5 mm of crush and 0.005 m/s of delta-v (the filter
    rounds off the jump of the short rod's force at T1; measured: 4 um and 4e-5 m/s)."""
    r = two_rod_si
    u = r.units
    c_ref = r.max_crush[1] * u.length
    dv_ref = u.v0 - float(np.min(r.v)) * u.v0
    write_result_iso_mme(r, tmp_path / "mme", test_number="two-rod")
    write_result_csv(r, tmp_path / "pulse.csv")
    for path, fmt in ((tmp_path / "mme", "iso-mme"), (tmp_path / "pulse.csv", "csv")):
        pulse = read_pulse(path)
        assert pulse.fmt == fmt
        assert pulse.v0 == pytest.approx(u.v0, rel=1e-9) and pulse.mass == pytest.approx(u.mass)
        assert pulse.dt == pytest.approx(r.dt * u.time, rel=1e-9)
        exact = metrics_of(process(pulse, cfc=None))
        assert exact.max_crush_m == pytest.approx(c_ref, rel=1e-5)
        assert exact.delta_v_m_s == pytest.approx(dv_ref, rel=1e-5)
        m = metrics_of(process(pulse, cfc=180))
        assert m.max_crush_m == pytest.approx(c_ref, abs=5e-4)
        assert m.delta_v_m_s == pytest.approx(dv_ref, abs=5e-3)
        assert m.energy_absorbed_j is not None
    assert read_pulse(tmp_path / "mme" / "Channel" / "two-rod.001").channel == "10VEHCCG0000ACX0"


def test_metrics_from_result_agree_with_the_written_pulse(two_rod_si, tmp_path):
    m_direct = metrics_from_result(two_rod_si)
    write_result_csv(two_rod_si, tmp_path / "p.csv")
    m_file = metrics_of(process(read_pulse(tmp_path / "p.csv"), cfc=None))
    m_mem = metrics_of(process(pulse_from_result(two_rod_si), cfc=None))
    h = two_rod_si.dt * two_rod_si.units.time
    for key, value in m_direct.as_dict().items():
        if key == "time_of_max_crush_s":   # the top is flat: the argmax may move by a sample
            assert abs(m_file.time_of_max_crush_s - value) <= 1.5 * h
            continue
        if value is None:  # the same null for the same reason (here the ASI: the run stops 20.7 ms after
            # separation, short of the 50 ms the averages past it need)
            assert m_file.as_dict()[key] is None and m_file.unsupported[key] == m_direct.unsupported[key]
            continue
        assert m_file.as_dict()[key] == pytest.approx(value, rel=1e-4), key
        assert m_mem.as_dict()[key] == pytest.approx(m_file.as_dict()[key], rel=1e-8), key


def test_a_reversed_accelerometer_is_an_input_error():
    t = np.arange(0, 2000) / 10_000.0
    with pytest.raises(fc.InputError, match="forward positive"):
        metrics_of(process(_pulse(t, -KELVINS[0].a(t), v0=15.6), cfc=None))
