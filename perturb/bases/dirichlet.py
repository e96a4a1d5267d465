r"""The modal basis of a string with fixed ends, derived from its leading operator and boundary conditions.

The leading problem after the time scales is ``w_T0T0 - w_xixi = 0`` on ``0 < xi < 1`` with ``w = 0``
at ``xi = 0, 1`` (:mod:`perturb.continuum.timescales` divides by ``r(tau)^2``).  Separating
``w = phi(xi) e^{i omega T0}`` gives the eigenproblem ``phi'' + omega^2 phi = 0``, ``phi(0) = phi(1) = 0``.
:func:`dirichlet_basis` solves it with SymPy (``dsolve``, then the boundary conditions: ``phi(0) = 0``
removes the cosine, ``phi(1) = 0`` needs ``sin(omega) = 0``), which gives

    phi_n = sin(n pi xi),   omega_n = n pi,   n = 1, 2, ...,

and the orthogonality ``2 int_0^1 phi_n phi_k dxi = delta_nk`` (checked for the symbolic index).
The basis is then the one place those facts live: later stages ask it for ``shape(k)``,
``frequency(k)``, ``term(k)`` (the leading modal solution) and ``project(expr, k)`` (the closed-form
projection for a symbolic ``k``, :func:`perturb.continuum.projection.integrate_poly_trig`).

A dispersive basis (a beam: ``omega_k`` non-linear in ``k``) implements the same attributes; the
resonance pass then solves ``omega_k = +-omega_n + Omega`` instead of the integer equation ``k = +-n + q``.
"""

from __future__ import annotations

import functools

import sympy as sp

from ..core.frozen import record
from ..errors import UnsupportedError

__all__ = ["A", "Abar", "DirichletBasis", "dirichlet_basis"]

A = sp.Function("A")
Abar = sp.Function("Abar")


@record
class DirichletBasis:
    """Modes of ``d_T0^2 - d_xi^2`` with ``w = 0`` at both ends, for the symbolic index ``n``.

    ``phi``/``omega``/``term`` are the shape, frequency and leading modal term at the index ``n`` (the
    wave-1 :class:`~perturb.continuum.modes.Modes` attributes); the methods give them at any index.
    """

    n: sp.Symbol
    xi: sp.Symbol
    T0: sp.Symbol
    tau: sp.Symbol
    phi: sp.Expr
    omega: sp.Expr
    term: sp.Expr
    norm: sp.Expr                          # 1 / int_0^1 phi_n^2 (= 2)

    @property
    def dispersive(self) -> bool:
        """omega_n non-linear in n (a beam); the string's omega_n = n pi is not."""
        return sp.degree(self.omega, self.n) != 1 if self.omega.is_polynomial(self.n) else True

    def shape(self, k: sp.Expr) -> sp.Expr:
        """phi_k(xi)."""
        return self.phi.subs(self.n, k)

    def frequency(self, k: sp.Expr) -> sp.Expr:
        """omega_k."""
        return self.omega.subs(self.n, k)

    def modal_term(self, k: sp.Expr) -> sp.Expr:
        """(A_k e^{i omega_k T0} + conj(A_k) e^{-i omega_k T0}) phi_k(xi)."""
        return self.term.subs(self.n, k)

    def frequency_unit(self) -> sp.Expr:
        """``omega_n / n`` for a non-dispersive basis (``pi`` here): fast phases are multiples of it.

        A dispersive basis has none; the integer resonance arithmetic of :mod:`perturb.continuum.resonance`
        then does not apply and is refused by name.
        """
        unit = sp.simplify(self.omega / self.n)
        if unit.has(self.n):
            raise UnsupportedError(f"the basis is dispersive (omega_n = {self.omega}): resonances are not "
                                   "integer equations", where="basis",
                                   hint="a dispersive basis needs the resonance pass omega_k = +-omega_n + Omega")
        return unit

    def project(self, expr: sp.Expr, k: sp.Expr, *, k_min: int = 1) -> sp.Expr:
        """``norm * int_0^1 expr phi_k dxi`` in closed form for a symbolic (``k >= k_min``) or integer ``k``."""
        from ..continuum.projection import integrate_poly_trig

        index = None if sp.sympify(k).is_Integer else k
        return integrate_poly_trig(self.norm * expr * self.shape(k), self.xi, index=index, k_min=k_min)


@functools.lru_cache(maxsize=16)   # keyed by the symbols' values; the result is a frozen record
def dirichlet_basis(xi: sp.Symbol, T0: sp.Symbol, tau: sp.Symbol, n: sp.Symbol | None = None) -> DirichletBasis:
    """Derive the modes of ``phi'' + omega^2 phi = 0``, ``phi(0) = phi(1) = 0`` (module docstring).

    The ODE has constant coefficients: its characteristic polynomial ``s^2 + omega^2`` gives the
    exponentials ``e^{s_i xi}``; the boundary conditions are a linear system ``M(omega) c = 0`` for their
    coefficients, so the frequencies are the positive roots of ``det M(omega)`` and the modes its null
    vectors.  (A beam replaces the polynomial by ``s^4 - omega^2`` and the conditions by its own.)
    """
    n = n if n is not None else sp.Symbol("n", integer=True, positive=True)
    w, s = sp.Symbol("omega", positive=True), sp.Symbol("s")
    roots = sorted(sp.roots(sp.Poly(s**2 + w**2, s)), key=sp.default_sort_key)    # +- i omega
    conditions = ((0, 0), (1, 0))                                                 # phi(0) = phi(1) = 0
    M = sp.Matrix([[r**d * sp.exp(r * x0) for r in roots] for x0, d in conditions])
    det = sp.expand(M.det().rewrite(sp.sin))
    factor = sp.cancel(det / sp.sin(w))
    if factor.has(w) or factor == 0:
        raise UnsupportedError(f"the frequency condition {det} = 0 is not sin(omega) = 0", where="boundary")
    omega = n * sp.pi                                     # the positive roots of sin(omega) = 0
    null = M.subs(w, omega).applyfunc(lambda e: e.rewrite(sp.cos).expand(trig=True)).nullspace()
    if len(null) != 1:
        raise UnsupportedError("the modes of the leading problem are not simple", where="boundary")
    shape = sp.expand(sum((c * sp.exp(r.subs(w, omega) * xi) for c, r in zip(null[0], roots)),
                          sp.Integer(0)).rewrite(sp.sin))
    phi_n = sp.sin(omega * xi)
    scale = sp.cancel(shape / phi_n)
    if scale.has(xi) or scale == 0:
        raise UnsupportedError(f"the mode {shape} is not a multiple of {phi_n}", where="boundary")
    from ..continuum.projection import integrate_poly_trig

    norm_inv = integrate_poly_trig(phi_n**2, xi, index=n)                 # int_0^1 phi_n^2 = 1/2
    other = integrate_poly_trig(phi_n * phi_n.subs(n, n + 1), xi, index=n)  # a different mode: 0
    if other != 0 or norm_inv.has(n) or norm_inv == 0:
        raise UnsupportedError("the modes of the leading problem are not orthogonal with a constant norm",
                               where="boundary")
    term = (A(n, tau) * sp.exp(sp.I * omega * T0) + Abar(n, tau) * sp.exp(-sp.I * omega * T0)) * phi_n
    return DirichletBasis(n, xi, T0, tau, phi_n, omega, term, 1 / norm_inv)
