r"""Solvability conditions, shared by every problem class.

At each order the coefficient of the resonant fast exponential (oscillators: ``e^{i omega_j T0}``; a
field: the projection on ``phi_k e^{i omega_k T0}``) must vanish.  That condition ``S = 0`` is linear in
the one unknown slow derivative ``D`` (``D_n A_j``, or ``dA_k/dtau``): ``S = a D + rest``.
:func:`linear_part` splits it and refuses, by name, a condition that is not of that form;
:func:`solve_for` returns ``D = -rest/a``.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..errors import UnsupportedError

__all__ = ["linear_part", "solve_for"]


def linear_part(S: sp.Expr, unknown: sp.Expr, *, others: Sequence[sp.Expr] = (),
                error: type[UnsupportedError] = UnsupportedError, what: str = "the solvability condition",
                label: str | None = None, where: str | None = None) -> tuple[sp.Expr, sp.Expr]:
    """``(a, rest)`` with ``S = a*unknown + rest``; ``a != 0`` and ``rest`` free of ``unknown`` and ``others``.

    Errors (``error``, default UnsupportedError) read "``what`` is not linear in ``label``"."""
    label = label or str(unknown)
    a = S.coeff(unknown)
    if a == 0:
        raise error(f"{what} does not contain {label}", where=where)
    rest = sp.expand(S - a * unknown)
    if rest.has(unknown, *others):
        raise error(f"{what} is not linear in {label}", where=where)
    return a, rest


def solve_for(S: sp.Expr, unknown: sp.Expr, **kwargs) -> sp.Expr:
    """The unknown slow derivative from ``S = 0`` (see :func:`linear_part`)."""
    a, rest = linear_part(S, unknown, **kwargs)
    return sp.expand(-rest / a)
