"""perturb.core.linear: one exp(tau M) (Cayley-Hamilton) for the Mathieu slow flow and the chain flow."""

import mpmath
import pytest
import sympy as sp

from perturb.amplitude import LinearConstant
from perturb.core.linear import constant_matrix, exp_flow

tau = sp.Symbol("tau", real=True)
p, q = sp.symbols("p q", real=True)
a, b, c, d = sp.symbols("a b c d", real=True)


@pytest.mark.parametrize("M", [sp.Matrix([[1, 2], [3, -1]]), sp.Matrix([[0.5, -2], [1, 0.25]]),
                               sp.Matrix([[1, 1], [0, 1]]), sp.Matrix([[0, 3], [-3, 0]])])
def test_exp_flow_matches_the_matrix_exponential(M):
    E = exp_flow(M, tau).matrix
    for tv in (0.0, 0.3, 1.7):
        ref = mpmath.expm(mpmath.matrix(M.tolist()) * tv)
        got = E.subs(tau, tv).evalf(30)
        for i in range(2):
            for j in range(2):
                assert abs(complex(got[i, j]) - complex(ref[i, j])) < 1e-12 * (1 + abs(complex(ref[i, j])))


def test_exp_flow_solves_y_prime_equals_My_symbolically():
    M = sp.Matrix([[a, b], [c, d]])
    flow = exp_flow(M, tau)
    assert sp.simplify(flow.h - (a + d) / 2) == 0
    assert sp.simplify(flow.lam2 - ((a + d) ** 2 / 4 - (a * d - b * c))) == 0
    E = flow.matrix
    vals = {a: 0.3, b: -1.1, c: 0.7, d: 0.2, tau: 0.9}
    res = (E.diff(tau) - M * E).subs(vals).evalf()
    assert max(abs(complex(e)) for e in res) < 1e-12
    assert E.subs(tau, 0) == sp.eye(2)


def test_constant_matrix_and_the_solution_class():
    rhs = (2 * p - q, p + 3 * q)
    assert constant_matrix(rhs, (p, q), tau) == sp.Matrix([[2, -1], [1, 3]])
    assert constant_matrix((p * q, q), (p, q), tau) is None          # nonlinear
    assert constant_matrix((tau * p, q), (p, q), tau) is None        # time-dependent
    sol = LinearConstant.find(rhs, (p, q), tau)
    assert sol.kind == "linear" and sol.matrix == sp.Matrix([[2, -1], [1, 3]])
    assert sp.simplify(sol.flow().matrix.diff(tau) - sol.matrix * sol.flow().matrix) == sp.zeros(2, 2)
    assert LinearConstant.find((p * q, q), (p, q), tau) is None
