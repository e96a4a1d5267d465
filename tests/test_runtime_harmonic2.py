"""perturb.runtime.harmonic2: the harmonic string to O(eps^2), numpy only.

The pieces against closed forms and direct sums (the trapezoid sine transform, the closed tail E, the free-wave
table against its series), the free-wave data against the prototype's Gauss quadrature, the Möbius mode sum of
the free waves against the truncated first-order chain, the whole field against the prototype evaluator
(perturb.continuum.second_order_chain.evaluator) with the same free-wave data, and the refusals.  The records
are the stored derivation (tests/data/harmonic_second_order_reference.json, checked against a live derivation
by tests/test_second_order_harmonic.py), so no test here derives.
"""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import sympy as sp

import perturb.continuum.second_order_chain as soc
from perturb.continuum.harmonic2_numeric import evaluator, field
from perturb.runtime import harmonic2 as H2

ROOT = Path(__file__).resolve().parents[1]


def _vals(alpha, beta=1.0, mu=1.0):
    return {"beta": beta, "mu": mu, "delta": (2 * np.pi * beta * alpha - np.pi * mu) / 4, "gamma": 0.0}


def _positions(xi, t, eps, v):
    """``x = xi l(t)`` on the tensor grid of ``t`` (rows) and ``xi`` (columns), ``l = 1 + eps beta sin(Omega t)``."""
    return xi[None, :] * (1 + eps * v["beta"] * np.sin((np.pi + eps * v["delta"]) * t))[:, None]


@pytest.fixture(scope="module")
def records():
    """``(spec, h)``: the spec and a stand-in of its HarmonicSecondOrder from the stored records; the length
    is the spec's on the fixed domain, ``l = 1 + eps beta sin(pi T_0 + delta tau)`` (l0 = 1)."""
    import importlib.util

    s = importlib.util.spec_from_file_location("vsh", ROOT / "derivations" / "vertical_string_harmonic.py")
    m = importlib.util.module_from_spec(s)
    s.loader.exec_module(m)
    spec = m.problem
    ref = json.loads((ROOT / "tests" / "data" / "harmonic_second_order_reference.json").read_text())
    load = lambda text: eval(text, vars(sp))  # the srepr text of SymPy objects
    prm = {p.symbol.name: p.symbol for p in spec.parameters}
    T0, tau = sp.Symbol("T_0"), sp.Symbol("tau")
    length = 1 + spec.eps * prm["beta"] * sp.sin(sp.pi * T0 + prm["delta"] * tau)
    scales = SimpleNamespace(T0=T0, tau=tau)
    h = SimpleNamespace(
        k=load(ref["k"]), delta=load(ref["delta"]), chain1=tuple(load(e) for e in ref["chain1"]),
        P={int(s): load(e) for s, e in ref["P"].items()}, P_edge=load(ref["P_edge"]),
        c2={int(s): load(e) for s, e in ref["c2"].items()},
        c2_row1={int(s): load(e) for s, e in ref["c2_row1"].items()},
        c2_conj={int(s): load(e) for s, e in ref["c2_conj"].items()}, velocity=load(ref["velocity"]),
        orders_eq=SimpleNamespace(xi=load(ref["xi"]), scales=scales, length=length))
    return spec, h


@pytest.fixture(scope="module")
def hfield(records):
    """The runtime's HarmonicField of the stored records (lambdified once for the module)."""
    return field(*records)


