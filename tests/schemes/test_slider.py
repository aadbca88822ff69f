"""The plastic slider (issue 11) in scheme pt2, against references that share no code with it.

* an independent alpha = 1 hybrid reference (tests/references/hybrid_slider.py: solve_ivp segments with
  event functions) for one and two rods, with and without friction: observed order of x and of the
  yield / yield-end times (log-log slope fits), energy and plastic work;
* the closed forms of the issue for a very stiff rod (eps -> infinity, checked to converge like 1/eps);
* f_y -> infinity (1e300) gives today's rods bit for bit within the same code (pt2 and gl);
* paper (the printed algorithm, which has no slider) refuses a model with a slider before any work.
Scheme gl's slider: tests/schemes/test_gl_slider.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fraccrash.errors import InputError
from fraccrash.events import EventKind
from fraccrash.model import Friction, Model, Rod, Simulation
from fraccrash.simulate import simulate

from references.hybrid_slider import solve
from slider_cases import CASES, ONE, ref_rods


def _slope(dts, errs):
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


@pytest.mark.parametrize("case", sorted(CASES))
def test_order_two_against_hybrid_reference(case):
    rods, friction = CASES[case]
    model = Model(rods=rods, friction=friction, simulation=Simulation(3.0, 1e-3))
    dts = [2e-3, 1e-3, 5e-4]
    errs, ev_errs = [], []
    for dt in dts:
        r = simulate(model, dt=dt)
        assert r.invariants.ok, r.status
        ref = solve(ref_rods(model), friction.mu, friction.active, 3.0, t_eval=np.array(r.t))
        errs.append(float(np.max(np.abs(r.x - ref.x))))
        mine = [(e.t, e.kind.value, e.rod) for e in r.events if e.kind.value in ("yield", "yield-end")]
        theirs = [(t, k, model.rods[i].name) for t, k, i in ref.events if k in ("yield", "yield-end")]
        assert [m[1:] for m in mine] == [t[1:] for t in theirs]
        assert theirs, "the case must yield"
        ev_errs.append(max(abs(a[0] - b[0]) for a, b in zip(mine, theirs)))
        # plastic sets and plastic work against the reference
        for i, rod in enumerate(model.rods):
            assert abs(r.plastic[rod.name][-1] - ref.p[i][-1]) < 50 * dt**2
            assert abs(r.energy.plastic[rod.name][-1] - ref.Wp[i][-1]) < 50 * dt**2
            assert np.all(np.diff(r.plastic[rod.name]) >= 0.0)
        assert abs(r.energy.residual[-1]) < 1e-12
    assert _slope(dts, errs) > 1.8, errs
    assert _slope(dts, ev_errs) > 1.7, ev_errs
    assert errs[-1] < 1e-6


def test_stiff_rod_closed_form_with_hardening():
    """eps -> infinity: x'' = -(f_y + H x) while the slider flows, x = sin(wt)/w - (f_y/H)(1 - cos wt)."""
    fy, H = 2.0, 3.0
    w = math.sqrt(H)
    t_stop = math.atan(H / (fy * w)) / w
    errs = []
    for eps in (1e3, 1e4, 1e5):
        m = Model(rods=(Rod("r", 1.0, 2e-3, 1e-3, eps, gap=0.0, yield_force=fy, hardening=H),),
                  simulation=Simulation(2.0, 1e-4))
        r = simulate(m)
        te = r.event_time("approach-end")
        k = r.t <= te
        exact = np.sin(w * r.t[k]) / w - (fy / H) * (1.0 - np.cos(w * r.t[k]))
        errs.append(max(float(np.max(np.abs(r.x[k] - exact))), abs(te - t_stop)))
    # the elastic part of the rod is O(1/eps): the error must fall by ~10 per decade of eps
    assert errs[-1] < 2e-5
    assert errs[0] / errs[-1] > 50


def test_stiff_rod_closed_form_no_hardening():
    """H = 0: constant deceleration f_y, the block stops at x = 1/(2 f_y) at t = 1/f_y."""
    fy = 2.0
    devs = []
    for eps in (1e3, 1e4, 1e5):
        m = Model(rods=(Rod("r", 1.0, 2e-3, 1e-3, eps, gap=0.0, yield_force=fy),), simulation=Simulation(2.0, 1e-4))
        r = simulate(m)
        devs.append(max(abs(r.event_time("approach-end") - 1 / fy), abs(r.max_crush[1] - 1 / (2 * fy))))
        # what stays is the plastic set; the elastic part f_y/eps recovers
        assert abs(r.permanent_crush[1] - (1 / (2 * fy) - fy / eps)) < 5.0 / eps
    assert devs[-1] < 1e-5
    assert devs[0] / devs[-1] > 50


MODELS_NO_SLIDER = {
    "classical": (Rod("long", 1.0, 75.575, 0.58, 1.0, gap=0.0),
                  Rod("short", 1.0, 77.941, 5e-7, 1.0, engage_time=0.046)),
    "fractional": (Rod("long", 0.328, 36.696, 0.103, 1.0, gap=0.0),
                   Rod("short", 0.95, 98.373, 1e-4, 1.0, engage_time=0.046)),
    "kelvin-voigt": (Rod("a", 0.7, 0.2, 0.0, 30.0, gap=0.0), Rod("b", 1.0, 0.1, 0.0, 20.0, gap=0.01)),
}


@pytest.mark.parametrize("dt", [2e-4, 2e-5])
@pytest.mark.parametrize("scheme", ["pt2", "gl"])
@pytest.mark.parametrize("name", sorted(MODELS_NO_SLIDER))
def test_infinite_yield_force_is_today_bit_for_bit(name, scheme, dt):
    """dt = 2e-5 is below the fractional short rod's t_r = 6.2e-5: a slider that could yield in that rod's
    contact layer would get the dt-scaled graded steps, one that cannot (f_y = 1e300) keeps today's."""
    import dataclasses

    rods = MODELS_NO_SLIDER[name]
    base = Model(rods=rods, friction=Friction(0.8, "after-approach"), simulation=Simulation(0.151, dt))
    huge = dataclasses.replace(base, rods=tuple(dataclasses.replace(r, yield_force=1e300, hardening=0.0)
                                                for r in rods))
    a, b = simulate(base, scheme=scheme), simulate(huge, scheme=scheme)
    for key in ("t", "x", "v", "a", "friction"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    for r in rods:
        assert np.array_equal(a.forces[r.name], b.forces[r.name])
        assert not np.any(b.plastic[r.name])
    assert a.events == b.events
    assert a.plastic is None and a.summary().get("permanent_crush") is None


@pytest.mark.parametrize("seed", range(4))
def test_random_sliders_against_reference(seed):
    """Random admissible alpha = 1 models with sliders (one or two rods, friction or none)."""
    rng = np.random.default_rng(1100 + seed)
    rods = []
    for i in range(1 + seed % 2):
        tf = 10 ** rng.uniform(-2, -0.5)
        rods.append(Rod(f"r{i}", 1.0, tf * rng.uniform(2, 20), tf, 10 ** rng.uniform(0.5, 1.5),
                        gap=0.0 if i == 0 else rng.uniform(0.01, 0.1), yield_force=rng.uniform(0.3, 3.0),
                        hardening=rng.choice([0.0, rng.uniform(0.1, 5.0)])))
    friction = Friction(rng.uniform(0.05, 0.5), "after-approach") if seed >= 2 else Friction()
    model = Model(rods=tuple(rods), friction=friction, simulation=Simulation(4.0, 5e-4))
    r = simulate(model)
    assert r.invariants.ok, r.status
    ref = solve(ref_rods(model), friction.mu, friction.active, 4.0, t_eval=np.array(r.t))
    assert float(np.max(np.abs(r.x - ref.x))) < 2e-5
    kinds = [e.kind.value for e in r.events if e.kind in (EventKind.YIELD, EventKind.YIELD_END)]
    assert kinds == [k for _, k, _ in ref.events if k in ("yield", "yield-end")]


def test_paper_refuses_a_slider():
    model = Model(rods=ONE, simulation=Simulation(1.0, 1e-3))
    with pytest.raises(InputError, match=r"a\.yield_force: scheme 'paper' has no plastic slider.*pt2"):
        simulate(model, scheme="paper")


FRACTIONAL = {
    "fractional-zener": (Rod("a", 0.6, 0.5, 0.05, 10.0, gap=0.0, yield_force=1.5, hardening=2.0),
                         Rod("b", 0.8, 0.8, 0.1, 20.0, gap=0.05, yield_force=2.0)),
    "fractional-kelvin-voigt": (Rod("a", 0.7, 0.2, 0.0, 10.0, gap=0.0, yield_force=1.0, hardening=1.0),),
    # alpha = 1 Kelvin-Voigt: the contact force jump eps tau_x v = 1 exceeds f_y = 0.5, so it yields at contact
    "kelvin-voigt-yields-at-contact": (Rod("a", 1.0, 0.1, 0.0, 10.0, gap=0.0, yield_force=0.5, hardening=1.0),),
}


@pytest.mark.parametrize("name", sorted(FRACTIONAL))
def test_fractional_rods_with_sliders_self_convergence(name):
    """alpha < 1 (no closed form): successive differences of x fall at order ~2 (measured 1.76-1.89 for the
    Zener pair, 1.72-1.94 for the Kelvin-Voigt rod), the invariants hold and the energy account closes."""
    model = Model(rods=FRACTIONAL[name], friction=Friction(0.2, "after-approach"), simulation=Simulation(3.0, 1e-3))
    dts = [2e-3, 1e-3, 5e-4, 2.5e-4]
    runs = [simulate(model, dt=dt) for dt in dts]
    for r in runs:
        assert r.invariants.ok, r.status
        assert abs(r.energy.residual[-1]) < 1e-12
        assert all(np.all(np.diff(p) >= 0.0) and p[-1] > 0 for p in r.plastic.values())
        assert [e.kind for e in r.events] == [e.kind for e in runs[-1].events]
    tt = np.linspace(0.0, min(r.t[-1] for r in runs), 400)
    xs = [np.interp(tt, r.t, r.x) for r in runs]
    diffs = [float(np.max(np.abs(a - b))) for a, b in zip(xs, xs[1:])]
    assert _slope(dts[1:], diffs) > 1.6, diffs
    if name == "kelvin-voigt-yields-at-contact":
        r = runs[-1]
        assert r.forces["a"][0] == 0.5 and [e.kind.value for e in r.events[:2]] == ["contact", "yield"]
        assert np.all(r.forces["a"] <= 0.5 + 1.0 * r.plastic["a"] + 1e-12)


def test_a_decreasing_plastic_set_is_reported():
    """The invariant check sees a plastic set that decreases (here made so by hand after a correct run)."""
    from fraccrash.result import SimulationResult

    r = simulate(Model(rods=ONE, simulation=Simulation(3.0, 1e-3)))
    assert r.invariants.ok
    p = np.array(r.plastic["a"])
    p[-5:] *= 0.5
    bad = SimulationResult(scheme=r.scheme, dt=r.dt, t=r.t, x=r.x, v=r.v, a=r.a, forces=dict(r.forces),
                           friction=r.friction, phase=r.phase, events=r.events, script=r.script, status=r.status,
                           plastic={"a": p})
    assert not bad.invariants.ok
    assert "plastic_set_decreasing" in " ".join(bad.invariants.violations)


@pytest.mark.parametrize("seed", range(3))
def test_random_models_with_sliders_keep_the_invariants(seed):
    """Random admissible models (1-3 rods, any alpha, tau_f = 0 included, sliders with and without hardening on
    most rods, every friction mode): no invariant is violated, the energy account closes with the plastic work,
    no plastic set decreases. (200 such models were checked this way by hand; rods engaged by engage_time are
    left out: an alpha = 1 Kelvin-Voigt rod engaged while the block moves away has a negative contact force
    jump with or without a slider, a known pre-existing case reported by the invariants.)"""
    rng = np.random.default_rng(2200 + seed)
    for _ in range(6):
        rods = []
        for i in range(int(rng.integers(1, 4))):
            tf = float(rng.choice([0.0, 10 ** rng.uniform(-6, -0.5)]))
            tx = (tf if tf > 0 else 10 ** rng.uniform(-3, -1)) * rng.uniform(1.5, 50)
            slider = {}
            if rng.random() < 0.8:
                slider["yield_force"] = 10 ** rng.uniform(-1, 1.5)
                if rng.random() < 0.6:
                    slider["hardening"] = float(rng.choice([0.0, 10 ** rng.uniform(-1, 2)]))
            rods.append(Rod(f"r{i}", float(rng.choice([1.0, rng.uniform(0.2, 1.0)])), tx, tf,
                            10 ** rng.uniform(-0.5, 2.5), gap=0.0 if i == 0 else rng.uniform(0, 0.1), **slider))
        friction = Friction(rng.uniform(0, 2), str(rng.choice(["never", "always", "after-approach"])))
        r = simulate(Model(rods=tuple(rods), friction=friction, simulation=Simulation(3.0, 1e-3)))
        assert r.invariants.ok, (rods, friction, r.status)
        assert abs(r.energy.residual[-1]) < 1e-9
        if r.plastic is not None:
            assert all(np.all(np.diff(p) >= 0.0) for p in r.plastic.values())


# A stiff rod (t_r = tau_f^(1/alpha) = 5e-5 ... 6.2e-5, above dt) that yields inside its contact layer,
# 0.65 - 0.85 t_r after its contact: the paper's fractional two-rod model with sliders (benchmarks/bench_slider.py),
# its short rod as there (alpha = 0.95) or with alpha = 0.8 / 1 and t_r = 5e-5 (f_y about the force it has
# 0.8 t_r after its contact without a slider); "all-alpha-1" has both rods at alpha = 1, for the hybrid reference.
STIFF_YIELD = {"alpha-0.95": (0.328, 0.95, 1e-4, 30.0), "alpha-0.8": (0.328, 0.8, 5e-5 ** 0.8, 6.36),
               "alpha-1": (0.328, 1.0, 5e-5, 49.3), "all-alpha-1": (1.0, 1.0, 5e-5, 49.3)}


def _stiff_yield_model(name):
    alpha_long, alpha, tau_f, fy = STIFF_YIELD[name]
    return Model(rods=(Rod("long", alpha_long, 36.696, 0.103, 1.0, gap=0.0, yield_force=2.5, hardening=20.0),
                       Rod("short", alpha, 98.373, tau_f, 1.0, engage_time=0.046, yield_force=fy, hardening=0.0)),
                 friction=Friction(0.5, "after-approach"), simulation=Simulation(0.151, 1e-4))


@pytest.mark.parametrize("name", sorted(STIFF_YIELD))
def test_stiff_rod_yielding_in_its_contact_layer_converges_at_order_two(name):
    """dt between 0.16 t_r and 0.8 t_r: the graded steps after the contact scale with dt, so x, the short
    rod's yield and yield-end times and its plastic set converge at order ~2 (measured slopes 1.76-1.90;
    with steps graded from 0.1 t_r whatever dt, they levelled off at 8e-8, slopes 0.03-0.12). Reference:
    the independent hybrid solution when every rod has alpha = 1, else the same scheme at dt = 1.25e-6
    (no other scheme reaches 1e-9 for alpha < 1)."""
    model = _stiff_yield_model(name)
    exact = name == "all-alpha-1"
    ref = simulate(model, dt=1.25e-6)
    t_r = model.rods[1].tau_f ** (1.0 / model.rods[1].alpha)
    t_c = ref.event_time("contact", "short")

    def times(r):
        return r.event_time("yield", "short"), r.event_time("yield-end", "short")

    dts = [4e-5, 2e-5, 1e-5]
    errs = []
    for dt in dts:
        r = simulate(model, dt=dt)
        assert r.invariants.ok and [e.kind for e in r.events] == [e.kind for e in ref.events]
        if exact:
            h = solve(ref_rods(model), 0.5, "after-approach", 0.151, t_eval=np.array(r.t))
            mine = [(e.kind.value, model.rods.index(next(q for q in model.rods if q.name == e.rod)))
                    for e in r.events if e.rod is not None]
            assert mine == [(k, i) for _, k, i in h.events if i is not None]
            x_ref = h.x
            t_ref = [next(t for t, k, i in h.events if k == kind and i == 1) for kind in ("yield", "yield-end")]
            p_ref = float(h.p[1][-1])
        else:
            x_ref, t_ref, p_ref = np.interp(r.t, ref.t, ref.x), times(ref), float(ref.plastic["short"][-1])
        assert 0.0 < t_ref[0] - t_c < t_r
        errs.append([float(np.max(np.abs(r.x - x_ref))), *(abs(a - b) for a, b in zip(times(r), t_ref)),
                     abs(float(r.plastic["short"][-1]) - p_ref)])
    for k, what in enumerate(("x", "yield time", "yield-end time", "plastic set")):
        e = [row[k] for row in errs]
        assert _slope(dts, e) > 1.7, (what, e)
    assert errs[-1][0] < 6e-9


def _layer_starts(r, rod):
    """Times at which a layer of ``rod`` starts: its contacts and re-contacts, and friction switches."""
    return [e.t for e in r.events if (e.rod == rod and e.kind.value in ("contact", "recontact"))
            or e.kind.value == "approach-end"]


@pytest.mark.parametrize("seed", range(12))
def test_a_yield_in_a_stiff_contact_layer_is_always_finely_graded(seed):
    """The dt-scaled grading is chosen where a layer starts by a bound on the force the layer can reach
    (glassy modulus times the compression it can gain); the bound must not miss a yield. Random two-rod
    models with a stiff second rod (dt < t_r < 20 dt) and a yield force between 0.2 and 1.5 times the force
    that rod has 3 t_r after its contact without a slider: whenever it yields or stops yielding within 3 t_r of
    the start of one of its layers (contact, re-contact, friction switch), that layer's first step is theta dt
    = 0.1 dt if t_r < dt / theta (else the steps there are dt: no layer is graded). (The draws reach contact
    layers only: at the block's stop these stiff rods are far below their peak force.)"""
    import dataclasses

    rng = np.random.default_rng(900 + seed)
    dt = 1e-5
    hits = 0
    for _ in range(6):
        alpha = rng.uniform(0.6, 1.0)
        t_r = dt * rng.uniform(1.5, 20.0)
        tau_f = t_r ** alpha
        probe = Model(rods=(Rod("long", rng.uniform(0.3, 1.0), 36.7, 0.1, 1.0, gap=0.0),
                            Rod("short", alpha, tau_f * rng.uniform(20.0, 2e4), tau_f, rng.uniform(0.2, 5.0),
                                engage_time=0.02)),
                      friction=Friction(rng.uniform(0.2, 2.0), "after-approach"), simulation=Simulation(0.12, dt))
        free = simulate(probe)
        fy = float(np.interp(0.02 + 3 * t_r, free.t, free.forces["short"])) * rng.uniform(0.2, 1.5)
        if not fy > 0.0:
            continue
        short = dataclasses.replace(probe.rods[1], yield_force=fy, hardening=0.0)
        r = simulate(dataclasses.replace(probe, rods=(probe.rods[0], short)))
        assert r.invariants.ok
        starts = _layer_starts(r, "short")
        for e in r.events:
            if e.rod != "short" or e.kind.value not in ("yield", "yield-end"):
                continue
            before = [s for s in starts if s <= e.t]
            if not before or e.t - before[-1] >= 3 * t_r:
                continue
            hits += 1
            n = int(np.searchsorted(r.t, before[-1]))
            first = 0.1 * dt if t_r < 10 * dt else dt
            assert r.t[n] == before[-1] and r.t[n + 1] - r.t[n] == pytest.approx(first, rel=1e-9), (e, t_r, fy)
    assert hits > 0
