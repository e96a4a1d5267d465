"""Generated string evaluators vs the reference PDE solve and vs a naive sympy.lambdify, same grid.

Grid: 256 positions x = ξ l(t) × 2,000 times on t ∈ [0, 1/ε], 32 modes (a_k = 1/k², b = 0).

* ``generated.vertical_string_linear.u`` (case (i), v = μ = 1, l0 = 0.5, ε = 0.02);
* the reference: ``perturb.numerics.string.solve_string`` on the full PDE (tol 1e-6), same grid;
* naive lambdify: the approximation Σ_k 2 Re(A_k(0) e^{growth_k} e^{i phase_k}) sin(kπx/l(t)),
  assembled from the engine's own IR (``problem.derive()`` blocks: ``initial``, ``growth``,
  ``phase``, ``length``) for k = 1..32 as one SymPy expression, compiled with
  ``sympy.lambdify(..., "numpy")``.

Also the harmonic evaluator (case (ii), β = μ = 1, δ = 0, α = 1/2) against its reference solve:
``modes=None`` sums every mode of the exact infinite chain in closed form (u = Im[S_0(w+) − S_0(w−)],
S_0 the initial generating polynomial of degree 32, w± Möbius images of points on the unit circle:
two degree-32 polynomial evaluations per point), compared with a naive lambdify of the same closed form
from ``ChainSolution.mode_sum_formula``; ``modes=64`` and ``modes=2048`` are the modal sums (the exact
solution occupies ~2000 modes at τ = 1, so 64 modes truncate it); mode-1 data (S_0 of degree 1) last.
Prints times, ratios (goals: evaluator >= 1000x faster than the solve, >= 10x faster than lambdify)
and the agreement (approximation error max|u_gen − u_ref|; max|u_gen − u_lambdify| must be round-off).

Each evaluator line also times the wave-1 module (``git show 4fa5713:generated/NAME.py``, the evaluators
before the runtime moved out of the templates) on the same call in the same run: ``new/wave1``.

Run: ``python benchmarks/evaluator_speed.py`` (about a minute).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import sympy as sp

from perturb.numerics.string import paper_case_i, paper_case_ii, solve_string

sys.path.insert(
    0, str(Path(__file__).resolve().parents[1])
)  # derivations/, generated/ from the repo

NX, NT, K = 256, 2000, 32


def best_of(fn, repeat: int = 7) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def naive_lambdify(params: dict[str, float], eps: float, a: np.ndarray):
    """One SymPy expression for the truncated sum, from the engine's IR, lambdified with numpy."""
    from derivations.vertical_string_linear import problem

    ir = problem.derive()
    amp = ir.block("amplitudes")      # perturb.ir.field.ModalAmplitudesBlock
    fld = ir.block("u")               # perturb.ir.field.ModalFieldBlock
    syms = {
        s.name: s
        for e in (fld.phase, fld.length, amp.growth, amp.initial)
        for s in e.free_symbols
    }
    t = next(s for s in fld.tau_expr.free_symbols if s.name == "t")
    x = dict(fld.args)["x"]
    k, tau, ak, bk = amp.k, amp.tau, amp.ak, amp.bk
    subs = {syms[n]: v for n, v in params.items() if n in syms}
    epsilon = next(s for s in fld.tau_expr.free_symbols if s.name != "t")
    subs[epsilon] = eps
    terms = []
    for kk in range(1, a.size + 1):
        rep = {**subs, k: kk, ak: float(a[kk - 1]), bk: 0.0}
        amp_k = (amp.initial * sp.exp(amp.growth)).subs(tau, fld.tau_expr).subs(rep)
        phase = fld.phase.subs(rep)
        terms.append(
            2
            * sp.re(amp_k * sp.exp(sp.I * phase))
            * sp.sin(kk * sp.pi * x / fld.length.subs(rep))
        )
    t0 = time.perf_counter()
    f = sp.lambdify((x, t), sp.Add(*terms), "numpy")
    return f, time.perf_counter() - t0


