"""Super- and subharmonic resonances of the hard-forced Duffing oscillator, found from the frequency content
(Nayfeh & Mook, Nonlinear Oscillations, secs. 4.1.2-4.1.3):

    x'' + x + eps(2 mu x' + alpha x^3) = K cos(Omega t),  Lambda = K / (2 (1 - Omega^2)).

Subharmonic, Omega = 3 + eps sigma:  2i(A' + mu A) + 6 alpha Lambda^2 A + 3 alpha A^2 Abar
                                      + 3 alpha Lambda Abar^2 e^{i sigma T1} = 0,   gamma = sigma T1 - 3 beta.
Superharmonic, 3 Omega = 1 + eps sigma (Omega = 1/3 + eps sigma/3 here written Omega = 1/3 + eps s):
                                      ... + alpha Lambda^3 e^{i 3 s T1} = 0,          gamma = 3 s T1 - beta.

The particular amplitude Lambda is taken at Omega_0 (its dependence on eps sigma is carried to the next
order), so the modulation equations are polynomial in sigma and the steady states give sigma(a): at order 2
the branches are the eps-series sigma = s_0(a) + eps s_1(a) of the frequency-response relation.
"""

import functools

import numpy as np
import pytest
import sympy as sp

from perturb.oscillators import Oscillators
from perturb.oscillators.reference import load
from perturb.verify import run_sweep

t, eps = sp.symbols("t epsilon", positive=True)
mu, alpha, K, sigma = sp.symbols("mu alpha K sigma", real=True)
Om = sp.Symbol("Omega", positive=True)
x = sp.Function("x")


@functools.cache
def hard_duffing(omega0):
    """One spec per resonance (it memoises its derivations, so the tests share them)."""
    return Oscillators(
        equations=[x(t).diff(t, 2) + x(t) + eps * (2 * mu * x(t).diff(t) + alpha * x(t) ** 3) - K * sp.cos(Om * t)],
        unknowns=[x(t)], time=t, eps=eps, name="hard_duffing",
        parameters={mu: ("damping", 0.1), alpha: ("cubic stiffness", 1.0), K: ("forcing", 0.5),
                    sigma: ("detuning", 0.5)}, detuning={Om: omega0 + eps * sigma})


@pytest.mark.parametrize("omega0", [3, sp.Rational(1, 3)])
def test_resonant_terms_are_the_textbook_ones(omega0):
    res = hard_duffing(omega0).run()
    m = res.modulation
    A, Ab, tau = m.A[0], m.Ab[0], m.tau
    Lam = K / (2 * (1 - omega0**2))
    base = -mu * A + sp.I / 2 * (6 * alpha * Lam**2 * A + 3 * alpha * A**2 * Ab)
    extra = (sp.I / 2 * 3 * alpha * Lam * Ab**2 * sp.exp(sp.I * sigma * tau) if omega0 == 3
             else sp.I / 2 * alpha * Lam**3 * sp.exp(3 * sp.I * sigma * tau))
    assert sp.simplify(m.F[0] - base - extra) == 0
    gamma = sigma * tau - 3 * m.beta[0] if omega0 == 3 else 3 * sigma * tau - m.beta[0]
    assert m.autonomous and sp.expand(m.gamma_defs[0] - gamma) == 0


def test_subharmonic_sweep_against_full_ode():
    p = hard_duffing(3)
    mod = load(p)
    sweep = run_sweep(lambda e: p.sample(mod, e), (0.1, 0.05, 0.025, 0.0125), expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope


@pytest.mark.parametrize("omega0", [3, sp.Rational(1, 3)])
def test_hard_forcing_order_two_gives_sigma_of_a(omega0):
    """Order 2 finishes; the branches and the backbone are functions of a alone (no sigma), and they solve
    the order-2 frequency-response relation R(sigma, a, eps) = 0 to O(eps^2): the residual in sigma,
    R/R_sigma, falls by 100 when eps falls by 10."""
    p = hard_duffing(omega0)
    st = p.run(2).steady
    a = p.run(2).modulation.a[0]
    assert len(st.branches) == 2 and len(st.backbone) == 1
    assert not any(b.has(sigma) for b in st.branches + st.backbone)
    vals = {K: 0.5, alpha: 1.0, mu: 0.01, a: 0.8}
    R = st.response.xreplace(vals)
    for b in st.branches:
        res = []
        for e in (1e-2, 1e-3):
            s_e = float(b.xreplace(vals).subs(eps, e))
            Re = R.subs(eps, e)
            res.append(abs(float(Re.subs(sigma, s_e) / sp.diff(Re, sigma).subs(sigma, s_e))))
        assert 50 < res[0] / res[1] < 200, res
    order1 = hard_duffing(omega0).run(1).steady
    for b1, b2 in zip(order1.branches, st.branches):   # the eps^0 term is the order-1 branch
        assert abs(float((b1 - b2.subs(eps, 0)).xreplace(vals))) < 1e-12


def test_hard_forcing_order_two_sweep_against_full_ode():
    """Subharmonic resonance at order 2 (slow flow integrated in the evaluator): slope 2."""
    p = hard_duffing(3)
    mod = load(p, 2)
    sweep = run_sweep(lambda e: p.sample(mod, e, order=2), (0.1, 0.05, 0.025), expected=2.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 1.8 <= sweep.slope <= 2.2, sweep.slope
    assert np.isfinite(mod.detuning_branches(0.8, eps=0.05, mu=0.01, alpha=1.0, K=0.5)).all()   # 3Ka > 64mu
    assert np.isnan(mod.detuning_branches(0.8, eps=0.05, mu=0.1, alpha=1.0, K=0.5)).all()      # none there
