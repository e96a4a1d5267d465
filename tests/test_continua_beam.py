"""Beams (issue 11): the elevator cable with bending stiffness EI u_xxxx, pinned ends stated in the spec.

* the pinned beam basis is derived from the leading operator and the boundary rows (omega_k =
  k pi sqrt(1 + eta k^2 pi^2) from the determinant and the dispersion relation, not typed in);
* small stiffness (EI/(m g L^2) = eps*eta) is an O(eps) perturbation of the string: a frequency
  correction from the projection; O(1) stiffness on a fixed domain: the dispersive basis, resonances
  found over finite sets;
* clamped ends at small stiffness, and the O(1) stiffness on a drifting length, are refused by name with
  the reason (clamped ends at O(1) stiffness: numeric modes, tests/test_beam_clamped.py);
* the derived approximations against the full beam PDE (sine-Galerkin reference): slopes near 1.
"""

import numpy as np
import pytest
import sympy as sp

from perturb.bases.beam import frequency_condition, leading_basis
from perturb.continuum.spec import Parameter, StringProblem
from perturb.errors import SpecError, UnsupportedError

x, t = sp.symbols("x t", real=True)
m, rho, g, l0, EI = sp.symbols("m rho g l_0 EI", positive=True)
eps = sp.Symbol("epsilon", positive=True)
mu, eta = sp.symbols("mu eta", real=True)
u = sp.Function("u")(x, t)
xi, T0 = sp.Symbol("xi", real=True), sp.Symbol("T_0", real=True)
tau = sp.Symbol("tau", real=True, nonnegative=True)
PINNED, CLAMPED = (u, u.diff(x, 2)), (u, u.diff(x))


def fixed_beam(stiffness, ends, name="beam"):
    P = (m + rho * (l0 - x)) * g
    T = l0 * sp.sqrt(rho / ((m + rho * l0) * g))
    return StringProblem(name=name, title="beam",
                         equation=rho * u.diff(t, 2) + EI * u.diff(x, 4) - (P * u.diff(x)).diff(x),
                         unknown=u, x=x, t=t, length=l0, boundary={0: ends, l0: ends},
                         units={"length": l0, "time": T},
                         ordering={rho * l0 / (m + rho * l0): eps * mu,
                                   EI / ((m + rho * l0) * g * l0**2): stiffness},
                         eps=eps, parameters=(Parameter(mu, "mass ratio"), Parameter(eta, "stiffness")))


def test_pinned_basis_is_derived_from_the_boundary_rows():
    """Textbook (simply supported beam with tension): phi_n = sin(n pi xi), omega_n^2 = n^2 pi^2 + eta n^4 pi^4."""
    e = sp.Symbol("eta", positive=True)
    b = leading_basis({2: -1, 4: e}, ((0, 2), (0, 2)), xi, T0, tau)
    n = b.n
    assert b.phi == sp.sin(n * sp.pi * xi) and b.norm == 2 and b.dispersive
    assert sp.simplify(b.omega**2 - (n**2 * sp.pi**2 + e * n**4 * sp.pi**4)) == 0
    a, beta = sp.symbols("alpha beta", positive=True)
    assert sp.simplify(b.condition + (a**2 + beta**2) ** 2 * sp.sin(a) * sp.sinh(beta)) == 0
    with pytest.raises(UnsupportedError, match="dispersive"):
        b.frequency_unit()
    # the string (no stiffness at leading order) keeps the Dirichlet basis; pinned rows hold on its modes
    s = leading_basis({2: -1}, ((0, 2), (0, 2)), xi, T0, tau)
    assert s.omega == s.n * sp.pi and not s.dispersive


def test_clamped_ends_are_refused_with_their_frequency_condition():
    """Clamped: det M = 2 alpha beta (1 - cos alpha cosh beta) + (beta^2 - alpha^2) sin alpha sinh beta."""
    a, beta = sp.symbols("alpha beta", positive=True)
    det = frequency_condition(((0, 1), (0, 1)))
    textbook = 2 * a * beta * (1 - sp.cos(a) * sp.cosh(beta)) + (beta**2 - a**2) * sp.sin(a) * sp.sinh(beta)
    assert sp.expand(det - textbook) == 0
    with pytest.raises(UnsupportedError, match="no closed-form roots"):
        leading_basis({2: -1, 4: sp.Symbol("eta", positive=True)}, ((0, 1), (0, 1)), xi, T0, tau)
    with pytest.raises(UnsupportedError, match="boundary layer"):
        leading_basis({2: -1}, ((0, 1), (0, 1)), xi, T0, tau)


