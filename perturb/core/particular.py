r"""Field particular solutions: the xi-ODE of one fast harmonic, solved in closed form.

At order ``j`` of a field expansion each fast harmonic ``e^{i omega T0}`` of the forcing gives the
two-point problem

    W''(xi) + omega^2 W(xi) = f(xi),    W(0) = W(1) = 0,

with ``f`` a finite sum of ``xi^m {sin, cos}(M xi)`` (the O(eps) operator has coefficients polynomial in
xi, the leading modes are trigonometric).  :func:`particular_solution` solves it by undetermined
coefficients for a *symbolic* ``omega`` (``omega = k pi`` for a symbolic mode index ``k``): for each
frequency ``M`` of ``f`` the ansatz is ``sum_{m <= J} xi^m (p_m cos M xi + q_m sin M xi)`` with ``J`` the
degree of its polynomial, raised by one when ``M = +-omega`` (resonance); the coefficients follow from
the triangular relations

    L[xi^m cos] = m(m-1) xi^{m-2} cos - 2 m M xi^{m-1} sin + (omega^2 - M^2) xi^m cos,   (sin alike).

The homogeneous part is fixed by ``W(0) = 0`` (a multiple of ``cos omega xi``) and by *no*
``sin(omega xi)`` term (the free wave of that mode is carried separately, e.g. by the next amplitude
``B_k``).  ``W(1) = 0`` is then exactly the solvability condition of the harmonic (the projection of
``f`` on ``sin omega xi`` vanishes when ``omega`` is an eigenfrequency); :func:`particular_solution`
returns ``W`` and the residual ``W(1)`` so that the caller can check it.
"""

from __future__ import annotations

import sympy as sp

from ..errors import UnsupportedError

__all__ = ["particular_solution", "trig_poly_terms"]


def trig_poly_terms(f: sp.Expr, xi: sp.Symbol) -> dict[tuple[sp.Expr, str], sp.Expr]:
    """``{(M, 'sin'|'cos'): polynomial in xi}`` with ``f = sum poly * trig(M xi)``, ``M`` taken >= 0 form.

    Refused by name if a term is not polynomial in xi times one sine or cosine of a linear argument.
    """
    out: dict[tuple[sp.Expr, str], sp.Expr] = {}
    for term in sp.Add.make_args(sp.expand(f)):
        trig = [g for g in sp.Mul.make_args(term) if isinstance(g, (sp.sin, sp.cos)) and g.has(xi)]
        rest = sp.Mul(*[g for g in sp.Mul.make_args(term) if g not in trig])
        if len(trig) > 1:
            raise UnsupportedError(f"forcing term {term} has a product of trigonometric factors in {xi}; "
                                   "expand it into single harmonics first", where="particular solution")
        if not rest.is_polynomial(xi):
            raise UnsupportedError(f"forcing term {term} is not polynomial times trigonometric in {xi}",
                                   where="particular solution")
        if not trig:
            key = (sp.Integer(0), "cos")
        else:
            g = trig[0]
            M = sp.expand(g.args[0] / xi)
            if M.has(xi):
                raise UnsupportedError(f"argument of {g} is not linear in {xi}", where="particular solution")
            sign = -1 if sp.expand(M).could_extract_minus_sign() else 1
            M = sign * M
            kind = "sin" if isinstance(g, sp.sin) else "cos"
            if kind == "sin":
                rest = sign * rest
            key = (M, kind)
        out[key] = out.get(key, 0) + rest
    return out


def _apply(W: sp.Expr, xi: sp.Symbol, omega: sp.Expr) -> sp.Expr:
    return W.diff(xi, 2) + omega ** 2 * W


def particular_solution(f: sp.Expr, xi: sp.Symbol, omega: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``(W, W(1))`` with ``W'' + omega^2 W = f``, ``W(0) = 0``, no ``sin(omega xi)`` term (module doc)."""
    groups: dict[sp.Expr, dict[str, sp.Expr]] = {}
    for (M, kind), poly in trig_poly_terms(f, xi).items():
        groups.setdefault(M, {})[kind] = sp.expand(poly)
    W = sp.Integer(0)
    for M in sorted(groups, key=sp.default_sort_key):
        polys = groups[M]
        J = max(sp.degree(p, xi) if p != 0 else 0 for p in polys.values())
        detuning = sp.simplify(M ** 2 - omega ** 2)
        resonant = detuning == 0
        if not resonant and detuning.is_zero is None:
            raise UnsupportedError(f"cannot decide whether frequency {M} equals {omega}",
                                   where="particular solution")
        top = J + 1 if resonant else J
        p = sp.symbols(f"p0:{top + 1}")
        q = sp.symbols(f"q0:{top + 1}")
        c, s = sp.cos(sp.expand(M * xi)), sp.sin(sp.expand(M * xi))   # the form expand() keeps
        ansatz = sum((p[m] * c + q[m] * s) * xi ** m for m in range(top + 1))
        unknowns = list(p) + list(q)
        if resonant:
            ansatz = ansatz.subs({p[0]: 0, q[0]: 0})   # homogeneous part fixed below
            unknowns = list(p[1:]) + list(q[1:])
        if M == 0:
            ansatz = ansatz.subs({q_: 0 for q_ in q})
            unknowns = list(p) if not resonant else list(p[1:])
        res = sp.expand(_apply(ansatz, xi, omega) - sum(polys.get(kd, 0) * (c if kd == "cos" else s)
                                                          for kd in ("cos", "sin")))
        eqs = []
        for trig in ((c, s) if M != 0 else (sp.Integer(1),)):
            part = res.coeff(trig) if trig != 1 else res
            eqs += sp.Poly(part, xi).all_coeffs()
        sol = sp.solve(eqs, unknowns, dict=True)
        if not sol:
            raise UnsupportedError(f"no particular solution for the frequency {M} part", where="particular solution")
        W += ansatz.subs(sol[0]).subs({u_: 0 for u_ in unknowns})
    W = sp.expand(W)
    W0 = W.subs(xi, 0)
    W = sp.expand(W - W0 * sp.cos(omega * xi))
    return W, sp.simplify(W.subs(xi, 1))
