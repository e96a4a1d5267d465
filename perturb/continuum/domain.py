"""Map the moving domain ``0 < x < l(t)`` to the fixed domain ``0 < xi < 1``, ``xi = x/l(t)``.

With ``u(x, t) = w(xi, t)`` the chain rule gives the two operator identities

    d/dx |_t = (1/l) d/dxi,        d/dt |_x = d/dt |_xi - xi (l'/l) d/dxi,

applied here literally (as SymPy differentiations of ``w(xi, t)``) to every term ``c_ij d^i_x d^j_t u``
of the scaled equation; coefficients depending on ``x`` are rewritten with ``x = xi l(t)``.  The
boundary conditions ``u(0,t) = u(l(t),t) = 0`` become ``w(0,t) = w(1,t) = 0``.
"""

from __future__ import annotations

import functools

import sympy as sp

from ..core.frozen import record
from .scaling import Scaled, linear_coefficients, pde_expression

__all__ = ["FixedDomain", "to_fixed_domain"]


@record
class FixedDomain:
    """``sum coeffs[(i,j)] d^i_xi d^j_t w = 0`` on ``0 < xi < 1`` (coefficients in xi, t, eps)."""

    xi: sp.Symbol
    t: sp.Symbol
    coeffs: tuple[tuple[tuple[int, int], sp.Expr], ...]
    length: sp.Expr
    generic: tuple[tuple[tuple[int, int], sp.Expr], ...] = ()   # in l, l', l'' and the c_ij (display)

    def equation(self, w: sp.Function) -> sp.Expr:
        return pde_expression(self.coeffs, w(self.xi, self.t), self.xi, self.t)


# cached by value (Scaled is a frozen record): the first- and second-order passes map the same problem, and
# the result is frozen
@functools.lru_cache(maxsize=32)
def to_fixed_domain(sc: Scaled) -> FixedDomain:
    """Apply ``xi = x/l(t)`` to the scaled problem (see the module docstring).

    The chain rule is applied with placeholder symbols for ``l, l', l''`` and for the scaled coefficients
    ``c_ij`` (so the rational simplification is done on small expressions); the actual ``l(t)`` and
    ``c_ij(x = xi l, t)`` are substituted afterwards.
    """
    xi = sp.Symbol("xi", real=True)
    t, ell = sc.s, sc.length
    w = sp.Function("w")(xi, t)
    lf = sp.Function("l")(t)
    L0, L1, L2 = sp.symbols("L0 L1 L2")
    Cs = {key: sp.Symbol(f"C_{key[0]}{key[1]}") for key, _ in sc.coeffs}

    def dx(f: sp.Expr) -> sp.Expr:
        return f.diff(xi) / lf

    def dt(f: sp.Expr) -> sp.Expr:
        return f.diff(t) - xi * lf.diff(t) / lf * f.diff(xi)

    total = sp.Integer(0)
    for (i, j), _ in sc.coeffs:
        f = w
        for _ in range(j):
            f = dt(f)
        for _ in range(i):
            f = dx(f)
        total += Cs[(i, j)] * f
    generic = {lf.diff(t, 2): L2, lf.diff(t): L1, lf: L0}
    raw = linear_coefficients(total, w, xi, t)
    actual = {L0: ell, L1: ell.diff(t), L2: ell.diff(t, 2)}
    actual.update({Cs[key]: c.subs(sc.X, xi * ell) for key, c in sc.coeffs})
    coeffs, shown = [], []
    show = {L0: sp.Symbol("l"), L1: sp.Symbol("l'"), L2: sp.Symbol("l''")}
    show.update({C: sp.Symbol(f"c_{{{key[0]}{key[1]}}}") for key, C in Cs.items()})
    for key, c in sorted(raw.items()):
        for old, new in generic.items():
            c = c.subs(old, new)
        c = sp.factor_terms(sp.cancel(c))
        if c != 0:
            coeffs.append((key, c.subs(actual)))
            shown.append((key, c.subs(show)))
    return FixedDomain(xi, t, tuple(coeffs), ell, tuple(shown))
