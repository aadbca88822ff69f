"""`fraccrash simulate`: outputs, and bad input (one line, exit 2, no traceback, no output)."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from fraccrash.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

GOOD = """
[simulation]
t_end = 0.151
dt = 1e-3
scheme = "gl"

[[rods]]
name = "long"
alpha = 0.328
tau_x = 36.696
tau_f = 0.103
eps = 1.0
gap = 0.0

[[rods]]
name = "short"
alpha = 0.95
tau_x = 98.373
tau_f = 1e-4
eps = 1.0
engage_time = 0.046

[friction]
mu = 2.723
active = "after-approach"
"""


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "fraccrash", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def test_simulate_writes_the_three_files(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("simulate", EXAMPLES / "paper-two-rod-fractional.toml", "--out", out, "--scheme", "gl")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    rows = list(csv.reader((out / "trajectory.csv").open()))
    assert rows[0] == ["t", "x", "v", "a", "f_long", "f_short", "q", "phase"]
    assert len(rows) == 1 + 1511  # 0 .. 0.151 at dt = 1e-4, unfinished impact
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) >= {"scheme", "script", "events", "max_crush", "final", "forces_final", "energy"}
    assert summary["scheme"] == "gl" and summary["script"] == "unfinished"
    kinds = [e["kind"] for e in summary["events"]]
    assert kinds == ["contact", "contact", "approach-end", "separation"]
    assert [e["rod"] for e in summary["events"]] == ["long", "short", None, "short"]
    assert set(summary["energy"]) == {"initial_kinetic", "kinetic", "absorbed", "friction", "residual"}
    assert (out / "trajectory.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "metrics.json").exists()  # dimensionless model: no SI pulse


def test_si_model_adds_si_columns(tmp_path):
    out = tmp_path / "si"
    proc = run_cli("simulate", EXAMPLES / "paper-two-rod-fractional-si.toml", "--out", out)
    assert proc.returncode == 0, proc.stderr
    header = (out / "trajectory.csv").open().readline().strip().split(",")
    assert header[:8] == ["t", "x", "v", "a", "f_long", "f_short", "q", "phase"]
    assert header[8:] == ["t_s", "x_m", "v_m_s", "a_m_s2", "f_long_N", "f_short_N", "q_N"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["si"]["mass_kg"] == 1000.0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["max_crush_m"] == pytest.approx(summary["si"]["max_crush"]["x_m"], rel=1e-9)
    assert metrics["time_of_max_crush_s"] == pytest.approx(summary["si"]["max_crush"]["t_s"], abs=2e-4)


def test_cli_overrides(tmp_path):
    out = tmp_path / "o"
    proc = run_cli("simulate", EXAMPLES / "paper-two-rod-fractional.toml", "--out", out, "--scheme", "paper",
                   "--dt", "1e-3", "--t-end", "0.1")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scheme"] == "paper" and summary["dt"] == 1e-3 and summary["final"]["t"] == pytest.approx(0.1)


BAD = [
    ("alpha = 0.328", "alpha = 1.5", "long.alpha: must be in (0, 1]"),
    ("alpha = 0.328", "alpha = 0.0", "long.alpha: must be in (0, 1]"),
    ("tau_f = 0.103", "tau_f = 40.0", "long.tau_f: must be < tau_x"),
    ("tau_f = 0.103", "tau_f = 36.696", "long.tau_f: must be < tau_x"),
    ("tau_f = 0.103", "tau_f = -0.1", "long.tau_f: must be >= 0"),
    ("eps = 1.0\ngap", "eps = 0.0\ngap", "long.eps: must be > 0"),
    ("eps = 1.0\ngap", "eps = -2.0\ngap", "long.eps: must be > 0"),
    ("mu = 2.723", "mu = -1.0", "friction.mu: must be >= 0"),
    ("dt = 1e-3", "dt = 0.0", "simulation.dt: must satisfy 0 < dt < t_end"),
    ("dt = 1e-3", "dt = -1e-3", "simulation.dt: must satisfy 0 < dt < t_end"),
    ("dt = 1e-3", "dt = 0.2", "simulation.dt: must satisfy 0 < dt < t_end"),
    ("tau_x = 36.696", "tau_xx = 36.696", "long.tau_xx: unknown key"),
    ("[friction]", "[frictoin]", "frictoin: unknown key"),
    ('active = "after-approach"', 'active = "sometimes"', "friction.active: must be one of"),
    ('active = "after-approach"', 'active = "after-approach"\ncolour = "red"', "friction.colour: unknown key"),
    ("alpha = 0.328", 'alpha = "0.3"', "long.alpha: must be a number"),
    ("alpha = 0.328", "alpha = true", "long.alpha: must be a number"),
    ("alpha = 0.328", "alpha = nan", "long.alpha: must be finite"),
    ("tau_x = 36.696", "tau_x = inf", "long.tau_x: must be finite"),
    ("mu = 2.723", "mu = nan", "friction.mu: must be finite"),
    ("tau_x = 36.696\n", "", "long.tau_x: missing"),
    ("t_end = 0.151\n", "", "simulation.t_end: missing"),
    ("gap = 0.0", "gap = 0.0\nengage_time = 0.0", "long.gap: give exactly one of gap and engage_time, not both"),
    ("gap = 0.0", "", "long.gap: missing"),
    ("gap = 0.0", "gap = -0.01", "long.gap: must be >= 0"),
    ('name = "short"', 'name = "long"', "rods.name: must be unique"),
    ("engage_time = 0.046", "engage_time = 0.2", "short.engage_time: must be < simulation.t_end"),
    ('scheme = "gl"', 'scheme = "rk4"', "simulation.scheme: unknown scheme 'rk4'"),
    ('scheme = "gl"', "scheme = 3", "simulation.scheme: must be a string"),
    ("eps = 1.0\ngap", "stiffness = 1.0\ngap", "long.stiffness: only SI model files"),
    ("[simulation]", "[units]\nsystem = \"imperial\"\nmass = 1.0\nv0 = 1.0\n[simulation]",
     "units.system: must be \"SI\""),
    ("t_end = 0.151", "t_end = 0.151 0.2", "TOML syntax error"),
    ("[[rods]]", "[[rods]", "TOML syntax error"),
]


@pytest.mark.parametrize("old,new,message", BAD, ids=[b[2][:40] for b in BAD])
def test_bad_model_file_is_one_line_exit_2_no_output(tmp_path, capsys, old, new, message):
    # in-process through the same entry point as the console script (a subprocess per case is slow)
    assert old in GOOD
    model = tmp_path / "bad.toml"
    model.write_text(GOOD.replace(old, new, 1))
    out = tmp_path / "out"
    code = main(["simulate", str(model), "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert message in lines[0], lines[0]
    assert lines[0].startswith(f"fraccrash: error: {model}: ")
    assert not out.exists()


def test_bad_model_in_a_subprocess_has_no_traceback(tmp_path):
    model = tmp_path / "bad.toml"
    model.write_text(GOOD.replace("alpha = 0.328", "alpha = 1.5"))
    proc = run_cli("simulate", model, "--out", tmp_path / "out")
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [f"fraccrash: error: {model}: long.alpha: must be in (0, 1], got 1.5"]
    assert not (tmp_path / "out").exists()


def test_missing_file(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", str(tmp_path / "nope.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.strip().endswith("model file not found") and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("args,message", [(["--dt", "0"], "--dt: must satisfy 0 < dt < t_end"),
                                          (["--dt", "nan"], "--dt: must be finite"),
                                           (["--scheme", "nope"], "unknown scheme"),
                                           (["--t-end", "-1"], "--t-end: must be > 0"),
                                           (["--dt", "abc"], "invalid float value")])
def test_bad_overrides(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    try:
        code = main(["simulate", str(EXAMPLES / "paper-one-rod.toml"), "--out", str(out), *args])
    except SystemExit as exc:  # argparse's own type errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_out_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    proc = run_cli("simulate", EXAMPLES / "paper-one-rod.toml", "--out", f)
    assert proc.returncode == 2 and "--out" in proc.stderr


def test_usage_error_exit_2():
    proc = run_cli("simulate")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_simulate_metrics_of_a_capture_after_rebound(tmp_path, capsys):
    """metrics.json of a run captured during the rebound (tester's D2, t_end = 0.25 s): the rebound is the
    trajectory's most negative velocity (trajectory.csv, by numpy), not the ~0 of its last sample."""
    import json

    out = tmp_path / "out"
    assert main(["simulate", str(EXAMPLES / "paper-two-rod-fractional-si.toml"), "--out", str(out),
                 "--t-end", "0.25"]) == 0
    capsys.readouterr()
    assert json.loads((out / "summary.json").read_text())["script"] == "capture-rebound-partial"
    m = json.loads((out / "metrics.json").read_text())
    assert m["rebound_velocity_m_s"] == pytest.approx(0.2436, abs=1e-4)
    assert m["delta_v_m_s"] == pytest.approx(9.7222222 + 0.2436, abs=1e-4)
    assert m["restitution"] == pytest.approx(0.2436 / 9.7222222, abs=1e-5)
