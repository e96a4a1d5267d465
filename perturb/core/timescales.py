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
    if sp.simplify(omega - p - eps * d) != 0:
        raise UnsupportedError(f"frequency {omega} is not of the form p + eps*delta", where="ordering")
    return p, d


def fast_time(rate: sp.Expr, tau: sp.Symbol) -> tuple[sp.Expr, bool]:
    """``(eps T0 as a function of tau, stretched)`` for ``dT0/dt = rate(tau)``."""
    stretched = rate.has(tau)
    fast = sp.integrate(rate, (tau, 0, tau), conds="none") if stretched else rate * tau
    return sp.simplify(fast), stretched
