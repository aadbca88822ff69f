"""Metrics that survive real noise, and nulls where the record cannot support a metric (issue 10, item 1).

References that do not share our separation rule: the closed-form Kelvin impact (rebound velocity
-v(t_s) = e v0) under added ringing, and, on NHTSA 7504, the vehicle's largest rearward speed after the
maximum crush taken directly from the integrated velocity (the quantity the issue defines).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fraccrash.cli import main
from fraccrash.data import example_path, nhtsa_7504
from fraccrash.pulse import Pulse, metrics_of, process

CLASSES = [None, 1000, 600, 180, 60]


@pytest.fixture(scope="module")
def nhtsa():
    return nhtsa_7504()


@pytest.mark.parametrize("cfc", CLASSES)
def test_rebound_of_nhtsa_7504_is_the_largest_rearward_speed_at_every_class(nhtsa, cfc):
    """The issue's figures: the vehicle reaches 1.08 m/s rearward (e = 0.069, dv = 16.69 m/s); the old
    first-a >= 0 rule gave 0.026 m/s unfiltered and e = 0.010 at CFC 600."""
    pp = process(nhtsa, cfc=cfc)
    m = metrics_of(pp)
    s = pp.after_contact()
    v, c = pp.v[s], pp.crush[s]
    direct = -float(np.min(v[int(np.argmax(c)):]))
    assert m.separated
    assert m.rebound_velocity_m_s == pytest.approx(direct, abs=1e-12)
    assert 1.03 <= m.rebound_velocity_m_s <= 1.09
    assert m.restitution == pytest.approx(0.069, abs=0.003)
    assert m.delta_v_m_s == pytest.approx(nhtsa.v0 + m.rebound_velocity_m_s, abs=1e-12)
    assert 0.074 <= m.separation_time_s <= 0.079
    assert m.unsupported == {}


def test_separation_is_found_the_same_at_every_class(nhtsa):
    ts = [metrics_of(process(nhtsa, cfc=c)).separation_detect_time_s for c in CLASSES]
    assert max(ts) - min(ts) <= 1e-12   # one detector (CFC 60 of the raw channel) whatever the class


def _kelvin(t, m=1200.0, k=9e5, zeta=0.3, v0=15.0):
    wn = math.sqrt(k / m)
    wd = wn * math.sqrt(1 - zeta ** 2)
    s = zeta * wn
    psi = math.acos(zeta)
    t_sep = 2 * psi / wd
    tau = np.clip(t, 0, t_sep)
    a = v0 / wd * np.exp(-s * tau) * ((s ** 2 - wd ** 2) * np.sin(wd * tau) - 2 * s * wd * np.cos(wd * tau))
    e = math.exp(-2 * zeta * psi / math.sqrt(1 - zeta ** 2))
    return np.where((t < 0) | (t >= t_sep), 0.0, a), e, t_sep


@pytest.mark.parametrize("seed", range(4))
def test_rebound_of_a_ringing_kelvin_pulse_at_every_class(seed):
    """A Kelvin impact plus ringing around the separation (frequency 500-1500 Hz, amplitude 100-300 m/s^2,
    the size seen on real tests): v_r within the ringing's velocity amplitude A / (2 pi f) of e v0."""
    rng = np.random.default_rng(100 + seed)
    fs = 10_000.0
    t = np.arange(-200, 2500) / fs
    a, e, t_sep = _kelvin(t)
    f, amp = rng.uniform(500, 1500), rng.uniform(100, 300)
    ring = amp * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi)) * np.exp(-((t - t_sep) / 0.02) ** 2)
    pulse = Pulse(t=t, values=a + ring, quantity="acceleration", dt=1 / fs, unit="m/s^2", fmt="test",
                  path="<ringing kelvin>", v0=15.0, mass=1200.0)
    for cfc in CLASSES:
        m = metrics_of(process(pulse, cfc=cfc))
        assert m.separated, cfc
        assert m.rebound_velocity_m_s == pytest.approx(e * 15.0, abs=1.2 * amp / (2 * np.pi * f) + 0.01), cfc


def _pulse(t, a, v0=15.6, mass=1330.0):
    return Pulse(t=t, values=a, quantity="acceleration", dt=float(t[1] - t[0]), unit="m/s^2", fmt="test",
                 path="<test>", v0=v0, mass=mass)


def test_record_cut_10_ms_after_contact_supports_no_crush_metric(nhtsa):
    keep = nhtsa.t <= 0.010 + 1e-9
    p = _pulse(nhtsa.t[keep], nhtsa.values[keep], nhtsa.v0, nhtsa.mass)
    m = metrics_of(process(p, cfc=180))
    for key in ("max_crush_m", "time_of_max_crush_s", "rebound_velocity_m_s", "restitution", "delta_v_m_s",
                "esw_m_s", "effective_stiffness_n_m", "energy_absorbed_j", "olc_g", "asi"):
        assert m.as_dict()[key] is None, key
        assert key in m.unsupported
    assert "still moving forward" in m.unsupported["max_crush_m"]
    assert m.esw_m_s2 is None and not m.separated


def test_all_zero_pulse_has_no_crush():
    t = np.arange(-100, 3000) / 10_000.0
    m = metrics_of(process(_pulse(t, np.zeros_like(t)), cfc=180))
    assert m.max_crush_m is None and "zero throughout" in m.unsupported["max_crush_m"]
    assert m.olc_g is None   # the occupant never moves relative to the car


