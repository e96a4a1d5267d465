"""The ``perturb`` command line.

Commands (``perturb COMMAND --help`` for each):

* ``perturb list`` — the derivations, their generated files and whether those match the spec's hash,
  and their verification records (slope and verdict when current, else why not);
* ``perturb derive NAME... [--order N] [--show] [--out DIR]`` — derive and summarise (write to DIR);
* ``perturb regen [NAME...] [--check] [--jobs N]`` — derive and (re)write ``generated/`` atomically, or
  with ``--check`` only compare (exit 1 naming each stale, missing, extra or stray temporary file; a
  stray, whose writer is gone, is also removed);
  every spec is loaded before any derivation starts, and each result is reported as it completes;
* ``perturb latex NAME [--pdf]`` — write the appendix ``generated/NAME.tex`` (+ ``NAME_body.tex``) and
  compile it into ``out/NAME/`` (latexmk when installed, else pdflatex rerun until its .aux/.out/.toc
  settle, at most 4 runs);
* ``perturb check NAME [--eps ...] [--tmax T] [--order N] [--out DIR] [--record] [--rederive]`` —
  ε-sweep against the numerical solve of the full problem; table, figures, exit 1 when the fitted slope
  is outside its band.  It imports the committed ``generated/NAME.py`` when that file's header hash
  matches the spec (and its ORDER the requested order), and re-derives only when it is stale (saying
  so).  ``--record`` stores the result as ``generated/NAME_verification.json``
  (:class:`perturb.verify.Record`, tagged with the spec hash and order);
* ``perturb sweep NAME --grid P=LO:HI:N ... --eps E [--scheduler ADDR]`` — parameter map on dask.

The project root is ``--root``, or else the nearest ancestor of the working directory that contains
``derivations/``; outside a project every command refuses (exit 2) rather than operate on the clone
perturb happens to be installed from.

Verification records and ``regen --check``: a record whose spec hash or order no longer matches, or
whose derivation is gone, is reported (``stale record: generated/NAME_verification.json (...)``) but
does not change the exit code: regen cannot refresh a record (that takes the numerical solves of
``perturb check NAME --record``), and the appendix states plainly that no current record exists.

Exit codes: 0 success; 1 stale ``generated/``, failed check or missing tool; 2 bad spec or usage (one
line, no traceback); 3 internal error (``--traceback`` shows it).
"""

from __future__ import annotations

import argparse
import ast
import atexit
import hashlib
import importlib
import importlib.machinery
import importlib.util
import math
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import __version__, registry
from .errors import PerturbError, SpecError

EXIT_OK, EXIT_FAIL, EXIT_SPEC, EXIT_INTERNAL = 0, 1, 2, 3


def _err(msg: str) -> None:
    print(f"perturb: error: {msg}", file=sys.stderr)


def _progress(msg: str) -> None:
    print(f"  {msg}", file=sys.stderr, flush=True)


def _table(rows: list[list[str]], head: list[str]) -> str:
    widths = [max(len(str(r[i])) for r in [head] + rows) for i in range(len(head))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    lines = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*map(str, r)) for r in rows]
    return "\n".join(line.rstrip() for line in lines)


def _short(text: str, width: int = 48) -> str:
    """``text`` cut at a comma to at most ``width`` characters (``, ...`` marks the cut)."""
    return text if len(text) <= width else text[: width - 3].rsplit(",", 1)[0] + ", ..."


def _header_hash(path: Path) -> str | None:
    try:
        first = path.read_text(encoding="utf-8").split("\n", 1)[0]
    except OSError:
        return None
    marker = "(sha256 "
    return first.split(marker, 1)[1].split(")", 1)[0] if marker in first else None


