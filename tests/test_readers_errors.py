"""Every error path of the crash-test readers: one line naming the file, the field and the rule.

Files are written by hand in the layouts the formats define. Each case breaks one rule of a file that
is otherwise valid (the valid ones are read first, so a case cannot pass by failing for another reason).
"""

from __future__ import annotations

import numpy as np
import pytest

from fraccrash.cli import main
from fraccrash.errors import InputError
from fraccrash.pulse import read_pulse

FS = 10_000.0
N = 50
CODE = "10VEHCCG0000ACX0"


def _good_csv(tmp_path, comments=("v0_m_s: 15.0", "mass_kg: 1100")):
    f = tmp_path / "p.csv"
    f.write_text("".join(f"# {c}\n" for c in comments) + "time_s,accel_g\n"
                 + "".join(f"{k / FS:.6f},{-np.sin(k / N * np.pi):.6f}\n" for k in range(N)))
    return f


def _iso(folder, *, head=None, values=None, chn=None, mme=None, stem="T1"):
    """A one-channel ISO-MME test; head/values/chn/mme replace the parts a case breaks."""
    (folder / "Channel").mkdir(parents=True)
    good_mme = "Data format :ISO-MME\nVelocity test object 1 :15.0\nMass test object 1 :1100\n"
    (folder / f"{stem}.mme").write_text(mme if mme is not None else good_mme)
    values = list(-np.sin(np.arange(N) / N * np.pi)) if values is None else values
    head = head if head is not None else [f"Channel code :{CODE}", "Unit :g", f"Sampling interval :{1 / FS}",
                                          "Time of first sample :0.0", f"Number of samples :{len(values)}"]
    (folder / "Channel" / f"{stem}.001").write_text("\n".join(head) + "\n" + "\n".join(map(str, values)) + "\n",
                                                    encoding="iso-8859-1")
    (folder / "Channel" / f"{stem}.chn").write_text(
        chn if chn is not None else f"Number of channels :1\nName of channel 001 :{CODE} / vehicle x\n")
    return folder


def _xy(tmp_path, lines=None, name="curve.001"):
    f = tmp_path / name
    f.write_text("".join(lines) if lines is not None else
                 "".join(f"{k / FS:.6f}\t{-np.sin(k / N * np.pi):.6f}\n" for k in range(N)))
    return f


def _raises(path, match, named=True, **kw):
    with pytest.raises(InputError, match=match) as exc:
        read_pulse(path, **kw)
    msg = str(exc.value)
    assert "\n" not in msg and (str(path) in msg or not named), msg
    return exc.value


def test_the_valid_files_read(tmp_path):
    for p in (read_pulse(_good_csv(tmp_path)), read_pulse(_iso(tmp_path / "iso")),
              read_pulse(_xy(tmp_path), unit="g")):
        assert p.values.size == N and p.dt == pytest.approx(1 / FS)
    assert read_pulse(_good_csv(tmp_path)).v0 == 15.0 and read_pulse(tmp_path / "iso").mass == 1100.0


# -- dispatch -------------------------------------------------------------------------------------------

def test_missing_file_and_options_that_do_not_apply(tmp_path):
    _raises(tmp_path / "nope.csv", "file not found")
    csv = _good_csv(tmp_path)
    # a CSV's unit goes with the column it names, so --unit alone is refused
    assert _raises(csv, "gives the unit of `value_column`: name the column too", unit="g").field == "unit"
    assert _raises(csv, "only for ISO-MME", channel=CODE).field == "channel"
    iso = _iso(tmp_path / "iso")
    assert _raises(iso, "an ISO-MME channel states its unit", unit="g").field == "unit"


# -- CSV ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("text,field,message", [
    ("# only: comments\n\n", "", "no header row"),
    ("time_s,accel_g,accel_g\n0,1,1\n0.0001,1,1\n0.0002,1,1\n", "accel_g", "repeated column"),
    ("accel_g\n1\n1\n1\n", "time", "exactly one time column"),
    ("time_s,velocity_m_s,velocity_m_s2\n0,1,1\n0.0001,1,1\n0.0002,1,1\n", "velocity_m_s2", "unknown unit"),
    ("time_s,displacement_m,displacement_m\n0,1,1\n", "displacement_m", "repeated column"),
    ("time_s,accel_g\n0,1\n0.0001,inf\n0.0002,1\n", "accel_g",
     "1 missing or non-finite values .dropouts; the first on line 3.: they are not filled in"),
    ("time_s,accel_g\n0,1\nx,1\n0.0002,1\n", "line 3, time_s", "not a number"),
    ("time_s,accel_g\n0,1\n0.0001,1\n", "time", "at least 3 samples"),
    ("time_s,accel_g\n0,1\n0,1\n0.0001,1\n", "time", "not increasing at sample 2"),
])
def test_csv_rules(tmp_path, text, field, message):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    assert _raises(f, message).field == field


