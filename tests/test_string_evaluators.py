"""The generated string evaluators: summation paths, parameter arrays, many-mode initial data.

``u`` sums sum_k c_k(t) sin(k pi x/l(t)) either as one matrix product over distinct angles and times
(moving grids x = xi l(t)) or by Clenshaw's recurrence; both must give the same numbers, parameter arrays
must pair with their own points, and ``modes=None`` must converge for data spread over many modes.
"""

from __future__ import annotations

import functools
import types
import warnings

import numpy as np
import pytest

import generated.vertical_string_harmonic as harmonic
import generated.vertical_string_linear as linear

EPS = 0.02
# the harmonic module ships order 2 (refused inside the band, alpha = 1/2 here): these are its first-order tests
harmonic_order1 = types.SimpleNamespace(u=functools.partial(harmonic.u, order=1), amplitudes=harmonic.amplitudes)
A32 = 1.0 / np.arange(1, 33) ** 2
B32 = np.zeros(32)
CASES = [
    (linear, {"v": 1.0, "mu": 1.0, "l0": 0.5}, lambda t: 0.5 + EPS * t),
    (harmonic_order1, {"beta": 1.0, "mu": 1.0, "delta": 0.0}, lambda t: 1 + EPS * np.sin(np.pi * t)),
]


@pytest.mark.parametrize("module, params, length", CASES, ids=["linear", "harmonic"])
def test_moving_grid_product_equals_clenshaw(module, params, length):
    t = np.linspace(0, 1 / EPS, 80)[None, :]
    x = np.linspace(0, 1, 64)[:, None] * length(t)  # 5120 points: the matrix-product path
    # a fixed mode count: modes=None decides the count from all times passed together
    whole = module.u(x, t, eps=EPS, a=A32, b=B32, modes=600, **params)
    # column by column (64 points each) the angles do not repeat: Clenshaw's recurrence
    columns = np.stack([module.u(x[:, j], t[0, j], eps=EPS, a=A32, b=B32, modes=600, **params)
                        for j in range(t.shape[1])], axis=1)
    assert np.max(np.abs(whole - columns)) < 1e-12 * np.max(np.abs(whole))
    assert np.max(np.abs(whole)) > 0.5


@pytest.mark.parametrize("module, params, length", CASES, ids=["linear", "harmonic"])
def test_parameter_arrays_pair_with_their_points(module, params, length):
    name = next(iter(params))
    values = np.array([params[name], 0.2 * params[name]])
    x, t = np.array([0.3, 0.3]), np.array([40.0, 10.0])
    together = module.u(x, t, eps=EPS, a=A32, b=B32, modes=600, **{**params, name: values})
    apart = [module.u(x[i], t[i], eps=EPS, a=A32, b=B32, modes=600, **{**params, name: values[i]})
             for i in range(2)]
    np.testing.assert_allclose(together, np.array(apart, dtype=float), rtol=1e-12, atol=1e-14)


def test_harmonic_modes_none_converges_for_data_in_many_modes():
    tau = np.array([0.5, 1.0])
    amp = harmonic.amplitudes(tau, eps=EPS, beta=1.0, mu=1.0, delta=0.0, a=A32, b=B32)
    k = np.arange(1, amp.shape[0] + 1)[:, None]
    total = np.sum(np.arange(1, 33) * np.abs(A32 / 2) ** 2)
    np.testing.assert_allclose(np.sum(k * np.abs(amp) ** 2, axis=0), total, rtol=1e-10)
    wider = harmonic.amplitudes(tau, eps=EPS, beta=1.0, mu=1.0, delta=0.0, a=A32, b=B32,
                                modes=2 * amp.shape[0])
    assert np.max(np.abs(wider[: amp.shape[0]] - amp)) < 1e-13
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = np.linspace(0, 1 / EPS, 41)[None, :]
        u = harmonic.u(np.linspace(0, 1, 17)[:, None] * (1 + EPS * np.sin(np.pi * t)), t, eps=EPS,
                       beta=1.0, mu=1.0, delta=0.0, a=A32, b=B32, order=1)
    assert np.all(np.isfinite(u)) and np.max(np.abs(u)) < 2.0


