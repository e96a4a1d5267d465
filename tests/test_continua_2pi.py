"""Other resonances of the harmonic cable, Omega = 2 pi and 3 pi (issue 11): the chain on the whole line.

The engine continues the amplitudes to negative indices by A_(-n) = -conj(A_n), checks that the chain keeps
that reflection and that the low modes are the continued stencil (what differs is a named coupling, the
car-acceleration term at 2 pi), and solves the bi-infinite chain by transporting its generating function
with a circle map.  Checked here: the derived structure on the textbook chain (stated, not derived, as a
test may), the runtime against an independent Galerkin integration of the same equations, refusals by
name, and a fast eps-sweep of the shipped evaluator against the full PDE.
"""

import numpy as np
import pytest
import sympy as sp
from scipy.linalg import expm

from perturb.continuum.chain import solve_line_chain
from perturb.continuum.modes import A, Abar
from perturb.errors import NoClosedFormError
from perturb.runtime.line import LineChain

beta, mu, delta, gamma = sp.symbols("beta mu delta gamma", real=True)
k = sp.Symbol("k", integer=True, positive=True)
tau = sp.Symbol("tau", positive=True)


def _textbook(p: int):
    """The Omega = p pi chain of the harmonic cable (as the appendix derives it) and its low modes."""
    P = sp.pi * beta * (k + p) / 2 * sp.exp(-sp.I * delta * tau)
    Q = -sp.pi * beta * (k - p) / 2 * sp.exp(sp.I * delta * tau)
    R = -sp.I * sp.pi * k * mu / 4
    gen = P * A(k + p, tau) + Q * A(k - p, tau) + R * A(k, tau)
    low = []
    for kk in range(1, p):
        rhs = gen.subs(k, kk).replace(lambda e: isinstance(e, sp.Function) and e.func == A and e.args[0].is_Integer
                                      and e.args[0] <= 0, lambda e: -Abar(-e.args[0], tau))
        if p == 2:   # the car-acceleration tension: mode 1 with its own conjugate, pi gamma/4 (appendix)
            rhs += sp.pi * gamma / 4 * Abar(1, tau) * sp.exp(sp.I * delta * tau)
        low.append((kk, sp.expand(rhs)))
    return P, Q, R, tuple(low)


@pytest.mark.parametrize("p", [2, 3])
def test_line_chain_structure(p):
    P, Q, R, low = _textbook(p)
    sol = solve_line_chain(P, Q, R, k, tau, p, low=low)
    assert sol.verify()
    assert sp.simplify(sol.gauge - sp.I * delta / p) == 0
    assert sol.kappa == 0                                    # a pure transport
    # alpha_p as stated in the appendix's variants: (4 delta + p pi mu)/(2 p pi |beta|)
    assert sp.simplify(sol.alpha - (4 * delta + p * sp.pi * mu) / (2 * p * sp.pi * sp.Abs(beta))) == 0
    # the circle flow d theta/d tau = -pi beta sin(p theta) - delta/p - pi mu/4: band |alpha_p| <= 2
    assert sp.simplify(sol.lam2 - p**2 * sp.pi**2 * beta**2 / 4 * (1 - sol.alpha_squared / 4)) == 0
    if p == 2:   # one coupling outside the stencil and its mirror: B_1 <- -pi gamma/4 B_(-1)
        assert [(d.site, d.source) for d in sol.defects] == [(-1, 1), (1, -1)]
        assert all(sp.simplify(d.coefficient + sp.pi * gamma / 4) == 0 for d in sol.defects)
    else:        # at 3 pi the low modes are exactly the continued stencil
        assert sol.defects == ()


def test_line_chain_refusals_by_name():
    P, Q, R, _ = _textbook(2)
    with pytest.raises(NoClosedFormError, match="reflection"):       # p(-k) != conj q(k)
        solve_line_chain(2 * P, Q, R, k, tau, 2)
    with pytest.raises(NoClosedFormError, match="site k = 0"):       # q(2) != 0
        solve_line_chain(P, Q + sp.pi * beta * sp.exp(sp.I * delta * tau), R, k, tau, 2)
    with pytest.raises(NoClosedFormError, match="not linear|slow-time"):
        solve_line_chain(P, Q, R, k, tau, 2, low=((1, sp.pi * gamma * Abar(1, tau)),))


def _numbers(p, values):
    P, Q, R, low = _textbook(p)
    sol = solve_line_chain(P, Q, R, k, tau, p, low=low)
    sub = {beta: values["beta"], mu: values["mu"], delta: values["delta"], gamma: values["gamma"]}

    def num(e):
        return complex(sp.N(sp.sympify(e).xreplace(sub)))

    chain = LineChain(step=p, gen=tuple(num(e) for e in sol.N), lam2=num(sol.lam2), gauge=num(sol.gauge),
                      kappa=num(sol.kappa), defects=tuple((d.site, d.source, num(d.coefficient)) for d in sol.defects))
    return chain, (P, Q, R, low), sub


