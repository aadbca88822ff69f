"""``simulate``: the scheme given by name, by class or as a configured object (as solve_ivp takes a method)."""

from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.schemes import GLScheme, PT2Scheme

TWO_ROD = Path(__file__).resolve().parents[1] / "examples" / "paper-two-rod-fractional.toml"


def test_a_scheme_by_name_class_or_configured_object():
    m = fc.load_model(TWO_ROD)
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
def test_anything_else_is_refused_by_name(bad, rule):
    with pytest.raises(fc.InputError, match=f"^scheme: {rule}"):
        fc.simulate(fc.load_model(TWO_ROD), scheme=bad)
