"""Physics invariants on every run, and the stick threshold (issue 9, items 1 and 4).

References: the hybrid alpha = 1 solution (tests/references/hybrid_ode.py, solve_ivp with event
functions), and a Kelvin-Voigt ODE integrated here with scipy; neither shares code with the schemes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fraccrash as fc
from fraccrash.cli import main
from fraccrash.model import Friction, Model, Rod, Simulation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from references.hybrid_ode import reference_solution  # noqa: E402
from references.scripts import reference_script  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ONE_ROD = dict(eps=5.0, tau_x=2.0, tau_f=0.2, gap=0.0)
F_T2 = 3.9479102984129426          # sum f at the approach end, from the hybrid reference (printed by the issue)


def one_rod(mu: float, mode: str = "after-approach") -> Model:
    return Model(rods=(Rod("r0", 1.0, 2.0, 0.2, 5.0, gap=0.0),), friction=Friction(mu=mu, active=mode),
                 simulation=Simulation(t_end=1.0, dt=1e-4))


def test_reference_threshold_and_script():
    ref = reference_solution([ONE_ROD], 0.0, "after-approach", 0.5)
    t2 = ref.first("approach-end")
    assert float(np.sum(ref.f_at(t2))) == pytest.approx(F_T2, rel=1e-10)
    ref = reference_solution([ONE_ROD], F_T2 * (1 - 1e-5), "after-approach", 1.0)
    assert reference_script(ref.events)[0] == "capture-rebound-all"
    assert ref.x[-1] == pytest.approx(0.16397449342545062, abs=1e-10)


@pytest.mark.parametrize("dt", [1e-4, 1e-5])
def test_stop_in_a_step_that_starts_at_rest(dt):
    """The issue's model: mu just below F(T2); the block slides back and stops within the first step."""
    mu = F_T2 * (1 - 1e-5)
    ref = reference_solution([ONE_ROD], mu, "after-approach", 1.0)
    r = fc.simulate(one_rod(mu), dt=dt)
    assert r.script is fc.Script.CAPTURE_REBOUND_ALL
    assert r.final[1] == pytest.approx(ref.x[-1], abs=1e-8)
    # second order: 3.1e-8 at dt = 1e-4, 3.5e-10 at 1e-5 (the capture comes 5e-6 after the approach end)
    assert r.event_time("capture") == pytest.approx(ref.first("capture"), abs=1e-7 * (dt / 1e-4) ** 2)
    assert np.all(np.diff(r.energy.friction) >= -1e-15) and r.invariants.ok


@pytest.mark.slow
@pytest.mark.parametrize("name", ["one-rod", "paper-two-rod-classical", "paper-two-rod-fractional"])
def test_threshold_scan(name):
    """mu = F(T2)(1 - d), d = 1e-2 ... 1e-8: friction work never decreases; alpha = 1: the exact script."""
    if name == "one-rod":
        model = one_rod(0.0)
    else:
        model = fc.load_model(EXAMPLES / f"{name}.toml")
    classical = all(r.alpha == 1.0 for r in model.rods)
    rods = [dict(eps=r.eps, tau_x=r.tau_x, tau_f=r.tau_f, gap=r.gap, engage_time=r.engage_time) for r in model.rods]
    if classical:
        ref0 = reference_solution(rods, 0.0, "after-approach", 0.3, method="Radau", rtol=1e-11, atol=1e-13)
        F2 = float(np.sum(ref0.f_at(ref0.first("approach-end"))))
    else:   # no closed form: F(T2) of pt2 at dt = 1e-5 (the scan only needs to straddle the threshold)
        r0 = fc.simulate(model.with_values({"friction.mu": 0.0}), dt=1e-5, t_end=0.2)
        F2 = float(sum(f[np.argmin(np.abs(r0.t - r0.event_time("approach-end")))] for f in r0.forces.values()))
    for d in 10.0 ** -np.arange(2, 9):
        mu = F2 * (1 - d)
        r = fc.simulate(model.with_values({"friction.mu": mu}), dt=1e-4, t_end=1.0)
        assert r.invariants.ok, (d, r.invariants.violations)
        assert np.all(np.diff(r.energy.friction) >= -1e-15), d
        assert r.energy.friction[-1] >= -1e-15   # the rounding the increments above are allowed
        if classical:
            ref = reference_solution(rods, mu, "after-approach", 1.0, method="Radau", rtol=1e-11, atol=1e-13)
            assert r.script.value == reference_script(ref.events)[0], (d, r.events, ref.events)
        else:
            assert r.script is fc.Script.CAPTURE_REBOUND_ALL, (d, r.events)


