"""The trivial finite basis of ``n`` oscillators: mode ``j`` is the unit vector ``e_j``, ``omega_j`` its
frequency, and the projection of a vector on mode ``j`` is its ``j``-th component.

It has the interface of :class:`perturb.bases.dirichlet.DirichletBasis` where that makes sense for a
finite set (``frequency``, ``project``, ``size``, ``dispersive``), so an order loop written against a basis
treats ``n`` oscillators and a field alike: for oscillators the "projection" is the identity and the
resonance test compares fast frequencies with ``omega_j`` (:mod:`perturb.oscillators.secular`).
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..core.frozen import record

__all__ = ["FiniteBasis", "finite_basis"]


@record
class FiniteBasis:
    """``omegas``: the leading frequencies omega_j (j = 0..n-1, spec order)."""

    omegas: tuple[sp.Expr, ...]

    @property
    def size(self) -> int:
        return len(self.omegas)

    @property
    def dispersive(self) -> bool:
        """A finite set has no dispersion relation (the resonance test is frequency by frequency)."""
        return False

    def frequency(self, j: int) -> sp.Expr:
        return self.omegas[j]

    def shape(self, j: int) -> tuple[int, ...]:
        """e_j."""
        return tuple(int(i == j) for i in range(self.size))

    def project(self, vector: Sequence[sp.Expr], j: int) -> sp.Expr:
        """The component of ``vector`` on mode ``j``."""
        return vector[j]


def finite_basis(omegas: Sequence[sp.Expr]) -> FiniteBasis:
    """The basis of the O(1) problem x_j'' + omega_j^2 x_j = 0 (uncoupled by the normal-form checks)."""
    return FiniteBasis(tuple(sp.sympify(w) for w in omegas))
