"""Van der Pol oscillator x'' + x = eps (1 - x^2) x' (Nayfeh, Perturbation Methods, sec. 6.4).

Textbook: a' = a/2 (1 - a^2/4), so a(tau) = 2 / sqrt(1 + (4/a0^2 - 1) e^{-tau}); limit cycle a = 2 (stable);
frequency on the limit cycle 1 - eps^2/16.
"""

import numpy as np
import pytest
import sympy as sp

from derivations.van_der_pol import problem
from perturb.oscillators.reference import evaluator
from perturb.verify import run_sweep

EPS = (0.1, 0.05, 0.025, 0.0125)


def test_limit_cycle_and_second_order_frequency():
    res = problem.run(order=2)
    a = res.modulation.a[0]
    assert sp.expand(res.polar[0].rhs - (a / 2 * (1 - a**2 / 4))) == 0
    assert res.steady.amplitudes == (2,)
    assert res.steady.amplitude_stability[0] < 0
    assert sp.expand(res.steady.frequency_at_steady[0] - (1 - problem.eps**2 / 16)) == 0


def test_transient_amplitude_in_closed_form():
    ir = problem.derive(order=1)
    block = ir.block("amplitudes")
    assert block.macro == "expr"          # closed form, not an integrator
    assert problem.derive(order=2).block("amplitudes").macro == "expr"   # phase quadrature in closed form too
    a_tau = block["outputs"][0]
    tau, a0 = sp.Symbol("tau", real=True), sp.Symbol("a_0", real=True)
    textbook = 2 / sp.sqrt(1 + (4 / a0**2 - 1) * sp.exp(-tau))
    f = sp.lambdify((tau, a0), a_tau - textbook)
    taus, amps = np.meshgrid(np.linspace(0, 5, 11), [0.3, 1.0, 2.0, 3.5])
    assert np.max(np.abs(f(taus, amps))) < 1e-13


def test_generated_amplitudes_start_at_rest():
    """a0 = 0 is a fixed point: the closed form must stay regular (0), not divide by zero."""
    mod = evaluator(problem, 1)
    a, _ = mod.amplitudes(np.linspace(0, 3, 7), eps=0.1, a0=0.0, beta0=0.0)
    assert np.all(a == 0)


@pytest.mark.parametrize("order,band", [(1, (0.8, 1.2)), (2, (1.8, 2.2))])
def test_sweep_against_full_ode(order, band):
    mod = evaluator(problem, order)
    sweep = run_sweep(lambda e: problem.sample(mod, e, order=order), EPS, expected=order, band=band)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert band[0] <= sweep.slope <= band[1], sweep.slope


def test_generated_steady_states():
    mod = evaluator(problem, 2)
    a, omega, growth = mod.steady_states(eps=0.1)
    assert a == 2 and abs(omega - (1 - 0.1**2 / 16)) < 1e-15 and growth < 0


def test_fourth_order_limit_cycle_frequency_is_the_textbook_series():
    """The limit cycle as an eps-series (no radicals of the full amplitude polynomial): frequency
    1 - eps^2/16 + 17 eps^4/3072 (the known series of the van der Pol frequency)."""
    res = problem.run(order=4)
    eps = problem.eps
    (w,) = res.steady.frequency_at_steady
    assert sp.expand(w - (1 - eps**2 / 16 + 17 * eps**4 / 3072)) == 0
    (amp,) = res.steady.amplitudes
    assert amp.subs(eps, 0) == 2 and res.steady.amplitude_stability[0].subs(eps, 0) == -1
