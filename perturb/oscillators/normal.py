"""From the spec to the normal form  x_j'' + omega_j^2 x_j + sum_{p>=1} eps^p P_jp(x, x', x'', e^{ikT0}) = 0.

Steps (each checked, each a SpecError with a hint when it fails):

1. x_j(t), x_j'(t), x_j''(t) are replaced by symbols X_j, V_j, W_j; the ordering is substituted.
2. Explicit time enters only through exponentials of linear functions of t (sin/cos are rewritten):
   exp(i c(eps) t) with c = c_0 + eps c_1 + eps^2 c_2 + ... becomes  Z_{c_0} exp(i c_1 T1) exp(i c_2 T2)...,
   Z_{c_0} = e^{i c_0 T0} a fast exponential.  A detuned forcing frequency (``detuning``, Omega = Omega_0 +
   eps sigma) is substituted first, so c_0 = Omega_0 and its coefficients are expanded about Omega_0; a
   detuned natural frequency (omega_2 = 2 omega_1 + eps sigma, in the O(1) operator) stays a symbol in c_0.
   Explicit t is therefore never treated as a constant, and never expanded into secular t sin t terms.
3. The equation is divided by the coefficient of x_j'' and expanded in eps to O(eps^N); non-polynomial
   functions of the unknowns are Taylor-expanded by this series (the log says so); what remains must be
   polynomial in the unknowns.
4. The O(1) part must be the harmonic oscillator W_j + omega_j^2 X_j with omega_j^2 > 0: no O(1)
   damping, coupling or nonlinearity.  An O(1) *nonresonant* forcing (hard excitation, for super- and
   subharmonic resonances) is allowed: its particular solution joins x_j0.
"""

from __future__ import annotations

from dataclasses import field

import sympy as sp

from ..core.frozen import record
from ..core.series import eps_series, truncate
from ..errors import SpecError, UnsupportedError
from .spec import Oscillators


@record(frozen=False)
class Normal:
    """The problem in normal form (see the module docstring)."""

    spec: Oscillators
    order: int
    X: tuple[sp.Symbol, ...]
    V: tuple[sp.Symbol, ...]
    W: tuple[sp.Symbol, ...]
    omegas: tuple[sp.Expr, ...]
    T: tuple[sp.Symbol, ...]                       # T0, T1, ..., TN
    detuned: dict                                  # Omega -> (Omega_0, (s_1, ..., s_N))
    params: tuple[sp.Symbol, ...]                  # declared O(1) parameters, spec order
    pert: tuple[dict, ...]                         # per equation: {p: [(coefficient Laurent, monomial)]}
    zkeys: dict                                    # Z symbol -> fast frequency
    notes: list[str] = field(default_factory=list)
    substituted: tuple[sp.Expr, ...] = ()          # equations after ordering (for the log / reference)
    forcing: tuple[dict, ...] = ()                 # O(1) nonresonant forcing (hard excitation), Laurent

    @property
    def n(self) -> int:
        return len(self.X)

    def fresh(self, name: str, **assumptions) -> sp.Symbol:
        """A symbol named ``name``, renamed (``name_s``) if it would clash with a symbol of the spec."""
        return _fresh(name, _spec_names(self.spec), **assumptions)

    def reduce(self, key: sp.Expr) -> sp.Expr:
        """A fast frequency at eps = 0 of the detuning relations (Omega -> Omega_0)."""
        return sp.expand(key.xreplace({d: v[0] for d, v in self.detuned.items()}))

    def detuned_phase(self, diff: sp.Expr) -> sp.Expr:
        """For a frequency difference with reduce(diff) = 0, the slow phase (diff) T0 = sum s_m T_m."""
        diff = sp.expand(diff)
        phase, rest = sp.Integer(0), diff
        for d, (d0, ss) in sorted(self.detuned.items(), key=lambda kv: sp.default_sort_key(kv[0])):
            c = diff.coeff(d)
            if c != 0:
                rest = sp.expand(rest - c * (d - d0))
                phase += c * sum(s * self.T[m + 1] for m, s in enumerate(ss))
        if rest != 0:
            raise AssertionError(f"frequency difference {diff} is not a detuning")
        return sp.expand(phase)


