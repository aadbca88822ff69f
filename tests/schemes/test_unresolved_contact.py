"""A fixed step that does not resolve a contact is reported (``result.warnings``), and the report is justified:
against the alpha = 1 hybrid ODE (tests/references/hybrid_ode.py, scipy), x is off by percents of the crush
where the warning is given, and converges at pt2's order 2 where it is not (docs/numerics.md, "Contacts the
step does not resolve")."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.model import Friction, Model, Rod, Simulation
from fraccrash.rheology import contact_frequency
from fraccrash.simulate import RESOLVE_LIMIT

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from references.hybrid_ode import reference_solution  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# rod B: glassy modulus eps tau_x / tau_f = 3e8 and damping eps tau_x = 1.5e4, hit at v ~ 1: a contact of 2.2e-4
RODS = (Rod("A", 1.0, 5.0, 4.0, 5.0, gap=0.0), Rod("B", 1.0, 30.0, 5e-5, 500.0, gap=0.04))
T_END = 0.35   # A separates at 0.33762


@pytest.fixture(scope="module")
def stiff():
    model = Model(rods=RODS, friction=Friction(), simulation=Simulation(t_end=T_END, dt=1e-4))
    ref = reference_solution([dict(eps=r.eps, tau_x=r.tau_x, tau_f=r.tau_f, gap=r.gap) for r in RODS], 0.0, "never",
                             T_END, t_eval=np.linspace(0.0, T_END, 5))
    return model, ref


def _x_error(model, ref, dt):
    """(max |x - x_ref| over the run's nodes relative to the maximum crush, the run's warnings)."""
    r = fc.simulate(model, dt=dt)
    tt = r.t[:: max(1, r.t.size // 3000)]
    xr = np.array([ref.state(t)[0] for t in tt])
    return float(np.max(np.abs(r.x[:: max(1, r.t.size // 3000)] - xr)) / np.max(xr)), r.warnings


def test_contact_frequency_closed_forms():
    """omega^2 = sum k(omega) against the roots of the polynomials it reduces to at alpha = 1 (numpy)."""
    # alpha = 1 Kelvin-Voigt: omega^2 = eps (1 + tau_x omega), the positive root of the quadratic
    eps, tx = 500.0, 30.0
    w = contact_frequency([Rod("k", 1.0, tx, 0.0, eps, gap=0.0)])
    assert w == pytest.approx((eps * tx + np.sqrt((eps * tx) ** 2 + 4 * eps)) / 2, rel=1e-8)
    # alpha = 1 Zener: omega^2 (1 + tau_f omega) = eps (1 + tau_x omega), the real root of the cubic
    eps, tx, tf = 500.0, 30.0, 5e-5
    w = contact_frequency([Rod("z", 1.0, tx, tf, eps, gap=0.0)])
    roots = np.roots([tf, 1.0, -eps * tx, -eps])
    assert w == pytest.approx(max(r.real for r in roots if abs(r.imag) < 1e-9), rel=1e-8)
    assert contact_frequency([]) == 0.0


def test_unresolved_stiff_contact_is_warned_and_is_off(stiff):
    model, ref = stiff
    w = contact_frequency(RODS)
    for dt in (1e-4, 5e-5):
        err, warnings = _x_error(model, ref, dt)
        assert len(warnings) == 1 and "does not resolve the contact" in warnings[0] and "t = 0.0400669" in warnings[0]
        assert err > 0.03, (dt, err)          # measured 7.3 % and 4.5 % of the maximum crush
        assert w * dt > RESOLVE_LIMIT


def test_resolved_stiff_contact_converges_at_order_two(stiff):
    model, ref = stiff
    w = contact_frequency(RODS)
    dts = np.array([0.05, 0.035, 0.025]) / w    # omega dt below RESOLVE_LIMIT: no warning
    errs = []
    for dt in dts:
        err, warnings = _x_error(model, ref, dt)
        assert warnings == ()
        errs.append(err)
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope > 1.8 and max(errs) < 4e-3, (slope, errs)   # measured 0.2 % at omega dt = 0.05


def test_error_controlled_and_resolved_runs_carry_no_warning(stiff):
    model, _ = stiff
    assert fc.simulate(model, dt=1e-3, rtol=1e-6).warnings == ()
    for name in ("paper-two-rod-fractional", "paper-two-rod-classical", "paper-one-rod", "paper-two-rod-fractional-si"):
        m = fc.load_model(EXAMPLES / f"{name}.toml")
        for kw in ({}, {"dt": m.simulation.dt * 10}, {"scheme": "gl"}):
            r = fc.simulate(m, **kw)
            assert r.warnings == () and r.summary()["warnings"] == []


def test_si_warning_speaks_seconds():
    m = fc.load_model(EXAMPLES / "paper-two-rod-fractional-si.toml").with_values({"short.eps": 1e6,
                                                                                  "short.tau_f": 1e-6})
    (w,) = fc.simulate(m).warnings
    assert " s does not resolve" in w and "rad/s" in w
