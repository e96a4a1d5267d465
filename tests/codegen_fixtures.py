"""Small hand-built ModuleIRs for the code-generation tests (no engine involved)."""

from __future__ import annotations

import sympy as sp

from perturb.ir import CompositeBlock, ExprBlock, ModuleIR, OdeBlock, Param
from perturb.log import Derivation

eps = sp.Symbol("epsilon", positive=True)
t = sp.Symbol("t", real=True)
tau = sp.Symbol("tau", real=True)
a, beta, r0, omega = sp.symbols("a beta r_0 omega", real=True)
r = sp.Symbol("r", real=True)
A = sp.Symbol("A")  # complex amplitude


def harmonic_ir(name: str = "harmonic") -> ModuleIR:
    """x = a cos((1 + 3 eps a^2/8) t + beta), plus a complex-amplitude form A e^{it} + conj."""
    log = Derivation("Harmonic oscillator")
    x = sp.Function("x")
    log.add("Problem", r"A linear oscillator with a weak cubic term, $\ddot x + x = -\epsilon x^3$.",
            sp.Eq(x(t).diff(t, 2) + x(t), -eps * x(t) ** 3))
    w = 1 + sp.Rational(3, 8) * eps * a**2
    sol = a * sp.cos(w * t + beta)
    log.add("Approximation", "The first-order approximation.", sp.Eq(x(t), sol), labels=("x0",))
    Ac = a / 2 * sp.exp(sp.I * beta)
    zc = Ac * sp.exp(sp.I * w * t)
    complex_form = zc + sp.conjugate(zc)
    blocks = (
        ExprBlock("x", "Displacement x(t).", args=(("t", t),), outputs=(sol,), output_names=("x",)),
        ExprBlock("x_complex", "Displacement from the complex amplitude.", args=(("t", t),),
                   outputs=(complex_form,), output_names=("x",)),
        ExprBlock("frequency", "Frequency and its derivative with respect to a.", args=(("a", a),),
                   outputs=(w, sp.diff(w, a)), output_names=("omega", "domega_da")),
    )
    params = (Param("a", a, "amplitude of the first harmonic"),
              Param("beta", beta, "initial phase", default=0.0))
    return ModuleIR(name=name, title="Harmonic test oscillator", kind="oscillator", eps=eps,
                    params=params, blocks=blocks, derivation=log, validity_time=1 / eps, order=1,
                    summary="A test module: x = a cos(omega t + beta).",
                    constants=(("FREQUENCY_CORRECTION", sp.Rational(3, 8) * a**2), ("SHIFT", sp.Rational(3, 8))))


def logistic_ir(name: str = "logistic") -> ModuleIR:
    """Slow flow dr/dtau = r (1 - r), r(0) = r0, and x = r cos(omega t) with tau = eps t."""
    log = Derivation("Logistic slow flow")
    log.add("Slow flow", "The amplitude obeys a logistic equation.", sp.Eq(sp.Symbol("dr/dtau"), r * (1 - r)))
    blocks = (
        OdeBlock("amplitudes", "Slow amplitude r(tau).", states=(r,), rhs=(r * (1 - r),),
                   tau=tau, initial=(r0,)),
        CompositeBlock("x", "Displacement x(t) = r(eps t) cos(omega t).", args=(("t", t),),
                   outputs=(r * sp.cos(omega * t),), output_names=("x",), states=(r,),
                   source="amplitudes", tau_expr=eps * t),
    )
    params = (Param("r0", r0, "initial amplitude"), Param("omega", omega, "frequency", default=1.0))
    return ModuleIR(name=name, title="Logistic test flow", kind="oscillator", eps=eps, params=params,
                    blocks=blocks, derivation=log, validity_time=2 / eps, order=1,
                    summary="A test module with an ode block.")


# --- independent referee: the IR's expressions evaluated by mpmath ---------------------------------

import functools
import io
import pickle
import sys
from pathlib import Path

import mpmath
import numpy as np


