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

from perturb.oscillators import Oscillators, locked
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


def _saturated_state(res, mod, vals: dict) -> tuple[dict, dict]:
    """The stable point of the saturation branch: a2, a1 from the generated coupled_branch, the phases
    from the branch's (sin, cos) of each gamma (the engine's record), stability from the generated
    polar jacobian (all four eigenvalues in the left half-plane)."""
    m = res.modulation
    a1, a2 = m.a
    (cb,) = res.steady.coupled_branches
    kw = {str(k): v for k, v in vals.items()}
    with np.errstate(invalid="ignore"):
        fixed, *sq = mod.coupled_branch(eps=0.05, **kw)
    (g1, s1, c1), (g2, s2, c2) = cb.phase_sin_cos
    for r in sorted((float(s) for s in sq if np.isfinite(s) and s > 0), reverse=True):
        point = vals | {a1: np.sqrt(r), a2: float(fixed)}
        gv1 = float(np.arctan2(float(s1.xreplace(point)), float(c1.xreplace(point))))
        first = {sp.sin(g1): np.sin(gv1), sp.cos(g1): np.cos(gv1)}
        gv2 = float(np.arctan2(float(s2.xreplace(point).xreplace(first)), float(c2.xreplace(point).xreplace(first))))
        gam = {g1: gv1, g2: gv2}
        args = [np.sqrt(r), float(fixed)] + [gam[g] for g in m.gammas]
        J = np.asarray(mod.jacobian(*args, eps=0.05, **kw), dtype=float)
        if max(np.linalg.eigvals(J).real) < 0:
            return {a1: np.sqrt(r), a2: float(fixed)}, gam
    raise AssertionError(f"no stable point on the saturation branch for {vals}")


def test_saturation_branch_sweep_against_full_ode():
    _p, res, mod = forced()
    vals = {mu1: 0.1, mu2: 0.1, al1: 1.0, al2: 1.0, F: 1.0, sigma: 0.0, sigma2: 0.1}
    amps, gam = _saturated_state(res, mod, vals)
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
    """The 1:3 mode ``tag`` at a1 = 0.9, a2 = 0.4: the detuning on the mode and its frequency from the
    generated mode_<tag>; beta_1' = (omega - 1)/eps (or 0 with ``drop_shift``: the wrong frequency)."""
    _p, res, mod = one_to_three()
    m = res.modulation
    (cm,) = [cm for cm in res.steady.coupled_modes if (cm.gamma0 == 0) == (tag == "in_phase")]
    A1, A2 = 0.9, 0.4
    s_mode, omega = getattr(mod, f"mode_{tag}")(A1, A2, eps=e, alpha=1.0, c=1.0)
    rate = 0.0 if drop_shift else (float(omega) - 1.0) / e
    return locked.sample(res, {m.a[0]: A1, m.a[1]: A2}, {m.gammas[0]: float(cm.gamma0)},
                         {alpha: 1.0, c: 1.0, sigma: float(s_mode)}, e, rates={m.beta[0]: rate})


@pytest.mark.parametrize("tag", ["in_phase", "anti_phase"])
def test_one_to_three_mode_sweep_against_full_ode(tag):
    sweep = run_sweep(lambda e: _mode_sample(tag, e), EPS, expected=1.0)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert 0.8 <= sweep.slope <= 1.2, (sweep.slope, [s.error for s in sweep.samples])


def test_the_sweep_rejects_a_wrong_mode_frequency():
    """Without the O(eps) frequency correction the phase drifts by O(1) over t ~ 1/eps: no convergence."""
    sweep = run_sweep(lambda e: _mode_sample("in_phase", e, drop_shift=True), (0.05, 0.0125), expected=1.0)
    assert sweep.slope < 0.3 and min(s.error for s in sweep.samples) > 0.1, sweep.slope


def _full_ode_growth(p, mod, vals: dict, a2: float, e: float, tau_end: float, rtol: float) -> float:
    """Growth rate in tau of the x1 envelope sqrt(x1^2 + x1'^2) of the full ODE started on the single
    mode x2 = a2 (at rest) with x1 = 1e-6 along the unstable eigenvector (P, Q) of transverse_matrix_2
    (x1 = P cos t - Q sin t: the frame phase is 0 at t = 0 with beta_2(0) = 0)."""
    from scipy.integrate import solve_ivp

    from perturb.oscillators.reference import full_rhs

    syms = {s.name: s for s in p.parameters}
    f = full_rhs(p, {syms[k]: v for k, v in vals.items()} | {p.eps: e})
    w, v = np.linalg.eig(mod.transverse_matrix_2(a2, eps=e, **vals))
    P, Q = 1e-6 * v[:, int(np.argmax(w.real))].real / np.hypot(*v[:, int(np.argmax(w.real))].real)
    tt = np.linspace(0.0, tau_end / e, 2001)
    s = solve_ivp(f, (0.0, tt[-1]), [P, a2, -Q, 0.0], method="DOP853", rtol=rtol, atol=rtol * 1e-5, t_eval=tt)
    return float(np.polyfit(e * tt, np.log(np.hypot(s.y[0], s.y[2])), 1)[0])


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
        rate = _full_ode_growth(p, mod, vals, a2, e, 10.0, 1e-10)
        finer = _full_ode_growth(p, mod, vals, a2, e, 10.0, 1e-11)
        errs.append(abs(rate - lam))
        assert abs(finer - rate) < 0.1 * errs[-1], (e, rate, finer)
    slope = np.polyfit(np.log(es), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2 and errs[-1] < 1e-3, (slope, errs, lam)