def test_sine_coefficients_of_a_polynomial():
    """Trapezoid sine transform of xi(1 - xi) (odd extension C^1): s_n = 2(1 - (-1)^n)/(n pi)^3, up to the
    aliased coefficients s_{2L-n} + s_{2L+n} + ... <= 2 s_{2L-n} (plus round-off 1e-15)."""
    L = 1 << 12
    xi = np.arange(L + 1) / L
    s = H2.sine_coefficients(xi * (1 - xi), L // 2)
    n = np.arange(1, L // 2 + 1)
    exact = 2 * (1 - (-1.0) ** n) / (n * np.pi) ** 3
    alias = 2 * 4 / ((2 * L - n) * np.pi) ** 3
    assert np.all(np.abs(s - exact) <= alias + 1e-15)


def test_tail_sum_closed_form():
    """E(zeta) = sum zeta^n/(n(n+1)) = 1 + (1 - zeta) log(1 - zeta)/zeta on and inside the circle: against the
    partial sum to N = 4e5, whose tail is at most 2/(N (N + 1) |1 - zeta|) (Abel summation)."""
    N = 400000
    n = np.arange(1, N + 1, dtype=float)
    for z in (np.exp(0.3j), np.exp(2.0j), -1.0, 0.5 + 0.3j, 0.0):
        direct = np.sum(z ** n / (n * (n + 1)))
        assert abs(H2._tail_sum(np.array(z)) - direct) < 2 / (N * (N + 1.0) * abs(1 - z)) + 1e-13
    assert H2._tail_sum(np.array(1.0 + 0j)) == 1.0


def test_table_against_its_series():
    """The table of Im S_B (FFT + closed tail, E exact near zeta = +-1) against the direct sum of R_n e^{in Theta}
    plus c_e E(zeta) + c_o E(-zeta), at random angles and on the cells around the logarithmic points; the
    error stays below the stated bound, and the bound below 1e-6."""
    M = 1 << 12
    rng = np.random.default_rng(3)
    n = np.arange(1, M + 1)
    R = (rng.normal(size=M) + 1j * rng.normal(size=M)) / n**3
    ce, co = 0.3 - 0.2j, -1j
    tab = H2.FreeWaveTable(R, ce, co)
    h = 2 * np.pi / tab.Q
    Th = np.concatenate([rng.uniform(-20, 20, 60), np.linspace(-80 * h, 80 * h, 41),
                         np.pi + np.linspace(-80 * h, 80 * h, 41), [0.0, np.pi, 2 * np.pi]])
    z = np.exp(1j * Th)
    direct = np.array([np.sum(R * zz ** n) for zz in z]) + ce * H2._tail_sum(z) + co * H2._tail_sum(-z)
    err = np.max(np.abs(tab(Th) - direct.imag))
    assert err <= tab.bound() and tab.bound() < 1e-5      # M = 2^12 here
    padded = H2.FreeWaveTable(np.concatenate([R, np.zeros(H2.FREE_MODES - M)]), ce, co)
    assert padded.bound() < 3e-6                            # the runtime's M


def test_free_wave_data_against_the_prototype(records, hfield):
    """B_n(0) of the runtime (trapezoid FFT of G, H; 1/(n(n+1)) tail) equals the prototype's Gauss-quadrature
    projections, n <= 96, multi-mode data with b != 0, to 1e-12 (a = (1, 0.3): with a = (1, 0.5) the data's
    slope at the car end vanishes, and with it the kink)."""
    spec, h = records
    v = _vals(3.0)
    a, b = np.array([1.0, 0.3]), np.array([0.0, 0.0, 2.0])
    nb = soc._Numbers(spec, h, v)
    *_, A0, B0 = soc._system(nb, a, b, 96)
    hf = hfield
    G, H = hf.free_data(A0[:3], 0.04, v)
    R, ce, co = H2.free_wave_data(G, H, H2.FREE_MODES)
    n = np.arange(1, H2.FREE_MODES + 1)
    B = R + (ce + co * (-1.0) ** n) / (n * (n + 1))
    assert np.max(np.abs(B[:96] - B0)) < 1e-12
    assert abs(ce) < 1e-14 and abs(co) > 0.1       # H(0) = 0, H(1) != 0: the kink starts at the car end


def test_moebius_sum_of_free_waves_equals_the_truncated_chain(hfield):
    """The free waves by the Möbius mode sum (table of B_n, n <= 24) equal sum_k 2 Re[B^h_k e^{ik phi}] sin(k pi xi)
    with B^h = exp(tau M_1) B(0) on 320 modes (the elliptic flow keeps them there), at alpha = 3 on t <= 1/eps,
    on a tensor grid and at scattered points, to twice the table's error bound (a table of 2^18 points here:
    below 1e-7)."""
    v = _vals(3.0)
    hf = hfield
    eps = 0.05
    rng = np.random.default_rng(1)
    B = np.zeros(1 << 17, complex)
    B[:24] = (rng.normal(size=24) + 1j * rng.normal(size=24)) / np.arange(1, 25) ** 2
    tab = H2.FreeWaveTable(B, 0j, 0j)
    tol = 2 * tab.bound() + 1e-12           # the table's linear interpolation, twice
    assert tol < 1e-7
    t = np.linspace(0, 1 / eps, 37)
    xi = np.linspace(0, 1, 11)
    N = 320
    M, K = hf.matrices(N, eps, v, 1)
    C0 = np.zeros(N, complex)
    C0[:24] = B[:24]
    C = H2.TruncatedChain(M, K, C0, "u")(eps * t)
    assert np.max(np.abs(C[-40:])) < 1e-13          # the truncation holds
    k = np.arange(1, N + 1)
    phi = v["delta"] * eps * t + np.pi * t
    chain = np.sin(np.pi * xi[:, None] * k[None, :]) @ (2 * np.real(C * np.exp(1j * np.outer(k, phi))))
    mob = hf._mobius(eps * t, t, eps, v)
    grid = hf._free(tab, [m[None, :] for m in mob], xi[:, None])
    assert np.max(np.abs(grid - chain)) < tol
    ti, xj = rng.integers(0, t.size, 50), rng.integers(0, xi.size, 50)
    pts = hf._free(tab, [m[ti] for m in mob], xi[xj])
    assert np.max(np.abs(pts - chain[xj, ti])) < tol


def test_field_equals_the_prototype_with_the_same_free_waves(records, monkeypatch):
    """The whole order-2 field (truncated part, w_1's particular part, free waves) equals the prototype evaluator
    on 128 modes (modes=128) when both carry the free waves n <= 40 only (the prototype truncates them, the
    runtime sums them all; here both the same), alpha = 3, multi-mode data, to 1e-10 plus the free-wave
    table's error bound (u.free_bound) on 0 <= t <= 4; order 1
    likewise; modes=None within the truncation tolerance TRUNCATION eps^2 sum|A_k(0)| of it."""
    spec, h = records
    v = _vals(3.0)
    a, b = [1.0, 0.5], [0.0, 0.0, 2.0]
    keep = 40
    system = soc._system

    def truncated_free(nb, a_, b_, N):
        M1, M2, K2, A0, B0 = system(nb, a_, b_, N)
        return M1, M2, K2, A0, np.where(np.arange(N) < keep, B0, 0)

    monkeypatch.setattr(soc, "_system", truncated_free)
    proto = soc.evaluator(spec, h, v, a, b, modes=128)
    u = evaluator(spec, h, v, a, b, modes=128)
    auto = evaluator(spec, h, v, a, b)
    free_data = H2.free_wave_data

    def truncated_data(G, H, count):
        R, ce, co = free_data(G, H, count)
        n = np.arange(1, count + 1)
        B = R + (ce + co * (-1.0) ** n) / (n * (n + 1))
        return np.where(n <= keep, B, 0), 0j, 0j

    monkeypatch.setattr(H2, "free_wave_data", truncated_data)
    monkeypatch.setattr(H2, "ANGLE_TAIL", 1e-13)         # the tensor path's angles as exact as the scattered path's
    eps = 0.04
    t = np.linspace(0, 4.0, 41)
    xi = np.linspace(0, 1, 13)
    x = _positions(xi, t, eps, v)
    tol = H2.TRUNCATION * eps**2 * (0.5 + 0.25 + 2 / (3 * np.pi))      # sum |A_k(0)|
    for order in (1, 2):
        mine = u(x, t[:, None], eps, order=order)
        table = u.free_bound if order == 2 else 0.0           # the free-wave table's bound (eps-scaled)
        assert order == 1 or 0 < table < 5e-7
        assert np.max(np.abs(mine - proto(x, t[:, None], eps, order=order))) < 1e-10 + table, order
        # modes=None: N from the convergence check, the modes beyond its tolerance dropped
        assert np.max(np.abs(auto(x, t[:, None], eps, order=order) - mine)) <= tol, order
    # scattered points (no tensor grid): the same numbers
    pts = u(x.ravel()[::7], np.broadcast_to(t[:, None], x.shape).ravel()[::7], eps)
    assert np.max(np.abs(pts - u(x, t[:, None], eps).ravel()[::7])) < 1e-12


def test_refusals(hfield):
    """Inside the band, non-finite input (also in a parameter array), x outside the domain, too few modes:
    refused by name."""
    hf = hfield
    v = _vals(3.0)
    x, t = np.array([0.3]), np.array([1.0])
    with pytest.raises(ValueError, match="inside the band"):
        hf(x, t, 0.04, _vals(1.0), [1.0], [0.0], None, (1,))
    with pytest.raises(ValueError, match="finite"):
        hf(x, t, 0.04, {**v, "beta": np.array([1.0, np.nan])}, [1.0], [0.0], None, (2,))
    with pytest.raises(ValueError, match="finite"):
        hf(np.array([np.nan]), t, 0.04, v, [1.0], [0.0], None, (1,))
    with pytest.raises(ValueError, match="finite"):
        hf(x, t, 0.04, v, [np.inf], [0.0], None, (1,))
    with pytest.raises(ValueError, match="domain"):
        hf(np.array([1.5]), t, 0.04, v, [1.0], [0.0], None, (1,))
    with pytest.raises(ValueError, match="fewer than"):
        hf(x, t, 0.04, v, [1.0, 0.0, 1.0], [0.0], 2, (1,))
    with pytest.raises(ValueError, match="order"):
        hf(x, t, 0.04, v, [1.0], [0.0], None, (1,), order=3)


def test_beta_zero_is_outside_the_band(hfield):
    """beta = 0 (no length oscillation): the chain's alpha = (4 delta + pi mu)/(2 pi |beta|) divides by zero;
    the runtime takes |alpha| = inf (outside the band), so order 2 gives a finite value within O(eps) of order 1
    (no bare ZeroDivisionError)."""
    p = {"beta": 0.0, "mu": 1.0, "delta": 1.0, "gamma": 0.0}
    x, t = np.array([0.3]), np.array([1.0])
    diff = {}
    for eps in (0.02, 0.01):
        one = hfield(x, t, eps, p, [1.0], [0.0], None, (1,), order=1)
        two = hfield(x, t, eps, p, [1.0], [0.0], None, (1,), order=2)
        assert np.all(np.isfinite(two))
        diff[eps] = abs(float(two[0] - one[0]))
        assert 0 < diff[eps] < 0.35 * eps
    assert 0.4 < diff[0.01] / diff[0.02] < 0.6


def test_modes_refused_by_name(hfield):
    """modes= is checked as at order 1 (None or a positive int; not a bool, float, string, zero or negative),
    and an explicit modes above MAX_MODES is refused before the N^2 chain is allocated."""
    v = _vals(3.0)
    x, t = np.array([0.3]), np.array([1.0])
    for bad in (2.5, True, "x", 0, -3, [4]):
        with pytest.raises(ValueError, match="modes must be None or a positive int"):
            hfield(x, t, 0.02, v, [1.0], [0.0], bad, (1,))
    for order in (1, 2):
        with pytest.raises(ValueError, match=f"more than MAX_MODES = {H2.MAX_MODES}"):
            hfield(x, t, 0.02, v, [1.0], [0.0], 10**6, (1,), order=order)
    assert np.isfinite(hfield(x, t, 0.02, v, [1.0], [0.0], np.int64(8), (1,))[0])


def test_generated_first_order_functions_plug_in(hfield):
    """The generated module's printed first-order functions (l(t), the chain's Möbius numbers, A_k(0), the
    parameter refusals; some without gamma in their signature) give the same field as the records' (the API
    of /work/notes/harmonic2_api.md), to 1e-12."""
    import generated.vertical_string_harmonic as gen

    v = _vals(3.0)
    hf = hfield
    plugged = H2.HarmonicField(
        "u", length=gen._u_length, chain=gen._amplitudes_chain, initial=gen._amplitudes_initial,
        first=hf.first, second=hf.second, row1=hf.row1, conj1=hf.conj1, particular=hf.particular, edge=hf.edge,
        velocity=hf.velocity, detuning="delta", alpha=lambda eps, beta, mu, delta: gen.alpha(beta, mu, delta),
        refuse=gen._u_refuse)
    eps = 0.04
    t = np.linspace(0, 1 / eps, 23)
    xi = np.linspace(0, 1, 9)
    x = xi[None, :] * gen._u_length(t, eps, **v)[:, None]
    a, b = [1.0, 0.3], [0.0, 0.0, 2.0]
    one = hf(x, t[:, None] + 0 * x, eps, v, a, b, None, x.shape)
    two = plugged(x, t[:, None] + 0 * x, eps, v, a, b, None, x.shape)
    assert np.max(np.abs(one - two)) < 1e-12
    with pytest.raises(ValueError, match="beta must be >= 0"):
        plugged(x, t[:, None] + 0 * x, eps, {**v, "beta": -1.0}, a, b, None, x.shape)


def test_parameter_arrays(hfield):
    """Parameter arrays broadcasting with x, t: each point gets the field of its own parameter values (modes=64
    fixed: with modes=None the truncation is chosen per group of points, within its tolerance)."""
    hf = hfield
    v = _vals(3.0)
    x, t = np.array([[0.2], [0.5]]), np.array([[1.0, 7.0, 20.0]])
    mu = np.array([[1.0, 1.2, 1.0]])
    got = hf(x, t, 0.04, {**v, "mu": mu}, [1.0, 0.3], [0.0], 64, (2, 3))
    for j in range(3):
        one = hf(x[:, 0], np.full(2, t[0, j]), 0.04, {**v, "mu": float(mu[0, j])}, [1.0, 0.3], [0.0], 64, (2,))
        assert np.max(np.abs(got[:, j] - one)) < 1e-13


def test_atan_small():
    """The arithmetic atan of the free waves' Möbius angles (half-angle steps, then the Taylor series) equals
    numpy's to 4e-13 times 2^steps/4 on |t| <= tan(2^steps pi/16), steps = 0..3."""
    for steps in range(4):
        top = np.tan(2.0**steps * np.pi / 16)
        t = np.linspace(-top, top, 20001)
        err = np.max(np.abs(H2._atan_small(t.copy(), steps) - np.arctan(t)))
        assert err < 4e-13 * max(1, 2**steps / 4)


def test_structured_decomposition_equals_the_dense_one(hfield, monkeypatch):
    """TruncatedChain: the structured decomposition (one real eigh of the sqrt(k)-weighted chain, the secular
    equation of row 1's conj(C_1), on the eigenvectors with mode-1 content) gives the same C(tau) as the dense eig
    of the 2N real form, to 1e-12 of max|C(0)|, at order 1 and 2, with gamma != 0 and near the band edge; a chain it does not fit (a damped
    diagonal: not skew-Hermitian in any weighting; a conjugate coupling beyond C_1) takes the dense path."""
    N, taus = 160, np.linspace(0.0, 1.0, 97)
    C0 = np.zeros(N, complex)
    C0[:8] = (1.0 + 0.3j) / np.arange(1, 9) ** 2
    dense = {}

    def both(M, K):
        tc = H2.TruncatedChain(M, K, C0, "u")
        with monkeypatch.context() as m:
            m.setattr(H2, "_structured", lambda *a: None)
            td = H2.TruncatedChain(M, K, C0, "u")
        assert td.method == "dense"
        return tc, float(np.max(np.abs(tc(taus, rows=120) - td(taus, rows=120))))

    for alpha, gamma, order in ((3.0, 0.0, 1), (3.0, 0.0, 2), (3.0, 0.7, 2), (-2.6, 0.0, 2)):
        M, K = hfield.matrices(N, 0.04, {**_vals(alpha), "gamma": gamma}, order)
        assert order == 1 or K[0, 0] != 0
        tc, err = both(M, K)
        assert tc.method == "structured" and err < 1e-12, (alpha, gamma, order, err)
        assert order == 1 or 0 < tc._S.size < N // 2      # the secular parts on the eigenvectors with mode-1 content
        dense[(alpha, gamma, order)] = (M, K)
    M, K = dense[(3.0, 0.0, 2)]
    damped = M - 0.1 * np.eye(N)
    K2 = K.copy()
    K2[0, 1] = 0.01j
    for M_, K_ in ((damped, K), (M, K2)):
        tc, err = both(M_, K_)
        assert tc.method == "dense" and err == 0.0


def test_blocks_of_the_truncated_chain_equal_its_parts(hfield, monkeypatch):
    """TruncatedChain.blocks (consecutive blocks of times: one table e^{lam r h} for every block of a uniform grid,
    the mode-1 parts in the same product) gives parts(taus[block]) to 1e-13 of max|C|, on uniform and scattered
    times, for the structured and the dense decomposition; the banded chain is the dense matrices' chain."""
    N = 96
    C0 = np.zeros(N, complex)
    C0[:6] = (1.0 + 0.3j) / np.arange(1, 7) ** 2
    band = hfield.banded(N, 0.04, {**_vals(3.0), "gamma": 0.7}, 2)
    M, K = hfield.matrices(N, 0.04, {**_vals(3.0), "gamma": 0.7}, 2)
    tc = H2.TruncatedChain(band, None, C0, "u")
    assert np.array_equal(band.dense()[0], M) and np.array_equal(band.dense()[1], K)
    assert tc.method == "structured" and np.array_equal(H2.TruncatedChain(M, K, C0, "u").lam, tc.lam)
    with monkeypatch.context() as m:
        m.setattr(H2, "_structured", lambda *a: None)
        td = H2.TruncatedChain(M, K, C0, "u")
    uniform = np.linspace(0.0, 1.0, 301)
    scattered = np.sort(np.random.default_rng(4).uniform(0.0, 1.0, 301))
    for chain in (tc, td):
        for taus in (uniform, scattered):
            part = chain.blocks(taus, 70, 64)
            for r in range(0, taus.size, 64):
                sl = slice(r, min(r + 64, taus.size))
                f, X, Y = part(sl)
                f0, X0, Y0 = chain.parts(taus[sl], rows=70)
                scale = np.max(np.abs(f0[:, None] * (X0 + 1j * Y0)))
                assert np.max(np.abs(f[:, None] * (X + 1j * Y) - f0[:, None] * (X0 + 1j * Y0))) <= 1e-13 * scale


def test_trig_tables_by_products_equal_sin_and_cos():
    """_trig_table: sin(w k xi), cos(w k xi) of consecutive modes from the products e^{i w m b xi} e^{i w j xi}
    equal numpy's sin and cos to 4 ulp of the largest argument w k xi (modes up to 1000, w = pi and 2.5: each
    value is determined only to the rounding of its argument), the same numbers for a mode in any block
    (exactly), and other modes (not consecutive integers, few) by sin and cos themselves."""
    xs = np.linspace(0.0, 1.0, 37)
    for w in (np.pi, 2.5):
        kb = np.arange(1.0, 1001.0)
        s, c = H2._trig_table(w, kb, xs)
        ang = np.multiply.outer(w * kb, xs)
        ulp = 4 * np.spacing(np.max(ang))
        assert np.max(np.abs(s - np.sin(ang))) < ulp and np.max(np.abs(c - np.cos(ang))) < ulp
        assert np.max(np.abs(s[:50] - np.sin(ang[:50]))) < 4 * np.spacing(np.max(ang[:50]))
        s2, c2 = H2._trig_table(w, kb[333:377], xs)
        assert np.array_equal(s2, s[333:377]) and np.array_equal(c2, c[333:377])
    odd = np.array([1.0, 2.5, 4.0, 7.0] * 5)
    s, c = H2._trig_table(np.pi, odd, xs)
    assert np.array_equal(s, np.sin(np.multiply.outer(np.pi * odd, xs)))


def test_exp_table_on_uniform_grids():
    """exp_table: c_j e^{lam_j tau} by coarse x fine products on a uniform grid equals the direct exponential
    to 1e-13 (|lam tau| up to 2e3), also with Re lam != 0; a non-uniform grid takes the direct path."""
    rng = np.random.default_rng(5)
    lam = 1j * rng.uniform(-2000, 2000, 40) + np.r_[np.zeros(39), -0.3]
    c = rng.normal(size=40) + 1j * rng.normal(size=40)
    for taus in (np.linspace(0.0, 1.0, 2000), np.linspace(0.25, 0.75, 77), np.sort(rng.uniform(0, 1, 300))):
        direct = c[:, None] * np.exp(np.outer(lam, taus))
        assert np.max(np.abs(H2.exp_table(lam, c, taus) - direct)) < 1e-13 * np.max(np.abs(c)) * 2e3


def test_free_data_upsampled_equals_the_direct_evaluation(hfield):
    """free_data: G and H upsampled from the coarse grid equal their direct evaluation on the whole grid to 1e-13
    of their largest value, for data in 1, 3 and 32 modes (gamma != 0 too)."""
    L = 2 * H2.FREE_MODES
    xi = np.arange(L + 1) / L
    for a0, gamma in ((np.array([0.5 + 0j]), 0.0), (np.array([0.5, 0.25, -1j / (3 * np.pi)]), 0.7),
                      ((0.5 / np.arange(1, 33) ** 2).astype(complex), 0.0)):
        v = {**_vals(3.0), "gamma": gamma}
        assert H2._coarse_grid(a0.size, L) < L
        G, H = hfield.free_data(a0, 0.02, v)
        Gd, Hd = hfield._free_fields(a0, 0.02, v, xi)
        Gd[0] = Gd[-1] = 0.0
        scale = max(np.max(np.abs(Gd)), np.max(np.abs(Hd)))
        assert max(np.max(np.abs(G - Gd)), np.max(np.abs(H - Hd))) < 1e-13 * scale


def _random_table(seed: int) -> H2.FreeWaveTable:
    """A free-wave table of random data in 20 modes (decaying as 1/k^2), with both closed tails present."""
    rng = np.random.default_rng(seed)
    B = np.zeros(1 << 12, complex)
    B[:20] = (rng.normal(size=20) + 1j * rng.normal(size=20)) / np.arange(1, 21) ** 2
    return H2.FreeWaveTable(B, 0.1j, -0.2j)


# references for the tensor path's free waves (the runtime sums the angles in table cells by _cell_rows and looks
# both up at once by FreeWaveTable.difference): the angle series summed apart, the cells summed per block, and the
# two lookups one after the other


def _free_series(table, ac, bs, base, xs):
    """``HarmonicField._free`` on a tensor grid (times with the angles ``base``, positions ``xs``) with the Möbius
    angles from the series of ``_atan_series`` (``ac``, ``bs``: its two sums, not modified):
    ``Theta_+- = base +- pi xi + 2 (ac -+ bs)``."""
    scale = table.Q / (2 * np.pi)
    rot = (base * scale)[:, None]
    half = (xs * (np.pi * scale))[None, :]
    plus = ac - bs
    plus *= 2 * scale
    plus += rot
    plus += half
    out = table.at_cells(plus)
    minus = ac + bs
    minus *= 2 * scale
    minus += rot
    minus -= half
    out -= table.at_cells(minus)
    return out


def _angle_sums(mob, sl: slice, series) -> tuple[np.ndarray, np.ndarray]:
    """``(sum_m Im W_m cos(m pi xi), sum_m Re W_m sin(m pi xi))`` of :func:`_atan_series` at the times ``sl``:
    ``(times, positions)`` twice."""
    M, cosb, sinb = series
    z = -(mob[1][sl] + 1j * mob[2][sl]) / mob[0][sl]            # -rho e^{i psi}
    W = H2._powers(z, M)
    W /= -np.arange(1.0, M + 1)[:, None]                        # (-1)^{m+1} (rho e^{i psi})^m/m
    W[np.abs(W) < 1e-30] = 0                      # no subnormal numbers in the products (rho ~ 0 near tau = 0)
    return np.ascontiguousarray(W.imag.T) @ cosb, np.ascontiguousarray(W.real.T) @ sinb


def _cell_sums(mob, sl: slice, cells) -> tuple[np.ndarray, np.ndarray]:
    """``(U, V)`` at the times ``sl``, ``(times, positions)`` in table cells: ``U = rot + 2 scale sum_m Im W_m cos(m pi
    xi)``, ``V = 2 scale sum_m Re W_m sin(m pi xi) - scale pi xi`` (:func:`_angle_sums`, one matrix product each), so
    that ``Theta_+ = U - V`` and ``Theta_- = U + V`` (:func:`_free_series`).  ``|W_m| < 1e-30`` set to
    zero (only where ``min |z|^M`` is that small)."""
    M, cu, sv, rot = cells
    z = -(mob[1][sl] + 1j * mob[2][sl]) / mob[0][sl]            # -rho e^{i psi}
    W = H2._powers(z, M)                           # z^m; W_m = -z^m/m, the -1/m in cu and sv (_cell_series)
    if z.size and float(np.min(np.abs(z))) ** M < 1e-30:
        m = np.arange(1.0, M + 1)[:, None]
        W[np.abs(W) < 1e-30 * m] = 0              # no subnormal numbers in the products (rho ~ 0 near tau = 0)
    n = W.shape[1]
    A = np.empty((n, M + 1))
    A[:, :M] = W.imag.T
    A[:, M] = rot[sl]
    U = A @ cu
    A[:, :M] = W.real.T
    A[:, M] = 1.0
    return U, A @ sv


def _free_cells(table: H2.FreeWaveTable, U: np.ndarray, V: np.ndarray) -> np.ndarray:
    """``Im[S_B(e^{i Theta_+}) - S_B(e^{i Theta_-})]`` from the cells ``Theta_+- = U -+ V`` of :func:`_cell_sums`."""
    cells = U - V
    out = table.at_cells(cells)
    np.add(U, V, out=cells)
    out -= table.at_cells(cells)
    return out


def test_free_waves_by_the_angle_series_equal_the_elementwise_atan(hfield):
    """On a tensor grid the free waves' Möbius angles come from the harmonic series of arg(1 + rho e^{ix})
    (_atan_series); they equal the elementwise arithmetic atan (_free) to 1e-11, at alpha = 3 and near the band
    edge (rho up to 0.76); a rho too close to 1 for the series' limit returns None."""
    tab = _random_table(2)
    xs = np.linspace(0.0, 1.0, 33)
    for alpha in (3.0, -2.6):
        v, eps = _vals(alpha), 0.02
        tu = np.linspace(0.0, 1 / eps, 211)
        mob = hfield._mobius(eps * tu, tu, eps, v)
        ac, bs = _angle_sums(mob, slice(0, tu.size), H2._atan_series(mob, xs))
        got = _free_series(tab, ac, bs, mob[3], xs)
        want = hfield._free(tab, [m[:, None] for m in mob], xs[None, :])
        assert np.max(np.abs(got - want)) < 1e-11
    assert H2._atan_series(mob, xs, limit=10) is None


def test_free_waves_in_table_cells_equal_the_angle_series(hfield):
    """The tensor path's free waves from the angles summed directly in table cells (_cell_series, _cell_sums:
    the rotation and pi xi as one more harmonic row, the rotation reduced mod Q) equal _free_series on the angle
    sums to 1e-12 of their size, at alpha = 3 and near the band edge, with both closed tails present."""
    tab = _random_table(3)
    xs = np.linspace(0.0, 1.0, 33)
    for alpha in (3.0, -2.6):
        v, eps = _vals(alpha), 0.02
        tu = np.linspace(0.0, 1 / eps, 211)
        mob = hfield._mobius(eps * tu, tu, eps, v)
        series = H2._atan_series(mob, xs)
        sl = slice(17, 190)
        want = _free_series(tab, *_angle_sums(mob, sl, series), mob[3][sl], xs)
        cells = H2._cell_series(series, tab, mob[3], xs)
        U, V = _cell_sums(mob, sl, cells)
        AU, AV = H2._cell_rows(mob, cells)             # the left factors at every time: the same sums
        assert np.array_equal(AU[sl] @ cells[1], U) and np.array_equal(AV[sl] @ cells[2], V)
        AW, _ = H2._cell_rows(mob, cells, slice(10, 200))  # a window of times: its rows
        assert np.array_equal(AW, AU[10:200])
        got = _free_cells(tab, U, V)
        assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))
        work = tab.workspace(U.size)                   # both lookups at once, in reused buffers: the same numbers
        assert np.array_equal(tab.difference(U, V, work), got)
        assert np.min(U - np.abs(V)) > tab.Q / 2         # the cells are positive: truncation is the floor
        assert np.array_equal(tab.difference(U, V, work, positive=True), got)


