"""The ModuleIR of an oscillator problem (typed blocks: perturb/ir/blocks.py).

Blocks: ``amplitudes``, ``x``, ``xdot`` ("expr" with closed-form amplitudes, or "composite" over the
"ode" block ``slow_flow``), ``modulation`` (polar right-hand side), ``modulation_autonomous`` and
``jacobian`` (when phase variables make the system autonomous), and, where derived, ``backbone``,
``steady_states``, ``frequency_response``, ``detuning_branches``, ``stability``, ``transition_curves``;
for several oscillators the single-mode, transverse (``transverse_matrix_J``, ``transverse_stability_J``,
``transverse_onset_J``: :mod:`.transverse`), coupled-branch (``coupled_branch``,
``coupled_branch_jacobian``, ``coupled_branch_stability``: :mod:`.branch_stability`) and mode blocks.

The approximation x_j = sum_{n<N} eps^n x_jn is a Laurent polynomial in e^{it}; with the amplitudes in
polar form (closed-form solutions) or Cartesian form (A = (p + i q)/2, integrated by an "ode" block) its
real part is printed as sums of cos/sin.  xdot is its total time derivative:
dx/dt = dx/dt|_states + eps dx/dtau|_states + eps sum_s dx/ds s'(tau).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import field
from typing import Any

import sympy as sp

from ..core.frozen import record
from ..core.linear import constant_matrix
from ..ir import Block, CompositeBlock, Condition, ExprBlock, ModuleIR, OdeBlock, Param
from . import laurent as L
from .blocks import EigenvaluesBlock
from .polar import cartesian_power, monomials
from .solve import closed_form


def _Eq(lhs, rhs):
    """An unevaluated equation for display (no equality test: that costs assumption queries)."""
    return sp.Eq(lhs, rhs, evaluate=False)


def _pyname(sym: sp.Symbol) -> str:
    name = re.sub(r"[^0-9a-zA-Z_]", "_", sym.name).strip("_")
    return name if name and not name[0].isdigit() else f"p_{name}"


def _approx_laurent(res) -> list[sp.Expr]:
    """Complex expression of x_j = sum_{n<N} eps^n x_jn (e^{ikt}, A, conj A, tau)."""
    nm, ex = res.normal, res.expansion
    eps, t = nm.spec.eps, nm.spec.time
    tau = res.modulation.tau
    slow = {nm.T[m]: eps ** (m - 1) * tau for m in range(1, nm.order + 1)}
    out = []
    for j in range(nm.n):       # expand of the sum, term by term (laurent.product; expand is additive)
        out.append(sp.Add(*[L.product(eps**n * sp.exp(sp.I * k * t), term[k].xreplace(slow))
                            for n, term in enumerate(ex.x[j][: nm.order]) for k in L.sorted_keys(term)]))
    return out


def _restored_real(res, expr: sp.Expr) -> sp.Expr:
    return res.expansion.restore(_real(expr))


def _real_of(res, expr: sp.Expr, polar: bool) -> sp.Expr:
    """The real part of a sum of monomials in A, conj(A) (:func:`_approx_laurent`) with A_j = a_j e^{i beta_j}/2
    (``polar``) or A_j = (p_j + i q_j)/2, term by term (:func:`.polar.monomials`; the same expression
    as ``_restored_real`` of the substituted sum), denominators restored."""
    mod = res.modulation
    n = len(mod.A)
    terms: list = []
    cache: dict = {}
    for cf, e, f, theta in monomials(expr, mod.A, mod.Ab):
        if polar:
            amp = sp.Mul(*[(mod.a[k] / 2) ** (e[k] + f[k]) for k in range(n)])
            terms.append((cf * amp, sp.expand(theta + sum(((e[k] - f[k]) * mod.beta[k] for k in range(n)),
                                                          sp.Integer(0)))))
        else:
            terms += [(cf * m, theta) for m in cartesian_power(e, f, mod.p, mod.q, cache)]
    return res.expansion.restore(L.real_part_grouped(terms))


def _real(expr: sp.Expr) -> sp.Expr:
    re, _ = L.real_imag(expr)
    return re


@record(frozen=False)
class _Ctx:
    """What every block builder needs."""

    res: Any
    dep: dict                                 # detuned frequencies -> Omega_0 + eps sigma + ...
    a0: tuple
    b0: tuple
    names: tuple[str, ...]
    blocks: list = field(default_factory=list)
    constants: list = field(default_factory=list)

    def fix(self, e: sp.Expr) -> sp.Expr:
        """``e`` with the detuned frequencies substituted (:attr:`dep`)."""
        return e.xreplace(self.dep) if self.dep else e

    def add(self, macro: str, name: str, doc: str, **data: Any) -> None:
        """Append the typed block of kind ``macro`` ("expr", "ode", "composite" or "eigenvalues")."""
        kind: type[Block] = {"expr": ExprBlock, "ode": OdeBlock, "composite": CompositeBlock,
                             "eigenvalues": EigenvaluesBlock}[macro]
        self.blocks.append(kind(name, doc, **data))


def _params(nm, single: bool) -> tuple[list[Param], tuple, tuple]:
    """Module parameters: the declared ones, then the initial amplitudes and phases."""
    spec, n = nm.spec, nm.n
    params = []
    for s in nm.params:
        meaning, default = spec.parameters[s]
        params.append(Param(_pyname(s), s, meaning, None if default is None else float(default)))
    a0 = tuple(sp.Symbol("a_0" if single else f"a_{j + 1}_0", real=True) for j in range(n))
    b0 = tuple(sp.Symbol("beta_0" if single else f"beta_{j + 1}_0", real=True) for j in range(n))
    for j in range(n):
        an, bn = ("a0", "beta0") if single else (f"a{j + 1}_0", f"beta{j + 1}_0")
        params.append(Param(an, a0[j], f"initial first-harmonic amplitude a{'' if single else j + 1}(0)",
                            float(spec.initial.get(an, 1.0))))
        params.append(Param(bn, b0[j], f"initial phase beta{'' if single else j + 1}(0)",
                            float(spec.initial.get(bn, 0.0))))
    return params, a0, b0


def _closed_form_blocks(c: _Ctx, cf: dict, xs: list) -> list:
    """amplitudes(tau), x(t), xdot(t) as "expr" blocks from the closed-form amplitudes."""
    res, fix = c.res, c.fix
    mod, eps, t = res.modulation, res.normal.spec.eps, res.normal.spec.time
    tau = mod.tau
    amps = mod.a + mod.beta
    c.add("expr", "amplitudes", "Slow amplitudes a_j(tau) and phases beta_j(tau) in closed form (tau = eps t).",
          args=(("tau", tau),), outputs=tuple(fix(cf[s]) for s in amps), output_names=tuple(map(str, amps)))
    res.log.add("Solution of the amplitude equations", "In closed form ($\\tau = \\varepsilon t$; "
                "$a_0$, $\\beta_0$ the initial amplitude and phase).",
                *[_Eq(sp.Function(str(s))(tau), fix(cf[s])) for s in amps])
    polar = {}
    for j in range(len(mod.A)):
        polar[mod.A[j]] = mod.a[j] / 2 * sp.exp(sp.I * mod.beta[j])
        polar[mod.Ab[j]] = mod.a[j] / 2 * sp.exp(-sp.I * mod.beta[j])
    xr = [_real_of(res, x, polar=True) for x in xs]
    sub = {s: cf[s].xreplace({tau: eps * t}) for s in amps} | {tau: eps * t}
    xt = [L.expand_subs(x, sub, fix) for x in xr]
    c.add("expr", "x", "The approximation x(t) = x_0 + eps x_1 + ... with the amplitudes in closed form.",
          args=(("t", t),), outputs=tuple(xt), output_names=c.names)
    c.add("expr", "xdot", "Time derivative of x(t) (differentiated exactly).", args=(("t", t),),
          outputs=tuple(L.diff(x, t) for x in xt), output_names=tuple(f"{n}dot" for n in c.names))
    return xr


def _linear_terms(rhs: tuple, states: list, tau: sp.Symbol) -> bool:
    """Whether every term of the (expanded) right-hand sides is free of ``tau`` and of degree 1 in the
    states: a cheap necessary condition for ``constant_matrix`` (a term free of the states, one of higher
    degree or one holding tau makes it return ``None``)."""
    st = set(states)
    for r in rhs:
        for term in sp.Add.make_args(r):
            if term.has(tau):
                return False
            deg = 0
            for fac in sp.Mul.make_args(term):
                base, expo = fac.as_base_exp()
                if base in st and expo.is_Integer:
                    deg += int(expo)
                elif fac.has(*st):
                    return True          # not a plain monomial: leave the decision to constant_matrix
            if deg != 1:
                return False
    return True


def _rotating_frame(mod, fix: Callable[[sp.Expr], sp.Expr], tau: sp.Symbol) -> tuple[tuple, tuple] | None:
    """``(omegas, frame_rhs)``: rotation rates ``omega_j`` of the amplitudes, ``A_j = B_j e^{i omega_j tau}``,
    chosen so that every autonomous phase ``gamma = c.beta + s tau`` of the modulation equations has
    ``c.omega + s = 0``, and the Cartesian right-hand side of ``B_j = (P_j + i Q_j)/2`` in the same state
    symbols, which is then free of ``tau``; ``None`` when the flow is autonomous already or no such frame
    makes it so.  (In that frame a damped forced flow settles to a fixed point, so its integration
    takes intervals growing with tau.)

    The rotation is done in complex form: with ``A_j = (P_j + i Q_j) e^{i omega_j tau}/2`` in the complex
    modulation equations ``A_j' = F_j`` (a Laurent polynomial in the slow exponentials),
    ``P_j' + i Q_j' = 2 e^{-i omega_j tau} F_j - i omega_j (P_j + i Q_j)``; the exponents of each term add
    up (no trigonometric rewriting, no cancellation), and the real and imaginary parts are read off
    term by term (:func:`.laurent.real_imag_terms`)."""
    if not mod.gamma_defs or not any(tau in e.free_symbols for e in mod.dp + mod.dq):
        return None
    n = len(mod.A)
    w = sp.symbols(f"_w0:{n}")
    eqs = [sum(sp.diff(g, b) * w[j] for j, b in enumerate(mod.beta)) + sp.diff(g, tau) for g in mod.gamma_defs]
    sols = list(sp.linsolve(eqs, w))
    if not sols:
        return None
    omegas = tuple(sp.sympify(o).xreplace({x: sp.Integer(0) for x in w}) for o in sols[0])
    p, q = list(mod.p), list(mod.q)
    raw_p, raw_q = [], []
    cache: dict = {}
    for j in range(n):
        terms = []
        for cf, e, f, theta in monomials(mod.F[j], mod.A, mod.Ab):
            phase = sp.expand(theta + tau * (sum(((e[k] - f[k]) * omegas[k] for k in range(n)), sp.Integer(0))
                                             - omegas[j]))
            terms += [(2 * cf * m, phase) for m in cartesian_power(e, f, mod.p, mod.q, cache)]
        re, im = L.real_imag_terms(terms)
        raw_p.append(re + omegas[j] * q[j])
        raw_q.append(im - omegas[j] * p[j])
    raw_rates = raw_p + raw_q
    dp, dq = [fix(e) for e in raw_p], [fix(e) for e in raw_q]
    out = []
    for e, raw in zip(dp + dq, raw_rates):
        if e is not raw or any(x.exp.is_negative and x.base.is_Add for x in e.atoms(sp.Pow)):
            e = sp.expand(e)     # (expanded already unless fix changed it or denominators are to multiply)
        if tau in e.free_symbols or e.has(sp.I):
            return None
        out.append(e)
    return omegas, tuple(out)


def _slow_flow_blocks(c: _Ctx, xs: list) -> list:
    """slow_flow (ode, Cartesian A = (p + iq)/2), amplitudes, x, xdot (composite) blocks."""
    res, fix = c.res, c.fix
    mod, eps, t = res.modulation, res.normal.spec.eps, res.normal.spec.time
    tau, n = mod.tau, len(mod.A)
    cart = {}
    for j in range(n):
        cart[mod.A[j]] = (mod.p[j] + sp.I * mod.q[j]) / 2
        cart[mod.Ab[j]] = (mod.p[j] - sp.I * mod.q[j]) / 2
    states = mod.p + mod.q
    rates = mod.dp + mod.dq
    init = tuple(c.a0[j] * sp.cos(c.b0[j]) for j in range(n)) + tuple(c.a0[j] * sp.sin(c.b0[j]) for j in range(n))
    rhs = tuple(fix(e) for e in rates)
    matrix = (constant_matrix(rhs, states, tau) if len(states) == 2 and _linear_terms(rhs, states, tau)
              else None)      # core/linear.py: exp(tau M)
    frame = _rotating_frame(mod, fix, tau) if matrix is None else None
    if matrix is None:
        c.add("ode", "slow_flow", "The modulation equations in Cartesian form, A_j = (p_j + i q_j)/2, integrated "
              "numerically (no closed form found).", states=states, rhs=rhs, tau=tau, initial=init,
              frame=None if frame is None else frame[0], frame_rhs=None if frame is None else frame[1])
    else:
        c.add("ode", "slow_flow", "The modulation equations in Cartesian form, A_j = (p_j + i q_j)/2, solved in "
              "closed form (a linear system with constant coefficients).", states=states, rhs=rhs, tau=tau,
              initial=init, matrix=tuple(matrix))
    amps = tuple(sp.sqrt(mod.p[j] ** 2 + mod.q[j] ** 2) for j in range(n)) + \
        tuple(sp.atan2(mod.q[j], mod.p[j]) for j in range(n))
    c.add("composite", "amplitudes", "Slow amplitudes a_j(tau) and phases beta_j(tau).", args=(("tau", tau),),
          outputs=amps, output_names=tuple(str(s) for s in mod.a + mod.beta), states=states, source="slow_flow",
          tau_expr=tau)
    if matrix is None:
        res.log.add("Solution of the amplitude equations", "No closed form was found; the evaluator integrates "
                    "the modulation equations numerically in Cartesian form $A_j = (p_j + i q_j)/2$ (regular at "
                    "$a_j = 0$), from $p_j(0) = a_{j0}\\cos\\beta_{j0}$, $q_j(0) = a_{j0}\\sin\\beta_{j0}$.",
                    *[_Eq(sp.Symbol(f"{s}'"), fix(r)) for s, r in zip(states, rates)])
    else:
        h = sp.simplify(matrix.trace() / 2)
        lam2 = sp.factor(sp.expand(h**2 - matrix.det()))
        lam = sp.Symbol("lambda")
        y, y0 = sp.Matrix(states), sp.Matrix([sp.Symbol(f"{s}_0") for s in states])
        res.log.add("Solution of the amplitude equations",
                    "In Cartesian form $A_j = (p_j + i q_j)/2$ the modulation equations are linear with constant "
                    "coefficients, $y' = M y$, so $y(\\tau) = e^{\\tau M} y(0)$; by Cayley--Hamilton "
                    "($(M - hI)^2 = \\lambda^2 I$, $h = \\mathrm{tr}\\,M/2$, $\\lambda^2 = h^2 - \\det M$) the "
                    "exponential is elementary.  $\\lambda^2 > 0$: exponential growth or decay "
                    "(inside an unstable region); $\\lambda^2 < 0$: bounded oscillation; $\\lambda^2 = 0$: the "
                    "transition.  Initial values $p_j(0) = a_{j0}\\cos\\beta_{j0}$, $q_j(0) = a_{j0}\\sin\\beta_{j0}$.",
                    _Eq(sp.Symbol("M"), matrix), _Eq(sp.Symbol("h"), h), _Eq(sp.Symbol("lambda^2"), lam2),
                    _Eq(y, sp.exp(h * tau) * (sp.cosh(lam * tau) * y0
                                               + sp.sinh(lam * tau) / lam * (matrix - h * sp.eye(2)) * y0)))
    xr = [_real_of(res, x, polar=False) for x in xs]
    xt = [L.expand_subs(x, {tau: eps * t}, fix) for x in xr]
    xd = []
    for x in xr:   # total derivative along the slow flow: sum_s (dx/ds) s' kept as products (not expanded)
        ex = L.expanded(x)
        d = L.diff(ex, t) + eps * L.diff(ex, tau)
        d += eps * sp.Add(*[sp.Mul(L.diff(ex, s), r) for s, r in zip(states, rates)])
        xd.append(d.xreplace({tau: eps * t} | c.dep))      # tau = eps t and fix in one pass (disjoint)
    common = {"args": (("t", t),), "states": states, "source": "slow_flow", "tau_expr": eps * t}
    c.add("composite", "x", "The approximation x(t) = x_0 + eps x_1 + ..., amplitudes from the slow flow.",
          outputs=tuple(xt), output_names=c.names, **common)
    c.add("composite", "xdot", "Time derivative of x(t) along the slow flow.", outputs=tuple(xd),
          output_names=tuple(f"{n}dot" for n in c.names), **common)
    return xr


def _modulation_blocks(c: _Ctx) -> None:
    """The polar modulation equations, their autonomous form and its Jacobian."""
    mod, fix = c.res.modulation, c.fix
    margs = (("tau", mod.tau),) + tuple((str(s), s) for s in mod.a + mod.beta)
    c.add("expr", "modulation", "Right-hand side of the polar modulation equations (a_j', beta_j') in "
          "tau = eps t.", args=margs, outputs=tuple(fix(e) for e in mod.da + mod.dbeta),
          output_names=tuple(f"d{s}/dtau" for s in mod.a + mod.beta))
    if not mod.gammas:
        return
    sargs = tuple((str(s), s) for s in mod.auto_states)
    c.add("expr", "modulation_autonomous", "Autonomous polar modulation equations "
          + ", ".join(f"{g} = {d}" for g, d in zip(mod.gammas, mod.gamma_defs)) + ".", args=sargs,
          outputs=tuple(fix(e) for e in mod.auto_rhs), output_names=tuple(f"d{s}/dtau" for s in mod.auto_states))
    J = L.jacobian(mod.auto_rhs, mod.auto_states).applyfunc(fix)
    c.add("expr", "jacobian", "Jacobian d(rhs)/d(states) of the autonomous modulation equations, states ("
          + ", ".join(map(str, mod.auto_states)) + "); at a steady state its eigenvalues decide stability.",
          args=sargs, outputs=(J,), output_names=("J",))


def _steady_blocks(c: _Ctx) -> None:
    """Backbone, limit cycles, frequency response and stability, transition curves (where derived)."""
    mod, st, fix = c.res.modulation, c.res.steady, c.fix
    single = len(mod.a) == 1
    if st.backbone:
        c.add("expr", "backbone", "Nonlinear frequency omega(a) = omega + eps beta'(a)." if mod.free else
              "Backbone: the forcing frequency midway between the two frequency-response branches.",
              args=tuple((str(s), s) for s in mod.a), outputs=tuple(fix(e) for e in st.backbone),
              output_names=tuple(f"omega{'' if single else j + 1}" for j in range(len(mod.a))))
        c.constants.append(("FREQUENCY", tuple(fix(e) for e in st.backbone)))
    if st.amplitudes:
        k = range(1, len(st.amplitudes) + 1)
        c.constants.append(("STEADY_AMPLITUDES", tuple(st.amplitudes)))
        c.constants.append(("STEADY_FREQUENCIES", tuple(st.frequency_at_steady)))
        c.add("expr", "steady_states", "Steady amplitudes (limit cycles), their frequencies and the growth rate "
              "da'/da there (stable when negative).", args=(),
              outputs=tuple(st.amplitudes) + tuple(fix(w) for w in st.frequency_at_steady)
              + tuple(st.amplitude_stability),
              output_names=tuple(f"a_{i}" for i in k) + tuple(f"omega_{i}" for i in k)
              + tuple(f"growth_{i}" for i in k))
    if st.response is not None:
        a = (("a", mod.a[0]),)
        c.add("expr", "frequency_response", "Frequency-response relation (== 0 on steady states).", args=a,
              outputs=(fix(st.response),), output_names=("residual",))
        if st.branches:
            c.add("expr", "detuning_branches", f"The detuning {st.detuning} on the steady states of amplitude a "
                  "(both branches; nan where none).", args=a, outputs=tuple(fix(b) for b in st.branches),
                  output_names=tuple(f"{st.detuning}_{i + 1}" for i in range(len(st.branches))))
        c.add("expr", "stability", "Trace and determinant of the Jacobian at the steady state of amplitude a "
              "(stable: trace < 0 and det > 0).", args=a, outputs=(fix(st.trace), fix(st.det)),
              output_names=("trace", "det"))
    _mode_blocks(c)
    if st.transition:
        c.constants.append(("TRANSITION_CURVES", tuple(st.transition)))
        c.add("expr", "transition_curves", f"Transition curves {st.transition_param}(eps) between bounded and "
              "growing solutions (zero eigenvalue of the amplitude system).", args=(),
              outputs=tuple(st.transition),
              # "delta_curve_1", not "delta_1": that may be a parameter (the detuning delta = 1 + eps delta_1)
              output_names=tuple(f"{st.transition_param}_curve_{i + 1}" for i in range(len(st.transition))))


def _mode_blocks(c: _Ctx) -> None:
    """Steady states of several oscillators (:mod:`.steady`): each oscillator alone (others at zero) and the
    phase-locked coupled modes; one block per result and one appendix step each."""
    st, fix, log = c.res.steady, c.fix, c.res.log
    for sm in st.single_modes:
        J, s1, a = sm.dof + 1, sm.steady, sm.a
        args = ((str(a), a),)
        if s1.response is None:
            c.add("expr", f"backbone_{J}", f"Backbone of oscillator {J} alone (the others at zero): omega_{J}({a}).",
                  args=args, outputs=tuple(fix(e) for e in s1.backbone), output_names=(f"omega{J}",))
            log.add(f"Backbone of oscillator {J} alone", "The other amplitudes are zero (an invariant subspace).",
                    *[_Eq(sp.Symbol(f"omega_{J}"), e) for e in s1.backbone])
            continue
        c.add("expr", f"frequency_response_{J}", f"Frequency-response relation of oscillator {J} alone "
              "(the others at zero; == 0 on steady states).", args=args, outputs=(fix(s1.response),),
              output_names=("residual",))
        if s1.branches:
            c.add("expr", f"detuning_branches_{J}", f"The detuning {s1.detuning} on the steady states of "
                  f"oscillator {J} alone, amplitude {a} (nan where none).", args=args,
                  outputs=tuple(fix(b) for b in s1.branches),
                  output_names=tuple(f"{s1.detuning}_{i + 1}" for i in range(len(s1.branches))))
        if s1.backbone:
            c.add("expr", f"backbone_{J}", f"Backbone of oscillator {J} alone: the forcing frequency midway "
                  "between its two branches.", args=args, outputs=tuple(fix(e) for e in s1.backbone),
                  output_names=(f"omega{J}",))
        c.add("expr", f"stability_{J}", f"Trace and determinant of the Jacobian in ({a}, {sm.gamma}) of "
              f"oscillator {J} alone (stable within its subspace: trace < 0 and det > 0).", args=args,
              outputs=(fix(s1.trace), fix(s1.det)), output_names=("trace", "det"))
        log.add(f"Oscillator {J} alone", f"The other amplitudes are zero (an invariant subspace); "
                f"${sp.latex(sm.gamma)} = {sp.latex(sm.gamma_def)}$.", _Eq(s1.response, 0),
                *[_Eq(s1.detuning, b) for b in s1.branches],
                _Eq(sp.Symbol(r"\operatorname{tr} J"), s1.trace), _Eq(sp.Symbol(r"\det J"), s1.det))
    from .transverse import transverse_blocks

    transverse_blocks(c)
    for cb in getattr(st, "coupled_branches", ()):
        names = tuple(f"{cb.other}_squared_{i + 1}" for i in range(len(cb.other_squared)))
        c.add("expr", "coupled_branch", f"Steady states with both amplitudes nonzero: {cb.fixed} (saturated, "
              f"independent of the forcing) and {cb.other}^2 on each branch (nan or negative where none).",
              args=(), outputs=(fix(cb.fixed_value),) + tuple(fix(r) for r in cb.other_squared),
              output_names=(str(cb.fixed),) + names)
        log.add("Coupled branch (saturation)", f"With both amplitudes nonzero, ${sp.latex(cb.fixed)}$ follows "
                "from a sub-system in one amplitude and one phase; the other amplitude from the remaining "
                "equations.", _Eq(cb.fixed, cb.fixed_value), *[_Eq(cb.other**2, r) for r in cb.other_squared])
    from .branch_stability import branch_stability_blocks

    branch_stability_blocks(c)
    for cm in st.coupled_modes:
        tag = "in_phase" if cm.gamma0 == 0 else "anti_phase"
        args = tuple((str(a), a) for a in cm.amplitudes)
        c.add("expr", f"mode_{tag}", f"Phase-locked mode {cm.gamma} = {cm.gamma0} ({tag.replace('_', '-')}): the "
              f"internal detuning {cm.detuning} at which it has amplitudes {cm.amplitudes}, and its frequency.",
              args=args, outputs=(fix(cm.detuning_of_a), fix(cm.frequency)),
              output_names=(f"{cm.detuning}_on_mode", "omega"))
        steps = [_Eq(cm.detuning, cm.detuning_of_a), _Eq(sp.Symbol("omega"), cm.frequency)]
        if cm.branches:
            a1 = cm.amplitudes[0]
            c.add("expr", f"backbone_{tag}", f"At exact tuning {cm.detuning} = 0: the {tag.replace('_', '-')} "
                  f"mode branches {cm.amplitudes[1]}({a1}) and their frequencies.", args=((str(a1), a1),),
                  outputs=tuple(fix(b) for b in cm.branches) + tuple(fix(w) for w in cm.branch_frequencies),
                  output_names=tuple(f"a2_{i + 1}" for i in range(len(cm.branches)))
                  + tuple(f"omega_branch_{i + 1}" for i in range(len(cm.branches))))  # omega_1 may be a parameter
            steps += [_Eq(cm.amplitudes[1], b) for b in cm.branches]
            steps += [_Eq(sp.Symbol("omega"), w) for w in cm.branch_frequencies]
        log.add(f"Coupled mode ${sp.latex(cm.gamma)} = {sp.latex(cm.gamma0)}$", "Phase-locked steady state "
                f"($\\sin {sp.latex(cm.gamma)} = 0$, every $a_j' = 0$); ${sp.latex(cm.gamma)}' = 0$ gives the "
                "detuning on the mode, and the branches at exact tuning.", *steps)


def _conditions(nm, params: list[Param], a0: tuple, fix: Callable[[sp.Expr], sp.Expr]) -> tuple[Condition, ...]:
    """The parameter domain the derivation assumes, as :class:`~perturb.ir.Condition` records.

    * A parameter declared positive (nonnegative) in the spec must be so: refused otherwise.
    * The nonlinear terms must be small against the linear ones at the initial amplitudes: for every
      perturbation term ``eps^p c x^i x'^j x''^k`` of degree ``d = i + j + k >= 2`` of equation ``n``
      (frequency ``omega_n``), the small quantity ``eps^p |c| A^(d-1) omega_n^(j + 2k - 2)`` with
      ``A = sqrt(sum a_j0^2)`` is warned above 0.3 (the bound on eps): the expansion orders the terms by
      powers of eps, which holds only while this product is small.
    """
    eps = nm.spec.eps
    out = []
    for p in params:
        if p.symbol.is_positive or p.symbol.is_nonnegative:
            strict = bool(p.symbol.is_positive)
            test = sp.Le(p.symbol, 0, evaluate=False) if strict else sp.Lt(p.symbol, 0, evaluate=False)
            out.append(Condition(test, f"{p.name} must be {'>' if strict else '>='} 0: the spec declares "
                                       f"{p.symbol} {'positive' if strict else 'nonnegative'} ({p.meaning})",
                                 refuse=True))
    rename = {p.symbol: sp.Symbol(p.name) for p in params} | {eps: sp.Symbol("eps")}
    amp = a0[0] if len(a0) == 1 else sp.sqrt(sum(a**2 for a in a0))
    amp_text = sp.sstr(amp.xreplace(rename))
    seen = set()
    n = nm.n
    for j, terms in enumerate(nm.pert):
        w = fix(sp.sympify(nm.omegas[j])).subs(eps, 0)
        for order in sorted(terms):
            for coeff, mono in terms[order]:
                degree = sum(mono)
                if degree < 2 or 0 not in coeff:
                    continue
                derivs = sum(mono[n:2 * n]) + 2 * sum(mono[2 * n:])
                measure = eps**order * sp.Abs(fix(coeff[0])) * amp ** (degree - 1) * w ** (derivs - 2)
                measure = L.powsimp(measure)
                if measure in seen or measure.is_number:
                    continue
                seen.add(measure)
                text = sp.sstr(measure.xreplace(rename))
                out.append(Condition(sp.StrictGreaterThan(measure, sp.Rational(3, 10), evaluate=False),
                                     f"{text} = {{value}} is not small (> 0.3): the expansion treats the "
                                     f"degree-{degree} terms of order eps^{order} as small against the linear ones "
                                     f"at the initial amplitude ({amp_text}); lower the amplitude or eps",
                                     refuse=False, measure=measure))
    return tuple(out)


def build_ir(res) -> ModuleIR:
    """The ModuleIR of a derivation (blocks: see the module docstring and perturb/ir/blocks.py)."""
    nm, mod = res.normal, res.modulation
    spec = nm.spec
    eps, t = spec.eps, spec.time
    dep = {d: d0 + sum((eps ** (m + 1) * s for m, s in enumerate(ss)), sp.Integer(0))
           for d, (d0, ss) in nm.detuned.items()}

    params, a0, b0 = _params(nm, nm.n == 1)
    c = _Ctx(res, dep, a0, b0, tuple(u.func.__name__ for u in spec.unknowns))
    fix = c.fix
    xs = _approx_laurent(res)
    cf = closed_form(mod, a0, b0)
    xr = _closed_form_blocks(c, cf, xs) if cf is not None else _slow_flow_blocks(c, xs)
    N = nm.order
    series = "x = x_0" if N == 1 else f"x = \\sum_{{n=0}}^{{{N - 1}}} \\varepsilon^n x_n"
    tmax = sp.latex(sp.Float(spec.tmax, 3) if spec.tmax != 1 else 1)
    res.log.add("Approximation", f"${series}$ with the amplitudes above; its error is "
                f"$O(\\varepsilon^{{{N}}})$ uniformly for $0 \\le t \\le {tmax}/\\varepsilon$ (checked against a "
                "numerical solution of the full equations).", *[_Eq(sp.Function(n)(t), x) for n, x in zip(c.names, xr)])
    _modulation_blocks(c)
    _steady_blocks(c)
    summary = f"{spec.title or spec.name}: multiple scales to order {N}; " + (
        "closed-form amplitudes" if cf is not None else "slow flow solved in closed form, linear with constant "
        "coefficients" if any(b.name == "slow_flow" and b.get("matrix") for b in c.blocks)
        else "slow flow integrated numerically")
    validity = sp.Float(spec.tmax) / eps if spec.tmax != 1 else 1 / eps
    return ModuleIR(name=spec.name, title=spec.title or spec.name, kind="oscillator", eps=eps,
                    params=tuple(params), blocks=tuple(c.blocks), derivation=res.log, validity_time=validity,
                    order=N, summary=summary, constants=tuple(c.constants),
                    conditions=_conditions(nm, params, a0, fix))