@pytest.mark.parametrize("delta", [0.0, 3.0])
def test_many_times_interpolated_in_tau_agree_with_one_fft_each(delta):
    # > 68 distinct tau: Chebyshev interpolation in tau of the FFT values at Chebyshev points (with the
    # gauge oscillation e^{i delta k tau} taken out); <= 68: one FFT evaluation per tau
    p = {"eps": EPS, "beta": 1.0, "mu": 1.0, "delta": delta, "a": A32, "b": B32}
    tau = np.sort(np.random.default_rng(1).uniform(0.0, 1.2, 400))
    many = harmonic.amplitudes(tau, modes=64, **p)
    one_by_one = np.concatenate([harmonic.amplitudes(tau[i:i + 50], modes=64, **p)
                                 for i in range(0, tau.size, 50)], axis=1)
    assert np.max(np.abs(many - one_by_one)) < 1e-13 * np.max(np.abs(one_by_one))
    assert np.max(np.abs(one_by_one[40:])) > 1e-4


def test_harmonic_closed_form_sum_is_the_infinite_modal_sum():
    # modes=None sums every mode of the exact chain in closed form; modes=K sums K modes.  On a moving
    # tensor grid to tau = 1 (the solution then occupies ~2000 modes) and at scattered points.
    p = {"eps": EPS, "beta": 1.0, "mu": 1.0, "delta": 0.7, "a": A32, "b": np.linspace(0.3, 0.0, 32), "order": 1}
    t = np.linspace(0, 1 / EPS, 90)[None, :]
    x = np.linspace(0, 1, 64)[:, None] * (1 + EPS * np.sin((np.pi + EPS * 0.7) * t))
    closed = harmonic.u(x, t, **p)
    modal = harmonic.u(x, t, modes=4096, **p)
    assert np.max(np.abs(closed - modal)) < 1e-12 * np.max(np.abs(modal))
    assert np.max(np.abs(closed - harmonic.u(x, t, modes=64, **p))) > 1e-4    # 64 modes are not enough
    rng = np.random.default_rng(3)
    ts = rng.uniform(0, 1 / EPS, 50)
    xs = rng.uniform(0, 1, 50) * (1 + EPS * np.sin((np.pi + EPS * 0.7) * ts))
    np.testing.assert_allclose(harmonic.u(xs, ts, **p), harmonic.u(xs, ts, modes=4096, **p),
                               rtol=0, atol=1e-12 * np.max(np.abs(modal)))
    # parameter arrays pair with their points on the closed path too
    beta = np.array([1.0, 0.4])
    both = harmonic.u(np.array([0.3, 0.6]), np.array([40.0, 20.0]), **{**p, "beta": beta})
    apart = [harmonic.u(np.array([0.3, 0.6])[i], np.array([40.0, 20.0])[i], **{**p, "beta": beta[i]})
             for i in range(2)]
    np.testing.assert_allclose(both, np.array(apart, dtype=float), rtol=1e-13, atol=1e-15)


def test_harmonic_closed_form_reaches_times_beyond_the_mode_cap():
    # tau = 2: the coefficients decay like |C/D|^k = e^{-0.0043 k} (mode-1 data, alpha = 1/2); the closed
    # form costs the same as at tau = 0 and agrees with a 2^15-mode sum; at tau = 6 (where they decay like
    # e^{-2e-8 k}, far beyond 32768 modes) it still answers
    p = {"eps": EPS, "beta": 1.0, "mu": 1.0, "delta": 0.0, "a": [1.0], "b": [0.0]}
    xs = np.array([0.1, 0.37, 0.8])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                  # t beyond the validity time 1/eps
        t3 = np.full(3, 2 / EPS)
        x3 = xs * (1 + EPS * np.sin(np.pi * t3))
        np.testing.assert_allclose(harmonic.u(x3, t3, order=1, **p), harmonic.u(x3, t3, modes=32768, order=1, **p),
                                   rtol=0, atol=1e-13)
        t6 = np.full(3, 6 / EPS)
        with pytest.raises(ValueError, match="occupies more than"):   # the modal route cannot
            harmonic.amplitudes(6.0, **p)
        u6 = harmonic.u(xs * (1 + EPS * np.sin(np.pi * t6)), t6, order=1, **p)
    assert np.all(np.isfinite(u6)) and np.max(np.abs(u6)) < 1.0


