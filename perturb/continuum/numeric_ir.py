"""StringDerivation on numeric modes -> ModuleIR (:mod:`perturb.ir.modes`; numerics in
``perturb/runtime/beam.py``).

A derivation whose basis is :class:`perturb.bases.beam.NumericModes` (clamped ends) has the diagonal
amplitude equation ``dA_k/dtau = g_k A_k`` with ``g_k`` a formula in ``omega(k)`` and unevaluated integrals
``int_0^1 F(xi, phi_k, phi_k', ...) dxi`` (the secular pass, with the mode abstract).  Lowering replaces
each distinct integral by a symbol ``I_j`` and its integrand's ``phi^(d)(k, xi)`` by symbols ``phi_d``,
``omega(k)`` by ``omega_k``: the evaluator computes the roots, the shapes and the integrals numerically
(Gauss-Legendre) and evaluates the printed ``g_k`` -- nothing problem-specific is typed in the runtime.
"""

from __future__ import annotations

import sympy as sp

from ..amplitude import ClosedForm
from ..bases.beam import DPHI, OMEGA, PHI
from ..errors import UnsupportedError
from ..ir import ModuleIR, Param
from ..ir.modes import NumericFieldBlock, NumericModesBlock
from ..log import Derivation
from .modes import A

__all__ = ["build_numeric_ir"]


def _abstract(expr: sp.Expr, k: sp.Symbol, xi: sp.Symbol, phis: tuple, omega: sp.Symbol):
    """``(expr with I_j, omega_k; ((I_j, integrand), ...))`` (integrals sorted canonically)."""
    ints = sorted(expr.atoms(sp.Integral), key=sp.default_sort_key)
    syms = sp.symbols(f"I_0:{len(ints)}")
    table = []
    for I, s in zip(ints, syms):
        (var, lo, hi), = I.limits
        if var != xi or (lo, hi) != (0, 1):
            raise UnsupportedError(f"internal: the projection {I} is not over 0 < xi < 1", where="ir")
        body = I.function.xreplace({DPHI[d](k, xi): phis[d] for d in range(5)} | {PHI(k, xi): phis[0]})
        table.append((s, body))
    out = expr.xreplace(dict(zip(ints, syms))).xreplace({OMEGA(k): omega})
    return out, tuple(table)


