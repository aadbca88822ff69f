"""Parameter identification against references that do not share its code.

Synthetic data come from the independent alpha = 1 references (the hybrid ODE integrator and the
matrix-exponential closed form of tests/references), with seeded Gaussian noise; the statistics are
checked against the Monte Carlo scatter of the estimates and against scipy's curve_fit covariance.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import curve_fit

from fraccrash import Friction, Model, Rod, Simulation, dump_model, load_model, simulate
from fraccrash.cli import main
from fraccrash.data import Dataset, paper_data, paper_file
from fraccrash.errors import InputError
from fraccrash.fit import evaluate, fit, model_displacement, model_series, series_values
from fraccrash.fit.search import _blend_engagement
from fraccrash.paper import one_rod_model, two_rod_model
from references.hybrid_ode import one_rod_expm, reference_solution

SIGMA = 2e-4


def _noisy(t, x, seed):
    return Dataset(t, x + np.random.default_rng(seed).normal(0.0, SIGMA, t.size), f"synthetic seed {seed}")


def _rods(model: Model) -> list[dict]:
    return [dict(eps=r.eps, tau_x=r.tau_x, tau_f=r.tau_f, gap=r.gap, engage_time=r.engage_time) for r in model.rods]


TRUTH = {"long.tau_x": 60.0, "long.tau_f": 0.5, "short.tau_x": 80.0, "short.tau_f": 0.01, "friction.mu": 3.0}
T_DATA = np.linspace(0.005, 0.151, 30)


def _reference_data(truth: Model, seed: int) -> Dataset:
    ref = reference_solution(_rods(truth), truth.friction.mu, truth.friction.active, 0.151, t_eval=T_DATA)
    return _noisy(T_DATA, ref.x, seed)


def test_recovers_two_rod_parameters_from_reference_data():
    truth = two_rod_model(True).with_values(TRUTH)
    data = _reference_data(truth, seed=11)
    start = truth.with_values({"long.tau_x": 75.575, "short.tau_x": 77.941, "friction.mu": 5.048})
    free = ["long.tau_x", "short.tau_x", "friction.mu"]
    r = fit(start, data, free, seed=3)
    for name in free:
        assert abs(r.params[name] - TRUTH[name]) < 3 * r.stderr[name], (name, r.params[name], r.stderr[name])
        lo, hi = r.ci95[name]
        assert lo < r.params[name] < hi
    # the residuals are the noise: SSE / (dof sigma^2) is chi2_dof / dof (95% range [0.54, 1.6] for dof 27)
    assert r.dof == 27
    assert 0.45 < r.sse / (r.dof * SIGMA**2) < 1.8
    assert any(w.startswith("friction.mu = ") and "implausible" in w for w in r.warnings)


def test_recovers_the_engagement_time():
    truth = two_rod_model(True).with_values(TRUTH | {"short.engage_time": 0.03})
    data = _reference_data(truth, seed=5)
    start = truth.with_values({"short.engage_time": 0.046, "short.tau_x": 60.0})
    r = fit(start, data, ["short.engage_time", "short.tau_x", "friction.mu"], seed=0)
    assert abs(r.params["short.engage_time"] - 0.03) < max(3 * r.stderr["short.engage_time"], 5e-4)
    assert abs(r.params["short.tau_x"] - 80.0) < 3 * r.stderr["short.tau_x"]


T_MC = np.linspace(0.005, 0.09, 20)
X_MC = one_rod_expm(T_MC, 1.0, 25.0, 0.05)[0]   # closed form, before the rod separates


def _mc_fit(seed: int, **kw):
    return fit(one_rod_model(1.0, 20.0, 0.08, 1.0), _noisy(T_MC, X_MC, seed), ["rod.tau_x", "rod.tau_f"],
               dt=1e-4, starts=1, **kw)


def test_stderr_matches_the_scatter_over_noise_realisations():
    fits = [_mc_fit(1000 + k) for k in range(60)]
    est = np.array([[f.params["rod.tau_x"], f.params["rod.tau_f"]] for f in fits])
    se = np.array([[f.stderr["rod.tau_x"], f.stderr["rod.tau_f"]] for f in fits])
    ratio = est.std(axis=0, ddof=1) / se.mean(axis=0)
    assert np.all((ratio > 0.75) & (ratio < 1.35)), ratio   # the sample std of 60 draws is within ~10%
    covered = sum(all(f.ci95[n][0] <= v <= f.ci95[n][1] for n, v in (("rod.tau_x", 25.0), ("rod.tau_f", 0.05)))
                  for f in fits)
    assert covered >= 51   # nominal 95% joint-ish coverage of 60; 51 is 3.5 binomial sd below 57
    np.testing.assert_allclose(est.mean(axis=0), [25.0, 0.05], rtol=0.05)


def test_covariance_matches_curve_fit():
    r = _mc_fit(7)
    f = lambda tt, tx, tf: model_displacement(one_rod_model(1.0, tx, tf, 1.0), tt, dt=1e-4)[0]  # noqa: E731
    p, cov = curve_fit(f, T_MC, _noisy(T_MC, X_MC, 7).values, p0=[r.params["rod.tau_x"], r.params["rod.tau_f"]],
                       method="trf", diff_step=1e-6)
    np.testing.assert_allclose(p, [r.params["rod.tau_x"], r.params["rod.tau_f"]], rtol=1e-4)
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), [r.stderr["rod.tau_x"], r.stderr["rod.tau_f"]], rtol=0.02)
    assert r.correlation["rod.tau_x"]["rod.tau_f"] == pytest.approx(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1]),
                                                                    abs=0.01)


def test_profile_interval_agrees_with_wald_on_a_regular_problem():
    r = _mc_fit(8, profile=True)
    prof = r.profiles["rod.tau_x"]
    lo, hi = prof.ci95
    wlo, whi = r.ci95["rod.tau_x"]
    assert lo is not None and hi is not None and not prof.flat
    assert abs((hi - lo) - (whi - wlo)) < 0.25 * (whi - wlo)
    assert min(prof.sse) >= r.sse * (1 - 1e-9)


def test_inadmissible_truth_ends_on_restriction_5():
    # data of a Zener law with tau_f > tau_x, which (5) forbids: the fit stays admissible, on the bound
    x = one_rod_expm(T_MC, 1.0, 0.05, 0.2)[0]
    r = fit(one_rod_model(1.0, 1.0, 0.1, 1.0), Dataset(T_MC, x, "inadmissible"), ["rod.tau_x", "rod.tau_f"])
    assert r.params["rod.tau_f"] < r.params["rod.tau_x"]
    assert r.params["rod.tau_f"] / r.params["rod.tau_x"] == pytest.approx(0.999, abs=1e-6)
    assert any("restriction 5" in w for w in r.warnings)


def test_phase1_table1_reveals_what_five_points_cannot_determine():
    r = fit(two_rod_model(False), paper_data("table1"), ["long.alpha", "long.tau_x", "long.tau_f"], profile=True)
    assert r.sse <= evaluate(two_rod_model(False), paper_data("table1")).sse
    assert r.dof == 1   # 4 points with t > 0, 3 parameters
    assert r.profiles["long.alpha"].flat
    assert any("long.alpha is not identifiable" in w for w in r.warnings)
    assert any("strongly correlated" in w for w in r.warnings)
    assert any("eq. 9" in w for w in r.warnings)
    # no model with compressive rods can pass above x = t: Table 1's points 2 and 3 do, which bounds the SSE
    d = paper_data("table1")
    assert r.sse >= np.sum(np.clip(d.values - d.t, 0, None) ** 2)


def test_seed_reproducibility_and_immutability():
    data = _noisy(T_MC, X_MC, 3)
    a = fit(one_rod_model(1.0, 20.0, 0.08, 1.0), data, ["rod.tau_x", "rod.tau_f"], seed=42, starts=4)
    b = fit(one_rod_model(1.0, 20.0, 0.08, 1.0), data, ["rod.tau_x", "rod.tau_f"], seed=42, starts=4)
    assert dict(a.params) == dict(b.params) and a.start_sse == b.start_sse
    with pytest.raises(TypeError):
        a.params["rod.tau_x"] = 1.0
    with pytest.raises(AttributeError):
        a.sse = 0.0
    assert not a.fit_values.flags.writeable


def test_goodness_of_fit_definitions():
    r = _mc_fit(9)
    n, k = 20, 2
    assert r.n == n
    assert r.nrmse == pytest.approx(math.sqrt(r.sse / n) / (r.data_values.max() - r.data_values.min()), rel=1e-12)
    assert r.aic == pytest.approx(n * math.log(r.sse / n) + 2 * k, rel=1e-12)
    assert r.bic == pytest.approx(n * math.log(r.sse / n) + k * math.log(n), rel=1e-12)
    assert r.aicc == pytest.approx(r.aic + 2 * k * (k + 1) / (n - k - 1), rel=1e-12)
    assert r.sse == pytest.approx(float(np.sum((r.fit_values - r.data_values) ** 2)), rel=1e-12)


@pytest.mark.parametrize("mu", [0.2, 2.0, 15.0])
def test_displacement_after_the_impact_matches_the_reference(mu):
    # separation then free sliding (0.2), separation then a stop under friction (2), capture (15)
    model = Model(rods=(Rod("rod", 1.0, 25.0, 0.05, 1.0, gap=0.0),), friction=Friction(mu=mu, active="after-approach"),
                  simulation=Simulation(t_end=0.6, dt=1e-4))
    t = np.linspace(0.01, 0.6, 60)
    x, res = model_displacement(model, t)
    assert res.t[-1] < 0.4   # the run stopped at the end of the impact: most of t is extrapolated
    ref = reference_solution(_rods(model), mu, "after-approach", 0.6, t_eval=t)
    np.testing.assert_allclose(x, ref.x, atol=1e-4)


def test_paper_scheme_objective_is_made_continuous_in_engage_time():
    m = two_rod_model(True)
    t = paper_data("table2").t
    h = 1e-4
    n = 400
    mid = (n + 0.5) * h   # the printed algorithm engages at step round(T1 / h): it jumps half-way
    raw = [model_displacement(m.with_values({"short.engage_time": mid + d}), t, scheme="paper", dt=h)[0]
           for d in (-1e-9, 1e-9)]
    assert np.abs(raw[0] - raw[1]).max() > 1e-6

    def blended(T):
        return _blend_engagement(m, {"short.engage_time": T}, ["short.engage_time"], t, "paper", h)

    jump = np.abs(raw[0] - raw[1]).max()
    for T in (mid, n * h):
        assert np.abs(blended(T - 1e-9) - blended(T + 1e-9)).max() < 1e-3 * jump
    np.testing.assert_array_equal(blended(n * h),
                                  model_displacement(m.with_values({"short.engage_time": n * h}), t, scheme="paper",
                                                     dt=h)[0])


def test_bad_requests_are_input_errors():
    m, d = two_rod_model(False), paper_data("table2")
    with pytest.raises(InputError, match="not a parameter|no rod"):
        fit(m, d, ["middle.alpha"])
    with pytest.raises(InputError, match="twice"):
        fit(m, d, ["short.tau_x", "short.tau_x"])
    with pytest.raises(InputError, match="ratio"):
        fit(m, d, ["short.tau_x", "short.tau_f"], bounds={"short.tau_f": (0.0, 1.0)})
    with pytest.raises(InputError, match="engage_time"):
        fit(m, d, ["short.gap"])
    with pytest.raises(InputError, match="rows"):
        fit(m, Dataset(d.t[:3], d.values[:3], "short"), ["short.alpha", "short.tau_x", "short.tau_f", "friction.mu"])


REQUIRED = {"params", "stderr", "ci95", "correlation", "sse", "nrmse", "aic", "bic", "nfev", "warnings"}


def test_fit_cli_writes_json_png_and_a_loadable_model(tmp_path):
    out = tmp_path / "fit"
    code = main(["fit", "--model", "examples/paper-two-rod-fractional.toml", "--data", "paper:all",
                 "--window", "0:0.046", "--free", "long.tau_x,long.tau_f", "--profile", "--out", str(out)])
    assert code == 0
    doc = json.loads((out / "fit.json").read_text())
    assert REQUIRED <= doc.keys() and "profile" in doc
    assert set(doc["params"]) == {"long.tau_x", "long.tau_f"} and doc["residuals"]["t"][-1] == 0.046
    assert "max(x_data) - min(x_data)" in doc["nrmse_definition"]
    fitted = load_model(out / "fitted.toml")
    assert fitted.value("long.tau_x") == pytest.approx(doc["params"]["long.tau_x"], rel=1e-12)
    assert fitted.value("short.alpha") == 0.95   # what was not free is kept
    assert (out / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_si_data_with_an_si_model_give_the_dimensionless_fit(tmp_path):
    si_model = tmp_path / "si.toml"
    si_model.write_text(open("examples/paper-two-rod-fractional-si.toml").read())
    twin = tmp_path / "twin.toml"   # the same model, dimensionless (dump_model writes SI models as SI files)
    twin.write_text(dump_model(dataclasses.replace(load_model(si_model), units=None)))
    csv_si = tmp_path / "table2_si.csv"
    csv_si.write_text(paper_file("table2", si=True))
    runs = []
    for model, data in ((si_model, str(csv_si)), (twin, "paper:table2")):
        out = tmp_path / f"o{len(runs)}"
        assert main(["fit", "--model", str(model), "--data", data, "--free", "short.tau_x", "--starts", "2",
                     "--out", str(out)]) == 0
        runs.append(json.loads((out / "fit.json").read_text()))
    assert runs[0]["params"]["short.tau_x"] == pytest.approx(runs[1]["params"]["short.tau_x"], rel=1e-6)
    assert runs[0]["sse"] == pytest.approx(runs[1]["sse"], rel=1e-6)


def test_a_negative_seed_is_an_input_error_not_a_numpy_traceback():
    m = load_model("examples/paper-two-rod-fractional.toml")
    with pytest.raises(InputError, match="seed: must be a whole number >= 0, got -1"):
        fit(m, paper_data("table1"), ["long.tau_x"], seed=-1)


def test_inert_free_names_are_errors_in_the_library_too():
    m = load_model("examples/paper-two-rod-fractional.toml")
    no_friction = dataclasses.replace(m, friction=Friction())
    with pytest.raises(InputError, match="friction.mu has no effect"):
        fit(no_friction, paper_data("table2"), ["friction.mu"])
    with pytest.raises(InputError, match="short.gap has no effect: rod 'short' is engaged by engage_time"):
        fit(m, paper_data("table2"), ["short.gap"])


@pytest.mark.parametrize("quantity", ["displacement", "velocity", "acceleration"])
def test_series_values_are_model_series_values_and_its_result_is_simulates(quantity):
    # the fits' residual (series_values) skips the SimulationResult; model_series builds it from the same run:
    # both must give what simulate gives, on a fixed-step run and on one whose model file asks for a tolerance
    t = np.linspace(0.0, 0.4, 80)   # beyond the impact's end: the continuation
    base = two_rod_model(False)
    tolerant = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, rtol=1e-6, atol=1e-6))
    for model in (base, tolerant):
        values, res = model_series(model, t, quantity, dt=2e-4)
        np.testing.assert_array_equal(series_values(model, t, quantity, dt=2e-4), values)
        ref = simulate(model, dt=2e-4, t_end=float(t.max()) + 4e-4)
        for name in ("t", "x", "v", "a", "friction", "phase"):
            np.testing.assert_array_equal(getattr(res, name), getattr(ref, name))
        assert res.events == ref.events and res.script is ref.script and res.stepping == ref.stepping
        assert res.stepping.rtol == model.simulation.rtol
    with pytest.raises(InputError, match="quantity"):
        series_values(two_rod_model(False), t, "jerk")


def test_a_parameter_the_data_cannot_determine_has_no_standard_error(tmp_path, capsys):
    """Tester's D8: friction.mu with data that end before the friction acts (it acts from the end of the
    approach, t_m ~ 0.08) got stderr 0.0 and ci95 [mu, mu]. The independent reference (hybrid ODE) shows
    that mu does not change those data at all; its standard error is then NaN (null in fit.json), while
    long.tau_x keeps a finite one."""
    truth = two_rod_model(True).with_values(TRUTH)
    t = np.linspace(0.005, 0.05, 20)
    x = {mu: reference_solution(_rods(truth), mu, truth.friction.active, 0.06, t_eval=t).x for mu in (0.5, 6.0)}
    np.testing.assert_array_equal(x[0.5], x[6.0])  # mu is invisible in these data
    data = _noisy(t, x[6.0], 5)
    r = fit(truth.with_values({"long.tau_x": 70.0}), data, ["long.tau_x", "friction.mu"], seed=0, starts=2)
    assert math.isnan(r.stderr["friction.mu"]) and all(math.isnan(v) for v in r.ci95["friction.mu"])
    assert math.isfinite(r.stderr["long.tau_x"]) and r.stderr["long.tau_x"] > 0
    assert any("rank-deficient" in w and "friction.mu undetermined" in w for w in r.warnings)
    doc = r.as_dict()
    assert doc["stderr"]["friction.mu"] is None and doc["ci95"]["friction.mu"] == [None, None]
    json.dumps(doc, allow_nan=False)