def import_path(path: Path, name: str | None = None):
    """Import a generated module from a file path (its ``from ._runtime`` imports resolved to
    ``perturb.runtime``, which ``regen --check`` keeps byte-identical to ``generated/_runtime``)."""
    from perturb.codegen.runtime import load_source

    return load_source(path.read_text(), name or f"_gen_{path.stem}", str(path))


def generate(ir: ModuleIR, directory: Path):
    """Render ``ir`` into ``directory`` (made a package with the shipped runtime, ``directory/_runtime``)
    and import the module."""
    from perturb.codegen import render
    from perturb.codegen.runtime import runtime_files

    (directory / "__init__.py").write_text("")
    for fname, data in {**runtime_files(), **render(ir, source=f"derivations/{ir.name}.py", sha256="0" * 64)}.items():
        (directory / fname).parent.mkdir(parents=True, exist_ok=True)
        (directory / fname).write_bytes(data)
    return import_path(directory / f"{ir.name}.py", f"_gen_{ir.name}_{id(directory)}")


def mp_eval(expr: sp.Basic, values: dict, dps: int = 40) -> np.ndarray:
    """Evaluate ``expr`` with mpmath at ``dps`` digits for every point of ``values`` (symbol → 1-D array).

    Independent of perturb's printers: SymPy's own ``lambdify`` with the mpmath module.  Complex results
    are returned as complex; the caller compares real outputs with their real part.
    """
    syms = sorted(values, key=sp.default_sort_key)
    f = sp.lambdify(syms, expr, modules="mpmath")
    n = len(next(iter(values.values())))
    out = []
    with mpmath.workdps(dps):
        for i in range(n):
            v = f(*[mpmath.mpf(float(values[s][i])) for s in syms])
            out.append(complex(v))
    arr = np.array(out)
    return arr


def assert_close(got: np.ndarray, ref: np.ndarray, rtol: float = 1e-12, what: str = "") -> None:
    """max |got - ref| <= rtol * max |ref| (relative to the output's magnitude over the sample)."""
    got = np.asarray(got)
    if not np.iscomplexobj(got):
        assert np.max(np.abs(ref.imag)) <= 1e-20 + 1e-13 * np.max(np.abs(ref)), f"{what}: referee is complex"
        ref = ref.real
    scale = max(float(np.max(np.abs(ref))), 1e-300)
    err = float(np.max(np.abs(got - ref)))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:g} * {scale:.3e}"


# --- a throw-away project (derivations/ built from the fixture IRs) --------------------------------

TESTS_DIR = Path(__file__).resolve().parent

SPEC_TEMPLATE = '''"""Test spec built from a fixture IR."""
import sys
sys.path.insert(0, {tests!r})
from codegen_fixtures import {factory}


class _Problem:
    check_eps = (0.04, 0.02, 0.01, 0.005)

    def derive(self, order=None):
        return {factory}({name!r})

    def expected_slope(self, order):
        return 1.0

    def sample(self, module, eps, *, order=None, tmax=None, **opts):
        import numpy as np
        from perturb.verify import Sample
        t = np.linspace(0, 1 / eps, 50)
        approx = module.x(t, eps=eps, **{params})
        err = 0.5 if tmax == 99 else 2 * eps     # tmax=99: a deliberately failing sweep
        return Sample(eps=eps, error=err, ref_change=1e-6 * err, resolution="synthetic", seconds=0.0,
                      traces={{"t": t, "approx": approx, "reference": approx + err}})


if {name!r} == "logistic":      # a spec-provided map point (the other fixture falls back to sample)
    _Problem.map_point = lambda self, eps, **p: {{"growth": 2.0 * p["r0"], "error": eps * p.get("omega", 1.0)}}

problem = _Problem()
'''

SPECS = {
    "harmonic": ("harmonic_ir", "{'a': 0.5}"),
    "logistic": ("logistic_ir", "{'r0': 0.5}"),
}


