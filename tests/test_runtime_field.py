"""The evaluators' runtime for chains and modal fields (perturb/runtime/chain.py, field.py), tested as
plain Python, and the typed IR blocks that feed it (perturb/ir/field.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import sympy as sp

from perturb.ir import IRError
from perturb.ir.field import ChainNumbers, ModalAmplitudesBlock, ModalFieldBlock, ScalarBlock
from perturb.runtime import chain, field

RNG = np.random.default_rng(7)


def expm2(M: np.ndarray) -> np.ndarray:
    """exp(M) of a 2x2 matrix by scaling and squaring of its Taylor series (reference)."""
    s = max(0, int(np.ceil(np.log2(max(np.abs(M).sum(), 1.0)))) + 4)
    A = M / 2**s
    out, term = np.eye(2, dtype=complex), np.eye(2, dtype=complex)
    for n in range(1, 30):
        term = term @ A / n
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


@pytest.mark.parametrize("n", [(0.3j, 1.2, 1.2, -0.3j),      # hyperbolic (lambda^2 > 0)
                               (2.0j, 0.5, 0.5, -2.0j),      # elliptic (lambda^2 < 0)
                               (1.0j, 1.0, 1.0, -1.0j)])     # parabolic (lambda = 0)
def test_exp_flow_is_the_matrix_exponential(n):
    N = np.array([[n[0], n[1]], [n[2], n[3]]])
    lam = np.sqrt(complex(-np.linalg.det(N)))
    tau = np.array([0.0, 0.3, 1.7, 4.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # no 0/0 at lambda = 0
        got = chain.exp_flow(lam, n, tau)
    for i, t in enumerate(tau):
        ref = expm2(t * N)
        assert np.max(np.abs(np.array([[got[0][i], got[1][i]], [got[2][i], got[3][i]]]) - ref)) < 1e-12 * np.abs(ref).max()


def test_barycentric_is_exact_at_nodes_and_interpolates_polynomials():
    n = 17
    x = np.cos(np.pi * np.arange(n) / (n - 1))
    w = (-1.0) ** np.arange(n)
    w[0], w[-1] = 0.5 * w[0], 0.5 * w[-1]
    c = RNG.normal(size=n)
    values = np.polynomial.polynomial.polyval(x, c)
    s = np.concatenate([x[[0, 5, 16]], RNG.uniform(-1, 1, 50)])
    W = chain.barycentric(s, x, w)
    assert np.array_equal(W[:3] @ values, values[[0, 5, 16]])
    np.testing.assert_allclose(W @ values, np.polynomial.polynomial.polyval(s, c), rtol=0, atol=1e-12)


def test_fft_sizes_grow_with_the_order_of_the_singularity_and_refuse_the_unit_circle():
    R = np.array([1.5, 1.01, 1.0 + 1e-13, np.inf])
    rho = np.ones(4)
    low = chain.fft_sizes(R, rho, 1.0, 4, 0, 2**22)
    high = chain.fft_sizes(R, rho, 33.0, 4, 0, 2**22)
    assert np.all(high >= low) and high[0] > low[0]
    assert low[2] > 2**22 and high[2] > 2**22               # |R - 1| <= 1e-12: beyond any FFT
    assert low[3] == 64                                      # entire: the smallest size


def string_chain(beta=1.0, mu=1.0, delta=0.7) -> chain.Chain:
    """The harmonic string's chain (k c_k = 1, nu = 2), as the generated module prints it."""
    g = 0.5j * (-delta - np.pi * mu / 4)
    return chain.Chain(gen=(g, np.pi * beta / 2, np.pi * beta / 2, -g),
                       lam2=np.pi**2 * beta**2 / 4 - (4 * delta + np.pi * mu) ** 2 / 64, kappa=0, nu=2,
                       nu_integer=True, gauge=1j * delta, shift=1.0, name="amplitudes")


def test_tau_table_interpolation_equals_one_fft_per_tau():
    ch = string_chain()
    a = (1.0 / np.arange(1, 9) ** 2).astype(complex)
    taus = np.sort(RNG.uniform(0, 1.2, 300))
    tab = chain.TauTable(ch, taus, a, 48)
    assert tab.values is not None                            # interpolated (> 68 distinct tau)
    direct = ch.direct(taus, a, 48)
    assert np.max(np.abs(tab.at_unique(np.arange(taus.size)) - direct)) < 1e-13 * np.max(np.abs(direct))
    part = np.array([5, 17, 299])
    assert np.array_equal(tab.at_unique(part), tab.at_unique(np.arange(taus.size))[:, part])
    with pytest.raises(ValueError, match="occupies more than 4194304 modes"):
        ch.direct(np.array([30.0]), a, 8)


