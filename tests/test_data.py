"""The shipped dataset against the paper's printed tables, the SI conversion, and the CSV loader's rules."""

from __future__ import annotations

import csv
import io
from importlib import resources

import numpy as np
import pytest

from fraccrash.cli import main
from fraccrash.data import PAPER_UNITS, load_csv, paper_data, parse_csv
from fraccrash.errors import InputError
from fraccrash.units import SIUnits
from paper_data import TABLE1_T, TABLE1_X, TABLE2_T, TABLE2_X

V0 = 35 / 3.6  # 35 km/h, as the paper states
G = 9.81


def _raw(name: str) -> tuple[list[str], np.ndarray]:
    text = resources.files("fraccrash.data").joinpath(name).read_text(encoding="utf-8")
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def test_tables_are_the_papers():
    t1, t2 = paper_data("table1"), paper_data("table2")
    np.testing.assert_array_equal(t1.t, TABLE1_T)
    np.testing.assert_array_equal(t1.values, TABLE1_X)
    np.testing.assert_array_equal(t2.t, TABLE2_T)
    np.testing.assert_array_equal(t2.values, TABLE2_X)
    assert (t1.t[-1], t1.values[-1]) == (t2.t[0], t2.values[0]) == (0.046, 0.0440)


def test_all_is_the_union_with_the_shared_point_once():
    a = paper_data("all")
    t = np.concatenate([TABLE1_T, TABLE2_T[1:]])
    x = np.concatenate([TABLE1_X, TABLE2_X[1:]])
    assert len(a) == 14
    np.testing.assert_array_equal(a.t, t)
    np.testing.assert_array_equal(a.values, x)


@pytest.mark.parametrize("name,t,x", [("table1", TABLE1_T, TABLE1_X), ("table2", TABLE2_T, TABLE2_X)])
def test_si_files_are_the_tables_scaled(name, t, x):
    header, rows = _raw(f"{name}_si.csv")
    assert header == ["time_s", "displacement_m"]
    np.testing.assert_allclose(rows[:, 0], t * V0 / G, rtol=1e-9, atol=0)
    np.testing.assert_allclose(rows[:, 1], x * V0**2 / G, rtol=1e-9, atol=0)
    back = paper_data(name, si=True)
    np.testing.assert_allclose(back.t, t, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(back.values, x, rtol=1e-9, atol=1e-15)
    assert back.units == PAPER_UNITS


def test_si_csv_needs_and_uses_units(tmp_path):
    p = tmp_path / "si.csv"
    p.write_text("displacement_m,time_s\n0.5,0.04\n1.0,0.08\n")  # column order is free
    units = SIUnits(mass=1200.0, v0=10.0, g=9.81)
    d = load_csv(p, units=units)
    np.testing.assert_allclose(d.t, [0.04 * 9.81 / 10.0, 0.08 * 9.81 / 10.0])
    np.testing.assert_allclose(d.values, [0.5 * 9.81 / 100.0, 1.0 * 9.81 / 100.0])
    with pytest.raises(InputError, match="need the scales"):
        load_csv(p)


def test_dimensionless_csv_with_bom_blank_lines_and_spaces(tmp_path):
    p = tmp_path / "d.csv"
    p.write_bytes("\ufeff x , t \n0.0, 0\n\n0.01 ,0.011\n".encode())
    d = load_csv(p)
    np.testing.assert_array_equal(d.t, [0.0, 0.011])
    np.testing.assert_array_equal(d.values, [0.0, 0.01])
    assert not d.t.flags.writeable


BAD = {
    "empty": ("", "empty"),
    "blank": ("\n\n  \n", "empty"),
    "header only": ("t,x\n", "no data rows"),
    "missing column": ("t\n0\n0.1\n", "missing column 'x'"),
    "missing si column": ("time_s\n0\n", "missing column 'displacement_m'"),
    "unknown column": ("t,x,v\n0,0,1\n", "unknown column 'v'"),
    "mixed": ("t,displacement_m\n0,0\n", "mixes"),
    "repeated": ("t,x,x\n0,0,0\n", "repeated"),
    "nan": ("t,x\n0,0\n0.01,nan\n", "not a finite number"),
    "inf": ("t,x\n0,0\n0.01,inf\n", "not a finite number"),
    "text": ("t,x\n0,0\n0.01,abc\n", "not a number"),
    "empty cell": ("t,x\n0,0\n0.01,\n", "not a number"),
    "ragged": ("t,x\n0,0\n0.01\n", "fields"),
    "decreasing": ("t,x\n0,0\n0.02,0.01\n0.01,0.02\n", "strictly increasing"),
    "repeated time": ("t,x\n0,0\n0.01,0.01\n0.01,0.02\n", "strictly increasing"),
    "negative time": ("t,x\n-0.01,0\n0.01,0.01\n", ">= 0"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_data_is_an_input_error(case):
    text, match = BAD[case]
    with pytest.raises(InputError, match=match) as info:
        parse_csv(text, source="bad.csv")
    assert "\n" not in str(info.value)


def test_too_few_rows_for_the_free_parameters():
    with pytest.raises(InputError, match="2 rows for 3 free parameters"):
        parse_csv("t,x\n0,0\n0.01,0.01\n", min_rows=3)


def test_missing_file():
    with pytest.raises(InputError, match="not found"):
        load_csv("/nonexistent/data.csv")


CLI_CASES = ["empty", "missing column", "unknown column", "nan", "decreasing", "ragged"]


@pytest.mark.parametrize("case", CLI_CASES)
def test_fit_cli_bad_data_exits_2_with_one_line_and_no_output(case, tmp_path, capsys):
    data = tmp_path / "data.csv"
    data.write_text(BAD[case][0])
    out = tmp_path / "out"
    code = main(["fit", "--model", "examples/paper-two-rod-fractional.toml", "--data", str(data),
                 "--free", "long.tau_x", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("fraccrash: error: ")
    assert not out.exists()


def test_fit_cli_fewer_rows_than_free_parameters(tmp_path, capsys):
    data = tmp_path / "data.csv"
    data.write_text("t,x\n0.01,0.01\n0.02,0.02\n")
    out = tmp_path / "out"
    code = main(["fit", "--model", "examples/paper-two-rod-fractional.toml", "--data", str(data),
                 "--free", "long.alpha,long.tau_x,long.tau_f", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "2 rows for 3 free parameters" in err
    assert not out.exists()


def test_fit_cli_window_leaving_too_few_rows(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["fit", "--model", "examples/paper-two-rod-fractional.toml", "--data", "paper:table2",
                 "--window", "0.1:0.2", "--free", "short.alpha,short.tau_x,short.tau_f,friction.mu",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "3 rows for 4 free parameters" in err
    assert not out.exists()
