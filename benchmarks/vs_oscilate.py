"""perturb vs OSCILATE (PyPI ``oscilate``) on the problems both derive, each run in a fresh process.

Problems (w0 the natural frequency, eps the small parameter; every parameter O(1) after its scaling):

* ``duffing1``, ``duffing2``: x'' + w0^2 x + eps g x^3 = 0, backbone at order 1 and 2;
* ``forced``: x'' + w0^2 x + eps(c x' + g x^3) = eps F cos(w t), w = w0 + eps sigma: branches sigma(a),
  with the stability analysis;
* ``forced3``: the same undamped (c = 0) at order 3, with the stability analysis (agreement: the backbone
  at order 3; with damping OSCILATE finds no phase at order 3 and cannot run its stability analysis);
* ``odd3``: odd nonlinearities to order 3, x'' + w0^2 x + eps g x^3 + eps^2 g5 x^5 + eps^3 g7 x^7 + eps c x'
  = eps F cos(w t), with the stability analysis where OSCILATE can run it (agreement: the backbone; with
  damping at order 3 OSCILATE finds no phase, so it does not compute the forced response or its stability);
* ``vdp_param``: van der Pol with parametric forcing, x'' + w0^2 x - eps m (1 - x^2) x' + eps F x cos(w t),
  w = 2 w0 + eps sigma (agreement: branches sigma(a));
* ``rayleigh_param``: Rayleigh with parametric forcing, x'' + w0^2 x - eps m (x' - x'^3) + eps F x cos(w t);
* ``sub``, ``super``: hard forcing x'' + w0^2 x + eps(c x' + g x^3) = F cos(w t) at w = 3 w0 + eps sigma
  (subharmonic) and w = w0/3 + eps sigma (superharmonic): branches sigma(a);
* ``ir11``, ``ir12``, ``ir13``: two oscillators in 1:1 (cubic coupling), 1:2 (quadratic coupling) and 1:3
  (cubic coupling) internal resonance (agreement: max over the phase of |a_j'| at given amplitudes).

Each worker process imports its package (for perturb: the modules a derivation loads, and the SymPy
module that SymPy itself loads at its first sum, which OSCILATE's import has loaded), then times the
derivation alone (perf_counter: "in-process").  "process" is the whole worker up to the end of the
derivation: interpreter start, imports and derivation (wall time from the parent's spawn; CPU time
``process_time`` of the worker, which counts from its start); the agreement checks that follow (value
extraction, lambdify) are the benchmark's, not the tools', and are excluded for both alike ("worker":
the whole worker process including them, kept in the JSON).  Each is measured as wall time and as CPU
time (``cpu`` rows; less sensitive to a loaded machine).  "stages" is perturb without the derivation
log and the evaluators' IR (the scope of OSCILATE's MMS + Steady_state); its process ratio is the
"(stages)" column after the process speed-up.  "ceiling": OSCILATE's process over a worker that only
starts, imports SymPy and the SymPy modules of PRELOAD (``floor_worker``), i.e. the process speed-up
perturb would reach if its own import and derivation took no time.  The parent runs the three workers in turn, ``--repeat``
rounds of them (interleaved, so that a drift of the shared machine's speed meets every tool alike),
takes the best run of each and prints the ratios OSCILATE/perturb (speed-ups) and whether the results
agree at a test point (rtol 1e-10).

Usage:  python benchmarks/vs_oscilate.py [--repeat 3] [--problems duffing1 forced ...] [--json FILE]
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import time

PROBLEMS = ("duffing1", "duffing2", "forced", "forced3", "odd3", "vdp_param", "rayleigh_param", "sub", "super",
            "ir11", "ir12", "ir13")
POINT = {"w0": 1.3, "g": 0.7, "g5": 0.3, "g7": 0.2, "c": 0.2, "F": 0.5, "a": 0.8, "eps": 0.1, "al0": 0.9,
         "al1": 1.1, "a1": 0.6, "m": 0.3}
PRELOAD = ("sympy.tensor.tensor", "sympy.assumptions.wrapper", "sympy.sets.setexpr", "perturb.compiler",
           "perturb.methods.multiple_scales", "perturb.oscillators.ir", "perturb.oscillators.logsteps",
           "perturb.oscillators.transverse", "perturb.oscillators.branch_stability")
"""Imported by the perturb worker before its timer starts: the modules a derivation loads, and those SymPy
loads at its first use (OSCILATE's import has loaded them), so that neither in-process time counts a
module import.  (The process time counts everything.)"""
GRID_POINTS = 721          # the phase grid of _max_over_phase, [0, 2 pi]


def _branch_values(branches, sub) -> list:
    """The detuning branches at the test point as [re, im] pairs, sorted (complex where no steady state
    exists there: the formulas are compared all the same)."""
    vals = sorted((complex(b.subs(sub)) for b in branches), key=lambda z: (round(z.real, 9), z.imag))
    return [v for z in vals for v in (z.real, z.imag)]


def _max_over_phase(expr, phase, sub) -> float:
    import numpy as np
    import sympy as sp

    grid = np.linspace(0, 2 * np.pi, GRID_POINTS)
    f = sp.lambdify(phase, expr.subs(sub), modules="numpy")
    return float(np.max(np.abs(np.broadcast_to(f(grid), grid.shape))))


# -- perturb ---------------------------------------------------------------------------------------
def _derive(spec, stages: bool):
    """``spec.run()`` (the whole derivation: algebra, steady states, log and the evaluators' IR), or with
    ``stages`` only the algebra and the steady states (normal form, orders, modulation equations, steady
    states and stability: the scope of OSCILATE's MMS + Steady_state)."""
    if not stages:
        return spec.run()
    from types import SimpleNamespace

    from perturb.log import Derivation
    from perturb.oscillators.expand import Expansion
    from perturb.oscillators.normal import normalize
    from perturb.oscillators.polar import modulation
    from perturb.oscillators.secular import solve_orders
    from perturb.oscillators.steady import analyse

    nm = normalize(spec, spec.order)
    ex = Expansion(nm)
    solve_orders(ex, Derivation(""))
    mod = modulation(ex)
    return SimpleNamespace(modulation=mod, steady=analyse(nm, mod))


def _process_times() -> tuple[float, float]:
    """(wall seconds since the parent spawned this worker, CPU seconds of this process so far)."""
    return time.time() - float(os.environ.get("VS_OSCILATE_SPAWN", time.time())), time.process_time()


def perturb_worker(problem: str, stages: bool = False) -> dict:
    import importlib
    import importlib.util

    import sympy as sp

    from perturb.oscillators import Oscillators

    for module in PRELOAD:      # the package imported as OSCILATE's is (PRELOAD)
        if importlib.util.find_spec(module) is not None:
            importlib.import_module(module)

    t, eps = sp.symbols("t epsilon", positive=True)
    w0, w1, w2 = sp.symbols("omega_0 omega_1 omega_2", positive=True)
    g, g5, g7, c, F, sigma, al0, al1, m_ = sp.symbols("gamma gamma_5 gamma_7 c F sigma alpha_0 alpha_1 m", real=True)
    Om = sp.Symbol("Omega", positive=True)
    x, x0, x1 = sp.Function("x"), sp.Function("x0"), sp.Function("x1")
    X, V = x(t), x(t).diff(t)
    P = POINT
    pars = {w0: ("w0", 1.0), g: ("g", 1.0), g5: ("g5", 1.0), g7: ("g7", 1.0), c: ("c", 1.0), F: ("F", 1.0),
            sigma: ("sigma", 0.0), m_: ("m", 1.0), al0: ("a0", 1.0), al1: ("a1", 1.0), w1: ("w1", 1.0)}

    def one(eq, order=1, detuning=None):
        used = eq.free_symbols
        return _derive(Oscillators(equations=[eq], unknowns=[X], time=t, eps=eps, order=order, name="bench",
                                   parameters={k: v for k, v in pars.items() if k in used or k == sigma and detuning},
                                   detuning=detuning or {}), stages)

    def two(eqs, detuning):
        used = set().union(*(e.free_symbols for e in eqs)) | {sigma}
        return _derive(Oscillators(equations=eqs, unknowns=[x0(t), x1(t)], time=t, eps=eps, name="bench",
                                   parameters={k: v for k, v in pars.items() if k in used}, detuning=detuning),
                       stages)

    start, cpu0 = time.perf_counter(), time.process_time()
    num = {w0: P["w0"], g: P["g"], g5: P["g5"], g7: P["g7"], c: P["c"], F: P["F"], m_: P["m"], eps: P["eps"]}
    if problem in ("duffing1", "duffing2"):
        res = one(X.diff(t, 2) + w0**2 * X + eps * g * X**3, order=int(problem[-1]))
        seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
        values = [float(res.steady.backbone[0].subs({**num, res.modulation.a[0]: P["a"]}))]
    elif problem in ("forced", "forced3", "odd3"):
        eq = X.diff(t, 2) + w0**2 * X + eps * (c * V + g * X**3) - eps * F * sp.cos(Om * t)
        if problem == "forced3":          # undamped: OSCILATE solves the phase only without damping here
            eq = eq.subs(c, 0)
        if problem == "odd3":
            eq += eps**2 * g5 * X**5 + eps**3 * g7 * X**7
        res = one(eq, order=1 if problem == "forced" else 3, detuning={Om: w0 + eps * sigma})
        seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
        a = res.modulation.a[0]
        if problem == "forced":
            values = _branch_values(res.steady.branches, {**num, a: P["a"]})
        else:      # the backbone: the phase rate of the free undamped problem (F = c = 0)
            free = res.modulation.dbeta[0].subs({F: 0, c: 0})
            values = [float((w0 + eps * free).subs({**num, a: P["a"]}))]
    elif problem in ("vdp_param", "rayleigh_param"):
        damp = -m_ * (1 - X**2) * V if problem == "vdp_param" else -m_ * (V - V**3)
        eq = X.diff(t, 2) + w0**2 * X + eps * damp + eps * F * X * sp.cos(Om * t)
        res = one(eq, detuning={Om: 2 * w0 + eps * sigma})
        seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
        a = res.modulation.a[0]
        values = _branch_values(res.steady.branches, {**num, a: P["a"]})
    elif problem in ("sub", "super"):
        ratio = 3 if problem == "sub" else sp.Rational(1, 3)
        eq = X.diff(t, 2) + w0**2 * X + eps * (c * V + g * X**3) - F * sp.cos(Om * t)
        res = one(eq, detuning={Om: ratio * w0 + eps * sigma})
        seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
        a = res.modulation.a[0]
        values = _branch_values(res.steady.branches, {**num, a: P["a"]})
    else:
        y0, y1 = x0(t), x1(t)
        if problem == "ir12":
            eqs = [y0.diff(t, 2) + w1**2 * y0 + eps * al0 * y0 * y1, y1.diff(t, 2) + w2**2 * y1 + eps * al1 * y0**2]
            ratio = 2
        elif problem == "ir11":
            eqs = [y0.diff(t, 2) + w1**2 * y0 + eps * (g * y0**3 + al0 * y0 * y1**2),
                   y1.diff(t, 2) + w2**2 * y1 + eps * (g * y1**3 + al1 * y1 * y0**2)]
            ratio = 1
        else:
            eqs = [y0.diff(t, 2) + w1**2 * y0 + eps * (g * y0**3 + al0 * y0**2 * y1),
                   y1.diff(t, 2) + w2**2 * y1 + eps * (g * y1**3 + al1 * y0**3)]
            ratio = 3
        res = two(eqs, {w2: ratio * w1 + eps * sigma})
        seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
        mo = res.modulation
        sub = {w1: P["w0"], w2: ratio * P["w0"], al0: P["al0"], al1: P["al1"], mo.a[0]: P["a"],
               mo.a[1]: P["a1"], sigma: 0}
        if problem != "ir12":          # (in ir12 the engine's own phase is called gamma)
            sub[g] = P["g"]
        values = [_max_over_phase(rhs, mo.gammas[0], sub) for rhs in mo.auto_rhs[:2]]
    return {"seconds": seconds, "cpu": cpu, "values": values, "proc": proc}


def floor_worker() -> dict:
    """What the perturb worker's process costs before perturb does anything: the interpreter, this script,
    SymPy and the SymPy modules of PRELOAD.  OSCILATE's process over this is the whole-process speed-up
    perturb would reach if its own import and derivation took no time (the "ceiling" column)."""
    import importlib

    import sympy  # noqa: F401

    for module in PRELOAD:
        if module.startswith("sympy."):
            importlib.import_module(module)
    return {"seconds": 0.0, "cpu": 0.0, "values": [], "proc": _process_times()}


# -- OSCILATE --------------------------------------------------------------------------------------
def oscilate_worker(problem: str) -> dict:
    import sympy as sp
    from oscilate import MMS

    t = sp.symbols("t")
    eps = sp.symbols("epsilon", positive=True)
    w0, w1 = sp.symbols("omega_0 omega_1", positive=True)
    g, g5, g7, m_ = sp.symbols("gamma gamma_5 gamma_7 m", real=True)
    c, F = sp.symbols("c F", positive=True)
    P = POINT
    sink = io.StringIO()
    start, cpu0 = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(sink):
        if problem in ("duffing1", "duffing2"):
            x = sp.Function("x", real=True)(t)
            dyn = MMS.Dynamical_system(t, x, x.diff(t, 2) + w0**2 * x + g * x**3, w0)
            ps, sub = MMS.scale_parameters((g,), (1,), eps)
            mms = MMS.Multiple_scales_oscillator(dyn, eps, int(problem[-1]), w0, sub)
            mms.apply_MMS()
            ss = MMS.Steady_state(mms)
            ss.solve_bbc(solve_dof=0)
            seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
            values = [float(ss.sol_bbc.omega.subs({w0: P["w0"], ps[0]: P["g"], ss.coord.a[0]: P["a"], eps: P["eps"]}))]
        elif problem in ("forced", "forced3", "odd3"):
            x = sp.Function("x", real=True)(t)
            eq = x.diff(t, 2) + w0**2 * x + g * x**3 + (c * x.diff(t) if problem != "forced3" else 0)
            params, scal = [g, F, c], [1, 1, 1]
            if problem == "odd3":
                eq += g5 * x**5 + g7 * x**7
                params, scal = params + [g5, g7], scal + [2, 3]
            dyn = MMS.Dynamical_system(t, x, eq, w0, F=F)
            ps, sub = MMS.scale_parameters(tuple(params), tuple(scal), eps)
            mms = MMS.Multiple_scales_oscillator(dyn, eps, 1 if problem == "forced" else 3, w0, sub)
            mms.apply_MMS()
            ss = MMS.Steady_state(mms)
            try:      # OSCILATE 1.0.7 raises here when it finds no phase (damping at order 3)
                ss.solve_forced(solve_dof=0)
            except AttributeError:
                pass
            if hasattr(ss.sol_forced, "sin_phase"):      # OSCILATE found the phase (else no stability)
                ss.stability_analysis_forced(coord="polar")
            if problem != "forced":
                ss.solve_bbc(c=[ps[2]], solve_dof=0)
            seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
            s = {w0: P["w0"], ps[0]: P["g"], ps[1]: P["F"], ps[2]: P["c"], ss.coord.a[0]: P["a"], eps: P["eps"]}
            if problem == "odd3":
                s.update({ps[3]: P["g5"], ps[4]: P["g7"]})
            if problem == "forced":
                values = _branch_values(ss.sol_forced.sigma, s)
            else:
                values = [float(ss.sol_bbc.omega.subs(s))]
        elif problem in ("vdp_param", "rayleigh_param"):
            x = sp.Function("x", real=True)(t)
            damp = -m_ * (1 - x**2) * x.diff(t) if problem == "vdp_param" else -m_ * (x.diff(t) - x.diff(t) ** 3)
            dyn = MMS.Dynamical_system(t, x, x.diff(t, 2) + w0**2 * x + damp, w0, F=F, fF=x)
            ps, sub = MMS.scale_parameters((m_, F), (1, 1), eps)
            mms = MMS.Multiple_scales_oscillator(dyn, eps, 1, w0, sub, ratio_omegaMMS=2)
            mms.apply_MMS()
            ss = MMS.Steady_state(mms)
            ss.solve_forced(solve_dof=0)
            seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
            s = {w0: P["w0"], ps[0]: P["m"], ps[1]: P["F"], ss.coord.a[0]: P["a"]}
            values = _branch_values(ss.sol_forced.sigma or [], s)
        elif problem in ("sub", "super"):
            x = sp.Function("x", real=True)(t)
            dyn = MMS.Dynamical_system(t, x, x.diff(t, 2) + w0**2 * x + g * x**3 + c * x.diff(t), w0, F=F)
            ps, sub = MMS.scale_parameters((g, F, c), (1, 0, 1), eps)
            ratio = 3 if problem == "sub" else sp.Rational(1, 3)
            mms = MMS.Multiple_scales_oscillator(dyn, eps, 1, w0, sub, ratio_omegaMMS=ratio)
            mms.apply_MMS()
            ss = MMS.Steady_state(mms)
            ss.solve_forced(solve_dof=0)
            seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
            s = {w0: P["w0"], ps[0]: P["g"], ps[1]: P["F"], ps[2]: P["c"], ss.coord.a[0]: P["a"]}
            values = _branch_values(ss.sol_forced.sigma or [], s)
        else:
            x0, x1 = sp.Function("x_0", real=True)(t), sp.Function("x_1", real=True)(t)
            al0, al1, s1 = sp.symbols("alpha_0 alpha_1 sigma_1", real=True)
            if problem == "ir12":
                eqs = [x0.diff(t, 2) + w0**2 * x0 + al0 * x0 * x1, x1.diff(t, 2) + w1**2 * x1 + al1 * x0**2]
                ps, sub = MMS.scale_parameters((s1, al0, al1), (1, 1, 1), eps)
                ratio = 2
            elif problem == "ir11":
                eqs = [x0.diff(t, 2) + w0**2 * x0 + g * x0**3 + al0 * x0 * x1**2,
                       x1.diff(t, 2) + w1**2 * x1 + g * x1**3 + al1 * x1 * x0**2]
                ps, sub = MMS.scale_parameters((s1, al0, al1, g), (1, 1, 1, 1), eps)
                ratio = 1
            else:
                eqs = [x0.diff(t, 2) + w0**2 * x0 + g * x0**3 + al0 * x0**2 * x1,
                       x1.diff(t, 2) + w1**2 * x1 + g * x1**3 + al1 * x0**3]
                ps, sub = MMS.scale_parameters((s1, al0, al1, g), (1, 1, 1, 1), eps)
                ratio = 3
            dyn = MMS.Dynamical_system(t, [x0, x1], eqs, [w0, w1])
            mms = MMS.Multiple_scales_oscillator(dyn, eps, 1, w0, sub, ratio_omegaMMS=1,
                                                 ratio_omega_osc=[1, ratio], detunings=[0, s1])
            mms.apply_MMS()
            ss = MMS.Steady_state(mms)
            seconds, cpu, proc = time.perf_counter() - start, time.process_time() - cpu0, _process_times()
            a, beta = ss.coord.a, ss.coord.beta
            vals = {w0: P["w0"], ps[1]: P["al0"], ps[2]: P["al1"], a[0]: P["a"], a[1]: P["a1"], beta[1]: 0}
            if len(ps) > 3:
                vals[ps[3]] = P["g"]
            values = [_max_over_phase(fa.subs(vals) / eps, beta[0], {}) for fa in ss.sol.fa]
    return {"seconds": seconds, "cpu": cpu, "values": values, "proc": proc}


def run_worker(tool: str, problem: str, timeout: float = 900.0) -> dict:
    import subprocess  # the parent's modules: a worker imports only what it times

    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    env["VS_OSCILATE_SPAWN"] = repr(time.time())
    try:
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", tool, problem], env=env,
                             capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:     # lower bounds: the wall time it was given, the CPU time it used
        after = resource.getrusage(resource.RUSAGE_CHILDREN)       # (the killed child has been reaped)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return {"seconds": timeout, "cpu": cpu, "values": [], "process": timeout, "process_cpu": cpu,
                "worker": timeout, "worker_cpu": cpu, "timeout": True,
                "error": [f"timed out after {timeout:g} s wall, {cpu:.1f} s CPU (times are lower bounds)"]}
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if out.returncode != 0:
        return {"seconds": float("nan"), "values": [], "process": wall, "process_cpu": cpu, "cpu": float("nan"),
                "worker": wall, "worker_cpu": cpu, "error": out.stderr.strip().splitlines()[-1:]}
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["process"], res["process_cpu"] = res.pop("proc")
    res["worker"], res["worker_cpu"] = wall, cpu
    return res


KEYS = ("seconds", "process", "cpu", "process_cpu", "worker", "worker_cpu")


def _best(runs: list[dict], key: str) -> float:
    """The best (smallest) ``key`` over the runs that succeeded; over timed-out runs (a bound) when none did;
    NaN when every run failed.  A crashed run never counts (it would pose as the fastest)."""
    done = [r[key] for r in runs if not r.get("error")]
    if done:
        return min(done)
    bounds = [r[key] for r in runs if r.get("timeout")]
    return min(bounds) if bounds else float("nan")


def _current_bytecode() -> None:
    """Both packages start from current bytecode: the process time of a worker would otherwise count the
    compilation of every module edited since its .pyc was written (with PYTHONDONTWRITEBYTECODE set, as on
    this machine, on every run), whereas an installed OSCILATE was compiled by pip."""
    import compileall
    import importlib.util

    for package in ("perturb", "oscilate"):
        spec = importlib.util.find_spec(package)
        if spec is not None and spec.submodule_search_locations:
            for folder in spec.submodule_search_locations:
                compileall.compile_dir(folder, quiet=1)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["--worker"]:       # a worker: TOOL PROBLEM (no argparse, numpy or subprocess imported)
        tool, problem = argv[1:3]
        res = (oscilate_worker(problem) if tool == "oscilate" else floor_worker() if tool == "floor" else
               perturb_worker(problem, stages=tool == "perturb-stages"))
        print(json.dumps(res))
        return 0
    import argparse

    import numpy as np

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=PROBLEMS)
    ap.add_argument("--json", help="write the measured numbers to this file")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per worker process (then a lower bound)")
    args = ap.parse_args(argv)
    _current_bytecode()
    print("in-process: derivation alone; process: the worker up to the end of the derivation (interpreter, "
          "imports, derivation); stages: perturb without the log and the evaluators' IR")
    print(f"{'problem':15s} {'perturb':>8s} {'stages':>7s} {'oscilate':>8s} {'speed-up':>8s} {'(stages)':>8s} "
          f"{'proc p':>7s} {'proc o':>7s} {'speed-up':>8s} {'(stages)':>8s} {'ceiling':>8s}  agree")
    ok, rows = True, []
    tools = ("perturb", "perturb-stages", "oscilate")
    for problem in args.problems:
        runs: dict = {tool: [] for tool in (*tools, "floor")}
        for _ in range(args.repeat):        # interleaved: each round meets the host in the same phase
            for tool in (*tools, "floor"):
                runs[tool].append(run_worker(tool, problem, args.timeout))
        best = {tool: {key: _best(runs[tool], key) for key in KEYS} for tool in runs}
        floor = best["floor"]["process"]
        tp, ts, to = (best[tool]["seconds"] for tool in tools)
        pp, ps, po = (best[tool]["process"] for tool in tools)
        cp, cs, co = (best[tool]["cpu"] for tool in tools)
        qp, qs, qo = (best[tool]["process_cpu"] for tool in tools)
        vp, vs, vo = (next((r["values"] for r in runs[tool] if not r.get("error")), []) for tool in tools)
        agree = (len(vp) == len(vo) and len(vp) > 0 and bool(np.allclose(vp, vo, rtol=1e-10, atol=1e-12))
                 and bool(np.allclose(vs, vp, rtol=1e-12, atol=1e-14)))
        errors = [r.get("error") for tool in runs for r in runs[tool] if r.get("error")]
        crashed = [r.get("error") for tool in runs for r in runs[tool] if r.get("error") and not r.get("timeout")]
        timed_out = [tool for tool in tools if all(r.get("timeout") for r in runs[tool])]
        ok &= agree and not crashed
        note = (f" errors {errors[:1]}" if errors else "") + (
            f" ({', '.join(timed_out)} timed out: those times, and the speed-ups over them, are bounds)"
            if timed_out else "")
        print(f"{problem:15s} {tp:8.3f} {ts:7.3f} {to:8.3f} {to / tp:7.1f}x {to / ts:7.1f}x {pp:7.2f} {po:7.2f} "
              f"{po / pp:7.1f}x {po / ps:7.1f}x {po / floor:7.1f}x  {agree} (perturb {np.round(vp, 10).tolist()}, "
              f"oscilate {np.round(vo, 10).tolist()})" + note)
        print(f"{'  cpu':15s} {cp:8.3f} {cs:7.3f} {co:8.3f} {co / cp:7.1f}x {co / cs:7.1f}x {qp:7.2f} {qo:7.2f} "
              f"{qo / qp:7.1f}x {qo / qs:7.1f}x")
        rows.append({"problem": problem, "perturb": tp, "perturb_stages": ts, "oscilate": to, "perturb_process": pp,
                     "perturb_stages_process": ps, "floor_process": floor, "oscilate_process": po,
                     "perturb_cpu": cp, "perturb_stages_cpu": cs, "oscilate_cpu": co,
                     "perturb_process_cpu": qp, "perturb_stages_process_cpu": qs, "oscilate_process_cpu": qo,
                     "agree": agree, "timed_out": timed_out, "errors": errors,
                     "perturb_worker_cpu": best["perturb"]["worker_cpu"],
                     "oscilate_worker_cpu": best["oscilate"]["worker_cpu"],
                     "perturb_values": vp, "oscilate_values": vo,
                     "runs": {tool: [{key: r.get(key) for key in (*KEYS, "error")} for r in runs[tool]]
                              for tool in runs}})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
