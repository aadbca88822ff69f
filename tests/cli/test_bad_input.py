"""Bad input through the command line, one class of issue 12 at a time.

Every case asserts the contract of the CLI: exit code 2, exactly one line on stderr that names the
field or flag, no traceback, and no new or changed file in --out (nor beside it). Cases run in-process
through ``fraccrash.cli.main`` (the console script's entry point; a subprocess per case would cost a
second each); a few run in a subprocess to see what a shell user sees.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fraccrash.cli import main

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples"
TWO_ROD = EX / "paper-two-rod-fractional.toml"
TWO_ROD_SI = EX / "paper-two-rod-fractional-si.toml"
ONE_ROD = EX / "paper-one-rod.toml"
NO_FRICTION = """
[simulation]
t_end = 0.151
dt = 1e-3

[[rods]]
name = "long"
alpha = 0.5
tau_x = 10.0
tau_f = 0.1
eps = 1.0
gap = 0.0

[[rods]]
name = "short"
alpha = 0.9
tau_x = 50.0
tau_f = 0.01
eps = 2.0
engage_time = 0.04
"""


def snapshot(root: Path) -> dict[str, str]:
    """Every file under ``root`` (hidden ones included) with a hash of its content."""
    if not root.exists():
        return {}
    out = {}
    for dirpath, _dirs, files in os.walk(root):
        for name in files:
            p = Path(dirpath) / name
            out[str(p.relative_to(root))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def errors_only(err: str) -> list[str]:
    """stderr's lines without the one-time compilation notice (a run that fails after computing, on a cold
    numba cache, is preceded by it: a status line, not part of the error)."""
    return [ln for ln in err.strip().splitlines() if not ln.startswith("fraccrash: compiling the numerical")]


def expect_refusal(argv: list[str], capsys, *needles: str, watch: Path | None = None) -> str:
    """Run the CLI, assert the bad-input contract, return the error line."""
    out = Path(argv[argv.index("--out") + 1]) if "--out" in argv else None
    watched = watch if watch is not None else (out.parent if out is not None and str(out) else None)
    before = snapshot(watched) if watched is not None and watched.is_dir() and watched != Path("/") else None
    capsys.readouterr()
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    lines = errors_only(captured.err)
    assert len(lines) == 1, captured.err
    for needle in needles:
        assert needle in lines[0], lines[0]
    if before is not None:
        assert snapshot(watched) == before, "files appeared or changed"
    return lines[0]


def write(tmp_path: Path, name: str, text: str, encoding: str = "utf-8") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding=encoding)
    return p


# -- the command lines of every command, with a placeholder for --out --------------------------------------
def commands(tmp_path: Path) -> dict[str, list[str]]:
    pulse = write(tmp_path, "pulse.csv", "time_s,accel_g\n" + "".join(
        f"{k * 1e-4:.4f},{-20 * np.sin(np.pi * k / 800) if k < 800 else 0.0:.6f}\n" for k in range(1200)))
    return {
        "simulate": ["simulate", TWO_ROD],
        "compare": ["compare", TWO_ROD, "--dt", "1e-3"],
        "atlas": ["atlas", TWO_ROD, "--vary", "friction.mu=0:1:2", "--dt", "1e-3", "--no-progress"],
        "pulse": ["pulse", pulse, "--v0", "10"],
        "fit": ["fit", "--model", TWO_ROD, "--data", "paper:table1", "--free", "long.tau_x", "--starts", "1"],
        "reproduce": ["reproduce"],
    }


COMMANDS = ["simulate", "compare", "atlas", "pulse", "fit", "reproduce"]


# -- 1. --out is checked before any work -------------------------------------------------------------------
@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("where", ["empty", "proc", "sys", "under-a-file", "is-a-file", "foreign-files"])
def test_out_is_checked_before_any_work(tmp_path, capsys, command, where):
    argv = commands(tmp_path)[command]
    if where == "empty":
        out, needle = "", "must name a directory"
    elif where == "proc":
        out, needle = "/proc/x", "/proc/x"
    elif where == "sys":
        out, needle = "/sys/x", "/sys/x"
    elif where == "under-a-file":
        f = write(tmp_path, "afile", "mine")
        out, needle = str(f / "sub"), "is a file, not a directory"
    elif where == "is-a-file":
        out, needle = str(write(tmp_path, "afile", "mine")), "is not a directory"
    else:
        d = tmp_path / "theirs"
        d.mkdir()
        (d / "notes.txt").write_text("mine")
        out, needle = str(d), "does not write (notes.txt)"
    if where in ("proc", "sys") and not Path(out).parent.is_dir():
        pytest.skip(f"no {Path(out).parent} here")
    expect_refusal([*argv, "--out", out], capsys, "--out", needle, watch=tmp_path)


def test_a_command_refuses_the_directory_of_another(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["simulate", str(ONE_ROD), "--out", str(out), "--dt", "1e-3"]) == 0
    expect_refusal(["compare", ONE_ROD, "--out", out], capsys, "--out", "trajectory.csv")


@pytest.mark.parametrize("command,flag", [("fit", "--seed"), ("reproduce", "--seed")])
def test_negative_seed(tmp_path, capsys, command, flag):
    argv = commands(tmp_path)[command]
    expect_refusal([*argv, "--seed", "-1", "--out", tmp_path / "o"], capsys, "--seed", ">= 0")


@pytest.mark.parametrize("flag,value", [("--starts", "0"), ("--jobs", "0"), ("--workers", "0"),
                                        ("--batch-size", "0")])
def test_counts_must_be_positive(tmp_path, capsys, flag, value):
    command = {"--starts": "fit", "--jobs": "reproduce"}.get(flag, "atlas")
    argv = commands(tmp_path)[command]
    if flag in argv:   # an option is given once (a second one is refused)
        k = argv.index(flag)
        argv = argv[:k] + argv[k + 2:]
    expect_refusal([*argv, flag, value, "--out", tmp_path / "o"], capsys, flag, ">= 1")


# memory: the step count and the grid size are estimated and refused with the estimate
@pytest.mark.parametrize("command", ["simulate", "compare", "atlas", "fit"])
def test_a_run_too_large_for_memory_is_refused_with_the_estimate(tmp_path, capsys, command):
    model = write(tmp_path, "huge.toml", TWO_ROD.read_text().replace("t_end = 0.151", "t_end = 10.0")
                  .replace("dt = 1e-4", "dt = 1e-9"))
    argv = {"simulate": ["simulate", model], "compare": ["compare", model, "--schemes", "pt2"],
            "atlas": ["atlas", model, "--vary", "friction.mu=0:1:2"],
            "fit": ["fit", "--model", model, "--data", "paper:table1", "--free", "long.tau_x"]}[command]
    line = expect_refusal([*argv, "--out", tmp_path / "o"], capsys, "simulation.dt", "1e+10 steps", "of memory",
                          "available")
    assert "GiB" in line or "TiB" in line


def test_a_flag_dt_too_small_names_the_flag(tmp_path, capsys):
    expect_refusal(["simulate", TWO_ROD, "--dt", "1e-12", "--t-end", "10", "--out", tmp_path / "o"], capsys,
                   "--dt", "1e+13 steps")


def test_an_atlas_grid_too_large_for_memory(tmp_path, capsys):
    expect_refusal(["atlas", TWO_ROD, "--vary", "long.alpha=0.1:1:100000", "--vary", "long.eps=1:2:100000",
                    "--out", tmp_path / "o"], capsys, "--vary", "grid of 1e+10 points", "of memory")


@pytest.mark.parametrize("address,needle", [("notanaddress", "must be a Dask scheduler address"),
                                            ("tcp://", "must be a Dask scheduler address"),
                                            ("tcp://127.0.0.1:99999", "port must be in 1..65535")])
def test_bad_scheduler_address_is_refused_at_once(tmp_path, capsys, address, needle):
    expect_refusal(["atlas", TWO_ROD, "--vary", "friction.mu=0:1:2", "--scheduler", address,
                    "--out", tmp_path / "o"], capsys, "--scheduler", needle)


def test_scheduler_where_nothing_listens(tmp_path, capsys):
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    expect_refusal(["atlas", TWO_ROD, "--vary", "friction.mu=0:1:2", "--scheduler", f"tcp://127.0.0.1:{port}",
                    "--out", tmp_path / "o"], capsys, "--scheduler", "no Dask scheduler answers")


# no NaN or infinity reaches a file
def test_overflowing_run_writes_nothing(tmp_path, capsys):
    model = write(tmp_path, "stiff.toml", ONE_ROD.read_text().replace("eps = 1.0", "eps = 1e200"))
    expect_refusal(["simulate", model, "--scheme", "paper", "--dt", "1e-3", "--out", tmp_path / "o"], capsys,
                   "rod.eps", "overflowed", "nothing was written")
    expect_refusal(["compare", model, "--schemes", "paper", "--dt", "1e-3", "--out", tmp_path / "o"], capsys,
                   "rod.eps", "overflowed")


def test_overflowing_atlas_points_are_error_rows_without_inf(tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["atlas", str(ONE_ROD), "--vary", "rod.eps=1:1e200:2", "--scheme", "paper", "--dt", "1e-3",
                 "--out", str(out), "--no-progress"]) == 0
    text = (out / "atlas.csv").read_text().lower()
    assert "inf" not in text and "nan" not in text
    rows = text.splitlines()[1:]
    assert "overflowed" in rows[1] and "overflowed" not in rows[0]


# parameters that do nothing are errors, and fit and atlas agree
@pytest.mark.parametrize("name,needle", [("friction.mu", "friction never acts"),
                                         ("short.gap", "engaged by engage_time, not gap"),
                                         ("long.engage_time", "engaged by gap, not engage_time")])
def test_inert_parameter_names_are_refused_by_atlas_and_fit_alike(tmp_path, capsys, name, needle):
    model = write(tmp_path, "nofriction.toml", NO_FRICTION)
    lines = [expect_refusal(["atlas", model, "--vary", f"{name}=0:0.1:3", "--out", tmp_path / "a"], capsys,
                            "--vary", name, needle),
             expect_refusal(["fit", "--model", model, "--data", "paper:table2", "--free", name,
                             "--out", tmp_path / "f"], capsys, "--free", name, needle)]
    assert lines[0].split(": ", 3)[-1] == lines[1].split(": ", 3)[-1]  # the same rule, word for word


def test_friction_mu_with_active_never_is_refused(tmp_path, capsys):
    model = write(tmp_path, "never.toml", TWO_ROD.read_text().replace('active = "after-approach"',
                                                                       'active = "never"'))
    expect_refusal(["simulate", model, "--out", tmp_path / "o"], capsys, "friction.mu", "has no effect")


def test_unknown_names_are_refused(tmp_path, capsys):
    expect_refusal(["atlas", TWO_ROD, "--vary", "middle.alpha=0:1:2", "--out", tmp_path / "a"], capsys,
                   "--vary", "no rod 'middle'")
    expect_refusal(["fit", "--model", TWO_ROD, "--data", "paper:table1", "--free", "long.colour",
                    "--out", tmp_path / "f"], capsys, "--free", "unknown rod parameter 'colour'")


# messages in the user's units; --dt in the model file's units in every command
@pytest.mark.parametrize("command", ["simulate", "compare", "atlas", "fit"])
def test_si_file_errors_quote_seconds(tmp_path, capsys, command):
    argv = {"simulate": ["simulate", TWO_ROD_SI], "compare": ["compare", TWO_ROD_SI],
            "atlas": ["atlas", TWO_ROD_SI, "--vary", "friction.mu=0:1:2"],
            "fit": ["fit", "--model", TWO_ROD_SI, "--data", "paper:table1", "--free", "long.tau_x"]}[command]
    expect_refusal([*argv, "--dt", "1", "--out", tmp_path / "o"], capsys, "--dt",
                   "got dt=1 s, t_end=0.149649 s")


@pytest.mark.parametrize("old,new,needle", [
    ("dt = 1e-4 ", "dt = 1.0 ", "simulation.dt: must satisfy 0 < dt < t_end, got dt=1 s, t_end=0.149649 s"),
    ("t_end = 0.1496488844", "t_end = -1.0", "simulation.t_end: must be > 0, got -1 s"),
    ("engage_time = 0.04558840186", "engage_time = 0.2", "short.engage_time: must be < simulation.t_end, got 0.2 s"),
    ("tau_f = 0.1026967946", "tau_f = 40.0", "long.tau_f: must be < tau_x (eq. 5: tau_x > tau_f), got tau_f=40 >= "
                                             "tau_x=36.588"),
    ("stiffness = 1018.138658  # N/m\ngap", "stiffness = -5.0\ngap", "long.stiffness: must be > 0 (eq. 5), got -5"),
    ("gap = 0.0", "gap = -0.5", "long.gap: must be >= 0, got -0.5 m"),
])
def test_si_model_file_errors_quote_the_file_values(tmp_path, capsys, old, new, needle):
    text = TWO_ROD_SI.read_text()
    assert old in text
    model = write(tmp_path, "si.toml", text.replace(old, new, 1))
    expect_refusal(["simulate", model, "--out", tmp_path / "o"], capsys, needle)


def test_fit_dt_is_in_the_model_file_units(tmp_path):
    # the same step given in s to an SI file and dimensionless to its twin: the same fit
    import dataclasses

    import fraccrash as fc

    si = fc.load_model(TWO_ROD_SI)
    twin = write(tmp_path, "twin.toml", fc.dump_model(dataclasses.replace(si, units=None)))
    docs = []
    for model, dt in ((TWO_ROD_SI, 2e-4 * si.units.time), (twin, 2e-4)):
        out = tmp_path / f"f{len(docs)}"
        assert main(["fit", "--model", str(model), "--data", "paper:table2", "--free", "short.tau_x", "--starts",
                     "1", "--dt", repr(dt), "--out", str(out)]) == 0
        import json

        docs.append(json.loads((out / "fit.json").read_text()))
    assert docs[0]["dt"] == pytest.approx(2e-4, rel=1e-12) and docs[1]["dt"] == pytest.approx(2e-4, rel=1e-12)
    assert docs[0]["params"]["short.tau_x"] == pytest.approx(docs[1]["params"]["short.tau_x"], rel=1e-9)


# model file encodings
def test_utf8_bom_is_accepted(tmp_path, capsys):
    model = tmp_path / "bom.toml"
    model.write_bytes(b"\xef\xbb\xbf" + ONE_ROD.read_bytes())
    assert main(["simulate", str(model), "--dt", "1e-3", "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "summary.json").exists()


def test_a_model_file_that_is_not_utf8_is_named(tmp_path, capsys):
    model = write(tmp_path, "latin.toml", ONE_ROD.read_text().replace("# The paper's", "# Le modèle du"),
                  encoding="utf-16")
    expect_refusal(["simulate", model, "--out", tmp_path / "o"], capsys, str(model), "not UTF-8")


# rod names whose columns would collide
@pytest.mark.parametrize("second", ["long_N"])
def test_colliding_rod_names_are_refused_at_load(tmp_path, capsys, second):
    text = TWO_ROD.read_text().replace('name = "short"', f'name = "{second}"')
    model = write(tmp_path, "collide.toml", text)
    expect_refusal(["simulate", model, "--out", tmp_path / "o"], capsys, "rods.name", "f_long_N")
    expect_refusal(["atlas", model, "--vary", "friction.mu=0:1:2", "--out", tmp_path / "a"], capsys, "rods.name")


# crash-test files
def _iso_mme_with_a_duplicated_code(tmp_path: Path) -> Path:
    from fraccrash.pulse import iso_mme_files

    t = np.arange(1200) * 1e-4
    a = np.where(t < 0.08, -200 * np.sin(np.pi * t / 0.08), 0.0)
    files = iso_mme_files(t, a, v0=10.0, mass=1000.0)
    root = tmp_path / "test"
    for rel, data in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    chn = next((root / "Channel").glob("*.chn"))
    data = next((root / "Channel").glob("*.001"))
    data.with_suffix(".002").write_bytes(data.read_bytes())
    text = chn.read_text(encoding="iso-8859-1")
    line = next(x for x in text.splitlines() if x.startswith("Name of channel 001"))
    text = text.replace("Number of channels          :1", "Number of channels          :2")
    text = text.replace(line, line + "\n" + line.replace("001", "002", 1))
    chn.write_text(text, encoding="iso-8859-1")
    return root


def test_iso_mme_duplicated_channel_code_is_named(tmp_path, capsys):
    root = _iso_mme_with_a_duplicated_code(tmp_path)
    expect_refusal(["pulse", root, "--out", tmp_path / "o"], capsys, "listed twice", "channels 001 and 002")


def test_a_late_t0_is_blamed_not_the_sign(tmp_path, capsys):
    argv = commands(tmp_path)["pulse"]
    line = expect_refusal([*argv, "--t0", "0.05", "--out", tmp_path / "o"], capsys, "--t0", "0.05 s")
    assert "sign" not in line


# -- what a shell user sees ----------------------------------------------------------------------------------
@pytest.mark.parametrize("argv,needle", [
    (["reproduce", "--out", "/proc/x"], "--out"),
    (["fit", "--model", str(TWO_ROD), "--data", "paper:table1", "--free", "long.tau_x", "--seed", "-1"], "--seed"),
    (["atlas", str(TWO_ROD), "--vary", "friction.mu=0:1:2", "--scheduler", "notanaddress", "--out", "x"],
     "--scheduler"),
    (["stiff"], "overflowed"),
])
def test_in_a_subprocess_there_is_one_line_and_no_traceback(tmp_path, argv, needle):
    if argv == ["stiff"]:
        model = write(tmp_path.parent, "stiff.toml", ONE_ROD.read_text().replace("eps = 1.0", "eps = 1e200"))
        argv = ["simulate", str(model), "--scheme", "paper", "--dt", "1e-3", "--out", "o"]
    proc = subprocess.run([sys.executable, "-m", "fraccrash", *argv], capture_output=True, text=True, cwd=tmp_path,
                          timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    lines = errors_only(proc.stderr)
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "pulse"])  # pulse runs no scheme
def test_an_unknown_scheme_names_the_flag(tmp_path, capsys, command):
    argv = commands(tmp_path)[command]
    flag = "--schemes" if command == "compare" else "--scheme"
    expect_refusal([*argv, flag, "rk4", "--out", tmp_path / "o"], capsys, f"{flag}: unknown scheme 'rk4'")


# -- found by a tester on inputs no case above held (stop 16) -------------------------------------------------
SI_HEAD = """
[units]
system = "SI"
mass = 1000.0
v0 = {v0}
g = {g}

