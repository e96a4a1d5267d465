"""The string's stages: each a pure function (records) -> (new records, steps).

The passes, in order (the driver :func:`perturb.compiler.compile` runs them; the list is
:data:`perturb.methods.multiple_scales.MULTIPLE_SCALES`):

spec (dimensional PDE) -> :func:`scale_pass` (:func:`.scaling.nondimensionalise`: units, groups,
eps-ordering) -> :func:`fix_domain_pass` (:func:`.domain.to_fixed_domain`, xi = x/l(t)) ->
:func:`timescales_pass` (:func:`.timescales.introduce_timescales`: T0, tau = eps t; stretched T0 when the
leading frequencies drift; order equations) -> :func:`basis_pass` (the modal basis of the leading
operator and the boundary conditions) -> :func:`resonance_pass` (forcing of a generic mode n,
:func:`.resonance.split_harmonics`, :func:`.resonance.find_resonances`: integer equations) ->
:func:`secular_pass` (:func:`.secular.amplitude_equations`: projections in closed form for symbolic k)
-> :func:`initial_pass` -> :func:`solve_pass` (a :mod:`perturb.amplitude` solution: a diagonal equation in
closed form, an infinite three-term chain exactly by :func:`.chain.solve_chain`, never truncated; else
refused by name) -> :func:`variants_pass` -> :func:`analysis_pass` (the :class:`StringDerivation`).
"""

from __future__ import annotations

import dataclasses
import functools

import sympy as sp

from ..amplitude import Chain, ClosedForm, Solution, SubChain, UnsolvedAmplitudes
from ..bases.beam import modal_basis
from ..bases.dirichlet import DirichletBasis
from ..core.fast_algebra import factor_cancelled
from ..core.frozen import record
from ..core.steps import Steps, StepWriter
from ..errors import NoClosedFormError, UnsupportedError
from ..log import Derivation
from ..methods.base import Records
from .domain import FixedDomain, to_fixed_domain
from .modes import A
from .resonance import (
    Drifting,
    Harmonic,
    Resonances,
    drifting_harmonics,
    find_resonances,
    split_harmonics,
)
from .scaling import Scaled
from .secular import AmplitudeEquation, amplitude_equations, bounded, display_factor, projections
from .timescales import OrderEquations, introduce_timescales

__all__ = ["CLAIMED_TAU", "AmplitudeSystem", "InitialData", "StringDerivation", "run"]

CLAIMED_TAU = sp.Integer(1)
"""The slow-time interval ``0 <= tau <= CLAIMED_TAU`` on which the approximation is claimed (t <= 1/eps)."""


@record
class AmplitudeSystem:
    """The amplitude equations: ``generic`` for symbolic ``k >= k_min``, ``special`` for the low modes."""

    k: sp.Symbol
    generic: AmplitudeEquation
    special: tuple[AmplitudeEquation, ...]


@record
class InitialData:
    """``A_k(0)`` (``amplitude``) in terms of the sine coefficients ``a_k`` (displacement), ``b_k`` (velocity)."""

    amplitude: sp.Expr
    ak: sp.Symbol
    bk: sp.Symbol


@record
class StringDerivation:
    """Every intermediate record of a string derivation (all SymPy, inspectable in a notebook).

    ``solution`` is ``None`` only for a variant whose amplitude system no class solves (``unsolved``
    then says why); ``steps`` are the derivation steps of the analysis (``log`` assembles them).
    """

    scaled: Scaled
    fixed: FixedDomain
    orders: OrderEquations
    modes: DirichletBasis
    k: sp.Symbol
    harmonics: tuple[Harmonic, ...]
    resonances: Resonances
    generic: AmplitudeEquation
    special: tuple[AmplitudeEquation, ...]
    solution: Solution | None
    initial: sp.Expr         # A_k(0) in terms of a_k, b_k
    ak: sp.Symbol
    bk: sp.Symbol
    title: str = ""
    steps: Steps = ()
    variants: tuple = ()
    unsolved: str = ""

    @property
    def log(self) -> Derivation:
        """The steps of the analysis as a new :class:`~perturb.log.Derivation` (its own list)."""
        return Derivation.of(self.title, self.steps)