def test_clamped_spec_is_refused_in_check_form_at_small_stiffness():
    """Small stiffness: a boundary layer (refused by name); O(1) stiffness: numeric modes
    (tests/test_beam_clamped.py), accepted."""
    with pytest.raises(SpecError, match="clamped beam ends are not supported.*boundary layer of width sqrt"):
        fixed_beam(eps * eta, CLAMPED).check_form()
    fixed_beam(eta, CLAMPED).check_form()


def test_boundary_rows_must_fit_the_equation():
    with pytest.raises(SpecError, match="do not fit an equation of order 4"):
        fixed_beam(eta, 0).check_form()                     # u = 0 only: a beam needs two rows per end
    with pytest.raises(SpecError, match="unsupported boundary condition"):
        fixed_beam(eta, (u, u.diff(t))).check_form()
    assert fixed_beam(eta, PINNED).boundary_rows() == ((0, 2), (0, 2))
    fixed_beam(eta, PINNED).check_form()                    # accepted
    with pytest.raises(UnsupportedError, match="order 2 requested for a beam"):
        fixed_beam(eta, PINNED).resolve_order(2)            # w1 is derived for the string's operator only


def test_dispersive_resonances_are_found_over_finite_sets():
    """s omega_n + nu = omega_k: nu = 0 gives n = k only; nu = omega_2 - omega_1 and nu = 2 omega_1 give
    finite sets, found (and then refused by name: their coupled amplitude system is not solved)."""
    from perturb.continuum.dispersive import dispersive_resonances
    e = sp.Symbol("eta", positive=True)
    b = leading_basis({2: -1, 4: e}, ((0, 2), (0, 2)), xi, T0, tau)

    def forcing(nu):   # a coefficient harmonic cos(nu T0) times the mode n: (A_n e^{i omega_n T0} + c.c.)
        return sp.expand(sp.cos(nu * T0) * b.term)

    h, res, text = dispersive_resonances(forcing(0), b, T0)
    assert [(x.s, x.q) for x in h] == [(1, 0)] and res.offsets == ((0, 1),) and "by itself" in text
    w1, w2 = b.frequency(1), b.frequency(2)
    for nu, found in ((w2 - w1, r"omega_2 = omega_1 \+ .*omega_1 = omega_2 \+"),
                      (2 * w1, "omega_1 = -omega_1")):
        with pytest.raises(UnsupportedError, match=found):
            dispersive_resonances(forcing(nu), b, T0)
    # no resonance identically in eta, but omega_2 - omega_1 = nu etc. at isolated eta: refused by name
    with pytest.raises(UnsupportedError, match="isolated values of them"):
        dispersive_resonances(forcing(sp.Rational(7, 2)), b, T0)
    bn = leading_basis({2: -1, 4: sp.Rational(1, 10)}, ((0, 2), (0, 2)), xi, T0, tau)   # eta given
    h, _, _ = dispersive_resonances(sp.expand(sp.cos(sp.Rational(1, 3) * T0) * bn.term), bn, T0)
    assert h == ()                                   # off every resonance: not secular


def test_small_stiffness_frequency_correction_is_derived():
    """EI/(m g L^2) = eps*eta on the lengthening cable: the O(eps) projection adds i eta k^3 pi^3/(2 l^3),
    the first term of (k pi/l) sqrt(1 + eps eta k^2 pi^2/l^2) - k pi/l, to the string's i pi k mu/4."""
    from derivations import beam_pinned_linear as d
    an = d.problem.analyse()
    k, tau_ = an.k, an.orders.scales.tau
    coeff = an.generic.coefficient("A", 0)
    ell = d.l0 + d.v * tau_
    assert sp.simplify(coeff - (sp.I * sp.pi * k * d.mu / 4 + sp.I * d.eta * k**3 * sp.pi**3 / (2 * ell**3))) == 0
    assert an.modes.omega == an.modes.n * sp.pi              # the string's basis: stiffness is O(eps)


def test_order_one_stiffness_on_a_fixed_domain_is_derived():
    """Textbook (Rayleigh quotient): the tension 1 - eps mu xi shifts omega_k by -eps mu k^2 pi^2/(4 omega_k);
    the damping eps kappa u_t gives -kappa/2; omega_k = k pi sqrt(1 + eta k^2 pi^2) from the basis."""
    from derivations import beam_pinned_damped as d
    an = d.problem.analyse()
    k = an.k
    om = k * sp.pi * sp.sqrt(1 + d.eta * k**2 * sp.pi**2)
    assert sp.simplify(an.modes.frequency(k) - om) == 0 and an.modes.dispersive
    assert sp.simplify(an.generic.coefficient("A", 0) - (-sp.I * d.mu * k**2 * sp.pi**2 / (4 * om) - d.kappa / 2)) == 0
    assert an.generic.terms and all(key == ("A", 0) for key, _ in an.generic.terms)


