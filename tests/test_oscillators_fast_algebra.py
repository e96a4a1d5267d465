"""The term-by-term algebra of the oscillator stages (issue 12) gives what the general SymPy routines give.

Each fast routine is compared with the routine it replaces, on expressions of the shapes the stages build
(sums of monomials in real symbols times exponentials or sin/cos of linear phases), and the rotating
frame is checked against its definition at random points.  No timings here (benchmarks/vs_oscilate.py).
"""

import random
import subprocess
import sys
from pathlib import Path

import sympy as sp

from perturb.oscillators import Oscillators
from perturb.oscillators import laurent as L
from perturb.oscillators.ir import _rotating_frame
from perturb.oscillators.polar import cartesian_power, monomials
from perturb.oscillators.steady import _numer

ROOT = Path(__file__).resolve().parents[1]
A1, A2, B1, B2 = sp.symbols("A_1 A_2 Abar_1 Abar_2")
p1, p2, q1, q2, a, g, c, w, tau, beta = sp.symbols("p_1 p_2 q_1 q_2 a gamma c omega tau beta", real=True)


def _random_sum(rng: random.Random, n_terms: int = 8) -> sp.Expr:
    """A sum of monomials c A^e conj(A)^f e^{i theta} with rational or imaginary coefficients."""
    out = sp.Integer(0)
    for _ in range(n_terms):
        coeff = sp.Rational(rng.randint(-9, 9) or 1, rng.randint(1, 7)) * rng.choice([1, sp.I]) * g ** rng.randint(0, 2)
        mono = A1 ** rng.randint(0, 3) * B1 ** rng.randint(0, 2) * A2 ** rng.randint(0, 2) * B2 ** rng.randint(0, 1)
        theta = rng.randint(-2, 2) * beta + rng.randint(-1, 1) * w * tau
        out += coeff * mono * sp.exp(sp.I * theta) / w ** rng.randint(0, 1)
    return sp.expand(out)


def test_cartesian_powers_match_expand():
    for e, f in [((3,), (2,)), ((0, 2), (1, 1)), ((4, 0), (3, 2)), ((1,), (0,))]:
        ps, qs = (p1, p2)[: len(e)], (q1, q2)[: len(e)]
        prod = sp.Mul(*[((ps[k] + sp.I * qs[k]) / 2) ** e[k] * ((ps[k] - sp.I * qs[k]) / 2) ** f[k]
                        for k in range(len(e))])
        assert set(cartesian_power(e, f, ps, qs, {})) == set(sp.Add.make_args(sp.expand(prod)))


def test_monomials_and_real_parts_match_real_imag():
    rng = random.Random(3)
    for _ in range(5):
        F = _random_sum(rng)
        terms = [(cf * A1 ** e[0] * A2 ** e[1] * B1 ** f[0] * B2 ** f[1], th)
                 for cf, e, f, th in monomials(F, (A1, A2), (B1, B2))]
        assert sp.expand(sum(cf * sp.exp(sp.I * th) for cf, th in terms) - F) == 0
        pairs = [(cf, th) for cf, _, _, th in monomials(F, (A1, A2), (B1, B2))]
        ref = sp.Add(*[cf * sp.exp(sp.I * th) for cf, th in pairs])
        re, im = L.real_imag(ref)
        fast_re, fast_im = L.real_imag_terms(pairs)
        assert fast_re == sp.expand(re) and fast_im == sp.expand(im)
        assert L.real_part_grouped(pairs) == re


def test_termwise_jacobian_numerators_and_substitution():
    rhs = [sp.expand(-c * a / 2 + g * a**3 * sp.sin(gamma_ := sp.Symbol("gamma", real=True)) / (8 * w)),
           sp.expand(w * tau - 3 * g * a**2 / (8 * w) + c * sp.cos(gamma_) / (2 * a))]
    states = [a, gamma_]
    assert L.jacobian(rhs, states) == sp.Matrix(rhs).jacobian(sp.Matrix(states))
    for e in rhs + [sp.expand(rhs[0] * rhs[1])]:
        assert _numer(e) == sp.expand(sp.numer(sp.together(e)))
    sub = {gamma_: 3 * beta - w * tau, a: 2 * c}
    for e in rhs:
        assert L.expand_subs(e, sub) == sp.expand(e.xreplace(sub))


