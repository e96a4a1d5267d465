"""Time scales for the fixed-domain string equation and its order-by-order expansion.

Explicit time in the coefficients is allowed in two forms only:

* harmonics ``sin/cos((p + eps d) t + phi)`` with ``p`` of order one: the phase is split as
  ``p t + d tau + phi`` (slow time ``tau = eps t``) — never Taylor-expanded in ``eps``, which would create
  spurious secular terms.  With a constant rate ``r`` of the fast time ``T0 = r t`` this is
  ``(p/r) T0 + d tau + phi``; with a *stretched* ``T0`` it is not a harmonic of ``T0`` at all (its index
  against the modes drifts with ``tau``): ``t`` is then kept as the symbol ``TimeScales.t_fast`` and the
  resonance pass decides, by :mod:`perturb.core.resonance`, whether the drift passes a resonance;
* slow dependence ``f(eps t)``: ``eps t -> tau``.

Any other explicit ``t`` (``t`` not multiplied by ``eps``) is refused with a SpecError.

The leading-order operator must be the wave operator ``d_t^2 - kappa(tau) d_xi^2`` with ``kappa > 0``
independent of ``xi``.  The fast time is then declared as the time scale with ``dT0/dt = r(tau)``,
``r = sqrt(kappa)``: ``r = 1`` gives the ordinary ``T0 = t``; a ``kappa`` that drifts on the slow scale
(``kappa = 1/l(tau)^2`` for a slowly lengthening string) gives the *stretched* fast time
``ds/dt = 1/l(eps t)``, i.e. ``T0 = (1/eps) int_0^tau r``.  Then ``d/dt = r(tau) d/dT0 + eps d/dtau``
and ``w = w0 + eps w1 + ...`` gives the order equations ``r^2 (w_j,T0T0 - w_j,xixi) = -R_j``.
"""

from __future__ import annotations

import sympy as sp

from ..core.frozen import record
from ..core.series import eps_series
from ..core.timescales import detuned_frequency, fast_time
from ..errors import SpecError, UnsupportedError
from .domain import FixedDomain

__all__ = ["OrderEquations", "TimeScales", "introduce_timescales"]


@record
class TimeScales:
    """``T0`` (fast, ``dT0/dt = rate``), ``tau = eps t``; ``fast_time`` = ``T0`` as a function of ``tau``/eps."""

    T0: sp.Symbol
    tau: sp.Symbol
    rate: sp.Expr
    stretched: bool
    fast_time: sp.Expr      # T0 in terms of tau (multiply by 1/eps): T0 = fast_time/eps
    t_fast: sp.Symbol | None = None
    """Stretched ``T0`` only: the symbol standing for the unstretched fast time ``t`` in the phase
    ``p t + delta tau + phi`` of a harmonic coefficient (``p t`` is not ``p T0`` then; its drifting index
    against the modes is found by :mod:`perturb.core.resonance`)."""


@record
class OrderEquations:
    """``w_j`` functions and the order-``j`` parts ``E_j`` of the expanded operator (``E_j = 0``)."""

    xi: sp.Symbol
    scales: TimeScales
    w: tuple[sp.Expr, ...]
    orders: tuple[sp.Expr, ...]
    slow_coeffs: tuple[tuple[tuple[int, int], sp.Expr], ...]
    length: sp.Expr         # l as a function of (T0, tau)


def _split_phases(expr: sp.Expr, t: sp.Symbol, eps: sp.Symbol, T0: sp.Symbol, tau: sp.Symbol
                  ) -> sp.Expr:
    """``sin(Omega t + phi)`` -> ``sin(p T0 + delta tau + phi)`` with ``Omega = p + eps delta``; ``T0`` is the
    fast time of the harmonic (the symbol of ``t`` itself, or ``T0/r`` for a constant rate ``r``)."""
    def rule(f):
        arg = sp.expand(f.args[0])
        if not arg.has(t):
            return f
        om, phi = sp.Poly(arg, t).all_coeffs() if sp.Poly(arg, t).degree() == 1 else (None, None)
        if om is None:
            raise UnsupportedError(f"harmonic {f} is not of the form sin(Omega t + phi)", where="equation")
        p, d = detuned_frequency(om, eps)
        return type(f)(p * T0 + d * tau + phi)
    return expr.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.args[0].has(t), rule)


def _power_series(expr: sp.Expr, eps: sp.Symbol, order: int) -> list[sp.Expr] | None:
    """``[c_0 .. c_order]`` of a sum of products of powers ``p(eps)^e`` (``p`` a polynomial with
    ``p(0) != 0``, ``e`` rational) by the binomial series ``p^e = p_0^e sum_j binom(e, j) (r/p_0)^j``,
    ``r = p - p_0``, truncated at every product; None for any other form (then ``eps_series`` decides).
    The coefficients are those of ``sympy.series`` without its simplification passes."""
    def trunc(e: sp.Expr) -> sp.Expr:
        e = sp.expand(e)
        return sp.Add(*[t for t in sp.Add.make_args(e) if sp.degree(t, eps) <= order])

    total = sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(expr)):
        prod = sp.Integer(1)
        for factor in sp.Mul.make_args(term):
            if not factor.has(eps):
                prod *= factor
                continue
            base, e = factor.as_base_exp()
            if not (base.is_polynomial(eps) and e.is_Rational):
                return None
            if e.is_Integer and e > 0:
                prod = trunc(prod * trunc(base**e))
                continue
            base = sp.expand(base)
            p0 = base.subs(eps, 0)
            if p0 == 0:
                return None
            r = trunc(base - p0)
            ser = sum((sp.binomial(e, j) * (r / p0) ** j for j in range(order + 1)), sp.Integer(0))
            prod = trunc(prod * p0**e * trunc(ser))
        total += prod
    return eps_series(total, eps, order) if total.is_polynomial(eps) else None


