"""Sum-of-exponentials kernel compression: kernel error and history sums against independent quadrature."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import quad

from fraccrash.fractional.soe import phi_coeffs, rl_kernel, soe_history, soe_kernel


@pytest.mark.parametrize("alpha", [0.05, 0.328, 0.5, 0.95, 0.999])
@pytest.mark.parametrize("tol", [1e-6, 1e-10, 1e-13])
def test_kernel_relative_error_within_tolerance(alpha, tol):
    s = soe_kernel(alpha, 1e-4, 0.2, tol)
    # an independent, denser check grid than the one used to build it
    t = np.geomspace(1e-4, 0.2, 5000)
    rel = np.abs(s(t) - rl_kernel(alpha, t)) / rl_kernel(alpha, t)
    assert rel.max() <= tol
    assert s.size < 80


def test_size_grows_slowly_with_range():
    small = soe_kernel(0.328, 1e-4, 0.2, 1e-12).size
    large = soe_kernel(0.328, 1e-7, 0.2, 1e-12).size
    assert large <= small + 30  # logarithmic in T/delta


def test_alpha_one_is_exact():
    s = soe_kernel(1.0, 1e-3, 1.0, 1e-12)
    assert s.size == 1 and s.lam[0] == 0.0 and s.w[0] == 1.0


@pytest.mark.parametrize("z", [0.0, 1e-6, 0.05, 0.19999, 0.2, 1.0, 30.0])
def test_phi_coeffs_against_quadrature(z):
    p0, p1 = phi_coeffs(z)
    # 30-digit quadrature: double-precision quad cannot promise the 1e-14 this check needs
    with mpmath.workdps(30):
        q0 = float(mpmath.quad(lambda r: mpmath.exp(-z * (1 - r)) * (1 - r), [0, 1]))
        q1 = float(mpmath.quad(lambda r: mpmath.exp(-z * (1 - r)) * r, [0, 1]))
    assert p0 == pytest.approx(q0, rel=1e-13, abs=1e-16)
    assert p1 == pytest.approx(q1, rel=1e-13, abs=1e-16)


@pytest.mark.parametrize("alpha", [0.328, 0.95])
@pytest.mark.parametrize("tol", [1e-8, 1e-12])
def test_history_on_nonuniform_grid_matches_direct_integral(alpha, tol):
    """The SOE history of a piecewise-linear g equals the exact integral within tol * int k |g|."""
    rng = np.random.default_rng(1)
    dt = 1e-3
    steps = dt * rng.uniform(0.05, 1.5, 300)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    g = np.sin(7 * t) + 0.3 * rng.standard_normal(t.size)
    t_new = t[-1] + 1.3 * dt
    s = soe_kernel(alpha, dt, t_new + dt, tol)
    approx = soe_history(s, t, g, t_new)
    # direct sum: exact integral of kernel x linear interpolant, interval by interval (scipy, algebraic weight)
    exact = 0.0
    bound = 0.0
    for j in range(t.size - 1):
        a, b = t[j], t[j + 1]

        def lin(u, j=j, a=a, b=b):
            return g[j] + (g[j + 1] - g[j]) * (u - a) / (b - a)

        exact += quad(lambda u: lin(u) * (t_new - u) ** (alpha - 1), a, b, epsabs=1e-16, epsrel=1e-13)[0]
        bound += quad(lambda u: abs(lin(u)) * (t_new - u) ** (alpha - 1), a, b, epsabs=1e-16, epsrel=1e-10)[0]
    exact /= math.gamma(alpha)
    bound /= math.gamma(alpha)
    assert abs(approx - exact) <= tol * bound + 1e-14 * bound


def test_rejects_bad_arguments():
    with pytest.raises(ValueError):
        soe_kernel(1.5, 1e-3, 1.0)
    with pytest.raises(ValueError):
        soe_kernel(0.5, 1.0, 0.1)


@pytest.mark.parametrize("alpha", [0.999, 1 - 1e-6, 1 - 1e-8, 1 - 1e-12, 1e-3, 1e-6, 3e-10, 1e-12])
def test_alpha_near_one_or_zero_stays_small_and_accurate(alpha):
    """Fits drive alpha to its bound 1 (and Kelvin-Voigt rods then need kernels of order 1 - alpha ~ 0):
    the compression must neither blow up nor lose precision at either end."""
    s = soe_kernel(alpha, 1e-4, 0.2, 1e-12)
    assert s.size <= 60
    tt = np.geomspace(1e-4, 0.2, 500)
    approx = np.exp(-np.multiply.outer(tt, s.lam)) @ s.w
    exact = tt ** (alpha - 1.0) / math.gamma(alpha)
    assert np.max(np.abs(approx / exact - 1.0)) <= 1e-12


def test_pt2_near_alpha_one_approaches_the_classical_rod():
    import fraccrash as fc

    def run(alpha):
        m = fc.Model(rods=(fc.Rod("rod", alpha, 24.886, 0.047, 1.0, gap=0.0),))
        return fc.simulate(m, scheme="pt2", dt=1e-3, t_end=0.1)

    a, b = run(1 - 1e-9), run(1.0)
    # x depends smoothly on alpha: a change of 1e-9 moves it by O(1e-9)
    assert np.max(np.abs(a.x - np.interp(a.t, b.t, b.x))) < 1e-8


@pytest.mark.parametrize("seed", range(6))
def test_gauss_rules_of_a_measure_match_its_moments_in_any_order(seed):
    """The slow modes' Gauss rules (Lanczos, extended on demand): the m-point rule of a discrete measure
    integrates x^k exactly for k <= 2m - 1, whichever sizes were asked for before (moments from the measure
    itself, in 30 digits)."""
    from fraccrash.fractional.soe import _Lanczos

    rng = np.random.default_rng(seed)
    n = int(rng.integers(30, 200))
    x = np.sort(rng.uniform(0.0, 1.0, n))
    w = rng.uniform(0.1, 1.0, n)
    lanczos = _Lanczos(x, w, 16)
    for m in rng.permutation([4, 6, 8, 10, 12, 16]):
        nodes, weights = lanczos.gauss(int(m))
        assert nodes.size == m
        for k in range(2 * int(m)):
            exact = mpmath.fsum(mpmath.mpf(float(wi)) * mpmath.mpf(float(xi)) ** k for xi, wi in zip(x, w))
            assert abs(float(np.sum(weights * nodes**k)) - float(exact)) <= 1e-12 * float(exact)
