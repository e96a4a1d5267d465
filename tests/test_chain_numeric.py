"""Numerics of the exact infinite chain: FFT evaluation, conservation, the alpha-dichotomy, why Galerkin
truncation fails, and the generated evaluator (macro "chain").

Chain (the string's, see tests/test_chain.py) with beta = 2/pi, mu = 0, so that c = 1 and alpha = delta:
lambda^2 = 1 - alpha^2/4 — |alpha| < 2 hyperbolic (mean mode number grows like e^{2 lambda tau}), |alpha| > 2
elliptic (the solution is periodic with period 2 pi/|lambda|).
"""

from __future__ import annotations

import types
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp

from perturb.continuum.chain import chain_block, solve_chain
from perturb.continuum.chain_numeric import (
    ChainEvaluator,
    kernel_mp,
    truncated_amplitudes,
    truncation_study,
)

k = sp.Symbol("k", integer=True, positive=True)
tau = sp.Symbol("tau", real=True)
beta, mu, delta = sp.symbols("beta mu delta", real=True)
c = sp.pi * beta / 2
A0 = np.array([1.0, 0.5j, -0.25])


def values(alpha: float) -> dict:
    return {"beta": 2 / np.pi, "mu": 0.0, "delta": alpha}


def string_chain():
    """The string's chain (alpha = (4 delta + pi mu)/(2 pi |beta|))."""
    return solve_chain(c * (k + 1) * sp.exp(-sp.I * delta * tau), -c * (k - 1) * sp.exp(sp.I * delta * tau),
                       -sp.I * sp.pi * mu * k / 4, k, tau)


@pytest.fixture(scope="module")
def sol():
    return string_chain()


# the cached 3000-mode Galerkin reference (benchmarks/chain_fixtures.py writes it)
SINGULARITY = {"values": {"beta": 1.0, "mu": 1.0, "delta": 0.0},              # alpha = 1/2
               "a": 0.5 / np.arange(1, 33) ** 2 + 0j, "tau": np.array([0.3, 0.86, 1.0]), "N": 3000, "K": 64}
REFERENCE = Path(__file__).resolve().parent / "data" / "chain_singularity_reference.npz"


@pytest.mark.parametrize("alpha", [1.0, 3.0])
def test_exact_agrees_with_large_truncation_at_short_times(sol, alpha):
    taus = np.linspace(0, 1.5, 7)
    exact = ChainEvaluator(sol, values(alpha)).amplitudes(taus, A0, 60)
    trunc = truncated_amplitudes(sol, values(alpha), A0, 400, taus)[:60]
    assert np.max(np.abs(exact - trunc)) < 1e-11
    assert np.max(np.abs(exact[:, 1:])) > 0.1  # nontrivial evolution


def test_fft_size_accounts_for_the_order_of_the_singularity(sol, generated):
    # Data in 32 modes make F = (Cz+D)^-2 F0(Phi(z)) singular of order 33 at z = -D/C: its coefficients
    # grow like n^32 before they decay, and an FFT sized by the geometric rate alone aliased them back
    # (A_1 wrong by 3e-4 at tau = 0.86 before the fix).  Reference: Galerkin truncation to 3000 modes,
    # which holds the solution there (it occupies about 500 modes), cached in tests/data (two minutes to
    # compute: python benchmarks/chain_fixtures.py).
    case = SINGULARITY
    ref = np.load(REFERENCE)
    assert np.array_equal(ref["tau"], case["tau"]) and np.array_equal(ref["a"], case["a"])
    assert int(ref["N"]) == case["N"]
    assert np.array_equal(ref["values"], [case["values"][n] for n in sorted(case["values"])])
    trunc = ref["amplitudes"]
    assert trunc.shape == (case["K"], case["tau"].size)
    for got in (ChainEvaluator(sol, case["values"]).amplitudes(case["tau"], case["a"], case["K"]),
                generated.amplitudes(case["tau"], case["a"], case["K"], eps=0.01, **case["values"])):
        assert np.max(np.abs(got - trunc)) < 1e-11
    assert np.max(np.abs(trunc[40:, 1])) > 1e-4                     # energy well beyond the data


def test_cached_reference_is_the_truncation_it_claims(sol):
    # the cached file against a cheap recomputation: at tau = 0.3 a 400-mode truncation already holds the
    # solution to round-off, so it must agree with the cached 3000-mode one there
    case = SINGULARITY
    trunc = truncated_amplitudes(sol, case["values"], case["a"], 400, case["tau"][:1])[: case["K"]]
    assert np.max(np.abs(trunc[:, 0] - np.load(REFERENCE)["amplitudes"][:, 0])) < 1e-12


