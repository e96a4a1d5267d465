"""Display forms of the secular coefficients: square roots of negative quantities are written i sqrt(-x)."""

import sympy as sp

from perturb.continuum.secular import imaginary_roots


def test_negative_radicand_becomes_i_times_root_with_the_same_value():
    k = sp.Symbol("k", real=True)
    eta = sp.Symbol("eta", positive=True)
    root = sp.sqrt(-sp.pi**2 * eta * k**2 - 1)
    out = imaginary_roots(2 * sp.pi * k * root)
    assert out == 2 * sp.I * sp.pi * k * sp.sqrt(sp.pi**2 * eta * k**2 + 1)
    values = {k: 3, eta: sp.Rational(1, 10)}
    assert abs(complex(out.subs(values)) - complex((2 * sp.pi * k * root).subs(values))) < 1e-12


def test_roots_of_unknown_sign_are_left_alone():
    x = sp.Symbol("x", real=True)
    assert imaginary_roots(sp.sqrt(x - 1)) == sp.sqrt(x - 1)
    assert imaginary_roots(sp.sqrt(1 + x**2)) == sp.sqrt(1 + x**2)


def test_the_damped_beam_amplitude_equation_has_no_root_of_a_negative_quantity():
    import importlib

    module = importlib.import_module("generated.beam_pinned_damped")
    eq = sp.sympify(module.AMPLITUDE_EQUATION, locals={"A": sp.Function("A")})
    roots = [p for p in eq.atoms(sp.Pow) if abs(p.exp) == sp.Rational(1, 2)]
    assert roots and all(not sp.Add.make_args(sp.expand(p.base))[0].could_extract_minus_sign() for p in roots)
    assert "kappa/2" in module.AMPLITUDE_EQUATION
