"""eps-sweeps of multi-dof steady states against the full ODE, beyond the fast cases of
tests/test_oscillators_sweeps_multidof.py: more eps values, longer intervals t in [0, T/eps], other
parameter points, and the 1:3 modes at second order.

* order 1 (perturb/oscillators/locked.py): the first-order motion built from the steady-state outputs
  alone (the 1:2 saturation branch; the 1:3 in-phase/anti-phase modes at the detuning on the mode,
  with the mode frequency), against the full ODE from the prediction's x(0), x'(0);
* the transverse instability of internal_resonance_12's single mode x2 above its onset: the growth rate
  of x1 in the full ODE against sqrt(-det) of transverse_stability_2 (error O(eps));
* the saturation phenomenon of the forced 1:2 pair in long full-ODE runs from rest: x2 saturates at
  a2* = transverse_onset_2 above the onset forcing, and follows the single mode below it;
* order 2 (1:3 modes): the generated x(t) (x_0 + eps x_1, slow flow integrated) started on the mode at
  the order-2 detuning sigma(a1, a2, eps) of mode_<tag>; the slow flow stays locked there (printed:
  its amplitude drift and its phase rate against (omega - 1)/eps from mode_<tag>), and the error falls
  like eps^2.

Run:  python benchmarks/multidof_sweeps.py [--no-order2] [--no-long]
(about 4 CPU minutes; --no-long skips the long saturation runs, --no-order2 the order-2 derivation)
"""

from __future__ import annotations

import sys
import time

import numpy as np
import sympy as sp

from perturb.oscillators import Oscillators, locked, sampling
from perturb.oscillators.reference import load
from perturb.verify import run_sweep

t, eps = sp.symbols("t epsilon", positive=True)
x1, x2 = sp.Function("x1"), sp.Function("x2")
alpha, c, sigma, mu1, mu2, al1, al2, F, sigma2 = sp.symbols(
    "alpha c sigma mu1 mu2 alpha1 alpha2 F sigma2", real=True)
w2, Om = sp.symbols("omega2 Omega", positive=True)
EPS = (0.1, 0.05, 0.025, 0.0125, 0.00625)


def forced():
    return Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (2 * mu1 * x1(t).diff(t) + al1 * x1(t) * x2(t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (2 * mu2 * x2(t).diff(t) + al2 * x1(t) ** 2
                                                            - F * sp.cos(Om * t))],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="forced_one_to_two",
        parameters={mu1: ("damping 1", 0.1), mu2: ("damping 2", 0.1), al1: ("coupling 1", 1.0),
                    al2: ("coupling 2", 1.0), F: ("forcing", 1.0), sigma: ("internal detuning", 0.0),
                    sigma2: ("external detuning", 0.1)},
        detuning={w2: 2 + eps * sigma, Om: 2 + eps * sigma2})


def one_to_three():
    return Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (alpha * x1(t) ** 3 + c * x1(t) ** 2 * x2(t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (alpha * x2(t) ** 3 + c * x1(t) ** 3 / 3)],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="one_to_three",
        parameters={alpha: ("cubic stiffness", 1.0), c: ("coupling", 1.0), sigma: ("detuning", 0.0)},
        detuning={w2: 3 + eps * sigma})


def _row(label: str, sweep, seconds: float) -> None:
    errs = " ".join(f"{s.error:.2e}" for s in sweep.samples)
    conv = all(s.converged for s in sweep.samples)
    print(f"{label:<52} slope {sweep.slope:6.3f}  converged {conv}  errors {errs}  ({seconds:.1f} s)")


def saturation(tmax: float, vals: dict) -> None:
    p = forced()
    res = p.run()
    mod = load(p, ir=p.derive())
    for amps, gam in sampling.branch_points(res, mod, vals):
        J = sampling.branch_jacobian(res, mod, amps, gam, vals)
        stable = max(np.linalg.eigvals(J).real) < 0
        t0 = time.perf_counter()
        sw = run_sweep(lambda e, amps=amps, gam=gam: locked.sample(res, amps, gam, vals, e, tmax=tmax),
                       EPS, expected=1.0)
        a1, a2 = (amps[a] for a in res.modulation.a)
        _row(f"1:2 saturation a1={a1:.3f} a2={a2:.3f} "
             f"{'stable' if stable else 'unstable'} T={tmax:g}", sw, time.perf_counter() - t0)


def modes_order1(tmax: float) -> None:
    p = one_to_three()
    res = p.run()
    mod = load(p, ir=p.derive())
    for cm in res.steady.coupled_modes:
        tag = "in_phase" if cm.gamma0 == 0 else "anti_phase"
        t0 = time.perf_counter()
        sw = run_sweep(lambda e, cm=cm: sampling.mode_sample(res, mod, cm.gamma0, (0.9, 0.4),
                                                              {alpha: 1.0, c: 1.0}, e, tmax=tmax),
                       EPS, expected=1.0)
        _row(f"1:3 {tag} a1=0.9 a2=0.4 order 1 T={tmax:g}", sw, time.perf_counter() - t0)


