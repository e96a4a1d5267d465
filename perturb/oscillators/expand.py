"""Multiple scales: x_j = sum_n eps^n x_jn(T0, T1, ...),  d/dt = D0 + eps D1 + eps^2 D2 + ...

At O(1): D0^2 x_j0 + omega_j^2 x_j0 = -f_j0 (f_j0 a nonresonant hard forcing sum_k f_k e^{ikT0}, usually
0), so x_j0 = A_j e^{i omega_j T0} - sum_k f_k/(omega_j^2 - k^2) e^{ikT0} + cc.  At O(eps^n):

    D0^2 x_jn + omega_j^2 x_jn = R_jn = -[ sum_{a+b+c=n, c<n} D_a D_b x_jc + [eps^n] sum_p eps^p P_jp ],

with R_jn a Laurent polynomial in the fast exponentials (:mod:`.laurent`).  D_m (m >= 1) acts on a
coefficient by the chain rule  D_m f = sum_j (df/dA_j D_m A_j + df/dconj(A_j) D_m conj(A_j)) + df/dT_m,
with D_m A_j known from the solvability conditions of the orders below; at order n, D_n A_j is an unknown
that enters linearly through 2 D0 D_n x_j0.  Products of the series of x_j, x_j', x_j'' are memoised
coefficient by coefficient, so each product of Laurent polynomials is expanded once.

The expansion is the working state of the order loop (:func:`.secular.solve_orders` fills it order by
order); the loop then calls :meth:`Expansion.freeze`, after which it is a frozen record: ``x``, ``DA``,
``DAb`` and ``inv`` are read-only and any further change raises.
"""

from __future__ import annotations

import sympy as sp

from ..core.frozen import freeze
from . import laurent as L
from .normal import Normal


class Expansion:
    """The state of the multiple-scales expansion (order by order, see :meth:`secular.solve_orders`)."""

    def __init__(self, normal: Normal) -> None:
        self.nm = normal
        n = normal.n
        single = n == 1
        self.A = tuple(normal.fresh("A" if single else f"A_{j + 1}") for j in range(n))
        self.Ab = tuple(normal.fresh(r"\bar{A}" if single else rf"\bar{{A}}_{{{j + 1}}}") for j in range(n))
        self.swap = L.conj_map(zip(self.A, self.Ab))
        self.DA: dict[int, list[sp.Expr]] = {}
        self.DAb: dict[int, list[sp.Expr]] = {}
        self.inv: dict = {}                     # symbol -> 1/(omega^2 - k^2) (kept polynomial)
        self._inv_of: dict = {}
        self.x: list[list[dict]] = []
        for j in range(n):
            w = normal.omegas[j]
            x0 = {w: self.A[j], -w: self.Ab[j]}
            for k, f in normal.forcing[j].items() if normal.forcing else ():
                L.add_into(x0, k, -f * self.inverse(w**2 - k**2))
            self.x.append([x0])
        self._cache: dict = {}

    _frozen = False

    def __setattr__(self, name: str, value) -> None:
        if self._frozen:
            raise TypeError(f"the expansion is frozen: cannot set {name}")
        super().__setattr__(name, value)

    def freeze(self) -> Expansion:
        """Make this expansion a read-only record (after the last order) and return it."""
        self.x = freeze(self.x)
        self.DA, self.DAb = freeze(self.DA), freeze(self.DAb)
        self.inv, self._inv_of = freeze(self.inv), freeze(self._inv_of)
        self.swap = freeze(self.swap)
        self._cache = freeze({})
        self._frozen = True
        return self

    def inverse(self, den: sp.Expr) -> sp.Expr:
        """1/den; a symbolic sum den is replaced by a symbol (restored by :meth:`restore`), so that the
        coefficients stay polynomial and expand() never multiplies out denominators."""
        den = sp.expand(den)
        if not isinstance(den, sp.Add) or not den.free_symbols:
            return 1 / den
        if den not in self._inv_of:
            s = sp.Symbol(f"_inv{len(self.inv)}", real=True)
            self._inv_of[den] = s
            self.inv[s] = 1 / den
        return self._inv_of[den]

    def restore(self, expr: sp.Basic) -> sp.Basic:
        """Put the denominators replaced by :meth:`inverse` back."""
        return expr.xreplace(self.inv) if self.inv and isinstance(expr, sp.Basic) else expr

    # -- slow derivatives ---------------------------------------------------------------------------
    def D(self, m: int, term: dict) -> dict:
        """D_m applied to a Laurent polynomial (D_0 fast; D_m, m >= 1, by the chain rule)."""
        if m == 0:
            return L.d0(term)
        out: dict = {}
        T = self.nm.T[m]
        for k, c in term.items():
            parts = [L.expanded(L.diff(c, T))]
            for j in range(self.nm.n):
                ca, cb = L.diff(c, self.A[j]), L.diff(c, self.Ab[j])
                if ca != 0:
                    parts.append(L.distribute(L.expanded(ca), L.expanded(self.DA[m][j])))
                if cb != 0:
                    parts.append(L.distribute(L.expanded(cb), L.expanded(self.DAb[m][j])))
            L.add_into(out, k, sp.Add(*parts))
        return out

    # -- series of x, x', x'' -----------------------------------------------------------------------
    def coef(self, var: int, m: int) -> dict:
        """[eps^m] of variable ``var`` (0..n-1: x_j, n..2n-1: x_j', 2n..3n-1: x_j''); memoised."""
        key = ("v", var, m)
        if key in self._cache:
            return self._cache[key]
        n = self.nm.n
        j, kind = var % n, var // n
        if kind == 0:
            out = self.x[j][m]
        elif kind == 1:
            out = L.add(*(self.D(a, self.x[j][m - a]) for a in range(m + 1)))
        else:
            out = L.add(*(self.D(a, self.D(b, self.x[j][m - a - b]))
                          for a in range(m + 1) for b in range(m + 1 - a)))
        self._cache[key] = out
        return out

    def mono(self, exps: tuple[int, ...], m: int) -> dict:
        """[eps^m] of the monomial prod_v var_v^exps_v of the series; memoised."""
        key = ("m", exps, m)
        if key in self._cache:
            return self._cache[key]
        first = next((v for v, e in enumerate(exps) if e), None)
        if first is None:
            out = {sp.Integer(0): sp.Integer(1)} if m == 0 else {}
        else:
            rest = list(exps)
            rest[first] -= 1
            rest = tuple(rest)
            if not any(rest):
                out = self.coef(first, m)
            else:
                prods = []
                for i in range(m + 1):
                    a, b = self.coef(first, i), self.mono(rest, m - i)
                    if a and b:
                        prods.append(L.mul(a, b))
                out = L.add(*prods)
        self._cache[key] = out
        return out

    def rhs(self, n: int, unknowns: list[sp.Symbol], unknowns_b: list[sp.Symbol]) -> list[dict]:
        """R_jn of every equation, with D_n A_j = ``unknowns[j]`` (not yet known)."""
        self.DA[n], self.DAb[n] = list(unknowns), list(unknowns_b)
        out = []
        for j in range(self.nm.n):
            parts = []
            for a in range(n + 1):
                for b in range(n + 1 - a):
                    c = n - a - b
                    if c < n:
                        parts.append(self.D(a, self.D(b, self.x[j][c])))
            for p, terms in self.nm.pert[j].items():
                if p > n:
                    continue
                for coefL, exps in terms:
                    prod = self.mono(exps, n - p)
                    if prod:
                        parts.append(L.mul(coefL, prod))
            out.append(L.scale(L.add(*parts), -1))
        return out