def test_rotating_frame_is_the_rotated_cartesian_flow():
    """P' + i Q' = e^{-i omega tau} (p' + i q') - i omega (P + i Q), with p + i q = (P + i Q) e^{i omega tau}."""
    t, eps = sp.symbols("t epsilon", positive=True)
    w0 = sp.Symbol("omega_0", positive=True)
    gam, cc, F, sig = sp.symbols("gamma c F sigma", real=True)
    Om = sp.Symbol("Omega", positive=True)
    x = sp.Function("x")
    eq = x(t).diff(t, 2) + w0**2 * x(t) + eps * (cc * x(t).diff(t) + gam * x(t) ** 3) - eps * F * sp.cos(Om * t)
    pars = {w0: ("w0", 1.0), gam: ("g", 1.0), cc: ("c", 0.1), F: ("F", 1.0), sig: ("sigma", 0.0)}
    res = Oscillators(equations=[eq], unknowns=[x(t)], time=t, eps=eps, order=1, name="frame_check",
                      parameters=pars, detuning={Om: w0 + eps * sig}).run()
    mod = res.modulation
    omegas, frame = _rotating_frame(mod, lambda e: e, mod.tau)
    (om,) = omegas
    P, Q = mod.p[0], mod.q[0]
    rng = random.Random(5)
    for _ in range(3):
        vals = {s: sp.Rational(rng.randint(1, 40), 17) for s in (w0, gam, cc, F, sig, P, Q, mod.tau)}
        rot = sp.exp(sp.I * om * mod.tau).xreplace(vals)
        pq = sp.expand((vals[P] + sp.I * vals[Q]) * rot)
        state = {P: sp.re(pq), Q: sp.im(pq)}
        rates = [r.xreplace(vals | state) for r in (mod.dp[0], mod.dq[0])]
        expect = sp.N((rates[0] + sp.I * rates[1]) / rot - sp.I * om.xreplace(vals) * (vals[P] + sp.I * vals[Q]), 30)
        got = sp.N((frame[0] + sp.I * frame[1]).xreplace(vals), 30)
        assert abs(complex(expect) - complex(got)) < 1e-20