def _eq(lhs, rhs):
    return sp.Eq(lhs, rhs, evaluate=False)


# ---------------------------------------------------------------------------------------- the passes
def problem_pass(r: Records) -> tuple[dict, Steps]:
    """The problem as specified (a step only)."""
    spec, w = r["problem"], StepWriter()
    w.add("The problem as specified",
          r"The dimensional equation on the moving domain $0 < x < l(t)$, with $u = 0$ at both ends:",
          _eq(spec.equation, 0), _eq(sp.Symbol("l(t)"), spec.length))
    return {}, w.steps


def scale_pass(r: Records) -> tuple[dict, Steps]:
    """problem -> ``scaled``: units, dimensionless groups and their ordering."""
    spec, w = r["problem"], StepWriter()
    sc = spec.scaled()
    U = sp.Function("u")
    w.add("Scaling and ordering",
          rf"Lengths are scaled by ${sp.latex(spec.units['length'])}$ and time by "
          rf"${sp.latex(spec.units['time'])}$; the dimensionless groups are ordered as declared, and the "
          r"equation is divided by the coefficient of $u_{tt}$:",
          *[_eq(d, v) for _, d, v in sc.groups], _eq(sc.equation(U), 0), _eq(sp.Symbol("l"), sc.length))
    return {"scaled": sc}, w.steps


def fix_domain_pass(r: Records) -> tuple[dict, Steps]:
    """scaled -> ``fixed``: the equation on 0 < xi < 1, xi = x/l(t)."""
    fd, w = to_fixed_domain(r["scaled"]), StepWriter()
    W = sp.Function("w")
    w.add("Fixed domain",
          r"With $\xi = x/l(t)$, $u(x,t) = w(\xi,t)$: $\partial_x = l^{-1}\partial_\xi$, "
          r"$\partial_t|_x = \partial_t|_\xi - \xi (l'/l)\partial_\xi$; the boundary conditions become "
          r"$w(0,t) = w(1,t) = 0$.  With $c_{ij}$ the coefficient of $\partial_x^i\partial_t^j u$ above "
          r"(evaluated at $x = \xi l$), first in general and then for the given $l(t)$:",
          _eq(FixedDomain(fd.xi, fd.t, fd.generic, fd.length).equation(W), 0), _eq(fd.equation(W), 0))
    return {"fixed": fd}, w.steps


def timescales_pass(r: Records) -> tuple[dict, Steps]:
    """fixed -> ``orders``: fast time T0 (dT0/dt = r(tau)), tau = eps t, the order equations."""
    spec, order, w = r["problem"], r["order"], StepWriter()
    oe = introduce_timescales(r["fixed"], spec.eps, order)
    ts = oe.scales
    if ts.stretched:
        prose = (r"The leading wave speed drifts on the slow scale, so the fast time is stretched: "
                 rf"$dT_0/dt = {sp.latex(ts.rate)}$, i.e. $T_0 = \varepsilon^{{-1}}{sp.latex(ts.fast_time)}$, "
                 r"$\tau = \varepsilon t$, $d/dt = r(\tau)\partial_{T_0} + \varepsilon\partial_\tau$.")
    else:
        prose = (r"Time scales $T_0 = t$, $\tau = \varepsilon t$; harmonic coefficients keep their phase "
                 r"$\Omega t = p T_0 + \delta\tau$ (never expanded in $\varepsilon$).")
    w.add("Time scales and order equations", prose,
          *[_eq(e, 0) for e in oe.orders], labels=tuple(f"O(eps^{j})" for j in range(order + 1)))
    return {"orders": oe}, w.steps


