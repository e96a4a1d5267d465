"""Stability of the coupled branches (both amplitudes nonzero, e.g. the 1:2 saturation branch).

On a coupled branch (:func:`.steady._coupled_branches`) every amplitude is nonzero, so the polar
autonomous system (a_1, a_2, gamma_1, gamma_2)' = f is regular and its Jacobian J = df/d(a, gamma)
decides stability.  On the branch sin and cos of each phase are known functions of the amplitudes (the
branch's own (sin, cos), the second in terms of the first), so J is a function of the amplitudes alone:
with the saturated amplitude a_k at its value, of the other one, a_r (whose square is one of the
branch's roots).  The characteristic polynomial

    det(lambda I - J) = lambda^n + c_1 lambda^(n-1) + ... + c_n

is computed with a_k kept symbolic (exact polynomial arithmetic, DomainMatrix) and a_k^2 substituted
afterwards (J holds only even powers of a_k there; the coefficients are then rational in a_r^2).  By
Routh-Hurwitz the branch is asymptotically stable when every leading principal minor Delta_1, ...,
Delta_n of the Hurwitz matrix H_ij = c_{2i-j} (c_0 = 1, c_m = 0 outside 0..n) is positive; Delta_n =
c_n Delta_(n-1).  For the quartic: Delta_1 = c_1, Delta_2 = c_1 c_2 - c_3, Delta_3 = c_3 Delta_2 - c_1^2 c_4.
"""

from __future__ import annotations

import sympy as sp

from ..core.frozen import record

MAX_OPS = 3000
"""Jacobian entries larger than this (count_ops) are not turned into a characteristic polynomial."""


@record
class BranchStability:
    """J and its Routh-Hurwitz data on one coupled branch, as functions of ``other`` (a_r)."""

    other: sp.Symbol
    jacobian: sp.Matrix               # on the branch (a_k at its saturated value)
    charpoly: tuple                   # (c_1, ..., c_n)
    hurwitz: tuple                    # (Delta_1, ..., Delta_n)


def analyse(nm, mod, coupled_branches: tuple, notes: list) -> tuple:
    """A :class:`BranchStability` per coupled branch (module docstring)."""
    from sympy.polys.matrices import DomainMatrix

    from .steady import _natural_dep, _truncated

    out = []
    dep = _natural_dep(nm)
    eps = nm.spec.eps
    rhs = [_truncated(e, dep, eps, 0) for e in mod.auto_rhs]
    J = sp.Matrix(rhs).jacobian(sp.Matrix(mod.auto_states))
    for cb in coupled_branches:
        (g1, s1, c1), (g2, s2, c2) = cb.phase_sin_cos
        first = {sp.sin(g1): s1, sp.cos(g1): c1}
        second = {sp.sin(g2): s2.xreplace(first), sp.cos(g2): c2.xreplace(first)}
        Jb = J.xreplace(first).xreplace(second)
        if Jb.has(*mod.gammas) or any(sp.count_ops(e) > MAX_OPS for e in Jb):
            notes.append("coupled branch: its Jacobian keeps a phase or is too large; no stability")
            continue
        try:
            dM = DomainMatrix.from_Matrix(Jb)
            cp = dM.charpoly()
            sq = dM.domain.from_sympy(sp.expand(cb.fixed_value**2))
        except (sp.PolynomialError, sp.CoercionFailed, ValueError, NotImplementedError):
            notes.append("coupled branch: no exact characteristic polynomial; no stability")
            continue
        if not dM.domain.is_FractionField or cb.fixed not in dM.domain.symbols:
            notes.append("coupled branch: Jacobian not rational in the saturated amplitude; no stability")
            continue
        coeffs = [_even_substitute(c, cb.fixed, sq) for c in cp[1:]]
        if any(c is None for c in coeffs):
            notes.append("coupled branch: odd powers of the saturated amplitude in the Jacobian; no stability")
            continue
        n = len(coeffs)
        K = dM.domain
        cc = [K.one] + coeffs

        def c_(m: int, cc=cc, n=n, K=K):
            return cc[m] if 0 <= m <= n else K.zero

        minors = []
        for k in range(1, n):
            H = DomainMatrix([[c_(2 * (i + 1) - (j + 1)) for j in range(k)] for i in range(k)], (k, k), K)
            minors.append(H.det())
        minors.append(coeffs[-1] * minors[-1] if minors else coeffs[-1])
        Jout = Jb.xreplace({cb.fixed: cb.fixed_value})
        out.append(BranchStability(cb.other, Jout, tuple(sp.expand(c.as_expr()) for c in coeffs),
                                   tuple(sp.expand(m.as_expr()) for m in minors)))
    return tuple(out)


