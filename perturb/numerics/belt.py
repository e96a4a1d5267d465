r"""Reference solvers for the axially moving string of fixed length (a belt).

Problem (scaled; Suweken & van Horssen, JSV 2003), on 0 < x < 1:

    u_tt + 2V(t) u_xt + V'(t) u_x + (V² − 1) u_xx = 0,   u(0, t) = u(1, t) = 0,
    u(x, 0) = Σ a_k sin kπx,   u_t(x, 0) = Σ b_k sin kπx,

with the belt speed V(t) (e.g. ε(V0 + α sin Ωt)), |V| < 1 (sub-critical).  ``b`` is the sine series
of the *partial* derivative ∂u/∂t at fixed x (not of the material velocity u_t + V u_x).  The
operator factors as D² − ∂x², D = ∂t + V∂x, so the problem is hyperbolic with characteristic speeds
V ± 1.  Sine data are incompatible with the equation at the corners unless V(0) = V'(0) = 0
(u_tt = 0 at x = 0 needs 2V u_xt + V' u_x = 0 there): second derivatives jump along the
characteristics through the corners, so u is C¹ but not C².

Two independent solvers:

:func:`solve_belt` — **Galerkin method of lines** in the sine basis, u = Σ_{k≤N} q_k(t) sin kπx.
Projecting with 2∫_0^1 · sin jπx dx gives exactly (no ε-truncation)

    q_j'' + 2V Σ_k G_jk q_k' + V' Σ_k G_jk q_k + (1 − V²) j²π² q_j = 0,
    G_jk = 2∫_0^1 sin(jπx) kπ cos(kπx) dx = 4jk/(j² − k²) for j + k odd, 0 otherwise

(:func:`gyroscopic_matrix`; G is skew: the Coriolis term), q_k(0) = a_k, q_k'(0) = b_k exactly.
It is integrated by DOP853 at ``rtol``.  **Proof of convergence**: N is doubled (N → 2N → …)
until two successive solutions differ by at most ``tol``·max|u| on the output grid, then the finest
N is re-integrated at rtol/10; ``change`` = (N-doubling change) + (tolerance change), and
:class:`~perturb.numerics.ConvergenceError` is raised if ``tol`` is not reached by ``max_modes``.
Because u is only C¹ the sine coefficients decay like k⁻³ and the truncation error like N⁻²
(measured in benchmarks/belt_solver.py), so the reported doubling change over-estimates the error
of the returned (finer) solution by about 3.

:func:`belt_dalembert` — **exact solution by characteristics**.  With S(t) = ∫_0^t V, A(t) = t + S,
B(t) = t − S (both increasing when |V| < 1), every solution is u = F(x − A(t)) + G(x + B(t)),
F and G fixed on [0, 1] by the data:

    F = ((1 − V(0)) f − ∫_0^x g)/2,  G = ((1 + V(0)) f + ∫_0^x g)/2   (f = u(·,0), g = u_t(·,0)),

and extended by the end conditions, F(−A(t)) = −G(B(t)) and G(1 + B(t)) = −F(1 − A(t)): each
out-of-range argument is reflected (a scalar Newton solve for t* = A⁻¹ or B⁻¹) until it lies in
[0, 1].  No discretisation: the error is rounding and the ~1e-14 Chebyshev fit of S; ``change``
is the measured effect of refitting V on different panels.

Ill-posed input raises SpecError by name: non-finite data or times, |V| ≥ 1 somewhere on the run
(the belt is at or beyond the critical speed and the problem is no longer hyperbolic-well-posed
with two end conditions), a ``dV`` that is not the derivative of ``V``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ..errors import SpecError
from . import ConvergenceError
from .cheb import Piecewise
from .inputs import derivative_mismatch

Array = NDArray[np.float64]
Fn = Callable[[Array], Array]


@dataclass(frozen=True)
class BeltSolution:
    """u[i, j] = u(x[j], t[i]); q[i, k−1], qdot[i, k−1] = sine coefficient of u, u_t (mode k).

    ``modes`` = N of the returned (finest) Galerkin solve (0 for the exact solver); ``change`` =
    estimated error relative to max|u|; ``history`` = ((N, change on reaching N), …) for the
    Galerkin solve, ((0, change),) for the exact one.
    """

    t: Array
    x: Array
    u: Array
    q: Array
    qdot: Array
    modes: int
    change: float
    history: tuple[tuple[int, float], ...] = ()


def _err(msg: str, hint: str, where: str) -> SpecError:
    return SpecError(msg, hint=hint, where=where)


def gyroscopic_matrix(n: int) -> Array:
    """G_jk = 2∫_0^1 sin(jπx) ∂x sin(kπx) dx = 4jk/(j² − k²) if j + k is odd, else 0 (skew)."""
    k = np.arange(1, n + 1, dtype=float)
    j = k[:, None]
    odd = ((np.arange(1, n + 1)[:, None] + np.arange(1, n + 1)[None, :]) % 2) == 1
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(odd, 4 * j * k[None, :] / (j**2 - k[None, :] ** 2), 0.0)
    return g


def _vec(f: Callable, t: Array) -> Array:
    return np.broadcast_to(np.asarray(f(t), dtype=float), np.shape(t)).astype(float)


def _check_data(
    V: Fn, dV: Fn | None, a: ArrayLike, b: ArrayLike, t: ArrayLike, x: ArrayLike, where: str
) -> tuple[Array, Array, Array, Array]:
    a = np.atleast_1d(np.asarray(a, dtype=float))
    b = np.atleast_1d(np.asarray(b, dtype=float))
    if a.ndim != 1 or b.ndim != 1 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise _err(
            "a and b must be 1-D arrays of finite sine coefficients",
            "a[k-1] multiplies sin(k pi x) in u(x, 0), b[k-1] in u_t(x, 0)",
            where,
        )
    if not (np.any(a) or np.any(b)):
        raise _err("the initial data are identically zero", "give a nonzero a or b", where)
    n = max(a.size, b.size)
    a, b = np.pad(a, (0, n - a.size)), np.pad(b, (0, n - b.size))
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)) or t[0] != 0 or np.any(np.diff(t) <= 0):
        raise _err(
            "output times t must be finite, strictly increasing and start at t = 0",
            "e.g. np.linspace(0, 1/eps, 2001)",
            where,
        )
    x = np.asarray(x, dtype=float).ravel()
    if x.size == 0 or not np.all(np.isfinite(x)) or np.min(x) < 0 or np.max(x) > 1:
        raise _err(
            "output positions x must be finite and lie in [0, 1]",
            "e.g. np.linspace(0, 1, 33)",
            where,
        )
    ts = np.linspace(0.0, t[-1], max(2001, int(60 * t[-1]) + 1))
    v = _vec(V, ts)
    if not np.all(np.isfinite(v)):
        raise _err("the belt speed V(t) is not finite on the run", "pass a finite V(t)", where)
    if np.max(np.abs(v)) >= 1:
        i = int(np.argmax(np.abs(v)))
        raise _err(
            f"the belt speed |V({ts[i]:.4g})| = {abs(v[i]):.4g} is not below the wave speed 1: "
            "at or beyond the critical speed the problem is ill-posed (V^2 - 1 >= 0)",
            "the scaled speed eps*(V0 + alpha sin Omega t) must stay in (-1, 1): reduce eps, V0 or alpha",
            where,
        )
    if dV is not None:
        bad = derivative_mismatch(lambda s: _vec(V, s), lambda s: _vec(dV, s), ts)
        if bad is not None:
            k, dv, fd = bad
            raise _err(
                f"dV({ts[k]:.4g}) = {dv:.6g} but the derivative of V there is {fd:.6g}",
                "pass dV = dV/dt of the same speed function",
                where,
            )
    return a, b, t, x


def _galerkin(
    V: Fn, dV: Fn, a: Array, b: Array, t: Array, n: int, rtol: float
) -> tuple[Array, Array]:
    """q, q' of shape (len(t), n) from the N = n Galerkin system, DOP853 at rtol."""
    g = gyroscopic_matrix(n)
    k2 = (np.pi * np.arange(1, n + 1)) ** 2
    y0 = np.concatenate(
        [np.pad(a[:n], (0, max(0, n - a.size))), np.pad(b[:n], (0, max(0, n - b.size)))]
    )

    def rhs(tt: float, y: Array) -> Array:
        v, dv = float(V(np.asarray(tt))), float(dV(np.asarray(tt)))
        q, p = y[:n], y[n:]
        return np.concatenate([p, -g @ (2 * v * p + dv * q) - (1 - v * v) * k2 * q])

    scale = float(max(np.max(np.abs(a)), np.max(np.abs(b)) / np.pi))
    sol = solve_ivp(
        rhs, (0.0, float(t[-1])), y0, method="DOP853", t_eval=t, rtol=rtol, atol=rtol * 1e-2 * scale
    )
    if not sol.success or sol.y.shape[1] != t.size or not np.all(np.isfinite(sol.y)):
        raise ConvergenceError(
            f"DOP853 failed on the belt Galerkin system (N = {n}): {sol.message}"
        )
    return sol.y[:n].T, sol.y[n:].T