def _module_facts(path: Path) -> dict[str, Any]:
    """TITLE, ORDER and function names of a generated module, read without importing it."""
    facts: dict[str, Any] = {}
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"))
    except (OSError, SyntaxError):
        return facts
    for node in tree.body:
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            target = node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 else \
                getattr(node, "target", None)
            # NAME = value, or NAME1, NAME2 = value1, value2
            pairs = [(target, node.value)] if isinstance(target, ast.Name) else (
                list(zip(target.elts, node.value.elts))
                if isinstance(target, ast.Tuple) and isinstance(node.value, ast.Tuple)
                and len(target.elts) == len(node.value.elts) else [])
            for name, value in pairs:
                if isinstance(name, ast.Name) and name.id in ("TITLE", "ORDER"):
                    try:
                        facts[name.id] = ast.literal_eval(value)
                    except ValueError:
                        pass
        elif isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            facts.setdefault("functions", []).append(node.name)
    return facts


# --- commands ----------------------------------------------------------------------------------------

def _record_column(root: Path, name: str, order: Any) -> str:
    from .verify import load_record, record_status

    try:
        rec = load_record(name, root)
    except PerturbError:
        return "unreadable"
    if rec is None:
        return "-"
    status = record_status(rec, registry.sha256(name, root), order if isinstance(order, int) else -1)
    return f"slope {rec.slope:.3f} {'ok' if rec.ok else 'FAIL'}" if status == "current" else status


def cmd_list(args: argparse.Namespace, root: Path) -> int:
    names = registry.names(root)
    rows = []
    for n in names:
        py = root / "generated" / f"{n}.py"
        facts = _module_facts(py)
        if not py.is_file():
            status = "not generated"
        elif _header_hash(py) == registry.sha256(n, root):
            status = "spec hash ok"
        else:
            status = "spec changed: run perturb regen"
        fns = _short(", ".join(f for f in facts.get("functions", []) if f != "validity_time") or "-")
        rows.append([n, facts.get("ORDER", "-"), status, _record_column(root, n, facts.get("ORDER")),
                     facts.get("TITLE", ""), fns])
    if not rows:
        print(f"no derivations in {root / 'derivations'}")
        return EXIT_OK
    print(_table(rows, ["name", "order", "generated/", "verification record", "title", "functions"]))
    return EXIT_OK


def _build(args: argparse.Namespace, root: Path, names: list[str], order: int | None = None):
    from .codegen.build import BuildError, build

    try:
        return build(root, names, order=order, jobs=getattr(args, "jobs", 1), progress=_progress)
    except BuildError as exc:
        for _, msg in exc.failures:
            _err(msg)
        raise SystemExit(EXIT_INTERNAL if exc.internal else EXIT_SPEC) from None


def cmd_regen(args: argparse.Namespace, root: Path) -> int:
    from .codegen.writer import compare, write

    full = not args.names
    names = args.names or registry.names(root)
    start = time.perf_counter()
    files, built = _build(args, root, names)
    gen = root / "generated"
    if args.check:
        problems = compare(gen, files, full=full)
        for status, name in problems:
            print(f"{status}: generated/{name}")
            if status == "stray":  # its writer is dead, so it can never be completed: remove it now
                (gen / name).unlink(missing_ok=True)
                print(f"removed stray temporary file generated/{name} (its writer is gone)")
        for line in _record_notes(root, built, full):
            print(line)
        if problems:
            print(f"generated/ is not current ({len(problems)} file(s)); run `perturb regen`", file=sys.stderr)
            return EXIT_FAIL
        print(f"generated/ is current ({len(files)} files, {len(built)} derivations, "
              f"{time.perf_counter() - start:.1f} s)")
        return EXIT_OK
    actions = write(gen, files, prune=full)
    changed = {n for a, n in actions}
    rows = [[b.name, b.order, f"{b.seconds:.1f}",
             sum(1 for f in b.files if f in changed), _short(", ".join(b.functions))] for b in built]
    print(_table(rows, ["name", "order", "seconds", "files changed", "functions"]))
    for action, name in actions:
        if action == "removed":
            what = "stray temporary file" if name.startswith(".") else "stale"
            print(f"removed {what} generated/{name}")
    for line in _record_notes(root, built, full):
        print(line)
    print(f"regenerated {len(built)} derivation(s) in {time.perf_counter() - start:.1f} s; "
          f"{len(actions)} file(s) changed")
    return EXIT_OK


