"""A predicted steady state of several oscillators as a motion x(t), and one sample of it against the
full ODE.

A steady state of the autonomous modulation equations fixes every amplitude a_j and every autonomous
phase gamma_r = theta_r(beta, tau) (a lattice basis: :mod:`.polar`).  With the gammas constant the
phases beta_j(tau) follow from the linear relations gamma_r = theta_r(beta, tau) and, for the phases
they leave free (the quadratures of a free problem), from beta_j = nu_j tau with nu_j their rate at the
steady state (a linear solve; the initial value of a free phase is a free rotation, set to 0).  At first order the approximation is x_j = x_j0 = a_j cos(omega_j t + beta_j(eps t)) with
omega_j the natural frequency (a detuned one as omega_j0 + eps s_1 + ..., evaluated at eps).  So the
prediction is built from the steady-state outputs alone, with no slow flow integrated, and its error
against the full ODE, started from the prediction's own x(0), x'(0), is O(eps) on t in [0, T/eps]
(amplitude error O(eps), phase drift O(eps^2) t) when the outputs are right.

:func:`sample` returns a :class:`perturb.verify.Sample` (maximum error, the reference's own change on
tightening its tolerance tenfold), so :func:`perturb.verify.run_sweep` fits the slope.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import numpy as np
import sympy as sp

from ..errors import SpecError


def phases(res, gamma_values: Mapping, rates: Mapping) -> dict:
    """{beta_j: b_j + nu_j tau} on the steady state gamma_r = ``gamma_values[gamma_r]``, with
    beta_j = rates[beta_j] tau for the phases in ``rates`` (module docstring)."""
    mod = res.modulation
    eqs = [sp.expand(d - gamma_values[g]) for g, d in zip(mod.gammas, mod.gamma_defs)]
    eqs += [b - sp.sympify(r) * mod.tau for b, r in rates.items()]
    sols = list(sp.linsolve(eqs, list(mod.beta)))
    if not sols:
        raise SpecError("the phase relations of this steady state have no solution", where="locked.phases",
                        hint="pass one value per autonomous phase gamma of the modulation equations")
    free = {b: sp.Integer(0) for b in mod.beta}
    return {b: sp.expand(sp.sympify(v).xreplace(free)) for b, v in zip(mod.beta, sols[0])}


def prediction(res, amplitudes: Mapping, gamma_values: Mapping, values: Mapping, eps: float,
               rates: Mapping | None = None) -> Callable:
    """``x(t) -> (x, xdot)`` (arrays of shape (n, len t)) of the first-order motion on the steady state
    (module docstring); ``values`` {parameter symbol: float}; ``rates`` {beta_j: beta_j'} for the phases
    the gammas leave free (a free problem's quadratures: by default their right-hand sides at the
    steady state; pass (omega - omega_j)/eps to test a mode frequency omega)."""
    nm, mod = res.normal, res.modulation
    if nm.order != 1:
        raise SpecError("the locked prediction is the first-order motion x_0", where="locked.prediction",
                        hint="derive the problem at order 1")
    e = nm.spec.eps
    dep = {d: d0 + sum((e ** (m + 1) * s for m, s in enumerate(ss)), sp.Integer(0))
           for d, (d0, ss) in nm.detuned.items()}
    num = {k: sp.Float(float(v), 17) for k, v in values.items()} | {e: sp.Float(float(eps), 17)}
    state = dict(amplitudes) | dict(gamma_values)
    if rates is None:
        rates = {b: r.xreplace(dep).xreplace(state).xreplace(num) for b, r in mod.quadratures}
    beta = phases(res, gamma_values, rates)
    tt = sp.Symbol("t")
    rows = []
    for j in range(nm.n):
        w = sp.sympify(nm.omegas[j]).xreplace(dep).xreplace(num)
        ph = sp.expand((w * tt + beta[mod.beta[j]].xreplace({mod.tau: e * tt})).xreplace(num))
        left = ph.free_symbols - {tt}
        if left:
            raise SpecError(f"no numeric value for {sorted(map(str, left))}", where="locked.prediction",
                            hint="pass every parameter in values")
        rows.append((float(amplitudes[mod.a[j]]), float(ph.coeff(tt, 0)), float(ph.coeff(tt, 1))))

    def x(t):
        t = np.asarray(t, dtype=float)
        xs = np.array([a * np.cos(r * t + p0) for a, p0, r in rows])
        vs = np.array([-a * r * np.sin(r * t + p0) for a, p0, r in rows])
        return xs, vs

    return x


def sample(res, amplitudes: Mapping, gamma_values: Mapping, values: Mapping, eps: float, *,
           rates: Mapping | None = None, tmax: float | None = None, points_per_unit: float = 12.0):
    """The locked prediction against the full ODE on t in [0, tmax/eps] (module docstring)."""
    from ..numerics.ode import solve_reference
    from ..verify import Sample
    from .reference import full_rhs

    start = time.perf_counter()
    spec = res.normal.spec
    tmax = spec.tmax if tmax is None else tmax
    x = prediction(res, amplitudes, gamma_values, values, eps, rates)
    T = tmax / eps
    t = np.linspace(0.0, T, int(points_per_unit * T) + 1)
    xa, _ = x(t)
    x0, v0 = x(np.array([0.0]))
    ref = solve_reference(full_rhs(spec, dict(values) | {spec.eps: eps}), np.concatenate([x0[:, 0], v0[:, 0]]), t)
    n = len(spec.unknowns)
    xr = ref.y[:n]
    return Sample(eps=float(eps), error=float(np.max(np.abs(xa - xr))),
                  ref_change=float(ref.change * np.max(np.abs(ref.y))),
                  resolution=f"DOP853 rtol={ref.rtol:g} (change {ref.change:.1e})",
                  seconds=time.perf_counter() - start,
                  traces={"t": t, "approx": xa.T, "reference": xr.T,
                          "labels": [u.func.__name__ for u in spec.unknowns]})
