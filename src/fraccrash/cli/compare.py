"""``fraccrash compare MODEL.toml --out DIR``: the same model under several schemes and steps, overlaid.

Writes compare.png (x, v, forces and the x difference to the first run) and compare.json (per run:
events, script, final state, and max |x - x_first| over the common time span).
"""

from __future__ import annotations

import argparse

OUTPUTS = ("compare.json", "compare.png")
"""The files this command owns in --out."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="overlay several schemes / steps on one model", description=__doc__)
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--schemes", default="paper,gl", help="comma-separated scheme names (default: paper,gl)")
    p.add_argument("--dt", default=None,
                   help="comma-separated time steps in the model file's units, s for SI files "
                        "(default: the model file's)")
    from ._output import add_tolerance_options

    add_tolerance_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..plotting import simulation as plots
    from ..errors import InputError
    from ..modelfile import load_model
    from ..schemes import check_tolerance_support, get_scheme
    from ..simulate import simulate
    from ._output import (announce_compilation, check_finite_result, check_out_dir, check_scheme, comma_list,
                          figure_bytes, json_bytes, run_overrides, time_unit, tolerance_field, tolerance_overrides,
                          write_outputs, wrote)

    out = check_out_dir(args.out, OUTPUTS, "compare")
    model = load_model(args.model)
    scale = model.units.time if model.units else 1.0
    u = time_unit(model)
    schemes = comma_list("--schemes", args.schemes)
    for s in schemes:
        check_scheme(s, "--schemes")
    # a tolerance (--rtol / --atol, or the model file's): every listed scheme must take one, refused before any work
    model = tolerance_overrides(args, model, schemes[0])
    if model.simulation.rtol is not None:
        for s in schemes:
            check_tolerance_support(get_scheme(s), tolerance_field(args))
    if args.dt is None:
        steps_user = [model.simulation.dt * scale]
    else:
        try:
            steps_user = [float(s) for s in comma_list("--dt", args.dt)]
        except ValueError:
            raise InputError("--dt", f"must be comma-separated numbers, got {args.dt!r}") from None
    for h in ([None] if args.dt is None else steps_user):  # each step checked like simulate's --dt
        run_overrides(argparse.Namespace(dt=h, t_end=None, rtol=args.rtol, atol=args.atol), model)
    announce_compilation()
    results = {}
    for scheme in schemes:
        for h in steps_user:
            label = scheme if len(steps_user) == 1 else f"{scheme} dt={h:g}{u}"
            if model.simulation.rtol is not None:
                label += f" rtol={model.simulation.rtol:g}"
            results[label] = r = simulate(model, scheme=scheme, dt=h / scale)
            check_finite_result(r, model)
    first = next(iter(results.values()))
    rows = []
    for label, r in results.items():
        common = r.t <= min(r.t[-1], first.t[-1])
        dx = float(np.abs(r.x[common] - np.interp(r.t[common], first.t, first.x)).max())
        s = r.summary()
        row = {"label": label, "scheme": r.scheme, "dt": r.dt, "script": s["script"], "events": s["events"],
               "max_crush": s["max_crush"], "final": s["final"], "forces_final": s["forces_final"],
               "max_abs_dx_vs_first": dx}
        if "stepping" in s:
            row["stepping"] = s["stepping"]
        if model.units is not None:
            row["dt_s"] = r.dt * scale
            row["max_abs_dx_vs_first_m"] = dx * model.units.length
        rows.append(row)
    fig = plots.compare_figure(results, title=f"{model.name}: " + " vs ".join(results))
    names = write_outputs(out, {"compare.json": json_bytes({"runs": rows}, "compare.json"),
                                "compare.png": figure_bytes(fig)}, OUTPUTS)
    wrote("compare", names, out, f"{len(results)} runs")
    return 0

