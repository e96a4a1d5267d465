"""The shipped order-2 evaluator of the vertical string, case (i) (issue 10).

``generated/vertical_string_linear.py`` is of ORDER 2: its ``u(..., order=2)`` (the default) must give the
reference numpy implementation :func:`perturb.continuum.second_order.evaluator` to 1e-10 on a grid, for
an extending and a retracting cable with multi-mode data (b != 0); ``order=1`` the first-order values
(the wave-1 numbers themselves are pinned by ``tests/test_same_numbers.py``); and an eps-sweep through the
module against the full PDE has slope >= 1.8 at order 2 (about 1 at order 1).
"""

from __future__ import annotations

import numpy as np
import pytest

import generated.vertical_string_linear as lin
from derivations.vertical_string_linear import problem
from perturb.continuum.second_order import evaluator

CASES = [({"v": 1.0, "mu": 1.0, "l0": 0.5}, [1.0, 0.0, 0.4], [0.0, 1.0]),
         ({"v": -0.5, "mu": 0.7, "l0": 0.8}, [0.3, 0.5], [0.2, 0.0, 0.1])]


@pytest.fixture(scope="module")
def so(linear_second_order):
    return linear_second_order        # the spec's own order-2 record, shared (tests/conftest.py)


def test_module_is_of_order_two():
    assert lin.ORDER == 2


@pytest.mark.parametrize("case", CASES, ids=["extending", "retracting"])
def test_generated_u_is_the_reference_evaluator(so, case):
    vals, a, b = case
    ref = evaluator(problem, so, vals, a, b)
    eps = 0.02
    t = np.linspace(0.0, 1 / eps, 41)[:, None]
    x = np.linspace(0.0, 1.0, 23)[None, :] * (vals["l0"] + eps * vals["v"] * t)
    for order in (1, 2):
        got = lin.u(x, t, eps=eps, a=a, b=b, order=order, **vals)
        want = ref(x, t, eps, order=order)
        assert got.shape == want.shape
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))
    # the default is the module's order; order 2 differs from order 1 by O(eps)
    two = lin.u(x, t, eps=eps, a=a, b=b, **vals)
    one = lin.u(x, t, eps=eps, a=a, b=b, order=1, **vals)
    assert np.array_equal(two, lin.u(x, t, eps=eps, a=a, b=b, order=2, **vals))
    assert 1e-3 < np.max(np.abs(two - one)) < 10 * eps


def test_scattered_points_and_truncation_agree_with_the_grid():
    vals, a, b = CASES[0]
    eps = 0.02
    t = np.array([0.0, 3.0, 17.5, 40.0])
    x = np.array([0.1, 0.25, 0.3, 0.2])
    grid = lin.u(x[None, :], t[:, None], eps=eps, a=a, b=b, **vals)
    pts = lin.u(x, t, eps=eps, a=a, b=b, **vals)
    assert np.allclose(pts, np.diag(grid), rtol=0, atol=1e-13)
    one_mode = lin.u(x, t, eps=eps, a=a, b=b, modes=1, **vals)
    assert np.allclose(one_mode, lin.u(x, t, eps=eps, a=a[:1], b=b[:1], **vals), rtol=0, atol=1e-14)


@pytest.mark.parametrize("bad", [0, 3, 2.0, True, "2"])
def test_other_orders_are_refused_by_name(bad):
    vals, a, b = CASES[0]
    with pytest.raises(ValueError, match="order must be an int from 1 to 2"):
        lin.u(0.1, 1.0, eps=0.02, a=a, b=b, order=bad, **vals)


def test_eps_sweep_through_the_module():
    """Full PDE reference (solve_string, tol 1e-7 at order 2), sample defaults of the spec."""
    E = (0.04, 0.02, 0.01)
    slopes, errs = {}, {}
    for order in (1, 2):
        errs[order] = [problem.sample(lin, eps, order=order).error for eps in E]
        slopes[order] = np.polyfit(np.log(E), np.log(errs[order]), 1)[0]
    assert slopes[2] >= 1.8
    assert 0.8 <= slopes[1] <= 1.3
    assert errs[2][-1] <= 0.25 * errs[1][-1]