@pytest.mark.parametrize("scheme", ["pt2", "gl", "paper"])
@pytest.mark.parametrize("mode", ["always", "after-approach"])
def test_friction_work_never_decreases(scheme, mode):
    model = fc.load_model(EXAMPLES / "paper-two-rod-fractional.toml")
    for mu in (0.5, 3.0, 3.3, 8.0):
        m = Model(rods=model.rods, friction=Friction(mu=mu, active=mode))
        r = fc.simulate(m, scheme=scheme, dt=2e-4, t_end=2.0)
        assert np.all(np.diff(r.energy.friction) >= -1e-15), (mu, np.diff(r.energy.friction).min())
        assert r.invariants.ok, r.invariants.violations


def test_kelvin_voigt_contact_off_the_grid_adds_no_spurious_work():
    """alpha = 1, tau_f = 0, contact at gap 0.0123 (inside a step): the rod's work against an ODE."""
    eps, tau_x, gap = 2.0, 3.0, 0.0123
    m = Model(rods=(Rod("front", 1.0, 1.0, 0.2, 1.0, gap=0.0), Rod("kv", 1.0, tau_x, 0.0, eps, gap=gap)),
              simulation=Simulation(t_end=0.05, dt=1e-4))
    r = fc.simulate(m, t_end=0.05)
    assert np.abs(r.energy.residual).max() < 1e-12      # the trapezoidal account closes to rounding

    # independent: front rod (Zener ODE) + Kelvin-Voigt rod from the gap on; state x, v, f1, W_kv
    def rhs(t, z, on):
        x, v, f1, _ = z
        fkv = eps * ((x - gap) + tau_x * v) if on else 0.0
        return [v, -(f1 + fkv), (1.0 * (x + 1.0 * v) - f1) / 0.2, fkv * v]

    hit = lambda t, z, on: z[0] - gap
    hit.terminal = True
    s1 = solve_ivp(rhs, (0, 0.05), [0, 1, 0, 0], args=(False,), events=hit, rtol=1e-12, atol=1e-14)
    tc = s1.t_events[0][0]
    s2 = solve_ivp(rhs, (tc, 0.05), s1.y_events[0][0], args=(True,), rtol=1e-12, atol=1e-14)
    assert r.event_time("contact", "kv") == pytest.approx(tc, abs=1e-10)
    assert r.energy.rods["kv"][-1] == pytest.approx(s2.y[3, -1], abs=1e-7)