def basis_pass(r: Records) -> tuple[dict, Steps]:
    """problem, orders -> ``basis``: the modes of the leading operator with the spec's boundary rows
    (:func:`perturb.bases.beam.modal_basis`: the string's sines, or the pinned beam's dispersive basis)."""
    oe, w = r["orders"], StepWriter()
    md = modal_basis(oe, r["problem"])
    w.add("Modes of the leading problem",
          getattr(md, "prose", r"The leading problem is the wave equation on $0<\xi<1$ with fixed ends:"),
          _eq(oe.w[0], sp.Sum(md.term, (md.n, 1, sp.oo))), _eq(sp.Symbol(r"\omega_n"), md.omega))
    return {"basis": md}, w.steps


def resonance_pass(r: Records) -> tuple[dict, Steps]:
    """orders, basis -> ``harmonics``, ``resonances``: the forcing of mode n and its integer resonances."""
    oe, md, w = r["orders"], r["basis"], StepWriter()
    ts = oe.scales
    R = oe.orders[1].subs(oe.w[1], 0).doit()
    R = sp.expand(R.subs(oe.w[0], md.term).doit() / ts.rate ** 2)
    if md.dispersive:   # a beam: s omega_n + nu = omega_k over finite sets (.dispersive)
        from .dispersive import dispersive_resonances
        harmonics, res, text = dispersive_resonances(R, md, ts.T0)
        w.add("Resonance analysis", "The basis is dispersive: " + text + ".")
        return {"harmonics": harmonics, "resonances": res}, w.steps
    drifting = None
    if ts.t_fast is not None and R.has(ts.t_fast):
        drifting = drifting_harmonics(R, ts.t_fast, ts.rate, md.frequency_unit(), ts.tau,
                                      sp.nsimplify(r["problem"].claimed_tau),
                                      sp.simplify(oe.length.subs(r["problem"].eps, 0)))
        R = drifting.rest
    harmonics = split_harmonics(R, md.n, ts.T0, unit=md.frequency_unit())
    res = find_resonances(harmonics)
    if drifting is not None:
        res = dataclasses.replace(res, passage=drifting.passages)
        _drifting_step(w, drifting, ts, sp.nsimplify(r["problem"].claimed_tau))
    qs = sorted({h.q for h in harmonics}, key=sp.default_sort_key)
    w.add("Resonance analysis",
          r"The forcing of mode $n$ carries $e^{i(\pm n + q)\pi T_0}$ with coefficient harmonics "
          rf"$q \in \{{{', '.join(sp.latex(q) for q in qs)}\}}$.  Mode $k$ is forced secularly when "
          r"$\pm n + q = k$ has a positive integer solution: " + res.describe() + ".")
    return {"harmonics": harmonics, "resonances": res}, w.steps


def _drifting_step(w: StepWriter, d: Drifting, ts, claimed: sp.Expr = CLAIMED_TAU) -> None:
    tau = ts.tau
    lines = [sp.Eq(sp.Function(rf"Q_{{{i + 1}}}")(tau), q, evaluate=False) for i, q in enumerate(d.indices)]
    prose = (r"The fast time is stretched, so a coefficient harmonic $e^{i\nu t}$ of constant frequency is not a "
             r"harmonic of $T_0$: against the modes $e^{in\pi T_0}$ it has the drifting index "
             r"$Q(\tau) = \nu/(\pi r(\tau))$ (below, for $\nu = "
             + ", ".join(sp.latex(nu) for nu in d.frequencies) + r"$).  It resonates only where $Q(\tau)$ is "
             r"a nonzero integer; elsewhere its terms are not secular and do not enter the first-order "
             r"amplitude equations.")
    if d.passages:
        prose += (rf"  On $0 \le \tau \le {sp.latex(claimed)}$ that depends on the parameters: the evaluator "
                  r"refuses times past "
                  r"a passage through resonance, where")
        lines += [p.condition for p in d.passages]
    else:
        prose += rf"  $Q(\tau)$ avoids the integers on $0 \le \tau \le {sp.latex(claimed)}$: no resonance is passed."
        if claimed != CLAIMED_TAU:   # the spec claims a sub-interval (e.g. the one before a passage)
            prose += (rf"  The approximation is claimed on this sub-interval only (the spec's claimed\_tau), "
                      rf"$0 \le t \le {sp.latex(claimed)}/\varepsilon$.")
    w.add("Harmonics against the stretched fast time", prose, *lines)