def make_project(root: Path, names=("harmonic", "logistic")) -> Path:
    """A project directory with ``derivations/NAME.py`` specs returning the fixture IRs."""
    (root / "derivations").mkdir(parents=True, exist_ok=True)
    for name in names:
        factory, params = SPECS[name]
        (root / "derivations" / f"{name}.py").write_text(
            SPEC_TEMPLATE.format(tests=str(TESTS_DIR), factory=factory, name=name, params=params))
    return root


def snapshot(directory: Path) -> dict[str, bytes]:
    """All files below ``directory`` (relative name → bytes)."""
    if not directory.is_dir():
        return {}
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


# --- the real derivations, derived once per test session in a subprocess with a fixed hash seed -----

#: The pickling of the build: SymPy rebuilds an unpickled ``Eq`` with evaluation, so an equation logged
#: unevaluated (``Eq(N, Matrix(...))`` in a chain's steps) comes back ``False``; :class:`BuildPickler`
#: writes every ``Eq`` as ``Eq(lhs, rhs, evaluate=False)`` and, given a spec, writes the spec itself as a
#: reference (a persistent id) that :func:`build_loads` binds to the loader's own spec object, so that a
#: memoised compile() run (which holds its spec, and ``resume=`` wants that very object) can be shared.
class BuildPickler(pickle.Pickler):
    """See above: every ``Eq`` unevaluated, and ``problem`` (if given) as a persistent reference."""

    def __init__(self, file, problem=None):
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.problem = problem

    def persistent_id(self, obj):
        return "problem" if self.problem is not None and obj is self.problem else None

    def reducer_override(self, obj):
        if type(obj) is sp.Equality:
            return functools.partial(sp.Eq, evaluate=False), (obj.lhs, obj.rhs)
        return NotImplemented


def build_dumps(value, problem=None) -> bytes:
    out = io.BytesIO()
    BuildPickler(out, problem).dump(value)
    return out.getvalue()


def build_loads(data: bytes, problem=None):
    """Unpickle what :func:`build_dumps` wrote, its spec reference bound to ``problem``."""
    loader = pickle.Unpickler(io.BytesIO(data))
    loader.persistent_load = lambda pid: problem
    return loader.load()


_BUILD_SCRIPT = r'''
import multiprocessing, sys
sys.path.insert(0, sys.argv[3])    # tests/: the pickling of codegen_fixtures
from codegen_fixtures import build_dumps, build_loads
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from perturb import registry
from perturb.codegen.build import expected_seconds
from perturb.codegen.writer import render

root, out = Path(sys.argv[1]), Path(sys.argv[2])

def one(name):   # exactly what `perturb regen` does for one derivation, keeping the IR
    ir = registry.derive(name, root)
    files = render(ir, source=registry.relative_source(name), sha256=registry.sha256(name, root), root=root)
    problem = registry.load(name, root)     # with what it memoised while deriving (analysis, IR)
    memo = getattr(problem, "_memo", None) or getattr(problem, "_runs", None) or {}
    entries = {}        # the entries a pickle round trip gives back equal (a SymPy object can re-evaluate
    for key, value in list(memo.items()):   # on unpickling: an unevaluated `l0 <= 0` of a positive l0)
        try:
            data = build_dumps(value, problem)
            if build_loads(data, problem) == value:
                entries[key] = data
        except Exception:                   # noqa: BLE001 - an entry that does not pickle is not shared
            pass
    try:
        spec = build_dumps((problem, entries))
    except Exception:                       # noqa: BLE001 - a spec that does not pickle is not shared
        spec = None
    return name, ir, files, spec

names = registry.names(root)
with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("fork")) as pool:
    cost = expected_seconds(root, names)      # longest first: the build ends soonest (tests wait for it)
    results = {r[0]: r[1:] for r in pool.map(one, sorted(names, key=lambda n: (-cost[n], n)))}
out.write_bytes(build_dumps({n: results[n] for n in names}))
'''


def real_build(root: str, seed: str = "1") -> dict:
    """``{name: (ModuleIR, {filename: bytes})}`` for every derivation of ``root``, derived and rendered
    in a subprocess under ``PYTHONHASHSEED=seed`` (two workers); cached for the test session."""
    return {name: (ir, files) for name, (ir, files, _spec) in _build(root, seed).items()}


