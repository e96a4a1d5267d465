"""Convergence of the sine-Galerkin beam reference (perturb.numerics.solve_beam_sine) in the number of modes.

1. Moving domain (the lengthening cable of ``beam_pinned_linear`` at eps = 0.04: l = 0.5 + 0.04 t,
   P = 1 + 0.04 zeta, eta_s = eps*eta = 8e-4, data a = [1, 0.5], b = [0, 1]) on t <= 5: the relative
   difference of N = 8 ... 54 modes from N = 81, the observed order and the wall time (DOP853 at rtol
   1e-10).  The fourth-order term pins u_xx = 0, which the string-like outer solution does not meet: a
   boundary layer of width ~sqrt(eta_s) l sets the N needed for tight tolerances.
2. Fixed domain (``beam_pinned_damped``'s problem, eta = 0.1, eps = 0.04, mu = kappa = 1), exact in time:
   N = 4 ... 48 against N = 96 at t <= 25.

Run: ``python benchmarks/beam_sine.py`` (about a minute on 2 cores).
"""

from __future__ import annotations

import time

import numpy as np

from perturb.numerics.beam import _integrate, _modal_solution, _sine_operators

XI = np.linspace(0.0, 1.0, 17)


def const(c: float):
    return lambda t: c + 0.0 * np.asarray(t, dtype=float)


def data(n: int, a, b) -> np.ndarray:
    return np.concatenate([np.pad(np.asarray(c, dtype=float), (0, n - len(c))) / np.sqrt(2.0) for c in (a, b)])


def table(title: str, sizes, solve) -> None:
    print(title)
    print(f"{'N':>4} {'rel. diff':>11} {'order':>6} {'time s':>7}")
    runs = {}
    for n in sizes:
        t0 = time.perf_counter()
        runs[n] = (solve(n), time.perf_counter() - t0)
    ref = runs[sizes[-1]][0]
    scale = float(np.max(np.abs(ref)))
    prev = None
    for n in sizes[:-1]:
        err = float(np.max(np.abs(runs[n][0] - ref))) / scale
        order = np.log(prev[1] / err) / np.log(n / prev[0]) if prev else float("nan")
        print(f"{n:>4} {err:11.3e} {order:6.2f} {runs[n][1]:7.2f}")
        prev = (n, err)
    print(f"{sizes[-1]:>4} {'(reference)':>11} {'':>6} {runs[sizes[-1]][1]:7.2f}\n")


def main() -> None:
    ep = 0.04
    L = lambda t: 0.5 + ep * np.asarray(t, dtype=float)
    P = lambda z, t: 1 + ep * z + 0 * np.asarray(t)
    t = np.linspace(0.0, 5.0, 51)

    def moving(n):
        ops = _sine_operators(n)
        q = _integrate(ops, L, const(ep), const(0.0), P, ep * 0.02, 0.0, data(n, [1.0, 0.5], [0.0, 1.0]), t, 1e-10)
        return q @ ops.values(XI).T

    table("1. moving domain, eps = 0.04, t <= 5", (8, 12, 18, 27, 36, 54, 81), moving)
    tf = np.linspace(0.0, 25.0, 241)
    Pf = lambda z, t: 1 - ep * (1 - z) + 0 * np.asarray(t)  # P = 1 - eps*mu*x, x = 1 - zeta

    def fixed(n):
        ops = _sine_operators(n)
        q = _modal_solution(ops, 1.0, Pf, 0.1, ep, data(n, [1.0, 0.5], [0.0, 0.0, 2.0]), tf)
        return q @ ops.values(XI).T

    table("2. fixed domain (exact in time), eps = 0.04, t <= 25", (4, 8, 12, 24, 48, 96), fixed)


if __name__ == "__main__":
    main()
