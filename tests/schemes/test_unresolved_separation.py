"""A Zener rod whose relaxation no step resolves (t_r far below 1e-9 dt), alpha at or near 1: its separation
after the approach, against the independent Kelvin-Voigt hybrid reference (tests/references/kelvin_voigt.py,
DOP853 at rtol 1e-12, no fraccrash code), which such a rod equals to ~tau_f / t.

After a friction switch or a re-contact, y != 0, and the layer's graded steps started at 1e-9 dt: there the
rod's force A y + B is the difference of terms ~eps tau_x y / c0 (c0 = tau^alpha / Gamma(alpha + 2)), and
rounding made it as large as the force. That faked separations and re-contacts by the thousand, each of
which restarted the layer (the model of the first test took 95 s and logged 1,963 re-contacts). Such a
layer now starts where that error is 1e-6 of the force (``_pt2_kernel.NOISE_FLOOR``).

Its force once rang from node to node through the whole contact (by ~2e-3 on forces of 3e-3 ... 4e-2 near the
block's stop) and faked separation / re-contact pairs at one and the same instant: the L-stable steps of the
layer (m constant over the step) were counted as linear in the history afterwards, and the first
product-trapezoidal step after them started from m at the last step's midpoint, not at its end; the
trapezoid's parasitic root near -1 carried either difference undamped (``_pt2_kernel._commit_l_stable``).
Now the events match the reference exactly and the force is compared too.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash.model import Friction, Model, Rod, Simulation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from eoc import EOCRecorder  # noqa: E402
from references.kelvin_voigt import kv_reference  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DT = 1e-4
T_END = 0.25


def _away_from_events(t, result, margin=2e-3):
    # the times t farther than margin from every event of result (event times are ill-conditioned, see below)
    event_t = np.array([e.t for e in result.events])
    return np.min(np.abs(np.asarray(t)[:, None] - event_t[None, :]), axis=1) > margin


def _logged(events):
    # every event but fraccrash's record of the run's end, which the reference does not log
    return [e for e in events if e.kind.value != "impact-end"]


def test_the_paper_model_with_a_near_kelvin_voigt_short_rod_separates_once():
    # near a point the paper's global fit visits (short.tau_f at its lower bound, short.alpha -> 1): 1,963
    # re-contacts, 35,000 nodes and 95 s before; a Kelvin-Voigt rod released by a rebounding block separates once
    model = fc.load_model(ROOT / "examples" / "paper-two-rod-fractional.toml").with_values({
        "long.alpha": 0.9999999999950461, "long.tau_x": 9999.999999963256, "long.tau_f": 68.75033343559666,
        "short.alpha": 0.9999999999999998, "short.tau_x": 65.16612067714738, "short.tau_f": 3.059833055993241e-16,
        "friction.mu": 0.0})
    r = fc.simulate(model)
    assert [(e.kind.value, e.rod) for e in r.events] == [
        ("contact", "long"), ("contact", "short"), ("approach-end", None), ("separation", "short")]
    assert r.t.size < 1.2 * model.simulation.t_end / model.simulation.dt and r.invariants.ok, r.message


def _draw(seed):
    rng = np.random.default_rng(seed)
    tau_x = float(rng.uniform(5.0, 60.0))
    long = dict(eps=1.0, tau_x=tau_x, tau_f=float(tau_x * rng.uniform(0.2, 0.9)), gap=0.0)
    short = dict(eps=float(rng.uniform(0.5, 3.0)), tau_x=float(rng.uniform(10.0, 110.0)), tau_f=0.0,
                 gap=float(rng.uniform(0.01, 0.05)))
    alpha = float(rng.choice([1.0, 1.0 - 10 ** rng.uniform(-16, -11)]))
    tau_f = float(10 ** rng.uniform(-18, -14))
    mu = float(rng.choice([0.0, rng.uniform(0.0, 5.0)]))
    model = Model(rods=(Rod(name="long", alpha=1.0, tau_x=long["tau_x"], tau_f=long["tau_f"], eps=1.0, gap=0.0),
                        Rod(name="short", alpha=alpha, tau_x=short["tau_x"], tau_f=tau_f, eps=short["eps"],
                            gap=short["gap"])),
                  friction=Friction(mu=mu, active="after-approach"), simulation=Simulation(t_end=T_END, dt=DT))
    return model, [long, short], mu


@pytest.mark.parametrize("seed", range(24))
def test_events_and_x_match_the_kelvin_voigt_reference(seed):
    model, rods, mu = _draw(seed)
    ref = kv_reference(rods, mu, "after-approach", T_END)
    r = fc.simulate(model, dt=DT)
    names = {0: "long", 1: "short", None: None}
    ours = _logged(r.events)
    assert [(e.kind.value, e.rod) for e in ours] == [(k, names[i]) for _, k, i in ref.events]
    # measured over 40 draws: x within 8.3e-8, event times within 2.2e-6 (2.1e-5 while the force rang: a
    # separation of this rod is tangential, its force falling to 0 with a slope near 0, so its time is
    # ill-conditioned), the force within 3.3e-4 of its local size (1.1e-2 while it rang), away from events
    assert max(abs(e.t - t) for e, (t, _, _) in zip(ours, ref.events)) < 1e-5
    tt = r.t[r.t <= min(r.t[-1], ref.segments[-1][1])]
    x, _, f = ref.state(tt)
    assert np.max(np.abs(r.x[: tt.size] - x)) < 2e-7
    far = _away_from_events(tt, r)
    for j, name in enumerate(("long", "short")):
        local = np.abs(f[j]) + 1e-3 * np.max(f[j])
        assert np.max((np.abs(r.forces[name][: tt.size] - f[j]) / local)[far]) < 2e-3, name
    assert r.t.size < 1.2 * T_END / DT + 100 and r.invariants.ok, r.message


def _runs_and_reference(seed):
    """Draw ``seed``'s model, its Kelvin-Voigt reference and its runs at dt = 4e-4 ... 5e-5 (convergence tests)."""
    model, rods, mu = _draw(seed)
    ref = kv_reference(rods, mu, "after-approach", T_END)
    return ref, [(dt, fc.simulate(model, dt=dt)) for dt in (4e-4, 2e-4, 1e-4, 5e-5)]


