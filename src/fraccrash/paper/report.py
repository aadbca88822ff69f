"""Section 4 of the paper, reproduced: its five fits evaluated and redone, a global fit, a model comparison.

The five cases (ids as in ``summary.json``):

``one-rod-fractional``   one fractional rod on all 14 points, eps1 = 1 fixed (Fig. 3);
``phase1-fractional``    the longer rod alone on Table 1, fractional (Fig. 4);
``phase1-classical``     the same with alpha = 1 (standard Zener);
``two-rod-fractional``   beta, tau_xb, tau_fb, mu on Table 2 with the longer rod from phase 1 (Figs. 5a, 6);
``two-rod-classical``    tau_xb, tau_fb, mu with alpha = beta = 1 (Fig. 5b).

For each case the paper's reported parameters are evaluated on the case's data with the chosen scheme
(SSE, NRMSE, event times, f(T), v(T)) and refitted. Refits start from the paper's values, so a refit never
ends above the paper's SSE on the same data and scheme. The two-rod refits are staged as in the paper: the
longer rod comes from *our* phase-1 refit, then the shorter rod and mu are fitted on Table 2.

The global fit frees all ten parameters (both rods' alpha, tau_x, tau_f, eps, the engagement time T1 and
mu) on all 14 points, starting from the paper's staged values.

The model comparison fits Kelvin-Voigt (alpha = 1, tau_f = 0), standard Zener (alpha = 1)
and fractional Zener rods, one rod and two rods, staged (the paper's protocol: eps = 1, T1 = 0.046) and
global, and scores every model on the same 14 points: SSE, NRMSE, AIC, AICc, BIC, number of parameters.
Two more rows refit the fractional two-rod model with a friction tyre-road contact can give, mu <= 1.

Rods that yield: the classical staged protocol's second stage is refitted with a perfectly plastic
slider on each rod (``long.yield_force`` and ``short.yield_force`` free, H = 0) with mu free, mu <= 1 and
mu = 0, beside the same stage without sliders at mu <= 1 and mu = 0, so that the table says whether plausible
friction with permanent crush fits as well as the implausible mu did; the fractional staged protocol's second
stage likewise (sliders at mu free, mu <= 1 and mu = 0, no sliders at mu = 0; mu <= 1 is the row above).

Independent fits run in worker processes when ``workers > 1``; every fit is seeded and receives the same
inputs in either case, so the answer does not depend on the number of workers.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from collections.abc import Mapping

import numpy as np

from ..data import Dataset, paper_data
from ..errors import InputError
from ..events import EventKind, Script
from ..fit import FIT_SCHEME, NRMSE_DEFINITION, FitResult, evaluate, information_criteria
from ..model import Model
from ..progress import ProgressCallback
from ..schemes import get_scheme
from .cases import _ALL_TWO, DT, T_END, case_by_id, cases, two_rod_model
from .plan import _FRAC_SLIDER_VARIANTS, _SLIDER_VARIANTS, _execute, _plan


# -- the reproduction ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reproduction:
    """Everything ``fraccrash reproduce`` reports. Plain data (dicts, lists, floats) plus the fits."""

    scheme: str
    """Scheme of every evaluation and fit."""
    dt: float
    """Time step."""
    seed: int
    """Seed of every multi-start stage."""
    cases: tuple[dict, ...]
    """Per case: id, title, figure, data, paper {params, sse, nrmse, ...}, refit {params, sse, ...}."""
    global_fit: dict
    """The global fit of the two-rod fractional model on all data."""
    comparison: tuple[dict, ...]
    """Rows of the model comparison table."""
    paper_figures: dict
    """The paper's reported figures of Figs. 5a/6 beside ours, for both schemes."""
    fits: Mapping[str, FitResult]
    """Every fit by label (for figures)."""
    elapsed_s: float
    """Wall time of the computation."""

    def case(self, case_id: str) -> dict:
        """The entry of :attr:`cases` with this ``id``."""
        for c in self.cases:
            if c["id"] == case_id:
                return c
        raise InputError("case", f"unknown case {case_id!r} (one of {', '.join(c['id'] for c in self.cases)})")

    def summary(self) -> dict:
        """The content of summary.json."""
        return {"scheme": self.scheme, "dt": self.dt, "seed": self.seed, "nrmse_definition": NRMSE_DEFINITION,
                "units": "dimensionless (eq. 6)", "cases": list(self.cases), "global_fit": self.global_fit,
                "comparison": list(self.comparison), "paper_figures": self.paper_figures,
                "elapsed_s": self.elapsed_s}