def _spec_names(spec: Oscillators) -> set[str]:
    """Names of every symbol the spec uses (engine symbols must not clash with them)."""
    exprs = list(spec.equations) + list(spec.ordering) + list(spec.ordering.values()) + list(spec.detuning) \
        + list(spec.detuning.values()) + list(spec.parameters)
    return {s.name for e in exprs for s in sp.sympify(e).free_symbols}


def _fresh(name: str, taken: set[str], **assumptions) -> sp.Symbol:
    base = name
    while name in taken:
        name += "s" if name != base else "_s"
    return sp.Symbol(name, **assumptions)


def _divide_inertia(Es, cw, j, names, X, V, W, eps, order, spec, zkeys) -> sp.Expr:
    """Es / cw expanded in eps, for a coefficient cw = c_0 + eps c_1(x, x', x'') + ... of x_j'' whose state
    dependence is O(eps) (nonlinear inertia: x'' (1 + eps x^2), eps x_i x_k x_k'' couplings):
    1/cw = (1/c_0) sum_m (-q)^m with q = (cw - c_0)/c_0, truncated at O(eps^order)."""
    if sp.diff(Es, W[j], 2) != 0:
        raise UnsupportedError(f"equation {j + 1} is not linear in {names[j]}'' (it contains a power or a "
                               f"function of {names[j]}'')", hint="write the inertia term as "
                               "(coefficient) * x''", where="equations")
    ser = eps_series(cw, eps, order)
    c0 = ser[0]
    if c0.has(*X, *V, *W):
        shown = _display(c0, spec, X, V, W, zkeys)
        raise UnsupportedError(f"the coefficient of {names[j]}'' in equation {j + 1}, {shown}, depends on the "
                               "state at O(1): the leading problem is not a harmonic oscillator",
                               hint="order the state-dependent inertia with eps (e.g. eps*x**2*x'')",
                               where="equations")
    if c0 == 0:
        raise SpecError(f"the coefficient of {names[j]}'' in equation {j + 1} vanishes at eps = 0",
                        hint="the leading problem must contain x_j''", where="equations")
    q = sp.expand(sum((eps**p * c for p, c in enumerate(ser) if p), sp.Integer(0)) / c0)
    inv, power = sp.Integer(1), sp.Integer(1)
    for _ in range(order):
        power = truncate(sp.expand(-power * q), eps, order)
        inv += power
    return truncate(sp.expand(Es * inv / c0), eps, order)


def _forcing_detunings(spec: Oscillators, detuned: dict) -> dict:
    """{Omega: Omega_0 + eps s_1 + ...} for the detuned frequencies that enter the equations only through
    explicit time (forcing or parametric frequencies).

    They are substituted before the eps-series: Omega t = Omega_0 T0 + s_1 T1 + ..., and every coefficient
    (a particular amplitude K/(omega^2 - Omega^2), a factor Omega^2 of a base excitation) is expanded about
    Omega_0, so the modulation equations are polynomial in the detunings and the steady states give the
    detuning as a function of the amplitude.  A detuned *natural* frequency (omega_2 = 2 omega_1 + eps
    sigma, in the O(1) operator) stays a symbol: the O(1) operator needs it.
    """
    t, eps = spec.time, spec.eps
    if not detuned:
        return {}
    natural: set = set()
    for E in spec.equations:
        stripped = E.xreplace(spec.ordering).replace(
            lambda e: isinstance(e, sp.Function) and not isinstance(e, sp.core.function.AppliedUndef)
            and e.has(t), lambda e: sp.Integer(1))
        natural |= {d for d in detuned if stripped.has(d)}
    return {d: d0 + sum((eps ** (m + 1) * s for m, s in enumerate(ss)), sp.Integer(0))
            for d, (d0, ss) in detuned.items() if d not in natural}


