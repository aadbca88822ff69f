"""The impact script of section 2.2 read from a reference solution's event list.

Independent of fraccrash (it classifies the events of tests/references/hybrid_ode.py and its kin): the
block stuck at the end of the approach, stuck in rebound with every engaged rod in contact or with some
separated, every rod separated after the approach, or none of these.
"""


def reference_script(events) -> tuple[str, float | None]:
    """(script, time it is decided) from events with ``kind``, ``t`` and ``rod``; time None if unfinished."""
    engaged, contact, t_ae = set(), set(), None
    for e in events:
        if e.kind == "contact":
            engaged.add(e.rod)
            contact.add(e.rod)
        elif e.kind == "recontact":
            contact.add(e.rod)
        elif e.kind == "separation":
            contact.discard(e.rod)
            if not contact and t_ae is not None:
                return "separation", e.t
        elif e.kind == "approach-end":
            t_ae = e.t
        elif e.kind == "capture":
            if t_ae is not None and e.t <= t_ae:
                return "capture-approach", e.t
            return ("capture-rebound-all" if contact == engaged else "capture-rebound-partial"), e.t
    return "unfinished", None
