"""Unit tests of the string engine: projection integrator, resonance finder, derived amplitude
equations against the textbook answers (stated here), and bad input."""

from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp

from perturb.amplitude import Chain, ClosedForm
from perturb.amplitude.solutions import LineChain
from perturb.continuum.modes import A, Abar
from perturb.continuum.projection import SpecialIndex, integrate_poly_trig, project
from perturb.continuum.resonance import find_resonances, split_harmonics
from perturb.errors import NoClosedFormError, SpecError

xi = sp.Symbol("xi", real=True)
k = sp.Symbol("k", integer=True, positive=True)
T0, tau = sp.symbols("T_0 tau", real=True)
n = sp.Symbol("n", integer=True, positive=True)


# ---------------------------------------------------------------- projection integrator
@pytest.mark.parametrize("j", [0, 1, 2, 3])
@pytest.mark.parametrize("d", [0, 1, -1, 2, -2])
@pytest.mark.parametrize("kind", [sp.sin, sp.cos])
def test_projection_matches_quadrature(j, d, kind):
    """Closed form for symbolic k against mpmath quadrature (30 digits) at specific integers."""
    k_min = 1 + max(-d, 0)
    sym = project(xi**j * kind((k + d) * sp.pi * xi), xi, k, k_min=k_min)
    mpmath.mp.dps = 30
    for kk in range(k_min, k_min + 4):
        f = sp.lambdify(xi, 2 * xi**j * kind((kk + d) * sp.pi * xi) * sp.sin(kk * sp.pi * xi), "mpmath")
        assert abs(mpmath.quad(f, [0, 0.25, 0.5, 0.75, 1]) - sp.N(sym.subs(k, kk), 30)) < 1e-20


@pytest.mark.parametrize("j,d", [(0, 0), (1, 0), (2, 1), (1, -1), (2, -2)])
def test_projection_matches_sympy_integrate(j, d):
    """Including the Kronecker case d = 0, against sympy.integrate on concrete integers."""
    k_min = 1 + max(-d, 0)
    sym = project(xi**j * sp.sin((k + d) * sp.pi * xi), xi, k, k_min=k_min)
    kk = k_min + 1
    exact = sp.integrate(2 * xi**j * sp.sin((kk + d) * sp.pi * xi) * sp.sin(kk * sp.pi * xi), (xi, 0, 1))
    assert sp.simplify(sym.subs(k, kk) - exact) == 0


def test_projection_kronecker_case_is_exact():
    # m = k: int 2 xi sin^2(k pi xi) = 1/2 for every k (the m = k case is handled separately)
    assert project(xi * sp.sin(k * sp.pi * xi), xi, k) == sp.Rational(1, 2)
    assert project(sp.sin(k * sp.pi * xi), xi, k) == 1


def test_projection_special_index_is_reported():
    with pytest.raises(SpecialIndex) as info:
        integrate_poly_trig(sp.cos((2 * k - 4) * sp.pi * xi), xi, index=k, k_min=1)
    assert info.value.value == 2


@pytest.mark.parametrize("integrand", [sp.exp(xi) * sp.sin(k * sp.pi * xi), sp.sin(xi) * sp.sin(k * sp.pi * xi),
                                       sp.sin(k * sp.pi * xi**2), sp.sin(k * sp.pi * xi) / (1 + xi)])
def test_projection_without_closed_form_is_refused(integrand):
    with pytest.raises(NoClosedFormError):
        integrate_poly_trig(integrand, xi, index=k)


# ---------------------------------------------------------------- resonance finder
@pytest.mark.parametrize("p", [1, 2, 3])
def test_resonance_finder_solves_the_integer_equation(p):
    mode = (A(n, tau) * sp.exp(sp.I * n * sp.pi * T0) + Abar(n, tau) * sp.exp(-sp.I * n * sp.pi * T0)) \
        * sp.sin(n * sp.pi * xi)
    R = sp.sin(p * sp.pi * T0 + tau) * xi * sp.diff(mode, xi) + mode
    res = find_resonances(split_harmonics(R, n, T0))
    assert res.offsets == ((-p, p + 1), (0, 1), (p, 1))
    assert res.conjugate == tuple((kk, p - kk) for kk in range(1, p))
    assert res.infinite_chain