def _record_notes(root: Path, built: list, full: bool) -> list[str]:
    """One line per verification record that is not current (stale hash or order, or orphaned)."""
    from .verify import RECORD_SUFFIX, load_record, record_path, record_status

    lines = []
    for b in built:
        status = record_status(load_record(b.name, root), registry.sha256(b.name, root), b.order)
        if status.startswith("stale"):
            lines.append(f"stale record: generated/{record_path(b.name, root).name} ({status[7:]}); "
                         f"run `perturb check {b.name} --record`")
    if full:
        known = set(registry.names(root))
        for path in sorted((root / "generated").glob(f"*{RECORD_SUFFIX}")):
            name = path.name[: -len(RECORD_SUFFIX)]
            if name not in known:
                lines.append(f"stale record: generated/{path.name} (no derivation {name!r}); delete it")
    return lines


def cmd_derive(args: argparse.Namespace, root: Path) -> int:
    import sympy as sp

    for name in args.names:
        ir = registry.derive(name, root, args.order)
        print(f"{ir.name}: {ir.title} (order {ir.order}, {ir.kind})")
        if ir.summary:
            print("  " + ir.summary.strip().replace("\n", "\n  "))
        print(f"  valid for 0 <= t <= {sp.sstr(ir.validity_time)}")
        print(f"  parameters: {', '.join(p.name for p in ir.params) or '-'}")
        print(f"  functions: {', '.join(f'{b.name} ({b.macro})' for b in ir.blocks)}")
        for cname, value in ir.constants:
            print(f"  {cname} = {sp.sstr(value) if isinstance(value, sp.Basic) else value}")
        print(f"  derivation: {len(ir.derivation)} steps")
        for i, step in enumerate(ir.derivation, 1):
            print(f"    {i:2d}. {step.title}")
            if args.show:
                for eq in step.equations:
                    print(f"          {sp.sstr(eq)}")
        if args.out:
            from .codegen.writer import render, write

            files = render(ir, source=registry.relative_source(name), sha256=registry.sha256(name, root),
                           root=root)
            write(Path(args.out), files, prune=False)
            print(f"  wrote {', '.join(sorted(files))} to {args.out}")
    return EXIT_OK


def cmd_latex(args: argparse.Namespace, root: Path) -> int:
    from .codegen.writer import write

    files, _ = _build(args, root, [args.name])
    tex = {k: v for k, v in files.items() if k.endswith(".tex")}
    write(root / "generated", tex, prune=False)
    print(f"wrote generated/{args.name}.tex and generated/{args.name}_body.tex")
    if not args.pdf:
        return EXIT_OK
    return compile_pdf(root, args.name)


def cmd_export(args: argparse.Namespace, root: Path) -> int:
    """One self-contained evaluator file: generated/NAME.py with the runtime inlined."""
    from .codegen.runtime import export

    name = args.name
    if generated_status(root, name) == "current":
        source = (root / "generated" / f"{name}.py").read_text(encoding="utf-8")
    else:
        print(f"re-deriving {name}: generated/{name}.py is {generated_status(root, name)}", file=sys.stderr)
        files, _ = _build(args, root, [name])
        source = files[f"{name}.py"].decode()
    out = Path(args.out) if args.out else root / "out" / name / f"{name}.py"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(export(source), encoding="utf-8")
    print(f"wrote {out} (self-contained: numpy only, the perturb runtime inlined)")
    return EXIT_OK


LATEX_MAX_RUNS = 4
"""pdflatex is rerun while its auxiliary files (.aux, .out, .toc) change, at most this often."""


def _aux_state(outdir: Path, name: str) -> dict[str, str]:
    return {ext: hashlib.sha256((outdir / f"{name}{ext}").read_bytes()).hexdigest()
            for ext in (".aux", ".out", ".toc") if (outdir / f"{name}{ext}").is_file()}


