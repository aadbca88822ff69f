"""``fraccrash simulate MODEL.toml --out DIR``: one impact, its trajectory, summary and figure.

SI models (with ``[units]``) also get ``metrics.json``, the crash metrics of ``fraccrash pulse``.
"""

from __future__ import annotations

import argparse
import sys

from .. import plots
from ..modelfile import load_model
from ..simulate import simulate
from ._output import (add_run_options, check_out_dir, csv_bytes, figure_bytes, json_bytes, run_overrides,
                      write_outputs)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate one impact", description=__doc__)
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--out", required=True, help="output directory (created)")
    add_run_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out)
    model = load_model(args.model)
    dt, t_end = run_overrides(args, model)
    result = simulate(model, scheme=args.scheme, dt=dt, t_end=t_end)
    for violation in result.invariants.violations:   # also in summary.json and result.status
        print(f"fraccrash: warning: {args.model}: invariant violated: {violation}", file=sys.stderr)
    files = {"trajectory.csv": csv_bytes(result.columns()), "summary.json": json_bytes(result.summary()),
             "trajectory.png": figure_bytes(plots.trajectory_figure(result, title=model.name))}
    if model.units is not None:
        # an SI model's pulse gets the crash metrics a measured one gets from `fraccrash pulse`
        from ..pulse.metrics import metrics_from_result

        files["metrics.json"] = json_bytes(metrics_from_result(result).as_dict())
    write_outputs(out, files)
    return 0
