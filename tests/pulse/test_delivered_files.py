"""Files as laboratories deliver them (issue 10, item 2) and their bad-input paths (item 5).

The ISO-MME tests are written by hand here in the layout of ISO/TS 13499 (header lines ``key :value``,
then one value per line), the way NHTSA's and Euro NCAP's exports arrange them, including the Windows
path separators of their .zip archives.
"""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from fraccrash.cli import main
from fraccrash.data import example_path
from fraccrash.errors import InputError
from fraccrash.pulse import metrics_of, process, read_pulse

G0 = 9.80665
FS = 10_000.0
T = -0.02 + np.arange(1500) / FS
PULSE = np.where((T >= 0) & (T <= 0.08), -300.0 * np.sin(np.pi * np.clip(T, 0, 0.08) / 0.08), 0.0)


def _channel_text(code, values, unit="m/(s*s)", first=None, extra=()):
    head = ([first] if first else []) + [f"Channel code                :{code}", f"Unit                        :{unit}",
                                         f"Sampling interval           :{1 / FS}",
                                         "Time of first sample        :-0.02",
                                         f"Number of samples           :{len(values)}", *extra]
    return "\n".join(head) + "\n" + "\n".join(f"{v:.7E}" if isinstance(v, float) else str(v) for v in values) + "\n"


def _files(channels, stem="T1", velocity="14.0", mass="1250"):
    """{relative path: text} of an ISO-MME test; channels = [(code, values, header extras)]."""
    files = {f"{stem}.mme": ("Data format                 :ISO-MME\nVersion                     :1.6\n"
                             f"Number of test objects      :1\nVelocity test object 1      :{velocity}\n"
                             f"Mass test object 1          :{mass}\n")}
    chn = [f"Number of channels          :{len(channels)}"]
    for i, (code, values, extra) in enumerate(channels, start=1):
        chn.append(f"Name of channel {i:03d}         :{code} / channel {i}")
        files[f"Channel/{stem}.{i:03d}"] = _channel_text(code, values, extra=extra)
    files[f"Channel/{stem}.chn"] = "\n".join(chn) + "\n"
    return files


def _folder(path, files):
    for rel, text in files.items():
        (path / rel).parent.mkdir(parents=True, exist_ok=True)
        (path / rel).write_text(text, encoding="iso-8859-1")
    return path


def _zip(path, files, top="7504"):
    with zipfile.ZipFile(path, "w") as z:
        for rel, text in files.items():
            z.writestr(f"{top}\\" + rel.replace("/", "\\"), text.encode("iso-8859-1"))
    return path


STRUCTURE = "10FORARIRE00ACXP"


def test_iso_mme_zip_is_read_directly(tmp_path):
    files = _files([("11HEAD0000H3ACXA", list(PULSE / G0 * 4), []), (STRUCTURE, list(PULSE), [])])
    p = read_pulse(_zip(tmp_path / "v07504.zip", files))
    assert p.fmt == "iso-mme" and p.channel == STRUCTURE and p.v0 == 14.0 and p.mass == 1250.0
    np.testing.assert_allclose(p.values, PULSE, rtol=1e-6, atol=1e-6)
    folder = read_pulse(_folder(tmp_path / "folder", files))
    np.testing.assert_array_equal(folder.values, p.values)


def test_structure_channel_choice(tmp_path):
    dummy = [("11HEAD0000H3ACXA", list(PULSE), []), ("11CHST0000H3ACXC", list(PULSE), [])]
    one = read_pulse(_folder(tmp_path / "a", _files(dummy + [(STRUCTURE, list(PULSE), [])])))
    assert one.channel == STRUCTURE and one.filter_class == "P" and one.filtered_cfc is None
    two = _folder(tmp_path / "b", _files(dummy + [(STRUCTURE, list(PULSE), []),
                                                  ("10FORALERE00ACXP", list(PULSE), [])]))
    with pytest.raises(InputError, match="none at the CG: 10FORALERE00ACXP, 10FORARIRE00ACXP; choose one with "
                                         "`channel`"):
        read_pulse(two)
    assert read_pulse(two, channel="10FORALE????ACX?").channel == "10FORALERE00ACXP"
    cg = _folder(tmp_path / "c", _files([(STRUCTURE, list(PULSE), []), ("10VEHCCG0000ACXD", list(PULSE), []),
                                         ("10VEHCCG0000ACXP", list(PULSE), [])]))
    assert read_pulse(cg).channel == "10VEHCCG0000ACXP"   # the CG first, then data as measured (P like 0)
    with pytest.raises(InputError, match="no vehicle structure longitudinal acceleration channel"):
        read_pulse(_folder(tmp_path / "d", _files(dummy)))


