"""Closed-form projection integrals with symbolic integer mode indices.

The Galerkin projections of a string problem are integrals over the fixed domain ``0 < xi < 1`` of

    xi^j * trig_1(a_1 pi xi) * trig_2(a_2 pi xi) * ...,      trig in {sin, cos},

where the ``a_i`` are integer expressions *linear* in a symbolic mode index ``k`` (e.g. ``k``, ``k + 1``).
Product-to-sum turns every integrand into a sum of ``xi^j cos(M pi xi)`` and ``xi^j sin(M pi xi)`` with
``M`` an integer linear in ``k``.  Two cases:

* ``M == 0`` identically (the Kronecker case, e.g. ``m = k`` in ``sin(m pi xi) sin(k pi xi)``):
  ``int_0^1 xi^j dxi = 1/(j+1)``, ``int_0^1 xi^j sin(0) = 0``;
* ``M != 0`` for every admissible ``k`` (``k >= k_min``): repeated integration by parts with
  ``sin(M pi) = 0`` and ``cos(M pi) = (-1)^M``,

      C_j = int_0^1 xi^j cos(a xi) = -(j/a) S_{j-1},          C_0 = 0,
      S_j = int_0^1 xi^j sin(a xi) = (delta_{j0} - (-1)^M)/a + (j/a) C_{j-1},     a = M pi.

If ``M`` can vanish for one admissible integer ``k`` (``M = 2k - 4`` at ``k = 2``) the integrator raises
:class:`SpecialIndex` naming that ``k``, so the caller treats it as a separate (concrete) case.  An
integrand that is not polynomial x trigonometric raises :class:`~perturb.errors.NoClosedFormError`.
This is exact, and much faster than ``sympy.integrate`` with symbolic integer frequencies.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from ..core.fast_algebra import poly_trig_factors
from ..errors import NoClosedFormError

__all__ = ["SpecialIndex", "integrate_poly_trig", "project"]


class SpecialIndex(Exception):
    """A combined frequency vanishes at one admissible integer value ``k`` of the mode index."""

    def __init__(self, index: sp.Symbol, value: int) -> None:
        self.index, self.value = index, value
        super().__init__(f"frequency vanishes at {index} = {value}")


def _trig_products_to_sum(fs: list[tuple[str, sp.Expr]]) -> list[tuple[sp.Expr, str, sp.Expr]]:
    """Expand a product of ``(kind, arg)`` factors into ``[(coef, kind, arg)]`` (single trig each)."""
    terms: list[tuple[sp.Expr, str, sp.Expr]] = [(sp.Integer(1), "cos", sp.Integer(0))]
    for kind2, b in fs:
        new: list[tuple[sp.Expr, str, sp.Expr]] = []
        for c, kind1, a in terms:
            half = c / 2
            if kind1 == "cos" and kind2 == "cos":
                new += [(half, "cos", a - b), (half, "cos", a + b)]
            elif kind1 == "sin" and kind2 == "sin":
                new += [(half, "cos", a - b), (-half, "cos", a + b)]
            elif kind1 == "sin" and kind2 == "cos":
                new += [(half, "sin", a + b), (half, "sin", a - b)]
            else:  # cos(a) sin(b)
                new += [(half, "sin", a + b), (-half, "sin", a - b)]
        terms = new
    return terms


@cache
def _ibp(j: int, kind: str, M: sp.Expr) -> sp.Expr:
    """``int_0^1 xi^j kind(M pi xi) dxi`` for an integer ``M`` known to be nonzero."""
    a = M * sp.pi
    sign = sp.Integer(-1) ** M
    if kind == "cos":
        return sp.Integer(0) if j == 0 else -sp.Integer(j) / a * _ibp(j - 1, "sin", M)
    base = ((1 if j == 0 else 0) - sign) / a
    return base if j == 0 else base + sp.Integer(j) / a * _ibp(j - 1, "cos", M)


@cache   # by value: the same combined frequency recurs in every term of a projection
def _check_nonzero(M: sp.Expr, index: sp.Symbol | None, k_min: int) -> None:
    """Raise :class:`SpecialIndex` if the integer-linear ``M`` vanishes at an admissible index."""
    if index is None or not M.has(index):
        return
    poly = sp.Poly(M, index)
    if poly.degree() != 1:
        raise NoClosedFormError(f"combined mode frequency {M} is not linear in {index}")
    c, e = poly.all_coeffs()
    root = -e / c
    if root.is_integer and root >= k_min:
        raise SpecialIndex(index, int(root))


@cache   # by value: the factors sin/cos(M pi xi) of a projection are few and recur in every term
def _multiple(arg: sp.Expr, xi: sp.Symbol) -> sp.Expr:
    """``M`` with ``arg = M pi xi``, refused by name unless it is an integer free of ``xi``."""
    M = sp.expand(arg / (sp.pi * xi))
    if M.has(xi) or not (M.is_integer or M.is_Integer):
        raise NoClosedFormError(
            f"trigonometric argument {arg} is not an integer multiple of pi*{xi}",
            hint="mode functions must be sin(k*pi*xi) with integer k")
    return M


def integrate_poly_trig(expr: sp.Expr, xi: sp.Symbol, *, index: sp.Symbol | None = None,
                        k_min: int = 1) -> sp.Expr:
    """Exact ``int_0^1 expr dxi`` for ``expr`` a sum of ``coef * xi^j * prod trig(M pi xi)``.

    ``M`` must be integer-valued (symbolic integers allowed) and linear in ``index``.  The terms are
    collected in a list and added once (``Add`` of all of them is the running sum, without rebuilding it
    at every term).
    """
    total: list[sp.Expr] = []
    for term in sp.Add.make_args(sp.expand(expr)):
        if not term.has(xi):
            total.append(term)
            continue
        factors, power, trig, other = poly_trig_factors(term, xi)
        if other:
            raise NoClosedFormError(
                f"projection integrand factor {other[0]} is not a power of {xi} or sin/cos of a multiple "
                f"of pi*{xi}", hint="only polynomial x trigonometric integrands have a closed form here")
        coef = sp.Mul(*factors)
        scaled = [(type(f).__name__, _multiple(f.args[0], xi)) for f in trig]
        for c, kind, M in _trig_products_to_sum(scaled):
            M = sp.expand(M)
            if M == 0:
                total.append(coef * c * (sp.Rational(1, power + 1) if kind == "cos" else 0))
                continue
            _check_nonzero(M, index, k_min)
            if M.could_extract_minus_sign():
                M, c = -M, (c if kind == "cos" else -c)
            total.append(coef * c * _ibp(power, kind, M))
    return sp.expand(sp.Add(*total))


def project(expr: sp.Expr, xi: sp.Symbol, k: sp.Symbol, *, k_min: int = 1) -> sp.Expr:
    """Galerkin coefficient ``2 int_0^1 expr sin(k pi xi) dxi`` of ``expr`` on the mode ``sin(k pi xi)``."""
    return integrate_poly_trig(2 * expr * sp.sin(k * sp.pi * xi), xi, index=k, k_min=k_min)
