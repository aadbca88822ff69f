"""Kernel branches the physical cases rarely reach, checked against closed forms or the hybrid reference.

* friction from t = 0 stops the block before it reaches the rod: x(t) = t - mu t^2 / 2 up to
  t = 1 / mu, then x = 1 / (2 mu), no event, no force;
* pt2's node-buffer retry: a fine grading ratio needs more nodes than the first buffer holds; the
  run is repeated with a larger one and must still meet the exact alpha = 1 solution.
"""

import numpy as np
import pytest
from references.hybrid_ode import reference_solution

import fraccrash as fc
from fraccrash.schemes import PT2Scheme

MU = 2.0


def _stopped(t):
    return np.where(t < 1 / MU, t - MU * t**2 / 2, 1 / (2 * MU))


@pytest.mark.parametrize("scheme,tol", [("pt2", 1e-14), ("gl", 0.51e-3)])   # gl: first order, h/2 measured
def test_friction_stops_the_block_before_the_rod(scheme, tol):
    m = fc.Model(rods=(fc.Rod("r", 1.0, 3.0, 0.01, 1.0, gap=0.5),), friction=fc.Friction(mu=MU, active="always"))
    r = fc.simulate(m, scheme=scheme, dt=1e-3, t_end=1.0)
    assert r.script is fc.Script.UNFINISHED and r.status == "reached t_end" and r.events == ()
    assert np.abs(r.x - _stopped(r.t)).max() < tol
    assert np.all(r.forces["r"] == 0.0) and set(r.phase) == {"free"}
    assert r.energy.kinetic[-1] == 0.0
    # all the kinetic energy went into friction; pt2 stores the friction right after the stop node (0), so the
    # trapezoid of the last step sees (mu + 0) / 2 over dx = mu dt^2 / 2: an O(dt^2) deficit of mu^2 dt^2 / 4
    # (gl: W_q = mu x_stop, and its x_stop is h/2 short, first order: a deficit of mu h / 2)
    w_tol = 1.01 * MU**2 * 1e-6 / 4 if scheme == "pt2" else 1.01 * MU * 1e-3 / 2
    assert abs(r.energy.friction[-1] - 0.5) < w_tol


@pytest.mark.parametrize("scheme", ["pt2", "gl"])
def test_rod_engaged_while_the_block_rests_holds_it(scheme):
    # the block rests from t = 1/mu = 0.5 at x = 1/(2 mu); the rod touches at 0.7 and cannot move it
    m = fc.Model(rods=(fc.Rod("r", 1.0, 3.0, 0.01, 1.0, engage_time=0.7),),
                 friction=fc.Friction(mu=MU, active="always"))
    r = fc.simulate(m, scheme=scheme, dt=1e-3, t_end=1.0)
    assert r.script is fc.Script.CAPTURE_APPROACH and r.status == "impact ended: capture"
    assert r.event_time("contact", "r") == pytest.approx(0.7, abs=1e-12)
    assert r.x[-1] == pytest.approx(0.25, abs=0.51e-3 if scheme == "gl" else 1e-14)
    assert np.all(r.forces["r"] == 0.0)


def test_pt2_node_buffer_retry_still_meets_the_exact_solution():
    # a stiff rod (t_r = 1e-6) graded with ratio 1.01: ~1040 nodes on a 300-step run, more than the first
    # buffer (steps + 256 + 64 per rod) holds
    rods = [dict(eps=1.0, tau_x=75.575, tau_f=1e-6, gap=0.0)]
    ref = reference_solution(rods, 5.0, "after-approach", 0.3, method="Radau", rtol=1e-11, atol=1e-13)
    m = fc.Model(rods=(fc.Rod("r", 1.0, 75.575, 1e-6, 1.0, gap=0.0),), friction=fc.Friction(5.0, "after-approach"))
    raw = fc.simulate(m, scheme=PT2Scheme(grade_ratio=1.01), dt=1e-3, t_end=0.3)
    assert raw.t.size > 300 + 2 + 256 + 64 and raw.status == "impact ended: capture"
    k = raw.t < ref.first("capture")
    # measured: x 4.3e-8, capture time 1.6e-5 (default grading: 1.8e-6 and 5.3e-5)
    assert np.abs(raw.x[k] - ref.x_at(raw.t[k])).max() < 1e-7
    assert abs(raw.events[-1].t - ref.first("capture")) < 3e-5
    assert np.all(np.diff(raw.t) > 0)


