"""StringDerivation -> ModuleIR for the generated evaluators (macros in ``continuum/templates/string.j2``).

Blocks:

* ``amplitudes`` (macro ``string_amplitudes``): the slow amplitudes ``A_k(tau)`` — closed form for a
  diagonal system, otherwise the exact solution of the infinite chain, evaluated by the shared FFT code of
  ``perturb/templates/chain.j2`` (keys of :func:`.chain.chain_data`);
* ``u`` (macro ``string_field``): ``u(x, t) = sum_k 2 Re(A_k(eps t) e^{i k pi T0(t)}) sin(k pi x / l(t))``
  with the engine's fast time ``T0(t)`` (stretched when the frequencies drift), domain and regime checks;
  for a chain with a closed mode sum (``ChainSolution.mode_sum``) also the keys ``closed_sum, phase_rate,
  initial, ak, bk, tau, N, lam2, kappa, gauge`` of the closed-form summation of every mode;
* ``alpha`` (macro ``string_scalar``, chains only): the parameter deciding spreading vs bounded energy.
"""

from __future__ import annotations

import sympy as sp

from ..amplitude import Chain, ClosedForm
from ..ir import Block, ModuleIR, Param
from ..log import Derivation
from .chain import chain_data, chain_exprs
from .modes import A

__all__ = ["build_ir"]


def build_ir(spec, d) -> ModuleIR:
    """Build the ModuleIR of a string derivation ``d`` (:class:`~.pipeline.StringDerivation`)."""
    eps = spec.eps
    log = Derivation(d.log.title, list(d.log.steps))   # d may be shared (cached): append to a copy
    ts = d.orders.scales
    tau, k = ts.tau, d.k
    X, t = d.scaled.X, d.scaled.s
    params = tuple(Param(p.symbol.name, p.symbol, p.meaning, p.default) for p in spec.parameters)
    if not isinstance(d.solution, (ClosedForm, Chain)):   # e.g. a SubChain: refused by name
        raise d.solution.refuse("an evaluator of u")
    kind = d.solution.kind
    sol = d.solution.growth if isinstance(d.solution, ClosedForm) else d.solution.chain
    common = {"tau": tau, "k": k, "ak": d.ak, "bk": d.bk, "initial": d.initial, "locals": (k, tau, d.ak, d.bk)}
    constants = [("AMPLITUDE_EQUATION", str(d.generic.equation(tau))),
                 ("RESONANCES", d.resonances.describe())]
    if kind == "diagonal":
        amp = Block.make("string_amplitudes", "amplitudes",
                         "Slow mode amplitudes A_k(tau) (closed form; the modes do not couple).",
                         kind="diagonal", growth=sol, extra_exprs=(d.initial, sol), **common)
        amp_exprs = (d.initial, sol)
        Ak = A(k, 0) * sp.exp(sol)
    elif kind == "chain":
        data = chain_data(sol)
        amp_exprs = (d.initial, *chain_exprs(data), sol.scale, sol.weights)
        amp = Block.make("string_amplitudes", "amplitudes",
                         "Slow mode amplitudes A_k(tau): exact solution of the infinite chain (no truncation).",
                         kind="chain", **data, scale=sol.scale, weights=sol.weights, extra_exprs=amp_exprs,
                         **common)
        Ak = A(k, tau)
        constants += [("CHAIN_P", str(sol.p)), ("CHAIN_Q", str(sol.q)), ("CHAIN_R", str(sol.r)),
                      ("ALPHA", str(sol.alpha)), ("CONSERVED_WEIGHT", str(sol.weights))]
    else:
        raise NotImplementedError(d.solution[1])
    fast = sp.simplify(ts.fast_time.subs(tau, eps * t) / eps)
    for sym in sorted(sp.denom(sp.together(ts.fast_time)).free_symbols & {p.symbol for p in params},
                      key=sp.default_sort_key):
        # a removable singularity (e.g. log(1 + v tau/l0)/v at v = 0): evaluate its limit there
        lim = sp.limit(fast, sym, 0)
        fast = sp.Piecewise((lim, sp.Eq(sym, 0)), (fast, True))
    phase = k * sp.pi * fast
    length = d.scaled.length
    approx = sp.Sum(2 * sp.re(Ak * sp.exp(sp.I * phase)) * sp.sin(k * sp.pi * X / length), (k, 1, sp.oo))
    log.add("The approximation",
            r"Back in the physical variables ($\xi = x/l(t)$, $\tau = \varepsilon t$) the first-order "
            r"approximation is the leading term with its slowly varying amplitudes; its error is "
            r"$O(\varepsilon)$ on $0 \le t \le 1/\varepsilon$.",
            sp.Eq(sp.Function("u")(X, t), approx))
    rename = {spec.t: t, spec.x: X}
    regime = tuple((sp.sympify(c).xreplace(rename), m) for c, m in spec.regime)
    errors = tuple((c, m) for c, m in regime if m.startswith("error: "))
    warns = tuple((c, m) for c, m in regime if not m.startswith("error: "))
    errors = tuple((c, m[len("error: "):]) for c, m in errors)
    log.add("Validity and regime",
            r"The approximation is claimed for $0 \le t \le 1/\varepsilon$ while the scaled parameters stay "
            r"of order one; the evaluator refuses (first group) or warns (second group) when:",
            *[c for c, _ in errors + warns],
            labels=tuple(("refuses" if i < len(errors) else "warns") for i in range(len(errors + warns))))
    for title, prose in spec.findings:
        log.add(title, prose)
    # the exact chain's mode sum in closed form (ChainSolution.mode_sum_formula): u = Im e^{kappa tau}
    # [S_0(w+) - S_0(w-)], w+- = Phi_tau(e^{phi tau} e^{i(psi +- theta)}), when phase_k = k psi(t)
    rate = sp.simplify(phase / k)
    closed = {}
    if kind == "chain" and sol.mode_sum and k not in rate.free_symbols:
        closed = {"closed_sum": 1, "phase_rate": rate, "initial": d.initial, "ak": d.ak, "bk": d.bk,
                  "tau": tau, **{key: data[key] for key in ("N", "lam2", "kappa", "gauge")}}
    field = Block.make("string_field", "u",
                       "First-order approximation of u at positions x (0 <= x <= l(t)) and times t.",
                       args=(("x", X), ("t", t)), tau_expr=eps * t, length=length, phase=phase, k=k,
                       regime=warns, errors=errors, source="amplitudes", **({"closed_sum": 0} | closed),
                       extra_exprs=(length, phase, *amp_exprs, *[c for c, _ in regime]), locals=(k, tau, d.ak, d.bk))
    blocks = [amp, field]
    if kind == "chain":
        syms = sorted(sol.alpha.free_symbols, key=lambda s: [p.symbol for p in spec.parameters].index(s))
        blocks.append(Block.make("string_scalar", "alpha",
                                 "The parameter deciding the chain's behaviour: |alpha| < 2 energy spreads "
                                 "over all modes, |alpha| > 2 it stays bounded.",
                                 args=tuple((s.name, s) for s in syms), outputs=(sol.alpha,)))
    summary = (f"{spec.title}: first-order multiple-timescales approximation; "
               f"{d.resonances.describe()}.")
    return ModuleIR(name=spec.name, title=spec.title, kind="continuum", eps=eps, params=params,
                    blocks=tuple(blocks), derivation=log, validity_time=1 / eps, order=spec.order,
                    summary=summary, constants=tuple(constants))
