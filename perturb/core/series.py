r"""The eps-series of every problem class: ``expr = sum_{p <= n} eps^p c_p + O(eps^{n+1})``.

* :func:`eps_series` — the coefficients ``c_0 .. c_n``: read off the polynomial when ``expr`` is one in
  ``eps`` (exact, no series machinery), otherwise from ``sympy.series``; an expression with no power
  series (fractional or negative powers, an essential singularity such as ``sin(tau/eps)``) is refused
  by name, with the caller's message when it gives one;
* :func:`truncate` — a polynomial in ``eps`` without its terms above a degree.

The oscillators' normal form (:mod:`perturb.oscillators.normal`: the equations, the detuning relations,
the fast frequencies, the inverse inertia) and the string's order equations
(:mod:`perturb.continuum.timescales`: the slow coefficients after ``eps t -> tau``) both expand here.
"""

from __future__ import annotations

import sympy as sp

from ..errors import SpecError

__all__ = ["eps_series", "truncate"]


def eps_series(expr: sp.Expr, eps: sp.Symbol, n: int, *, error: Exception | None = None) -> list[sp.Expr]:
    """Coefficients ``c_0 .. c_n`` of ``expr = sum eps^p c_p + O(eps^{n+1})``, each expanded.

    ``error`` is raised (instead of the generic SpecError) when ``expr`` has no power series in ``eps``.
    """
    expr = sp.expand(expr)
    if expr.is_polynomial(eps):
        return _coefficients(expr, eps, n)
    try:
        ser = sp.expand(sp.series(expr, eps, 0, n + 1).removeO())
    except (sp.PoleError, ValueError, NotImplementedError):   # an essential singularity, e.g. sin(t/eps)
        ser = None
    if ser is None or not ser.is_polynomial(eps) or ser.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise error if error is not None else SpecError(
            f"{expr} has no power series in {eps} (fractional or negative powers)",
            hint="scale the unknowns and parameters so that the equation is a power series in eps",
            where="ordering")
    return _coefficients(ser, eps, n)


def _coefficients(poly: sp.Expr, eps: sp.Symbol, n: int) -> list[sp.Expr]:
    """``[eps^p] poly`` for ``p = 0 .. n`` of an expanded polynomial in ``eps``, term by term (the
    coefficients keep their form: no conversion to a polynomial ring, which would put rational
    coefficients over one denominator)."""
    out = [[] for _ in range(n + 1)]
    for term in sp.Add.make_args(poly):
        if term == 0:
            continue
        c, e = term.as_independent(eps, as_Add=False)
        p = 0 if e == 1 else (1 if e == eps else int(e.exp))
        if p <= n:
            out[p].append(c)
    return [sp.expand(sp.Add(*c)) for c in out]


def truncate(expr: sp.Expr, eps: sp.Symbol, order: int) -> sp.Expr:
    """``expr`` (a polynomial in eps) without its terms of degree above ``order`` (unchanged otherwise)."""
    if not expr.is_polynomial(eps):
        return expr
    return sp.Add(*[t for t in sp.Add.make_args(expr) if sp.degree(t, eps) <= order])