def solve_belt(
    V: Fn,
    dV: Fn,
    a: ArrayLike,
    b: ArrayLike,
    t: ArrayLike,
    x: ArrayLike,
    *,
    modes: int | None = None,
    tol: float = 1e-6,
    rtol: float = 1e-11,
    max_modes: int = 512,
) -> BeltSolution:
    """The full belt problem (module docstring) by the sine Galerkin method, with proof of convergence.

    ``V(t)``, ``dV(t)``: belt speed and its derivative (vectorised or scalar callables); ``a``,
    ``b``: sine coefficients of u(x, 0) and ∂u/∂t(x, 0); ``t``: increasing output times from 0;
    ``x``: output positions in [0, 1]; ``modes``: starting N (default 16 × the highest mode of the
    data, at least 32); ``tol``: required relative change; ``rtol``: integrator tolerance (<= 1e-10).
    Returns :class:`BeltSolution` (q, qdot: the first N coefficients of the finest solve).
    """
    where = "solve_belt"
    a, b, t, x = _check_data(V, dV, a, b, t, x, where)
    if not tol > 0 or not (0 < rtol <= 1e-10):
        raise _err(
            f"need tol > 0 and 0 < rtol <= 1e-10 (got tol={tol:g}, rtol={rtol:g})",
            "defaults: 1e-6, 1e-11",
            where,
        )
    kmax = int(np.max(np.nonzero(np.abs(a) + np.abs(b))[0])) + 1
    n = max(int(modes) if modes else 16 * kmax, kmax, 2)
    basis = lambda m: np.sin(np.pi * np.outer(x, np.arange(1, m + 1)))
    prev: Array | None = None
    history: list[tuple[int, float]] = []
    while n <= max_modes:
        q, _ = _galerkin(V, dV, a, b, t, n, rtol)
        u = q @ basis(n).T
        if prev is not None:
            scale = max(float(np.max(np.abs(u))), 1e-300)
            ch = float(np.max(np.abs(u - prev))) / scale
            history.append((n, ch))
            if ch <= tol:
                q2, qd2 = _galerkin(V, dV, a, b, t, n, rtol / 10)
                u2 = q2 @ basis(n).T
                ch_t = float(np.max(np.abs(u2 - u))) / scale
                history.append((n, ch + ch_t))
                if ch + ch_t > tol:
                    raise ConvergenceError(
                        f"the belt Galerkin solve changed by {ch_t:.3g} when rtol was cut to "
                        f"{rtol / 10:g}: the time integration is not converged (tighten rtol)"
                    )
                return BeltSolution(t, x, u2, q2, qd2, n, ch + ch_t, tuple(history))
        prev = u
        n *= 2
    raise ConvergenceError(
        f"the belt Galerkin solver did not reach a relative change <= {tol:g} by N = {max_modes} "
        f"modes (history {history}); raise max_modes or tol, or shorten the run"
    )


