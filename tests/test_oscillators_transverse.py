"""Stability transverse to the oscillators at zero amplitude (perturb/oscillators/transverse.py).

Forced 1:2 internal resonance (Nayfeh & Mook, Nonlinear Oscillations, sec. 6.5), in the engine's
notation

    x1'' + x1 + eps(2 mu1 x1' + alpha1 x1 x2) = 0,
    x2'' + omega2^2 x2 + eps(2 mu2 x2' + alpha2 x1^2 - F cos Omega t) = 0,
    omega2 = 2 + eps sigma,  Omega = 2 + eps sigma2.

The single-mode response (a1 = 0, x2 a damped linear oscillator) is stable transverse to x1 until

    a2 = 2 sqrt(4 mu1^2 + sigma2^2) / |alpha1|,

the textbook saturation threshold: N&M write Omega = omega2 + eps sigma_2 and omega2 = 2 omega1 + eps
sigma_1, so with omega1 = 1 the engine's sigma2 (Omega against 2 omega1) is their sigma_1 + sigma_2, and
their a2 = 2 omega1 sqrt(4 mu1^2 + (sigma_1 + sigma_2)^2)/alpha1.  There the saturated branch
(a2 fixed at that value, whatever F) starts, with a1 = 0.  The free 1:2 pair (the shipped
internal_resonance_12) has its second mode alone unstable above a2 = 2 omega1 |sigma| / |alpha1|.

The saturated branch itself (both amplitudes nonzero) has a regular polar Jacobian; its stability comes
from the characteristic polynomial and Routh-Hurwitz (perturb/oscillators/branch_stability.py).
"""

from __future__ import annotations

import runpy
from functools import cache
from pathlib import Path

import numpy as np
import sympy as sp

from perturb.oscillators import Oscillators, sampling
from perturb.oscillators.reference import evaluator, load

ROOT = Path(__file__).resolve().parents[1]
t, eps = sp.symbols("t epsilon", positive=True)
x1, x2 = sp.Function("x1"), sp.Function("x2")
alpha, c, sigma, mu1, mu2, al1, al2, F, sigma2 = sp.symbols(
    "alpha c sigma mu1 mu2 alpha1 alpha2 F sigma2", real=True)
w2, Om = sp.symbols("omega2 Omega", positive=True)
VALS = {"mu1": 0.1, "mu2": 0.1, "alpha1": 1.0, "alpha2": 1.0, "sigma": 0.0, "sigma2": 0.1}


def forced_one_to_two():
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


@cache
def forced():
    p = forced_one_to_two()
    res = p.run()
    return p, res, load(p, ir=p.derive())


@cache
def shipped():
    p = runpy.run_path(str(ROOT / "derivations" / "internal_resonance_12.py"))["problem"]
    return p, p.run(), evaluator(p)


def _on_single_mode(res, a2: float, vals: dict) -> tuple[float, float]:
    """(F, gamma) of the single-mode steady state of amplitude a2 (the engine's sin, cos of gamma)."""
    return sampling.single_mode_forcing(res, a2, vals)


def test_saturation_threshold_is_the_textbook_one():
    _p, res, mod = forced()
    _a1, a2 = res.modulation.a
    (tv,) = res.steady.transverse
    assert tv.dof == 1 and tv.zero == (0,) and tv.a == a2
    ((k, tr, det),) = tv.blocks
    assert k == 0 and sp.expand(tr + 2 * mu1) == 0
    assert sp.expand(det - (mu1**2 + sigma2**2 / 4 - al1**2 * a2**2 / 16)) == 0
    lm, lp = tv.eigenvalues[0]
    assert sp.expand((lp - lm) ** 2 - (al1**2 * a2**2 / 4 - sigma2**2)) == 0
    (onset,) = tv.onset[0]
    assert sp.simplify(onset - 2 * sp.sqrt(4 * mu1**2 + sigma2**2) / sp.Abs(al1)) == 0
    # the generated evaluators
    assert abs(mod.transverse_onset_2(eps=0.05, **VALS) - 2 * np.sqrt(0.04 + 0.01)) < 1e-14
    trace, d = mod.transverse_stability_2(0.3, eps=0.05, **VALS)
    assert abs(trace + 0.2) < 1e-14 and abs(d - (0.01 + 0.0025 - 0.09 / 16)) < 1e-14