def test_chain_amplitudes_checks_its_inputs():
    ch = string_chain()
    with pytest.raises(ValueError, match="tau must be finite and >= 0"):
        chain.amplitudes("f", ch, [-1.0], [1.0], None)
    with pytest.raises(ValueError, match=r"a must be finite: a\[1\]"):
        chain.amplitudes("f", ch, [1.0], [1.0, np.nan], None)
    with pytest.raises(ValueError, match="modes must be None or a positive integer"):
        chain.amplitudes("f", ch, [1.0], [1.0], 0)
    out = chain.amplitudes("f", ch, [[0.0, 0.5]], [1.0, 0.5], 4)
    assert out.shape == (4, 1, 2) and np.allclose(out[:2, 0, 0], [1.0, 0.5])


def diagonal_model():
    """A_k(tau) = A_k(0) exp(i mu k tau), A_k(0) = a_k/2 - i b_k/(2 k); phase pi k t; l(t) = 1 + eps t."""
    modes = field.DiagonalModes("amplitudes", ("mu",), lambda k, a_k, b_k, eps, mu: a_k / 2 - 0.5j * b_k / k,
                                lambda k, tau, eps, mu: 1j * mu * k * tau)
    return modes, field.StringField("u", length=lambda t, eps, mu: 1 + eps * t,
                                    phase=lambda k, t, eps, mu: np.pi * k * t, modes=modes,
                                    refuse=lambda t, eps, mu: ((t > 1e6, "t too large"),),
                                    warn=lambda t, eps, mu: ())


def direct_sum(x, t, eps, mu, a, b):
    k = np.arange(1, len(a) + 1)[:, None]
    A = (np.asarray(a)[:, None] / 2 - 0.5j * np.asarray(b)[:, None] / k) * np.exp(1j * mu * k * eps * t)
    return np.sum(2 * np.real(A * np.exp(1j * np.pi * k * t)) * np.sin(k * np.pi * x / (1 + eps * t)), axis=0)


def test_string_field_sums_agree_with_the_definition(monkeypatch):
    _, u = diagonal_model()
    eps, mu = 0.05, 0.8
    a, b = RNG.normal(size=6), RNG.normal(size=4)
    t = RNG.uniform(0, 20, 500)
    x = RNG.uniform(0, 1, 500) * (1 + eps * t)
    ref = direct_sum(x, t, eps, mu, a, np.concatenate([b, [0, 0]]))
    got = u(x, t, eps, {"mu": mu}, a, b, None, x.shape)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    # a tensor grid (x = xi l(t)) takes the matrix-product path; same numbers
    tt = np.linspace(0, 20, 80)[None, :]
    xx = np.linspace(0, 1, 64)[:, None] * (1 + eps * tt)
    assert field._tensor_axis(np.broadcast_to(tt, xx.shape), xx * np.pi / (1 + eps * tt)) is not None
    grid = u(xx, np.broadcast_to(tt, xx.shape), eps, {"mu": mu}, a, b, None, xx.shape)
    np.testing.assert_allclose(grid, direct_sum(xx.ravel(), np.broadcast_to(tt, xx.shape).ravel(), eps, mu, a,
                                                np.concatenate([b, [0, 0]])).reshape(xx.shape), rtol=0, atol=1e-12)
    # tiny blocks (many of them) give the same numbers bit for bit
    monkeypatch.setattr(field, "BLOCK_BYTES", 4096)
    assert np.array_equal(u(x, t, eps, {"mu": mu}, a, b, None, x.shape), got)
    # truncation: modes=2 keeps the first two modes
    np.testing.assert_allclose(u(x, t, eps, {"mu": mu}, a, b, 2, x.shape),
                               direct_sum(x, t, eps, mu, a[:2], b[:2]), rtol=0, atol=1e-12)


def test_string_field_refuses_by_name():
    _, u = diagonal_model()
    x, t = np.array([0.5]), np.array([1.0])
    with pytest.raises(ValueError, match=r"u\(\): a must be finite: a\[1\] = nan"):
        u(x, t, 0.1, {"mu": 1.0}, [1.0, np.nan], [0.0], None, (1,))
    with pytest.raises(ValueError, match=r"u\(\): eps must be finite"):
        u(x, t, np.inf, {"mu": 1.0}, [1.0], [0.0], None, (1,))
    with pytest.raises(ValueError, match=r"u\(\): mu must be finite"):
        u(x, t, 0.1, {"mu": np.nan}, [1.0], [0.0], None, (1,))
    with pytest.raises(ValueError, match=r"u\(\): t too large"):
        u(x, np.array([2e6]), 0.1, {"mu": 1.0}, [1.0], [0.0], None, (1,))
    with pytest.raises(ValueError, match=r"x must lie in the domain"):
        u(np.array([1.5]), t, 0.1, {"mu": 1.0}, [1.0], [0.0], None, (1,))
    for bad in (1.5, "x", [4], np.inf, np.nan, True, 0):    # a string raised a bare int() error
        with pytest.raises(ValueError, match="modes must be None or a positive int"):
            u(x, t, 0.1, {"mu": 1.0}, [1.0], [0.0], bad, (1,))
    assert np.array_equal(u(x, t, 0.1, {"mu": 1.0}, [], [], None, (1,)), [0.0])
    with pytest.raises(ValueError, match=r"f\(\): undefined"):
        field.refuse_where("f", ((np.array([False, True]), "undefined"),))
    with pytest.raises(TypeError, match=r"f\(\): z must be real"):
        field.real_arrays("f", ("z",), ("abc",))


