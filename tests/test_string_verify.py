"""Vertical string evaluators against the full (un-truncated) moving-string PDE.

For each case an eps-sweep over four values in [0.005, 0.04] on 0 <= t <= 1/eps: the maximum error over
x and t must scale as eps (fitted log-log slope 0.8-1.2), and every reference must be converged
(its own change on refinement below a tenth of the error it measures).
"""

import numpy as np
import pytest

import generated.vertical_string_harmonic as harmonic
import generated.vertical_string_linear as linear
from derivations.vertical_string_harmonic import problem as harmonic_problem
from derivations.vertical_string_linear import problem as linear_problem
from perturb.verify import fit_slope

EPS = (0.04, 0.02, 0.01, 0.005)


def _sweep(problem, module, params, a, b, order=None):
    samples = [problem.sample(module, eps, params=params, a=a, b=b, order=order) for eps in EPS]
    for s in samples:
        assert s.converged, f"reference not converged at eps={s.eps}: change {s.ref_change} vs error {s.error}"
    slope, _ = fit_slope([s.eps for s in samples], [s.error for s in samples])
    return slope, samples


@pytest.mark.parametrize("params,a,b", [
    ({"v": 1.0, "mu": 1.0, "l0": 0.5}, [1.0], [0.0]),                          # lengthening, mode 1
    ({"v": -0.5, "mu": 2.0, "l0": 1.0}, [1.0, 0.0, 0.4], [0.0, 1.0]),        # retracting, several modes
], ids=["extend-mode1", "retract-multimode"])
def test_linear_string_error_is_order_eps(params, a, b):
    slope, samples = _sweep(linear_problem, linear, params, a, b, order=1)
    assert 0.8 <= slope <= 1.2, (slope, [(s.eps, s.error) for s in samples])
    # issue 10: the shipped order 2 (the module's default), slope >= 1.8, a quarter of order 1 at eps = 0.01
    slope2, samples2 = _sweep(linear_problem, linear, params, a, b, order=2)
    assert slope2 >= 1.8, (slope2, [(s.eps, s.error) for s in samples2])
    assert samples2[2].error <= 0.25 * samples[2].error, (samples2[2].error, samples[2].error)


@pytest.mark.parametrize("delta", [0.0, 3.0], ids=["alpha-inside", "alpha-outside"])
@pytest.mark.parametrize("a,b,gamma", [([1.0], [0.0], 0.0), ([1.0, 0.5], [0.0, 0.0, 2.0], 1.5)],
                         ids=["mode1", "multimode-gamma"])
def test_harmonic_string_error_is_order_eps(delta, a, b, gamma):
    """gamma = eps*1.5 in the multimode case: a car-acceleration tension of order eps is harmless."""
    params = {"beta": 1.0, "mu": 1.0, "delta": delta, "gamma": gamma}
    alpha = harmonic.alpha(1.0, 1.0, delta)
    assert (abs(alpha) < 2) == (delta == 0.0)
    slope, samples = _sweep(harmonic_problem, harmonic, params, a, b)
    assert 0.8 <= slope <= 1.2, (slope, [(s.eps, s.error) for s in samples])


def test_retracting_cable_past_validity_is_refused():
    with pytest.raises(ValueError, match="retracting cable"):
        linear.u(0.1, 95.0, eps=0.01, v=-1.0, mu=1.0, l0=1.0, a=[1.0], b=[0.0])


def test_amplitudes_hold_the_conserved_quantity():
    tau = np.linspace(0, 1, 5)
    for delta in (0.0, 3.0):
        A = harmonic.amplitudes(tau, eps=0.01, beta=1.0, mu=1.0, delta=delta, a=[1.0, 0.5], b=[0.0, 0.3])
        k = np.arange(1, A.shape[0] + 1)[:, None]
        held = np.sum(k * np.abs(A) ** 2, axis=0)
        assert np.allclose(held, held[0], rtol=1e-10)


def exact_gamma(beta, mu, delta, eps):
    """eps*gamma = beta_d omega^2/g = B Omega^2/M: the exact car-acceleration tension in module units."""
    return beta * (np.pi + eps * delta) ** 2 / (mu * eps)


def test_exact_tension_breaks_the_first_order_theory():
    """Paper's ordering, exact model: gamma = pi^2 beta/mu = O(1).  With beta = 0.05, mu = 1 (gamma ~ 0.49) the
    full PDE has a parametric instability of mode 1 on the fast scale: the error does not decrease with eps,
    and the evaluator warns."""
    beta, mu, delta = 0.05, 1.0, -np.pi / 4
    errors = []
    for eps in (0.04, 0.02):
        params = {"beta": beta, "mu": mu, "delta": delta, "gamma": exact_gamma(beta, mu, delta, eps)}
        with pytest.warns(harmonic.ValidityWarning, match="parametric instability"):
            s = harmonic_problem.sample(harmonic, eps, params=params, a=[1.0], b=[0.0])
        assert s.converged
        errors.append(s.error)
        assert np.max(np.abs(s.traces["reference"])) > 3.0      # grown well beyond the initial amplitude 1
    assert errors[1] > 2 * errors[0]


def test_exact_tension_with_large_length_amplitude_is_ill_posed():
    """beta ~ mu (the paper's examples) gives gamma = pi^2 beta/mu > 1: negative tension, refused by both."""
    from perturb.errors import SpecError
    eps, params = 0.01, {"beta": 1.0, "mu": 1.0, "delta": 0.0, "gamma": exact_gamma(1.0, 1.0, 0.0, 0.01)}
    with pytest.raises(SpecError, match="tension"):
        harmonic_problem.sample(harmonic, eps, params=params, a=[1.0], b=[0.0])
    with pytest.raises(ValueError, match="slack cable"):
        harmonic.u(0.5, 1.0, eps=eps, a=[1.0], b=[0.0], **params)
