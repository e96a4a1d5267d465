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

Measured (2026-12-17, ``--harmonic-only``, OPENBLAS_NUM_THREADS=1; the ratios move by 20-40 % with the load of
the shared machine): before the structured decomposition of the runtime (one ``eig`` of the 2N real form per
doubling of N) mode 1 72 ms against 4.9 s (68x), the README's data 792 ms against 6.3 s (8x); after it (one real
``eigh`` of the weighted chain plus the secular equation of row 1's conj(C_1), the free-wave data upsampled, the
free waves' angles as a harmonic series) mode 1 47 ms (107-123x), the README's data 104 ms (54-79x).  Then
(helper-32; ``--before 9dd2e55``, one run, the two evaluators interleaved in the same window): the truncated chain
on its five diagonals and started at the N where the first-order chain's exact amplitudes pass the same 3N/4
test (README data: one N = 296 instead of 80, 160, 320; the same 217 kept modes), the blocks of times in buffers
reused block by block (fresh pages cost ~5-10 us each on this host), one shared e^{lambda r h} table and one
product per block for the amplitudes, the modal sum grouped by its time factors (three groups), the printed
P_{k,s} in real and imaginary parts through f.cse, the free waves' angles summed in table cells and both lookups
of a block at once (near cells found eight at a time): the README's data 117.9 -> 89.2 ms (1.32x; 94x -> 124x
against a reference of 11.1 s, load 1.8-2.3), mode 1 41.6 -> 36.5 ms (174x -> 198x); the field the same to 4.7e-15
(relative, max over the grid).  Other runs of the same window: 1.30-1.36x (references 7.6-17.7 s: 86-126x); in
CPU time (alternating calls, one process) 1.5x.

