"""Rods that yield (issue 11) through model files, dotted names and the CLI: outputs, and bad input
(one line, exit 2, nothing written)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from fraccrash.cli import main
from fraccrash.data import Dataset
from fraccrash.errors import InputError
from fraccrash.fit import fit
from fraccrash.model import Model, Rod, Simulation
from fraccrash.modelfile import dump_model, load_model, model_from_dict
from fraccrash.atlas import make_spec
from fraccrash.units import SIUnits

GOOD = """
[simulation]
t_end = 0.3
dt = 1e-3

[[rods]]
name = "long"
alpha = 1.0
tau_x = 0.5
tau_f = 0.05
eps = 10.0
gap = 0.0
yield_force = 1.5
hardening = 2.0

[[rods]]
name = "short"
alpha = 0.9
tau_x = 0.8
tau_f = 0.1
eps = 20.0
gap = 0.05
yield_force = 2.0
"""


def test_simulate_writes_plastic_columns_and_permanent_crush(tmp_path, capsys):
    model = tmp_path / "m.toml"
    model.write_text(GOOD)
    out = tmp_path / "out"
    assert main(["simulate", str(model), "--out", str(out)]) == 0
    rows = list(csv.reader((out / "trajectory.csv").open()))
    assert rows[0][:8] == ["t", "x", "v", "a", "f_long", "f_short", "p_long", "p_short"]
    p = np.array([float(r[6]) for r in rows[1:]])
    assert p[-1] > 0 and np.all(np.diff(p) >= 0)
    s = json.loads((out / "summary.json").read_text())
    assert s["permanent_crush"]["rod"] == "long"
    assert s["permanent_crush"]["x"] == pytest.approx(p[-1], rel=1e-10)
    assert s["max_crush"]["x"] > s["permanent_crush"]["x"] > 0
    assert "yield" in [e["kind"] for e in s["events"]] and "yield-end" in [e["kind"] for e in s["events"]]
    assert s["energy"]["plastic"]["long"] > 0
    assert s["invariants"]["ok"]


BAD = [
    ("yield_force = 1.5", "yield_force = -1.0", "long.yield_force: must be > 0"),
    ("yield_force = 1.5", "yield_force = nan", "long.yield_force: must be finite"),
    ("hardening = 2.0", "hardening = -2.0", "long.hardening: must be >= 0"),
    ("hardening = 2.0", "hardening = nan", "long.hardening: must be finite"),
    ("yield_force = 2.0\n", "hardening = 2.0\n", "short.hardening: needs yield_force"),
    ("yield_force = 1.5", "yeild_force = 1.5", "long.yeild_force: unknown key"),
    ("dt = 1e-3", "dt = 1e-3\nscheme = \"paper\"", "long.yield_force: scheme 'paper' has no plastic slider"),
]


@pytest.mark.parametrize("old,new,message", BAD)
def test_bad_slider_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, old, new, message):
    assert old in GOOD
    model = tmp_path / "m.toml"
    model.write_text(GOOD.replace(old, new, 1))
    out = tmp_path / "out"
    assert main(["simulate", str(model), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert message in err
    assert not out.exists()


def test_si_file_converts_with_force_and_stiffness_scales():
    u = SIUnits(mass=1500.0, v0=15.0)
    data = {"units": {"system": "SI", "mass": 1500.0, "v0": 15.0},
            "simulation": {"t_end": 0.15, "dt": 1e-4},
            "rods": [{"name": "front", "alpha": 1.0, "tau_x": 0.01, "tau_f": 0.001, "stiffness": 1e6, "gap": 0.0,
                      "yield_force": 3e5, "hardening": 2e5}]}
    rod = model_from_dict(data).rods[0]
    assert rod.yield_force == pytest.approx(3e5 / (1500.0 * 9.81), rel=1e-14)
    assert rod.hardening == pytest.approx(2e5 * 15.0**2 / (1500.0 * 9.81**2), rel=1e-14)
    assert u.eps_to_stiffness(rod.hardening) == pytest.approx(2e5, rel=1e-12)
    from fraccrash.simulate import simulate

    r = simulate(model_from_dict(data))
    si = r.summary()["si"]
    p = r.plastic["front"][-1]
    assert p > 0 and si["permanent_crush"] == {"rod": "front", "x_m": p * u.length}
    assert si["plastic_set_final_m"]["front"] == p * u.length
    assert np.array_equal(r.columns()["p_front_m"], r.plastic["front"] * u.length)


def test_dump_round_trip_and_dotted_names(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(GOOD)
    m = load_model(path)
    (tmp_path / "d.toml").write_text(dump_model(m))
    assert load_model(tmp_path / "d.toml").rods == m.rods
    assert "long.yield_force" in m.parameter_names() and "long.hardening" in m.parameter_names()
    # short has a slider without a hardening: H = 0, and its hardening is a parameter like any other (it was
    # left out of the names, so atlas --vary and fit --free refused it as "no slider")
    assert "short.hardening" in m.parameter_names() and m.value("short.hardening") == 0.0
    m2 = m.with_values({"long.yield_force": 3.0, "short.hardening": 0.5})
    assert m2.value("long.yield_force") == 3.0 and m2.rod("short").hardening == 0.5
    plain = Model(rods=(Rod("a", 1.0, 0.5, 0.05, 10.0, gap=0.0),), simulation=Simulation(1.0, 1e-3))
    with pytest.raises(InputError, match="a.hardening: needs yield_force"):
        plain.with_values({"a.hardening": 1.0})
    assert plain.with_values({"a.yield_force": 2.0}).rod("a").has_slider


def test_atlas_varies_a_yield_force_and_refuses_paper():
    plain = Model(rods=(Rod("a", 1.0, 0.5, 0.05, 10.0, gap=0.0),), simulation=Simulation(1.0, 1e-3))
    spec = make_spec(plain, ["a.yield_force=1:2:3"])
    assert spec.axes[0].name == "a.yield_force"
    assert make_spec(plain, ["a.yield_force=1:2:3"], scheme="gl").axes[0].name == "a.yield_force"
    with pytest.raises(InputError, match="^a.yield_force: scheme .paper. has no plastic slider"):
        make_spec(plain, ["a.yield_force=1:2:3"], scheme="paper")


def test_fit_recovers_a_yield_force():
    """A dotted slider name as a free fit parameter: synthetic data from a known f_y are fitted back."""
    from fraccrash.fit import model_displacement

    truth = Model(rods=(Rod("a", 1.0, 0.5, 0.05, 10.0, gap=0.0, yield_force=1.5, hardening=2.0),),
                  simulation=Simulation(1.0, 1e-3))
    t = np.linspace(0.02, 0.8, 40)
    data = Dataset(t=t, values=model_displacement(truth, t)[0], source="synthetic")
    start = truth.with_values({"a.yield_force": 2.5})
    res = fit(start, data, ["a.yield_force"], seed=1)
    assert res.params["a.yield_force"] == pytest.approx(1.5, rel=1e-6)


@pytest.mark.slow
def test_compare_models_with_sliders_on_nhtsa_7504(tmp_path, capsys):
    """`fraccrash compare-models --sliders`: the ten rows of issue 11 with the predicted permanent crush."""
    import math

    from fraccrash.data import example_path
    from fraccrash.pulse.comparison import CANDIDATES, SLIDER_CANDIDATES

    out = tmp_path / "cmp"
    flags = ["--time-column", "t_s", "--time-unit", "s", "--value-column", "accel_mps2", "--unit", "m/s^2",
             "--v0", str(56.2 / 3.6), "--mass", "1330"]
    assert main(["compare-models", "--data", str(example_path()), "--out", str(out), "--starts", "1",
                 "--sliders", *flags]) == 0, capsys.readouterr().err
    doc = json.loads((out / "comparison.json").read_text())
    rows = {r["model"]: r for r in doc["models"]}
    assert list(rows) == [c[0] for c in CANDIDATES] + [c[0] for c in SLIDER_CANDIDATES]
    for name, _rods, _law, sliders, mu in SLIDER_CANDIDATES:
        r = rows[name]
        assert (r["permanent_crush_m"] is not None) == sliders
        if sliders:
            assert 0.0 <= r["permanent_crush_m"] < 2.0
        assert r["mu"] <= 1.0 if mu == "mu <= 1" else (r["mu"] == 0.0 if mu == "mu = 0" else True)
        assert math.isfinite(r["bic"])
    header = (out / "comparison.csv").read_text().splitlines()[0]
    assert header.endswith("bic,permanent_crush_m")
