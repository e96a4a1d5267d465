"""Steady states of the modulation equations.

* Free oscillators (no phase in the polar equations): a_j' = f_j(a), beta_j' = g_j(a).  The nonlinear
  frequency (backbone) is omega_j(a) = omega_j + eps g_j(a) (since d beta/dt = eps d beta/dtau);
  steady amplitudes are the positive roots of f_j(a) = 0 (a limit cycle), with their stability f_j'(a).
* One oscillator with one autonomous phase gamma (forced): a' = f(a, gamma), gamma' = g(a, gamma).
  Clearing denominators, when f and g are linear in (sin gamma, cos gamma) the steady state gives
  sin gamma and cos gamma; sin^2 + cos^2 = 1 is the frequency-response relation between a and the
  detuning.  When it is quadratic in the detuning sigma, its two branches sigma_+-(a) are explicit and
  the backbone is the curve midway between them, Omega = Omega_0 + eps (sigma_+ + sigma_-)/2.
  At higher orders (and for hard forcing) the relation R(sigma, a, eps) = R_0 + eps R_1 + ... has a
  degree above 2 in sigma; its branches are then the consistent series sigma = s_0(a) + eps s_1(a) + ...
  (s_0 a root of R_0, quadratic; each s_k from R_0'(s_0) s_k + [eps^k] R(s_0 + eps s_1 + ...) = 0,
  R_0'(s_0) = +-sqrt(discriminant)), truncated at the order of the modulation equations.
  Stability: the Jacobian d(f, g)/d(a, gamma) at the steady state (trace < 0 and det > 0).
* Several oscillators (n >= 2).  *Single modes*: for each oscillator j whose subspace A_k = 0 (k != j)
  is invariant (every a_k', and the Cartesian p_k', q_k', vanish there), the one-oscillator analysis of
  F_j restricted to it: the backbone omega_j(a_j) of a free system, or the frequency response, branches,
  backbone and stability of a forced one (the others at zero).  *Coupled modes* of a free conservative
  pair with one phase gamma (1:1, 1:3 internal resonance): phase-locked states sin gamma = 0 (gamma_0 = 0:
  in-phase, pi: anti-phase) where every a_j' = 0; on each, gamma' = 0 is linear in the internal detuning
  sigma, so sigma(a_1, a_2) and the mode frequency omega(a_1, a_2) = omega_1 + eps beta_1' are explicit;
  at exact tuning sigma = 0, factors of gamma' = 0 of degree 1 in a_2 (or in a_2^2) give the mode
  branches a_2(a_1) with their backbones omega(a_1) (the in-phase and anti-phase modes of two identical
  oscillators).  Coefficients
  holding a detuned natural frequency (omega_2 = omega_1 + eps sigma) are expanded in eps to the order
  of the modulation equations, so the relations are polynomial in sigma.
  *Coupled branches* of two forced oscillators with two phases (the 1:2 saturation branch): a
  sub-system of the steady-state equations (a_j' / a_j and the differences of the phase rates) in one
  amplitude and one phase alone gives, by sin^2 + cos^2 = 1, that amplitude (the saturated one, independent
  of the forcing); the remaining two equations, linear in the other phase, give the other amplitude
  squared as the roots of a quadratic.
  *Stability*: of a single mode transverse to the oscillators at zero, in rotating Cartesian variables
  (the polar form is singular there), with the onset where it changes (:mod:`.transverse`); of a coupled
  branch from its polar Jacobian by Routh-Hurwitz (:mod:`.branch_stability`).
* Linear parametric problems (modulation equations linear and homogeneous in A, conj A, autonomous):
  the Cartesian system (p, q)' = M (p, q); a periodic solution of the full problem (transition between
  bounded and growing solutions) needs a zero eigenvalue, det M = 0.  With a parameter ordered as
  delta = delta_0 + eps delta_1 + eps^2 delta_2 + ..., det M = d_0 + eps d_1 + ... is solved order by
  order: d_0(delta_1) = 0, then d_1 = 0 (linear in delta_2), ...
"""

from __future__ import annotations

import sympy as sp

from ..core.frozen import record
from . import laurent as L
from .normal import Normal
from .polar import Modulation

MAX_OPS = 4000
"""Size (``count_ops``) above which an expression is not simplified, factored or solved symbolically: the
step keeps it as it is and says so in ``notes`` (no step may hang; the bound is by size, not time, so that
the output stays deterministic)."""


@record
class SteadyStates:
    """What the steady-state analysis found (fields empty when not applicable); a frozen record."""

    backbone: tuple = ()              # omega_j(a) for free problems
    amplitudes: tuple = ()            # steady amplitudes (limit cycles) of free problems
    amplitude_stability: tuple = ()   # f'(a) at them
    frequency_at_steady: tuple = ()   # omega at the steady amplitudes
    detuning: sp.Symbol | None = None
    response: sp.Expr | None = None   # frequency-response relation, == 0
    sin_cos: tuple = ()               # (sin gamma, cos gamma) at the steady state
    branches: tuple = ()              # detuning as functions of a
    branch_series: tuple = ()         # per branch, the eps-coefficients (s_0, s_1, ...) when a series
    trace: sp.Expr | None = None
    det: sp.Expr | None = None
    transition_param: sp.Symbol | None = None
    transition: tuple = ()            # parameter as a function of eps along each transition curve
    transition_terms: tuple = ()      # per curve, the coefficients (delta_1, delta_2, ...)
    single_modes: tuple = ()          # n >= 2: SingleMode per oscillator with the others at zero
    coupled_modes: tuple = ()         # n >= 2: CoupledMode per phase lock gamma_0
    coupled_branches: tuple = ()      # n = 2 forced: CoupledBranch (e.g. the 1:2 saturation branch)
    transverse: tuple = ()            # n >= 2: Transverse per single mode (stability off the zero oscillators)
    branch_stability: tuple = ()      # BranchStability per coupled branch (polar Jacobian, Routh-Hurwitz)
    notes: tuple = ()


