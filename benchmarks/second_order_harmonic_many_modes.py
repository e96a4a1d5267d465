"""The harmonic string's O(eps^2) error on data in many modes: how small eps must be for the O(eps^2) regime.

    python benchmarks/second_order_harmonic_many_modes.py [K] [eps ...]     (default K = 32, eps 0.04 ... 0.0025)

alpha = 3 (beta = mu = 1, gamma = 0), data a_k = 1/k^2 in K modes (the README's benchmark data), b = 0: the
max error of ``generated.vertical_string_harmonic.u(..., order=1)`` and ``order=2`` on 161 times x 17 points
of xi on 0 <= t <= 1/eps against ``solve_string(paper_case_ii)`` at tol 1e-7 (its convergence change
printed), with err1/eps and err2/eps^2 (the README quotes the table).  The second-order coefficients grow
with the mode number (c_0(k) ~ k), so the expansion needs eps k small for the highest data mode as well as
eps small.  About 2 minutes (the references at the smallest eps dominate).
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # generated/ from the repo

import generated.vertical_string_harmonic as harmonic
from perturb.numerics.string import paper_case_ii, solve_string


def main(argv: list[str]) -> None:
    warnings.simplefilter("ignore")     # up to the validity time 1/eps
    K = int(argv[0]) if argv else 32
    epss = [float(e) for e in argv[1:]] or [0.04, 0.02, 0.01, 0.005, 0.0025]
    p = {"beta": 1.0, "mu": 1.0, "delta": (2 * np.pi * 3 - np.pi) / 4, "gamma": 0.0}
    a, b = 1.0 / np.arange(1, K + 1) ** 2, np.zeros(1)
    print(f"a_k = 1/k^2 in {K} modes, alpha = 3; max error on 161 x 17 points, 0 <= t <= 1/eps")
    print(f"{'eps':>7} {'err1':>10} {'err1/eps':>9} {'err2':>10} {'err2/eps^2':>11} {'eps K':>6}  reference")
    errs = []
    for eps in epss:
        t, xi = np.linspace(0, 1 / eps, 161), np.linspace(0, 1, 17)
        L, Ld, P = paper_case_ii(eps, **p)
        t0 = time.perf_counter()
        ref = solve_string(L, Ld, P, a, b, t, xi, tol=1e-7)
        seconds = time.perf_counter() - t0
        X, T = xi[None, :] * L(t)[:, None], t[:, None] + 0 * xi[None, :]
        e1, e2 = (float(np.max(np.abs(harmonic.u(X, T, eps=eps, a=a, b=b, order=o, **p) - ref.u))) for o in (1, 2))
        errs.append(e2)
        print(f"{eps:7.4f} {e1:10.3e} {e1 / eps:9.2f} {e2:10.3e} {e2 / eps**2:11.1f} {eps * K:6.2f}  "
              f"N = {ref.n}, change {ref.change:.1e}, {seconds:.1f} s", flush=True)
    if len(epss) > 2:
        slope = np.polyfit(np.log(epss[:4]), np.log(errs[:4]), 1)[0]
        print(f"order-2 slope fitted over eps = {epss[0]:g} ... {epss[min(3, len(epss) - 1)]:g}: {slope:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
