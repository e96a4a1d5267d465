"""The linear string to O(eps^2) through the shared order loop (perturb.core.orders), against the full PDE."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from codegen_fixtures import STRING_SWEEPS, sweep_reference

from perturb.continuum.second_order import derive, evaluator, second_order_pass, steps
from perturb.errors import UnsupportedError
from perturb.numerics.string import paper_case_i

ROOT = Path(__file__).resolve().parents[1]


def _spec(name):
    s = importlib.util.spec_from_file_location(name, ROOT / "derivations" / f"{name}.py")
    m = importlib.util.module_from_spec(s)
    s.loader.exec_module(m)
    return m.problem


@pytest.fixture(scope="module")
def linear(linear_string, linear_second_order):
    return linear_string, linear_second_order      # shared for the session (tests/conftest.py)


def test_w1_solves_the_order_one_equation_for_symbolic_k(linear):
    _, so = linear
    oe, mo, md = so.orders_eq, so.orders, so.basis
    k, T0, tau = mo.k, oe.scales.T0, oe.scales.tau
    E = sp.exp(sp.I * md.frequency(k) * T0)
    w0 = mo.A * md.shape(k) * E
    w1 = (mo.A * mo.w1 + mo.B * md.shape(k)) * E
    res = oe.orders[1].subs({oe.w[0]: w0, oe.w[1]: w1}).doit()
    res = res.subs(sp.Derivative(mo.A, tau), mo.growth * mo.A)
    assert sp.simplify(sp.expand(res / E)) == 0
    assert sp.simplify(mo.w1.subs(oe.xi, 0)) == 0 and sp.simplify(mo.w1.subs(oe.xi, 1)) == 0


def test_first_order_growth_is_the_first_order_engine_s(linear):
    from perturb.compiler import compile
    spec, so = linear
    amp = compile(spec, 1, stop_after="secular")["amplitude"]
    g1 = amp.generic.coefficient("A", 0).subs(amp.k, so.orders.k)
    assert sp.simplify(g1 - so.orders.growth) == 0


def test_second_order_forcing_is_solvable(linear):
    _, so = linear
    mo, md = so.orders, so.basis
    f2 = mo.forcing[1]
    assert sp.simplify(md.project(f2, mo.k)) == 0
    assert mo.secular2.has(mo.k) and not mo.secular2.has(so.orders_eq.scales.T0)


def test_free_wave_data_vanish_at_the_ends(linear):
    _, so = linear
    fw, xi = so.free, so.orders_eq.xi
    assert sp.simplify(fw.displacement.subs(xi, 0)) == 0
    assert sp.simplify(fw.displacement.subs(xi, 1)) == 0
    vals = {s: sp.Rational(3, 7) + i for i, s in enumerate(sorted(fw.velocity.free_symbols - {xi, so.orders.k},
                                                                  key=str))}
    d = fw.antiderivative.diff(xi) - fw.velocity
    for kk in (1, 2, 5):
        for x0 in (0.1, 0.5, 0.93):
            assert abs(complex(d.subs(vals).subs({so.orders.k: kk, xi: x0}))) < 1e-12
    assert fw.antiderivative.subs(xi, 0) == 0


def test_coefficients_periodic_in_the_fast_time_take_the_chain_loop(linear):
    """The linear string's O(eps) operator has no fast-time coefficients (modal_orders); the harmonic
    string's does (second_order_chain.chain_orders); the 2pi ordering's harmonic 2 pi T0 is refused by name."""
    from perturb.continuum.second_order import harmonic_coefficients

    _, so = linear
    assert not harmonic_coefficients(so.orders_eq)
    with pytest.raises(UnsupportedError, match="fast harmonic pi T0"):
        derive(importlib.import_module("derivations.vertical_string_harmonic_2pi").problem)   # the shared spec


def _sweep(spec, so, case):
    """Both orders of the reference evaluator against the full PDE (paper_case_i, solve_string at tol
    1e-7 on 241 x 17 points): the stored solves of ``codegen_fixtures.STRING_SWEEPS[case]``."""
    c = STRING_SWEEPS[case]
    vals, E = c["params"], c["eps"]
    u = evaluator(spec, so, vals, c["a"], c["b"])
    errs = {1: [], 2: []}
    for eps in E:
        L = paper_case_i(eps, **vals)[0]
        ref = sweep_reference(case, eps)
        t, xi = ref["t"], ref["xi"]
        x = xi[None, :] * L(t)[:, None]
        for o in (1, 2):
            errs[o].append(float(np.max(np.abs(u(x, t[:, None], eps, order=o) - ref["u"]))))
    return {o: (np.polyfit(np.log(E), np.log(errs[o]), 1)[0], errs[o]) for o in (1, 2)}


def test_eps_sweep_mode_one_extending(linear):
    spec, so = linear
    assert STRING_SWEEPS["extend-mode1"]["eps"] == [0.04, 0.02, 0.01, 0.005]
    out = _sweep(spec, so, "extend-mode1")          # v = 1, mu = 1, l0 = 0.5, a = [1], b = [0]
    assert 0.9 <= out[1][0] <= 1.2
    assert out[2][0] >= 1.8
    assert out[2][1][2] <= out[1][1][2] / 4


def test_eps_sweep_retracting_multimode(linear):
    spec, so = linear
    assert STRING_SWEEPS["retract-slow-multimode"]["eps"] == [0.04, 0.02, 0.01]
    out = _sweep(spec, so, "retract-slow-multimode")   # v = -0.25, mu = 1, l0 = 0.5, a = [1, 0, 0.4], b = [0, 1]
    assert out[2][0] >= 1.8
    assert out[2][1][2] <= out[1][1][2] / 4


def test_appendix_steps_show_w1_and_the_order_two_equations(linear):
    _, so = linear
    st = steps(so)
    assert [s.title for s in st] == [r"The $O(\varepsilon)$ problem", r"The $O(\varepsilon)$ field",
                                     "Second-order secular terms and amplitude equations",
                                     r"The fast time to $O(\varepsilon^2)$"]
    assert any(e.has(so.orders.secular2) or e.rhs == so.orders.w1 for s in st for e in s.equations)
    for s in st:
        assert s.latex_lines()


def test_evaluator_refuses_v_zero_and_orders_beyond_two(linear):
    from perturb.errors import SpecError
    spec, so = linear
    with pytest.raises(SpecError, match="fast time"):
        evaluator(spec, so, {"v": 0.0, "mu": 1.0, "l0": 0.5}, [1.0], [0.0])
    u = evaluator(spec, so, {"v": 1.0, "mu": 1.0, "l0": 0.5}, [1.0], [0.0])
    with pytest.raises(UnsupportedError, match="order 3"):
        u(0.1, 1.0, 0.01, order=3)


def test_second_order_pass_is_pure_and_matches_derive(linear):
    _, so = linear
    spec = _spec("vertical_string_linear")           # a fresh copy: the pass derives from scratch
    records = {"problem": spec}
    out, st = second_order_pass(records)
    assert records == {"problem": spec}
    assert out["second_order"] == so and len(st) == 4
