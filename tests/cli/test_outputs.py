"""What the commands write: owned file sets replaced whole, atomic and durable writes, the final line,
fitted.toml that simulates back to the fitted curve, figures in the model's units."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.cli import main
from fraccrash.cli._output import check_out_dir, write_outputs

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples"
TWO_ROD = EX / "paper-two-rod-fractional.toml"
TWO_ROD_SI = EX / "paper-two-rod-fractional-si.toml"
ONE_ROD = EX / "paper-one-rod.toml"


def listing(d: Path) -> list[str]:
    return sorted(os.listdir(d))


def test_a_dimensionless_run_after_an_si_one_leaves_no_stale_metrics(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["simulate", str(TWO_ROD_SI), "--dt", "1e-3", "--out", str(out)]) == 0
    assert listing(out) == ["metrics.json", "summary.json", "trajectory.csv", "trajectory.png"]
    assert main(["simulate", str(TWO_ROD), "--dt", "1e-3", "--out", str(out)]) == 0
    assert listing(out) == ["summary.json", "trajectory.csv", "trajectory.png"]
    assert "si" not in json.loads((out / "summary.json").read_text())
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("simulate: wrote trajectory.csv, summary.json, trajectory.png to ")


def test_sub_directories_of_out_are_left_alone(tmp_path):
    out = tmp_path / "o"
    (out / "sim").mkdir(parents=True)
    (out / "sim" / "mine.txt").write_text("kept")
    assert main(["simulate", str(ONE_ROD), "--dt", "1e-3", "--out", str(out)]) == 0
    assert (out / "sim" / "mine.txt").read_text() == "kept"
    assert listing(out) == ["sim", "summary.json", "trajectory.csv", "trajectory.png"]


def test_a_new_directory_appears_complete_and_nothing_temporary_is_left(tmp_path):
    out = tmp_path / "deep" / "new"
    names = write_outputs(out, {"a.json": b"{}\n", "b.csv": b"x\n"}, owned=("a.json", "b.csv", "c.png"))
    assert names == ["a.json", "b.csv"]
    assert listing(out) == ["a.json", "b.csv"] and listing(out.parent) == ["new"]


def test_a_failed_write_leaves_the_old_files_as_they_were(tmp_path):
    out = tmp_path / "o"
    write_outputs(out, {"a.json": b"old a\n", "b.csv": b"old b\n"})
    with pytest.raises(TypeError):
        write_outputs(out, {"a.json": b"new a\n", "b.csv": "not bytes"})  # fails while staging
    assert (out / "a.json").read_bytes() == b"old a\n" and (out / "b.csv").read_bytes() == b"old b\n"
    assert listing(out) == ["a.json", "b.csv"]


def test_temporary_leftovers_of_a_kill_do_not_count_as_foreign(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / ".summary.json.0123456789ab.tmp").write_bytes(b"torn")
    assert check_out_dir(out, ("summary.json",), "simulate") == out


def test_files_honour_the_umask_and_nothing_changes_it(tmp_path):
    # os.umask is replaced by a trap: importing and writing must not call it; the files get 0o666 & ~umask
    code = f"""
import os
os.umask(0o027)
def trap(*a):
    raise AssertionError("os.umask called")
