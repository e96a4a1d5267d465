"""Derive and render derivations into memory: the step before :func:`~perturb.codegen.writer.write`.

:func:`build` first loads every named spec (``registry.load``: imports it, so syntax errors, unknown
symbols and a missing ``problem`` surface in a second or two, before any derivation starts; all broken
specs are reported together), then derives each one (in worker processes when ``jobs > 1``), renders its
three files, and returns them together with ``generated/__init__.py``.  It fails as a whole: if any
derivation raises, a :class:`BuildError` lists every failure and nothing is returned to be written.
``progress`` receives a line as each derivation finishes (completion order); the returned list is in
name order, so the summary does not depend on scheduling.  The slowest derivations start first and the
quick ones follow on the remaining worker (:func:`submission_order`, from the times of the last run kept
in ``out/.perturb/derive_seconds.json``).

Worker processes die with their parent: each worker asks the kernel for SIGKILL when its parent exits
(Linux ``prctl(PR_SET_PDEATHSIG)``) and, everywhere, runs a daemon thread that polls whether the parent
process is still alive and ends the worker with ``os._exit`` when it is not (a ``kill -9`` of
``perturb regen`` can leave no worker blocked on a result pipe).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from .. import registry
from ..errors import PerturbError, SpecError
from .runtime import runtime_files
from .writer import render, render_init


@dataclass(frozen=True)
class Built:
    """One derivation rendered: its files and a few facts for the summary table."""

    name: str
    files: dict[str, bytes]
    seconds: float
    title: str
    order: int
    functions: tuple[str, ...]


@dataclass
class BuildError(Exception):
    """One or more derivations failed; ``failures`` is ``[(name, one-line message)]``."""

    failures: list[tuple[str, str]] = field(default_factory=list)
    internal: bool = False

    def __str__(self) -> str:
        return "\n".join(msg for _, msg in self.failures)


def build_one(root: Path, name: str, order: int | None = None) -> Built:
    """Derive ``name`` and render its files."""
    start = time.perf_counter()
    ir = registry.derive(name, root, order)
    files = render(ir, source=registry.relative_source(name), sha256=registry.sha256(name, root), root=root)
    return Built(name, files, time.perf_counter() - start, ir.title, ir.order, tuple(b.name for b in ir.blocks))


PARENT_POLL_SECONDS = 0.5
"""How often a worker checks that the process that started the pool is still alive."""


def _parent_alive(pid: int, ppid: int) -> bool:
    """False once ``pid`` no longer exists or this process has been re-parented (its parent died)."""
    if os.getppid() != ppid:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # the pid exists (signal not permitted): still alive
        pass
    return True


def _die_with_parent(parent: int) -> None:
    """Pool initializer: end this worker when ``parent`` (the process running :func:`build`) dies."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1: SIGKILL when the parent exits
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl: the watcher still works
            pass
    ppid = os.getppid()  # the parent itself (fork) or the forkserver
    if not _parent_alive(parent, ppid):  # died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while _parent_alive(parent, ppid):
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="perturb-parent-watch", daemon=True).start()


def _worker(root: str, name: str, order: int | None) -> tuple[str, object]:
    try:
        return "ok", build_one(Path(root), name, order)
    except PerturbError as exc:
        return "spec", str(exc)
    except Exception as exc:  # noqa: BLE001 - engine bug: reported as internal, never hidden
        return "internal", f"derivations/{name}.py: internal error while deriving: {type(exc).__name__}: {exc}"


