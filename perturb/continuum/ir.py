"""StringDerivation -> ModuleIR for the generated evaluators (typed blocks of :mod:`perturb.ir.field`,
macros in ``continuum/templates/string.j2``, numerics in ``perturb/runtime/field.py`` and ``chain.py``).

Blocks:

* ``amplitudes`` (:class:`~perturb.ir.field.ModalAmplitudesBlock`): the slow amplitudes ``A_k(tau)`` —
  closed form for a diagonal system, otherwise the exact solution of the infinite chain
  (:class:`~perturb.ir.field.ChainNumbers`);
* ``u`` (:class:`~perturb.ir.field.ModalFieldBlock`): ``u(x, t) = sum_k 2 Re(A_k(eps t) e^{i omega_k T0(t)})
  phi_k(x / l(t))`` (``omega_k``, ``phi_k`` asked of the basis: ``k pi``, ``sin(k pi xi)`` for the string)
  with the engine's fast time ``T0(t)`` (stretched when the frequencies drift), the
  parameter domain and the spec's regime checks; ``rate`` = ``psi(t)`` when the chain's mode sum is
  closed (``ChainSolution.mode_sum``);
* ``alpha`` (:class:`~perturb.ir.field.ScalarBlock`, chains only): the parameter deciding spreading vs
  bounded energy, refused where it is undefined.

The parameter domain (:func:`parameter_domain`) is derived from the spec: the symbol assumptions of each
parameter and the signs of the ordered groups.
"""

from __future__ import annotations

import sympy as sp

from ..amplitude import Chain, ClosedForm
from ..amplitude.solutions import LineChain
from ..ir import ModuleIR, Param
from ..ir.field import (
    ChainNumbers,
    HarmonicSecondOrderTerms,
    ModalAmplitudesBlock,
    ModalFieldBlock,
    ScalarBlock,
    SecondOrderTerms,
)
from ..ir.line import LineAmplitudesBlock
from ..log import Derivation
from .modes import A

__all__ = ["SPREAD_MODES", "build_ir", "parameter_domain", "resonance_text", "spreading_horizon", "undefined_where"]

SPREAD_MODES = sp.Integer(3)
"""Inside the band of a chain on the whole line (``lam^2 = -det N > 0``) its solution occupies modes
``k ~ e^{2 lam tau}`` (the circle map contracts by ``e^{-2 lam tau}``; measured: 6.3 at tau = 0.3 and 312 at
tau = 1 for the 2 pi cable at alpha_2 = 1, against e^{2 lam tau} = 5.1 and 230), and the first-order
error grows like ``C eps e^{2 lam tau}`` (benchmarks/second_order_band.py measures C = 1.2-1.55 at
Omega = pi).  The approximation is claimed on the slow-time interval where ``e^{2 lam tau} <= SPREAD_MODES``,
``tau <= log(SPREAD_MODES)/(2 lam)``: a fixed interval, so the error there is O(eps) with a constant at most
``SPREAD_MODES`` times its value at ``tau = 0``.  (A horizon that grew with ``log(1/eps)`` would let the
error at its end stay of order one: review of session 4.)"""


class SpreadingHorizon(sp.Function):
    """``min(1, log(SPREAD_MODES)/(2 lam_+))/eps``, ``lam_+ = sqrt(max(lam2, 0))`` (args ``lam2, eps``):
    :meth:`numeric` for the evaluator (a Piecewise safe at every argument, as every branch is evaluated:
    ``|lam2|`` under the root, and no division by a vanishing rate), printed short in the appendix and the
    docstrings."""

    nargs = 2

    def numeric(self) -> sp.Expr:
        lam2, eps = self.args
        reach, rate = sp.log(SPREAD_MODES), 2 * sp.sqrt(sp.Abs(lam2))
        return sp.Piecewise((1 / eps, lam2 <= 0), (1 / eps, rate <= reach),
                            (reach / (eps * sp.Max(rate, reach)), True))

    def _numpycode(self, printer) -> str:
        return printer._print(self.numeric())

    def _latex(self, printer) -> str:
        eps = printer._print(self.args[1])
        c = printer._print(SPREAD_MODES)
        return (rf"\min\left(1, \frac{{\log {c}}}{{2\lambda_{{+}}}}\right)\Big/{eps}"
                r",\allowbreak\ \lambda_{+} = \sqrt{\max(0, \lambda^2)}")   # lambda^2: "Validity and regime"

    def _sympystr(self, printer) -> str:
        lam2, eps = (printer._print(a) for a in self.args)
        return f"min(1, log({SPREAD_MODES})/(2*lam))/{eps} with lam = sqrt(max(0, {lam2}))"