def test_incommensurate_frequency_does_not_resonate():
    mode = A(n, tau) * sp.exp(sp.I * n * sp.pi * T0) * sp.sin(n * sp.pi * xi)
    res = find_resonances(split_harmonics(sp.sin(sp.sqrt(2) * sp.pi * T0) * mode, n, T0))
    assert res.offsets == () and res.conjugate == () and not res.infinite_chain


# ---------------------------------------------------------------- derived results vs textbook
@pytest.fixture(scope="module")
def harmonic():
    from derivations.vertical_string_harmonic import problem
    return problem.analyse()


@pytest.fixture(scope="module")
def linear():
    from derivations.vertical_string_linear import problem
    return problem.analyse()


def test_harmonic_chain_coefficients(harmonic):
    """Textbook (reconstructed from the paper's setting): at Omega = pi + eps*delta,
    dA_k/dtau = (pi beta/2)[(k+1) A_{k+1} e^{-i delta tau} - (k-1) A_{k-1} e^{i delta tau}] - i pi mu k/4 A_k."""
    beta, mu, delta = sp.symbols("beta mu delta", real=True)
    d = harmonic
    assert d.resonances.infinite_chain
    assert d.resonances.offsets == ((-1, 2), (0, 1), (1, 1))
    g = d.generic
    K = d.k
    assert sp.simplify(g.coefficient("A", 1) - sp.pi * beta * (K + 1) / 2 * sp.exp(-sp.I * delta * d.orders.scales.tau)) == 0
    assert sp.simplify(g.coefficient("A", -1) + sp.pi * beta * (K - 1) / 2 * sp.exp(sp.I * delta * d.orders.scales.tau)) == 0
    assert sp.simplify(g.coefficient("A", 0) + sp.I * sp.pi * mu * K / 4) == 0
    assert isinstance(d.solution, Chain)
    chain = d.solution.chain
    # alpha combines detuning and the string-mass frequency shift: |alpha| <= 2 <=> |delta + pi mu/4| <= pi |beta|
    assert sp.simplify(chain.alpha - (4 * delta + sp.pi * mu) / (2 * sp.pi * sp.Abs(beta))) == 0
    assert sp.simplify(chain.weights - K) == 0       # conserved: sum_k k |A_k|^2
    assert chain.verify()


def test_harmonic_initial_amplitudes(harmonic):
    assert sp.simplify(harmonic.initial - (harmonic.ak / 2 - sp.I * harmonic.bk / (2 * sp.pi * harmonic.k))) == 0


def test_linear_string_stretched_time_and_amplitudes(linear):
    """Textbook: ds/dt = 1/l(eps t); dA_k/dtau = i pi k mu/4 A_k (tension 1 + M(l - x) raises mode k's
    frequency by eps mu k pi/4 in the stretched time); amplitudes constant (adiabatic invariant)."""
    v, mu = sp.symbols("v mu", real=True)
    l0 = sp.Symbol("l0", positive=True)
    ts = linear.orders.scales
    assert ts.stretched
    assert sp.simplify(ts.rate - 1 / (l0 + v * ts.tau)) == 0
    assert sp.simplify(ts.fast_time - sp.log((l0 + v * ts.tau) / l0) / v) == 0
    assert linear.resonances.offsets == ((0, 1),) and not linear.resonances.infinite_chain
    assert sp.simplify(linear.generic.coefficient("A", 0) - sp.I * sp.pi * linear.k * mu / 4) == 0
    assert isinstance(linear.solution, ClosedForm)
    growth = linear.solution.growth
    assert sp.simplify(growth - sp.I * sp.pi * linear.k * mu * ts.tau / 4) == 0
    assert sp.simplify(linear.initial - (linear.ak / 2 - sp.I * l0 * linear.bk / (2 * sp.pi * linear.k))) == 0