def _figures(model: Model, scheme: str, dt: float) -> dict:
    """Event times, f(T) and v(T) of a two-rod model (None where an event does not occur)."""
    res = evaluate(model, paper_data("table2"), scheme=scheme, dt=dt).result
    out = {"T1": res.event_time(EventKind.CONTACT, "short"), "T2": res.event_time(EventKind.APPROACH_END),
           "separation_short": res.event_time(EventKind.SEPARATION, "short"),
           "separation_long": res.event_time(EventKind.SEPARATION, "long"), "script": res.script.value}
    if res.t[-1] >= T_END - 1e-12:
        out["f_long_T"] = float(np.interp(T_END, res.t, res.forces["long"]))
        out["f_short_T"] = float(np.interp(T_END, res.t, res.forces["short"]))
        out["v_T"] = float(np.interp(T_END, res.t, res.v))
    elif res.script is Script.SEPARATION:  # no rod touches the wall; the block slides (friction) or rests
        vl, s = float(res.v[-1]), T_END - float(res.t[-1])
        fr = model.friction
        v = vl if fr.active == "never" or fr.mu == 0 else math.copysign(max(abs(vl) - fr.mu * s, 0.0), vl)
        out.update({"f_long_T": 0.0, "f_short_T": 0.0, "v_T": v})
    else:  # captured: the block is at rest, the rods still press on the wall (the core stops there)
        out.update({"f_long_T": None, "f_short_T": None, "v_T": 0.0})
    return out


def _fit_block(r: FitResult, params: tuple[str, ...], sse_paper: float | None, data: Dataset) -> dict:
    vals = {p: r.model.value(p) for p in params}
    d = r.as_dict()
    out = {"params": vals, "free": list(r.free), "sse": r.sse, "nrmse": r.nrmse,
           "nrmse_mean": math.sqrt(r.sse / r.n) / float(np.mean(data.values)),
           "stderr": d["stderr"], "ci95": d["ci95"], "aic": d["aic"], "bic": d["bic"], "dof": r.dof,
           "nfev": r.nfev, "warnings": list(r.warnings)}
    if r.profiles:
        out["profile"] = {k: {"quantity": p.name, "ci95": list(p.ci95), "flat": p.flat}
                          for k, p in r.profiles.items()}
    if sse_paper is not None:
        out["improvement"] = 1.0 - r.sse / sse_paper if sse_paper > 0 else 0.0
    return out


def reproduce(*, scheme: str | None = FIT_SCHEME, dt: float = DT, seed: int = 0, starts: int = 8,
              workers: int = 1, progress: ProgressCallback | None = None) -> Reproduction:
    """Run the whole reproduction (see the module docstring).

    Parameters
    ----------
    scheme
        Scheme of every evaluation and fit.
    dt
        Time step (dimensionless).
    seed
        Seed of every multi-start stage.
    starts
        Starts per fit.
    workers
        Processes for independent fits (the answer does not depend on it).
    progress
        Called with a :class:`~fraccrash.progress.Progress` after each fit.

    Returns
    -------
    Reproduction
    """
    scheme = get_scheme(scheme).name
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError("seed", f"must be a whole number >= 0, got {seed!r}")
    t0 = time.perf_counter()
    fits = _execute(_plan(), scheme, dt, seed, starts, workers, progress)

    data = {name: paper_data(name) for name in ("table1", "table2", "all")}
    case_rows = []
    for case in cases():
        ev = evaluate(case.model, data[case.data], scheme=scheme, dt=dt)
        paper = {"params": {p: case.model.value(p) for p in case.params}, "sse": ev.sse, "nrmse": ev.nrmse,
                 "nrmse_mean": ev.rmse / float(np.mean(data[case.data].values))}
        label = case.id if case.stage1 is None else case.stage1 + "/stage2"
        r = fits[label]
        refit = _fit_block(r, case.params, ev.sse, data[case.data])
        if case.id.startswith("two-rod"):
            paper["figures"] = _figures(case.model, scheme, dt)
            refit["figures"] = _figures(r.model, scheme, dt)
            refit["stage1"] = {"case": case.stage1, "params": dict(fits[case.stage1].params),
                               "sse_table1": fits[case.stage1].sse}
        else:
            paper["figures"] = refit["figures"] = None
        case_rows.append({"id": case.id, "title": case.title, "figure": case.figure, "scheme": scheme,
                          "data": f"paper:{case.data}", "n": len(data[case.data]), "paper": paper,
                          "reported": dict(case.reported or {}), "refit": refit})

    g = fits["global/fractional-two-rod"]
    paper_all = evaluate(two_rod_model(False), data["all"], scheme=scheme, dt=dt)
    staged_all = evaluate(fits["phase1-fractional/stage2"].model, data["all"], scheme=scheme, dt=dt)
    global_fit = _fit_block(g, _ALL_TWO, paper_all.sse, data["all"])
    global_fit.update({"data": "paper:all", "n": len(data["all"]), "paper_staged_sse": paper_all.sse,
                       "our_staged_sse": staged_all.sse, "figures": _figures(g.model, scheme, dt)})

    comparison = _comparison(fits, data["all"], scheme, dt)
    paper_figures = {"reported": dict(case_by_id("two-rod-fractional").reported or {}),
                     "paper_scheme": _figures(two_rod_model(False), "paper", dt),
                     "gl_scheme": _figures(two_rod_model(False), "gl", dt)}
    return Reproduction(scheme=scheme, dt=dt, seed=seed, cases=tuple(case_rows), global_fit=global_fit,
                        comparison=tuple(comparison), paper_figures=paper_figures, fits=fits,
                        elapsed_s=time.perf_counter() - t0)


