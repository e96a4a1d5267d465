"""Vertical string evaluators against the full (un-truncated) moving-string PDE.

For each case an eps-sweep over four values in [0.005, 0.04] on 0 <= t <= 1/eps: the maximum error over
x and t must scale as eps (fitted log-log slope 0.8-1.2), and every reference must be converged
(its own change on refinement below a tenth of the error it measures).  The references of the sweeps are
stored in tests/data (``python benchmarks/string_fixtures.py sweeps``; the linear string's at tol 1e-7,
shared by order 1 and 2), checked against live solves and ``problem.sample`` by
``test_cached_references_are_the_full_pde_solves_of_the_spec``.
"""

import numpy as np
import pytest
from codegen_fixtures import STRING_SWEEPS, cached_sample, solve_sweep_reference, sweep_reference

import generated.vertical_string_harmonic as harmonic
import generated.vertical_string_linear as linear
from derivations.vertical_string_harmonic import problem as harmonic_problem
from derivations.vertical_string_linear import problem as linear_problem
from perturb.verify import fit_slope

EPS = (0.04, 0.02, 0.01, 0.005)


def _cached_sweep(case, module, order):
    """The eps-sweep of ``problem.sample`` against the stored full-PDE solves of ``case``
    (codegen_fixtures.STRING_SWEEPS: the sample's grid, the case's data and tolerance)."""
    samples = [cached_sample(case, module, eps, order) for eps in STRING_SWEEPS[case]["eps"]]
    assert [s.eps for s in samples] == list(EPS)
    for s in samples:
        assert s.converged, f"reference not converged at eps={s.eps}: change {s.ref_change} vs error {s.error}"
    slope, _ = fit_slope([s.eps for s in samples], [s.error for s in samples])
    return slope, samples


def test_cached_references_are_the_full_pde_solves_of_the_spec():
    """The stored solves (tests/data/string_sweep_references.npz, the paper's problems) against live ones:
    the spec's own full problem through ``problem.sample`` (the ``perturb check`` path) gives the same
    error at eps = 0.04 for both strings, and one stored solve is reproduced."""
    eps = 0.04
    for problem, module, case, order in ((linear_problem, linear, "extend-mode1", 2),
                                         (harmonic_problem, harmonic, "harmonic-mode1-alpha-outside", 1)):
        c = STRING_SWEEPS[case]
        live = problem.sample(module, eps, params=c["params"], a=c["a"], b=c["b"], order=order)
        cached = cached_sample(case, module, eps, order)
        assert abs(live.error - cached.error) <= 1e-9 * cached.error and live.converged, (case, live, cached)
    _t, _xi, _length, again = solve_sweep_reference("harmonic-mode1-alpha-inside", eps)
    stored = sweep_reference("harmonic-mode1-alpha-inside", eps)
    assert again.n == stored["n"], "rerun python benchmarks/string_fixtures.py sweeps"
    assert np.max(np.abs(again.u - stored["u"])) <= 1e-12 * np.max(np.abs(stored["u"])), \
        "rerun python benchmarks/string_fixtures.py sweeps"


@pytest.mark.parametrize("case", ["extend-mode1", "retract-multimode"])   # lengthening, mode 1; retracting, several
def test_linear_string_error_is_order_eps(case):
    slope, samples = _cached_sweep(case, linear, 1)
    assert 0.8 <= slope <= 1.2, (slope, [(s.eps, s.error) for s in samples])
    # issue 10: the shipped order 2 (the module's default), slope >= 1.8, a quarter of order 1 at eps = 0.01
    slope2, samples2 = _cached_sweep(case, linear, 2)
    assert slope2 >= 1.8, (slope2, [(s.eps, s.error) for s in samples2])
    assert samples2[2].error <= 0.25 * samples[2].error, (samples2[2].error, samples[2].error)


@pytest.mark.parametrize("where", ["alpha-inside", "alpha-outside"])         # delta = 0, 3
@pytest.mark.parametrize("data", ["mode1", "multimode-gamma"])              # a = [1]; a = [1, 0.5], b_3 = 2
def test_harmonic_string_error_is_order_eps(data, where):
    """gamma = eps*1.5 in the multimode case: a car-acceleration tension of order eps is harmless."""
    case = f"harmonic-{data}-{where}"
    params = STRING_SWEEPS[case]["params"]
    assert params["gamma"] == (1.5 if data == "multimode-gamma" else 0.0)
    alpha = harmonic.alpha(1.0, 1.0, params["delta"])
    assert (abs(alpha) < 2) == (params["delta"] == 0.0) == (where == "alpha-inside")
    slope, samples = _cached_sweep(case, harmonic, 1)     # the first order (the module ships order 2)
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
            s = harmonic_problem.sample(harmonic, eps, params=params, a=[1.0], b=[0.0], order=1)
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