def test_scaled_equations_match_the_stated_dimensionless_problems(harmonic, linear):
    """The engine's nondimensionalisation reproduces the issue's dimensionless equations:
    u_tt + 2l'u_xt + l'^2 u_xx + l''u_x - [P u_x]_x = 0 with P = [1 + M(l - 1 - x)](1 + gamma sin Omega t) (ii),
    u_tt + 2V u_xt + V^2 u_xx - [(1 + M(l - x)) u_x]_x = 0 with l = l0 + V t (i)."""
    from derivations import vertical_string_harmonic as h
    from derivations import vertical_string_linear as lin
    eps = h.eps
    sc = harmonic.scaled
    t, X = sc.s, sc.X
    Om = sp.pi + eps * h.delta
    lt = 1 + eps * h.beta * sp.sin(Om * t)
    P = (1 + eps * h.mu * (lt - 1 - X)) * (1 + eps * h.gamma * sp.sin(Om * t))
    expect = {(0, 2): 1, (1, 1): 2 * lt.diff(t), (2, 0): lt.diff(t) ** 2 - P, (1, 0): lt.diff(t, 2) - P.diff(X)}
    got = dict(sc.coeffs)
    assert set(got) == set(expect)
    for key, val in expect.items():
        assert sp.simplify(got[key] - val) == 0, key
    sc1 = linear.scaled
    V, M = eps * lin.v, eps * lin.mu
    lt1 = lin.l0 + V * sc1.s
    got1 = dict(sc1.coeffs)
    expect1 = {(0, 2): 1, (1, 1): 2 * V, (2, 0): V**2 - (1 + M * (lt1 - sc1.X)), (1, 0): M}
    assert set(got1) == set(expect1)
    for key, val in expect1.items():
        assert sp.simplify(got1[key] - val) == 0, key
    assert sp.simplify(sc1.length - lt1) == 0


@pytest.fixture(scope="module", params=[2, 3])
def other_resonance(request):
    """The shipped specs at Omega = p pi + eps delta (they were the harmonic spec's variants)."""
    import importlib

    p = request.param
    return p, importlib.import_module(f"derivations.vertical_string_harmonic_{p}pi").problem.analyse()


def test_other_resonances(other_resonance):
    """Omega = p pi: stencil k -> k +- p (an infinite chain), plus conjugate couplings of the low modes
    k < p with conj(A_{p-k}) (parametric resonance); at p = 2 the car-acceleration tension gamma enters
    mode 1's parametric term."""
    p, d = other_resonance
    assert d.resonances.offsets == ((-p, p + 1), (0, 1), (p, 1))
    assert d.resonances.conjugate == tuple((kk, p - kk) for kk in range(1, p))
    beta, mu, delta, gamma = sp.symbols("beta mu delta gamma", real=True)
    t = d.orders.scales.tau
    K = d.k
    g = d.generic
    assert sp.simplify(g.coefficient("A", p) - sp.pi * beta * (K + p) / 2 * sp.exp(-sp.I * delta * t)) == 0
    assert sp.simplify(g.coefficient("A", -p) + sp.pi * beta * (K - p) / 2 * sp.exp(sp.I * delta * t)) == 0
    one = d.special[0]
    conj = one.coefficient("Abar", p - 1)
    assert conj != 0
    if p == 2:
        assert sp.simplify(conj + sp.pi * (2 * beta - gamma) / 4 * sp.exp(sp.I * delta * t)) == 0
    # p times the p = 1 chain in p*tau with delta -> delta/p, so alpha_p = (4 delta/p + pi mu)/(2 pi |beta|)
    assert isinstance(d.solution, LineChain) and d.solution.step == p   # every mode, on the whole line
    chain = d.solution.chain
    assert sp.simplify(chain.alpha - (4 * delta + p * sp.pi * mu) / (2 * p * sp.pi * sp.Abs(beta))) == 0


