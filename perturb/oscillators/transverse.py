"""Stability transverse to the oscillators at zero amplitude, in Cartesian variables, and its onset.

On a single-oscillator steady state (oscillator j responding alone, A_k = 0 for every k in the zero
set Z, an invariant subspace: :func:`.steady._single_modes`) the polar Jacobian in (a_k, beta_k) is
singular at a_k = 0.  In Cartesian variables the linearisation is regular.  Since F_k (k in Z) vanishes
identically on A_Z = 0, the Jacobian of the slow flow there is block triangular,

    d(F_j, F_Z)/d(A_j, A_Z) = [[J_jj, J_jZ], [0, J_ZZ]],

so its spectrum is that of the in-subspace block J_jj (the one-oscillator stability, ``stability_J``)
together with that of the *transverse* block J_ZZ: for k, m in Z

    A_k' = sum_m C_km A_m + D_km conj(A_m),   C_km = dF_k/dA_m,  D_km = dF_k/d conj(A_m)  at A_Z = 0,

with coefficients in A_j = (a/2) e^{i beta_j} and tau.  On the steady state beta_j = beta_0 + nu tau
with nu constant (nu = -s/c when the state's phase gamma = c beta_j + s tau is locked, forced; nu = g_j(a),
the backbone correction, free), so each term of C_km, D_km, of phase n beta_j + w tau, carries
n beta_0 + (n nu + w) tau.  The rotating frame A_k = B_k e^{i theta_k}, theta_k = kappa_k beta_0 + phi_k tau,
makes the transverse system constant when

    n nu + w + phi_m - phi_k = 0,  n + kappa_m - kappa_k = 0     (each term of C_km),
    n nu + w - phi_m - phi_k = 0,  n - kappa_m - kappa_k = 0     (each term of D_km),

two linear systems (unknowns left free are set to 0).  With no phi the transverse flow is periodic in
every frame (a Floquet problem): refused with a note.  With no kappa (one entry holding terms of
different n, e.g. a parametric excitation of the zero oscillator by the forcing besides its coupling to
the branch), kappa = 0 and the coefficients keep e^{i n beta_0}, beta_0 = gamma/c on a forced branch:
with every n/c an integer, sin and cos of gamma from the branch's steady state are substituted, so M
depends on the forcing too and no onset amplitude is solved; otherwise refused with a note.  Then

    B_k' = sum_m C_km e^{i(theta_m - theta_k)} B_m + D_km e^{-i(theta_m + theta_k)} conj(B_m) - i phi_k B_k,

with theta_k = kappa_k (beta_j - nu tau) + phi_k tau in the appendix.

In Cartesian form B_k = (P_k + i Q_k)/2, i.e. P_k + i Q_k = (p_k + i q_k) e^{-i theta_k} with
p_k + i q_k = a_k e^{i beta_k},

    P_k' = sum_m Re(C + D)_km P_m - Im(C - D)_km Q_m,   Q_k' = sum_m Im(C + D)_km P_m + Re(C - D)_km Q_m,

a constant real matrix M(a).  |B_k| = |A_k|, so the real parts of its eigenvalues are the growth rates
transverse to the branch (the frame shifts only their imaginary parts).  With one oscillator at zero
(or a block-diagonal M) each 2x2 block has eigenvalues lambda = tr/2 +- sqrt(tr^2/4 - det): stable
transverse to the branch when tr < 0 and det > 0; det < 0 a saddle (the zero oscillator grows and a
coupled branch bifurcates); tr = 0 < det neutral (a centre) at this order.  The *onset* is where det
changes sign along the branch, the positive roots a of det(a) = 0 (det polynomial in a^2 of degree 1 or
2: by formula at first order, as eps-series a^2 = u_0 + eps u_1 + ... above; otherwise none is given).
With several oscillators at zero coupled in M (entries between them: e.g. two of them in 1:1 internal
resonance, driven parametrically by the branch) the characteristic polynomial has degree 2|Z| >= 4,
whose roots have no bounded closed form: the record says so (``numeric``) and the evaluator
``transverse_eigenvalues_J`` computes the eigenvalues of M numerically at each point, with the largest
real part and the stable/neutral/unstable verdict (:class:`.blocks.EigenvaluesBlock`).
For two oscillators in 1:2 resonance with the second forced (Nayfeh & Mook sec. 6.5) the single-mode
response a_2 loses stability there, at the amplitude where the saturated branch starts.
"""