def wave1(name: str):
    """The wave-1 module ``generated/NAME.py`` at commit 4fa5713 (self-contained), or None without git."""
    import importlib.util
    import subprocess
    import tempfile

    root = Path(__file__).resolve().parents[1]
    try:
        src = subprocess.run(["git", "show", f"4fa5713:generated/{name}.py"], cwd=root, capture_output=True,
                             text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    path = Path(tempfile.mkdtemp()) / f"wave1_{name}.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def baseline(mod, new, call) -> str:
    """``new T1 s, wave 1 T2 s, new/wave1 = R`` for the same call of the current module ``new`` and the
    wave-1 module ``mod``, timed alternately (best of 7 each), so that a changing load hits both."""
    if mod is None:
        return ""
    t_new = t_old = np.inf
    for _ in range(7):
        t_new = min(t_new, best_of(lambda: call(new), repeat=1)[0])
        t_old = min(t_old, best_of(lambda: call(mod), repeat=1)[0])
    return f"   [alternating: new {t_new:.4f}s, wave 1 {t_old:.4f}s, new/wave1 = {t_new / t_old:.2f}]"


def first(module) -> dict:
    """``{"order": 1}`` for a module of higher order (the harmonic case here is alpha = 1/2, inside the band,
    where only the first order answers; the wave-1 module has no ``order``)."""
    return {"order": 1} if getattr(module, "ORDER", 1) > 1 else {}


def main() -> None:
    import warnings

    import generated.vertical_string_harmonic as harmonic
    import generated.vertical_string_linear as linear

    warnings.simplefilter("ignore")
    old_linear, old_harmonic = wave1("vertical_string_linear"), wave1("vertical_string_harmonic")

    a = 1.0 / np.arange(1, K + 1) ** 2
    b = np.zeros(1)
    xi = np.linspace(0.0, 1.0, NX)
    print(f"grid {NX} positions x {NT} times, {K} modes")
    print(
        f"{'case':<10} {'evaluator':>10} {'reference':>10} {'ratio':>9} "
        f"{'lambdify':>10} {'ratio':>7} "
        f"{'|gen-ref|':>10} {'|gen-lamb|':>10}  reference N, change"
    )

    eps = 0.02
    p = {"v": 1.0, "mu": 1.0, "l0": 0.5}
    t = np.linspace(0.0, 1 / eps, NT)
    ell = p["l0"] + eps * p["v"] * t
    X, T = xi[None, :] * ell[:, None], t[:, None]
    t_gen, u_gen = best_of(lambda: linear.u(X, T, eps=eps, a=a, b=b, **p))
    t0 = time.perf_counter()
    ref = solve_string(*paper_case_i(eps, **p), a, b, t, xi)
    t_ref = time.perf_counter() - t0
    f, t_build = naive_lambdify(p, eps, a)
    t_lam, u_lam = best_of(lambda: f(X, T), repeat=1)
    print(
        f"{'linear':<10} {t_gen:10.4f} {t_ref:10.2f} {t_ref / t_gen:9.0f} "
        f"{t_lam:10.3f} {t_lam / t_gen:7.1f} "
        f"{np.max(np.abs(u_gen - ref.u)):10.2e} {np.max(np.abs(u_gen - u_lam)):10.2e}  N={ref.n}, "
        f"{ref.change:.1e}   (lambdify build {t_build:.1f}s)"
        + baseline(old_linear, linear, lambda m: m.u(X, T, eps=eps, a=a, b=b, **p))
    )

    eps = 0.02
    p2 = {"beta": 1.0, "mu": 1.0, "delta": 0.0}
    om = np.pi + eps * p2["delta"]
    ell = 1 + eps * p2["beta"] * np.sin(om * t)
    X = xi[None, :] * ell[:, None]
    t0 = time.perf_counter()
    ref = solve_string(*paper_case_ii(eps, **p2), a, b, t, xi)
    t_ref = time.perf_counter() - t0
    f, t_build = naive_lambdify_closed(p2, eps, a)
    t_lam, u_lam = best_of(lambda: f(X, T), repeat=1)
    t_gen, u_gen = best_of(lambda: harmonic.u(X, T, eps=eps, a=a, b=b, **p2, **first(harmonic)))
    print(
        f"{'harmonic':<10} {t_gen:10.4f} {t_ref:10.2f} {t_ref / t_gen:9.0f} "
        f"{t_lam:10.3f} {t_lam / t_gen:7.1f} "
        f"{np.max(np.abs(u_gen - ref.u)):10.2e} {np.max(np.abs(u_gen - u_lam)):10.2e}  N={ref.n}, "
        f"{ref.change:.1e}   (modes=None: every mode, closed form; lambdify build {t_build:.1f}s)"
        + baseline(old_harmonic, harmonic, lambda m: m.u(X, T, eps=eps, a=a, b=b, **p2, **first(m)))
    )
    for modes in (64, 2048):
        t_k, u_k = best_of(lambda m=modes: harmonic.u(X, T, eps=eps, a=a, b=b, modes=m, **p2, **first(harmonic)),
                           repeat=1)
        print(f"{'  modes=' + str(modes):<10} {t_k:10.4f} {t_ref:10.2f} {t_ref / t_k:9.0f} {'-':>10} {'-':>7} "
              f"{np.max(np.abs(u_k - ref.u)):10.2e} {'-':>10}  truncation |u_K - u_exact| = "
              f"{np.max(np.abs(u_k - u_gen)):.1e}"
              + baseline(old_harmonic, harmonic,
                         lambda m, mm=modes: m.u(X, T, eps=eps, a=a, b=b, modes=mm, **p2, **first(m))))
    a1 = np.zeros(1) + 1.0
    t0 = time.perf_counter()
    ref1 = solve_string(*paper_case_ii(eps, **p2), a1, b, t, xi)
    t_ref1 = time.perf_counter() - t0
    t_gen1, u_gen1 = best_of(lambda: harmonic.u(X, T, eps=eps, a=a1, b=b, **p2, **first(harmonic)))
    print(f"{'  mode 1':<10} {t_gen1:10.4f} {t_ref1:10.2f} {t_ref1 / t_gen1:9.0f} {'-':>10} {'-':>7} "
          f"{np.max(np.abs(u_gen1 - ref1.u)):10.2e} {'-':>10}  N={ref1.n}, {ref1.change:.1e}   "
          "(data in mode 1 only: S_0 of degree 1)"
          + baseline(old_harmonic, harmonic, lambda m: m.u(X, T, eps=eps, a=a1, b=b, **p2, **first(m))))


def naive_lambdify_closed(params: dict[str, float], eps: float, a: np.ndarray):
    """The harmonic string's approximation as one SymPy expression: the engine's closed-form mode sum
    (``ChainSolution.mode_sum_formula``) with S_0(w) = sum_j a_j/2 w^j, u = Im[S(e^{i(psi+theta)}) -
    S(e^{i(psi-theta)})], psi = phase_k/k, theta = pi x/l(t), lambdified with numpy."""
    from derivations.vertical_string_harmonic import problem

    d = problem.analyse()
    sol = d.solution[1]
    ir = problem.derive()
    fld = ir.block("u")               # perturb.ir.field.ModalFieldBlock (rate: psi(t) of the closed sum)
    zeta = sp.Symbol("zeta")
    s0 = sum(sp.Float(float(c) / 2) * zeta ** (j + 1) for j, c in enumerate(a))
    S = sol.mode_sum_formula(zeta, s0)
    x = dict(fld.args)["x"]
    t = next(s for s in fld.tau_expr.free_symbols if s.name == "t")
    epsilon = next(s for s in fld.tau_expr.free_symbols if s.name != "t")
    theta = sp.pi * x / fld.length
    expr = S.subs(zeta, sp.exp(sp.I * (fld.rate + theta))) - S.subs(
        zeta, sp.exp(sp.I * (fld.rate - theta)))
    names = {s.name: s for s in expr.free_symbols}
    subs = {names[n]: v for n, v in params.items() if n in names}
    subs[epsilon] = eps
    expr = sp.im(expr.subs(ir.block("amplitudes").tau, fld.tau_expr).subs(subs))
    t0 = time.perf_counter()
    f = sp.lambdify((x, t), expr, "numpy")
    return f, time.perf_counter() - t0

if __name__ == "__main__":
    main()
