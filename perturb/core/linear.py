r"""Linear systems with constant coefficients, ``y' = M y``: one exp(tau M) for every problem class.

* :func:`constant_matrix` — ``M`` when a right-hand side is ``M y`` with ``M`` free of the states and of
  the slow time (else ``None``);
* :func:`exp_flow` — ``e^{tau M}`` in closed form for a 2x2 ``M``: with ``h = tr M / 2`` and
  ``lambda^2 = h^2 - det M``, Cayley--Hamilton gives ``(M - hI)^2 = lambda^2 I``, so

      e^{tau M} = e^{h tau} [cosh(lambda tau) I + sinh(lambda tau)/lambda (M - h I)]

  (``I + tau (M - hI)`` times ``e^{h tau}`` when ``lambda^2 = 0``).  The oscillators' Cartesian slow flow
  (Mathieu) and the string chain's characteristic flow (``N``, trace zero) are both this formula.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from .frozen import record

__all__ = ["ExpFlow", "constant_matrix", "exp_flow"]


def constant_matrix(rhs: Sequence[sp.Expr], states: Sequence[sp.Symbol], tau: sp.Symbol) -> sp.Matrix | None:
    """``M`` with ``rhs = M states``, ``M`` free of the states and of ``tau``; ``None`` otherwise."""
    y = sp.Matrix(list(states))
    M = sp.Matrix(list(rhs)).jacobian(y).applyfunc(sp.expand)
    if M.free_symbols & (set(states) | {tau}):
        return None
    if any(sp.expand(r - (M.row(i) * y)[0]) != 0 for i, r in enumerate(rhs)):
        return None
    return M


@record
class ExpFlow:
    """``e^{tau M}`` (``matrix``) with ``h = tr M/2``, ``lam2 = h^2 - det M`` and ``lam = sqrt(lam2)``."""

    h: sp.Expr
    lam2: sp.Expr
    lam: sp.Expr
    matrix: sp.Matrix


def exp_flow(M: sp.Matrix, tau: sp.Symbol, *, lam2: sp.Expr | None = None) -> ExpFlow:
    """``e^{tau M}`` of a 2x2 matrix (module docstring); ``lam2`` may be given in the caller's form."""
    M = sp.Matrix(M)
    if M.shape != (2, 2):
        raise ValueError(f"exp_flow needs a 2x2 matrix, got {M.shape}")
    h = sp.simplify(M.trace() / 2)
    if lam2 is None:
        lam2 = sp.simplify(h**2 - M.det())
    # the root over a common denominator (its square factors leave the root): exact and cheap
    lam = sp.sqrt(sp.together(lam2))
    shifted = M if h == 0 else M - h * sp.eye(2)
    if sp.simplify(lam2) == 0:
        E = sp.eye(2) + tau * shifted
    else:
        E = sp.cosh(lam * tau) * sp.eye(2) + sp.sinh(lam * tau) / lam * shifted
    if h != 0:
        E = sp.exp(h * tau) * E
    return ExpFlow(h, lam2, lam, E)