def test_onset_is_where_the_saturated_branch_starts():
    """At a2* the coupled branch's saturated amplitude is a2*, and with the forcing F* that puts the
    single-mode response at a2*, one of its a1^2 roots is zero: the branch starts there.  Below a2* the
    single mode is stable transverse to x1 (det > 0) and no a1^2 is positive; above, det < 0 and a1^2 > 0."""
    _p, res, mod = forced()
    astar = float(mod.transverse_onset_2(eps=0.05, **VALS))
    fixed, *sq = mod.coupled_branch(eps=0.05, F=1.0, **VALS)
    assert abs(fixed - astar) < 1e-14
    fstar, _g = _on_single_mode(res, astar, VALS)
    _fixed, *sq = mod.coupled_branch(eps=0.05, F=fstar, **VALS)
    assert min(abs(np.asarray(sq))) < 1e-12
    for fac, stable in ((0.9, True), (1.1, False)):
        f, _g = _on_single_mode(res, fac * astar, VALS)
        _tr, d = mod.transverse_stability_2(fac * astar, eps=0.05, **VALS)
        with np.errstate(invalid="ignore"):             # nan where a branch has no real a1^2
            _fixed, *sq = mod.coupled_branch(eps=0.05, F=f, **VALS)
        positive = any(np.isfinite(s) and s > 0 for s in sq)
        assert (d > 0) == stable and positive == (not stable), (fac, d, sq)


def _growth(mod, res, a2: float, gamma: float, f: dict, tau_end: float = 30.0) -> tuple[float, float]:
    """(fitted growth rate of a1(tau), largest eigenvalue of transverse_matrix_2): the generated slow
    flow started on the single mode with a1 = 1e-6 along the eigenvector of that (real) eigenvalue,
    (p1 + i q1) = (P1 + i Q1) e^{i theta_1} with the frame theta_1 of the engine's record at tau = 0."""
    (tv,) = res.steady.transverse
    m = res.modulation
    w, v = np.linalg.eig(mod.transverse_matrix_2(a2, eps=0.05, **f))
    i = int(np.argmax(w.real))
    assert abs(w[i].imag) < 1e-14
    theta0 = float(tv.frame[0].xreplace({m.beta[1]: gamma, m.tau: 0}))
    z = complex(v[0, i].real, v[1, i].real) * np.exp(1j * theta0)
    tau = np.linspace(0.0, tau_end, 301)
    out = mod.amplitudes(tau, eps=0.05, a1_0=1e-6, beta1_0=float(np.angle(z)), a2_0=a2, beta2_0=gamma, **f)
    return float(np.polyfit(tau, np.log(out[0]), 1)[0]), float(w[i].real)


def test_transverse_growth_rate_is_the_slow_flow_one():
    """The generated slow flow (Cartesian, integrated) started on the single mode with a tiny a1: a1
    grows or decays at the largest real part of the eigenvalues of transverse_matrix_2."""
    _p, res, mod = forced()
    astar = float(mod.transverse_onset_2(eps=0.05, **VALS))
    for fac in (0.8, 1.25):
        a2 = fac * astar
        f, g = _on_single_mode(res, a2, VALS)
        rate, lam = _growth(mod, res, a2, g, VALS | {"F": f})
        assert (lam > 0) == (fac > 1)
        assert abs(rate - lam) < 1e-4, (fac, rate, lam)


