"""Memory through separation and re-contact, in pt2 and gl, against exact alpha = 1 solutions.

A separated rod keeps its compression y, which relaxes under its own law (y' = -y / tau_x); it
re-contacts when the block catches up with its free end, x - g = y, and its force resumes from that
state. The re-contact time therefore measures the memory carried through separation, and the force
after it measures the memory carried through re-contact (a rod whose history were restarted would
push with the wrong force). References (no fraccrash import): tests/references/hybrid_ode.py for
Zener rods, tests/references/kelvin_voigt.py when the re-contacting rod is Kelvin-Voigt (tau_f = 0),
whose force jumps at re-contact from 0 to eps (y + tau_x v).
"""

import numpy as np
import pytest
from eoc import EOCRecorder
from references.hybrid_ode import reference_solution
from references.kelvin_voigt import kv_reference

import fraccrash as fc

FRONT = dict(eps=1.0, tau_x=3.0, tau_f=0.01, gap=0.0)
BACK = dict(eps=2.5, tau_x=4.0, tau_f=0.07, gap=0.02)
MU = 1.0
T_END = 0.5
STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
EVENTS = [("contact", 1), ("approach-end", None), ("separation", 0), ("recontact", 0), ("capture", None)]


def model_of(rods):
    return fc.Model(rods=tuple(fc.Rod(f"r{i}", 1.0, r["tau_x"], r["tau_f"], r["eps"], gap=r["gap"])
                               for i, r in enumerate(rods)), friction=fc.Friction(mu=MU, active="after-approach"))


def _zener_reference():
    return reference_solution([FRONT, BACK], MU, "after-approach", T_END)


def _kv_reference():
    return kv_reference([dict(FRONT, tau_f=0.0), BACK], MU, "after-approach", T_END)


def measure(scheme, kv):
    """Errors over the run up to capture: x, v, each rod's force (KV force away from its jump), events."""
    rods = [dict(FRONT, tau_f=0.0) if kv else FRONT, BACK]
    ref = _kv_reference() if kv else _zener_reference()
    t_cap = ref.first("capture")
    t_rec = ref.first("recontact", 0)
    rec = {k: EOCRecorder(k) for k in ("x", "v", "f0", "f1", "events")}
    for dt in STEPS:
        r = fc.simulate(model_of(rods), scheme=scheme, dt=dt, t_end=T_END)
        assert r.script is fc.Script.CAPTURE_REBOUND_ALL
        assert [(e.kind.value, e.rod) for e in r.events][:6] == [
            ("contact", "r0"), ("contact", "r1"), ("approach-end", None), ("separation", "r0"),
            ("recontact", "r0"), ("capture", None)]
        keep = r.t < t_cap - 2 * dt
        if kv:
            x, v, f = ref.state(r.t[keep])
        else:
            x, v, f = ref.x_at(r.t[keep]), ref.v_at(r.t[keep]), ref.f_at(r.t[keep])
        rec["x"].add(dt, np.abs(r.x[keep] - x).max())
        rec["v"].add(dt, np.abs(r.v[keep] - v).max())
        # a Kelvin-Voigt force jumps at contact (t = 0) and at re-contact: compared away from the jumps
        # (between the exact and the computed re-contact, which gl places up to 3.5 dt late)
        tk = r.t[keep]
        lo, hi = sorted((t_rec, r.event_time("recontact", "r0")))
        smooth = ((tk < lo - 2 * dt) | (tk > hi + 2 * dt)) & (tk > 2 * dt) if kv else np.ones(tk.size, bool)
        rec["f0"].add(dt, np.abs(r.forces["r0"][keep] - f[0])[smooth].max())
        rec["f1"].add(dt, np.abs(r.forces["r1"][keep] - f[1]).max())
        rec["events"].add(dt, max(abs(r.event_time(k, None if i is None else f"r{i}") - ref.first(k, i))
                                  for k, i in EVENTS))
    return rec


# Error constants at dt = 1.25e-4 (error / dt^2 for pt2, error / dt for gl), measured; asserts allow 1.5x.
BOUNDS = {
    ("pt2", False): dict(x=0.648, v=9.45, f0=917, f1=120, events=21.1),
    ("pt2", True): dict(x=0.605, v=6.46, f0=19.4, f1=113, events=25.2),
    ("gl", False): dict(x=0.186, v=1.96, f0=54, f1=13, events=4.05),
    ("gl", True): dict(x=0.169, v=2.18, f0=13.1, f1=11.4, events=5.58),
}


