"""Accuracy and cost of the belt reference solvers (perturb.numerics.belt).

1. Galerkin truncation: V = ε(V0 + α sin Ωt), ε = 0.04, V0 = α = 1, Ω = 2π, data a = [1, 0.3],
   b = [0, 0.5], t ∈ [0, 5]: for N = 8 … 128 the error against the exact (characteristic)
   solution, the N-doubling change, the observed order log2(err_N / err_2N) and the wall time.
2. The exact solver at ε = 0.04 … 0.005 to t = 1/ε (2001 times × 33 points): wall time and its
   change estimate.

Run: ``python benchmarks/belt_solver.py`` (about a minute on 2 cores).
"""

from __future__ import annotations

import time

import numpy as np

from perturb.numerics.belt import _galerkin, belt_dalembert, paper_belt

X = np.linspace(0.0, 1.0, 33)


def main() -> None:
    V, dV = paper_belt(0.04, v0=1.0, alpha=1.0, omega=2 * np.pi)
    a, b = np.array([1.0, 0.3]), np.array([0.0, 0.5])
    t = np.linspace(0.0, 5.0, 101)
    ex = belt_dalembert(V, a, b, t, X)
    scale = float(np.max(np.abs(ex.u)))
    print("1. Galerkin vs exact, eps = 0.04, t in [0, 5]")
    print(f"{'N':>5} {'error':>10} {'doubling':>10} {'order':>6} {'time s':>7}")
    prev_u, prev_e = None, None
    for n in (8, 16, 32, 64, 128):
        t0 = time.perf_counter()
        q, _ = _galerkin(V, dV, a, b, t, n, 1e-11)
        dt = time.perf_counter() - t0
        u = q @ np.sin(np.pi * np.outer(X, np.arange(1, n + 1))).T
        err = float(np.max(np.abs(u - ex.u))) / scale
        ch = float(np.max(np.abs(u - prev_u))) / scale if prev_u is not None else float("nan")
        order = np.log2(prev_e / err) if prev_e else float("nan")
        print(f"{n:>5} {err:10.3e} {ch:10.3e} {order:6.2f} {dt:7.2f}")
        prev_u, prev_e = u, err
    print("2. exact solver to t = 1/eps (2001 x 33 points)")
    for eps in (0.04, 0.02, 0.01, 0.005):
        V, _ = paper_belt(eps, v0=1.0, alpha=1.0, omega=2 * np.pi)
        t = np.linspace(0.0, 1 / eps, 2001)
        t0 = time.perf_counter()
        sol = belt_dalembert(V, a, b, t, X)
        print(f"eps = {eps:<6} time {time.perf_counter() - t0:6.2f} s  change {sol.change:.2e}")


if __name__ == "__main__":
    main()