def test_modal_energy_exact_chain_vs_truncations_vs_full_pde(tmp_path):
    """Why truncation fails inside |alpha| <= 2: energy leaves every finite set of modes."""
    from pathlib import Path

    from perturb import registry
    from perturb.continuum.check import modal_energy_figure

    problem = registry.load("vertical_string_harmonic", Path(__file__).resolve().parents[1])
    params = {"beta": 1.0, "mu": 1.0, "delta": 0.0}  # alpha = 1/2
    assert abs(harmonic.alpha(**params) - 0.5) < 1e-14
    path, tau, energies = modal_energy_figure(problem, harmonic, 0.02, tmp_path / "modal.png", params=params,
                                              a=[1.0, 0.5], b=[0.0], truncations=(2, 5, 100), ntau=11,
                                              modes=100)
    assert path.exists() and path.stat().st_size > 10_000
    total = {label: e.sum(axis=1) for label, e in energies.items()}
    exact = total["exact chain"]
    assert exact[-1] > 5.0                                        # energy grows: spreading
    early = tau <= 0.7  # before energy reaches mode 100 the 100-mode truncation is exact to round-off
    assert np.max(np.abs(total["N = 100"] - exact)[early]) < 1e-12
    assert abs(total["N = 100"][-1] - exact[-1]) < 1e-3 * exact[-1]
    assert total["N = 2"][-1] < 0.3 * exact[-1] and total["N = 5"][-1] < 0.5 * exact[-1]
    assert abs(total["full PDE"][-1] - exact[-1]) < 0.15 * exact[-1]


def test_predicted_band_is_derived_from_the_chain():
    """The paper: energy spreads over all modes for |alpha| <= 2 -- derived from the chain's Möbius flow."""
    from pathlib import Path

    from perturb import registry

    problem = registry.load("vertical_string_harmonic", Path(__file__).resolve().parents[1])
    kind, sol = problem.analyse().solution[:2]
    assert kind == "chain"
    assert tuple(sol.alpha_band()) == (-2, 2)
    syms = {s.name: s for s in sol.lam2.free_symbols}
    inside = {"beta": 1.0, "mu": 1.0, "delta": 0.0}     # alpha = 1/2
    outside = {"beta": 1.0, "mu": 1.0, "delta": 5.0}    # alpha = (20 + pi)/(2 pi) > 2
    assert harmonic.alpha(**inside) < 2 < harmonic.alpha(**outside)
    assert sol.regime({syms[n]: v for n, v in inside.items()}) == "hyperbolic"
    assert sol.regime({syms[n]: v for n, v in outside.items()}) == "elliptic"


def test_analysis_is_shared_and_derive_is_repeatable():
    """``analyse`` is computed once per spec; deriving twice gives the same log (nothing appended twice)."""
    from pathlib import Path

    from perturb import registry

    problem = registry.load("vertical_string_harmonic", Path(__file__).resolve().parents[1])
    assert problem.analyse() is problem.analyse()
    first, second = problem.derive(), problem.derive()
    assert [s.title for s in first.derivation] == [s.title for s in second.derivation]
    assert len(problem.analyse().log) < len(first.derivation)


@pytest.mark.parametrize("module, params, length", CASES, ids=["linear", "harmonic"])
def test_non_finite_times_and_empty_data(module, params, length):
    # a NaN time used to empty the mode selection silently (every other point then came out 0)
    with pytest.raises(ValueError, match="t must be finite"):
        module.u([0.3, 0.3], [np.nan, 10.0], eps=EPS, a=A32, b=B32, **params)
    with pytest.raises(ValueError, match="x must be finite"):
        module.u([np.inf, 0.3], [1.0, 10.0], eps=EPS, a=A32, b=B32, **params)
    with pytest.raises(ValueError, match="tau must be finite"):
        module.amplitudes([0.1, np.nan], eps=EPS, a=A32, b=B32, **params)
    t = np.linspace(0, 1 / EPS, 7)
    for modes in (None, 8):
        u = module.u(0.5 * length(t), t, eps=EPS, a=[], b=[], modes=modes, **params)
        assert u.shape == t.shape and np.all(u == 0)


# --- issue 13: the edges of the string evaluators --------------------------------------------------

@pytest.mark.parametrize("module, params, length", CASES, ids=["linear", "harmonic"])
@pytest.mark.parametrize("bad", [[1.0, np.nan], [np.inf], [1.0, -np.inf, 0.5]])
def test_non_finite_data_refused_by_name(module, params, length, bad):
    # wave 1: zeros from the linear evaluator, NaN from the harmonic one
    for kw in ("a", "b"):
        data = {"a": A32, "b": B32, kw: bad}
        with pytest.raises(ValueError, match=rf"{kw} must be finite: {kw}\[\d\] = (nan|-?inf)"):
            module.u(0.3, 10.0, eps=EPS, **data, **params)
        with pytest.raises(ValueError, match=rf"{kw} must be finite"):
            module.amplitudes(0.2, eps=EPS, **data, **params)
        for modes in (None, 8):
            with pytest.raises(ValueError, match=rf"{kw} must be finite"):
                module.u(np.array([0.3, 0.1]), np.array([10.0, 1.0]), eps=EPS, modes=modes, **data, **params)


