"""`fraccrash compare`: several schemes and steps on one model, checked against the exact alpha = 1 solution."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from references.hybrid_ode import reference_solution

from fraccrash.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

MODEL = """
[simulation]
t_end = 0.3
dt = 1e-3

[[rods]]
name = "long"
alpha = 1.0
tau_x = 75.575
tau_f = 0.58
eps = 1.0
gap = 0.0

[[rods]]
name = "short"
alpha = 1.0
tau_x = 77.9
tau_f = 0.01
eps = 1.0
gap = 0.02

[friction]
mu = 5.0
active = "after-approach"
"""
RODS = [dict(eps=1.0, tau_x=75.575, tau_f=0.58, gap=0.0), dict(eps=1.0, tau_x=77.9, tau_f=0.01, gap=0.02)]


@pytest.fixture(scope="module")
def reference():
    return reference_solution(RODS, 5.0, "after-approach", 0.3)


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    d = tmp_path_factory.mktemp("compare")
    model = d / "classical.toml"
    model.write_text(MODEL)
    out = d / "out"
    assert main(["compare", str(model), "--out", str(out), "--schemes", "pt2,gl", "--dt", "1e-3,5e-4"]) == 0
    return out


def test_writes_json_and_figure(compared):
    assert sorted(p.name for p in compared.iterdir()) == ["compare.json", "compare.png"]
    assert compared.joinpath("compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    runs = json.loads(compared.joinpath("compare.json").read_text())["runs"]
    assert [r["label"] for r in runs] == ["pt2 dt=0.001", "pt2 dt=0.0005", "gl dt=0.001", "gl dt=0.0005"]
    assert [(r["scheme"], r["dt"]) for r in runs] == [("pt2", 1e-3), ("pt2", 5e-4), ("gl", 1e-3), ("gl", 5e-4)]
    assert runs[0]["max_abs_dx_vs_first"] == 0.0
    assert all(r["script"] == "capture-rebound-partial" for r in runs)


# Errors against the reference, measured: events pt2 127 dt^2, gl 3.43 dt (both the capture, a slow
# crossing); maximum crush pt2 4.76 dt^2, gl 0.205 dt; the asserts allow 1.5 times.
TOL = {"pt2": dict(events=1.5 * 127, x=1.5 * 4.8), "gl": dict(events=1.5 * 3.43, x=1.5 * 0.21)}


def test_every_run_meets_the_exact_solution(compared, reference):
    runs = json.loads(compared.joinpath("compare.json").read_text())["runs"]
    t_ae = reference.first("approach-end")
    for r in runs:
        scale = r["dt"] ** 2 if r["scheme"] == "pt2" else r["dt"]
        for e in r["events"]:
            kind = "capture" if e["kind"] == "impact-end" else e["kind"]
            rod = {"long": 0, "short": 1, None: None}[e["rod"]]
            assert abs(e["t"] - reference.first(kind, rod)) < TOL[r["scheme"]]["events"] * scale, (r["label"], e)
        # the maximum crush is x at the approach end
        assert abs(r["max_crush"]["x"] - reference.x_at(t_ae)) < TOL[r["scheme"]]["x"] * scale, r["label"]
        assert abs(r["max_crush"]["t"] - t_ae) < TOL[r["scheme"]]["events"] * scale, r["label"]
        assert r["final"]["v"] == 0.0
    # x differences to the first run (pt2 at dt = 1e-3, error 1.7e-5): gl's own first-order error, which
    # halves with dt (measured 0.39 dt and 0.34 dt), and pt2's at dt = 5e-4 (measured 1.3e-5)
    gl1, gl2 = runs[2]["max_abs_dx_vs_first"], runs[3]["max_abs_dx_vs_first"]
    assert 0.25 * 1e-3 < gl1 < 0.6 * 1e-3 and 1.7 < gl1 / gl2 < 2.6
    assert 5e-6 < runs[1]["max_abs_dx_vs_first"] < 2e-5


def test_si_model_steps_are_in_seconds(tmp_path):
    src = EXAMPLES / "paper-two-rod-fractional-si.toml"
    out = tmp_path / "out"
    assert main(["compare", str(src), "--out", str(out), "--schemes", "pt2", "--dt", "2e-4"]) == 0
    runs = json.loads((out / "compare.json").read_text())["runs"]
    # eq. (16): t = t_s g / v0
    assert runs[0]["dt"] == pytest.approx(2e-4 * 9.81 / 9.722222222222221, rel=1e-12)
    assert runs[0]["label"] == "pt2"


@pytest.mark.parametrize("args,message", [
    (["--schemes", " , "], "--schemes"),
    (["--dt", "1e-3,abc"], "--dt"),
    (["--dt", "nan"], "--dt"),
    (["--schemes", "pt2,nope"], "scheme"),
])
def test_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys, args, message):
    model = tmp_path / "m.toml"
    model.write_text(MODEL)
    out = tmp_path / "out"
    assert main(["compare", str(model), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_console_entry_point(tmp_path):
    model = tmp_path / "m.toml"
    model.write_text(MODEL)
    proc = subprocess.run([sys.executable, "-m", "fraccrash", "compare", str(model), "--out", str(tmp_path / "o"),
                           "--schemes", "pt2"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "o" / "compare.json").read_text())["runs"][0]["label"] == "pt2"