Then (session 7, ``--before 09c2825``, all four tables, the evaluators interleaved; profiled with py-spy): P_{k,s}
printed in the two tables sin(k pi xi), cos(k pi xi) (``perturb.ir.field.trig_tables``) instead of four trigonometric
tables; every trigonometric table by products (``sin``/``cos`` of a float cost ~20 ns here, a complex product ~2
ns); the truncation's margin N/8 instead of N/4 (README data: N = 256 instead of 296, the same 217 kept modes;
``harmonic2.MARGIN``); the Möbius angles' series to the tail its share of the table's bound allows (39 instead of
66 harmonics; ``harmonic2.ANGLE_TAIL``); the free-wave lookups without bounds checks and accumulated in place; and
for the linear string the free waves from a cubic Hermite table of the 2-periodic Phi (``field.PhiTable``, bound
h^4/384 max|Phi''''| at most 1e-12 of the coefficients) instead of the series summed per point.  Three runs
(12:00 with a review running, 12:12 and 12:13): the README's data 96.6 -> 78.9, 87.7 -> 70.8, 92.7 -> 77.5 ms
(1.20-1.24x; 133x, 125x, 125x), mode 1 1.11-1.20x (244x, 114x, 191x: the mode-1 reference took 6.0-8.9 s), the
extending cable 71.0 -> 43.1, 72.2 -> 45.7, 75.3 -> 48.1 ms (1.56-1.65x; 245x, 209x, 208x), the retracting one
1.95-2.12x (245x, 238x, 257x); the fields the same to 1.1e-9 (harmonic: the angle series' tail, within its
bound) and 4.6e-15 (linear).

``--before REV`` adds, to every table, the order-2 evaluator of ``generated/`` at the git revision ``REV``
(extracted with ``git archive`` to a temporary directory and imported as a package of its own), timed in the same
window, interleaved with the present one (best of 7 each), with its ratio and the largest relative difference of
the two fields: a before/after table from one run.

Run: ``python benchmarks/evaluator_speed_order2.py [--harmonic-only | --harmonic-mode1] [--before REV]`` (a few
minutes on a quiet machine; the options: the harmonic tables only, or only its mode-1 table).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread: on the shared 2-core host, threads
                                                   # made BLAS up to 50x slower under load (an unset
                                                   # variable measured 3.2 s for a 0.1 s call)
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
          tols: tuple[float, ...], before: str | None = None) -> None:
    import generated.vertical_string_linear as linear

    assert linear.ORDER == 2, "generated/vertical_string_linear.py is not of order 2: run perturb regen"
    xi = np.linspace(0.0, 1.0, NX)
    t = np.linspace(0.0, 1 / eps, NT)
    ell = p["l0"] + eps * p["v"] * t
    X, T = xi[None, :] * ell[:, None], t[:, None]
    gen, old = {}, None
    if before is not None:
        mod = before_module(before, "vertical_string_linear")
        got = interleaved({"after": lambda: linear.u(X, T, eps=eps, a=a, b=b, order=2, **p),
                           "before": lambda: mod.u(X, T, eps=eps, a=a, b=b, order=2, **p)})
        gen[2], old = got["after"], got["before"]
        gen[1] = best_of(lambda: linear.u(X, T, eps=eps, a=a, b=b, order=1, **p))
    else:
        for order in (2, 1):
            gen[order] = best_of(lambda o=order: linear.u(X, T, eps=eps, a=a, b=b, order=o, **p))
    refs = compare(title, p, a, b, eps, gen, lambda tol: solve_string(*paper_case_i(eps, **p), a, b, t, xi, tol=tol),
                   tols)
    if old is not None:
        before_row(before, refs, old, gen)


def before_row(before: str, refs: list, old: tuple, gen: dict) -> None:
    """The before/after line of a table: the evaluator at ``before`` and now, against the same reference."""
    t_ref = min(t_r for _, t_r, _ in refs)
    diff = np.max(np.abs(old[1] - gen[2][1])) / np.max(np.abs(old[1]))
    print(f"before ({before}): order 2 {old[0] * 1e3:.1f} ms, {t_ref / old[0]:.0f}x; after {gen[2][0] * 1e3:.1f} ms, "
          f"{t_ref / gen[2][0]:.0f}x (speed-up {old[0] / gen[2][0]:.2f}); max|u_after - u_before|/max|u_before| "
          f"= {diff:.1e}")


def compare(title: str, p: dict, a, b, eps: float, gen: dict, solve, tols) -> list:
    """Time ``solve(tol)`` (the full PDE) at each tolerance and print the table of the evaluator times
    ``gen[order] = (seconds, u)`` against it, with the errors and the order-2 ratio against the goal; returns the
    reference solves ``(tol, seconds, solution)``."""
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
    return refs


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


def before_module(rev: str, name: str = "vertical_string_harmonic"):
    """``generated.<name>`` at the git revision ``rev``, imported from a temporary copy of that revision's
    ``generated/`` (package ``generated_before``)."""
    import importlib

    _before_package(rev)
    return importlib.import_module(f"generated_before.{name}")


@functools.cache
def _before_package(rev: str) -> None:
    """Extract ``generated/`` at ``rev`` to a temporary directory as the package ``generated_before``."""
    import subprocess
    import tarfile
    import tempfile

    root = Path(__file__).resolve().parents[1]
    tmp = Path(tempfile.mkdtemp(prefix="perturb_before_"))
    data = subprocess.run(["git", "-C", str(root), "archive", rev, "generated"], check=True, capture_output=True).stdout
    tar = tmp / "generated.tar"
    tar.write_bytes(data)
    with tarfile.open(tar) as tf:
        tf.extractall(tmp, filter="data")
    (tmp / "generated").rename(tmp / "generated_before")
    sys.path.insert(0, str(tmp))


def interleaved(fns: dict, repeat: int = 7) -> dict:
    """Best of ``repeat`` calls of each function, the functions called in turn (the same window of the machine)."""
    best, out = dict.fromkeys(fns, np.inf), {}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            out[name] = fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return {name: (best[name], out[name]) for name in fns}


def harmonic_table(title: str, p: dict[str, float], a: np.ndarray, b: np.ndarray, eps: float,
                   tols: tuple[float, ...], evaluate, before: str | None = None) -> None:
    label, ev = evaluate
    xi = np.linspace(0.0, 1.0, NX)
    t = np.linspace(0.0, 1 / eps, NT)
    L, Ld, P = paper_case_ii(eps, **p)
    X, T = xi[None, :] * L(t)[:, None], t[:, None]
    old = None
    if before is not None:
        mod = before_module(before)
        fns = {"after": lambda: ev(X, T, eps, 2),
               "before": lambda: mod.u(X, T, eps=eps, a=a, b=b, order=2, **p)}
        got = interleaved(fns)
        gen = {2: got["after"], 1: best_of(lambda: ev(X, T, eps, 1))}
        old = got["before"]
    else:
        gen = {order: best_of(lambda o=order: ev(X, T, eps, o)) for order in (2, 1)}
    refs = compare(f"{title} ({label})", p, a, b, eps, gen,
                   lambda tol: solve_string(L, Ld, P, a, b, t, xi, tol=tol), tols)
    if old is not None:
        before_row(before, refs, old, gen)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--harmonic-only", action="store_true", help="only the harmonic string's two tables")
    ap.add_argument("--harmonic-mode1", action="store_true", help="only the harmonic string's mode-1 table")
    ap.add_argument("--before", metavar="REV", help="also time the order-2 evaluators of generated/ at the git "
                    "revision REV, interleaved with the present ones (a before/after row per table)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")   # times up to the validity time 1/eps
    eps = 0.02
    harmonic = {"beta": 1.0, "mu": 1.0, "delta": (2 * np.pi * 1.0 * 3.0 - np.pi * 1.0) / 4, "gamma": 0.0}
    a = 1.0 / np.arange(1, K + 1) ** 2
    cases = (("harmonic string, alpha = 3, mode 1", np.array([1.0])),
             ("harmonic string, alpha = 3, the README's data", a))
    before = args.before
    for title, data in cases[:1] if args.harmonic_mode1 else cases:
        harmonic_table(title, harmonic, data, np.zeros(1), eps, (1e-6, 1e-7),
                       harmonic_evaluator(harmonic, data, np.zeros(1)), before)
    if args.harmonic_only or args.harmonic_mode1:
        return
    a = 1.0 / np.arange(1, K + 1) ** 2
    table("extending cable, the README's grid", {"v": 1.0, "mu": 1.0, "l0": 0.5}, a, np.zeros(1), eps,
          (1e-6, 1e-7), before)
    table("retracting cable, multi-mode data with b != 0", {"v": -0.5, "mu": 0.7, "l0": 0.8},
          np.array([0.3, 0.5]), np.array([0.2, 0.0, 0.1]), eps, (1e-7,), before)


if __name__ == "__main__":
    main()
