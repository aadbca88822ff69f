"""``fraccrash fit --model MODEL.toml --data DATA.csv --free NAMES``: identify parameters from a crash test.

Writes ``fit.json`` (values, standard errors, 95% intervals, correlations, SSE, NRMSE, AIC, BIC, warnings),
``fit.png`` (data, fit and residuals) and ``fitted.toml`` (the model with the fitted values) to ``--out``.
``--data`` is a CSV file with columns ``t,x`` (dimensionless) or ``time_s,displacement_m`` (SI, needs a
model file with ``[units]``), one of the paper's tables: ``paper:table1``, ``paper:table2``,
``paper:all``, or a crash-test pulse as ``fraccrash pulse`` reads it (CSV with ``accel_g``, ``accel_m_s2``
or ``velocity_m_s`` columns or ``time_ms``, or any columns named with ``--time-column``/``--time-unit``
and ``--value-column``/``--unit``, an ISO-MME test or .zip, an NHTSA X-Y file). A pulse is processed
like ``fraccrash pulse`` does (``--cfc``, ``--v0``, ``--channel``, ``--unit``) and fitted in SI on its
displacement, velocity or acceleration (``--on``); fit.json then also gives the SSE and every parameter
in SI, and fit.png shows it in SI (ms since first contact; m, m/s or g).
NRMSE = RMSE / (max(data) - min(data)).
"""

from __future__ import annotations

import argparse
import csv
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING

from ._names import QUANTITIES
from ._output import add_tolerance_options

if TYPE_CHECKING:  # the numerical machinery is imported when the command runs, not for --help
    from ..data import Dataset
    from ..model import Model

