"""``fraccrash pulse FILE --out DIR``: crash metrics of a measured (or exported) vehicle pulse.

FILE is a CSV file (time_s|time_ms and accel_g|accel_m_s2|velocity_m_s|displacement_m, or any columns
named with --time-column/--time-unit and --value-column/--unit), an ISO-MME test (folder, .zip, .mme or
.NNN file) or an NHTSA EV5 ASCII X-Y file. Writes metrics.json, processing.json (the rules applied,
intermediate figures and, for each null metric, why the record cannot support it), pulse.png and
force_crush.png. Null metrics are also reported as warnings on stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._names import AUTO, CFC_CLASSES, DEFAULT_CFC, UNIT_NAMES

OUTPUTS = ("metrics.json", "processing.json", "pulse.png", "force_crush.png")
"""The files this command owns in --out."""


def add_pulse_options(g, *, v0_help: str, mass_help: str) -> None:
    """The options that read and process a pulse file (shared by ``pulse``, ``fit`` and ``compare-models``)."""
    g.add_argument("--cfc", default=AUTO,
                   help=f"SAE J211-1 channel frequency class, one of {', '.join(map(str, CFC_CLASSES))}, or 'none' "
                        f"(default {DEFAULT_CFC}; a channel delivered filtered keeps its own class)")
    g.add_argument("--v0", type=float, metavar="M_S", help=v0_help)
    g.add_argument("--mass", type=float, metavar="KG", help=mass_help)
    g.add_argument("--channel", metavar="CODE", help="ISO-MME channel code (? matches any character)")
    g.add_argument("--unit", help=f"unit of an X-Y file or of a CSV --value-column: {', '.join(UNIT_NAMES)}")
    g.add_argument("--time-column", metavar="NAME", help="CSV: the time column, if not time_s or time_ms")
    g.add_argument("--time-unit", choices=("s", "ms"), help="CSV: the unit of --time-column")
    g.add_argument("--value-column", metavar="NAME", help="CSV: the value column (give its --unit), if not one of "
                   "accel_g, accel_m_s2, velocity_m_s, displacement_m")


def pulse_options(args: argparse.Namespace) -> tuple:
    """The checked ``--cfc``, ``--v0`` and ``--mass`` of a command that processes a pulse: (cfc, v0, mass)."""
    from ..errors import InputError
    from ..rheology import check_finite

    cfc = _cfc(args.cfc)
    v0 = None if args.v0 is None else check_finite("--v0", args.v0)
    mass = None if args.mass is None else check_finite("--mass", args.mass)
    if v0 is not None and v0 <= 0:
        raise InputError("--v0", f"must be > 0, got {v0:g}")
    if mass is not None and mass <= 0:
        raise InputError("--mass", f"must be > 0, got {mass:g}")
    return cfc, v0, mass


def read_args_pulse(args: argparse.Namespace, path: str):
    """Read the pulse a command's arguments name (every reading rule checked here)."""
    from ..pulse.readers import read_pulse

    return read_pulse(path, channel=args.channel, unit=args.unit, time_column=args.time_column,
                      time_unit=args.time_unit, value_column=args.value_column)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``pulse`` subcommand."""
    p = sub.add_parser("pulse", help="crash metrics of a measured pulse", description=__doc__)
    p.add_argument("file", help="CSV file, ISO-MME test folder or .zip (or its .mme/.NNN file) or NHTSA X-Y file")
    p.add_argument("--out", required=True, help="output directory (created)")
    add_pulse_options(p, v0_help="impact speed in m/s (default: from the file)",
                      mass_help="vehicle mass in kg (default: from the file)")
    p.add_argument("--t0", type=float, metavar="S",
                   help="file time of first contact in s (default: the file's t = 0)")
    p.set_defaults(func=run)


def _cfc(text: str) -> int | str | None:
    """--cfc value -> class number, None for unfiltered, or AUTO."""
    from ..errors import InputError

    if str(text).strip().lower() == AUTO:
        return AUTO
    if str(text).strip().lower() in ("none", "0", "off"):
        return None
    try:
        value = int(str(text).strip())
    except ValueError:
        value = -1
    if value not in CFC_CLASSES:
        raise InputError("--cfc", f"must be one of {', '.join(map(str, CFC_CLASSES))} or none, got {text!r}")
    return value


def processing_info(pulse, processed, metrics, mass_given: bool) -> dict:
    """The content of processing.json: the rules applied, with what they found."""
    return {"source": pulse.describe(), "format": pulse.fmt, "channel": pulse.channel,
            "quantity": pulse.quantity, "unit": pulse.unit, "sample_rate_hz": 1.0 / pulse.dt,
            "cfc": processed.cfc, "cfc_applied": processed.cfc_applied,
            "cfc_source": ("none" if processed.cfc is None else
                           "applied here" if processed.cfc_applied else "the channel came filtered"),
            "filter_class": processed.filter_class, "t0_file_s": processed.t0_file, "offset_si": processed.offset,
            "offset_samples": processed.offset_samples, "v0_source": processed.v0_source,
            "mass_source": "argument" if mass_given else ("file" if pulse.mass is not None else None),
            "processing_warnings": list(processed.warnings), **metrics.details()}


def run(args: argparse.Namespace) -> int:
    """Read, process, compute, then write every output at once (bad input leaves no directory)."""
    from ..plotting.pulse import force_crush_figure, pulse_figure
    from ..pulse.metrics import metrics_of
    from ..pulse.processing import process
    from ..rheology import check_finite
    from ._output import check_out_dir, figure_bytes, json_bytes, write_outputs, wrote

    out = check_out_dir(args.out, OUTPUTS, "pulse")
    cfc, v0, mass = pulse_options(args)
    t0 = None if args.t0 is None else check_finite("--t0", args.t0)
    pulse = read_args_pulse(args, args.file)
    processed = process(pulse, cfc=cfc, v0=v0, t0=t0)
    metrics = metrics_of(processed, mass=mass)
    info = processing_info(pulse, processed, metrics, mass is not None)
    title = Path(args.file).name
    files = {"metrics.json": json_bytes(metrics.as_dict(), "metrics.json"),
             "processing.json": json_bytes(info, "processing.json"),
             "pulse.png": figure_bytes(pulse_figure(processed, metrics, title=title)),
             "force_crush.png": figure_bytes(force_crush_figure(processed, metrics, title=title))}
    names = write_outputs(out, files, OUTPUTS)
    for line in (*processed.warnings, *metrics.warnings()):
        print(f"fraccrash: warning: {line}", file=sys.stderr)
    wrote("pulse", names, out)
    return 0
