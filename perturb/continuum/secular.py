"""Secular conditions and amplitude equations with closed-form coefficients in the symbolic mode index.

For mode ``k`` the secular (solvability) condition is that the projection of the resonant part of the
order-one forcing onto ``sin(k pi xi) e^{i k pi T0}`` vanishes:

    sum_{resonant (s, q)}  2 int_0^1 R_{s,q}[n = n*(k)] sin(k pi xi) dxi = 0,

with ``n* = k - q`` (``s = +1``) or ``n* = q - k`` (``s = -1``) from :mod:`.resonance`.  The condition is
linear in ``dA_k/dtau``; solving for it gives the amplitude equation

    dA_k/dtau = sum_d c_d(k, tau) A_{k+d}  (+ conjugate terms for low k),

whose coefficients are closed-form functions of the symbolic ``k`` (projections by :mod:`.projection`).
The generic equation holds for ``k >= k_min``; the finitely many lower ``k`` are derived separately with
concrete integers (the stencil truncates at ``A_0 = 0`` and conjugate couplings may appear).
"""

from __future__ import annotations

import sympy as sp

from ..core.fast_algebra import split_imaginary
from ..core.frozen import record
from ..core.loop import Secular, Unknown, order_loop
from ..errors import NoClosedFormError, UnsupportedError
from .modes import A, Abar
from .projection import SpecialIndex, integrate_poly_trig
from .resonance import Harmonic, Resonances

__all__ = ["AmplitudeEquation", "amplitude_equations", "projections", "secular_equation"]


@record
class AmplitudeEquation:
    """``dA_k/dtau = sum coeffs`` for index ``k`` (a Symbol for the generic case or an Integer).

    ``terms``: ``((kind, offset_or_n), coefficient)`` with kind ``"A"`` (coefficient of ``A(k+offset)``) or
    ``"Abar"`` (coefficient of ``Abar(n)``), sorted.
    """

    k: sp.Expr
    terms: tuple[tuple[tuple[str, int], sp.Expr], ...]
    k_min: int

    def rhs(self, tau: sp.Symbol) -> sp.Expr:
        out = sp.Integer(0)
        for (kind, d), c in self.terms:
            out += c * (A(self.k + d, tau) if kind == "A" else Abar(d, tau))
        return out

    def equation(self, tau: sp.Symbol) -> sp.Eq:
        return sp.Eq(sp.Derivative(A(self.k, tau), tau), self.rhs(tau))

    def coefficient(self, kind: str, d: int) -> sp.Expr:
        return dict(self.terms).get((kind, d), sp.Integer(0))


def secular_equation(harmonics: tuple[Harmonic, ...], res: Resonances, basis, k: sp.Expr,
                     k_min: int) -> sp.Expr:
    """The secular expression (``= 0``) for mode ``k``: resonant forcing projected on mode ``k``
    (``basis.project``: the closed-form projection of the modal basis)."""
    n = basis.n
    total = sp.Integer(0)
    kval = int(k) if k.is_Integer else None
    for h in harmonics:
        if not h.q.is_Integer:
            continue
        q = int(h.q)
        if h.s == 1:
            if kval is not None and kval - q < 1:
                continue
            nstar = k - q
        else:
            if kval is None or (kval, q - kval) not in res.conjugate:
                continue
            nstar = sp.Integer(q - kval)
        e = h.expr.subs(n, nstar)
        try:
            total += basis.project(e, k, k_min=k_min)
        except SpecialIndex as exc:
            raise NoClosedFormError(f"coupling frequency vanishes at k = {exc.value}",
                                    hint="raise k_min past it") from exc
    return sp.expand(total)


DISPLAY_OPS = 600
"""Display simplifications (factor/simplify for the log) are tried only up to this operation count
(the shipped specs reach 482; above it the expression is shown as it is)."""


def bounded(fn, expr: sp.Expr, limit: int = DISPLAY_OPS) -> sp.Expr:
    """``fn(expr)`` (e.g. ``sp.factor``) if ``expr`` has at most ``limit`` operations, else ``expr`` itself:
    a display simplification never hangs on a large expression (the fallback is the unchanged form)."""
    return fn(expr) if sp.count_ops(expr) <= limit else expr


def display_factor(expr: sp.Expr, factor=sp.factor) -> sp.Expr:
    """``factor`` for display, with the real and imaginary parts (the terms with a literal factor ``i``)
    factored apart: ``factor(re) + i factor(im)``.

    Factoring the whole expression makes SymPy work over the Gaussian rationals QQ<i>, whose algebraic
    factorisation (``dmp_ext_factor``) took 13 s on one projection of the linear string, against 0.1 s
    for the two parts; the split form is also the one a reader wants.  ``factor``: the routine applied to
    each part (e.g. :func:`perturb.core.fast_algebra.factor_cancelled`, the same product).
    """
    re_part, im_part = split_imaginary(expr)
    if not im_part:
        return factor(expr)
    return factor(sp.Add(*re_part)) + sp.I * factor(sp.Add(*im_part))


