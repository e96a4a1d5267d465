"""Beams (bending stiffness EI u_xxxx) are refused up front, by name, in either ordering (issue 11):
no beam basis yet, and no stage may hang on them (the wave-1 engine spent > 600 s in sympy.factor)."""

import pytest
import sympy as sp

from perturb.continuum.spec import Parameter, StringProblem
from perturb.errors import SpecError

x, t = sp.symbols("x t", real=True)
m, rho, g, l0, EI = sp.symbols("m rho g l_0 EI", positive=True)
eps = sp.Symbol("epsilon", positive=True)
mu, eta = sp.symbols("mu eta", real=True)
u = sp.Function("u")(x, t)


@pytest.mark.parametrize("stiffness", [eps * eta, eta], ids=["small", "order-one"])
def test_beam_is_refused_by_name_quickly(stiffness):
    P = (m + rho * (l0 - x)) * g
    T = l0 * sp.sqrt(rho / ((m + rho * l0) * g))
    with pytest.raises(SpecError, match=r"derivative of order 4.*beam basis"):
        StringProblem(name="beam", title="beam",
                      equation=rho * u.diff(t, 2) + EI * u.diff(x, 4) - (P * u.diff(x)).diff(x),
                      unknown=u, x=x, t=t, length=l0, boundary={0: 0, l0: 0}, units={"length": l0, "time": T},
                      ordering={rho * l0 / (m + rho * l0): eps * mu, EI / ((m + rho * l0) * g * l0**2): stiffness},
                      eps=eps, parameters=(Parameter(mu, "mass ratio"), Parameter(eta, "stiffness"))).derive()
