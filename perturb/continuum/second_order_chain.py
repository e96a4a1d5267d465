r"""The harmonic string to O(eps^2): the second-order chain (wider stencil) derived for a symbolic mode k.

The order equations (:mod:`perturb.continuum.timescales`) read ``w_n,T0T0 - w_n,xixi = -R_n``; the O(eps)
operator of the harmonic string has coefficients ``sin/cos(pi T0 + delta tau)`` (the length oscillates on
the fast time), so the forcing of a mode ``j`` reaches the fast harmonics ``z^{j-1}, z^j, z^{j+1}``
(``z = e^{i pi T0}``), each with its slow phase ``e^{i s delta tau}``.  :func:`derive` runs:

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

The free waves of ``w_1`` (``B_n(0)`` for every ``n``) are fixed by the data: ``w_1(xi, 0) = 0`` and the
O(eps) velocity condition ``d_T0 w_1 + d_tau w_0 = V[w_0]`` at ``t = 0`` with ``V`` the O(eps) part of
``xi (dl/dt / l) d_xi`` (``u_t`` is prescribed at fixed ``x``).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..bases.dirichlet import DirichletBasis, dirichlet_basis
from ..core.particular import particular_solution
from ..errors import UnsupportedError
from .domain import to_fixed_domain
from .timescales import OrderEquations, introduce_timescales

__all__ = ["HarmonicSecondOrder", "derive", "harmonic_parts"]

_A = sp.Function("A")
_Abar = sp.Function("Abar")
_B = sp.Function("B")

SHIFTS = (-1, 0, 1)
STENCIL = (-2, -1, 0, 1, 2)


def harmonic_parts(R: sp.Expr, T0: sp.Symbol, tau: sp.Symbol, delta: sp.Symbol, unit: sp.Expr = sp.pi
                   ) -> dict[sp.Expr, sp.Expr]:
    """``{m: R_m}`` with ``R = sum_m R_m e^{i unit m T0}`` (``m`` an expression, e.g. ``k + 1``).

    Trigonometric functions of ``T0`` are rewritten as exponentials; each exponential becomes
    ``z^m zeta^n e^{rest}`` (``z = e^{i unit T0}``, ``zeta = e^{i delta tau}``) so that no exponential ends in
    a denominator; a term whose ``T0`` dependence is not exponential is refused by name.
    """
    z, zeta = sp.Dummy("z"), sp.Dummy("zeta")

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
    return {m: sp.expand(sp.powsimp(v.subs(zeta, sp.exp(sp.I * delta * tau)))) for m, v in out.items()}


@dataclass(frozen=True)
class HarmonicSecondOrder:
    """Records of the harmonic string's O(eps^2) derivation (module docstring).

    ``chain1``: ``(p, q, r)`` of the first-order chain (functions of ``k``; ``p`` multiplies
    ``e^{-i delta tau} A_{k+1}``); ``P[(s)]``: ``P_{k,s}(xi)`` per unit ``A_k e^{i s delta tau}`` for symbolic
    ``k``; ``P_edge``: ``P_{1,-1}`` (the harmonic ``z^0``); ``c2[s]``: ``c_s(k)`` of the second-order chain
    (rows ``k >= 2``); ``c2_row1[s]``: row 1 (``s = 0, 1, 2``), ``c2_conj``: the coefficient of
    ``e^{2 i delta tau} conj(A_1)`` in row 1; ``velocity``: ``V[w]`` at ``t = 0`` in a placeholder
    ``Function('w')(xi)``.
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
    c2_conj: sp.Expr
    velocity: sp.Expr


def _coefficients(expr: sp.Expr, atoms: list, what: str = "the chain") -> list[sp.Expr]:
    """Coefficients of ``expr`` (linear) in the function atoms; refuse a remainder by name."""
    syms = [sp.Dummy(f"a{i}") for i in range(len(atoms))]
    e = sp.expand(expr).xreplace(dict(zip(atoms, syms)))
    cs = [sp.cancel(sp.expand(e.diff(y))) for y in syms]
    rest = sp.cancel(sp.expand(e - sum(c * y for c, y in zip(cs, syms))))
    if rest != 0 or any(c.has(*syms) for c in cs):
        raise UnsupportedError(f"{what} is not linear in {atoms}: remainder {rest}", where="second-order chain")
    return cs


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


