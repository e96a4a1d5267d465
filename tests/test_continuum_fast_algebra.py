"""The short cuts of the field stages (issue 9) give exactly what the SymPy calls they replace give.

Each fast routine is compared (``==`` and ``srepr``) with the general call it stands in for, on expressions
of the shapes the string and beam stages build: expanded forcings with ``e^{-i n pi T0}`` inside a
denominator sum, polynomial x trigonometric integrands in the mode index ``k``, solvability conditions
over an unexpanded coefficient of the slow derivative.  No timings here.
"""

import sympy as sp

from perturb.continuum import projection, resonance
from perturb.continuum.modes import A, Abar
from perturb.continuum.pipeline import _display_factor
from perturb.continuum.secular import display_factor
from perturb.core import fast_algebra as F
from perturb.core.orders import _linear_terms

k = sp.Symbol("k", integer=True, positive=True)
n = sp.Symbol("n", integer=True, positive=True)
xi, T0 = sp.symbols("xi T_0")
tau, l0, v, mu, eta, kappa, delta = sp.symbols("tau l0 v mu eta kappa delta")
s = sp.Symbol("s", real=True)


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    return a == b and sp.srepr(a) == sp.srepr(b)


# ------------------------------------------------------------------ int_0^x of polynomial x trig
def test_antiderivative_matches_integrate():
    a = sp.pi * k
    f = (-sp.I * sp.pi**2 * k**2 * l0 * mu * s**2 * sp.cos(a * s) / 4 + sp.pi * k * s * v * sp.cos(a * s)
         - sp.pi**2 * k**2 * s**2 * v * sp.sin(a * s) / 2 - sp.I * sp.pi * k * l0 * mu * sp.sin(a * s) / 4
         + 3 * mu * s**3 + v)
    fast = F.antiderivative_poly_trig(f, s, xi)
    slow = sp.expand(sp.integrate(f, (s, 0, xi), conds="none").rewrite(sp.cos))
    assert _same(fast, slow)


def test_antiderivative_refuses_what_it_cannot_decide():
    assert F.antiderivative_poly_trig(sp.sin(s) * sp.cos(s), s, xi) is None      # a product of trig factors
    assert F.antiderivative_poly_trig(sp.exp(s), s, xi) is None
    m = sp.Symbol("m")                                                               # m may vanish
    assert F.antiderivative_poly_trig(s * sp.sin(m * s), s, xi) is None


# ------------------------------------------------------------------ expand(S / E)
def test_divide_terms_matches_expand():
    E = sp.exp(sp.I * sp.pi * k * T0)
    R = sp.expand(A(k, tau) * E * (xi * sp.sin(sp.pi * k * xi) + mu) / (l0 + tau * v) ** 2
                   + E ** 2 * sp.cos(sp.pi * k * xi) + sp.I * v * E * sp.Derivative(A(k, tau), tau))
    assert _same(F.divide_terms(R, E), sp.expand(R / E))


# ------------------------------------------------------------------ factor for display
def _projection_like() -> sp.Expr:
    """A projection line of the pinned beam: each term over an expanded power of ``l0 + tau v``."""
    S, C = sp.sin(sp.pi * k * xi), sp.cos(sp.pi * k * xi)
    L = l0 + tau * v
    num = sp.expand(L**3 * (mu * sp.pi**2 * k**2 * (1 - xi) * S + sp.pi * k * mu * C)
                    + L**2 * (-2 * sp.I * sp.pi**2 * k**2 * v * (xi - 1) * C - sp.I * sp.pi * k * v * S))
    return sp.expand(num / L**2) + sp.expand(sp.expand(sp.pi**4 * eta * k**4 * L**2 * S) / L**4)


def test_factor_cancelled_matches_factor():
    re_part, im_part = F.split_imaginary(_projection_like())
    assert len(re_part) >= F.FACTOR_CANCEL_TERMS          # the cancelled branch runs (the real part)
    for part in (sp.Add(*re_part), sp.Add(*im_part)):
        assert _same(F.factor_cancelled(part), sp.factor(part))


def test_display_factor_matches_secular_display_factor():
    root = sp.sqrt(-sp.pi**2 * eta * k**2 - 1)        # cancel would write it i sqrt(...): factor is kept
    radical = sp.expand(sum((sp.pi * k * kappa * root + j * mu * xi) * sp.sin(sp.pi * k * xi) * xi**j
                            for j in range(14)))
    for e in (_projection_like(), radical, sp.pi * k * mu * sp.cos(sp.pi * k * xi)):
        assert _same(_display_factor(e), display_factor(e))


# ------------------------------------------------------------------ harmonic split of the forcing
def _split_reference(R, n, T0, unit=sp.pi):
    """:func:`perturb.continuum.resonance.split_harmonics` with every term through the general calls."""
    R = R.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(T0), lambda e: e.rewrite(sp.exp))
    R = sp.expand(sp.powsimp(sp.expand(R)))
    groups = {}
    for term in sp.Add.make_args(R):
        f = sp.cancel(resonance._log_rate(term, T0) / (sp.I * unit)) if term.has(T0) else sp.Integer(0)
        rest = sp.powsimp(sp.expand(sp.cancel(sp.powsimp(term * sp.exp(-sp.I * unit * f * T0)))))
        sgn = 1 if rest.has(A) else -1
        q = sp.expand(f - sgn * n)
        groups[(sgn, q)] = groups.get((sgn, q), 0) + rest
    return [(sgn, q, sp.expand(e)) for (sgn, q), e in
            sorted(groups.items(), key=lambda kv: (kv[0][0], sp.default_sort_key(kv[0][1])))]