def real_specs(root: str, seed: str = "1") -> dict:
    """``{name: (problem, entries)}``: the specs of :func:`real_build` as its workers left them (a spec
    that does not pickle is missing), and ``{memo key: pickled value}`` for what they memoised while
    deriving, where a round trip gives the value back equal; each value refers to its spec by reference
    (:func:`build_loads` ``(data, spec)`` binds it to ``spec``).  ``tests/conftest.py`` loads them into
    the session's own spec objects, so in-process tests do not derive again what the build derived."""
    return {name: build_loads(spec) for name, (_ir, _files, spec) in _build(root, seed).items()
            if spec is not None}


@functools.cache
def _build(root: str, seed: str) -> dict:
    proc = background([sys.executable, "-c", _BUILD_SCRIPT, root, "build.pickle", str(TESTS_DIR)], seed)
    assert proc.returncode == 0, proc.stderr
    return build_loads((Path(proc.cwd) / "build.pickle").read_bytes())


# --- subprocesses started early, in the background ----------------------------------------------------

_STARTED: dict[tuple, tuple] = {}


def start_background(args: list[str], seed: str, cwd: str | None = None) -> None:
    """Start ``args`` (under ``PYTHONHASHSEED=seed``, in ``cwd`` or a temporary directory) now, without
    waiting: :func:`background` collects it.  ``tests/conftest.py`` starts the session's full builds this
    way when it collects their tests, so that they run on the core the (single-process) tests leave idle."""
    import os
    import subprocess
    import tempfile

    key = (tuple(args), seed, cwd)
    if key in _STARTED:
        return
    if os.environ.get(SHARED_ENV):          # pytest-xdist: one run for all workers
        _start_shared(key, os.environ[SHARED_ENV])
        return
    tmp = tempfile.TemporaryDirectory()
    where = cwd or tmp.name
    out, err = open(Path(tmp.name) / "stdout", "w+"), open(Path(tmp.name) / "stderr", "w+")   # noqa: SIM115
    proc = subprocess.Popen(args, cwd=where, env={**os.environ, "PYTHONHASHSEED": seed}, stdout=out,
                            stderr=err, text=True)
    _STARTED[key] = (proc, tmp, out, err, where)


def background(args: list[str], seed: str, cwd: str | None = None, timeout: float = 900):
    """The finished run of ``args`` (started by :func:`start_background`, or now): a CompletedProcess
    with ``stdout``, ``stderr`` and ``cwd`` (the temporary directory stays until the session ends)."""
    import subprocess

    key = (tuple(args), seed, cwd)
    start_background(args, seed, cwd)
    if _STARTED[key][0] == "shared":
        return _shared_result(key, timeout)
    proc, _tmp, out, err, where = _STARTED[key]
    proc.wait(timeout=timeout)
    out.seek(0)
    err.seek(0)
    done = subprocess.CompletedProcess(args, proc.returncode, out.read(), err.read())
    done.cwd = where
    return done


def stop_background() -> None:
    """End what was started and never collected (a deselected test), and remove the temporary files.
    A run shared between pytest-xdist workers is waited for, not ended (another worker may need it)."""
    for entry in _STARTED.values():
        if entry[0] == "shared":
            if entry[1] is not None:
                entry[1].wait(timeout=900)
            continue
        proc, tmp, out, err, _where = entry
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        out.close()
        err.close()
        tmp.cleanup()
    _STARTED.clear()


# --- the same runs shared by the workers of one pytest-xdist session (python -m pytest -n auto) ------

#: the environment variable that names the directory the workers of one xdist run share (set by
#: tests/conftest.py in the controller; unset without xdist)
SHARED_ENV = "PERTURB_TESTS_SHARED"