def test_order_one_stiffness_on_a_drifting_length_is_refused():
    from derivations import beam_pinned_linear as d
    spec = d.problem.with_ordering(ordering={**d.problem.ordering, d.EI / (d.m * d.g * d.L**2): d.eta})
    with pytest.raises(UnsupportedError, match="k-dependent rates"):
        spec.analyse()


def test_fixed_beam_sweep_against_the_full_pde():
    """generated.beam_pinned_damped against the full damped beam (sine-Galerkin, exact in time): slope ~1."""
    import generated.beam_pinned_damped as mod
    from derivations import beam_pinned_damped as d
    eps_ = (0.04, 0.02, 0.01)
    samples = [d.problem.sample(mod, e) for e in eps_]
    errs = [s.error for s in samples]
    slope = np.polyfit(np.log(eps_), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2, (errs, slope)
    assert all(s.ref_change < 1e-5 for s in samples)


def test_lengthening_beam_against_the_cached_full_pde():
    """generated.beam_pinned_linear against the full lengthening beam at eps = 0.04, 0.02: the references
    (sine-Galerkin + DOP853, a minute each) are cached in tests/data by ``python benchmarks/beam_sweeps.py
    fixture``; the full sweep to eps = 0.005 is ``python benchmarks/beam_sweeps.py linear``."""
    from pathlib import Path

    import generated.beam_pinned_linear as mod
    from derivations import beam_pinned_linear as d
    data = np.load(Path(__file__).parent / "data" / "beam_pinned_linear_reference.npz")
    opts = d.problem._split_opts({})
    params = dict(zip(data["names"].tolist(), data["values"].tolist(), strict=True))
    assert params == opts["params"] and data["a"].tolist() == opts["a"] and data["b"].tolist() == opts["b"], \
        "stale fixture: run python benchmarks/beam_sweeps.py fixture"
    errs = []
    for e in data["eps"]:
        t, xi = np.linspace(0.0, 1.0 / e, 241), np.linspace(0.0, 1.0, 17)
        x_ = xi[None, :] * (params["l0"] + e * params["v"] * t)[:, None]
        approx = mod.u(x_, t[:, None], eps=e, a=opts["a"], b=opts["b"], **params)
        errs.append(float(np.max(np.abs(approx - data[f"u_{e}"]))))
        assert float(data[f"change_{e}"]) < 1e-4
    slope = np.polyfit(np.log(data["eps"]), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2, (errs, slope)
    # without the O(eps) stiffness correction the phase error over t = 1/eps would be O(1)
    assert max(errs) < 0.2


def test_harmonic_tension_at_twice_omega_1_is_found_and_refused_by_name():
    """O(1) stiffness, tension (1 + eps gamma sin Omega t) at Omega = 2 omega_1 + eps delta (omega_1 typed as
    the resonance the user studies): the engine finds the finite set omega_1 = -omega_1 + Omega
    (parametric resonance of mode 1) itself and refuses its coupled amplitude system by name."""
    w, gd = sp.symbols("omega gamma_d", positive=True)
    gamma, delta = sp.symbols("gamma delta", real=True)
    e = sp.Symbol("eta", positive=True)
    P = (m + rho * (l0 - x)) * g * (1 + gd * sp.sin(w * t))
    T = l0 * sp.sqrt(rho / ((m + rho * l0) * g))
    spec = StringProblem(name="beam_h", title="beam, harmonic tension",
                         equation=rho * u.diff(t, 2) - (P * u.diff(x)).diff(x) + EI * u.diff(x, 4),
                         unknown=u, x=x, t=t, length=l0, boundary={0: PINNED, l0: PINNED},
                         units={"length": l0, "time": T},
                         ordering={rho * l0 / (m + rho * l0): eps * mu, EI / ((m + rho * l0) * g * l0**2): e,
                                   gd: eps * gamma, w * T: 2 * sp.pi * sp.sqrt(1 + sp.pi**2 * e) + eps * delta},
                         eps=eps, parameters=(Parameter(mu, "mass ratio"), Parameter(e, "stiffness"),
                                              Parameter(gamma, "tension amplitude"), Parameter(delta, "detuning")))
    with pytest.raises(UnsupportedError, match=r"finite solutions omega_1 = -omega_1 \+ \(2\*pi\*sqrt"):
        spec.analyse()