def test_modal_groups_equal_the_sum_over_shifts(hfield, monkeypatch):
    """The modal sum grouped by its time factors (_modal_groups: re, im, re cos, im sin, im cos, re sin against sums
    and differences of the shifted rows) equals sum_{k,s} 2 Re[R_k e^{i s phi} (delta_{s0} sin(k pi xi) + eps
    P_{k,s}(xi))] summed directly from the complex P_{k,s} (with the edge P_{1,-1}), for random R_k and phi, to
    1e-13; from the parts in the trigonometric tables (``tables``), from the printed real and imaginary parts
    (``parts``) and from the complex P_{k,s} alike, in blocks of modes of any size; imaginary P_{k,+-1} and real
    P_{k,0} leave three groups."""
    assert hfield.parts is not None and hfield.tables is not None
    rng = np.random.default_rng(5)
    kk, xs, eps = np.arange(1.0, 41), np.linspace(0.0, 1.0, 23), 0.03
    R = rng.normal(size=(kk.size, 9)) + 1j * rng.normal(size=(kk.size, 9))
    phi = rng.uniform(0, 2 * np.pi, 9)
    re, im, cs, sn = R.real, R.imag, np.cos(phi), np.sin(phi)
    for gamma in (0.0, 0.7):
        v = {**_vals(3.0), "gamma": gamma}
        P = hfield._particular(kk, xs[None, :], eps, v)
        want = sum(2 * np.real((R * np.exp(1j * s * phi)[None, :]).T @ ((s == 0) * np.sin(np.pi * kk[:, None] * xs)
                                                                         + eps * Ps)) for s, Ps in zip((-1, 0, 1), P))
        for tables, parts in ((hfield.tables, hfield.parts), (None, hfield.parts), (None, None)):
            monkeypatch.setattr(H2, "PARTICULAR_BLOCK", 7 * xs.size)
            monkeypatch.setattr(hfield, "parts", parts)
            monkeypatch.setattr(hfield, "tables", tables)
            groups, G = hfield._modal_groups(kk, xs, eps, v, 2)
            monkeypatch.undo()
            assert groups == [(0, None), (1, 0), (0, 1)]
            got = sum(((re, im)[part] * (1.0 if f is None else (cs, sn)[f])).T @ G[g * kk.size:(g + 1) * kk.size]
                      for g, (part, f) in enumerate(groups))
            assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want))