def test_fft_matches_closed_form_kernel(sol):
    vals = {"beta": 0.6, "mu": 0.3, "delta": 0.4}
    vsym = {beta: sp.Rational(3, 5), mu: sp.Rational(3, 10), delta: sp.Rational(2, 5)}
    ev = ChainEvaluator(sol, vals)
    for kk, j, t in [(1, 1, 0.5), (4, 2, 1.5), (7, 3, 2.5), (2, 5, 3.0)]:
        e = np.zeros(j, dtype=complex)
        e[j - 1] = 1.0
        fft = ev.amplitudes(np.array([t]), e, kk)[kk - 1, 0]
        assert abs(fft - complex(kernel_mp(sol, vsym, kk, j, t))) < 1e-13


@pytest.mark.parametrize("alpha", [1.0, 2.0, 3.0])
def test_exact_solution_conserves_weighted_energy(sol, alpha):
    ev = ChainEvaluator(sol, values(alpha))
    mom = ev.moments(np.linspace(0, 4, 9), A0)
    e0 = float(np.sum(np.arange(1, 4) * np.abs(A0) ** 2))  # sum_k k |A_k|^2
    assert np.max(np.abs(mom["conserved"] - e0)) < 1e-10 * e0


def test_dichotomy_spreading_inside(sol):
    taus = np.linspace(2, 4, 5)
    mean = ChainEvaluator(sol, values(1.0)).moments(taus, A0)["mean_mode"]
    slope = np.polyfit(taus, np.log(mean), 1)[0]
    lam = np.sqrt(1 - 1.0 / 4)
    assert abs(slope / (2 * lam) - 1) < 0.05       # <k> ~ e^{2 lambda tau}: unbounded
    assert mean[-1] > 100
    mean2 = ChainEvaluator(sol, values(2.0)).moments(np.array([2.0, 4.0, 6.0]), A0)["mean_mode"]
    assert mean2[2] > 2 * mean2[1] > 4 * mean2[0] / 1.5  # parabolic: algebraic (~tau^2) growth


def test_dichotomy_bounded_and_periodic_outside(sol):
    ev = ChainEvaluator(sol, values(3.0))
    mom = ev.moments(np.linspace(0, 12, 49), A0)
    assert np.max(mom["mean_mode"]) < 4 and np.max(mom["modes"]) < 80
    period = 2 * np.pi / np.sqrt(9 / 4 - 1)
    back = ev.amplitudes(np.array([period]), A0, 10)[:, 0]
    assert np.max(np.abs(np.abs(back[:3]) - np.abs(A0))) < 1e-12 and np.max(np.abs(back[3:])) < 1e-12


@pytest.mark.parametrize("alpha", [1.0, 2.0])
def test_truncation_fails_inside(sol, alpha):
    taus = np.linspace(0, 6, 25)
    st = truncation_study(sol, values(alpha), [1.0], taus, truncations=(2, 5, 20), K=40)
    for N, d in st["truncated"].items():
        assert np.max(np.abs(d["conserved"] - 1)) < 1e-12       # truncation conserves on its space ...
        assert np.max(d["deviation"]) > 0.3, N                  # ... but is O(1) wrong
        assert np.max(d["tail"]) > 0.3, N                       # the exact energy has left modes <= N
    assert np.max(np.abs(st["conserved"] - 1)) < 1e-10


def test_truncation_converges_outside(sol):
    taus = np.linspace(0, 6, 25)
    st = truncation_study(sol, values(3.0), [1.0], taus, truncations=(20, 100), K=40)
    assert np.max(st["truncated"][20]["deviation"]) < 1e-3
    assert np.max(st["truncated"][100]["deviation"]) < 1e-12


def test_generic_chains_numerics():
    sigma = sp.Symbol("sigma", real=True)
    shifted = solve_chain(2 * k + 1, -2 * (k - 1), sp.I * sigma * k, k, tau)       # s = 1/2, nu = 3/2
    R = sp.Rational
    lossy = solve_chain(k, -R(4, 5) * k + R(3, 10), (R(2, 5) * sp.I - R(1, 10)) * k - R(1, 10), k, tau)
    cases = [(shifted, {"sigma": 0.7}, 0.4), (lossy, {}, 1.0)]                      # lossy: non-conservative
    for s, vals, tmax in cases:
        taus = np.linspace(0, tmax, 5)
        ev = ChainEvaluator(s, vals)
        exact = ev.amplitudes(taus, A0, 30)
        trunc = truncated_amplitudes(s, vals, A0, 400, taus)[:30]
        assert np.max(np.abs(exact - trunc)) < 1e-10 * max(1.0, np.max(np.abs(trunc)))
        assert np.max(np.abs(exact[3:])) > 1e-3


