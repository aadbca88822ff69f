"""The fit's Wald intervals: p +- t_{0.975, dof} stderr, with the standard errors of scipy's curve_fit.

Data: the alpha = 1 one-rod closed form (tests/references/hybrid_ode.one_rod_expm, before the rod
separates) with seeded Gaussian noise; 12 points and 2 free parameters leave dof = 10, where the
Student quantile (2.228) and the normal one (1.960) differ by 14 %.
"""

import numpy as np
import pytest
from references.hybrid_ode import one_rod_expm
from scipy import stats
from scipy.optimize import curve_fit

from fraccrash.data import Dataset
from fraccrash.fit import fit, model_displacement
from fraccrash.paper import one_rod_model

T = np.linspace(0.008, 0.09, 12)
SIGMA = 2e-4


def test_wald_intervals_use_the_student_quantile_of_the_residual_dof():
    x = one_rod_expm(T, 1.0, 25.0, 0.05)[0] + np.random.default_rng(21).normal(0.0, SIGMA, T.size)
    r = fit(one_rod_model(1.0, 20.0, 0.08, 1.0), Dataset(T, x, "synthetic"), ["rod.tau_x", "rod.tau_f"], dt=1e-4,
            starts=1)
    assert r.dof == T.size - 2

    def f(tt, tx, tf):
        return model_displacement(one_rod_model(1.0, tx, tf, 1.0), tt, dt=1e-4)[0]

    p, cov = curve_fit(f, T, x, p0=[r.params["rod.tau_x"], r.params["rod.tau_f"]], method="trf", diff_step=1e-6)
    se = np.sqrt(np.diag(cov))
    q = stats.t.ppf(0.975, T.size - 2)
    for k, name in enumerate(["rod.tau_x", "rod.tau_f"]):
        lo, hi = r.ci95[name]
        assert (hi - lo) / 2 == pytest.approx(q * se[k], rel=0.02)
        assert (lo + hi) / 2 == pytest.approx(p[k], rel=1e-4)


def test_undetermined_partners_are_both_undetermined_whatever_their_units():
    """tau_x ran to 1837 and eps to 0.0016 along the direction they share (corr -1): tested in natural units,
    the rank test flagged tau_x alone (NaN) and the pseudo-inverse gave eps +-0.6 %; in the fit's own
    coordinates both have standard errors of 3220 in log. Tested with unit-length columns, neither is
    reported as determined. (Found by a tester; noise seed 1060 of a Monte Carlo over 100.)"""
    import fraccrash as fc
    from fraccrash.fit import model_series

    true = fc.model_from_dict({"simulation": {"t_end": 3.0, "dt": 1e-3}, "rods": [
        {"name": "rod", "alpha": 0.8, "tau_x": 2.0, "tau_f": 0.5, "eps": 1.0, "gap": 0.0}]})
    t = np.linspace(0, 1.7, 35)
    y = model_series(true, t, "displacement", dt=1e-3)[0] + np.random.default_rng(1060).normal(0, 0.005, t.size)
    y[0] = 0.0
    start = true.with_values({"rod.tau_x": 2.6, "rod.eps": 1.3, "rod.alpha": 0.7})
    r = fit(start, Dataset(t, y, "mc"), ("rod.alpha", "rod.tau_x", "rod.eps"), dt=1e-3, seed=0, starts=4)
    rel = {k: r.stderr[k] / abs(r.params[k]) for k in ("rod.tau_x", "rod.eps")}
    assert all(not np.isfinite(v) or v > 1.0 for v in rel.values()), (r.params, r.stderr)
    assert np.isfinite(rel["rod.tau_x"]) == np.isfinite(rel["rod.eps"]), rel


