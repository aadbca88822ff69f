"""Regenerate the tables of docs/paper.md from `fraccrash reproduce`'s own results.

Run from the repository root: ``python docs/scripts/paper_tables.py`` (about 20-30 s on 2 cores). It runs
the reproduction with its defaults (scheme pt2, dt = 1e-4, seed 0, 8 starts, two workers) and rewrites the
blocks of docs/paper.md between ``<!-- begin NAME -->`` and ``<!-- end NAME -->`` markers:

* ``cases``: the paper's five cases, SSE with the published parameters and refitted;
* ``comparison``: every model without sliders scored on the same 14 points (the rows with sliders are on
  the permanent-crush page, made by ``docs/scripts/permanent_crush.py``).

The best AIC, AICc and BIC of the comparison are set in bold. Nothing in these tables is typed by hand.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from fraccrash.paper import reproduce

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "paper.md"
TITLES = {"one-rod-fractional": "one rod, fractional (Fig. 3)", "phase1-fractional": "phase 1, fractional (Fig. 4)",
          "phase1-classical": "phase 1, standard Zener (Fig. 4)",
          "two-rod-fractional": "two rods, fractional (Figs. 5a, 6)",
          "two-rod-classical": "two rods, standard Zener (Fig. 5b)"}
DATA = {"all": "all 14", "table1": "Table 1", "table2": "Table 2"}


def _sci(v: float) -> str:
    return f"{v:.3e}".replace("e-0", "e-").replace("e+0", "e")


def _g(v: float | None, digits: int = 3) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.{digits}g}"


def cases_table(rep) -> list[str]:
    out = ["| case (figure) | data | SSE, paper's parameters | SSE, refit | improvement | NRMSE paper / refit | "
           "RMSE/mean paper / refit |", "|---|---|---|---|---|---|---|"]
    for c in rep.cases:
        p, r = c["paper"], c["refit"]
        data = next(v for k, v in DATA.items() if c["data"].endswith(k))
        out.append(f"| {TITLES[c['id']]} | {data} | {_sci(p['sse'])} | {_sci(r['sse'])} | "
                   f"{100 * r['improvement']:.1f}% | {100 * p['nrmse']:.2f}% / {100 * r['nrmse']:.2f}% | "
                   f"{100 * p['nrmse_mean']:.2f}% / {100 * r['nrmse_mean']:.2f}% |")
    return out


def comparison_table(rep) -> list[str]:
    rows = [r for r in rep.comparison if not r["sliders"]]
    best = {k: min(r[k] for r in rows if r[k] is not None) for k in ("aic", "aicc", "bic")}

    def crit(r: dict, k: str) -> str:
        text = f"{r[k]:.1f}"
        return f"**{text}**" if r[k] == best[k] else text

    out = ["| rod law | rods | fit | k | SSE | NRMSE | AIC | AICc | BIC | mu |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['model']} | {r['rods']} | {r['fit']} | {r['k']} | {_sci(r['sse'])} | "
                   f"{100 * r['nrmse']:.2f}% | {crit(r, 'aic')} | {crit(r, 'aicc')} | {crit(r, 'bic')} | "
                   f"{_g(r['mu'])} |")
    return out


def replace_block(text: str, name: str, lines: list[str]) -> str:
    pattern = re.compile(rf"(<!-- begin {name} -->\n).*?(<!-- end {name} -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"docs/paper.md has no <!-- begin {name} --> ... <!-- end {name} --> block")
    return pattern.sub(lambda m: m.group(1) + "\n".join(lines) + "\n" + m.group(2), text)


def main() -> None:
    rep = reproduce(workers=2)
    text = PAGE.read_text()
    text = replace_block(text, "cases", cases_table(rep))
    text = replace_block(text, "comparison", comparison_table(rep))
    PAGE.write_text(text)
    print(f"{PAGE.relative_to(ROOT)}: tables rewritten (reproduction computed in {rep.elapsed_s:.1f} s)")


if __name__ == "__main__":
    main()