#: runs ``args`` in ``where`` with stdout/stderr into ``d``, then writes ``d/rc`` (atomically)
_SHARED_RUNNER = r'''
import os, subprocess, sys
d, where, *args = sys.argv[1:]
with open(os.path.join(d, "stdout"), "w") as out, open(os.path.join(d, "stderr"), "w") as err:
    rc = subprocess.run(args, cwd=where, stdout=out, stderr=err).returncode
with open(os.path.join(d, "rc.tmp"), "w") as f:
    f.write(str(rc))
os.replace(os.path.join(d, "rc.tmp"), os.path.join(d, "rc"))
'''


def _start_shared(key: tuple, shared: str) -> None:
    """The first worker to create the run's directory starts it; the others find it there."""
    import hashlib
    import os
    import subprocess

    args, seed, cwd = key
    d = Path(shared) / hashlib.sha256(repr(key).encode()).hexdigest()[:16]
    try:
        d.mkdir()
    except FileExistsError:
        _STARTED[key] = ("shared", None, d, cwd or str(d))
        return
    proc = subprocess.Popen([sys.executable, "-c", _SHARED_RUNNER, str(d), cwd or str(d), *args],
                            env={**os.environ, "PYTHONHASHSEED": seed})
    _STARTED[key] = ("shared", proc, d, cwd or str(d))


def _shared_result(key: tuple, timeout: float):
    import subprocess
    import time

    _tag, _proc, d, where = _STARTED[key]
    end = time.monotonic() + timeout
    while not (d / "rc").exists():
        if time.monotonic() > end:
            raise TimeoutError(f"{key[0][:3]}...: no result in {d} after {timeout} s")
        time.sleep(0.2)
    done = subprocess.CompletedProcess(list(key[0]), int((d / "rc").read_text()), (d / "stdout").read_text(),
                                       (d / "stderr").read_text())
    done.cwd = where
    return done


def start_build(root: str, seed: str = "1") -> None:
    """Start :func:`real_build`'s subprocess now (see :func:`start_background`)."""
    start_background([sys.executable, "-c", _BUILD_SCRIPT, root, "build.pickle", str(TESTS_DIR)], seed)


# --- cached full-PDE references of the strings' eps-sweeps (tests/data) ----------------------------

#: The sweeps of tests/test_string_verify.py and tests/test_second_order.py: the full moving-string PDE
#: (numerics.string.paper_case_i: l = l0 + eps v t, P = 1 + eps mu zeta; paper_case_ii: l = 1 + eps beta
#: sin(Omega t), Omega = pi + eps delta, P = [1 + eps mu (zeta - 1)](1 + eps gamma sin(Omega t))) solved by
#: solve_string on the grid of ``problem.sample`` (241 x 17 points x = xi l(t), t in [0, 1/eps]) at ``tol``
#: (1e-7 where order 2 is measured).  ``python benchmarks/string_fixtures.py sweeps`` rewrites
#: tests/data/string_sweep_references.npz (a few minutes); the tests check the stored description against
#: this one, and test_string_verify.py recomputes two solves live and compares problem.sample with them.
STRING_SWEEPS = {
    "extend-mode1": {"case": "i", "params": {"v": 1.0, "mu": 1.0, "l0": 0.5}, "a": [1.0], "b": [0.0],
                     "eps": [0.04, 0.02, 0.01, 0.005], "tol": 1e-7},
    "retract-multimode": {"case": "i", "params": {"v": -0.5, "mu": 2.0, "l0": 1.0}, "a": [1.0, 0.0, 0.4],
                          "b": [0.0, 1.0], "eps": [0.04, 0.02, 0.01, 0.005], "tol": 1e-7},
    "retract-slow-multimode": {"case": "i", "params": {"v": -0.25, "mu": 1.0, "l0": 0.5}, "a": [1.0, 0.0, 0.4],
                               "b": [0.0, 1.0], "eps": [0.04, 0.02, 0.01], "tol": 1e-7},
    **{f"harmonic-{data}-{where}": {"case": "ii", "params": {"beta": 1.0, "mu": 1.0, "delta": delta, "gamma": gamma},
                                    "a": a, "b": b, "eps": [0.04, 0.02, 0.01, 0.005], "tol": 1e-5}
       for where, delta in (("alpha-inside", 0.0), ("alpha-outside", 3.0))
       for data, a, b, gamma in (("mode1", [1.0], [0.0], 0.0), ("multimode-gamma", [1.0, 0.5], [0.0, 0.0, 2.0], 1.5))},
}
SWEEP_GRID = {"nt": 241, "nxi": 17}                      # the grid of problem.sample
SWEEP_REFERENCE = TESTS_DIR / "data" / "string_sweep_references.npz"