def test_an_acceleration_point_at_t0_is_informative():
    """a(0) = -eps tau_x for a Kelvin-Voigt rod: the point at t = 0 was dropped from the degrees of freedom with
    a warning that it carried no information (true of x and v only)."""
    import fraccrash as fc
    from fraccrash.fit import model_series

    true = fc.model_from_dict({"simulation": {"t_end": 1.0, "dt": 1e-3}, "rods": [
        {"name": "rod", "alpha": 1.0, "tau_x": 0.5, "tau_f": 0.0, "eps": 1.0, "gap": 0.0}]})
    t = np.linspace(0.0, 0.6, 13)
    a = model_series(true, t, "acceleration", dt=1e-3)[0]
    assert a[0] == pytest.approx(-0.5, rel=1e-9)          # a(0) = -eps tau_x v0, the parameters' own value
    start = true.with_values({"rod.tau_x": 0.7})
    for quantity, values, informative in (("acceleration", a, 13), ("displacement",
                                          model_series(true, t, "displacement", dt=1e-3)[0], 12)):
        r = fit(start, Dataset(t, values, "synthetic", quantity=quantity), ["rod.tau_x"], dt=1e-3, starts=1)
        assert r.dof == informative - 1, quantity
        assert any("t = 0" in w for w in r.warnings) == (quantity != "acceleration")


def test_profile_interval_is_where_the_refitted_profile_crosses():
    """The crossing of n ln(SSE / SSE_min) = chi2_1(0.95) was interpolated linearly between the optimum and a
    sample 13 % away (delta 211): [0.99316, 0.99868] for eps, excluding the true 1. Reference: the profile's
    own crossing found here by scipy's brentq over independent refits (measured [0.990891, 1.000015])."""
    import fraccrash as fc
    from scipy import optimize
    from fraccrash.fit import model_series, series_values

    true = fc.model_from_dict({"simulation": {"t_end": 3.0, "dt": 1e-3}, "rods": [
        {"name": "rod", "alpha": 0.8, "tau_x": 2.0, "tau_f": 0.5, "eps": 1.0, "gap": 0.0}]})
    t = np.linspace(0, 1.7, 35)
    y = model_series(true, t, "displacement", dt=1e-3)[0] + np.random.default_rng(1000).normal(0, 0.002, t.size)
    y[0] = 0.0
    start = true.with_values({"rod.eps": 1.3, "rod.alpha": 0.7})
    r = fit(start, Dataset(t, y, "mc"), ("rod.alpha", "rod.eps"), dt=1e-3, seed=0, starts=4, profile=True)

    def delta(eps):
        def f(a):
            return series_values(true.with_values({"rod.eps": eps, "rod.alpha": float(a[0])}), t, dt=1e-3) - y
        z = optimize.least_squares(f, [r.params["rod.alpha"]], bounds=([0.05], [1.0]), xtol=1e-12, ftol=1e-12)
        return r.n * np.log(2 * z.cost / r.sse) - stats.chi2.ppf(0.95, 1)

    e0, se = r.params["rod.eps"], r.stderr["rod.eps"]
    lo, hi = optimize.brentq(delta, e0 - 5 * se, e0), optimize.brentq(delta, e0, e0 + 5 * se)
    got = r.profiles["rod.eps"].ci95
    assert got[0] == pytest.approx(lo, abs=0.02 * se) and got[1] == pytest.approx(hi, abs=0.02 * se), (got, lo, hi)
    assert got[0] < 1.0 < got[1]


def test_a_ratio_profile_says_it_is_one():
    """A tau_f fitted with its tau_x free is profiled as tau_f/tau_x; fit.json gave the ratio's interval under
    tau_f's name alone ([null, 0.00096] beside tau_x = 111)."""
    T = np.linspace(0.0, 0.15, 16)
    x = model_displacement(one_rod_model(1.0, 20.0, 0.08, 1.0), T, dt=1e-4)[0]
    r = fit(one_rod_model(1.0, 24.0, 0.1, 1.0), Dataset(T, x, "synthetic"), ["rod.tau_x", "rod.tau_f"], dt=1e-4,
            starts=1, profile=True)
    doc = r.as_dict()
    assert doc["profile"]["rod.tau_f"]["quantity"] == "rod.tau_f/tau_x"
    assert doc["profile"]["rod.tau_x"]["quantity"] == "rod.tau_x"