@record
class SingleMode:
    """Oscillator ``dof`` (0-based) responding alone, the others at zero: a one-oscillator SteadyStates
    (``steady``) in its amplitude ``a`` (free: backbone; forced: response, branches, stability)."""

    dof: int
    a: sp.Symbol
    gamma: sp.Symbol | None
    gamma_def: sp.Expr | None
    steady: SteadyStates


@record
class CoupledBranch:
    """A steady state of two oscillators with both amplitudes nonzero found by elimination: the
    amplitude ``fixed`` from a sub-system in (a_k, gamma_m) alone (the saturated amplitude), the other
    from sin^2 + cos^2 = 1 of the remaining equations, ``other_squared`` its square on each branch."""

    fixed: sp.Symbol
    fixed_value: sp.Expr
    other: sp.Symbol
    other_squared: tuple
    phase_sin_cos: tuple             # ((gamma_m, sin, cos), (gamma_r, sin, cos)) on the branch (symbolic)


@record
class CoupledMode:
    """A phase-locked free mode gamma = gamma_0 of two coupled oscillators (module docstring)."""

    gamma: sp.Symbol
    gamma_def: sp.Expr
    gamma0: sp.Expr                   # 0 (in phase) or pi (anti-phase)
    amplitudes: tuple                 # (a_1, a_2)
    detuning: sp.Symbol
    detuning_of_a: sp.Expr            # sigma(a_1, a_2) on the mode
    frequency: sp.Expr                # omega(a_1, a_2) = omega_1 + eps beta_1'
    branches: tuple = ()              # a_2(a_1) at sigma = 0 (exact tuning) where gamma' = 0 factors so
    branch_frequencies: tuple = ()    # omega(a_1) along them (sigma = 0)


def _degree(expr: sp.Expr, x: sp.Symbol) -> int:
    """Degree in x of an expanded polynomial expression (term by term, no Poly)."""
    return max((int(t.as_powers_dict().get(x, 0)) for t in sp.Add.make_args(expr)), default=0)


def _numer(expr: sp.Expr) -> sp.Expr:
    """``expand(numer(together(expr)))`` of an expanded sum: the sum times the lcm of its terms'
    denominators (together puts the terms over that lcm and keeps any common factor in the numerator),
    expanded; by together itself when a denominator has a fractional power."""
    dens: dict = {}
    q = 1
    for t in sp.Add.make_args(expr):
        c, rest = t.as_coeff_Mul()
        if not c.is_Rational:
            return sp.expand(sp.numer(sp.together(expr)))
        q = sp.ilcm(q, c.q)
        for f in sp.Mul.make_args(rest):
            b, x = f.as_base_exp()
            if x.is_negative:
                if not x.is_Integer:
                    return sp.expand(sp.numer(sp.together(expr)))
                dens[b] = max(dens.get(b, 0), -int(x))
    if q == 1 and not dens:
        return expr
    return sp.expand(expr * sp.Mul(sp.Integer(q), *[b**k for b, k in dens.items()]))


def _lcm_denominator(*sums: sp.Expr) -> sp.Expr | None:
    """The least common multiple of the denominators of the terms of ``sums`` (each term a rational times
    integer powers of symbols): the lcm of the rational denominators times each symbol to its most
    negative power; None when a term is not of that form."""
    q, pw = 1, {}
    for e in sums:
        for t in sp.Add.make_args(e):
            for f in sp.Mul.make_args(t):
                if f.is_Rational:
                    q = sp.ilcm(q, f.q)
                elif f.is_Symbol:
                    continue
                elif f.is_Pow and f.base.is_Symbol and f.exp.is_Integer:
                    if f.exp < 0:
                        pw[f.base] = max(pw.get(f.base, 0), -int(f.exp))
                else:
                    return None
    return sp.Mul(sp.Integer(q), *[b**k for b, k in sorted(pw.items(), key=lambda bk: sp.default_sort_key(bk[0]))])


def _small(expr: sp.Expr, limit: int = MAX_OPS) -> bool:
    return sp.count_ops(expr) <= limit


def analyse(nm: Normal, mod: Modulation) -> SteadyStates:
    """Run every applicable steady-state analysis (see the module docstring)."""
    out: dict = {"notes": []}
    eps = nm.spec.eps
    if mod.free:
        out["backbone"] = tuple(sp.expand(nm.omegas[j] + eps * mod.dbeta[j]) for j in range(nm.n))
        if nm.n == 1 and mod.da[0] != 0:
            out.update(_limit_cycles(nm, mod, out["backbone"][0]))
    elif mod.autonomous and nm.n == 1 and len(mod.gammas) == 1 and not mod.linear:
        out.update(_forced(nm, mod, out["notes"]))
    if nm.n >= 2 and mod.autonomous and not mod.linear:
        out["single_modes"] = _single_modes(nm, mod, out["notes"])
        out["transverse"] = _transverse(nm, mod, out["single_modes"], out["notes"])
        out["coupled_modes"] = _coupled_modes(nm, mod, out["notes"])
        out["coupled_branches"] = _coupled_branches(nm, mod, out["notes"])
        out["branch_stability"] = _branch_stability(nm, mod, out["coupled_branches"], out["notes"])
    if mod.linear and not any(f.has(mod.tau) for f in mod.F):
        out.update(_transition(nm, mod))
    out["notes"] = tuple(out["notes"])
    return SteadyStates(**out)


