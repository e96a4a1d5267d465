"""Every shipped evaluator gives the wave-1 numbers (issue 9 acceptance: 1e-9 relative).

The reference values were computed once from the modules of commit 4fa5713 by
``benchmarks/wave1_values.py`` on the calls of ``tests/data/wave1_cases.py`` and are stored in
``tests/data/wave1_values.npz`` (so the test needs no git).  Each output is compared pointwise:
``|new - old| <= 1e-9 * max(|old|, max|old| * 1e-3)`` (relative, with a floor near zeros of a
sign-changing output at one thousandth of its scale).
"""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))
import wave1_cases as W

VALUES = np.load(DATA / "wave1_values.npz")


def test_fixture_covers_every_case_and_module():
    assert sorted(VALUES.files) == sorted(c[0] for c in W.CASES)
    assert {c[1] for c in W.CASES} == set(W.MODULES)


@pytest.mark.parametrize("case", W.CASES, ids=[c[0] for c in W.CASES])
def test_same_numbers_as_wave1(case):
    module = importlib.import_module(f"generated.{case[1]}")
    if case[2] == "u" and getattr(module, "ORDER", 1) > 1:   # the wave-1 numbers are first order
        case = (*case[:4], {**case[4], "order": 1})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = W.evaluate(module, case)
    ref = VALUES[case[0]]
    assert got.shape == ref.shape
    finite = np.isfinite(ref)
    assert np.array_equal(finite, np.isfinite(got)), "non-finite entries moved"
    scale = np.max(np.abs(ref[finite])) if finite.any() else 0.0
    tol = 1e-9 * np.maximum(np.abs(ref[finite]), 1e-3 * scale)
    err = np.abs(got[finite] - ref[finite])
    assert np.all(err <= tol), f"max relative error {np.max(err / np.maximum(tol * 1e9, 1e-300)):.3e}"
