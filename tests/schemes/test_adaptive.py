"""Error-controlled stepping of ``pt2`` (``simulate(model, rtol=..., atol=...)``).

The reference is ``pt2`` itself at fixed steps, Richardson-extrapolated (its order 2 is verified against
independent references in the convergence tests): dt = 1e-5 and 5e-6 for the tolerance test, whose own error
(against the extrapolation of 2e-5 and 1e-5) is measured in the test. The measured achieved/requested ratios
are in docs/numerics.md.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc
from fraccrash.errors import InputError
from fraccrash.modelfile import load_model

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_harsh_randomized import harsh_model  # noqa: E402
from test_randomized import N_MODELS, random_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TOLS_ALL = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)


def _x_at(r, tq):
    t, i = np.unique(r.t, return_index=True)   # an event node repeats a time
    return CubicHermiteSpline(t, r.x[i], r.v[i])(tq)


def _cases():
    out = [(p.stem, load_model(p), None) for p in sorted((ROOT / "examples").glob("paper-two-rod-*al.toml"))]
    out.append(("paper-one-rod", load_model(ROOT / "examples" / "paper-one-rod.toml"), None))
    # the whole randomized set, and seed 394 of its generator (one fractional Kelvin-Voigt rod), where the
    # estimate of x's error alone reached 7.1 times the tolerance at 1e-9 (see RATIO_SEEN)
    out += [(f"random-{s}", random_model(s), 1.0) for s in (*range(N_MODELS), 394)]
    return out


RATIO_SEEN = 3.0
"""Achieved / requested at rtol = 1e-9 is at most this. Measured: at most 2.53 over the generator's seeds 0-449
with the velocity's share of the error in the criterion; with x's own estimate alone the ratio grew with
log(1/tol) (about +1.4 per decade) and reached 4.1 on this set (seed 26), 5.9 and 7.1 on seeds 249 and 394."""


@pytest.mark.parametrize("name, model, t_end", _cases(), ids=[c[0] for c in _cases()])
def test_error_proportional_to_tolerance(name, model, t_end):
    """Issue 14, item 1: the achieved max error in x within 5 times the tolerance for rtol = 1e-4 ... 1e-9, and
    falling with it; the reference is Richardson's extrapolation of fixed steps 1e-5 and 5e-6 (its own error
    measured against 2e-5 and 1e-5 is ``ref_err``; where the run is as accurate as that, it is not asked to
    fall further)."""
    coarse, fine, finer = (fc.simulate(model, dt=d, t_end=t_end) for d in (2e-5, 1e-5, 5e-6))
    t_ref = min(coarse.t[-1], fine.t[-1], finer.t[-1])
    tq0 = finer.t[finer.t <= t_ref]
    ref_err = float(np.max(np.abs((4.0 * _x_at(fine, tq0) - _x_at(coarse, tq0)) / 3.0
                                  - (4.0 * _x_at(finer, tq0) - _x_at(fine, tq0)) / 3.0)))
    errors = []
    for tol in TOLS_ALL:
        r = fc.simulate(model, dt=1e-3, t_end=t_end, rtol=tol, atol=tol)
        assert r.invariants.ok, r.message
        assert r.script == finer.script
        # a rejected step is an error estimate's surprise: a few, not a storm (the steps it would take to the
        # floor, or 1e-7 steps for a 1e-5 stretch, have been seen, see _pt2_kernel._v_error)
        assert r.stepping.rejected <= 0.05 * r.stepping.accepted + 20, (tol, r.stepping)
        tq = r.t[r.t <= t_ref]
        ref = (4.0 * _x_at(finer, tq) - _x_at(fine, tq)) / 3.0
        errors.append(float(np.max(np.abs(r.x[: tq.size] - ref))))
    ratios = np.array(errors) / np.array(TOLS_ALL)
    # never more than 5 times the tolerance asked for, and not growing as the tolerance falls ...
    assert np.all(ratios <= 5.0), ratios
    assert ratios[-1] <= RATIO_SEEN, ratios
    # ... and falling with it from rtol = 1e-6 on: never increasing, and at least 5 times smaller from 1e-7 to
    # 1e-9. At 1e-4 and 1e-5 dt (1e-3), not the tolerance, sets most steps, and a few steps placed otherwise can
    # move the error either way (+44 % from 1e-4 to 1e-5 on random-2)
    floor = 3.0 * ref_err
    assert all(b <= a * 1.05 or b <= floor for a, b in zip(errors[2:], errors[3:])), (errors, ref_err)
    assert errors[-1] <= errors[-3] / 5.0 or errors[-1] <= floor, (errors, ref_err)


@pytest.mark.parametrize("seed", [15, 171])
def test_velocity_error_estimate_does_not_storm(seed):
    """Two models of the randomized generator (outside the set above) on which early forms of the velocity's
    error estimate failed: seed 15 (a rod whose relaxation no step resolves; differences over unequal steps
    read its step-dependent force error as a'' ~ 1e5: 199,255 steps, 48,528 rejected at 1e-9) and seed 171 (an
    alpha = 0.97 Kelvin-Voigt rod; a ringing estimate kept for good pinned the steps at the floor and the run
    never ended). Measured now: 42,504 and 35,128 steps, 12 and 64 rejected."""
    model = random_model(seed)
    r = fc.simulate(model, dt=1e-3, t_end=1.0, rtol=1e-9, atol=1e-9)
    assert r.invariants.ok, r.message
    assert r.stepping.accepted < 60_000 and r.stepping.rejected <= 0.01 * r.stepping.accepted, r.stepping


def test_slider_slipping_through_an_unresolved_layer_keeps_the_tolerance():
    """Seed 56 of the harsher generator, its rods 0 and 2: a slider slips (rod 0, a near-alpha = 1 Zener rod)
    through the contact layer of a rod whose relaxation no step resolves (rod 2, alpha = 0.41, t_r ~ 2e-12).
    That layer's L-stable steps (m constant, first order) are for steps <= BE_MAX dt; the slipping slider held
    every step that short, so they lasted the whole layer and x drifted: 23 and 90 times the tolerance at
    rtol = 1e-8 and 1e-9. Now the L-stable steps end when the layer's graded step passes BE_MAX_ADAPTIVE dt:
    measured 0.00-0.01 times the tolerance at 1e-7 ... 1e-9 (ended at BE_MAX dt, as with fixed steps: 0.05,
    0.24, 0.81, rising, as that first-order start does not shrink with the tolerance)."""
    m = harsh_model(56)
    model = dataclasses.replace(m, rods=(m.rods[0], m.rods[2]))
    dt = model.simulation.dt
    coarse, fine = (fc.simulate(model, dt=dt / k, t_end=0.2) for k in (256, 512))
    for tol in (1e-7, 1e-8, 1e-9):
        r = fc.simulate(model, t_end=0.2, rtol=tol, atol=tol)
        assert r.invariants.ok and r.script == fine.script, r.message
        tq = r.t[r.t <= min(coarse.t[-1], fine.t[-1])]
        err = np.max(np.abs(r.x[: tq.size] - (4.0 * _x_at(fine, tq) - _x_at(coarse, tq)) / 3.0))
        assert err <= 0.5 * tol, (tol, err / tol)


def test_stepping_record_and_rejections():
    model = load_model(ROOT / "examples" / "paper-two-rod-fractional.toml")
    fixed = fc.simulate(model)
    st = fixed.stepping
    assert st.rtol is None and st.rejected == 0 and np.isnan(st.error_estimate)
    assert st.accepted == fixed.t.size - 1 and st.max_step == pytest.approx(model.simulation.dt, rel=1e-9)
    r = fc.simulate(model, dt=1e-3, rtol=1e-7)
    st = r.stepping
    assert (st.rtol, st.atol) == (1e-7, 1e-7)        # atol defaults to rtol
    assert st.accepted == r.t.size - 1 and st.rejected > 0
    assert 0.0 < st.min_step <= st.max_step <= 1e-3 * (1 + 1e-12)
    assert 0.0 < st.error_estimate < 1e-7
    # the events are grid nodes, at the fixed-step run's times to the tolerance
    assert [e.kind for e in r.events] == [e.kind for e in fixed.events]
    for e, ef in zip(r.events, fixed.events):
        assert e.t in set(r.t.tolist())
        assert abs(e.t - ef.t) < 2e-6


def test_fixed_steps_unchanged_by_tolerance_code():
    # the same call without a tolerance takes the nominal grid: every step dt except event / grading nodes
    model = load_model(ROOT / "examples" / "paper-two-rod-classical.toml")
    r = fc.simulate(model)
    assert r.stepping.accepted >= round(model.simulation.t_end / model.simulation.dt)
    assert np.all(np.isclose(np.diff(r.t), model.simulation.dt) | (np.diff(r.t) < model.simulation.dt))


@pytest.mark.parametrize("kwargs, field", [({"rtol": 0.0}, "rtol"), ({"rtol": -1e-6}, "rtol"),
                                            ({"atol": float("nan")}, "atol"), ({"rtol": 0.5}, "rtol"),
                                            ({"rtol": "1e-6"}, "rtol"), ({"rtol": 1e-6, "atol": 1e-20}, "atol")])
def test_bad_tolerances(kwargs, field):
    model = load_model(ROOT / "examples" / "paper-one-rod.toml")
    with pytest.raises(InputError) as info:
        fc.simulate(model, **kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("scheme", ["gl", "paper"])
def test_fixed_step_schemes_refuse_a_tolerance(scheme):
    model = load_model(ROOT / "examples" / "paper-one-rod.toml")
    with pytest.raises(InputError) as info:
        fc.simulate(model, scheme=scheme, rtol=1e-6)
    assert info.value.field == "rtol" and scheme in str(info.value)


# -- model files and the command line --------------------------------------------------------------------
def _doc(**sim):
    return {"simulation": {"t_end": 0.151, "dt": 1e-3, **sim},
            "rods": [{"name": "r", "alpha": 0.5, "tau_x": 2.0, "tau_f": 0.1, "eps": 1.0, "gap": 0.0}]}


def test_model_file_tolerances_round_trip_and_drive_simulate():
    from fraccrash.modelfile import dump_model, model_from_dict

    model = model_from_dict(_doc(rtol=1e-7))
    assert (model.simulation.rtol, model.simulation.atol) == (1e-7, 1e-7)
    again = model_from_dict(__import__("tomllib").loads(dump_model(model)))
    assert again.simulation == model.simulation
    r = fc.simulate(model)
    assert r.stepping.rtol == 1e-7 and r.stepping.rejected >= 0
    assert np.array_equal(r.x, fc.simulate(model_from_dict(_doc()), rtol=1e-7).x)
    assert fc.simulate(model_from_dict(_doc())).stepping.rtol is None


@pytest.mark.parametrize("sim, field", [({"rtol": 0.0}, "simulation.rtol"), ({"atol": "x"}, "simulation.atol"),
                                        ({"rtol": 1e-6, "scheme": "gl"}, "simulation.rtol"),
                                        ({"rtol": True}, "simulation.rtol")])
def test_model_file_bad_tolerances(sim, field):
    from fraccrash.modelfile import model_from_dict

    with pytest.raises(InputError) as info:
        model_from_dict(_doc(**sim))
    assert info.value.field == field


def test_cli_tolerances(tmp_path, capsys):
    import json

    from fraccrash.cli import main

    model = ROOT / "examples" / "paper-two-rod-fractional.toml"
    assert main(["simulate", str(model), "--out", str(tmp_path / "ok"), "--rtol", "1e-6", "--dt", "1e-3"]) == 0
    stepping = json.loads((tmp_path / "ok" / "summary.json").read_text())["stepping"]
    assert stepping["rtol"] == 1e-6 and stepping["atol"] == 1e-6 and stepping["max_step"] <= 1e-3 * (1 + 1e-12)
    capsys.readouterr()
    for argv, needle in ((["--rtol", "0"], "--rtol: must be in"), (["--atol", "1"], "--atol: must be in"),
                         (["--rtol", "1e-6", "--scheme", "paper"], "--rtol: scheme 'paper' has fixed steps")):
        assert main(["simulate", str(model), "--out", str(tmp_path / "bad"), *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert needle in err and "Traceback" not in err
        assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("command", [
    ["simulate", "MODEL"],
    ["atlas", "MODEL", "--vary", "friction.mu=0:1:3"],
    ["fit", "--model", "MODEL", "--data", "paper:table2", "--free", "friction.mu", "--starts", "1"],
])
def test_a_model_files_tolerance_with_a_fixed_step_scheme_is_refused_before_any_work(tmp_path, capsys, command):
    """A model file asking for error-controlled steps, run with ``--scheme gl``: every command that simulates
    refuses it up front, naming the file's field (not a flag the user did not give); the atlas used to
    compute every point as inadmissible instead."""
    from fraccrash.cli import main

    text = (ROOT / "examples" / "paper-two-rod-fractional.toml").read_text()
    model = tmp_path / "model.toml"
    model.write_text(text.replace("dt = 1e-4", "dt = 1e-4\nrtol = 1e-6", 1))
    assert "rtol = 1e-6" in model.read_text()
    argv = [str(model) if a == "MODEL" else a for a in command] + ["--scheme", "gl", "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fraccrash: error: simulation.rtol: scheme 'gl' has fixed steps")
    assert not (tmp_path / "out").exists()


def test_atlas_and_fit_take_tolerances_and_never_mix_them_with_fixed_steps(tmp_path, capsys):
    """--rtol on the atlas and the fit: the atlas's scripts agree with fixed steps on a small grid, its manifest
    records the tolerances, and a resume with other (or no) tolerances is refused, as is a fixed-step scheme;
    the fit writes its tolerances into fitted.toml, so simulating that file gives the fitted curve."""
    import csv
    import json

    from fraccrash.cli import main

    model = str(ROOT / "examples" / "paper-two-rod-fractional.toml")
    atlas = ["atlas", model, "--vary", "friction.mu=0:5:6", "--no-progress"]
    assert main([*atlas, "--rtol", "1e-8", "--out", str(tmp_path / "a")]) == 0
    assert main([*atlas, "--out", str(tmp_path / "fixed")]) == 0
    manifest = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert (manifest["rtol"], manifest["atol"]) == (1e-8, 1e-8)
    assert "rtol" not in json.loads((tmp_path / "fixed" / "manifest.json").read_text())

    def scripts(d):
        with open(tmp_path / d / "atlas.csv", newline="") as fh:
            return [(r["friction.mu"], r["script"]) for r in csv.DictReader(fh)]

    assert scripts("a") == scripts("fixed")
    capsys.readouterr()
    before = (tmp_path / "a" / "atlas.csv").read_bytes()
    for extra in ([], ["--rtol", "1e-9"], ["--rtol", "1e-8", "--scheme", "gl"]):
        assert main([*atlas, *extra, "--out", str(tmp_path / "a")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and ("rtol, atol differ" in err[0] or "--rtol: scheme 'gl'" in err[0]), err
    assert (tmp_path / "a" / "atlas.csv").read_bytes() == before
    fit = ["fit", "--model", model, "--data", "paper:table2", "--free", "friction.mu", "--starts", "1"]
    assert main([*fit, "--rtol", "1e-8", "--out", str(tmp_path / "f")]) == 0
    fitted = load_model(tmp_path / "f" / "fitted.toml")
    assert (fitted.simulation.rtol, fitted.simulation.atol) == (1e-8, 1e-8)
    assert main([*fit, "--rtol", "1e-8", "--scheme", "gl", "--out", str(tmp_path / "g")]) == 2
    assert not (tmp_path / "g").exists()


@pytest.mark.parametrize("seed", range(48))
def test_randomized_models_same_events_as_fixed_steps(seed):
    # the adaptive path (rtol = 1e-8) against fixed steps dt/4 on the whole randomized set: the same impact
    # script and events, the event times within 2e-5 (both second order; at dt / 4 = 2.5e-4 the fixed run's
    # own event-time error reaches 1.1e-5 on the fastest sampled rods, see test_randomized; the adaptive
    # run is within 7.7e-7 of dt / 16), the invariants hold
    model = random_model(seed)
    fixed = fc.simulate(model, dt=2.5e-4)
    r = fc.simulate(model, rtol=1e-8, atol=1e-8)
    assert r.invariants.ok, r.message
    assert r.script == fixed.script
    assert [(e.kind, e.rod) for e in r.events] == [(e.kind, e.rod) for e in fixed.events]
    assert max((abs(e.t - ef.t) for e, ef in zip(r.events, fixed.events)), default=0.0) < 2e-5


def test_compare_takes_tolerances_and_refuses_them_for_a_fixed_step_scheme(tmp_path, capsys):
    """compare --rtol: the pt2 runs are error-controlled (their labels and compare.json say so, with the
    stepping record), the fixed dt run and the adaptive one agree to the tolerance's order; a fixed-step scheme
    in --schemes, or a model file's tolerance with one, is refused before anything is written."""
    import json

    from fraccrash.cli import main

    model = ROOT / "examples" / "paper-two-rod-fractional.toml"
    assert main(["compare", str(model), "--schemes", "pt2", "--dt", "1e-5,1e-3", "--rtol", "1e-7",
                 "--out", str(tmp_path / "ok")]) == 0
    runs = json.loads((tmp_path / "ok" / "compare.json").read_text())["runs"]
    assert [r["label"] for r in runs] == ["pt2 dt=1e-05 rtol=1e-07", "pt2 dt=0.001 rtol=1e-07"]
    assert all(r["stepping"]["rtol"] == 1e-7 for r in runs)
    assert runs[1]["stepping"]["max_step"] <= 1e-3 * (1 + 1e-12) and runs[1]["stepping"]["accepted"] < 1e4
    assert runs[1]["max_abs_dx_vs_first"] < 5e-7
    capsys.readouterr()
    text = model.read_text().replace("dt = 1e-4", "dt = 1e-4\nrtol = 1e-6", 1)
    (tmp_path / "tol.toml").write_text(text)
    for argv, needle in (([str(model), "--rtol", "1e-6"], "--rtol: scheme 'paper' has fixed steps"),
                         ([str(model), "--schemes", "pt2,gl", "--atol", "1e-6"], "--atol: scheme 'gl' has fixed"),
                         ([str(tmp_path / "tol.toml"), "--schemes", "pt2,gl"], "simulation.rtol: scheme 'gl'"),
                         ([str(model), "--schemes", "pt2", "--rtol", "nan"], "--rtol: must be a finite")):
        assert main(["compare", *argv, "--out", str(tmp_path / "bad")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err
        assert not (tmp_path / "bad").exists()


def test_compare_models_takes_tolerances():
    """compare_models(rtol=...) fits with error-controlled steps: every fitted model carries the tolerance, and
    a bad one is refused (by its argument name) before any fit."""
    from fraccrash.pulse import metrics_of, process, pulse_from_result
    from fraccrash.pulse.comparison import compare_models
    from fraccrash.pulse.fitdata import fit_units

    model = fc.load_model(ROOT / "examples" / "paper-two-rod-fractional-si.toml")
    p = process(pulse_from_result(fc.simulate(model, t_end=0.25)), cfc=None)
    units = fit_units(p, None, model.units.mass)
    with pytest.raises(InputError) as info:
        compare_models(p, metrics_of(p), units, rtol=0.0)
    assert info.value.field == "rtol"
    comp = compare_models(p, metrics_of(p), units, starts=1, spacing_s=4e-3, dt_s=1e-3, rtol=1e-6)
    for f in comp.fits:
        assert (f.result.model.simulation.rtol, f.result.model.simulation.atol) == (1e-6, 1e-6)
    assert fc.simulate(comp.best.result.model).stepping.rtol == 1e-6


def test_compare_models_cli_refuses_a_bad_tolerance_before_reading(tmp_path, capsys):
    from fraccrash.cli import main

    assert main(["compare-models", "--data", str(tmp_path / "missing.csv"), "--atol", "1",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fraccrash: error: --atol: must be in")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("seed", range(6))
def test_expected_steps_bounds_what_a_run_takes(seed):
    """model.expected_steps (the memory check's and pt2's node reserve's estimate) is an upper bound of the
    steps (accepted and rejected) of error-controlled runs: random models, tolerances 1e-4 ... 1e-10."""
    from fraccrash.model import expected_steps

    rng = np.random.default_rng(700 + seed)
    model = random_model(seed + 40)
    for tol in (1e-4, 1e-7, 1e-10):
        dt = float(rng.choice([1e-2, 1e-3]))
        r = fc.simulate(model, dt=dt, rtol=tol)
        st = r.stepping
        assert st.accepted + st.rejected <= expected_steps(dt, model.simulation.t_end, tol, tol)


@pytest.mark.parametrize("command", [
    ["simulate", "MODEL"],
    ["compare", "MODEL", "--schemes", "pt2"],
    ["atlas", "MODEL", "--vary", "friction.mu=0:1:2"],
    ["fit", "--model", "MODEL", "--data", "paper:table2", "--free", "friction.mu"],
])
def test_an_error_controlled_run_too_large_for_memory_is_refused(tmp_path, capsys, command):
    """t_end = 50 at dt = 1 is 50 fixed steps, but with rtol = 1e-13 up to 8 t_end / sqrt(tol) ~ 1.3e9: the
    estimate names the tolerance (the flag, or the model file's field) and nothing is written."""
    from fraccrash.cli import main

    text = (ROOT / "examples" / "paper-two-rod-fractional.toml").read_text()
    model = tmp_path / "long.toml"
    model.write_text(text.replace("t_end = 0.151", "t_end = 50.0").replace("dt = 1e-4", "dt = 1.0"))
    argv = [str(model) if a == "MODEL" else a for a in command]
    for extra, field in ((["--rtol", "1e-13"], "--rtol"), (["--atol", "1e-13"], "--atol")):
        assert main([*argv, *extra, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"fraccrash: error: {field}: a run to t_end = 50 with "
                                                   "tolerance 1e-13 takes up to about 1.26e+09 steps"), err
        assert "of memory" in err[0] and not (tmp_path / "o").exists()
    model.write_text(model.read_text().replace("dt = 1.0", "dt = 1.0\nrtol = 1e-13", 1))
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "simulation.rtol: a run to t_end = 50" in err[0] and not (tmp_path / "o").exists()


def test_ladder_rows_kept_between_runs_change_no_bit():
    # error-controlled runs keep their SOE array (the modes' updates over each ladder step) for the next run
    # with the same dt and kernels: a run must give the same bits whichever runs filled it before
    from fraccrash.schemes import pt2

    model = load_model(ROOT / "examples" / "paper-two-rod-fractional.toml")
    other = model.with_values({"friction.mu": 0.5, "short.engage_time": 0.03})
    pt2._LADDER.__dict__.clear()
    first = fc.simulate(model, dt=1e-3, rtol=1e-6)
    fc.simulate(other, dt=1e-3, rtol=1e-7)      # other steps: more ladder rows filled
    fc.simulate(model, dt=2e-3, rtol=1e-6)      # another dt: another array
    again = fc.simulate(model, dt=1e-3, rtol=1e-6)
    assert len(pt2._LADDER.arrays) == 2
    for name in ("t", "x", "v", "a"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name
    assert np.array_equal(first.forces["short"], again.forces["short"])


_DIRECT_CASES = ([("paper", load_model(ROOT / "examples" / "paper-two-rod-fractional.toml"), (1e-5,))]
                 + [(f"random-{s}", random_model(s), (1e-5, 1e-7)) for s in (1, 3, 7, 10)]
                 + [(f"harsh-{s}", harsh_model(s), (1e-5, 1e-7)) for s in (1, 3, 4)])


@pytest.mark.parametrize("name, model, tols", _DIRECT_CASES, ids=[c[0] for c in _DIRECT_CASES])
def test_error_controlled_fast_memory_matches_direct_sums(name, model, tols):
    """The error-controlled path's fast memory (the step ladder's cached updates, the modes a uniform step
    leaves out until they are read, EXP_ZERO) against memory="direct", exact product-trapezoidal sums that use
    none of it (O(N^2): the paper's model at 1e-5 only): the same grid and x to the SOE's tolerance (measured
    at rtol 1e-5 and 1e-8: t within 4.1e-11, x within 1.8e-11 on these models, at most 9e-14 where no
    slider's yield end moves)."""
    from fraccrash.schemes.pt2 import PT2Scheme

    for tol in tols:
        fast = fc.simulate(model, rtol=tol, atol=tol)
        exact = fc.simulate(model, scheme=PT2Scheme(memory="direct"), rtol=tol, atol=tol)
        assert fast.t.shape == exact.t.shape, (tol, fast.t.size, exact.t.size)
        assert np.max(np.abs(fast.t - exact.t)) < 2e-10, tol
        assert np.max(np.abs(fast.x - exact.x)) < 2e-10, tol
        assert [(e.kind, e.rod) for e in fast.events] == [(e.kind, e.rod) for e in exact.events]


def test_a_step_cut_just_after_its_node_does_not_shrink_the_next_to_zero():
    """Seed 107 of the harsher generator (five rods: fractional Kelvin-Voigt rods with alpha 0.04-0.05, one with
    a slider). At rtol = 1e-7 an event of it was located 1.5e-19 after a node, the next steps were proposed
    from that length (five times it, five times again, ...) and fell below the time's rounding: a step of length
    0, and the kernel raised ZeroDivisionError. The proposal now grows from at least GRADE_FLOOR dt."""
    r = fc.simulate(harsh_model(107), rtol=1e-7)
    assert r.status in (fc.Status.SEPARATION, fc.Status.CAPTURE, fc.Status.T_END)
    steps = np.diff(r.t)
    assert np.all(steps >= 0.0) and r.t[-1] > 0.3


def test_an_event_just_after_a_node_happens_at_the_node():
    """The same run then took a step of 2.8e-17 between a slider's yield and a separation: over it the rod's
    force (terms ~ 1 / tau) was rounding, the slider slipped by 3e3 and the run went on through 17 spurious
    separations and re-contacts to an impact end at t = 0.818 instead of 0.317. An event located within
    EVENT_AT_NODE dt of its node is now applied at the node (since the slider counts in the error control this
    run no longer meets such an event; tests/schemes/test_codes.py builds one). The end of the impact against
    fixed steps of dt / 16 (0.3170630), whose own error is below 1e-6 there. (Coarser tolerances locate the
    slider's yield end less well: 1.3e-5 early at rtol = 1e-6, 2.4e-4 early at 1e-5.)"""
    model = harsh_model(107)
    ref = fc.simulate(model, dt=1.25e-4)
    for rtol in (1e-7, 1e-8):
        r = fc.simulate(model, rtol=rtol)
        assert r.script is ref.script
        assert abs(r.events[-1].t - ref.events[-1].t) < 2e-5, rtol
        ev = r.events
        assert not [(a, b) for a, b in zip(ev, ev[1:]) if a.rod == b.rod and a.t == b.t
                    and {a.kind, b.kind} == {fc.EventKind.SEPARATION, fc.EventKind.RECONTACT}], rtol


def test_the_error_control_sees_a_slipping_slider():
    """While a slider slips, x is smooth (the rod's force is pinned at its yield force), so a control of x alone
    never shortened a step for the slip: on seed 107 of the harsher generator at rtol = 1e-7 the yield end came
    1.4e-4 late and x was 5.4e-6 off. The plastic set's local error now counts too. Against fixed steps of
    dt / 64."""
    model = harsh_model(107)
    ref = fc.simulate(model, dt=model.simulation.dt / 64)
    r = fc.simulate(model, rtol=1e-7)
    end_ref = [e.t for e in ref.events if e.kind is fc.EventKind.YIELD_END]
    end = [e.t for e in r.events if e.kind is fc.EventKind.YIELD_END]
    # measured 1.3e-10 and 1.4e-8 (x); without the plastic set's term (the velocity's share alone) 1.1e-7 and 4.1e-7
    assert len(end) == len(end_ref) == 1 and abs(end[0] - end_ref[0]) < 2e-9
    tq = np.linspace(0.0, min(r.t[-1], ref.t[-1]), 3000)
    t1, i1 = np.unique(r.t, return_index=True)
    t2, i2 = np.unique(ref.t, return_index=True)
    x_run = CubicHermiteSpline(t1, r.x[i1], r.v[i1])(tq)
    err = np.max(np.abs(x_run - CubicHermiteSpline(t2, ref.x[i2], ref.v[i2])(tq)))
    assert err <= 5e-8   # measured 1.4e-8 (the reference's own error is near 1e-8: rtol 1e-8 gives 1.2e-8)