def _comparison(fits: Mapping[str, FitResult], data: Dataset, scheme: str, dt: float) -> list[dict]:
    rows = []

    def row(model_label: str, rods: int, protocol: str, k: int, model: Model, mu: float | None = None):
        ev = evaluate(model, data, scheme=scheme, dt=dt)
        aic, aicc, bic = information_criteria(ev.sse, len(data), k)
        sliders = any(r.has_slider for r in model.rods)
        rows.append({"model": model_label, "rods": rods, "fit": protocol, "k": k, "sse": ev.sse,
                     "nrmse": ev.nrmse, "aic": aic, "aicc": None if math.isnan(aicc) else aicc, "bic": bic,
                     "mu": mu, "sliders": sliders,
                     "permanent_crush": ev.result.permanent_crush[1] if sliders else None})

    rows_spec = [
        ("Kelvin-Voigt", 1, "global", "global/kv-one-rod"),
        ("standard Zener", 1, "global", "global/zener-one-rod"),
        ("fractional Zener", 1, "paper (eps = 1)", "one-rod-fractional"),
        ("fractional Zener", 1, "global", "global/fractional-one-rod"),
    ]
    for label, rods, protocol, key in rows_spec:
        r = fits[key]
        row(label, rods, protocol, len(r.free), r.model)
    row("standard Zener", 2, "as published (staged)", 5, two_rod_model(True), 5.048)
    row("fractional Zener", 2, "as published (staged)", 7, two_rod_model(False), 2.723)
    for label, key in (("Kelvin-Voigt", "staged/kv-two-rod"), ("standard Zener", "phase1-classical"),
                       ("fractional Zener", "phase1-fractional")):
        s1, s2 = fits[key], fits[key + "/stage2"]
        row(label, 2, "staged refit", len(s1.free) + len(s2.free), s2.model, s2.model.friction.mu)
    for label, key in (("Kelvin-Voigt", "global/kv-two-rod"), ("standard Zener", "global/zener-two-rod"),
                       ("fractional Zener", "global/fractional-two-rod")):
        r = fits[key]
        row(label, 2, "global", len(r.free), r.model, r.model.friction.mu)
    s1, s2 = fits["phase1-fractional"], fits["phase1-fractional/stage2/mu<=1"]
    row("fractional Zener", 2, "staged refit, mu <= 1", len(s1.free) + len(s2.free), s2.model, s2.model.friction.mu)
    r = fits["global/fractional-two-rod/mu<=1"]
    row("fractional Zener", 2, "global, mu <= 1", len(r.free), r.model, r.model.friction.mu)
    for law, key, variants in (("standard Zener", "phase1-classical", _SLIDER_VARIANTS),
                               ("fractional Zener", "phase1-fractional", _FRAC_SLIDER_VARIANTS)):
        s1 = fits[key]
        for tag, _free, _b, _v in variants:
            s2 = fits[key + "/stage2" + tag]
            label = law + " + sliders" if "sliders" in tag else law
            cond = {"sliders": "mu free", "mu<=1": "mu <= 1", "mu=0": "mu = 0"}[tag.split("/")[-1]]
            row(label, 2, f"staged refit, {cond}", len(s1.free) + len(s2.free), s2.model, s2.model.friction.mu)
    return rows


