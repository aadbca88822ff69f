"""Randomised cross-check: seeded random alpha = 1 models over the admissible space, pt2 and gl against
the exact hybrid solution (tests/references/hybrid_ode.py, no fraccrash import).

Each model has one or two rods (the second engaged by a gap or at a time), eps, tau_x > tau_f and mu
drawn log-uniformly, and one of the three friction modes. The seeds are fixed so a failure is
reproducible; the draw is not tuned to any case the other tests contain.
"""

import numpy as np
import pytest
from references.hybrid_ode import reference_solution
from references.scripts import reference_script

import fraccrash as fc

SEEDS = range(24)
# Largest error constants over the generator's seeds 0-149, measured (dt = 5e-4, 2.5e-4 and, for gl, 1.25e-4),
# times 1.5: pt2 x / dt^2 11.68 (seed 62), end time / dt^2 27.36 (seed 85); gl x / dt 0.480 (seed 139), end
# time / dt 4.18 (seed 11). The first bounds, measured on seeds 0-11 only (6.83 and 9.27 for pt2), failed on
# seven of seeds 12-149 although pt2's order there is 1.96-2.00: the constants grow with the rods' stiffness.
PT2_X, PT2_END = 1.5 * 11.68, 1.5 * 27.36
GL_X, GL_END = 1.5 * 0.480, 1.5 * 4.18


def draw(seed):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(1, 3))
    rods = []
    for i in range(n):
        tau_x = float(10 ** rng.uniform(-0.5, 2.0))
        tau_f = float(tau_x * 10 ** rng.uniform(-3.0, -0.5))
        r = dict(eps=float(10 ** rng.uniform(-0.3, 0.7)), tau_x=tau_x, tau_f=tau_f)
        if i == 0:
            r["gap"] = 0.0
        elif rng.uniform() < 0.5:
            r["gap"] = float(rng.uniform(0.005, 0.05))
        else:
            r["engage_time"] = float(rng.uniform(0.005, 0.05))
        rods.append(r)
    mu = float(10 ** rng.uniform(-1.0, 1.0))
    mode = ("after-approach", "always", "never")[seed % 3]
    return rods, mu, mode


@pytest.mark.parametrize("seed", SEEDS)
def test_random_alpha_one_model_meets_the_exact_solution(seed):
    rods, mu, mode = draw(seed)
    t_end = 1.5
    ref = reference_solution(rods, mu, mode, t_end)
    script, t_stop = reference_script(ref.events)
    model = fc.Model(rods=tuple(fc.Rod(f"r{i}", 1.0, r["tau_x"], r["tau_f"], r["eps"], gap=r.get("gap"),
                                       engage_time=r.get("engage_time")) for i, r in enumerate(rods)),
                     friction=fc.Friction(mu=mu, active=mode))
    errs = {}
    for scheme, steps in (("pt2", (5e-4, 2.5e-4)), ("gl", (5e-4, 2.5e-4, 1.25e-4))):
        e = []
        for dt in steps:
            r = fc.simulate(model, scheme=scheme, dt=dt, t_end=t_end)
            assert r.script.value == script, (seed, rods, mu, mode, scheme, dt, r.events, ref.events)
            end = t_stop if t_stop is not None else t_end
            k = r.t <= end - 2 * dt
            e.append(np.abs(r.x[k] - ref.x_at(r.t[k])).max())
            if t_stop is not None:
                bound = PT2_END * dt**2 if scheme == "pt2" else GL_END * dt
                assert abs(r.events[-1].t - t_stop) < bound, (seed, scheme, dt)
            assert all(np.all(f >= 0.0) for f in r.forces.values())
        errs[scheme] = e
    p_pt2 = np.log2(errs["pt2"][0] / errs["pt2"][1])
    assert 1.6 < p_pt2 < 2.5, (seed, errs)
    assert max(e / h**2 for e, h in zip(errs["pt2"], (5e-4, 2.5e-4))) < PT2_X, (seed, errs)
    # gl: first order means err <= C dt; its local order between two steps is not a clean 1 (the error
    # constant moves with where the approach end falls in a step: 0.14 ... 0.25 dt for seed 8)
    assert max(e / h for e, h in zip(errs["gl"], (5e-4, 2.5e-4, 1.25e-4))) < GL_X, (seed, errs)
    # ... so it falls over a fourfold step, not always over a twofold one (seeds 34 and 112: +22 % and +95 % from
    # 5e-4 to 2.5e-4); over seeds 0-149 err(1.25e-4) / err(5e-4) <= 0.505
    assert errs["gl"][2] < 0.6 * errs["gl"][0], (seed, errs)
