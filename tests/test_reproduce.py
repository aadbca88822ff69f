"""`fraccrash reproduce`: the paper's five cases, its published figures, the refits and the comparison.

The reproduction runs once at a coarse step (dt = 2e-4, 3 starts per fit: what is asserted holds at any
step); the published values of section 4 (tests/paper_data.py) are checked at the paper's step.
"""

from __future__ import annotations

import json

import pytest

from fraccrash.cli import main
from fraccrash.progress import Progress
from fraccrash.paper import report_markdown, reproduce, two_rod_model
from fraccrash.paper.report import _figures
from paper_data import PAPER_F_T, PAPER_SEPARATION, PAPER_T2, PAPER_V_T

pytestmark = pytest.mark.slow  # one reproduction (~15 s) and a two-worker one (~40 s)

IDS = ["one-rod-fractional", "phase1-fractional", "phase1-classical", "two-rod-fractional", "two-rod-classical"]


@pytest.fixture(scope="module")
def rep():
    return reproduce(dt=2e-4, starts=3)


def test_summary_layout(rep):
    s = json.loads(json.dumps(rep.summary()))   # JSON-clean
    assert [c["id"] for c in s["cases"]] == IDS
    for c in s["cases"]:
        assert c["scheme"] == "pt2"
        assert {"params", "sse", "nrmse"} <= c["paper"].keys()
        assert {"params", "sse", "nrmse", "stderr"} <= c["refit"].keys()
        assert set(c["refit"]["params"]) == set(c["paper"]["params"])
        assert all(k.count(".") == 1 for k in c["paper"]["params"])
        assert set(c["refit"]["stderr"]) == set(c["refit"]["free"])
    assert "max(x_data) - min(x_data)" in s["nrmse_definition"]


def test_every_refit_is_at_least_as_good_as_the_paper(rep):
    for c in rep.cases:
        assert c["refit"]["sse"] <= c["paper"]["sse"], c["id"]
        assert c["refit"]["improvement"] == pytest.approx(1 - c["refit"]["sse"] / c["paper"]["sse"])
    g = rep.global_fit
    assert g["sse"] <= g["our_staged_sse"] and g["sse"] <= g["paper_staged_sse"]


def test_staged_fits_take_the_longer_rod_from_phase_1(rep):
    for case, stage1 in (("two-rod-fractional", "phase1-fractional"), ("two-rod-classical", "phase1-classical")):
        c = rep.case(case)
        for name, v in rep.fits[stage1].params.items():
            assert c["refit"]["params"][name] == v
        assert c["refit"]["params"]["short.engage_time"] == 0.046 and c["refit"]["params"]["long.eps"] == 1.0


def test_comparison_nests_laws_and_protocols(rep):
    rows = {(r["model"], r["rods"], r["fit"]): r for r in rep.comparison}
    for rods in (1, 2):
        kv, zener, frac = (rows[(m, rods, "global")]["sse"] for m in ("Kelvin-Voigt", "standard Zener",
                                                                      "fractional Zener"))
        # a richer law never scores worse (up to the round trip of the values through the fit coordinates)
        assert kv >= zener * (1 - 1e-9) and zener >= frac * (1 - 1e-9)
    for law in ("Kelvin-Voigt", "standard Zener", "fractional Zener"):
        assert rows[(law, 2, "global")]["sse"] <= rows[(law, 2, "staged refit")]["sse"] * (1 + 1e-9)
    assert {r["k"] for r in rep.comparison if r["fit"] == "global" and r["rods"] == 2} == {6, 8, 10}
    # the paper's conclusion: one rod cannot follow the test whatever its law; two rods can
    worst_two = max(r["sse"] for r in rep.comparison if r["rods"] == 2 and "mu <=" not in r["fit"]
                    and "mu = 0" not in r["fit"])
    best_one = min(r["sse"] for r in rep.comparison if r["rods"] == 1)
    assert best_one > 5 * worst_two
    plausible = [r for r in rep.comparison if "mu <= 1" in r["fit"]]
    assert len(plausible) == 5 and all(r["mu"] <= 1.0 for r in plausible)