def test_closed_mode_sum_is_the_modal_sum():
    ch = string_chain()
    modes = field.ChainModes("amplitudes", ("beta",), lambda k, a_k, b_k, eps, beta: a_k / 2 - 0.5j * b_k / (np.pi * k),
                             lambda eps, beta: string_chain(beta=beta), lambda k, eps, beta: k)
    eps = 0.02
    kw = {"length": lambda t, eps, beta: 1 + eps * beta * np.sin((np.pi + 0.7 * eps) * t),
          "phase": lambda k, t, eps, beta: k * (np.pi + 0.7 * eps) * t, "modes": modes,
          "refuse": lambda t, eps, beta: (), "warn": lambda t, eps, beta: ()}
    closed = field.StringField("u", rate=lambda t, eps, beta: (np.pi + 0.7 * eps) * t, **kw)
    modal = field.StringField("u", **kw)
    t = RNG.uniform(0, 1 / eps, 200)
    x = RNG.uniform(0, 1, 200) * (1 + eps * np.sin((np.pi + 0.7 * eps) * t))
    a, b = 1.0 / np.arange(1, 9) ** 2, np.zeros(8)
    assert ch.lam2 > 0                                        # spreading: the solution fills ~2000 modes
    got = closed(x, t, eps, {"beta": 1.0}, a, b, None, x.shape)
    ref = modal(x, t, eps, {"beta": 1.0}, a, b, 4096, x.shape)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    assert field.closed_tau_limit(ch.lam2) == pytest.approx(np.log(1e14) / (2 * np.sqrt(ch.lam2)))


def test_ir_blocks_are_validated_on_construction():
    k, tau, beta = sp.symbols("k tau beta")
    with pytest.raises(IRError, match="four entries"):
        ChainNumbers((1, 2, 3), 1, 0, 2, 0)
    with pytest.raises(IRError, match="power of two"):
        ChainNumbers((1, 2, 3, 4), 1, 0, 2, 0, max_fft=1000)
    numbers = ChainNumbers((beta, 1, 1, -beta), beta**2 - 1, 0, 2, sp.I)
    assert numbers.nu_integer and hash(numbers) == hash(ChainNumbers((beta, 1, 1, -beta), beta**2 - 1, 0, 2, sp.I))
    with pytest.raises(IRError, match="exactly one of growth"):
        ModalAmplitudesBlock("amplitudes", "doc", initial=k, growth=k * tau, chain=numbers, scale=1 / k, weights=k)
    with pytest.raises(IRError, match="exactly one of growth"):
        ModalAmplitudesBlock("amplitudes", "doc", initial=k)
    ok = ModalAmplitudesBlock("amplitudes", "doc", initial=k, chain=numbers, scale=1 / k, weights=k,
                              refuse=((beta < 0, "beta must be >= 0"),))
    assert ok.kind == "chain" and beta in set().union(*(e.free_symbols for e in ok.parameter_exprs()))
    with pytest.raises(IRError, match=r"\(SymPy condition, message\) pairs"):
        ModalAmplitudesBlock("amplitudes", "doc", initial=k, growth=k * tau, refuse=(("beta < 0", "text"),))
    x, t = sp.symbols("x t")
    with pytest.raises(IRError, match=r"arguments \(x, t\)"):
        ModalFieldBlock("u", "doc", args=(("t", t),), tau_expr=t, length=1 + t, phase=k * t, source="amplitudes")
    with pytest.raises(IRError, match="must not depend on k"):
        ModalFieldBlock("u", "doc", args=(("x", x), ("t", t)), k=k, tau_expr=t, length=1 + t, phase=k * t,
                        rate=k * t, source="amplitudes")
    with pytest.raises(IRError, match="not arguments"):
        ScalarBlock("alpha", "doc", args=(("beta", beta),), outputs=(beta + k,))