def spreading_horizon(lam2: sp.Expr, eps: sp.Symbol) -> sp.Expr:
    """The validity time of a chain on the line: ``1/eps`` outside the band (``lam2 <= 0``), inside it
    ``min(1, log(SPREAD_MODES)/(2 lam))/eps``, ``lam = sqrt(lam2)`` (see :data:`SPREAD_MODES`)."""
    return SpreadingHorizon(lam2, eps)


def parameter_domain(spec) -> tuple[tuple[sp.Basic, str], ...]:
    """``(condition, message)`` pairs refusing parameter values outside the domain the derivation assumed.

    * the parameter's own assumptions: ``positive`` -> refuse ``p <= 0``, ``nonnegative`` -> ``p < 0``
      (and the negative counterparts);
    * the ordering: a group ``G`` of known sign ordered as ``c eps^n p`` (``c`` a number) fixes the sign
      of ``p``: ``G > 0``, ``c > 0`` -> refuse ``p < 0`` (``p = 0`` is the limit of a vanishing group).
    """
    out = []
    syms = {p.symbol: p for p in spec.parameters}
    for s, par in syms.items():
        # evaluate=False: SymPy would decide l0 <= 0 to be False for a positive symbol
        if s.is_positive:
            out.append((sp.Le(s, 0, evaluate=False),
                        f"{s} must be > 0 (the derivation assumes {s} positive: {par.meaning})"))
        elif s.is_nonnegative:
            out.append((sp.Lt(s, 0, evaluate=False), f"{s} must be >= 0 (the derivation assumes it: {par.meaning})"))
        elif s.is_negative:
            out.append((sp.Ge(s, 0, evaluate=False),
                        f"{s} must be < 0 (the derivation assumes {s} negative: {par.meaning})"))
        elif s.is_nonpositive:
            out.append((sp.Gt(s, 0, evaluate=False), f"{s} must be <= 0 (the derivation assumes it: {par.meaning})"))
    for group, value in sorted(spec.ordering.items(), key=lambda kv: sp.default_sort_key(kv[0])):
        free = sp.sympify(value).free_symbols & set(syms)
        if len(free) != 1:
            continue
        (s,) = free
        if s.is_positive or s.is_nonnegative or s.is_negative or s.is_nonpositive:
            continue
        c = sp.simplify(value / s)
        sign = sp.sign(c.subs(spec.eps, 1)) if c.free_symbols <= {spec.eps} else 0
        gsign = 1 if sp.sympify(group).is_positive else (-1 if sp.sympify(group).is_negative else 0)
        if sign == 0 or gsign == 0:
            continue
        if sign * gsign > 0:
            out.append((s < 0, f"{s} must be >= 0: the spec orders {group} = {value}, a positive group"))
            if sp.cancel(1 - sp.sympify(group)).is_positive:     # e.g. a mass fraction rho l0/(m + rho l0)
                why = f"{value} >= 1: the spec orders {group} = {value}, a fraction of positive quantities, below 1"
                out.append((sp.Ge(value, 1, evaluate=False), why))
        else:
            out.append((s > 0, f"{s} must be <= 0: the spec orders {group} = {value}, a negative group"))
    return tuple(out)


def undefined_where(expr: sp.Expr) -> tuple[tuple[sp.Basic, str], ...]:
    """Conditions under which ``expr`` is undefined: a denominator factor that vanishes."""
    out = []
    den = sp.denom(sp.together(expr))
    for f in sorted(sp.Mul.make_args(sp.factor(den)), key=sp.default_sort_key):
        base = f.base if isinstance(f, sp.Pow) else f
        if base.is_number or not base.free_symbols:
            continue
        base = base.args[0] if isinstance(base, sp.Abs) else base
        out.append((sp.Eq(base, 0), f"undefined where {base} = 0 (division by zero in {expr})"))
    return tuple(out)


