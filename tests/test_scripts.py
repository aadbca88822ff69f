"""One test per impact script, each checking the physics behind the label, for fractional rods."""

from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash import EventKind, Script

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(params=["gl", "pt2"], autouse=True)
def scheme(request, monkeypatch):
    """Every script test runs with both consistent schemes."""
    monkeypatch.setattr("fraccrash.schemes.base.DEFAULT_SCHEME", request.param)
    return request.param


def run(model, **values):
    return fc.simulate(model.with_values(values), dt=2e-4, t_end=3.0)


def net_force_at_end(r):
    return sum(f[-1] for f in r.forces.values())


def test_capture_approach(two_rod):
    r = run(two_rod, **{"friction.mu": 8.0})
    assert r.script is Script.CAPTURE_APPROACH
    assert r.event_time("capture") == r.event_time("approach-end")
    assert r.final[2] == 0.0 and net_force_at_end(r) <= 8.0
    assert not r.events_of("separation")
    assert np.all(r.v >= 0)  # never moved back


def test_capture_rebound_all(two_rod):
    r = run(two_rod, **{"friction.mu": 4.0})
    assert r.script is Script.CAPTURE_REBOUND_ALL
    assert r.event_time("capture") > r.event_time("approach-end")
    assert all(f[-1] > 0 for f in r.forces.values())  # both rods still push
    assert r.final[2] == 0.0 and net_force_at_end(r) <= 4.0
    assert r.v.min() < 0


def test_capture_rebound_partial(two_rod):
    r = run(two_rod, **{"friction.mu": 3.0})
    assert r.script is Script.CAPTURE_REBOUND_PARTIAL
    assert r.event_time("separation", "short") < r.event_time("capture")
    assert r.forces_final["short"] == 0.0 and r.forces_final["long"] > 0
    assert r.final[2] == 0.0 and net_force_at_end(r) <= 3.0


def test_separation(two_rod):
    r = run(two_rod, **{"friction.mu": 0.5})
    assert r.script is Script.SEPARATION
    seps = r.events_of(EventKind.SEPARATION)
    assert {e.rod for e in seps} == {"long", "short"}
    assert r.event_time("impact-end") == pytest.approx(max(e.t for e in seps))
    assert r.final[2] < 0 and net_force_at_end(r) == 0.0


def test_unfinished(two_rod):
    r = fc.simulate(two_rod, t_end=0.151)
    assert r.script is Script.UNFINISHED and r.status == "reached t_end"
    assert not r.events_of("impact-end")


def test_recontact_keeps_memory(two_rod):
    # at mu = 3.3 the separated shorter rod relaxes back onto the wall before the block sticks
    r = run(two_rod, **{"friction.mu": 3.3})
    sep, rec = r.event_time("separation", "short"), r.event_time("recontact", "short")
    assert sep is not None and rec is not None and sep < rec < r.event_time("capture")
    f = r.forces["short"]
    between = (r.t > sep + 1e-3) & (r.t < rec - 1e-3)
    assert np.all(f[between] == 0.0) and f[-1] > 0


def test_gap_engagement_matches_time_engagement(two_rod):
    # a rod engaged by gap x(T1) behaves like the rod engaged at T1, to first order in dt
    base = fc.simulate(two_rod, dt=1e-4, t_end=0.1)
    x_t1 = float(np.interp(0.046, base.t, base.x))
    by_gap = fc.simulate(two_rod.with_values({"short.gap": x_t1}), dt=1e-4, t_end=0.1)
    assert by_gap.event_time("contact", "short") == pytest.approx(0.046, abs=1e-6)
    assert np.abs(by_gap.x - np.interp(by_gap.t, base.t, base.x)).max() < 2e-5


def test_friction_always_and_never(two_rod):
    always = fc.simulate(two_rod.with_values({"friction.mu": 1.0}).__class__(
        rods=two_rod.rods, friction=fc.Friction(mu=1.0, active="always")), dt=2e-4, t_end=0.1)
    never = fc.simulate(two_rod.__class__(rods=two_rod.rods, friction=fc.Friction(mu=1.0, active="never")),
                        dt=2e-4, t_end=0.1)
    # with friction from the start, the block decelerates by mu more: x'' = -f - 1 before T1
    i = int(0.02 / 2e-4)
    assert always.a[i] == pytest.approx(never.a[i] - 1.0, abs=0.05)
    assert always.max_crush[1] < never.max_crush[1]
    assert not never.friction.any()
