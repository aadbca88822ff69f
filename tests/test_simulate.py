"""``simulate``: the scheme given by name, by class or as a configured object (as solve_ivp takes a method)."""

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.result import Status
from fraccrash.schemes import GLScheme, PT2Scheme

def test_a_scheme_by_name_class_or_configured_object(two_rod):
    m = two_rod
    by_name = fc.simulate(m, scheme="pt2", dt=1e-3)
    for scheme in (PT2Scheme, PT2Scheme()):
        r = fc.simulate(m, scheme=scheme, dt=1e-3)
        assert r.scheme == "pt2" and np.array_equal(r.x, by_name.x) and r.events == by_name.events
    # a configured object reaches the options: the exact memory sums differ from the compressed ones by
    # the compression's error only, and the other scheme is another method altogether
    direct = fc.simulate(m, scheme=PT2Scheme(memory="direct"), dt=1e-3)
    assert 0 < np.max(np.abs(direct.x - by_name.x)) < 1e-10
    gl = fc.simulate(m, scheme=GLScheme(), dt=1e-3)
    assert gl.scheme == "gl" and np.max(np.abs(np.interp(by_name.t, gl.t, gl.x) - by_name.x)) > 1e-5


@pytest.mark.parametrize("bad, rule", [(3, "must be a scheme name or a fraccrash.schemes.Scheme"),
                                       ("rk4", "unknown scheme 'rk4'"), (object, "must be a scheme name")])
def test_anything_else_is_refused_by_name(two_rod, bad, rule):
    with pytest.raises(fc.InputError, match=f"^scheme: {rule}"):
        fc.simulate(two_rod, scheme=bad)


def test_status_is_an_enumeration_and_the_figures_are_named_records(two_rod):
    r = fc.simulate(two_rod, dt=1e-3, t_end=1.0)
    assert r.status is Status.CAPTURE and r.status == "impact ended: capture" and r.status.success
    assert r.message == r.status.message == "impact ended: capture"
    assert r.max_crush.x == r.x.max() and r.max_crush.t == r.t[np.argmax(r.x)]
    t, x = r.max_crush
    assert (t, x) == tuple(r.max_crush)
    assert r.final == (r.t[-1], r.x[-1], r.v[-1]) and r.final.v == r.v[-1]
    assert fc.simulate(two_rod, dt=1e-3, t_end=0.05).status is Status.T_END


def test_the_energy_account_is_computed_when_first_asked_for(two_rod):
    r = fc.simulate(two_rod, dt=1e-3)
    assert "energy" not in vars(r) and "invariants" not in vars(r)
    assert r.invariants.ok and "energy" in vars(r)      # the invariants need the account
    assert r.energy is r.energy                          # computed once
    e = r.energy
    balance = e.kinetic + sum(e.rods.values()) + e.friction + e.residual
    assert np.allclose(balance, 0.5, rtol=0, atol=1e-15)