def _to_slow(expr: sp.Expr, t: sp.Symbol, eps: sp.Symbol, tau: sp.Symbol, order: int) -> sp.Expr:
    """``eps t -> tau`` then the eps-series to ``order`` (:func:`perturb.core.series.eps_series`, shared
    with the oscillators); refuse non-slow explicit ``t`` (``t`` alone becomes ``tau/eps``: no series)."""
    refusal = SpecError(f"explicit time in coefficient {expr} is neither slow (eps*t) nor a harmonic",
                        hint="order the parameters so that time enters as eps*t or sin(Omega t)",
                        where="ordering")
    expr = expr.subs(t, tau / eps)
    # the split harmonics hold no eps: as symbols, sympy.series never trigsimps them (a coefficient
    # 1/l^2 with l = 1 + eps v tau + eps beta sin(...) took ~20 s of trigsimp, as symbols ~0.1 s)
    atoms = sorted((f for f in expr.atoms(sp.sin, sp.cos) if not f.has(eps)), key=sp.default_sort_key)
    held = {f: sp.Dummy(f"h{i}") for i, f in enumerate(atoms)}
    coeffs = _power_series(expr.xreplace(held), eps, order) or eps_series(expr.xreplace(held), eps, order,
                                                                         error=refusal)
    back = {d: f for f, d in held.items()}
    return sp.expand(sum((eps ** m * c.xreplace(back) for m, c in enumerate(coeffs)), sp.Integer(0)))


def introduce_timescales(fd: FixedDomain, eps: sp.Symbol, order: int) -> OrderEquations:
    """Expand the fixed-domain operator with ``T0``, ``tau`` (see the module docstring)."""
    T0, tau = sp.Symbol("T_0", real=True), sp.Symbol("tau", real=True, nonnegative=True)
    xi, t = fd.xi, fd.t
    # harmonics are first split against the unstretched fast time S = t; once the rate r of T0 is known,
    # S = T0/r (constant r) or S stays (stretched T0: a constant frequency has a drifting index)
    S = sp.Symbol("t_f", real=True)
    coeffs = {}
    for key, c in fd.coeffs:
        c = _split_phases(c, t, eps, S, tau)
        try:
            coeffs[key] = _to_slow(c, t, eps, tau, order)
        except (ValueError, NotImplementedError) as exc:  # pragma: no cover - sympy limit failure
            raise SpecError(f"cannot expand coefficient {c} in eps: {exc}", where="ordering") from exc
    length = _to_slow(_split_phases(fd.length, t, eps, S, tau), t, eps, tau, order)
    lead = {key: sp.simplify(c.subs(eps, 0).subs(S, T0)) for key, c in coeffs.items()}
    lead = {key: c for key, c in lead.items() if c != 0}
    if (4, 0) in lead and any(c.has(tau) for c in lead.values()):
        raise UnsupportedError(
            f"the leading operator is a beam's (terms {sorted(lead)}) with coefficients that drift with the slow "
            "time: its mode frequencies omega_k(tau) drift at k-dependent rates, so no single fast time T0 "
            "exists (each mode would need its own phase)", where="ordering",
            hint="give the beam with O(1) stiffness a fixed length, or order the stiffness small "
                 "(EI/(m g L^2) = eps*eta)")
    if set(lead) - {(4, 0)} != {(0, 2), (2, 0)}:   # the wave operator, or a beam's (+ c_4 w_xixixixi)
        raise UnsupportedError(
            f"the leading-order operator has terms {sorted(lead)}; only the wave operator "
            "w_tt - kappa w_xixi is supported", where="ordering",
            hint="check the ordering: the O(1) problem must be a non-dispersive string")
    kappa = sp.simplify(-lead[(2, 0)] / lead[(0, 2)])
    if kappa.has(xi) or kappa.has(T0) or kappa.is_positive is False:
        raise UnsupportedError(f"leading wave speed squared {kappa} must be positive and depend on the "
                               "slow time only", where="ordering",
                               hint="a non-oscillatory or inhomogeneous leading problem is not supported")
    # the leading length and wave speed are positive in the regime of validity
    rate = sp.simplify(sp.powdenest(sp.sqrt(sp.factor(kappa)), force=True))
    fast, stretched = fast_time(rate, tau)
    if not stretched:
        coeffs = {key: c.subs(S, T0 / rate) for key, c in coeffs.items()}
        length = length.subs(S, T0 / rate)
    elif not any(c.has(S) for c in coeffs.values()):
        S = None

    ws = tuple(sp.Function(f"w{j}")(xi, T0, tau) for j in range(order + 1))
    W = sum(eps ** j * ws[j] for j in range(order + 1))

    def dt(f):
        return rate * f.diff(T0) + eps * f.diff(tau)

    total = sp.Integer(0)
    for (i, j), c in sorted(coeffs.items()):
        f = W
        for _ in range(j):
            f = dt(f)
        if i:
            f = f.diff(xi, i)
        total += c * f
    total = sp.expand(total)
    orders = tuple(sp.expand(total.coeff(eps, m)) for m in range(order + 1))
    return OrderEquations(xi, TimeScales(T0, tau, rate, stretched, fast, S if stretched else None), ws, orders,
                          tuple(sorted(coeffs.items())), length)
