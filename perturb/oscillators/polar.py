"""Modulation equations: complex form, polar form, autonomous phases, Cartesian form.

Reconstitution: dA_j/dt = sum_m eps^m D_m A_j, i.e. in the slow time tau = eps t (T_m = eps^{m-1} tau)

    dA_j/dtau = F_j = D_1 A_j + eps D_2 A_j + ...

Polar form A_j = (a_j/2) e^{i beta_j}:  a_j' + i a_j beta_j' = 2 e^{-i beta_j} F_j, whose real and
imaginary parts give a_j' and beta_j'.  The phases theta = sum_j n_j beta_j + w tau of the terms left
(integer n_j, w from the detunings) are combined: a lattice basis gamma_r of them (integer linear
algebra) makes the system autonomous in (a_j, gamma_r); the phases not eliminated are quadratures.
Cartesian form A_j = (p_j + i q_j)/2 (regular at a_j = 0): p_j' = 2 Re F_j, q_j' = 2 Im F_j.
"""

from __future__ import annotations

import itertools
from dataclasses import field

import sympy as sp

from ..core.frozen import record
from . import laurent as L
from .expand import Expansion


@record
class Modulation:
    """The modulation equations in their forms (see the module docstring); a frozen record."""

    tau: sp.Symbol
    A: tuple
    Ab: tuple
    F: tuple                              # dA_j/dtau, in A, Ab, tau
    a: tuple
    beta: tuple
    da: tuple                             # a_j' (tau)
    dbeta: tuple                          # beta_j'
    p: tuple
    q: tuple
    dp: tuple
    dq: tuple
    gammas: tuple = ()                    # gamma symbols
    gamma_defs: tuple = ()                # gamma_r = theta_r(beta, tau)
    auto_states: tuple = ()               # (a..., gamma...) when an autonomous form exists
    auto_rhs: tuple = ()
    quadratures: tuple = ()               # (beta_j, rhs in a, gamma) for phases not eliminated
    autonomous: bool = True
    phases: tuple = field(default_factory=tuple)

    @property
    def free(self) -> bool:
        """No phase enters the polar equations: amplitudes decouple from phases (free oscillators)."""
        return not self.phases

    @property
    def linear(self) -> bool:
        """The complex modulation equations are linear and homogeneous in (A, conj A)."""
        syms = self.A + self.Ab
        for f in self.F:
            for term in sp.Add.make_args(sp.expand(f)):
                powers = term.as_powers_dict()           # a monomial: its degree in each amplitude
                if sum(powers.get(s, 0) for s in syms) != 1:
                    return False
        return True


def monomials(F: sp.Expr, A: tuple, Ab: tuple) -> list[tuple[sp.Expr, tuple, tuple, sp.Expr]]:
    """The terms of ``F`` (a sum of monomials) as ``(c, e, f, theta)``: ``c prod_k A_k^e_k conj(A_k)^f_k
    e^{i theta}`` with ``c`` free of the amplitudes and of exponentials (one pass over the factors)."""
    where = {s: (0, k) for k, s in enumerate(A)} | {s: (1, k) for k, s in enumerate(Ab)}
    n = len(A)
    out = []
    for term in sp.Add.make_args(F):
        e, f, coeff, theta = [0] * n, [0] * n, [], []
        for fac in sp.Mul.make_args(term):
            base, expo = (fac.base, fac.exp) if fac.is_Pow else (fac, sp.Integer(1))
            hit = where.get(base)
            if hit is not None and expo.is_Integer and expo > 0:
                (e if hit[0] == 0 else f)[hit[1]] += int(expo)
            elif isinstance(fac, sp.exp):
                theta.append(fac.args[0] / sp.I)
            elif fac.has(*A, *Ab) or fac.is_Pow and isinstance(base, sp.exp):
                raise AssertionError(f"modulation term {term} is not a monomial in the amplitudes")
            else:
                coeff.append(fac)
        out.append((sp.Mul(*coeff), tuple(e), tuple(f), sp.expand(sp.Add(*theta))))
    return out


