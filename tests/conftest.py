"""Session-wide sharing of the real derivations: one spec object per ``derivations/NAME.py``.

A spec memoises what is computed from it (``StringProblem._memo``, the oscillators' records): the
analysis, the order-2 pass, the lowered IR.  Those caches are per *object*, and the suite used to hold
two objects per spec file: ``import derivations.NAME`` (the test files' imports) and
``perturb.registry.load(NAME, ROOT)`` (the CLI's loader, cached per process and file content), so the
linear string was derived once through each and its order-2 pass once more per test file that derived
it directly.  Here, before any test module is imported, ``derivations.NAME`` is made the module the
registry loaded: ``from derivations.vertical_string_linear import problem`` and
``registry.load("vertical_string_linear", ROOT)`` are then the same object, and every test that derives
it shares one derivation per session.  Nothing is derived here (the first test that asks pays); a spec
that does not load (e.g. one being written) is left to the normal import, which reports it.

In a session that also runs the full build (``codegen_fixtures.real_build``: every derivation in two
worker processes, for test_codegen_generated and test_regen; the whole suite), that build and
test_regen's ``perturb regen --check`` start at collection, in the background, and the records the build's
workers memoised are copied into the shared specs before the first test that uses them
(:func:`_hydrate`): those the build derived (the analyses and lowered IRs of compile(), the linear
string's order-2 record, the scaled problems) are then not derived again in this process.  A memoised
compile() run holds its spec (``resume=`` wants that very object): it is pickled with the spec as a
reference and loaded bound to the shared spec (``codegen_fixtures.build_loads``).  Records that a pickle
round trip does not give back equal are not copied: those run here, once.

Tests that check purity or repeatability still derive afresh where that is their subject (they call
:func:`perturb.compiler.compile` themselves, or load a separate copy of the spec file).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:       # derivations/, generated/ from the repository (as the test files expect)
    sys.path.insert(0, str(ROOT))


def _share_specs() -> None:
    import derivations  # the namespace package of the repository's specs
    from perturb import registry
    from perturb.errors import PerturbError

    for name in registry.names(ROOT):
        try:
            problem = registry.load(name, ROOT)
        except PerturbError:
            continue
        module = sys.modules.get(f"_perturb_derivation_{name}")
        if module is None or getattr(module, "problem", None) is not problem:
            continue                    # the registry's module naming changed: share nothing for it
        sys.modules[f"derivations.{name}"] = module
        setattr(derivations, name, module)


_share_specs()

_USES_SPECS = re.compile(r"from derivations[. ]|import derivations\.|registry\.load\(")
_hydrated: list[bool] = []


def _hydrate() -> None:
    """Copy what the session's build (:func:`codegen_fixtures.real_specs`: every derivation, derived once
    in two worker processes, shared with ``test_codegen_generated`` and ``test_regen``) memoised into the
    shared spec objects: a test's ``problem.derive()`` or ``analyse()`` then reuses the build's records
    (the compile() runs, the order-2 pass, the scaled problem) instead of deriving them again.  Only
    entries the build found faithful (equal after a pickle round trip) and the shared spec does not hold
    yet are loaded, and only into a spec equal to the build's (same file content); anything else is
    derived in-process."""
    if _hydrated:
        return
    _hydrated.append(True)
    from codegen_fixtures import build_loads, real_specs

    from perturb import registry
    from perturb.errors import PerturbError

    try:
        built_specs = real_specs(str(ROOT))
    except AssertionError:              # the build failed: its own tests report it; derive in-process
        return
    for name, (built, entries) in built_specs.items():
        try:
            shared = registry.load(name, ROOT)
        except PerturbError:            # a spec that no longer loads: nothing to share
            continue
        if type(shared) is not type(built) or shared != built:
            continue
        memo = getattr(shared, "_memo", None)       # StringProblem._memo, Oscillators._runs
        memo = getattr(shared, "_runs", None) if memo is None else memo
        if isinstance(memo, dict):
            for key, data in entries.items():      # bound to the shared spec (compile() runs hold it)
                if key not in memo:
                    memo[key] = build_loads(data, shared)


_build_collected: list[bool] = []


def _source(item) -> str:
    try:
        return Path(str(item.fspath)).read_text()
    except OSError:
        return ""


#: ``perturb regen --check`` of the real tree under this seed: started with the session when the test that
#: runs it is collected (tests/test_regen.py collects it with codegen_fixtures.background)
REGEN_CHECK = ([sys.executable, "-m", "perturb.cli", "regen", "--check"], "98765", str(ROOT))


@pytest.hookimpl(trylast=True)          # after -k/-m deselection: only what will run
def pytest_collection_modifyitems(items) -> None:
    """Share the build's derivations only in a session that runs the build anyway (a test file using
    ``real_build``: the whole suite): a run of one test file derives in-process what it needs.

    The session's two full derivations in subprocesses (the build, and ``regen --check``) start now, in
    the background: each runs two workers, and most tests run in this one process, so without this one of
    the two cores idles for most of the session while the builds later run alone."""
    from codegen_fixtures import start_background, start_build

    files = {str(item.fspath): item for item in items}
    _build_collected[:] = [any("real_build(" in _source(item) for item in files.values())]
    if any(_build_collected):
        start_build(str(ROOT))
    if any(item.name == "test_real_derivations_regen_identical_across_seeds_and_current" for item in items):
        start_background(*REGEN_CHECK)


def pytest_configure(config) -> None:
    """Under pytest-xdist (``python -m pytest -n auto``), the controller makes one directory that its workers
    share (``codegen_fixtures.SHARED_ENV``): the first worker to collect the build (or ``regen --check``)
    starts it there and every worker reads the same result, so each full derivation still runs once."""
    import os
    import tempfile

    from codegen_fixtures import SHARED_ENV

    if getattr(config.option, "numprocesses", None) and not hasattr(config, "workerinput"):
        os.environ[SHARED_ENV] = tempfile.mkdtemp(prefix="perturb-tests-")
        config._perturb_shared = os.environ[SHARED_ENV]


def _importable(cls: type) -> bool:
    """Whether a fresh interpreter finds the module of ``cls`` (builtins, or a top-level package on sys.path)."""
    import importlib.machinery

    top = cls.__module__.split(".")[0]
    return top in sys.builtin_module_names or importlib.machinery.PathFinder.find_spec(top, sys.path) is not None


@pytest.hookimpl(tryfirst=True)
def pytest_warning_recorded(warning_message, when, nodeid, location) -> None:
    """pytest-xdist sends a worker's recorded warning to the controller by the module and name of its class,
    and the controller imports that module.  The ValidityWarning of a module loaded from memory (a ``perturb
    export`` file: its runtime is private) has no importable module, and the controller crashed on it.  Such
    a warning goes on as its nearest importable base class (UserWarning for a ValidityWarning), same text."""
    if not hasattr(warning_message, "category") or warning_message.category is None:
        return
    if _importable(warning_message.category):
        return
    base = next(c for c in warning_message.category.__mro__ if _importable(c))
    warning_message.category = base
    if isinstance(warning_message.message, Warning):
        warning_message.message = base(*warning_message.message.args)


def pytest_unconfigure(config) -> None:
    import os
    import shutil

    from codegen_fixtures import SHARED_ENV

    shared = getattr(config, "_perturb_shared", None)
    if shared:
        shutil.rmtree(shared, ignore_errors=True)
        os.environ.pop(SHARED_ENV, None)


def pytest_sessionfinish(session) -> None:
    from codegen_fixtures import stop_background
    stop_background()


def pytest_runtest_setup(item) -> None:
    """Before the first test of a file that uses the repository's specs, share the build's derivations."""
    if _hydrated or not any(_build_collected):
        return
    if _USES_SPECS.search(_source(item)):
        _hydrate()


@pytest.fixture(scope="session")
def linear_string():
    """The shared spec of ``derivations/vertical_string_linear.py`` (order 2)."""
    import derivations.vertical_string_linear as d
    if any(_build_collected):
        _hydrate()
    return d.problem


@pytest.fixture(scope="session")
def linear_second_order(linear_string):
    """The shared :class:`~perturb.continuum.second_order.SecondOrder` record of the linear string: the
    one its ``resolve_order(2)`` memoised (the record every order-2 derivation of that spec uses)."""
    from perturb.continuum.second_order import second_order_pass
    out, _steps = second_order_pass({"problem": linear_string})
    return out["second_order"]