[simulation]
t_end = 0.15
dt = 1e-4

[[rods]]
name = "long"
alpha = 0.5
tau_x = 1.0
tau_f = 0.1
stiffness = 1e5
gap = 0.0
"""


@pytest.mark.parametrize("v0, g, field", [(1e-200, 9.81, "units.v0"), (1e-300, 9.81, "units.v0"),
                                          (1e200, 9.81, "units.v0"), (9.7, 1e300, "units.g"),
                                          (9.7, 1e-300, "units.g")])
def test_si_scales_that_vanish_or_overflow_are_refused(tmp_path, capsys, v0, g, field):
    f = write(tmp_path, "m.toml", SI_HEAD.format(v0=v0, g=g))
    expect_refusal(["simulate", f, "--out", tmp_path / "o"], capsys, field, "overflows")


def test_a_device_or_an_empty_path_is_not_read_as_a_model_file(tmp_path, capsys):
    expect_refusal(["simulate", "/dev/zero", "--out", tmp_path / "o"], capsys, "/dev/zero", "not a regular file")
    expect_refusal(["simulate", "", "--out", tmp_path / "o"], capsys, "empty path")
    big = write(tmp_path, "big.toml", "# " + "x" * 1_100_000 + "\n")
    expect_refusal(["simulate", big, "--out", tmp_path / "o"], capsys, "big.toml", "at most")


def test_friction_that_never_acts_needs_no_mu(tmp_path, capsys):
    f = write(tmp_path, "m.toml", NO_FRICTION + '\n[friction]\nactive = "never"\n')
    assert main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 0
    g = write(tmp_path, "g.toml", NO_FRICTION + '\n[friction]\nactive = "never"\nmu = 1.0\n')
    expect_refusal(["simulate", g, "--out", tmp_path / "o2"], capsys, "friction.mu", "no effect")


@pytest.mark.parametrize("scale", [1e20, 1e300])
def test_a_pulse_that_rebounds_faster_than_it_hit_is_refused(tmp_path, capsys, scale):
    """A rebound above v0 (restitution > 1) creates energy: the unit or scale is wrong (it divided by zero in
    the OLC before)."""
    pulse = write(tmp_path, "p.csv", "time_s,accel_m_s2\n" + "".join(
        f"{k * 1e-4:.4f},{-200 * scale * np.sin(np.pi * k / 800) if k < 800 else 0.0:.6g}\n" for k in range(1200)))
    expect_refusal(["pulse", pulse, "--v0", "10", "--out", tmp_path / "o"], capsys, "--unit", "faster than the impact")


def test_an_atlas_over_three_hundred_decades_draws(tmp_path, capsys):
    """Its cells' outer edges (1e-450, 1e450) were 0 and inf: a traceback after atlas.csv was written. (The
    figure it now draws shows only 1 ... 10 of that axis, a known defect noted in docs/atlas.md; an axis over
    200 decades draws right.)"""
    code = main(["atlas", str(TWO_ROD), "--vary", "long.eps=1e-300:1e300:3", "--log", "long.eps", "--dt", "1e-3",
                 "--no-progress", "--out", str(tmp_path / "o")])
    assert code == 0 and (tmp_path / "o" / "atlas.png").stat().st_size > 1000


def test_an_option_given_twice_is_refused(tmp_path, capsys):
    """argparse kept the last of two values silently (--dt 1e-4 --dt 1e-3 ran at 1e-3)."""
    expect_refusal(["simulate", ONE_ROD, "--dt", "1e-4", "--dt", "1e-3", "--out", tmp_path / "o"], capsys,
                   "--dt", "given twice")
    fit = ["fit", "--model", ONE_ROD, "--data", "paper:table1", "--free", "rod.tau_x", "--out", tmp_path / "o"]
    expect_refusal(fit + ["--bound", "rod.tau_x=1:100", "--bound", "rod.tau_x=2:50"], capsys, "--bound", "twice")
    expect_refusal(["atlas", TWO_ROD, "--vary", "long.eps=1:2:2", "--log", "long.eps", "--log", "long.eps",
                    "--out", tmp_path / "o"], capsys, "--log", "twice")


def test_a_negative_bound_of_a_positive_parameter_is_refused_not_raised(tmp_path, capsys):
    expect_refusal(["fit", "--model", ONE_ROD, "--data", "paper:table1", "--free", "rod.tau_x", "--bound",
                    "rod.tau_x=-1:100", "--out", tmp_path / "o"], capsys, "--bound", "rod.tau_x", "> 0")


@pytest.mark.parametrize("flag, value", [("--cfc", "60"), ("--v0", "10"), ("--mass", "1000"), ("--channel", "X"),
                                         ("--unit", "g")])
def test_pulse_options_on_a_table_are_refused(tmp_path, capsys, flag, value):
    expect_refusal(["fit", "--model", ONE_ROD, "--data", "paper:table1", "--free", "rod.tau_x", flag, value,
                    "--out", tmp_path / "o"], capsys, flag, "no effect")


def test_more_jobs_than_cpus_are_refused_not_lowered(tmp_path, capsys):
    expect_refusal(["reproduce", "--jobs", str((os.cpu_count() or 1) + 1), "--out", tmp_path / "o"], capsys,
                   "--jobs", "at most")


@pytest.mark.parametrize("line, field", [("# v0_m_s: -15.611", "v0_m_s"), ("# v0_m_s: nan", "v0_m_s"),
                                         ("# mass_kg: 0", "mass_kg"), ("# v0_m_s: 15.6\n# v0_m_s: 15.7", "v0_m_s")])
def test_a_pulse_files_own_fields_are_named_when_wrong(tmp_path, capsys, line, field):
    """They were taken for missing (nan), or named --v0 / --mass, options nobody gave; a second value was
    dropped."""
    head = line + "\n" + ("# mass_kg: 1000\n" if field != "mass_kg" else "# v0_m_s: 15.6\n")
    pulse = write(tmp_path, "p.csv", head + "time_s,accel_g\n" + "".join(
        f"{k * 1e-4:.4f},{-20 * np.sin(np.pi * k / 800) if k < 800 else 0.0:.6f}\n" for k in range(1200)))
    err = expect_refusal(["pulse", pulse, "--out", tmp_path / "o"], capsys, field, "p.csv")
    assert "--v0" not in err and "--mass" not in err


def test_an_atlas_whose_t_end_fails_every_point_is_refused(tmp_path, capsys):
    """--t-end before the short rod's engage_time wrote a grid of error rows and exited 0."""
    expect_refusal(["atlas", TWO_ROD, "--vary", "friction.mu=0:1:2", "--t-end", "0.01", "--out", tmp_path / "o"],
                   capsys, "short.engage_time", "t_end")