def _dalembert(V: Fn, a: Array, b: Array, t: Array, x: Array, width: float) -> Array:
    t_end = float(t[-1])
    vfit = Piecewise.fit(lambda s: _vec(V, s), 0.0, t_end, panel_width=width)
    one_p = Piecewise(vfit.a, vfit.b, vfit.coef.copy())
    one_p.coef[:, 0] += 1.0  # 1 + V
    one_m = Piecewise(vfit.a, vfit.b, -vfit.coef)
    one_m.coef[:, 0] += 1.0  # 1 − V
    A, B = one_p.antideriv(0.0), one_m.antideriv(0.0)  # A = t + S, B = t − S
    v0 = float(_vec(V, np.zeros(1))[0])
    k = np.arange(1, a.size + 1) * np.pi

    def f(y: Array) -> Array:
        return np.sin(np.multiply.outer(y, k)) @ a

    def ig(y: Array) -> Array:  # ∫_0^y u_t(s, 0) ds
        return (1 - np.cos(np.multiply.outer(y, k))) @ (b / k)

    T, X = np.meshgrid(t, x, indexing="ij")
    out = np.zeros(T.size)
    # u = F(x − A(t)) + G(x + B(t)): follow each of the two terms through its reflections
    for start_f, start in ((True, X - A(T)), (False, X + B(T))):
        sign = np.ones(T.size)
        kind = np.full(T.size, start_f)  # True: F is wanted at y, False: G
        y = start.ravel().copy()
        while True:
            bad_f = kind & (y < 0)
            bad_g = ~kind & (y > 1)
            if not (np.any(bad_f) or np.any(bad_g)):
                break
            if np.any(bad_f):  # F(−A(t*)) = −G(B(t*))
                ts = A.inverse(-y[bad_f], one_p)
                y[bad_f] = B(ts)
                kind[bad_f] = False
                sign[bad_f] *= -1
            if np.any(bad_g):  # G(1 + B(t*)) = −F(1 − A(t*))
                idx = np.nonzero(bad_g)[0]
                ts = B.inverse(y[idx] - 1.0, one_m)
                y[idx] = 1.0 - A(ts)
                kind[idx] = True
                sign[idx] *= -1
        yc = np.clip(y, 0.0, 1.0)
        fy, iy = f(yc), ig(yc)
        val = np.where(kind, ((1 - v0) * fy - iy) / 2, ((1 + v0) * fy + iy) / 2)
        out += sign * val
    return out.reshape(T.shape)