def _transverse(nm: Normal, mod: Modulation, single_modes: tuple, notes: list) -> tuple:
    """Cartesian stability transverse to the zero oscillators of each single mode (:mod:`.transverse`)."""
    from .transverse import analyse as transverse

    return transverse(nm, mod, single_modes, notes)


def _branch_stability(nm: Normal, mod: Modulation, branches: tuple, notes: list) -> tuple:
    """Polar Jacobian and Routh-Hurwitz minors on each coupled branch (:mod:`.branch_stability`)."""
    from .branch_stability import analyse as branch_stability

    return branch_stability(nm, mod, branches, notes) if branches else ()


def _forced(nm: Normal, mod: Modulation, notes: list) -> dict:
    """Frequency response, branches sigma(a), backbone and stability of one forced oscillator."""
    g = mod.gammas[0]
    s, c = sp.Symbol("S"), sp.Symbol("C")
    eqs = []
    for e in mod.auto_rhs:
        num = L.expand(_numer(e).xreplace({sp.sin(g): s, sp.cos(g): c}))
        if num.has(g) or _degree(num, s) > 1 or _degree(num, c) > 1 or num.coeff(s).has(c):
            notes.append("steady state not linear in sin(gamma), cos(gamma): no frequency-response relation")
            return {}
        eqs.append(num)
    M = sp.Matrix([[e.coeff(s), e.coeff(c)] for e in eqs])
    if all(L._strict_sum(x) for x in list(M) + eqs):      # sums of monomials: the same expansion term by term
        rhs = sp.Matrix([sp.Add(*[-t for t in sp.Add.make_args(e) if not t.has(s, c)]) for e in eqs])
    else:
        rhs = sp.Matrix([-sp.expand(e - e.coeff(s) * s - e.coeff(c) * c) for e in eqs])
    det = L.minor(M[0, 0], M[1, 1], M[0, 1], M[1, 0])
    if det == 0:
        return {}
    Snum = L.minor(rhs[0], M[1, 1], rhs[1], M[0, 1])      # Cramer's rule: S = Snum/det, C = Cnum/det
    Cnum = L.minor(M[0, 0], rhs[1], M[1, 0], rhs[0])
    out: dict = {}
    if not det.has(*mod.a, *mod.gammas) and len(sp.Add.make_args(det)) == 1:
        S, C = sp.expand(Snum / det), sp.expand(Cnum / det)
        den = _lcm_denominator(S, C)
        if den is None:
            response = sp.expand(sp.numer(sp.together(S**2 + C**2 - 1)))
        else:           # together puts S^2 + C^2 - 1 over den^2: its numerator, term by term
            SL, CL = L.product(S, den), L.product(C, den)
            response = sp.Add(L.product(SL, SL), L.product(CL, CL), -L.product(den, den))
    else:   # no cancel(): the numerators and det^2 are polynomials, S^2 + C^2 = 1 is their relation
        S, C = Snum / det, Cnum / det
        if all(L._strict_sum(x) for x in (Snum, Cnum, det)):     # expand(Snum^2 + Cnum^2 - det^2), term by term
            rel = sp.Add(L.product(Snum, Snum), L.product(Cnum, Cnum), L.product(-1, L.product(det, det)))
        else:
            rel = sp.expand(Snum**2 + Cnum**2 - det**2)
        response = _primitive(rel, mod.a)
    out["sin_cos"] = (S, C)
    out["response"] = response
    forcing = _forcing_sigmas(nm)
    dets = sorted({s_ for d, (d0, ss) in nm.detuned.items() for s_ in ss[:1] if isinstance(s_, sp.Symbol)
                   and response.has(s_)}, key=lambda s_: (d_of(nm, s_) not in forcing, sp.default_sort_key(s_)))
    if dets:
        sig = dets[0]
        out["detuning"] = sig
        eps = nm.spec.eps
        if _small(response) and response.is_polynomial(sig) and _degree(response, sig) <= 2:
            branches = _quadratic_roots(response, sig)
            series: tuple = ()
        else:
            series = _series_roots(response, sig, eps, nm.order - 1, notes)
            branches = tuple(sp.Add(*[eps**k * sk for k, sk in enumerate(ser)]) for ser in series)
        out["branches"], out["branch_series"] = branches, series
        if len(branches) == 2:      # backbone: the detuning midway between the two branches
            d0 = nm.detuned[d_of(nm, sig)][0]
            if series:
                center = sp.Add(*[eps**k * _even_part(p, q) for k, (p, q) in enumerate(zip(*series))])
            else:
                center = (branches[0] + branches[1]) / 2
                center = sp.expand(sp.cancel(center) if _small(center, 400) else center)
            out["backbone"] = (d0 + eps * center if series else sp.expand(d0 + eps * center),)
    J = L.jacobian(mod.auto_rhs, mod.auto_states)          # term by term (the same expressions)
    J = J.xreplace({sp.sin(g): S, sp.cos(g): C})
    out["trace"] = _compact(J[0, 0] + J[1, 1])
    det_J = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    out["det"] = _compact(det_J, lambda: _expanded_det(J))
    return out


