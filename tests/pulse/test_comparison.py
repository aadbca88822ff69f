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


@pytest.fixture(scope="module")
def yielding():
    """The same model with a slider on each rod (long: f_y = 2.5, H = 20; short: f_y = 30; both yield) and
    mu = 0.5: a pulse with a known permanent set (0.157 m on the long rod)."""
    model = fc.load_model("examples/paper-two-rod-fractional-si.toml").with_values(
        {"long.yield_force": 2.5, "long.hardening": 20.0, "short.yield_force": 30.0, "friction.mu": 0.5})
    r = fc.simulate(model, t_end=0.25)
    p = process(pulse_from_result(r), cfc=None)
    comp = compare_models(p, metrics_of(p), fit_units(p, None, model.units.mass), starts=2, spacing_s=4e-3,
                          dt_s=5e-4, fractional_sliders=True)
    return comp, r.permanent_crush[1] * model.units.length


def test_fractional_rods_with_sliders_win_on_a_yielding_pulse(yielding):
    """Measured (starts = 2): RMSE 0.0043 m/s for two fractional rods with sliders (every friction rule; the fits
    put mu at 0: friction and plastic set both hold the block, the velocity hardly tells them apart) against
    0.029-0.035 m/s for two rods without sliders; predicted permanent crush 0.164 m (truth 0.157 m). Each
    fractional fit with sliders ends at or below every fit of a model it nests (the guard of
    ``_nested_starts``)."""
    from fraccrash.pulse.comparison import FRACTIONAL_SLIDER_CANDIDATES

    yielding, truth = yielding
    fits = {f.name: f for f in yielding.fits}
    assert list(fits)[-5:] == [c[0] for c in FRACTIONAL_SLIDER_CANDIDATES]
    sliders = [fits[c[0]] for c in FRACTIONAL_SLIDER_CANDIDATES if c[3]]
    plain = [f for f in yielding.fits if f.rods == 2 and f.permanent_crush_m is None]
    assert yielding.best in sliders
    assert max(f.rmse_si for f in sliders) < 0.3 * min(f.rmse_si for f in plain)
    rules = ("mu = 0", "mu <= 1", "mu free")
    for (name, _rods, _law, _sl, mu), f in zip(FRACTIONAL_SLIDER_CANDIDATES, yielding.fits[-5:]):
        assert f.result.model.friction.mu <= 1.0 if mu == "mu <= 1" else (
            f.result.model.friction.mu == 0.0 if mu == "mu = 0" else True)
        nested = [g for g in yielding.fits if g.rods == 2 and g.law != "kelvin-voigt" and g is not f
                  and (f.permanent_crush_m is not None or g.permanent_crush_m is None)
                  and rules.index(_rule(g.name)) <= rules.index(mu) and yielding.fits.index(g) < yielding.fits.index(f)]
        assert all(f.result.sse <= g.result.sse * (1 + 1e-9) for g in nested), name
    assert truth == pytest.approx(0.157, abs=1e-3)
    assert sliders[0].permanent_crush_m == pytest.approx(truth, rel=0.25)


def _rule(name: str) -> str:
    return next((r for r in ("mu <= 1", "mu = 0") if name.endswith(r)), "mu free")