def cartesian_power(e: tuple, f: tuple, p: tuple, q: tuple, cache: dict) -> list[sp.Expr]:
    """The monomials of prod_k ((p_k + i q_k)/2)^e_k ((p_k - i q_k)/2)^f_k, by the binomial theorem in
    integers (once per exponents): (p + i q)^e (p - i q)^f = sum_m i^m c_m p^{e+f-m} q^m with
    c_m = sum_{a+b=m} C(e,a) C(f,b) (-1)^b."""
    key = (e, f)
    if key in cache:
        return cache[key]
    from math import comb

    terms: dict = {(): 1}         # ((k, power of p_k, power of q_k), ...) -> integer coefficient
    for k in range(len(p)):
        ek, fk = e[k], f[k]
        if ek == 0 and fk == 0:
            continue
        one: dict = {}
        for a in range(ek + 1):
            for b in range(fk + 1):
                m = a + b
                one[m] = one.get(m, 0) + comb(ek, a) * comb(fk, b) * (-1) ** b
        new: dict = {}
        for mono, c in terms.items():
            for m, cm in one.items():
                if cm:
                    key2 = mono + ((k, ek + fk - m, m),)
                    new[key2] = new.get(key2, 0) + c * cm
        terms = new
    den = 2 ** (sum(e) + sum(f))
    out = []
    for mono, c in terms.items():
        if c == 0:
            continue
        m_total = sum(m for _, _, m in mono)
        unit = (sp.Integer(1), sp.I, sp.Integer(-1), -sp.I)[m_total % 4]
        facs = [p[k] ** a * q[k] ** m for k, a, m in mono]
        out.append(sp.Mul(sp.Rational(c, den), unit, *facs))
    cache[key] = out
    return out


def _expand_exp(F: sp.Expr) -> sp.Expr:
    """``F`` (a sum of monomials) expanded: as it is unless an exponential of a sum appears (expand writes
    exp(a + b) as exp(a) exp(b))."""
    for term in sp.Add.make_args(F):
        for fac in sp.Mul.make_args(term):
            if isinstance(fac, sp.exp) and fac.args[0].is_Add:
                return sp.expand(F)
    return F


def modulation(ex: Expansion) -> Modulation:
    """Build every form of the modulation equations from the solvability conditions.

    Every form is computed term by term from the complex form F_j = sum c A^e conj(A)^f e^{i theta}
    (kept with the denominators of :meth:`.expand.Expansion.inverse` as symbols, so that each ``c`` is a
    monomial): in polar form a term gives 2 c (a/2)^{|e|+|f|} e^{i((e - f).beta - beta_j + theta)}, whose
    real and imaginary parts are read off directly (:func:`.laurent.real_imag_terms`); in Cartesian form
    c times the expanded product of ((p_k +- i q_k)/2) powers.  The denominators are restored last."""
    nm = ex.nm
    eps, n, N = nm.spec.eps, nm.n, nm.order
    single = n == 1
    tau = nm.fresh("tau", real=True)
    slow = {nm.T[m]: eps ** (m - 1) * tau for m in range(1, N + 1)}
    F = tuple(_expand_exp(sp.Add(*[L.distribute(eps ** (m - 1), L.expanded(ex.DA[m][j]))
                                   for m in range(1, N + 1)]).xreplace(slow))
              for j in range(n))
    a = tuple(nm.fresh("a" if single else f"a_{j + 1}", nonnegative=True) for j in range(n))
    beta = tuple(nm.fresh("beta" if single else f"beta_{j + 1}", real=True) for j in range(n))
    p = tuple(nm.fresh("p" if single else f"p_{j + 1}", real=True) for j in range(n))
    q = tuple(nm.fresh("q" if single else f"q_{j + 1}", real=True) for j in range(n))
    da, dbeta, dp, dq = [], [], [], []
    cache: dict = {}
    for j in range(n):
        polar, cart = [], []
        for c, e, f, theta in monomials(F[j], ex.A, ex.Ab):
            deg = sum(e) + sum(f)
            phase = sp.expand(theta + sum(((e[k] - f[k]) * beta[k] for k in range(n)), sp.Integer(0)) - beta[j])
            amp = sp.Mul(*[(a[k] / 2) ** (e[k] + f[k]) for k in range(n)]) if deg else sp.Integer(1)
            polar.append((2 * c * amp, phase))
            cart += [(2 * c * m, theta) for m in cartesian_power(e, f, p, q, cache)]
        da.append(L.real_imag_terms(polar, imag=False)[0])
        dbeta.append(L.real_imag_terms([(cf / a[j], th) for cf, th in polar], real=False)[1])
        re, im = L.real_imag_terms(cart)
        dp.append(re)
        dq.append(im)
    r = ex.restore           # (without denominators to restore, every form is already expanded)
    F, da, dbeta, dp, dq = (tuple(sp.expand(r(e)) if ex.inv else e for e in group)
                            for group in (F, da, dbeta, dp, dq))
    return Modulation(tau, ex.A, ex.Ab, F, a, beta, da, dbeta, p, q, dp, dq,
                      **_autonomous(tau, a, beta, da, dbeta, nm))


