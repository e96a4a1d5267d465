"""eps-sweeps of the Omega = 2 pi and 3 pi harmonic-string evaluators against the full PDE (issue 11):
inside the band (alpha_p = 1) and outside it (alpha_p = 3), mode-1 and multi-mode data.

Run:  python benchmarks/string_sweeps_resonances.py [2pi|3pi ...] [--band-tmax T] [--eps 0.04 0.02 0.01 0.005]

delta is set from the module's own alpha(beta, mu, delta) (linear in delta), so the cases are stated by
alpha_p, not by a typed formula.  Inside the band the exact solution occupies ~e^{2 lambda tau} modes,
lambda = p (pi beta/2) sqrt(1 - alpha_p^2/4) (2.7 at 2pi, 4.1 at 3pi for alpha_p = 1, against 1.4 at pi):
the first-order error grows like eps e^{2 lambda tau}, so the evaluator claims only the fixed slow-time
interval tau <= log(3)/(2 lambda) there (its validity_time: e^{2 lambda tau} <= 3).  The in-band sweeps run on
t <= T/eps with T = min over the sweep's eps of eps * validity_time (``perturb.verify.validity_tmax``; the
same for every eps: 0.202 at 2pi and 0.135 at 3pi), or on ``--band-tmax T`` to look past the claim.

Measured (``python benchmarks/string_sweeps_resonances.py 2pi 3pi``, eps = 0.04 ... 0.005, every reference
converged): 2pi in the band (T = 0.202) mode 1 1.001, multi-mode 0.976, outside (alpha_2 = 3, T = 1) 1.000,
0.996; 3pi in the band (T = 0.135) 1.033, 0.989, outside 0.932, 0.994.
2pi past the claim: ``--band-tmax 0.3``: 1.044, 0.861; ``0.5``: 0.935, 0.797; ``1``: 0.38, 0.26.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

import numpy as np

from perturb import registry
from perturb.verify import fit_slope, validity_tmax

DATA = {"mode 1": ([1.0], [0.0]), "multi-mode": ([1.0, 0.5], [0.0, 0.0, 2.0])}


def delta_for(module, alpha: float, beta: float = 1.0, mu: float = 1.0) -> float:
    """The detuning with module.alpha(beta, mu, delta) = alpha (alpha is linear in delta)."""
    f0, f1 = module.alpha(beta, mu, 0.0), module.alpha(beta, mu, 1.0)
    return float((alpha - f0) / (f1 - f0))


def main(argv: list[str]) -> None:
    names = [a for a in argv if not a.startswith("-") and a in ("2pi", "3pi")] or ["2pi"]
    eps_values = (0.04, 0.02, 0.01, 0.005)
    band_tmax = float(argv[argv.index("--band-tmax") + 1]) if "--band-tmax" in argv else None
    if "--eps" in argv:
        eps_values = tuple(float(v) for v in argv[argv.index("--eps") + 1:] if not v.startswith("-"))
    for tag in names:
        name = f"vertical_string_harmonic_{tag}"
        module = importlib.import_module(f"generated.{name}")
        problem = registry.load(name, Path("."))
        for alpha in (1.0, 3.0):
            params = {"beta": 1.0, "mu": 1.0, "delta": delta_for(module, alpha)}
            tmax = 1.0
            if abs(alpha) <= 2:   # the evaluator's own horizon unless --band-tmax says otherwise
                tmax = band_tmax or validity_tmax(problem, module, eps_values, {"params": params})
            for label, (a, b) in DATA.items():
                print(f"{name}: alpha = {alpha:g} (delta = {params['delta']:.6g}), {label}, t <= {tmax:.4g}/eps",
                      flush=True)
                errs = []
                for eps in eps_values:
                    t0 = time.perf_counter()
                    s = problem.sample(module, eps, params=params, a=a, b=b, tmax=tmax)
                    errs.append(s.error)
                    print(f"  eps={eps:<6} error={s.error:.4e} error/eps={s.error / eps:7.3f} "
                          f"ref_change={s.ref_change:.1e} {s.resolution} converged={s.converged} "
                          f"{time.perf_counter() - t0:.1f}s", flush=True)
                print(f"  fitted slope {fit_slope(np.array(eps_values), np.array(errs))[0]:.3f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