@pytest.mark.parametrize("argv, flag", [
    (["compare", TWO_ROD, "--schemes", "paper,"], "--schemes"),
    (["compare", TWO_ROD, "--schemes", "paper,,gl"], "--schemes"),
    (["compare", TWO_ROD, "--schemes", "paper,paper"], "--schemes"),
    (["compare", TWO_ROD, "--dt", "1e-4,1e-4"], "--dt"),
    (["fit", "--model", ONE_ROD, "--data", "paper:table1", "--free", "rod.tau_x,"], "--free"),
])
def test_list_options_refuse_empty_and_repeated_items(tmp_path, capsys, argv, flag):
    """Empty items were dropped and a repeated scheme collapsed, while a repeated dt ran twice."""
    expect_refusal([*argv, "--out", tmp_path / "o"], capsys, flag)


def test_a_run_that_diverges_without_overflowing_is_refused(tmp_path, capsys):
    """pt2 at eps = 1e200 wrote v = -6.7e14 from an impact speed of 1, with only an invariant warning (gl and
    paper overflow there and were refused)."""
    f = write(tmp_path, "m.toml", NO_FRICTION.replace("eps = 1.0", "eps = 1e200"))
    expect_refusal(["simulate", f, "--out", tmp_path / "o"], capsys, "long.eps", "|v| > 1000")


def test_a_sliders_hardening_is_varied_with_or_without_a_given_one(tmp_path, capsys):
    """It was refused as "no slider" when the file gave the rod a yield_force but no hardening, and when the
    yield force was varied in the same atlas."""
    assert main(["atlas", str(TWO_ROD), "--vary", "short.yield_force=20:60:2", "--vary", "short.hardening=0:5:2",
                 "--dt", "1e-3", "--no-progress", "--out", str(tmp_path / "o")]) == 0
    rows = (tmp_path / "o" / "atlas.csv").read_text().splitlines()
    assert len(rows) == 5 and all(",unfinished," in r for r in rows[1:])
    capsys.readouterr()


def test_an_si_value_whose_dimensionless_one_overflows_is_named_by_its_own_field(tmp_path, capsys):
    """stiffness = 1e308 N/m was reported as "long.eps: must be finite, got inf" (no eps in an SI file)."""
    f = write(tmp_path, "m.toml", SI_HEAD.format(v0=9.7, g=9.81).replace("stiffness = 1e5", "stiffness = 1e308"))
    err = expect_refusal(["simulate", f, "--out", tmp_path / "o"], capsys, "long.stiffness", "double precision")
    assert "eps" not in err