@pytest.mark.parametrize("law,k_mu0", [("standard Zener", 4), ("fractional Zener", 6)])
def test_slider_rows_of_issue_11(rep, law, k_mu0):
    """The classical and the fractional stage 2 with and without sliders at mu free / <= 1 / = 0: the rows
    exist, respect their friction, and a slider row reports the permanent crush of its front rod (>= 0)."""
    rows = {(r["fit"], r["sliders"]): r for r in rep.comparison if r["rods"] == 2
            and r["model"].startswith(law) and r["fit"].startswith("staged refit")}
    for cond in ("mu <= 1", "mu = 0"):
        assert (f"staged refit, {cond}", False) in rows
    for cond in ("mu free", "mu <= 1", "mu = 0"):
        r = rows[(f"staged refit, {cond}", True)]
        assert r["permanent_crush"] >= 0.0
        assert (r["mu"] <= 1.0) if cond == "mu <= 1" else (r["mu"] == 0.0 if cond == "mu = 0" else True)
        plain = rows[("staged refit" if cond == "mu free" else f"staged refit, {cond}", False)]
        assert r["k"] == plain["k"] + 2   # the two yield forces
    assert rows[("staged refit, mu = 0", False)]["mu"] == 0.0 and rows[("staged refit, mu = 0", False)]["k"] == k_mu0
    report = report_markdown(rep)
    assert "Rods that yield" in report and "Fractional staged protocol" in report


def test_the_papers_figures_with_its_algorithm():
    f = _figures(two_rod_model(False), "paper", 1e-4)
    assert f["T1"] == pytest.approx(0.046)
    assert f["T2"] == pytest.approx(PAPER_T2, abs=0.0025)
    assert f["separation_short"] == pytest.approx(PAPER_SEPARATION, abs=0.001)
    assert f["f_long_T"] == pytest.approx(PAPER_F_T, rel=0.01)
    assert f["v_T"] == pytest.approx(PAPER_V_T, abs=0.003)
    assert f["script"] == "unfinished"   # "the impact process does not finish at t = T"


def test_about_one_percent_is_rmse_over_the_mean(rep):
    for case in ("two-rod-fractional", "two-rod-classical"):
        c = rep.case(case)
        assert 0.005 < c["paper"]["nrmse_mean"] < 0.02
        assert c["paper"]["nrmse"] > 0.04   # by the data's range it is several times larger


def test_report_puts_each_paper_value_beside_ours(rep):
    md = report_markdown(rep)
    for value in ("0.077", "0.088", "2.4646", "-0.0294", "0.999", "24.886", "0.047", "0.328", "36.696", "0.103",
                  "75.575", "0.58", "0.95", "98.373", "0.0001", "2.723", "77.941", "5e-07", "5.048"):
        assert value in md, value
    assert "max(x_data) - min(x_data)" in md


def test_parallel_workers_give_the_same_answer():
    a = reproduce(dt=3e-4, starts=2, workers=1).summary()
    b = reproduce(dt=3e-4, starts=2, workers=2).summary()
    a.pop("elapsed_s")
    b.pop("elapsed_s")
    assert a == b


def test_cli_writes_everything_and_shows_progress(rep, tmp_path, monkeypatch, capsys):
    import fraccrash.cli.reproduce as cli

    def fake(**kw):
        assert kw["scheme"] == "pt2"
        kw["progress"](Progress(1, 1, note="done"))
        return rep
    monkeypatch.setattr(cli, "reproduce", fake)
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out)]) == 0
    assert "reproduce" in capsys.readouterr().err
    names = {"summary.json", "report.md", "fig3.png", "fig4.png", "fig5.png", "fig6.png", "permanent-crush.png"}
    assert names <= {p.name for p in out.iterdir()}
    for n in names:
        if n.endswith(".png"):
            assert (out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(rep.summary()))


def test_cli_bad_scheme_exits_2_without_output(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out), "--scheme", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scheme" in err
    assert not out.exists()