def _galerkin(p, eqs, sub, a0, taus, N):
    """The same equations on k = -N..N (A frame, A_(-n) = -conj(A_n) rows), by a matrix exponential."""
    P, Q, R, low = eqs
    ks = np.arange(-N, N + 1)
    d = float(sub[delta])
    fp, fq, fr = (sp.lambdify((k, tau), e.xreplace(sub), "numpy") for e in (P, Q, R))
    lowd = dict(low)

    def mat(tv):
        M = np.zeros((ks.size, ks.size), dtype=complex)
        for i, kk in enumerate(ks):
            if kk <= 0:
                continue
            if kk in lowd:
                e = sp.expand(lowd[kk].xreplace(sub).subs(tau, tv))
                for x in e.atoms(A, Abar):
                    n = int(x.args[0])
                    c = complex(e.coeff(x))
                    j, c = (n, c) if x.func == A else (-n, -c)
                    M[i, j + N] += c
                continue
            for off, f in ((p, fp), (-p, fq), (0, fr)):
                if abs(kk + off) <= N:
                    M[i, kk + off + N] += complex(f(float(kk), tv))
        for i, kk in enumerate(ks):
            if kk < 0:
                M[i] = np.conj(M[N - kk])[::-1]
        return M

    # the detuning phases: A_k = e^{i delta k tau/p} B_k makes the equations autonomous (checked at tau = 1)
    G = mat(0.0) - 1j * d / p * np.diag(ks)
    rot = np.exp(1j * d * ks / p)
    assert np.allclose(np.conj(rot)[:, None] * mat(1.0) * rot[None, :] - 1j * d / p * np.diag(ks), G,
                       rtol=0, atol=1e-9)
    y0 = np.zeros(ks.size, dtype=complex)
    y0[N + 1: N + 1 + a0.size] = a0
    y0[N - a0.size: N][::-1] = -np.conj(a0)
    y = np.stack([np.exp(1j * d * ks / p * t) * (expm(t * G) @ y0) for t in taus], axis=1)
    return y[N + 1:], y


@pytest.mark.parametrize("p, alpha, g, tmax, N", [
    (2, 3.0, 0.0, 1.0, 200),    # outside the band: bounded energy
    (2, 3.0, 1.5, 1.0, 200),    # with the car-acceleration coupling (Duhamel + Volterra)
    (2, 1.0, 1.5, 0.3, 200),    # inside the band, while the truncation still holds the solution
    (3, 1.0, 0.0, 0.15, 200),
])
def test_runtime_matches_an_independent_galerkin_integration(p, alpha, g, tmax, N):
    # delta from alpha_p = (4 delta + p pi mu)/(2 p pi beta) with beta = mu = 1
    values = {"beta": 1.0, "mu": 1.0, "delta": (2 * p * np.pi * alpha - p * np.pi) / 4, "gamma": g}
    chain, eqs, sub = _numbers(p, values)
    a0 = np.array([1.0, 0.5 - 0.2j, 0.0, 0.3j])
    taus = np.linspace(0.0, tmax, 4)
    got = chain.coefficients(taus, a0, 30)[:30]
    ref, full = _galerkin(p, eqs, sub, a0, taus, N)
    tail = max(np.max(np.abs(full[:5])), np.max(np.abs(full[-5:])))     # k = -N..-N+4, N-4..N
    assert tail < 1e-10, tail                                          # the truncation holds the solution
    assert np.max(np.abs(got - ref[:30])) < 1e-9, np.max(np.abs(got - ref[:30]))


def test_evaluator_sweep_outside_and_inside_the_band():
    """The shipped evaluator against the full PDE (fast subset of benchmarks/string_sweeps_resonances.py):
    alpha_2 = 3 (mode 1) and alpha_2 = 1 (multi-mode, t <= 0.25/eps: inside the band the solution
    occupies ~e^{2 lambda tau} modes and the first-order constant grows with it)."""
    import generated.vertical_string_harmonic_2pi as mod
    from derivations import vertical_string_harmonic_2pi as spec

    def delta_for(alpha):
        f0, f1 = mod.alpha(1.0, 1.0, 0.0), mod.alpha(1.0, 1.0, 1.0)
        return (alpha - f0) / (f1 - f0)

    eps = (0.04, 0.02)
    for alpha, a, b, tmax in ((3.0, [1.0], [0.0], 1.0), (1.0, [1.0, 0.5], [0.0, 0.0, 2.0], 0.25)):
        params = {"beta": 1.0, "mu": 1.0, "delta": delta_for(alpha)}
        errs = [spec.problem.sample(mod, e, params=params, a=a, b=b, tmax=tmax, nt=121).error for e in eps]
        slope = np.polyfit(np.log(eps), np.log(errs), 1)[0]
        assert 0.8 <= slope <= 1.2, (alpha, errs, slope)


def test_evaluator_refuses_and_names_the_band():
    import generated.vertical_string_harmonic_2pi as mod
    assert mod.RESONANCES.startswith("mode k is forced secularly")
    assert abs(mod.alpha(1.0, 1.0, np.pi / 2) - 1.0) < 1e-12
    with pytest.raises(ValueError, match="beta must be >= 0"):
        mod.u(0.5, 1.0, eps=0.01, beta=-1.0, mu=1.0, delta=0.0, a=[1.0], b=[0.0])
    # the conjugate relation: A_1 of mode-1 data changes at once through the parametric coupling
    A0 = mod.amplitudes(np.array([0.0, 0.1]), eps=0.01, beta=1.0, mu=1.0, delta=0.0, a=[1.0], b=[0.0])
    assert A0.shape[0] > 3 and abs(A0[0, 0] - 0.5) < 1e-15 and abs(A0[2, 1]) > 1e-3
