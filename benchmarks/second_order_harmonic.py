"""The harmonic string (case ii) to O(eps^2) against the full PDE: eps-sweeps outside the band, the band table.

    python benchmarks/second_order_harmonic.py [--quick] [--band] [--prototype] [--auto]

Outside the band (alpha = 3; beta = mu = 1, delta from alpha): for mode-1 and multi-mode data the max error
on 0 <= t <= 1/eps (161 times x 17 points of xi = x/l(t)) of the first- and second-order approximations
against perturb.numerics.string.solve_string (tol 1e-7), the fitted log-log slopes, err2/err1 at
eps = 0.01, and at eps = 0.005 the change of the reference when its tolerance is tightened to 1e-9 (the
proof that the reference converged far below the O(eps^2) error).  Also the derivation time.

The evaluator is the shipped runtime ``perturb.runtime.harmonic2`` fed from the engine's records
(``perturb.continuum.harmonic2_numeric``): the free waves of w_1 summed in closed form (Möbius flow of
their generating function, tabulated once per call; ``u.free_bound`` its error bound, printed), the
truncated part on N modes from its convergence check (printed); the time of each evaluation is printed.
Measured (2026-12-17, load ~7): mode 1: slope 2.023 (order 1: 1.018), err2/err1 = 0.0631 at eps = 0.01,
err2/eps^2 = 35-37; a = (1, 0.5), b_3 = 2: slope 2.030 (0.975), err2/err1 = 0.1321, err2/eps^2 = 110-120;
at eps = 0.005 the reference moves by 2.2e-8 / 1.4e-8 from tol 1e-7 to 1e-9 (errors 8.8e-4 / 2.7e-3); the
free-wave bound 1e-7..2e-8; order-2 calls 0.07-0.7 s on this grid (N of the truncated part 64-128).

``--prototype``: the verification prototype ``second_order_chain.evaluator`` instead, truncated at
N = 64 modes with the change at 2N printed (``--auto``: its own convergence check, slow: its free waves
converge like 1/N).

``--band``: inside the band (alpha = 1, mode-1 data) the table of the second-order (and first-order) error
on t <= 0.25/eps, 0.5/eps, 1/eps against eps, with the truncated chain on N modes (``band=True``: the
evaluator's convergence check decides N, at most 1024) -- the uniformity question of issue 10.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from derivations.vertical_string_harmonic import problem
from perturb.continuum import harmonic2_numeric
from perturb.continuum.second_order_chain import derive, evaluator
from perturb.numerics.string import paper_case_ii, solve_string


def vals(alpha: float, beta: float = 1.0, mu: float = 1.0) -> dict:
    return {"beta": beta, "mu": mu, "delta": (2 * np.pi * beta * alpha - np.pi * mu) / 4, "gamma": 0.0}


CASES = (
    ("alpha = 3, mode 1", vals(3.0), [1.0], [0.0]),
    ("alpha = 3, multi-mode a = (1, 0.5), b_3 = 2", vals(3.0), [1.0, 0.5], [0.0, 0.0, 2.0]),
)


def sweep(h, E, modes: int | None = 64, prototype: bool = False) -> None:
    for label, v, a, b in CASES:
        if prototype:
            u = evaluator(problem, h, v, a, b, modes=modes)
            u2 = evaluator(problem, h, v, a, b, modes=2 * modes) if modes else None
        else:
            u, u2 = harmonic2_numeric.evaluator(problem, h, v, a, b), None
        errs: dict[int, list[float]] = {1: [], 2: []}
        print(f"{label}: {v}")
        for eps in E:
            L, Ld, P = paper_case_ii(eps, **v)
            t = np.linspace(0, 1 / eps, 161)
            xi = np.linspace(0, 1, 17)
            ref = solve_string(L, Ld, P, a, b, t, xi, tol=1e-7)
            x = xi[None, :] * L(t)[:, None]
            for o in (1, 2):
                start = time.perf_counter()
                errs[o].append(float(np.max(np.abs(u(x, t[:, None], eps, order=o) - ref.u))))
                took = time.perf_counter() - start
            line = (f"  eps={eps:<6} err1={errs[1][-1]:.3e} err2={errs[2][-1]:.3e} err2/eps^2={errs[2][-1] / eps**2:.1f}"
                    f" N={u.modes_used} ref n={ref.n} change={ref.change:.1e} order-2 call {took:.2f} s")
            if not prototype:
                line += f" free-wave bound {u.free_bound:.1e}"
            if u2 is not None:
                d = float(np.max(np.abs(u2(x, t[:, None], eps, order=2) - u(x, t[:, None], eps, order=2))))
                line += f" |u(2N) - u(N)| = {d:.1e}"
            if eps == 0.005:
                fine = solve_string(L, Ld, P, a, b, t, xi, tol=1e-9)
                line += f" |ref(1e-7) - ref(1e-9)| = {float(np.max(np.abs(ref.u - fine.u))):.1e}"
            print(line, flush=True)
        s1, s2 = (np.polyfit(np.log(E), np.log(errs[o]), 1)[0] for o in (1, 2))
        print(f"  slopes: order 1 {s1:.3f}, order 2 {s2:.3f}; err2/err1 at eps=0.01: {errs[2][2] / errs[1][2]:.4f}")


def band(h, E) -> None:
    v, a, b = vals(1.0), [1.0], [0.0]
    u = evaluator(problem, h, v, a, b, band=True, max_modes=1024)
    fr = (0.25, 0.5, 1.0)
    print(f"inside the band, alpha = 1, mode 1: {v}")
    print("   eps    N   " + "   ".join(f"err2(t<={f}/eps) err2/eps^2" for f in fr) + "   err1(t<=1/eps)")
    for eps in E:
        L, Ld, P = paper_case_ii(eps, **v)
        t = np.linspace(0, 1 / eps, 321)
        xi = np.linspace(0, 1, 17)
        ref = solve_string(L, Ld, P, a, b, t, xi, tol=1e-7, max_n=8192)
        x = xi[None, :] * L(t)[:, None]
        e2 = np.max(np.abs(u(x, t[:, None], eps, order=2) - ref.u), axis=1)
        N2 = u.modes_used
        e1 = np.max(np.abs(u(x, t[:, None], eps, order=1) - ref.u), axis=1)
        cells = []
        for f in fr:
            m = t <= f / eps + 1e-12
            cells.append(f"{np.max(e2[m]):.3e} {np.max(e2[m]) / eps**2:8.1f}")
        print(f"  {eps:<6} {N2:<4} " + "   ".join(cells) + f"   {np.max(e1):.3e}"
              f"   (ref n={ref.n}, change {ref.change:.1e})", flush=True)


def main(quick: bool = False, with_band: bool = False, auto: bool = False, prototype: bool = False) -> None:
    start = time.perf_counter()
    h = derive(problem)
    print(f"order-2 derivation (second-order chain): {time.perf_counter() - start:.1f} s")
    E = [0.04, 0.02, 0.01] if quick else [0.04, 0.02, 0.01, 0.005]
    sweep(h, E, None if auto else 64, prototype or auto)
    if with_band:
        band(h, E)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, with_band="--band" in sys.argv, auto="--auto" in sys.argv,
         prototype="--prototype" in sys.argv)
