r"""The harmonic string to O(eps^2): the second-order chain (wider stencil) derived for a symbolic mode k.

The order equations (:mod:`perturb.continuum.timescales`) read ``w_n,T0T0 - w_n,xixi = -R_n``; the O(eps)
operator of the harmonic string has coefficients ``sin/cos(pi T0 + delta tau)`` (the length oscillates on
the fast time), so the forcing of a mode ``j`` reaches the fast harmonics ``z^{j-1}, z^j, z^{j+1}``
(``z = e^{i pi T0}``), each with its slow phase ``e^{i s delta tau}``.  :func:`chain_orders` (from the
pipeline's order equations; :func:`derive` from a spec) runs the shared order loop
:func:`perturb.core.loop.order_loop` with the strategy :class:`HarmonicChainOrders`:

1. **Order one, per source.**  With ``w_0 = A_j phi_j z^j`` (symbolic ``j``) the forcing splits as
   ``R_1 = sum_s f_{j,s}(xi) z^{j+s}``, ``s = -1, 0, 1``.  Each harmonic ``j + s`` is an eigenfrequency
   (mode ``j + s``), so its projection on ``phi_{j+s}`` is resonant: summed over the sources
   ``j = n - s`` of harmonic ``n`` it is the first-order chain (checked against the first-order engine)
   ``dA_n/dtau = p(n) e^{-i delta tau} A_{n+1} + q(n) e^{i delta tau} A_{n-1} + r(n) A_n``.
   The rest, ``f_{j,s} - (proj) phi_{j+s}``, is solved by :func:`perturb.core.particular.particular_solution`
   (``W'' + ((j+s) pi)^2 W = f``, ``W(0) = W(1) = 0``, closed form in xi for symbolic ``j``):
   ``w_1 = sum_j sum_s A_j e^{i s delta tau} P_{j,s}(xi) z^{j+s} + sum_n B_n phi_n z^n + c.c.``
   (``P_{1,-1}`` is the harmonic ``z^0``: ``W'' = f``, derived at ``j = 1`` as its own case).
2. **Order two at the harmonic z^k.**  The sources of ``z^k`` in ``R_2`` are ``A_{k-2} .. A_{k+2}`` (through
   ``w_1``'s harmonics ``k-1, k, k+1`` and the O(eps^2) operator's ``sin^2``) and ``B_{k-1}, B_k, B_{k+1}``;
   ``A'`` and ``A''`` are replaced by the first-order chain.  The projection on ``phi_k`` vanishes when

       dB_k/dtau = [first-order chain](B)_k + sum_{s=-2}^{2} c_s(k) e^{-i s delta tau} A_{k+s},

   for ``k >= 2`` (symbolic ``k``; ``A_0 = 0``).  Mode 1 is its own case: the harmonic ``z^0`` of ``w_1`` is
   real (``A_1`` and its conjugate), so row 1 also carries ``c_conj e^{2 i delta tau} conj(A_1)``.
3. **Reconstituted**, ``Ahat = A + eps B`` obeys ``dAhat/dtau = M_1 Ahat + eps M_2 Ahat`` to O(eps^2); the gauge
   ``Ahat_k = e^{i k delta tau} C_k`` (the first-order chain's) makes it constant-coefficient.

**Representation** (what keeps the derivation to seconds): the slow phases are integer powers of a symbol
``zeta = e^{i delta tau}`` (``d/dtau`` acts on them as ``i delta zeta d/dzeta``), never exponentials; the forcing
is never expanded as a whole: the O(eps) and O(eps^2) operators are tables of coefficients per fast harmonic
and derivative (:func:`operator_table`), applied to each source term for the one harmonic a row needs
(:func:`apply_table`); products are multiplied out term by term (:func:`_distribute`), xi-derivatives of the
polynomial x trigonometric parts term by term (:func:`_dxi`), and each coefficient of the chain is summed
in a sparse polynomial ring over ``QQ(i)`` on the least common multiple of its denominators, whose factors
are divided out exactly (:func:`_rational_sum`); the one display simplification, ``factor`` of each final
coefficient, is bounded (:func:`_display`).  The records are identical to those of the earlier derivation
by SymPy expressions (``tests/data/harmonic_second_order_reference.json``).

The shipped evaluator is generated code (``generated/vertical_string_harmonic.py``, ORDER 2: the records
printed by ``continuum/templates/string.j2``, summed by the runtime ``harmonic2.HarmonicField``, the free waves
of every mode by the first-order chain's Möbius flow).  :func:`evaluator` (a verification tool, numpy via
lambdify) solves the reconstituted chain by ``exp(tau G)`` outside the band ``|alpha| > 2`` with the free waves
truncated (their sup error decays like ``1/N``) and refuses inside it by name.  Measured
(``python benchmarks/second_order_harmonic.py``; alpha = 3, beta = mu = 1, 64 modes): slopes 2.03 (mode 1)
and 2.03 (a = (1, 0.5), b_3 = 2), err2/err1 = 0.06 and 0.13 at eps = 0.01.

The free waves of ``w_1`` (``B_n(0)`` for every ``n``) are fixed by the data: ``w_1(xi, 0) = 0`` and the
O(eps) velocity condition ``d_T0 w_1 + d_tau w_0 = V[w_0]`` at ``t = 0`` with ``V`` the O(eps) part of
``xi (dl/dt / l) d_xi`` (``u_t`` is prescribed at fixed ``x``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ..bases.dirichlet import DirichletBasis, dirichlet_basis
from ..core.fast_algebra import poly_trig_factors
from ..core.frozen import record
from ..core.loop import Secular, Unknown, order_loop
from ..core.particular import particular_solution
from ..core.steps import Steps, StepWriter
from ..errors import UnsupportedError
from .domain import to_fixed_domain
from .timescales import OrderEquations, introduce_timescales

__all__ = ["HarmonicChainOrders", "HarmonicSecondOrder", "chain_orders", "derive", "evaluator",
           "harmonic_parts", "steps"]

_A = sp.Function("A")
_Abar = sp.Function("Abar")
_B = sp.Function("B")

SHIFTS = (-1, 0, 1)
STENCIL = (-2, -1, 0, 1, 2)


_ZETA = sp.Dummy("zeta")      # e^{i delta tau}: slow phases are integer powers of it, never exponentials


def harmonic_parts(R: sp.Expr, T0: sp.Symbol, tau: sp.Symbol, delta: sp.Symbol, unit: sp.Expr = sp.pi,
                   *, keep_zeta: bool = False) -> dict[sp.Expr, sp.Expr]:
    """``{m: R_m}`` with ``R = sum_m R_m e^{i unit m T0}`` (``m`` an expression, e.g. ``k + 1``).

    Trigonometric functions of ``T0`` are rewritten as exponentials; each exponential becomes
    ``z^m zeta^n e^{rest}`` (``z = e^{i unit T0}``, ``zeta = e^{i delta tau}``) so that no exponential ends in
    a denominator; a term whose ``T0`` dependence is not exponential is refused by name.  ``keep_zeta``:
    the slow phases stay powers of the symbol ``_ZETA`` (a Laurent polynomial), else ``e^{i n delta tau}``.
    """
    z, zeta = sp.Dummy("z"), _ZETA

    def split(e):
        arg = sp.expand(e.args[0])
        cT = arg.coeff(T0)
        cd = arg.coeff(tau)
        rest = sp.expand(arg - cT * T0 - cd * tau)
        return z ** sp.expand(cT / (sp.I * unit)) * zeta ** sp.expand(cd / (sp.I * delta)) * sp.exp(rest)

    R = R.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(T0), lambda e: e.rewrite(sp.exp))
    R = R.replace(lambda e: isinstance(e, sp.exp) and (e.has(T0) or e.has(tau)), split)
    R = sp.expand(R, power_exp=False)
    out: dict[sp.Expr, sp.Expr] = {}

    def zexp(e: sp.Expr, term: sp.Expr) -> sp.Expr:
        m = sp.Integer(0)
        for f in sp.Mul.make_args(e):
            if not f.has(z):
                continue
            if f == z:
                m += 1
            elif isinstance(f, sp.Pow) and f.base == z:
                m += f.exp
            else:
                raise UnsupportedError(f"forcing term {term} is not harmonic in {T0}", where="second-order chain")
        return m

    for term in sp.Add.make_args(R):
        if term.has(T0):
            raise UnsupportedError(f"forcing term {term} is not harmonic in {T0}", where="second-order chain")
        n, d = sp.fraction(term)
        m = sp.expand(zexp(n, term) - (zexp(sp.factor_terms(d), term) if d.has(z) else 0))
        out[m] = out.get(m, 0) + term.subs(z, 1)
    if keep_zeta:
        return {m: sp.expand(v) for m, v in out.items()}
    return {m: sp.expand(sp.powsimp(v.subs(zeta, sp.exp(sp.I * delta * tau)))) for m, v in out.items()}


@record
class HarmonicSecondOrder:
    """Records of the harmonic string's O(eps^2) derivation (module docstring).

    ``chain1``: ``(p, q, r)`` of the first-order chain (functions of ``k``; ``p`` multiplies
    ``e^{-i delta tau} A_{k+1}``); ``P[(s)]``: ``P_{k,s}(xi)`` per unit ``A_k e^{i s delta tau}`` for symbolic
    ``k``; ``P_edge``: ``P_{1,-1}`` (the harmonic ``z^0``); ``c2[s]``: ``c_s(k)`` of the second-order chain
    (rows ``k >= 2``); ``c2_row1[s]``: row 1 (``s = 0, 1, 2``), ``c2_conj[s]``: the coefficient of
    ``e^{(2 + s) i delta tau} conj(A_{1+s})`` in row 1 (``s = 0, 1``); ``velocity``: ``V[w]`` at ``t = 0``
    in a placeholder ``Function('w')(xi)``; ``forcing1``: ``f_{k,s}(xi)`` per unit ``A_k e^{i s delta tau}``
    (the O(eps) forcing of harmonic ``k + s`` with ``dA_k/dtau`` replaced by the chain; appendix).
    """

    orders_eq: OrderEquations
    basis: DirichletBasis
    k: sp.Symbol
    delta: sp.Symbol
    chain1: tuple[sp.Expr, sp.Expr, sp.Expr]
    P: dict
    P_edge: sp.Expr
    c2: dict
    c2_row1: dict
    c2_conj: dict
    velocity: sp.Expr
    forcing1: dict | None = None


def _rational_sum(terms: list[sp.Expr]) -> sp.Expr:
    """``sum(terms)`` as one cancelled rational function, factored (display form).

    The numerators are grouped by denominator; each denominator is factored once (``factor_list``: the
    projections' and particular solutions' denominators are products of ``pi``, ``k`` and factors linear
    in ``k``), their least common multiple ``L`` is the product of the highest powers, and the numerator
    ``sum n_d L/d`` is built in a sparse polynomial ring over ``QQ(i)``; ``L``'s factors are then divided
    out of it while they divide exactly.  (A ``cancel`` of the SymPy sum expands every denominator
    product and takes minutes; a fraction field takes a multivariate gcd at every addition.)
    """
    terms = [t for t in terms if t != 0]
    if not terms:
        return sp.Integer(0)
    groups: dict = {}
    for t in terms:
        n, d = sp.fraction(t)
        groups[d] = groups.get(d, 0) + n
    dens = sorted(groups, key=sp.default_sort_key)
    lists = {d: _factors(d) for d in dens}
    if not all(c.is_Rational for c, _ in lists.values()):
        return _display(sp.cancel(sp.Add(*terms)))
    top: dict = {}
    for _, fl in lists.values():
        for f, e in fl:
            top[f] = max(top.get(f, 0), int(e))
    facs = sorted(top, key=sp.default_sort_key)
    Lc = functools.reduce(sp.ilcm, [int(sp.Rational(c).p) for c, _ in lists.values()], 1)
    gens = sorted(set().union(*(sp.sympify(groups[d]).free_symbols for d in dens), *(f.free_symbols for f in facs))
                  | {sp.pi}, key=sp.default_sort_key)
    R = sp.ring(gens, sp.QQ_I)[0]
    F = {f: R.from_expr(f) for f in facs}
    # the products of the factors in ZZ[gens] when they have integer coefficients (the same polynomials:
    # Gaussian-rational arithmetic is the slow part of building L/d), converted to R once per denominator
    Z = sp.ring(gens, sp.ZZ)[0]
    FZ = {f: Z.from_expr(f) for f in facs} if all(
        c.y == 0 and c.x.denominator == 1 for f in facs for c in F[f].values()) else None
    num = R.zero
    for d in dens:
        c, fl = lists[d]
        own = {f: int(e) for f, e in fl}
        if FZ is not None:
            prod = Z.one
            for f in facs:
                prod *= FZ[f] ** (top[f] - own.get(f, 0))
            mult = R(sp.Rational(Lc) / c) * prod.set_ring(R)
        else:
            mult = R(sp.Rational(Lc) / c)
            for f in facs:
                mult *= F[f] ** (top[f] - own.get(f, 0))
        num += R.from_expr(sp.expand(groups[d])) * mult
    den = sp.Integer(Lc)
    for f in facs:
        e = top[f]
        while e > 0 and num != 0:
            q, r = num.div(F[f])
            if r != 0:
                break
            num, e = q, e - 1
        den *= f ** e
    return _display(num.as_expr() / den)


def _factors(d: sp.Expr) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]]:
    """``(c, [(f, e), ...])`` with ``d = c prod f^e`` read off the product as it stands (``c`` the number
    part); the factors need not be irreducible: :func:`_display` cancels what is left."""
    c, fs = sp.Integer(1), {}
    for f in sp.Mul.make_args(d):
        base, e = f.as_base_exp()
        if base.is_number and not base.has(sp.pi, sp.I):
            c *= f
        elif e.is_Integer and e > 0:
            fs[base] = fs.get(base, 0) + int(e)
        else:
            return sp.nan, []
    return c, sorted(fs.items(), key=lambda fe: sp.default_sort_key(fe[0]))


def _display(e: sp.Expr, limit: int = 4000) -> sp.Expr:
    """``factor(e)`` for a rational function of moderate size; ``e`` itself above ``limit`` operations
    (a bounded display simplification: no step may hang)."""
    return sp.factor(e) if sp.count_ops(e) <= limit else e


def _coefficients(expr: sp.Expr, atoms: list, what: str = "the chain") -> list[sp.Expr]:
    """Coefficients of ``expr`` (linear) in the function atoms; refuse a remainder by name."""
    syms = [sp.Dummy(f"a{i}") for i in range(len(atoms))]
    e = _distribute(expr).xreplace(dict(zip(atoms, syms)))
    parts: dict = {y: [] for y in syms}
    rest = []
    for term in sp.Add.make_args(e):
        hit = [y for y in syms if term.has(y)]
        if len(hit) != 1:
            rest.append(term)
            continue
        if term.as_powers_dict().get(hit[0]) != 1:
            raise UnsupportedError(f"{what} is not linear in {atoms}", where="second-order chain")
        parts[hit[0]].append(term.xreplace({hit[0]: sp.Integer(1)}))
    if rest and _rational_sum(rest) != 0:
        raise UnsupportedError(f"{what} is not linear in {atoms}: remainder {sp.Add(*rest)}",
                               where="second-order chain")
    return [_rational_sum(parts[y]) for y in syms]


def _phase_free(c: sp.Expr, power: int, what: str) -> sp.Expr:
    """``c zeta^power``, refused by name unless it is free of the slow phase (a function of ``k``)."""
    out = c * _ZETA ** power
    if out.has(_ZETA):
        out = sp.cancel(sp.expand(out))
    out = sp.factor(out)
    if out.has(_ZETA):
        raise UnsupportedError(f"{what} = {out} depends on the slow time beyond the gauge e^{{i s delta tau}}",
                               where="second-order chain")
    return out


def _phase_symbol(oe: OrderEquations) -> sp.Symbol:
    """The detuning ``delta`` of the coefficients ``sin(pi T0 + delta tau)``."""
    tau, T0 = oe.scales.tau, oe.scales.T0
    rates = set()
    for e in oe.orders[1].atoms(sp.sin, sp.cos):
        if e.has(T0):
            arg = sp.expand(e.args[0])
            if sp.expand(arg.coeff(T0)) != sp.pi:
                raise UnsupportedError(f"coefficient {e}: the second-order chain is derived for the "
                                       "fast harmonic pi T0 (Omega = pi + eps delta)", where="second-order chain")
            rates.add(sp.expand(arg - sp.pi * T0).coeff(tau))
    if len(rates) != 1:
        raise UnsupportedError("the O(eps) operator has no single harmonic coefficient sin(pi T0 + delta tau)",
                               where="second-order chain")
    return rates.pop()


def operator_table(expr: sp.Expr, wf: sp.Expr, T0: sp.Symbol, tau: sp.Symbol, delta: sp.Symbol
                   ) -> tuple[tuple[int, int, int, sp.Expr, sp.Expr], ...]:
    """The part of ``expr`` linear in ``wf`` as ``((a, b, c, h, C), ...)``: the coefficient ``C(xi, zeta)``
    of ``z^h d_xi^a d_T0^b d_tau^c wf`` (``z = e^{i pi T0}``; ``C`` carries the slow phase ``zeta^h``,
    ``zeta = e^{i delta tau}`` the symbol ``_ZETA``).

    Applying it to ``X(tau) F(xi) z^m`` keeps only the harmonics wanted (:func:`apply_table`): the forcing is
    never expanded as a whole.
    """
    derivs = sorted({d for d in expr.atoms(sp.Derivative) if d.expr == wf}, key=sp.default_sort_key)
    atoms = derivs + ([wf] if expr.has(wf) else [])
    syms = [sp.Dummy(f"d{i}") for i in range(len(atoms))]
    e = sp.expand(expr.xreplace(dict(zip(derivs, syms[:len(derivs)]))).xreplace({wf: syms[-1]} if expr.has(wf) else {}))
    out = []
    for d, y in zip(atoms, syms):
        C = sp.expand(e.diff(y))
        if C == 0:
            continue
        if C.has(*syms) or C.has(wf):
            raise UnsupportedError("the order equation is not linear in the unknown", where="second-order chain")
        counts = dict(d.variable_count) if isinstance(d, sp.Derivative) else {}
        ab = [0, 0, 0]
        for v, n in counts.items():
            if v == T0:
                ab[1] = int(n)
            elif v == tau:
                ab[2] = int(n)
            else:
                ab[0] = int(n)
        for h, Ch in harmonic_parts(C, T0, tau, delta, keep_zeta=True).items():
            if not h.is_Integer:
                raise UnsupportedError(f"coefficient harmonic {h} is not an integer multiple of pi",
                                       where="second-order chain")
            out.append((ab[0], ab[1], ab[2], h, Ch))
    return tuple(out)


def _distribute(expr: sp.Expr) -> sp.Expr:
    """``expr`` as a flat sum of products (``expand(mul)`` by hand: each product of sums is multiplied
    out term by term, recursively; no other expansion hint runs, which is what makes ``expand`` slow on
    the forcing's thousands of terms)."""
    out = []
    for term in sp.Add.make_args(expr):
        factors = sp.Mul.make_args(term)
        sums = [f for f in factors if f.is_Add]
        if not sums:
            out.append(term)
            continue
        combos = [sp.Mul(*[f for f in factors if not f.is_Add])]
        for sm in sums:
            combos = [c * a for c in combos for a in sp.Add.make_args(sm)]
        for c in combos:
            if any(f.is_Add for f in sp.Mul.make_args(c)):
                out.extend(sp.Add.make_args(_distribute(c)))
            else:
                out.append(c)
    return sp.Add(*out)


def _dxi(expr: sp.Expr, xi: sp.Symbol) -> sp.Expr:
    """``d/dxi`` of a flat sum of ``c xi^m trig(M xi)`` terms, term by term without SymPy's derivative
    machinery (a term of another form falls back to ``diff``)."""
    out = []
    for term in sp.Add.make_args(expr):
        rest, m, trig, other = poly_trig_factors(term, xi)
        if other or len(trig) > 1:
            out.append(term.diff(xi))
            continue
        c = sp.Mul(*rest)
        M = sp.expand(trig[0].args[0] / xi) if trig else None
        if M is not None and M.has(xi):           # not trig(M xi): SymPy's derivative
            out.append(term.diff(xi))
            continue
        if m:
            out.append(c * m * xi ** (m - 1) * (trig[0] if trig else 1))
        if trig:
            g = trig[0]
            dg = sp.cos(g.args[0]) if isinstance(g, sp.sin) else -sp.sin(g.args[0])
            out.append(_distribute(c * M * xi ** m * dg))
    return sp.Add(*out)


def _dtau(e: sp.Expr, tau: sp.Symbol, delta: sp.Symbol) -> sp.Expr:
    """``d/dtau`` of an expression in ``A_j(tau)`` and the slow phase ``zeta = e^{i delta tau}``."""
    return e.diff(tau) + sp.I * delta * _ZETA * e.diff(_ZETA)


def apply_table(table, X: sp.Expr, F: sp.Expr, m: sp.Expr, target: sp.Expr, xi: sp.Symbol, tau: sp.Symbol,
                delta: sp.Symbol) -> sp.Expr:
    """The coefficient of ``z^target`` of the operator ``table`` applied to ``X(tau, zeta) F(xi) z^m``."""
    tot, dF = [], {}
    for a, b, c, h, C in table:
        if sp.expand(m + h - target) != 0:
            continue
        Xc = X
        for _ in range(c):
            Xc = _dtau(Xc, tau, delta)
        if a not in dF:
            dF[a] = F
            for _ in range(a):
                dF[a] = _dxi(dF[a], xi)
        tot.append(_distribute(C * (sp.I * sp.pi * m) ** b * Xc * dF[a]))
    return sp.Add(*tot)


def project_grouped(expr: sp.Expr, basis, k: sp.Expr, xi: sp.Symbol, k_min: int) -> sp.Expr:
    """``basis.project(expr, k)`` term-grouped: every distinct ``xi^m trig`` is integrated once."""
    groups: dict = {}
    for term in sp.Add.make_args(_distribute(expr)):
        xs, rest = [], []
        for f in sp.Mul.make_args(term):
            (xs if f.has(xi) else rest).append(f)
        key = sp.Mul(*xs)
        groups[key] = groups.get(key, 0) + sp.Mul(*rest)
    tot = [groups[key] * basis.project(key, k, k_min=k_min) for key in sorted(groups, key=sp.default_sort_key)]
    return _distribute(sp.Add(*tot))


@record
class _Order1:
    """The record of order one: the first-order chain ``(p, q, r)``, ``P_{k,s}``, ``P_{1,-1}``, ``f_{k,s}``."""

    chain: tuple[sp.Expr, sp.Expr, sp.Expr]
    P: dict
    P_edge: sp.Expr
    forcing: dict


@record
class _Forcing2:
    """The O(eps^2) forcing as operator tables (``L_2`` on ``w_0``, ``L_1`` on ``w_1``), applied per row."""

    on_w0: tuple
    on_w1: tuple
    order1: _Order1


class HarmonicChainOrders:
    """The harmonic string's stages of :func:`perturb.core.loop.order_loop` (an ``OrderStrategy``).

    Order 1: one symbolic source mode ``k``; its forcing splits into the harmonics ``k + s``, and the
    resonant part of the generic harmonic ``k`` collects the sources ``k, k + 1, k - 1`` (the unknown
    ``dA_k/dtau``).  Its particular solutions ``P_{k,s}`` (and ``P_{1,-1}`` at the harmonic ``z^0``).
    Order 2: two rows, the symbolic ``k`` (``k >= 3`` in the projections; the formula holds from
    ``k = 2``, where ``A_0 = 0``) and the integer row 1 (its conjugate terms); the unknown ``dB/dtau``.
    """

    def __init__(self, oe: OrderEquations, md: DirichletBasis, k: sp.Symbol, delta: sp.Symbol):
        self.oe, self.md, self.k, self.delta = oe, md, k, delta
        self.xi, self.tau, self.T0 = oe.xi, oe.scales.tau, oe.scales.T0
        self.D = sp.Symbol("D")            # the unknown slow derivative of each solvability condition
        self.w0f, self.w1f = oe.w[:2]
        self.T1 = operator_table(oe.orders[1], self.w0f, self.T0, self.tau, delta)
        if {h for *_, h, _ in self.T1} - set(SHIFTS):
            raise UnsupportedError("the O(eps) operator couples fast harmonics beyond +-1",
                                   where="second-order chain")

    def _apply(self, table, X, F, m, target):
        return apply_table(table, X, F, m, target, self.xi, self.tau, self.delta)

    # loop stage 1
    def forcing(self, n: int, lower: tuple):
        k = self.k
        if n == 1:      # per source A_k phi_k z^k: the harmonics z^{k+s}
            return {s: self._apply(self.T1, _A(k, self.tau), self.md.shape(k), k, sp.expand(k + s))
                    for s in SHIFTS}
        return _Forcing2(operator_table(self.oe.orders[2], self.w0f, self.T0, self.tau, self.delta),
                         operator_table(self.oe.orders[2], self.w1f, self.T0, self.tau, self.delta), lower[0])

    def modes(self, n: int):
        return (self.k,) if n == 1 else (self.k, sp.Integer(1))

    def chain(self, j: sp.Expr, p, amp=_A) -> sp.Expr:
        """Row ``j`` of the first-order chain applied to ``amp`` (``zeta`` the slow phase)."""
        p_, q_, r_ = p
        return (p_.subs(self.k, j) / _ZETA * amp(j + 1, self.tau) + q_.subs(self.k, j) * _ZETA * amp(j - 1, self.tau)
                + r_.subs(self.k, j) * amp(j, self.tau))

    # loop stage 2
    def resonant(self, n: int, R, mode) -> Secular:
        k, tau, md, D = self.k, self.tau, self.md, self.D
        if n == 1:
            dA = sp.Derivative(_A(k, tau), tau)
            proj = {s: sp.expand(md.project(R[s].subs(dA, D), k + s, k_min=1 if s >= 0 else 2)) for s in SHIFTS}
            # harmonic n = k: own projection (with dA_k/dtau) + source k+1 (s = -1) + source k-1 (s = +1)
            S = proj[0] + proj[-1].subs(k, k + 1) + proj[1].subs(k, k - 1)
            return Secular(S, Unknown(D, "dA_k/dtau", "the O(eps) solvability condition",
                                      where="second-order chain"), proj)
        order1 = R.order1
        if mode == 1:     # row 1 (integer): sources 1..3, the conjugate harmonic-0 part of w_1
            src = [sp.Integer(j) for j in (1, 2, 3)]
            f2 = self._reduce(self._secular(R, order1, sp.Integer(1), src, [sp.Integer(1), sp.Integer(2)]),
                              src, order1.chain)
            conj = self.chain(sp.Integer(1), order1.chain).xreplace({sp.I: -sp.I, _ZETA: 1 / _ZETA})
            conj = conj.subs(_A(2, tau), _Abar(2, tau)).subs(_A(1, tau), _Abar(1, tau)).subs(_A(0, tau), 0)
            f2 = f2.subs(sp.Derivative(_Abar(1, tau), tau), sp.expand(conj))
            f2 = f2.subs(_A(0, tau), 0).subs(_A(-1, tau), 0)
            kk, k_min = sp.Integer(1), 1
        else:             # rows k >= 3 symbolic (all sources k-2..k+2 are modes >= 1)
            src = [sp.expand(k + s) for s in STENCIL]
            f2 = self._reduce(self._secular(R, order1, k, src, [k - 1, k, k + 1]), src, order1.chain)
            kk, k_min = k, 3
        S2 = project_grouped(f2.xreplace({sp.Derivative(_B(kk, tau), tau): D}), md, kk, self.xi, k_min)
        return Secular(S2, Unknown(D, f"dB_{kk}/dtau", "the O(eps^2) solvability condition",
                                   where="second-order chain"))

    def _secular(self, R: _Forcing2, o1: _Order1, target, sources, bsources) -> sp.Expr:
        """The coefficient of ``z^target`` in ``R_2`` (sources ``A_j``, ``B_n``; ``zeta`` the slow phase)."""
        tau, md, k = self.tau, self.md, self.k
        tot = sp.Integer(0)
        for j in sources:
            edge = j == 1
            tot += self._apply(R.on_w0, _A(j, tau), md.shape(j), j, target)
            if edge:   # the conjugate of mode 1 reaches z^1 through the O(eps^2) operator's sin^2
                tot += self._apply(R.on_w0, _Abar(1, tau), md.shape(1), sp.Integer(-1), target)
            for s in SHIFTS:
                if edge and s == -1:
                    tot += self._apply(R.on_w1, _A(1, tau) / _ZETA, o1.P_edge, sp.Integer(0), target)
                    tot += self._apply(R.on_w1, _Abar(1, tau) * _ZETA, o1.P_edge.xreplace({sp.I: -sp.I}),
                                       sp.Integer(0), target)
                else:
                    tot += self._apply(R.on_w1, _A(j, tau) * _ZETA ** s, o1.P[s].subs(k, j), sp.expand(j + s),
                                       target)
        for n in bsources:
            tot += self._apply(R.on_w1, _B(n, tau), md.shape(n), n, target)
        return _distribute(tot)

    def _reduce(self, expr: sp.Expr, js, chain1) -> sp.Expr:
        """Replace A'' and A' by the first-order chain (A_j, j <= 0, vanish)."""
        tau = self.tau
        second = {sp.Derivative(_A(j, tau), (tau, 2)): sp.expand(_dtau(self.chain(j, chain1), tau, self.delta))
                  for j in js}
        expr = expr.xreplace(second)
        first = {sp.Derivative(_A(j, tau), tau): self.chain(j, chain1) for j in list(js) + [js[0] - 1, js[-1] + 1]}
        return _distribute(expr.xreplace(first))

    # loop stage 3 (solvability: D = -rest/a)
    def slow(self, n: int, mode, a: sp.Expr, rest: sp.Expr, secular: Secular) -> sp.Expr:
        return _distribute(-rest / a)

    # loop stage 4
    def particular(self, n: int, R, secular: tuple, slow: tuple, last: bool):
        if n == 2:
            return None   # w_2 is not needed: the approximation is to O(eps^2)
        k, tau, md, xi = self.k, self.tau, self.md, self.xi
        D1 = slow[0]
        cf = _coefficients(D1, [_A(k + 1, tau), _A(k - 1, tau), _A(k, tau)])
        p = _phase_free(cf[0], 1, "the first-order chain's coefficient of A_{k+1}")
        q = _phase_free(cf[1], -1, "the first-order chain's coefficient of A_{k-1}")
        r = _phase_free(cf[2], 0, "the first-order chain's diagonal")
        proj = secular[0].extra
        P, F = {}, {}
        for s in SHIFTS:   # particular solutions per source and shift (per unit A_k e^{i s delta tau})
            fs = R[s].subs(sp.Derivative(_A(k, tau), tau), 0)
            unit = _A(k, tau) * _ZETA ** s
            cproj = sp.cancel(sp.expand(proj[s].subs(self.D, 0) / unit))
            perp = sp.expand(sp.expand(fs / unit) - cproj * md.shape(k + s))
            if perp.has(tau) or perp.has(_ZETA):
                raise UnsupportedError(f"the order-one forcing at shift {s} is not A_k e^{{i s delta tau}} f(xi): "
                                       f"{perp}", where="second-order chain")
            W, W1 = particular_solution(perp, xi, md.frequency(k + s))
            if W1 != 0:
                raise UnsupportedError(f"the O(eps) particular solution misses w(1) = 0 by {W1}",
                                       where="second-order chain")
            P[s], F[s] = W, perp
        # the harmonic z^0 of source 1 (frequency 0: its own case)
        f_edge = self._apply(self.T1, _A(1, tau), md.shape(1), sp.Integer(1), sp.Integer(0))
        f_edge = sp.expand(f_edge / (_A(1, tau) / _ZETA))
        P_edge, W1e = particular_solution(f_edge, xi, sp.Integer(0))
        # frequency 0 is no eigenfrequency: the homogeneous solution xi fixes W(1) = 0
        P_edge = sp.expand(P_edge - W1e * xi)
        return _Order1((p, q, r), P, P_edge, F)

    # loop stage 5
    def record(self, n: int, R, secular: tuple, slow: tuple, particular):
        return particular if n == 1 else slow

    def row_coefficients(self, o1: _Order1, D2: sp.Expr, D21: sp.Expr) -> tuple[dict, dict, dict]:
        """``c_s(k)`` of the symbolic row and row 1's ``c_s``, conjugate coefficients (from ``dB/dtau``)."""
        k, tau = self.k, self.tau
        atoms = [_A(k + s, tau) for s in STENCIL] + [_B(k + s, tau) for s in SHIFTS]
        cf = dict(zip(atoms, _coefficients(D2, atoms, "the O(eps^2) solvability condition")))
        c2 = {s: _phase_free(cf[_A(k + s, tau)], s, f"c_{s}") for s in STENCIL}
        Bpart = sum(cf[_B(k + s, tau)] * _B(k + s, tau) for s in SHIFTS)
        if sp.cancel(sp.expand(Bpart - self.chain(k, o1.chain, _B))) != 0:
            raise UnsupportedError(f"the O(eps^2) condition gives dB/dtau = {Bpart} + ..., not the first-order "
                                   "chain of B", where="second-order chain")
        atoms1 = [_A(j, tau) for j in (1, 2, 3)] + [_Abar(j, tau) for j in (1, 2)] + [_B(j, tau) for j in (1, 2)]
        cf1 = dict(zip(atoms1, _coefficients(D21, atoms1, "row 1 of the O(eps^2) solvability condition")))
        row1 = {s: _phase_free(cf1[_A(1 + s, tau)], s, f"row 1's c_{s}") for s in (0, 1, 2)}
        conj = {s: _phase_free(cf1[_Abar(1 + s, tau)], -(2 + s), f"row 1's conjugate coefficient {s}")
                for s in (0, 1)}
        return c2, row1, conj


def chain_orders(oe: OrderEquations, eps: sp.Symbol) -> HarmonicSecondOrder:
    """The harmonic string's O(eps^2) records from its order equations (module docstring), through the
    shared :func:`perturb.core.loop.order_loop` with :class:`HarmonicChainOrders`."""
    ts = oe.scales
    T0, tau, xi = ts.T0, ts.tau, oe.xi
    if ts.rate != 1:
        raise UnsupportedError(f"fast time rate {ts.rate}: the second-order chain needs T0 = t",
                               where="second-order chain")
    md = dirichlet_basis(xi, T0, tau)
    k = sp.Symbol("k", integer=True, positive=True)
    delta = _phase_symbol(oe)
    strategy = HarmonicChainOrders(oe, md, k, delta)
    o1, (D2, D21) = order_loop(strategy, 2)
    c2, c2_row1, c2_conj = strategy.row_coefficients(o1, D2, D21)
    # O(eps) velocity operator at t = 0: the eps-part of xi (dl/dt)/l d_xi
    ell = oe.length
    dl = ell.diff(T0) + eps * ell.diff(tau)
    V = sp.expand(sp.series(xi * dl / ell, eps, 0, 2).removeO().coeff(eps)).subs({T0: 0, tau: 0})
    wph = sp.Function("w")(xi)
    phase = {_ZETA: sp.exp(sp.I * delta * tau)}
    p, q, r = o1.chain
    return HarmonicSecondOrder(oe, md, k, delta, (p, q, r), o1.P, sp.expand(o1.P_edge), c2, c2_row1, c2_conj,
                               sp.expand(V * wph.diff(xi)), {s: f.xreplace(phase) for s, f in o1.forcing.items()})


def derive(spec) -> HarmonicSecondOrder:
    """The harmonic string's O(eps^2) records (module docstring) from the spec (its own passes)."""
    fd = to_fixed_domain(spec.scaled())
    return chain_orders(introduce_timescales(fd, spec.eps, 2), spec.eps)


def steps(h: HarmonicSecondOrder) -> Steps:
    """The appendix steps of the harmonic string's O(eps^2) derivation: the O(eps) problem, its solution
    w_1 (particular parts and free waves), the O(eps^2) secular terms and the amplitude equations to
    O(eps^2) (the second-order chain, reconstituted)."""
    xi, tau, k, d = h.orders_eq.xi, h.orders_eq.scales.tau, h.k, h.delta
    e = sp.Symbol("epsilon")
    E = sp.exp(sp.I * d * tau)
    W = sp.Function("W")
    Ak = lambda j: sp.Function("A")(j, tau)
    Bk = lambda j: sp.Function("B")(j, tau)
    Ah = lambda j: sp.Function(r"\hat{A}")(j, tau)
    p, q, r = h.chain1
    chain = lambda f, j: (p.subs(k, j) / E * f(j + 1) + q.subs(k, j) * E * f(j - 1)
                          + r.subs(k, j) * f(j))
    w = StepWriter()
    problems = [sp.Eq(W(xi).diff(xi, 2) + ((k + s_) * sp.pi) ** 2 * W(xi), h.forcing1[s_]) for s_ in SHIFTS] \
        if h.forcing1 else []
    w.add(r"The $O(\varepsilon)$ problem",
          r"With $w_0 = \sum_k A_k(\tau)\sin(k\pi\xi)\, z^k + \mathrm{c.c.}$ ($z = e^{i\pi T_0}$) the "
          r"$O(\varepsilon)$ operator, whose coefficients oscillate as $\sin(\pi T_0 + \delta\tau)$, sends the "
          r"source mode $k$ to the fast harmonics $z^{k+s}$, $s = -1, 0, 1$, each with the slow phase "
          r"$e^{is\delta\tau}$. The part resonant with the mode $k + s$ is removed by the first-order chain "
          r"(summed over the sources of each harmonic); the rest, per unit $A_k e^{is\delta\tau}$, is the "
          r"forcing $f_{k,s}(\xi)$ of a two-point problem $W'' + ((k+s)\pi)^2 W = f_{k,s}$, "
          r"$W(0) = W(1) = 0$ (for $s = -1, 0, 1$ in turn):",
          sp.Eq(sp.Derivative(Ak(k), tau), chain(Ak, k)), *problems)
    w.add(r"The $O(\varepsilon)$ field $w_1$",
          r"Their particular solutions (undetermined coefficients for symbolic $k$, no $\sin((k+s)\pi\xi)$ "
          r"term), the harmonic $z^0$ of the source $k = 1$ ($W'' = f_{1,-1}$, $W = 0$ at both ends) and the "
          r"free waves $B_n$ of every mode: $w_1 = \sum_k\sum_s A_k e^{is\delta\tau} P_{k,s}(\xi)\, z^{k+s} + "
          r"\sum_n B_n \sin(n\pi\xi)\, z^n + \mathrm{c.c.}$ The free waves are fixed by the data: "
          r"$w_1(\xi, 0) = 0$ and $\partial_{T_0} w_1 + \partial_\tau w_0 = V[w_0]$ at $t = 0$, with $V$ the "
          r"$O(\varepsilon)$ part of $\xi\, (\dot l / l)\, \partial_\xi$ (the data are given at fixed $x$); "
          r"the sine data are incompatible with the moving end, so $B_n(0)$ decays like $1/n^2$ (a kink).",
          *[sp.Eq(sp.Function(f"P_{{k,{s_}}}")(xi), h.P[s_]) for s_ in SHIFTS],
          sp.Eq(sp.Function("P_{1,-1}")(xi), h.P_edge),
          sp.Eq(sp.Symbol("V[w]"), h.velocity))
    cs = [sp.Eq(sp.Function("c")(s_, k), h.c2[s_]) for s_ in STENCIL]
    sec = sum((h.c2[s_] * E ** (-s_) * Ak(k + s_) for s_ in STENCIL), sp.Integer(0))
    row1 = sum((h.c2_row1[s_] * E ** (-s_) * Ak(1 + s_) for s_ in (0, 1, 2)), sp.Integer(0)) + \
        sum((h.c2_conj[s_] * E ** (2 + s_) * sp.conjugate(Ak(1 + s_)) for s_ in (0, 1)), sp.Integer(0))
    w.add(r"Second-order secular terms",
          r"The $O(\varepsilon^2)$ forcing at the harmonic $z^k$ collects the sources $A_{k-2}, \dots, A_{k+2}$ "
          r"(through the harmonics of $w_1$ and the $\sin^2$ terms of the $O(\varepsilon^2)$ operator) and "
          r"$B_{k-1}, B_k, B_{k+1}$; with $A'$ and $A''$ replaced by the first-order chain, its projection on "
          r"$\sin k\pi\xi$ vanishes when (rows $k \ge 2$, symbolic $k$, $A_0 = 0$; row 1 is its own case: the "
          r"harmonic $z^0$ of $w_1$ is real, so row 1 also carries conjugate amplitudes)",
          sp.Eq(sp.Derivative(Bk(k), tau), chain(Bk, k) + sec), *cs,
          sp.Eq(sp.Derivative(Bk(1), tau), chain(Bk, sp.Integer(1)).subs(Bk(0), 0) + row1))
    hat = sum((h.c2[s_] * E ** (-s_) * Ah(k + s_) for s_ in STENCIL), sp.Integer(0))
    w.add(r"Amplitude equations to $O(\varepsilon^2)$",
          r"Reconstituted, $\hat A_k = A_k + \varepsilon B_k$ obeys the second-order chain to $O(\varepsilon^2)$ "
          r"on $\tau = O(1)$, with stencil $k \pm 2$ (the gauge $\hat A_k = e^{ik\delta\tau} C_k$ makes its "
          r"coefficients constant); row 1 as above with $A \to \hat A$. Its solution is truncated to the "
          r"modes that carry the data (outside the band $|\alpha| > 2$ the first-order chain keeps the energy "
          r"localised); the free waves, which fill every mode, move under the first-order chain by its exact "
          r"mode sum.",
          sp.Eq(sp.Derivative(Ah(k), tau), chain(Ah, k) + e * hat))
    growth = {s_: _degree_at_infinity(h.c2[s_], k) for s_ in STENCIL}
    top = max(growth.values())
    w.add(r"Inside the band",
          r"The second-order coefficients grow with the mode number: $c_s(k) = O(k^{d_s})$ as "
          r"$k \to \infty$ with " + ", ".join(rf"$d_{{{s_}}} = {growth[s_]}$" for s_ in STENCIL)
          + r" (their degrees in $k$). Inside the band $|\alpha| \le 2$ the first-order chain carries the "
          r"energy to modes $k \sim e^{2\lambda\tau}$, so its $O(\varepsilon)$ terms are of size "
          + (rf"$\varepsilon k^{{{top}}}$" if top != 1 else r"$\varepsilon k$")
          + r": there the expansion parameter is $\varepsilon e^{2\lambda\tau}$, not $\varepsilon$. The "
          r"second-order approximation is then $O(\varepsilon^2)$ on each fixed interval $\tau \le T$, with a "
          r"constant that grows with $T$ (as $e^{4\lambda T}$ when $d_s = 1$), not uniformly in $T$; the "
          r"order-2 evaluator answers outside the band only (inside it, \texttt{order=1}).")
    return w.steps


def _degree_at_infinity(expr: sp.Expr, k: sp.Symbol) -> int:
    """``d`` with ``expr = O(k^d)`` as ``k -> oo`` (degree of the numerator minus that of the denominator)."""
    num, den = sp.fraction(sp.together(expr))
    return int(sp.degree(sp.expand(num), k) - sp.degree(sp.expand(den), k))


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


class _Numbers:
    """The lambdified records of :class:`HarmonicSecondOrder` at one parameter point."""

    def __init__(self, spec, h: HarmonicSecondOrder, values: dict[str, float]):
        k, xi = h.k, h.orders_eq.xi
        syms = {}
        for prm in spec.parameters:
            v = values.get(prm.symbol.name, prm.default)
            if v is None or not np.isfinite(float(v)):
                raise UnsupportedError(f"parameter {prm.symbol.name} missing or not finite", where="evaluator")
            syms[prm.symbol] = float(v)
        self.delta = float(syms[h.delta])
        kf = lambda e: sp.lambdify(k, e.subs(syms), "numpy")
        self.chain = [kf(c) for c in h.chain1]
        self.c2 = {s: kf(c) for s, c in h.c2.items()}
        self.row1 = {s: complex(c.subs(syms)) for s, c in h.c2_row1.items()}
        self.conj = {s: complex(c.subs(syms)) for s, c in h.c2_conj.items()}
        self.P = {s: sp.lambdify((k, xi), P.subs(syms), "numpy") for s, P in h.P.items()}
        self.P_edge = sp.lambdify(xi, h.P_edge.subs(syms), "numpy")
        wph = sp.Function("w")(xi)
        self.V = sp.lambdify(xi, h.velocity.subs(syms).subs(wph.diff(xi), 1), "numpy")
        self.length = sp.lambdify((h.orders_eq.scales.T0, h.orders_eq.scales.tau, spec.eps),
                                  h.orders_eq.length.subs(syms), "numpy")
        # the chain parameter alpha = i r_1 / sqrt(-p_1 q_1) of the gauged first-order chain
        ev = lambda f, kk: complex(np.asarray(f(float(kk)), complex))
        p1 = ev(self.chain[0], 2) - ev(self.chain[0], 1)
        q1 = ev(self.chain[1], 2) - ev(self.chain[1], 1)
        r1 = ev(self.chain[2], 2) - ev(self.chain[2], 1) - 1j * self.delta
        self.alpha = float(np.real(1j * r1 / np.sqrt(-p1 * q1))) if p1 * q1 != 0 else np.inf

    def vec(self, f, N: int) -> np.ndarray:
        n = np.arange(1, N + 1, dtype=float)
        return np.broadcast_to(np.asarray(f(n), complex), (N,)).copy()


def _system(nb: _Numbers, a: np.ndarray, b: np.ndarray, N: int):
    """``(M1, M2, K2, A0, B0)`` on ``N`` modes (gauged: ``Ahat_k = e^{i k delta tau} C_k``)."""
    n = np.arange(1, N + 1)
    p, q, r = (nb.vec(f, N) for f in nb.chain)
    M1 = np.diag(r - 1j * n * nb.delta) + np.diag(p[:-1], 1) + np.diag(q[1:], -1)
    M2 = np.zeros((N, N), complex)
    rows = np.arange(N)
    for s, f in nb.c2.items():
        c = nb.vec(f, N)
        ok = (rows + s >= 0) & (rows + s < N)
        M2[rows[ok], rows[ok] + s] = c[ok]
    for s, c in nb.row1.items():
        if s < N:
            M2[0, s] = c
    K2 = np.zeros((N, N), complex)
    for s, c in nb.conj.items():
        if s < N:
            K2[0, s] = c
    aa = np.zeros(N)
    bb = np.zeros(N)
    aa[:len(a)], bb[:len(b)] = a, b
    A0 = aa / 2 - 1j * bb / (2 * n * np.pi)
    # the free waves of w_1: w_1(xi, 0) = 0 and d_T0 w_1 + d_tau w_0 = V[w_0] at t = 0
    nq = max(8 * N, 400)
    X, Wq = _gauss(nq)
    kk = n[:, None].astype(float)
    Xr = X[None, :]
    phi = np.sin(np.pi * kk * Xr)
    dphi = np.pi * kk * np.cos(np.pi * kk * Xr)
    live = np.nonzero(A0)[0]
    Ps = {s: np.zeros((N, nq), complex) for s in SHIFTS}
    for s in SHIFTS:
        Ps[s][live] = np.broadcast_to(nb.P[s](kk[live], Xr), (len(live), nq))
    if 0 in live:
        Ps[-1][0] = np.broadcast_to(nb.P_edge(X), (nq,))
    G = 2 * np.real(sum(A0[:, None] * Ps[s] for s in SHIFTS)).sum(axis=0)
    dA0 = M1 @ A0 + 1j * n * nb.delta * A0          # dA/dtau at tau = 0 (first-order chain, ungauged)
    Vw0 = np.broadcast_to(nb.V(X), (nq,)) * (2 * np.real(A0[:, None] * dphi)).sum(axis=0)
    dw0 = (2 * np.real(dA0[:, None] * phi)).sum(axis=0)
    dT = 2 * np.real(sum(A0[:, None] * 1j * np.pi * (kk + s) * Ps[s] for s in SHIFTS)).sum(axis=0)
    H = Vw0 - dw0 - dT
    B0 = -(phi * Wq) @ G - 1j * ((phi * Wq) @ H) / (n * np.pi)
    return M1, M2, K2, A0, B0


class _Flow:
    """``C(tau)`` of ``C' = M C + K conj(C)`` by the eigen-decomposition of its real form ``G``:
    ``y(tau) = V e^{tau Lambda} V^{-1} y(0)`` (checked: ``V Lambda V^{-1} = G``)."""

    def __init__(self, M, K, C0):
        G = np.block([[M.real + K.real, -M.imag + K.imag], [M.imag + K.imag, M.real - K.real]])
        lam, V = np.linalg.eig(G)
        Vi = np.linalg.inv(V)
        err = np.max(np.abs((V * lam) @ Vi - G)) / max(np.max(np.abs(G)), 1.0)
        if not err < 1e-8:
            raise UnsupportedError(f"the chain's matrix is not diagonalised to 1e-8 ({err:.1e})", where="evaluator")
        self.N, self.lam, self.V = M.shape[0], lam, V
        self.c0 = Vi @ np.concatenate([C0.real, C0.imag])

    def __call__(self, tau: np.ndarray) -> np.ndarray:
        Y = np.real(self.V @ (np.exp(np.outer(self.lam, tau)) * self.c0[:, None]))
        return Y[:self.N] + 1j * Y[self.N:]


def evaluator(spec, h: HarmonicSecondOrder, values: dict[str, float], a: Sequence[float], b: Sequence[float],
              *, modes: int | None = None, band: bool = False, max_modes: int = 1024
              ) -> Callable[..., np.ndarray]:
    r"""``u(x, t, eps, order=2)``: the harmonic string to O(eps^2) (numpy via lambdify; a verification tool).

    The reconstituted chain ``dAhat/dtau = M_1 Ahat + eps M_2 Ahat`` (gauge ``Ahat_k = e^{i k delta tau} C_k``:
    constant coefficients, row 1 with ``conj(C_1)``) is solved by ``exp(tau G)`` of its real form on
    ``k <= N``; ``C(0) = A(0) + eps B(0)`` with ``B_n(0)`` the free waves of ``w_1`` (projections of the
    data of ``w_1`` by Gauss quadrature); the field is ``sum_k 2 Re[Ahat_k z^k (phi_k + eps sum_s
    e^{i s delta tau} P_{k,s} z^s)]``.  ``order=1``: the first-order chain on the same modes, ``C(0) = A(0)``,
    no ``w_1``.

    The two parts are truncated separately: ``Ahat = Atilde + eps Btilde`` with ``Atilde(0) = A(0)`` under
    ``M_1 + eps M_2`` (localised outside the band) and ``Btilde(0) = B(0)`` (the free waves: every mode,
    ``|B_n| ~ 1/n^2``, the kink) under ``M_1`` alone -- ``eps M_2 Btilde`` is O(eps^2) for ``k << 1/eps``,
    and ``M_2``'s coefficients grow like ``k``, so applying it to the tail modes ``k >~ 1/eps`` would be
    outside the ordering; ``w_1``'s particular part is built on ``Atilde``.
    ``modes=None``: each ``N`` starts at ``max(32, 4 K)`` (``K`` the data's modes) and doubles until its field at
    the evaluated points changes by at most ``eps^2`` -- at most ``max_modes`` (the free waves converge like
    ``1/N``: that is the accuracy their truncation is held to, against second-order errors of 20-50 ``eps^2``); ``u.modes_used``
    (``(N_A, N_B)``) and ``u.change`` record the last call.  The truncated chain is the solution only outside the band,
    ``|alpha| > 2`` (the first-order chain's energy stays localised); inside it is refused unless
    ``band=True`` (then the convergence check decides, up to ``max_modes``).
    """
    nb = _Numbers(spec, h, values)
    if abs(nb.alpha) <= 2 and not band:
        raise UnsupportedError(
            f"alpha = {nb.alpha:.4g} is inside the band |alpha| <= 2: the first-order chain carries energy to "
            "ever higher modes, so the truncated second-order chain is not the solution", where="evaluator",
            hint="take |alpha| > 2, or band=True to try the truncation with its convergence check")
    a = np.asarray([float(x) for x in a])
    b = np.asarray([float(x) for x in b])
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise UnsupportedError("the data a, b must be finite", where="evaluator")
    K = max(len(a), len(b))
    systems: dict = {}

    def system(N):
        if N not in systems:
            systems[N] = _system(nb, a, b, N)
        return systems[N]

    flows: dict = {}

    def flow(eps_value: float, order: int, N: int, part: str) -> _Flow:
        key = (eps_value, order, N, part)
        if key not in flows:
            M1, M2, K2, A0, B0 = system(N)
            if part == "A":
                e2 = eps_value if order == 2 else 0.0
                flows[key] = _Flow(M1 + e2 * M2, e2 * K2, A0.astype(complex))
            else:
                flows[key] = _Flow(M1, 0 * K2, B0)
        return flows[key]

    def amplitudes(t, T, eps_value, fl):
        tt, inv = np.unique(t, return_inverse=True)
        n = np.arange(1, fl.N + 1)
        C = fl(eps_value * tt)[:, inv.ravel()]
        return (C * np.exp(1j * np.outer(n, nb.delta * T.ravel()))).reshape((fl.N,) + t.shape)

    def lead(Ah, t, X):
        n = np.arange(1, Ah.shape[0] + 1).reshape((-1,) + (1,) * t.ndim)
        return np.sum(2 * np.real(Ah * np.exp(1j * np.pi * n * t[None])) * np.sin(np.pi * n * X[None]), axis=0)

    def field_A(x, t, eps_value, order, N):
        T = eps_value * t
        X = x / nb.length(t, T, eps_value)
        Ah = amplitudes(t, T, eps_value, flow(eps_value, order, N, "A"))
        out = lead(Ah, t, X)
        if order == 2:
            for j in range(N):
                kj = j + 1
                if not np.max(np.abs(Ah[j])) > 1e-15 * np.max(np.abs(Ah)):
                    continue
                for s in SHIFTS:
                    Pv = nb.P_edge(X) if (kj == 1 and s == -1) else nb.P[s](float(kj), X)
                    out = out + eps_value * 2 * np.real(Ah[j] * np.exp(1j * s * nb.delta * T)
                                                        * np.exp(1j * np.pi * (kj + s) * t) * Pv)
        return out

    def field_B(x, t, eps_value, N):
        T = eps_value * t
        X = x / nb.length(t, T, eps_value)
        return eps_value * lead(amplitudes(t, T, eps_value, flow(eps_value, 2, N, "B")), t, X)

    def converged(f, N0, tol):
        N, cur = N0, f(N0)
        while True:
            if 2 * N > max_modes:
                raise UnsupportedError(f"the truncated chain did not converge to {tol:.1e} by {N} modes",
                                       where="evaluator", hint="raise max_modes, or the data are too rough")
            nxt = f(2 * N)
            change = float(np.max(np.abs(nxt - cur)))
            cur, N = nxt, 2 * N
            if change <= tol:
                return cur, N, change

    def u(x, t, eps_value: float, order: int = 2) -> np.ndarray:
        if order not in (1, 2):
            raise UnsupportedError(f"order {order}: orders 1 and 2 are derived", where="evaluator")
        if not (np.isfinite(eps_value) and eps_value > 0):
            raise UnsupportedError("eps must be finite and positive", where="evaluator")
        x, t = np.broadcast_arrays(np.asarray(x, float), np.asarray(t, float))
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(t))):
            raise UnsupportedError("x and t must be finite", where="evaluator")
        if modes is not None:
            if modes < K:
                raise UnsupportedError(f"modes = {modes} < the {K} modes of the data", where="evaluator")
            out = field_A(x, t, eps_value, order, int(modes))
            if order == 2:
                out = out + field_B(x, t, eps_value, int(modes))
            u.modes_used, u.change = (int(modes), int(modes)), None
            return out
        tol = eps_value ** 2
        out, NA, cA = converged(lambda N: field_A(x, t, eps_value, order, N), max(32, 4 * K), tol)
        NB, cB = 0, 0.0
        if order == 2:
            fB, NB, cB = converged(lambda N: field_B(x, t, eps_value, N), max(32, 4 * K), tol)
            out = out + fB
        u.modes_used, u.change = (NA, NB), cA + cB
        return out

    u.alpha = nb.alpha
    return u