def test_free_one_to_two_second_mode_alone():
    """internal_resonance_12: x2 alone is neutral (a centre) transverse to x1 below
    a2* = 2 omega1 |sigma| / |alpha1| and a saddle above it, growing at sqrt(-det)."""
    p, res, mod = shipped()
    (tv,) = res.steady.transverse
    a2 = res.modulation.a[1]
    om1 = next(s for s in p.parameters if s.name == "omega_1")
    al = next(s for s in p.parameters if s.name == "alpha_1")
    sig = next(s for s in p.parameters if s.name == "sigma")
    ((_k, tr, det),) = tv.blocks
    assert tr == 0 and sp.expand(det - (sig**2 / 4 - al**2 * a2**2 / (16 * om1**2))) == 0
    assert tv.onset == ((2 * om1 * sp.Abs(sig) / sp.Abs(al),),)
    vals = {"omega_1": 1.0, "alpha_1": 1.0, "alpha_2": 1.0, "sigma": 0.5}
    astar = float(mod.transverse_onset_2(eps=0.05, **vals))
    assert abs(astar - 1.0) < 1e-14
    tau = np.linspace(0.0, 60.0, 601)
    below = mod.amplitudes(tau, eps=0.05, a1_0=1e-6, beta1_0=0.0, a2_0=0.8, beta2_0=0.0, **vals)[0]
    assert below.max() < 1e-5                             # a centre: bounded, no growth
    d = mod.transverse_stability_2(1.3, eps=0.05, **vals)[1]
    assert d < 0
    rate, lam = _growth(mod, res, 1.3, 0.0, vals)
    assert abs(lam - np.sqrt(-d)) < 1e-14 and abs(rate - lam) < 1e-4, (rate, lam)


def test_appendix_step_and_blocks():
    _p, res, mod = shipped()
    steps = [s for s in res.log if "transverse" in s.title]
    assert len(steps) == 1 and "singular" in steps[0].prose
    assert {"transverse_matrix_2", "transverse_stability_2", "transverse_onset_2"} <= set(dir(mod))


def test_one_to_three_transverse_linearisation_vanishes():
    """x2 alone in 1:3 resonance: x1 enters its own equation at least quadratically, so the transverse
    block is zero at first order; no stability is claimed (no evaluator), and the appendix says why."""
    p = one_to_three()
    res = p.run()
    (tv,) = res.steady.transverse
    assert tv.matrix.is_zero_matrix
    ir = p.derive()
    assert not any(b.name.startswith("transverse") for b in ir.blocks)
    (step,) = [s for s in res.log if "transverse" in s.title]
    assert "nonlinear terms" in step.prose


def test_parametric_excitation_of_the_zero_oscillator():
    """x1 also excited parametrically by the forcing, eps h x1 cos(Omega t): its transverse entry holds
    two terms whose phases differ by the branch phase gamma, so no frame removes it; gamma is constant on
    the branch and its sin, cos are substituted.  The matrix then depends on F (no onset amplitude), and
    its largest real eigenvalue is still the growth rate of a1 in the generated slow flow."""
    h = sp.Symbol("h", real=True)
    p = Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (2 * mu1 * x1(t).diff(t) + al1 * x1(t) * x2(t)
                                                    + h * x1(t) * sp.cos(Om * t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (2 * mu2 * x2(t).diff(t) + al2 * x1(t) ** 2
                                                            - F * sp.cos(Om * t))],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="parametric_one_to_two",
        parameters={mu1: ("damping 1", 0.1), mu2: ("damping 2", 0.1), al1: ("coupling 1", 1.0),
                    al2: ("coupling 2", 1.0), F: ("forcing", 1.0), sigma: ("internal detuning", 0.0),
                    sigma2: ("external detuning", 0.1), h: ("parametric", 0.3)},
        detuning={w2: 2 + eps * sigma, Om: 2 + eps * sigma2})
    res = p.run()
    (tv,) = res.steady.transverse
    assert tv.onset == ((),) and tv.matrix.has(F)
    assert any("depends on the branch's phase" in n for n in res.steady.notes)
    mod = load(p, ir=p.derive())
    vals = VALS | {"h": 0.3}
    rates = []
    for a2 in (0.3, 0.9):
        f, g = _on_single_mode(res, a2, vals)
        rate, lam = _growth(mod, res, a2, g, vals | {"F": f})
        rates.append(lam)
        assert abs(rate - lam) < 1e-4, (a2, rate, lam)
    assert rates[0] < 0 < rates[1]


def _branch_point(res, mod, kw: dict) -> list:
    """(a1, a2, gamma_1, gamma_2) on each positive a1^2 root of the saturated branch."""
    m = res.modulation
    return [[amps[a] for a in m.a] + [gam[g] for g in m.gammas]
            for amps, gam in sampling.branch_points(res, mod, kw)]


