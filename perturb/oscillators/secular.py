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

import sympy as sp

from ..bases.finite import FiniteBasis, finite_basis
from ..core.frozen import freeze, record
from ..core.loop import Secular, Unknown, order_loop
from ..core.steps import StepWriter
from ..log import Derivation
from . import laurent as L
from .expand import Expansion


def _Eq(lhs, rhs):
    """An unevaluated equation for display (no equality test: that costs assumption queries)."""
    return sp.Eq(lhs, rhs, evaluate=False)


@record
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


class MultipleScalesOrders:
    """The oscillators' pieces of the shared order loop (:func:`perturb.core.loop.order_loop`).

    Forcing: ``R_jn`` of :meth:`.expand.Expansion.rhs`, a Laurent polynomial in ``e^{ikT0}`` with the
    unknown ``D_n A_j``; resonant part of mode ``j``: the terms with ``k -> omega_j`` at eps = 0 of the
    detuning (the harmonic split; the finite basis' "projection" is the component ``j``); particular
    solution: the Laurent division ``c/(omega_j^2 - k^2)``; record: an :class:`OrderResult` and the
    order's steps in ``log``.  ``ex`` is the working state, filled order by order.
    """

    def __init__(self, ex: Expansion, log: StepWriter | Derivation, basis: FiniteBasis) -> None:
        self.ex, self.log, self.basis, self.nm = ex, log, basis, ex.nm

    def modes(self, n: int) -> range:
        return range(self.nm.n)

    def forcing(self, n: int, lower: tuple) -> dict:
        nm = self.nm
        d = [sp.Symbol(f"dA{n}_{j}") for j in range(nm.n)]
        db = [sp.Symbol(f"dAb{n}_{j}") for j in range(nm.n)]
        return {"R": self.ex.rhs(n, d, db), "d": d, "db": db}

    def resonant(self, n: int, F: dict, j: int) -> Secular:
        nm, R, d, db = self.nm, F["R"], F["d"], F["db"]
        w = self.basis.frequency(j)
        wr = nm.reduce(w)
        S = []
        for k in L.sorted_keys(R[j]):
            if sp.expand(nm.reduce(k) - wr) == 0:        # expand(sum of R_k e^{i phase}), term by term
                S.append(L.product(R[j][k], sp.exp(sp.I * nm.detuned_phase(k - w))))
        return Secular(sp.Add(*S), Unknown(d[j], f"D_{n}A_{j + 1}", f"solvability condition at order {n}",
                                            others=(*d, *db), where="equations"))

    def slow(self, n: int, j: int, a: sp.Expr, rest: sp.Expr, secular: Secular) -> sp.Expr:
        return L.product(-1 / a, rest)       # expand(-rest/a), term by term

    def particular(self, n: int, F: dict, secular: tuple, DA: tuple, last: bool):
        ex, nm = self.ex, self.nm
        ex.DA[n] = list(DA)
        ex.DAb[n] = [L.conjugate(e, ex.swap) for e in DA]
        sub = dict(zip(F["d"], DA)) | dict(zip(F["db"], ex.DAb[n]))
        R = [{k: L.expand_xreplace(c, sub) for k, c in Rj.items()} for Rj in F["R"]]
        R = [{k: c for k, c in Rj.items() if c != 0} for Rj in R]
        if last:
            return R, None
        xn = []
        for j in range(nm.n):
            w = self.basis.frequency(j)
            wr = nm.reduce(w)
            part: dict = {}
            for k, c in R[j].items():
                kr = nm.reduce(k)
                if sp.expand(kr - wr) == 0 or sp.expand(kr + wr) == 0:
                    continue
                L.add_into(part, k, c * ex.inverse(w**2 - k**2))
            xn.append(part)
            ex.x[j].append(part)
        return R, xn

    def record(self, n: int, F: dict, secular: tuple, DA: tuple, particular) -> OrderResult:
        ex, nm, basis, log = self.ex, self.nm, self.basis, self.log
        R, xn = particular
        T0 = nm.T[0]
        d, db = F["d"], F["db"]
        dsym = [sp.Symbol(f"D_{{{n}}}A_{{{j + 1}}}" if nm.n > 1 else f"D_{{{n}}}A") for j in range(nm.n)]
        dbsym = [sp.Symbol(f"D_{{{n}}}" + (rf"\bar{{A}}_{{{j + 1}}}" if nm.n > 1 else r"\bar{A}"))
                 for j in range(nm.n)]
        shown = dict(zip(d, dsym)) | dict(zip(db, dbsym))
        R_shown = [{k: ex.restore(c.xreplace(shown)) for k, c in Rj.items()} for Rj in F["R"]]
        S = tuple(s.condition for s in secular)
        eqs = []
        for j in range(nm.n):
            xn_f = sp.Function(f"x_{{{j + 1}{n}}}" if nm.n > 1 else f"x_{n}")(*nm.T[: n + 1])
            lhs = sp.Symbol(r"D_0^2") * xn_f + basis.frequency(j) ** 2 * xn_f
            eqs.append(_Eq(lhs, laurent_expr(R_shown[j], T0)))
        log.add(f"Order $\\varepsilon^{{{n}}}$", "The right-hand side, with the lower-order solutions "
                "substituted, as a sum of fast exponentials ($cc$: the complex conjugate of all terms shown).", *eqs)
        log.add(f"Secular terms at order $\\varepsilon^{{{n}}}$",
                "Terms whose fast frequency equals the natural frequency (at $\\varepsilon=0$ of the detuning) "
                "produce secular growth; their coefficient must vanish (solvability).",
                *[_Eq(ex.restore(S[j].xreplace(shown)), 0) for j in range(nm.n)])
        log.add(f"Solvability at order $\\varepsilon^{{{n}}}$", "",
                *[_Eq(dsym[j], ex.restore(DA[j])) for j in range(nm.n)])
        if xn is not None:
            log.add(f"Particular solution at order $\\varepsilon^{{{n}}}$",
                    "Nonresonant terms $c\\,e^{ikT_0}$ give $c/(\\omega^2-k^2)\\,e^{ikT_0}$; no homogeneous part is "
                    "added (the amplitude $A$ is that of the first harmonic).",
                    *[_Eq(sp.Function(f"x_{{{j + 1}{n}}}" if nm.n > 1 else f"x_{n}")(*nm.T[: n + 1]),
                          ex.restore(laurent_expr(xn[j], T0))) for j in range(nm.n)])
        return OrderResult(n, freeze(R), S, tuple(DA), freeze(xn))


def solve_orders(ex: Expansion, log: StepWriter | Derivation, basis: FiniteBasis | None = None
                 ) -> tuple[OrderResult, ...]:
    """Run orders 1..N through the shared order loop (:func:`perturb.core.loop.order_loop` with
    :class:`MultipleScalesOrders`): secular terms, solvability, particular solutions; the steps go to
    ``log``.

    ``ex`` is filled order by order and frozen at the end (:meth:`.expand.Expansion.freeze`); the leading
    frequencies come from ``basis`` (the trivial finite basis of the O(1) oscillators).
    """
    basis = basis if basis is not None else finite_basis(ex.nm.omegas)
    results = order_loop(MultipleScalesOrders(ex, log, basis), ex.nm.order)
    ex.freeze()
    return results
