"""The damped cable (issue 11): derived amplitude equation and its check against the damped full PDE."""

import numpy as np
import sympy as sp


def test_damped_amplitude_equation_is_derived():
    from derivations import vertical_string_damped as d
    an = d.problem.analyse()
    tau, k = an.orders.scales.tau, an.k
    rhs = an.generic.rhs(tau)
    A = rhs.atoms(sp.Function)
    coeff = sp.simplify(rhs / next(iter(a for a in A if a.args == (k, tau))))
    # textbook: the damping halves into the amplitude decay rate, the mass ratio shifts the frequency
    assert sp.simplify(coeff - (-sp.I * sp.pi * k * d.mu / 4 - d.kappa / 2)) == 0


def test_reference_carries_the_damping_and_the_sweep_has_slope_one():
    import generated.vertical_string_damped as mod
    from derivations import vertical_string_damped as d
    from perturb.continuum.check import reference_damping
    assert reference_damping(d.problem, {"mu": 1.0, "kappa": 0.5}, 0.02) == 0.5 * 0.02
    eps = (0.04, 0.02)
    errs = [d.problem.sample(mod, e).error for e in eps]
    slope = np.polyfit(np.log(eps), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2, (errs, slope)
    # without the damping in the reference the error would be O(1): e^{-kappa tau/2} at tau = 1
    assert max(errs) < 0.05