def _expanded_det(J: sp.Matrix) -> sp.Expr | None:
    """``expand(J00 J11 - J01 J10)`` from the expanded entries, term by term, when they expand to sums of
    monomials (None otherwise)."""
    e = [L.expand(J[i, j]) for i in range(2) for j in range(2)]
    if not all(L._strict_sum(x) for x in e):
        return None
    return L.minor(e[0], e[3], e[1], e[2])


def _limit_cycles(nm: Normal, mod: Modulation, backbone: sp.Expr) -> dict:
    """Steady amplitudes of a' = f(a) = f_0(a) + eps f_1(a) + ...: the positive simple roots a_0 of f_0
    (whose degree stays low), each carried as the eps-series a = a_0 + eps a_1 + ... to the order of the
    modulation equations (a_k from f_0'(a_0) a_k + [eps^k] f(a_0 + eps a_1 + ...) = 0; no radicals of
    the full polynomial, which sympy cannot sign in bounded time); the growth rate f'(a) and the
    frequency there, truncated consistently."""
    eps, kmax = nm.spec.eps, nm.order - 1
    a = mod.a[0]
    num = _numer(sp.expand(mod.da[0]))
    if not num.is_polynomial(a, eps):
        return {}
    f0 = sp.expand(num.subs(eps, 0))
    if not f0.has(a):
        return {}
    roots0 = sorted((r for r in sp.roots(sp.Poly(f0, a))
                     if r.is_positive or (r.is_positive is None and r.is_real is not False
                                          and not r.could_extract_minus_sign())), key=sp.default_sort_key)
    d0 = sp.diff(f0, a)
    amps, growth, freq = [], [], []
    fp = sp.diff(mod.da[0], a)
    for r0 in roots0:
        slope0 = sp.expand(d0.subs(a, r0))
        if slope0 == 0:
            continue                                 # not simple: no series
        ss = [sp.Symbol(f"_a{k}") for k in range(1, kmax + 1)]
        delta = sum((eps ** (k + 1) * sk for k, sk in enumerate(ss)), sp.Integer(0))
        shifted = sp.expand(num.xreplace({a: r0 + delta})) if kmax else None
        found: dict = {}
        for k in range(1, kmax + 1):
            ck = sp.expand(shifted.coeff(eps, k).xreplace(found))
            rest = sp.expand(ck - ck.coeff(ss[k - 1]) * ss[k - 1])
            found[ss[k - 1]] = sp.expand(-rest / slope0)
        root = sp.expand(r0 + sum((eps ** (k + 1) * found[sk] for k, sk in enumerate(ss)), sp.Integer(0)))
        amps.append(root)
        growth.append(_eps_truncate(sp.expand(fp.xreplace({a: root})), eps, kmax))
        freq.append(_eps_truncate(sp.expand(backbone.xreplace({a: root})), eps, kmax + 1))
    return {"amplitudes": tuple(amps), "amplitude_stability": tuple(growth), "frequency_at_steady": tuple(freq)}


def _eps_truncate(expr: sp.Expr, eps: sp.Symbol, kmax: int) -> sp.Expr:
    """sum_{k <= kmax} eps^k [eps^k] expr (Taylor coefficients; the detuned natural frequencies inside
    the coefficients already written as omega_0 + eps sigma)."""
    if not expr.has(eps):
        return expr
    out, d = [], expr
    for k in range(kmax + 1):
        at0 = d.xreplace({eps: 0})                  # cheap; subs() where that is not a plain evaluation
        if at0.has(sp.zoo, sp.nan, sp.oo):
            at0 = d.subs(eps, 0)
        out.append(L.product(eps**k / sp.factorial(k), sp.expand(at0)) if k else sp.expand(at0))
        if k < kmax:
            d = sp.diff(d, eps)
    return L.expand(sp.Add(*out))                   # (expand of the sum: the terms are expanded already)


def _truncated(expr: sp.Expr, dep: dict, eps: sp.Symbol, kmax: int) -> sp.Expr:
    """``_eps_truncate(expand(expr.xreplace(dep)), eps, kmax)``: ``expr`` with the detuned natural
    frequencies written as omega_0 + eps s_1 + ... (``dep``), to O(eps^kmax).  At kmax = 0 that is
    ``expand(expr)`` at eps = 0 with each detuned frequency at its eps = 0 value, substituted at once
    (no series of the shifted frequencies is built and thrown away)."""
    if kmax == 0:
        at0 = expr.xreplace({d: v.xreplace({eps: 0}) for d, v in dep.items()} | {eps: 0})
        if not at0.has(sp.zoo, sp.nan, sp.oo):
            return L.expand(at0)
    return _eps_truncate(sp.expand(expr.xreplace(dep)), eps, kmax)


def _natural_dep(nm: Normal) -> dict:
    """{omega_2: omega_2,0 + eps s_1 + ...} for the detuned frequencies still symbolic in the coefficients."""
    eps = nm.spec.eps
    return {d: d0 + sum((eps ** (m + 1) * s for m, s in enumerate(ss)), sp.Integer(0))
            for d, (d0, ss) in nm.detuned.items()}


