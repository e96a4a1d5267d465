"""The belt (axially moving string of fixed length) reference solvers: matrices, exact cases,
agreement of the two independent solvers, self-convergence, refusals.

The longer demonstrations (ε = 0.04 … 0.005 to t = 1/ε) are in benchmarks/belt_solver.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from perturb.errors import SpecError
from perturb.numerics import ConvergenceError
from perturb.numerics.belt import belt_dalembert, gyroscopic_matrix, paper_belt, solve_belt

X = np.linspace(0.0, 1.0, 17)


def test_gyroscopic_matrix_against_quadrature() -> None:
    """G_jk = 2∫ sin(jπx) (sin kπx)' dx in closed form equals Gauss-Legendre quadrature; skew."""
    n = 9
    g = gyroscopic_matrix(n)
    z, w = np.polynomial.legendre.leggauss(80)
    xq, wq = (z + 1) / 2, w / 2
    k = np.arange(1, n + 1)
    s = np.sin(np.pi * np.outer(xq, k))
    ds = np.pi * k * np.cos(np.pi * np.outer(xq, k))
    quad = 2 * (s * wq[:, None]).T @ ds
    assert np.max(np.abs(g - quad)) < 1e-12
    assert np.max(np.abs(g + g.T)) == 0.0 and g[0, 1] == pytest.approx(-8 / 3)


def test_resting_belt_is_a_standing_wave() -> None:
    """V ≡ 0: u = Σ (a_k cos kπt + b_k/(kπ) sin kπt) sin kπx, from both solvers."""
    zero = lambda t: 0.0 * np.asarray(t, dtype=float)
    t = np.linspace(0.0, 3.0, 61)
    T, Xg = np.meshgrid(t, X, indexing="ij")
    exact = np.sin(np.pi * Xg) * np.cos(np.pi * T) + 0.5 / (2 * np.pi) * np.sin(
        2 * np.pi * Xg
    ) * np.sin(2 * np.pi * T)
    ex = belt_dalembert(zero, [1.0], [0.0, 0.5], t, X)
    gal = solve_belt(zero, zero, [1.0], [0.0, 0.5], t, X, modes=4)
    assert np.max(np.abs(ex.u - exact)) < 1e-13
    assert np.max(np.abs(gal.u - exact)) < 1e-9 and gal.change < 1e-9


def test_exact_solution_meets_data_and_end_conditions() -> None:
    """Fast belt V = 0.3 + 0.2 sin 5t: u(x, 0) is the data, u = 0 at both ends at all times, and
    ∂u/∂t(x, 0) (central difference) is the velocity data."""
    V = lambda t: 0.3 + 0.2 * np.sin(5 * np.asarray(t, dtype=float))
    a, b = [0.8, 0.0, -0.3], [0.2, 0.4]
    t = np.array([0.0, 1e-4, 1.7, 4.2, 9.9])
    sol = belt_dalembert(V, a, b, t, X)
    f = sum(ak * np.sin(k * np.pi * X) for k, ak in enumerate(a, 1))
    g = sum(bk * np.sin(k * np.pi * X) for k, bk in enumerate(b, 1))
    assert np.max(np.abs(sol.u[0] - f)) < 1e-13
    assert np.max(np.abs(sol.u[:, [0, -1]])) < 1e-13
    ut0 = belt_dalembert(V, a, b, [0.0, 1e-5, 2e-5], X).u
    assert np.max(np.abs((-3 * ut0[0] + 4 * ut0[1] - ut0[2]) / 2e-5 - g)) < 1e-5
    assert sol.change < 1e-12


def test_two_independent_solvers_agree_on_a_fast_belt() -> None:
    """V = 0.3 + 0.2 sin 5t (strong, not small): the Galerkin method of lines converges to the exact
    characteristic solution, and its reported change bounds its actual error."""
    V = lambda t: 0.3 + 0.2 * np.sin(5 * np.asarray(t, dtype=float))
    dV = lambda t: 1.0 * np.cos(5 * np.asarray(t, dtype=float))
    t = np.linspace(0.0, 1.5, 31)
    ex = belt_dalembert(V, [1.0], [0.0, 0.3], t, X)
    gal = solve_belt(V, dV, [1.0], [0.0, 0.3], t, X, tol=1e-3, modes=16)
    err = float(np.max(np.abs(gal.u - ex.u))) / float(np.max(np.abs(ex.u)))
    assert gal.change <= 1e-3 and err <= gal.change
    assert gal.history[0][0] == 32 and gal.q.shape == (t.size, gal.modes)


def test_self_convergence_on_the_resonant_belt() -> None:
    """Suweken-van Horssen speed V = ε(V0 + α sin Ωt), ε = 0.04, Ω = 2π (the k, k±1 resonance):
    doubling N changes u by less than tol; the result agrees with the exact solver to within the
    reported change, and the first-mode coefficient q_1 matches the exact solution's projection."""
    V, dV = paper_belt(0.04, v0=1.0, alpha=1.0, omega=2 * np.pi)
    t = np.linspace(0.0, 2.0, 41)
    gal = solve_belt(V, dV, [1.0], [0.0], t, X, tol=2e-4, modes=8)
    ex = belt_dalembert(V, [1.0], [0.0], t, X)
    err = float(np.max(np.abs(gal.u - ex.u))) / float(np.max(np.abs(ex.u)))
    assert gal.change <= 2e-4 and err <= gal.change
    changes = [c for _, c in gal.history]
    assert changes[1] < changes[0] / 3  # N^-2 (u is C^1 only)
    xq = np.linspace(0, 1, 2001)
    exq = belt_dalembert(V, [1.0], [0.0], t, xq).u
    q1 = 2 * np.trapezoid(exq * np.sin(np.pi * xq), xq, axis=1)
    assert np.max(np.abs(gal.q[:, 0] - q1)) < 1e-5


def test_refusals() -> None:
    V, dV = paper_belt(0.5, v0=1.0, alpha=1.5, omega=2 * np.pi)  # |V| reaches 1.25
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(SpecError, match="critical speed"):
        solve_belt(V, dV, [1.0], [0.0], t, X)
    with pytest.raises(SpecError, match="critical speed"):
        belt_dalembert(V, [1.0], [0.0], t, X)
    V, dV = paper_belt(0.04, v0=1.0, alpha=1.0, omega=2 * np.pi)
    with pytest.raises(SpecError, match="derivative of V"):
        solve_belt(V, lambda t: 0 * t, [1.0], [0.0], t, X)
    with pytest.raises(SpecError, match="finite sine"):
        solve_belt(V, dV, [np.nan], [0.0], t, X)
    with pytest.raises(SpecError, match="start at t = 0"):
        belt_dalembert(V, [1.0], [0.0], t + 1, X)
    with pytest.raises(SpecError, match="positions x"):
        belt_dalembert(V, [1.0], [0.0], t, [0.0, 1.2])
    with pytest.raises(SpecError, match="identically zero"):
        belt_dalembert(V, [0.0], [0.0], t, X)
    with pytest.raises(ConvergenceError, match="did not reach"):
        solve_belt(V, dV, [1.0], [0.0], t, X, tol=1e-9, modes=4, max_modes=16)