def build_numeric_ir(spec, d, parameter_domain, resonance_text) -> ModuleIR:
    """The ModuleIR of a derivation ``d`` on numeric modes (module docstring); ``parameter_domain`` and
    ``resonance_text`` are :mod:`.ir`'s (passed in to keep one definition)."""
    eps = spec.eps
    md, ts, k = d.modes, d.orders.scales, d.k
    tau = ts.tau
    X, t = d.scaled.X, d.scaled.s
    if ts.stretched or sp.simplify(d.scaled.length - 1) != 0:
        raise UnsupportedError(f"numeric modes are derived on a fixed unit length (got l = {d.scaled.length})",
                               where="ir", hint="the clamped beam needs a fixed length")
    if not isinstance(d.solution, ClosedForm):
        raise d.solution.refuse("an evaluator of u on numeric modes")
    rate = d.generic.coefficient("A", 0)
    if sp.simplify(d.solution.growth - rate * tau) != 0 or rate.has(tau):
        raise UnsupportedError(f"internal: the growth {d.solution.growth} is not {rate}*tau", where="ir")
    phis = sp.symbols("phi_0:5")
    omega = sp.Symbol("omega_k")
    growth, table = _abstract(rate, k, md.xi, phis, omega)
    initial, _ = _abstract(d.initial, k, md.xi, phis, omega)
    params = tuple(Param(p.symbol.name, p.symbol, p.meaning, p.default) for p in spec.parameters)
    domain = parameter_domain(spec)
    resonances = resonance_text(d.solution, d.resonances)
    log = Derivation(d.log.title, list(d.log.steps))
    Ik = [sp.Symbol(f"I_{j}") for j in range(len(table))]
    log.add("Numeric modes in the evaluator",
            r"The growth rate is a formula in $\omega_k$ and the projection integrals $I_j$ of the (abstract) mode "
            r"$\phi_k$ and its derivatives $\phi_d = \phi_k^{(d)}$; the evaluator finds the roots $\alpha_k$ of "
            r"$\det M'$, the null vectors of $M'$ (the shapes, orthonormal), checks the spectrum simple, and "
            r"evaluates the integrals by Gauss-Legendre quadrature (checked on two node counts):",
            *[sp.Eq(s, sp.Integral(e, (md.xi, 0, 1)), evaluate=False) for s, e in table],
            sp.Eq(sp.Symbol("g_k"), growth), sp.Eq(A(k, 0), initial),
            labels=tuple([f"I_{j}" for j in range(len(Ik))] + ["growth", "initial"]))
    phi_x = sp.Function(r"\phi_k")(X)
    approx = sp.Sum(2 * sp.re(A(k, 0) * sp.exp(sp.Symbol("g_k") * eps * t + sp.I * omega * t)) * phi_x,
                    (k, 1, sp.oo))
    log.add("The approximation",
            r"Back in the physical variables ($\xi = x$ on the unit length, $\tau = \varepsilon t$) the first-order "
            r"approximation is the leading term with its slowly varying amplitudes; its error is "
            r"$O(\varepsilon)$ on $0 \le t \le 1/\varepsilon$.", sp.Eq(sp.Function("u")(X, t), approx))
    rename = {spec.t: t, spec.x: X}
    regime = tuple((sp.sympify(c).xreplace(rename), m) for c, m in spec.regime)
    errors = tuple((c, m[len("error: "):]) for c, m in regime if m.startswith("error: "))
    warns = tuple((c, m) for c, m in regime if not m.startswith("error: "))
    log.add("Validity and regime",
            r"The approximation is claimed for $0 \le t \le 1/\varepsilon$ while the scaled parameters stay "
            r"of order one; the evaluator refuses (first group) or warns (second group) when:",
            *[c for c, _ in errors + warns],
            labels=tuple(("refuses" if i < len(errors) else "warns") for i in range(len(errors + warns))))
    for title, prose in spec.findings:
        log.add(title, prose)
    own = set().union(*(e.free_symbols for e in (growth, initial, md.dispersion, md.condition)))
    modes = NumericModesBlock(
        "modes", "Frequencies, growth rates and shapes of the numeric modes (clamped ends: the roots of a "
                 "transcendental frequency condition).",
        args=(("xi", md.xi),), alpha=md.alpha, beta=md.beta, xi=md.xi, phis=phis, integrals=tuple(Ik),
        omega=omega, ak=d.ak, bk=d.bk, beta_of=md.beta_of, dispersion=md.dispersion,
        condition=md.condition, matrix=md.matrix, functions=md.functions, integrands=tuple(e for _, e in table),
        growth=growth, initial=initial, refuse=tuple((c, m) for c, m in domain if c.free_symbols <= own))
    field = NumericFieldBlock("u", "First-order approximation of u at positions x (0 <= x <= 1) and times t.",
                              args=(("x", X), ("t", t)), tau_expr=eps * t, source="modes",
                              refuse=domain + errors, warn=warns)
    constants = [("AMPLITUDE_EQUATION", str(d.generic.equation(tau))), ("RESONANCES", resonances),
                 ("FREQUENCY_CONDITION", str(md.condition))]
    summary = f"{spec.title}: first-order multiple-timescales approximation on numeric modes; {resonances}."
    return ModuleIR(name=spec.name, title=spec.title, kind="continuum", eps=eps, params=params,
                    blocks=(modes, field), derivation=log, validity_time=1 / eps, order=1, summary=summary,
                    constants=tuple(constants))