def _single_modes(nm: Normal, mod: Modulation, notes: list) -> tuple:
    """Each oscillator alone, the others at zero, where that subspace is invariant (module docstring)."""
    from .polar import Modulation as Mod
    from .polar import _autonomous

    out = []
    eps, N = nm.spec.eps, nm.order
    dep = _natural_dep(nm)
    for j in range(nm.n):
        zero = {}
        for k in range(nm.n):
            if k != j:
                zero[mod.A[k]] = 0
                zero[mod.Ab[k]] = 0
        if any(sp.expand(mod.F[k].xreplace(zero)) != 0 for k in range(nm.n) if k != j):
            continue                                   # the others are driven: not invariant
        F = _truncated(mod.F[j].xreplace(zero), dep, eps, N - 1)
        a, b = mod.a[j], mod.beta[j]
        polar = {mod.A[j]: a / 2 * sp.exp(sp.I * b), mod.Ab[j]: a / 2 * sp.exp(-sp.I * b)}
        G = sp.expand(2 * sp.exp(-sp.I * b) * F.xreplace(polar))
        re, im = L.real_imag(G)
        da, db = sp.expand(re), sp.expand(im / a)
        auto = _autonomous(mod.tau, (a,), (b,), (da,), (db,), nm)
        red = Mod(mod.tau, (mod.A[j],), (mod.Ab[j],), (F,), (a,), (b,), (da,), (db,), (mod.p[j],), (mod.q[j],),
                  (sp.Integer(0),), (sp.Integer(0),), **auto)
        sub: dict = {"notes": []}
        if red.free:
            sub["backbone"] = (sp.expand(nm.omegas[j].xreplace(dep) + eps * db),)
        elif red.autonomous and len(red.gammas) == 1 and not red.linear:
            sub.update(_forced(nm, red, sub["notes"]))
        else:
            continue
        notes.extend(sub["notes"])
        sub["notes"] = tuple(sub["notes"])
        g = red.gammas[0] if red.gammas else None
        gd = red.gamma_defs[0] if red.gamma_defs else None
        out.append(SingleMode(j, a, g, gd, SteadyStates(**sub)))
    return tuple(out)


def _coupled_modes(nm: Normal, mod: Modulation, notes: list) -> tuple:
    """Phase-locked free modes of two oscillators with one phase gamma (module docstring)."""
    if nm.n != 2 or len(mod.gammas) != 1 or nm.forcing and any(nm.forcing):
        return ()
    if _forcing_sigmas(nm):
        return ()
    eps, N = nm.spec.eps, nm.order
    dep = _natural_dep(nm)
    g = mod.gammas[0]
    rhs = [_truncated(e, dep, eps, N - 1) for e in mod.auto_rhs]
    sig = sorted({s_ for d, (d0, ss) in nm.detuned.items() for s_ in ss[:1] if isinstance(s_, sp.Symbol)},
                 key=sp.default_sort_key)
    if not sig:
        return ()
    sig = sig[0]
    a1, a2 = mod.a
    beta1_rate = dict(mod.quadratures).get(mod.beta[0])
    if beta1_rate is None:
        beta1_rate = next((q for b_, q in mod.quadratures), None)
    if beta1_rate is None:
        return ()
    beta1_rate = _truncated(beta1_rate, dep, eps, N - 1)
    w1 = nm.omegas[0].xreplace(dep)
    out = []
    for g0, cs in ((sp.Integer(0), 1), (sp.pi, -1)):
        lock = {sp.sin(g): 0, sp.cos(g): cs}
        if any(sp.expand(e.xreplace(lock)) != 0 for e in rhs[:2]) or rhs[2].xreplace(lock).has(g):
            continue
        rel = _numer(L.expand(rhs[2].xreplace(lock)))
        if not rel.is_polynomial(sig) or _degree(rel, sig) != 1:
            continue
        c1 = rel.coeff(sig, 1)
        s_of_a = (L.product(-rel.coeff(sig, 0), 1 / c1) if len(sp.Add.make_args(c1)) == 1
                  else sp.expand(-rel.coeff(sig, 0) / c1))        # (a monomial divisor: term by term)
        omega = sp.Add(L.expand(w1), L.product(eps, L.expand(beta1_rate.xreplace(lock))))
        branches, freqs = [], []
        tuned = L.expand(rel.xreplace({sig: 0}))
        if _small(tuned, 300) and tuned != 0:
            for fac, _m in sorted(_factor_list(tuned)[1], key=lambda fm: sp.default_sort_key(fm[0])):
                if not fac.has(a2) or not fac.is_polynomial(a2):
                    continue
                if _degree(fac, a2) == 1:
                    cand = [sp.expand(-fac.coeff(a2, 0) / fac.coeff(a2, 1))]
                elif _degree(fac, a2) == 2 and fac.coeff(a2, 1) == 0:
                    cand = [L.power(sp.expand(-fac.coeff(a2, 0) * L.power(fac.coeff(a2, 2), -1)), sp.S.Half)]
                else:
                    continue
                for c in cand:
                    if c.could_extract_minus_sign() or c == 0:
                        continue
                    branches.append(c)
                    freqs.append(sp.expand(omega.xreplace({a2: c, sig: 0})))
        out.append(CoupledMode(g, mod.gamma_defs[0], g0, (a1, a2), sig, s_of_a, omega, tuple(branches),
                               tuple(freqs)))
    return tuple(out)


def _factor_list(expr: sp.Expr) -> tuple:
    """``sp.factor_list(expr)`` of a polynomial with rational coefficients, by ``Poly.factor_list`` (the same
    factors, normalised alike, without the expression-level passes); anything else by ``sp.factor_list``."""
    try:
        p = sp.Poly(expr)
    except sp.PolynomialError:
        return sp.factor_list(expr)
    if not (p.domain.is_ZZ or p.domain.is_QQ):
        return sp.factor_list(expr)
    c, fs = p.factor_list()
    return p.domain.to_sympy(c) if not isinstance(c, sp.Basic) else c, [(f.as_expr(), k) for f, k in fs]