@pytest.mark.parametrize("module, params, length", CASES, ids=["linear", "harmonic"])
def test_non_finite_eps_and_parameters_are_named(module, params, length):
    with pytest.raises(ValueError, match=r"eps must be finite"):   # wave 1 blamed x and t
        module.u(0.3, 10.0, eps=np.inf, a=A32, b=B32, **params)
    name = next(iter(params))
    with pytest.raises(ValueError, match=rf"{name} must be finite"):
        module.u(0.3, 10.0, eps=EPS, a=A32, b=B32, **{**params, name: np.nan})


def test_linear_parameter_domain_from_the_spec():
    p = {"eps": EPS, "a": [1.0, 0.5], "b": [0.3]}
    # mu: the ordering rho*L/m = eps*mu of a positive group; l0 declared positive; l0 <= 1 (the unit L is
    # the largest length, the spec's regime); each refused with its own reason, not the retraction message
    with pytest.raises(ValueError, match=r"mu must be >= 0: the spec orders .* = epsilon\*mu"):
        linear.u(0.2, 10.0, v=1.0, mu=-1.0, l0=0.5, **p)
    for l0 in (0.0, -1.0):
        with pytest.raises(ValueError, match=r"l0 must be > 0 \(the derivation assumes l0 positive"):
            linear.u(0.0, 10.0, v=1.0, mu=1.0, l0=l0, **p)
        with pytest.raises(ValueError, match=r"l0 must be > 0"):
            linear.amplitudes(0.2, mu=1.0, l0=l0, **p)
    with pytest.raises(ValueError, match=r"l0 > 1: lengths are in units of the largest length"):
        linear.u(0.2, 10.0, v=1.0, mu=1.0, l0=5.0, **p)
    with pytest.raises(ValueError, match="shorter than l0/10"):       # the true retraction case
        linear.u(0.01, 45.0, v=-1.0, mu=1.0, l0=1.0, **p)
    # inside the domain: retracting (v < 0), a massless cable (mu = 0) and l0 = 1 are accepted
    assert np.isfinite(linear.u(0.2, 10.0, v=-0.5, mu=0.0, l0=1.0, **p))


def test_harmonic_parameter_domain_and_alpha():
    p = {"eps": EPS, "a": [1.0], "b": [0.0], "delta": 0.0}
    with pytest.raises(ValueError, match=r"mu must be >= 0"):
        harmonic.u(0.2, 10.0, beta=1.0, mu=-1.0, **p)
    # eps*mu = rho l0/(m + rho l0), a fraction of positive quantities: the engine derives eps*mu < 1 (review
    # F4: mu = 20 at eps = 0.1 made the tension of the full problem negative and was evaluated); the linear
    # string's rho L/m = eps*mu has no such bound
    for order in (1, 2):
        with pytest.raises(ValueError, match=r"epsilon\*mu >= 1: the spec orders .* a fraction of positive"):
            harmonic.u(0.2, 1.0, beta=1.0, mu=1.0 / EPS, order=order, **p)
    assert np.isfinite(linear.u(0.2, 10.0, v=1.0, mu=2.0 / EPS, l0=0.5, eps=EPS, a=[1.0], b=[0.0]))
    with pytest.raises(ValueError, match=r"beta must be >= 0"):
        harmonic.u(0.2, 10.0, beta=-1.0, mu=1.0, **p)
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # no divide-by-zero warning, no inf
        with pytest.raises(ValueError, match=r"alpha\(\): undefined where beta = 0"):
            harmonic.alpha(0, 1, 0)
        with pytest.raises(ValueError, match=r"alpha\(\): undefined where beta = 0"):
            harmonic.alpha(np.array([1.0, 0.0]), 1.0, 0.0)
        with pytest.raises(ValueError, match=r"beta must be finite"):
            harmonic.alpha(np.nan, 1, 0)
        assert harmonic.alpha(1.0, 1.0, 0.0) == pytest.approx(0.5, rel=1e-14)


@pytest.mark.parametrize("module, params, length", CASES, ids=["linear", "harmonic"])
def test_eps_warning_once_per_call(module, params, length):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module.u(0.3 * length(1.0), 1.0, eps=0.5, a=[1.0], b=[0.0], **params)
    eps_warnings = [w for w in caught if "eps = 0.5" in str(w.message)]
    assert len(eps_warnings) == 1, [str(w.message) for w in caught]


