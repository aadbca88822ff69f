"""Model files themselves: each rule of the reader, tested directly (the command line's tests see them
only through a command), and the writer's round trip over random admissible models (hypothesis)."""

import math
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fraccrash.errors import InputError
from fraccrash.model import Friction, Model, Rod, Simulation
from fraccrash.modelfile import dump_model, load_model, model_from_dict
from fraccrash.units import SIUnits

ROD = {"name": "r", "alpha": 0.5, "tau_x": 2.0, "tau_f": 0.1, "eps": 1.0, "gap": 0.0}
SI_ROD = {"name": "r", "alpha": 0.5, "tau_x": 0.2, "tau_f": 0.01, "stiffness": 1e6, "gap": 0.0}
UNITS = {"system": "SI", "mass": 1000.0, "v0": 10.0}


def doc(**tables):
    """A minimal valid file's tables, with some replaced (None removes a table)."""
    out = {"simulation": {"t_end": 1.0, "dt": 1e-3}, "rods": [dict(ROD)]}
    out.update(tables)
    return {k: v for k, v in out.items() if v is not None}


def refused(data, field, rule):
    with pytest.raises(InputError) as exc:
        model_from_dict(data)
    assert exc.value.field == field, str(exc.value)
    assert rule in exc.value.rule, str(exc.value)


# -- the reader's rules, one by one ---------------------------------------------------------------------
@pytest.mark.parametrize("data, field, rule", [
    (doc(extra={}), "extra", "unknown key"),
    (doc(simulation=None), "simulation", "missing: a [simulation] table is required"),
    (doc(simulation=3), "simulation", "must be a table"),
    (doc(simulation={"dt": 1e-3}), "simulation.t_end", "missing (required)"),
    (doc(simulation={"t_end": 1.0, "dt": 1e-3, "tend": 2}), "simulation.tend", "unknown key"),
    (doc(simulation={"t_end": 0.0, "dt": 1e-3}), "simulation.t_end", "must be > 0, got 0"),
    (doc(simulation={"t_end": 1.0, "dt": 2.0}), "simulation.dt", "must satisfy 0 < dt < t_end"),
    (doc(simulation={"t_end": "1", "dt": 1e-3}), "simulation.t_end", "must be a number"),
    (doc(simulation={"t_end": 1.0, "dt": 1e-3, "scheme": "rk4"}), "simulation.scheme", "unknown scheme 'rk4'"),
    (doc(simulation={"t_end": 1.0, "dt": 1e-3, "scheme": 4}), "simulation.scheme", "must be a string"),
    (doc(rods=None), "rods", "missing: at least one [[rods]] table"),
    (doc(rods={"name": "r"}), "rods", "must be an array of tables"),
    (doc(rods=[]), "rods", "at least one [[rods]] entry"),
    (doc(rods=[ROD | {"tau_y": 1.0}]), "r.tau_y", "unknown key"),
    (doc(rods=[{k: v for k, v in ROD.items() if k != "eps"}]), "r.eps", "missing (required)"),
    (doc(rods=[ROD | {"name": 3}]), "rods[1].name", "must be a string"),
    (doc(rods=[ROD | {"engage_time": 0.1}]), "r.gap", "exactly one of gap and engage_time, not both"),
    (doc(rods=[{k: v for k, v in ROD.items() if k != "gap"}]), "r.gap", "missing: give exactly one"),
    (doc(rods=[ROD | {"stiffness": 1.0}]), "r.stiffness", "only SI model files"),
    (doc(rods=[ROD | {"alpha": 1.2}]), "r.alpha", "must be in (0, 1]"),
    (doc(rods=[ROD | {"tau_f": 2.5}]), "r.tau_f", "must be < tau_x"),
    (doc(rods=[ROD | {"eps": True}]), "r.eps", "must be a number"),
    (doc(rods=[ROD | {"hardening": 1.0}]), "r.hardening", "needs yield_force"),
    (doc(rods=[ROD, ROD]), "rods.name", "must be unique"),
    (doc(rods=[ROD | {"name": "rods"}]), "rods.name", "must be an identifier"),
    (doc(rods=[ROD, {k: v for k, v in ROD.items() if k != "gap"} | {"name": "s", "engage_time": 1.0}]),
     "s.engage_time", "must be < simulation.t_end, got 1 >= 1"),
    (doc(friction=[1]), "friction", "must be a table"),
    (doc(friction={"active": "always"}), "friction.mu", "missing (required)"),
    (doc(friction={"mu": 1.0, "active": "sometimes"}), "friction.active", "must be one of after-approach, always"),
    (doc(friction={"mu": -1.0}), "friction.mu", "must be >= 0"),
    (doc(friction={"mu": 1.0, "active": "never"}), "friction.mu", "has no effect with active = \"never\""),
    (doc(friction={"mu": 1.0, "k": 2}), "friction.k", "unknown key"),
    (doc(units=3), "units", "must be a table"),
    (doc(units={"system": "imperial", "mass": 1.0, "v0": 1.0}), "units.system", "must be \"SI\""),
    (doc(units={"system": "SI", "v0": 1.0}), "units.mass", "missing (required)"),
    (doc(units=UNITS | {"mass": 0.0}, rods=[SI_ROD]), "units.mass", "must be > 0"),
    (doc(units=UNITS, rods=[ROD]), "r.eps", "SI model files give stiffness"),
    (doc(units=UNITS, rods=[SI_ROD | {"gap": -0.1}]), "r.gap", "must be >= 0, got -0.1 m"),
    (doc(units=UNITS, rods=[SI_ROD | {"tau_f": 0.3}]), "r.tau_f", "got tau_f=0.3 >= tau_x=0.2"),
    (doc(units=UNITS, simulation={"t_end": 0.1, "dt": 0.2}, rods=[SI_ROD]), "simulation.dt",
     "got dt=0.2 s, t_end=0.1 s"),
    (doc(units=UNITS, simulation={"t_end": 0.1, "dt": 1e-4},
         rods=[{k: v for k, v in SI_ROD.items() if k != "gap"} | {"engage_time": 0.2}]),
     "r.engage_time", "must be < simulation.t_end, got 0.2 s >= 0.1 s"),
])
def test_each_rule_of_the_reader(data, field, rule):
    refused(data, field, rule)


