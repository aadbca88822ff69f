"""The model's dataclasses themselves: every rule of Rod, Friction, Simulation and Model, and the dotted
parameter access (names, values, the effective-name rule the fit and the atlas share)."""

import math
import re

import pytest

from fraccrash.errors import InputError
from fraccrash.model import Friction, Model, Rod, Simulation, check_settings
from fraccrash.units import SIUnits


def rod(name="r", alpha=0.5, tau_x=2.0, tau_f=0.1, eps=1.0, **kw):
    kw = kw or {"gap": 0.0}
    return Rod(name, alpha, tau_x, tau_f, eps, **kw)


# -- Rod ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field, rule", [
    ({"name": "1a"}, "rods.name", "must be an identifier"),
    ({"name": "a-b"}, "rods.name", "must be an identifier"),
    ({"name": "friction"}, "rods.name", "not one of"),
    ({"name": "units"}, "rods.name", "not one of"),
    ({"alpha": 0.0}, "r.alpha", r"must be in \(0, 1\], got 0"),
    ({"alpha": 1.5}, "r.alpha", r"must be in \(0, 1\], got 1.5"),
    ({"alpha": math.nan}, "r.alpha", "must be finite"),
    ({"tau_f": -0.1}, "r.tau_f", "must be >= 0"),
    ({"tau_f": 2.0}, "r.tau_f", "must be < tau_x"),
    ({"tau_f": 3.0}, "r.tau_f", "must be < tau_x"),
    ({"eps": 0.0}, "r.eps", "must be > 0"),
    ({"eps": "1"}, "r.eps", "must be a number"),
    ({"gap": -1e-3}, "r.gap", "must be >= 0"),
    ({"gap": None, "engage_time": -1.0}, "r.engage_time", "must be >= 0"),
    ({"gap": 0.0, "engage_time": 0.1}, "r.gap", "exactly one of gap and engage_time"),
    ({"gap": None}, "r.gap", "exactly one of gap and engage_time"),
    ({"yield_force": 0.0}, "r.yield_force", "must be > 0"),
    ({"yield_force": math.inf}, "r.yield_force", "must be finite"),
    ({"hardening": 1.0}, "r.hardening", "needs yield_force"),
    ({"yield_force": 1.0, "hardening": -1.0}, "r.hardening", "must be >= 0"),
])
def test_each_rod_rule_names_its_field(kw, field, rule):
    args = {"name": "r", "alpha": 0.5, "tau_x": 2.0, "tau_f": 0.1, "eps": 1.0, "gap": 0.0} | kw
    if args["gap"] is None:
        del args["gap"]
    with pytest.raises(InputError) as exc:
        Rod(**args)
    assert exc.value.field == field
    assert re.search(rule, exc.value.rule), exc.value.rule


def test_a_rod_admits_the_limits_of_its_law_and_stores_floats():
    kv = rod(alpha=1, tau_x=3, tau_f=0, eps=2, engage_time=0)     # Kelvin-Voigt, alpha = 1, engaged at t = 0
    assert (kv.alpha, kv.tau_x, kv.tau_f, kv.eps, kv.engage_time) == (1.0, 3.0, 0.0, 2.0, 0.0)
    assert all(type(v) is float for v in (kv.alpha, kv.tau_x, kv.tau_f, kv.eps, kv.engage_time))
    assert kv.gap is None and not kv.has_slider and kv.law.instantaneous_stiffness == math.inf
    s = rod(gap=0.0, yield_force=2, hardening=0)
    assert s.has_slider and s.yield_force == 2.0 and s.hardening == 0.0


# -- Friction and Simulation ----------------------------------------------------------------------------
def test_friction_rules():
    assert Friction() == Friction(0.0, "never")
    assert Friction(2, "always").mu == 2.0
    with pytest.raises(InputError, match="^friction.mu: must be >= 0"):
        Friction(-1.0, "always")
    with pytest.raises(InputError, match="^friction.mu: must be finite"):
        Friction(math.inf, "always")
    for bad in ("sometimes", "", None, 1):
        with pytest.raises(InputError, match="^friction.active: must be one of after-approach, always, never"):
            Friction(1.0, bad)


def test_simulation_rules():
    s = Simulation(1, 0.01, "gl")
    assert (s.t_end, s.dt, s.scheme) == (1.0, 0.01, "gl")
    for t_end, dt, rule in ((0.0, 0.1, "^simulation.t_end: must be > 0"), (-1.0, 0.1, "^simulation.t_end: must be > 0"),
                            (1.0, 0.0, r"^simulation.dt: must satisfy 0 < dt < t_end"),
                            (1.0, 1.0, r"^simulation.dt: must satisfy 0 < dt < t_end"),
                            (math.nan, 0.1, "^simulation.t_end: must be finite")):
        with pytest.raises(InputError, match=rule):
            Simulation(t_end, dt)
    with pytest.raises(InputError, match="^simulation.scheme: unknown scheme 'rk4' \\(one of gl, paper, pt2\\)"):
        Simulation(1.0, 0.01, "rk4")
    with pytest.raises(InputError, match="^simulation.scheme: must be a string"):
        Simulation(1.0, 0.01, 2)