def _even_substitute(c, x: sp.Symbol, sq):
    """The field element ``c`` (rational in x, only even powers of x) at x^2 = ``sq``; None otherwise.
    Numerator and denominator N(x^2) = sum_k n_k x^(2k) become sum_k n_k s_n^k s_d^(K-k) / s_d^K with
    sq = s_n/s_d (ring arithmetic; one normalisation at the end)."""
    ring = sq.field.ring
    idx = list(ring.symbols).index(x)
    sn, sd = sq.numer, sq.denom

    def sub(p):
        groups: dict = {}
        for mon, co in p.terms():
            if mon[idx] % 2:
                return None
            groups.setdefault(mon[idx] // 2, []).append((mon[:idx] + (0,) + mon[idx + 1:], co))
        top = max(groups)
        acc = ring.zero
        for k, terms in groups.items():
            acc += ring(dict(terms)) * sn**k * sd ** (top - k)
        return acc, top

    num, den = sub(ring(c.numer)), sub(ring(c.denom))
    if num is None or den is None:
        return None
    (nn, kn), (dd, kd) = num, den
    return sq.field(nn * sd**kd) / sq.field(dd * sd**kn)


def _Eq(lhs, rhs):
    return sp.Eq(lhs, rhs, evaluate=False)


def branch_stability_blocks(c) -> None:
    """``coupled_branch_jacobian(a_r)`` (J on the branch), ``coupled_branch_stability(a_r)``
    (c_1..c_n and the Hurwitz minors) and one appendix step (``c``: the IR builder's context)."""
    st, fix, log = c.res.steady, c.fix, c.res.log
    for bs in getattr(st, "branch_stability", ()):
        a = bs.other
        args = ((str(a), a),)
        n = len(bs.charpoly)
        c.add("expr", "coupled_branch_jacobian", f"Jacobian of the autonomous polar modulation equations on "
              f"the coupled branch, as a function of {a} (pass the square root of one of the branch's "
              f"{a}^2); its eigenvalues decide the branch's stability.", args=args,
              outputs=(bs.jacobian.applyfunc(fix),), output_names=("J",))
        c.add("expr", "coupled_branch_stability", f"Coefficients c_1..c_{n} of the characteristic polynomial of "
              f"the Jacobian on the coupled branch at amplitude {a}, and the Hurwitz minors Delta_1..Delta_{n} "
              "(stable when every minor is positive).", args=args,
              outputs=tuple(fix(e) for e in bs.charpoly + bs.hurwitz),
              output_names=tuple(f"c_{i + 1}" for i in range(n)) + tuple(f"hurwitz_{i + 1}" for i in range(n)))
        lam = sp.Symbol("lambda")
        cs = [sp.Integer(1)] + [sp.Symbol(f"c_{i + 1}") for i in range(n)]
        poly = lam**n + sum((cs[i + 1] * lam ** (n - i - 1) for i in range(n)), sp.Integer(0))
        H = sp.Matrix([[cs[2 * i + 1 - j] if 0 <= 2 * i + 1 - j <= n else 0 for j in range(n)] for i in range(n)])
        minors = [sp.expand(H[:k, :k].det(method="berkowitz")) for k in range(1, n)]
        log.add("Stability of the coupled branch", "On the branch every amplitude is nonzero and the polar "
                "Jacobian is regular; with the sine and cosine of each phase from the branch it depends on "
                f"${sp.latex(a)}$ alone.  Its characteristic polynomial is ${sp.latex(poly)}$; by "
                "Routh--Hurwitz the branch is stable when every minor $\\Delta_k$ is positive.",
                *[_Eq(sp.Symbol(f"c_{i + 1}"), e) for i, e in enumerate(bs.charpoly)],
                *[_Eq(sp.Symbol(f"Delta_{i + 1}"), e) for i, e in enumerate(minors)],
                _Eq(sp.Symbol(f"Delta_{n}"), sp.Symbol(f"c_{n}") * sp.Symbol(f"Delta_{n - 1}")))
