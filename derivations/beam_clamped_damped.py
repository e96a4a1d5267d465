"""Vertical cable of fixed length with O(1) bending stiffness and viscous damping, clamped ends.

rho u_tt + c u_t - d/dx(P du/dx) + EI d^4u/dx^4 = 0 on 0 < x < l0, P = [m + rho (l0 - x)] g,
clamped ends u = u_x = 0 at x = 0 and x = l0.  Lengths scaled by l0, time by
T = l0 sqrt(rho/((m + rho l0) g)); the string/total mass ratio rho l0/(m + rho l0) = eps*mu and the
damping c T/rho = eps*kappa are small, the stiffness EI/((m + rho l0) g l0^2) = eta is of order one: the
leading operator is the dispersive beam operator, whose clamped frequency condition is transcendental: the
modes are numeric (roots, shapes and projections computed by the evaluator from the derived formulas).
"""

import sympy as sp

from perturb.continuum.spec import Parameter, StringProblem

x, t = sp.symbols("x t", real=True)
m, rho, g, l0, c, EI = sp.symbols("m rho g l_0 c EI", positive=True)
eps = sp.Symbol("epsilon", positive=True)
mu, kappa = sp.symbols("mu kappa", real=True)
eta = sp.Symbol("eta", positive=True)

u = sp.Function("u")(x, t)
P = (m + rho * (l0 - x)) * g
T = l0 * sp.sqrt(rho / ((m + rho * l0) * g))
clamped = (u, u.diff(x))

problem = StringProblem(
    name="beam_clamped_damped",
    title="Vertical cable of fixed length with bending stiffness and viscous damping, clamped ends",
    equation=rho * u.diff(t, 2) + c * u.diff(t) - (P * u.diff(x)).diff(x) + EI * u.diff(x, 4),
    unknown=u, x=x, t=t, length=l0,
    boundary={0: clamped, l0: clamped},
    units={"length": l0, "time": T},
    ordering={rho * l0 / (m + rho * l0): eps * mu, c * T / rho: eps * kappa,
              EI / ((m + rho * l0) * g * l0**2): eta},
    eps=eps,
    parameters=(
        Parameter(mu, "scaled string/total mass ratio, rho*l0/(m + rho*l0) = eps*mu"),
        Parameter(kappa, "scaled viscous damping, c*T/rho = eps*kappa"),
        Parameter(eta, "bending stiffness EI/((m + rho*l0) g l0^2) (order one)"),
    ),
    regime=((eps * sp.Abs(mu) >= 1, "error: eps*|mu| >= 1: the mass ratio rho*l0/(m + rho*l0) is below 1"),),
    check_eps=(0.005, 0.01, 0.02, 0.04),
    sample_defaults={"params": {"mu": 1.0, "kappa": 1.0, "eta": 0.1}, "a": [1.0, 0.5], "b": [0.0, 0.0, 2.0]},
)