def test_gl_with_a_huge_stiffness_is_flagged(tmp_path, capsys):
    """gl with eps = 1e8 at dt = 1e-4 is unstable: the result says so (status, invariants, CLI warning)."""
    m = Model(rods=(Rod("r", 0.5, 2.0, 0.1, 1e8, gap=0.0),), simulation=Simulation(t_end=0.3, dt=1e-4))
    r = fc.simulate(m, scheme="gl")
    assert not r.invariants.ok and "invariant violated" in r.message
    names = {v.split(":")[0] for v in r.invariants.violations}
    assert "energy_created" in names
    s = r.summary()["invariants"]
    assert s["ok"] is False and s["checks"]["energy_created"]["ok"] is False
    good = fc.simulate(m, scheme="pt2")
    assert good.invariants.ok and good.summary()["invariants"]["ok"] is True
    # the CLI: a warning line on stderr, exit code 0, the flag in summary.json
    f = tmp_path / "stiff.toml"
    f.write_text('[simulation]\nt_end = 0.3\ndt = 1e-4\nscheme = "gl"\n[[rods]]\nname = "r"\nalpha = 0.5\n'
                 'tau_x = 2.0\ntau_f = 0.1\neps = 1e8\ngap = 0.0\n')
    assert main(["simulate", str(f), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "energy_created" in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["invariants"]["ok"] is False and "invariant violated" in summary["status"]


def test_invariant_checks_can_fail():
    """Each check catches a violation built by hand (so none of them is vacuous)."""
    from fraccrash.result import SimulationResult

    t = np.linspace(0.0, 1.0, 11)
    x = 0.1 * t
    base = dict(scheme="pt2", dt=0.1, t=t, x=x, v=np.full(11, 0.1), a=np.zeros(11), phase=np.array(["free"] * 11),
                script=fc.Script.UNFINISHED, status="reached t_end", mu=1.0)
    ev = (fc.Event(0.0, fc.EventKind.CONTACT, "r"),)
    ok = SimulationResult(forces={"r": np.full(11, 0.01)}, friction=np.zeros(11), events=ev, **base)
    assert ok.invariants.ok
    neg = SimulationResult(forces={"r": np.r_[0.01, -0.01, np.full(9, 0.01)]}, friction=np.zeros(11), events=ev,
                           **base)
    assert "negative_force" in neg.message
    sep = SimulationResult(forces={"r": np.full(11, 0.01)}, friction=np.zeros(11),
                           events=ev + (fc.Event(0.45, fc.EventKind.SEPARATION, "r"),), **base)
    assert "force_while_separated" in sep.message
    along = SimulationResult(forces={"r": np.zeros(11)}, friction=np.full(11, -1.0), events=ev, **base)
    assert "friction_along_motion" in along.message
    cap = SimulationResult(forces={"r": np.full(11, 2.0)}, friction=np.zeros(11),
                           events=ev + (fc.Event(1.0, fc.EventKind.CAPTURE),), **base)
    assert "capture_outside_friction_cone" in cap.message


def test_friction_switch_steps_ask_only_for_a_coulomb_mix():
    """A step in which the Coulomb force changes direction (``gl``'s reversal) carries the step's mean friction:
    its q times the net displacement is not its work, so only |q| <= mu is asked there; the same step not
    declared, or declared with |q| > mu, is a violation."""
    from fraccrash.result import SimulationResult

    t = np.linspace(0.0, 1.0, 11)
    # the block moves forward, turns inside step 5 (after its middle: mean friction +0.4 mu) and moves back
    v = np.r_[np.full(5, 0.1), np.full(6, -0.1)]
    x = np.r_[0.0, np.cumsum(0.1 * v[:-1])]   # gl: x_{n+1} = x_n + h v_n
    q = np.r_[np.full(5, 1.0), 0.4, np.full(5, -1.0)]
    base = dict(scheme="gl", dt=0.1, t=t, x=x, v=v, a=np.zeros(11), phase=np.array(["free"] * 11),
                script=fc.Script.UNFINISHED, status="reached t_end", mu=1.0, forces={"r": np.zeros(11)},
                events=(fc.Event(0.0, fc.EventKind.CONTACT, "r"),))
    assert x[6] - x[5] < 0 and q[5] * (x[6] - x[5]) < 0   # the nodal product has the wrong sign at the turn
    along = {c.name: c for c in SimulationResult(friction=q, friction_switch=(5,), **base).invariants.checks}
    assert along["friction_along_motion"].ok and along["friction_along_motion"].value == 0.0
    assert "friction_along_motion" in SimulationResult(friction=q, **base).message
    too_big = q.copy()
    too_big[5] = 1.5
    assert "friction_along_motion" in SimulationResult(friction=too_big, friction_switch=(5,), **base).message


@pytest.mark.parametrize("seed", range(40, 100))
def test_gl_reversal_steps_are_not_reported_as_friction_along_the_motion(seed):
    """Random models (the randomized suite's generator, seeds it does not draw): ``gl`` splits the friction
    impulse where v reaches 0 inside a reversal step; the invariants hold on every run (two of these seeds
    reported friction_along_motion before the split steps were declared), and each declared step is a turn."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent / "schemes"))
    from test_randomized import random_model

    model = random_model(seed)
    r = fc.simulate(model, scheme="gl")
    assert r.invariants.ok, r.invariants.violations
    for k in r.friction_switch:
        assert r.v[k - 1] * r.v[k] < 0.0 and abs(r.friction[k]) <= model.friction.mu
