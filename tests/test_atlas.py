"""Impact-script atlas (issue 6): grids, rows, scripts against independent physics, the three execution
paths, the resumable store (kill -9 included) and the CLI's handling of bad or changed arguments."""

from __future__ import annotations

import csv
import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import fraccrash as fc
from fraccrash import atlas, executor
from fraccrash.cli import main
from fraccrash.errors import InputError
from fraccrash.progress import Progress

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TWO_ROD = EXAMPLES / "paper-two-rod-fractional.toml"
ONE_ROD = EXAMPLES / "paper-one-rod.toml"


def read_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# -- grid -------------------------------------------------------------------------------------------------
def test_linear_and_log_axes_hold_the_closed_form_values():
    a = atlas.parse_vary("friction.mu=0:10:6")
    assert a.values().tolist() == pytest.approx([0, 2, 4, 6, 8, 10], abs=1e-15)
    g = atlas.parse_vary("short.tau_f = 1e-4:1e-2:3", log=True)
    assert g.name == "short.tau_f" and g.values() == pytest.approx([1e-4, 1e-3, 1e-2], rel=1e-12)
    assert atlas.parse_vary("long.alpha=0.5:0.5:1").values().tolist() == [0.5]


@pytest.mark.parametrize("text", ["friction.mu", "friction.mu=0:1", "friction.mu=a:1:3", "friction.mu=0:1:0",
                                  "friction.mu=0:1:2.5", "friction.mu=0:inf:3", "friction.mu=0:1:1"])
def test_bad_vary_syntax_is_an_input_error(text):
    with pytest.raises(InputError, match="^vary: "):
        atlas.parse_vary(text)


def test_spec_rejects_unknown_repeated_and_too_many_parameters(two_rod):
    bad = [(["nope.alpha=0:1:2"], [], "^vary: "), (["friction.mu=0:1:2", "friction.mu=1:2:2"], [], "repeated"),
           (["short.gap=0:1:2"], [], "short.gap has no effect: rod 'short' is engaged by engage_time"),
           ([f"{n}=0.1:0.2:2" for n in ("long.alpha", "short.alpha", "long.eps", "short.eps")], [], "1 to 3"),
           (["friction.mu=0:1:2"], ["long.alpha"], "^log: "), (["friction.mu=0:1:2"], ["friction.mu"], "START")]
    for vary, log, match in bad:
        with pytest.raises(InputError, match=match):
            atlas.make_spec(two_rod, vary, log)


def test_grid_order_is_c_order_and_columns_follow_the_issue(two_rod):
    spec = atlas.make_spec(two_rod, ["friction.mu=0:1:2", "short.engage_time=0.01:0.03:3"])
    pts = [spec.point(i) for i in range(spec.size)]
    got = np.array([(p["friction.mu"], p["short.engage_time"]) for p in pts])
    np.testing.assert_allclose(got, [(0, 0.01), (0, 0.02), (0, 0.03), (1, 0.01), (1, 0.02), (1, 0.03)], atol=1e-15)
    assert spec.columns() == ["friction.mu", "short.engage_time", "script", "t_contact_long", "t_contact_short",
                              "t_approach_end", "t_separation_long", "t_separation_short", "t_capture",
                              "t_impact_end", "max_crush", "t_max_crush", "v_final", "t_final", "invariants", "error"]
    assert spec.model_point() == {"friction.mu": 2.723, "short.engage_time": 0.046}


# -- rows and scripts against physics that does not use our code ------------------------------------------
def test_huge_friction_captures_at_the_end_of_the_approach(two_rod):
    # During the approach the compression only grows, so a Zener rod's force is at most its glassy modulus
    # eps tau_x / tau_f (the relaxation modulus at t = 0+, which only decreases) times its compression, and the
    # compression is at most t_end * v0 = 0.151. Net force <= (36.696/0.103 + 98.373/1e-4) * 0.151 < 1.5e5:
    # with mu = 1e7 the Coulomb law (14) holds the block at v = 0, so there is no rebound.
    spec = atlas.make_spec(two_rod, ["friction.mu=1e7:1e7:1"])
    row = atlas.evaluate_point(spec, 0)
    assert row["script"] == "capture-approach" and row["error"] == ""
    assert row["t_capture"] == pytest.approx(row["t_approach_end"]) and row["t_impact_end"] == row["t_capture"]
    assert row["v_final"] == 0.0 and row["t_separation_long"] is None and row["t_separation_short"] is None
    assert row["t_contact_short"] == pytest.approx(0.046)  # engaged by time, as in the model file