def test_filtered_channel_is_never_filtered_again(tmp_path):
    """A class-C channel keeps its values (CFC 180 on top would cut the peak); another class is an error."""
    files = _files([("10VEHCCG0000ACXC", list(PULSE), [])])
    folder = _folder(tmp_path / "t", files)
    pulse = read_pulse(folder)
    assert (pulse.filter_class, pulse.filtered_cfc) == ("C", 180)
    p = process(pulse)
    assert p.cfc == 180 and not p.cfc_applied
    np.testing.assert_array_equal(p.a, p.raw)          # not filtered again: the peak is the delivered one
    assert process(pulse, cfc=180).cfc_applied is False
    for cfc, asked in ((60, "CFC 60"), (None, "unfiltered data")):
        with pytest.raises(InputError, match=f"already filtered at CFC 180 \\(filter class C\\).*{asked}"):
            process(pulse, cfc=cfc)
    out = tmp_path / "out"
    assert main(["pulse", str(folder), "--out", str(out)]) == 0
    info = json.loads((out / "processing.json").read_text())
    assert (info["cfc"], info["cfc_applied"], info["filter_class"]) == (180, False, "C")
    assert info["cfc_source"] == "the channel came filtered"


def test_stated_channel_frequency_class_must_agree_with_the_code(tmp_path):
    files = _files([("10VEHCCG0000ACXC", list(PULSE), ["Channel frequency class     :60"])])
    with pytest.raises(InputError, match="contradicts the filter class C"):
        read_pulse(_folder(tmp_path / "t", files))
    files = _files([("10VEHCCG0000ACX0", list(PULSE), ["Channel frequency class     :NOVALUE"])])
    assert read_pulse(_folder(tmp_path / "u", files)).filtered_cfc is None


def test_single_data_file_with_another_first_header_line(tmp_path):
    f = tmp_path / "Channel" / "T1.017"
    f.parent.mkdir()
    f.write_text(_channel_text(STRUCTURE, list(PULSE), first="Reference channel           :implicit"),
                 encoding="iso-8859-1")
    p = read_pulse(f)
    assert p.fmt == "iso-mme" and p.channel == STRUCTURE
    assert metrics_of(process(p, v0=14.0, cfc=None)).delta_v_m_s == pytest.approx(2 * 300 * 0.08 / np.pi, rel=1e-5)


def test_explicit_time_channel_is_used(tmp_path):
    t_ms = list(T * 1e3)
    files = _files([(STRUCTURE, list(PULSE), [])])
    files["Channel/T1.001"] = files["Channel/T1.001"].replace(
        "Channel code                :", "Reference channel           :explicit\n"
        "Reference channel name      :10TIME0000000TI00\nChannel code                :")
    files["Channel/T1.002"] = ("Channel code                :10TIME0000000TI00\nUnit                        :ms\n"
                               + "\n".join(f"{x:.6f}" for x in t_ms) + "\n")
    files["Channel/T1.chn"] = ("Number of channels          :2\nName of channel 001         :10FORARIRE00ACXP / x\n"
                               "Name of channel 002         :10TIME0000000TI00 / time\n")
    p = read_pulse(_folder(tmp_path / "t", files))
    np.testing.assert_allclose(p.t, T, atol=1e-9)
    files["Channel/T1.001"] = files["Channel/T1.001"].replace("10TIME0000000TI00\n", "10NOPE0000000TI00\n", 1)
    with pytest.raises(InputError, match="explicit time channel '10NOPE0000000TI00' is not in the test"):
        read_pulse(_folder(tmp_path / "u", files))


def test_dropouts_are_refused_with_their_place(tmp_path):
    values = list(PULSE)
    values[345] = "NaN"
    with pytest.raises(InputError, match=r"1 missing or non-finite samples \(dropouts; the first is sample 346"):
        read_pulse(_folder(tmp_path / "t", _files([(STRUCTURE, values, [])])))
    f = tmp_path / "p.csv"
    f.write_text("time_s,accel_m_s2\n0,1\n0.0001,\n0.0002,1\n0.0003,nan\n")
    with pytest.raises(InputError, match="2 missing or non-finite values .*line 3"):
        read_pulse(f)