def normalize(spec: Oscillators, order: int) -> Normal:
    """Bring the spec to normal form (module docstring); raises SpecError on a bad spec."""
    t, eps = spec.time, spec.eps
    n = len(spec.unknowns)
    names = [u.func.__name__ for u in spec.unknowns]
    taken = _spec_names(spec)
    X = tuple(sp.Symbol(f"_x{i}") for i in range(n))          # x_i(t), x_i'(t), x_i''(t)
    V = tuple(sp.Symbol(f"_v{i}") for i in range(n))
    W = tuple(sp.Symbol(f"_w{i}") for i in range(n))
    T = tuple(_fresh(f"T_{m}", taken, real=True) for m in range(order + 1))
    params = tuple(spec.parameters)
    declared = set(params) | {t, eps}
    notes: list[str] = []

    # -- detuning relations -------------------------------------------------------------------------
    detuned: dict = {}
    for d, rel in spec.detuning.items():
        if not isinstance(d, sp.Symbol):
            raise SpecError(f"detuning key {d} is not a symbol", hint="write {Omega: 1 + eps*sigma}",
                            where="detuning")
        bad = rel.free_symbols - declared - set(spec.detuning)
        if bad:
            raise SpecError(f"unknown symbol(s) {sorted(map(str, bad))} in the detuning of {d}",
                            hint="declare them in parameters= or fix the spelling", where="detuning")
        ser = eps_series(rel, eps, order)
        if any(c.has(*spec.detuning) for c in ser[1:]) or ser[0].has(d):
            raise SpecError(f"detuning of {d} must be Omega_0 + eps*sigma + ... with the corrections free of "
                            "detuned frequencies", where="detuning")
        detuned[d] = (ser[0], tuple(ser[1:]))

    # -- ordering -----------------------------------------------------------------------------------
    for k, v in spec.ordering.items():
        bad = v.free_symbols - declared
        if bad:
            raise SpecError(f"unknown symbol(s) {sorted(map(str, bad))} in the ordering of {k}",
                            hint="declare them in parameters= (symbol: (meaning, default)) or fix the spelling",
                            where="ordering")
    allowed = declared | set(spec.detuning) | set(spec.ordering)
    forcing_dep = _forcing_detunings(spec, detuned)
    subs_u = {}
    for i, u in enumerate(spec.unknowns):
        subs_u[u.diff(t, 2)] = W[i]
        subs_u[u.diff(t)] = V[i]
    substituted, pert, zkeys, omegas, forcings = [], [], {}, [], []
    zsym: dict = {}
    for j, E in enumerate(spec.equations):
        used = E.free_symbols - allowed
        if used:
            raise SpecError(f"parameter(s) {sorted(map(str, used))} of equation {j + 1} have no ordering",
                            hint="give each an ordering (e.g. {mu: eps*mu_hat}) or declare it O(1) in "
                                 "parameters= as symbol: (meaning, default)", where="ordering")
        for k in spec.ordering:
            if isinstance(k, sp.Symbol) and not any(e.has(k) for e in spec.equations):
                raise SpecError(f"ordering names {k}, which appears in no equation",
                                hint="remove it or fix its spelling", where="ordering")
        funcs = {f for f in E.atoms(sp.core.function.AppliedUndef)} - set(spec.unknowns)
        if funcs:
            raise SpecError(f"equation {j + 1} contains unknown function(s) {sorted(map(str, funcs))}",
                            hint="list every unknown in unknowns=", where="unknowns")
        for d in E.atoms(sp.Derivative):
            if d.derivative_count > 2:
                raise UnsupportedError(f"derivative {d} of order > 2 in equation {j + 1}",
                                       hint="write the problem as second-order oscillators", where="equations")
        Es = E.xreplace(subs_u)       # x'' and x' are whole nodes; subs() where a derivative is left
        Es = (Es if not Es.has(sp.Derivative) else E.subs(subs_u)).xreplace(dict(zip(spec.unknowns, X)))
        Es = Es.xreplace(spec.ordering)
        substituted.append(Es)
        if forcing_dep:
            Es = Es.xreplace(forcing_dep)

        # explicit time -> fast exponentials Z and slow phases
        Es = Es.replace(lambda e: isinstance(e, (sp.sin, sp.cos, sp.tan, sp.sinh, sp.cosh)) and e.has(t),
                        lambda e: e.rewrite(sp.exp))
        Es = sp.expand(Es, power_base=False, mul=True, multinomial=True, power_exp=True, log=False)

        def fast(e):
            arg = e.args[0]
            c = sp.expand(arg / t)
            if c.has(t) or sp.expand(arg - c * t) != 0:
                raise UnsupportedError(f"explicit time enters through exp({arg}), not linear in {t}",
                                       hint="explicit time must appear as sin/cos/exp of (frequency)*t",
                                       where="equations")
            ser = eps_series(c / sp.I, eps, order)
            k0 = sp.expand(ser[0])
            if k0 not in zsym:
                zsym[k0] = sp.Symbol(f"_z{len(zsym)}")
                zkeys[zsym[k0]] = k0
            slow = sp.exp(sp.I * sum(s * T[m + 1] for m, s in enumerate(ser[1:])))
            return zsym[k0] * slow

        Es = Es.replace(lambda e: isinstance(e, sp.exp) and e.has(t), fast)
        if Es.has(t):
            raise UnsupportedError(f"explicit time {t} in equation {j + 1} outside sin/cos/exp of (frequency)*t",
                                   hint="time may only enter through periodic functions", where="equations")
        cw = sp.diff(Es, W[j])
        if cw == 0:
            raise SpecError(f"equation {j + 1} does not contain {names[j]}''",
                            hint="order the equations like the unknowns: x_j'' + ... = 0", where="equations")
        if cw.has(*X, *V, *W):
            Es = _divide_inertia(Es, cw, j, names, X, V, W, eps, order, spec, zkeys)
            notes.append(f"Equation {j + 1}: the state-dependent coefficient of ${names[j]}''$ is "
                         f"$O(\\varepsilon)$; the equation was divided by it and expanded in $\\varepsilon$ to "
                         f"$O(\\varepsilon^{{{order}}})$.")
        else:
            Es = sp.expand(Es / cw)
        had_fun = any(f.has(*X, *V, *W) for f in Es.atoms(sp.Function))
        coeffs = eps_series(Es, eps, order)
        if had_fun:
            notes.append(f"Equation {j + 1}: the non-polynomial terms were Taylor-expanded in $\\varepsilon$ "
                         f"to $O(\\varepsilon^{{{order}}})$.")
        variables = X + V + W + tuple(zkeys)
        for p, c in enumerate(coeffs):
            if not c.is_polynomial(*X, *V, *W):
                raise SpecError(f"equation {j + 1} at O(eps^{p}) is not polynomial in the unknowns: {c}",
                                hint="scale the amplitude (e.g. x = sqrt(eps)*u) so that the nonlinearity "
                                     "is Taylor-expanded by the eps series", where="equations")
        # O(1) operator
        c0 = coeffs[0]
        rest = sp.expand(c0 - W[j])
        w2 = rest.coeff(X[j])
        extra = sp.expand(rest - w2 * X[j])
        forcing = {}
        if extra != 0 and not extra.has(*X, *V, *W) and not w2.has(*zkeys):
            poly0 = sp.Poly(extra, *zkeys) if zkeys else None
            for mono, coef in (sorted(poly0.terms()) if poly0 is not None else []):
                key = sp.expand(sum((e * k for e, k in zip(mono, zkeys.values())), sp.Integer(0)))
                forcing[key] = forcing.get(key, 0) + sp.expand(coef)
            if poly0 is None or forcing.get(sp.Integer(0), 0) != 0:
                raise SpecError(f"equation {j + 1} has a constant O(1) term {extra}",
                                hint="shift x by the static equilibrium, or order the term with eps",
                                where="equations")
            extra = sp.Integer(0)
        if extra != 0 or w2.has(*X, *V, *W, *zkeys):
            shown = _display(extra if extra != 0 else sp.expand(w2 * X[j]), spec, X, V, W, zkeys)
            deg = sp.Poly(extra, *X, *V, *W).total_degree() if extra.has(*X, *V, *W) else 0
            what, hint = (("nonlinearity", ("scale the amplitude (e.g. x = sqrt(eps)*u for a cubic term) or order "
                           "its coefficient with eps")) if deg > 1 else
                          ("damping", "order the damping with eps (ordering={mu: eps*mu_hat})")
                          if extra.has(V[j]) else
                          ("coupling", "use modal coordinates (uncoupled at O(1)) or order the coupling with eps")
                          if extra.has(*X, *V, *W) else
                          ("parametric excitation", "order the parametric term with eps") if w2.has(*zkeys) else
                          ("resonant forcing", "order the forcing with eps"))
            raise SpecError(f"the O(1) problem of equation {j + 1} is not a harmonic oscillator "
                            f"{names[j]}'' + omega^2 {names[j]} = 0: it has O(1) {what} ({shown})",
                            hint=hint, where="ordering")
        if not (w2.is_positive or (w2.is_number and w2 > 0)):
            raise SpecError(f"the leading problem of equation {j + 1} is not oscillatory: omega^2 = {w2} "
                            "is not positive", hint="declare frequency symbols positive=True, or fix the "
                            "sign/ordering of the stiffness", where="ordering")
        omegas.append(sp.sqrt(w2))
        forcings.append(forcing)
        terms: dict = {}
        for p in range(1, order + 1):
            if coeffs[p] == 0:
                continue
            lst = []
            for mono, coef in _terms(coeffs[p], variables):
                key = sum((e * zkeys[z] for e, z in zip(mono[3 * n:], zkeys)), sp.Integer(0))
                lst.append(({sp.expand(key): sp.expand(coef)}, tuple(mono[:3 * n])))
            terms[p] = lst
        pert.append(terms)
    nm = Normal(spec, order, X, V, W, tuple(omegas), T, detuned, params, tuple(pert), zkeys, notes,
                tuple(substituted), tuple(forcings))
    for j, f in enumerate(forcings):
        for k in f:
            if sp.expand(nm.reduce(k) ** 2 - nm.reduce(omegas[j]) ** 2) == 0:
                raise SpecError(f"the O(1) forcing of equation {j + 1} at frequency {k} is resonant",
                                hint="order the forcing with eps (soft excitation) at primary resonance",
                                where="equations")
    return nm