def imaginary_roots(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every square root of a negative quantity written ``i sqrt(-x)``.

    For ``x < 0`` the principal root is ``sqrt(x) = i sqrt(-x)``; SymPy keeps ``sqrt(-pi**2*eta*k**2 - 1)``
    as it is (it does not know the sign of a sum), and ``simplify`` folds ``i sqrt(x)`` back into
    ``sqrt(-x)``, so this runs before and after it.  Only roots
    whose negated radicand SymPy proves positive are rewritten, so the value is unchanged.
    """
    def negative_root(e: sp.Basic) -> bool:
        return (isinstance(e, sp.Pow) and e.exp == sp.Rational(1, 2)
                and bool(sp.expand(-e.base).is_positive))

    return expr.replace(negative_root, lambda e: sp.I * sp.sqrt(sp.expand(-e.base)))


def projections(harmonics: tuple[Harmonic, ...], basis, k: sp.Symbol,
                k_min: int) -> list[tuple[int, sp.Expr, sp.Expr]]:
    """``(q, integrand, closed form)`` of each resonant projection for the generic mode ``k`` (for the log)."""
    n, xi = basis.n, basis.xi
    out = []
    for h in harmonics:
        if h.s != 1 or not h.q.is_Integer:
            continue
        e = h.expr.subs(n, k - int(h.q))
        integrand = basis.norm * e * basis.shape(k)
        value = integrate_poly_trig(integrand, xi, index=k, k_min=k_min)
        amps = sorted({f for f in value.atoms(sp.Function, sp.Derivative)
                       if getattr(f, "func", None) in (A,) or isinstance(f, sp.Derivative)},
                      key=sp.default_sort_key)
        value = sp.collect(value, amps, func=lambda c: bounded(display_factor, c))
        out.append((int(h.q), sp.collect(sp.expand(integrand), amps), value))
    return out


def _unknown(k: sp.Expr, tau: sp.Symbol) -> Unknown:
    """``dA_k/dtau``, the unknown of mode ``k``'s secular condition."""
    return Unknown(sp.Derivative(A(k, tau), tau), "dA/dtau", f"the secular condition of mode {k}",
                   error=NoClosedFormError)


def _equation(a: sp.Expr, rest: sp.Expr, k: sp.Expr, k_min: int) -> AmplitudeEquation:
    """``dA_k/dtau = -rest/a`` as an :class:`AmplitudeEquation` (one term per coupled amplitude)."""
    terms: dict[tuple[str, int], sp.Expr] = {}
    for term in sp.Add.make_args(rest):
        if term == 0:    # no coupling at all (dA/dtau = 0)
            continue
        amps = [f for f in term.atoms(sp.Function) if f.func in (A, Abar)]
        if len(amps) != 1 or term.has(sp.Derivative):
            raise NoClosedFormError(f"secular term {term} is not linear in one amplitude")
        amp = amps[0]
        key = ("A", int(sp.expand(amp.args[0] - k))) if amp.func == A else ("Abar", int(amp.args[0]))
        terms[key] = terms.get(key, 0) + term / amp
    a = imaginary_roots(a)
    out = tuple(sorted(((key, bounded(display_factor, imaginary_roots(bounded(sp.simplify, imaginary_roots(-c) / a))))
                        for key, c in terms.items()),
                       key=lambda kv: kv[0]))
    return AmplitudeEquation(k, tuple((key, c) for key, c in out if c != 0), k_min)


class FirstOrderModes:
    """The string's first order as pieces of the shared order loop (:func:`perturb.core.loop.order_loop`).

    Forcing: the harmonics of a generic mode ``n`` (:mod:`.resonance`, made by the resonance pass);
    modes: the symbolic ``k >= k_min`` and the low modes ``1 .. k_min - 1``; resonant part: the resonant
    harmonics at ``n* = k - q`` (or the conjugate ``q - k``) projected on mode ``k`` by the basis
    (:func:`secular_equation`); unknown ``dA_k/dtau``; slow equation: an :class:`AmplitudeEquation`.
    The first order has no particular solution here (``w_1`` is derived by the O(eps^2) loop,
    :func:`perturb.core.orders.modal_orders`); the record is ``(generic, special)``.
    """

    def __init__(self, harmonics: tuple[Harmonic, ...], res: Resonances, basis, k: sp.Symbol,
                 tau: sp.Symbol) -> None:
        self.harmonics, self.res, self.basis, self.k, self.tau = harmonics, res, basis, k, tau
        self.k_min = max([km for _, km in res.offsets] + [1 + max((c[0] for c in res.conjugate), default=0)])

    def forcing(self, n: int, lower: tuple) -> tuple[Harmonic, ...]:
        if n != 1:
            raise UnsupportedError(f"order {n}: the string's secular pass derives the first order",
                                   where="secular", hint="order 2 is the second_order pass (core/orders.py)")
        return self.harmonics

    def modes(self, n: int) -> tuple[tuple[sp.Expr, int], ...]:
        return ((self.k, self.k_min),) + tuple((sp.Integer(kk), kk) for kk in range(1, self.k_min))

    def resonant(self, n: int, harmonics: tuple[Harmonic, ...], mode: tuple[sp.Expr, int]) -> Secular:
        kk, k_min = mode
        return Secular(secular_equation(harmonics, self.res, self.basis, kk, k_min), _unknown(kk, self.tau))

    def slow(self, n: int, mode: tuple[sp.Expr, int], a: sp.Expr, rest: sp.Expr, secular: Secular
             ) -> AmplitudeEquation:
        return _equation(a, rest, *mode)

    def particular(self, n: int, forcing, secular, slow, last: bool) -> None:
        return None

    def record(self, n: int, forcing, secular, slow: tuple[AmplitudeEquation, ...], particular
               ) -> tuple[AmplitudeEquation, tuple[AmplitudeEquation, ...]]:
        return slow[0], tuple(slow[1:])


def amplitude_equations(harmonics: tuple[Harmonic, ...], res: Resonances, basis, k: sp.Symbol,
                        tau: sp.Symbol) -> tuple[AmplitudeEquation, tuple[AmplitudeEquation, ...]]:
    """Generic (symbolic ``k >= k_min``) amplitude equation and the special low-``k`` ones: the first
    order of the shared order loop with :class:`FirstOrderModes`."""
    (out,) = order_loop(FirstOrderModes(harmonics, res, basis, k, tau), 1)
    return out