@pytest.mark.parametrize("kv", [False, True], ids=["zener", "kelvin-voigt"])
def test_pt2_recontact_keeps_the_memory_at_second_order(kv):
    rec = measure("pt2", kv)
    for key, e in rec.items():
        assert 1.95 < e.order < 2.05, e.table()
        assert e.errors[-1] < 1.5 * BOUNDS["pt2", kv][key] * STEPS[-1] ** 2, e.table()


@pytest.mark.parametrize("kv", [False, True], ids=["zener", "kelvin-voigt"])
def test_gl_recontact_keeps_the_memory_at_first_order(kv):
    rec = measure("gl", kv)
    for key, e in rec.items():
        # measured orders 0.98 ... 1.05; the Kelvin-Voigt re-contact time 0.81 (3.7, 3.4, 3.5, 5.6 dt)
        low = 0.75 if (kv and key == "events") else 0.95
        assert low < e.order < 1.1, e.table()
        assert e.errors[-1] < 1.5 * BOUNDS["gl", kv][key] * STEPS[-1], e.table()


@pytest.mark.parametrize("scheme", ["pt2", "gl"])
@pytest.mark.parametrize("kv", [False, True], ids=["zener", "kelvin-voigt"])
def test_separation_and_recontact_times_lie_in_the_step_where_the_force_changes(scheme, kv):
    """Events agree with the arrays: a separation lies between the last node with force and the first
    without, a re-contact between the last node without force and the first with it."""
    rods = [dict(FRONT, tau_f=0.0) if kv else FRONT, BACK]
    for dt in (1e-3, 7e-4, 5e-4):
        r = fc.simulate(model_of(rods), scheme=scheme, dt=dt, t_end=T_END)
        f = r.forces["r0"]
        t_sep, t_rec = r.event_time("separation", "r0"), r.event_time("recontact", "r0")
        k_sep = int(np.flatnonzero((r.t >= t_sep - 1e-12) & (f == 0.0))[0])      # first node without force
        assert f[k_sep - 1] > 0.0 and r.t[k_sep - 1] - 1e-12 <= t_sep <= r.t[k_sep] + 1e-12, (dt, t_sep)
        k_rec = int(np.flatnonzero((r.t > t_sep) & (f > 0.0))[0])               # first node with force again
        assert f[k_rec - 1] == 0.0 and r.t[k_rec - 1] - 1e-12 <= t_rec <= r.t[k_rec] + 1e-12, (dt, t_rec)


# halving and non-halving steps: where a re-contact falls inside its step differs from one to the next
STEADY_STEPS = (1e-3, 5e-4, 3.5e-4, 2.5e-4, 1.7e-4, 1.25e-4, 8e-5, 6.25e-5, 3.125e-5)


def test_pt2_kelvin_voigt_recontact_error_constant_is_steady_in_dt():
    """x error / dt^2 of the alpha = 1 Kelvin-Voigt re-contact case stays within a factor 2 of its median
    over halving and non-halving dt, and the velocity's within 1.5 (an O(dt) error switched on by where the
    re-contact falls in its step, or by rounding, shows as an erratic constant that a slope over halving
    steps can miss). At the re-contact node the left limit of the force is the separated rod's 0 and the
    right limit the exact jump eps (y + tau_x v)."""
    rods = [dict(FRONT, tau_f=0.0), BACK]
    ref = _kv_reference()
    t_cap = ref.first("capture")
    cx, cv = [], []
    for dt in STEADY_STEPS:
        r = fc.simulate(model_of(rods), scheme="pt2", dt=dt, t_end=T_END)
        keep = r.t < t_cap - 2 * dt
        x, v, _ = ref.state(r.t[keep])
        cx.append(np.abs(r.x[keep] - x).max() / dt ** 2)
        cv.append(np.abs(r.v[keep] - v).max() / dt ** 2)
        k = int(np.flatnonzero(r.t == r.event_time("recontact", "r0"))[0])
        # 0 to the rounding of A y + B (A ~ 2 eps tau_x / tau on a short re-contact step: 7e-12 measured);
        # the jump itself is 0.029
        assert abs(r.forces_left["r0"][k]) < 1e-8, (dt, r.forces_left["r0"][k])
        _, _, f = ref.state(np.array([r.t[k] + 1e-13]))
        assert abs(r.forces["r0"][k] - f[0, 0]) < 50.0 * dt ** 2, (dt, r.forces["r0"][k], f[0, 0])
    cx, cv = np.array(cx), np.array(cv)
    table = "\n".join(f"{dt:10.3g} {a:8.3f} {b:8.2f}" for dt, a, b in zip(STEADY_STEPS, cx, cv))
    assert np.all(cx <= 2.0 * np.median(cx)) and np.all(cx >= 0.5 * np.median(cx)), table
    assert np.all(cv <= 1.5 * np.median(cv)) and np.all(cv >= cv.max() / 1.5), table


