"""The axially moving string (belt) with speed eps*(v0 + v1 sin Omega t) near Omega = pi (issue 11).

The engine derives dA_k/dtau = i v1 [(k-1) A_{k-1} e^{i delta tau} + (k+1) A_{k+1} e^{-i delta tau}]: a
three-term chain with *zero diagonal*, solved exactly; alpha = delta/|v1| decides the spreading band.
"""

import numpy as np
import pytest
import sympy as sp

from perturb.continuum.chain import solve_chain
from perturb.errors import UnsupportedError

k = sp.Symbol("k", integer=True, positive=True)
tau = sp.Symbol("tau", real=True, nonnegative=True)
v1, delta = sp.symbols("v1 delta", real=True)


def test_chain_with_zero_diagonal_is_solved_exactly():
    p = sp.I * v1 * (k + 1) * sp.exp(-sp.I * delta * tau)
    q = sp.I * v1 * (k - 1) * sp.exp(sp.I * delta * tau)
    sol = solve_chain(p, q, sp.Integer(0), k, tau)
    assert sp.simplify(sol.alpha - delta / sp.Abs(v1)) == 0
    assert tuple(sol.alpha_band()) == (-2, 2)
    # numerically: the exact kernel against a long truncation at tau = 0.4 (v1 = 1, delta = 3: bounded)
    from perturb.continuum.chain_numeric import truncated_amplitudes
    vals = {v1: 1.0, delta: 3.0}
    A0 = np.zeros(60, complex)
    A0[0] = 1.0
    long = truncated_amplitudes(sol, vals, A0, 60, np.array([0.0, 0.4]))
    short = truncated_amplitudes(sol, vals, A0, 30, np.array([0.0, 0.4]))
    assert np.max(np.abs(long[:10, -1] - short[:10, -1])) < 1e-10


def test_chain_not_linear_in_k_is_refused_by_name():
    with pytest.raises(UnsupportedError, match="not a polynomial of degree <= 1"):
        solve_chain(sp.I * (k + 1) ** 2, sp.I * (k - 1), sp.Integer(0), k, tau)


def test_belt_evaluator_against_the_exact_belt_solution():
    import generated.axially_moving_string as mod
    from derivations import axially_moving_string as d
    assert "A(k - 1, tau)" in mod.AMPLITUDE_EQUATION and "A(k, tau)*" not in mod.AMPLITUDE_EQUATION
    assert abs(mod.alpha(delta=1.0, v1=2.0) - 0.5) < 1e-14
    eps = (0.04, 0.02, 0.01)
    errs = [d.problem.sample(mod, e).error for e in eps]
    slope = np.polyfit(np.log(eps), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2, (errs, slope)