from __future__ import annotations

import sympy as sp

from ..core.frozen import record
from . import laurent as L


@record
class Transverse:
    """Stability transverse to the zero oscillators on the single mode of oscillator ``dof`` (0-based)."""

    dof: int
    a: sp.Symbol                      # the amplitude on the branch
    zero: tuple                       # the oscillators at zero (0-based)
    phase_rate: sp.Expr               # nu = beta_j' on the branch
    frame: tuple                      # theta_k per zero oscillator (in beta_j and tau)
    states: tuple                     # (P_k..., Q_k...) rotating-frame Cartesian states
    matrix: sp.Matrix                 # M(a): (P, Q)' = M (P, Q)
    blocks: tuple                     # per zero oscillator k (when M is block diagonal): (k, trace, det)
    eigenvalues: tuple                # per block, (lambda_-, lambda_+)
    onset: tuple                      # per block, the positive amplitudes a where det = 0
    numeric: bool = False             # a coupled block: its eigenvalues are computed numerically (evaluator)


def analyse(nm, mod, single_modes: tuple, notes: list) -> tuple:
    """A :class:`Transverse` per single mode with oscillators at zero (module docstring)."""
    from .steady import _eps_truncate, _natural_dep, _truncated

    out = []
    eps, N = nm.spec.eps, nm.order
    dep = _natural_dep(nm)
    for sm in single_modes:
        j, a = sm.dof, sm.a
        Z = tuple(k for k in range(nm.n) if k != j)
        nu = _phase_rate(nm, mod, sm, dep)
        if nu is None:
            notes.append(f"oscillator {j + 1} alone: no constant phase rate, no transverse stability")
            continue
        beta = mod.beta[j]
        polar = {mod.A[j]: a / 2 * sp.exp(sp.I * beta), mod.Ab[j]: a / 2 * sp.exp(-sp.I * beta)}
        terms: dict = {}                         # (k, m, conj) -> [(coefficient, n, w)]
        for k in Z:
            lin = _linear_part(mod.F[k], [s for m in Z for s in (mod.A[m], mod.Ab[m])])
            for m in Z:
                for conj, var in ((False, mod.A[m]), (True, mod.Ab[m])):
                    cf = _truncated(lin.get(var, sp.Integer(0)), dep, eps, N - 1)
                    cf = L.expand(cf.xreplace(polar))
                    split = _phases(cf, beta, mod.tau)
                    if split is None:
                        break
                    terms[(k, m, conj)] = split
        if len(terms) != 2 * len(Z) ** 2:
            notes.append(f"oscillator {j + 1} alone: transverse coefficients are not sums of phases in "
                         f"{beta} and {mod.tau}; no transverse stability")
            continue
        frame = _frame(terms, Z, nu)
        if frame is None:
            notes.append(f"oscillator {j + 1} alone: the transverse linearisation is periodic in every "
                         "rotating frame (a Floquet problem); no transverse stability")
            continue
        kap, phi = frame
        b0 = sp.Integer(0)                      # beta_j - nu tau, constant on the branch
        if kap is None:                         # the branch phase stays in the coefficients
            cg = sp.diff(sm.gamma_def, beta) if sm.gamma_def is not None else None
            ns = {n for split in terms.values() for _c, n, _w in split}
            if cg is None or not sm.steady.sin_cos or any(not (n / cg).is_integer for n in ns):
                notes.append(f"oscillator {j + 1} alone: the transverse coefficients depend on the phase of "
                             "the branch in a way its steady state does not fix; no transverse stability")
                continue
            kap = {k: sp.Integer(0) for k in Z}
            b0 = sm.gamma / cg                  # gamma = c beta_j + s tau = c (beta_j - nu tau)
        theta = tuple(sp.expand(kap[k] * (beta - nu * mod.tau) + phi[k] * mod.tau) for k in Z)
        C = {(k, m): sp.Add(*[c * sp.exp(sp.I * (n + kap[m] - kap[k]) * b0) for c, n, _w in terms[(k, m, False)]])
             for k in Z for m in Z}
        D = {(k, m): sp.Add(*[c * sp.exp(sp.I * (n - kap[m] - kap[k]) * b0) for c, n, _w in terms[(k, m, True)]])
             for k in Z for m in Z}
        for k in Z:
            C[(k, k)] = sp.Add(L.expand(C[(k, k)]), L.product(-sp.I, phi[k]))
        mz = len(Z)
        M = sp.zeros(2 * mz, 2 * mz)
        for r, k in enumerate(Z):
            for s, m in enumerate(Z):
                re_p, im_p = L.real_imag(L.expand(C[(k, m)] + D[(k, m)]))
                re_m, im_m = L.real_imag(L.expand(C[(k, m)] - D[(k, m)]))
                M[r, s], M[r, mz + s] = re_p, -im_m
                M[mz + r, s], M[mz + r, mz + s] = im_p, re_m
        if b0 != 0:                             # sin, cos of the branch phase from its steady state
            sc = {sp.sin(sm.gamma): sm.steady.sin_cos[0], sp.cos(sm.gamma): sm.steady.sin_cos[1]}
            M = M.applyfunc(lambda e, sc=sc: sp.expand_trig(e).xreplace(sc))
        # to the order of the modulation equations (the branch's sin, cos are rational in eps above first order)
        M = M.applyfunc(lambda e: _eps_truncate(L.expand(e), eps, N - 1))
        states = tuple(nm.fresh(f"P_{k + 1}", real=True) for k in Z) + \
            tuple(nm.fresh(f"Q_{k + 1}", real=True) for k in Z)
        blocks, eigs, onsets, numeric = [], [], [], False
        if all(M[r, s] == 0 for r in range(2 * mz) for s in range(2 * mz) if r % mz != s % mz):
            for r, k in enumerate(Z):
                b = M.extract([r, mz + r], [r, mz + r])
                tr = _eps_truncate(sp.expand(b.trace()), eps, N - 1)
                det = _eps_truncate(sp.Add(L.product(b[0, 0], b[1, 1]), -L.product(b[0, 1], b[1, 0])),
                                    eps, N - 1)      # expand(b00 b11 - b01 b10), term by term
                blocks.append((k, tr, det))
                disc = sp.Add(L.product(sp.Rational(1, 4), L.product(tr, tr)), L.product(-1, det))   # expand(tr^2/4 - det)
                root = _sqrt(_tidy(sp.together(disc), 60) if _small_tree(disc, 40) else disc)
                eigs.append((tr / 2 - root, tr / 2 + root))
                if b0 == 0:
                    onsets.append(_onset(det, a, eps, N - 1, notes))
                else:
                    onsets.append(())
                    notes.append(f"oscillator {j + 1} alone: the transverse determinant depends on the "
                                 "branch's phase (its forcing), so no onset amplitude is solved")
        else:       # a characteristic polynomial of degree 2|Z| >= 4: no bounded closed form
            numeric = True
            notes.append(f"oscillator {j + 1} alone: the transverse block couples several zero oscillators; "
                         f"its eigenvalues are computed numerically (transverse_eigenvalues_{j + 1})")
        out.append(Transverse(j, a, Z, nu, theta, states, M, tuple(blocks), tuple(eigs), tuple(onsets), numeric))
    return tuple(out)


