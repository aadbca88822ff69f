"""Randomized cross-check over the admissible parameter space (issue 9, item 5).

A fixed, seeded sample of 48 models: 1-3 rods, alpha in [0.05, 1] (a quarter of the models all
alpha = 1), tau_f / tau_x in {0, 1e-6} or uniform in [0, 0.9], eps in [0.1, 10], later rods engaged by a
gap or an engage_time, mu in [0, 10] and every friction mode. On every model:

* the invariants hold in ``pt2`` at dt and dt/4 and in ``gl`` (result.invariants);
* the events are in time order, each rod's contact first, the capture or impact end last;
* ``pt2`` at dt and dt/4 and ``gl`` at dt/4 give the same impact script (where ``gl``'s first-order
  error cannot decide it: a capture decided by less than its error bound is reported, not hidden);
* where every rod has alpha = 1 and tau_f > 0, x(t) and the event times of ``pt2`` at dt/16 agree with
  the independent hybrid reference (tests/references/hybrid_ode.py: solve_ivp with event functions) to
  1e-7 in x and 5e-6 in the event times (second order with the constants of the fastest sampled rods:
  a short approach against a stiff rod puts 1.1e-5 into the approach end at dt/4, 7.7e-7 at dt/16; the
  stiffest rod of the generator's seeds 0-199, seed 68, 2.4e-6 into a separation at dt/16).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc
from fraccrash.model import Friction, Model, Rod, Simulation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from references.hybrid_ode import reference_solution  # noqa: E402

N_MODELS = 48
DT = 1e-3
T_END = 3.0
MODES = ("never", "always", "after-approach")


def random_model(seed: int) -> Model:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    classical = seed % 4 == 0
    rods = []
    for i in range(n):
        alpha = 1.0 if classical else float(rng.choice([1.0, rng.uniform(0.05, 1.0), rng.uniform(0.05, 1.0)]))
        tau_x = float(10 ** rng.uniform(-0.5, 2.0))
        kind = rng.integers(0, 4)
        ratio = [0.0, 1e-6, rng.uniform(0.0, 0.9), rng.uniform(0.0, 0.9)][kind]
        if classical and ratio == 0.0:
            ratio = 1e-6
        eps = float(10 ** rng.uniform(-1.0, 1.0))
        if i == 0:
            rods.append(Rod(f"r{i}", alpha, tau_x, ratio * tau_x, eps, gap=0.0))
        elif rng.random() < 0.5:
            rods.append(Rod(f"r{i}", alpha, tau_x, ratio * tau_x, eps, gap=float(rng.uniform(0.0, 0.05))))
        else:
            rods.append(Rod(f"r{i}", alpha, tau_x, ratio * tau_x, eps, engage_time=float(rng.uniform(0.0, 0.1))))
    mu = float(rng.uniform(0.0, 10.0))
    return Model(rods=tuple(rods), friction=Friction(mu=mu, active=str(rng.choice(MODES))),
                 simulation=Simulation(t_end=T_END, dt=DT))


def check_event_order(r):
    ts = [e.t for e in r.events]
    assert ts == sorted(ts), r.events
    seen = set()
    for e in r.events:
        if e.rod is not None:
            if e.kind is fc.EventKind.CONTACT:
                seen.add(e.rod)
            else:
                assert e.rod in seen, f"{e.kind.value} of {e.rod} before its contact: {r.events}"
    if r.events and r.events[-1].kind is not fc.EventKind.IMPACT_END:
        assert not r.events_of("impact-end")


def capture_margin(r, mu):
    """How far the capture decision is from its threshold: min over the block's stops of ||F| - mu| / mu."""
    F = sum(r.forces.values())
    stops = [e.t for e in r.events if e.kind in (fc.EventKind.APPROACH_END, fc.EventKind.CAPTURE)]
    out = np.inf
    for ts in stops:
        k = int(np.argmin(np.abs(r.t - ts)))
        out = min(out, abs(abs(F[k]) - mu) / max(mu, 1e-300))
    return out


