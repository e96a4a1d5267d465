"""The Problem protocol: both classes implement it, and check_form() refuses unsupported forms up front."""

from pathlib import Path

import pytest
import sympy as sp

from perturb import registry
from perturb.errors import SpecError
from perturb.oscillators import Oscillators
from perturb.problems import Problem
from perturb.problems.field import StringProblem

ROOT = Path(__file__).resolve().parents[1]
t, eps = sp.symbols("t epsilon", positive=True)
x = sp.Function("x")


@pytest.mark.parametrize("name", registry.names(ROOT))
def test_every_derivation_is_a_problem_of_a_known_kind(name):
    problem = registry.load(name, ROOT)
    assert isinstance(problem, Problem)
    assert problem.kind in ("oscillators", "field")
    problem.check_form()
    assert problem.resolve_order(None) == problem.order


def test_the_user_facing_imports_still_work():
    from perturb.continuum.spec import StringProblem as S
    from perturb.problems.oscillators import Oscillators as O
    assert S is StringProblem and O is Oscillators


def test_an_oscillator_without_second_derivative_is_refused_before_deriving():
    p = Oscillators(equations=[x(t).diff(t) + x(t)], unknowns=[x(t)], time=t, eps=eps, name="first")
    with pytest.raises(SpecError, match="no second derivative") as info:
        p.derive()
    assert info.value.where == "equations" and "omega^2" in info.value.hint


def test_a_third_order_oscillator_is_refused_before_deriving():
    p = Oscillators(equations=[x(t).diff(t, 3) + x(t).diff(t, 2) + x(t)], unknowns=[x(t)], time=t, eps=eps)
    with pytest.raises(SpecError, match="order 3"):
        p.check_form()


def _string(**changes):
    from derivations.vertical_string_linear import problem
    return problem.with_ordering(**changes)


def test_a_beam_operator_is_refused_by_the_string_class():
    base = _string()
    u = base.unknown
    with pytest.raises(SpecError, match="order 4") as info:
        _string(equation=base.equation + u.diff(base.x, 4)).check_form()
    # beams are accepted with two rows per end (pinned); the string's u = 0 alone does not fit order 4
    assert "beam" in info.value.hint and info.value.where == "boundary"


def test_a_nonlinear_string_is_refused():
    base = _string()
    with pytest.raises(SpecError, match="not linear"):
        _string(equation=base.equation + base.unknown ** 3).check_form()


def test_a_string_without_u_xx_is_refused():
    base = _string()
    u = base.unknown
    with pytest.raises(SpecError, match="second derivative of u in x"):
        _string(equation=u.diff(base.t, 2) + u.diff(base.x)).check_form()
