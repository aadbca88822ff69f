"""`fraccrash fit` on crash-test pulses (issue 5): SI acceleration / velocity / displacement residuals.

The data are the paper's two-rod fractional model simulated in SI at 35 km/h and written as ISO-MME and
CSV files; the fit starts from perturbed values and must recover the ones that made the pulse.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.cli import main
from fraccrash.pulse import write_result_csv, write_result_iso_mme

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SI_MODEL = EXAMPLES / "paper-two-rod-fractional-si.toml"
TRUE = {"short.tau_x": 98.373, "friction.mu": 2.723}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("pulse")
    model = fc.load_model(SI_MODEL)
    r = fc.simulate(model, t_end=0.12)
    write_result_iso_mme(r, d / "mme", test_number="sim")
    write_result_csv(r, d / "pulse.csv")
    start = d / "start.toml"
    text = SI_MODEL.read_text()
    # perturb the shorter rod's tau_x (in s^beta) by +25 % and mu by -30 %
    tau_x_si = model.units.tau_to_si(98.373, 0.95)
    text = text.replace(f"tau_x = {tau_x_si:.10g}", f"tau_x = {1.25 * tau_x_si:.10g}").replace("mu = 2.723", "mu = 1.9")
    start.write_text(text)
    assert fc.load_model(start).rod("short").tau_x == pytest.approx(1.25 * 98.373, rel=1e-8)
    return d, start, model.units


@pytest.mark.parametrize("source,on", [("mme", "acceleration"), ("pulse.csv", "velocity"),
                                       ("pulse.csv", "displacement")])
def test_fit_recovers_the_parameters_of_a_simulated_pulse(files, source, on, capsys):
    d, start, units = files
    out = d / f"fit-{on}"
    code = main(["fit", "--model", str(start), "--data", str(d / source), "--on", on, "--cfc", "none",
                 "--free", "short.tau_x,friction.mu", "--starts", "2", "--dt", "2e-4", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["quantity"] == on
    for name, value in TRUE.items():
        # the data carry the dt = 1.009e-4 SI grid of the simulation; the fit runs at dt = 2e-4
        assert doc["params"][name] == pytest.approx(value, rel=0.02), name
    si = doc["si"]
    assert si["unit"] == {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}[on]
    tau = doc["params"]["short.tau_x"]
    assert si["params"]["short.tau_x_s^alpha"] == pytest.approx(units.tau_to_si(tau, 0.95), rel=1e-12)
    assert si["params"]["short.stiffness_n_m"] == pytest.approx(units.eps_to_stiffness(1.0), rel=1e-9)
    assert si["params"]["short.engage_time_s"] == pytest.approx(0.046 * units.time, rel=1e-6)
    assert si["params"]["friction.mu"] == doc["params"]["friction.mu"]
    scale = {"acceleration": units.acceleration, "velocity": units.velocity, "displacement": units.length}[on]
    assert si["sse"] == pytest.approx(doc["sse"] * scale**2, rel=1e-12)
    assert (out / "fit.png").exists() and (out / "fitted.toml").exists()


def test_acceleration_fit_of_a_filtered_pulse(files, capsys):
    """CFC 180 smooths the shorter rod's force rise; the fit still lands close to the true values."""
    d, start, _ = files
    out = d / "fit-cfc"
    code = main(["fit", "--model", str(start), "--data", str(d / "mme"), "--on", "velocity",
                 "--free", "short.tau_x,friction.mu", "--starts", "2", "--dt", "2e-4", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "fit.json").read_text())
    for name, value in TRUE.items():
        assert doc["params"][name] == pytest.approx(value, rel=0.05), name