def slider_conclusion(comparison: tuple[dict, ...] | list[dict], law: str = "standard Zener") -> str:
    """What the sliders bought on the paper's data, in one paragraph computed from the comparison rows of the
    staged protocol with rods of ``law`` (``standard Zener``: the classical one, or ``fractional Zener``)."""
    staged = {(r["fit"], r["sliders"]): r for r in comparison if r["model"].startswith(law)
              and r["rods"] == 2 and r["fit"].startswith("staged refit")}
    base = staged[("staged refit", False)]
    protocol = "Classical" if law == "standard Zener" else "Fractional"
    parts = [f"{protocol} staged protocol on all 14 points: without sliders SSE {_g(base['sse'])} at mu = "
             f"{_g(base['mu'], 3)}, {_g(staged[('staged refit, mu <= 1', False)]['sse'])} at mu <= 1 and "
             f"{_g(staged[('staged refit, mu = 0', False)]['sse'])} at mu = 0."]
    for cond in ("mu free", "mu <= 1", "mu = 0"):
        r = staged[(f"staged refit, {cond}", True)]
        parts.append(f"With sliders ({cond}): SSE {_g(r['sse'])} (x{_g(r['sse'] / base['sse'], 3)} the "
                     f"mu-free fit without sliders), mu = {_g(r['mu'], 3)}, AICc {_g(r['aicc'], 4)} against "
                     f"{_g(base['aicc'], 4)}, permanent crush {_g(r['permanent_crush'], 4)}.")
    plaus = min((v for v in staged.values() if v["sliders"] and v["mu"] is not None and v["mu"] <= 1 + 1e-12),
                key=lambda v: v["sse"])
    verdict = ("so a plausible friction with sliders fits as well as the implausible mu did"
               if plaus["sse"] <= base["sse"] * 1.05 else
               "so the sliders do not let a plausible friction fit as well as the implausible mu did")
    parts.append(f"Best plausible-friction fit with sliders: SSE {_g(plaus['sse'])} against {_g(base['sse'])}, "
                 f"{verdict}.")
    return " ".join(parts)




# -- report -------------------------------------------------------------------------------------------
_LABELS = {"T1": "T1 (short rod contact)", "T2": "T2 (approach end, v = 0)",
           "separation_short": "short rod separates", "f_long_T": "f(T), long rod force at T = 0.151",
           "v_T": "v(T) at T = 0.151"}


def _g(v, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, float) and not math.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


def _pm(v: float, se: float | None) -> str:
    return _g(v, 5) + (f" ± {_g(se, 2)}" if se is not None else "")


