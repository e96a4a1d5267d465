"""Issue 13 on every shipped evaluator: non-finite data and parameters refused by name, eps checked
(non-finite, strings), removable singularities continuous (the linear string at v -> 0).

The calls are the wave-1 cases of tests/data/wave1_cases.py (valid inputs for every function of every
module); each test spoils one input of each call.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "data"))
import wave1_cases as W

CASES = [c for c in W.CASES if c[2] != "validity_time"]


def _call(case, args=None, **change):
    _, module, function, a, kw = case
    f = getattr(importlib.import_module(f"generated.{module}"), function)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return f(*(a if args is None else args), **{**kw, **change})


def _spoil(value, bad):
    arr = np.array(value, dtype=float)
    arr.flat[arr.size // 2] = bad
    return arr


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_keyword_inputs_are_refused_by_name(case, bad):
    for name, value in case[4].items():
        with pytest.raises(ValueError, match=rf"{case[2]}\(\): {name} must be (finite|None or a positive int)"):
            _call(case, **{name: _spoil(value, bad)})


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_non_finite_positional_inputs_are_refused_by_name(case):
    _, module, function, args, _ = case
    names = list(inspect.signature(getattr(importlib.import_module(f"generated.{module}"), function)).parameters)
    for i in range(len(args)):
        spoiled = list(args)
        spoiled[i] = _spoil(args[i], np.nan)
        with pytest.raises(ValueError, match=rf"{function}\(\): {names[i]} must be finite"):
            _call(case, spoiled)


@pytest.mark.parametrize("case", CASES[::4], ids=[c[0] for c in CASES[::4]])
def test_eps_strings_and_infinities_are_refused(case):
    with pytest.raises(ValueError, match="eps must be finite"):
        _call(case, eps=np.inf)
    with pytest.raises(TypeError, match="eps must be a real number"):
        _call(case, eps="0.1")


def test_linear_string_is_continuous_through_v_zero():
    # issue 13: the phase log((eps t v + l0)/l0)/(eps v) cancelled catastrophically as v -> 0
    from generated import vertical_string_linear as lin

    kw = {"eps": 0.02, "mu": 1.0, "l0": 0.5, "a": [1.0, 0.5], "b": [0.3]}
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # no RuntimeWarning at v = 0
        assert lin.u(0.2, 40.0, v=0.0, order=1, **kw) == pytest.approx(0.88693, abs=1e-5)   # first order
        u0 = lin.u(0.2, 40.0, v=0.0, **kw)                   # the module's order (2), checked below
        for v in (1e-12, 1e-14, 2.2e-16, -2.2e-16, -1e-14, -1e-12):
            assert abs(lin.u(0.2, 40.0, v=v, **kw) - u0) <= 1e-9, v


def test_parameter_domains_from_the_spec():
    # issue 13: duffing.x(a0=100) was accepted although eps a0^2 = 1000; a spec's positive symbols
    from generated import duffing, duffing_forced, internal_resonance_12

    with pytest.warns(duffing.ValidityWarning, match=r"x\(\): a0\*\*2\*eps = 1000 is not small \(> 0.3\): "
                                                      r"the expansion treats the degree-3 terms"):
        duffing.x(np.linspace(0, 1, 3), eps=0.1, a0=100.0)
    with pytest.warns(duffing.ValidityWarning, match=r"a0\*\*2\*eps\*Abs\(alpha\) = 2.5 is not small"):
        duffing_forced.slow_flow(np.array([0.0, 0.1]), eps=0.1, a0=5.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        duffing.x(np.linspace(0, 1, 3), eps=0.1, a0=1.0)
        duffing_forced.slow_flow(np.array([0.0, 0.1]), eps=0.1, a0=5.0, alpha=0.0)   # no cubic term
    with pytest.raises(ValueError, match=r"x\(\): omega_1 must be > 0: the spec declares omega_1 positive"):
        internal_resonance_12.x(1.0, eps=0.1, omega_1=-1.0)
    assert len(internal_resonance_12.VALIDITY_CONDITIONS) == 3
