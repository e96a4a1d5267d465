r"""Closed forms and structural short cuts for the field order loop, each equal to the SymPy call it replaces.

Every routine here returns *exactly* (``==``, same ``srepr``) what the general SymPy routine returns on the
inputs the stages build, or ``None`` when it cannot decide, so that the caller falls back to the original
call (tests/test_continuum_fast_algebra.py compares each with the call it replaces):

* :func:`antiderivative_poly_trig` — ``expand(integrate(f(s), (s, 0, x)).rewrite(cos))`` for ``f`` a sum
  of ``c s^j {sin, cos}(a s)`` with ``a`` free of ``s`` and nonzero, by the recurrences
  (integration by parts)

      C_j(x) = int_0^x s^j cos(a s) ds = x^j sin(a x)/a - (j/a) S_{j-1}(x),    C_0 = sin(a x)/a,
      S_j(x) = int_0^x s^j sin(a s) ds = -x^j cos(a x)/a + (j/a) C_{j-1}(x),   S_0 = (1 - cos(a x))/a,

  instead of the Risch algorithm (which rewrites in exponentials and back);
* :func:`divide_terms` — ``expand(S / E)`` of an expanded sum ``S``: each term that has the factor ``E``
  loses it (``t / E`` of an expanded term is expanded), the others are expanded as before;
* :func:`factor_cancelled` — ``factor(e)`` as ``factor(cancel(e))`` for a sum of many terms over
  different denominators: ``factor`` puts the sum over one denominator without cancelling and then
  factors the (much larger) numerator, while the factored form of the cancelled fraction is the same
  canonical product (the irreducible factors, common ones cancelled by ``Mul``).  Not for expressions
  with radicals: ``cancel`` writes ``sqrt(-x)`` as ``I sqrt(x)``, ``factor`` keeps it.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

__all__ = ["antiderivative_poly_trig", "divide_terms", "factor_cancelled", "poly_trig_factors", "split_imaginary"]


def poly_trig_factors(term: sp.Expr, x: sp.Symbol) -> tuple[list, int, list, list]:
    """``(coefficient, j, trig, other)`` of a product ``c x^j trig_1 trig_2 ...``: the factors free of ``x``,
    the total power ``j`` of ``x``, the sin/cos factors (a positive integer power of one counted as that many
    factors) and the factors of any other form, each list in the product's order."""
    coef: list = []
    power = 0
    trig: list = []
    other: list = []
    for f in sp.Mul.make_args(term):
        if not f.has(x):
            coef.append(f)
        elif f == x:
            power += 1
        elif f.is_Pow and f.base == x and f.exp.is_Integer and f.exp > 0:
            power += int(f.exp)
        elif f.is_Pow and isinstance(f.base, (sp.sin, sp.cos)) and f.exp.is_Integer and f.exp > 0:
            trig += [f.base] * int(f.exp)
        elif isinstance(f, (sp.sin, sp.cos)):
            trig.append(f)
        else:
            other.append(f)
    return coef, power, trig, other


@lru_cache(maxsize=256)
def _ibp(j: int, kind: str, a: sp.Expr, x: sp.Symbol) -> sp.Expr:
    """``int_0^x s^j kind(a s) ds`` (module docstring), not expanded."""
    if kind == "cos":
        head = x ** j * sp.sin(a * x) / a
        return head if j == 0 else head - sp.Integer(j) / a * _ibp(j - 1, "sin", a, x)
    if j == 0:
        return (1 - sp.cos(a * x)) / a
    return -x ** j * sp.cos(a * x) / a + sp.Integer(j) / a * _ibp(j - 1, "cos", a, x)


def antiderivative_poly_trig(f: sp.Expr, s: sp.Symbol, x: sp.Symbol) -> sp.Expr | None:
    """``expand(integrate(f, (s, 0, x), conds="none").rewrite(cos))`` for ``f`` polynomial x trigonometric
    in ``s`` (module docstring); ``None`` if a term is not ``c s^j trig(a s)`` with ``a`` provably nonzero."""
    total = []
    for term in sp.Add.make_args(sp.expand(f)):
        coef, power, trig, other = poly_trig_factors(term, s)
        if other or len(trig) > 1:
            return None
        c = sp.Mul(*coef)
        if not trig:
            total.append(c * x ** (power + 1) / (power + 1))
            continue
        a = sp.expand(trig[0].args[0] / s)
        if a.has(s) or a.is_zero is not False:
            return None
        total.append(c * _ibp(power, "sin" if isinstance(trig[0], sp.sin) else "cos", a, x))
    return sp.expand(sp.Add(*total))


def divide_terms(S: sp.Expr, E: sp.Expr) -> sp.Expr:
    """``expand(S / E)`` for an expanded sum ``S`` (module docstring)."""
    out = []
    for term in sp.Add.make_args(S):
        factors = sp.Mul.make_args(term)
        if E in factors:
            rest = list(factors)
            rest.remove(E)
            out.append(sp.Mul(*rest))
        else:
            out.append(sp.expand(term / E))
    return sp.Add(*out)


FACTOR_CANCEL_TERMS = 12
"""Sums with at least this many terms are cancelled before they are factored (smaller ones: ``factor``)."""


def factor_cancelled(e: sp.Expr) -> sp.Expr:
    """``factor(e)``, computed as ``factor(cancel(e))`` for a large radical-free sum (module docstring)."""
    if len(sp.Add.make_args(e)) >= FACTOR_CANCEL_TERMS and not any(
            not p.exp.is_Integer for p in e.atoms(sp.Pow)):
        return sp.factor(sp.cancel(e))
    return sp.factor(e)


def split_imaginary(expr: sp.Expr) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """The terms of ``expand(expr)`` without a literal factor ``i``, and those with it (``i`` removed)."""
    re_part, im_part = [], []
    for term in sp.Add.make_args(sp.expand(expr)):
        factors = sp.Mul.make_args(term)
        if sp.I in factors:
            im_part.append(sp.Mul(*[f for f in factors if f != sp.I]))
        else:
            re_part.append(term)
    return re_part, im_part