def test_saturated_branch_stability_against_a_numerical_jacobian():
    """On the saturated branch: c_1 = 2 (mu1 + mu2) (minus the trace); the eigenvalues of
    coupled_branch_jacobian(a1) are those of a central-difference Jacobian of the generated
    modulation_autonomous at the branch point (at eps -> 0: the branch is derived at first order, and the
    autonomous equations keep omega2 = 2 + eps sigma in their coefficients), and every Hurwitz minor is positive exactly where they all
    have negative real parts (a stable and an unstable point)."""
    _p, res, mod = forced()
    (bs,) = res.steady.branch_stability
    assert sp.expand(bs.charpoly[0] - 2 * (mu1 + mu2)) == 0 and len(bs.hurwitz) == 4
    verdicts = []
    for kw in (VALS | {"F": 1.0},
               {"mu1": 0.02, "mu2": 0.1, "alpha1": 1.0, "alpha2": 1.0, "F": 0.5, "sigma": -1.0, "sigma2": 0.1}):
        for x in _branch_point(res, mod, kw):
            h, num = 1e-6, np.zeros((4, 4))
            for i in range(4):
                up, dn = list(x), list(x)
                up[i] += h
                dn[i] -= h
                num[:, i] = (np.array(mod.modulation_autonomous(*up, eps=1e-12, **kw), dtype=float)
                             - np.array(mod.modulation_autonomous(*dn, eps=1e-12, **kw), dtype=float)) / (2 * h)
            lam_num = np.sort_complex(np.linalg.eigvals(num))
            lam = np.sort_complex(np.linalg.eigvals(mod.coupled_branch_jacobian(x[0], eps=0.05, **kw)))
            assert np.allclose(lam, lam_num, atol=1e-7), (lam, lam_num)
            minors = mod.coupled_branch_stability(x[0], eps=0.05, **kw)[4:]
            stable = max(lam.real) < 0
            assert all(m > 0 for m in minors) == stable, (kw, minors, lam)
            verdicts.append(stable)
    assert True in verdicts and False in verdicts


def test_a_determinant_that_is_one_power_of_a_has_no_onset():
    """det = c a^4 (the absorber coupled through second derivatives) vanishes only at a = 0: no onset,
    and no division by its missing linear coefficient (it was printed as zoo)."""
    import sympy as sp

    from perturb.oscillators.transverse import _onset

    a, eps = sp.symbols("a eps", positive=True)
    notes: list = []
    assert _onset(sp.expand(a**4 / 8), a, eps, 0, notes) == ()
    mu, s2, al = sp.symbols("mu sigma alpha", positive=True)
    (root,) = _onset(sp.expand(mu**2 + s2**2 / 4 - al**2 * a**2 / 16), a, eps, 0, notes)
    assert sp.simplify(root - 2 * sp.sqrt(4 * mu**2 + s2**2) / al) == 0


def three_one_to_two():
    """x1 (frequency 2) drives x2 and x3 (frequency 1) parametrically; x2 and x3 are in 1:1 internal
    resonance (omega3 = 1 + eps sigma) and coupled by a spring k: with x1 alone both are at zero, and
    the transverse block couples them (a 4 x 4 matrix)."""
    x3 = sp.Function("x3")
    k, mu = sp.symbols("k mu", real=True)
    w3 = sp.Symbol("omega3", positive=True)
    return Oscillators(
        equations=[x1(t).diff(t, 2) + 4 * x1(t) + eps * alpha * (x2(t) ** 2 + x3(t) ** 2),
                   x2(t).diff(t, 2) + x2(t) + eps * (2 * mu * x2(t).diff(t) + alpha * x1(t) * x2(t)
                                                    + k * (x2(t) - x3(t))),
                   x3(t).diff(t, 2) + w3**2 * x3(t) + eps * (2 * mu * x3(t).diff(t) + alpha * x1(t) * x3(t)
                                                            + k * (x3(t) - x2(t)))],
        unknowns=[x1(t), x2(t), x3(t)], time=t, eps=eps, name="three_one_to_two",
        parameters={alpha: ("coupling", 1.0), k: ("spring", 0.3), sigma: ("detuning", 0.2), mu: ("damping", 0.05)},
        detuning={w3: 1 + eps * sigma})