def resonance_text(solution, resonances) -> str:
    """The module's ``RESONANCES`` text, from the derived solution: a chain states the couplings the
    resonance test found; a diagonal solution says so (the test may find couplings whose first-order
    coefficients vanish, e.g. the string's tension ordered as B = O(eps^2))."""
    if isinstance(solution, ClosedForm):
        return f"the amplitude equations are diagonal: {solution.describe()}"
    return resonances.describe()


def second_order_terms(so, k: sp.Symbol, eps: sp.Symbol) -> SecondOrderTerms:
    """The :class:`~perturb.ir.field.SecondOrderTerms` of a :class:`~.second_order.SecondOrder` record
    (mode index renamed to ``k``): ``A_k(0)``, ``int g + eps int c_2``, ``P_1``, the free-wave data per
    unit ``A_k(0)`` and the theta-shift."""
    mo, fw, oe = so.orders, so.free, so.orders_eq
    tau = oe.scales.tau
    ren = {mo.k: k}
    g_int = sp.integrate(mo.growth, (tau, 0, tau), conds="none")
    return SecondOrderTerms(xi=oe.xi, tau=tau, k=k, ak=so.ak, bk=so.bk,
                            initial=so.initial.xreplace(ren),
                            exponent=(g_int + eps * mo.phase2).xreplace(ren),
                            p1=mo.w1.xreplace(ren),
                            displacement=fw.displacement.subs(fw.A0, 1).xreplace(ren),
                            antiderivative=fw.antiderivative.subs(fw.A0, 1).xreplace(ren),
                            shift=fw.shift)


def harmonic_second_order_terms(h, k: sp.Symbol, alpha: sp.Expr) -> HarmonicSecondOrderTerms:
    """The :class:`~perturb.ir.field.HarmonicSecondOrderTerms` of a
    :class:`~.second_order_chain.HarmonicSecondOrder` record (mode index renamed to ``k``; the velocity
    operator ``V[w] = v(xi) w_xi`` as its coefficient ``v``)."""
    from .second_order_chain import SHIFTS, STENCIL

    xi, ren = h.orders_eq.xi, {h.k: k}
    wx = sp.Function("w")(xi).diff(xi)
    v = sp.expand(h.velocity / wx)
    if v.has(wx) or v.atoms(sp.core.function.AppliedUndef):
        raise ValueError(f"the O(eps) velocity operator {h.velocity} is not v(xi) w_xi")
    return HarmonicSecondOrderTerms(
        xi=xi, k=k, delta=h.delta, first=tuple(c.xreplace(ren) for c in h.chain1),
        second=tuple(h.c2[s].xreplace(ren) for s in STENCIL), row1=tuple(h.c2_row1[s] for s in (0, 1, 2)),
        conj1=tuple(h.c2_conj[s] for s in (0, 1)), particular=tuple(h.P[s].xreplace(ren) for s in SHIFTS),
        edge=h.P_edge, velocity=v, alpha=alpha)