def _plain_factor(f: sp.Expr) -> bool:
    """A number, a symbol, an integer power of a symbol, or an exponential of a monomial of such factors."""
    if f.is_Rational or f.is_Symbol or f is sp.I:
        return True
    if f.is_Pow:
        return f.base.is_Symbol and f.exp.is_Integer
    if isinstance(f, sp.exp):
        return all(_plain_factor(g) for g in sp.Mul.make_args(f.args[0]))
    return False


def _terms(expr: sp.Expr, variables: tuple) -> list:
    """``sorted(Poly(expr, *variables).terms())`` with the coefficients as expressions: the terms of the
    expanded ``expr`` grouped by their exponents of ``variables`` (term by term, no polynomial domain of
    the parameters; the coefficients are expanded by the caller).  By ``Poly`` when a term has a factor
    other than numbers, symbols, their integer powers and exponentials of monomials."""
    index = {v: i for i, v in enumerate(variables)}
    groups: dict = {}
    for term in sp.Add.make_args(expr):
        mono = [0] * len(variables)
        rest = []
        for f in sp.Mul.make_args(term):
            b, e = f.as_base_exp()
            if b in index and e.is_Integer and e > 0:
                mono[index[b]] += int(e)
            elif _plain_factor(f) and not f.has(*variables):
                rest.append(f)
            else:
                return sorted(sp.Poly(expr, *variables).terms(), key=lambda mc: mc[0])
        groups.setdefault(tuple(mono), []).append(sp.Mul(*rest))
    return sorted(((m, sp.Add(*ts)) for m, ts in groups.items()), key=lambda mc: mc[0])


def _display(expr: sp.Expr, spec: Oscillators, X, V, W, zkeys: dict) -> sp.Expr:
    """``expr`` in the spec's own notation (x(t), x'(t), x''(t), exp(i k t)) for error messages."""
    t = spec.time
    back = {}
    for i, u in enumerate(spec.unknowns):
        back[X[i]], back[V[i]], back[W[i]] = u, u.diff(t), u.diff(t, 2)
    back.update({z: sp.exp(sp.I * k * t) for z, k in zkeys.items()})
    return expr.xreplace(back)
