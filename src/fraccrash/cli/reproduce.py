"""``fraccrash reproduce [--out DIR] [--scheme NAME]``: section 4 of the paper, redone and checked.

Evaluates the paper's five fits (Figs. 3-6) with its reported parameters, refits each (never ending above
the paper's SSE), fits all ten parameters at once, and compares Kelvin-Voigt, standard and fractional
Zener rods, one rod and two. Writes ``summary.json``, ``report.md`` (each paper-reported value beside
ours) and ``fig3.png`` ... ``fig6.png`` in the paper's layout with the experimental points, and
``permanent-crush.png`` (the staged fits with plastic sliders and their force-crush).
NRMSE = RMSE / (max(x_data) - min(x_data)).
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the numerical machinery is imported when the command runs, not for --help
    from ..paper import Reproduction

OUTPUTS = ("summary.json", "report.md", "fig3.png", "fig4.png", "fig5.png", "fig6.png", "permanent-crush.png")
"""The files this command owns in --out."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` subcommand."""
    p = sub.add_parser("reproduce", help="reproduce the paper's identification (section 4)", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out", help="output directory (default out/)")
    p.add_argument("--scheme", default="pt2", help="scheme of every evaluation and fit (default pt2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the multi-start stages (default 0)")
    p.add_argument("--jobs", type=int,
                   help="worker processes for independent fits, at most the number of CPUs (default: 2, or 1 on "
                   "a one-CPU machine; the result does not depend on it)")
    p.set_defaults(func=run)


def reproduce(**kwargs) -> Reproduction:
    """:func:`fraccrash.paper.reproduce`, imported when called."""
    from ..paper import reproduce as _reproduce

    return _reproduce(**kwargs)


def run(args: argparse.Namespace) -> int:
    """Compute the reproduction and its figures, then write every file at once."""
    from ..plotting.paper import FIGURES
    from ..paper import DT, report_markdown, two_rod_model
    from ._output import (check_scheme, announce_compilation, check_out_dir, check_seed, figure_bytes, json_bytes,
                          positive_int, warm_up, write_outputs, wrote)
    from ._progress import ProgressBar

    from ..errors import InputError

    out = check_out_dir(args.out, OUTPUTS, "reproduce")
    scheme = check_scheme(args.scheme)
    check_seed(args.seed)
    cpus = os.cpu_count() or 1
    if args.jobs is None:
        workers = min(2, cpus)
    else:
        positive_int("--jobs", args.jobs)
        if args.jobs > cpus:   # a given count is used or refused, never lowered silently
            raise InputError("--jobs", f"at most {cpus}, the CPUs of this machine, got {args.jobs}")
        workers = args.jobs
    announce_compilation()
    if workers > 1:
        warm_up(two_rod_model(False), scheme, DT)
    bar = ProgressBar("reproduce", unit="fit")
    try:
        rep = reproduce(scheme=scheme, dt=DT, seed=args.seed, workers=workers, progress=bar)
    finally:
        bar.close()
    files = {"summary.json": json_bytes(rep.summary(), "summary.json"), "report.md": report_markdown(rep).encode()}
    for name, make in FIGURES.items():
        files[name] = figure_bytes(make(rep))
    names = write_outputs(out, files, OUTPUTS)
    wrote("reproduce", names, out)
    return 0