def test_one_rod_without_friction_separates_as_the_closed_form_says():
    # No friction: at v = 0 the compressed rod pushes (f > 0) and nothing can hold the block (capture needs
    # |f| <= mu = 0), so it moves back and the rod leaves the wall when its force returns to 0: separation,
    # with 0 < |v_final| < 1 since a Zener rod with tau_x > tau_f dissipates. For alpha = 1 the contact phase
    # is the linear ODE solved in closed form by the matrix exponential (references.hybrid_ode.one_rod_expm):
    # separation is the first positive root of f(t).
    from references.hybrid_ode import one_rod_expm

    model = fc.load_model(ONE_ROD)
    spec = atlas.make_spec(model, ["rod.alpha=1:1:1", "rod.tau_f=0.02:0.5:3"], t_end=1.0, dt=1e-4)
    for i in range(spec.size):
        row = atlas.evaluate_point(spec, i)
        p = spec.point(i)
        eps, tau_x, tau_f = model.rods[0].eps, model.rods[0].tau_x, p["rod.tau_f"]
        def f(t, eps=eps, tau_x=tau_x, tau_f=tau_f):
            return one_rod_expm(t, eps, tau_x, tau_f)[2]

        ts = np.linspace(1e-6, 1.0, 201)
        k = int(np.argmax(f(ts) < 0))
        t_sep = brentq(f, ts[k - 1], ts[k], xtol=1e-14)
        v_sep = one_rod_expm(t_sep, eps, tau_x, tau_f)[1]
        assert row["script"] == "separation"
        # measured (pt2, dt = 1e-4): |t error| <= 1.3e-7, |v error| <= 2.8e-7
        assert row["t_separation_rod"] == pytest.approx(t_sep, abs=4e-7)
        assert row["t_impact_end"] == pytest.approx(t_sep, abs=4e-7)
        assert -1 < row["v_final"] < 0 and row["v_final"] == pytest.approx(v_sep, abs=1e-6)


def test_all_four_scripts_of_a_classical_two_rod_atlas_match_an_independent_solver(tmp_path):
    # Standard Zener rods (alpha = 1) have a piecewise-smooth ODE model, solved independently (scipy event
    # location, tests/references/hybrid_ode.py). Over mu this model goes through all four scripts; the points are
    # >= 0.05 in mu from the reference solver's script boundaries (0.10-0.15, 0.45-0.50, 0.90-0.95).
    from references.hybrid_ode import reference_solution
    from references.scripts import reference_script

    rods = [dict(name="long", alpha=1.0, eps=1.0, tau_x=1.0, tau_f=0.1, gap=0.0),
            dict(name="short", alpha=1.0, eps=2.0, tau_x=1.0, tau_f=0.05, engage_time=0.5)]
    text = "[simulation]\nt_end = 20.0\ndt = 1e-3\n\n[friction]\nmu = 0.0\nactive = \"after-approach\"\n"
    for r in rods:
        text += "\n[[rods]]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in r.items())
    path = tmp_path / "classical.toml"
    path.write_text(text)
    out = tmp_path / "atlas"
    assert main(["atlas", str(path), "--vary", "friction.mu=0:1.2:4", "--out", str(out), "--no-progress"]) == 0
    rows = read_rows(out / "atlas.csv")
    scripts = []
    for row in rows:
        mu = float(row["friction.mu"])
        ref = reference_solution([{k: v for k, v in r.items() if k != "name"} for r in rods], mu,
                                 "after-approach", 20.0, t_eval=np.array([0.0]))
        scripts.append(row["script"])
        assert row["script"] == reference_script(ref.events)[0], mu
        assert float(row["t_contact_short"]) == pytest.approx(0.5)
        # measured (pt2, dt = 1e-3): approach end 2.2e-7, impact end <= 2.4e-6
        assert float(row["t_approach_end"]) == pytest.approx(ref.first("approach-end"), abs=7e-7)
        end = ref.first("capture") if ref.first("capture") is not None else max(e.t for e in ref.events)
        assert float(row["t_impact_end"]) == pytest.approx(end, abs=7e-6)
    assert scripts == ["separation", "capture-rebound-partial", "capture-rebound-all", "capture-approach"]