def _displacement_pulse(path: Path, time_col: str) -> Path:
    """The simulated crush as a displacement channel (time in ms makes it a pulse file, in s a table)."""
    r = fc.simulate(fc.load_model(SI_MODEL), t_end=0.05)
    u = r.units
    k = 1e3 if time_col == "time_ms" else 1.0
    grid = r.resample()  # pulses are sampled uniformly; pt2's own nodes are event-fitted
    lines = [f"{t * u.time * k:.9g},{x * u.length:.9g}" for t, x in zip(grid["t"], grid["x"])]
    path.write_text(f"# v0_m_s: {u.v0}\n{time_col},displacement_m\n" + "\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("data,args,message", [
    ("disp-ms", ["--on", "acceleration"], "a displacement channel can be fitted on displacement"),
    ("disp-s", ["--on", "velocity"], "a t,x or time_s,displacement_m table holds displacement only"),
    ("mme", ["--v0", "12.0"], "differ by more than 0.5 %"),
    ("mme", ["--cfc", "100"], "--cfc: must be one of"),
    ("mme", ["--on", "jerk"], "invalid choice"),
])
def test_bad_pulse_fits_exit_2(files, tmp_path, capsys, data, args, message):
    d, start, _ = files
    path = {"disp-ms": lambda: _displacement_pulse(tmp_path / "p.csv", "time_ms"),
            "disp-s": lambda: _displacement_pulse(tmp_path / "t.csv", "time_s"),
            "mme": lambda: d / "mme"}[data]()
    out = tmp_path / "out"
    try:
        code = main(["fit", "--model", str(start), "--data", str(path), "--free", "friction.mu", "--out", str(out),
                     *args])
    except SystemExit as exc:  # argparse's own choice errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_dimensionless_model_takes_the_scales_from_the_pulse(files, capsys):
    d, _, units = files
    out = d / "fit-dimless"
    code = main(["fit", "--model", str(EXAMPLES / "paper-two-rod-fractional.toml"), "--data", str(d / "mme"),
                 "--on", "velocity", "--cfc", "none", "--free", "friction.mu", "--starts", "1", "--dt", "2e-4",
                 "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["si"]["v0_m_s"] == pytest.approx(units.v0) and doc["si"]["mass_kg"] == pytest.approx(1000.0)
    # the dimensionless paper model's dt grid differs from the SI file's: mu still comes back
    assert doc["params"]["friction.mu"] == pytest.approx(2.723, rel=0.02)
    assert np.isfinite(doc["sse"])


def test_fit_on_the_delivered_nhtsa_csv_in_si(tmp_path, capsys):
    """The real test read as delivered (t_s,accel_mps2) with the column flags; the printed table and the
    figure in SI. Reference: the straight-line (constant deceleration) fit of the same velocity points."""
    from fraccrash.data import example_path

    out = tmp_path / "fit"
    code = main(["fit", "--model", str(EXAMPLES / "paper-two-rod-fractional.toml"), "--data", str(example_path()),
                 "--time-column", "t_s", "--time-unit", "s", "--value-column", "accel_mps2", "--unit", "m/s^2",
                 "--v0", str(56.2 / 3.6), "--mass", "1330", "--on", "velocity", "--window", "0:0.076",
                 "--free", "long.eps,short.eps,short.engage_time,friction.mu", "--starts", "2", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["si"]["unit"] == "m/s" and doc["si"]["mass_kg"] == 1330.0
    assert "RMSE" in captured.out and "(SI)" in captured.out and "short.engage_time_s =" in captured.out
    t = np.array(doc["residuals"]["t"]) * doc["si"]["v0_m_s"] / doc["si"]["g_m_s2"]
    v = np.array(doc["residuals"]["x_data"]) * doc["si"]["v0_m_s"]
    line = np.sqrt(np.mean((np.polyval(np.polyfit(t, v, 1), t) - v) ** 2))
    assert doc["si"]["rmse"] < 0.3 * line
    assert (out / "fit.png").stat().st_size > 10_000


@pytest.mark.parametrize("flags", [[], ["--time-column", "time_ms", "--time-unit", "ms", "--value-column",
                                           "displacement_m", "--unit", "m"]])
def test_window_is_in_the_files_time_unit(files, tmp_path, capsys, flags):
    """Tester's D4: `--window 0:30` on a time_ms file was taken as seconds (every point fitted). The
    reference is the file itself: its rows with 0 <= time <= 30 ms, counted by numpy."""
    _, start, _ = files
    path = _displacement_pulse(tmp_path / "p.csv", "time_ms")
    t_file = np.loadtxt(path, delimiter=",", skiprows=2)[:, 0] * 1e-3
    expected = int(np.sum((t_file >= 0) & (t_file <= 0.030 + 1e-12)))
    assert expected < int(np.sum(t_file >= 0)) - 50
    out = tmp_path / "out"
    code = main(["fit", "--model", str(start), "--data", str(path), "--free", "friction.mu", "--starts", "1",
                 "--dt", "2e-4", "--window", "0:30", "--out", str(out), *flags])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "fit.json").read_text())
    t_fit = np.array(doc["residuals"]["t"]) * doc["si"]["v0_m_s"] / doc["si"]["g_m_s2"]
    assert t_fit.size == expected
    assert t_fit[-1] == pytest.approx(0.030, abs=2e-4)


def test_si_fit_reports_its_uncertainty_in_si(files, capsys):
    """fit.json had SI values but only dimensionless standard errors, and the CLI printed
    'short.eps 2.69 +- 37.9 (short.stiffness_n_m = 2738.75)', where 37.9 is not N/m. The SI errors follow by
    the delta method; for a tau whose alpha is free too, d tau_si / d alpha = tau_si ln(v0 / g) enters."""
    d, start, units = files
    out = d / "fit-si-errors"
    assert main(["fit", "--model", str(start), "--data", str(d / "pulse.csv"), "--on", "velocity", "--cfc", "none",
                 "--free", "short.tau_x,short.alpha,short.eps", "--starts", "1", "--dt", "2e-4",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "fit.json").read_text())
    si, se = doc["si"], doc["stderr"]
    k = units.eps_to_stiffness(1.0)                   # N/m per unit eps (linear)
    assert si["stderr"]["short.stiffness_n_m"] == pytest.approx(se["short.eps"] * k, rel=1e-9)
    # tau_si = tau (v0/g)^alpha: the gradient (s^alpha, tau_si ln s) through the covariance
    s = units.time
    tau, alpha = doc["params"]["short.tau_x"], doc["params"]["short.alpha"]
    g = np.array([s**alpha, tau * s**alpha * np.log(s)])
    r = doc["correlation"]["short.tau_x"]["short.alpha"]
    cov = np.array([[se["short.tau_x"] ** 2, r * se["short.tau_x"] * se["short.alpha"]],
                    [r * se["short.tau_x"] * se["short.alpha"], se["short.alpha"] ** 2]])
    assert si["stderr"]["short.tau_x_s^alpha"] == pytest.approx(float(np.sqrt(g @ cov @ g)), rel=1e-6)
    lo, hi = si["ci95"]["short.stiffness_n_m"]
    assert lo < si["params"]["short.stiffness_n_m"] < hi
    assert f"± {si['stderr']['short.stiffness_n_m']:.3g})" in printed
