"""``fraccrash compare-models --data PULSE --out DIR``: which rod law does a crash test support?

Reads and processes the pulse as ``fraccrash pulse`` does, then fits one rod and two rods with the
Kelvin-Voigt, standard Zener and fractional Zener laws (each with the dry friction mu) to the same
velocity points, from first contact to separation, and compares them by RMSE and AICc
(:mod:`fraccrash.pulse.comparison`). Writes comparison.json (table, fitted parameters in SI, warnings),
comparison.csv (the table), fits.png (velocity and residuals), force_crush.png (the best fit's
force-crush curve against the measured one) and fitted-<model>.toml per candidate. A progress line per
fit goes to stderr.
"""

from __future__ import annotations

import argparse
import sys

# the compared models, copied from fraccrash.pulse.comparison.CANDIDATES so that --help imports nothing heavy
# (tests/cli/test_startup.py checks the copy)
CANDIDATE_NAMES = ("one rod, Kelvin-Voigt", "one rod, standard Zener", "one rod, fractional Zener",
                   "two rods, Kelvin-Voigt", "two rods, standard Zener", "two rods, fractional Zener")


# and fraccrash.pulse.comparison.SLIDER_CANDIDATES (--sliders), likewise
SLIDER_CANDIDATE_NAMES = tuple(
    f"{('one rod', 'two rods')[n - 1]}, standard Zener{' + slider' + ('s' if n == 2 else '') if sl else ''}, {mu}"
    for n in (1, 2) for sl, mus in ((False, ("mu <= 1", "mu = 0")), (True, ("mu free", "mu <= 1", "mu = 0")))
    for mu in mus)


def _slug(name: str) -> str:
    name = name.replace(" <= ", " le ").replace(" = ", " eq ").replace(" + ", " with ")
    return name.replace(",", "").replace(" ", "-").lower()


OUTPUTS = ("comparison.json", "comparison.csv", "fits.png", "force_crush.png",
           *(f"fitted-{_slug(n)}.toml" for n in CANDIDATE_NAMES + SLIDER_CANDIDATE_NAMES))
