"""Clamped beams (issue 11): O(1) stiffness, fixed length, viscous damping, on numeric modes.

* the basis: characteristic exponents, the frequency condition det M' (stable functions) derived by the
  engine; the evaluator's roots against the textbook pure-beam limit (cos b cosh b = 1) and against the
  independent Legendre-Galerkin eigenproblem (``beam_modes``), shapes included;
* the growth rates g_k (a formula of abstract projections, evaluated by Gauss-Legendre) against an
  independent quadrature of the integrated-by-parts form;
* the refusals: small stiffness (boundary layer), a harmonic coefficient, a spectrum that is not simple,
  out-of-range inputs;
* the eps-sweep of ``generated.beam_clamped_damped`` against the stored full solve (tests/data, rebuilt by
  ``python benchmarks/beam_clamped.py fixture``), checked live against one solve.
"""

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from perturb.bases.beam import OMEGA, NumericModes, frequency_condition, leading_basis
from perturb.errors import SpecError, UnsupportedError

xi, T0 = sp.Symbol("xi", real=True), sp.Symbol("T_0", real=True)
tau = sp.Symbol("tau", real=True, nonnegative=True)
ETA = sp.Symbol("eta", positive=True)
PARAMS = {"mu": 1.0, "kappa": 1.0, "eta": 0.1}
DATA = Path(__file__).parent / "data" / "beam_clamped_damped_reference.npz"


@pytest.fixture(scope="module")
def mod():
    import generated.beam_clamped_damped as m
    return m


def test_clamped_basis_is_derived_from_the_boundary_rows():
    """s = +-i alpha, +-beta: beta^2 - alpha^2 = 1/eta, alpha^2 beta^2 = omega^2/eta; det M' = -2 e^-beta det M."""
    b = leading_basis({2: -1, 4: ETA}, ((0, 1), (0, 1)), xi, T0, tau, numeric=True)
    assert isinstance(b, NumericModes) and b.dispersive
    a, be = b.alpha, b.beta
    assert sp.simplify(b.beta_of**2 - a**2 - 1 / ETA) == 0
    assert sp.simplify(a**2 * b.beta_of**2 - b.dispersion**2 / ETA) == 0
    det = frequency_condition(((0, 1), (0, 1)))
    assert sp.simplify((b.condition + 2 * sp.exp(-be) * det).rewrite(sp.exp)) == 0
    assert not any(f.has(sp.cosh, sp.sinh) for f in b.condition.atoms(sp.Function))   # no growing exponential
    with pytest.raises(UnsupportedError, match="dispersive"):
        b.frequency_unit()
    with pytest.raises(UnsupportedError, match="no closed-form roots"):   # without numeric: refused by name
        leading_basis({2: -1, 4: ETA}, ((0, 1), (0, 1)), xi, T0, tau)


def test_the_engine_derives_the_growth_as_a_projection_functional():
    from derivations import beam_clamped_damped as d
    an = d.problem.analyse()
    rate = an.generic.coefficient("A", 0)
    assert rate.has(sp.Integral) and an.initial.has(OMEGA(an.k))
    # -kappa/2 + i mu (int phi phi' + int xi phi phi'')/(2 omega int phi^2): the damping part is exact
    assert sp.simplify(rate.subs(sp.Symbol("mu", real=True), 0)) == -sp.Symbol("kappa", real=True) / 2


def test_clamped_frequencies_in_the_pure_beam_limit(mod):
    """eta -> infinity: omega/sqrt(eta) -> b_n^2, cos b cosh b = 1 (textbook: 4.7300, 7.8532, 10.9956, 14.1372)."""
    textbook = np.array([4.730040744862704, 7.853204624095838, 10.995607838001671, 14.137165491257464])
    eta = 1e8
    om, _, _ = mod.modes(0.5, eps=0.01, mu=0.0, kappa=0.0, eta=eta, count=4)
    assert np.allclose(np.sqrt(om / np.sqrt(eta)), textbook, rtol=1e-7, atol=0)


def test_clamped_modes_against_the_independent_galerkin_eigenproblem(mod):
    from perturb.numerics.beam import beam_modes
    x_ = np.linspace(0.0, 1.0, 101)
    for eta in (1.0, 0.1, 0.01):
        om, _, sh = mod.modes(x_, eps=0.01, mu=1.0, kappa=1.0, eta=eta, count=4)
        om2, sh2 = beam_modes(eta, bc="clamped", n=48, xi=x_)
        assert np.allclose(om, om2[:4], rtol=1e-7), (eta, om, om2[:4])
        assert np.max(np.abs(sh - sh2[:4])) < 1e-6, eta
        _, _, d1 = mod.modes(np.array([0.0, 1.0]), eps=0.01, eta=eta, mu=1.0, kappa=1.0, count=4, derivative=1)
        _, _, d0 = mod.modes(np.array([0.0, 1.0]), eps=0.01, eta=eta, mu=1.0, kappa=1.0, count=4)
        assert np.max(np.abs(d0)) < 1e-12 and np.max(np.abs(d1)) < 1e-10 * (om[-1] / np.sqrt(eta))  # clamped


