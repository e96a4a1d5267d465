"""The beam specs against the full beam PDE: eps-sweeps with fitted slopes, and the CI fixture.

1. ``beam_pinned_damped`` (O(1) stiffness eta = 0.1, fixed length, damping): eps = 0.04 ... 0.005, the
   reference exact in time (sine-Galerkin, tol 1e-5), errors, reference change, slope.
2. ``beam_pinned_linear`` (small stiffness eps*eta, eta = 0.02, lengthening cable l0 = 0.5, v = 1):
   eps = 0.04 ... 0.005, the reference integrated by DOP853 (tol 1e-4: below 1% of the errors), slope.
   Its references at eps = 0.04 and 0.02 are written to ``tests/data/beam_pinned_linear_reference.npz``
   (the CI test compares the generated evaluator with them instead of solving for a minute).

Needs the generated modules: ``perturb regen beam_pinned_damped beam_pinned_linear``.
Run: ``python benchmarks/beam_sweeps.py [damped|linear|fixture]`` (all three by default; the linear
sweep takes a few minutes on 2 cores).
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).resolve().parents[1] / "tests" / "data" / "beam_pinned_linear_reference.npz"
FIXTURE_EPS = (0.04, 0.02)


def sweep(name: str, eps: tuple[float, ...]) -> float:
    spec = importlib.import_module(f"derivations.{name}").problem
    mod = importlib.import_module(f"generated.{name}")
    print(f"{name}: sample defaults {spec.sample_defaults}")
    print(f"{'eps':>7} {'error':>11} {'error/eps':>10} {'ref change':>11} {'resolution':>10} {'time s':>7}")
    errs = []
    for e in eps:
        t0 = time.perf_counter()
        s = spec.sample(mod, e)
        errs.append(s.error)
        print(f"{e:7.3f} {s.error:11.4e} {s.error / e:10.3f} {s.ref_change:11.2e} {s.resolution:>10} "
              f"{time.perf_counter() - t0:7.1f}", flush=True)
    slope = float(np.polyfit(np.log(eps), np.log(errs), 1)[0])
    print(f"fitted slope {slope:.3f} (expected 1, band [0.8, 1.2])  {'OK' if 0.8 <= slope <= 1.2 else 'FAIL'}\n")
    return slope


def fixture() -> None:
    """The references of ``beam_pinned_linear`` at FIXTURE_EPS on the sample grid (241 x 17)."""
    from perturb.continuum.beam_reference import reference_beam
    from perturb.numerics.beam import solve_beam_sine
    spec = importlib.import_module("derivations.beam_pinned_linear").problem
    opts = spec._split_opts({})
    names = sorted(opts["params"])
    out = {"names": np.array(names), "values": np.array([opts["params"][n] for n in names]),
           "a": np.asarray(opts["a"]),
           "b": np.asarray(opts["b"]), "eps": np.asarray(FIXTURE_EPS)}
    for e in FIXTURE_EPS:
        r = reference_beam(spec, opts["params"], e)
        t, xi = np.linspace(0.0, 1.0 / e, 241), np.linspace(0.0, 1.0, 17)
        ref = solve_beam_sine(r["length"], r["length_rate"], r["length_accel"], r["tension"], r["eta"],
                              opts["a"], opts["b"], t, xi, damping=r["damping"], tol=1e-4, rtol=1e-8)
        out[f"u_{e}"], out[f"change_{e}"] = ref.u, np.asarray(ref.change)
        print(f"fixture eps = {e}: N = {ref.n}, change {ref.change:.2e}", flush=True)
    np.savez_compressed(FIXTURE, **out)
    print(f"wrote {FIXTURE}")


def main(which: list[str]) -> None:
    which = which or ["damped", "linear", "fixture"]
    if "damped" in which:
        sweep("beam_pinned_damped", (0.04, 0.02, 0.01, 0.005))
    if "linear" in which:
        sweep("beam_pinned_linear", (0.04, 0.02, 0.01, 0.005))
    if "fixture" in which:
        fixture()


if __name__ == "__main__":
    main(sys.argv[1:])
