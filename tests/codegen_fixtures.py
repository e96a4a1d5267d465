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

_BUILD_SCRIPT = r'''
import multiprocessing, pickle, sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from perturb import registry
from perturb.codegen.writer import render

root, out = Path(sys.argv[1]), Path(sys.argv[2])

def one(name):   # exactly what `perturb regen` does for one derivation, keeping the IR
    ir = registry.derive(name, root)
    return name, ir, render(ir, source=registry.relative_source(name), sha256=registry.sha256(name, root),
                            root=root)

names = registry.names(root)
with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("fork")) as pool:
    results = list(pool.map(one, names))
out.write_bytes(pickle.dumps({n: (ir, files) for n, ir, files in results}))
'''


@functools.cache
def real_build(root: str, seed: str = "1") -> dict:
    """``{name: (ModuleIR, {filename: bytes})}`` for every derivation of ``root``, derived and rendered
    in a subprocess under ``PYTHONHASHSEED=seed`` (two workers); cached for the test session."""
    import os
    import pickle
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "build.pickle"
        env = {**os.environ, "PYTHONHASHSEED": seed}
        proc = subprocess.run([sys.executable, "-c", _BUILD_SCRIPT, root, str(out)], env=env, cwd=tmp,
                              capture_output=True, text=True, timeout=900, check=False)
        assert proc.returncode == 0, proc.stderr
        return pickle.loads(out.read_bytes())
