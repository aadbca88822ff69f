"""NHTSA EV5 ASCII X-Y curve files: time in s, a tab, the value (see :mod:`fraccrash.pulse.readers`)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ...errors import InputError
from ._common import UNIT_NAMES, Pulse, _float, _read_text, check_uniform, parse_unit

def _ev5_unit(path: Path) -> str | None:
    """The y unit of this curve from an ``*.EV5`` header in the same folder (best effort), or None."""
    if not re.fullmatch(r"\.\d{3}", path.suffix):
        return None
    curve = int(path.suffix[1:])
    for ev5 in path.parent.glob("*"):
        if not (ev5.is_file() and ev5.suffix.lower() == ".ev5"):
            continue
        in_instr = False
        for line in _read_text(ev5).splitlines():
            if line.strip().startswith("---"):
                in_instr = "INSTRUMENTATION" in line.upper()
                continue
            if not in_instr:
                continue
            fields = [f.strip() for f in line.split("|")]
            if len(fields) > 7 and fields[1].isdigit() and int(fields[1]) == curve:
                return fields[7] or None
    return None


def read_xy(path: str | Path, unit: str | None = None) -> Pulse:
    """Read an NHTSA EV5 ASCII X-Y file: time in s, a tab, the value; the unit as described above."""
    path = Path(path)
    source = str(path)
    text = _read_text(path)
    tv, vv = [], []
    for k, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if s == "":
            continue
        parts = s.split("\t") if "\t" in s else s.split()
        if len(parts) != 2:
            raise InputError(f"line {k}", f"expected 'time<TAB>value', got {s[:40]!r}", source)
        tv.append(_float(parts[0], f"line {k}, time", source))
        vv.append(_float(parts[1], f"line {k}, value", source))
    t = np.array(tv)
    dt = check_uniform(t, source)
    if unit is None:
        unit = _ev5_unit(path)
        if unit is None:
            raise InputError("unit", "an X-Y file carries no unit and no .EV5 header next to it gives one: "
                             f"pass `unit` ({', '.join(UNIT_NAMES)})", source)
    quantity, factor = parse_unit(unit, "unit")
    return Pulse(t=t, values=np.array(vv) * factor, quantity=quantity, dt=dt, unit=unit, fmt="nhtsa-xy",
                 path=source, time_field="time (first column)")