def report_markdown(rep: Reproduction) -> str:
    """The reproduction as Markdown: each paper-reported value beside ours (the content of report.md)."""
    L = [f"# Reproduction of section 4 (scheme `{rep.scheme}`, dt = {rep.dt:g}, seed {rep.seed})", "",
         "All quantities dimensionless (eq. 6). NRMSE here is RMSE / (max(x_data) - min(x_data)) with "
         "RMSE = sqrt(SSE / n); the column `RMSE/mean` divides by the mean of the data instead, the reading under "
         "which the paper's \"about 1%\" is reproduced. Refits start from the paper's values, so none ends above "
         "the paper's SSE on the same data and scheme. ± is one standard error from the Jacobian "
         "(linearised; `-` where the fit has no degrees of freedom).", ""]
    L += ["## The paper's five fits", "",
          "| case | figure | data (n) | SSE paper | SSE refit | improvement | NRMSE paper | NRMSE refit | "
          "RMSE/mean paper | RMSE/mean refit |", "|---|---|---|---|---|---|---|---|---|---|"]
    for c in rep.cases:
        p, r = c["paper"], c["refit"]
        L.append(f"| `{c['id']}` | {c['figure']} | {c['data']} ({c['n']}) | {_g(p['sse'])} | {_g(r['sse'])} | "
                 f"{100 * r['improvement']:.1f}% | {100 * p['nrmse']:.2f}% | {100 * r['nrmse']:.2f}% | "
                 f"{100 * p['nrmse_mean']:.2f}% | {100 * r['nrmse_mean']:.2f}% |")
    L.append("")
    for c in rep.cases:
        p, r = c["paper"], c["refit"]
        L += [f"### `{c['id']}`: {c['title']} ({c['figure']})", "",
              "| parameter | paper | refit |", "|---|---|---|"]
        for name, v in p["params"].items():
            rv = r["params"][name]
            cell = _pm(rv, r["stderr"].get(name)) if name in r["free"] else f"{_g(rv, 5)} (fixed)"
            L.append(f"| `{name}` | {_g(v, 5)} | {cell} |")
        if r.get("profile"):
            L += ["", "Profile likelihood of the refit (95% interval where n ln(SSE/SSE_min) stays below 3.84; "
                  "`open` where it never rises above that within the bounds):", ""]
            for pr in r["profile"].values():
                lo, hi = pr["ci95"]
                L.append(f"- `{pr['quantity']}`: " + ("flat over the whole bound range: not identifiable"
                                                      if pr["flat"] else f"[{_g(lo) if lo is not None else 'open'}, "
                                                      f"{_g(hi) if hi is not None else 'open'}]"))
        if r.get("stage1"):
            L += ["", f"The longer rod comes from our refit of `{r['stage1']['case']}` (staged, as in the paper)."]
        if r["warnings"]:
            L += ["", "Warnings of the refit:", ""] + [f"- {w}" for w in r["warnings"]]
        L.append("")
    pf = rep.paper_figures
    L += ["## Figures 5a and 6: the paper's reported values beside ours (paper's parameters)", "",
          "| quantity | paper | ours, scheme `paper` | ours, scheme `gl` |", "|---|---|---|---|"]
    for key, label in _LABELS.items():
        L.append(f"| {label} | {_g(pf['reported'].get(key), 5)} | {_g(pf['paper_scheme'].get(key), 5)} | "
                 f"{_g(pf['gl_scheme'].get(key), 5)} |")
    two = rep.case("two-rod-fractional")
    L += ["", f"With our staged refit (scheme `{rep.scheme}`): " + ", ".join(
        f"{k} = {_g(two['refit']['figures'].get(k), 4)}" for k in _LABELS) + ".", ""]
    g = rep.global_fit
    L += ["## Global fit: all ten parameters on all 14 points", "",
          f"SSE {_g(g['sse'])} against {_g(g['paper_staged_sse'])} for the paper's staged parameters and "
          f"{_g(g['our_staged_sse'])} for our staged refit on the same 14 points "
          f"(NRMSE {100 * g['nrmse']:.2f}%, dof {g['dof']}). Its impact: T1 = {_g(g['figures']['T1'])}, "
          f"T2 = {_g(g['figures']['T2'])}, script `{g['figures']['script']}`.", "",
          "| parameter | paper (staged) | global fit |", "|---|---|---|"]
    paper_two = rep.case("two-rod-fractional")["paper"]["params"]
    for name, v in g["params"].items():
        L.append(f"| `{name}` | {_g(paper_two[name], 5)} | {_pm(v, g['stderr'].get(name))} |")
    if g["warnings"]:
        L += ["", "Warnings:", ""] + [f"- {w}" for w in g["warnings"]]
    L += ["", "## Model comparison on all 14 points", "",
          "k counts every parameter fitted to data (both stages of a staged fit); AIC = n ln(SSE/n) + 2k, "
          "AICc = AIC + 2k(k+1)/(n-k-1), BIC = n ln(SSE/n) + k ln n, n = 14. Staged and published rows were "
          "not fitted to these 14 points as a whole, so their criteria are nominal.", "",
          "| rod law | rods | fit | k | SSE | NRMSE | AIC | AICc | BIC | mu | permanent crush |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rep.comparison:
        L.append(f"| {row['model']} | {row['rods']} | {row['fit']} | {row['k']} | {_g(row['sse'])} | "
                 f"{100 * row['nrmse']:.2f}% | {_g(row['aic'], 5)} | {_g(row['aicc'], 5)} | {_g(row['bic'], 5)} | "
                 f"{_g(row['mu'], 3)} | {_g(row.get('permanent_crush'), 4)} |")
    L += ["", "### Rods that yield (plastic sliders)", "", slider_conclusion(rep.comparison), "",
          slider_conclusion(rep.comparison, "fractional Zener")]
    L += ["", f"Computed in {rep.elapsed_s:.1f} s.", ""]
    return "\n".join(L)


__all__ = ["Reproduction", "report_markdown", "reproduce", "slider_conclusion"]
