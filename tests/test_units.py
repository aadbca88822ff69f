"""SI model files convert by eqs. (6) and (16) and give the dimensionless solution in SI."""

from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
V0 = 35 / 3.6
G = 9.81


def test_si_file_converts_to_the_paper_parameters():
    m = fc.load_model(EXAMPLES / "paper-two-rod-fractional-si.toml")
    d = fc.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    assert (m.units.mass, m.units.v0, m.units.g) == (1000.0, pytest.approx(V0), 9.81)
    for name in ("long", "short"):
        a, b = m.rod(name), d.rod(name)
        for key in ("alpha", "tau_x", "tau_f", "eps"):
            assert getattr(a, key) == pytest.approx(getattr(b, key), rel=1e-8)
    assert m.rod("short").engage_time == pytest.approx(0.046, rel=1e-8)
    assert m.simulation.t_end == pytest.approx(0.151, rel=1e-8)
    assert m.friction.mu == d.friction.mu


def test_si_outputs_scale_the_dimensionless_solution():
    m = fc.load_model(EXAMPLES / "paper-two-rod-fractional-si.toml")
    r = fc.simulate(m)
    cols = r.columns()
    np.testing.assert_allclose(cols["t_s"], r.t * V0 / G)
    np.testing.assert_allclose(cols["x_m"], r.x * V0**2 / G)
    np.testing.assert_allclose(cols["v_m_s"], r.v * V0)
    np.testing.assert_allclose(cols["a_m_s2"], r.a * G)
    np.testing.assert_allclose(cols["f_long_N"], r.forces["long"] * 1000.0 * G)
    # max crush of the paper's test: x = 0.0535 dimensionless = 0.516 m at 35 km/h
    assert r.summary()["si"]["max_crush"]["x_m"] == pytest.approx(0.0535 * V0**2 / G, rel=0.01)


def test_si_rod_rules(tmp_path):
    text = (EXAMPLES / "paper-two-rod-fractional-si.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("stiffness = 1018.138658", "eps = 1.0", 1))
    with pytest.raises(fc.InputError, match="long.eps: SI model files give stiffness"):
        fc.load_model(bad)
    bad.write_text(text.replace("mass = 1000.0", "mass = -1.0"))
    with pytest.raises(fc.InputError, match="units.mass: must be > 0"):
        fc.load_model(bad)
    bad.write_text(text.replace("v0 = 9.722222222222221\n", ""))
    with pytest.raises(fc.InputError, match="units.v0: missing"):
        fc.load_model(bad)


def test_si_rod_errors_name_stiffness_and_quote_si_values():
    from fraccrash import InputError, model_from_dict

    rod = {"name": "r", "alpha": 0.5, "tau_x": 2.0, "tau_f": 3.0, "stiffness": 1e5, "gap": 0.0}
    doc = {"units": {"system": "SI", "mass": 1000.0, "v0": 10.0}, "simulation": {"t_end": 0.2, "dt": 1e-4},
           "rods": [rod]}
    with pytest.raises(InputError, match=r"r.tau_f: must be < tau_x .*got tau_f=3 >= tau_x=2$"):
        model_from_dict(doc)
    rod.update(tau_f=0.1, stiffness=0.0)
    with pytest.raises(InputError, match=r"r.stiffness: must be > 0 \(eq. 5\), got 0$"):
        model_from_dict(doc)
    rod.update(stiffness=1e5)
    doc["simulation"]["dt"] = 1.0
    with pytest.raises(InputError, match=r"simulation.dt: .* got dt=1 s, t_end=0.2 s$"):
        model_from_dict(doc)
