"""The beam (elevator cable with bending stiffness) reference solver: basis, textbook frequencies,
exact modes, the η → 0 limit against the string solver, self-convergence, refusals.

Longer runs are in benchmarks/beam_solver.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from perturb.errors import SpecError
from perturb.numerics import ConvergenceError
from perturb.numerics.beam import Basis, beam_modes, solve_beam
from perturb.numerics.string import solve_string_data

XI = np.linspace(0.0, 1.0, 9)


def const(c: float):
    return lambda t: c + 0.0 * np.asarray(t, dtype=float)


@pytest.mark.parametrize(
    "ends", [("pinned", "pinned"), ("clamped", "clamped"), ("pinned", "clamped")]
)
def test_basis_is_orthonormal_and_meets_the_end_conditions(ends) -> None:
    basis = Basis(10, ends)
    z, w = np.polynomial.legendre.leggauss(40)
    xq, wq = (z + 1) / 2, w / 2
    phi = basis.values(xq)
    assert np.max(np.abs((phi * wq[:, None]).T @ phi - np.eye(10))) < 1e-13
    for x0, end in zip((0.0, 1.0), ends, strict=True):
        d = 2 if end == "pinned" else 1
        assert np.max(np.abs(basis.values(np.array([x0])))) < 1e-12
        assert np.max(np.abs(basis.values(np.array([x0]), d))) < 1e-8


def test_textbook_frequencies() -> None:
    """Pinned, unit tension: ω_k = kπ√(1 + ηk²π²).  Clamped pure beam (P = 0, η = 1): ω = β²
    with cos β cosh β = 1, β = 4.730040745, 7.853204624, 10.99560784."""
    om, _ = beam_modes(0.01, bc="pinned", n=40)
    k = np.arange(1, 6)
    assert np.max(np.abs(om[:5] / (k * np.pi * np.sqrt(1 + 0.01 * k**2 * np.pi**2)) - 1)) < 1e-8
    om, shapes = beam_modes(1.0, bc="clamped", tension=lambda z: 0 * z, n=40)
    beta = np.array([4.730040745, 7.853204624, 10.99560784])
    assert np.max(np.abs(om[:3] / beta**2 - 1)) < 1e-8
    assert shapes.shape == (40, 101)


def test_pinned_beam_mode_on_a_fixed_domain_is_exact() -> None:
    """l = 1, P = 1, η = 0.01, u0 = sin 2πx: u = cos(ω₂t) sin 2πx, ω₂ = 2π√(1 + 4ηπ²); the
    frequency of the computed mode-2 coefficient (least squares) is ω₂."""
    eta = 0.01
    t = np.linspace(0.0, 3.0, 61)
    sol = solve_beam(
        const(1.0), const(0.0), const(0.0), lambda z, t: 1 + 0 * z, eta, [0, 1.0], [0.0], t, XI
    )
    om = 2 * np.pi * np.sqrt(1 + eta * 4 * np.pi**2)
    assert np.max(np.abs(sol.u - np.outer(np.cos(om * t), np.sin(2 * np.pi * XI)))) < 1e-7
    assert sol.change < 1e-6
    xi = np.linspace(0, 1, 201)
    p2 = 2 * np.trapezoid(
        solve_beam(
            const(1.0), const(0.0), const(0.0), lambda z, t: 1 + 0 * z, eta, [0, 1.0], [0.0], t, xi
        ).u
        * np.sin(2 * np.pi * xi),
        xi,
        axis=1,
    )
    grid = om * (1 + np.linspace(-1e-3, 1e-3, 2001))
    fit = grid[np.argmin([np.sum((p2 - np.cos(w * t)) ** 2) for w in grid])]
    assert abs(fit / om - 1) < 2e-6


def test_clamped_pure_beam_mode_is_exact() -> None:
    """P = 0, η = 1, clamped: u = X₁(x) cos(β₁²t), X₁ = cosh βx − cos βx − σ(sinh βx − sin βx)."""
    b = 4.730040745
    sig = (np.cosh(b) - np.cos(b)) / (np.sinh(b) - np.sin(b))
    mode = lambda x: np.cosh(b * x) - np.cos(b * x) - sig * (np.sinh(b * x) - np.sin(b * x))
    t = np.linspace(0.0, 0.6, 31)
    sol = solve_beam(
        const(1.0),
        const(0.0),
        const(0.0),
        lambda z, t: 0 * z,
        1.0,
        mode,
        lambda x: 0 * x,
        t,
        XI,
        bc="clamped",
    )
    exact = np.outer(np.cos(b**2 * t), mode(XI))
    assert np.max(np.abs(sol.u - exact)) < 1e-6 * np.max(np.abs(exact)) and sol.change < 1e-6


def _moving(eps: float = 0.04, l0: float = 1.0):
    V = eps
    length = lambda t: l0 + V * np.asarray(t, dtype=float)
    tension = lambda z, t: 1 + eps * z + 0 * t
    u0 = lambda x: np.sin(np.pi * x) ** 4
    u1 = lambda x: -V / l0 * 4 * np.pi * np.sin(np.pi * x) ** 3 * np.cos(np.pi * x)
    return length, const(V), const(0.0), tension, u0, u1, l0


def test_small_stiffness_approaches_the_moving_string() -> None:
    """Case (i) (l = 1 + 0.04t, P = 1 + 0.04ζ), data sin⁴(πξ) with Du/Dt = 0, pinned: as η falls
    tenfold the difference from the string solver falls about tenfold (the O(η) dispersion)."""
    length, rate, accel, tension, u0, u1, l0 = _moving()
    t = np.linspace(0.0, 0.5, 6)
    ref = solve_string_data(
        length, rate, tension, lambda z: u0((l0 - z) / l0), lambda z: 0 * z, t, XI
    )
    diffs = []
    for eta in (1e-3, 1e-4, 1e-5):
        sol = solve_beam(length, rate, accel, tension, eta, u0, u1, t, XI, tol=1e-4)
        diffs.append(float(np.max(np.abs(sol.u - ref.u))))
    assert diffs[1] < diffs[0] / 5 and diffs[2] < diffs[1] / 5 and diffs[2] < 2e-3


def test_self_convergence_clamped_damped_moving() -> None:
    """Harmonic length l = 1 + 0.04 sin πt, clamped, η = 1e-3, κ = 0.1, t ≤ 0.5: the reported change
    is below tol, and a solve started from the converged number of modes (so ending with 1.5x as
    many) agrees to within it; damping matters."""
    B = 0.04
    args = (
        lambda t: 1 + B * np.sin(np.pi * t),
        lambda t: B * np.pi * np.cos(np.pi * t),
        lambda t: -B * np.pi**2 * np.sin(np.pi * t),
        lambda z, t: 1 + 0.04 * (z - 1) + 0 * t,
        1e-3,
        lambda x: np.sin(np.pi * x) ** 4,
        lambda x: 0 * x,
    )
    t = np.linspace(0.0, 0.5, 6)
    sol = solve_beam(*args, t, XI, bc="clamped", damping=0.1, tol=1e-4)
    fine = solve_beam(*args, t, XI, bc="clamped", damping=0.1, tol=1e-4, modes=sol.n)
    undamped = solve_beam(*args, t, XI, bc="clamped", tol=1e-4)
    scale = np.max(np.abs(fine.u))
    assert sol.change < 1e-4 and np.max(np.abs(fine.u - sol.u)) < 1e-4 * scale
    assert fine.n > sol.n and np.max(np.abs(undamped.u - sol.u)) > 1e-2


def test_refusals() -> None:
    one = lambda z, t: 1 + 0 * z
    t, c1, c0 = np.linspace(0, 1, 5), const(1.0), const(0.0)
    with pytest.raises(SpecError, match="eta"):
        solve_beam(c1, c0, c0, one, 0.0, [1.0], [0.0], t, XI)
    with pytest.raises(SpecError, match="tension.*negative"):
        solve_beam(c1, c0, c0, lambda z, t: -1 + 0 * z, 0.01, [1.0], [0.0], t, XI)
    with pytest.raises(SpecError, match="length l\\(t\\).*not positive"):
        solve_beam(lambda t: 0.5 - t, const(-1.0), c0, one, 0.01, [1.0], [0.0], t, XI)
    with pytest.raises(SpecError, match="length_accel"):
        solve_beam(
            lambda t: 1 + 0.1 * np.sin(t),
            lambda t: 0.1 * np.cos(t),
            c0,
            one,
            0.01,
            [1.0],
            [0.0],
            t,
            XI,
        )
    with pytest.raises(SpecError, match="violate the clamped end"):
        solve_beam(c1, c0, c0, one, 0.01, [1.0], [0.0], t, XI, bc="clamped")
    with pytest.raises(SpecError, match="unknown end"):
        solve_beam(c1, c0, c0, one, 0.01, [1.0], [0.0], t, XI, bc="free")
    with pytest.raises(SpecError, match="damping"):
        solve_beam(c1, c0, c0, one, 0.01, [1.0], [0.0], t, XI, damping=np.nan)
    with pytest.raises(SpecError, match="finite sine"):
        solve_beam(c1, c0, c0, one, 0.01, [np.inf], [0.0], t, XI)
    with pytest.raises(ConvergenceError, match="did not reach"):
        solve_beam(
            c1,
            c0,
            c0,
            one,
            0.01,
            lambda x: np.sin(np.pi * x) ** 4,
            [0.0],
            t,
            XI,
            tol=1e-12,
            max_modes=20,
        )


# -- the sine-Galerkin reference for pinned ends (solve_beam_sine) ------------------------------------
def test_sine_reference_pinned_mode_is_exact_on_a_fixed_domain() -> None:
    """l = 1, P = 1: u = cos(ω₂t) sin 2πx, ω₂ = 2π√(1 + 4ηπ²), solved exactly in time (eigenmodes)."""
    from perturb.numerics.beam import solve_beam_sine
    eta = 0.01
    t = np.linspace(0.0, 3.0, 61)
    sol = solve_beam_sine(const(1.0), const(0.0), const(0.0), lambda z, t: 1 + 0 * z, eta, [0, 1.0], [0.0], t, XI)
    om = 2 * np.pi * np.sqrt(1 + eta * 4 * np.pi**2)
    assert np.max(np.abs(sol.u - np.outer(np.cos(om * t), np.sin(2 * np.pi * XI)))) < 1e-10


def test_sine_reference_exact_time_path_matches_dop853() -> None:
    """Fixed length, tension 1 + 0.3ζ, damping 0.2: the closed-form modal solution equals the DOP853
    integration of the same Galerkin system."""
    from perturb.numerics.beam import _integrate, _modal_solution, _sine_operators
    ops = _sine_operators(12)
    P = lambda z, t: 1 + 0.3 * z + 0 * np.asarray(t)
    y0 = np.concatenate([np.eye(12)[0] + 0.4 * np.eye(12)[2], 0.5 * np.eye(12)[1]])
    t = np.linspace(0.0, 2.0, 21)
    exact = _modal_solution(ops, 1.0, P, 0.005, 0.2, y0, t)
    dop = _integrate(ops, const(1.0), const(0.0), const(0.0), P, 0.005, 0.2, y0, t, 1e-11)
    assert np.max(np.abs(exact - dop)) < 1e-8


def test_sine_reference_agrees_with_the_legendre_solver_on_a_moving_domain() -> None:
    """l = 1 + 0.05t, P = 1 + 0.05ζ, η = 1e-3, velocity data only (the two solvers' data conventions
    then coincide): both converged to 1e-5, they agree to 2e-5 on t <= 0.5."""
    from perturb.numerics.beam import solve_beam_sine
    ep = 0.05
    L = lambda t: 1.0 + ep * np.asarray(t, dtype=float)
    P = lambda z, t: 1 + ep * z + 0 * np.asarray(t)
    t = np.linspace(0.0, 0.5, 11)
    s = solve_beam_sine(L, const(ep), const(0.0), P, 1e-3, [0.0], [1.0, 0.0, 0.5], t, XI, tol=1e-5)
    r = solve_beam(L, const(ep), const(0.0), P, 1e-3, [0.0], [1.0, 0.0, 0.5], t, XI, tol=1e-5)
    assert s.change <= 1e-5 and np.max(np.abs(s.u - r.u)) < 2e-5 * np.max(np.abs(r.u))


def test_sine_reference_refuses_bad_input() -> None:
    from perturb.numerics.beam import solve_beam_sine
    args = (const(1.0), const(0.0), const(0.0), lambda z, t: 1 + 0 * z, 0.01)
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(SpecError, match="identically zero"):
        solve_beam_sine(*args, [0.0], [0.0], t, XI)
    with pytest.raises(SpecError, match="finite sine coefficients"):
        solve_beam_sine(*args, [np.nan], [0.0], t, XI)
    with pytest.raises(SpecError, match="rtol"):
        solve_beam_sine(*args, [1.0], [0.0], t, XI, rtol=1e-3)


def test_fixed_coefficients_are_solved_exactly_in_time_like_dop853() -> None:
    """Clamped, fixed length, time-independent tension 1 - 0.3 x: the exact-in-time modal solution equals the
    DOP853 solve (tension perturbed by 1e-14 sin t so that the integrator runs) at the same K."""
    t, one = np.linspace(0.0, 1.0, 11), (lambda s: 1.0 + 0 * s)
    zero = lambda s: 0 * s
    P = lambda z, tt: 1.0 - 0.3 * (1.0 - z) + 0 * tt
    u0 = lambda s: (s * (1 - s)) ** 2   # clamped: u = u_x = 0 at both ends
    args = (one, zero, zero)
    exact = solve_beam(*args, P, 0.01, u0, zero, t, XI, bc="clamped", damping=0.2, tol=1.0, max_modes=12, modes=8)
    dop = solve_beam(*args, lambda z, tt: P(z, tt) * (1 + 1e-14 * np.sin(tt)), 0.01, u0, zero, t, XI,
                     bc="clamped", damping=0.2, tol=1.0, max_modes=12, modes=8, rtol=1e-11)
    assert exact.n == dop.n == 12
    assert np.max(np.abs(exact.u - dop.u)) < 1e-8


def test_galerkin_on_given_modes_matches_the_legendre_solver() -> None:
    """solve_beam_modes on the clamped modes of generated.beam_clamped_damped (full tension 1 - 0.4 x) against
    the independent Legendre-Galerkin solve_beam, t <= 5; it refuses modes that are not orthonormal and a
    time-dependent tension."""
    import generated.beam_clamped_damped as mod
    from perturb.numerics.beam import solve_beam_modes
    p = {"mu": 1.0, "kappa": 1.0, "eta": 0.1}

    def shapes(z, K, d):
        om, _, ph = mod.modes(z, eps=0.01, count=K, derivative=d, **p)
        return om, ph

    t = np.linspace(0.0, 5.0, 51)
    P = lambda z, tt: 1.0 - 0.4 * (1.0 - z) + 0 * tt
    ref = solve_beam_modes(shapes, 1.0, P, 0.1, [1.0, 0.5], [0.0, 0.0, 2.0], t, XI, damping=0.1, tol=1e-8)
    assert ref.change <= 1e-8 and ref.n <= 93
    data = (lambda c: (lambda s: np.asarray(c) @ shapes(np.clip(s, 0, 1), 3, 0)[1]))
    one, zero = (lambda s: 1.0 + 0 * s), (lambda s: 0 * s)
    leg = solve_beam(one, zero, zero, P, 0.1, data([1.0, 0.5, 0.0]), data([0.0, 0.0, 2.0]), t, XI, bc="clamped",
                     damping=0.1, tol=1e-6)
    assert np.max(np.abs(leg.u - ref.u)) < 1e-5
    with pytest.raises(SpecError, match="not orthonormal"):
        solve_beam_modes(lambda z, K, d: (shapes(z, K, d)[0], 2 * shapes(z, K, d)[1]), 1.0, P, 0.1, [1.0], [0.0],
                         t, XI)
    with pytest.raises(SpecError, match="depends on t"):
        solve_beam_modes(shapes, 1.0, lambda z, tt: 1.0 + 0.1 * np.sin(tt) + 0 * z, 0.1, [1.0], [0.0], t, XI)