@pytest.mark.parametrize("comment,field,message", [
    ("v0_m_s: fast", "v0_m_s", "not a number"),
    ("v0_m_s: 15 g", "v0_m_s", "not a velocity unit"),
    ("v0_m_s: 15 furlongs", "v0_m_s", "unknown unit"),
    ("mass_kg: 1100 lb", "mass_kg", "unknown mass unit"),
    ("mass_kg: 1e999 kg", "mass_kg", "not a finite number"),
])
def test_csv_metadata_rules(tmp_path, comment, field, message):
    f = _good_csv(tmp_path, comments=(comment,))
    # an unknown unit in the metadata names the field but not the file (noted in the issue-15 report)
    assert _raises(f, message, named=message != "unknown unit").field == field


def test_csv_metadata_novalue_and_units(tmp_path):
    p = read_pulse(_good_csv(tmp_path, comments=("v0_m_s: 54 km/h", "mass_kg: NOVALUE")))
    assert p.v0 == pytest.approx(15.0) and p.mass is None


# -- ISO-MME --------------------------------------------------------------------------------------------

def _head(**replace):
    head = {"Channel code": CODE, "Unit": "g", "Sampling interval": str(1 / FS), "Time of first sample": "0.0",
            "Number of samples": str(N)}
    head.update(replace)
    return [f"{k} :{v}" for k, v in head.items() if v is not None]


@pytest.mark.parametrize("head,message", [
    (_head(**{"Sampling interval": None}), "missing 'sampling interval'"),
    (_head(**{"Time of first sample": "NOVALUE"}), "missing 'time of first sample'"),
    (_head(Unit=None), "missing 'unit'"),
    (_head(**{"Sampling interval": "0"}), "Sampling interval must be > 0"),
    (_head(**{"Sampling interval": "fast"}), "Sampling interval: 'fast' is not a number"),
    (_head(**{"Time of first sample": "early"}), "Time of first sample: 'early' is not a number"),
    (_head(**{"Number of samples": "lots"}), "Number of samples: 'lots' is not a number"),
    (_head(**{"Number of samples": "2", "Start offset interval": "a", "End offset interval": "b"}), "declares 2"),
    (_head(**{"Start offset interval": "-0.01", "End offset interval": "x"}), "End offset interval"),
    (_head(**{"Number of samples": f"{N}.5"}), "whole number"),       # was read as int(N.5) = N
    (_head() + ["Unit :m/s^2"], "'unit' given twice with different values"),   # the first one won
])
def test_iso_channel_header_rules(tmp_path, head, message):
    folder = _iso(tmp_path / "t", head=head)
    err = _raises(folder, message)
    assert err.field.startswith("T1.001")


def test_iso_data_rules(tmp_path):
    _raises(_iso(tmp_path / "a", values=["1.0", "oops", "2.0"]), r"T1.001 line \d+: 'oops' is not a number")
    err = _raises(_iso(tmp_path / "b", values=[1.0, 2.0]), "at least 3 samples are needed, got 2")
    assert err.field == "T1.001"


def test_iso_folder_rules(tmp_path):
    two = _iso(tmp_path / "two")
    (two / "T2.mme").write_text("Data format :ISO-MME\n")
    _raises(two, "several ISO-MME .mme test files: T1.mme, T2.mme")
    empty_mme = _iso(tmp_path / "e", mme="just text, no key-value lines\n")
    assert _raises(empty_mme, "not an ISO-MME test file").field == "T1.mme"
    missing = _iso(tmp_path / "m", chn=f"Number of channels :2\nName of channel 001 :{CODE}\n"
                                        "Name of channel 002 :10VEHCCG0000ACY0\n")
    _raises(missing, r"channel 002 \(10VEHCCG0000ACY0\) listed in T1.chn has no data file")
    count = _iso(tmp_path / "c", chn=f"Number of channels :3\nName of channel 001 :{CODE}\n")
    assert _raises(count, "declares 3 channels but lists 1").field == "T1.chn"
    none = _iso(tmp_path / "n", chn="Number of channels :0\n")
    _raises(none, "no channels found")


def test_iso_channel_option_rules(tmp_path):
    folder = _iso(tmp_path / "t")
    data = folder / "Channel" / "T1.001"
    assert _raises(data, f"holds {CODE}, not 10VEHCCG0000ACY0", channel="10VEHCCG0000ACY0").field == "channel"
    assert read_pulse(data, channel=CODE).channel == CODE


def test_iso_channels_without_a_chn_list_come_from_the_data_headers(tmp_path):
    folder = _iso(tmp_path / "t")
    (folder / "Channel" / "T1.chn").unlink()
    assert read_pulse(folder).channel == CODE
    (folder / "Channel" / "T1.001").write_text("\n".join(_head(**{"Channel code": None})) + "\n1\n2\n3\n")
    _raises(folder, "no channels found")


# -- NHTSA X-Y ------------------------------------------------------------------------------------------