def test_modal_groups_of_a_part_live_from_a_later_block_of_modes(hfield, monkeypatch):
    """A part of P_{k,s} that vanishes on the first block of modes only (here an added Re P_{k,1} for k > 20) gets its
    group's rows when it appears (zeros before): the grouped sum is still the sum over shifts."""
    rng = np.random.default_rng(6)
    kk, xs, eps = np.arange(1.0, 41), np.linspace(0.0, 1.0, 23), 0.03
    v = _vals(3.0) | {"gamma": 0.0}
    real_parts = hfield.parts

    def parts(k, xi, eps, **q):
        out = list(real_parts(k, xi, eps, **q))
        out[4] = np.where(k > 20, 0.01 * k * xi * (1 - xi), 0.0) + 0 * xi
        return tuple(out)

    monkeypatch.setattr(hfield, "parts", parts)
    monkeypatch.setattr(hfield, "tables", None)          # the parts above, not the tables'
    monkeypatch.setattr(H2, "PARTICULAR_BLOCK", 8 * xs.size)
    groups, G = hfield._modal_groups(kk, xs, eps, v, 2)
    assert groups == [(0, None), (1, 0), (0, 1), (0, 0), (1, 1)]
    V = [np.broadcast_to(np.asarray(x, float), (kk.size, xs.size)) for x in parts(kk[:, None], xs[None, :], eps, **v)]
    edge = np.asarray(hfield.edge(xs, eps, **v), complex)
    P = [V[0] + 1j * V[1], V[2] + 1j * V[3], V[4] + 1j * V[5]]
    P[0] = P[0].copy()
    P[0][0] = edge
    R = rng.normal(size=(kk.size, 9)) + 1j * rng.normal(size=(kk.size, 9))
    phi = rng.uniform(0, 2 * np.pi, 9)
    want = sum(2 * np.real((R * np.exp(1j * s * phi)[None, :]).T @ ((s == 0) * np.sin(np.pi * kk[:, None] * xs)
                                                                     + eps * Ps)) for s, Ps in zip((-1, 0, 1), P))
    re, im, cs, sn = R.real, R.imag, np.cos(phi), np.sin(phi)
    got = sum(((re, im)[part] * (1.0 if f is None else (cs, sn)[f])).T @ G[g * kk.size:(g + 1) * kk.size]
              for g, (part, f) in enumerate(groups))
    assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want))


