"""The order-2 evaluator of the linear string against the full PDE solve, same grid, one run (issue 10).

Grid (the README's benchmark grid, as ``benchmarks/evaluator_speed.py``): 256 positions x = ξ l(t) ×
2,000 times on t ∈ [0, 1/ε], ε = 0.02, data a_k = 1/k² in 32 modes, b = 0; case (i) with v = μ = 1,
l0 = 0.5.

* ``generated.vertical_string_linear.u(..., order=2)`` (the module's default: the O(ε) field w1 with its
  free waves and the O(ε²) amplitude equations) and ``order=1`` (the first-order values), best of 7
  (a single call when one takes more than a second);
* the reference: ``perturb.numerics.string.solve_string`` on the full PDE (``paper_case_i``), at the
  README's tolerance 1e-6 and at 1e-7, the tolerance ``perturb check`` uses for an order-2 sample
  (the reference must be well below the O(ε²) error), each timed once.

Prints a table: evaluator time, reference time, their ratio (goal: order 2 at least 100× faster than
the full solve) and the approximation error max|u_gen − u_ref| on the grid (order 2 must be the smaller).
A second, smaller table repeats the ratio for a retracting cable (v = −0.5, μ = 0.7, l0 = 0.8) with
multi-mode data and b ≠ 0 (the issue's second case-(i) setting).

**The harmonic string** (case (ii), outside the band: α = 3, β = μ = 1, γ = 0; the same grid with
x = ξ l(t), l = 1 + εβ sin Ωt): ``generated.vertical_string_harmonic.u(..., order=2)`` when that module
ships ORDER = 2, else the same runtime (``perturb.runtime.harmonic2``) fed from the engine's records
(``perturb.continuum.harmonic2_numeric``; the derivation is run first and not timed), against
``solve_string(paper_case_ii)``, for the README's data a_k = 1/k² in 32 modes and for mode-1 data.
Each order-2 call is cold (it tabulates the free waves and decomposes the truncated chain each time).

Measured (2026-12-17, ``--harmonic-only``, OPENBLAS_NUM_THREADS=1; the ratios move by 20-30 % with the load of
the shared machine): before the structured decomposition of the runtime (one ``eig`` of the 2N real form per
doubling of N) mode 1 72 ms against 4.9 s (68x), the README's data 792 ms against 6.3 s (8x); after it
(one real ``eigh`` of the weighted chain plus the secular equation of row 1's conj(C_1), the free-wave data
upsampled, the free waves' angles as a harmonic series): mode 1 47.0 ms against 5.8 s (123x, load 1.7),
107-123x over three runs; the README's data 104 ms against 7.2 s (69x), 54-79x over three runs: below
the goal.  There the cost is spread over the truncated chain on N = 320 modes (one eigh, 217 kept modes, two
real products of 217 x ~120 eigen-components x 2000 times), the modal sum (256 x 651 x 2000), the printed
particular parts P_{k,s} evaluated on 217 x 256 points, and the 2 x 512k free-wave table lookups.

Run: ``python benchmarks/evaluator_speed_order2.py [--harmonic-only | --harmonic-mode1]`` (a few minutes on a
quiet machine; the options: the harmonic tables only, or only its mode-1 table).
"""

from __future__ import annotations

import functools
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # generated/ from the repo

from perturb.numerics.string import paper_case_i, paper_case_ii, solve_string

NX, NT, K = 256, 2000, 32


def best_of(fn, repeat: int = 7) -> tuple[float, object]:
    """Best of ``repeat`` calls (a single call when the first takes more than a second)."""
    best, out = np.inf, None
    for i in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        if i == 0 and best > 1.0:
            break
    return best, out


def table(title: str, p: dict[str, float], a: np.ndarray, b: np.ndarray, eps: float,
          tols: tuple[float, ...]) -> None:
    import generated.vertical_string_linear as linear

    assert linear.ORDER == 2, "generated/vertical_string_linear.py is not of order 2: run perturb regen"
    xi = np.linspace(0.0, 1.0, NX)
    t = np.linspace(0.0, 1 / eps, NT)
    ell = p["l0"] + eps * p["v"] * t
    X, T = xi[None, :] * ell[:, None], t[:, None]
    gen = {}
    for order in (2, 1):
        gen[order] = best_of(lambda o=order: linear.u(X, T, eps=eps, a=a, b=b, order=o, **p))
    compare(title, p, a, b, eps, gen, lambda tol: solve_string(*paper_case_i(eps, **p), a, b, t, xi, tol=tol), tols)