def test_split_harmonics_matches_general_calls():
    E = sp.exp(sp.I * sp.pi * n * T0)
    w0 = (A(n, tau) * E + Abar(n, tau) / E) * sp.sin(sp.pi * n * xi)
    wt = (sp.I * sp.pi * n * (A(n, tau) * E - Abar(n, tau) / E)) * sp.sin(sp.pi * n * xi)
    R = sp.expand((l0 + tau * v) ** 2 * (mu * xi * w0.diff(xi, 2) / (l0 + tau * v) ** 2
                                          + v * w0.diff(xi) / (l0 + tau * v) ** 2
                                          + kappa * sp.sin(2 * sp.pi * T0 + delta * tau) * wt / (l0 + tau * v)
                                          + 2 * sp.I * sp.pi * n * sp.sin(sp.pi * n * xi)
                                          * (E * sp.Derivative(A(n, tau), tau)
                                             - sp.Derivative(Abar(n, tau), tau) / E) / (l0 + tau * v)))
    assert any(t.has(T0) and any(f.is_Pow and f.base.is_Add and f.has(T0) for f in sp.Mul.make_args(t))
               for t in sp.Add.make_args(sp.expand(sp.powsimp(R))))   # the denominator case is exercised
    fast = [(h.s, h.q, h.expr) for h in resonance.split_harmonics(R, n, T0)]
    ref = _split_reference(R, n, T0)
    assert [(a, sp.srepr(b), sp.srepr(c)) for a, b, c in fast] == [(a, sp.srepr(b), sp.srepr(c)) for a, b, c in ref]


def test_fast_phase_refuses_other_dependence():
    assert resonance._fast_phase(sp.cos(T0) * xi, T0) is None
    assert resonance._fast_phase(xi / (sp.exp(T0) + sp.exp(2 * T0)), T0) is None
    rate, rest = resonance._fast_phase(xi * sp.exp(3 * T0) / (l0 * sp.exp(T0) + v * sp.exp(T0)), T0)
    assert rate == 2 and rest == xi / (l0 + v)


# ------------------------------------------------------------------ the order loop's coefficients
def test_cancelled_coefficients_match_those_of_the_expanded_quotient():
    Af, Bf = sp.Function("A")(tau), sp.Function("B")(tau)
    a = sp.expand(2 * sp.I * sp.pi * k * (l0 + tau * v) ** 2 / (l0 + tau * v))
    rest = sp.expand(Af * (sp.pi**2 * k**2 * mu * (l0 + tau * v) ** 3 / (2 * (l0 + tau * v) ** 2)
                           + sp.I * v**2 / (l0 + tau * v) + mu**2 * tau)
                     - Bf * sp.pi**2 * k**2 * mu * (l0 + tau * v) ** 3 / (2 * (l0 + tau * v) ** 2))
    assert _linear_terms(rest, (Af, Bf))
    D = sp.expand(-rest / a)
    rest1 = rest.subs(Bf, 0)                                    # order 1: only A
    assert _same(sp.cancel(-rest1 / (a * Af)), sp.cancel(sp.expand(-rest1 / a) / Af))
    assert _same(sp.cancel(-rest.coeff(Bf) / a), sp.cancel(D.coeff(Bf)))
    cB = sp.cancel(D.coeff(Bf))
    assert _same(sp.cancel(-rest.coeff(Af) / a), sp.cancel(sp.expand(D - cB * Bf).coeff(Af)))
    assert not _linear_terms(rest + Af * Bf, (Af, Bf))
    assert not _linear_terms(rest + Af**2, (Af, Bf))


# ------------------------------------------------------------------ projections
def _integrate_reference(expr, xi):
    """The running-sum form of :func:`perturb.continuum.projection.integrate_poly_trig`."""
    total = sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(expr)):
        if not term.has(xi):
            total += term
            continue
        coef, power, trig = sp.Integer(1), 0, []
        for f in sp.Mul.make_args(term):
            if not f.has(xi):
                coef *= f
            elif f == xi:
                power += 1
            elif f.is_Pow and f.base == xi:
                power += int(f.exp)
            elif f.is_Pow:
                trig += [(type(f.base).__name__, f.base.args[0])] * int(f.exp)
            else:
                trig.append((type(f).__name__, f.args[0]))
        scaled = [(kind, sp.expand(arg / (sp.pi * xi))) for kind, arg in trig]
        for c, kind, M in projection._trig_products_to_sum(scaled):
            M = sp.expand(M)
            if M == 0:
                total += coef * c * (sp.Rational(1, power + 1) if kind == "cos" else 0)
                continue
            if M.could_extract_minus_sign():
                M, c = -M, (c if kind == "cos" else -c)
            total += coef * c * projection._ibp(power, kind, M)
    return sp.expand(total)


def test_integrate_poly_trig_matches_running_sum_and_integrate():
    S, C = sp.sin(sp.pi * k * xi), sp.cos(sp.pi * k * xi)
    e = sp.expand((mu * xi**2 * S + v * xi * C / (l0 + tau * v) + eta * S * sp.sin(sp.pi * (k + 1) * xi) + 3) * 2 * S)
    assert _same(projection.integrate_poly_trig(e, xi, index=k, k_min=2), _integrate_reference(e, xi))
    e3 = e.subs(k, 3)
    assert sp.simplify(projection.integrate_poly_trig(e3, xi) - sp.integrate(e3, (xi, 0, 1))) == 0