def newton_residual(r):
    """max over the nodes of |a + sum f + q| / max(1, max |sum f|): the equation of motion x'' = -F - q (block
    units), which a (the value right after a node) must satisfy with the stored forces."""
    F = sum(r.forces.values())
    return float(np.abs(r.a + F + r.friction).max() / max(1.0, float(np.abs(F).max())))


@pytest.mark.parametrize("kv", [False, True], ids=["zener", "kelvin-voigt"])
def test_pt2_acceleration_at_the_recontact_node_obeys_the_equation_of_motion(kv):
    """A Kelvin-Voigt rod's force jumps at re-contact (0 -> eps (y + tau_x v), the reference's value): the
    node carries the force after the jump and the acceleration of that force, not the one of the trial step."""
    rods = [dict(FRONT, tau_f=0.0) if kv else FRONT, BACK]
    ref = _kv_reference() if kv else None
    for dt in (1e-3, 7e-4, 5e-4):
        r = fc.simulate(model_of(rods), scheme="pt2", dt=dt, t_end=T_END)
        assert r.events_of("recontact", "r0")
        assert newton_residual(r) < 1e-12, (dt, newton_residual(r))
        if kv:
            # the force right after the jump: eps (y + tau_x v) of the reference at its re-contact, to the
            # scheme's error (the re-contact time itself is off by ~25 dt^2)
            k = int(np.argmin(np.abs(r.t - r.event_time("recontact", "r0"))))
            t_rec = ref.first("recontact", 0)
            f_ref = float(ref.state(np.array([t_rec + 1e-12]))[2][0][0])
            assert f_ref > 0.02 and abs(r.forces["r0"][k] - f_ref) < 100 * dt ** 2, (dt, r.forces["r0"][k], f_ref)


def test_pt2_fractional_recontact_keeps_the_memory_against_gl():
    """A fractional rod (alpha = 0.99: the only exact references here are for alpha = 1) that separates and
    re-contacts: pt2 against gl, an independent discretisation (Grunwald-Letnikov, its own kernel, first
    order), Richardson-extrapolated from dt = 1.25e-4 and 6.25e-5. A rod whose history restarted at the
    re-contact pushes with the wrong force: measured, that separates the block instead of capturing it and
    moves x(0.35) by 8e-3. Measured agreement: x(0.35) 5.6e-7, re-contact 3.9e-5, capture 6.4e-6."""
    m = fc.Model(rods=(fc.Rod("r0", 0.99, 3.0, 0.0099, 1.0, gap=0.0), fc.Rod("r1", 1.0, 4.0, 0.07, 2.5, gap=0.02)),
                 friction=fc.Friction(mu=MU, active="after-approach"))
    p = fc.simulate(m, scheme="pt2", dt=1e-3, t_end=0.6)
    g1, g2 = (fc.simulate(m, scheme="gl", dt=dt, t_end=0.6) for dt in (1.25e-4, 6.25e-5))
    assert p.script is g1.script is g2.script is fc.Script.CAPTURE_REBOUND_ALL
    assert p.events_of("recontact", "r0")

    def extrapolated(get):
        return 2.0 * get(g2) - get(g1)

    x_ref = extrapolated(lambda r: float(np.interp(0.35, r.t, r.x)))
    assert abs(float(np.interp(0.35, p.t, p.x)) - x_ref) < 5e-6
    assert abs(p.event_time("recontact", "r0") - extrapolated(lambda r: r.event_time("recontact", "r0"))) < 2e-4
    assert abs(p.event_time("capture") - extrapolated(lambda r: r.event_time("capture"))) < 1e-4
