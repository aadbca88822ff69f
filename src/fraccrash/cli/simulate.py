"""``fraccrash simulate MODEL.toml --out DIR``: one impact, its trajectory, summary and figure.

SI models (with ``[units]``) also get ``metrics.json``, the crash metrics of ``fraccrash pulse``.
"""

from __future__ import annotations

import argparse
import sys

from ._output import add_run_options, add_tolerance_options

OUTPUTS = ("trajectory.csv", "summary.json", "trajectory.png", "metrics.json")
"""The files this command owns in --out (metrics.json for SI models only)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate one impact", description=__doc__)
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--out", required=True, help="output directory (created)")
    add_run_options(p)
    add_tolerance_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..plotting import simulation as plots
    from ..modelfile import load_model
    from ..simulate import simulate
    from ._output import (announce_compilation, check_finite_result, check_out_dir, check_scheme, csv_bytes,
                          figure_bytes, json_bytes, run_overrides, tolerance_overrides, write_outputs, wrote)

    out = check_out_dir(args.out, OUTPUTS, "simulate")
    model = load_model(args.model)
    check_scheme(args.scheme)
    model = tolerance_overrides(args, model, args.scheme)
    rods = len(model.rods)
    columns = (7 + rods) + ((5 + rods) if model.units is not None else 0)  # trajectory.csv
    dt, t_end = run_overrides(args, model, text_columns=columns)
    announce_compilation()
    result = simulate(model, scheme=args.scheme, dt=dt, t_end=t_end)
    check_finite_result(result, model)
    for violation in result.invariants.violations:   # also in summary.json and result.message
        print(f"fraccrash: warning: {args.model}: invariant violated: {violation}", file=sys.stderr)
    for warning in result.warnings:   # also in summary.json
        print(f"fraccrash: warning: {args.model}: {warning}", file=sys.stderr)
    files = {"trajectory.csv": csv_bytes(result.columns(), "trajectory.csv"),
             "summary.json": json_bytes(result.summary(), "summary.json"),
             "trajectory.png": figure_bytes(plots.trajectory_figure(result, title=model.name))}
    if model.units is not None:
        # an SI model's pulse gets the crash metrics a measured one gets from `fraccrash pulse`
        from ..pulse.metrics import metrics_from_result

        files["metrics.json"] = json_bytes(metrics_from_result(result).as_dict(), "metrics.json")
    names = write_outputs(out, files, OUTPUTS)
    wrote("simulate", names, out, f"script {result.script.value}")
    return 0