def test_linear_v_zero_leaks_no_numpy_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        u0 = linear.u(0.2, 40.0, eps=EPS, v=0.0, mu=1.0, l0=0.5, a=[1.0, 0.5], b=[0.3], order=1)  # first order
        grid = linear.u(np.linspace(0, 0.5, 9), np.full(9, 40.0), eps=EPS, v=0.0, mu=1.0, l0=0.5, a=A32, b=B32)
    assert abs(u0 - 0.88693) < 1e-5 and np.all(np.isfinite(grid))    # the value of issue 13's table


def test_harmonic_closed_form_refuses_beyond_its_floating_point_range():
    p = {"eps": EPS, "beta": 1.0, "mu": 1.0, "delta": 0.0, "a": [1.0, 0.5], "b": [0.0]}    # alpha = 1/2, lambda = 1.52
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", harmonic.ValidityWarning)      # t past 1/eps
        warnings.simplefilter("error", RuntimeWarning)                 # wave 1: ~27 numpy warnings
        ok = harmonic.u(np.array([0.3, 0.6]), np.full(2, 10 / EPS), order=1, **p)   # tau = 10: inside the range
        assert np.all(np.isfinite(ok)) and np.max(np.abs(ok)) < 1e-9       # u -> 0 as energy spreads
        for tau in (11.0, 50.0):
            with pytest.raises(ValueError, match=r"beyond the floating-point range of its closed mode sum.*"
                                                 r"Re\(lambda\) tau exceeds about 16\.1, here for tau > ~10\.6"):
                harmonic.u(np.array([0.3, 0.6]), np.full(2, tau / EPS), order=1, **p)
        with pytest.raises(ValueError, match="occupies more than 4194304 modes"):   # the modal route
            harmonic.amplitudes(10.0, **p)


def test_resonances_text_comes_from_the_derived_solution():
    # the resonance test can find couplings whose first-order coefficients vanish (the tension ordered as
    # B = O(eps^2)): the module then states the diagonal solution it derived, not an infinite chain
    from perturb.amplitude import ClosedForm
    from perturb.continuum.ir import resonance_text

    class Found:
        def describe(self):
            return "mode k is forced secularly by mode k-1, ...: the amplitude equations form an infinite chain"

    k, tau = np.array(0), np.array(0)   # unused by the text
    text = resonance_text(ClosedForm(growth=0, k=k, tau=tau), Found())
    assert "infinite chain" not in text and text.startswith("the amplitude equations are diagonal")
    assert "infinite chain" not in linear.RESONANCES and "diagonal" in linear.RESONANCES
    assert "infinite chain" in harmonic.RESONANCES


@pytest.mark.parametrize("order, scale", [(1, 1), (2, 16)], ids=["order1", "order2"])
def test_memory_of_scattered_points_is_bounded_by_blocks(monkeypatch, order, scale):
    # points x modes is never allocated: 4e5 scattered points x 32 modes in complex would be 200 MB per
    # array (wave 1 peaked at ~630 MB); the blocks keep the peak a few times BLOCK_BYTES (~150 MB).
    # Order 2 (the O(eps) field w1, every mode at every point) costs ~10x more per point: there the
    # blocks and the points are both `scale` times smaller (the same ratio of points x modes to the bound)
    import tracemalloc

    from generated._runtime import field

    monkeypatch.setattr(field, "BLOCK_BYTES", field.BLOCK_BYTES // scale)
    rng = np.random.default_rng(5)
    t = rng.uniform(0, 1 / EPS, 400_000 // scale)
    x = rng.uniform(0, 1, t.size) * (0.5 + EPS * t)
    small = linear.u(x[:2000], t[:2000], eps=EPS, v=1.0, mu=1.0, l0=0.5, a=A32, b=B32, order=order)
    tracemalloc.start()
    u = linear.u(x, t, eps=EPS, v=1.0, mu=1.0, l0=0.5, a=A32, b=B32, order=order)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert np.array_equal(u[:2000], small)
    assert peak < 4 * field.BLOCK_BYTES + 40 * t.size, peak


def test_a_result_that_cannot_fit_is_refused_clearly():
    with pytest.raises(MemoryError, match=r"amplitudes\(\): the array of 10000000 modes at 100000 times needs "
                                          r"[\d.]+ GiB.*u\(\) evaluates in blocks"):
        linear.amplitudes(np.linspace(0, 1, 100_000), eps=EPS, mu=1.0, l0=0.5, a=[1.0], b=[0.0], modes=10**7)
