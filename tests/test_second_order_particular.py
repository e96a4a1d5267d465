"""Field particular solutions (perturb.core.particular): checked by substituting back, symbolic k."""

import pytest
import sympy as sp

from perturb.core.particular import particular_solution, trig_poly_terms
from perturb.errors import UnsupportedError

xi = sp.Symbol("xi", real=True)
k = sp.Symbol("k", integer=True, positive=True)
c = sp.Symbol("c", real=True)
om = k * sp.pi


def _check(f):
    W, end = particular_solution(f, xi, om)
    assert sp.simplify(W.diff(xi, 2) + om ** 2 * W - f) == 0
    assert sp.simplify(W.subs(xi, 0)) == 0
    return W, end


def test_resonant_polynomial_times_trig_symbolic_k():
    # forcing orthogonal to sin(k pi xi): xi cos - (1/(2 k pi))... built as L of a known function
    known = xi ** 2 * sp.cos(om * xi) + c * xi * sp.sin(om * xi) - xi ** 3 * sp.sin(om * xi)
    f = sp.expand(known.diff(xi, 2) + om ** 2 * known)
    _, end = _check(f)
    # W(1) = 0 exactly when the projection of f on sin(k pi xi) vanishes; here compare with that value
    proj = sp.integrate(f * sp.sin(om * xi), (xi, 0, 1), conds="none")
    assert (sp.simplify(end) == 0) == (sp.simplify(proj) == 0)


def test_no_sine_component_of_the_mode_itself():
    f = sp.cos(om * xi) * xi
    W, _ = _check(f)
    assert sp.expand(W).coeff(sp.sin(om * xi)).subs(xi, 0) == 0   # no bare sin(k pi xi) term


def test_nonresonant_harmonic_and_constant():
    f = xi * sp.sin(2 * om * xi) + 3 * xi ** 2
    W, _ = _check(f)
    assert W.has(sp.sin(2 * om * xi))


def test_refuses_products_and_non_polynomial():
    with pytest.raises(UnsupportedError, match="product of trigonometric"):
        trig_poly_terms(sp.sin(om * xi) * sp.cos(om * xi), xi)
    with pytest.raises(UnsupportedError, match="not polynomial"):
        particular_solution(sp.exp(xi) * sp.sin(om * xi), xi, om)
