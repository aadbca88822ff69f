"""The plan of fits that reproduces section 4, and its execution on an executor (:mod:`fraccrash.executor`).

Each fit may start from earlier ones; independent fits run at once when ``workers > 1``. Every fit is
seeded and receives the same inputs in either case, so the answer does not depend on the number of workers.
"""

from __future__ import annotations

import time
from concurrent import futures
from dataclasses import dataclass

from ..data import paper_data
from ..executor import make_executor
from ..fit import FitResult, evaluate, fit
from ..model import Model
from ..progress import Progress, ProgressCallback
from .cases import _ALL_TWO, _LONG_C, _LONG_F, _MU1, _SHORT_C, _SHORT_F, EXPLORE_DT, one_rod_model, two_rod_model


# -- work units ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Fit:
    """One fit of the plan; it may depend on earlier fits."""

    label: str
    model: Model
    data: str
    free: tuple[str, ...]
    base: str | None = None
    """A fit whose fitted model replaces ``model`` (the second stage of a staged fit)."""
    starts_from: tuple[str, ...] = ()
    """Fits whose values are extra starting points: a global fit starts from the staged one and from the
    nested simpler law, so it can never end above them."""
    nests: tuple[str, ...] = ()
    """Fits of nested, simpler models on the same parameters (the staged fit, or Kelvin-Voigt in Zener in
    fractional Zener): if one of them scores lower on this fit's data, the fit is resumed from its values,
    so the richer model never ends above it."""
    wide: bool = False
    """A many-parameter fit: twice the starts, explored at the coarser step EXPLORE_DT."""
    profile: bool = False
    """Add the profile likelihood of every free parameter."""
    bounds: tuple[tuple[str, tuple[float, float]], ...] = ()
    """Bounds other than the defaults, as (name, (lo, hi)) pairs."""
    set_values: tuple[tuple[str, float], ...] = ()
    """Values set on the starting model (after ``base``), e.g. a slider added to the stage-1 rod."""
    narrow: bool = False
    """Half the starts (the stage-2 slider variants, which keep the reproduction within its time)."""

    @property
    def after(self) -> tuple[str, ...]:
        return ((self.base,) if self.base else ()) + self.starts_from


def _kv(model: Model) -> Model:
    """Every rod of ``model`` made Kelvin-Voigt: alpha = 1, tau_f = 0."""
    return model.with_values({k: v for r in model.rods for k, v in ((f"{r.name}.alpha", 1.0),
                                                                   (f"{r.name}.tau_f", 0.0))})


def _plan() -> list[_Fit]:
    """Every fit of the reproduction, in an order that keeps two workers busy (longest chain first)."""
    frac, clas = two_rod_model(False), two_rod_model(True)
    kv_two = _kv(clas)
    one = one_rod_model()
    no_alpha = tuple(p for p in _ALL_TWO if not p.endswith(".alpha"))
    no_tauf = tuple(p for p in no_alpha if not p.endswith(".tau_f"))
    return [
        _Fit("global/fractional-two-rod", frac, "all", _ALL_TWO,
             nests=("phase1-fractional/stage2", "global/zener-two-rod"), wide=True),
        _Fit("global/zener-two-rod", clas, "all", no_alpha, nests=("phase1-classical/stage2", "global/kv-two-rod"),
             wide=True),
        _Fit("global/kv-two-rod", kv_two, "all", no_tauf, nests=("staged/kv-two-rod/stage2",), wide=True),
        _Fit("global/fractional-two-rod/mu<=1", frac, "all", _ALL_TWO, wide=True, bounds=_MU1),
        _Fit("phase1-fractional/stage2/mu<=1", frac, "table2", _SHORT_F, base="phase1-fractional", bounds=_MU1),
        _Fit("phase1-fractional", frac, "table1", _LONG_F, profile=True),
        _Fit("phase1-fractional/stage2", frac, "table2", _SHORT_F, base="phase1-fractional"),
        _Fit("phase1-classical", clas, "table1", _LONG_C),
        _Fit("phase1-classical/stage2", clas, "table2", _SHORT_C, base="phase1-classical"),
    ] + [
        _Fit(f"phase1-classical/stage2{tag}", clas, "table2", free, base="phase1-classical", bounds=bounds,
             set_values=values, narrow=True)
        for tag, free, bounds, values in _SLIDER_VARIANTS
    ] + [
        _Fit(f"phase1-fractional/stage2{tag}", frac, "table2", free, base="phase1-fractional", bounds=bounds,
             set_values=values, narrow=True)
        for tag, free, bounds, values in _FRAC_SLIDER_VARIANTS
    ] + [
        _Fit("staged/kv-two-rod", kv_two, "table1", ("long.tau_x",)),
        _Fit("staged/kv-two-rod/stage2", kv_two, "table2", ("short.tau_x", "friction.mu"), base="staged/kv-two-rod"),
        _Fit("one-rod-fractional", one, "all", ("rod.alpha", "rod.tau_x", "rod.tau_f")),
        _Fit("global/kv-one-rod", _kv(one), "all", ("rod.tau_x", "rod.eps")),
        _Fit("global/zener-one-rod", one.with_values({"rod.alpha": 1.0}), "all", ("rod.tau_x", "rod.tau_f", "rod.eps"),
             nests=("global/kv-one-rod",)),
        _Fit("global/fractional-one-rod", one, "all", ("rod.alpha", "rod.tau_x", "rod.tau_f", "rod.eps"),
             nests=("one-rod-fractional", "global/zener-one-rod")),
    ]