def belt_dalembert(V: Fn, a: ArrayLike, b: ArrayLike, t: ArrayLike, x: ArrayLike) -> BeltSolution:
    """The exact solution of the belt problem by reflected characteristics (module docstring).

    Same data as :func:`solve_belt` (``dV`` is not needed).  ``q``/``qdot`` are empty (shape
    (len(t), 0)); ``change`` = max|u − u'| / max|u|, u' computed with S = ∫V fitted on a
    different set of Chebyshev panels (width 0.3 instead of 0.5): the effect of the fit.
    """
    where = "belt_dalembert"
    a, b, t, x = _check_data(V, None, a, b, t, x, where)
    u = _dalembert(V, a, b, t, x, 0.5)
    other = _dalembert(V, a, b, t, x, 0.3)
    ch = float(np.max(np.abs(u - other))) / max(float(np.max(np.abs(u))), 1e-300)
    empty = np.zeros((t.size, 0))
    return BeltSolution(t, x, u, empty, empty, 0, ch, ((0, ch),))


def paper_belt(eps: float, *, v0: float, alpha: float, omega: float) -> tuple[Fn, Fn]:
    """(V, dV) of V = ε(V0 + α sin Ωt)."""
    return (
        lambda t: eps * (v0 + alpha * np.sin(omega * np.asarray(t, dtype=float))),
        lambda t: eps * alpha * omega * np.cos(omega * np.asarray(t, dtype=float)),
    )


__all__ = ["BeltSolution", "belt_dalembert", "gyroscopic_matrix", "paper_belt", "solve_belt"]