def test_inadmissible_points_give_error_rows_and_the_sweep_goes_on(tmp_path):
    # short.tau_x = 98.373: tau_f = 100 and 150 break eq. (5) (tau_x > tau_f); engage_time 0.2 >= t_end = 0.151.
    out = tmp_path / "atlas"
    rc = main(["atlas", str(TWO_ROD), "--vary", "short.tau_f=50:150:3", "--vary", "short.engage_time=0.046:0.2:2",
               "--out", str(out), "--no-progress"])
    assert rc == 0
    rows = read_rows(out / "atlas.csv")
    assert len(rows) == 6
    good = [r for r in rows if float(r["short.tau_f"]) == 50 and float(r["short.engage_time"]) < 0.151]
    assert len(good) == 1 and good[0]["error"] == "" and good[0]["script"] != ""
    for r in rows:
        if r is good[0]:
            continue
        assert r["script"] == "" and r["error"] != "" and r["max_crush"] == "" and r["t_final"] == ""
        if float(r["short.tau_f"]) > 98.373:
            assert "tau_f" in r["error"] and "tau_x" in r["error"]
        else:
            assert "engage_time" in r["error"]
    table = atlas.read_atlas(out / "atlas.csv")
    assert table.counts()[atlas.ERROR_SCRIPT] == 5


# -- the three execution paths ----------------------------------------------------------------------------
GRID = ["--vary", "friction.mu=0:10:6", "--vary", "short.engage_time=0:0.4:6", "--t-end", "0.3",
        "--batch-size", "3", "--no-progress"]


@pytest.fixture(scope="module")
def in_process_atlas(tmp_path_factory):
    out = tmp_path_factory.mktemp("inproc") / "atlas"
    assert main(["atlas", str(TWO_ROD), *GRID, "--out", str(out)]) == 0
    data = (out / "atlas.csv").read_bytes()
    rows = read_rows(out / "atlas.csv")
    # the grid covers several scripts and inadmissible points (engage_time >= t_end)
    assert len({r["script"] for r in rows}) >= 4 and any(r["error"] for r in rows)
    return data


def test_process_pool_gives_the_same_atlas(in_process_atlas, tmp_path):
    out = tmp_path / "atlas"
    assert main(["atlas", str(TWO_ROD), *GRID, "--workers", "2", "--out", str(out)]) == 0
    assert (out / "atlas.csv").read_bytes() == in_process_atlas


def test_dask_cluster_gives_the_same_atlas(in_process_atlas, tmp_path, capsys):
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                      scheduler_port=0, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        out = tmp_path / "atlas"
        assert main(["atlas", str(TWO_ROD), *GRID, "--scheduler", address, "--out", str(out)]) == 0
    assert "Dask cluster" in capsys.readouterr().err
    assert (out / "atlas.csv").read_bytes() == in_process_atlas


def test_unreachable_scheduler_is_an_input_error():
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(InputError, match="^scheduler: no Dask scheduler answers at"):
        executor.make_executor(scheduler=f"tcp://127.0.0.1:{port}", connect_timeout=1.0)


# -- resumable store ----------------------------------------------------------------------------------------
# Small and coarse, so the test runs in seconds with the compiler and in about a minute without it.
KILL_GRID = ["--vary", "friction.mu=0:10:10", "--vary", "short.engage_time=0:0.1:8", "--batch-size", "4",
             "--dt", "1e-3"]