def _linear_part(F: sp.Expr, zvars: list) -> dict:
    """{z: dF/dz at z = 0 for every z in zvars}: the terms of the expanded F of degree exactly one in the
    zero oscillators' amplitudes, divided by that amplitude (term by term: no diff of the whole F)."""
    out: dict = {}
    zs = set(zvars)
    for term in sp.Add.make_args(L.expand(F)):
        pw = term.as_powers_dict()
        hit = [(z, e) for z, e in pw.items() if z in zs]
        if len(hit) == 1 and hit[0][1] == 1:
            z = hit[0][0]
            out.setdefault(z, []).append(term / z)
    return {z: sp.Add(*ts) for z, ts in out.items()}


def _phase_rate(nm, mod, sm, dep: dict) -> sp.Expr | None:
    """beta_j' on the single-mode steady state: -s/c from the locked phase gamma = c beta_j + s tau, or the
    free backbone's correction (omega_j(a) - omega_j)/eps."""
    beta, tau, eps = mod.beta[sm.dof], mod.tau, nm.spec.eps
    if sm.gamma_def is not None:
        c, s = sp.diff(sm.gamma_def, beta), sp.diff(sm.gamma_def, tau)
        if c == 0 or c.has(beta, tau) or s.has(beta, tau) or \
                sp.expand(sm.gamma_def - c * beta - s * tau) != 0:
            return None
        return sp.expand(-s / c)
    if not sm.steady.backbone:
        return None
    return sp.expand((sm.steady.backbone[0] - nm.omegas[sm.dof].xreplace(dep)) / eps)