def test_coupled_zero_oscillators_eigenvalues_against_a_numerical_jacobian():
    """Two oscillators at zero coupled in one transverse block: no closed-form eigenvalues; the evaluator
    transverse_eigenvalues_1 computes them from M.  M against a central-difference Jacobian of the
    generated slow_flow_rhs (Cartesian, not rotating) at the single mode, taken to the rotating frame
    theta_k of the record, (P, Q) = R(-theta)(p, q): M = R^T J R - theta' S; the eigenvalues and the
    verdict against numpy's of that Jacobian, at a stable and an unstable amplitude."""
    p = three_one_to_two()
    res = p.run()
    (tv,) = res.steady.transverse
    assert tv.dof == 0 and tv.zero == (1, 2) and tv.numeric and tv.blocks == () and tv.matrix.shape == (4, 4)
    assert any(tv.matrix[r, s] != 0 for r in (0, 2) for s in (1, 3))           # x2 and x3 coupled
    ir = p.derive()
    (blk,) = [b for b in ir.blocks if b.name == "transverse_eigenvalues_1"]
    assert blk.macro == "eigenvalues"
    (step,) = [s for s in ir.derivation.steps if "transverse" in s.title]
    assert "numerically" in step.prose and "transverse\\_eigenvalues\\_1" in step.prose
    mod = load(p, ir=ir)
    m = res.modulation
    kw = {"alpha": 1.0, "k": 0.3, "sigma": 0.2, "mu": 0.05}
    e, tau, b0 = 1e-9, 0.7, 0.4                        # the slow flow's O(eps) terms (1/omega3) out of the way
    n = len(m.a)
    pv = {s_: kw[s_.name] for s_ in p.parameters}
    verdicts = []
    for a1 in (0.1, 2.0):
        nu = float(tv.phase_rate.xreplace({m.a[0]: a1}).xreplace(pv))
        beta1 = b0 + nu * tau
        y = np.zeros(2 * n)
        y[0], y[n] = a1 * np.cos(beta1), a1 * np.sin(beta1)
        zs = [1 + i for i in range(len(tv.zero))]          # the zero oscillators' p indices in y
        cols = zs + [n + i for i in zs]
        J = np.zeros((4, 4))
        h = 1e-6
        for c_, col in enumerate(cols):
            up, dn = y.copy(), y.copy()
            up[col] += h
            dn[col] -= h
            d = (np.asarray(mod.slow_flow_rhs(tau, up, eps=e, **kw)) - np.asarray(mod.slow_flow_rhs(tau, dn, eps=e, **kw)))
            J[:, c_] = d[cols] / (2 * h)
        th = [float(f.xreplace({m.beta[0]: beta1, m.tau: tau}).xreplace(pv)) for f in tv.frame]
        dth = [float((sp.diff(f, m.tau) + sp.diff(f, m.beta[0]) * nu).xreplace(pv)) for f in tv.frame]
        R, S = np.zeros((4, 4)), np.zeros((4, 4))
        for i in range(2):                     # (p, q) = R (P, Q): p = P cos - Q sin, q = P sin + Q cos
            R[i, i], R[i, 2 + i], R[2 + i, i], R[2 + i, 2 + i] = np.cos(th[i]), -np.sin(th[i]), np.sin(th[i]), np.cos(th[i])
            S[i, 2 + i], S[2 + i, i] = dth[i], -dth[i]
        M_fd = R.T @ J @ R + S
        M = np.asarray(mod.transverse_matrix_1(a1, eps=e, **kw), dtype=float)
        assert np.allclose(M, M_fd, atol=1e-7), (a1, M, M_fd)
        lam, growth, verdict = mod.transverse_eigenvalues_1(a1, eps=e, **kw)
        want = np.linalg.eigvals(M_fd)
        assert max(min(abs(lam - w)) for w in want) < 1e-7 and max(min(abs(want - x)) for x in lam) < 1e-7, \
            (lam, want)
        assert abs(growth - max(want.real)) < 1e-7 and verdict == np.sign(max(want.real))
        verdicts.append(float(verdict))
    assert verdicts == [-1.0, 1.0]
    lam, growth, verdict = mod.transverse_eigenvalues_1(np.array([0.1, 2.0]), eps=0.05, **kw)
    assert lam.shape == (4, 2) and growth.shape == verdict.shape == (2,)
