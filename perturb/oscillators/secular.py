"""Secular terms, solvability conditions and particular solutions, order by order.

A term c e^{ikT0} of R_jn is secular in equation j when its fast frequency equals omega_j at eps = 0 of
the detuning relations (k -> k_0 = omega_j exactly).  Then e^{ikT0} = e^{i omega_j T0} e^{i phi},
phi = (k - omega_j) T0 = sum_m s_m T_m a slow phase.  This one rule finds primary, super- and
subharmonic, parametric and internal resonances.  Solvability: the coefficient of e^{i omega_j T0}
vanishes; it is linear in D_n A_j (coefficient -2 i omega_j) and is solved for it.  Nonresonant terms
give the particular solution c/(omega_j^2 - k^2) e^{ikT0}; no homogeneous solution is added at higher
orders (Nayfeh's convention: A is the amplitude of the first harmonic).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..bases.finite import FiniteBasis, finite_basis
from ..core.frozen import freeze
from ..core.solvability import solve_for
from ..core.steps import StepWriter
from ..log import Derivation
from . import laurent as L
from .expand import Expansion


def _Eq(lhs, rhs):
    """An unevaluated equation for display (no equality test: that costs assumption queries)."""
    return sp.Eq(lhs, rhs, evaluate=False)


@dataclass(frozen=True)
class OrderResult:
    """What one order produced (a frozen record)."""

    n: int
    rhs: tuple[dict, ...]           # R_jn with D_n A substituted
    secular: tuple[sp.Expr, ...]    # coefficient of e^{i omega_j T0} (with D_n A unknown)
    DA: tuple[sp.Expr, ...]         # D_n A_j
    x: tuple[dict, ...] | None      # x_jn (None at the last order)


def laurent_expr(term: dict, T0: sp.Symbol, cc: bool = True) -> sp.Expr:
    """sum_k c_k e^{ikT0} for display.

    With ``cc`` (a real sum) one term of each conjugate pair is shown, followed by "+ cc", the complex
    conjugate of everything shown; the frequency-0 term therefore appears halved, so the display is exact.
    """
    out = sp.Integer(0)
    keys = sorted(term, key=lambda k: (L._sign_normal(k)[1] < 0, sp.default_sort_key(k)))
    shown = set()
    for k in keys:
        if cc and L.canon(-k) in shown:
            continue
        shown.add(k)
        out += (term[k] / 2 if cc and k == 0 else term[k]) * sp.exp(sp.I * k * T0)
    if cc and out != 0:
        out += sp.Symbol("cc")
    return out


def solve_orders(ex: Expansion, log: StepWriter | Derivation, basis: FiniteBasis | None = None
                 ) -> tuple[OrderResult, ...]:
    """Run orders 1..N: secular terms, solvability, particular solutions; the steps go to ``log``.

    ``ex`` is filled order by order and frozen at the end (:meth:`.expand.Expansion.freeze`); the leading
    frequencies come from ``basis`` (the trivial finite basis of the O(1) oscillators).
    """
    nm = ex.nm
    basis = basis if basis is not None else finite_basis(nm.omegas)
    N = nm.order
    T0 = nm.T[0]
    results = []
    for n in range(1, N + 1):
        d = [sp.Symbol(f"dA{n}_{j}") for j in range(nm.n)]
        db = [sp.Symbol(f"dAb{n}_{j}") for j in range(nm.n)]
        R = ex.rhs(n, d, db)
        dsym = [sp.Symbol(f"D_{{{n}}}A_{{{j + 1}}}" if nm.n > 1 else f"D_{{{n}}}A") for j in range(nm.n)]
        dbsym = [sp.Symbol(f"D_{{{n}}}" + (rf"\bar{{A}}_{{{j + 1}}}" if nm.n > 1 else r"\bar{A}")) for j in range(nm.n)]
        shown = dict(zip(d, dsym)) | dict(zip(db, dbsym))
        R_shown = [{k: ex.restore(c.xreplace(shown)) for k, c in Rj.items()} for Rj in R]
        secular, DA = [], []
        for j in range(nm.n):
            w = basis.frequency(j)
            wr = nm.reduce(w)
            S = sp.Integer(0)
            for k in L.sorted_keys(R[j]):
                if sp.expand(nm.reduce(k) - wr) == 0:
                    S += R[j][k] * sp.exp(sp.I * nm.detuned_phase(k - w))
            S = sp.expand(S)
            DA.append(solve_for(S, d[j], others=(*d, *db), what=f"solvability condition at order {n}",
                                label=f"D_{n}A_{j + 1}", where="equations"))
            secular.append(S)
        ex.DA[n] = DA
        ex.DAb[n] = [L.conjugate(e, ex.swap) for e in DA]
        sub = dict(zip(d, DA)) | dict(zip(db, ex.DAb[n]))
        R = [{k: sp.expand(c.xreplace(sub)) for k, c in Rj.items()} for Rj in R]
        R = [{k: c for k, c in Rj.items() if c != 0} for Rj in R]
        xn = None
        if n < N:
            xn = []
            for j in range(nm.n):
                w = basis.frequency(j)
                wr = nm.reduce(w)
                part: dict = {}
                for k, c in R[j].items():
                    kr = nm.reduce(k)
                    if sp.expand(kr - wr) == 0 or sp.expand(kr + wr) == 0:
                        continue
                    L.add_into(part, k, c * ex.inverse(w**2 - k**2))
                xn.append(part)
                ex.x[j].append(part)
        results.append(OrderResult(n, freeze(R), tuple(secular), tuple(DA), freeze(xn)))
        # the log
        eqs = []
        for j in range(nm.n):
            xn_f = sp.Function(f"x_{{{j + 1}{n}}}" if nm.n > 1 else f"x_{n}")(*nm.T[: n + 1])
            lhs = sp.Symbol(r"D_0^2") * xn_f + basis.frequency(j) ** 2 * xn_f
            eqs.append(_Eq(lhs, laurent_expr(R_shown[j], T0)))
        log.add(f"Order $\\varepsilon^{{{n}}}$", "The right-hand side, with the lower-order solutions "
                "substituted, as a sum of fast exponentials ($cc$: the complex conjugate of all terms shown).", *eqs)
        sec_eqs = []
        for j in range(nm.n):
            sec_eqs.append(_Eq(ex.restore(secular[j].xreplace(shown)), 0))
        log.add(f"Secular terms at order $\\varepsilon^{{{n}}}$",
                "Terms whose fast frequency equals the natural frequency (at $\\varepsilon=0$ of the detuning) "
                "produce secular growth; their coefficient must vanish (solvability).", *sec_eqs)
        log.add(f"Solvability at order $\\varepsilon^{{{n}}}$", "",
                *[_Eq(dsym[j], ex.restore(DA[j])) for j in range(nm.n)])
        if xn is not None:
            log.add(f"Particular solution at order $\\varepsilon^{{{n}}}$",
                    "Nonresonant terms $c\\,e^{ikT_0}$ give $c/(\\omega^2-k^2)\\,e^{ikT_0}$; no homogeneous part is "
                    "added (the amplitude $A$ is that of the first harmonic).",
                    *[_Eq(sp.Function(f"x_{{{j + 1}{n}}}" if nm.n > 1 else f"x_{n}")(*nm.T[: n + 1]),
                            ex.restore(laurent_expr(xn[j], T0))) for j in range(nm.n)])
    ex.freeze()
    return tuple(results)
