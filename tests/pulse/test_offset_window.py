"""The zero-offset window must not hold part of the impact (tester's D1).

A first contact given too late (``t0``), or a file whose own t = 0 lies after real contact, put crash
samples into the 10 ms window whose mean is subtracted as the sensor offset: on NHTSA 7504 with
``t0`` = 5 ms the offset was -5.3 g and the OLC 26.3 g instead of 35.4 g. Such windows are refused; real
pre-trigger data (flat, a few g of honest DC offset, resampled, noisy) are accepted. References: the
window's mean by numpy and crashmetrics' OLC of the data so corrected, never our own output.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("crashmetrics")
from crashmetrics import pulse as cm_pulse  # noqa: E402
from crashmetrics import signals as cm_signals  # noqa: E402
from scipy.signal import resample_poly  # noqa: E402

from fraccrash.cli import main  # noqa: E402
from fraccrash.data import example_path, nhtsa_7504  # noqa: E402
from fraccrash.errors import InputError  # noqa: E402
from fraccrash.pulse import G0, metrics_of, process  # noqa: E402

CM_G = 9.81  # crashmetrics' OLC gravity


@pytest.fixture(scope="module")
def nhtsa():
    return nhtsa_7504()


def contact_time(p) -> float:
    """The first sample of test 7504 beyond 1 g (its pre-trigger noise is ~0.1 g): real first contact."""
    return float(p.t[np.flatnonzero(np.abs(p.values) > G0)[0]])


def reference_olc(p, t0: float = 0.0, extra_offset: float = 0.0) -> float:
    """crashmetrics' OLC (in our g) after subtracting the mean of the 10 ms before ``t0`` (numpy)."""
    i0 = int(np.rint((t0 - p.t[0]) / p.dt))
    m = int(round(0.010 / p.dt))
    x = p.values - extra_offset - np.mean(p.values[i0 - m:i0] - extra_offset)
    a = cm_signals.cfc_filter(p.t, x, 180)
    return cm_pulse.olc(p.t[i0:] - p.t[i0], a[i0:], p.v0, gravity=CM_G).value * CM_G / G0


def test_the_real_record_passes_untouched(nhtsa):
    pp = process(nhtsa)
    m = int(round(0.010 / nhtsa.dt))
    i0 = int(np.rint(-nhtsa.t[0] / nhtsa.dt))
    assert pp.offset == pytest.approx(np.mean(nhtsa.values[i0 - m:i0]), rel=1e-12)
    assert metrics_of(pp).olc_g == pytest.approx(reference_olc(nhtsa), rel=5e-4)
    assert metrics_of(pp).olc_g == pytest.approx(35.4, abs=0.05)


def test_a_flat_dc_offset_of_3_g_is_accepted_and_removed(nhtsa):
    shifted = dataclasses.replace(nhtsa, values=nhtsa.values + 3 * G0)
    pp = process(shifted)
    i0 = int(np.rint(-nhtsa.t[0] / nhtsa.dt))
    assert pp.offset == pytest.approx(3 * G0 + np.mean(nhtsa.values[i0 - 100:i0]), rel=1e-12)
    assert metrics_of(pp).olc_g == pytest.approx(reference_olc(nhtsa), rel=5e-4)


@pytest.mark.parametrize("up, down", [(2, 1), (1, 2), (1, 5)])
def test_the_record_resampled_is_accepted(nhtsa, up, down):
    x = resample_poly(nhtsa.values, up, down)
    dt = nhtsa.dt * down / up
    p = dataclasses.replace(nhtsa, values=x, t=nhtsa.t[0] + dt * np.arange(x.size), dt=dt)
    assert metrics_of(process(p)).olc_g == pytest.approx(reference_olc(p), rel=2e-3)


def test_noisy_low_severity_pre_trigger_data_are_accepted():
    """A 5 g, 100 ms haversine with 1 g white noise throughout: the block means scatter by ~20 % of the
    peak, which the noise explains (a flat offset is not refused for being noisy)."""
    from fraccrash.pulse import Pulse

    rng = np.random.default_rng(1)
    t = np.round(np.arange(-0.02, 0.3, 1e-4), 10)
    a = np.where((t > 0) & (t < 0.1), -5 * G0 * np.sin(np.pi * t / 0.1), 0.0)
    for _ in range(5):
        x = a + rng.normal(0.0, G0, t.size)
        p = Pulse(t=t, values=x, quantity="acceleration", dt=1e-4, unit="m/s^2", fmt="csv", path="noisy", v0=5.0)
        assert process(p).offset == pytest.approx(np.mean(x[100:200]), rel=1e-12)


@pytest.mark.parametrize("into_ms", [1, 2, 3, 5])
def test_t0_inside_the_impact_is_refused(nhtsa, into_ms):
    """Before the fix t0 = contact + 1 ... 3 ms (OLC 32.1, 27.0, 26.6 g) passed silently."""
    t0 = contact_time(nhtsa) + 1e-3 * into_ms
    with pytest.raises(InputError) as err:
        process(nhtsa, t0=t0)
    assert err.value.field == "t0"
    assert "holds part of the impact" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("late_ms", [1, 5])
def test_a_file_whose_t0_is_after_contact_is_refused_naming_its_time_field(nhtsa, late_ms):
    t_zero = contact_time(nhtsa) + 1e-3 * late_ms
    p = dataclasses.replace(nhtsa, t=nhtsa.t - t_zero)
    with pytest.raises(InputError) as err:
        process(p)
    assert err.value.field == "time column t_s"
    assert "t = 0 is not first contact" in str(err.value)
    # the right t0 then takes the impact back
    assert metrics_of(process(p, t0=-t_zero)).olc_g == pytest.approx(reference_olc(nhtsa), rel=5e-4)


def test_cli_refuses_t0_inside_the_impact(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["pulse", str(example_path("nhtsa-7504")), "--out", str(out), "--time-column", "t_s",
                 "--time-unit", "s", "--value-column", "accel_mps2", "--unit", "m/s^2", "--v0", "15.611",
                 "--t0", "0.005"])
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("fraccrash: compiling")]
    assert code == 2 and len(lines) == 1 and "t0" in lines[0] and "Traceback" not in err
    assert not out.exists()