def build(root: Path, names: list[str], *, order: int | None = None, jobs: int = 1,
          progress: Callable[[str], None] | None = None) -> tuple[dict[str, bytes], list[Built]]:
    """All files of ``names`` plus ``__init__.py`` (listing every derivation), rendered in memory."""
    for n in names:
        registry.source(n, root)  # unknown names fail before any work
    preload = validate(root, names)  # broken specs fail before any derivation starts
    if preload:
        raise BuildError(preload)
    results: dict[str, tuple[str, object]] = {}
    if progress is not None:
        workers = min(jobs, len(names)) if jobs > 1 and len(names) > 1 else 1
        progress(f"deriving {len(names)} derivation(s) with {workers} worker(s): {', '.join(names)}")
    if jobs > 1 and len(names) > 1:
        # fork is cheapest, but unsafe once threads exist (e.g. after a dask client in the same process)
        ctx = multiprocessing.get_context("fork" if threading.active_count() == 1 else "forkserver")
        # results are collected in name order, so the output does not depend on scheduling
        nworkers = min(jobs, len(names))
        by_size = submission_order(root, names, nworkers)
        with ProcessPoolExecutor(max_workers=nworkers, mp_context=ctx,
                                 initializer=_die_with_parent, initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(_worker, str(root), n, order): n for n in by_size}
            pending = set(futures)
            while pending:  # report each derivation as it finishes
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: futures[f]):
                    results[futures[fut]] = fut.result()
                    _report(progress, futures[fut], results[futures[fut]])
    else:
        for n in names:
            results[n] = _worker(str(root), n, order)
            _report(progress, n, results[n])
    failures = [(n, msg) for n, (kind, msg) in results.items() if kind != "ok"]
    if failures:
        raise BuildError(failures, internal=any(results[n][0] == "internal" for n, _ in failures))
    built = [results[n][1] for n in names]
    if order is None:
        _remember_seconds(root, {b.name: b.seconds for b in built})
    files: dict[str, bytes] = {"__init__.py": render_init(registry.names(root)), **runtime_files()}
    for b in built:
        files.update(b.files)
    return files, built


TIMINGS = Path("out") / ".perturb" / "derive_seconds.json"
"""Where the last derivation times are kept (under the ignored ``out/``; used only for scheduling)."""


def expected_seconds(root: Path, names: list[str]) -> dict[str, float]:
    """Expected derivation time per name: the last measured one, else the spec's size / 100 bytes."""
    import json

    try:
        known = json.loads((root / TIMINGS).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        known = {}
    out = {}
    for n in names:
        value = known.get(n) if isinstance(known, dict) else None
        out[n] = float(value) if isinstance(value, (int, float)) else registry.source(n, root).stat().st_size / 100
    return out


def submission_order(root: Path, names: list[str], workers: int) -> list[str]:
    """The order derivations are handed to ``workers`` processes: the slowest ``workers - 1`` (as the
    last run measured them, :func:`expected_seconds`) first, so they start at once, then the rest
    quickest first, so that quick results are reported within seconds while the long ones run (with
    the slowest on its own worker the total time stays that of the slowest, when it dominates)."""
    cost = expected_seconds(root, names)
    slow_first = sorted(names, key=lambda n: (-cost[n], n))
    return slow_first[: workers - 1] + slow_first[workers - 1:][::-1]


def _remember_seconds(root: Path, seconds: dict[str, float]) -> None:
    import json

    path = root / TIMINGS
    try:
        known = json.loads(path.read_text(encoding="utf-8"))
        known = known if isinstance(known, dict) else {}
    except (OSError, ValueError):
        known = {}
    known.update({k: round(v, 2) for k, v in seconds.items()})
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(known, sort_keys=True, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, path)
    except OSError:  # a read-only tree: scheduling falls back to spec sizes
        pass


def validate(root: Path, names: list[str]) -> list[tuple[str, str]]:
    """``[(name, message)]`` for every spec of ``names`` that does not load (``registry.load``)."""
    failures = []
    for n in names:
        try:
            registry.load(n, root)
        except PerturbError as exc:
            failures.append((n, str(exc)))
    return failures


def _report(progress: Callable[[str], None] | None, name: str, result: tuple[str, object]) -> None:
    if progress is None:
        return
    kind, value = result
    if kind == "ok":
        progress(f"derived {name} in {value.seconds:.1f} s")
    else:
        progress(f"FAILED {name}")


__all__ = ["BuildError", "Built", "SpecError", "build", "build_one", "expected_seconds", "submission_order",
           "validate"]
