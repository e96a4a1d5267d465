"""Axially moving string of fixed length (a belt) with a time-varying speed, near a resonance.

u_tt + 2V u_xt + V_t u_x + (V^2 - c^2) u_xx = 0 on 0 < x < L, u = 0 at x = 0 and x = L
(Suweken & van Horssen, JSV 2003), V(t) = V_0 + V_a sin(omega t).  Lengths scaled by L, time by L/c;
the mean speed V_0/c = eps*v0 and the speed oscillation V_a/c = eps*v1 are small, and the speed
oscillates near the fundamental, omega L/c = pi + eps*delta.
"""

import sympy as sp

from perturb.continuum.spec import Parameter, StringProblem

x, t = sp.symbols("x t", real=True)
L, c, V0, Va, w = sp.symbols("L c V_0 V_a omega", positive=True)
eps = sp.Symbol("epsilon", positive=True)
v0, v1, delta = sp.symbols("v0 v1 delta", real=True)

u = sp.Function("u")(x, t)
V = V0 + Va * sp.sin(w * t)


def resonance(p: int) -> dict:
    """Ordering with the speed frequency near the p-th multiple of the fundamental."""
    return {V0 / c: eps * v0, Va / c: eps * v1, w * L / c: p * sp.pi + eps * delta}


problem = StringProblem(
    name="axially_moving_string",
    title="Axially moving string with time-varying speed",
    equation=u.diff(t, 2) + 2 * V * u.diff(x, t) + V.diff(t) * u.diff(x) + (V**2 - c**2) * u.diff(x, 2),
    unknown=u, x=x, t=t, length=L,
    boundary={0: 0, L: 0},
    units={"length": L, "time": L / c},
    ordering=resonance(1),
    eps=eps,
    parameters=(
        Parameter(v0, "scaled mean belt speed, V_0/c = eps*v0"),
        Parameter(v1, "scaled speed oscillation amplitude, V_a/c = eps*v1"),
        Parameter(delta, "detuning of the speed frequency, Omega = pi + eps*delta", 0.0),
    ),
    regime=(
        (eps * (sp.Abs(v0) + sp.Abs(v1)) >= 1,
         "error: eps*(|v0| + |v1|) >= 1: the belt reaches the critical speed c"),
    ),
    check_eps=(0.005, 0.01, 0.02, 0.04),
    sample_defaults={"params": {"v0": 0.5, "v1": 1.0, "delta": 1.0}, "a": [1.0], "b": [0.0]},
    map_axes=(("alpha", "delta"),),
    variants=((r"$\Omega = 2\pi + \varepsilon\delta$", resonance(2)),
              (r"$\Omega = 3\pi + \varepsilon\delta$", resonance(3))),
)
