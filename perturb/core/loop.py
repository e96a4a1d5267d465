r"""The order loop shared by every problem class: forcing -> resonant part -> solvability -> particular.

At order ``n`` of a perturbation expansion the unknown ``u_n`` of every class obeys the leading operator
with a forcing built from the lower orders, ``L u_n = R_n``.  :func:`order_loop` runs, for
``n = first .. N``:

1. **forcing** ``R_n`` from the records of the orders below (the unknown slow derivative of this order
   still open) — :meth:`OrderStrategy.forcing`;
2. for each **mode** of the leading problem (oscillator ``j``; the string's symbolic ``k`` and its low
   modes), the **resonant part** of ``R_n``: the terms at the mode's own fast frequency (the harmonic
   split), projected on the mode by the basis (``FiniteBasis``: the component; ``DirichletBasis``: the
   closed-form projection for a symbolic index) — :meth:`OrderStrategy.resonant`, which returns a
   :class:`Secular` (the condition ``S = 0`` and the :class:`Unknown` it is solved for);
3. **solvability** (:func:`perturb.core.solvability.linear_part`, here and for every class):
   ``S = a D + rest`` is split for the unknown ``D`` and refused by name when it is not linear in it;
   :meth:`OrderStrategy.slow` turns ``(a, rest)`` into the mode's slow equation (``D = -rest/a``);
4. **particular solution** of ``L u_n = R_n`` with the slow derivatives substituted (the oscillators'
   Laurent division ``c/(omega^2 - k^2)``; the field's ``W'' + omega^2 W = f`` of
   :mod:`perturb.core.particular`) — :meth:`OrderStrategy.particular`;
5. **record** of the order (:meth:`OrderStrategy.record`), handed to the next order's forcing.

The loop owns the order of these stages and the solvability solve; a problem class supplies the rest
as a small strategy object (:class:`OrderStrategy`; :class:`Hooks` builds one from functions).  The
classes in the tree:

* oscillators — :class:`perturb.oscillators.secular.MultipleScalesOrders` (Laurent polynomials in
  ``e^{i T0}``, unknown ``D_n A_j``, ``FiniteBasis``);
* the string's first order — :class:`perturb.continuum.secular.FirstOrderModes` (the resonant harmonics
  of a generic mode ``n`` projected for symbolic ``k``, unknown ``dA_k/dtau``, ``DirichletBasis``);
* the string to O(eps^2) — :func:`perturb.core.orders.modal_orders` (one mode ``k``, unknowns
  ``dA_k/dtau`` then ``dB_k/dtau``).

A method other than multiple scales changes only what the strategy expands and solves for: a
Lindstedt--Poincaré strategy would take the strained time ``s = omega t``, ``omega = sum eps^n omega_n``
in its forcing, and make ``omega_n`` (not ``D_n A``) the :class:`Unknown` of each secular condition;
the loop, the solvability solve and the particular solutions are the same
(:mod:`perturb.methods`: only the ``expansion`` and ``secular`` passes are replaced).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import field
from typing import Any, Protocol

import sympy as sp

from ..errors import UnsupportedError
from .frozen import record
from .solvability import linear_part

__all__ = ["Hooks", "OrderStrategy", "Secular", "Unknown", "order_loop"]


@record
class Unknown:
    """The slow derivative a secular condition is solved for, and how a refusal names it.

    ``symbol`` enters the condition linearly; ``others`` must not remain in its remainder (the other
    modes' unknowns of the same order); ``what``/``label``/``where``/``error`` word the refusal of
    :func:`~perturb.core.solvability.linear_part`.
    """

    symbol: sp.Expr
    label: str
    what: str
    others: tuple[sp.Expr, ...] = ()
    where: str | None = None
    error: type[UnsupportedError] = UnsupportedError


@record
class Secular:
    """The resonant part of one mode at one order: ``condition = 0`` solved for ``unknown``.

    ``extra`` carries what the class needs again for its particular solution (e.g. the harmonic part
    ``f_n(xi)`` of a field before projection).
    """

    condition: sp.Expr
    unknown: Unknown
    extra: Any = None


class OrderStrategy(Protocol):
    """The class-specific pieces of :func:`order_loop` (module docstring, stages 1, 2, 4, 5)."""

    def forcing(self, n: int, lower: tuple[Any, ...]) -> Any:
        """``R_n`` from the records of the orders below (its slow derivative still unknown)."""

    def modes(self, n: int) -> Sequence[Any]:
        """The modes whose secular terms are removed at order ``n``."""

    def resonant(self, n: int, forcing: Any, mode: Any) -> Secular:
        """The part of ``R_n`` resonant with ``mode`` (harmonic split, basis projection)."""

    def slow(self, n: int, mode: Any, a: sp.Expr, rest: sp.Expr, secular: Secular) -> Any:
        """The mode's slow equation from its condition ``a D + rest = 0``."""

    def particular(self, n: int, forcing: Any, secular: tuple[Secular, ...], slow: tuple[Any, ...],
                   last: bool) -> Any:
        """The particular solution of order ``n`` (``last``: no order follows; may return ``None``)."""

    def record(self, n: int, forcing: Any, secular: tuple[Secular, ...], slow: tuple[Any, ...],
               particular: Any) -> Any:
        """The record of order ``n`` (what the next orders and the caller read)."""


def _none(*_args) -> None:
    return None


@record
class Hooks:
    """An :class:`OrderStrategy` made of functions (for a loop written inline, e.g. one symbolic mode).

    ``slow`` defaults to ``D = -rest/a`` (expanded), ``particular`` to none, ``record`` to
    ``(n, forcing, secular, slow, particular)``.
    """

    forcing: Callable[[int, tuple], Any]
    modes: Callable[[int], Sequence[Any]]
    resonant: Callable[[int, Any, Any], Secular]
    slow: Callable[..., Any] = field(default=lambda n, mode, a, rest, secular: sp.expand(-rest / a))
    particular: Callable[..., Any] = _none
    record: Callable[..., Any] = field(default=lambda n, forcing, secular, slow, particular:
                                       (n, forcing, secular, slow, particular))


def order_loop(strategy: OrderStrategy, N: int, *, first: int = 1) -> tuple[Any, ...]:
    """Run orders ``first .. N`` of ``strategy`` (module docstring); the records, in order."""
    done: list[Any] = []
    for n in range(first, N + 1):
        R = strategy.forcing(n, tuple(done))
        secular, slow = [], []
        for mode in strategy.modes(n):
            sec = strategy.resonant(n, R, mode)
            u = sec.unknown
            a, rest = linear_part(sec.condition, u.symbol, others=u.others, error=u.error, what=u.what,
                                  label=u.label, where=u.where)
            secular.append(sec)
            slow.append(strategy.slow(n, mode, a, rest, sec))
        secular_t, slow_t = tuple(secular), tuple(slow)
        x = strategy.particular(n, R, secular_t, slow_t, n == N)
        done.append(strategy.record(n, R, secular_t, slow_t, x))
    return tuple(done)