KILL_AFTER = 20   # points on disk when the first run is killed

# The first run, through the library: after KILL_AFTER points are on disk its progress callback says
# so (a marker file) and blocks, so the kill comes at a known state, however fast or slow the machine
# or the kernels (NUMBA_DISABLE_JIT=1) are: the test waits for an event, not for a time.
FIRST_RUN = """
import sys, time
from pathlib import Path
import fraccrash as fc
from fraccrash import atlas, executor
model_path, out, marker, after = sys.argv[1], sys.argv[2], Path(sys.argv[3]), int(sys.argv[4])
spec = atlas.make_spec(fc.load_model(model_path), ["friction.mu=0:10:10", "short.engage_time=0:0.1:8"], dt=1e-3)

def hold(p):
    if p.done >= after:
        marker.write_text(str(p.done))
        while True:
            time.sleep(60)

with executor.make_executor(workers=2) as handle:
    atlas.run_atlas(spec, out, executor=handle, batch_size=4, progress=hold)
"""


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc; empty elsewhere)."""
    out = []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}").exists() and "Z" not in Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1][:3]


def test_kill_9_part_way_then_resume_computes_only_the_missing_points(tmp_path, capsys, two_rod):
    out = tmp_path / "atlas"
    marker = tmp_path / "held"
    proc = subprocess.Popen([sys.executable, "-c", FIRST_RUN, str(TWO_ROD), str(out), str(marker), str(KILL_AFTER)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    partial = out / "partial.csv"
    workers: list[int] = []
    try:
        # no timing: wait for the marker (the generous limit only guards against a hang)
        deadline = time.monotonic() + 600
        while not marker.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None and marker.exists(), proc.stderr.read().decode() if proc.poll() is not None else ""
        held = int(marker.read_text())
        workers = _children(proc.pid)
        assert len(workers) >= 2  # the pool's workers (and multiprocessing's resource tracker)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stderr.close()
    # the pool's workers notice that their parent is gone and end (a killed run leaves no orphans)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.05)
    orphans = [p for p in workers if _alive(p)]
    for p in orphans:
        os.kill(p, signal.SIGKILL)
    assert not orphans
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "atlas.csv").exists()
    before = {int(r["index"]): r for r in read_rows(partial)}
    total = 10 * 8
    assert len(before) == held and KILL_AFTER <= held < total
    with open(partial, "ab") as fh:  # what a kill inside a write could leave: a line without its end
        fh.write(b"79,9.5,0.1,separ")
    capsys.readouterr()
    assert main(["atlas", str(TWO_ROD), *KILL_GRID, "--out", str(out), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert f"({held} already on disk, {total - held} computed" in err
    rows = read_rows(out / "atlas.csv")
    assert len(rows) == total
    spec = atlas.make_spec(two_rod, KILL_GRID[1:4:2], dt=1e-3)
    names = spec.names
    # every point exactly once, in grid order, and the rows from before the kill unchanged
    np.testing.assert_allclose([[float(r[n]) for n in names] for r in rows],
                               [list(spec.point(i).values()) for i in range(total)], rtol=1e-11, atol=1e-15)
    for i, r in before.items():
        assert rows[i] == {k: v for k, v in r.items() if k != "index"}
    # rows computed before and after the kill agree with a fresh evaluation
    for i in sorted({0, min(before), max(before), total - 1, 37, 61}):
        fresh = atlas.format_row(spec, atlas.evaluate_point(spec, i))
        assert list(rows[i].values()) == fresh
    # a third run finds everything on disk and computes nothing
    assert main(["atlas", str(TWO_ROD), *KILL_GRID, "--out", str(out), "--no-progress"]) == 0
    assert f"({total} already on disk, 0 computed" in capsys.readouterr().err


def test_changed_arguments_against_an_existing_dir_exit_2_and_change_nothing(tmp_path, capsys):
    out = tmp_path / "atlas"
    base = ["atlas", str(TWO_ROD), "--vary", "friction.mu=0:8:3", "--out", str(out), "--no-progress"]
    assert main(base) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    changes = [(["--vary", "friction.mu=0:8:4"], "axes"), (["--t-end", "0.2"], "t_end"),
               (["--dt", "2e-4"], "dt"), (["--scheme", "paper"], "scheme")]
    for extra, what in changes:
        capsys.readouterr()
        argv = base[:3] + extra[1:] + base[4:] if extra[0] == "--vary" else base + extra
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "different arguments" in err and f"({what} differ" in err
    other = out.parent / "other.toml"
    other.write_text(TWO_ROD.read_text().replace("alpha = 0.328", "alpha = 0.33"))
    assert main(["atlas", str(other), *base[2:]]) == 2
    assert "(model differ" in capsys.readouterr().err
    # run settings count once, wherever they are given: t_end in the file is t_end, not a new model
    other.write_text(TWO_ROD.read_text().replace("t_end = 0.151", "t_end = 0.2"))
    assert main(["atlas", str(other), *base[2:]]) == 2
    assert "(t_end differ)" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # execution options are not part of the run's identity
    assert main(base + ["--batch-size", "1"]) == 0


def test_bad_input_leaves_no_files(tmp_path, capsys):
    out = tmp_path / "atlas"
    for extra in (["--vary", "long.nope=0:1:2"], ["--vary", "friction.mu=0:1:2", "--log", "friction.mu"],
                  ["--vary", "friction.mu=0:1:2", "--dt", "1"], ["--vary", "friction.mu=0:1:2", "--workers", "0"],
                  ["--vary", "friction.mu=0:1:2", "--batch-size", "0"]):
        assert main(["atlas", str(TWO_ROD), *extra, "--out", str(out)]) == 2
        assert capsys.readouterr().err.startswith("fraccrash: error:")
        assert not out.exists()
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["atlas", str(TWO_ROD), "--vary", "friction.mu=0:1:2", "--out", str(out)]) == 2
    assert "holds files that fraccrash atlas does not write (notes.txt)" in capsys.readouterr().err
    assert os.listdir(out) == ["notes.txt"]


def test_progress_reports_rate_and_time_remaining(two_rod, tmp_path):
    spec = atlas.make_spec(two_rod, ["friction.mu=0:10:40"])
    seen: list[Progress] = []
    run = atlas.run_atlas(spec, tmp_path / "a", batch_size=8, progress=seen.append)
    assert [p.done for p in seen] == [0, 8, 16, 24, 32, 40] and seen[0].eta is None
    assert all(p.total == 40 and p.to_compute == 40 for p in seen)
    mid = seen[3]
    assert mid.rate > 0 and mid.eta == pytest.approx((40 - mid.computed) / mid.rate)
    assert seen[-1].eta == 0 and run.computed == 40 and run.resumed == 0


# -- figures -------------------------------------------------------------------------------------------------
def test_one_and_three_parameter_atlases_draw_their_figures(tmp_path, two_rod):
    from fraccrash.plotting import atlas as atlas_plots

    out = tmp_path / "a3"
    assert main(["atlas", str(TWO_ROD), "--vary", "friction.mu=1:8:3", "--log", "friction.mu", "--vary",
                 "short.engage_time=0.03:0.06:2", "--vary", "long.alpha=0.3:0.4:2", "--out", str(out),
                 "--no-progress"]) == 0
    assert (out / "atlas.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    spec = atlas.make_spec(two_rod, ["friction.mu=0:10:5"], t_end=0.6)
    table = atlas.run_atlas(spec, tmp_path / "a1").table
    fig = atlas_plots.atlas_figure(spec, table, title="t")
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    counts = table.counts()
    for script, n in counts.items():
        assert f"{script} ({100 * n / 5:.1f} %)" in labels
    assert "model file: friction.mu = 2.723" in labels
    assert fig.axes[-1].get_xlabel() == "friction.mu" and fig.axes[0].get_ylabel().startswith("max crush")


def test_atlas_rows_name_violated_invariants(tmp_path):
    # gl on a very stiff rod creates energy (the run is outside the scheme's range at this dt); the atlas
    # row must say so, and an ordinary point must not
    model = fc.model_from_dict({"simulation": {"t_end": 0.3, "dt": 1e-4, "scheme": "gl"},
                                "rods": [{"name": "r0", "alpha": 0.5, "tau_x": 2.0, "tau_f": 0.1, "eps": 1.0,
                                          "gap": 0.0}]})
    spec = atlas.make_spec(model, ["r0.eps=1:1e8:2"])
    rows = [atlas.evaluate_point(spec, i) for i in range(spec.size)]
    assert rows[0]["invariants"] == ""
    assert "energy_created" in rows[1]["invariants"].split()


def _row_from_result(spec, index):
    """An atlas row built from simulate()'s SimulationResult (its energy, invariants, event_time, max_crush and
    final): what evaluate_point, which reads the run's arrays instead, must give."""
    values = spec.point(index)
    row = dict.fromkeys(spec.columns()) | values | {"script": "", "invariants": "", "error": ""}
    try:
        model = spec.model.with_values(values)
        r = fc.simulate(model, scheme=spec.scheme, dt=spec.dt, t_end=spec.t_end)
    except InputError as exc:
        return row | {"error": " ".join(str(exc).split())}
    for name, arr in (("x", r.x), ("v", r.v), ("a", r.a), ("the kinetic energy", r.energy.kinetic),
                      ("the energy residual", r.energy.residual)):
        if not np.isfinite(arr).all():
            t_bad = float(r.t[np.flatnonzero(~np.isfinite(arr))[0]])
            return row | {"error": f"scheme {spec.scheme} overflowed: {name} is not finite from t = {t_bad:.6g} "
                                   "(parameters outside the range it can integrate at this dt)"}
    row |= {"script": r.script.value, "invariants": " ".join(c.name for c in r.invariants.checks if not c.ok)}
    for rod in model.rods:
        row[f"t_contact_{rod.name}"] = r.event_time("contact", rod.name)
        row[f"t_separation_{rod.name}"] = r.event_time("separation", rod.name)
    row |= {"t_approach_end": r.event_time("approach-end"), "t_capture": r.event_time("capture"),
            "t_impact_end": r.event_time("impact-end")}
    row["t_max_crush"], row["max_crush"] = r.max_crush
    row["t_final"], _, row["v_final"] = r.final
    return row