def test_growth_rates_against_an_independent_quadrature(mod):
    """Im g_k = mu (int phi phi' + int xi phi phi'')/(2 omega) = -mu int xi phi'^2/(2 omega) (by parts,
    phi(1) = phi'(0) = 0): trapezoid on 40001 points against the evaluator's Gauss-Legendre."""
    x_ = np.linspace(0.0, 1.0, 40001)
    for mu, kappa, eta in ((1.0, 1.0, 0.1), (2.0, 0.3, 1.0), (0.5, 0.0, 0.01)):
        om, g, d1 = mod.modes(x_, eps=0.01, mu=mu, kappa=kappa, eta=eta, count=5, derivative=1)
        independent = -mu * np.trapezoid(x_ * d1**2, x_, axis=1) / (2 * om)
        assert np.allclose(g.imag, independent, rtol=1e-7), (g.imag, independent)
        assert np.allclose(g.real, -kappa / 2, rtol=0, atol=1e-14)


def test_small_stiffness_clamped_is_still_refused_with_the_boundary_layer():
    from tests.test_continua_beam import CLAMPED, eps, eta, fixed_beam
    with pytest.raises(SpecError, match="boundary layer of width sqrt.*singular perturbation in space"):
        fixed_beam(eps * eta, CLAMPED).check_form()
    fixed_beam(eta, CLAMPED).check_form()            # O(1) stiffness: accepted (numeric modes)


def test_a_harmonic_coefficient_against_numeric_modes_is_refused_by_name():
    from perturb.bases.beam import numeric_modes
    from perturb.continuum.dispersive import dispersive_resonances
    b = numeric_modes(sp.Integer(-1), ETA, ((0, 1), (0, 1)), xi, T0, tau)
    with pytest.raises(UnsupportedError, match="against numeric modes"):
        dispersive_resonances(sp.expand(sp.cos(3 * T0) * b.term), b, T0)
    h, res, text = dispersive_resonances(sp.expand(b.term), b, T0)
    assert [(x.s, x.q) for x in h] == [(1, 0)] and res.offsets == ((0, 1),) and "simple" in text


def test_the_runtime_refuses_what_it_cannot_resolve(mod):
    from perturb.runtime.beam import NumericModes as Runtime
    m = mod._modes_model
    flat = Runtime("flat", m.params, beta=m.beta, omega=lambda al, eps, **p: 1.0 + 0 * al,
                   condition=m.condition, matrix=m.matrix, functions=m.functions, integrands=m.integrands,
                   growth=m.growth, initial=m.initial, refuse=m.refuse)
    with pytest.raises(ValueError, match="spectrum is not simple"):
        flat.table(3, 0.01, PARAMS)
    with pytest.raises(ValueError, match="count <= 256"):
        mod.modes(0.5, eps=0.01, count=300, **PARAMS)
    with pytest.raises(ValueError, match=r"xi must be finite and lie in \[0, 1\]"):
        mod.modes(1.5, eps=0.01, **PARAMS)
    with pytest.raises(ValueError, match="eta must be > 0"):
        mod.u(0.5, 1.0, eps=0.01, mu=1.0, kappa=1.0, eta=-1.0, a=[1.0], b=[0.0])
    with pytest.raises(ValueError, match="finite"):
        mod.u(0.5, 1.0, eps=0.01, mu=1.0, kappa=np.nan, eta=0.1, a=[1.0], b=[0.0])
    with pytest.raises(ValueError, match=r"x must lie in \[0, l\]"):
        mod.u(1.5, 1.0, eps=0.01, a=[1.0], b=[0.0], **PARAMS)