def compile_pdf(root: Path, name: str) -> int:
    """Compile generated/NAME.tex into out/NAME/ (run from the root, so figure paths resolve).

    With latexmk installed, ``latexmk -pdf`` decides how often to run pdflatex.  Otherwise pdflatex is
    run, and rerun while the .aux/.out/.toc it writes change (cross references, the PDF outline), at
    most :data:`LATEX_MAX_RUNS` times.
    """
    tex = str(Path("generated") / f"{name}.tex")
    exe = shutil.which("pdflatex")
    if exe is None:
        _err("pdflatex not found; install a LaTeX engine (Debian: apt-get install texlive-latex-base "
             f"texlive-latex-recommended lmodern) or compile generated/{name}.tex yourself")
        return EXIT_FAIL
    outdir = root / "out" / name
    outdir.mkdir(parents=True, exist_ok=True)
    flags = ["-interaction=nonstopmode", "-halt-on-error", f"-output-directory={outdir}"]
    latexmk = shutil.which("latexmk")
    if latexmk is not None:
        runs = [[latexmk, "-pdf", "-silent", *flags, tex]]
    else:
        runs = [[exe, *flags, tex]] * LATEX_MAX_RUNS
    count = 0
    for cmd in runs:
        before = _aux_state(outdir, name)
        proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, errors="replace", check=False)
        count += 1
        if proc.returncode != 0:
            errors = [line for line in proc.stdout.splitlines() if line.startswith("!")]
            where = errors[0] if errors else "see " + str(outdir / (name + ".log"))
            _err(f"{Path(cmd[0]).name} failed on generated/{name}.tex: {where}")
            return EXIT_FAIL
        if latexmk is None and _aux_state(outdir, name) == before:
            break
    else:
        if latexmk is None:
            print(f"warning: the .aux/.out files of {name} still changed after {count} pdflatex runs; "
                  "cross references or the outline may be stale", file=sys.stderr)
    how = "latexmk" if latexmk is not None else f"pdflatex, {count} run{'s' if count > 1 else ''}"
    print(f"wrote {outdir.relative_to(root) / (name + '.pdf')} ({how})")
    return EXIT_OK


def import_generated(gen_dir: Path, name: str):
    """Import ``gen_dir/NAME.py`` as a submodule of a package at ``gen_dir`` (so that a generated module
    may import siblings such as ``generated/_runtime`` relatively); the package gets a private name
    derived from the directory, so a fresh build never shadows the committed ``generated``."""
    pkg = "_perturb_generated_" + hashlib.sha256(str(gen_dir.resolve()).encode()).hexdigest()[:12]
    init = gen_dir / "__init__.py"
    if pkg not in sys.modules:
        if init.is_file():
            spec = importlib.util.spec_from_file_location(pkg, init, submodule_search_locations=[str(gen_dir)])
        else:
            spec = importlib.machinery.ModuleSpec(pkg, None, is_package=True)
            spec.submodule_search_locations = [str(gen_dir)]
        package = importlib.util.module_from_spec(spec)
        sys.modules[pkg] = package
        if spec.loader is not None:
            spec.loader.exec_module(package)
    sys.modules.pop(f"{pkg}.{name}", None)  # the file may have changed since an earlier import
    return importlib.import_module(f"{pkg}.{name}")


def generated_status(root: Path, name: str, order: int | None = None) -> str:
    """``"current"`` when generated/NAME.py carries the spec's hash (and ``order``, if given), else why not."""
    path = root / "generated" / f"{name}.py"
    if not path.is_file():
        return "missing"
    if _header_hash(path) != registry.sha256(name, root):
        return "stale (the spec changed)"
    have = _module_facts(path).get("ORDER")
    if order is not None and have != order:
        return f"of order {have}, not {order}"
    return "current"


def load_evaluator(root: Path, name: str, files: dict[str, bytes] | None = None):
    """Import generated/NAME.py; when it differs from a fresh build ``files``, import that build instead."""
    gen = root / "generated"
    fresh = files.get(f"{name}.py") if files else None
    if fresh is not None and (not (gen / f"{name}.py").is_file() or (gen / f"{name}.py").read_bytes() != fresh):
        tmp = tempfile.mkdtemp(prefix="perturb-")
        atexit.register(shutil.rmtree, tmp, ignore_errors=True)
        gen = Path(tmp) / "generated"
        gen.mkdir()
        for fname, data in files.items():
            (gen / fname).parent.mkdir(parents=True, exist_ok=True)
            (gen / fname).write_bytes(data)
    return import_generated(gen, name)