@pytest.fixture(scope="module")
def runs():
    out = []
    for seed in range(N_MODELS):
        m = random_model(seed)
        out.append((seed, m, fc.simulate(m, scheme="pt2", dt=DT), fc.simulate(m, scheme="pt2", dt=DT / 4),
                    fc.simulate(m, scheme="gl", dt=DT / 4)))
    return out


def test_sample_covers_the_space(runs):
    models = [m for _, m, *_ in runs]
    rods = [r for m in models for r in m.rods]
    assert {len(m.rods) for m in models} == {1, 2, 3}
    assert {m.friction.active for m in models} == set(MODES)
    assert any(r.tau_f == 0.0 for r in rods) and any(r.tau_f == pytest.approx(1e-6 * r.tau_x) for r in rods)
    assert min(r.alpha for r in rods) < 0.15 and any(r.engage_time is not None for r in rods)
    assert any(r.gap not in (None, 0.0) for r in rods)
    scripts = {r.script for _, _, r, _, _ in runs}
    assert len(scripts) >= 4, scripts


def test_invariants_and_event_order_hold(runs):
    for seed, _, *results in runs:
        for r in results:
            assert r.invariants.ok, (seed, r.scheme, r.dt, r.invariants.violations)
            check_event_order(r)


def test_pt2_nodes_obey_the_equation_of_motion(runs):
    """x'' = -F - q at every node of pt2 (a is the value right after the node, with the stored forces)."""
    for seed, _, *results in runs:
        for r in results[:2]:
            F = sum(r.forces.values())
            res = float(np.abs(r.a + F + r.friction).max()) / max(1.0, float(np.abs(F).max()))
            assert res < 1e-12, (seed, r.dt, res)


def test_scripts_agree_between_steps_and_schemes(runs):
    undecided = []
    for seed, m, a, b, g in runs:
        assert a.script == b.script, (seed, a.script, b.script, a.events, b.events)
        if g.script != b.script:
            # gl's first-order error (~1e-3 relative in forces at dt/4) can flip a capture decided closer
            undecided.append(seed)
            assert capture_margin(b, m.friction.mu) < 2e-2, (seed, b.script, g.script, b.events, g.events)
    assert len(undecided) <= 2, undecided


@pytest.mark.slow
def test_classical_models_match_the_hybrid_reference(runs):
    checked = 0
    for seed, m, _, _, _ in runs:
        if any(r.alpha != 1.0 or r.tau_f == 0.0 for r in m.rods):
            continue
        b = fc.simulate(m, scheme="pt2", dt=DT / 16)
        rods = [dict(eps=r.eps, tau_x=r.tau_x, tau_f=r.tau_f, gap=r.gap, engage_time=r.engage_time) for r in m.rods]
        t_stop = b.t[-1]
        tt = np.linspace(0.0, t_stop, 301)
        ref = reference_solution(rods, m.friction.mu, m.friction.active, min(t_stop + 1e-2, T_END), t_eval=tt,
                                 method="Radau", rtol=1e-11, atol=1e-13)
        err = np.max(np.abs(CubicHermiteSpline(b.t, b.x, b.v)(tt) - ref.x))
        assert err < 1e-7, (seed, err)
        names = [r.name for r in m.rods]
        ours = [(e.kind.value, names.index(e.rod) if e.rod else None, e.t) for e in b.events
                if e.kind.value not in ("impact-end",)]
        # the reference runs a little past the end of pt2's run (t_stop: capture, separation or t_end)
        theirs = [(e.kind, e.rod, e.t) for e in ref.events
                  if e.kind not in ("release", "reversal") and e.t <= t_stop + 1e-5]
        assert [k[:2] for k in ours] == [k[:2] for k in theirs], (seed, ours, theirs)
        # second order with the constant of the stiffest sampled rods: seed 68 of this generator (eps tau_x = 373)
        # puts 607 dt^2 into its separation (dt / 8 ... dt / 32), 2.4e-6 at dt / 16; over seeds 0-199 no other
        # event is further off than 2e-6
        assert max(abs(p[2] - q[2]) for p, q in zip(ours, theirs)) < 5e-6, (seed, ours, theirs)
        checked += 1
    assert checked >= 8