def test_defaults_and_si_conversion():
    m = model_from_dict(doc())
    assert m.friction == Friction() and m.simulation == Simulation(1.0, 1e-3) and m.units is None
    assert model_from_dict(doc(friction={"mu": 2.0})).friction == Friction(2.0, "after-approach")
    si = model_from_dict(doc(units=UNITS, rods=[SI_ROD | {"yield_force": 9810.0}]))
    u = si.units
    assert u == SIUnits(mass=1000.0, v0=10.0, g=9.81)
    r = si.rod("r")
    assert r.eps == pytest.approx(1e6 * 10.0**2 / (1000.0 * 9.81**2), rel=1e-15)             # eq. (6)
    assert r.tau_x == pytest.approx(0.2 * (9.81 / 10.0) ** 0.5, rel=1e-15)
    assert r.yield_force == pytest.approx(1.0, rel=1e-15)                                   # f_y / (m g)
    assert si.simulation.t_end == pytest.approx(1.0 * 9.81 / 10.0, rel=1e-15)


def test_reading_files(tmp_path):
    p = tmp_path / "m.toml"
    p.write_bytes(b"\xef\xbb\xbf" + dump_model(model_from_dict(doc())).encode())   # a byte-order mark is dropped
    assert load_model(p).name == "m"
    for content, rule in ((b"[simulation\n", "TOML syntax error"), (b"\xff\xfe[a]", "not UTF-8 text")):
        p.write_bytes(content)
        with pytest.raises(InputError, match=rule) as exc:
            load_model(p)
        assert exc.value.source == str(p)
    with pytest.raises(InputError, match="model file not found"):
        load_model(tmp_path / "nope.toml")
    p.write_text("[simulation]\nt_end = 1.0\ndt = 1e-3\n")
    with pytest.raises(InputError, match=r"m.toml: rods: missing"):
        load_model(p)


def test_the_writer_refuses_what_it_cannot_write():
    m = model_from_dict(doc())
    bad = Model(rods=m.rods, simulation=m.simulation)
    object.__setattr__(bad.rods[0], "eps", math.inf)   # only a corrupted model can hold one
    with pytest.raises(InputError, match="cannot write a non-finite value"):
        dump_model(bad)


# -- round trip -----------------------------------------------------------------------------------------
_pos = st.floats(1e-6, 1e6, allow_nan=False, allow_infinity=False)


@st.composite
def rods(draw, index):
    alpha = draw(st.one_of(st.just(1.0), st.floats(0.01, 1.0)))
    tau_x = draw(_pos)
    tau_f = draw(st.one_of(st.just(0.0), st.floats(0.0, 0.999).map(lambda r: r * tau_x)))
    engage = draw(st.booleans())
    kw = {"engage_time": draw(st.floats(0.0, 0.9))} if engage else {"gap": draw(st.floats(0.0, 10.0))}
    if draw(st.booleans()):
        kw["yield_force"] = draw(_pos)
        if draw(st.booleans()):
            kw["hardening"] = draw(st.floats(0.0, 1e6))
    return Rod(f"rod{index}", alpha, tau_x, tau_f, draw(_pos), **kw)


@st.composite
def models(draw, si: bool):
    n = draw(st.integers(1, 4))
    mode = draw(st.sampled_from(["after-approach", "always", "never"]))
    mu = 0.0 if mode == "never" else draw(st.floats(0.0, 20.0))
    units = SIUnits(mass=draw(st.floats(1.0, 1e5)), v0=draw(st.floats(0.1, 100.0)),
                    g=draw(st.floats(1.0, 20.0))) if si else None
    t_end = draw(st.floats(1.0, 10.0))
    return Model(rods=tuple(draw(rods(i)) for i in range(n)), friction=Friction(mu, mode),
                 simulation=Simulation(t_end, t_end * draw(st.floats(1e-6, 0.5)),
                                       draw(st.sampled_from([None, "pt2", "gl", "paper"]))),
                 units=units, name="model")


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(si=False))
def test_a_random_admissible_model_round_trips_exactly(model):
    assert model_from_dict(tomllib.loads(dump_model(model))) == model


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(si=True))
def test_a_random_admissible_si_model_round_trips_to_rounding(model):
    back = model_from_dict(tomllib.loads(dump_model(model)))
    assert back.units == model.units and back.friction == model.friction
    assert back.simulation.scheme == model.simulation.scheme
    for a, b in ((back.simulation.t_end, model.simulation.t_end), (back.simulation.dt, model.simulation.dt)):
        assert a == pytest.approx(b, rel=1e-13)
    for r, s in zip(back.rods, model.rods):
        assert r.name == s.name and r.alpha == s.alpha
        for key in ("tau_x", "tau_f", "eps", "gap", "engage_time", "yield_force", "hardening"):
            x, y = getattr(r, key), getattr(s, key)
            assert (x is None) == (y is None) and (x is None or x == pytest.approx(y, rel=1e-13, abs=1e-300)), key