@pytest.mark.parametrize("seed", [1, 3, 8])   # a capture, and two separations after the friction switch
def test_x_converges_at_order_two_through_the_loaded_layers(seed):
    # measured over seeds 0-9: slopes 1.92-2.00, errors 5.4e-10 ... 1.3e-8 at dt = 5e-5
    ref, runs = _runs_and_reference(seed)
    rec = EOCRecorder("x")
    for dt, r in runs:
        tt = r.t[r.t <= min(r.t[-1], ref.segments[-1][1])]
        rec.add(dt, float(np.max(np.abs(r.x[: tt.size] - ref.state(tt)[0]))))
    assert 1.85 <= rec.order <= 2.3, rec.table()
    assert rec.errors[-1] < 2e-8, rec.table()


@pytest.mark.parametrize("seed", [0, 3, 8])   # a capture, and two separations after the friction switch
def test_the_force_converges_at_order_two_through_the_contact_layers(seed):
    # the near-Kelvin-Voigt rod's force at times 4e-4 apart, away from events (2e-3), against the reference.
    # Measured over seeds 0-9: slopes 1.92-2.00; while its force rang (before _commit_l_stable) 1.03-1.50 on
    # eight of them, the ringing's amplitude falling only like dt
    ref, runs = _runs_and_reference(seed)
    rec = EOCRecorder("f")
    for dt, r in runs:
        tq = np.arange(1, int(min(r.t[-1], ref.segments[-1][1]) / 4e-4)) * 4e-4
        tq = tq[_away_from_events(tq, r)]
        nodes = np.array([int(np.argmin(np.abs(r.t - t))) for t in tq])
        assert np.max(np.abs(r.t[nodes] - tq)) < 1e-12   # nominal nodes: no interpolation
        rec.add(dt, float(np.max(np.abs(r.forces["short"][nodes] - ref.state(r.t[nodes])[2][1]))))
    assert 1.85 <= rec.order <= 2.3, rec.table()
