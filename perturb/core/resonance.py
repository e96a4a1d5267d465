r"""Resonances of a harmonic against a *stretched* fast time: passage through resonance.

When the leading frequencies drift on the slow scale, the fast time is stretched, ``dT0/dt = r(tau)``,
and a mode ``n`` oscillates like ``e^{i n w T0}`` (``w`` the basis frequency unit, ``pi`` for the string).
A coefficient harmonic ``e^{i nu t}`` of *constant* frequency ``nu`` is not a harmonic of ``T0``: per unit
of ``T0`` its frequency is ``nu / r(tau)``, i.e. it has the drifting harmonic index

    Q(tau) = nu / (w r(tau)).

It resonates with the modes (``s n + Q = k`` in integers, :mod:`perturb.continuum.resonance`) exactly
where ``Q(tau)`` is a nonzero integer ``m``: there modes ``m`` apart exchange energy.  Away from those
instants its terms are not secular, and at first order they do not enter the amplitude equations.  If
``Q`` crosses an integer on the claimed interval ``0 <= tau <= tau_max`` the solution passes through a
resonance (a width ``O(eps^{1/2})`` layer the first-order expansion does not contain): the derivation is
refused there, naming the instant and the value of the slow variable (the length ``l``).

:func:`passage_conditions` returns what a derivation may claim: nothing to refuse (``Q`` is numeric and
avoids integers on the interval), a refusal (``UnsupportedError``: numeric ``Q`` that reaches an
integer, or ``Q(0)`` an integer, i.e. resonant at the start with a drifting detuning) or, for ``Q``
depending on parameters, the conditions ``Q(tau) >= m_up`` / ``Q(tau) <= m_down`` under which the
evaluator refuses (each with its message naming ``tau*`` and the slow variable there).
"""

from __future__ import annotations

import sympy as sp

from ..errors import UnsupportedError
from .frozen import record

__all__ = ["Passage", "drifting_index", "passage_conditions"]


@record
class Passage:
    """A resonance ``Q(tau) = m`` the slow drift may reach: ``condition`` (in ``tau`` and the parameters,
    true past the passage), ``message`` (names ``m``, ``tau*`` and the slow variable there)."""

    m: int
    tau_star: sp.Expr
    at: sp.Expr
    condition: sp.Basic
    message: str


def drifting_index(nu: sp.Expr, rate: sp.Expr, unit: sp.Expr) -> sp.Expr:
    """``Q(tau) = nu/(unit r(tau))``: the harmonic index of ``e^{i nu t}`` against ``e^{i unit T0}``."""
    return sp.simplify(nu / (unit * rate))


def _describe(m: int, tau_star: sp.Expr, at: sp.Expr, slow_name: str, nu: sp.Expr) -> str:
    return (f"the harmonic of frequency {nu} resonates with modes {m} apart (its index against the "
            f"stretched fast time reaches Q = {m}) at {slow_name} = {at}, tau = {tau_star}: the slow drift "
            "passes through a resonance there, which the first-order expansion does not contain")


