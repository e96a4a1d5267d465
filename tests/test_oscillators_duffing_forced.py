"""Forced damped Duffing oscillator at primary resonance (Nayfeh & Mook, Nonlinear Oscillations, sec. 4.1):

    x'' + x = eps(-2 mu x' - alpha x^3 + k cos Omega t),  Omega = 1 + eps sigma.

Textbook: a' = -mu a + (k/2) sin gamma,  a gamma' = sigma a - (3 alpha/8) a^3 + (k/2) cos gamma,
gamma = sigma T1 - beta; frequency response mu^2 + (sigma - 3 alpha a^2/8)^2 = k^2/(4 a^2);
backbone Omega = 1 + 3 eps alpha a^2/8; Jacobian trace -2 mu, det mu^2 + (sigma - 3 alpha a^2/8)(sigma - 9 alpha a^2/8)
(stable: det > 0).
"""

import numpy as np
import sympy as sp
from scipy.optimize import brentq

from derivations.duffing_forced import alpha, k, mu, problem, sigma
from perturb.oscillators.reference import evaluator
from perturb.verify import run_sweep

EPS = (0.1, 0.05, 0.025, 0.0125)


def test_autonomous_modulation_equations_are_the_textbook_ones():
    res = problem.run()
    m = res.modulation
    a, g = m.a[0], m.gammas[0]
    tau = m.tau
    assert sp.expand(m.gamma_defs[0] - (sigma * tau - m.beta[0])) == 0
    assert sp.expand(m.auto_rhs[0] - (-mu * a + k / 2 * sp.sin(g))) == 0
    assert sp.expand(a * m.auto_rhs[1] - (sigma * a - 3 * alpha * a**3 / 8 + k / 2 * sp.cos(g))) == 0


def test_frequency_response_and_stability():
    res = problem.run()
    st, a = res.steady, res.modulation.a[0]
    textbook = mu**2 + (sigma - 3 * alpha * a**2 / 8) ** 2 - k**2 / (4 * a**2)
    ratio = sp.cancel(st.response / textbook)               # the same relation up to a factor in a only
    assert ratio.free_symbols <= {a} and ratio.subs(a, 0.7) > 0
    assert sp.expand(st.backbone[0] - (1 + problem.eps * 3 * alpha * a**2 / 8)) == 0   # backbone sigma = 3 alpha a^2/8
    assert sp.expand(st.trace + 2 * mu) == 0
    assert sp.expand(st.det - (mu**2 + (sigma - 3 * alpha * a**2 / 8) * (sigma - 9 * alpha * a**2 / 8))) == 0


def test_generated_steady_states_and_their_stability():
    """Three steady states at one detuning: the middle one is a saddle (unstable)."""
    mod = evaluator(problem)
    p = {"mu": 0.1, "alpha": 1.0, "k": 0.5}
    a = np.linspace(0.05, 3.0, 60001)
    res = mod.frequency_response(a, eps=0.05, sigma=1.2, **p)
    brackets = np.nonzero(np.sign(res[:-1]) != np.sign(res[1:]))[0]
    assert len(brackets) == 3
    roots = np.array([brentq(lambda r: float(mod.frequency_response(r, eps=0.05, sigma=1.2, **p)), a[i], a[i + 1],
                             xtol=1e-14) for i in brackets])
    dets = [mod.stability(r, eps=0.05, sigma=1.2, **p)[1] for r in roots]
    assert dets[0] > 0 and dets[1] < 0 and dets[2] > 0
    for r, d in zip(roots, dets):   # the generic Jacobian block agrees, at gamma from the steady state
        g = np.arctan2(2 * p["mu"] * r / p["k"], -2 * r / p["k"] * (1.2 - 3 * p["alpha"] * r**2 / 8))
        assert np.max(np.abs(mod.modulation_autonomous(r, g, eps=0.05, sigma=1.2, **p))) < 1e-10
        J = mod.jacobian(r, g, eps=0.05, sigma=1.2, **p)
        assert abs(np.linalg.det(J) - d) < 1e-10
    s1, s2 = mod.detuning_branches(roots, eps=0.05, **p)
    assert np.min(np.abs(np.stack([s1, s2]) - 1.2), axis=0).max() < 1e-10


def test_trap_starting_from_rest_and_sweep():
    """a(0) = 0: the amplitude is zero at tau = 0 but not for tau > 0 (it is driven by the forcing)."""
    mod = evaluator(problem)
    a, _ = mod.amplitudes(np.array([0.0, 0.5, 1.0]), eps=0.05, a0=0.0)
    assert a[0] == 0 and a[1] > 0.1 and a[2] > a[1]
    sweep = run_sweep(lambda e: problem.sample(mod, e, a0=0.0), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope
    assert max(np.max(np.abs(s.traces["approx"])) for s in sweep.samples) > 0.3   # not the zero solution


def test_sweep_from_a_nonzero_amplitude():
    mod = evaluator(problem)
    sweep = run_sweep(lambda e: problem.sample(mod, e, a0=1.5, beta0=0.7), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope


def test_second_order_sweep():
    """The same engine carried to O(eps^2) (D2 A with the chain rule through e^{i sigma T1}): slope 2."""
    mod = evaluator(problem, 2)
    sweep = run_sweep(lambda e: problem.sample(mod, e, order=2, a0=0.0), EPS, expected=2.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 1.8 <= sweep.slope <= 2.2, sweep.slope