def test_xy_rules(tmp_path):
    assert _raises(_xy(tmp_path, ["0.0\t1\t2\n"]), "expected 'time<TAB>value'").field == "line 1"
    assert _raises(_xy(tmp_path, ["0.0\t1\nx\t2\n"]), "not a number").field == "line 2, time"
    assert _raises(_xy(tmp_path, ["0.0\t1\n0.1\tnan\n"]), "not a finite number").field == "line 2, value"
    assert _raises(_xy(tmp_path, ["0.0\t1\n0.1\t2\n"]), "at least 3 samples").field == "time"
    f = _xy(tmp_path)
    assert _raises(f, "carries no unit").field == "unit"
    assert _raises(f, "unknown unit", named=False, unit="parsec").field == "unit"   # the argument's rule


def test_xy_unit_from_an_ev5_header(tmp_path):
    f = _xy(tmp_path, name="v1234.001")
    (tmp_path / "v1234.EV5").write_text(
        "---- TEST ----\nsomething | else\n---- INSTRUMENTATION ----\n"
        "x | 1 | a | b | c | d | e | G'S | f\n")
    assert read_pulse(f).unit == "G'S"
    (tmp_path / "v1234.EV5").write_text("---- INSTRUMENTATION ----\nx | 2 | a | b | c | d | e | G'S | f\n")
    _raises(f, "carries no unit")


# -- through the command: exit 2, one line, nothing written ---------------------------------------------

@pytest.mark.parametrize("case", ["missing", "unit-on-csv", "bad-csv", "bad-iso"])
def test_pulse_command_exits_2_and_writes_nothing(tmp_path, capsys, case):
    if case == "missing":
        args = [str(tmp_path / "nope.csv")]
    elif case == "unit-on-csv":
        args = [str(_good_csv(tmp_path)), "--unit", "g"]
    elif case == "bad-csv":
        f = tmp_path / "bad.csv"
        f.write_text("time_s,accel_g\n0,1\n")
        args = [str(f)]
    else:
        args = [str(_iso(tmp_path / "t", head=_head(Unit=None)))]
    out = tmp_path / "out"
    assert main(["pulse", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


# -- a unit flag that contradicts the unit in the column's name (tester's D6) ---------------------------

@pytest.mark.parametrize("flags,field,needle", [
    (dict(value_column="accel_g", unit="m/s^2"), "unit", "contradicts the unit 'g'"),
    (dict(time_column="time_s", time_unit="ms", value_column="accel_g"), "time_unit", "contradicts the unit 's'"),
])
def test_a_unit_that_contradicts_the_column_name_is_refused(tmp_path, flags, field, needle):
    f = _good_csv(tmp_path)
    with pytest.raises(InputError) as err:
        read_pulse(f, **flags)
    assert err.value.field == field and needle in str(err.value) and "\n" not in str(err.value)


def test_a_unit_that_agrees_with_the_column_name_is_read(tmp_path):
    f = _good_csv(tmp_path)
    p = read_pulse(f, value_column="accel_g", unit="g", time_column="time_s", time_unit="s")
    assert p.values[N // 2] == pytest.approx(-9.80665, rel=1e-6)  # sin(pi/2) g, in m/s^2


def test_pulse_command_names_unit_when_it_contradicts_the_column(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["pulse", str(_good_csv(tmp_path)), "--value-column", "accel_g", "--unit", "m/s^2",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--unit: 'm/s^2' contradicts" in err[0], err
    assert not out.exists()


# -- delimiters and decimal separators (tester's D7) ------------------------------------------------------

def _rows(delim, decimal="."):
    return "".join(f"{k / FS:.6f}{delim}{-np.sin(k / N * np.pi):.6f}\n".replace(".", decimal) for k in range(N))


@pytest.mark.parametrize("delim", [";", "\t"])
@pytest.mark.parametrize("name", ["p.csv", "p.txt"])
def test_semicolon_and_tab_delimited_csv_are_read(tmp_path, delim, name):
    f = tmp_path / name
    f.write_text(f"# v0_m_s: 15.0\ntime_s{delim}accel_g\n" + _rows(delim))
    p = read_pulse(f)
    assert p.fmt == "csv" and p.v0 == 15.0
    np.testing.assert_allclose(p.values, -np.sin(np.arange(N) / N * np.pi) * 9.80665, atol=1e-5)


@pytest.mark.parametrize("delim,field,needle", [
    (";", "line 2, time_s", "has a decimal comma"),
    ("\t", "line 2, time_s", "has a decimal comma"),
    (",", "line 2", "decimal commas?"),
])
def test_decimal_commas_are_named(tmp_path, delim, field, needle):
    f = tmp_path / "p.csv"
    f.write_text(f"time_s{delim}accel_g\n" + _rows(delim, decimal=","))
    with pytest.raises(InputError) as err:
        read_pulse(f)
    assert err.value.field == field and needle in str(err.value) and "unknown unit" not in str(err.value)
    assert "\n" not in str(err.value)


def test_a_header_mixing_delimiters_is_refused(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("time_s;accel_g,x\n" + _rows(";"))
    _raises(f, "mixes the delimiters")