def passage_conditions(nu: sp.Expr, rate: sp.Expr, unit: sp.Expr, tau: sp.Symbol, tau_max: sp.Expr,
                       slow: sp.Expr, slow_name: str = "l") -> tuple[Passage, ...]:
    """The passages through resonance of the harmonic ``e^{i nu t}`` on ``0 <= tau <= tau_max``.

    ``slow``: the slow variable named in messages (the leading length ``l(tau)`` for the string).
    Returns the parameter-dependent passages (conditions for the evaluator); raises
    :class:`~perturb.errors.UnsupportedError` when a passage is certain (numeric index) or the harmonic
    is resonant at ``tau = 0`` while its detuning drifts.
    """
    nu = sp.Abs(sp.sympify(nu))
    Q = drifting_index(nu, rate, unit)
    Q0 = sp.nsimplify(sp.simplify(Q.subs(tau, 0)))
    if Q0.free_symbols:
        raise UnsupportedError(f"the drifting harmonic index Q(0) = {Q0} of the frequency {nu} depends on "
                               "parameters: cannot decide whether it resonates", where="ordering",
                               hint="order the frequency group as a number times pi plus eps*delta")
    if Q0.is_Integer and Q0 != 0:
        raise UnsupportedError(
            f"the harmonic of frequency {nu} is exactly resonant at tau = 0 ({slow_name} = "
            f"{sp.simplify(slow.subs(tau, 0))}: index Q = {Q0} against the stretched fast time) but the "
            f"leading frequencies drift (dT0/dt = {rate}), so the detuning (Q(tau) - {Q0}) of Q(tau) = {Q} "
            "grows to O(1) on the slow scale: the solution passes through this resonance at the start; "
            "a chain with drifting coefficients and a passage layer is not derived",
            where="ordering",
            hint="hold the length fixed at first order (give its drift a higher order in eps) or move the "
                 "frequency off the resonance")
    if not (Q.free_symbols - {tau}):
        return _numeric(nu, Q, tau, tau_max, slow, slow_name)
    if sp.Poly(sp.together(Q), tau).degree() > 1 or sp.denom(sp.together(Q)).has(tau):
        raise UnsupportedError(f"the drifting harmonic index Q(tau) = {Q} of the frequency {nu} is not "
                               "monotone in an evident way: cannot decide where it resonates",
                               where="ordering", hint="a length linear in the slow time is supported")
    out = []
    m_up, m_down = int(sp.floor(Q0)) + 1, int(sp.ceiling(Q0)) - 1
    for m, rel in ((m_up, sp.GreaterThan), (m_down, sp.LessThan)):
        if m < 1:
            continue
        sols = sp.solve(sp.Eq(Q, m), tau)
        if len(sols) != 1:  # pragma: no cover - Q linear in tau
            continue
        ts = sp.simplify(sols[0])
        at = sp.nsimplify(sp.simplify(slow.subs(tau, ts)))
        out.append(Passage(m, ts, at, rel(Q, m), _describe(m, ts, at, slow_name, nu)))
    return tuple(out)


def _numeric(nu, Q, tau, tau_max, slow, slow_name) -> tuple[Passage, ...]:
    """Numeric ``Q(tau)``: refuse if it takes a nonzero integer value on ``[0, tau_max]``."""
    f = sp.lambdify(tau, Q, "math")
    n = 2001
    vals = [float(f(float(tau_max) * i / (n - 1))) for i in range(n)]
    lo, hi = min(vals), max(vals)
    import math
    hits = [m for m in range(math.ceil(lo), math.floor(hi) + 1) if m != 0]
    if not hits:
        return ()
    m = min(hits, key=lambda mm: next(i for i, v in enumerate(vals) if (v - mm) * (vals[0] - mm) <= 0))
    sols = sorted((s for s in sp.solve(sp.Eq(Q, m), tau) if s.is_real and 0 <= s <= tau_max),
                  key=lambda s: float(s))
    ts = sols[0] if sols else sp.nsolve(Q - m, tau, float(tau_max) / 2)
    at = sp.nsimplify(sp.simplify(slow.subs(tau, ts)))
    ts = sp.nsimplify(ts)
    raise UnsupportedError(_describe(m, ts, at, slow_name, nu)
                           + f" (on the claimed interval 0 <= tau <= {tau_max})", where="ordering",
                           hint=f"before the passage, on 0 <= tau < {ts} ({slow_name} between "
                                f"{sp.nsimplify(sp.simplify(slow.subs(tau, 0)))} and {at}), the first-order "
                                f"approximation holds: claim only that interval (the spec's claimed_tau < {ts}, "
                                "t <= claimed_tau/eps), or shorten the slow change so that it never reaches the "
                                "resonance, or move the frequency")
