"""Accuracy and cost of the beam reference solver (perturb.numerics.beam).

1. Self-convergence in the number of modes K (×1.5) on a moving domain: case (i) l = 1 + 0.04t,
   P = 1 + 0.04ζ, data sin⁴(πξ) with Du/Dt = 0, η = 1e-3, t ∈ [0, 2], pinned and clamped ends:
   the solver's history (K, change), and the wall time.
2. The η → 0 limit: the same problem, pinned, t ∈ [0, 1]: max|u_beam − u_string| for
   η = 1e-3 … 1e-6 (the string from perturb.numerics.string.solve_string_data).

Run: ``python benchmarks/beam_solver.py`` (a few minutes on 2 cores).
"""

from __future__ import annotations

import time

import numpy as np

from perturb.numerics.beam import solve_beam
from perturb.numerics.string import solve_string_data

XI = np.linspace(0.0, 1.0, 17)
EPS, L0 = 0.04, 1.0


def problem():
    length = lambda t: L0 + EPS * np.asarray(t, dtype=float)
    rate = lambda t: EPS + 0 * np.asarray(t, dtype=float)
    accel = lambda t: 0 * np.asarray(t, dtype=float)
    tension = lambda z, t: 1 + EPS * z + 0 * t
    u0 = lambda x: np.sin(np.pi * x) ** 4
    u1 = lambda x: -EPS / L0 * 4 * np.pi * np.sin(np.pi * x) ** 3 * np.cos(np.pi * x)
    return length, rate, accel, tension, u0, u1


def main() -> None:
    length, rate, accel, tension, u0, u1 = problem()
    t = np.linspace(0.0, 2.0, 21)
    print("1. self-convergence, eta = 1e-3, t in [0, 2]")
    for bc in ("pinned", "clamped"):
        t0 = time.perf_counter()
        sol = solve_beam(length, rate, accel, tension, 1e-3, u0, u1, t, XI, bc=bc, tol=1e-5)
        hist = ", ".join(f"K={k}: {c:.2e}" for k, c in sol.history)
        print(f"{bc:8} {time.perf_counter() - t0:6.1f} s  {hist}")
    print("2. eta -> 0 against the string, pinned, t in [0, 1]")
    t = np.linspace(0.0, 1.0, 11)
    ref = solve_string_data(
        length, rate, tension, lambda z: u0((L0 - z) / L0), lambda z: 0 * z, t, XI
    )
    for eta in (1e-3, 1e-4, 1e-5, 1e-6):
        sol = solve_beam(length, rate, accel, tension, eta, u0, u1, t, XI, tol=1e-5)
        d = float(np.max(np.abs(sol.u - ref.u)))
        print(
            f"eta = {eta:g}: max|beam - string| = {d:.3e}  (beam change {sol.change:.1e}, K = {sol.n})"
        )


if __name__ == "__main__":
    main()
