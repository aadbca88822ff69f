"""Reading crash-test files (CSV, ISO-MME, NHTSA X-Y) and the ``fraccrash pulse`` command (issue 5).

Files are written by hand here, in the layouts the formats define, so the readers are not tested
against the package's own writers only.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fraccrash.cli import main
from fraccrash.errors import InputError
from fraccrash.pulse import metrics_of, process, read_pulse

G0 = 9.80665
FS = 10_000.0


def _half_sine(t, peak=300.0, dur=0.08):
    """a = -peak sin(pi t / dur) on [0, dur]: delta-v = 2 peak dur / pi, no jump at contact."""
    return np.where((t >= 0) & (t <= dur), -peak * np.sin(np.pi * np.clip(t, 0, dur) / dur), 0.0)


def _csv(path, header, rows, comments=()):
    lines = [f"# {c}" for c in comments] + [",".join(header)] + [",".join(f"{x:.12g}" for x in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


# -- CSV -----------------------------------------------------------------------------------------------

def test_csv_time_ms_accel_g_with_metadata(tmp_path):
    t = np.arange(-100, 1500) / FS
    a = _half_sine(t)
    f = _csv(tmp_path / "p.csv", ["time_ms", "accel_g", "note"], [(ti * 1e3, ai / G0, 1) for ti, ai in zip(t, a)],
             comments=["v0_m_s: 14.5", "mass_kg = 1250"])
    p = read_pulse(f)
    assert (p.fmt, p.quantity, p.v0, p.mass) == ("csv", "acceleration", 14.5, 1250.0)
    np.testing.assert_allclose(p.t, t, atol=1e-12)
    np.testing.assert_allclose(p.values, a, rtol=1e-10, atol=1e-9)
    m = metrics_of(process(p, cfc=None))
    assert m.delta_v_m_s == pytest.approx(2 * 300.0 * 0.08 / math.pi, rel=1e-5)


def test_csv_velocity_and_displacement_channels(tmp_path):
    t = np.arange(0, 2000) / FS
    dur, peak, v0 = 0.08, 300.0, 15.0
    tau = np.clip(t, 0, dur)
    v = v0 - peak * dur / math.pi * (1 - np.cos(math.pi * tau / dur))
    x = v0 * tau - peak * dur / math.pi * (tau - dur / math.pi * np.sin(math.pi * tau / dur)) + v[-1] * (t - tau)
    fv = _csv(tmp_path / "v.csv", ["time_s", "velocity_m_s"], zip(t, v))
    fx = _csv(tmp_path / "x.csv", ["time_s", "displacement_m"], zip(t, x))
    dv = 2 * peak * dur / math.pi
    for f, tol in ((fv, 1e-6), (fx, 1e-4)):
        p = process(read_pulse(f), cfc=None)
        assert p.v0_source == "channel" and p.v0 == pytest.approx(v0, rel=tol)
        assert metrics_of(p).delta_v_m_s == pytest.approx(dv, rel=tol)


def test_csv_prefers_acceleration_and_ignores_other_columns(tmp_path):
    t = np.arange(0, 50) / FS
    f = _csv(tmp_path / "p.csv", ["velocity_m_s", "time_s", "accel_m_s2", "x"], [(9, ti, -1.0, 0) for ti in t])
    p = read_pulse(f)
    assert p.quantity == "acceleration" and p.channel == "accel_m_s2"


@pytest.mark.parametrize("header,rows,message", [
    (["time_s", "accel_ft_s2"], [(0, 1), (1e-4, 1), (2e-4, 1)], "unknown unit"),
    (["time_s", "force_n"], [(0, 1), (1e-4, 1), (2e-4, 1)], "no value column"),
    (["time_s", "time_ms", "accel_g"], [(0, 0, 1), (1e-4, 0.1, 1), (2e-4, 0.2, 1)], "exactly one time column"),
    (["time_s", "accel_g", "accel_m_s2"], [(0, 1, 1), (1e-4, 1, 1), (2e-4, 1, 1)], "two acceleration columns"),
    (["time_s", "accel_g"], [(0, 1), (2e-4, 1), (1e-4, 1), (3e-4, 1)], "not increasing"),
    (["time_s", "accel_g"], [(0, 1), (1e-4, 1), (2e-4, 1), (4e-4, 1), (5e-4, 1)], "non-uniform"),
])
def test_csv_errors(tmp_path, header, rows, message):
    f = _csv(tmp_path / "bad.csv", header, rows)
    with pytest.raises(InputError, match=message) as exc:
        read_pulse(f)
    assert "\n" not in str(exc.value) and str(f) in str(exc.value)


def test_csv_non_numeric_and_ragged_rows(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("time_s,accel_g\n0,1\n0.0001,abc\n")
    with pytest.raises(InputError, match="line 3.*not a number"):
        read_pulse(f)
    f.write_text("time_s,accel_g\n0,1\n0.0001\n")
    with pytest.raises(InputError, match="fields"):
        read_pulse(f)


# -- ISO-MME -------------------------------------------------------------------------------------------

def _iso(folder, channels, *, velocity="15.0", mass="1100", stem="T1"):
    """An ISO-MME test by hand: channels = [(code, unit, t_first, values, extra header lines)]."""
    (folder / "Channel").mkdir(parents=True)
    (folder / f"{stem}.mme").write_text(
        "Data format                 :ISO-MME\nVersion                     :1.6\n"
        f"Test number                 :{stem}\nNumber of test objects      :1\n"
        f"Velocity test object 1      :{velocity}\nMass test object 1          :{mass}\n")
    chn = ["Instrumentation standard    :SAE J211", f"Number of channels          :{len(channels)}"]
    for i, (code, unit, t_first, values, extra) in enumerate(channels, start=1):
        chn.append(f"Name of channel {i:03d}         :{code} / channel {i}")
        head = [f"Channel code                :{code}", f"Unit                        :{unit}",
                f"Sampling interval           :{1 / FS}", f"Time of first sample        :{t_first}",
                f"Number of samples           :{len(values)}", *extra]
        (folder / "Channel" / f"{stem}.{i:03d}").write_text(
            "\n".join(head) + "\n" + "\n".join(f"{v:.7E}" for v in values) + "\n", encoding="iso-8859-1")
    (folder / "Channel" / f"{stem}.chn").write_text("\n".join(chn) + "\n")
    return folder


def _pulse_values(t_first=-0.02, n=1500, scale=1.0):
    t = t_first + np.arange(n) / FS
    return _half_sine(t) * scale


def test_iso_mme_picks_the_vehicle_cg_unfiltered_x_acceleration(tmp_path):
    vals = _pulse_values()
    folder = _iso(tmp_path / "test", [
        ("11HEAD0000H3ACXA", "g", -0.02, vals / G0 * 3, []),
        ("10BPILLE0000ACX0", "m/s**2", -0.02, vals * 2, []),
        ("10VEHCCG0000ACXA", "g", -0.02, vals / G0 * 5, []),
        ("10VEHCCG0000ACX0", "g", -0.02, vals / G0, []),
        ("10VEHCCG0000ACY0", "g", -0.02, vals / G0 * 7, []),
    ], velocity="54 km/h")
    p = read_pulse(folder)
    assert p.channel == "10VEHCCG0000ACX0"
    assert p.v0 == pytest.approx(15.0) and p.mass == 1100.0
    np.testing.assert_allclose(p.values, vals, rtol=1e-6, atol=1e-6)
    assert p.t[0] == pytest.approx(-0.02)
    assert read_pulse(folder / "T1.mme").channel == "10VEHCCG0000ACX0"
    assert read_pulse(folder, channel="10vehccg0000acxa").channel == "10VEHCCG0000ACXA"
    assert read_pulse(folder, channel="11HEAD??????ACX?").channel == "11HEAD0000H3ACXA"
    assert read_pulse(folder / "Channel" / "T1.003").channel == "10VEHCCG0000ACXA"
    with pytest.raises(InputError, match="5 channels match|channels match"):
        read_pulse(folder, channel="1???????????????")
    with pytest.raises(InputError, match="no channel matches"):
        read_pulse(folder, channel="10VEHCCG0000ACZ0")


def test_iso_mme_ambiguous_and_missing_vehicle_channel(tmp_path):
    vals = _pulse_values()
    two = _iso(tmp_path / "two", [("10VEHCCG0000ACXA", "g", -0.02, vals, []),
                                  ("10VEHCCG0000ACXC", "g", -0.02, vals, [])])
    with pytest.raises(InputError,
                       match="several vehicle structure longitudinal acceleration channels at the CG.*`channel`"):
        read_pulse(two)
    none = _iso(tmp_path / "none", [("11HEAD0000H3ACXA", "g", -0.02, vals, [])])
    with pytest.raises(InputError, match="no vehicle structure longitudinal acceleration channel.*`channel`"):
        read_pulse(none)


def test_iso_mme_offset_interval_and_time_zero(tmp_path):
    vals = _pulse_values(t_first=-0.05, n=2000) + 0.3 * G0
    vals[:100] += 5.0  # a disturbance outside the channel's offset interval
    folder = _iso(tmp_path / "t", [("10VEHCCG0000ACX0", "m/(s*s)", -0.05, vals,
                                    ["Start offset interval       :-2.000000E-2",
                                     "End offset interval         :0.000000E+0"])])
    p = process(read_pulse(folder), cfc=None)
    assert p.offset == pytest.approx(0.3 * G0, rel=1e-6)
    assert p.offset_samples == 200
    assert p.t[p.i0] == 0.0
    assert metrics_of(p).delta_v_m_s == pytest.approx(2 * 300.0 * 0.08 / math.pi, rel=1e-5)


@pytest.mark.parametrize("unit,extra,message", [
    ("furlong/fortnight^2", [], "unknown unit"),
    ("g", ["Number of samples           :7"], "declares"),
])
def test_iso_mme_bad_channel_headers(tmp_path, unit, extra, message):
    folder = tmp_path / "t"
    _iso(folder, [("10VEHCCG0000ACX0", unit, 0.0, _pulse_values(0.0, 100), [])])
    if extra:
        f = folder / "Channel" / "T1.001"
        f.write_text(f.read_text().replace("Number of samples           :100", extra[0]))
    with pytest.raises(InputError, match=message):
        read_pulse(folder)


def test_iso_mme_without_channel_folder_or_mme(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.mme").write_text("Data format :ISO-MME\n")
    with pytest.raises(InputError, match="Channel"):
        read_pulse(tmp_path / "a")
    (tmp_path / "b").mkdir()
    with pytest.raises(InputError, match=r"no ISO-MME \.mme"):
        read_pulse(tmp_path / "b")


# -- NHTSA X-Y -----------------------------------------------------------------------------------------

def _xy(path, t, y):
    path.write_text("".join(f"{ti:.6f}\t{yi:.8g}\n" for ti, yi in zip(t, y)))
    return path


def test_nhtsa_xy_with_unit_argument_and_from_ev5_header(tmp_path):
    t = np.arange(-200, 1500) / FS
    a = _half_sine(t)
    f = _xy(tmp_path / "v01234.007", t, a / G0)
    with pytest.raises(InputError, match="`unit`"):
        read_pulse(f)
    p = read_pulse(f, unit="g")
    assert p.fmt == "nhtsa-xy" and p.quantity == "acceleration"
    np.testing.assert_allclose(p.values, a, rtol=1e-7, atol=1e-6)
    (tmp_path / "v01234.EV5").write_text(
        "--- TEST ---\n 1234 | 5 |\n--- INSTRUMENTATION ---\n"
        " 1 | 6 | AC | CG | VECG | XG | SEC | M/S**2 |\n 1 | 7 | AC | CG | VECG | XG | SEC | G'S |\n--- END ---\n")
    assert read_pulse(f).unit == "G'S"
    m = metrics_of(process(read_pulse(f), v0=15.0, cfc=None))
    assert m.delta_v_m_s == pytest.approx(2 * 300.0 * 0.08 / math.pi, rel=1e-5)


def test_nhtsa_xy_malformed(tmp_path):
    f = tmp_path / "v1.001"
    f.write_text("0.0\t1.0\n0.0001\t2.0\t3.0\n")
    with pytest.raises(InputError, match="line 2"):
        read_pulse(f, unit="g")
    _xy(f, np.arange(5) / FS, np.zeros(5))
    with pytest.raises(InputError, match="unknown unit"):
        read_pulse(f, unit="furlong")


# -- the command ---------------------------------------------------------------------------------------

def test_pulse_command_writes_metrics_and_figures(tmp_path):
    t = np.arange(-200, 2500) / FS
    f = _csv(tmp_path / "p.csv", ["time_s", "accel_m_s2"], zip(t, _half_sine(t)), comments=["v0_m_s: 14"])
    out = tmp_path / "out"
    assert main(["pulse", str(f), "--out", str(out), "--mass", "1500"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["force_crush.png", "metrics.json", "processing.json",
                                                    "pulse.png"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics) == ["delta_v_m_s", "max_crush_m", "time_of_max_crush_s", "rebound_velocity_m_s",
                             "restitution", "esw_m_s", "effective_stiffness_n_m", "energy_absorbed_j", "olc_g", "asi"]
    dv = 2 * 300.0 * 0.08 / math.pi
    assert metrics["delta_v_m_s"] == pytest.approx(dv, rel=1e-3)
    assert metrics["energy_absorbed_j"] == pytest.approx(0.5 * 1500 * (14 ** 2 - (14 - dv) ** 2), rel=2e-3)
    info = json.loads((out / "processing.json").read_text())
    assert info["cfc"] == 180 and info["v0_source"] == "file" and info["mass_source"] == "argument"
    out2 = tmp_path / "out2"
    assert main(["pulse", str(f), "--out", str(out2), "--cfc", "none", "--v0", "14"]) == 0
    m2 = json.loads((out2 / "metrics.json").read_text())
    assert "effective_stiffness_n_m" not in m2 and "energy_absorbed_j" not in m2


@pytest.mark.parametrize("content,args,message", [
    ("time_s,accel_g\n0,1\n0.0001,x\n0.0002,1\n", [], "not a number"),
    ("time_s,accel_furlong\n0,1\n0.0001,1\n0.0002,1\n", [], "unknown unit"),
    ("time_s,accel_g\n0,1\n0.0001,1\n0.00005,1\n", [], "not increasing"),
    ("time_s,accel_g\n0,1\n0.0001,1\n0.0003,1\n0.0004,1\n", [], "non-uniform"),
    ("time_s,accel_g\n0,1\n0.0001,1\n0.0002,1\n", [], "--v0"),
    ("time_s,accel_g\n0,1\n0.0001,1\n0.0002,1\n", ["--v0", "10", "--cfc", "90"], "--cfc"),
    ("time_s,accel_g\n0,1\n0.0001,1\n0.0002,1\n", ["--v0", "-3"], "--v0"),
    ("time_s,accel_g\n0,1\n0.0001,1\n0.0002,1\n", ["--v0", "10", "--channel", "10VEHCCG0000ACX0"], "--channel"),
])
def test_pulse_command_bad_input_exits_2_with_one_line_and_no_output(tmp_path, capsys, content, args, message):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    out = tmp_path / "out"
    assert main(["pulse", str(f), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("fraccrash: error:") and message in err
    assert not out.exists()


def test_pulse_command_missing_channel_exits_2(tmp_path, capsys):
    folder = _iso(tmp_path / "t", [("11HEAD0000H3ACXA", "g", -0.02, _pulse_values(), [])])
    out = tmp_path / "out"
    assert main(["pulse", str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no vehicle structure longitudinal acceleration channel" in err
    assert not out.exists()


def test_time_zero_rules(tmp_path):
    """File t = 0 is contact; a record starting later starts at contact; --t0 names the contact instant."""
    dv = 2 * 300.0 * 0.08 / math.pi
    t = np.arange(0, 2000) / FS
    shifted = _csv(tmp_path / "late.csv", ["time_s", "accel_m_s2"], zip(t + 0.5, _half_sine(t)))
    p = process(read_pulse(shifted), v0=15.0, cfc=None)
    assert p.t0_file == pytest.approx(0.5) and p.i0 == 0
    assert metrics_of(p).delta_v_m_s == pytest.approx(dv, rel=1e-5)
    early = _csv(tmp_path / "early.csv", ["time_s", "accel_m_s2"], zip(t, _half_sine(t - 0.03)))
    p = process(read_pulse(early), v0=15.0, cfc=None, t0=0.03)
    assert p.t[p.i0] == 0.0 and p.offset_samples == 100
    assert metrics_of(p).max_crush_m == pytest.approx(metrics_of(process(read_pulse(shifted), v0=15.0,
                                                                          cfc=None)).max_crush_m, rel=1e-9)
    with pytest.raises(InputError, match="^t0: "):
        process(read_pulse(early), v0=15.0, t0=5.0)


# -- a UTF-8 byte-order mark (Excel's 'CSV UTF-8', Notepad) ---------------------------------------------

BOM = b"\xef\xbb\xbf"


def _add_bom(path):
    path.write_bytes(BOM + path.read_bytes())
    return path


def test_csv_with_a_byte_order_mark(tmp_path):
    t = np.arange(-0.02, 0.15, 1 / FS)
    path = _add_bom(_csv(tmp_path / "p.csv", ["time_s", "accel_g"], zip(t, _half_sine(t) / G0)))
    p = read_pulse(path)
    np.testing.assert_allclose(p.values, _half_sine(t), atol=1e-9)
    # a named column that happens to be the first one
    path = _add_bom(_csv(tmp_path / "q.csv", ["t_s", "a"], zip(t, _half_sine(t))))
    assert read_pulse(path, time_column="t_s", time_unit="s", value_column="a", unit="m/s^2").t[0] == \
        pytest.approx(-0.02)


def test_xy_with_a_byte_order_mark(tmp_path):
    t = np.arange(-0.02, 0.15, 1 / FS)
    path = _add_bom(_xy(tmp_path / "v1.001", t, _half_sine(t) / G0))
    p = read_pulse(path, unit="g")
    assert p.fmt == "nhtsa-xy" and p.t[0] == pytest.approx(-0.02)
    np.testing.assert_allclose(p.values, _half_sine(t), atol=1e-6)


@pytest.mark.parametrize("alone", [True, False])
def test_iso_mme_channel_with_a_byte_order_mark_keeps_its_code_and_filter_class(tmp_path, alone):
    """The BOM stuck to 'Channel code': the code and its filter class C were lost, and a channel already
    at CFC 180 was filtered again; a .001 given alone was taken for an X-Y file."""
    folder = _iso(tmp_path / "test", [("10VEHCCG0000ACXC", "g", -0.02, _pulse_values() / G0, [])])
    data = _add_bom(folder / "Channel" / "T1.001")
    p = read_pulse(data if alone else folder)
    assert (p.fmt, p.channel, p.filter_class, p.filtered_cfc) == ("iso-mme", "10VEHCCG0000ACXC", "C", 180)
    pp = process(p)
    assert pp.cfc == 180 and not pp.cfc_applied


def test_fit_takes_a_t_x_table_with_a_byte_order_mark_for_a_table(tmp_path):
    from fraccrash.cli.fit import is_pulse_file

    path = tmp_path / "tx.csv"
    path.write_bytes(BOM + b"t,x\n0,0\n0.1,0.1\n")
    assert not is_pulse_file(str(path))


def test_a_record_starting_after_time_zero_is_warned_about(tmp_path, capsys):
    """Tester's D5: a record that starts 5 ms after the file's t = 0 (first contact) was re-zeroed at its
    first sample without a word."""
    t = np.arange(0.005, 0.2, 1 / FS)
    path = _csv(tmp_path / "late.csv", ["time_s", "accel_m_s2"], zip(t, _half_sine(t - 0.005)),
                comments=["v0_m_s: 15.28"])
    pp = process(read_pulse(path))
    assert pp.t0_file == pytest.approx(0.005) and len(pp.warnings) == 1
    assert "starts 5 ms after the file's time zero" in pp.warnings[0]
    assert process(read_pulse(path), t0=0.005).warnings == ()  # a given t0 is what the user says
    out = tmp_path / "out"
    assert main(["pulse", str(path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "fraccrash: warning: the record starts 5 ms after" in err
    info = json.loads((out / "processing.json").read_text())
    assert info["processing_warnings"] == list(pp.warnings)
    # an ordinary record (t = 0 inside it) has none
    t = np.arange(-0.02, 0.2, 1 / FS)
    ok = _csv(tmp_path / "ok.csv", ["time_s", "accel_m_s2"], zip(t, _half_sine(t)), comments=["v0_m_s: 15.28"])
    assert process(read_pulse(ok)).warnings == ()