@pytest.mark.parametrize("case", ["fixed", "tolerance", "slider", "gl-stiff", "inadmissible", "overflow"])
def test_a_points_row_is_what_its_simulation_result_gives(case):
    examples = Path(__file__).resolve().parents[1] / "examples"
    base = fc.load_model(examples / "paper-two-rod-fractional.toml")
    vary = ["friction.mu=0.5:6:5", "short.engage_time=0.02:0.07:4"]
    scheme, dt = None, None
    if case == "tolerance":
        base = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, rtol=1e-6, atol=1e-6))
        dt = 1e-3
    elif case == "slider":
        long, short = base.rods
        base = dataclasses.replace(base, rods=(dataclasses.replace(long, yield_force=5.0, hardening=2.0),
                                               dataclasses.replace(short, yield_force=40.0)))
    elif case == "gl-stiff":
        base = fc.model_from_dict({"simulation": {"t_end": 0.3, "dt": 1e-4, "scheme": "gl"},
                                   "rods": [{"name": "r0", "alpha": 0.5, "tau_x": 2.0, "tau_f": 0.1, "eps": 1.0,
                                             "gap": 0.0}]})
        vary = ["r0.eps=1:1e8:4"]
    elif case == "inadmissible":
        vary = ["long.tau_f=1:60:5"]   # tau_f >= tau_x = 36.7 at the last two points
    elif case == "overflow":
        base = fc.load_model(examples / "paper-one-rod.toml")
        vary, scheme, dt = ["rod.eps=1:1e200:3"], "paper", 1e-3
    spec = atlas.make_spec(base, vary, scheme=scheme, dt=dt)
    rows = [atlas.evaluate_point(spec, i) for i in range(spec.size)]
    assert rows == [_row_from_result(spec, i) for i in range(spec.size)]
    if case in ("inadmissible", "overflow"):
        assert rows[-1]["error"] and not rows[0]["error"]
    if case == "gl-stiff":
        assert "energy_created" in rows[-1]["invariants"].split()
    if case == "slider":
        assert any(r["script"] for r in rows) and all(r["max_crush"] > 0 for r in rows)