def evaluator_for_check(args: argparse.Namespace, root: Path, name: str, order: int | None):
    """The evaluator ``perturb check`` verifies: the committed generated/NAME.py when it is current
    for this spec and order (no derivation), else a fresh build (saying why)."""
    status = generated_status(root, name, order)
    if status == "current" and not getattr(args, "rederive", False):
        print(f"using generated/{name}.py (spec hash current; not re-derived)", file=sys.stderr)
        return import_generated(root / "generated", name)
    why = "--rederive" if status == "current" else f"generated/{name}.py is {status}"
    print(f"re-deriving {name}: {why}", file=sys.stderr)
    files, _ = _build(args, root, [name], order=order)
    return load_evaluator(root, name, files)


def _usage(msg: str, where: str, hint: str = "") -> SpecError:
    return SpecError(msg, hint=hint or None, where=where)


def check_eps_values(values: Sequence[float] | None, *, where: str = "--eps", sweep: bool = True) -> None:
    """Every ε finite and > 0; a sweep needs at least two distinct values (a slope through duplicates is
    meaningless).  Raises SpecError (exit 2) saying what is wrong."""
    if values is None:
        return
    for e in values:
        if not math.isfinite(e) or e <= 0:
            raise _usage(f"eps must be finite and > 0, got {e:g}", where,
                         "the small parameter, e.g. --eps " + ("0.04 0.02 0.01 0.005" if sweep else "0.01"))
    if sweep and len(set(values)) < 2:
        raise _usage(f"a slope needs at least two distinct eps values, got {' '.join(f'{e:g}' for e in values)}",
                     where, "e.g. --eps 0.04 0.02 0.01 0.005")


def warn_large_eps(module: Any, values: Sequence[float]) -> None:
    """Print, once per value, the evaluator's own warning that ε is not small (its eps check:
    ``_check_eps(eps)``, or ``_checks.eps_value(fname, eps)`` of the shipped runtime)."""
    import warnings

    probe = getattr(module, "_check_eps", None)
    checks = getattr(module, "_checks", None)
    if not callable(probe) and callable(getattr(checks, "eps_value", None)):
        def probe(e: float) -> Any:
            return checks.eps_value("eps", e)
    if not callable(probe):
        return
    for e in values:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                probe(e)
            except (TypeError, ValueError):
                continue
        for w in caught[:1]:
            text = str(w.message)
            print(f"warning: {text.removeprefix('eps(): ')}", file=sys.stderr)


def cmd_check(args: argparse.Namespace, root: Path) -> int:
    from . import verify

    check_eps_values(args.eps)
    if args.tmax is not None and not (math.isfinite(args.tmax) and args.tmax > 0):
        raise _usage(f"tmax must be finite and > 0, got {args.tmax:g}", "--tmax",
                     "the check covers t in [0, tmax/eps], e.g. --tmax 1")
    if args.order is not None and args.order < 1:
        raise _usage(f"order must be >= 1, got {args.order}", "--order")
    problem = registry.load(args.name, root)
    spec_sha = registry.sha256(args.name, root)  # the spec the evaluator below was made from
    module = evaluator_for_check(args, root, args.name, args.order)
    eps = list(args.eps) if args.eps else list(getattr(problem, "check_eps", ()))
    warn_large_eps(module, eps)
    opts = {} if args.tmax is None else {"tmax": args.tmax}
    outdir = Path(args.out) if args.out else root / "out" / args.name
    sweep = verify.check(problem, module, args.eps, order=args.order, outdir=outdir, progress=True,
                         name=args.name, **opts)
    print(f"figures in {outdir}")
    if args.record and registry.sha256(args.name, root) != spec_sha:
        _err(f"derivations/{args.name}.py changed while it was being checked: no record stored")
        return EXIT_FAIL
    if args.record:
        order = args.order if args.order is not None else int(getattr(module, "ORDER", round(sweep.expected)))
        rec = verify.record_from_sweep(sweep, name=args.name, sha256=spec_sha, order=order,
                                       tmax=_effective_tmax(problem, args.tmax, sweep))
        path = verify.save_record(rec, root)
        print(f"recorded {path.relative_to(root)} (order {order}, spec sha256 {rec.sha256[:12]}); "
              f"`perturb regen {args.name}` puts it into the appendix")
    if not sweep.ok:
        failures = getattr(sweep, "failures", [])
        failures = failures() if callable(failures) else failures
        why = "; ".join(failures) or f"slope {sweep.slope:.3f} outside [{sweep.band[0]:g}, {sweep.band[1]:g}]"
        _err(f"{args.name}: check failed: {why}")
        return EXIT_FAIL
    print(f"{args.name}: ok (slope {sweep.slope:.3f}, band {sweep.band[0]:g}-{sweep.band[1]:g})")
    return EXIT_OK


