"""The modal bases: derived from the leading operator and the boundary conditions, never typed in."""

import pytest
import sympy as sp

from perturb.bases.dirichlet import A, Abar, DirichletBasis, dirichlet_basis
from perturb.bases.finite import finite_basis
from perturb.continuum.projection import integrate_poly_trig
from perturb.errors import UnsupportedError

xi = sp.Symbol("xi", real=True)
T0 = sp.Symbol("T_0", real=True)
tau = sp.Symbol("tau", real=True, nonnegative=True)
k = sp.Symbol("k", integer=True, positive=True)


@pytest.fixture(scope="module")
def basis():
    return dirichlet_basis(xi, T0, tau)


def test_dirichlet_modes_are_the_textbook_sines(basis):
    """Textbook: phi'' + omega^2 phi = 0, phi(0) = phi(1) = 0 -> phi_n = sin(n pi xi), omega_n = n pi."""
    n = basis.n
    assert basis.phi == sp.sin(n * sp.pi * xi) and basis.omega == n * sp.pi and basis.norm == 2
    assert basis.shape(k) == sp.sin(k * sp.pi * xi) and basis.frequency(3) == 3 * sp.pi
    assert basis.term == (A(n, tau) * sp.exp(sp.I * n * sp.pi * T0)
                          + Abar(n, tau) * sp.exp(-sp.I * n * sp.pi * T0)) * sp.sin(n * sp.pi * xi)
    assert basis.frequency_unit() == sp.pi and not basis.dispersive


def test_each_mode_solves_its_eigenproblem(basis):
    for kk in (1, 2, 5):
        phi, w = basis.shape(kk), basis.frequency(kk)
        assert sp.simplify(phi.diff(xi, 2) + w**2 * phi) == 0
        assert phi.subs(xi, 0) == 0 and sp.simplify(phi.subs(xi, 1)) == 0


def test_projection_for_a_symbolic_index(basis):
    """norm * int_0^1 f phi_k: the Kronecker case and a neighbour, for symbolic k and concrete k."""
    assert basis.project(basis.shape(k), k) == 1
    assert basis.project(xi * basis.shape(k + 1), k) == integrate_poly_trig(
        2 * xi * sp.sin((k + 1) * sp.pi * xi) * sp.sin(k * sp.pi * xi), xi, index=k)
    exact = sp.integrate(2 * xi * sp.sin(3 * sp.pi * xi) * sp.sin(2 * sp.pi * xi), (xi, 0, 1))
    assert sp.simplify(basis.project(xi * basis.shape(3), sp.Integer(2)) - exact) == 0


def test_a_dispersive_basis_has_no_frequency_unit(basis):
    beam = DirichletBasis(basis.n, xi, T0, tau, basis.phi, (basis.n * sp.pi) ** 2, basis.term, basis.norm)
    assert beam.dispersive
    with pytest.raises(UnsupportedError, match="dispersive"):
        beam.frequency_unit()


def test_a_set_of_oscillators_is_the_trivial_finite_basis():
    w1, w2 = sp.symbols("omega_1 omega_2", positive=True)
    fb = finite_basis((w1, w2))
    assert fb.size == 2 and fb.frequency(0) == w1 and fb.frequency(1) == w2
    assert fb.project((3, 4), 1) == 4
    assert not fb.dispersive
