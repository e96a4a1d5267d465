"""The linear string (case i) to O(eps^2) against the full PDE: eps-sweeps of order 1 and 2, reference proof.

    python benchmarks/second_order_string.py [--quick]

For each case: the max error on 0 <= t <= 1/eps (241 times x 33 points of xi = x/l(t)) of the first- and
second-order approximations (perturb.continuum.second_order.evaluator, built from the engine's records)
against perturb.numerics.string.solve_string (tol 1e-7), the fitted log-log slopes, the ratio
err2/err1 at eps = 0.01, and at eps = 0.005 the change of the reference when its tolerance is tightened
to 1e-9 (the proof that the reference converged far below the O(eps^2) error).  Also the derivation time.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from derivations.vertical_string_linear import problem
from perturb.continuum.second_order import derive, evaluator
from perturb.numerics.string import paper_case_i, solve_string

CASES = (
    ("extending, mode 1", {"v": 1.0, "mu": 1.0, "l0": 0.5}, [1.0], [0.0]),
    ("retracting, multi-mode, b != 0", {"v": -0.25, "mu": 1.0, "l0": 0.5}, [1.0, 0.0, 0.4], [0.0, 1.0]),
    ("retracting to l0/5, multi-mode", {"v": -0.8, "mu": 1.0, "l0": 1.0}, [1.0, 0.0, 0.4], [0.0, 1.0]),
)


def main(quick: bool = False) -> None:
    start = time.perf_counter()
    so = derive(problem)
    print(f"order-2 derivation: {time.perf_counter() - start:.1f} s")
    E = [0.04, 0.02, 0.01] if quick else [0.04, 0.02, 0.01, 0.005]
    for label, vals, a, b in CASES:
        u = evaluator(problem, so, vals, a, b)
        errs: dict[int, list[float]] = {1: [], 2: []}
        for eps in E:
            L, Ld, P = paper_case_i(eps, **vals)
            t = np.linspace(0, 1 / eps, 241)
            xi = np.linspace(0, 1, 33)
            ref = solve_string(L, Ld, P, a, b, t, xi, tol=1e-7)
            x = xi[None, :] * L(t)[:, None]
            for o in (1, 2):
                errs[o].append(float(np.max(np.abs(u(x, t[:, None], eps, order=o) - ref.u))))
            line = f"  eps={eps:<6} err1={errs[1][-1]:.3e} err2={errs[2][-1]:.3e} n={ref.n}"
            if eps == 0.005:
                fine = solve_string(L, Ld, P, a, b, t, xi, tol=1e-9)
                line += f" |ref(tol 1e-7) - ref(tol 1e-9)| = {float(np.max(np.abs(ref.u - fine.u))):.1e}"
            print(line if E.index(eps) else f"{label} {vals} a={a} b={b}\n{line}")
        s1, s2 = (np.polyfit(np.log(E), np.log(errs[o]), 1)[0] for o in (1, 2))
        print(f"  slopes: order 1 {s1:.3f}, order 2 {s2:.3f}; err2/err1 at eps=0.01: {errs[2][2] / errs[1][2]:.4f}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