def _effective_tmax(problem: Any, given: float | None, sweep: Any) -> float | None:
    """tmax of the check: given, the spec's, or read off the traces (t ends at tmax/eps)."""
    if given is not None:
        return float(given)
    tmax = dict(getattr(problem, "sample_defaults", {}) or {}).get("tmax", getattr(problem, "tmax", None))
    if tmax is not None:
        return float(tmax)
    s = min(sweep.samples, key=lambda s: s.eps)
    t = s.traces.get("t") if isinstance(s.traces, dict) else None
    if t is not None and len(t):
        import numpy as np

        return float(np.max(t) * s.eps)
    return None


def map_point(root: str, name: str, eps: float, **params: float) -> dict[str, float]:
    """Value of one grid point of ``perturb sweep`` (module level, so dask can pickle it).

    Uses ``problem.map_point(eps=..., **params)`` when the spec provides one (e.g. the full solve, the
    error and a growth measure); otherwise ``problem.sample(generated module, eps, **params)`` and
    reports its error and the reference's own change.
    """
    problem = registry.load(name, Path(root))
    point = getattr(problem, "map_point", None)
    if point is not None:
        return dict(point(eps=eps, **params))
    module = load_evaluator(Path(root), name)
    s = problem.sample(module, eps, **params)
    return {"error": float(s.error), "ref_change": float(s.ref_change)}


def cmd_sweep(args: argparse.Namespace, root: Path) -> int:
    import functools

    import numpy as np

    from . import sweep as sweep_mod

    grid = sweep_mod.parse_grids(args.grid)
    check_eps_values([args.eps], sweep=False)
    if args.workers < 1:  # a LocalCluster without workers would wait for ever
        raise _usage(f"workers must be >= 1, got {args.workers}", "--workers", "e.g. --workers 2")
    problem = registry.load(args.name, root)     # a bad spec fails here, before any cluster starts
    status = generated_status(root, args.name)
    if status != "current":                      # the workers import it: a stale one would be mapped
        raise _usage(f"generated/{args.name}.py is {status}", "sweep",
                     f"run `perturb regen {args.name}` first (the map evaluates the generated module)")
    module = import_generated(root / "generated", args.name)
    valid = sorted(set(getattr(module, "PARAMETERS", {})) | {a for a, _ in getattr(problem, "map_axes", ())})
    unknown = [n for n in grid if n not in valid]
    if unknown:
        raise _usage(f"{args.name} has no parameter {', '.join(map(repr, unknown))}", "--grid",
                     f"grid one of: {', '.join(valid) or '(none)'}")
    warn_large_eps(module, [args.eps])
    outdir = Path(args.out) if args.out else root / "out" / args.name
    outdir.mkdir(parents=True, exist_ok=True)
    fn = functools.partial(map_point, str(root), args.name)
    pmap = sweep_mod.run_map(fn, grid, scheduler=args.scheduler, n_workers=args.workers, progress=True,
                             eps=args.eps)
    np.savez(outdir / f"{args.name}_map.npz", **{f"axis_{n}": a for n, a in zip(pmap.names, pmap.axes)},
             **pmap.values)
    overlay = getattr(problem, "map_overlay", None)
    rows = []
    for key, values in sorted(pmap.values.items()):
        finite = values[np.isfinite(values)]
        if len(pmap.axes) <= 2:
            sweep_mod.plot_map(pmap, outdir / f"{args.name}_map_{key}.png", key=key,
                               title=f"{args.name}: {key} (eps={args.eps:g})", overlay=overlay)
        rows.append([key, f"{finite.min():.3e}" if finite.size else "-",
                     f"{finite.max():.3e}" if finite.size else "-", int(values.size - finite.size)])
    compare = tuple(k for k in getattr(problem, "map_compare", ()) if k in pmap.values)
    if len(pmap.axes) == 1 and len(compare) > 1:
        sweep_mod.plot_map(pmap, outdir / f"{args.name}_map_{'_vs_'.join(compare)}.png", key=compare, log=True,
                           title=f"{args.name}: {', '.join(compare)} (eps={args.eps:g})", overlay=overlay)
    print(_table(rows, ["value", "min", "max", "failed points"]))
    print(f"{int(np.prod(pmap.shape))} points in {pmap.seconds:.1f} s; map and figures in {outdir}")
    return EXIT_OK if all(r[3] == 0 for r in rows) else EXIT_FAIL