"""The files this command owns in --out."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare-models`` subcommand."""
    from .pulse import add_pulse_options

    p = sub.add_parser("compare-models", help="fit 1 and 2 rods, KV / Zener / fractional Zener, to a pulse",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="crash-test pulse (CSV, ISO-MME folder/.zip/.mme/.NNN, X-Y file)")
    p.add_argument("--out", required=True, help="output directory (created)")
    add_pulse_options(p, v0_help="impact speed in m/s (default: from the file)",
                      mass_help="vehicle mass in kg (default: from the file; needed for the forces)")
    p.add_argument("--starts", type=int, default=8, help="multi-start points per fit (default 8)")
    p.add_argument("--seed", type=int, default=0, help="seed of the multi-start points (default 0)")
    p.add_argument("--spacing-ms", type=float, default=1.0, help="spacing of the fitted points, ms (default 1)")
    p.add_argument("--sliders", action="store_true",
                   help="also fit standard Zener rods with plastic sliders at mu free / <= 1 / = 0, and "
                        "the rods without sliders at mu <= 1 / = 0: ten more fits")
    from ._output import add_tolerance_options

    add_tolerance_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check everything, fit the six models, then write every output at once."""
    import numpy as np

    from ..errors import InputError
    from ..model import check_tolerances
    from ..modelfile import dump_model
    from ..pulse import metrics_of, process
    from ..pulse.comparison import compare_models
    from ..plotting.pulse import comparison_figure, force_crush_comparison_figure
    from ..pulse.fitdata import fit_units
    from ..rheology import check_finite
    from ..units import SIUnits
    from ._output import (announce_compilation, check_out_dir, check_seed, csv_bytes, figure_bytes, json_bytes,
                          positive_int, write_outputs, wrote)
    from .pulse import pulse_options, read_args_pulse

    out = check_out_dir(args.out, OUTPUTS, "compare-models")
    check_seed(args.seed)
    cfc, v0, mass = pulse_options(args)
    positive_int("--starts", args.starts)
    check_tolerances(args.rtol, args.atol)
    spacing = check_finite("--spacing-ms", args.spacing_ms)
    if spacing <= 0:
        raise InputError("--spacing-ms", f"must be > 0, got {spacing:g}")
    pulse = read_args_pulse(args, args.data)
    if pulse.quantity != "acceleration":
        raise InputError("--data", f"compare-models needs an acceleration channel (the force is -m a), got "
                         f"{pulse.quantity}", pulse.describe())
    processed = process(pulse, cfc=cfc, v0=v0)
    m = mass if mass is not None else processed.mass
    if m is None:
        raise InputError("--mass", "the vehicle mass is unknown: the file gives none, pass --mass KG")
    metrics = metrics_of(processed, mass=m)
    if spacing * 1e-3 < processed.dt * (1 - 1e-9):
        raise InputError("--spacing-ms", f"must be at least the sample period {processed.dt * 1e3:g} ms")
    units = fit_units(processed, None, m)
    assert isinstance(units, SIUnits)

    def on_fit(i, total, name, r, sec):
        rmse = np.sqrt(r.sse / r.n) * units.v0
        print(f"fit {i}/{total} {name}: RMSE {rmse:.4f} m/s, AICc {r.aicc:.1f}, k = {len(r.free)} ({sec:.1f} s)",
              file=sys.stderr, flush=True)

    announce_compilation()
    comp = compare_models(processed, metrics, units, spacing_s=spacing * 1e-3, starts=args.starts, seed=args.seed,
                          on_fit=on_fit, sliders=args.sliders, rtol=args.rtol, atol=args.atol)
    table = comp.table()
    caveats = []
    if processed.cfc is not None:
        # the candidates' velocity is not filtered: a relaxation time near the filter's own time scale can stand in
        # for the filter (docs/real-crash-test.md, "Filtered data, unfiltered models")
        caveats.append(f"the data are filtered at CFC {processed.cfc} and the candidates are not: a relaxation time "
                       "near the filter's time scale can stand in for the filter (a pulse made by two Kelvin-Voigt "
                       "rods ranked standard Zener first by 64.8 in AICc at CFC 180); check a law's ranking with "
                       "--cfc none")
    doc = {"data": pulse.describe(), "cfc": processed.cfc, "caveats": caveats, "v0_m_s": processed.v0, "mass_kg": m,
           "window_s": list(comp.window_s), "spacing_s": comp.spacing_s, "n": len(comp.data),
           "quantity": "velocity", "best": comp.best.name,
           "aicc_definition": "n ln(SSE/n) + 2k + 2k(k+1)/(n-k-1), SSE of the dimensionless velocity residuals",
           "models": [{**row, "params": dict(f.result.params), "stderr": f.result.as_dict()["stderr"],
                       "si_params": f.result.as_dict()["si"]["params"]}
                      for row, f in zip(table, comp.fits)],
           "metrics": metrics.as_dict()}
    cols = {"model": np.array([r["model"] for r in table], dtype=object),
            "k": np.array([r["k"] for r in table]), "n": np.array([r["n"] for r in table]),
            "rmse_m_s": np.array([r["rmse_m_s"] for r in table]), "aicc": np.array([r["aicc"] for r in table]),
            "delta_aicc": np.array([r["delta_aicc"] for r in table]), "mu": np.array([r["mu"] for r in table])}
    if args.sliders:
        cols["bic"] = np.array([r["bic"] for r in table])
        # a model without sliders predicts no permanent crush: an empty cell (csv_bytes refuses NaN)
        cols["permanent_crush_m"] = np.array(["" if r["permanent_crush_m"] is None else
                                              format(float(r["permanent_crush_m"]), ".12g") for r in table],
                                             dtype=object)
    files = {"comparison.json": json_bytes(doc, "comparison.json"), "comparison.csv": csv_bytes(cols, "comparison.csv"),
             "fits.png": figure_bytes(comparison_figure(comp)),
             "force_crush.png": figure_bytes(force_crush_comparison_figure(comp, processed, metrics, m))}
    for f in comp.fits:
        header = (f"# fitted by `fraccrash compare-models` on {pulse.describe()}: {f.name}\n"
                  f"# RMSE {f.rmse_si:.6g} m/s, AICc {f.result.aicc:.6g}; dimensionless, v0 = {units.v0:g} m/s, "
                  f"g = {units.g:g} m/s^2, m = {units.mass:g} kg\n")
        files[f"fitted-{_slug(f.name)}.toml"] = (header + dump_model(f.result.model)).encode()
    names = write_outputs(out, files, OUTPUTS)
    width = max(len(r["model"]) for r in table)
    print(f"{'model':<{width}}  {'k':>2}  {'RMSE m/s':>9}  {'AICc':>8}  {'dAICc':>7}  {'mu':>6}")
    for r in table:
        print(f"{r['model']:<{width}}  {r['k']:>2}  {r['rmse_m_s']:>9.4f}  {r['aicc']:>8.1f}  {r['delta_aicc']:>7.1f}  "
              f"{r['mu']:>6.3g}")
    for line in metrics.warnings() + caveats:
        print(f"fraccrash: warning: {line}", file=sys.stderr)
    wrote("compare-models", names, out, f"best: {comp.best.name}")
    return 0
