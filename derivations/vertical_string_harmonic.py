"""Vertical string (elevator cable) whose length oscillates harmonically about its mean: case (ii).

rho D^2u/Dt^2 - d/dx(P du/dx) = 0 on 0 < x < l(t) = l0 + beta_d sin(omega t), D/Dt = d/dt + l'(t) d/dx,
P = [m + rho (l(t) - x)] (g - a(t)), u = 0 at x = 0 and x = l(t).

The car acceleration in the tension is a(t) = d^2/dt^2 [l0 + b_a sin(omega t)] with its own amplitude
symbol b_a so that its ordering can be chosen independently (gamma = b_a omega^2/g = eps*gamma); the
exact model is b_a = beta_d, i.e. gamma = pi^2 beta/mu at the resonance.  The resonance omega = pi/l0
(in units of the wave speed) with detuning: Omega = pi + eps*delta.
"""

import sympy as sp

from perturb.continuum.spec import Parameter, StringProblem

x, t = sp.symbols("x t", real=True)
m, rho, g, l0, b, b_a, w = sp.symbols("m rho g l_0 beta_d b_a omega", positive=True)
eps = sp.Symbol("epsilon", positive=True)
mu, beta, delta, gamma = sp.symbols("mu beta delta gamma", real=True)

u = sp.Function("u")(x, t)
l = l0 + b * sp.sin(w * t)


def D(f):
    """Material derivative d/dt + l'(t) d/dx."""
    return f.diff(t) + l.diff(t) * f.diff(x)


a_car = (l0 + b_a * sp.sin(w * t)).diff(t, 2)
P = (m + rho * (l - x)) * (g - a_car)
T = l0 * sp.sqrt(rho / ((m + rho * l0) * g))


def resonance(p: int) -> dict:
    """Ordering with the length frequency near the p-th multiple of the fundamental."""
    return {rho * l0 / (m + rho * l0): eps * mu, b / l0: eps * beta, b_a * w**2 / g: eps * gamma,
            w * T: p * sp.pi + eps * delta}


problem = StringProblem(
    name="vertical_string_harmonic",
    title="Vertical string with harmonically varying length",
    equation=rho * D(D(u)) - (P * u.diff(x)).diff(x),
    unknown=u, x=x, t=t, length=l,
    boundary={0: 0, l: 0},
    units={"length": l0, "time": T},
    ordering=resonance(1),
    eps=eps,
    order=2,
    parameters=(
        Parameter(beta, "scaled length amplitude, beta_d/l0 = eps*beta"),
        Parameter(mu, "scaled string/total mass ratio, rho*l0/(m + rho*l0) = eps*mu"),
        Parameter(delta, "detuning of the length frequency, Omega = pi + eps*delta"),
        Parameter(gamma, "scaled car-acceleration tension amplitude, beta_d*omega^2/g = eps*gamma", 0.0),
    ),
    regime=(
        (eps * sp.Abs(beta) >= 1, "error: eps*|beta| >= 1: the length 1 + eps*beta*sin(Omega t) is not positive"),
        (eps * sp.Abs(gamma) >= 1, ("error: eps*|gamma| >= 1: the tension factor 1 + eps*gamma*sin(Omega t) turns "
         "negative (slack cable, the car accelerates faster than g); the problem is ill-posed")),
        (eps * gamma**2 > sp.Rational(1, 3), ("the car-acceleration tension amplitude eps*gamma is not O(eps): the full "
         "problem then has a parametric instability of mode 1 (the second Mathieu tongue, growth rate up to "
         "pi/8 (eps*gamma)^2 = 0.39 (eps*gamma)^2 per unit t at its centre, 0.29 (eps*gamma)^2 at Omega = pi "
         "exactly) that the first-order theory does not contain; the first-order approximation fails "
         "once 0.39 eps*gamma^2 is not small (exact model gamma = beta (pi + eps delta)^2/(eps mu): needs "
         "beta << eps mu^2/18; see the README)")),
        (eps * sp.Abs(beta) > sp.Rational(3, 10), "eps*|beta| > 0.3: the length amplitude is not small"),
    ),
    check_eps=(0.005, 0.01, 0.02, 0.04),
    # the sample data outside the band: alpha = (4 delta + pi mu)/(2 pi beta) = 3 (inside, |alpha| <= 2, the
    # order-2 evaluator is refused)
    sample_defaults={"params": {"beta": 1.0, "mu": 1.0, "delta": float(5 * sp.pi / 4)}, "a": [1.0, 0.5],
                     "b": [0.0, 0.0, 2.0]},
    map_axes=(("alpha", "delta"),),
    map_compare=("growth_pde", "growth_theory"),
)
