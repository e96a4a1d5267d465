"""eps-sweeps of the vertical-string evaluators against the full PDE (the cases of tests/test_string_verify.py,
optionally with more eps values and finer output grids).

Run:  python benchmarks/string_sweeps.py [--fine]
"""

from __future__ import annotations

import sys
import time

import numpy as np

import generated.vertical_string_harmonic as harmonic
import generated.vertical_string_linear as linear
from derivations.vertical_string_harmonic import problem as harmonic_problem
from derivations.vertical_string_linear import problem as linear_problem
from perturb.verify import fit_slope

CASES = [
    ("linear, extending, mode 1", linear_problem, linear, {"v": 1.0, "mu": 1.0, "l0": 0.5}, [1.0], [0.0]),
    ("linear, retracting, multimode", linear_problem, linear, {"v": -0.5, "mu": 2.0, "l0": 1.0}, [1.0, 0.0, 0.4], [0.0, 1.0]),
    ("harmonic, alpha=0.5 (inside), mode 1", harmonic_problem, harmonic, {"beta": 1.0, "mu": 1.0, "delta": 0.0}, [1.0], [0.0]),
    ("harmonic, alpha=2.41 (outside), mode 1", harmonic_problem, harmonic, {"beta": 1.0, "mu": 1.0, "delta": 3.0}, [1.0], [0.0]),
    ("harmonic, alpha=0.5, multimode, gamma=1.5", harmonic_problem, harmonic,
     {"beta": 1.0, "mu": 1.0, "delta": 0.0, "gamma": 1.5}, [1.0, 0.5], [0.0, 0.0, 2.0]),
    ("harmonic, alpha=2.41, multimode, gamma=1.5", harmonic_problem, harmonic,
     {"beta": 1.0, "mu": 1.0, "delta": 3.0, "gamma": 1.5}, [1.0, 0.5], [0.0, 0.0, 2.0]),
]


def main(argv: list[str]) -> None:
    fine = "--fine" in argv
    eps_values = (0.04, 0.028, 0.02, 0.014, 0.01, 0.007, 0.005) if fine else (0.04, 0.02, 0.01, 0.005)
    opts = {"nt": 601, "nxi": 33} if fine else {}
    for label, problem, module, params, a, b in CASES:
        print(label)
        errs = []
        for eps in eps_values:
            t0 = time.perf_counter()
            first = {"order": 1} if module is harmonic else {}    # the harmonic cases include the band
            s = problem.sample(module, eps, params=params, a=a, b=b, **opts, **first)
            errs.append(s.error)
            print(f"  eps={eps:<6} error={s.error:.4e} error/eps={s.error / eps:7.3f} ref_change={s.ref_change:.1e} "
                  f"{s.resolution} converged={s.converged} {time.perf_counter() - t0:.1f}s", flush=True)
        print(f"  fitted slope {fit_slope(np.array(eps_values), np.array(errs))[0]:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