# --- parser ------------------------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (exit 2), like every other refusal."""

    def error(self, message: str):  # type: ignore[override]
        cmd = self.prog.removeprefix("perturb").strip()
        where = f"{cmd}: " if cmd else ""
        self.exit(EXIT_SPEC, f"perturb: error: {where}{message} (see `{self.prog} --help`)\n")


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="perturb",
        description="Derive multiple-timescales approximations from derivations/NAME.py specs, generate "
                    "numpy evaluators (generated/NAME.py) and LaTeX appendices (generated/NAME.tex), and "
                    "verify them against numerical solves of the full problems.",
        epilog="exit codes: 0 ok; 1 stale generated/ (or a stray temporary file), failed check or missing "
               "tool; 2 bad spec or usage; 3 internal error (rerun with --traceback). A stale verification "
               "record is reported by regen --check but does not change its exit code.")
    p.add_argument("--version", action="version", version=f"perturb {__version__}")
    p.add_argument("--root", help="project root (default: the nearest ancestor of the working directory "
                                  "with derivations/; outside a project every command refuses)")
    p.add_argument("--traceback", action="store_true", help="show full tracebacks of internal errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    s = sub.add_parser("list", help="list the derivations and the state of their generated files",
                       description="List derivations/NAME.py specs with the order, functions and title of "
                                   "generated/NAME.py and whether its header hash matches the spec.")
    s.set_defaults(func=cmd_list)

    s = sub.add_parser("derive", help="derive NAME(s) and print what came out",
                       description="Derive each NAME and print its summary, functions, constants and the "
                                   "steps of its derivation log; writes nothing unless --out is given.")
    s.add_argument("names", nargs="+", metavar="NAME")
    s.add_argument("--order", type=int, help="expansion order (default: the spec's own)")
    s.add_argument("--show", action="store_true", help="print every step's equations")
    s.add_argument("--out", metavar="DIR", help="also write NAME.py, NAME.tex, NAME_body.tex into DIR")
    s.set_defaults(func=cmd_derive)

    s = sub.add_parser("regen", help="regenerate generated/ (all derivations, or the named ones)",
                       description="Derive every derivation (or the named ones), render all files in memory, "
                                   "and write them atomically into generated/ (nothing is written if any "
                                   "derivation fails; a full regen removes files of removed derivations). "
                                   "With --check, write nothing and exit 1 naming each stale, missing or "
                                   "extra file, or stray temporary file of an interrupted run (its writer is "
                                   "gone: --check removes it too, as does the next regen); verification records whose spec hash or order is stale "
                                   "are reported without changing the exit code. Every spec is loaded before "
                                   "any is derived; each result is printed as it completes.")
    s.add_argument("names", nargs="*", metavar="NAME")
    s.add_argument("--check", action="store_true", help="only check that generated/ is current")
    s.add_argument("--jobs", type=int, default=2, help="worker processes for deriving (default 2)")
    s.set_defaults(func=cmd_regen)

    s = sub.add_parser("latex", help="write the LaTeX appendix of NAME (and compile it with --pdf)",
                       description="Derive NAME and write generated/NAME.tex (standalone) and "
                                   "generated/NAME_body.tex (\\input-able); --pdf compiles the standalone "
                                   "file with pdflatex into out/NAME/.")
    s.add_argument("name", metavar="NAME")
    s.add_argument("--pdf", action="store_true", help="compile with pdflatex (needs a LaTeX installation)")
    s.set_defaults(func=cmd_latex, jobs=1)

    s = sub.add_parser("export", help="write NAME's evaluator as one self-contained file",
                       description="Write generated/NAME.py with the shared runtime (generated/_runtime/) "
                                   "inlined: one file that needs only numpy (default out/NAME/NAME.py).")
    s.add_argument("name", metavar="NAME")
    s.add_argument("-o", "--out", help="the file to write")
    s.set_defaults(func=cmd_export, jobs=1)

    s = sub.add_parser("check", help="verify NAME against a numerical solve of the full problem",
                       description="Run an eps sweep: solve the full problem numerically for each eps, "
                                   "measure the approximation's maximum error on t in [0, T/eps], fit the "
                                   "log-log slope, print a table and write figures (NAME_sweep.png, NAME_modal_energy.png for mode chains, "
                                   "NAME_traces.png). The committed generated/NAME.py is used when its "
                                   "spec hash is current, else the spec is re-derived (it says which). "
                                   "--record stores the table as generated/NAME_verification.json for the "
                                   "appendix. Exit 1 when the slope is outside the expected band or a "
                                   "reference did not converge; 2 for a bad argument (eps <= 0, NaN, fewer "
                                   "than two distinct eps, tmax <= 0).")
    s.add_argument("name", metavar="NAME")
    s.add_argument("--eps", type=float, nargs="+", help="eps values (default: the spec's check_eps)")
    s.add_argument("--tmax", type=float, help="final time T of t in [0, T/eps] (passed to the spec's sample)")
    s.add_argument("--order", type=int, help="approximation order to check (default: the derived one)")
    s.add_argument("--out", metavar="DIR", help="directory for figures (default: out/NAME)")
    s.add_argument("--record", action="store_true",
                   help="store the result as generated/NAME_verification.json (spec hash and order tagged; "
                        "the appendix shows it)")
    s.add_argument("--rederive", action="store_true",
                   help="derive the spec afresh even when generated/NAME.py is current")
    s.set_defaults(func=cmd_check, jobs=1)

    s = sub.add_parser("sweep", help="parameter map of NAME on dask.distributed",
                       description="At every point of a parameter grid, solve the full problem, measure the "
                                   "approximation error and a growth measure (the spec's map_point, or its "
                                   "sample), and draw the map (out/NAME/NAME_map_VALUE.png, values in "
                                   "NAME_map.npz). Runs on a dask LocalCluster by default, or on "
                                   "--scheduler ADDRESS. Exit 1 when a point failed.")
    s.add_argument("name", metavar="NAME")
    s.add_argument("--grid", action="append", required=True, metavar="P=LO:HI:N",
                   help="grid of parameter P (repeatable), e.g. alpha=-4:4:41")
    s.add_argument("--eps", type=float, required=True, help="the small parameter")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="existing dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster on this "
                        "machine; 'serial' runs in-process)")
    s.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    s.add_argument("--out", metavar="DIR", help="directory for the map (default: out/NAME)")
    s.set_defaults(func=cmd_sweep, jobs=1)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``perturb`` console script; returns the exit code."""
    args = parser().parse_args(argv)
    try:
        root = Path(args.root).resolve() if args.root else registry.find_root()
        return args.func(args, root)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_SPEC
    except PerturbError as exc:
        _err(str(exc))
        return EXIT_SPEC
    except KeyboardInterrupt:
        _err("interrupted")
        return 130
    except Exception as exc:  # noqa: BLE001 - an internal error: one line, --traceback for all
        if args.traceback:
            traceback.print_exc()
        _err(f"internal error: {type(exc).__name__}: {exc} (rerun with --traceback)")
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
