"""Verification of a beam derivation (the string with a bending term ``c_xxxx u_xxxx``) against the full PDE.

The reference problem is read off the engine's own *scaled* equation (before any eps-truncation):

    D^2u/Dt^2 + kappa Du/Dt - d/dx(P du/dx) + eta_s d^4u/dx^4 = 0,   D/Dt = d/dt + l'(t) d/dx,

i.e. the string's coefficients (checked by :func:`perturb.continuum.check.reference_problem`, which also
gives ``l``, ``l'`` and the tension ``P`` in the material coordinate ``zeta = l - x``) plus a constant
``eta_s = c_40`` (``eps*eta`` for a small stiffness, ``eta`` for an O(1) one).  Pinned ends are solved by
the sine-Galerkin reference :func:`perturb.numerics.beam.solve_beam_sine`, whose data are the sine
coefficients of ``w(xi, 0)`` and of ``d_t w(xi, 0)`` at fixed ``xi = x/l(t)``: exactly the data of the
derivation's initial conditions (``A_k(0)`` from ``w0`` and ``d_t w0``).

Clamped ends (numeric modes): the data ``a``, ``b`` are coefficients on the evaluator's orthonormal modes;
the reference (:func:`clamped_reference`) is the full problem (full tension, every coupling, exact in time)
by Galerkin on those modes, self-converged to 1e-8, and cross-checked against the independent
Legendre-Galerkin solver ``solve_beam(bc='clamped')`` (agreement 5e-7 at eps = 0.04, 8e-6 at 0.005, below
1.3% of the first-order errors; benchmarks/beam_clamped.py).  The modes themselves are checked against
that solver's own eigenproblem (``beam_modes``) in the tests.
"""

from __future__ import annotations

import dataclasses
import time
from types import SimpleNamespace
from typing import Any

import numpy as np
import sympy as sp

from ..errors import SpecError, UnsupportedError

__all__ = ["clamped_reference", "reference_beam", "sample_beam"]


def reference_beam(spec, values: dict[str, float], eps: float) -> dict[str, Any] | None:
    """The numeric full problem of a beam spec (``None`` if the scaled equation has no ``u_xxxx``):
    ``length``, ``length_rate``, ``length_accel``, ``tension(zeta, t)``, ``eta`` (the constant
    coefficient of ``u_xxxx``) and ``damping``; refused by name for ends other than pinned."""
    from .check import reference_damping, reference_problem

    sc = spec.scaled()
    c = dict(sc.coeffs)
    if (4, 0) not in c:
        return None
    if spec.boundary_rows() not in (((0, 2), (0, 2)), ((0, 1), (0, 1))):
        raise UnsupportedError(f"the beam reference of a spec check takes pinned or clamped ends at both ends; "
                               f"the spec states the rows {spec.boundary_rows()}", where="sample",
                               hint="use perturb.numerics.beam.solve_beam(bc=(top, bottom)) directly")
    subs = {spec.eps: eps} | {p.symbol: values.get(p.symbol.name, p.default) for p in spec.parameters}
    stiff = sp.sympify(c[(4, 0)])
    if stiff.has(sc.X) or stiff.has(sc.s):
        raise SpecError(f"the bending coefficient {stiff} is not constant", where="equation",
                        hint="the beam reference solver takes a constant eta")
    string = SimpleNamespace(scaled=lambda: dataclasses.replace(
        sc, coeffs=tuple(kv for kv in sc.coeffs if kv[0] != (4, 0))), eps=spec.eps, parameters=spec.parameters)
    length, rate, tension = reference_problem(string, values, eps)
    f_acc = sp.lambdify(sc.s, sc.length.diff(sc.s, 2).subs(subs), "numpy")

    def accel(tt):
        return np.asarray(f_acc(tt), dtype=float) + 0 * np.asarray(tt, dtype=float)

    return {"length": length, "length_rate": rate, "length_accel": accel, "tension": tension,
            "eta": float(stiff.subs(subs)), "damping": reference_damping(string, values, eps)}