# ---------------------------------------------------------------- generated code vs the engine's result
def test_generated_harmonic_amplitudes_match_the_chain_integrated_independently():
    from scipy.integrate import solve_ivp

    import generated.vertical_string_harmonic as m
    beta, mu = 1.0, 1.0
    for delta in (0.0, 3 * np.pi / 4, 3.0):          # alpha = 0.5 (spreading), 2 (parabolic), 2.41 (bounded)
        a, b = [1.0, 0.3, 0.0, 0.2], [0.5, 0.0, 0.1]
        tau = np.linspace(0, 1, 6)
        amp = m.amplitudes(tau, eps=0.01, beta=beta, mu=mu, delta=delta, a=a, b=b)
        N = 300
        kk = np.arange(1, N + 1)
        aa, bb = np.zeros(N), np.zeros(N)
        aa[:4], bb[:3] = a, b
        A0 = aa / 2 - 1j * bb / (2 * np.pi * kk)

        def rhs(t, y, kk=kk, delta=delta):
            up = np.concatenate([y[1:], [0]])
            dn = np.concatenate([[0], y[:-1]])
            return (np.pi * beta / 2 * ((kk + 1) * up * np.exp(-1j * delta * t)
                                        - (kk - 1) * dn * np.exp(1j * delta * t))
                    - 1j * np.pi * mu * kk / 4 * y)

        ref = solve_ivp(rhs, (0, 1), A0.astype(complex), t_eval=tau, rtol=1e-11, atol=1e-13, method="DOP853").y
        K = min(amp.shape[0], 40)
        assert np.max(np.abs(amp[:K] - ref[:K])) < 1e-9
        assert abs(m.alpha(beta, mu, delta) - (4 * delta + np.pi * mu) / (2 * np.pi * beta)) < 1e-14


# the closed-form kernels K_kj(tau) at 50 digits, cached in tests/data (48 sums, half a minute to build:
# python benchmarks/string_fixtures.py writes tests/data/harmonic_kernel_reference.npz)
KERNELS = {"exact": {"beta": "1/2", "mu": "2/5", "delta": "3/10"}, "k": (1, 2, 10, 100, 1000, 2000),
           "j": tuple(range(1, 9)), "tau": (2, 4, 6, -1)}
KERNEL_REFERENCE = Path(__file__).resolve().parent / "data" / "harmonic_kernel_reference.npz"


def kernel_case(harmonic):
    """(chain, symbol -> exact value) of the cached kernels."""
    sol = harmonic.solution.chain
    syms = {s.name: s for s in sol.params}
    return sol, {syms[n]: sp.Rational(v) for n, v in KERNELS["exact"].items()}


def test_cached_kernels_are_the_closed_form_sums(harmonic):
    # the cached table against a fresh evaluation of two of its kernels (the lowest and the highest mode)
    from perturb.continuum.chain_numeric import kernel_function
    ref = np.load(KERNEL_REFERENCE)
    assert [str(v) for v in ref["exact"]] == [KERNELS["exact"][n] for n in sorted(KERNELS["exact"])]
    for key in ("k", "j", "tau"):
        assert tuple(int(v) for v in ref[key]) == KERNELS[key], key
    sol, vals = kernel_case(harmonic)
    for kk, j in ((1, 1), (2000, 8)):
        f = kernel_function(sol, vals, kk, j)
        for i, t in enumerate(KERNELS["tau"]):
            with mpmath.workdps(50):
                live = complex(f(mpmath.mpf(t)))
            cached = ref["kernel"][i, KERNELS["k"].index(kk), j - 1]
            assert abs(live - cached) <= 1e-15 * max(1.0, abs(live)), (kk, j, t, live, cached)