def _coupled_branches(nm: Normal, mod: Modulation, notes: list) -> tuple:
    """Two forced oscillators with two phases: steady states with both amplitudes nonzero (module
    docstring; the 1:2 saturation branch).  Every step is a linear solve for (sin, cos) of one phase and
    sin^2 + cos^2 = 1; anything else gives ()."""
    if nm.n != 2 or len(mod.gammas) != 2 or len(mod.auto_rhs) != 4 or nm.order != 1:
        return ()
    a, g = mod.a, mod.gammas
    S, C = sp.Symbol("_S"), sp.Symbol("_C")
    dep = _natural_dep(nm)
    auto = [_truncated(e, dep, nm.spec.eps, 0) for e in mod.auto_rhs]
    amp_eqs, rate_eqs = [], []
    for j in range(2):          # a_j' = 0 with a_j != 0: a_j divided out where it is a factor
        e = _numer(sp.expand(auto[j]))
        low = min(_degree_low(t, a[j]) for t in sp.Add.make_args(e))
        amp_eqs.append(sp.expand(e / a[j] ** low) if low else e)
    for r in range(2):
        rate_eqs.append(sp.expand(auto[2 + r]))
    cands = amp_eqs + [_numer(sp.expand(rate_eqs[0] - rate_eqs[1]))]
    cands += [_numer(e) for e in rate_eqs]
    for k in range(2):
        for m in range(2):
            other_g, other_a = g[1 - m], a[1 - k]
            sub = [e for e in cands if not e.has(other_g) and not e.has(other_a) and e.has(g[m])]
            if len(sub) < 2:
                continue
            sc = _sin_cos(sub[:2], g[m], S, C)
            if sc is None:
                continue
            rel = sp.expand(sp.numer(sp.together(sc[0] ** 2 + sc[1] ** 2 - 1)))
            if not rel.has(a[k]) or not rel.is_polynomial(a[k]):
                continue
            lows = [_degree_low(t, a[k]) for t in sp.Add.make_args(rel)]
            rel = sp.expand(rel / a[k] ** min(lows))
            if sp.degree(rel, a[k]) != 2 or rel.coeff(a[k], 1) != 0:
                continue
            fixed = sp.sqrt(sp.factor_terms(sp.expand(-rel.coeff(a[k], 0) / rel.coeff(a[k], 2))))
            rest = [e for e in amp_eqs + [_numer(x) for x in rate_eqs]
                    if e.has(other_g)]
            fix = {sp.sin(g[m]): sc[0], sp.cos(g[m]): sc[1]}
            rest = [sp.expand(sp.numer(sp.together(e.xreplace(fix)))) for e in rest]
            if len(rest) < 2:
                continue
            sc2 = _sin_cos(rest[:2], other_g, S, C)
            if sc2 is None:
                continue
            rel2 = sp.expand(sp.numer(sp.together(sc2[0] ** 2 + sc2[1] ** 2 - 1)).xreplace({a[k]: fixed}))
            u = sp.Dummy("u")
            if not rel2.has(other_a) or any(_degree_low(t, other_a) % 2 for t in sp.Add.make_args(rel2)):
                continue
            q = sp.expand(rel2.xreplace({other_a: sp.sqrt(u)}))
            if not q.is_polynomial(u) or sp.degree(q, u) not in (1, 2) or not _small(q, 1500):
                continue
            roots = _quadratic_roots(sp.expand(q / u ** min(_degree_low(t, u) for t in sp.Add.make_args(q))), u)
            if not roots:
                continue
            return (CoupledBranch(a[k], fixed, other_a, tuple(roots),
                                  ((g[m], sc[0], sc[1]), (other_g, sc2[0], sc2[1]))),)
    return ()


def _degree_low(term: sp.Expr, x: sp.Symbol) -> int:
    """The power of x in a monomial (0 when absent)."""
    return int(term.as_powers_dict().get(x, 0))


def _sin_cos(eqs: list, g: sp.Symbol, S: sp.Symbol, C: sp.Symbol) -> tuple | None:
    """(sin g, cos g) from two equations linear in them (Cramer), or None."""
    rows, rhs = [], []
    for e in eqs:
        e = sp.expand(e.xreplace({sp.sin(g): S, sp.cos(g): C}))
        if e.has(g) or _degree(e, S) > 1 or _degree(e, C) > 1 or e.coeff(S).has(C):
            return None
        rows.append([e.coeff(S), e.coeff(C)])
        rhs.append(-sp.expand(e - e.coeff(S) * S - e.coeff(C) * C))
    det = sp.expand(rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0])
    if det == 0:
        return None
    return (sp.cancel((rhs[0] * rows[1][1] - rhs[1] * rows[0][1]) / det),
            sp.cancel((rows[0][0] * rhs[1] - rows[1][0] * rhs[0]) / det))


def _forcing_sigmas(nm: Normal) -> set:
    """The detuned forcing frequencies (those substituted in the normal form), e.g. {Omega}."""
    from .normal import _forcing_detunings

    return set(_forcing_detunings(nm.spec, nm.detuned))


def d_of(nm: Normal, sig: sp.Symbol) -> sp.Symbol | None:
    """The detuned frequency whose first correction is ``sig`` (Omega for Omega = Omega_0 + eps sigma)."""
    return next((d for d, (d0, ss) in sorted(nm.detuned.items(), key=lambda kv: sp.default_sort_key(kv[0]))
                 if ss[:1] == (sig,)), None)


