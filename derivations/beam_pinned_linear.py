"""Elevator cable with a small bending stiffness, pinned ends, length changing linearly: case (i) with EI.

rho D^2u/Dt^2 - d/dx(P du/dx) + EI d^4u/dx^4 = 0 on 0 < x < l(t) = l0 + vbar t, D/Dt = d/dt + l'(t) d/dx,
P = [m + rho (l(t) - x)] (g - a(t)) with a = l'' = 0; pinned ends: u = u_xx = 0 at x = 0 and x = l(t).
Lengths scaled by L (the largest length), time by L/c, c^2 = m g/rho; V = vbar sqrt(rho/(m g)) = eps*v,
M = rho L/m = eps*mu, the stiffness EI/(m g L^2) = eps*eta (small: a perturbation of the string),
l0/L = l0 (order one).
"""

import sympy as sp

from perturb.continuum.spec import Parameter, StringProblem

x, t = sp.symbols("x t", real=True)
m, rho, g, l0_d, L, EI = sp.symbols("m rho g lbar_0 L EI", positive=True)
vbar = sp.Symbol("vbar", real=True)  # either sign: vbar < 0 retracts the cable
eps = sp.Symbol("epsilon", positive=True)
v, mu = sp.symbols("v mu", real=True)
eta = sp.Symbol("eta", nonnegative=True)
l0 = sp.Symbol("l0", positive=True)

u = sp.Function("u")(x, t)
l = l0_d + vbar * t


def D(f):
    """Material derivative d/dt + l'(t) d/dx."""
    return f.diff(t) + l.diff(t) * f.diff(x)


P = (m + rho * (l - x)) * (g - l.diff(t, 2))
pinned = (u, u.diff(x, 2))

problem = StringProblem(
    name="beam_pinned_linear",
    title="Vertical cable with small bending stiffness, pinned ends, linearly varying length",
    equation=rho * D(D(u)) - (P * u.diff(x)).diff(x) + EI * u.diff(x, 4),
    unknown=u, x=x, t=t, length=l,
    boundary={0: pinned, l: pinned},
    units={"length": L, "time": L * sp.sqrt(rho / (m * g))},
    ordering={rho * L / m: eps * mu, vbar * sp.sqrt(rho / (m * g)): eps * v, l0_d / L: l0,
              EI / (m * g * L**2): eps * eta},
    eps=eps,
    parameters=(
        Parameter(v, "scaled cable velocity, V = vbar*sqrt(rho/(m g)) = eps*v (v < 0: retracting)"),
        Parameter(mu, "scaled cable/car mass ratio, rho*L/m = eps*mu"),
        Parameter(l0, "initial length over the largest length L (order one)"),
        Parameter(eta, "scaled bending stiffness, EI/(m g L^2) = eps*eta"),
    ),
    regime=(
        (l0 > 1, ("error: l0 > 1: lengths are in units of the largest length L, so l0 = lbar_0/L (of order one) "
         "cannot exceed 1")),
        (l0 + eps * v * t <= l0 / 10,
         ("error: the retracting cable has become shorter than l0/10 (l(t) = l0 + eps*v*t must stay positive "
         "and of order one); the approximation does not hold there")),
        (eps * eta * sp.pi**2 > (l0 + eps * v * t) ** 2 / 10,
         ("the stiffness correction eps*eta*pi^2/l^2 of mode 1 exceeds 0.1 (mode k: k^2 times it): the "
          "small-stiffness ordering EI/(m g L^2) = eps*eta is not small there; the first-order frequency "
          "loses accuracy")),
    ),
    check_eps=(0.005, 0.01, 0.02, 0.04),
    sample_defaults={"params": {"v": 1.0, "mu": 1.0, "l0": 0.5, "eta": 0.02}, "a": [1.0, 0.5], "b": [0.0, 1.0]},
)