OUTPUTS = ("fit.json", "fitted.toml", "fit.png")
"""The files this command owns in --out."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fit`` subcommand."""
    p = sub.add_parser("fit", help="fit model parameters to measured displacement", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model", required=True, help="model file (TOML): the starting values and the fixed ones")
    p.add_argument("--data", required=True, help="CSV file (t,x or time_s,displacement_m) or paper:table1|table2|all")
    p.add_argument("--free", required=True, help="comma-separated dotted names, e.g. long.alpha,long.tau_x,friction.mu")
    p.add_argument("--window", help="T0:T1, fit only the points with T0 <= t <= T1 (in the data's time unit: "
                   "ms for a time_ms column or --time-unit ms; either side may be empty)")
    p.add_argument("--seed", type=int, default=0, help="seed of the multi-start stage (default 0)")
    p.add_argument("--starts", type=int, default=8, help="number of starting points (default 8)")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a free parameter (repeatable); tau_f only while its tau_x is fixed")
    p.add_argument("--scheme", default="pt2", help="scheme (default pt2; paper snaps engage_time to the grid)")
    p.add_argument("--dt", type=float, help="time step, in the model file's units: s for SI files (default: "
                   "the model file's)")
    add_tolerance_options(p)
    p.add_argument("--profile", action="store_true", help="add a profile likelihood per free parameter")
    p.add_argument("--out", default="out/fit", help="output directory (default out/fit)")
    g = p.add_argument_group("crash-test pulses (--data is a pulse file)")
    g.add_argument("--on", choices=QUANTITIES, help="fit on this quantity (default: what the channel measures)")
    g.add_argument("--cfc", default="auto", help="SAE J211 class of the channel filter: 60, 180, 600, 1000 or none "
                   "(default 180; a channel delivered filtered keeps its own class)")
    g.add_argument("--v0", type=float, help="impact speed, m/s (default: the file's, else the model's [units])")
    g.add_argument("--mass", type=float, help="vehicle mass, kg, for stiffnesses in N/m (default: model or file)")
    g.add_argument("--channel", help="ISO-MME channel code (default: the vehicle's longitudinal acceleration)")
    g.add_argument("--unit", help="unit of an NHTSA X-Y file or of a CSV --value-column (g, m/s^2, m/s, km/h, m, mm)")
    g.add_argument("--time-column", metavar="NAME", help="CSV pulse: the time column, if not time_s or time_ms")
    g.add_argument("--time-unit", choices=("s", "ms"), help="CSV pulse: the unit of --time-column")
    g.add_argument("--value-column", metavar="NAME", help="CSV pulse: the value column (with --unit)")
    p.set_defaults(func=run)


_TABLE_COLUMNS = ({"t", "x"}, {"time_s", "displacement_m"})


def is_pulse_file(spec: str) -> bool:
    """Whether ``--data`` names a crash-test pulse rather than a t,x / time_s,displacement_m table."""
    path = Path(spec)
    if path.is_dir() or path.suffix.lower() in (".mme", ".zip") or re.fullmatch(r"\.\d{3}", path.suffix):
        return True
    try:
        with path.open(encoding="utf-8-sig", errors="replace") as fh:  # a byte-order mark is dropped
            for line in fh:
                if line.strip() and not line.lstrip().startswith("#"):
                    header = {c.strip().lower() for c in next(csv.reader([line]))}
                    return not any(cols <= header for cols in _TABLE_COLUMNS)
    except OSError:
        return False  # let the table reader report the missing file
    return False


def read_pulse_data(args: argparse.Namespace, model: Model) -> tuple[Dataset, list[str], float]:
    """A pulse file as fit data, with the notes that go into fit.json's warnings and the length of the
    file's time unit in s (``--window`` is in that unit)."""
    from ..pulse import process
    from ..pulse.fitdata import dataset_from_pulse, fit_units
    from ..rheology import check_finite
    from .pulse import _cfc as pulse_cfc
    from .pulse import read_args_pulse

    cfc = pulse_cfc(args.cfc)
    pulse = read_args_pulse(args, args.data)
    # v0: --v0, else the file's; an acceleration channel without one takes the model's [units]
    # (velocity and displacement channels carry their own v(T0))
    if args.v0 is not None:
        v0 = check_finite("--v0", args.v0)
    elif pulse.v0 is None and pulse.quantity == "acceleration" and model.units is not None:
        v0 = model.units.v0
    else:
        v0 = None
    processed = process(pulse, cfc=cfc, v0=v0)
    mass = None if args.mass is None else check_finite("--mass", args.mass)
    units = fit_units(processed, model.units, mass)
    notes = list(processed.warnings)
    if model.units is None and mass is None and processed.mass is None:
        notes.append("no vehicle mass was given (--mass, the file or the model's [units]): the SI stiffnesses "
                     "are per kg of vehicle mass.")
    on = args.on or processed.quantity
    return dataset_from_pulse(processed, on, units), notes, 1.0e-3 if pulse.time_unit == "ms" else 1.0


def read_data(spec: str, model: Model, min_rows: int) -> Dataset:
    """``paper:<table>`` or a CSV file (SI files take the scales of the model's [units])."""
    from ..data import PAPER_TABLES, load_csv, paper_data
    from ..errors import InputError

    if spec.startswith("paper:"):
        name = spec.split(":", 1)[1]
        if name not in PAPER_TABLES:
            raise InputError("--data", f"unknown paper table {name!r} (paper:{', paper:'.join(PAPER_TABLES)})")
        return paper_data(name)
    return load_csv(spec, units=model.units, min_rows=min_rows)


def parse_window(text: str, data: Dataset, unit_s: float = 1.0) -> tuple[float, float]:
    """``T0:T1`` in the data's time unit -> dimensionless (T0, T1); ``unit_s`` is that unit in s for SI
    data (1e-3 for a pulse file whose times are in ms)."""
    from ..errors import InputError

    if text.count(":") != 1:
        raise InputError("--window", f"must be T0:T1, got {text!r}")
    a, b = (s.strip() for s in text.split(":"))
    try:
        t0 = float(a) if a else -math.inf
        t1 = float(b) if b else math.inf
    except ValueError:
        raise InputError("--window", f"must be T0:T1 with numbers, got {text!r}") from None
    if math.isnan(t0) or math.isnan(t1) or t1 < t0:
        raise InputError("--window", f"must be T0:T1 with T0 <= T1, got {text!r}")
    scale = data.units.time / unit_s if data.units else 1.0
    return (max(t0 / scale, float(data.t[0])), min(t1 / scale, float(data.t[-1])))


def parse_bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` items -> {name: (lo, hi)}."""
    from ..errors import InputError

    out = {}
    for item in items:
        name, sep, rng = item.partition("=")
        if not sep or rng.count(":") != 1:
            raise InputError("--bound", f"must be NAME=LO:HI, got {item!r}")
        try:
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise InputError("--bound", f"must be NAME=LO:HI with numbers, got {item!r}") from None
        if name.strip() in out:
            raise InputError("--bound", f"{name.strip()} given twice (give one range)")
        out[name.strip()] = (lo, hi)
    return out


def run(args: argparse.Namespace) -> int:
    """Read everything, fit, then write the outputs at once (bad input leaves no files)."""
    from ..errors import InputError
    from ..fit import NRMSE_DEFINITION, fit
    from ..plotting.fit import fit_figure
    from ..modelfile import dump_model, load_model
    from ._output import (check_scheme, announce_compilation, check_out_dir, check_seed, comma_list, figure_bytes,
                          json_bytes, positive_int, run_overrides, tolerance_overrides, write_outputs, wrote)
    from ._progress import ProgressBar

    out = check_out_dir(args.out, OUTPUTS, "fit")
    check_seed(args.seed)
    positive_int("--starts", args.starts)
    check_scheme(args.scheme)
    model = tolerance_overrides(args, load_model(args.model), args.scheme)
    free = comma_list("--free", args.free)
    bounds = parse_bounds(args.bound)
    notes: list[str] = []
    window_unit = 1.0  # s, or the dimensionless unit of t,x tables
    csv_flags = any(getattr(args, k, None) is not None for k in ("time_column", "time_unit", "value_column"))
    if not args.data.startswith("paper:") and (csv_flags or is_pulse_file(args.data)):
        data, notes, window_unit = read_pulse_data(args, model)
    else:
        if args.on not in (None, "displacement"):
            raise InputError("--on", f"a t,x or time_s,displacement_m table holds displacement only, not {args.on}")
        # the pulse-only options have no effect on a table: given, they are an error, not ignored
        for key, flag in (("cfc", "--cfc"), ("v0", "--v0"), ("mass", "--mass"), ("channel", "--channel"),
                          ("unit", "--unit")):
            if getattr(args, key) is not None and not (key == "cfc" and args.cfc == "auto"):
                raise InputError(flag, f"has no effect: --data {args.data} is a displacement table, not a crash pulse")
        data = read_data(args.data, model, min_rows=len(free))
    if args.window:
        data = data.select(*parse_window(args.window, data, window_unit))
    if len(data) < len(free):
        raise InputError("data", f"{len(data)} rows for {len(free)} free parameters: need at least as many rows",
                         data.source)
    # --dt in the model file's units, like every command's; checked (and its memory) before the fit
    args.t_end = None
    dt, _ = run_overrides(args, model)
    announce_compilation()
    bar = ProgressBar("fit", unit="start")
    try:
        result = fit(model, data, free, scheme=args.scheme, dt=dt, bounds=bounds, seed=args.seed,
                     starts=args.starts, profile=args.profile, progress=bar)
    finally:
        bar.close()
    doc = result.as_dict()
    doc["warnings"] = list(doc["warnings"]) + notes
    doc["model"] = args.model
    doc["window"] = list(data.window) if data.window else None
    if model.units is not None:
        doc["dt_s"] = result.dt * model.units.time
    header = (f"# fitted by `fraccrash fit` from {args.model} on {data.source}: free {', '.join(free)}\n"
              f"# SSE = {result.sse:.6g}, {NRMSE_DEFINITION} = {result.nrmse:.4g}\n"
              f"# simulation.dt and scheme are the fit's: simulating this file gives the fitted curve\n")
    fitted = header + dump_model(result.model, dt=result.dt, scheme=result.scheme)
    files = {"fit.json": json_bytes(doc, "fit.json"), "fitted.toml": fitted.encode(),
             "fit.png": figure_bytes(fit_figure(result, start=model, title=model.name))}
    names = write_outputs(out, files, OUTPUTS)
    width = max(len(n) for n in result.free)
    si = doc.get("si")
    for name in result.free:
        se = result.stderr[name]
        se_s = f"± {se:.3g}" if math.isfinite(se) else "± n/a"
        line = f"{name:<{width}}  {result.params[name]:.6g}  {se_s}"
        if si is not None:  # SI data: the SI value beside the dimensionless one
            si_name = si["free"][result.free.index(name)]
            se_si = si["stderr"][si_name]
            line += f"   ({si_name} = {si['params'][si_name]:.6g}{'' if se_si is None else f' ± {se_si:.3g}'})"
        print(line)
    if si is not None:
        print(f"RMSE {si['rmse']:.6g} {si['unit']} (SI)")
    print(f"SSE {result.sse:.6g}   NRMSE {100 * result.nrmse:.3g}% (RMSE / data range)   AIC {result.aic:.2f}   "
          f"nfev {result.nfev}")
    for w in result.warnings:
        print(f"warning: {w}")
    wrote("fit", names, out)
    return 0