def _phases(expr: sp.Expr, beta: sp.Symbol, tau: sp.Symbol) -> list | None:
    """The terms of ``expr`` as (coefficient, n, w), phase n beta + w tau; None if another phase occurs."""
    out = []
    for term in sp.Add.make_args(expr):
        if term == 0:
            continue
        c, theta = L._phase_split(term)
        n, w = sp.diff(theta, beta), sp.diff(theta, tau)
        if n.has(beta, tau) or w.has(beta, tau) or sp.expand(theta - n * beta - w * tau) != 0:
            return None
        out.append((c, n, w))
    return out


def _frame(terms: dict, Z: tuple, nu: sp.Expr) -> tuple | None:
    """(kappa, phi) per zero oscillator (module docstring): phi from the tau-rates n nu + w of the terms
    on the branch (None when they admit no frame: a Floquet problem); kappa from the beta-coefficients
    n, or None when they admit none (the branch phase then stays in the coefficients)."""
    kap = {k: sp.Dummy(f"kappa{k}") for k in Z}
    phi = {k: sp.Dummy(f"phi{k}") for k in Z}
    ek, ep = [], []
    for (k, m, conj), split in sorted(terms.items()):
        sgn = -1 if conj else 1
        for _c, n, w in split:
            ek.append(n + sgn * kap[m] - kap[k])
            ep.append(sp.expand(n * nu + w) + sgn * phi[m] - phi[k])

    def solve(eqs: list, unknowns: dict) -> dict | None:
        rows = [([int(sp.expand(e).coeff(unknowns[k])) for k in Z],
                 -sp.expand(e).xreplace({u: 0 for u in unknowns.values()})) for e in eqs]
        sol = _integer_solve(rows, len(Z))
        return None if sol is None else dict(zip(Z, sol))

    phis = solve(ep, phi)
    return None if phis is None else (solve(ek, kap), phis)


def _integer_solve(rows: list, n: int) -> list | None:
    """x with sum_i c_i x_i = r for every row (c_i integers, r an expression), by Gaussian elimination
    (free unknowns 0); None when inconsistent."""
    rows = [([sp.Integer(c) for c in cs], sp.sympify(r)) for cs, r in rows]
    pivots: list = []
    for col in range(n):
        piv = next((i for i in range(len(pivots), len(rows)) if rows[i][0][col] != 0), None)
        if piv is None:
            continue
        r0 = len(pivots)
        rows[r0], rows[piv] = rows[piv], rows[r0]
        cs, r = rows[r0]
        cs, r = [c / cs[col] for c in cs], sp.expand(r / cs[col])
        rows[r0] = (cs, r)
        for i in range(len(rows)):
            if i != r0 and rows[i][0][col] != 0:
                f = rows[i][0][col]
                rows[i] = ([c - f * d for c, d in zip(rows[i][0], cs)], sp.expand(rows[i][1] - f * r))
        pivots.append(col)
    if any(sp.expand(r) != 0 for cs, r in rows[len(pivots):]):
        return None
    x = [sp.Integer(0)] * n
    for i, col in enumerate(pivots):
        x[col] = rows[i][1]
    return x


def _tidy(expr: sp.Expr, limit: int = 400) -> sp.Expr:
    """Common factors pulled out (bounded: no factor() of a large expression)."""
    return sp.factor_terms(expr) if sp.count_ops(expr) <= limit else expr