def sample_beam(spec, module, eps: float, *, params: dict[str, float], a, b, nt: int = 241, nxi: int = 17,
                tmax: float = 1.0, tol: float | None = None, modes: Any = None, start: float | None = None,
                **_ignored):
    """Max error of ``module.u`` against the full beam PDE on ``0 <= t <= tmax/eps`` (a ``verify.Sample``).

    The reference tolerance ``tol`` defaults to 1e-5 on a fixed domain (solved exactly in time) and to
    1e-4 on a moving one (DOP853 at rtol 1e-8, the finest repeated at 1e-9): the first-order errors there
    are 1e-2 to 1e-1, so the reference contributes below 1% of them, and a moving sweep takes minutes,
    not tens of minutes (a boundary layer of width sqrt(eps*eta) makes N grow at tighter tol)."""
    from ..numerics.beam import solve_beam_sine
    from ..verify import Sample

    start = time.perf_counter() if start is None else start
    ref_problem = reference_beam(spec, params, eps)
    t = np.linspace(0.0, tmax / eps, nt)
    xi = np.linspace(0.0, 1.0, nxi)
    if tol is None:   # a moving domain is integrated in time (DOP853): 1e-4 is <1% of its O(eps) errors
        tol = 1e-4 if spec.scaled().length.has(spec.scaled().s) else 1e-5
    if spec.boundary_rows() == ((0, 1), (0, 1)):
        ref = clamped_reference(module, ref_problem, eps, params, a, b, t, xi, tol=min(tol, 1e-8))
    else:
        ref = solve_beam_sine(ref_problem["length"], ref_problem["length_rate"], ref_problem["length_accel"],
                              ref_problem["tension"], ref_problem["eta"], a, b, t, xi,
                              damping=ref_problem["damping"], tol=tol, rtol=1e-8)
    length = ref_problem["length"]
    x = xi[None, :] * length(t)[:, None]
    approx = module.u(x, t[:, None], eps=eps, a=a, b=b, modes=modes, **params)
    mid = nxi // 2
    return Sample(eps=eps, error=float(np.max(np.abs(approx - ref.u))), ref_change=float(ref.change),
                  resolution=f"N={ref.n}", seconds=time.perf_counter() - start,
                  traces={"t": t, "approx": approx[:, mid], "reference": ref.u[:, mid],
                          "x": np.array([xi[mid]]), "quantity": "u", "params": {**params, "a": a, "b": b},
                          "approx_fn": lambda tt: module.u(xi[mid] * length(tt), tt, eps=eps, a=a, b=b,
                                                           modes=modes, **params)})


def clamped_reference(module, ref_problem: dict, eps: float, params: dict, a, b, t, xi, *, tol: float = 1e-8,
                      method: str = "modes", rtol: float = 1e-10, modes: int = 12):
    """The full clamped beam from the data ``u(xi, 0) = sum a_k phi_k``, ``u_t(xi, 0) = sum b_k phi_k``
    (``phi_k`` of ``module.modes``).

    ``method="modes"`` (the default, the spec check's reference): Galerkin on the evaluator's orthonormal
    clamped modes with the full tension (every coupling), exact in time
    (:func:`perturb.numerics.beam.solve_beam_modes`; self-converged to ``tol`` = 1e-8 at 41-62 modes).
    ``method="legendre"``: the independent Legendre-Galerkin solver ``solve_beam(bc='clamped')`` (its own
    polynomial eigenproblem; exact in time for constant coefficients, ``tol`` 1e-5 at most: its condition
    limits it to ~1e-6 over t = 1/eps), the cross-check of the first (benchmarks/beam_clamped.py)."""
    from ..numerics.beam import solve_beam, solve_beam_modes

    a, b = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
    K = max(a.size, b.size)
    a, b = np.concatenate([a, np.zeros(K - a.size)]), np.concatenate([b, np.zeros(K - b.size)])
    if method == "modes":
        def shapes(z, count, d):
            om, _, ph = module.modes(z, eps=eps, count=count, derivative=d, **params)
            return om, ph
        ell = float(ref_problem["length"](np.zeros(1))[0])
        return solve_beam_modes(shapes, ell, ref_problem["tension"], ref_problem["eta"], a, b, t, xi,
                                damping=ref_problem["damping"], tol=tol)
    if method != "legendre":
        raise SpecError(f"unknown clamped reference method {method!r}", where="sample", hint="'modes' or 'legendre'")

    def data(c):
        def f(z):
            _, _, shapes = module.modes(np.clip(z, 0.0, 1.0), eps=eps, count=K, **params)
            return c @ shapes
        return f

    return solve_beam(ref_problem["length"], ref_problem["length_rate"], ref_problem["length_accel"],
                      ref_problem["tension"], ref_problem["eta"], data(a), data(b), t, xi, bc="clamped",
                      damping=ref_problem["damping"], tol=tol, rtol=rtol, modes=modes)