def derive(spec) -> HarmonicSecondOrder:
    """The harmonic string's O(eps^2) records (module docstring)."""
    fd = to_fixed_domain(spec.scaled())
    oe = introduce_timescales(fd, spec.eps, 2)
    ts = oe.scales
    T0, tau, xi = ts.T0, ts.tau, oe.xi
    if ts.rate != 1:
        raise UnsupportedError(f"fast time rate {ts.rate}: the second-order chain needs T0 = t",
                               where="second-order chain")
    md = dirichlet_basis(xi, T0, tau)
    k = sp.Symbol("k", integer=True, positive=True)
    delta = _phase_symbol(oe)
    w0f, w1f, w2f = oe.w

    def R(n: int, w0=0, w1=0) -> sp.Expr:
        e = oe.orders[n].subs(w2f, 0) if n == 2 else oe.orders[n].subs(w1f, 0)
        e = e.subs({w0f: w0, w1f: w1} if n == 2 else {w0f: w0})
        return sp.expand(e.doit(), power_exp=False)

    E = lambda n: sp.exp(sp.I * sp.pi * n * T0)
    # 1. order one per source mode j = k
    R1 = harmonic_parts(R(1, _A(k, tau) * md.shape(k) * E(k)), T0, tau, delta)
    f1 = {s: R1.get(sp.expand(k + s), sp.Integer(0)) for s in SHIFTS}
    if set(R1) - {sp.expand(k + s) for s in SHIFTS}:
        raise UnsupportedError(f"order-one harmonics {sorted(R1, key=str)} beyond k-1..k+1",
                               where="second-order chain")
    Dp = sp.Symbol("D")
    proj = {s: sp.expand(md.project(f1[s].subs(sp.Derivative(_A(k, tau), tau), Dp), k + s,
                                    k_min=1 if s >= 0 else 2)) for s in SHIFTS}
    # harmonic n = k: own projection (with dA_k/dtau) + source k+1 (s = -1) + source k-1 (s = +1)
    S = proj[0] + proj[-1].subs(k, k + 1) + proj[1].subs(k, k - 1)
    a = S.coeff(Dp)
    rest = sp.expand(S - a * Dp)
    D1 = sp.expand(-rest / a)
    cf = _coefficients(D1, [_A(k + 1, tau), _A(k - 1, tau), _A(k, tau)])
    p = sp.factor(sp.simplify(cf[0] * sp.exp(sp.I * delta * tau)))
    q = sp.factor(sp.simplify(cf[1] * sp.exp(-sp.I * delta * tau)))
    r = sp.factor(sp.simplify(cf[2]))
    if any(c.has(tau) for c in (p, q, r)):
        raise UnsupportedError("the first-order chain's coefficients are not e^{-+i delta tau} times "
                               "functions of k", where="second-order chain")

    def chain(j: sp.Expr, amp=_A) -> sp.Expr:
        return (p.subs(k, j) * sp.exp(-sp.I * delta * tau) * amp(j + 1, tau)
                + q.subs(k, j) * sp.exp(sp.I * delta * tau) * amp(j - 1, tau) + r.subs(k, j) * amp(j, tau))

    # particular solutions per source and shift (per unit A_k e^{i s delta tau})
    P = {}
    for s in SHIFTS:
        fs = f1[s].subs(sp.Derivative(_A(k, tau), tau), 0)
        unit = _A(k, tau) * sp.exp(sp.I * s * delta * tau)
        cproj = sp.cancel(sp.expand(proj[s].subs(Dp, 0) / unit))
        perp = sp.expand(sp.powsimp(sp.expand(fs / unit)) - cproj * md.shape(k + s))
        if perp.has(tau):
            raise UnsupportedError(f"the order-one forcing at shift {s} is not A_k e^{{i s delta tau}} f(xi): {perp}",
                                   where="second-order chain")
        W, W1 = particular_solution(perp, xi, md.frequency(k + s))
        if sp.simplify(W1) != 0:
            raise UnsupportedError(f"the O(eps) particular solution misses w(1) = 0 by {W1}",
                                   where="second-order chain")
        P[s] = W
    # the harmonic z^0 of source 1 (frequency 0: its own case)
    f_edge = harmonic_parts(R(1, _A(1, tau) * md.shape(1) * E(1)), T0, tau, delta).get(sp.Integer(0), sp.Integer(0))
    f_edge = sp.expand(f_edge / (_A(1, tau) * sp.exp(-sp.I * delta * tau)))
    P_edge, W1e = particular_solution(f_edge, xi, sp.Integer(0))
    # frequency 0 is no eigenfrequency: the homogeneous solution xi fixes W(1) = 0
    P_edge = sp.expand(P_edge - W1e * xi)

    # 2. order two at harmonic z^k (rows k >= 2, symbolic) and z^1 (row 1)
    def w1_terms(j: sp.Expr, edge: bool):
        """w_1 parts of source j (all three shifts), the conjugate harmonic-0 part for j = 1."""
        out = []
        for s in SHIFTS:
            Pj = P_edge if (edge and s == -1) else P[s].subs(k, j)
            out.append(_A(j, tau) * sp.exp(sp.I * s * delta * tau) * Pj * E(j + s))
        if edge:
            conj = sp.expand(P_edge).xreplace({sp.I: -sp.I})
            out.append(_Abar(1, tau) * sp.exp(sp.I * delta * tau) * conj)
        return out

    def secular(target: sp.Expr, sources, bsources) -> sp.Expr:
        tot = sp.Integer(0)
        for j in sources:
            edge = j == 1
            tot += harmonic_parts(R(2, w0=_A(j, tau) * md.shape(j) * E(j)), T0, tau, delta).get(target, 0)
            if edge:   # the conjugate of mode 1 reaches z^1 through the O(eps^2) operator's sin^2
                tot += harmonic_parts(R(2, w0=_Abar(1, tau) * md.shape(1) * E(-1)), T0, tau, delta).get(target, 0)
            for term in w1_terms(j, edge):
                tot += harmonic_parts(R(2, w1=term), T0, tau, delta).get(target, 0)
        for n in bsources:
            tot += harmonic_parts(R(2, w1=_B(n, tau) * md.shape(n) * E(n)), T0, tau, delta).get(target, 0)
        return sp.expand(tot)

    def reduce(expr: sp.Expr, js) -> sp.Expr:
        """Replace A'' and A' by the first-order chain (A_j, j <= 0, vanish)."""
        for j in js:
            c1 = chain(j)
            expr = expr.subs(sp.Derivative(_A(j, tau), (tau, 2)), sp.expand(c1.diff(tau)))
        for j in list(js) + [js[0] - 1, js[-1] + 1]:
            expr = expr.subs(sp.Derivative(_A(j, tau), tau), chain(j))
        for j in list(js) + [js[0] - 1, js[-1] + 1]:
            expr = expr.subs(sp.Derivative(_A(j, tau), tau), chain(j))
        return sp.expand(expr)

    def solve_row(f2: sp.Expr, kk: sp.Expr, k_min: int) -> sp.Expr:
        S2 = sp.expand(md.project(f2.subs(sp.Derivative(_B(kk, tau), tau), Dp), kk, k_min=k_min))
        a2 = S2.coeff(Dp)
        return sp.expand(-(S2 - a2 * Dp) / a2)

    # rows k >= 3 symbolic (all sources k-2..k+2 are modes >= 1)
    src = [sp.expand(k + s) for s in STENCIL]
    f2 = reduce(secular(k, src, [k - 1, k, k + 1]), src)
    D2 = solve_row(f2, k, 3)
    atoms = [_A(k + s, tau) for s in STENCIL] + [_B(k + s, tau) for s in SHIFTS]
    cf = dict(zip(atoms, _coefficients(D2, atoms, "the O(eps^2) solvability condition")))
    c2 = {}
    for s in STENCIL:
        c = sp.cancel(sp.expand(cf[_A(k + s, tau)] * sp.exp(sp.I * s * delta * tau)))
        if c.has(tau):
            raise UnsupportedError(f"c_{s} = {c} depends on the slow time beyond e^{{-i s delta tau}}",
                                   where="second-order chain")
        c2[s] = sp.factor(c)
    Bpart = sum(cf[_B(k + s, tau)] * _B(k + s, tau) for s in SHIFTS)
    if sp.cancel(sp.expand(Bpart - chain(k, _B))) != 0:
        raise UnsupportedError(f"the O(eps^2) condition gives dB/dtau = {Bpart} + ..., not the first-order "
                               "chain of B", where="second-order chain")
    # row 1 (integer): sources 1..3, the conjugate harmonic-0 part of w_1
    src1 = [sp.Integer(j) for j in (1, 2, 3)]
    f21 = reduce(secular(sp.Integer(1), src1, [sp.Integer(1), sp.Integer(2)]), src1)
    f21 = f21.subs(sp.Derivative(_Abar(1, tau), tau),
                   sp.expand(chain(sp.Integer(1)).xreplace({sp.I: -sp.I}).subs(_A(2, tau), _Abar(2, tau))
                             .subs(_A(1, tau), _Abar(1, tau)).subs(_A(0, tau), 0)))
    f21 = f21.subs(_A(0, tau), 0).subs(_A(-1, tau), 0)
    D21 = solve_row(f21, sp.Integer(1), 1)
    atoms1 = [_A(j, tau) for j in (1, 2, 3)] + [_Abar(j, tau) for j in (1, 2)] + [_B(j, tau) for j in (1, 2)]
    cf1 = dict(zip(atoms1, _coefficients(D21, atoms1, "row 1 of the O(eps^2) solvability condition")))
    c2_row1 = {s: sp.factor(sp.cancel(sp.expand(cf1[_A(1 + s, tau)] * sp.exp(sp.I * s * delta * tau))))
               for s in (0, 1, 2)}
    c2_conj = {s: sp.factor(sp.cancel(sp.expand(cf1[_Abar(1 + s, tau)] * sp.exp(-(2 + s) * sp.I * delta * tau))))
               for s in (0, 1)}
    if any(c.has(tau) for c in list(c2_row1.values()) + list(c2_conj.values())):
        raise UnsupportedError("row 1 of the second-order chain has slow phases beyond the gauge",
                               where="second-order chain")
    # O(eps) velocity operator at t = 0: the eps-part of xi (dl/dt)/l d_xi
    ell, eps = oe.length, spec.eps
    dl = ell.diff(T0) + eps * ell.diff(tau)
    V = sp.expand(sp.series(xi * dl / ell, eps, 0, 2).removeO().coeff(eps)).subs({T0: 0, tau: 0})
    wph = sp.Function("w")(xi)
    return HarmonicSecondOrder(oe, md, k, delta, (p, q, r), P, sp.expand(P_edge), c2, c2_row1, c2_conj,
                               sp.expand(V * wph.diff(xi)))