def solve_sweep_reference(case: str, eps: float):
    """The full-PDE solve of one sweep point, live: ``(t, xi, length(t), StringSolution)``."""
    from perturb.numerics.string import paper_case_i, paper_case_ii, solve_string

    c = STRING_SWEEPS[case]
    t = np.linspace(0.0, 1.0 / eps, SWEEP_GRID["nt"])
    xi = np.linspace(0.0, 1.0, SWEEP_GRID["nxi"])
    length, rate, tension = {"i": paper_case_i, "ii": paper_case_ii}[c["case"]](eps, **c["params"])
    return t, xi, length(t), solve_string(length, rate, tension, c["a"], c["b"], t, xi, tol=c["tol"])


def _sweep_key(case: str, eps: float) -> str:
    return f"{case}@{eps!r}"


def _sweep_description() -> str:
    import json
    return json.dumps({"cases": STRING_SWEEPS, "grid": SWEEP_GRID}, sort_keys=True)


@functools.cache
def _sweep_data() -> dict:
    data = dict(np.load(SWEEP_REFERENCE))
    assert str(data["cases"]) == _sweep_description(), \
        "tests/data/string_sweep_references.npz is stale: run python benchmarks/string_fixtures.py sweeps"
    return data


def sweep_reference(case: str, eps: float) -> dict:
    """The stored solve of one sweep point: ``t``, ``xi``, ``length`` (l(t)), ``u`` (nt x nxi), ``change``,
    ``n``; the stored description of every case must be the current one."""
    data, key = _sweep_data(), _sweep_key(case, eps)
    return {"t": np.linspace(0.0, 1.0 / eps, SWEEP_GRID["nt"]), "xi": np.linspace(0.0, 1.0, SWEEP_GRID["nxi"]),
            "length": data[key + ":length"], "u": data[key + ":u"], "change": float(data[key + ":change"]),
            "n": int(data[key + ":n"])}


def write_sweep_references() -> Path:
    """Solve every sweep point (STRING_SWEEPS) and store the solutions (benchmarks/string_fixtures.py)."""
    out = {"cases": np.array(_sweep_description())}
    for case, c in STRING_SWEEPS.items():
        for eps in c["eps"]:
            _t, _xi, length, ref = solve_sweep_reference(case, eps)
            key = _sweep_key(case, eps)
            out.update({key + ":u": ref.u, key + ":length": length, key + ":change": np.array(ref.change),
                        key + ":n": np.array(ref.n)})
            print(f"{key}: n={ref.n}, change {ref.change:.1e}", flush=True)
    SWEEP_REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(SWEEP_REFERENCE, **out)
    return SWEEP_REFERENCE


def cached_sample(case: str, module, eps: float, order: int | None = None):
    """What ``problem.sample(module, eps, params=..., a=..., b=..., order=order)`` measures (the maximum
    error of ``module.u`` on the sample grid, and the reference's own change), against the stored solve."""
    from perturb.verify import Sample

    c = STRING_SWEEPS[case]
    ref = sweep_reference(case, eps)
    x = ref["xi"][None, :] * ref["length"][:, None]
    kw = {} if order is None else {"order": order}
    approx = module.u(x, ref["t"][:, None], eps=eps, a=c["a"], b=c["b"], **c["params"], **kw)
    return Sample(eps=eps, error=float(np.max(np.abs(approx - ref["u"]))), ref_change=ref["change"],
                  resolution=f"n={ref['n']} (stored)", seconds=0.0)