def _primitive(poly_expr: sp.Expr, amps: tuple) -> sp.Expr:
    """``poly_expr`` divided by its numeric content and by the largest power of each amplitude that divides
    it (factors that do not change the relation == 0 for a > 0)."""
    if poly_expr == 0:
        return poly_expr
    terms = sp.Add.make_args(poly_expr)
    div = sp.Integer(1)
    for a in amps:
        low = min(sp.degree(t, a) for t in terms)
        if low:
            div *= a**low
    out = sp.expand(poly_expr / div) if div != 1 else poly_expr
    return _common_cancel(out)[0] if _small(out) else out


def _series_roots(R: sp.Expr, sig: sp.Symbol, eps: sp.Symbol, kmax: int, notes: list) -> tuple:
    """The branches of R(sigma, eps) = 0 as eps-series (s_0, s_1, ..., s_kmax), s_0 a root of R at eps = 0
    (degree 1 or 2 in sigma; module docstring); () with a note when R is too large or R_0 of higher degree."""
    if not _small(R) or not R.is_polynomial(sig, eps):
        notes.append(f"frequency response too large or not polynomial in {sig}: branches not solved")
        return ()
    P = sp.Poly(R, eps)
    Rk = [sp.expand(P.coeff_monomial(eps**k)) for k in range(kmax + 1)]
    R0 = Rk[0]
    deg = sp.degree(R0, sig) if R0.has(sig) else 0
    if deg not in (1, 2):
        notes.append(f"frequency response at eps = 0 has degree {deg} in {sig}: branches not solved")
        return ()
    c = sp.Poly(R0, sig).all_coeffs()
    r = sp.Dummy("r", positive=True)                    # r = sqrt(discriminant)
    if deg == 2:
        disc = sp.expand(c[1] ** 2 - 4 * c[0] * c[2])
        s0 = (-c[1] + r) / (2 * c[0])
    else:
        disc, s0 = None, -c[1] / c[0]
    d0 = sp.diff(R0, sig)
    ss = [sp.Symbol(f"_s{k}") for k in range(1, kmax + 1)]
    delta = sum((eps ** (k + 1) * sk for k, sk in enumerate(ss)), sp.Integer(0))
    shifted = sp.expand(R.xreplace({sig: sig + delta})) if kmax else R
    Q = sp.Poly(shifted, eps) if kmax else None
    found: dict = {}
    coefs = [s0]
    for k in range(1, kmax + 1):
        ck = sp.expand(Q.coeff_monomial(eps**k)).xreplace(found)
        lin = ck.coeff(ss[k - 1])
        rest = sp.expand(ck - lin * ss[k - 1]).xreplace({sig: s0})
        sk = _reduce_sqrt(-rest / d0.xreplace({sig: s0}), r, disc)
        found[ss[k - 1]] = sk
        coefs.append(sk)
    coefs[0] = _reduce_sqrt(s0, r, disc)
    if disc is None:
        return (tuple(coefs),)
    root = sp.sqrt(sp.factor(disc) if _small(disc, 200) else disc)
    return tuple(tuple(cf.xreplace({r: sgn * root}) for cf in coefs) for sgn in (-1, 1))


def _even_part(p: sp.Expr, q: sp.Expr) -> sp.Expr:
    """(p + q)/2 for the two branches (u -+ v sqrt(d))/w of one series coefficient: u/w, free of the root."""
    if isinstance(p, sp.Mul) and isinstance(q, sp.Mul) and len(p.args) == 2 and p.args[1] == q.args[1]:
        return sp.Mul(sp.expand((p.args[0] + q.args[0]) / 2), p.args[1], evaluate=False)
    return sp.expand((p + q) / 2)


