"""Nonlinear inertia: state-dependent O(eps) coefficients of x_j'' are divided out and expanded in eps.

x'' + x + eps x^2 x'' = 0 is x'' = -x/(1 + eps x^2) = -x + eps x^3 - eps^2 x^5 + ..., whose backbone is
(Lindstedt; Duffing with gamma = -1 plus the quintic term) omega = 1 - 3 eps a^2/8 + 65 eps^2 a^4/256.
Couplings through second derivatives (eps x_i x_k x_k'', as in centrifugal pendulum absorbers) are
accepted the same way; the full ODE is then solved with its mass matrix at every step.
"""

import pytest
import sympy as sp

from perturb.errors import UnsupportedError
from perturb.oscillators import Oscillators
from perturb.oscillators.reference import load
from perturb.verify import run_sweep

t, eps = sp.symbols("t epsilon", positive=True)
x, y = sp.Function("x"), sp.Function("y")
EPS = (0.1, 0.05, 0.025)


def inertia(order=1):
    return Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps * x(t) ** 2 * x(t).diff(t, 2)], unknowns=[x(t)],
                       time=t, eps=eps, order=order, name="inertia", initial={"a0": 1.0})


def absorber(order=1):
    """Two oscillators coupled through second derivatives (x'' x y^2 and x y y'' terms)."""
    return Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps * (y(t) ** 2 * x(t).diff(t, 2)
                                                                 + x(t) * y(t) * y(t).diff(t, 2)),
                                  y(t).diff(t, 2) + 2 * y(t) + eps * x(t) ** 2 * y(t).diff(t, 2)],
                       unknowns=[x(t), y(t)], time=t, eps=eps, order=order, name="absorber",
                       initial={"a1_0": 1.0, "a2_0": 0.6})


def test_backbone_is_the_lindstedt_series():
    res = inertia(2).run()
    a = res.modulation.a[0]
    assert sp.expand(res.steady.backbone[0] - (1 - 3 * eps * a**2 / 8 + 65 * eps**2 * a**4 / 256)) == 0


@pytest.mark.parametrize("order", [1, 2])
def test_inertia_sweep_against_full_ode(order):
    p = inertia(order)
    mod = load(p, order)
    sweep = run_sweep(lambda e: p.sample(mod, e, order=order), EPS, expected=float(order))
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)
    assert abs(sweep.slope - order) <= 0.2 * order, sweep.slope


def test_coupling_through_second_derivatives_sweep():
    p = absorber(1)
    mod = load(p, 1)
    sweep = run_sweep(lambda e: p.sample(mod, e), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)
    assert 0.8 <= sweep.slope <= 1.2, sweep.slope


def test_state_dependent_inertia_at_order_one_is_refused_by_its_reason():
    p = Oscillators(equations=[(1 + x(t) ** 2) * x(t).diff(t, 2) + x(t)], unknowns=[x(t)], time=t, eps=eps)
    with pytest.raises(UnsupportedError, match="depends on the state at O\\(1\\)"):
        p.run()
    q = Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps * x(t).diff(t, 2) ** 2], unknowns=[x(t)], time=t,
                    eps=eps)
    with pytest.raises(UnsupportedError, match="power or a function"):
        q.run()