# -- found by a tester (stop 16) ----------------------------------------------------------------------------
SMALL = ["--vary", "friction.mu=0:8:4", "--dt", "1e-3", "--no-progress"]


def _one_line_exit(argv, capsys, code, *needles):
    assert main([str(a) for a in argv]) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    for n in needles:
        assert n in err[0], err[0]


@pytest.mark.parametrize("damage", [b"\xff\xfe\x80garbage\n", b"xyz"])
def test_a_damaged_partial_line_is_named_whatever_it_holds(tmp_path, capsys, damage):
    """A non-UTF-8 line raised UnicodeDecodeError; a cell 'xyz' where a time belongs was copied into atlas.csv
    (and broke the figure) when the line had the right number of cells."""
    out = tmp_path / "a"
    assert main(["atlas", str(TWO_ROD), *SMALL, "--out", str(out)]) == 0
    (out / "atlas.csv").unlink()
    lines = (out / "partial.csv").read_bytes().splitlines(keepends=True)
    if damage == b"xyz":   # a well-formed line with one number replaced
        cells = lines[2].decode().rstrip("\n").split(",")
        cells[-4] = "xyz"
        lines[2] = (",".join(cells) + "\n").encode()
    else:
        lines.insert(2, damage)
    (out / "partial.csv").write_bytes(b"".join(lines))
    capsys.readouterr()
    _one_line_exit(["atlas", TWO_ROD, *SMALL, "--out", out], capsys, 2, "line 3 is damaged")