def secular_pass(r: Records) -> tuple[dict, Steps]:
    """harmonics, resonances -> ``amplitude``: secular conditions projected for a symbolic mode index k."""
    oe, md, harmonics, res, w = r["orders"], r["basis"], r["harmonics"], r["resonances"], StepWriter()
    tau = oe.scales.tau
    k = sp.Symbol("k", integer=True, positive=True)
    generic, special = amplitude_equations(harmonics, res, md, k, tau)
    parts = None if getattr(md, "numeric", False) else projections(harmonics, md, k, generic.k_min)
    if parts is not None:   # numeric modes (bases.beam.NumericModes): the integrals stay abstract
        w.add("Projections onto the modes",
              r"The part of the forcing that oscillates like $e^{ik\pi T_0}$ comes from mode $n = k - q$ times the "
              r"coefficient harmonic $q$.  Each is projected on $\sin(k\pi\xi)$ by the closed-form integrals "
              r"$\int_0^1 \xi^j \{\sin,\cos\}(M\pi\xi)\,d\xi$ for integer $M$ linear in the symbolic $k$ "
              r"(the Kronecker case $M = 0$ separately):",
              *_projection_lines(parts, md, k),
              labels=tuple(lab for q, _, _ in parts for lab in (f"q = {q}", "")))
    w.add("Secular conditions and amplitude equations",
          getattr(md, "secular_prose", r"Projecting the resonant forcing on $\sin(k\pi\xi)\,e^{ik\pi T_0}$ "
                  r"(closed-form integrals for symbolic $k$) and setting it to zero gives, for ")
          + rf"$k \ge {generic.k_min}$:",
          generic.equation(tau), *[s.equation(tau) for s in special])
    return {"amplitude": AmplitudeSystem(k, generic, special)}, w.steps


def initial_pass(r: Records) -> tuple[dict, Steps]:
    """-> ``initial``: A_k(0) from w0(xi, 0) = sum a_k sin, d/dt w0 = rate * d/dT0 w0 -> sum b_k sin."""
    ts, k, md, w = r["orders"].scales, r["amplitude"].k, r["basis"], StepWriter()
    ak, bk = sp.Symbol("a_k", real=True), sp.Symbol("b_k", real=True)
    Ak0, Abk0 = sp.symbols("A0 Abar0")
    r0 = ts.rate.subs(ts.tau, 0)
    sol0 = sp.solve([Ak0 + Abk0 - ak, r0 * sp.I * md.frequency(k) * (Ak0 - Abk0) - bk], [Ak0, Abk0],
                    dict=True)[0]
    initial = sp.simplify(sol0[Ak0])
    w.add("Initial conditions", getattr(md, "initial_prose", r"At leading order $w_0(\xi,0) = \sum a_k \sin k\pi\xi$ "
          r"and $\partial_t w_0(\xi, 0) = \sum b_k \sin k\pi\xi$ give"), _eq(A(k, 0), initial))
    return {"initial": InitialData(initial, ak, bk)}, w.steps


def solve_pass(r: Records) -> tuple[dict, Steps]:
    """amplitude -> ``solution`` (a :mod:`perturb.amplitude` class); UnsolvedAmplitudes names what is not."""
    amp, w = r["amplitude"], StepWriter()
    solution = _solve(amp.generic, amp.special, r["resonances"], amp.k, r["orders"].scales.tau, w)
    return {"solution": solution}, w.steps


