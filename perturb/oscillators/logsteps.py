"""Derivation-log steps of the oscillator pipeline that are not produced by a stage itself.

The problem as specified, its scaling (ordering), detuning and Taylor expansions, the time scales and the
O(1) solution (before the orders); the amplitude equations in complex, polar and autonomous form, the
backbone, steady states, frequency response, stability and transition curves (after them).  The LaTeX
appendix renders these steps in order.
"""

from __future__ import annotations

import sympy as sp

from ..log import Derivation


def _Eq(lhs, rhs):
    """An unevaluated equation for display (no equality test: that costs assumption queries)."""
    return sp.Eq(lhs, rhs, evaluate=False)


def log_problem(nm, log: Derivation) -> None:
    spec = nm.spec
    log.add("Problem", "The equations as specified.", *[_Eq(e, 0) for e in spec.original_equations])
    if spec.scalings:
        log.add("Amplitude scaling", "The unknowns are rescaled with $\\varepsilon$.",
                *[_Eq(k, v) for k, v in spec.scalings.items()], *[_Eq(e, 0) for e in spec.equations])
    if spec.ordering:
        log.add("Ordering", "Each parameter is scaled with the small parameter $\\varepsilon$.",
                *[_Eq(k, v) for k, v in sorted(spec.ordering.items(), key=lambda kv: sp.default_sort_key(kv[0]))])
    if spec.ordering:
        scaled = [sp.expand(e.xreplace(spec.ordering)) for e in spec.equations]
        log.add("Scaled problem", "The equations with the ordering substituted.", *[_Eq(e, 0) for e in scaled])
    if spec.detuning:
        log.add("Detuning", "A detuned frequency stays a symbol in the coefficients; in the fast exponentials "
                "$\\Omega t = \\Omega_0 T_0 + \\sigma T_1 + \\dots$.",
                *[_Eq(k, v) for k, v in sorted(spec.detuning.items(), key=lambda kv: sp.default_sort_key(kv[0]))])
    for note in nm.notes:
        log.add("Taylor expansion", note)
    T = nm.T
    eps = spec.eps
    D = sum((eps**m * sp.Symbol(f"D_{m}") for m in range(len(T))), sp.Integer(0))
    ms = ", ".join(str(m) for m in range(nm.order + 1)) if nm.order <= 3 else f"0, 1, \\dots, {nm.order}"
    log.add("Time scales", f"Multiple scales $T_m = \\varepsilon^m t$, $m = {ms}$, and "
            "$x_j = \\sum_n \\varepsilon^n x_{jn}(T_0, T_1, \\dots)$.", _Eq(sp.Symbol("d/dt"), D))
    eqs = []
    for j in range(nm.n):
        xj = sp.Function(f"x_{{{j + 1}0}}" if nm.n > 1 else "x_0")(*T)
        eqs.append(_Eq(sp.Symbol("D_0^2") * xj + nm.omegas[j] ** 2 * xj, 0))
    log.add("Order $\\varepsilon^0$", "The leading problem is a set of harmonic oscillators; its solution is "
            "$x_{j0} = A_j(T_1, T_2, \\dots) e^{i\\omega_j T_0} + cc$.", *eqs)


def log_results(res, log=None) -> None:
    m, st, log = res.modulation, res.steady, res.log if log is None else log
    log.add("Amplitude equations (complex form)", "Reconstituted in the slow time $\\tau = \\varepsilon t$: "
            "$dA/d\\tau = D_1A + \\varepsilon D_2A + \\dots$.", *res.amplitude_equations.items)
    log.add("Amplitude equations (polar form)", "With $A_j = \\tfrac12 a_j e^{i\\beta_j}$.", *res.polar.items)
    if m.gammas:
        log.add("Autonomous phase variables", "Phase combinations that make the polar system autonomous.",
                *[_Eq(g, d) for g, d in zip(m.gammas, m.gamma_defs)], *res.autonomous.items)
    if st.backbone and m.free:
        log.add("Nonlinear frequency (backbone)", "$\\omega(a) = \\omega + \\varepsilon\\,\\beta'(a)$.",
                *res.frequency.items)
    if st.amplitudes:
        log.add("Steady amplitudes", "Positive roots of $a' = 0$ and the frequency there.",
                *[_Eq(m.a[0], r) for r in st.amplitudes],
                *[_Eq(sp.Symbol("omega"), w) for w in st.frequency_at_steady])
    if st.response is not None:
        log.add("Frequency response", "Steady states: eliminating $\\gamma$ with $\\sin^2\\gamma + \\cos^2\\gamma = 1$.",
                _Eq(_completed_square(st.response, st.detuning), 0), *[_Eq(st.detuning, b) for b in st.branches])
        if st.backbone:
            log.add("Backbone", "The frequency midway between the two branches of the frequency response.",
                    *res.frequency.items)
        log.add("Stability", "Jacobian $J$ of the autonomous polar system at the steady state: stable when "
                "$\\operatorname{tr} J < 0$ and $\\det J > 0$.", _Eq(sp.Symbol(r"\operatorname{tr} J"), st.trace),
                _Eq(sp.Symbol(r"\det J"), st.det))
    if st.transition:
        log.add("Transition curves", "Zero eigenvalue of the linear amplitude system ($\\det M = 0$), solved "
                "order by order in $\\varepsilon$.", *[_Eq(st.transition_param, c) for c in st.transition])


def _completed_square(expr: sp.Expr, x: sp.Symbol | None) -> sp.Expr:
    """A relation quadratic in x, divided by its x^2 coefficient and written (x + b/2)^2 + (c - b^2/4)."""
    if x is None or not expr.is_polynomial(x) or sp.degree(expr, x) != 2:
        return expr
    c2, c1, c0 = sp.Poly(expr, x).all_coeffs()
    if _laurent_monomial(c2) and all(_laurent_monomial(t) for t in sp.Add.make_args(c1) + sp.Add.make_args(c0)):
        # only monomial denominators: cancel's p/q and the term-by-term quotient expand alike
        b, c = sp.expand(c1 / c2), sp.expand(c0 / c2)
    else:
        b, c = sp.cancel(c1 / c2), sp.cancel(c0 / c2)
    return sp.Add((x + sp.expand(b / 2)) ** 2, sp.expand(c - b**2 / 4), evaluate=False)


def _laurent_monomial(term: sp.Expr) -> bool:
    """A nonzero product of rationals and integer powers of symbols."""
    return term != 0 and all(f.is_Rational or f.is_Symbol or f.is_Pow and f.base.is_Symbol and f.exp.is_Integer
                             for f in sp.Mul.make_args(term))
