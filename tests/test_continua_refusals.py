"""Refusals found by the independent review of the continua: a forcing frequency left free."""

import pytest
import sympy as sp

from perturb.continuum.spec import Parameter, StringProblem
from perturb.errors import UnsupportedError


def test_a_free_coefficient_frequency_is_refused_not_taken_as_non_resonant():
    """Tension (1 + eps gamma sin(Omega t)) with Omega a free parameter: at Omega = 2 omega_1 mode 1 is in
    parametric resonance (its envelope grows by O(1) on t = 1/eps), so no approximation holds for every
    Omega; it was derived as if never resonant."""
    x, t = sp.symbols("x t", real=True)
    m, rho, g, l0 = sp.symbols("m rho g l_0", positive=True)
    eps = sp.Symbol("epsilon", positive=True)
    mu, gamma = sp.symbols("mu gamma", real=True)
    w, gd, Om = sp.symbols("omega gamma_d Omega", positive=True)
    u = sp.Function("u")(x, t)
    P = (m + rho * (l0 - x)) * g * (1 + gd * sp.sin(w * t))
    T = l0 * sp.sqrt(rho / ((m + rho * l0) * g))
    spec = StringProblem(name="string_free_omega", title="string, harmonic tension of free frequency",
                         equation=rho * u.diff(t, 2) - (P * u.diff(x)).diff(x),
                         unknown=u, x=x, t=t, length=l0, boundary={0: 0, l0: 0},
                         units={"length": l0, "time": T},
                         ordering={rho * l0 / (m + rho * l0): eps * mu, gd: eps * gamma, w * T: Om},
                         eps=eps, parameters=(Parameter(mu, "mass ratio"), Parameter(gamma, "tension amplitude"),
                                              Parameter(Om, "forcing frequency")))
    with pytest.raises(UnsupportedError, match=r"free parameter \(Omega\).*p\*pi \+ eps\*delta"):
        spec.analyse()
