"""The full (un-truncated) ODE of an oscillator spec, and one verification sample against it.

The reference solves the spec's own equations, with the ordering and detuning substituted at the given
eps (nothing truncated), as a first-order system y = (x_1..x_n, x_1'..x_n') with
:func:`perturb.numerics.ode.solve_reference` (DOP853, rtol 1e-11 and 1e-12).  The initial conditions are
the approximation's own x(0), xdot(0).  ``Sample.error`` = max over t in [0, tmax/eps] and j of
|x_j,approx - x_j,ref|; ``Sample.ref_change`` is the absolute change of the reference (in the units of
x) on tightening the tolerance tenfold, so the two are directly comparable.
"""

from __future__ import annotations

import inspect
import time
import types
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sp

from ..errors import SpecError
from .ir import _pyname


def full_rhs(spec, values: dict) -> Callable:
    """fun(t, y) of the full problem for numeric ``values`` {symbol: float} (eps included)."""
    t = spec.time
    n = len(spec.unknowns)
    X = [sp.Symbol(f"_x{i}") for i in range(n)]
    V = [sp.Symbol(f"_v{i}") for i in range(n)]
    W = [sp.Symbol(f"_w{i}") for i in range(n)]
    subs_u = {}
    for i, u in enumerate(spec.unknowns):
        subs_u[u.diff(t, 2)] = W[i]
        subs_u[u.diff(t)] = V[i]
    dep = dict(spec.detuning)
    rows, rests = [], []
    for j, E in enumerate(spec.equations):
        Es = E.subs(subs_u).xreplace(dict(zip(spec.unknowns, X))).xreplace(spec.ordering)
        for _ in range(3):
            Es = Es.xreplace(dep)
        row = [sp.diff(Es, w) for w in W]          # the equations are linear in x'' (checked by normalize)
        rows.append(row)
        rests.append(sp.expand(-(Es - sum((c * w for c, w in zip(row, W)), sp.Integer(0)))))
    num = {k: sp.Float(float(v), 17) for k, v in values.items()}
    rows = [[c.xreplace(num) for c in row] for row in rows]
    rests = [r.xreplace(num) for r in rests]
    left = set().union(*(e.free_symbols for e in rests + [c for row in rows for c in row])) - {t, *X, *V}
    if left:
        raise SpecError(f"no numeric value for {sorted(map(str, left))}", hint="pass them as keyword arguments",
                        where="sample")
    if all(rows[j][k] == 0 for j in range(n) for k in range(n) if j != k):   # x_j'' in equation j only
        accels = [sp.expand(rests[j] / rows[j][j]) for j in range(n)]
        f = sp.lambdify([t, X, V], accels, modules="numpy")

        def fun(tt, y):
            return np.concatenate([y[n:], np.asarray(f(tt, y[:n], y[n:]), dtype=float).ravel()])

        return fun
    # coupling through second derivatives (e.g. eps x_i x_k x_k''): solve the mass matrix at each step
    fm = sp.lambdify([t, X, V], rows, modules="numpy")
    fb = sp.lambdify([t, X, V], rests, modules="numpy")

    def fun_coupled(tt, y):
        M = np.asarray(fm(tt, y[:n], y[n:]), dtype=float).reshape(n, n)
        b = np.asarray(fb(tt, y[:n], y[n:]), dtype=float).ravel()
        return np.concatenate([y[n:], np.linalg.solve(M, b)])

    return fun_coupled


def _call(fn: Callable, *args: Any, **kw: Any) -> Any:
    names = set(inspect.signature(fn).parameters)
    return fn(*args, **{k: v for k, v in kw.items() if k in names})


def sample(spec, module: Any, eps: float, *, order: int | None = None, tmax: float | None = None,
           points_per_unit: float = 12.0, **opts: Any):
    """Compare ``module.x`` with the full ODE at ``eps`` on t in [0, tmax/eps] (module docstring)."""
    from ..numerics.ode import solve_reference
    from ..verify import Sample

    start = time.perf_counter()
    tmax = spec.tmax if tmax is None else tmax
    kw = {}
    for s, (meaning, default) in spec.parameters.items():
        kw[_pyname(s)] = default
    n = len(spec.unknowns)
    for j in range(n):
        an, bn = ("a0", "beta0") if n == 1 else (f"a{j + 1}_0", f"beta{j + 1}_0")
        kw[an], kw[bn] = spec.initial.get(an, 1.0), spec.initial.get(bn, 0.0)
    kw.update(opts)
    T = tmax / eps
    t = np.linspace(0.0, T, int(points_per_unit * T) + 1)
    xa = np.atleast_1d(np.asarray(_call(module.x, t, eps=eps, **kw), dtype=float))
    xa = xa.reshape(n, -1) if n > 1 else xa.reshape(1, -1)
    x0 = np.asarray(_call(module.x, 0.0, eps=eps, **kw), dtype=float).ravel()
    v0 = np.asarray(_call(module.xdot, 0.0, eps=eps, **kw), dtype=float).ravel()
    values = {s: kw[_pyname(s)] for s in spec.parameters}
    values[spec.eps] = eps
    ref = solve_reference(full_rhs(spec, values), np.concatenate([x0, v0]), t)
    xr = ref.y[:n]
    err = float(np.max(np.abs(xa - xr)))
    change = float(ref.change * np.max(np.abs(ref.y)))
    return Sample(eps=float(eps), error=err, ref_change=change,
                  resolution=f"DOP853 rtol={ref.rtol:g} (change {ref.change:.1e})",
                  seconds=time.perf_counter() - start,
                  traces={"t": t, "approx": xa.T, "reference": xr.T,
                          "labels": [u.func.__name__ for u in spec.unknowns]})


def _render(ir) -> bytes:
    """``generated/NAME.py`` exactly as ``perturb regen`` writes it (same header hash)."""
    import hashlib
    from pathlib import Path

    from ..codegen.writer import render

    spec_file = Path(__file__).resolve().parents[2] / "derivations" / f"{ir.name}.py"
    sha = hashlib.sha256(spec_file.read_bytes()).hexdigest() if spec_file.is_file() else "0" * 64
    return render(ir, source=f"derivations/{ir.name}.py", sha256=sha)[f"{ir.name}.py"]


def load(problem: Any, order: int | None = None, ir: Any = None) -> types.ModuleType:
    """Generate the evaluator of ``problem`` with :mod:`perturb.codegen` in memory and import it.

    The source is exactly what ``perturb regen`` would write, so tests of other orders (or of a
    ``generated/`` not yet regenerated) exercise the same generated code.
    """
    # the module imports ._runtime: load it into a package that has the runtime
    from ..codegen.runtime import load_source

    ir = problem.derive(order) if ir is None else ir
    src = _render(ir)
    return load_source(src, f"{ir.name}_order{ir.order}", f"<generated {ir.name} order {ir.order}>")


def evaluator(problem: Any, order: int | None = None) -> types.ModuleType:
    """``generated.NAME`` when the committed file is current for this engine and order, else the same
    source generated in memory (so a stale ``generated/`` can never be what a test checks)."""
    import importlib
    from pathlib import Path

    order = problem._order(order)
    ir = problem.derive(order)
    path = Path(__file__).resolve().parents[2] / "generated" / f"{problem.name}.py"
    if path.is_file() and path.read_bytes() == _render(ir):
        return importlib.import_module(f"generated.{problem.name}")
    return load(problem, order, ir=ir)
