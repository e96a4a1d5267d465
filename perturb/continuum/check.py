"""Verification of a string derivation against the full (un-truncated) PDE.

The reference problem is read off the engine's own *scaled* equation (before any ε-truncation): it
must have the form ``D^2u/Dt^2 - d/dx(P du/dx) = 0`` with ``D/Dt = d/dt + l'(t) d/dx``, i.e.

    c_tt = 1,  c_xt = 2 l',  c_xx = l'^2 - P,  c_x = l'' - dP/dx,

which is checked symbolically (a viscous damping ``kappa Du/Dt``, kappa constant, adds ``c_t = kappa``
and ``kappa l'`` to ``c_x``: :func:`reference_damping`); ``P`` is then expressed in the material
coordinate ``zeta = l(t) - x`` and handed, with ``l``, ``l'`` and ``kappa``, to
:func:`perturb.numerics.string.solve_string`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import sympy as sp

from ..amplitude import Chain
from ..errors import SpecError

__all__ = ["modal_energy_figure", "reference_belt", "reference_damping", "reference_problem", "sample"]


def reference_problem(spec, values: dict[str, float], eps: float):
    """``(length, length_rate, tension)`` numeric callables of the full scaled problem."""
    sc = spec.scaled()   # computed once, kept on the (immutable) spec
    X, t = sc.X, sc.s
    c = dict(sc.coeffs)
    ell = sc.length
    dl = ell.diff(t)
    P = sp.expand(dl**2 - c[(2, 0)])
    kap = c.get((0, 1), sp.Integer(0))     # viscous damping kappa Du/Dt = kappa (u_t + l' u_x)
    checks = [c.get((0, 2), 0) - 1, c.get((1, 1), 0) - 2 * dl,
              c.get((1, 0), 0) - (ell.diff(t, 2) - P.diff(X) + kap * dl)]
    if (any(sp.simplify(e) != 0 for e in checks) or set(c) - {(0, 2), (1, 1), (2, 0), (1, 0), (0, 1)}
            or kap.has(X) or kap.has(t)):
        raise SpecError("the scaled equation is not of the form D^2u/Dt^2 + kappa Du/Dt - (P u_x)_x = 0 "
                        "(kappa constant)", where="equation", hint="the string reference solver needs that form")
    zeta = sp.Symbol("zeta")
    subs = {spec.eps: eps}
    for p in spec.parameters:
        subs[p.symbol] = values.get(p.symbol.name, p.default)
        if subs[p.symbol] is None:
            raise SpecError(f"no value for parameter {p.symbol.name}", where="sample")
    Pz = sp.expand(P.subs(X, ell - zeta)).subs(subs)
    f_l = sp.lambdify(t, ell.subs(subs), "numpy")
    f_dl = sp.lambdify(t, dl.subs(subs), "numpy")
    f_P = sp.lambdify((zeta, t), Pz, "numpy")

    def length(tt):
        return np.asarray(f_l(tt), dtype=float) + 0 * np.asarray(tt, dtype=float)

    def rate(tt):
        return np.asarray(f_dl(tt), dtype=float) + 0 * np.asarray(tt, dtype=float)

    def tension(z, tt):
        z = np.asarray(z, dtype=float)
        return np.asarray(f_P(z, tt), dtype=float) + 0 * z + 0 * np.asarray(tt, dtype=float)

    return length, rate, tension


def reference_damping(spec, values: dict[str, float], eps: float) -> float:
    """The damping coefficient ``kappa`` of ``kappa Du/Dt`` in the full scaled problem (0 without one)."""
    kap = dict(spec.scaled().coeffs).get((0, 1), sp.Integer(0))
    subs = {spec.eps: eps} | {p.symbol: values.get(p.symbol.name, p.default) for p in spec.parameters}
    return float(sp.sympify(kap).subs(subs))


def reference_belt(spec, values: dict[str, float], eps: float):
    """``(V, dV)`` numeric callables when the scaled equation is the axially moving string of fixed length,
    ``u_tt + 2V u_xt + V_t u_x + (V^2 - 1) u_xx = 0`` (checked symbolically), else ``None``."""
    sc = spec.scaled()
    X, t = sc.X, sc.s
    c = dict(sc.coeffs)
    if sp.sympify(sc.length).has(t) or set(c) - {(0, 2), (1, 1), (2, 0), (1, 0)} or c.get((0, 2)) != 1:
        return None
    V = sp.expand(c.get((1, 1), 0) / 2)
    if V == 0 or V.has(X) or any(sp.simplify(e) != 0 for e in (c.get((1, 0), 0) - V.diff(t),
                                                               c.get((2, 0), 0) - (V**2 - 1))):
        return None
    subs = {spec.eps: eps} | {p.symbol: values.get(p.symbol.name, p.default) for p in spec.parameters}
    fV, fdV = (sp.lambdify(t, e.subs(subs), "numpy") for e in (V, V.diff(t)))
    return (lambda tt: np.asarray(fV(tt), dtype=float) + 0 * np.asarray(tt, dtype=float),
            lambda tt: np.asarray(fdV(tt), dtype=float) + 0 * np.asarray(tt, dtype=float))


def _sample_belt(spec, module, eps, belt, *, params, a, b, nt, nxi, tmax, tol, modes, start):
    from ..numerics.belt import belt_dalembert
    from ..verify import Sample

    t = np.linspace(0.0, tmax / eps, nt)
    xi = np.linspace(0.0, 1.0, nxi)
    ref = belt_dalembert(belt[0], a, b, t, xi)   # exact (reflected characteristics); change = fit effect
    approx = module.u(xi[None, :], t[:, None], eps=eps, a=a, b=b, modes=modes, **params)
    mid = nxi // 2
    return Sample(eps=eps, error=float(np.max(np.abs(approx - ref.u))), ref_change=float(ref.change),
                  resolution="exact", seconds=time.perf_counter() - start,
                  traces={"t": t, "approx": approx[:, mid], "reference": ref.u[:, mid],
                          "x": np.array([xi[mid]]), "quantity": "u", "params": {**params, "a": a, "b": b},
                          "approx_fn": lambda tt: module.u(xi[mid], tt, eps=eps, a=a, b=b, modes=modes,
                                                           **params)})


def sample(spec, module, eps: float, *, params: dict[str, float], a, b, nt: int = 241, nxi: int = 17,
           tmax: float = 1.0, tol: float | None = None, modes: Any = None, order: int | None = None):
    """Max error of ``module.u`` against the full PDE on ``0 <= t <= tmax/eps`` (a ``verify.Sample``).

    ``order``: passed to ``module.u`` when the module derives more than first order (its ``ORDER``);
    the reference tolerance ``tol`` defaults to 1e-5, and to 1e-7 for an order-2 sample (the O(eps^2)
    error at eps = 0.005 is ~1e-5: the reference must be well below it)."""
    if (4, 0) in dict(spec.scaled().coeffs):   # a beam (its own tolerance default): .beam_reference
        from .beam_reference import sample_beam
        return sample_beam(spec, module, eps, params=params, a=a, b=b, nt=nt, nxi=nxi, tmax=tmax, tol=tol,
                           modes=modes)
    use = int(getattr(module, "ORDER", 1)) if order is None else order
    if tol is None:
        tol = 1e-7 if use >= 2 else 1e-5
    kw = {"order": use} if getattr(module, "ORDER", 1) > 1 else {}
    from ..numerics.string import solve_string
    from ..verify import Sample

    start = time.perf_counter()
    belt = reference_belt(spec, params, eps)
    if belt is not None:   # the axially moving string: perturb.numerics.belt
        return _sample_belt(spec, module, eps, belt, params=params, a=a, b=b, nt=nt, nxi=nxi, tmax=tmax,
                            tol=tol, modes=modes, start=start)
    length, rate, tension = reference_problem(spec, params, eps)
    t = np.linspace(0.0, tmax / eps, nt)
    xi = np.linspace(0.0, 1.0, nxi)
    ref = solve_string(length, rate, tension, a, b, t, xi, tol=tol,
                       damping=reference_damping(spec, params, eps))
    x = xi[None, :] * length(t)[:, None]
    approx = module.u(x, t[:, None], eps=eps, a=a, b=b, modes=modes, **params, **kw)
    err = float(np.max(np.abs(approx - ref.u)))
    mid = nxi // 2
    return Sample(eps=eps, error=err, ref_change=float(ref.change), resolution=f"n={ref.n}",
                  seconds=time.perf_counter() - start,
                  traces={"t": t, "approx": approx[:, mid], "reference": ref.u[:, mid],
                          "x": np.array([xi[mid]]), "quantity": "u", "params": {**params, "a": a, "b": b},
                          "approx_fn": lambda tt: module.u(xi[mid] * length(tt), tt, eps=eps, a=a, b=b,
                                                           modes=modes, **params, **kw)})


def _solve_for(fn, target: str, value: float, params: dict[str, float]) -> float:
    """The value of parameter ``target`` with ``fn(**params) = value`` (secant; ``fn`` linear in it)."""
    import inspect

    names = list(inspect.signature(fn).parameters)

    def f(x: float) -> float:
        p = {**params, target: x}
        return float(fn(*[p[n] for n in names])) - value

    x0, x1 = 0.0, 1.0
    f0, f1 = f(x0), f(x1)
    if f1 == f0:
        raise SpecError(f"{fn.__name__} does not depend on {target}", where="map")
    x2 = x1 - f1 * (x1 - x0) / (f1 - f0)
    if abs(f(x2)) > 1e-9 * max(1.0, abs(value)):
        raise SpecError(f"{fn.__name__} is not linear in {target}: cannot use it as a map axis", where="map")
    return x2


def _peak_energy(u: np.ndarray, xi: np.ndarray, ell: np.ndarray) -> float:
    """Peak over the window of int_0^l u_x^2 dx = int_0^1 w_xi^2 dxi / l (potential energy, twice)."""
    w_xi = np.gradient(u, xi, axis=1)
    return float(np.max(np.trapezoid(w_xi**2, xi, axis=1) / ell))


def map_point(spec, eps: float, values: dict[str, float], *, tmax: float = 2.0, nt: int = 161,
              nxi: int = 513, tol: float = 1e-5) -> dict[str, float]:
    """One point of a parameter map: full solve on ``0 <= t <= tmax/eps``, approximation error, growth.

    ``values`` are parameters by name, or derived module functions named in ``spec.map_axes`` (e.g.
    ``alpha``), which are turned into the parameter they are declared to set.  Returns ``error``
    (max |u - u_ref|), ``growth_pde`` (peak potential energy over the last two time units before
    ``t = tmax/eps`` over that of the first two, from the full PDE on ``nxi`` output points; energy that
    spreads to modes beyond ~nxi/2 is not resolved, so inside the spreading band this is a lower bound),
    ``growth_theory`` (the same ratio for
    ``sum_k k^2 |A_k|^2`` from the evaluator's amplitudes at ``tau = tmax``) and ``ref_change``.
    """
    import importlib

    from ..numerics.string import solve_string

    module = importlib.import_module(f"generated.{spec.name}")
    opts = spec._split_opts({})
    params, a, b = dict(opts["params"]), opts.get("a", [1.0]), opts.get("b", [0.0])
    axes = dict(spec.map_axes)
    for name, value in sorted(values.items()):
        if name in {p.symbol.name for p in spec.parameters}:
            params[name] = float(value)
    for name, value in sorted(values.items()):
        if name in axes:
            params[axes[name]] = _solve_for(getattr(module, name), axes[name], float(value), params)
        elif name not in params:
            raise SpecError(f"unknown map axis {name!r}", where="map",
                            hint=f"use parameters {sorted(params)} or {sorted(axes)}")
    length, rate, tension = reference_problem(spec, params, eps)
    T = tmax / eps
    t = np.unique(np.concatenate([np.linspace(0, 2, 41), np.linspace(2, T - 2, nt), np.linspace(T - 2, T, 41)]))
    xi = np.linspace(0.0, 1.0, nxi)
    ref = solve_string(length, rate, tension, a, b, t, xi, tol=tol, damping=reference_damping(spec, params, eps))
    ell = length(t)
    valid = t <= 1.0 / eps
    order1 = {"order": 1} if getattr(module, "ORDER", 1) > 1 else {}   # the map crosses the band: first order
    approx = module.u(xi[None, :] * ell[valid, None], t[valid, None], eps=eps, a=a, b=b, **params, **order1)
    first, last = t <= 2.0, t >= T - 2.0
    amp = module.amplitudes(np.array([0.0, tmax]), eps=eps, a=a, b=b,
                            **{k: v for k, v in params.items() if k in module.PARAMETERS})
    k = np.arange(1, amp.shape[0] + 1)[:, None]
    energy = np.sum(k**2 * np.abs(amp) ** 2, axis=0)
    return {"error": float(np.max(np.abs(approx - ref.u[valid]))), "ref_change": float(ref.change),
            "growth_pde": _peak_energy(ref.u[last], xi, ell[last]) / _peak_energy(ref.u[first], xi, ell[first]),
            "growth_theory": float(energy[1] / energy[0]), **{f"param_{n}": float(v) for n, v in params.items()}}


def modal_energy_figure(spec, module, eps: float, path, *, params: dict[str, float], a, b,
                        truncations: tuple[int, ...] = (2, 5, 20, 100), tmax: float = 1.0, ntau: int = 41,
                        modes: int = 64, **_ignored):
    """Modal energy over slow time: the exact infinite chain, its Galerkin truncations and the full PDE.

    For a derivation whose amplitude equations are an infinite chain (a :class:`~perturb.amplitude.Chain`),
    draws ``E_k(tau)/E(0)`` with the physical mode energy ``E_k`` proportional to ``k^2 |A_k|^2``
    (``omega_k = k pi``): the exact chain from the generated ``module.amplitudes``, the truncations to
    modes ``1..N`` (:func:`perturb.continuum.chain_numeric.truncated_amplitudes`) and the sine
    coefficients ``p_k`` of the full-PDE solution, ``E_k = (p_k'^2 + (k pi/l)^2 p_k^2)/2``
    (:func:`perturb.numerics.string.modal_coefficients`).  Returns ``(path, tau, energies)`` (energies:
    label -> array of shape (len(tau), modes)), or ``None`` when the amplitude equations are not a chain.
    """
    from ..numerics.string import modal_coefficients
    from ..verify import plot_modal_energy
    from .chain_numeric import truncated_amplitudes

    if not hasattr(module, "CHAIN_P"):  # the generated module of a chain names its coefficients:
        return None                     # not a chain, and no derivation (analyse) just to find that out
    solution = spec.analyse().solution
    if not isinstance(solution, Chain):
        return None
    if reference_belt(spec, params, eps) is not None:
        return None   # the belt's full-PDE modal coefficients (solve_belt) take minutes: no figure
    sol = solution.chain
    tau = np.linspace(0.0, tmax, ntau)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    size = max(a.size, b.size)
    a, b = np.pad(a, (0, size - a.size)), np.pad(b, (0, size - b.size))
    exact = module.amplitudes(tau, eps=eps, a=a, b=b, modes=max(modes, max(truncations)), **params)
    k = np.arange(1, exact.shape[0] + 1, dtype=float)[:, None]
    energies: dict[str, np.ndarray] = {}
    e_exact = k**2 * np.abs(exact) ** 2
    energies["exact chain"] = (e_exact / e_exact[:, 0].sum()).T
    values = {p.symbol: float(params.get(p.symbol.name, p.default if p.default is not None else 0.0))
              for p in spec.parameters}
    for n in truncations:
        amp = truncated_amplitudes(sol, values, exact[:, 0], n, tau)
        e = np.arange(1, n + 1, dtype=float)[:, None] ** 2 * np.abs(amp) ** 2
        energies[f"N = {n}"] = (e / e[:, 0].sum()).T
    length, rate, tension = reference_problem(spec, params, eps)
    p, pdot, _ = modal_coefficients(length, rate, tension, a, b, tau / eps, modes)
    omega = np.pi * np.arange(1, modes + 1)[None, :] / length(tau / eps)[:, None]
    e_pde = 0.5 * (pdot**2 + omega**2 * p**2)
    energies["full PDE"] = e_pde / e_pde[0].sum()
    path = plot_modal_energy(tau, energies, path,
                             title=f"modal energy over slow time (eps = {eps:g}; exact chain, truncations, full PDE)")
    return path, tau, energies
