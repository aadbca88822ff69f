"""``fraccrash atlas MODEL.toml --vary NAME=START:STOP:COUNT [...] --out DIR``: a map of impact scripts.

Simulates every point of a grid over one to three parameters (dotted names, dimensionless values as in
the model API, for SI model files too) and writes DIR/atlas.csv (one row per point, grid order) and
DIR/atlas.png. In-process by default, a local process pool with --workers N, a Dask cluster with
--scheduler ADDRESS. Rows stream to DIR/partial.csv as they complete: run the same command again after
an interruption (kill -9 included) and only the missing points are computed.
"""

from __future__ import annotations

import argparse
import sys

from ._names import MAX_AXES

OUTPUTS = ("manifest.json", "partial.csv", "atlas.csv", "atlas.png", ".lock")
"""The files this command owns in --out (the resumable store and its results)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("atlas", help="sweep parameters and map the impact scripts", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--vary", action="append", required=True, metavar="NAME=START:STOP:COUNT",
                   help=f"a parameter to vary, e.g. friction.mu=0:10:41 (1 to {MAX_AXES} times; dimensionless "
                        "values)")
    p.add_argument("--log", action="append", default=[], metavar="NAME",
                   help="space this varied parameter geometrically (repeatable)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", help="run on a local pool of N processes")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on a Dask distributed cluster, e.g. tcp://127.0.0.1:8786 (needs fraccrash[dask])")
    p.add_argument("--out", required=True, help="output directory (created; an existing one is resumed)")
    from ._output import add_run_options, add_tolerance_options

    add_run_options(p)
    add_tolerance_options(p)
    p.add_argument("--batch-size", type=int, metavar="K", help="grid points per task (default: automatic, <= 128)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..plotting import atlas as atlas_plots
    from ..modelfile import load_model
    from ..atlas import AtlasStore, make_spec, run_atlas
    from ..executor import check_scheduler_address, make_executor
    from ._output import (check_scheme, announce_compilation, check_out_dir, figure_bytes, positive_int, run_overrides,
                          tolerance_overrides, warm_up, write_outputs, wrote)
    from ._progress import ProgressBar

    # Everything that can be wrong with the input is checked before DIR is touched.
    out = check_out_dir(args.out, OUTPUTS, "atlas")
    positive_int("--batch-size", args.batch_size)
    positive_int("--workers", args.workers)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler, probe_timeout=None)  # the form, before the model is read
    model = load_model(args.model)
    check_scheme(args.scheme)
    model = tolerance_overrides(args, model, args.scheme)
    dt, t_end = run_overrides(args, model)
    spec = make_spec(model, args.vary, args.log, scheme=args.scheme, dt=dt, t_end=t_end)
    AtlasStore(out, spec).check()
    bar = ProgressBar("atlas", unit="sim", enabled=not args.no_progress)
    announce_compilation()
    if args.workers is not None and args.workers > 1:
        warm_up(model, spec.scheme, spec.dt, spec.t_end)
    with make_executor(workers=args.workers, scheduler=args.scheduler) as handle:
        try:
            result = run_atlas(spec, out, executor=handle, batch_size=args.batch_size,
                               progress=bar)
        finally:
            bar.close()
    fig = atlas_plots.atlas_figure(spec, result.table, title=model.name)
    write_outputs(out, {"atlas.png": figure_bytes(fig)})  # the store wrote the rest (atomically)
    counts = ", ".join(f"{k} {v}" for k, v in result.table.counts().items())
    flagged = [r for r in result.table.rows if r[result.table.columns.index("invariants")]]
    if flagged:  # the physics checked on every run: say so, never hide it in a column
        print(f"fraccrash: warning: {len(flagged)} of {spec.size} points violate an invariant of the physics "
              "(column 'invariants' of atlas.csv names them)", file=sys.stderr)
    wrote("atlas", ["atlas.csv", "atlas.png", "manifest.json", "partial.csv"], out,
          f"{spec.size} points ({result.resumed} already on disk, {result.computed} computed, "
          f"{handle.description}): {counts}")
    return 0