def _reduce_sqrt(expr: sp.Expr, r: sp.Symbol, disc: sp.Expr | None) -> sp.Expr:
    """A rational function of r = sqrt(disc) as (u + v r)/w with u, v, w free of r."""
    num, den = sp.fraction(sp.together(expr))
    if disc is None:
        return sp.expand(num) / sp.expand(den)
    red = {}
    for name, e in (("n", num), ("d", den)):
        p = sp.Poly(sp.expand(e), r)
        u = sp.Integer(0)
        v = sp.Integer(0)
        for (m,), cm in p.terms():
            (u, v) = (u + cm * disc ** (m // 2), v) if m % 2 == 0 else (u, v + cm * disc ** (m // 2))
        red[name] = (sp.expand(u), sp.expand(v))
    (nu, nv), (du, dv) = red["n"], red["d"]
    w = sp.expand(du**2 - dv**2 * disc)                     # multiply by the conjugate du - dv r
    u = sp.expand(nu * du - nv * dv * disc)
    v = sp.expand(nv * du - nu * dv)
    if _small(w, 2000) and _small(u, 2000) and _small(v, 2000):
        u, v, w = _common_cancel(u, v, w)
    return sp.Mul(u + v * r, sp.Pow(w, -1), evaluate=False) if w != 1 else u + v * r


def _common_cancel(*exprs: sp.Expr) -> tuple:
    """Polynomials divided by their common polynomial gcd (two or more), then scaled to integer
    coefficients of content 1 together (signs kept)."""
    gens = sorted(set().union(*(e.free_symbols for e in exprs)), key=sp.default_sort_key)
    if not gens:
        return exprs
    polys = [sp.Poly(e, *gens, domain="QQ") for e in exprs]
    g = None
    for p in polys:
        if not p.is_zero:
            g = p if g is None else g.gcd(p)
    if g is None:
        return exprs
    if len(polys) > 1:
        polys = [p.quo(g) if not p.is_zero else p for p in polys]
    den = sp.ilcm(1, 1, *[sp.Rational(c).q for p in polys for c in p.coeffs()])
    polys = [p * den for p in polys]
    num = sp.igcd(0, 0, *[int(sp.Rational(c).p) for p in polys for c in p.coeffs() if c != 0]) or 1
    return tuple(sp.expand(p.as_expr() / num) for p in polys)


def _compact(expr: sp.Expr, expanded=None) -> sp.Expr:
    """The expanded form when it is not much larger than the expression itself (``expanded``: a function
    giving ``sp.expand(expr)`` faster, or None where it cannot)."""
    ops = sp.count_ops(expr)
    if ops > 400:
        return expr
    ex = expanded() if expanded is not None else None
    ex = sp.expand(expr) if ex is None else ex
    return ex if sp.count_ops(ex) <= 2 * ops + 10 else expr


def _quadratic_roots(expr: sp.Expr, x: sp.Symbol) -> tuple:
    """Roots of a polynomial of degree 1 or 2 in x (formula, no solve); () otherwise."""
    if not expr.has(x) or not expr.is_polynomial(x):
        return ()
    coeffs = _polynomial_coeffs(expr, x)
    if coeffs is None:
        coeffs = sp.Poly(expr, x).all_coeffs()
    if len(coeffs) == 2:
        a1, a0 = coeffs
        return (sp.cancel(-a0 / a1),)
    if len(coeffs) != 3:
        return ()
    a2, a1, a0 = coeffs
    if all(L._strict_sum(e) for e in coeffs):          # expand(a1^2 - 4 a2 a0), term by term
        disc = sp.factor_terms(sp.Add(L.product(a1, a1), -4 * L.product(a2, a0)))
    else:
        disc = sp.factor_terms(sp.expand(a1**2 - 4 * a2 * a0))      # common factors out (no factor(): cost)
    mid = -a1 / (2 * a2)
    mid = sp.expand(sp.cancel(mid)) if _small(mid, 400) else mid
    root, den = L.power(disc, sp.S.Half), L.power(2 * a2, -1)      # sqrt(disc), 1/(2 a2)
    return tuple(mid + sgn * root * den for sgn in (-1, 1))


def _polynomial_coeffs(expr: sp.Expr, x: sp.Symbol) -> list | None:
    """``Poly(expr, x).all_coeffs()`` of an expanded polynomial whose terms are rationals times nonnegative
    integer powers of symbols (the coefficient domain a polynomial ring, whose elements print as the
    expanded sums built here), term by term; None otherwise."""
    groups: dict = {}
    for t in sp.Add.make_args(expr):
        k, rest = 0, []
        for f in sp.Mul.make_args(t):
            b, e = f.as_base_exp()
            # == and not `is`: equal symbols need not be one object once SymPy's cache has evicted them
            if f.is_Rational or f.is_Symbol and f != x:
                rest.append(f)
            elif b.is_Symbol and e.is_Integer and e > 0:
                if b == x:
                    k += int(e)
                else:
                    rest.append(f)
            elif f == x:
                k += 1
            else:
                return None
        groups.setdefault(k, []).append(sp.Mul(*rest))
    deg = max(groups)
    return [sp.Add(*groups.get(k, [])) for k in range(deg, -1, -1)]


def _transition(nm: Normal, mod: Modulation) -> dict:
    eps = nm.spec.eps
    M = sp.Matrix(mod.dp + mod.dq).jacobian(sp.Matrix(mod.p + mod.q))
    if M.has(*mod.p, *mod.q):
        return {}
    for par, val in sorted(nm.spec.ordering.items(), key=lambda kv: sp.default_sort_key(kv[0])):
        val = sp.expand(val)
        if not val.is_polynomial(eps):
            continue
        poly = sp.Poly(val, eps)
        hats = [poly.coeff_monomial(eps**m) for m in range(1, nm.order + 1)]
        if not hats or not all(isinstance(h, sp.Symbol) for h in hats) or not M.has(hats[0]):
            continue
        d = sp.expand(M.det())
        dser = sp.Poly(d, eps) if d.is_polynomial(eps) else None
        if dser is None:
            continue
        dk = [sp.expand(dser.coeff_monomial(eps**m)) for m in range(nm.order)]
        curves = [{}]
        for m, h in enumerate(hats):
            new = []
            for cur in curves:
                eq = sp.expand(dk[m].xreplace(cur)) if m < len(dk) else sp.Integer(0)
                if eq == 0 or not eq.has(h):
                    continue
                for r in sorted(_linear_or_quadratic(eq, h), key=sp.default_sort_key):
                    new.append(cur | {h: r})
            curves = new
        if not curves:
            continue
        d0 = poly.coeff_monomial(1)
        return {"transition_param": par,
                "transition": tuple(sp.expand(d0 + sum(eps ** (m + 1) * cur[h] for m, h in enumerate(hats)))
                                    for cur in curves),
                "transition_terms": tuple(tuple(cur[h] for h in hats) for cur in curves)}
    return {}


def _linear_or_quadratic(eq: sp.Expr, h: sp.Symbol) -> list:
    """Roots of eq in h by formula when eq has degree 1 or 2 in h, otherwise by sympy.solve."""
    if eq.is_polynomial(h) and sp.degree(eq, h) <= 2:
        return list(_quadratic_roots(eq, h))
    return list(sp.solve(eq, h))
