r"""Time scales shared by every problem class: detuned phases and the (stretched) fast time.

* :func:`detuned_frequency` — a frequency ``Omega(eps) = p + eps delta`` split into its O(1) part ``p``
  and its detuning ``delta``; a harmonic ``sin(Omega t + phi)`` then becomes ``sin(p T0 + delta tau + phi)``
  exactly — never Taylor-expanded in eps, which would create spurious secular terms;
* :func:`fast_time` — the fast time of a rate ``dT0/dt = r(tau)``: ``T0 = eps^{-1} int_0^tau r`` (the
  *stretched* fast time when ``r`` drifts with the slow time ``tau = eps t``; ``T0 = r t`` otherwise).
"""

from __future__ import annotations

import sympy as sp

from ..errors import UnsupportedError

__all__ = ["detuned_frequency", "fast_time"]


def detuned_frequency(omega: sp.Expr, eps: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
    """``(p, delta)`` with ``omega = p + eps delta``; UnsupportedError naming the frequency otherwise."""
    p, d = omega.subs(eps, 0), sp.diff(omega, eps).subs(eps, 0)
    rest = sp.simplify(omega - p - eps * d)
    if rest != 0 and sp.simplify(sp.expand(rest)) != 0:
        p, d = sp.simplify(p), sp.simplify(d)
        raise UnsupportedError(
            f"the frequency {omega} equals {p} + eps*({d}) only up to the remainder {rest} (O(eps^2)); a "
            "harmonic's phase must be exactly p t + delta tau, and this remainder is not split off",
            where="ordering",
            hint="order the frequency group itself as p + eps*delta (choose the time unit so that the scaled "
                 "frequency has no higher powers of eps)")
    return p, d


def fast_time(rate: sp.Expr, tau: sp.Symbol) -> tuple[sp.Expr, bool]:
    """``(eps T0 as a function of tau, stretched)`` for ``dT0/dt = rate(tau)``."""
    stretched = rate.has(tau)
    fast = sp.integrate(rate, (tau, 0, tau), conds="none") if stretched else rate * tau
    return sp.simplify(fast), stretched