def test_the_settings_rule_quotes_the_callers_units():
    assert check_settings(2, 0.5) == (2.0, 0.5)
    with pytest.raises(InputError, match=r"got dt=3 s, t_end=2 s$"):
        check_settings(2.0, 3.0, " s")


# -- Model ----------------------------------------------------------------------------------------------
def test_model_rules():
    with pytest.raises(InputError, match="^rods: at least one"):
        Model(rods=())
    with pytest.raises(InputError, match="^rods.name: must be unique, repeated: a"):
        Model(rods=(rod("a"), rod("a")))
    with pytest.raises(InputError, match="^rods.name: rod 'a_N' would write column 'f_a_N'"):
        Model(rods=(rod("a"), rod("a_N")))


def test_engagement_before_the_end_of_the_run():
    m = Model(rods=(rod("a"), rod("b", engage_time=0.1)))
    m.check_engagement(0.2)
    with pytest.raises(InputError, match=r"^b.engage_time: must be < t_end, got 0.1 >= 0.1$"):
        m.check_engagement(0.1)
    si = Model(rods=m.rods, units=SIUnits(mass=1000.0, v0=10.0))   # T = v0 / g = 1.019 s
    with pytest.raises(InputError, match=r"^b.engage_time: must be < simulation.t_end, got 0.101937 s >= 0.0509684 s$"):
        si.check_engagement(0.05, "simulation.t_end")


def test_dotted_names_values_and_the_effective_rule():
    m = Model(rods=(rod("a"), rod("b", engage_time=0.1, yield_force=1.0)), friction=Friction(0.5, "always"))
    assert m.parameter_names() == ["a.alpha", "a.tau_x", "a.tau_f", "a.eps", "a.gap", "b.alpha", "b.tau_x",
                                   "b.tau_f", "b.eps", "b.engage_time", "b.yield_force", "b.hardening",
                                   "friction.mu"]
    assert [m.value(n) for n in ("a.tau_x", "b.engage_time", "b.yield_force", "friction.mu")] == [2.0, 0.1, 1.0, 0.5]
    # a slider's hardening acts even when the file gives none (H = 0): it was refused as "no slider" in
    # atlas --vary and fit --free (found by a tester)
    assert m.value("b.hardening") == 0.0
    m.check_effective("b.hardening")
    m.check_effective("a.yield_force")        # giving a rod a yield force adds a slider
    m.check_effective("a.hardening", "vary", ["a.yield_force", "a.hardening"])   # ... and its hardening with it
    for name, rule in (("a.engage_time", "a.engage_time has no effect: rod 'a' is engaged by gap"),
                       ("a.hardening", "no slider"), ("c.alpha", "no rod 'c'"), ("a.beta", "unknown rod parameter"),
                       ("friction.q", "the only numeric friction parameter")):
        with pytest.raises(InputError) as exc:
            m.check_effective(name, "free")
        assert exc.value.field == "free" and rule in exc.value.rule
    with pytest.raises(InputError, match="friction.mu has no effect"):
        Model(rods=(rod("a"),)).check_effective("friction.mu")
    with pytest.raises(InputError, match="^a.engage_time: rod 'a' is engaged by gap"):
        m.value("a.engage_time")
    with pytest.raises(InputError, match="a parameter name has the form"):
        m.value("alpha")


def test_with_values_validates_and_switches_the_engagement_rule():
    m = Model(rods=(rod("a"), rod("b", gap=0.01)), friction=Friction(0.5, "always"))
    n = m.with_values({"b.engage_time": 0.05, "a.alpha": 1.0, "friction.mu": 2.0})
    assert n.rod("b").gap is None and n.rod("b").engage_time == 0.05
    assert n.rod("a").alpha == 1.0 and n.friction.mu == 2.0 and m.rod("a").alpha == 0.5   # m is unchanged
    with pytest.raises(InputError, match="^a.tau_f: must be < tau_x"):
        m.with_values({"a.tau_f": 5.0})
    with pytest.raises(InputError, match="^friction.mu: must be >= 0"):
        m.with_values({"friction.mu": -1.0})
    with pytest.raises(InputError, match="^c.alpha: no rod 'c'"):
        m.with_values({"c.alpha": 0.5})


def test_a_value_just_past_its_bound_does_not_look_inside_it():
    """alpha = 1.0000001 said "got 1" (6 digits): the message shows as many digits as tell the two apart."""
    with pytest.raises(InputError, match=r"^r.alpha: must be in \(0, 1\], got 1.0000001$"):
        Rod("r", 1.0000001, 2.0, 0.1, 1.0, gap=0.0)
    with pytest.raises(InputError, match=r"got tau_f=2.0000001 >= tau_x=2$"):
        Rod("r", 0.5, 2.0, 2.0000001, 1.0, gap=0.0)
    m = Model(rods=(rod("a"), rod("b", engage_time=0.1000000001)))
    with pytest.raises(InputError, match=r"got 0.1000000001 >= 0.1$"):
        m.check_engagement(0.1)
