"""A Kelvin-Voigt rod engaged by its engage_time while the block already moves away pushes nothing.

Contact is unilateral: at engagement y = 0 and the Kelvin-Voigt force would be eps tau_x v < 0, so the rod
separates at once and the motion is the one without it. The reference is the exact alpha = 1 solution of
the front rod alone (tests/references/hybrid_ode.py, no fraccrash import). pt2 used to store the negative
jump eps tau_x v at the contact node (flagged by the negative-force invariant).
"""

import numpy as np
import pytest
from references.hybrid_ode import reference_solution

import fraccrash as fc

FRONT = dict(eps=5.0, tau_x=2.0, tau_f=0.2, gap=0.0)


@pytest.mark.parametrize("t_engage", [0.3, 0.35, 0.4])
def test_kelvin_voigt_rod_engaged_while_moving_away_does_nothing(t_engage):
    ref = reference_solution([FRONT], 0.0, "never", 1.0)
    t_sep = ref.first("separation", 0)
    assert ref.first("approach-end") < t_engage < t_sep      # the block moves away at engagement
    model = fc.Model(rods=(fc.Rod("a", 1.0, FRONT["tau_x"], FRONT["tau_f"], FRONT["eps"], gap=0.0),
                           fc.Rod("b", 1.0, 0.5, 0.0, 3.0, engage_time=t_engage)))
    r = fc.simulate(model, scheme="pt2", dt=1e-3, t_end=1.0)
    assert r.invariants.ok, r.invariants.violations
    assert r.forces["b"].min() == 0.0 and r.forces["b"].max() == 0.0
    kinds = [(e.kind.value, e.rod) for e in r.events]
    assert kinds.index(("contact", "b")) + 1 == kinds.index(("separation", "b"))
    assert r.event_time("separation", "b") == pytest.approx(t_engage, abs=1e-12)
    keep = r.t <= t_sep
    # the front rod's motion at pt2's second-order accuracy: measured 7.2e-7 at dt = 1e-3 (bound 1.5x)
    assert np.abs(r.x[keep] - ref.x_at(r.t[keep])).max() < 1.1e-6
    assert r.event_time("separation", "a") == pytest.approx(t_sep, abs=2e-6)