def variants_pass(r: Records) -> tuple[dict, Steps]:
    """-> ``variants``: the same passes under each of the spec's other orderings, one step each."""
    from ..compiler import compile

    spec, order, w = r["problem"], r["order"], StepWriter()
    found = []
    for label, ordering in spec.variants:
        other_spec = spec.with_ordering(ordering=ordering, variants=())
        art = compile(other_spec, order, stop_after="initial")
        unsolved = ""
        try:
            art = compile(other_spec, order, stop_after="solve", resume=art)
            sol = art["solution"]
        except UnsolvedAmplitudes as exc:
            sol, unsolved = None, exc.reason
        other = _collect(art.records, sol, label, art.steps, unsolved=unsolved)
        found.append((label, other))
        tau = other.orders.scales.tau
        eqs = [other.generic.equation(tau), *[s.equation(tau) for s in other.special]]
        prose = (f"The same engine with the ordering changed to {label}: "
                 + other.resonances.describe() + ". ")
        if other.resonances.infinite_chain and not any(d for (kind, d), _ in other.generic.terms if kind == "A"):
            prose += ("But every coupling projects to zero (the integrals of the resonant forcing against the "
                      "modes vanish), so at first order no mode couples to another. ")
        if isinstance(sol, SubChain):
            p, ch = sol.step, sol.chain
            eqs.append(sp.Eq(sp.Symbol(rf"\alpha_{{{p}}}"), ch.alpha))
            prose += (f"The modes $k = {p}j$ form a closed infinite chain, solved exactly like the main one; "
                      rf"its deciding parameter is $\alpha_{{{p}}}$ (last line).")
        elif getattr(sol, "kind", "") == "line":   # every mode: the chain on the whole line
            eqs.append(sp.Eq(sp.Symbol(rf"\alpha_{{{sol.step}}}"), sol.chain.alpha))
            text = sol.describe()
            prose += (text[:1].upper() + text[1:] + rf"; its deciding parameter is $\alpha_{{{sol.step}}}$ "
                      r"(last line).")
        else:
            prose += (sol.describe() if sol is not None else unsolved) + "."
        w.add(f"Other resonance: {label}", prose, *eqs)
    return {"variants": tuple(found)}, w.steps


def analysis_pass(r: Records) -> tuple[dict, Steps]:
    """every record -> ``analysis`` (the :class:`StringDerivation`, without its steps: the driver has them)."""
    return {"analysis": _collect(r, r["solution"], r["problem"].title, (), variants=r.get("variants", ()))}, ()


def _collect(r: Records, solution, title: str, steps: Steps, *, variants: tuple = (),
             unsolved: str = "") -> StringDerivation:
    amp, ini = r["amplitude"], r["initial"]
    return StringDerivation(r["scaled"], r["fixed"], r["orders"], r["basis"], amp.k, r["harmonics"],
                            r["resonances"], amp.generic, amp.special, solution, ini.amplitude, ini.ak,
                            ini.bk, title=title, steps=tuple(steps), variants=variants, unsolved=unsolved)


def lower_pass(r: Records) -> tuple[dict, Steps]:
    """analysis (and ``second_order`` at order 2) -> ``ir``: the ModuleIR (:func:`.ir.build_ir`); its own
    steps are returned, not appended."""
    from .ir import build_ir

    d = dataclasses.replace(r["analysis"], steps=())
    ir = build_ir(r["problem"], d, r.get("second_order"))
    return {"ir": ir}, tuple(ir.derivation.steps)


def run(spec, order: int, log: Derivation | None = None) -> StringDerivation:
    """The analysis of ``spec`` at ``order`` (every pass up to ``analysis``), with its steps.

    ``log``, if given, receives the steps (wave-1 signature; new code uses :func:`perturb.compiler.compile`).
    """
    from ..compiler import compile

    art = compile(spec, order, stop_after="analysis")
    d = dataclasses.replace(art["analysis"], steps=art.steps)
    if log is not None:
        log.steps.extend(d.steps)
    return d