def test_parts_from_the_trigonometric_tables_equal_the_printed_parts(records, hfield):
    """The parts of P_{k,s} from the two tables sin(k pi xi), cos(k pi xi) (trig_tables; as the generated module)
    give the field of the parts printed with their own sines and cosines, to 1e-13 (order 2, tensor grid and
    scattered points, gamma != 0 for the 1/(4k -+ 2) terms); the shipped module has the tables."""
    import generated.vertical_string_harmonic as shipped

    assert shipped._u2_model.tables is not None and shipped._u2_model.table_w == np.pi
    assert hfield.tables is not None and hfield.table_w == np.pi
    plain = field(*records, tables=False)
    assert plain.tables is None
    v, eps = {**_vals(3.0), "gamma": 0.4}, 0.02
    t = np.linspace(0.0, 1 / eps, 90)
    x = _positions(np.linspace(0.0, 1.0, 41), t, eps, v)
    T = t[:, None] + 0 * x
    a, b = 1.0 / np.arange(1, 7) ** 2, [0.0, 0.3]
    got, ref = (f(x, T, eps, v, a, b, None, x.shape) for f in (hfield, plain))
    assert np.max(np.abs(got - ref)) <= 1e-13 * np.max(np.abs(ref))
    got, ref = (f(x.ravel()[::5], T.ravel()[::5], eps, v, a, b, None, (x.size + 4) // 5) for f in (hfield, plain))
    assert np.max(np.abs(got - ref)) <= 1e-13 * np.max(np.abs(ref))


def test_free_wave_fields_from_the_parts_equal_the_complex_ones(hfield, monkeypatch):
    """G and H of the free-wave data (_free_fields) from the real and imaginary parts of P_{k,s} (matrix-vector
    sums over the modes; from the trigonometric tables and from the printed parts) equal those from the complex
    P_{k,s}, for complex initial amplitudes, to 1e-13."""
    v = {**_vals(3.0), "gamma": 0.4}
    a0 = np.array([0.5 - 0.2j, 0.0, 0.3 + 0.1j, 0.1j])
    xi = np.linspace(-0.05, 1.05, 57)
    assert hfield.tables is not None
    got = hfield._free_fields(a0, 0.03, v, xi)                # from the trigonometric tables
    monkeypatch.setattr(hfield, "tables", None)
    printed = hfield._free_fields(a0, 0.03, v, xi)            # from the printed parts
    monkeypatch.setattr(hfield, "parts", None)
    want = hfield._free_fields(a0, 0.03, v, xi)
    for g, w in zip(printed, want):
        assert np.max(np.abs(g - w)) <= 1e-13 * np.max(np.abs(w))
    for g, w in zip(got, want):
        assert np.max(np.abs(g - w)) <= 1e-13 * np.max(np.abs(w))


def test_truncation_weights_of_later_modes_are_their_own(hfield, monkeypatch):
    """The truncation weights 2 (1 + eps sum_s max|P_{k,s}|) of modes start+1..N are the slice of those of 1..N
    (the edge P_{1,-1} replaces mode 1's P_{k,-1} only: the weights of the new modes of a doubling once took it
    for their first mode), from the tables, the printed parts and the complex P alike."""
    v = {**_vals(3.0), "gamma": 0.3}
    for tables, parts in ((hfield.tables, hfield.parts), (None, hfield.parts), (None, None)):
        monkeypatch.setattr(hfield, "parts", parts)
        monkeypatch.setattr(hfield, "tables", tables)
        whole = hfield._weights(120, 0.02, v, 2)
        assert np.array_equal(hfield._weights(120, 0.02, v, 2, start=40), whole[40:])
        assert whole[40] / 2 - 1 > 10 * (whole[0] / 2 - 1)   # |P_{41,s}| ~ 41 |P_{1,s}|: not the edge
    monkeypatch.undo()
    assert np.allclose(hfield._weights(120, 0.02, v, 2), whole, rtol=1e-14, atol=0)


def test_first_order_start_of_the_truncation_gives_the_doubling_s_field(hfield, monkeypatch):
    """The truncation's start from the first-order chain's exact amplitudes (_first_order_modes) passes the same
    test (modes above N - N/MARGIN below tol/4) at a smaller N than the doubling from max(64, 2 J + 16), keeps the
    same modes and gives its field to 1e-12 (the README's data in 32 modes at alpha = 3, eps = 0.02)."""
    v, eps = _vals(3.0), 0.02
    t = np.linspace(0, 1 / eps, 150)
    x = _positions(np.linspace(0, 1, 41), t, eps, v)
    T = t[:, None] + 0 * x
    a = 1.0 / np.arange(1, 33) ** 2
    got = hfield(x, T, eps, v, a, [0.0], None, x.shape)
    started = hfield.modes_used
    monkeypatch.setattr(H2.HarmonicField, "_first_order_modes", lambda self, *args: (0, args[-1]))
    want = hfield(x, T, eps, v, a, [0.0], None, x.shape)
    doubled = hfield.modes_used
    assert started[0] < doubled[0] and started[1] == doubled[1], (started, doubled)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


def test_blocks_of_times_give_the_same_field(hfield, monkeypatch):
    """The tensor-grid evaluation in blocks of times (TIME_BLOCK_BYTES), of points (FREE_BLOCK) and windows of the
    angle series (BLOCK_BYTES): small blocks give
    the field of one block to 1e-13, at both orders, with t along either axis."""
    v, eps = _vals(3.0), 0.04
    t = np.linspace(0.0, 1 / eps, 157)
    xi = np.linspace(0.0, 1.0, 19)
    x = _positions(xi, t, eps, v)
    a, b = [1.0, 0.3], [0.0, 0.0, 2.0]
    # the small BLOCK_BYTES below sends this grid to the scattered path (elementwise angles, 4e-13): the tensor
    # path's angle series as exact
    monkeypatch.setattr(H2, "ANGLE_TAIL", 1e-13)
    one = {o: hfield(x, t[:, None] + 0 * x, eps, v, a, b, None, x.shape, order=o) for o in (1, 2)}
    monkeypatch.setattr(H2, "TIME_BLOCK_BYTES", 1 << 15)
    monkeypatch.setattr(H2, "FREE_BLOCK", 100)
    monkeypatch.setattr(H2, "BLOCK_BYTES", 1 << 13)    # windows of the angle series' factors: several
    for o in (1, 2):
        assert np.max(np.abs(hfield(x, t[:, None] + 0 * x, eps, v, a, b, None, x.shape, order=o) - one[o])) < 1e-13
        assert np.max(np.abs(hfield(x.T, t[None, :] + 0 * x.T, eps, v, a, b, None, x.T.shape, order=o)
                             - one[o].T)) < 1e-13


def test_the_angle_series_tail_costs_what_the_bound_says(hfield, monkeypatch):
    """On a tensor grid the Möbius angles' series stops at the tail ANGLE_TAIL (1e-8 rad) unless the table's bound
    asks for less (FreeWaveTable.angle_error): the field then differs from the exact angles' (tail 1e-13) by a
    visible amount, within the series' share of free_bound, and that share is at most a quarter of the rest."""
    v, eps = _vals(3.0), 0.02
    t = np.linspace(0.0, 1 / eps, 300)
    xi = np.linspace(0.0, 1.0, 33)
    x = _positions(xi, t, eps, v)
    T = t[:, None] + 0 * x
    a, b = 1.0 / np.arange(1, 9) ** 2, [0.0]
    loose = hfield(x, T, eps, v, a, b, None, x.shape)
    bound = hfield.free_bound
    monkeypatch.setattr(H2, "ANGLE_TAIL", 1e-13)
    exact = hfield(x, T, eps, v, a, b, None, x.shape)
    table = hfield.free_bound                           # the table's own share (the series' is ~1e-13 of it here)
    share = bound - table
    assert 0 < share <= table / 4 * 1.001
    diff = np.max(np.abs(loose - exact))
    assert 1e-14 < diff <= share, (diff, share)


def test_angle_error_bounds_the_change_of_the_free_waves_and_is_not_loose():
    """FreeWaveTable.angle_error(delta) bounds |Im S_B(e^{i(Theta + d)}) - Im S_B(e^{i Theta})| for |d| <= delta, with
    S_B evaluated exactly (the closed tail E by _tail_sum, the R part by its sum): near the logarithmic points
    zeta = +-1 (the closed tail's log) the largest change is more than half the bound, and an R part alone
    (c_e = c_o = 0) changes by more than zero, so neither term can be dropped or scaled down unnoticed."""
    M = H2.FREE_MODES
    n = np.arange(1, 41)
    R = np.zeros(M, complex)
    R[:40] = (0.3 + 0.2j) / n**3
    zero = np.zeros(M, complex)
    # (R, c_e, c_o, the share of the bound the largest change must exceed): each log point alone (a real c: its
    # log is in Im E), the R part alone, all together
    for R_, ce_, co_, share in ((zero, 0.4 + 0j, 0j, 0.4), (zero, 0j, -0.3 + 0j, 0.4), (R, 0j, 0j, 1e-3),
                                (R, 0.4j, -0.25 + 0.1j, 1e-3)):
        tab = H2.FreeWaveTable(R_, ce_, co_)

        def exact(theta, R_=R_, ce_=ce_, co_=co_):
            z = np.exp(1j * theta)
            part = np.imag(np.exp(1j * np.outer(theta, n)) @ R_[:40])
            return part + np.imag(ce_ * H2._tail_sum(z) + co_ * H2._tail_sum(-z))

        for delta in (1e-6, 1e-3, 3e-2):
            worst = 0.0
            for center in (0.0, np.pi, 1.0):             # the log points zeta = 1, -1 and a smooth place
                th = center + delta * np.linspace(-1.0, 1.0, 41)
                d = delta * np.linspace(-1.0, 1.0, 41)
                change = np.abs(exact(np.add.outer(th, d).ravel()) - np.repeat(exact(th), d.size))
                worst = max(worst, float(np.max(change)))
            bound = tab.angle_error(delta)
            assert worst <= bound, (delta, worst, bound)
            assert worst > share * bound, (delta, worst, bound)


def test_data_of_any_size_give_the_scaled_field(hfield):
    """The field is linear in the data: data of size 1e-305 or 1e300 give the field of unit data times that
    size (the tolerances are relative; data below 1e-300 once met an absolute floor, review F2)."""
    v, eps = {**_vals(3.0), "gamma": 0.5}, 0.02
    t = np.linspace(0, 50, 40)
    x = _positions(np.linspace(0, 1, 9), t, eps, v)
    T = t[:, None] + 0 * x
    a, b = np.array([1.0, 0.5]), np.array([0.0, 0.0, 2.0])
    unit = hfield(x, T, eps, v, a, b, None, x.shape)
    for size in (1e-305, 1e-200, 1e300):
        got = hfield(x, T, eps, v, size * a, size * b, None, x.shape)
        assert np.max(np.abs(got / size - unit)) <= 1e-12 * np.max(np.abs(unit)), size


def test_tensor_grid_past_the_block_budget_goes_through_the_scattered_path(hfield, monkeypatch):
    """A tensor grid whose position x mode matrices would pass the block budget is evaluated point by point
    in blocks (memory bounded; review F1): the same field as the tensor path."""
    v, eps = _vals(3.0), 0.02
    t = np.linspace(0, 50, 24)
    x = _positions(np.linspace(0, 1, 33), t, eps, v)
    T = t[:, None] + 0 * x
    monkeypatch.setattr(H2, "ANGLE_TAIL", 1e-13)         # the tensor path's angles as exact as the scattered path's
    tensor = hfield(x, T, eps, v, [1.0, 0.5], [0.0], None, x.shape)
    monkeypatch.setattr(H2, "TENSOR_BYTES_PER_ENTRY", 1 << 40)
    lefts = []
    real_left = H2.HarmonicField._modal_groups
    monkeypatch.setattr(H2.HarmonicField, "_modal_groups", lambda self, *a: lefts.append(1) or real_left(self, *a))
    scattered = hfield(x, T, eps, v, [1.0, 0.5], [0.0], None, x.shape)
    assert not lefts                      # the tensor path's modal matrix was not built
    assert np.max(np.abs(scattered - tensor)) <= 1e-12 * np.max(np.abs(tensor))


@pytest.mark.parametrize("alpha, eps, J", [(2.5, 0.02, 1), (3.0, 0.005, 1), (3.0, 0.02, 32), (2.2, 0.04, 8)])
def test_the_truncation_margin_leaves_the_kept_modes_exact(hfield, alpha, eps, J):
    """The truncated chain (its modes above N - N/MARGIN below a quarter of the tolerance) gives the kept modes'
    amplitudes of the chain on 2N modes to 1e-3 of the tolerance TRUNCATION eps^2 sum|A_k(0)| (weighted as the
    tail, max over tau in [0, 1]; measured at most 3.4e-4 with MARGIN = 8, 1.7e-3 with 16): the truncation's error
    is the modes it drops, not the margin."""
    v = _vals(alpha)
    k = np.arange(1.0, J + 1)
    a0 = np.asarray(hfield.initial(k, 1 / k**2, 0 * k, eps, **v), dtype=complex)
    a0 /= np.max(np.abs(a0))
    taus = np.linspace(0.0, 1.0, 400)
    tc, n = hfield.truncated(a0, taus, eps, v, 2, None, False)
    N = hfield.modes_used[0]
    assert N - N // H2.MARGIN >= n
    C0 = np.zeros(2 * N, complex)
    C0[:J] = a0
    ref = H2.TruncatedChain(hfield.banded(2 * N, eps, v, 2), None, C0, "u")
    w = hfield._weights(n, eps, v, 2)
    err = np.max(np.sum(np.abs(tc(taus, rows=n) - ref(taus, rows=n)) * w[:, None], axis=0))
    tol = H2.TRUNCATION * eps**2 * np.sum(np.abs(a0))
    assert err <= 1e-3 * tol, (err, tol)


def test_the_growth_of_the_truncation_is_clamped_to_max_modes(hfield, monkeypatch):
    """Near the band edge (alpha = 2.2, eps = 0.02, a_k = 1/k^2 in 32 modes) the start predicted from the first
    order (~600 modes) may not pass the test; the truncation grows (by 1.25 after the prediction) and answers
    below MAX_MODES (review F9, F10).  With MAX_MODES = 400 the same input is refused only after N = 400 itself
    was tried (not a doubling past it); data with 2 J + 16 > MAX_MODES start at MAX_MODES, and data in more
    than MAX_MODES modes are refused by name before any chain is built (F11)."""
    v, eps = _vals(2.2), 0.02
    t = np.linspace(0, 1 / eps, 100)
    x = _positions(np.linspace(0, 1, 33), t, eps, v)
    T = t[:, None] + 0 * x
    a = 1.0 / np.arange(1, 33) ** 2
    built: list = []
    init = H2.TruncatedChain.__init__

    def record_n(self, banded, *args, **kwargs):
        init(self, banded, *args, **kwargs)
        built.append(self.N)

    monkeypatch.setattr(H2.TruncatedChain, "__init__", record_n)
    got = hfield(x, T, eps, v, a, [0.0], None, x.shape)
    assert np.all(np.isfinite(got)) and max(built) <= H2.MAX_MODES < 2 * built[0], built
    built.clear()
    monkeypatch.setattr(H2, "MAX_MODES", 400)
    with pytest.raises(ValueError, match="does not converge .* within 400 modes"):
        hfield(x, T, eps, v, a, [0.0], None, x.shape)
    assert built[-1] == 400 and max(built) == 400, built
    monkeypatch.setattr(H2, "MAX_MODES", 96)
    built.clear()
    short = t[t <= 2.0]
    hfield(_positions(np.linspace(0, 1, 9), short, eps, _vals(3.0)), short[:, None] + 0 * np.zeros((1, 9)), eps,
           _vals(3.0), 1.0 / np.arange(1, 48) ** 2, [0.0], None, (short.size, 9))
    assert built and max(built) <= 96, built
    with pytest.raises(ValueError, match="the data have 100 modes, more than MAX_MODES = 96"):
        hfield(x, T, eps, v, 1.0 / np.arange(1, 101) ** 2, [0.0], None, x.shape)
