"""The clamped beam ``beam_clamped_damped`` against the full clamped beam PDE, and its CI fixture.

1. ``sweep``: eps = 0.04 ... 0.005 (the spec's sample defaults, eta = 0.1) against the spec check's
   reference (``clamped_reference``: Galerkin on the evaluator's clamped modes with the full tension,
   exact in time, tol 1e-8): errors, reference change, fitted slope.
2. ``convergence``: at eps = 0.04 and 0.005, the modal reference's K changes, and the independent
   Legendre-Galerkin solver (``solve_beam(bc='clamped')``, tol 1e-5, K = 18) against it; at K = 41 and
   62 that solver drifts away (its polynomial eigenproblem's condition grows like eta N^8 and limits the
   low frequencies, which t = 1/eps amplifies) -- printed too; on 0 <= t <= 5, the exact-in-time solution against
   DOP853 at rtol 1e-10 (the tension perturbed by 1e-14 sin t so that the integrator runs); the
   evaluator's Gauss-Legendre change between its two node counts.
3. ``fixture``: the references at every eps on the sample grid (241 x 17) to
   ``tests/data/beam_clamped_damped_reference.npz`` (the CI test reads them).

Needs the generated module: ``perturb regen beam_clamped_damped``.
Run: ``python benchmarks/beam_clamped.py [sweep|convergence|fixture]`` (all three by default; seconds).
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
FIXTURE = ROOT / "tests" / "data" / "beam_clamped_damped_reference.npz"
EPS = (0.04, 0.02, 0.01, 0.005)


def _load():
    spec = importlib.import_module("derivations.beam_clamped_damped").problem
    mod = importlib.import_module("generated.beam_clamped_damped")
    return spec, mod, spec._split_opts({})


def sweep() -> float:
    spec, mod, _ = _load()
    print(f"beam_clamped_damped: sample defaults {spec.sample_defaults}")
    print(f"{'eps':>7} {'error':>11} {'error/eps':>10} {'ref change':>11} {'resolution':>10} {'time s':>7}")
    errs = []
    for e in EPS:
        t0 = time.perf_counter()
        s = spec.sample(mod, e)
        errs.append(s.error)
        print(f"{e:7.3f} {s.error:11.4e} {s.error / e:10.3f} {s.ref_change:11.2e} {s.resolution:>10} "
              f"{time.perf_counter() - t0:7.1f}", flush=True)
    slope = float(np.polyfit(np.log(EPS), np.log(errs), 1)[0])
    print(f"fitted slope {slope:.3f} (expected 1, band [0.8, 1.2])  {'OK' if 0.8 <= slope <= 1.2 else 'FAIL'}\n")
    return slope


def convergence() -> None:
    from perturb.continuum.beam_reference import clamped_reference, reference_beam
    from perturb.numerics.beam import solve_beam
    spec, mod, opts = _load()
    p, a, b = opts["params"], opts["a"], opts["b"]
    for e in (EPS[0], EPS[-1]):
        r = reference_beam(spec, p, e)
        t, xi = np.linspace(0.0, 1.0 / e, 241), np.linspace(0.0, 1.0, 17)
        ref = clamped_reference(mod, r, e, p, a, b, t, xi, tol=1e-8)
        err = float(np.max(np.abs(mod.u(xi[None, :], t[:, None], eps=e, a=a, b=b, **p) - ref.u)))
        hist = ", ".join(f"K={k}: {c:.1e}" for k, c in ref.history)
        print(f"eps = {e}: modal reference, relative K changes {hist}; first-order error {err:.3e}")
        leg = clamped_reference(mod, r, e, p, a, b, t, xi, tol=1e-5, method="legendre")
        diff = float(np.max(np.abs(leg.u - ref.u)))
        print(f"eps = {e}: independent Legendre-Galerkin (K = {leg.n}, reported change {leg.change:.1e}) against "
              f"the modal reference: {diff:.2e} = {diff / err:.2%} of the first-order error")
        for start in (27, 41):   # tol = 1: the Legendre solve at the next K (41, 62) after one comparison
            fine = clamped_reference(mod, r, e, p, a, b, t, xi, tol=1.0, modes=start, method="legendre")
            print(f"    Legendre-Galerkin at K = {fine.n}: {np.max(np.abs(fine.u - ref.u)):.2e} from the modal "
                  "reference (its polynomial eigenproblem loses the low frequencies as K grows)")
    e = EPS[0]
    r = reference_beam(spec, p, e)
    t, xi = np.linspace(0.0, 5.0, 51), np.linspace(0.0, 1.0, 17)
    exact = clamped_reference(mod, r, e, p, a, b, t, xi, tol=1e-7, method="legendre")

    def tension(z, tt):
        return r["tension"](z, tt) * (1 + 1e-14 * np.sin(tt))

    K = max(len(a), len(b))

    def data(c):
        c = np.concatenate([c, np.zeros(K - len(c))])
        return lambda z: c @ mod.modes(np.clip(z, 0, 1), eps=e, count=K, **p)[2]

    dop = solve_beam(r["length"], r["length_rate"], r["length_accel"], tension, r["eta"], data(np.array(a)),
                     data(np.array(b)), t, xi, bc="clamped", damping=r["damping"], tol=1.0, rtol=1e-10,
                     modes=exact.n)
    print(f"t <= 5, eps = {e}: Legendre-Galerkin exact in time (K = {exact.n}) vs DOP853 rtol 1e-10 (K = {dop.n}: "
          f"the difference includes that K change): max difference {np.max(np.abs(exact.u - dop.u)):.2e}")
    tb = mod._modes_model.table(8, e, p)
    print(f"evaluator: {tb['nodes']} Gauss-Legendre nodes, change against {tb['nodes'] - 32}: "
          f"{tb['quadrature_change']:.1e}\n")


def fixture() -> None:
    from perturb.continuum.beam_reference import clamped_reference, reference_beam
    spec, mod, opts = _load()
    names = sorted(opts["params"])
    out = {"names": np.array(names), "values": np.array([opts["params"][n] for n in names]),
           "a": np.asarray(opts["a"]), "b": np.asarray(opts["b"]), "eps": np.asarray(EPS)}
    for e in EPS:
        r = reference_beam(spec, opts["params"], e)
        t, xi = np.linspace(0.0, 1.0 / e, 241), np.linspace(0.0, 1.0, 17)
        ref = clamped_reference(mod, r, e, opts["params"], opts["a"], opts["b"], t, xi, tol=1e-8)
        out[f"u_{e}"], out[f"change_{e}"] = ref.u, np.asarray(ref.change)
        print(f"fixture eps = {e}: K = {ref.n}, change {ref.change:.2e}", flush=True)
    np.savez_compressed(FIXTURE, **out)
    print(f"wrote {FIXTURE.relative_to(ROOT)}")


if __name__ == "__main__":
    which = sys.argv[1:] or ["sweep", "convergence", "fixture"]
    for w in which:
        {"sweep": sweep, "convergence": convergence, "fixture": fixture}[w]()
