"""Shared core passes: solvability (linear in the unknown slow derivative), detuned phases, fast time."""

import pytest
import sympy as sp

from perturb.core.solvability import linear_part, solve_for
from perturb.core.timescales import detuned_frequency, fast_time
from perturb.errors import NoClosedFormError, UnsupportedError

D, A, B = sp.symbols("D A B")
eps, delta, v, l0 = sp.symbols("epsilon delta v l_0", positive=True)
tau = sp.Symbol("tau", nonnegative=True)


def test_solvability_solves_for_the_unknown_derivative():
    S = sp.expand(-2 * sp.I * D + 3 * A**2 * B)
    assert solve_for(S, D) == sp.expand(3 * A**2 * B / (2 * sp.I))
    assert linear_part(S, D) == (-2 * sp.I, 3 * A**2 * B)


def test_a_condition_not_linear_in_the_unknown_is_refused_by_name():
    with pytest.raises(UnsupportedError, match="order 2 is not linear in D_2A_1"):
        solve_for(D + D**2 * A, D, what="solvability condition at order 2", label="D_2A_1")
    with pytest.raises(UnsupportedError, match="does not contain"):
        solve_for(A * B, D)
    with pytest.raises(NoClosedFormError):
        linear_part(D + B * A, D, others=(B,), error=NoClosedFormError)


def test_detuned_frequency_splits_p_plus_eps_delta():
    assert detuned_frequency(sp.pi + eps * delta, eps) == (sp.pi, delta)
    with pytest.raises(UnsupportedError, match="only up to the remainder"):
        detuned_frequency(sp.pi + eps**2 * delta, eps)


def test_fast_time_is_stretched_when_the_rate_drifts():
    """Textbook: dT0/dt = 1/l(eps t), l = l0 + v tau -> eps T0 = log(1 + v tau/l0)/v."""
    fast, stretched = fast_time(1 / (l0 + v * tau), tau)
    assert stretched and sp.simplify(fast.diff(tau) - 1 / (l0 + v * tau)) == 0 and fast.subs(tau, 0) == 0
    assert fast_time(sp.Integer(1), tau) == (tau, False)