def test_clamped_sweep_against_the_stored_full_solve(mod):
    """eps = 0.04 ... 0.005 against the Legendre-Galerkin clamped reference (exact in time), stored by
    ``python benchmarks/beam_clamped.py fixture``; eps = 0.04 is re-solved live (the fixture is current)."""
    from derivations import beam_clamped_damped as d
    from perturb.continuum.beam_reference import clamped_reference, reference_beam
    data = np.load(DATA)
    opts = d.problem._split_opts({})
    params = dict(zip(data["names"].tolist(), data["values"].tolist(), strict=True))
    assert params == opts["params"] and data["a"].tolist() == opts["a"] and data["b"].tolist() == opts["b"], \
        "stale fixture: run python benchmarks/beam_clamped.py fixture"
    errs = []
    for e in data["eps"]:
        t_, x_ = np.linspace(0.0, 1.0 / e, 241), np.linspace(0.0, 1.0, 17)
        approx = mod.u(x_[None, :], t_[:, None], eps=e, a=opts["a"], b=opts["b"], **params)
        errs.append(float(np.max(np.abs(approx - data[f"u_{e}"]))))
        assert float(data[f"change_{e}"]) < 1e-5
    slope = np.polyfit(np.log(data["eps"]), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2, (errs, slope)
    e = float(data["eps"][0])
    t_, x_ = np.linspace(0.0, 1.0 / e, 241), np.linspace(0.0, 1.0, 17)
    live = clamped_reference(mod, reference_beam(d.problem, params, e), e, params, opts["a"], opts["b"], t_, x_)
    # current: the live solve agrees with the stored one within the reference's own convergence change
    # (4.8e-9 at K = 62; BLAS threading moves the exact-in-time solve by ~1e-9), far below the error
    assert np.max(np.abs(live.u - data[f"u_{e}"])) < float(data[f"change_{e}"]) < 1e-3 * errs[0]


def test_a_missed_root_is_refused_by_the_oscillation_count(mod):
    """Mode n has n - 1 zeros in (0, 1): a scan that lost the first root (as a pair inside one scan cell would
    be lost) numbers mode 2 as mode 1, which has one zero: refused, not a wrong mode numbering."""
    from perturb.runtime.beam import NumericModes as Runtime
    m = mod._modes_model

    class Lossy(Runtime):
        def _scan(self, K, h, eps, p, fname):
            return super()._scan(K + 1, h, eps, p, fname)[1:]

    lossy = Lossy("lossy", m.params, beta=m.beta, omega=m.omega, condition=m.condition, matrix=m.matrix,
                  functions=m.functions, integrands=m.integrands, growth=m.growth, initial=m.initial,
                  refuse=m.refuse)
    with pytest.raises(ValueError, match="mode 1 .* has 1 zeros in .0, 1., not 0: a root of the frequency"):
        lossy.table(3, 0.01, PARAMS)
    tb = m.table(40, 0.01, PARAMS)       # the real modes pass: mode n has n - 1 zeros
    assert tb["alpha"].size == 40


def _runtime(mod, cls=None):
    from perturb.runtime.beam import NumericModes as Runtime
    m = mod._modes_model
    return (cls or Runtime)("modes", m.params, beta=m.beta, omega=m.omega, condition=m.condition, matrix=m.matrix,
                            functions=m.functions, integrands=m.integrands, growth=m.growth, initial=m.initial,
                            refuse=m.refuse)


def test_a_small_stiffness_is_refused_by_the_node_budget_before_any_work(mod, monkeypatch):
    """eta = 1e-9 needs ~2/sqrt(eta) = 63000 Gauss-Legendre nodes (leggauss is O(n^3): hours): refused by name
    (eta, the boundary-layer width, the fix) before the root scan and before any rule is built."""
    from perturb.runtime import beam as B
    rt = _runtime(mod)

    def never(*args, **kw):
        raise AssertionError("built something before the node budget was checked")

    monkeypatch.setattr(rt, "_scan", never)
    monkeypatch.setattr(np.polynomial.legendre, "leggauss", never)
    for eta in (1e-9, 1e-7):
        with pytest.raises(ValueError, match=rf"more than the budget {B._MAX_NODES} .*eta = {eta:.6g}, .*"
                                             r"width 1/beta = .*larger stiffness eta"):
            rt.table(2, 0.01, {**PARAMS, "eta": eta})


def test_each_gauss_legendre_rule_is_built_once_and_values_are_unchanged(mod, monkeypatch):
    """An accepted eta (0.1): the projections build the rules nq and nq + 32 once each (three builds before), and
    the table is identical to one with a fresh rule per projection."""
    from perturb.runtime.beam import NumericModes as Runtime

    class Fresh(Runtime):
        def _integrals(self, nq, al, be, coef, eps, p, rules=None):
            return super()._integrals(nq, al, be, coef, eps, p, None)

    built = []
    leggauss = np.polynomial.legendre.leggauss
    monkeypatch.setattr(np.polynomial.legendre, "leggauss", lambda n: built.append(n) or leggauss(n))
    new = _runtime(mod).table(6, 0.01, PARAMS)
    assert len(built) == 2 and built[1] == built[0] + 32 == new["nodes"]
    old = _runtime(mod, Fresh).table(6, 0.01, PARAMS)
    assert len(built) == 5
    for key in ("alpha", "beta", "omega", "coef", "growth"):
        assert np.array_equal(new[key], old[key]), key