_SLIDERS = (("long.yield_force", 5.0), ("short.yield_force", 50.0))
"""Starting yield forces of the slider rows (below the published model's peak forces 6.3 and 67.7)."""
_SLIDER_VARIANTS = (
    ("/mu<=1", _SHORT_C, _MU1, ()),
    ("/mu=0", _SHORT_C[:2], (), (("friction.mu", 0.0),)),
    ("/sliders", _SHORT_C + tuple(k for k, _ in _SLIDERS), (), _SLIDERS),
    ("/sliders/mu<=1", _SHORT_C + tuple(k for k, _ in _SLIDERS), _MU1, _SLIDERS + (("friction.mu", 1.0),)),
    ("/sliders/mu=0", _SHORT_C[:2] + tuple(k for k, _ in _SLIDERS), (), _SLIDERS + (("friction.mu", 0.0),)),
)
"""(label suffix, free parameters, bounds, values set) of the classical stage-2 variants (friction rules, sliders)."""
_FRAC_SLIDER_VARIANTS = (
    ("/mu=0", _SHORT_F[:3], (), (("friction.mu", 0.0),)),
    ("/sliders", _SHORT_F + tuple(k for k, _ in _SLIDERS), (), _SLIDERS),
    ("/sliders/mu<=1", _SHORT_F + tuple(k for k, _ in _SLIDERS), _MU1, _SLIDERS + (("friction.mu", 1.0),)),
    ("/sliders/mu=0", _SHORT_F[:3] + tuple(k for k, _ in _SLIDERS), (), _SLIDERS + (("friction.mu", 0.0),)),
)
"""The fractional stage-2 variants (mu <= 1 without sliders is ``phase1-fractional/stage2/mu<=1``)."""


def _run_fit(node: _Fit, base: Model | None, extra: list[dict], scheme: str, dt: float, seed: int,
             starts: int) -> FitResult:
    """One fit of the plan (runs in a worker process when workers > 1)."""
    start = base or node.model
    if node.set_values:
        start = start.with_values(dict(node.set_values))
    return fit(start, paper_data(node.data), node.free, scheme=scheme, dt=dt, seed=seed,
               starts=2 * starts if node.wide else (max(1, starts // 2) if node.narrow else starts),
               extra_starts=extra, profile=node.profile,
               explore_dt=max(EXPLORE_DT, dt) if node.wide else None, bounds=dict(node.bounds))


def _execute(plan: list[_Fit], scheme: str, dt: float, seed: int, starts: int, workers: int,
             progress: ProgressCallback | None) -> dict[str, FitResult]:
    """Run the plan, each fit once its dependencies are done, on ``workers`` processes."""
    fits: dict[str, FitResult] = {}
    todo = list(plan)
    t0 = time.perf_counter()

    def args(node: _Fit) -> tuple:
        base = fits[node.base].model if node.base else None
        extra = [{p: fits[k].model.value(p) for p in node.free} for k in node.starts_from]
        return node, base, extra, scheme, dt, seed, starts

    def finished(node: _Fit, r: FitResult) -> None:
        fits[node.label] = r
        if progress:
            progress(Progress(len(fits), len(plan), time.perf_counter() - t0, note=node.label))

    # one loop for every executor: in-process, each submitted fit runs at once, in plan order
    with make_executor(workers=workers if workers > 1 else None) as handle:
        running: dict[futures.Future, _Fit] = {}
        while todo or running:
            for node in [n for n in todo if all(k in fits for k in n.after)]:
                todo.remove(node)
                running[handle.executor.submit(_run_fit, *args(node))] = node
            done, _ = futures.wait(running, return_when=futures.FIRST_COMPLETED)
            for fut in done:
                finished(running.pop(fut), fut.result())
    for node in sorted(plan, key=lambda n: _depth(n, plan)):
        data = paper_data(node.data)
        for other in node.nests:
            # the other fit may be on other data (a staged fit): compare on this fit's data
            if evaluate(fits[other].model, data, scheme=scheme, dt=dt).sse < fits[node.label].sse:
                start = {p: fits[other].model.value(p) for p in node.free}
                base = fits[node.base].model if node.base else None
                r = fit(base or node.model, data, node.free, scheme=scheme, dt=dt, seed=seed, starts=1,
                        extra_starts=[start], profile=node.profile, bounds=dict(node.bounds))
                if r.sse < fits[node.label].sse:
                    fits[node.label] = r
    return fits


def _depth(node: _Fit, plan: list[_Fit]) -> int:
    """How many nested laws lie below ``node`` (0 for Kelvin-Voigt): the order of the nesting guard."""
    by = {n.label: n for n in plan}
    return max((1 + _depth(by[k], plan) for k in node.nests), default=0)