def test_a_leftover_manifest_temporary_does_not_block_the_run(tmp_path, capsys):
    out = tmp_path / "a"
    out.mkdir()
    (out / ".lock").touch()
    (out / ".manifest.json.abc123def456.tmp").write_text("x")   # a kill inside the first manifest write
    assert main(["atlas", str(TWO_ROD), *SMALL, "--out", str(out)]) == 0


def test_a_dask_scheduler_without_workers_is_refused_not_waited_on():
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", scheduler_port=0,
                      dashboard_address=None) as cluster:
        with pytest.raises(InputError, match="has no workers"):
            executor.make_executor(scheduler=cluster.scheduler_address, connect_timeout=5.0)
    with pytest.raises(InputError, match="must be a Dask scheduler address"):
        executor.check_scheduler_address("tcp://127.0.0.1:8786/", probe_timeout=None)


def test_a_dead_worker_is_one_line_not_the_pools_traceback(tmp_path, capsys, monkeypatch):
    """kill -9 (or the out-of-memory killer) on a pool worker raised BrokenProcessPool's traceback."""
    from concurrent.futures.process import BrokenProcessPool

    cli = sys.modules["fraccrash.cli"]
    build = cli.build_parser

    def dies(args):
        raise BrokenProcessPool("A process in the process pool was terminated abruptly")

    def parser_whose_commands_die():
        parser = build()
        for action in parser._subparsers._group_actions:
            for sub in action.choices.values():
                sub.set_defaults(func=dies)
        return parser
    monkeypatch.setattr(cli, "build_parser", parser_whose_commands_die)
    _one_line_exit(["atlas", TWO_ROD, *SMALL, "--out", tmp_path / "a"], capsys, 1, "worker process died", "resume")


def test_a_lone_string_for_vary_or_log_is_named():
    m = fc.load_model(TWO_ROD)
    with pytest.raises(InputError, match="^vary: must be a list"):
        atlas.make_spec(m, "friction.mu=0:1:3")
    with pytest.raises(InputError, match="^log: must be a list"):
        atlas.make_spec(m, ["friction.mu=0.1:1:3"], log="friction.mu")
