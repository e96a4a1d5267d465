"""The damping extension of the moving-string reference solver (solve_string(..., damping=κ)):
D²u + κ Du/Dt − ∂x(P ∂x u) = 0.  Exact damped mode, decay rate of the modal energy, self-convergence
on the moving domain, κ = 0 unchanged, refusals."""

from __future__ import annotations

import numpy as np
import pytest

from perturb.errors import SpecError
from perturb.numerics.string import modal_coefficients, paper_case_ii, solve_string

XI = np.linspace(0.0, 1.0, 17)


def const(c: float):
    return lambda t: c + 0.0 * np.asarray(t)


def test_damped_fixed_string_mode_is_exact() -> None:
    """l = 0.8, P = 1, κ = 0.3: u = e^{−κt/2}(a cos ω't + (b + κa/2)/ω' sin ω't) sin(πx/l),
    ω' = √((π/l)² − κ²/4)."""
    l0, kap, a, b = 0.8, 0.3, 1.0, 0.4
    t = np.linspace(0.0, 12.0, 121)
    sol = solve_string(const(l0), const(0.0), lambda z, t: 1 + 0 * z, [a], [b], t, XI, damping=kap)
    om = np.sqrt((np.pi / l0) ** 2 - kap**2 / 4)
    amp = np.exp(-kap * t / 2) * (a * np.cos(om * t) + (b + kap * a / 2) / om * np.sin(om * t))
    exact = np.outer(amp, np.sin(np.pi * XI))
    assert sol.change < 1e-6
    assert np.max(np.abs(sol.u - exact)) < 1e-7


def test_modal_energy_decays_at_rate_kappa() -> None:
    """Fixed length 1, P = 1, modes 1 and 2, εκ = 0.04: each modal energy E_k = ½(ṗ_k² + ω_k²p_k²)
    decays like e^{−εκ t} (amplitude rate εκ/2): the fitted slope of ln E_k over t ∈ [0, 25] is
    −εκ to 1 %, and the modes stay uncoupled."""
    kap = 0.04
    t = np.linspace(0.0, 25.0, 126)
    p, pd, sol = modal_coefficients(
        const(1.0), const(0.0), lambda z, t: 1 + 0 * z, [1.0, 0.5], [0.0], t, 3, nxi=65, damping=kap
    )
    for k in (1, 2):
        energy = 0.5 * (pd[:, k - 1] ** 2 + (k * np.pi * p[:, k - 1]) ** 2)
        slope = np.polyfit(t, np.log(energy), 1)[0]
        assert abs(slope + kap) < 0.01 * kap
    assert np.max(np.abs(p[:, 2])) < 1e-8 and sol.change < 1e-6


def test_self_convergence_with_damping_on_a_moving_domain() -> None:
    """Case (ii) (ε = 0.04) with εκ = 0.04 on t ∈ [0, 1/(2ε)]: the solver's change is below 1e-6 and
    a run from 4x the resolution agrees to that level; damping changes u by 0.2 (e^{-1/4} decay)."""
    fns = paper_case_ii(0.04, beta=1.0, mu=1.0, delta=1.0)
    t = np.linspace(0.0, 12.5, 51)
    sol = solve_string(*fns, [1.0], [0.0], t, XI, damping=0.04)
    fine = solve_string(*fns, [1.0], [0.0], t, XI, damping=0.04, n=4 * sol.n)
    undamped = solve_string(*fns, [1.0], [0.0], t, XI)
    assert sol.change < 1e-6
    assert np.max(np.abs(fine.u - sol.u)) < 3e-6 * np.max(np.abs(fine.u))
    assert np.max(np.abs(undamped.u - sol.u)) > 0.1


def test_zero_damping_is_the_undamped_solver_and_bad_damping_is_refused() -> None:
    fns = paper_case_ii(0.04, beta=1.0, mu=1.0, delta=1.0)
    t = np.linspace(0.0, 3.0, 31)
    a = solve_string(*fns, [1.0, 0.3], [0.0], t, XI)
    b = solve_string(*fns, [1.0, 0.3], [0.0], t, XI, damping=0.0)
    assert np.array_equal(a.u, b.u) and a.n == b.n
    for bad in (-0.1, np.nan, np.inf):
        with pytest.raises(SpecError, match="damping"):
            solve_string(*fns, [1.0], [0.0], t, XI, damping=bad)
