"""The driver (perturb.compiler.compile): stages are pure, the log is assembled from their steps, no
id()-keyed caches, and the string ordered at Omega = 2 pi + eps delta is refused by name."""

import dataclasses
import gc
import re
import weakref
from pathlib import Path

import pytest
import sympy as sp

from perturb.amplitude import Chain, ClosedForm, SubChain
from perturb.compiler import compile
from perturb.methods.multiple_scales import MULTIPLE_SCALES
from perturb.oscillators import Oscillators

ROOT = Path(__file__).resolve().parents[1]
t, eps = sp.symbols("t epsilon", positive=True)
x = sp.Function("x")


def duffing(order: int = 2) -> Oscillators:
    return Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps * x(t) ** 3], unknowns=[x(t)], time=t, eps=eps,
                       order=order, name="duffing", title="Free Duffing oscillator")


def _load(name: str):
    from perturb import registry
    return registry.load(name, ROOT)


def _steps_equal(a, b) -> bool:
    return [(s.title, s.prose, s.equations, s.labels) for s in a] == [(s.title, s.prose, s.equations, s.labels)
                                                                      for s in b]


@pytest.mark.parametrize("name", ["duffing", "mathieu", "duffing_forced"])
def test_no_pass_mutates_its_input_and_two_runs_agree(name):
    problem = _load(name)
    first = compile(problem, check_pure=True)     # AssertionError if a pass changes a record it received
    second = compile(problem)
    assert first is not second
    assert [n for n, _ in first.pass_steps] == [p.name for p in MULTIPLE_SCALES.for_kind("oscillators")]
    assert _steps_equal(first.steps, second.steps)
    assert first.ir.blocks == second.ir.blocks
    assert first["modulation"] == second["modulation"]


def test_the_log_is_assembled_once_from_the_steps_of_every_pass():
    art = compile(duffing())
    log = art.log
    assert [s.title for s in log] == [s.title for _, steps in art.pass_steps for s in steps]
    assert log is not art.log                      # a new log on every access
    ir1, ir2 = art.module_ir(), art.module_ir()
    ir1.derivation.add("A figure", "appended by a caller")
    assert len(ir2.derivation) == len(art.steps) == len(ir1.derivation) - 1


def test_frozen_records_refuse_changes():
    art = compile(duffing())
    with pytest.raises(dataclasses.FrozenInstanceError):
        art["modulation"].F = ()
    with pytest.raises(TypeError):
        art["expansion"].x[0][0][sp.Integer(5)] = 1
    with pytest.raises(TypeError):
        art["expansion"].DA[1] = ()
    with pytest.raises(dataclasses.FrozenInstanceError):
        art["orders"][0].n = 3
    with pytest.raises(TypeError):
        art["expansion"].DA = {}


def test_a_pass_cannot_replace_a_record():
    from perturb.methods.base import Pass
    bad = MULTIPLE_SCALES.replace("bad", "oscillators",
                                  steady=Pass("steady", lambda r: ({"normal": None, "steady": None}, ())))
    with pytest.raises(RuntimeError, match="re-made the record"):
        compile(duffing(), method=bad)


def test_the_purity_check_catches_a_pass_that_mutates_its_input():
    from perturb.methods.base import Pass

    def sloppy(r):
        r["normal"].notes.append("changed in place")
        return {"steady": None}, ()

    with pytest.raises(AssertionError, match="mutated the record 'normal'"):
        compile(duffing(1), method=MULTIPLE_SCALES.replace("sloppy", "oscillators", steady=Pass("steady", sloppy)),
                check_pure=True)


def test_stop_and_resume_give_the_full_run():
    problem = duffing(1)
    part = compile(problem, stop_after="modulation")
    assert part.ir is None and "steady" not in part.records
    full = compile(problem, resume=part)
    assert full.ir is not None and _steps_equal(full.steps, compile(problem).steps)


def test_no_module_level_cache_keyed_by_id():
    """No ``id(...)`` anywhere in the engine: caches live on the records that own them."""
    offenders = []
    for path in sorted((ROOT / "perturb").rglob("*.py")):
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if re.search(r"(?<![\w.])id\(", line.split("#")[0]):
                offenders.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()}")
    assert not offenders, offenders


def test_a_derived_problem_can_be_garbage_collected():
    problem = duffing(1)
    problem.derive()
    ref = weakref.ref(problem)
    del problem
    gc.collect()
    assert ref() is None


@pytest.fixture(scope="module")
def root_2pi():
    """The repository, whose derivations/vertical_string_harmonic_2pi.py orders Omega = 2 pi + eps delta."""
    return ROOT


def test_string_at_2pi_solves_every_mode_through_the_registry(root_2pi):
    """The Omega = 2 pi ordering loaded through the registry (wave 1: ValueError 'too many values to unpack',
    reported as an internal error; then refused by name as a sub-chain): every mode is now solved, the
    residue classes continued to the whole line (tests/test_continua_2pi.py)."""
    from perturb import registry
    from perturb.amplitude.solutions import LineChain

    problem = registry.load("vertical_string_harmonic_2pi", root_2pi)
    sol = problem.analyse().solution
    assert isinstance(sol, LineChain) and sol.step == 2 and not isinstance(sol, (Chain, ClosedForm, SubChain))
    assert [(d.site, d.source) for d in sol.chain.defects] == [(-1, 1), (1, -1)]   # the gamma coupling


def test_string_passes_are_pure(root_2pi):
    from perturb import registry

    problem = registry.load("vertical_string_harmonic_2pi", root_2pi)
    art = compile(problem, stop_after="analysis", check_pure=True)
    assert [n for n, _ in art.pass_steps][-1] == "analysis"
    assert _steps_equal(art.steps, problem.analyse().steps)
    assert art["solution"].chain.alpha == problem.analyse().solution.chain.alpha
    assert [b.name for b in compile(problem, resume=art)["ir"].blocks] == ["amplitudes", "u", "alpha"]


def test_every_string_pass_including_lowering_is_pure_and_repeatable():
    """The linear string through every pass with the purity check, and again through the problem's own
    entry point: the same log and the same blocks."""
    problem = _load("vertical_string_linear")
    art = compile(problem, check_pure=True)
    assert [n for n, _ in art.pass_steps] == [p.name for p in MULTIPLE_SCALES.for_kind("field")]
    assert isinstance(art["solution"], ClosedForm)
    ir = problem.derive()
    assert _steps_equal(art.steps, ir.derivation.steps)
    assert art.ir.blocks == ir.blocks


def test_check_pure_sees_mutable_matrices_and_arrays_changed_in_place():
    """The purity check must see a mutable SymPy Matrix or a numpy array changed in place (both used to
    be kept by reference, so a mutation compared equal to itself; an array made the check crash)."""
    import numpy as np

    from perturb.compiler import _assert_unchanged, _snapshot

    m, a = sp.Matrix([[1, 2], [3, 4]]), np.zeros(3)
    for records, mutate in (({"m": m}, lambda: m.__setitem__((0, 0), 99)),
                            ({"a": a}, lambda: a.__setitem__(0, 1.0)),
                            ({"r": (m, [a])}, lambda: m.__setitem__((1, 1), 7))):
        before = _snapshot(records)
        _assert_unchanged("p", before, records)             # unchanged: no error
        mutate()
        with pytest.raises(AssertionError, match="mutated the record"):
            _assert_unchanged("p", before, records)
