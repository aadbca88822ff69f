"""``fraccrash compare-models`` on NHTSA 7504 (issue 10, item 3) and its bad input (item 5).

What is checked against the data rather than against the fitter's own numbers: each table RMSE is
recomputed by simulating the written fitted-<model>.toml again at the data times, and the best model must
beat a constant-deceleration (straight line) fit of the same points by a factor 5.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.cli import main
from fraccrash.data import example_path, nhtsa_7504
from fraccrash.fit import model_series
from fraccrash.pulse import metrics_of, process
from fraccrash.pulse.comparison import CANDIDATES, comparison_data
from fraccrash.pulse.fitdata import fit_units

FLAGS = ["--time-column", "t_s", "--time-unit", "s", "--value-column", "accel_mps2", "--unit", "m/s^2",
         "--v0", str(56.2 / 3.6), "--mass", "1330"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp") / "out"
    return out, main(["compare-models", "--data", str(example_path()), "--out", str(out), "--starts", "3", *FLAGS])


@pytest.mark.slow
def test_compare_models_on_nhtsa_7504(run):
    out, code = run
    assert code == 0
    assert sorted(p.name for p in out.iterdir() if p.suffix != ".toml") == ["comparison.csv", "comparison.json",
                                                                            "fits.png", "force_crush.png"]
    doc = json.loads((out / "comparison.json").read_text())
    rows = doc["models"]
    assert [r["model"] for r in rows] == [c[0] for c in CANDIDATES]
    assert [r["k"] for r in rows] == [3, 4, 5, 6, 8, 10]
    assert len({r["n"] for r in rows}) == 1 and rows[0]["n"] == doc["n"] > 50   # the same residuals
    by = {r["model"]: r for r in rows}
    # two rods describe the car far better than one (the engine block engaging after ~27 ms)
    assert min(r["rmse_m_s"] for r in rows if r["rods"] == 2) < 0.5 * min(r["rmse_m_s"] for r in rows
                                                                            if r["rods"] == 1)
    best = min(rows, key=lambda r: r["aicc"])
    assert doc["best"] == best["model"] and best["rods"] == 2 and best["delta_aicc"] == 0.0
    # a nested model can be matched by its generalisation: never a clearly worse SSE (multi-start)
    for a, b in (("two rods, standard Zener", "two rods, Kelvin-Voigt"),
                 ("two rods, fractional Zener", "two rods, standard Zener")):
        assert by[a]["sse_m2_s2"] <= by[b]["sse_m2_s2"] * 1.02, (a, b)
    # the table against the data: re-simulate each fitted model at the data times
    pp = process(nhtsa_7504())
    m = metrics_of(pp)
    units = fit_units(pp, None, 1330.0)
    data = comparison_data(pp, m, units)
    t_s = data.t * units.time
    v = data.values * units.v0
    slope = np.polyfit(t_s, v, 1)   # constant deceleration: the crudest pulse model
    rmse_line = math.sqrt(np.mean((np.polyval(slope, t_s) - v) ** 2))
    for row in rows:
        slug = row["model"].replace(",", "").replace(" ", "-").lower()
        model = fc.load_model(out / f"fitted-{slug}.toml")
        y, _ = model_series(model, data.t, "velocity", dt=2.5e-4 / units.time)
        assert math.sqrt(np.mean((y * units.v0 - v) ** 2)) == pytest.approx(row["rmse_m_s"], rel=1e-3)
    assert best["rmse_m_s"] < 0.2 * rmse_line


def test_progress_line_per_fit(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["compare-models", "--data", str(example_path()), "--out", str(out), "--starts", "1",
                 "--spacing-ms", "2", *FLAGS]) == 0
    err = capsys.readouterr().err.splitlines()
    fits = [line for line in err if line.startswith("fit ")]
    assert [f.split(":")[0] for f in fits] == [f"fit {i}/6 {c[0]}" for i, c in enumerate(CANDIDATES, 1)]
    assert all("RMSE" in f and "AICc" in f for f in fits)


@pytest.mark.parametrize("args,message", [
    (["--mass", "-5"], "--mass: must be > 0"),
    (["--starts", "0"], "--starts: must be >= 1"),
    (["--spacing-ms", "0.01"], "--spacing-ms: must be at least the sample period"),
    (["--cfc", "90"], "--cfc: must be one of"),
])
def test_bad_input_exits_2(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    flags = list(FLAGS)
    if args[0] in flags:   # an option is given once (a second one is refused)
        k = flags.index(args[0])
        flags = flags[:k] + flags[k + 2:]
    argv = ["compare-models", "--data", str(example_path()), "--out", str(out), *flags, *args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert not out.exists()


def test_missing_mass_and_a_record_without_impact(tmp_path, capsys):
    f = tmp_path / "p.csv"
    f.write_text("time_s,accel_m_s2\n" + "".join(f"{i * 1e-4:.4f},0\n" for i in range(2000)))
    out = tmp_path / "out"
    assert main(["compare-models", "--data", str(f), "--out", str(out), "--v0", "15"]) == 2
    assert "--mass: the vehicle mass is unknown" in capsys.readouterr().err
    assert main(["compare-models", "--data", str(f), "--out", str(out), "--v0", "15", "--mass", "1000"]) == 2
    err = capsys.readouterr().err
    assert "no maximum crush" in err and err.count("\n") == 1
    assert not out.exists()


def test_a_zener_candidate_never_ends_above_the_kelvin_voigt_fit_it_contains(tmp_path, capsys):
    """A pulse made by two Kelvin-Voigt rods (simulated in SI, unfiltered): the Zener candidates (tau_f = 0 is
    Kelvin-Voigt) ended 3.6 and 2.8 times above the Kelvin-Voigt SSE, since they did not start from it and a
    start on tau_f's bound was moved inside before the search; each now ends at or below it."""
    from fraccrash.pulse.writers import write_result_csv

    m = fc.model_from_dict({"units": {"system": "SI", "mass": 1330.0, "v0": 15.611, "g": 9.81},
                            "simulation": {"t_end": 0.12, "dt": 1e-5},
                            "rods": [{"name": "r1", "alpha": 1.0, "tau_x": 0.004, "tau_f": 0.0,
                                      "stiffness": 3.0e5, "gap": 0.0},
                                     {"name": "r2", "alpha": 1.0, "tau_x": 0.002, "tau_f": 0.0,
                                      "stiffness": 1.2e6, "engage_time": 0.024}],
                            "friction": {"mu": 0.5, "active": "after-approach"}})
    write_result_csv(fc.simulate(m), tmp_path / "kv.csv")
    assert main(["compare-models", "--data", str(tmp_path / "kv.csv"), "--cfc", "none", "--starts", "2",
                 "--out", str(tmp_path / "o")]) == 0, capsys.readouterr().err
    rows = {r["model"]: r for r in json.loads((tmp_path / "o" / "comparison.json").read_text())["models"]}
    kv = rows["two rods, Kelvin-Voigt"]["sse_m2_s2"]
    for law in ("standard Zener", "fractional Zener"):
        assert rows[f"two rods, {law}"]["sse_m2_s2"] <= kv * (1 + 1e-9), law


@pytest.mark.parametrize("cfc, caveat", [([], True), (["--cfc", "none"], False)])
def test_filtered_data_against_unfiltered_models_is_a_stated_caveat(tmp_path, capsys, cfc, caveat):
    out = tmp_path / "o"
    assert main(["compare-models", "--data", str(example_path()), "--out", str(out), "--starts", "1",
                 "--spacing-ms", "2", *FLAGS, *cfc]) == 0
    doc = json.loads((out / "comparison.json").read_text())
    assert bool(doc["caveats"]) == caveat
    assert ("candidates are not" in capsys.readouterr().err) == caveat
