"""Free Duffing oscillator x'' + x + eps x^3 = 0 (Nayfeh, Perturbation Methods, sec. 6.4).

Textbook: a' = 0 and omega = 1 + 3 eps a^2/8 - 15 eps^2 a^4/256 + 123 eps^3 a^6/8192 (a the amplitude of
the first harmonic, no homogeneous terms at higher orders).
"""

import numpy as np
import pytest
import sympy as sp

from derivations.duffing import problem
from perturb.oscillators.reference import evaluator
from perturb.verify import run_sweep

EPS = (0.1, 0.05, 0.025, 0.0125)


def test_frequency_to_third_order_is_the_textbook_one():
    res = problem.run(order=3)
    a, eps = res.modulation.a[0], problem.eps
    textbook = 1 + 3 * eps * a**2 / 8 - 15 * eps**2 * a**4 / 256 + 123 * eps**3 * a**6 / 8192
    assert sp.expand(res.frequency[0].rhs - textbook) == 0
    assert res.modulation.da == (0,)


def test_first_order_amplitude_equations():
    res = problem.run(order=1)
    A, Ab = res.modulation.A[0], res.modulation.Ab[0]
    assert sp.expand(res.modulation.F[0] - 3 * sp.I * A**2 * Ab / 2) == 0   # 2i A' + 3 A^2 Abar = 0
    assert sp.expand(res.polar[1].rhs - 3 * res.modulation.a[0] ** 2 / 8) == 0


@pytest.mark.parametrize("order,band", [(1, (0.8, 1.2)), (2, (1.8, 2.2)), (3, (2.8, 3.2))])
def test_sweep_against_full_ode(order, band):
    mod = evaluator(problem, order)
    sweep = run_sweep(lambda e: problem.sample(mod, e, order=order), EPS, expected=order, band=band)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-2 * s.error for s in sweep.samples)     # reference far below the error
    assert band[0] <= sweep.slope <= band[1], sweep.slope
    assert sweep.ok


def test_trap_frequency_shift_is_kept():
    """A peer that drops the slow phase (a zero-order solution cos t) is off by O(1) at t = 1/eps."""
    mod = evaluator(problem, 1)
    s = problem.sample(mod, 0.05, order=1, a0=2.0)     # phase shift 3 eps a^2 t/8 = 1.5 at t = 1/eps
    t, ref = s.traces["t"], s.traces["reference"][:, 0]
    unshifted = np.max(np.abs(2.0 * np.cos(t) - ref))
    assert unshifted > 1.0
    assert s.error < 0.1 * unshifted


def _exact_frequency(amplitude):
    """Frequency 2 pi/T and first-harmonic amplitude a_1 of the periodic orbit of x'' + x + x^3 = 0 through
    x = X, x' = 0 (DOP853 at rtol 1e-13 to the half period, a_1 by 200-point Gauss-Legendre)."""
    from scipy.integrate import solve_ivp

    def half(t, y):
        return y[1]

    half.terminal, half.direction = True, 1
    s = solve_ivp(lambda t, y: [y[1], -y[0] - y[0] ** 3], (0, 20), [amplitude, 0.0], method="DOP853",
                  rtol=1e-13, atol=1e-15, events=half, dense_output=True)
    th = s.t_events[0][-1]
    xg, wg = np.polynomial.legendre.leggauss(200)
    tt = (xg + 1) * th / 2
    a1 = 2 / th * np.sum(wg * th / 2 * s.sol(tt)[0] * np.cos(np.pi * tt / th))
    return a1, np.pi / th


def test_frequency_to_sixth_order_against_the_exact_orbit():
    """Order 6: the textbook terms to eps^3, and against the exact periodic orbit (eps = 1, small amplitude)
    the error of the backbone omega(a_1) is O(a^14), the next term of the series: fitted slope 14."""
    res = problem.run(order=6)
    a, eps = res.modulation.a[0], problem.eps
    w = res.frequency[0].rhs
    textbook = 1 + 3 * eps * a**2 / 8 - 15 * eps**2 * a**4 / 256 + 123 * eps**3 * a**6 / 8192
    assert sp.expand(w - textbook).as_poly(eps).degree() == 6
    assert all(sp.expand(w - textbook).coeff(eps, k) == 0 for k in range(4))
    f = sp.lambdify(a, w.subs(eps, 1))
    amps, errs = [], []
    for X in (0.5, 0.4, 0.3):
        a1, omega = _exact_frequency(X)
        amps.append(a1)
        errs.append(abs(f(a1) - omega))
    slope = np.polyfit(np.log(amps), np.log(errs), 1)[0]
    assert 13.0 <= slope <= 15.0, (slope, errs)
