"""The shipped order-2 evaluator of the harmonic string, case (ii) (issue 10).

``generated/vertical_string_harmonic.py`` is of ORDER 2: ``u(..., order=2)`` (the default) is the second-order
chain on the data's modes plus ``w_1`` (its particular parts and the free waves of every mode, moved by the
first-order chain's closed mode sum; runtime ``harmonic2.HarmonicField``), ``order=1`` the first-order
approximation (the wave-1 numbers themselves: ``tests/test_same_numbers.py``).  The eps-sweeps through the
module run against the stored full-PDE solves of ``tests/test_second_order_harmonic.py`` (alpha = 3, tol 1e-7,
the grid of ``problem.sample``); inside the band the order-2 evaluator refuses by name.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from test_second_order_harmonic import HARMONIC2_SWEEPS, harmonic2_reference

import generated.vertical_string_harmonic as har
from derivations.vertical_string_harmonic import problem


def _delta(alpha: float, beta: float = 1.0, mu: float = 1.0) -> float:
    return (2 * np.pi * beta * alpha - np.pi * mu) / 4


def test_module_is_of_order_two_with_the_signature_of_order_one():
    assert har.ORDER == 2
    params = inspect.signature(har.u).parameters
    assert list(params) == ["x", "t", "eps", "beta", "mu", "delta", "gamma", "a", "b", "modes", "order", "other"]
    assert params["order"].default == 2
    assert abs(har.alpha(**{k: v for k, v in problem.sample_defaults["params"].items()}) - 3.0) < 1e-12


def _errors(case: str, order: int) -> list[tuple[float, float, float]]:
    """``(eps, max error, reference change)`` of ``u(order=order)`` against the stored solves."""
    c = HARMONIC2_SWEEPS[case]
    out = []
    for eps in c["eps"]:
        ref = harmonic2_reference(case, eps)
        x = ref["xi"][None, :] * ref["length"][:, None]
        u = har.u(x, ref["t"][:, None], eps=eps, a=c["a"], b=c["b"], order=order, **c["params"])
        out.append((eps, float(np.max(np.abs(u - ref["u"]))), ref["change"]))
    return out


@pytest.mark.parametrize("case", sorted(HARMONIC2_SWEEPS))
def test_eps_sweeps_of_both_orders_against_the_full_pde(case):
    """alpha = 3 (outside the band), eps = 0.04 .. 0.005: slope about 1 at order 1, >= 1.8 at order 2, and at
    eps = 0.01 the second-order error at most a quarter of the first-order one; every reference converged
    far below the error it judges (tolerance 1e-7: change <= 1e-7 against errors >= 1e-4)."""
    e1, e2 = _errors(case, 1), _errors(case, 2)
    E = [e for e, _, _ in e1]
    s1 = np.polyfit(np.log(E), np.log([err for _, err, _ in e1]), 1)[0]
    s2 = np.polyfit(np.log(E), np.log([err for _, err, _ in e2]), 1)[0]
    assert 0.8 <= s1 <= 1.2, e1
    assert s2 >= 1.8, e2
    i = E.index(0.01)
    assert e2[i][1] <= 0.25 * e1[i][1], (e1[i], e2[i])
    assert all(change < 0.01 * err for _, err, change in e2), e2


def test_default_is_order_two_and_differs_from_order_one_by_order_eps():
    c = HARMONIC2_SWEEPS["alpha3-multimode"]
    eps = 0.02
    t = np.linspace(0.0, 1.0 / eps, 31)[:, None]
    x = np.linspace(0.0, 1.0, 9)[None, :] * (1 + eps * np.sin((np.pi + eps * c["params"]["delta"]) * t))
    two = har.u(x, t, eps=eps, a=c["a"], b=c["b"], **c["params"])
    assert np.array_equal(two, har.u(x, t, eps=eps, a=c["a"], b=c["b"], order=2, **c["params"]))
    one = har.u(x, t, eps=eps, a=c["a"], b=c["b"], order=1, **c["params"])
    assert 1e-3 < np.max(np.abs(two - one)) < 10 * eps


def test_sample_defaults_are_the_stored_multimode_sweep():
    """``perturb check`` samples the spec's defaults (alpha = 3, the multi-mode data): the stored case."""
    c = HARMONIC2_SWEEPS["alpha3-multimode"]
    d = problem.sample_defaults
    assert d["a"] == c["a"] and d["b"] == c["b"] and {**d["params"], "gamma": 0.0} == c["params"]
    live = problem.sample(har, 0.04, order=2)
    stored = _errors("alpha3-multimode", 2)[0][1]
    assert live.converged and abs(live.error - stored) <= 1e-9 * stored


def test_inside_the_band_order_two_is_refused_by_name_and_order_one_answers():
    p = {"beta": 1.0, "mu": 1.0, "delta": _delta(1.0), "gamma": 0.0}
    with pytest.raises(ValueError, match="inside the band"):
        har.u(0.3, 10.0, eps=0.02, a=[1.0], b=[0.0], **p)
    assert np.isfinite(har.u(0.3, 10.0, eps=0.02, a=[1.0], b=[0.0], order=1, **p))