def _by_amplitude(expr: sp.Expr) -> sp.Expr:
    """Group a sum by its amplitude factors (A, dA/dtau, slow phases), each coefficient factored."""
    groups: dict = {}
    for term in sp.Add.make_args(expr):
        amp, rest = sp.Integer(1), sp.Integer(1)
        for f in sp.Mul.make_args(term):
            if f.has(A) or isinstance(f, sp.exp):
                amp *= f
            else:
                rest *= f
        groups[amp] = groups.get(amp, 0) + rest
    return sp.Add(*[bounded(_display_factor, c) * a
                    for a, c in sorted(groups.items(), key=lambda kv: sp.default_sort_key(kv[0]))])


#: :func:`.secular.display_factor` with each part factored by :func:`perturb.core.fast_algebra.factor_cancelled`
#: (the same product; a projection line of the pinned beam took 1.1 s in ``factor`` of the uncancelled sum,
#: 0.4 s cancelled first)
_display_factor = functools.partial(display_factor, factor=factor_cancelled)


def _projection_lines(parts, basis, k) -> list[sp.Eq]:
    """``F_q(xi) = ...`` (the forcing from mode k - q, divided by norm * phi_k) and its projection."""
    xi, phi, norm = basis.xi, basis.shape(k), basis.norm
    lines = []
    for q, integrand, value in parts:
        F = sp.Function(f"F_{{{q}}}")(xi)
        lines.append(sp.Eq(F, _by_amplitude(sp.expand(integrand / (norm * phi))), evaluate=False))
        lines.append(sp.Eq(norm * sp.Integral(F * phi, (xi, 0, 1)), value, evaluate=False))
    return lines


def _solve(generic: AmplitudeEquation, special, res: Resonances, k, tau, log: Derivation) -> Solution:
    """The amplitude system's solution (a :mod:`perturb.amplitude` class), or UnsolvedAmplitudes by name."""
    offsets = sorted(d for (kind, d), _ in generic.terms if kind == "A")
    conj = any(kind == "Abar" for s in special for (kind, _), _ in s.terms)
    if offsets in ([0], []) and not conj:   # [] : every projection vanished (dA/dtau = 0)
        f = generic.coefficient("A", 0)
        G = sp.simplify(sp.integrate(f, (tau, 0, tau), conds="none"))
        log.add("Solution of the amplitude equations",
                r"The equations decouple; each integrates in closed form:",
                sp.Eq(A(k, tau), A(k, 0) * sp.exp(G)))
        return ClosedForm(G, k, tau)
    if offsets in ([-1, 0, 1], [-1, 1]) and not conj:   # a zero diagonal is a three-term chain too
        for s in special:  # the low modes must be the generic equation with A_0 = 0
            gen = generic.rhs(tau).subs(k, s.k).subs(A(0, tau), 0)
            if sp.simplify(sp.expand(gen - s.rhs(tau))) != 0:
                raise NoClosedFormError(f"mode {s.k} does not follow the generic chain", where="chain")
        from .chain import solve_chain
        chain = solve_chain(generic.coefficient("A", 1), generic.coefficient("A", -1),
                            generic.coefficient("A", 0), k, tau, derivation=log)
        return Chain(chain)
    if set(offsets) - {0} == {-offsets[-1], offsets[-1]} and offsets[-1] > 1:   # +-p, any diagonal
        from .chain import line_solution
        try:   # every mode: the residue classes continued to k in Z by A_(-n) = -conj(A_n)
            return line_solution(generic, special, offsets[-1], k, tau, log)
        except (NoClosedFormError, UnsupportedError) as exc:
            line_reason = str(exc)
        sub = _subchain(generic, special, res, offsets[-1], k, tau, log)
        return dataclasses.replace(sub, unsolved=f"{sub.unsolved} (not on the whole line: {line_reason})")
    reason = (f"amplitude equations with offsets {offsets}" + (" and conjugate couplings" if conj else "")
              + " are derived but not solved in closed form")
    raise UnsolvedAmplitudes(reason + " (" + res.describe() + ")",
                             hint="the engine solves a diagonal system, the three-term chain k-1, k, k+1 and "
                                  "the closed sub-chain of offsets +-p; change the ordering (resonance)")


