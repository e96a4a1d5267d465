"""Unit tests of the printers: realify, the numpy symbol map, LaTeX line breaking."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from perturb.codegen.printing import (
    AppendixLatexPrinter,
    CodegenError,
    print_numpy,
    realify,
    visual_len,
)

A, B = sp.symbols("A B")
t, w = sp.symbols("t omega", real=True)


def test_realify_folds_conjugate_pairs_exactly():
    z = A * sp.exp(sp.I * w * t)
    e = 3 * (z + sp.conjugate(z)) + B * sp.exp(2 * sp.I * t) + sp.conjugate(B) * sp.exp(-2 * sp.I * t) + 1
    r = realify(e)
    assert not r.has(sp.conjugate)
    assert r.count(sp.re) == 2
    f0, f1 = sp.lambdify((A, B, t, w), e), sp.lambdify((A, B, t, w), r)
    rng = np.random.default_rng(1)
    for _ in range(20):
        args = (complex(*rng.normal(size=2)), complex(*rng.normal(size=2)), rng.uniform(0, 10), rng.uniform(0, 2))
        assert f1(*args) == pytest.approx(f0(*args).real, rel=1e-13)
    # unpaired complex terms are left alone
    assert realify(A * sp.exp(sp.I * t)) == A * sp.exp(sp.I * t)


def test_numpy_printer_uses_the_name_map_only():
    code = print_numpy(sp.Rational(3, 8) * A**2 * sp.cos(t) + sp.conjugate(A), {A: "y[0]", t: "t"})
    assert code == "(3/8)*y[0]**2*numpy.cos(t) + numpy.conjugate(y[0])"
    with pytest.raises(CodegenError, match="symbol 'B'"):
        print_numpy(A + B, {A: "a"})
    with pytest.raises(CodegenError, match="unevaluated function f"):
        print_numpy(sp.Function("f")(t), {t: "t"})


def test_visual_len_counts_printed_width():
    assert visual_len(r"\frac{a+b}{c}") < visual_len("a+b+c")
    assert visual_len(r"\left(x\right)") == 3
    assert visual_len(r"x_{1}^{2}") == pytest.approx(2.4)


@pytest.mark.parametrize("expr", [
    sp.expand((A + B + t + w) ** 6),
    sp.Rational(5, 7) * sp.cos(t) * sp.expand((A + B + w) ** 6),
    sp.expand((A + B + t) ** 5) / (1 + w**2),
    -sp.expand((A + B + t) ** 2 * (A - w) ** 4),
])
def test_lines_break_wide_expressions_without_losing_terms(expr):
    p = AppendixLatexPrinter(max_width=60)
    lines = p.lines(expr)
    assert len(lines) > 1
    assert all(visual_len(line) <= 60 + 8 for line in lines)
    text = " ".join(lines)
    assert text.count(r"\Bigl(") == text.count(r"\Bigr)")
    if expr.is_Add:  # a plain sum is broken after whole terms only: the text is the one-line print
        assert text.replace(" ", "") == p.doprint(expr).replace(" ", "")


def test_wrap_code_keeps_the_code_equivalent():
    from perturb.codegen.context import wrap_code

    expr = sp.expand((A + B + t + w) ** 5)
    code = "y = " + print_numpy(expr, {A: "A", B: "B", t: "t", w: "w"})
    wrapped = wrap_code(code)
    assert len(wrapped.splitlines()) > 2
    first, *rest = wrapped.splitlines()        # continuation lines carry their own indentation
    assert len("    " + first) <= 100 and all(len(line) <= 100 for line in rest)
    env1, env2 = {"A": 0.3, "B": -1.2, "t": 2.5, "w": 0.7, "numpy": np}, {}
    env2.update(env1)
    exec(code, env1)  # noqa: S102 - printed code under test
    exec(wrapped, env2)  # noqa: S102
    assert env1["y"] == env2["y"]
    assert wrap_code("x = 1") == "x = 1"


# --- stable forms of removable singularities and flat statements (perturb/codegen/stable.py) -------

def test_log_and_exp_quotients_are_printed_in_stable_form():
    from perturb.codegen.stable import expm1_ratio, log1p_ratio, stable_forms

    eps, l0, tt = sp.symbols("epsilon l_0 t", positive=True)
    v = sp.Symbol("v", real=True)
    phase = sp.pi * sp.log((eps * tt * v + l0) / l0) / (eps * v)
    stable = stable_forms(phase)
    assert stable == sp.pi * tt / l0 * log1p_ratio(eps * tt * v / l0)
    assert stable_forms(sp.Piecewise((sp.pi * tt / l0, sp.Eq(v, 0)), (phase, True))) == stable
    assert stable_forms((sp.exp(eps * v * tt) - 1) / v) == eps * tt * expm1_ratio(eps * tt * v)
    # not removable, or not of the kind: left alone
    # a pole that stays: the cancelling factor is still taken out (an identity; 1/t remains)
    assert stable_forms(sp.log(1 + tt) / tt**2) == log1p_ratio(tt) / tt
    assert stable_forms(sp.log(tt) / v) == sp.log(tt) / v
    code = print_numpy(stable, {eps: "eps", tt: "t", v: "v", l0: "l0"})
    assert code == "numpy.pi*t*_stable.log1p_ratio(eps*t*v/l0)/l0"


def test_stable_form_found_when_a_regular_parameter_divides_too():
    """log(1 + eps t v/l0)/(eps v l0) is removable at v = 0 like the phase without the l0: the factor
    l0 (> 0) left in the denominator of c = t/l0^2 does not make c singular where eps v -> 0."""
    from perturb.codegen.stable import expm1_ratio, log1p_ratio, stable_forms

    eps, l0, tt = sp.symbols("epsilon l_0 t", positive=True)
    v = sp.Symbol("v", real=True)
    assert stable_forms(sp.log((eps * tt * v + l0) / l0) / (eps * v * l0)) == tt / l0**2 * log1p_ratio(
        eps * tt * v / l0)
    assert stable_forms((sp.exp(eps * v * tt / l0) - 1) / (v * l0)) == eps * tt / l0**2 * expm1_ratio(
        eps * tt * v / l0)
    assert stable_forms(sp.log(tt) / v) == sp.log(tt) / v                  # not removable: left alone
    assert stable_forms(sp.log(1 + v) / (v * tt)) == log1p_ratio(v) / tt


def test_runtime_ratios_are_accurate_through_zero():
    from perturb.runtime.stable import expm1_ratio, log1p_ratio

    z = np.array([-0.5, -1e-3, -1e-5, -1e-12, -2.2e-16, 0.0, 2.2e-16, 1e-12, 1e-5, 1e-3, 0.5, 10.0])
    with np.errstate(all="raise"):
        got_l, got_e = log1p_ratio(z), expm1_ratio(z)
    with mpmath.workdps(40):
        ref_l = [float(mpmath.log1p(mpmath.mpf(x)) / x) if x else 1.0 for x in z]
        ref_e = [float(mpmath.expm1(mpmath.mpf(x)) / x) if x else 1.0 for x in z]
    np.testing.assert_allclose(got_l, ref_l, rtol=4.5e-16, atol=0)   # two units in the last place
    np.testing.assert_allclose(got_e, ref_e, rtol=4.5e-16, atol=0)


def test_runtime_ratios_are_accurate_for_complex_arguments():
    """The docstrings claim round-off accuracy for complex z too: numpy's complex log1p is log(1 + z)
    (relative error ~1e-16/|z|, 7e-13 at |z| = 1.4e-4), so log1p_ratio must not rely on it."""
    from perturb.runtime.stable import expm1_ratio, log1p_ratio

    z = np.array([1.01e-4j, 1e-4 + 1e-4j, -1e-4 + 2e-4j, 3e-4j, 1e-3j, 0.3 - 0.2j, -0.5 + 0.5j, 2 + 3j,
                  5e-5 + 7e-5j])
    got_l, got_e = log1p_ratio(z), expm1_ratio(z)
    with mpmath.workdps(40):
        ref_l = [complex(mpmath.log1p(mpmath.mpc(x)) / mpmath.mpc(x)) for x in z]
        ref_e = [complex(mpmath.expm1(mpmath.mpc(x)) / mpmath.mpc(x)) for x in z]
    np.testing.assert_allclose(got_l, ref_l, rtol=1e-15, atol=0)
    np.testing.assert_allclose(got_e, ref_e, rtol=1e-15, atol=0)


def test_bounded_statements_compile_where_one_expression_cannot():
    # issue 12: a 1.44 MB generated module failed to import (RecursionError in the compiler): a sum
    # of 6000 terms printed as one expression does not compile; as bounded flat statements it does
    from perturb.codegen.stable import CHUNK, bounded

    a = sp.Symbol("a", real=True)
    xs = sp.symbols("x0:6000", real=True)
    terms = [sp.Integer(k % 5 + 1) * a * x for k, x in enumerate(xs)]
    wide = sp.Add(*terms, evaluate=False)
    names = {a: "a", **{x: str(x) for x in xs}}
    with pytest.raises(RecursionError):   # what printing it as one expression gives
        compile("r = " + " + ".join(print_numpy(term, names) for term in terms), "one", "exec")
    temps, (out,) = bounded([wide], sp.numbered_symbols("_x"))
    lines = []
    for sym, value in temps:
        assert len(value.args) <= CHUNK
        lines.append(f"{sym} = {print_numpy(value, names)}")
        names[sym] = str(sym)
    lines.append(f"r = {print_numpy(out, names)}")
    assert max(len(line) for line in lines) < 1000
    values = np.random.default_rng(4).normal(size=len(xs))
    scope = {"numpy": np, "a": 0.7, **{str(x): v for x, v in zip(xs, values)}}
    exec(compile("\n".join(lines), "bounded", "exec"), scope)  # noqa: S102 - our own printed code
    assert scope["r"] == pytest.approx(0.7 * float(np.sum((np.arange(6000) % 5 + 1) * values)), rel=1e-12)


def test_large_and_nested_outputs_give_an_importable_module(tmp_path):
    from codegen_fixtures import generate

    from perturb.ir import ExprBlock, ModuleIR, Param
    from perturb.log import Derivation

    eps, a, tt = sp.Symbol("epsilon", positive=True), sp.Symbol("a", real=True), sp.Symbol("t", real=True)
    wide = sp.Add(*[sp.Rational(1, k) * a ** (k % 5) * sp.cos(k * tt) * eps ** (k % 3) for k in range(1, 601)])
    deep = tt
    for k in range(1, 60):                                    # 60 nested levels, no common subexpressions
        deep = sp.cos(deep) * (1 + sp.Rational(1, k) * a) + k * tt
    ir = ModuleIR(name="huge", title="A huge expression", kind="oscillator", eps=eps,
                  params=(Param("a", a, "amplitude", 0.5),),
                  blocks=(ExprBlock("wide", "Many terms.", args=(("t", tt),), outputs=(wide,)),
                          ExprBlock("deep", "Deep nesting.", args=(("t", tt),), outputs=(deep,))),
                  derivation=Derivation("huge"), validity_time=1 / eps, order=1)
    module = generate(ir, tmp_path)
    source = (tmp_path / "huge.py").read_text()
    code = [line for line in source.splitlines()[1:] if not line.startswith("__all__ = [")]
    assert max(len(line) for line in code) <= 110
    assert "too large to show here" in module.wide.__doc__
    x = np.array([0.3, 1.7])
    np.testing.assert_allclose(module.wide(x, eps=0.1), sp.lambdify((tt, a, eps), wide)(x, 0.5, 0.1), rtol=1e-12)
    np.testing.assert_allclose(module.deep(x, eps=0.1), sp.lambdify((tt, a), deep)(x, 0.5), rtol=1e-12)


def test_difference_of_logs_is_one_log1p_and_its_quotient_a_log1p_ratio():
    """``c log(X) - c log(Y)`` loses the digits of ``X/Y - 1`` as ``X -> Y``; printed as ``log1p`` it
    does not, and divided by the vanishing parameter it is the removable ``log1p_ratio``."""
    from sympy.codegen.cfunctions import log1p

    from perturb.codegen.printing import print_numpy
    from perturb.codegen.stable import log1p_ratio, stable_forms

    l0, v, tau, k = sp.symbols("l0 v tau k", positive=True)
    phase = sp.I * sp.pi * k * v * (sp.log(l0) - sp.log(l0 + tau * v)) / 3 + tau
    stable = stable_forms(sp.expand(phase))
    assert stable == -sp.I * sp.pi * k * v * log1p(tau * v / l0) / 3 + tau
    assert print_numpy(stable, {l0: "l0", v: "v", tau: "tau", k: "k"}) == (
        "-1/3*1j*numpy.pi*k*v*numpy.log1p(tau*v/l0) + tau")
    assert stable_forms((sp.log(l0 + tau * v) - sp.log(l0)) / v) == tau / l0 * log1p_ratio(tau * v / l0)
    assert stable_forms(sp.log(l0) + sp.log(v)) == sp.log(l0) + sp.log(v)          # no pair: unchanged
    assert stable_forms(2 * sp.log(l0) - sp.log(v)) == 2 * sp.log(l0) - sp.log(v)  # coefficients differ
    zx, zy = sp.symbols("zx zy")                                  # complex: log X - log Y != log(X/Y) + 2 pi i n
    assert stable_forms(sp.log(zx) - sp.log(zy)) == sp.log(zx) - sp.log(zy)
    import mpmath

    new = sp.lambdify((l0, v, tau, k), sp.im(stable), "numpy")
    old = sp.lambdify((l0, v, tau, k), sp.im(phase), "numpy")
    exact = sp.lambdify((l0, v, tau, k), sp.im(phase), "mpmath")
    with mpmath.workdps(40):
        for vv in (1e-3, 1e-7, 1e-11):
            ref = float(exact(mpmath.mpf(0.5), mpmath.mpf(vv), mpmath.mpf(2), 3))
            assert abs(new(0.5, vv, 2.0, 3) - ref) <= 1e-14 * abs(ref)
        assert abs(old(0.5, 1e-11, 2.0, 3) - ref) > 1e-8 * abs(ref)      # the unstable form loses digits


def test_max_and_min_print_as_numpy_only_code():
    """Generated modules import numpy only: Max/Min must not print as functools.reduce."""
    x, y, z = sp.symbols("x y z", real=True)
    names = {x: "x", y: "y", z: "z"}
    for expr in (sp.Max(x, y), sp.Min(x, y, z), sp.Max(x, sp.Min(y, z) + 1)):
        code = print_numpy(expr, names)
        assert "functools" not in code
        f = eval(f"lambda x, y, z: {code}", {"numpy": np})
        rng = np.random.default_rng(2)
        vx, vy, vz = rng.normal(size=(3, 50))
        expect = sp.lambdify((x, y, z), expr, "numpy")(vx, vy, vz)
        assert np.array_equal(f(vx, vy, vz), expect)