def _generates(basis: list, vecs: list, independent: bool = False) -> bool:
    """Every phase of ``vecs`` is an integer combination of the phases of ``basis`` (``independent``: known
    to be linearly independent, else checked), their tau parts included."""
    B = sp.Matrix([b[1] for b in basis]).T
    if not independent and B.rank() < len(basis):
        return False
    for v in vecs:
        sol = B.solve_least_squares(sp.Matrix(v[1])) if B.shape[0] != B.shape[1] else B.solve(sp.Matrix(v[1]))
        if any(not c.is_integer for c in sol) or sp.expand(v[0] - sum(c * b[0] for c, b in zip(sol, basis))) != 0:
            return False
    return True


def _autonomous(tau, a, beta, da_, dbeta, nm) -> dict:
    """The phase combinations gamma_r that make the polar system autonomous: the Modulation fields
    ``phases, gammas, gamma_defs, auto_states, auto_rhs, quadratures, autonomous``."""
    thetas = set()
    for e in da_ + dbeta:
        thetas.update(L.trig_phases(e, beta + (tau,)))
    thetas = sorted(thetas, key=sp.default_sort_key)
    phases = tuple(thetas)
    if not thetas:
        return {"phases": phases, "auto_states": a, "auto_rhs": da_, "quadratures": tuple(zip(beta, dbeta))}
    not_autonomous = {"phases": phases, "autonomous": False}
    vecs = []
    for th in thetas:
        nvec = [th.coeff(b) for b in beta]
        w = sp.expand((th - sum(c * b for c, b in zip(nvec, beta))) / tau)
        if w.has(tau) or any(not c.is_integer for c in nvec) or all(c == 0 for c in nvec):
            return not_autonomous
        sign = 1
        lead = min(sp.Add.make_args(w), key=sp.default_sort_key).as_coeff_Mul()[0] if w != 0 else None
        if lead is not None:
            sign = 1 if lead > 0 else -1
        else:
            sign = 1 if next(c for c in nvec if c != 0) > 0 else -1
        vecs.append((sp.expand(sign * th), [sign * c for c in nvec], sp.expand(sign * w)))
    vecs.sort(key=lambda v: (sum(1 for c in v[1] if c != 0), sp.default_sort_key(v[0])))
    basis: list = []
    for v in vecs:
        M = sp.Matrix([b[1] for b in basis] + [v[1]])
        if M.rank() > len(basis):
            basis.append(v)
    if not _generates(basis, vecs, independent=True):
        # the first independent phases need not generate the others with integer coefficients (three
        # oscillators: beta_1 - 2 beta_2 and beta_1 - 2 beta_3 miss beta_2 - beta_3): the first set of as
        # many phases, in the same order, that does
        basis = next((list(c) for c in itertools.combinations(vecs, len(basis)) if _generates(list(c), vecs)),
                     None)
        if basis is None:
            return not_autonomous
    r = len(basis)
    gammas = tuple(nm.fresh("gamma" if r == 1 else f"gamma_{i + 1}", real=True) for i in range(r))
    pivots: list[int] = []
    for th, nvec, w in basis:
        cands = [j for j, c in enumerate(nvec) if c != 0 and j not in pivots]
        cands.sort(key=lambda j: (abs(nvec[j]) != 1, -j))
        pivots.append(cands[0])
    # gamma_r = N_r . beta + w_r tau solved for the pivot phases: N_P beta_P = gamma - w tau - N_rest beta_rest
    NP = sp.Matrix([[nvec[j] for j in pivots] for _, nvec, _ in basis])
    det = NP.det()
    if det != 0:
        inv = sp.Matrix([[1 / det]]) if NP.shape == (1, 1) else NP.inv()
        rhs = [g - sp.expand(th - sum((nvec[j] * beta[j] for j in pivots), sp.Integer(0)))
               for g, (th, nvec, _) in zip(gammas, basis)]
        sol = {beta[j]: sp.expand(sum((inv[i, r] * rhs[r] for r in range(len(rhs))), sp.Integer(0)))
               for i, j in enumerate(pivots)}
    else:
        sol = sp.solve([sp.Eq(g, b[0]) for g, b in zip(gammas, basis)], [beta[j] for j in pivots], dict=True)[0]
    da = tuple(L.expand_subs(e, sol) for e in da_)       # only the phases hold beta
    db = tuple(L.expand_subs(e, sol) for e in dbeta)
    if any(e.has(*beta, tau) for e in da + db):
        return not_autonomous
    dg = tuple(L.expand(sp.Add(*[L.product(c, db[j]) for j, c in enumerate(nvec) if c != 0], w))
               for _, nvec, w in basis)        # expand(sum_j c_j beta_j' + w): the rates are expanded sums
    return {"phases": phases, "gammas": gammas, "gamma_defs": tuple(b[0] for b in basis),
            "auto_states": a + gammas, "auto_rhs": da + dg,
            "quadratures": tuple((beta[j], db[j]) for j in range(len(beta)) if j not in pivots)}

