"""Full-ODE eps-sweeps of predicted multi-dof steady states (perturb/oscillators/locked.py).

The prediction is built from the steady-state outputs alone (amplitudes, locked phases, mode frequency
and detuning from the generated evaluator; no slow flow integrated): x_j = a_j cos(omega_j t +
beta_j(eps t)).  The full ODE is started from the prediction's x(0), x'(0) and solved with a reference
that proves its own convergence; the maximum error on t in [0, 1/eps] must fall like eps (first order).
A wrong steady state (an O(1) error in a locked amplitude or phase, or an O(eps) error in a frequency,
which accumulates to O(1) over t ~ 1/eps) would not.

(a) The 1:2 saturation branch of the forced pair (Nayfeh & Mook sec. 6.5): a2 = 2 sqrt(4 mu1^2 +
    sigma2^2)/alpha1 whatever F, a1 from the branch's a1^2.
(b) The phase-locked in-phase and anti-phase modes of the 1:3 pair, at the detuning sigma(a1, a2) on
    the mode and its frequency omega.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import sympy as sp

from perturb.oscillators import Oscillators, locked, sampling
from perturb.oscillators.reference import load
from perturb.verify import run_sweep

EPS = (0.1, 0.05, 0.025, 0.0125)
t, eps = sp.symbols("t epsilon", positive=True)
x1, x2 = sp.Function("x1"), sp.Function("x2")
alpha, c, sigma, mu1, mu2, al1, al2, F, sigma2 = sp.symbols(
    "alpha c sigma mu1 mu2 alpha1 alpha2 F sigma2", real=True)
w2, Om = sp.symbols("omega2 Omega", positive=True)


@cache
def forced():
    p = Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (2 * mu1 * x1(t).diff(t) + al1 * x1(t) * x2(t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (2 * mu2 * x2(t).diff(t) + al2 * x1(t) ** 2
                                                            - F * sp.cos(Om * t))],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="forced_one_to_two",
        parameters={mu1: ("damping 1", 0.1), mu2: ("damping 2", 0.1), al1: ("coupling 1", 1.0),
                    al2: ("coupling 2", 1.0), F: ("forcing", 1.0), sigma: ("internal detuning", 0.0),
                    sigma2: ("external detuning", 0.1)},
        detuning={w2: 2 + eps * sigma, Om: 2 + eps * sigma2})
    return p, p.run(), load(p, ir=p.derive())


@cache
def one_to_three():
    p = Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (alpha * x1(t) ** 3 + c * x1(t) ** 2 * x2(t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (alpha * x2(t) ** 3 + c * x1(t) ** 3 / 3)],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="one_to_three",
        parameters={alpha: ("cubic stiffness", 1.0), c: ("coupling", 1.0), sigma: ("detuning", 0.0)},
        detuning={w2: 3 + eps * sigma})
    return p, p.run(), load(p, ir=p.derive())


def test_saturation_branch_sweep_against_full_ode():
    _p, res, mod = forced()
    vals = {mu1: 0.1, mu2: 0.1, al1: 1.0, al2: 1.0, F: 1.0, sigma: 0.0, sigma2: 0.1}
    amps, gam = sampling.stable_branch_point(res, mod, vals)
    a1, a2 = res.modulation.a
    assert abs(amps[a2] - 2 * np.sqrt(4 * 0.01 + 0.01)) < 1e-14          # saturated, the textbook value
    # the generated slow flow started there stays there: it is the state the prediction describes
    beta = locked.phases(res, gam, {})
    b0 = {b: float(v.xreplace({res.modulation.tau: 0})) for b, v in beta.items()}
    kw = {str(k): v for k, v in vals.items()}
    out = mod.amplitudes([0.0, 1.0], eps=0.05, a1_0=amps[a1], a2_0=amps[a2],
                         **{f"beta{j + 1}_0": b0[b] for j, b in enumerate(res.modulation.beta)}, **kw)
    assert abs(out[0][1] - amps[a1]) < 1e-8 and abs(out[1][1] - amps[a2]) < 1e-8
    sweep = run_sweep(lambda e: locked.sample(res, amps, gam, vals, e), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 0.8 <= sweep.slope <= 1.2, (sweep.slope, [s.error for s in sweep.samples])


def _mode_sample(tag: str, e: float, drop_shift: bool = False):
    """The 1:3 mode ``tag`` at a1 = 0.9, a2 = 0.4 (:func:`perturb.oscillators.sampling.mode_sample`)."""
    _p, res, mod = one_to_three()
    return sampling.mode_sample(res, mod, sp.Integer(0) if tag == "in_phase" else sp.pi, (0.9, 0.4),
                                {alpha: 1.0, c: 1.0}, e, drop_shift=drop_shift)


@pytest.mark.parametrize("tag", ["in_phase", "anti_phase"])
def test_one_to_three_mode_sweep_against_full_ode(tag):
    sweep = run_sweep(lambda e: _mode_sample(tag, e), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 0.8 <= sweep.slope <= 1.2, (sweep.slope, [s.error for s in sweep.samples])


def test_the_sweep_rejects_a_wrong_mode_frequency():
    """Without the O(eps) frequency correction the phase drifts by O(1) over t ~ 1/eps: no convergence."""
    sweep = run_sweep(lambda e: _mode_sample("in_phase", e, drop_shift=True), (0.05, 0.0125), expected=1.0)
    assert sweep.slope < 0.3 and min(s.error for s in sweep.samples) > 0.1, sweep.slope


def test_transverse_instability_against_full_ode():
    """internal_resonance_12 above the onset a2* = 2 omega1 |sigma|/|alpha1|: in the full ODE x1 grows
    out of the single mode x2 = a2 at the transverse eigenvalue sqrt(-det) (in tau = eps t), with an
    error that falls like eps (the derivation is first order); the reference rate is converged (rtol
    1e-10 against 1e-11 changes it far less than the error)."""
    import runpy
    from pathlib import Path

    from perturb.oscillators.reference import evaluator

    p = runpy.run_path(str(Path(__file__).resolve().parents[1] / "derivations" / "internal_resonance_12.py"))["problem"]
    mod = evaluator(p)
    vals = {"omega_1": 1.0, "alpha_1": 1.0, "alpha_2": 1.0, "sigma": 0.5}
    a2 = 1.3
    assert a2 > mod.transverse_onset_2(eps=0.05, **vals)
    lam = float(np.sqrt(-mod.transverse_stability_2(a2, eps=0.05, **vals)[1]))
    es, errs = (0.04, 0.02), []
    for e in es:
        rate = sampling.transverse_growth(p, mod, vals, a2, e, tau_end=10.0, rtol=1e-10)
        finer = sampling.transverse_growth(p, mod, vals, a2, e, tau_end=10.0, rtol=1e-11)
        errs.append(abs(rate - lam))
        assert abs(finer - rate) < 0.1 * errs[-1], (e, rate, finer)
    slope = np.polyfit(np.log(es), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2 and errs[-1] < 1e-3, (slope, errs, lam)