def test_generated_harmonic_amplitudes_match_the_mpmath_kernel_up_to_tau_6():
    """alpha = 0.78 (energy spreads to ~e^{2 lambda tau} modes): the generated evaluator (FFT of the exact
    generating function) against the closed-form kernel sum at 50 digits (chain_numeric.kernel_function, the
    function kernel_mp evaluates; cached, see KERNELS), A_k = sum_j K_kj A_j(0), with 8 initial modes up to
    k = 2000."""
    import generated.vertical_string_harmonic as m
    pv = {n: float(sp.Rational(v)) for n, v in KERNELS["exact"].items()}
    assert abs(m.alpha(**pv) - 0.782) < 1e-3
    a, b = [1.0, 0.3, 0.0, 0.2, 0.0, 0.1, 0.05], [0.5, 0.0, 0.1, 0.0, 0.2, 0.0, 0.0, 0.1]
    A0 = [(a[j] if j < len(a) else 0.0) / 2 - 1j * b[j] / (2 * np.pi * (j + 1)) for j in range(len(b))]
    total = sum((j + 1) * abs(A0[j]) ** 2 for j in range(len(b)))
    table = np.load(KERNEL_REFERENCE)["kernel"]       # [tau, k, j]: K_kj(tau) of the closed-form sums
    assert table.shape == (len(KERNELS["tau"]), len(KERNELS["k"]), len(b)) == (4, 6, 8)
    for t, modes in [(2, None), (4, None), (6, 2000), (-1, 30)]:
        amp = m.amplitudes(np.array([float(t)]), eps=0.01, **pv, a=a, b=b, modes=modes)
        for kk in sorted(kk for kk in KERNELS["k"] if kk <= amp.shape[0]):
            kernel = table[KERNELS["tau"].index(t), KERNELS["k"].index(kk)]
            with mpmath.workdps(50):
                ref = complex(sum(mpmath.mpc(kernel[j]) * A0[j] for j in range(len(b))))
            assert abs(amp[kk - 1, 0] - ref) < 1e-10, (t, kk, amp[kk - 1, 0], ref)
        if modes is None:                     # converged: the conserved sum_k k |A_k|^2 is held
            held = np.sum(np.arange(1, amp.shape[0] + 1) * np.abs(amp[:, 0]) ** 2)
            # (the count is the number of modes holding all but 1e-13 of sum |A_k|^2: 299 at tau = 2)
            assert abs(held - total) <= 1e-10 * total and amp.shape[0] >= (250 if t == 2 else 2000)
    # at tau = 6 the energy occupies more modes than the documented cap of modes=None (pass modes=)
    with pytest.raises(RuntimeError, match="32768 modes do not hold"):
        m.amplitudes(6.0, eps=0.01, **pv, a=a, b=b)
    # parameters broadcast with tau, one evaluation per point
    taus = np.array([0.5, 1.0, 1.5])
    many = m.amplitudes(taus, eps=0.01, beta=np.array([0.5, 0.7, 0.5]), mu=0.4, delta=0.3, a=a, b=b, modes=8)
    for i, (tt, bb) in enumerate(zip(taus, (0.5, 0.7, 0.5))):
        one = m.amplitudes(tt, eps=0.01, beta=bb, mu=0.4, delta=0.3, a=a, b=b, modes=8)
        assert np.max(np.abs(many[:, i] - one)) < 1e-15


def test_generated_linear_u_matches_engine_formula_in_mpmath(linear):
    import generated.vertical_string_linear as m
    v, mu, l0v, eps = 0.7, 1.3, 0.6, 0.02
    a, b = [1.0, 0.0, 0.4], [0.2, 0.5]
    x = np.array([0.1, 0.33, 0.5])
    t = np.array([0.0, 7.3, 49.0])
    got = m.u(x, t, eps=eps, v=v, mu=mu, l0=l0v, a=a, b=b, order=1)   # the first-order formula
    ts = linear.orders.scales
    syms = {s.name: s for s in linear.generic.coefficient("A", 0).free_symbols | ts.rate.free_symbols}
    vals = {syms["v"]: v, syms["mu"]: mu, syms["l0"]: l0v}
    mpmath.mp.dps = 30
    for xx, tt in zip(x, t):
        tauv = eps * tt
        total = mpmath.mpf(0)
        for kk in range(1, 4):
            ak = a[kk - 1] if kk <= len(a) else 0.0
            bk = b[kk - 1] if kk <= len(b) else 0.0
            A0 = sp.N(linear.initial.subs({linear.ak: ak, linear.bk: bk, linear.k: kk, **vals}), 30)
            G = sp.N(linear.solution.growth.subs({linear.k: kk, ts.tau: tauv, **vals}), 30)
            T0 = sp.N(ts.fast_time.subs({ts.tau: tauv, **vals}) / eps, 30)
            ell = l0v + eps * v * tt
            total += 2 * mpmath.re(complex(A0) * mpmath.exp(complex(G)) * mpmath.exp(1j * kk * mpmath.pi * float(T0))) \
                * mpmath.sin(kk * mpmath.pi * xx / ell)
        assert abs(float(total) - got[list(x).index(xx)]) < 1e-12


# ---------------------------------------------------------------- bad input
def _linear_spec(**changes):
    from derivations import vertical_string_linear as mod
    fields = {"name": mod.problem.name, "title": mod.problem.title, "equation": mod.problem.equation,
                  "unknown": mod.problem.unknown, "x": mod.x, "t": mod.t, "length": mod.l, "boundary": {0: 0, mod.l: 0},
                  "units": mod.problem.units, "ordering": mod.problem.ordering, "eps": mod.eps,
                  "parameters": mod.problem.parameters}
    fields.update(changes)
    from perturb.continuum.spec import StringProblem
    return StringProblem(**fields)


