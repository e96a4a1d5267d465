"""The exact infinite-chain solver (perturb.continuum.chain): structure, closed form, conserved quantity.

Textbook/paper statement used here (tests may state answers; the engine may not): for the vertical string
of harmonically varying length at Omega = pi + eps*delta, the first-order amplitude equations of the
modes sin(k pi xi) form the chain (our reconstruction of the paper's; c = pi*beta/2)

    dA_k/dtau = c (k+1) e^{-i delta tau} A_{k+1} - c (k-1) e^{i delta tau} A_{k-1} - i (pi mu/4) k A_k,

whose decisive parameter is alpha = (4 delta + pi mu)/(2 pi |beta|) (|alpha| <= 2: energy spreads over all
modes) and which conserves sum_k k |A_k|^2.
"""

from __future__ import annotations

import mpmath
import pytest
import sympy as sp

from perturb.continuum.chain import chain_block, solve_chain
from perturb.continuum.chain_numeric import kernel_function, kernel_mp
from perturb.errors import NoClosedFormError, UnsupportedError

k = sp.Symbol("k", integer=True, positive=True)
tau = sp.Symbol("tau", real=True)
beta, mu, delta = sp.symbols("beta mu delta", real=True)
c = sp.pi * beta / 2
STRING = (c * (k + 1) * sp.exp(-sp.I * delta * tau), -c * (k - 1) * sp.exp(sp.I * delta * tau),
          -sp.I * sp.pi * mu * k / 4)


@pytest.fixture(scope="module")
def string_chain():
    return solve_chain(*STRING, k, tau)


def test_string_chain_structure(string_chain):
    s = string_chain
    assert sp.simplify(s.gauge - sp.I * delta) == 0          # A_k = e^{i delta k tau} B_k
    assert s.shift == 1 and sp.simplify(s.scale - 1 / k) == 0  # B_k = C_k / k closes the half-chain
    assert sp.simplify(s.p_hat - c * k) == 0 and sp.simplify(s.q_hat + c * k) == 0
    assert s.nu == 2 and s.kappa == 0
    assert sp.simplify(s.alpha_squared - (4 * delta + sp.pi * mu) ** 2 / (4 * sp.pi**2 * beta**2)) == 0
    assert sp.simplify(s.alpha - (4 * delta + sp.pi * mu) / (2 * sp.pi * sp.Abs(beta))) == 0
    # lambda^2 = c^2 (1 - alpha^2/4): the discriminant of a(z) changes sign at |alpha| = 2
    assert sp.simplify(s.lam2 - c**2 * (1 - s.alpha_squared / 4)) == 0
    assert sp.simplify(s.discriminant - 4 * s.lam2) == 0
    assert sp.simplify(s.weights - k) == 0
    assert s.conserved == sp.Sum(k * sp.Abs(sp.Function("A")(k, tau)) ** 2, (k, 1, sp.oo))
    assert s.verify()
    titles = [st.title for st in s.derivation]
    assert "Gauge transformation" in titles and "Conserved quantity" in titles


def test_regimes(string_chain):
    v = {beta: 2 / sp.pi, mu: 0}
    assert string_chain.regime({**v, delta: 1}) == "hyperbolic"
    assert string_chain.regime({**v, delta: 2}) == "parabolic"
    assert string_chain.regime({**v, delta: 3}) == "elliptic"


def test_generic_nonconservative_chain_verifies():
    p1, q1, q0, r1, r0 = sp.symbols("p1 q1 q0 r1 r0")
    s = solve_chain(p1 * k, q1 * k + q0, r1 * k + r0, k, tau)
    assert s.shift is None and s.gauge == 0
    assert sp.simplify(s.a - (p1 + r1 * s.z + q1 * s.z**2)) == 0
    assert sp.simplify(s.b - (r1 + r0 + (2 * q1 + q0) * s.z)) == 0
    assert sp.simplify(s.alpha_squared - r1**2 / (p1 * q1)) == 0
    assert s.verify()
    assert s.weights is None and "Re r" in s.conserved_reason


def test_generic_shift_and_weights():
    # p(0) != 0, q(1) = 0 with a non-integer shift s = 1/2: Gamma-function rescaling, nu = 3/2
    sigma = sp.Symbol("sigma", real=True)
    s = solve_chain(2 * k + 1, -2 * (k - 1), sp.I * sigma * k, k, tau)
    assert s.shift == sp.Rational(1, 2) and s.nu == sp.Rational(3, 2)
    assert s.verify()
    w = s.weights
    for kk in range(1, 6):  # w_k p(k) = -conj(w_{k+1} q(k+1))
        lhs = w.subs(k, kk) * (2 * kk + 1)
        rhs = -w.subs(k, kk + 1) * (-2 * kk)
        assert sp.simplify(lhs - rhs) == 0


def _chain_residual(sol, values, kk, j, t):
    """|dK_kj/dtau - (p K_{k+1,j} + q K_{k-1,j} + r K_kj)| and |dK_kj/dtau| at 40 digits."""
    p, q, r = (sp.lambdify(tau, sp.sympify(e).xreplace(values).subs(k, kk), "mpmath")
               for e in (sol.p, sol.q, sol.r))
    Kf = {m: kernel_function(sol, values, m, j) for m in (kk - 1, kk, kk + 1) if m >= 1}
    with mpmath.workdps(40):
        t = mpmath.mpf(t)
        lhs = mpmath.diff(Kf[kk], t)
        rhs = p(t) * Kf[kk + 1](t) + r(t) * Kf[kk](t) + (q(t) * Kf[kk - 1](t) if kk > 1 else 0)
        return abs(lhs - rhs), abs(lhs)


