"""The model comparison can tell when the fractional law pays (issue 10, item 3): a positive control.

The pulse is the paper's two-rod fractional model (alpha = 0.328 and 0.95, mu = 2.723, the shorter rod
engaging at T1 = 0.046) simulated in SI, so the truth is known and is not one of the fitter's numbers.
"""

from __future__ import annotations

import pytest

import fraccrash as fc
from fraccrash.pulse import metrics_of, process, pulse_from_result
from fraccrash.pulse.comparison import compare_models
from fraccrash.pulse.fitdata import fit_units


@pytest.fixture(scope="module")
def comparison():
    model = fc.load_model("examples/paper-two-rod-fractional-si.toml")
    r = fc.simulate(model, t_end=0.25)
    p = process(pulse_from_result(r), cfc=None)
    return compare_models(p, metrics_of(p), fit_units(p, None, model.units.mass), starts=3, spacing_s=2e-3)


@pytest.mark.slow
def test_the_fractional_two_rod_model_wins_on_its_own_pulse(comparison):
    """Measured: RMSE 0.0003 m/s for two fractional rods against 0.0089 (standard Zener) and 0.0172
    (Kelvin-Voigt) for two rods, 0.92-0.95 m/s for one rod."""
    best = comparison.best
    assert best.name == "two rods, fractional Zener"
    rmse = {f.name: f.rmse_si for f in comparison.fits}
    assert rmse["two rods, fractional Zener"] < 0.002
    assert rmse["two rods, fractional Zener"] < 0.1 * rmse["two rods, standard Zener"]
    assert rmse["two rods, standard Zener"] < rmse["two rods, Kelvin-Voigt"] < 0.1 * min(
        rmse[n] for n in rmse if n.startswith("one rod"))
    p = best.result.params
    # what the velocity determines: the engagement, the friction and the shorter rod's order
    assert p["r2.engage_time"] == pytest.approx(0.046, rel=0.01)
    assert p["friction.mu"] == pytest.approx(2.723, rel=0.01)
    assert p["r2.alpha"] == pytest.approx(0.95, abs=0.02)
    rows = comparison.table()
    assert [r["delta_aicc"] for r in rows][-1] == 0.0 and min(r["delta_aicc"] for r in rows[:-1]) > 100