def test_unsupported_boundary_condition_is_refused():
    from derivations import vertical_string_linear as mod
    with pytest.raises(SpecError, match="unsupported boundary condition"):
        _linear_spec(boundary={0: 0, mod.l: 1})
    with pytest.raises(SpecError, match="both ends"):
        _linear_spec(boundary={0: 0})


def test_missing_ordering_is_refused():
    from derivations import vertical_string_linear as mod
    partial = {g: v for g, v in mod.problem.ordering.items() if not g.has(mod.vbar)}
    with pytest.raises(SpecError, match="ordering"):
        _linear_spec(ordering=partial).analyse()
    with pytest.raises(SpecError, match="no ordering"):
        _linear_spec(ordering={})


def test_order_three_and_a_coupled_order_two_are_refused():
    with pytest.raises(SpecError, match="orders 1 and 2 only"):
        _linear_spec().analyse(order=3)
    from derivations import vertical_string_harmonic_2pi as har
    with pytest.raises(SpecError, match="order 2 requested"):   # Omega = 2 pi: no second-order chain
        har.problem.analyse(order=2)


def test_leading_problem_must_be_a_wave_equation():
    from derivations import vertical_string_linear as mod
    bad = dict(mod.problem.ordering)
    bad[mod.vbar * sp.sqrt(mod.rho / (mod.m * mod.g))] = sp.Symbol("v", real=True)  # V of order one
    with pytest.raises(SpecError, match="leading-order operator|explicit time"):
        _linear_spec(ordering=bad).analyse()


# ---------------------------------------------------------------- evaluator contract
def test_evaluator_inputs_are_checked():
    import generated.vertical_string_harmonic as m
    import generated.vertical_string_linear as lin
    kw = {"eps": 0.01, "beta": 1.0, "mu": 1.0, "delta": 5 * np.pi / 4, "a": [1.0], "b": [0.0]}   # alpha = 3
    with pytest.raises(ValueError, match="domain"):
        m.u(1.5, 0.0, **kw)
    with pytest.raises(TypeError, match="unknown parameter"):
        m.u(0.5, 0.0, nu=1.0, **kw)
    with pytest.raises(ValueError, match="modes"):
        m.amplitudes(0.5, modes=0, **kw)
    assert m.amplitudes(np.array([0.0, 0.5]), modes=3, **kw).shape == (3, 2)
    assert set(m.PARAMETERS) == {"beta", "mu", "delta", "gamma"}
    assert set(lin.PARAMETERS) == {"v", "mu", "l0"}
    x, t = np.linspace(0, 0.5, 4)[:, None], np.linspace(0, 10, 3)[None, :]
    assert lin.u(x, t, eps=0.01, v=1.0, mu=1.0, l0=0.5, a=[1.0], b=[0.0]).shape == (4, 3)
    # at t = 0 the approximation reproduces the initial data
    xi = np.linspace(0, 1, 7)
    u0 = lin.u(0.5 * xi, 0.0, eps=0.01, v=1.0, mu=1.0, l0=0.5, a=[1.0, 0.0, 0.4], b=[0.0, 1.0])
    assert np.allclose(u0, np.sin(np.pi * xi) + 0.4 * np.sin(3 * np.pi * xi), atol=1e-14)


def test_alpha_axis_of_a_parameter_map_is_turned_into_delta():
    import generated.vertical_string_harmonic as m
    from perturb.continuum.check import _solve_for
    delta = _solve_for(m.alpha, "delta", 2.0, {"beta": 1.0, "mu": 1.0})
    assert abs(delta - 3 * np.pi / 4) < 1e-12


def test_car_acceleration_of_order_one_is_refused_by_the_engine():
    """gamma = O(1) makes the leading problem a Mathieu-type PDE (time-dependent wave speed on the fast
    scale): outside what the engine derives, so it must refuse with a clear message, not give the
    gamma = O(eps) answer."""
    from derivations import vertical_string_harmonic as h
    ordering = dict(h.problem.ordering)
    ordering[h.b_a * h.w**2 / h.g] = h.gamma
    with pytest.raises(SpecError, match="wave speed|leading"):
        h.problem.with_ordering(ordering=ordering, variants=()).analyse()