@pytest.mark.parametrize("dl", [sp.Rational(1, 2), sp.Integer(3)])
def test_kernel_satisfies_chain_high_precision(string_chain, dl):
    values = {beta: sp.Rational(3, 5), mu: sp.Rational(1, 3), delta: dl}
    for kk, j, t in [(1, 1, 0.4), (2, 1, 1.1), (3, 2, 0.9), (4, 3, 1.7), (1, 3, 2.3)]:
        res, size = _chain_residual(string_chain, values, kk, j, t)
        assert size > 1e-6 and res < mpmath.mpf(10) ** -25
    for kk, j in [(1, 1), (2, 2), (2, 1), (1, 2)]:   # K(0) = identity
        assert abs(kernel_mp(string_chain, values, kk, j, 0.0) - (1 if kk == j else 0)) < 1e-30


def test_generating_function_solves_pde(string_chain):
    s = string_chain
    w = s.z
    F0 = 1 + (sp.Rational(1, 2) + sp.I) * w + 3 * w**3
    F = s.generating_function(F0)
    res = sp.diff(F, s.tau) - s.a * sp.diff(F, s.z) - s.b * F
    args = (beta, mu, delta, s.z, s.tau)
    f_res = sp.lambdify(args, res, "mpmath")
    f_F = sp.lambdify(args, F, "mpmath")
    with mpmath.workdps(40):
        for vals in [("0.3", "0.7", "0.1", mpmath.mpc("0.2", "0.3"), "1.3"),
                     ("-0.5", "0.2", "2.0", mpmath.mpc("0", "-0.4"), "0.7")]:
            point = [v if isinstance(v, mpmath.mpc) else mpmath.mpf(v) for v in vals]
            assert abs(f_F(*point)) > 0.1
            assert abs(f_res(*point)) < mpmath.mpf(10) ** -30
    assert sp.simplify(F.subs(s.tau, 0) - F0) == 0


def test_errors():
    with pytest.raises(UnsupportedError, match="degree <= 1"):
        solve_chain(k**2, -k, 0, k, tau)
    with pytest.raises(NoClosedFormError, match="not closed at k = 1"):
        solve_chain(k + 1, -k, 0, k, tau)
    with pytest.raises(NoClosedFormError, match="not opposite"):
        solve_chain(k * sp.exp(sp.I * tau), -k * sp.exp(sp.I * tau), 0, k, tau)
    with pytest.raises(NoClosedFormError, match="depends on the slow time"):
        solve_chain(k, -k, sp.cos(tau) * k, k, tau)


def test_block(string_chain):
    blk = chain_block(string_chain, "amplitudes", "Slow amplitudes.")
    assert blk.macro == "chain" and blk.chain.nu_integer and blk.chain.shift == 1
    assert len(blk.chain.N) == 4 and blk.tau == string_chain.tau and blk.k == string_chain.k


def test_stepped_chain_splits_into_residue_classes():
    from perturb.continuum.chain import solve_stepped_chain

    sigma = sp.Symbol("sigma", real=True)
    out = solve_stepped_chain(k, -(k - 1), sp.I * sigma * k, k, tau, 2)   # modes k couple to k +- 2
    assert sorted(out) == [1, 2]
    # rho = 1: k = 2m - 1 -> p = 2m - 1, q = -(2m - 2): p(0) != 0, q(1) = 0, rescaled (s = -1/2)
    assert out[1].shift == sp.Rational(-1, 2) and out[1].verify()
    # rho = 2: k = 2m -> p = 2m (closed by p(0) = 0), q = -(2m - 1)
    assert out[2].shift is None and out[2].verify()
    assert all(sp.simplify(s.alpha_squared - sigma**2) == 0 for s in out.values())
    with pytest.raises(NoClosedFormError, match="not closed"):
        solve_stepped_chain(k + 1, -(k - 1), 0, k, tau, 2)


def test_mode_sum_formula_is_the_generating_sum(string_chain):
    # sum_k A_k(tau) zeta^k = e^{kappa tau}[S_0(Phi(e^{phi tau} zeta)) - S_0(B/D)] (k c_k = 1, nu = 2),
    # compared with the FFT amplitudes summed over all resolved modes
    import numpy as np

    from perturb.continuum.chain_numeric import ChainEvaluator

    s = string_chain
    assert s.mode_sum
    zeta = sp.Symbol("zeta")
    a0 = [1.0, 0.5j, -0.25]
    formula = s.mode_sum_formula(zeta, sum(c * zeta ** (j + 1) for j, c in enumerate(a0)))
    vals = {beta: 0.7, mu: 0.2, delta: 0.3}
    ev = ChainEvaluator(s, {"beta": 0.7, "mu": 0.2, "delta": 0.3})
    for t, zv in [(0.5, 0.9 * np.exp(0.4j)), (2.0, np.exp(2.1j)), (4.0, -1.0)]:
        amp = ev.coefficients(t, np.array(a0))
        series = np.sum(amp * zv ** np.arange(1, amp.size + 1))
        closed = complex(sp.N(formula.subs(vals).subs({tau: t, zeta: zv}), 20))
        assert abs(closed - series) < 1e-12
    shifted = solve_chain(2 * k + 1, -2 * (k - 1), sp.I * sp.Symbol("sigma", real=True) * k, k, tau)
    assert not shifted.mode_sum            # nu = 3/2, k c_k != 1: no closed mode sum
    with pytest.raises(NoClosedFormError, match="mode sum"):
        shifted.mode_sum_formula(zeta, zeta)
