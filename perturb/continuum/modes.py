"""Modal basis of the leading-order operator (wave 1 name; the basis now lives in :mod:`perturb.bases`).

After the time scales are introduced the leading problem is ``w0_T0T0 - w0_xixi = 0`` on ``0 < xi < 1``
with ``w0 = 0`` at both ends.  Its modes are ``phi_n = sin(n pi xi)``, ``omega_n = n pi``
(``n = 1, 2, ...``), derived by :func:`perturb.bases.dirichlet.dirichlet_basis`, and the general leading
solution is

    w0 = sum_n ( A_n(tau) e^{i n pi T0} + conj(A_n)(tau) e^{-i n pi T0} ) sin(n pi xi).

Mode indices are *symbolic* integers; amplitudes are the applied functions ``A(n, tau)`` and
``Abar(n, tau)`` (the complex conjugate, kept as an independent function so the algebra stays
polynomial).
"""

from __future__ import annotations

from ..bases.dirichlet import A, Abar, DirichletBasis, dirichlet_basis

__all__ = ["A", "Abar", "Modes", "dirichlet_modes"]

Modes = DirichletBasis
"""The wave-1 name of the string's basis record."""

dirichlet_modes = dirichlet_basis
"""The wave-1 name of :func:`perturb.bases.dirichlet.dirichlet_basis`."""
