"""Steady states of several oscillators: single modes (one oscillator, the others at zero) and the
phase-locked coupled modes of free systems in internal resonance.

1:1, two identical Duffing oscillators with a linear coupling spring (omega_2 = 1 + eps sigma),
    x_1'' + x_1 + eps(alpha x_1^3 + k(x_1 - x_2)) = 0,  x_2'' + omega_2^2 x_2 + eps(alpha x_2^3 + k(x_2 - x_1)) = 0:
in-phase mode a_2 = a_1, omega = 1 + 3 eps alpha a^2/8 (the spring is not stretched); anti-phase mode
a_2 = a_1, omega = 1 + eps(3 alpha a^2/8 + k); and the localised modes a_1 a_2 = 4k/(3 alpha) that bifurcate
from the anti-phase one (Vakakis et al., Normal modes and localization in nonlinear systems).
1:2 with the second oscillator forced (Nayfeh & Mook sec. 6.5): with a_1 = 0 it is a damped linear
oscillator, sigma_2 = sigma -+ sqrt(F^2/(16 a_2^2) - mu_2^2).
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from perturb.oscillators import Oscillators
from perturb.oscillators.reference import load

t, eps = sp.symbols("t epsilon", positive=True)
x1, x2 = sp.Function("x1"), sp.Function("x2")
alpha, k, c, sigma, mu1, mu2, al1, al2, F, sigma2 = sp.symbols(
    "alpha k c sigma mu1 mu2 alpha1 alpha2 F sigma2", real=True)
w2, Om = sp.symbols("omega2 Omega", positive=True)


def one_to_one():
    return Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (alpha * x1(t) ** 3 + k * (x1(t) - x2(t))),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (alpha * x2(t) ** 3 + k * (x2(t) - x1(t)))],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="one_to_one",
        parameters={alpha: ("cubic stiffness", 1.0), k: ("coupling", 0.5), sigma: ("detuning", 0.0)},
        detuning={w2: 1 + eps * sigma}, initial={"a1_0": 1.0, "a2_0": 1.0})


def one_to_two():
    return Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (2 * mu1 * x1(t).diff(t) + al1 * x1(t) * x2(t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (2 * mu2 * x2(t).diff(t) + al2 * x1(t) ** 2
                                                            - F * sp.cos(Om * t))],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="one_to_two",
        parameters={mu1: ("damping 1", 0.1), mu2: ("damping 2", 0.1), al1: ("coupling 1", 1.0),
                    al2: ("coupling 2", 1.0), F: ("forcing", 1.0), sigma: ("internal detuning", 0.0),
                    sigma2: ("external detuning", 0.0)},
        detuning={w2: 2 + eps * sigma, Om: 2 + eps * sigma2})


def one_to_three():
    return Oscillators(
        equations=[x1(t).diff(t, 2) + x1(t) + eps * (alpha * x1(t) ** 3 + c * x1(t) ** 2 * x2(t)),
                   x2(t).diff(t, 2) + w2**2 * x2(t) + eps * (alpha * x2(t) ** 3 + c * x1(t) ** 3 / 3)],
        unknowns=[x1(t), x2(t)], time=t, eps=eps, name="one_to_three",
        parameters={alpha: ("cubic stiffness", 1.0), c: ("coupling", 1.0), sigma: ("detuning", 0.0)},
        detuning={w2: 3 + eps * sigma})


def test_one_to_one_in_phase_and_anti_phase_modes():
    st = one_to_one().run().steady
    a1, a2 = one_to_one().run().modulation.a
    modes = {m.gamma0: m for m in st.coupled_modes}
    assert set(modes) == {0, sp.pi}
    inph, anti = modes[0], modes[sp.pi]
    assert inph.branches == (a1,)
    assert sp.expand(inph.branch_frequencies[0] - (1 + 3 * eps * alpha * a1**2 / 8)) == 0
    assert a1 in anti.branches and 4 * k / (3 * a1 * alpha) in anti.branches
    w_anti = anti.branch_frequencies[anti.branches.index(a1)]
    assert sp.expand(w_anti - (1 + eps * (3 * alpha * a1**2 / 8 + k))) == 0
    assert sp.expand(inph.detuning_of_a.subs(a2, a1)) == 0      # on the branch the detuning is zero
    assert st.single_modes == ()                                # a linear coupling: no oscillator alone


def _period(fun, y0, tmax):
    """Mean period of x_1 from its upward zero crossings on [0, tmax] (DOP853, rtol 1e-11)."""
    def up(t, y):
        return y[0]
    up.direction = 1
    s = solve_ivp(fun, (0, tmax), y0, method="DOP853", rtol=1e-11, atol=1e-13, events=up)
    tc = s.t_events[0]
    return (tc[-1] - tc[0]) / (len(tc) - 1)


@pytest.mark.parametrize("tag", ["in_phase", "anti_phase"])
def test_mode_backbones_against_the_full_ode(tag):
    """Started on the mode (x_1 = x_2 = a, at rest), the full ODE oscillates at the backbone frequency to
    O(eps^2): the fitted slope of |omega_full - omega_backbone| is 2."""
    p = one_to_one()
    mod = load(p)
    a, al, kk = 0.8, 1.0, 0.5
    sign = 1.0 if tag == "in_phase" else -1.0
    errs, es = [], (0.08, 0.04, 0.02)
    for e in es:
        branches = getattr(mod, f"backbone_{tag}")(a, eps=e, alpha=al, k=kk)
        omega = float(branches[len(branches) // 2])         # the branch a_2 = a_1 is listed first
        def fun(t, y, e=e):
            return [y[2], y[3], -y[0] - e * (al * y[0] ** 3 + kk * (y[0] - y[1])),
                    -y[1] - e * (al * y[1] ** 3 + kk * (y[1] - y[0]))]
        T = _period(fun, [a, sign * a, 0.0, 0.0], 40.0)
        errs.append(abs(2 * np.pi / T - omega))
    slope = np.polyfit(np.log(es), np.log(errs), 1)[0]
    assert 1.8 <= slope <= 2.2, (slope, errs)


def test_one_to_two_forced_oscillator_alone():
    p = one_to_two()
    st = p.run().steady
    a2 = p.run().modulation.a[1]
    (sm,) = st.single_modes
    assert sm.dof == 1 and sm.steady.detuning == sigma2
    expected = {sp.expand(sigma + sgn * sp.sqrt(F**2 / (16 * a2**2) - mu2**2)) for sgn in (-1, 1)}
    vals = {F: 1.0, mu2: 0.1, sigma: 0.3, a2: 0.7}
    got = sorted(float(b.xreplace(vals)) for b in sm.steady.branches)
    assert np.allclose(got, sorted(float(e.xreplace(vals)) for e in expected), rtol=1e-13)
    mod = load(p)
    s1, s2 = mod.detuning_branches_2(0.7, eps=0.05, F=1.0, mu2=0.1, sigma=0.3)
    assert np.allclose(sorted([s1, s2]), got, rtol=1e-12)
    tr, det = mod.stability_2(0.7, eps=0.05, F=1.0, mu2=0.1, sigma=0.3, sigma2=float(s1))
    assert tr < 0 and det > 0


def test_one_to_three_coupled_mode_detuning():
    """On the phase-locked 1:3 modes sigma(a_1, a_2) is explicit: it makes gamma' vanish in the generic
    modulation equations, and the second oscillator alone has its own backbone."""
    p = one_to_three()
    res = p.run()
    m = res.modulation
    a1, a2 = m.a
    for cm in res.steady.coupled_modes:
        vals = {alpha: 1.0, c: 0.7, a1: 0.9, a2: 0.4}
        s_mode = cm.detuning_of_a.xreplace(vals)
        rates = [e.xreplace(vals).xreplace({sigma: s_mode, m.gammas[0]: cm.gamma0}) for e in m.auto_rhs]
        assert max(abs(float(r.subs(w2, 3))) for r in rates) < 1e-13
    (sm,) = res.steady.single_modes
    assert sm.dof == 1 and sp.expand(sm.steady.backbone[0] - (3 + eps * sigma + eps * alpha * a2**2 / 8)) == 0


def test_one_to_two_saturation_branch():
    """Nayfeh & Mook sec. 6.5: with both amplitudes nonzero the directly forced oscillator saturates,
    a_2 = 2 sqrt(4 mu_1^2 + sigma_2^2)/alpha_1 whatever F; on the branch every modulation rate vanishes."""
    p = one_to_two()
    res = p.run()
    m = res.modulation
    a1, a2 = m.a
    (cb,) = res.steady.coupled_branches
    assert cb.fixed == a2 and cb.other == a1
    vals = {mu1: 0.1, mu2: 0.1, al1: 1.0, al2: 1.0, F: 3.0, sigma: 0.2, sigma2: 0.1}
    assert abs(float((cb.fixed_value - 2 * sp.sqrt(4 * mu1**2 + sigma2**2) / al1).xreplace(vals))) < 1e-14
    A2 = float(cb.fixed_value.xreplace(vals))
    roots = [float(r.xreplace(vals)) for r in cb.other_squared]
    assert max(roots) > 0
    A1 = np.sqrt(max(roots))
    (g1, sm, cm), (g2, sr, cr) = cb.phase_sin_cos     # the first phase from its sub-system, then the other
    point = {**vals, a1: A1, a2: A2}
    gm_val = np.arctan2(float(sm.xreplace(point)), float(cm.xreplace(point)))
    first = {sp.sin(g1): np.sin(gm_val), sp.cos(g1): np.cos(gm_val)}
    gr_val = np.arctan2(float(sr.xreplace(point).xreplace(first)), float(cr.xreplace(point).xreplace(first)))
    rates = [float(e.xreplace(point).xreplace({w2: 2, g1: gm_val, g2: gr_val})) for e in m.auto_rhs]
    assert max(abs(r) for r in rates) < 1e-12, rates
    mod = load(p)
    out = mod.coupled_branch(eps=0.05, **{str(k): v for k, v in vals.items()})
    assert abs(out[0] - A2) < 1e-12 and abs(max(out[1:]) - max(roots)) < 1e-9


def test_mode_output_names_never_reuse_a_parameter_name():
    """help(backbone_in_phase) of internal_resonance_12 read 'omega_1 = ... + omega_1' (omega_1 is the
    natural frequency parameter); branch frequencies are named apart from every parameter."""
    import runpy
    from pathlib import Path

    spec = Path(__file__).resolve().parents[1] / "derivations" / "internal_resonance_12.py"
    ir = runpy.run_path(str(spec))["problem"].derive()
    params = {p.name for p in ir.params}
    assert "omega_1" in params
    for blk in ir.blocks:
        clash = set(getattr(blk, "output_names", ()) or ()) & params
        assert not clash, (blk.name, clash)