def build_ir(spec, d, so=None) -> ModuleIR:
    """Build the ModuleIR of a string derivation ``d`` (:class:`~.pipeline.StringDerivation`); with the
    O(eps^2) record ``so`` (:mod:`.second_order`) the field ``u`` carries the second-order terms and the
    module is of order 2 (``u(..., order=1)`` still gives the first-order approximation)."""
    if getattr(d.modes, "numeric", False):   # clamped beam: numeric modes (continuum/numeric_ir.py)
        from .numeric_ir import build_numeric_ir
        return build_numeric_ir(spec, d, parameter_domain, resonance_text)
    eps = spec.eps
    log = Derivation(d.log.title, list(d.log.steps))   # d may be shared (cached): append to a copy
    ts = d.orders.scales
    tau, k = ts.tau, d.k
    X, t = d.scaled.X, d.scaled.s
    params = tuple(Param(p.symbol.name, p.symbol, p.meaning, p.default) for p in spec.parameters)
    if not isinstance(d.solution, (ClosedForm, Chain, LineChain)):   # e.g. a SubChain: refused by name
        raise d.solution.refuse("an evaluator of u")
    kind = d.solution.kind
    sol = d.solution.growth if isinstance(d.solution, ClosedForm) else d.solution.chain
    common = {"tau": tau, "k": k, "ak": d.ak, "bk": d.bk, "initial": d.initial}
    domain = parameter_domain(spec)
    resonances = resonance_text(d.solution, d.resonances)
    constants = [("AMPLITUDE_EQUATION", str(d.generic.equation(tau))),
                 ("RESONANCES", resonances)]
    own = (d.initial, sol) if kind == "diagonal" else (d.initial, *ChainNumbers.of(sol).exprs(), sol.weights) \
        if kind == "chain" else (d.initial, *LineAmplitudesBlock.of(sol, "amplitudes", "", **common).numbers())
    own = set().union(*(sp.sympify(e).free_symbols for e in own))
    amp_domain = tuple((c, m) for c, m in domain if c.free_symbols <= own)   # amplitudes' own parameters
    if kind == "diagonal":
        amp = ModalAmplitudesBlock("amplitudes",
                                   "Slow mode amplitudes A_k(tau) (closed form; the modes do not couple).",
                                   growth=sol, refuse=amp_domain, **common)
        Ak = A(k, 0) * sp.exp(sol)
    elif kind == "chain":
        amp = ModalAmplitudesBlock("amplitudes",
                                   "Slow mode amplitudes A_k(tau): exact solution of the infinite chain "
                                   "(no truncation).",
                                   chain=ChainNumbers.of(sol), scale=sol.scale, weights=sol.weights,
                                   refuse=amp_domain, **common)
        Ak = A(k, tau)
        constants += [("CHAIN_P", str(sol.p)), ("CHAIN_Q", str(sol.q)), ("CHAIN_R", str(sol.r)),
                      ("ALPHA", str(sol.alpha)), ("CONSERVED_WEIGHT", str(sol.weights))]
    elif kind == "line":   # every mode: the chain on the whole line (chain.solve_line_chain)
        amp = LineAmplitudesBlock.of(sol, "amplitudes", "Slow mode amplitudes A_k(tau): exact solution of the "
                                     "chain on the whole line (every mode, no truncation).", refuse=amp_domain,
                                     **common)
        Ak = A(k, tau)
        constants += [("CHAIN_P", str(sol.p)), ("CHAIN_Q", str(sol.q)), ("CHAIN_R", str(sol.r)),
                      ("CHAIN_STEP", sol.step), ("ALPHA", str(sol.alpha))]
    else:
        raise NotImplementedError(d.solution[1])
    fast = sp.simplify(ts.fast_time.subs(tau, eps * t) / eps)
    for sym in sorted(sp.denom(sp.together(ts.fast_time)).free_symbols & {p.symbol for p in params},
                      key=sp.default_sort_key):
        # a removable singularity (e.g. log(1 + v tau/l0)/v at v = 0): evaluate its limit there
        lim = sp.limit(fast, sym, 0)
        fast = sp.Piecewise((lim, sp.Eq(sym, 0)), (fast, True))
    basis = d.modes                         # frequencies and shapes come from the modal basis, never retyped
    phase = basis.frequency(k) * fast
    length = d.scaled.length
    shape = basis.shape(k).subs(basis.xi, X / length)
    approx = sp.Sum(2 * sp.re(Ak * sp.exp(sp.I * phase)) * shape, (k, 1, sp.oo))
    log.add("The approximation",
            r"Back in the physical variables ($\xi = x/l(t)$, $\tau = \varepsilon t$) the first-order "
            r"approximation is the leading term with its slowly varying amplitudes; its error is "
            r"$O(\varepsilon)$ on $0 \le t \le 1/\varepsilon$" + (
                "." if so is None else
                r" (order 1). To $O(\varepsilon^2)$ (order 2) the amplitudes are the reconstituted $\hat A_k$ "
                r"and the field adds $\varepsilon w_1$ of the $O(\varepsilon)$ field above."),
            sp.Eq(sp.Function("u")(X, t), approx))
    rename = {spec.t: t, spec.x: X}
    regime = tuple((sp.sympify(c).xreplace(rename), m) for c, m in spec.regime)
    errors = tuple((c, m) for c, m in regime if m.startswith("error: "))
    warns = tuple((c, m) for c, m in regime if not m.startswith("error: "))
    errors = tuple((c, m[len("error: "):]) for c, m in errors)
    claimed = sp.nsimplify(spec.claimed_tau)   # < 1: a sub-interval, e.g. the one before a passage
    claim = r"$0 \le t \le 1/\varepsilon$" if claimed == 1 else rf"$0 \le t \le {sp.latex(claimed)}/\varepsilon$"
    if kind == "line":   # the horizon inside the band: spreading_horizon
        c = sp.latex(SPREAD_MODES)
        claim += (r" (inside the band, $\lambda^2 = " + sp.latex(sol.lam2) + r" > 0$, only up to $t = \log " + c
                  + r"/(2\lambda\varepsilon)$, where $e^{2\lambda\tau} = " + c
                  + r"$: the energy spreads to modes $k \sim e^{2\lambda\tau}$ and the error grows like "
                  r"$\varepsilon e^{2\lambda\tau}$, so the claim is a fixed slow-time interval)")
    log.add("Validity and regime",
            "The approximation is claimed for " + claim + " while the scaled parameters stay "
            r"of order one; the evaluator refuses (first group) or warns (second group) when:",
            *[c for c, _ in errors + warns],
            labels=tuple(("refuses" if i < len(errors) else "warns") for i in range(len(errors + warns))))
    for title, prose in spec.findings:
        log.add(title, prose)
    # the exact chain's mode sum in closed form (ChainSolution.mode_sum_formula): u = Im e^{kappa tau}
    # [S_0(w+) - S_0(w-)], w+- = Phi_tau(e^{phi tau} e^{i(psi +- theta)}), when phase_k = k psi(t)
    rate = sp.simplify(phase / k)
    closed = kind == "chain" and sol.mode_sum and k not in rate.free_symbols
    from .second_order_chain import HarmonicSecondOrder
    harmonic2 = harmonic_second_order_terms(so, k, sol.alpha) if isinstance(so, HarmonicSecondOrder) and \
        kind == "chain" else None
    if isinstance(so, HarmonicSecondOrder) and harmonic2 is None:
        raise d.solution.refuse("a second-order evaluator of the harmonic string")
    second = None if so is None or harmonic2 is not None else second_order_terms(so, k, eps)
    if second is not None and kind != "diagonal":
        raise d.solution.refuse("a second-order evaluator of coupled modes")
    if harmonic2 is not None and not (kind == "chain" and closed):
        raise d.solution.refuse("a second-order evaluator of the harmonic chain without its closed mode sum")
    what = ("First-order approximation" if second is None and harmonic2 is None else
            "Second-order approximation (the default; the keyword order set to 1 gives the first order)")
    field = ModalFieldBlock("u", f"{what} of u at positions x (0 <= x <= l(t)) and times t.",
                            args=(("x", X), ("t", t)), k=k, tau_expr=eps * t, length=length, phase=phase,
                            rate=rate if closed else None, source="amplitudes",
                            refuse=domain + errors + tuple((c.condition.subs(tau, eps * t), c.message)
                                                           for c in d.resonances.passage),
                            warn=warns, second=second, harmonic2=harmonic2)
    blocks = [amp, field]
    if kind in ("chain", "line"):
        syms = sorted(sol.alpha.free_symbols, key=lambda s: [p.symbol for p in spec.parameters].index(s))
        blocks.append(ScalarBlock("alpha",
                                  "The parameter deciding the chain's behaviour: |alpha| < 2 energy spreads "
                                  "over all modes, |alpha| > 2 it stays bounded.",
                                  args=tuple((s.name, s) for s in syms), outputs=(sol.alpha,),
                                  undefined=undefined_where(sol.alpha)))
    summary = (f"{spec.title}: {'first' if so is None else 'second'}-order multiple-timescales approximation; "
               f"{resonances}.")
    validity = claimed / eps
    if kind == "line":   # inside the band the claim ends where the spreading makes eps k large
        validity = spreading_horizon(sol.lam2, eps)
        summary += (" Inside the band (where the chain's rate lam is real) the energy spreads to modes k of order "
                    "exp(2 lam tau) and the first-order error grows like eps exp(2 lam tau); the approximation "
                    f"is claimed only while exp(2 lam tau) is at most {SPREAD_MODES}, that is up to "
                    f"t = log({SPREAD_MODES})/(2 lam eps) and at most 1/eps (a ValidityWarning past it).")
    return ModuleIR(name=spec.name, title=spec.title, kind="continuum", eps=eps, params=params,
                    blocks=tuple(blocks), derivation=log, validity_time=validity, order=1 if so is None else 2,
                    summary=summary, constants=tuple(constants))