def test_csv_with_any_header_through_the_flags():
    p = read_pulse(example_path(), time_column="t_s", time_unit="s", value_column="accel_mps2", unit="m/s^2")
    assert p.quantity == "acceleration" and p.t[0] == pytest.approx(-0.02) and p.dt == pytest.approx(1e-4)
    # a flag that contradicts the unit the column's name states is refused, not obeyed (tester's D6)
    with pytest.raises(InputError, match="time_unit: 'ms' contradicts the unit 's'"):
        read_pulse(example_path(), time_column="t_s", time_unit="ms", value_column="accel_mps2", unit="m/s^2")
    with pytest.raises(InputError, match="unit: 'g' contradicts the unit 'mps2'"):
        read_pulse(example_path(), time_column="t_s", time_unit="s", value_column="accel_mps2", unit="g")


def test_pulse_command_on_the_delivered_nhtsa_csv(tmp_path):
    out = tmp_path / "out"
    assert main(["pulse", str(example_path()), "--out", str(out), "--time-column", "t_s", "--time-unit", "s",
                 "--value-column", "accel_mps2", "--unit", "m/s^2", "--v0", "15.6111", "--mass", "1330",
                 "--cfc", "none"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["rebound_velocity_m_s"] == pytest.approx(1.077, abs=0.002)
    assert m["delta_v_m_s"] == pytest.approx(16.69, abs=0.01)


BAD = [
    # (what, files or path factory, args, message naming the flag/field)
    ("csv", ["--time-unit", "s"], "--time-unit: gives the unit of --time-column"),
    ("csv", ["--time-column", "time", "--time-unit", "s", "--value-column", "accel_mps2", "--unit", "m/s^2"],
     "--time-column: no column 'time' in the header (t_s, accel_mps2)"),
    ("csv", ["--time-column", "t_s", "--value-column", "accel_mps2", "--unit", "m/s^2"], "--time-unit: give the unit"),
    ("csv", ["--time-column", "t_s", "--time-unit", "s", "--value-column", "accel_mps2"], "--unit: give the unit"),
    ("csv", ["--time-column", "t_s", "--time-unit", "s", "--value-column", "a"], "--value-column: no column 'a'"),
    ("csv", ["--time-column", "t_s", "--time-unit", "s", "--value-column", "accel_mps2", "--unit", "psi"],
     "--unit: unknown unit 'psi'"),
    ("csv", ["--unit", "g"], "--unit: for a CSV file it gives the unit of --value-column"),
    ("csv", [], "accel_mps2: unknown unit in column name"),
    ("iso", ["--time-column", "t"], "--time-column: only for CSV files"),
    ("iso", ["--unit", "g"], "--unit: an ISO-MME channel states its unit"),
    ("iso-c", ["--cfc", "60"], "--cfc: ")
    , ("iso-c", ["--cfc", "none"], "is already filtered at CFC 180"),
    ("zip-bad", [], "not a readable .zip archive"),
    ("zip-ev5", [], "an NHTSA EV5 archive holds X-Y curve files"),
    ("iso-nan", [], "dropouts"),
]


@pytest.mark.parametrize("what,args,message", BAD)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, capsys, what, args, message):
    if what == "csv":
        path = example_path()
    elif what.startswith("iso"):
        code = "10VEHCCG0000ACXC" if what == "iso-c" else STRUCTURE
        values = list(PULSE)
        if what == "iso-nan":
            values[10] = "NaN"
        path = _folder(tmp_path / "t", _files([(code, values, [])]))
    elif what == "zip-bad":
        path = tmp_path / "bad.zip"
        path.write_bytes(b"PK\x03\x04 not really")
    else:
        path = tmp_path / "v07504.zip"
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("v07504.EV5", "--- TEST ---\n")
            z.writestr("v07504.094", "0.0\t1.0\n")
    for command in (["pulse", str(path), "--v0", "15"], ["fit", "--model", "examples/paper-one-rod.toml",
                                                         "--data", str(path), "--free", "rod.tau_x"]):
        out = tmp_path / "out"
        try:
            code = main([*command, "--out", str(out), *args])
        except SystemExit as exc:
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2, (command[0], err)
        assert err.count("\n") == 1 and message in err and "Traceback" not in err, (command[0], err)
        assert not out.exists()