def test_an_oscillator_derivation_loads_no_numpy_and_no_field_stages():
    code = ("import sys, sympy as sp\n"
            "from perturb.oscillators import Oscillators\n"
            "t, eps = sp.symbols('t epsilon', positive=True); x = sp.Function('x')\n"
            "Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps*x(t)**3], unknowns=[x(t)], time=t, eps=eps,"
            " order=2, name='lazy').run()\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'matplotlib', 'jinja2', 'dask', 'perturb.numerics',"
            " 'perturb.continuum.pipeline') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_power_of_a_sum_is_the_evaluated_power():
    """laurent.power builds a power of a sum with symbols unevaluated: the same expression as base**e."""
    rng = random.Random(3)
    x, y = sp.symbols("x y", positive=True)
    for _ in range(60):
        base = sp.Add(*[sp.Rational(rng.randint(-5, 5) or 1, rng.randint(1, 4)) * rng.choice([x, y, a, g, x * g, a**2])
                        for _ in range(rng.randint(2, 4))])
        for e in (2, -1, sp.S.Half, sp.Rational(-3, 2), 3):
            got, want = L.power(base, e), base**e
            assert got == want and sp.srepr(got) == sp.srepr(want), (base, e)
    assert L.power(sp.Integer(4), sp.S.Half) == 2 and L.power(x + 1, 1) == x + 1


def test_term_by_term_products_and_substitutions_match_expand():
    rng = random.Random(5)
    d, db = sp.symbols("dA1_0 dAb1_0")
    for _ in range(20):
        left, right = _random_sum(rng, 5), _random_sum(rng, 4)
        assert L.product(left, right) == sp.expand(left * right)
        assert L.expand(left) == sp.expand(left)
        expr = sp.expand(left * d + right * db + _random_sum(rng, 3))
        sub = {d: _random_sum(rng, 3), db: _random_sum(rng, 2)}
        assert L.expand_xreplace(expr, sub) == sp.expand(expr.xreplace(sub))
    assert L.product(sp.exp(sp.I * (a + g)), a) == sp.expand(sp.exp(sp.I * (a + g)) * a)    # exp of a sum: expand


def test_factor_list_and_order_one_truncation_match_sympy():
    from perturb.oscillators.steady import _eps_truncate, _factor_list, _truncated

    rng = random.Random(7)
    x, y, s = sp.symbols("a_1 a_2 sigma", real=True)
    for _ in range(40):
        e = sp.expand(sp.Add(*[sp.Rational(rng.choice([1, -1, 2, -3, 9]), rng.choice([1, 2, 4]))
                               * x ** rng.randint(0, 3) * y ** rng.randint(0, 3) * g ** rng.randint(0, 2)
                               for _ in range(rng.randint(1, 4))]) * rng.choice([1, x, y**2 - x**2, 3]))
        if e.is_number:
            continue
        c1, f1 = sp.factor_list(e)
        c2, f2 = _factor_list(e)
        assert c1 == c2 and sorted(f1, key=sp.default_sort_key) == sorted(f2, key=sp.default_sort_key), e
    eps, w1, w2 = sp.symbols("epsilon omega_1 omega_2", positive=True)
    dep = {w2: w1 + eps * s}
    for _ in range(10):
        e = sp.expand(_random_sum(rng, 5) * (1 / w2 + eps * g / w2**2 + w2))
        assert _truncated(e, dep, eps, 0) == _eps_truncate(sp.expand(e.xreplace(dep)), eps, 0)


def test_phases_that_a_first_choice_does_not_generate():
    """The forced Duffing oscillator at order 3 has the phases beta - sigma tau and 2 (beta - sigma tau);
    the first independent one, sorted, was 2(beta - sigma tau), which does not generate the other with an
    integer coefficient, so the flow was called non-autonomous.  The first phase set that generates
    every phase is taken: gamma = sigma tau - beta."""
    t, eps = sp.symbols("t epsilon", positive=True)
    x = sp.Function("x")
    w0, Om = sp.symbols("omega_0 Omega", positive=True)
    gam, F, sigma = sp.symbols("gamma F sigma", real=True)
    p = Oscillators(equations=[x(t).diff(t, 2) + w0**2 * x(t) + eps * gam * x(t) ** 3 - eps * F * sp.cos(Om * t)],
                    unknowns=[x(t)], time=t, eps=eps, order=3, name="forced3",
                    parameters={w0: ("w0", 1.0), gam: ("g", 1.0), F: ("F", 1.0), sigma: ("sigma", 0.0)},
                    detuning={Om: w0 + eps * sigma})
    from perturb.compiler import compile

    m = compile(p, 3, stop_after="modulation")["modulation"]
    assert m.autonomous and len(m.gammas) == 1
    assert sp.expand(m.gamma_defs[0] - (sigma * m.tau - m.beta[0])) == 0
    assert not any(e.has(m.tau, m.beta[0]) for e in m.auto_rhs)


def test_runtime_eigenvalues_order_and_verdict():
    import numpy as np

    from perturb.runtime.checks import eigenvalues

    stable = np.array([[-0.1, 1.0], [-2.0, -0.1]])            # -0.1 +- i sqrt(2): stable
    centre = np.array([[0.0, 1.0], [-1.0, 0.0]])              # +- i: neutral
    lam, growth, verdict = eigenvalues(np.stack([stable, centre], axis=-1))     # shape (2, 2) + (2,)
    assert lam.shape == (2, 2) and list(verdict) == [-1.0, 0.0]
    assert np.allclose(lam[:, 0], [-0.1 - np.sqrt(2) * 1j, -0.1 + np.sqrt(2) * 1j], atol=1e-14)
    assert abs(growth[0] + 0.1) < 1e-14 and abs(growth[1]) < 1e-14
    lam, growth, verdict = eigenvalues(np.array([[1.0, 2.0], [2.0, 1.0]]))
    assert np.allclose(lam, [3.0, -1.0], rtol=1e-14) and abs(growth - 3.0) < 1e-14 and verdict == 1.0


def test_polynomial_coefficients_compare_symbols_by_value_not_identity():
    """Equal SymPy symbols need not be one object: once SymPy's cache has evicted a symbol, a new
    ``Symbol('sigma', real=True)`` is a different object.  The term-by-term coefficients of the steady
    states compared with ``is`` and then read sigma**2 as a constant, so the order-1 hard-forcing branch
    came out as a function of sigma in a long test session (regression)."""
    from perturb.oscillators import laurent
    from perturb.oscillators.steady import _polynomial_coeffs, _quadratic_roots

    sigma = sp.Symbol("sigma", real=True)
    twin = sp.Symbol.__xnew__(sp.Symbol, "sigma", real=True)    # equal, not identical (uncached)
    assert twin == sigma and twin is not sigma
    a, K = sp.symbols("a K", real=True)
    expr = 3 * twin**2 - 2 * K * a * twin + a**2 - 1
    assert _polynomial_coeffs(expr, sigma) == [3, -2 * K * a, a**2 - 1]
    roots = _quadratic_roots(expr, sigma)
    assert len(roots) == 2 and not any(r.has(sigma) for r in roots)
    assert all(sp.simplify(expr.subs(twin, r)) == 0 for r in roots)
    assert laurent.diff(5 * twin**3 * a, sigma) == 15 * sigma**2 * a


def test_termwise_derivative_of_trig_and_exp_phases_matches_sympy():
    """``laurent.diff`` differentiates the phases of exp/sin/cos term by term when they are sums of monomials
    in the variable (the closed-form x(t) and its derivative xdot): it gives ``expand(sp.diff(...))`` exactly
    on phases linear and polynomial in t; a phase that is not a sum of monomials (a square root, a log, a
    nested function) goes through ``sp.diff`` as before."""
    t, eps, w0, b0, a0 = sp.symbols("t epsilon omega_0 beta_0 a_0", positive=True)
    rng = random.Random(3)
    for phase in (3 * a0**2 * eps * g * t / (8 * w0) + b0 + w0 * t, w0 * t, 2 * t**3 - t / w0 + b0, b0):
        for f in (sp.cos, sp.sin, lambda u: sp.exp(sp.I * u)):
            expr = sp.expand(rng.randint(1, 5) * a0 * f(phase) / w0 - a0**2 * f(2 * phase) - eps * t**2)
            assert L.diff(expr, t) == sp.expand(sp.diff(expr, t)), (phase, f)
    for phase in (sp.sqrt(t) + t, sp.log(1 + t) * a0, eps * t**2 * sp.exp(t), sp.sin(t) * t):
        assert L._diff_arg(phase, t) == L.expanded(sp.diff(phase, t)), phase


def test_minor_is_the_expanded_determinant():
    """``laurent.minor(p, q, u, v)`` is ``expand(p q - u v)``, term by term for sums of monomials and by
    ``sp.expand`` otherwise (a sum with a product of sums in it)."""
    rng = random.Random(11)
    for _ in range(4):
        p, q, u, v = (_random_sum(rng, 4) for _ in range(4))
        assert L.minor(p, q, u, v) == sp.expand(p * q - u * v)
    p, q = (A1 + B1) * (A2 + g), 3 * A1 - w
    assert L.minor(p, q, q, A2) == sp.expand(p * q - q * A2)


def test_powsimp_is_skipped_only_where_it_changes_nothing():
    """``laurent.powsimp`` is ``sp.powsimp`` (compared as trees) on products of the parameter-domain
    conditions' shape eps^p |c| A^(d-1) omega^m, for amplitudes, frequencies and coefficients with roots,
    shared roots of a number and a sum, symbolic exponents and exponentials, and it does skip the plain
    ones (the point of it); on each kind of product powsimp changes (a rational or -1 times a sum, I times a
    root, a power of a product with its factors, an unevaluated product); and on 300 random products (the review's fuzz: 242k, 0 differences)."""
    eps, k, a1, a2, w1 = sp.symbols("epsilon k a_1 a_2 omega_1", positive=True)
    n = sp.Symbol("n", integer=True)
    amps = [a1, sp.sqrt(a1**2 + a2**2)]
    omegas = [w1, 2 * w1, sp.sqrt(w1**2 + k), sp.sqrt(3) * w1, sp.sqrt(k / w1), w1 ** sp.Rational(3, 2),
              sp.sqrt(2) * sp.sqrt(k + 1), (k + 1) ** sp.Rational(1, 3)]
    coeffs = [g, g / w1**2, sp.sqrt(2) * g, g * sp.sqrt(k + w1), g * k**n, g * sp.exp(k), g * 2**k, c * g / 3]
    skipped = 0
    for amp in amps:
        for om in omegas:
            for cf in coeffs:
                for p, d, m in ((1, 3, -2), (2, 2, -1), (1, 4, 0), (3, 5, 2)):
                    measure = eps**p * sp.Abs(cf) * amp ** (d - 1) * om**m
                    fast = L.powsimp(measure)
                    assert sp.srepr(fast) == sp.srepr(sp.powsimp(measure)), measure
                    skipped += fast is measure
    assert skipped > 100
    x, y = sp.symbols("x y")
    r = sp.Symbol("r", real=True)
    for product in (sp.sqrt(2) * sp.sqrt(k + 1), sp.exp(k) * sp.exp(w1), eps**2 * (a1**2 + a2**2) / 3,
                    sp.I * sp.sqrt(k + 1), -(x + 1) * (k + 1) ** sp.Rational(3, 4),
                    x * y * (x * y) ** sp.Rational(3, 2), sp.Mul(sp.sqrt(x), x**2, evaluate=False)):
        assert sp.srepr(L.powsimp(product)) == sp.srepr(sp.powsimp(product)), product   # each one it changes
    rng = random.Random(5)       # random products of powers of numbers, symbols, sums, roots, I, pi, Abs
    bases = [2, 3, -1, sp.Rational(1, 2), x, y, k, r, x + 1, 2 * k + 2, w1**2 - 4, sp.Abs(x + 1), sp.pi,
             sp.E, sp.I, x * y, 1 + sp.sqrt(2), sp.Float(0.5)]
    exps = [1, -1, 2, -2, 3, sp.Rational(1, 2), sp.Rational(-1, 2), sp.Rational(3, 2), sp.Rational(1, 3),
            sp.Rational(-2, 3)]
    for _ in range(300):
        product = sp.Mul(*[sp.sympify(rng.choice(bases)) ** rng.choice(exps) for _ in range(rng.randint(1, 4))])
        assert sp.srepr(L.powsimp(product)) == sp.srepr(sp.powsimp(product)), product