def test_near_the_band_edge_order_two_answers_and_beats_order_one():
    """alpha = -2.6 ran 20 min before refusing in the prototype (N doubling to 1024 modes); the runtime sizes
    its truncation by the chain's own decay and sums the free waves in closed form.  Near the edge the
    first-order error is large (about 9 eps here); at eps = 0.01 the second order is a tenth of it
    (measured: 9.2e-2 and 5.6e-3; slopes 1.00 and 1.85 on eps = 0.04 .. 0.01)."""
    from perturb.numerics.string import paper_case_ii, solve_string

    eps, a, b = 0.01, [1.0, 0.5], [0.0, 0.0, 2.0]
    p = {"beta": 1.0, "mu": 1.0, "delta": _delta(-2.6), "gamma": 0.0}
    L, Ld, P = paper_case_ii(eps, **p)
    t, xi = np.linspace(0.0, 1.0 / eps, 241), np.linspace(0.0, 1.0, 17)
    ref = solve_string(L, Ld, P, a, b, t, xi, tol=1e-7)
    x = xi[None, :] * L(t)[:, None]
    err = {o: float(np.max(np.abs(har.u(x, t[:, None], eps=eps, a=a, b=b, order=o, **p) - ref.u))) for o in (1, 2)}
    assert err[2] <= 0.1 * err[1] and ref.change < 0.01 * err[2], (err, ref.change)


@pytest.mark.parametrize("bad", [0, 3, 2.0, True, "2"])
def test_other_orders_are_refused_by_name(bad):
    p = {"beta": 1.0, "mu": 1.0, "delta": _delta(3.0)}
    with pytest.raises(ValueError, match="order must be an int from 1 to 2"):
        har.u(0.1, 1.0, eps=0.02, a=[1.0], b=[0.0], order=bad, **p)


def test_the_ir_block_validates_its_records():
    """``HarmonicSecondOrderTerms`` (the typed block the template prints) refuses records of the wrong shape
    or with stray symbols; the shipped field block carries it (and imports the runtime harmonic2)."""
    import sympy as sp

    from perturb.ir.blocks import IRError
    from perturb.ir.field import HarmonicSecondOrderTerms

    xi, k, d, b = sp.symbols("xi k delta beta")
    good = {"xi": xi, "k": k, "delta": d, "first": (b * k, -b * k, sp.I * k), "second": (k,) * 5,
            "row1": (b, b, b), "conj1": (b, 0), "particular": (xi * sp.sin(sp.pi * k * xi),) * 3,
            "edge": xi * sp.cos(sp.pi * xi), "velocity": sp.pi * b * xi, "alpha": d / b}
    terms = HarmonicSecondOrderTerms(**good)
    assert terms.exprs()[-1] == d / b and terms.bound() == {xi, k}
    for change, match in (({"second": (k,) * 4}, "second needs 5 entries"),
                          ({"row1": (b * k, b, b)}, "row1 depends on"),
                          ({"edge": k * xi}, "edge depends on"),
                          ({"velocity": sp.Function("w")(xi)}, "velocity is not a closed form"),
                          ({"k": k + 1}, "k must be a Symbol")):
        with pytest.raises(IRError, match=match):
            HarmonicSecondOrderTerms(**{**good, **change})
    block = next(bl for bl in problem.derive().blocks if bl.name == "u")
    assert block.order == 2 and block.harmonic2 is not None and block.runtime == ("field", "harmonic2")


def test_the_parameter_map_crosses_the_band_at_first_order():
    """``perturb sweep --grid alpha=...`` (check.map_point) evaluates ``u(order=1)``: inside the band order 2
    is refused, and the map's error column is the first-order one there and outside."""
    from perturb.continuum.check import map_point

    inside = map_point(problem, 0.04, {"alpha": 1.0}, tmax=0.5, nt=21, nxi=17)
    assert abs(inside["param_delta"] - _delta(1.0)) < 1e-9 and 0 < inside["error"] < 1.0


def test_every_pass_at_order_two_is_pure_and_gives_the_shipped_blocks():
    """The harmonic string through every pass at order 2 with the purity check (the order-2 pass runs the
    chain's order loop; its record is the spec's memoised one), and again through the problem's own entry
    point: the same log and the same blocks."""
    from perturb.compiler import compile
    from perturb.methods.multiple_scales import MULTIPLE_SCALES

    art = compile(problem, 2, check_pure=True)
    assert [n for n, _ in art.pass_steps] == [p.name for p in MULTIPLE_SCALES.for_kind("field")]
    ir = problem.derive()
    assert ir.order == 2 and art.ir.blocks == ir.blocks
    titles = [s.title for s in ir.derivation.steps]
    for title in (r"The $O(\varepsilon)$ problem", r"The $O(\varepsilon)$ field $w_1$", "Second-order secular terms",
                  r"Amplitude equations to $O(\varepsilon^2)$"):
        assert title in titles