@pytest.fixture(scope="module")
def generated(sol):
    from perturb.codegen.python import render_module
    from perturb.ir import ModuleIR, Param

    eps = sp.Symbol("epsilon", positive=True)
    ir = ModuleIR(name="chain_test", title="Chain test", kind="continuum", eps=eps,
                  params=(Param("beta", beta, "length amplitude"), Param("mu", mu, "string mass"),
                          Param("delta", delta, "detuning")),
                  blocks=(chain_block(sol, "amplitudes", "Exact slow mode amplitudes."),),
                  derivation=sol.derivation, validity_time=1 / eps, order=1)
    src = render_module(ir, source="derivations/chain_test.py", sha256="0" * 64)
    assert "sympy" not in src and "scipy" not in src
    import generated  # the generated package: its _runtime holds the evaluators' shared code

    mod = types.ModuleType("generated.chain_test")
    mod.__package__ = generated.__name__
    exec(compile(src, "chain_test", "exec"), mod.__dict__)  # noqa: S102 (the generated module)
    return mod


@pytest.mark.parametrize("alpha", [1.0, 3.0])
def test_generated_evaluator(sol, generated, alpha):
    vals = {"beta": 0.7, "mu": 0.2, "delta": alpha * 0.7 * np.pi / 2 - np.pi * 0.2 / 4}
    taus = np.array([[0.0, 0.5], [1.5, 3.0]])
    got = generated.amplitudes(taus, A0, eps=0.01, **vals)
    ref = ChainEvaluator(sol, vals).amplitudes(taus, A0, got.shape[0])
    assert got.shape[1:] == (2, 2) and np.max(np.abs(got - ref)) < 1e-12
    w = np.arange(1, got.shape[0] + 1)[:, None, None]
    total = np.sum(w * np.abs(got) ** 2, axis=0)            # modes=None: every mode that holds energy
    assert np.max(np.abs(total - np.sum(np.arange(1, 4) * np.abs(A0) ** 2))) < 1e-11
    vsym = {beta: sp.Rational(7, 10), mu: sp.Rational(1, 5), delta: sp.nsimplify(vals["delta"])}
    with mpmath.workdps(30):
        kmp = complex(kernel_mp(sol, vsym, 3, 1, 1.5))
    one = generated.amplitudes(np.array([1.5]), [1.0], 3, eps=0.01, **vals)
    assert one.shape == (3, 1) and abs(one[2, 0] - kmp) < 1e-9   # delta rationalised in vsym


def test_generated_evaluator_rejects_bad_input(generated):
    with pytest.raises(TypeError, match="unknown parameter"):
        generated.amplitudes(1.0, A0, eps=0.01, beta=0.1, mu=0.0, delta=0.0, gamma=1)
    with pytest.raises(ValueError, match="1-D numeric"):
        generated.amplitudes(1.0, [[1.0]], eps=0.01, beta=0.1, mu=0.0, delta=0.0)
    with pytest.raises(ValueError, match="tau must be finite"):
        generated.amplitudes(-1.0, A0, eps=0.01, beta=0.1, mu=0.0, delta=0.0)
    with pytest.raises(ValueError, match="modes must be"):
        generated.amplitudes(1.0, A0, 0, eps=0.01, beta=0.1, mu=0.0, delta=0.0)


def test_parabolic_kernel_and_mode_weight(sol):
    # |alpha| = 2 exactly: e^{tau N} = I + tau N; the closed form is evaluated without 0/0
    vsym = {beta: 2 / sp.pi, mu: sp.Integer(0), delta: sp.Integer(2)}
    ev = ChainEvaluator(sol, values(2.0))
    for kk, j, t in [(1, 1, 1.0), (5, 2, 2.0)]:
        e = np.zeros(j, dtype=complex)
        e[j - 1] = 1.0
        fft = ev.amplitudes(np.array([t]), e, kk)[kk - 1, 0]
        assert abs(fft - complex(kernel_mp(sol, vsym, kk, j, t))) < 1e-13
    st = truncation_study(sol, values(2.0), [1.0], np.array([0.0, 1.0]), truncations=(5,), K=10,
                          mode_weight=lambda kk: kk**2)
    amp = ev.amplitudes(np.array([1.0]), [1.0], 10)[:, 0]
    assert np.allclose(st["exact"][:, 1], np.arange(1, 11) ** 2 * np.abs(amp) ** 2, rtol=1e-12, atol=1e-15)
