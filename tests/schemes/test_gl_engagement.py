"""A later rod's engagement in `gl`: the solution is continuous in engage_time and gap across grid points."""

from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def model():
    return fc.load_model(EXAMPLES / "paper-two-rod-fractional.toml")


@pytest.mark.parametrize("shift", [-1e-12, 1e-13, 1e-12, 1e-9])
def test_continuous_in_engage_time_at_a_grid_point(model, shift):
    on = fc.simulate(model, scheme="gl", dt=1e-4)                       # T1 = 0.046 = 460 dt
    near = fc.simulate(model.with_values({"short.engage_time": 0.046 + shift}), scheme="gl", dt=1e-4)
    # a shift of s moves x by O(s) (sensitivity ~ |dv| / dt per unit time at most ~1e3 here)
    assert np.max(np.abs(near.x - on.x)) < 1e4 * abs(shift) + 1e-12
    assert [(e.kind, e.rod) for e in near.events] == [(e.kind, e.rod) for e in on.events]


def test_continuous_in_gap_at_a_grid_point(model):
    base = fc.simulate(model, scheme="gl", dt=1e-4)
    g = float(base.x[460])                                             # the block's position at a grid point
    a = fc.simulate(model.with_values({"short.gap": g}), scheme="gl", dt=1e-4)
    b = fc.simulate(model.with_values({"short.gap": g * (1 + 1e-12)}), scheme="gl", dt=1e-4)
    assert np.max(np.abs(a.x - b.x)) < 1e-12 * 1e4


def test_no_spurious_events_for_engagement_just_after_a_grid_point(model):
    r = fc.simulate(model.with_values({"short.engage_time": 0.046 + 1e-13}), scheme="gl", dt=1e-4)
    kinds = [(e.kind.value, e.rod) for e in r.events]
    assert kinds == [("contact", "long"), ("contact", "short"), ("approach-end", None), ("separation", "short")]
    assert r.event_time("contact", "short") == pytest.approx(0.046, abs=1e-12)


@pytest.mark.parametrize("engage_time", [0.2000037, 0.2200061, 0.25000041])
def test_events_in_causal_order_when_a_rod_engages_while_the_block_moves_away(model, engage_time):
    """The rod engages inside a step during the rebound and leaves at once: its separation may not come
    before its own contact (it did, at the step's start, before issue 9). pt2 places both on one node."""
    m = model.with_values({"short.engage_time": engage_time, "friction.mu": 1.0})
    r = fc.simulate(m, scheme="gl", dt=1e-4, t_end=0.5)
    ref = fc.simulate(m, scheme="pt2", dt=1e-4, t_end=0.5)
    kinds = [(e.kind.value, e.rod) for e in r.events]
    assert kinds == [(e.kind.value, e.rod) for e in ref.events]
    assert kinds.index(("contact", "short")) < kinds.index(("separation", "short"))
    assert r.event_time("separation", "short") == pytest.approx(engage_time, abs=1e-12)
    assert [e.t for e in r.events] == sorted(e.t for e in r.events)