def test_record_ending_before_separation_keeps_the_crush_but_no_rebound(nhtsa):
    keep = nhtsa.t <= 0.068
    p = _pulse(nhtsa.t[keep], nhtsa.values[keep], nhtsa.v0, nhtsa.mass)
    m = metrics_of(process(p, cfc=180))
    full = metrics_of(process(nhtsa, cfc=180))
    assert m.max_crush_m == pytest.approx(full.max_crush_m, rel=1e-3)
    assert m.rebound_velocity_m_s is None and m.delta_v_m_s is None and m.energy_absorbed_j is None
    assert "before separation" in m.unsupported["rebound_velocity_m_s"]
    assert m.olc_g is None and "235 mm" in m.unsupported["olc_g"]   # t2 = 78.5 ms lies after the cut


def test_cli_reports_null_metrics_with_reasons(tmp_path, capsys, nhtsa):
    keep = nhtsa.t <= 0.010 + 1e-9
    f = tmp_path / "cut.csv"
    f.write_text("t_s,accel_mps2\n" + "".join(f"{t:.6f},{a:.6f}\n" for t, a in zip(nhtsa.t[keep],
                                                                                 nhtsa.values[keep])))
    out = tmp_path / "out"
    code = main(["pulse", str(f), "--out", str(out), "--time-column", "t_s", "--time-unit", "s",
                 "--value-column", "accel_mps2", "--unit", "m/s^2", "--v0", "15.611", "--mass", "1330"])
    err = capsys.readouterr().err
    assert code == 0
    assert "warning: max_crush_m is null: the vehicle is still moving forward" in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["max_crush_m"] is None and metrics["energy_absorbed_j"] is None
    info = json.loads((out / "processing.json").read_text())
    assert set(info["null_metrics"]) >= {"max_crush_m", "rebound_velocity_m_s", "olc_g"}
    assert (out / "pulse.png").exists() and (out / "force_crush.png").exists()


def test_shipped_example_is_the_delivered_file():
    assert example_path().read_text().splitlines()[0] == "t_s,accel_mps2"
    assert len(example_path().read_text().splitlines()) == 3201


def test_simulated_capture_ends_the_impact_without_rebound():
    """A run that stops at its capture event: the impact is over there, so the rebound metrics exist (no
    rebound, e = 0 to the scheme's accuracy), not null; and delta-v is v0."""
    import fraccrash as fc
    from fraccrash.pulse import metrics_from_result

    model = fc.load_model("examples/paper-two-rod-fractional-si.toml").with_values({"friction.mu": 8.0})
    r = fc.simulate(model)
    assert r.script is fc.Script.CAPTURE_APPROACH
    m = metrics_from_result(r)
    assert m.separated and m.restitution == pytest.approx(0.0, abs=1e-5)
    assert m.delta_v_m_s == pytest.approx(model.units.v0, rel=1e-5)
    assert "rebound_velocity_m_s" not in m.unsupported


@pytest.mark.parametrize("cfc", [None, 180])
def test_a_truncated_record_never_invents_a_metric(nhtsa, cfc):
    """Cut NHTSA 7504 at random instants: every metric the cut record still reports equals the full
    record's (to the filter's end effects), every other one is null with a reason."""
    full = metrics_of(process(nhtsa, cfc=cfc)).as_dict()
    tol = {"max_crush_m": 2e-3, "time_of_max_crush_s": 2e-3, "rebound_velocity_m_s": 0.02, "restitution": 0.02,
           "delta_v_m_s": 2e-3, "esw_m_s": 2e-3, "effective_stiffness_n_m": 4e-3, "energy_absorbed_j": 4e-3,
           "olc_g": 2e-3, "asi": 2e-3}
    rng = np.random.default_rng(7 if cfc is None else 8)
    for t_cut in np.sort(rng.uniform(0.005, 0.2, 14)):
        keep = nhtsa.t <= t_cut
        m = metrics_of(process(_pulse(nhtsa.t[keep], nhtsa.values[keep], nhtsa.v0, nhtsa.mass), cfc=cfc))
        for key, value in m.as_dict().items():
            if value is None:
                assert m.unsupported.get(key), (t_cut, key)
            else:
                assert value == pytest.approx(full[key], rel=tol[key]), (t_cut, key)


@pytest.mark.parametrize("t_end", [0.25, 0.4])
@pytest.mark.parametrize("cfc", [None, 180])
def test_simulated_capture_after_rebound_reports_the_rebound(t_end, cfc):
    """Tester's D2: a run that friction captures during the rebound took its last sample (v ~ 0) as the
    separation: v_r 1.2e-8 m/s, delta-v 9.7222 m/s. The reference is the trajectory itself: the most
    negative velocity (finite differences of x by numpy) after the maximum crush, 0.2436 m/s."""
    import fraccrash as fc
    from fraccrash.pulse import metrics_from_result

    model = fc.load_model("examples/paper-two-rod-fractional-si.toml")
    r = fc.simulate(model, t_end=t_end / model.units.time)
    assert r.script is fc.Script.CAPTURE_REBOUND_PARTIAL
    u = model.units
    v = np.gradient(np.asarray(r.x), np.asarray(r.t)) * u.velocity
    v_r = -float(np.min(v[int(np.argmax(r.x)):]))
    assert v_r == pytest.approx(0.2436, abs=1e-4)
    m = metrics_from_result(r, cfc=cfc)
    tol = 1e-9 if cfc is None else 2e-5  # CFC 180 rounds the pulse off a little
    assert m.rebound_velocity_m_s == pytest.approx(v_r, abs=tol)
    assert m.delta_v_m_s == pytest.approx(u.v0 + v_r, abs=tol)
    assert m.restitution == pytest.approx(v_r / u.v0, abs=tol)
