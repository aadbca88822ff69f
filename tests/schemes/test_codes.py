"""The kernels' event buffers decoded into Event objects (schemes/_codes.py)."""

from __future__ import annotations

import numpy as np

import fraccrash as fc
from fraccrash.model import Model, Rod, Simulation
from fraccrash.schemes._codes import decode_events


def test_events_come_out_in_time_order_and_ties_in_recorded_order():
    """A kernel records events as it meets them; decode_events returns them by time, keeping the recorded
    order of events at the same instant (a separation recorded before the re-contact at the same node must
    stay before it). Sorted input is returned as it is, unsorted input sorted stably."""
    model = Model(rods=(Rod("a", 0.5, 2.0, 0.1, 1.0, gap=0.0), Rod("b", 0.5, 2.0, 0.1, 1.0, gap=0.1)),
                  simulation=Simulation(t_end=1.0, dt=1e-3))
    kinds = [0, 2, 3, 1, 4]          # contact, separation, recontact, approach end, capture
    rods = [1, 0, 0, -1, -1]
    for times, order in (([0.3, 0.1, 0.1, 0.2, 0.1], [1, 2, 4, 3, 0]),
                         ([0.1, 0.1, 0.1, 0.2, 0.3], [0, 1, 2, 3, 4])):
        ev = decode_events(model, np.array(times), np.array(kinds), np.array(rods), len(times))
        assert [e.t for e in ev] == sorted(times)
        assert [(e.kind, e.rod) for e in ev] == [(fc.events.EVENT_CODES[kinds[k]],
                                                 None if rods[k] < 0 else "ab"[rods[k]]) for k in order]


def test_no_step_of_rounding_length_after_an_event_just_past_a_node():
    """A rod whose gap the block reaches about 1e-14 dt after a node: the contact is located there, and the
    step to it would be rounding (over such a step a rod's force has terms ~ 1/tau). It is applied at the node
    (EVENT_AT_NODE): no two distinct nodes closer than 1e-12 dt."""
    dt = 1e-3
    base = Model(rods=(Rod("a", 0.6, 20.0, 0.5, 2.0, gap=0.0), Rod("b", 0.05, 300.0, 0.0, 15.0, gap=10.0)),
                 simulation=Simulation(t_end=0.2, dt=dt))
    free = fc.simulate(base)          # rod b never reached: the same nodes as the run below up to its contact
    k = int(np.searchsorted(free.t, 0.05))
    gap = float(free.x[k] + free.v[k] * 1e-14 * dt)
    assert gap > free.x[k]
    model = base.with_values({"b.gap": gap})
    r = fc.simulate(model)
    contact = r.event_time(fc.EventKind.CONTACT, "b")
    assert contact is not None and abs(contact - free.t[k]) < 1e-12 * dt
    steps = np.diff(r.t)
    assert np.all((steps == 0.0) | (steps >= 1e-12 * dt)), steps[(steps > 0) & (steps < 1e-12 * dt)]