def _subchain(generic: AmplitudeEquation, special, res: Resonances, p: int, k, tau, log: Derivation) -> SubChain:
    """Offsets +-p: the modes k = p j form a closed chain in j (no conjugate coupling reaches them)."""
    from .chain import solve_chain
    j = sp.Symbol("j", integer=True, positive=True)
    coeff = {d: sp.expand(generic.coefficient("A", d).subs(k, p * j)) for d in (-p, 0, p)}
    for s in special:
        if int(s.k) % p == 0:
            gen = generic.rhs(tau).subs(k, s.k).subs(A(0, tau), 0)
            if sp.simplify(sp.expand(gen - s.rhs(tau))) != 0:
                raise UnsolvedAmplitudes(f"offsets {[-p, 0, p]}: mode {s.k} does not follow the generic stencil "
                                         f"of the sub-chain k = {p}j ({res.describe()})")
    log.add(f"The closed sub-chain of the modes k = {p}j",
            rf"With offsets $\pm {p}$ the modes split into {p} residue classes modulo {p}; the conjugate "
            rf"couplings reach only modes $k < {p}$, so the multiples $k = {p}j$ form a closed infinite chain "
            r"in $j$, solved exactly; the other classes stay coupled to conjugate amplitudes (equations above).",
            sp.Eq(sp.Derivative(A(p * j, tau), tau),
                  coeff[p] * A(p * (j + 1), tau) + coeff[-p] * A(p * (j - 1), tau) + coeff[0] * A(p * j, tau)))
    chain = solve_chain(coeff[p], coeff[-p], coeff[0], j, tau, derivation=log)
    couplings = ", ".join(f"mode {kk} by the conjugate of mode {nn}" for kk, nn in res.conjugate)
    unsolved = (f"the residue classes k not divisible by {p} stay coupled to conjugate amplitudes"
                + (f" ({couplings})" if couplings else "") + " and are not solved"
                + _reflection(generic, special, p, tau))
    return SubChain(p, chain, unsolved)


def _reflection(generic: AmplitudeEquation, special, p: int, tau) -> str:
    """Whether the low modes' conjugate couplings are the generic stencil continued to negative indices
    with ``A_{-n} = -conj(A_n)`` (sin(-n pi xi) = -sin(n pi xi)): the other residue classes then form
    bi-infinite chains.  Returns a clause for the refusal text (empty if no low mode couples)."""
    from .modes import Abar
    low = [s for s in special if int(s.k) % p and any(kind == "Abar" for (kind, _), _ in s.terms)]
    if not low:
        return ""
    bad = []
    for s in low:
        gen = generic.rhs(tau).subs(generic.k, s.k)
        gen = gen.replace(lambda e: isinstance(e, sp.Function) and e.func == A and e.args[0].is_Integer
                          and e.args[0] <= 0,
                          lambda e: -Abar(-e.args[0], tau) if e.args[0] != 0 else sp.Integer(0))
        diff = sp.simplify(sp.expand(gen - s.rhs(tau)))
        if diff != 0:
            bad.append(f"mode {s.k} differs by {diff}")
    if bad:
        return ("; the low modes are not the stencil continued to negative indices with A_(-n) = "
                "-conj(A_n) (" + "; ".join(bad) + ")")
    return ("; their equations are the stencil continued to negative indices with A_(-n) = -conj(A_n), "
            "so each pair of residue classes is one bi-infinite chain (not solved: its generating function "
            "is a Laurent series, which the chain solver does not handle)")
