"""The |alpha_p| <= 2 band of the harmonic cable at Omega = 2 pi (and 3 pi): modal-energy growth across
alpha_p from the full PDE (growth_pde) beside the exact line chain's prediction (growth_theory), as
perturb.continuum.check.map_point measures them (reference output on 257 points), on t <= tmax/eps
(tmax = 1, not map_point's default 2: inside the band the line chain's solution occupies ~e^{2 lambda tau}
modes, lambda up to p pi/2, beyond what the reference output resolves at tau = 2; growth_pde, from a
finite-difference gradient on that output, is then a lower bound).

Run:  python benchmarks/resonance_band_map.py [2pi|3pi] [--eps 0.02] [--tmax 1] [--n 33]
Writes docs/figures/harmonic_NAME_alpha_map.png and prints the table.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from perturb import registry
from perturb.continuum.check import map_point


def main(argv: list[str]) -> None:
    tag = next((a for a in argv if a in ("2pi", "3pi")), "2pi")
    eps = float(argv[argv.index("--eps") + 1]) if "--eps" in argv else 0.02
    tmax = float(argv[argv.index("--tmax") + 1]) if "--tmax" in argv else 1.0
    n = int(argv[argv.index("--n") + 1]) if "--n" in argv else 33
    name = f"vertical_string_harmonic_{tag}"
    spec = registry.load(name, Path("."))
    rows = []
    for alpha in np.linspace(-4.0, 4.0, n):
        t0 = time.perf_counter()
        r = map_point(spec, eps, {"alpha": float(alpha)}, tmax=tmax, nxi=257)
        rows.append((alpha, r["growth_pde"], r["growth_theory"], r["error"]))
        print(f"alpha={alpha:+.2f} growth_pde={r['growth_pde']:.3f} growth_theory={r['growth_theory']:.3f} "
              f"error={r['error']:.3e} {time.perf_counter() - t0:.1f}s", flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    a = np.array(rows)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.semilogy(a[:, 0], a[:, 1], "o-", label="full PDE (growth_pde)")
    ax.semilogy(a[:, 0], a[:, 2], "s--", label="exact line chain (growth_theory)")
    ax.axvspan(-2, 2, color="0.9", label=r"band $|\alpha_p| \leq 2$")
    ax.set_xlabel(rf"$\alpha_{tag[0]}$")
    ax.set_ylabel(f"modal energy growth over t <= {tmax:g}/eps")
    ax.set_title(f"{name}: eps = {eps:g}")
    ax.legend()
    out = Path("docs/figures") / f"harmonic_{tag}_alpha_map.png"
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print("wrote", out)


if __name__ == "__main__":
    main(sys.argv[1:])