def _onset(det: sp.Expr, a: sp.Symbol, eps: sp.Symbol, kmax: int, notes: list) -> tuple:
    """The positive amplitudes a with det(a) = 0, det polynomial in a^2 of degree 1 or 2 (module docstring)."""
    from .steady import _series_roots

    groups: dict = {}                             # det = sum_k q_k u^k, u = a^2 (term by term, no Poly)
    for term in sp.Add.make_args(det):             # det is expanded
        k = term.as_powers_dict().get(a, 0)
        rest = term / a**k if k else term
        if not isinstance(k, (sp.Integer, int)) or k < 0 or rest.has(a):
            return ()
        if k % 2:
            notes.append(f"transverse determinant has odd powers of {a}: no onset solved")
            return ()
        groups.setdefault(int(k) // 2, []).append(rest)
    if set(groups) <= {0}:
        return ()
    low = min(groups)
    qk = {k - low: sp.Add(*ts) for k, ts in groups.items()}
    if set(qk) == {0}:        # det = c a^(2 low): it vanishes only at a = 0, so there is no onset
        return ()
    if max(qk) > 2 and kmax == 0:
        return ()
    u = sp.Dummy("u")
    q = sp.Add(*[c * u**k for k, c in qk.items()])
    if kmax == 0 or not q.has(eps):
        cs = [qk.get(k, sp.Integer(0)) for k in (2, 1, 0)]
        if cs[0] == 0:                         # degree 1: one rational root, common factors out
            roots = [_tidy(sp.cancel(-cs[2] / cs[1]), 200)]
        else:                                  # the formula, the discriminant tidied only when small
            disc = L.power(cs[1], 2) - 4 * cs[0] * cs[2]      # left as it is: no expansion, no evaluated root
            den = L.power(2 * cs[0], -1)
            roots = [sp.Mul(-cs[1] + sgn * sp.Pow(disc, sp.S.Half, evaluate=False), den) for sgn in (-1, 1)]
    else:
        roots = [sp.Add(*[eps**k * s for k, s in enumerate(ser)]) for ser in _series_roots(q, u, eps, kmax, notes)]
    out = []
    for r in roots:
        if r.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            notes.append(f"transverse onset root {r} is not finite: left out")
            continue
        if r == 0 or r.could_extract_minus_sign() or r.is_Number and r.is_negative:
            continue
        out.append(_sqrt(r) if len(roots) == 1 else sp.Pow(r, sp.S.Half, evaluate=False))
    return tuple(sorted(out, key=sp.default_sort_key))


def _small_tree(expr: sp.Expr, limit: int) -> bool:
    """At most ``limit`` nodes in the expression tree (a traversal stopped at the limit)."""
    for i, _node in enumerate(sp.preorder_traversal(expr)):
        if i >= limit:
            return False
    return True


def _sqrt(expr: sp.Expr) -> sp.Expr:
    """sqrt(expr), evaluated (squares and signs extracted) only when the expression is small: SymPy's
    evaluation queries the assumptions of every factor, which costs more than the whole analysis on a
    large radicand."""
    return sp.sqrt(expr) if _small_tree(expr, 60) else sp.Pow(expr, sp.S.Half, evaluate=False)


def _Eq(lhs, rhs):
    """An unevaluated equation for display."""
    return sp.Eq(lhs, rhs, evaluate=False)


def _vec(states: tuple) -> str:
    """(P_1, Q_1) in LaTeX."""
    return "(" + ", ".join(sp.latex(s) for s in states) + ")"


def transverse_blocks(c) -> None:
    """Evaluator blocks and appendix steps of every :class:`Transverse` (``c``: the IR builder's context,
    :class:`.ir._Ctx`): ``transverse_matrix_J(a_J)`` (M), ``transverse_stability_J(a_J)`` (trace and
    determinant of each 2x2 block) and ``transverse_onset_J()`` (the amplitudes where det = 0)."""
    st, fix, log = c.res.steady, c.fix, c.res.log
    mod = c.res.modulation
    for tv in getattr(st, "transverse", ()):
        J, a = tv.dof + 1, tv.a
        args = ((str(a), a),)
        zeros = ("oscillator " if len(tv.zero) == 1 else "oscillators ") + ", ".join(str(k + 1) for k in tv.zero)
        zl = ", ".join(f"${sp.latex(mod.a[k])} = 0$" for k in tv.zero)
        beta = mod.beta[tv.dof]
        head = [_Eq(sp.Symbol(f"{sp.latex(beta)}'"), tv.phase_rate)]
        head += [_Eq(sp.Symbol(f"theta_{k + 1}"), th) for k, th in zip(tv.zero, tv.frame)]
        if all(e == 0 or e.is_number and e.is_zero for e in tv.matrix):     # (is_zero_matrix asks the
            # assumptions of every entry; the entries are expanded polynomials: zero when structurally 0)
            log.add(f"Oscillator {J} alone: transverse stability", f"With {zl} the Cartesian linearisation "
                    "vanishes at this order: the stability of the zero oscillators is decided by nonlinear "
                    "terms, which are not derived.", *head)
            continue
        c.add("expr", f"transverse_matrix_{J}", f"Oscillator {J} alone (amplitude {a}; {zeros} at "
              "zero): the constant matrix M of the linearised slow flow of the zero oscillators in rotating "
              f"Cartesian variables {tv.states}; the real parts of its eigenvalues are the growth rates "
              "transverse to the branch (the polar form is singular there).", args=args,
              outputs=(tv.matrix.applyfunc(fix),), output_names=("M",))
        steps = head + [_Eq(sp.Symbol("M"), tv.matrix)]
        if tv.blocks:
            one = len(tv.blocks) == 1
            names: tuple = ()
            outs: tuple = ()
            for r, ((k, tr, det), (lm, lp)) in enumerate(zip(tv.blocks, tv.eigenvalues)):
                names += ("trace", "det") if one else (f"trace_{k + 1}", f"det_{k + 1}")
                outs += (fix(tr), fix(det))
                sub = "" if one else f"_{{{k + 1}}}"
                lam = (f"lambda_{2 * r + 1}", f"lambda_{2 * r + 2}")
                steps += [_Eq(sp.Symbol(rf"\operatorname{{tr}} M{sub}"), tr), _Eq(sp.Symbol(rf"\det M{sub}"), det),
                          _Eq(sp.Symbol(lam[0]), lm), _Eq(sp.Symbol(lam[1]), lp)]
            c.add("expr", f"transverse_stability_{J}", f"Oscillator {J} alone (amplitude {a}): trace and "
                  f"determinant of the transverse block of each oscillator at zero ({zeros}); stable transverse "
                  "to the branch when trace < 0 and det > 0, unstable (a saddle: a coupled branch "
                  "bifurcates) when det < 0.", args=args, outputs=outs, output_names=names)
        if tv.numeric:
            c.add("eigenvalues", f"transverse_eigenvalues_{J}", f"Oscillator {J} alone (amplitude {a}; {zeros} "
                  "at zero, coupled): the eigenvalues of the transverse matrix M computed numerically, their "
                  "largest real part (the growth rate transverse to the branch) and the verdict (-1 stable, "
                  "0 neutral, 1 unstable).", args=args, outputs=(tv.matrix.applyfunc(fix),))
            steps += [_Eq(sp.Symbol(r"\det(\lambda I - M)"), 0)]
        onsets = [(k, r) for (k, _tr, _d), roots in zip(tv.blocks, tv.onset) for r in roots]
        if onsets:
            star = [sp.Symbol(f"{a.name}^*" if len(onsets) == 1 else f"{a.name}^*_{i + 1}")
                    for i in range(len(onsets))]
            steps += [_Eq(s, r) for s, (_k, r) in zip(star, onsets)]
            c.add("expr", f"transverse_onset_{J}", f"Oscillator {J} alone: the amplitudes {a} at which the "
                  "determinant of the transverse block changes sign (the branch gains or loses stability "
                  "transverse to the zero oscillators; a coupled branch starts there; nan where there is none).", args=(),
                  outputs=tuple(fix(r) for _k, r in onsets),
                  output_names=tuple(f"{a.name}_onset" if len(onsets) == 1 else f"{a.name}_onset_{i + 1}"
                                     for i in range(len(onsets))))
        log.add(f"Oscillator {J} alone: transverse stability",
                f"The polar form is singular at {zl}.  In the rotating frame "
                + ", ".join(f"$A_{{{k + 1}}} = B_{{{k + 1}}} e^{{i\\theta_{{{k + 1}}}}}$" for k in tv.zero)
                + " with $B_k = (P_k + i Q_k)/2$ the linearised slow flow of the zero oscillators, "
                f"$y' = M y$ with $y = {_vec(tv.states)}$, is constant on the branch "
                f"(${sp.latex(beta)}' = \\nu$ there); the real parts of its eigenvalues "
                "$\\lambda$ are the growth rates transverse to the branch: stable when " + (
                    "every $\\lambda$ has a negative real part.  The zero oscillators are coupled in $M$: its "
                    f"characteristic polynomial has degree {2 * len(tv.zero)}, whose roots have no bounded "
                    f"closed form, so the evaluator \\texttt{{transverse\\_eigenvalues\\_{J}}} computes the "
                    "eigenvalues numerically from $M$ at each point (\\texttt{numpy.linalg.eigvals}), with the "
                    "largest real part and the verdict." if tv.numeric else
                    "$\\operatorname{tr} M < 0$ and $\\det M > 0$.  Where $\\det M = 0$ the branch changes "
                    "stability and a coupled branch starts."), *steps)