def modes_order2() -> None:
    t0 = time.perf_counter()
    p = one_to_three()
    res = p.run(2)
    mod = load(p, 2, ir=p.derive(2))
    print(f"1:3 at order 2 derived and loaded in {time.perf_counter() - t0:.1f} s")
    A1, A2 = 0.9, 0.4
    for cm in res.steady.coupled_modes:
        tag = "in_phase" if cm.gamma0 == 0 else "anti_phase"
        drift = []

        def one(e, tag=tag, cm=cm, drift=drift):
            s_mode, omega = getattr(mod, f"mode_{tag}")(A1, A2, eps=e, alpha=1.0, c=1.0)
            kw = {"alpha": 1.0, "c": 1.0, "sigma": float(s_mode), "a1_0": A1, "a2_0": A2, "beta1_0": 0.0,
                  "beta2_0": float(cm.gamma0)}
            a1, a2, b1, _b2 = mod.amplitudes([0.0, 1.0], eps=e, **kw)
            drift.append((max(abs(a1[1] - A1), abs(a2[1] - A2)), abs(b1[1] - (float(omega) - 1.0) / e)))
            return p.sample(mod, e, order=2, **kw)
        t1 = time.perf_counter()
        sw = run_sweep(one, EPS, expected=2.0)
        _row(f"1:3 {tag} a1=0.9 a2=0.4 order 2 T=1", sw, time.perf_counter() - t1)
        print(f"    slow flow on the mode over tau in [0, 1]: max amplitude drift {max(d[0] for d in drift):.1e}, "
              f"max |beta1(1) - (omega - 1)/eps| {max(d[1] for d in drift):.1e}")


def transverse_growth() -> None:
    """internal_resonance_12, x2 alone at a2 = 1.3 above the onset: the x1 growth rate of the full ODE
    (started along the unstable eigenvector of transverse_matrix_2, tau in [0, 20]) against sqrt(-det)."""
    import runpy
    from pathlib import Path

    from perturb.oscillators.reference import evaluator

    p = runpy.run_path(str(Path(__file__).resolve().parents[1] / "derivations" / "internal_resonance_12.py"))["problem"]
    mod = evaluator(p)
    vals = {"omega_1": 1.0, "alpha_1": 1.0, "alpha_2": 1.0, "sigma": 0.5}
    a2 = 1.3
    lam = float(np.sqrt(-mod.transverse_stability_2(a2, eps=0.05, **vals)[1]))
    es, errs = (0.04, 0.02, 0.01, 0.005), []
    t0 = time.perf_counter()
    for e in es:
        rates = [sampling.transverse_growth(p, mod, vals, a2, e, tau_end=20.0, rtol=rtol, points=4001)
                 for rtol in (1e-10, 1e-11)]
        errs.append(abs(rates[0] - lam))
        print(f"    eps={e:<6g} rate {rates[0]:.6f} (rtol/10: change {abs(rates[1] - rates[0]):.1e}) "
              f"lambda {lam:.6f} error {errs[-1]:.2e}")
    slope = np.polyfit(np.log(es), np.log(errs), 1)[0]
    print(f"{'1:2 free, x2 alone a2=1.3, x1 growth rate vs sqrt(-det)':<52} slope {slope:6.3f}  "
          f"({time.perf_counter() - t0:.1f} s)")


def saturation_phenomenon() -> None:
    """The forced 1:2 pair in the full ODE from rest, long run (tau in [0, 150]): above the onset forcing
    F* (the single-mode response reaching a2* = transverse_onset_2) x2 saturates at a2* and x1 takes
    the energy; below it x1 dies out and x2 follows the single-mode response.  The long-time max |x2|
    against a2* (above) and the single-mode amplitude (below), as eps -> 0."""
    from scipy.integrate import solve_ivp

    from perturb.oscillators.reference import full_rhs

    p = forced()
    res = p.run()
    mod = load(p, ir=p.derive())
    vals = {"mu1": 0.1, "mu2": 0.1, "alpha1": 1.0, "alpha2": 1.0, "sigma": 0.0, "sigma2": 0.1}
    astar = float(mod.transverse_onset_2(eps=0.05, **vals))
    fstar, _gamma = sampling.single_mode_forcing(res, astar, vals)
    print(f"    onset: a2* = {astar:.6f}, F* = {fstar:.6f}")
    for fac in (0.8, 2.0):
        f_ = fac * fstar
        want = astar if fac > 1 else fac * astar           # the single-mode response is linear in F
        errs, es, a1s = [], (0.04, 0.02, 0.01), []
        t0 = time.perf_counter()
        for e in es:
            fun = full_rhs(p, {sp.Symbol(k, real=True): v for k, v in vals.items()} | {F: f_, eps: e})
            T = 150.0 / e
            tt = np.linspace(T - 10.0, T, 2001)
            sol = solve_ivp(fun, (0.0, T), [0.01, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12,
                            dense_output=True)
            y = sol.sol(tt)
            errs.append(abs(np.max(np.abs(y[1])) - want))
            a1s.append(np.max(np.abs(y[0])))
        slope = np.polyfit(np.log(es), np.log(errs), 1)[0]
        print(f"{f'1:2 forced F = {fac:g} F*: max|x2| vs ' + ('a2*' if fac > 1 else 'single mode'):<52} "
              f"slope {slope:6.3f}  errors {' '.join(f'{x:.2e}' for x in errs)}  max|x1| "
              f"{' '.join(f'{x:.2e}' for x in a1s)}  ({time.perf_counter() - t0:.1f} s)")


def main(argv: list[str]) -> None:
    for tmax in (1.0, 3.0):
        saturation(tmax, {mu1: 0.1, mu2: 0.1, al1: 1.0, al2: 1.0, F: 1.0, sigma: 0.0, sigma2: 0.1})
    saturation(1.0, {mu1: 0.05, mu2: 0.2, al1: 1.0, al2: 0.5, F: 2.0, sigma: 0.3, sigma2: -0.2})
    for tmax in (1.0, 3.0):
        modes_order1(tmax)
    transverse_growth()
    if "--no-long" not in argv:
        saturation_phenomenon()
    if "--no-order2" not in argv:
        modes_order2()


if __name__ == "__main__":
    main(sys.argv[1:])