os.umask = trap
import fraccrash.cli, fraccrash.cli._output, fraccrash.atlas, fraccrash._files
from fraccrash.cli._output import write_outputs
from fraccrash._files import atomic_write
write_outputs({str(tmp_path / 'new')!r}, {{"a.txt": b"1"}})
write_outputs({str(tmp_path / 'new')!r}, {{"a.txt": b"2"}})
atomic_write({str(tmp_path / 'b.txt')!r}, b"3")
"""
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    for p in (tmp_path / "new" / "a.txt", tmp_path / "b.txt"):
        assert oct(p.stat().st_mode & 0o777) == oct(0o640)
    assert oct((tmp_path / "new").stat().st_mode & 0o777) == oct(0o750)


def test_there_is_one_atomic_write_helper():
    src = ROOT / "src" / "fraccrash"
    others = [p.relative_to(src).as_posix() for p in src.rglob("*.py")
              if any(w in p.read_text() for w in ("mkstemp", "os.umask", ".write_bytes(", ".write_text("))]
    assert others == []  # every output goes through fraccrash._files (the atlas's append-only log aside)


@pytest.mark.parametrize("argv,head", [
    (["simulate", TWO_ROD, "--dt", "1e-3"], "simulate: wrote trajectory.csv, summary.json, trajectory.png to "),
    (["compare", TWO_ROD, "--dt", "1e-3", "--schemes", "gl,pt2"], "compare: wrote compare.json, compare.png to "),
    (["atlas", ONE_ROD, "--vary", "rod.alpha=0.5:1:2", "--dt", "1e-3", "--no-progress"],
     "atlas: wrote atlas.csv, atlas.png, manifest.json, partial.csv to "),
    (["fit", "--model", TWO_ROD, "--data", "paper:table1", "--free", "long.tau_x", "--starts", "1", "--dt", "1e-3"],
     "fit: wrote fit.json, fitted.toml, fit.png to "),
])
def test_every_command_ends_with_one_line_saying_what_it_wrote_and_where(tmp_path, capsys, argv, head):
    out = tmp_path / "o"
    assert main([*map(str, argv), "--out", str(out)]) == 0
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith(head) and f"{out}{os.sep}" in last
    names = last[len(head.split(" wrote ")[0]) + len(" wrote "):].split(" to ")[0].split(", ")
    assert all((out / n).is_file() for n in names)


def test_pulse_ends_with_its_line(tmp_path, capsys):
    t = np.arange(1200) * 1e-4
    pulse = tmp_path / "p.csv"
    pulse.write_text("time_s,accel_g\n" + "".join(f"{a:.4f},{-20 * np.sin(np.pi * a / 0.08) if a < 0.08 else 0:.6f}\n"
                                                  for a in t))
    assert main(["pulse", str(pulse), "--v0", "10", "--out", str(tmp_path / "o")]) == 0
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith(
        "pulse: wrote metrics.json, processing.json, pulse.png, force_crush.png to ")


def test_fitted_toml_of_an_si_fit_keeps_units_and_gives_the_fitted_curve_back(tmp_path):
    from fraccrash.data import paper_file
    from fraccrash.fit import model_series

    data = tmp_path / "table2_si.csv"
    data.write_text(paper_file("table2", si=True))
    out = tmp_path / "fit"
    dt_s = 2e-4
    assert main(["fit", "--model", str(TWO_ROD_SI), "--data", str(data), "--free", "short.tau_x,friction.mu",
                 "--starts", "1", "--dt", repr(dt_s), "--out", str(out)]) == 0
    doc = json.loads((out / "fit.json").read_text())
    text = (out / "fitted.toml").read_text()
    assert '[units]\nsystem = "SI"' in text and "stiffness = " in text and "eps =" not in text
    fitted = fc.load_model(out / "fitted.toml")
    start = fc.load_model(TWO_ROD_SI)
    assert fitted.units == start.units
    assert fitted.simulation.dt * fitted.units.time == pytest.approx(dt_s, rel=1e-12)
    assert fitted.simulation.scheme == doc["scheme"]
    assert fitted.value("short.tau_x") == pytest.approx(doc["params"]["short.tau_x"], rel=1e-12)
    for key in ("alpha", "tau_x", "tau_f", "eps"):  # what was not free is kept (to rounding)
        assert getattr(fitted.rod("long"), key) == pytest.approx(getattr(start.rod("long"), key), rel=1e-12)
    # simulating the file as it stands gives the fitted curve back at the data times
    t = np.array(doc["residuals"]["t"])
    x_file, _ = model_series(fitted, t, "displacement", scheme=fitted.simulation.scheme, dt=None)
    np.testing.assert_allclose(x_file, doc["residuals"]["x_fit"], rtol=1e-9, atol=1e-12)
    # and a plain `fraccrash simulate` of it runs at the fit's step
    assert main(["simulate", str(out / "fitted.toml"), "--out", str(tmp_path / "sim")]) == 0
    assert json.loads((tmp_path / "sim" / "summary.json").read_text())["dt"] == pytest.approx(doc["dt"], rel=1e-12)


def test_dimensionless_dump_round_trips():
    model = fc.load_model(TWO_ROD)
    again = fc.model_from_dict(__import__("tomllib").loads(fc.dump_model(model)))
    assert again.rods == model.rods and again.friction == model.friction and again.simulation == model.simulation


def test_si_dump_round_trips_to_rounding():
    model = fc.load_model(TWO_ROD_SI)
    again = fc.model_from_dict(__import__("tomllib").loads(fc.dump_model(model)))
    assert again.units == model.units
    for r, s in zip(model.rods, again.rods):
        for key in ("alpha", "tau_x", "tau_f", "eps"):
            assert getattr(s, key) == pytest.approx(getattr(r, key), rel=1e-13)


# -- figures --------------------------------------------------------------------------------------------------
def test_trajectory_figure_in_si_with_events_and_distinct_colours():
    from matplotlib.colors import to_hex

    from fraccrash.plotting import simulation as plots

    result = fc.simulate(fc.load_model(TWO_ROD_SI), dt=1e-3)
    fig = plots.trajectory_figure(result, title="si")
    x_ax, v_ax, f_ax = fig.axes
    assert fig._suptitle.get_text().count(" s,") == 1 and f"dt={result.dt * result.units.time:g} s" in \
        fig._suptitle.get_text()
    assert f_ax.get_xlabel() == "t [s]" and v_ax.get_ylabel() == "velocity v [m/s]"
    curves = lambda ax: [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]  # noqa: E731
    v_colors = {to_hex(ln.get_color()) for ln in curves(v_ax)}
    f_colors = {to_hex(ln.get_color()) for ln in curves(f_ax)}
    assert v_colors and f_colors and not v_colors & f_colors
    legends = [c for c in x_ax.get_children() if c.__class__.__name__ == "Legend"]
    texts = {t.get_text() for leg in legends for t in leg.get_texts()}
    assert {"contact (long)", "contact (short)", "approach-end"} <= texts


def test_compare_figure_has_the_event_legend_and_si_labels():
    from fraccrash.plotting import simulation as plots

    model = fc.load_model(TWO_ROD_SI)
    runs = {"gl": fc.simulate(model, scheme="gl", dt=1e-3), "pt2": fc.simulate(model, scheme="pt2", dt=1e-3)}
    fig = plots.compare_figure(runs, title="m: gl vs pt2")
    legends = [c for c in fig.axes[0].get_children() if c.__class__.__name__ == "Legend"]
    assert any("events" == leg.get_title().get_text() for leg in legends)
    assert fig.axes[3].get_xlabel() == "t [s]"