@pytest.mark.parametrize("scheme", ["pt2", "gl"])
@pytest.mark.parametrize("ratio,script", [(0.95, "capture-approach"), (1.05, "capture-rebound-all")])
def test_capture_at_the_approach_end_is_decided_by_the_friction_bound(scheme, ratio, script):
    """At the approach end the block stays iff the net rod force |F| <= mu (eq. 14). With friction from
    the approach end on, F(T2) does not depend on mu, so mu = F(T2) / ratio puts it 5 % either side."""
    rods = [dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.0), dict(eps=2.5, tau_x=4.0, tau_f=0.07, gap=0.02)]
    probe = reference_solution(rods, 1.0, "after-approach", 1.0, t_eval=np.array([0.0]))
    mu = float(probe.f_at(probe.first("approach-end")).sum()) / ratio
    ref = reference_solution(rods, mu, "after-approach", 1.0, t_eval=np.array([0.0]))
    assert (ref.first("capture") == ref.first("approach-end")) == (script == "capture-approach")
    m = fc.Model(rods=tuple(fc.Rod(f"r{i}", 1.0, r["tau_x"], r["tau_f"], r["eps"], gap=r["gap"])
                            for i, r in enumerate(rods)), friction=fc.Friction(mu, "after-approach"))
    r = fc.simulate(m, scheme=scheme, dt=2.5e-4, t_end=1.0)
    assert r.script.value == script
    assert r.event_time("capture") == pytest.approx(ref.first("capture"), abs=3e-3 if scheme == "gl" else 1e-5)


# a contact exactly at a grid node (x_n == gap; found at the step's start, not inside it) must start the rod
# as a contact inside a step does: its graded layer included. Free flight x = t reaches gap = 0.5 exactly at
# node 8 (dt = 0.0625); gap = 0.5 +- 1e-13 puts the contact inside a step. Measured before the fix: at the
# node no layer was graded and the error against dt / 64 was 2-5 times larger (9.6e-4 against 2.7e-4 for the
# alpha = 0.9 rod), a jump of 7e-4 in x for a change of 1e-13 in the gap.
NODE_CONTACT_RODS = {
    "zener-0.9-stiff": dict(alpha=0.9, tau_x=2.0, tau_f=1e-3, eps=5.0),
    "zener-0.6-stiff": dict(alpha=0.6, tau_x=2.0, tau_f=1e-3, eps=5.0),
    "zener-1-stiff": dict(alpha=1.0, tau_x=2.0, tau_f=1e-4, eps=5.0),
    "kelvin-voigt-0.7": dict(alpha=0.7, tau_x=0.2, tau_f=0.0, eps=5.0),
    "kelvin-voigt-1": dict(alpha=1.0, tau_x=0.2, tau_f=0.0, eps=5.0),
    "zener-0.9-slider": dict(alpha=0.9, tau_x=2.0, tau_f=1e-3, eps=5.0, yield_force=0.3, hardening=1.0),
}


@pytest.mark.parametrize("name", sorted(NODE_CONTACT_RODS))
def test_a_contact_exactly_at_a_node_is_a_contact_like_any_other(name):
    def run(gap):
        m = fc.Model(rods=(fc.Rod("a", gap=gap, **NODE_CONTACT_RODS[name]),),
                     friction=fc.Friction(0.3, "after-approach"), simulation=fc.Simulation(1.5, 0.0625))
        return fc.simulate(m)

    at, before, after = run(0.5), run(0.5 - 1e-13), run(0.5 + 1e-13)
    assert at.event_time("contact", "a") == 0.5
    assert at.t[int(np.searchsorted(at.t, 0.5)) + 1] - 0.5 == pytest.approx(
        before.t[int(np.searchsorted(before.t, 0.5 - 1e-13)) + 1] - (0.5 - 1e-13), rel=1e-6)
    for other in (before, after):
        assert [e.kind for e in at.events] == [e.kind for e in other.events]
        assert at.invariants.ok and other.invariants.ok
        tq = np.linspace(0.0, min(at.t[-1], other.t[-1]), 301)
        assert np.max(np.abs(np.interp(tq, at.t, at.x) - np.interp(tq, other.t, other.x))) < 1e-9