def compare(title: str, p: dict, a, b, eps: float, gen: dict, solve, tols) -> None:
    """Time ``solve(tol)`` (the full PDE) at each tolerance and print the table of the evaluator times
    ``gen[order] = (seconds, u)`` against it, with the errors and the order-2 ratio against the goal."""
    refs = []
    for tol in tols:
        t0 = time.perf_counter()
        ref = solve(tol)
        refs.append((tol, time.perf_counter() - t0, ref))
    print(f"\n{title}: {NX} positions x {NT} times, t in [0, 1/eps], eps = {eps}, "
          f"{np.count_nonzero(a)} + {np.count_nonzero(b)} nonzero a_k, b_k; "
          + ", ".join(f"{k} = {v:g}" for k, v in p.items()))
    print(f"{'evaluator':<14} {'time':>9} {'reference tol':>14} {'ref time':>9} {'ratio':>8} "
          f"{'max|u-u_ref|':>13}  reference N, change")
    for order in (2, 1):
        t_gen, u_gen = gen[order]
        for tol, t_ref, ref in refs:
            print(f"{'u, order=' + str(order):<14} {t_gen * 1e3:7.1f}ms {tol:>14.0e} {t_ref:8.2f}s "
                  f"{t_ref / t_gen:7.0f}x {np.max(np.abs(u_gen - ref.u)):13.2e}  N={ref.n}, "
                  f"{ref.change:.1e}")
    ratio = min(t_ref for _, t_ref, _ in refs) / gen[2][0]
    print(f"order 2 vs the fastest reference solve: {ratio:.0f}x (goal >= 100x): "
          + ("OK" if ratio >= 100 else "BELOW GOAL"))


@functools.cache
def _harmonic_records():
    from derivations.vertical_string_harmonic import problem
    from perturb.continuum.second_order_chain import derive

    return derive(problem)


def harmonic_evaluator(p: dict[str, float], a: np.ndarray, b: np.ndarray):
    """``(label, u(X, T, eps, order))``: the shipped module at ORDER = 2, else the runtime from the records."""
    import generated.vertical_string_harmonic as harmonic

    if getattr(harmonic, "ORDER", 1) == 2:
        return ("generated.vertical_string_harmonic",
                lambda X, T, eps, order: harmonic.u(X, T, eps=eps, a=a, b=b, order=order, **p))
    from derivations.vertical_string_harmonic import problem
    from perturb.continuum.harmonic2_numeric import evaluator

    u = evaluator(problem, _harmonic_records(), p, a, b)
    return "runtime.harmonic2 from the records", lambda X, T, eps, order: u(X, T, eps, order=order)


def harmonic_table(title: str, p: dict[str, float], a: np.ndarray, b: np.ndarray, eps: float,
                   tols: tuple[float, ...], evaluate) -> None:
    label, ev = evaluate
    xi = np.linspace(0.0, 1.0, NX)
    t = np.linspace(0.0, 1 / eps, NT)
    L, Ld, P = paper_case_ii(eps, **p)
    X, T = xi[None, :] * L(t)[:, None], t[:, None]
    gen = {order: best_of(lambda o=order: ev(X, T, eps, o)) for order in (2, 1)}
    compare(f"{title} ({label})", p, a, b, eps, gen, lambda tol: solve_string(L, Ld, P, a, b, t, xi, tol=tol), tols)


def main() -> None:
    warnings.simplefilter("ignore")   # times up to the validity time 1/eps
    eps = 0.02
    harmonic = {"beta": 1.0, "mu": 1.0, "delta": (2 * np.pi * 1.0 * 3.0 - np.pi * 1.0) / 4, "gamma": 0.0}
    a = 1.0 / np.arange(1, K + 1) ** 2
    cases = (("harmonic string, alpha = 3, mode 1", np.array([1.0])),
             ("harmonic string, alpha = 3, the README's data", a))
    for title, data in cases[:1] if "--harmonic-mode1" in sys.argv else cases:
        harmonic_table(title, harmonic, data, np.zeros(1), eps, (1e-6, 1e-7),
                       harmonic_evaluator(harmonic, data, np.zeros(1)))
    if "--harmonic-only" in sys.argv or "--harmonic-mode1" in sys.argv:
        return
    a = 1.0 / np.arange(1, K + 1) ** 2
    table("extending cable, the README's grid", {"v": 1.0, "mu": 1.0, "l0": 0.5}, a, np.zeros(1), eps,
          (1e-6, 1e-7))
    table("retracting cable, multi-mode data with b != 0", {"v": -0.5, "mu": 0.7, "l0": 0.8},
          np.array([0.3, 0.5]), np.array([0.2, 0.0, 0.1]), eps, (1e-7,))


if __name__ == "__main__":
    main()
