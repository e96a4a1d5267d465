"""Quadratically coupled oscillators in 1:2 internal resonance (Nayfeh & Mook, sec. 6.5):

    x1'' + w1^2 x1 = -eps a1 x1 x2,  x2'' + w2^2 x2 = -eps a2 x1^2,  w2 = 2 w1 + eps sigma.

Textbook (gamma = beta2 - 2 beta1 + sigma T1):
    a1' = -(a1/(4 w1)) a1 a2 sin gamma,     a1 beta1' = (a1/(4 w1)) a1 a2 cos gamma,
    a2' =  (a2/(4 w2)) a1^2 sin gamma,      a2 beta2' = (a2/(4 w2)) a1^2 cos gamma
(alpha_j written a_j in the coefficients).
"""

import sympy as sp

from derivations.internal_resonance_12 import alpha1, alpha2, omega1, omega2, problem
from perturb.oscillators import Oscillators
from perturb.oscillators.reference import evaluator
from perturb.verify import run_sweep

EPS = (0.1, 0.05, 0.025, 0.0125)


def test_modulation_equations_are_the_textbook_ones():
    m = problem.run().modulation
    (a1, a2), (b1, b2), tau = m.a, m.beta, m.tau
    g = -2 * b1 + b2 + sp.Symbol("sigma", real=True) * tau
    want_a = (-alpha1 * a1 * a2 * sp.sin(g) / (4 * omega1), alpha2 * a1**2 * sp.sin(g) / (4 * omega2))
    want_b = (alpha1 * a2 * sp.cos(g) / (4 * omega1), alpha2 * a1**2 * sp.cos(g) / (4 * omega2 * a2))
    for got, want in zip(m.da + m.dbeta, want_a + want_b):
        assert sp.expand(got - want) == 0
    assert len(m.gammas) == 1 and sp.expand(m.gamma_defs[0] - g) == 0
    assert m.autonomous


def test_resonance_is_found_not_declared():
    """With w2 = 3 w1 + eps sigma there is no quadratic resonance: no coupling at first order."""
    t, eps, sigma = problem.time, problem.eps, sp.Symbol("sigma", real=True)
    x1, x2 = sp.Function("x1"), sp.Function("x2")
    p = Oscillators(equations=list(problem.equations), unknowns=[x1(t), x2(t)], time=t, eps=eps,
                    parameters=dict(problem.parameters), detuning={omega2: 3 * omega1 + eps * sigma})
    assert p.run().modulation.F == (0, 0)


def test_sweep_against_full_ode():
    mod = evaluator(problem)
    sweep = run_sweep(lambda e: problem.sample(mod, e), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope



def test_energy_exchange_against_full_ode():
    """gamma(0) = pi/2: a2 grows at the expense of a1 (a2' = a1^2/(4 w2) at tau = 0)."""
    mod = evaluator(problem)
    opts = {"a1_0": 2.0, "beta2_0": float(sp.pi / 2)}
    a1, a2, *_ = mod.amplitudes([0.0, 1.0], eps=0.05, **opts)
    assert a2[1] - a2[0] > 0.3 and a1[1] < a1[0]
    sweep = run_sweep(lambda e: problem.sample(mod, e, **opts), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope


def test_second_order_sweep():
    mod = evaluator(problem, 2)
    sweep = run_sweep(lambda e: problem.sample(mod, e, order=2), EPS, expected=2.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 1.8 <= sweep.slope <= 2.2, sweep.slope


def test_trap_second_mode_starting_at_zero_is_excited():
    """a2(0) = 0 (beta2' has a 1/a2 in polar form): the slow flow is integrated in Cartesian form, a2 grows
    like a1^2 alpha2 tau/(4 w2) and the approximation still converges at first order."""
    mod = evaluator(problem)
    _a1, a2, *_ = mod.amplitudes([0.0, 0.1, 1.0], eps=0.05, a2_0=0.0)
    assert a2[0] == 0 and abs(a2[1] - 0.1 / 8) < 2e-3 and a2[2] > 0.05
    sweep = run_sweep(lambda e: problem.sample(mod, e, a2_0=0.0), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope
