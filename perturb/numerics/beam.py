r"""Reference solver for the elevator cable with bending stiffness (a tensioned beam), full problem.

Problem (scaled as the string of :mod:`perturb.numerics.string`), x from the fixed top, 0 < x < l(t):

    D²u + κ Du − ∂x(P ∂x u) + η ∂x⁴u = 0,   D = ∂t + l'(t) ∂x  (material derivative),

P = P(ζ, t) the tension in the material coordinate ζ = l(t) − x (e.g. 1 + Mζ, or
[1 + M(ζ − 1)](1 + γ sin Ωt)), η = EI/(tension scale · length²) > 0, κ >= 0 viscous damping of
the material velocity Du/Dt.  Each end is **pinned** (u = u_xx = 0) or **clamped** (u = u_x = 0).
Data: u(x, 0) and ∂u/∂t(x, 0) (partial derivative at fixed x, as in solve_string), either as sine
coefficients on [0, l(0)] (pinned ends only: sine data violate u_x = 0) or as callables of
ξ = x/l(0).

**Fixed domain.**  With ξ = x/l(t) ∈ (0, 1) and w(ξ, t) = u(ξ l, t): D = ∂t + c ∂ξ on w,
c = (1 − ξ) l'/l, and

    w_tt + 2c w_ξt + (1 − ξ)(l''/l − 2l'²/l²) w_ξ + c² w_ξξ + κ(w_t + c w_ξ)
        − l⁻² ∂ξ(P ∂ξ w) + η l⁻⁴ w_ξξξξ = 0,   P = P(l(1 − ξ), t).

**Discretisation: Legendre-Galerkin, restricted to the operator's lower modes.**  The polynomial
space is the polynomials of degree ≤ N + 3 on [0, 1] that satisfy the four end conditions, with an
L²-orthonormal basis φ_1..φ_N (null space of the end functionals in the orthonormal Legendre
basis, by SVD).  Integrating by parts (the boundary terms vanish for pinned and for clamped ends),

    q'' + (2f C1 + κI) q' + [(l''/l − 2f²) C1 + f² C2 + κ f C1 + l⁻² K_P(t) + η l⁻⁴ K4] q = 0,

f = l'/l, C1 = (φ_i, (1 − ξ)φ_j'), C2 = (φ_i, (1 − ξ)²φ_j''), K_P = (P φ_i', φ_j'),
K4 = (φ_i'', φ_j''), all by Gauss-Legendre quadrature on 2N + 24 nodes (exact for the polynomial
parts; K_P q is applied at the nodes without forming K_P).  The trial space actually used is
the span of the K lowest eigenfunctions of the t = 0 operator l⁻²K_P + ηl⁻⁴K4 computed in the
polynomial space of size N = 2K + 16: the discarded upper half of the polynomial spectrum is
spurious (eigenvalues ~ηN⁸) and would make the system needlessly stiff.  The K-mode system is
integrated by DOP853 at ``rtol`` (its highest frequency, ~Kπ√(1 + ηK²π²)/l, sets the step).  The
data are projected on the K modes (w_t(ξ, 0) = u_t + ξ l'(0) u_x, with u_x from a spectral
Legendre derivative).

**Proof of convergence.**  K is grown ×1.5 from ``modes`` until two successive solutions differ
by at most ``tol``·max|u| on the output grid; the finest K is then re-integrated at rtol/10 and
``change`` = (K change) + (tolerance change) must still be <= ``tol``; otherwise ConvergenceError.
With constant coefficients (a fixed length and a tension independent of t, checked on a grid) the
K-mode system ``q'' + κq' + Kq = 0`` is solved exactly in time by the eigenvectors of K (as
:func:`solve_beam_sine` does), and ``change`` is the K change alone.
The K change falls like K⁻⁴ or faster for data meeting the end conditions (eigenfunction
expansions of the beam operator; spectral for data in the span of a few modes), measured in
benchmarks/beam_solver.py.  K is capped at ``max_modes`` = 64 by default: beyond ~60 modes the
t = 0 eigenproblem (its condition grows like ηN⁸) loses accuracy on the low modes and the change
stops falling (measured: clamped, η = 1e-3, 2.7e-6 at K = 62 but 1.4e-5 at K = 93), and the solver
then refuses rather than return numbers.

:func:`beam_modes` gives the frequencies and mode shapes of the fixed-length beam with a
time-independent tension from the same discretisation (a symmetric eigenproblem), e.g. the clamped
modes, which have no closed form with tension.

Ill-posed input raises SpecError by name: l(t) <= 0, a negative tension, η <= 0 (η = 0 is the
string: use solve_string), negative or non-finite damping, an unknown end condition, data that
violate the end conditions, non-finite data, inconsistent length_rate/length_accel.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre as L
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ..errors import SpecError
from . import ConvergenceError
from .inputs import derivative_mismatch

Array = NDArray[np.float64]
Fn = Callable[[Array], Array]
ENDS = ("pinned", "clamped")


@dataclass(frozen=True)
class BeamSolution:
    """u[i, j] = u(x = xi[j] l(t[i]), t[i]); q[i, :] = Galerkin coefficients (basis of size n);
    change = estimated error relative to max|u|; history = ((N, change on reaching N), …)."""

    t: Array
    xi: Array
    u: Array
    q: Array
    n: int
    change: float
    history: tuple[tuple[int, float], ...] = ()


def _err(msg: str, hint: str, where: str = "solve_beam") -> SpecError:
    return SpecError(msg, hint=hint, where=where)


def _output_grid(t: ArrayLike, xi: ArrayLike, where: str) -> tuple[Array, Array]:
    """``(t, xi)`` as flat float arrays, refused by name unless ``t`` is finite, strictly increasing from 0
    and ``xi = x/l(t)`` lies in [0, 1] (the output grid of every beam solver)."""
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)) or t[0] != 0 or np.any(np.diff(t) <= 0):
        raise _err("output times t must be finite, strictly increasing and start at t = 0",
                   "e.g. np.linspace(0, 1/eps, 2001)", where)
    xi = np.asarray(xi, dtype=float).ravel()
    if xi.size == 0 or not np.all(np.isfinite(xi)) or np.min(xi) < 0 or np.max(xi) > 1:
        raise _err("output positions xi = x/l(t) must lie in [0, 1]", "e.g. np.linspace(0, 1, 33)", where)
    return t, xi


def _ends(bc: str | tuple[str, str]) -> tuple[str, str]:
    ends = (bc, bc) if isinstance(bc, str) else tuple(bc)
    if len(ends) != 2 or any(e not in ENDS for e in ends):
        raise _err(
            f"unknown end conditions {bc!r}",
            "bc = 'pinned' (u = u_xx = 0), 'clamped' (u = u_x = 0) or a pair (top x = 0, bottom x = l)",
        )
    return ends  # type: ignore[return-value]


class Basis:
    """L²(0, 1)-orthonormal polynomials of degree ≤ N + 3 meeting the end conditions."""

    def __init__(self, n: int, ends: tuple[str, str]) -> None:
        m = n + 4
        scale = np.sqrt(2 * np.arange(m) + 1.0)  # orthonormal Legendre on [0, 1]
        eye = np.diag(scale)
        rows = []
        for z, end in ((-1.0, ends[0]), (1.0, ends[1])):
            order = 2 if end == "pinned" else 1
            for d in (0, order):
                c = L.legder(eye, d, scl=2.0, axis=0) if d else eye
                row = L.legval(z, c)
                rows.append(row / np.max(np.abs(row)))
        _, sv, vt = np.linalg.svd(np.array(rows))
        if sv[-1] < 1e-12 * sv[0]:
            raise ConvergenceError("internal: the end conditions are not independent")
        self.n, self.m = n, m
        self.coef = eye @ vt[4:].T  # Legendre coefficients (in z = 2ξ − 1) of φ_1..φ_N

    def values(self, xi: Array, d: int = 0) -> Array:
        """φ_j^{(d)}(ξ) for ξ in [0, 1]: shape (len(xi), N)."""
        c = L.legder(self.coef, d, scl=2.0, axis=0) if d else self.coef
        return L.legval(2 * np.atleast_1d(np.asarray(xi, dtype=float)) - 1, c).T


@dataclass
class _Operators:
    basis: Basis
    xq: Array
    wq: Array
    phi: Array
    d1: Array
    c1: Array
    c2: Array
    k4: Array
    vec: Array  # trial functions ψ = φ @ vec (identity for the full polynomial space)

    def restrict(self, vec: Array) -> _Operators:
        """The operators on the span of ψ_k = Σ_j φ_j vec[j, k] (orthonormal columns)."""
        return _Operators(
            self.basis,
            self.xq,
            self.wq,
            self.phi @ vec,
            self.d1 @ vec,
            vec.T @ self.c1 @ vec,
            vec.T @ self.c2 @ vec,
            vec.T @ self.k4 @ vec,
            self.vec @ vec,
        )

    def values(self, xi: Array) -> Array:
        return self.basis.values(xi) @ self.vec


def _operators(n: int, ends: tuple[str, str]) -> _Operators:
    basis = Basis(n, ends)
    z, w = L.leggauss(2 * n + 24)
    xq, wq = (z + 1) / 2, w / 2
    phi, d1, d2 = (basis.values(xq, d) for d in (0, 1, 2))
    pw = phi * wq[:, None]
    return _Operators(
        basis,
        xq,
        wq,
        phi,
        d1,
        pw.T @ ((1 - xq)[:, None] * d1),
        pw.T @ (((1 - xq) ** 2)[:, None] * d2),
        (d2 * wq[:, None]).T @ d2,
        np.eye(n),
    )


def _stiffness(ops: _Operators, P: Array, ell: float, eta: float) -> Array:
    """l⁻² (P ψ_i', ψ_j') + η l⁻⁴ (ψ_i'', ψ_j'')."""
    return (ops.d1 * (P * ops.wq)[:, None]).T @ ops.d1 / ell**2 + (eta / ell**4) * ops.k4


def _modal_operators(
    k: int, ends: tuple[str, str], tension: Callable, eta: float, l0: float
) -> tuple[_Operators, Array]:
    """The first k eigenfunctions of the t = 0 beam operator (in a polynomial space of size
    2k + 16) as trial space: the spurious stiff polynomial modes (~ηN⁸) are left out."""
    ops = _operators(2 * k + 16, ends)
    P = _f(tension, l0 * (1 - ops.xq), np.zeros_like(ops.xq))
    A = _stiffness(ops, P, l0, eta)
    lam, vec = np.linalg.eigh(0.5 * (A + A.T))
    return ops.restrict(vec[:, :k]), np.sqrt(np.maximum(lam[:k], 0.0))


def _f(fun: Callable, *args: Array) -> Array:
    shape = np.broadcast(*args).shape
    return np.broadcast_to(np.asarray(fun(*args), dtype=float), shape).astype(float)


def _check(
    length: Fn, rate: Fn, accel: Fn, tension: Callable, eta: float, damping: float, t_end: float
) -> None:
    if not (np.isfinite(eta) and eta > 0):
        raise _err(
            f"the bending stiffness eta = {eta:g} is not a finite positive number",
            "eta = EI/(tension scale * length^2) > 0; for eta = 0 (no bending stiffness) use "
            "perturb.numerics.string.solve_string",
        )
    if not (np.isfinite(damping) and damping >= 0):
        raise _err(
            f"the damping coefficient kappa = {damping:g} is not a finite number >= 0",
            "pass damping = eps*kappa >= 0 (the coefficient of Du/Dt); 0 means undamped",
        )
    ts = np.linspace(0.0, t_end, max(2001, int(60 * t_end) + 1))
    ell = _f(length, ts)
    if not np.all(np.isfinite(ell)) or np.min(ell) <= 0:
        bad = int(np.argmax(~np.isfinite(ell) | (ell <= 0)))
        raise _err(
            f"the length l(t) = {ell[bad]:.4g} is not positive at t = {ts[bad]:.4g}; "
            "the beam has no domain there",
            f"end the run before t = {ts[bad]:.4g} (or make the retraction slower)",
        )
    for name, f, g in (("length_rate", rate, length), ("length_accel", accel, rate)):
        bad = derivative_mismatch(lambda s, g=g: _f(g, s), lambda s, f=f: _f(f, s), ts)
        if bad is not None:
            k, v, fd = bad
            raise _err(
                f"{name}({ts[k]:.4g}) = {v:.6g} but the derivative there is {fd:.6g}",
                "pass length_rate = dl/dt and length_accel = d2l/dt2 of the same length function",
            )
    frac = np.linspace(0.0, 1.0, 17)
    zz = ell[:, None] * frac[None, :]
    P = _f(tension, zz, np.broadcast_to(ts[:, None], zz.shape))
    if not np.all(np.isfinite(P)) or np.min(P) < 0:
        i, j = np.unravel_index(int(np.argmin(np.where(np.isfinite(P), P, -np.inf))), P.shape)
        raise _err(
            f"the tension P(zeta={zz[i, j]:.4g}, t={ts[i]:.4g}) = {P[i, j]:.4g} is negative "
            "(or not finite): the cable is compressed and the problem is not the tensioned beam",
            "the tension factor must stay >= 0, e.g. 1 + gamma sin(Omega t) needs |gamma| <= 1",
        )


def _data(u0: ArrayLike | Fn, l0: float, name: str) -> Fn:
    if callable(u0):
        return lambda xi: _f(u0, xi)
    c = np.atleast_1d(np.asarray(u0, dtype=float))
    if c.ndim != 1 or not np.all(np.isfinite(c)):
        raise _err(
            f"{name} must be a callable of xi or a 1-D array of finite sine coefficients",
            f"{name}[k-1] multiplies sin(k pi x/l0)",
        )
    k = np.arange(1, c.size + 1) * np.pi
    return lambda xi: np.sin(np.multiply.outer(np.asarray(xi, dtype=float), k)) @ c


def _check_ends(f: Fn, ends: tuple[str, str], name: str, scale: float) -> None:
    h = 1e-3
    for x0, s, end in ((0.0, 1.0, ends[0]), (1.0, -1.0, ends[1])):
        v = _f(f, x0 + s * h * np.arange(5.0))
        val = v[0]
        d1 = s * (-25 * v[0] + 48 * v[1] - 36 * v[2] + 16 * v[3] - 3 * v[4]) / (12 * h)
        d2 = (35 * v[0] - 104 * v[1] + 114 * v[2] - 56 * v[3] + 11 * v[4]) / (12 * h * h)
        der, what = (d2, "u_xx") if end == "pinned" else (d1, "u_x")
        if not np.isfinite(val) or abs(val) > 1e-9 * scale or abs(der) > 1e-4 * scale:
            raise _err(
                f"the data {name} violate the {end} end at xi = {x0:g} (u = {val:.3g}, "
                f"{what} = {der:.3g}, should be 0)",
                "sine data satisfy pinned ends only; for clamped ends pass callables that "
                "meet u = u_x = 0 (e.g. beam_modes shapes, or sin(pi xi)**2-type functions)",
            )


def _derivative(values: Array, ops: _Operators) -> Array:
    """d/dξ at the Gauss nodes of the function sampled there (Legendre projection, spectral)."""
    m = ops.xq.size
    vander = L.legvander(2 * ops.xq - 1, m - 1)
    c = (vander * ops.wq[:, None]).T @ values * (2 * np.arange(m) + 1)
    return L.legval(2 * ops.xq - 1, L.legder(c, scl=2.0))


def _integrate(
    ops: _Operators,
    length: Fn,
    rate: Fn,
    accel: Fn,
    tension: Callable,
    eta: float,
    kappa: float,
    y0: Array,
    t: Array,
    rtol: float,
) -> Array:
    """q at the output times from the K-mode Galerkin system, DOP853 at ``rtol``."""
    n = ops.c1.shape[0]
    k4 = eta * ops.k4
    d1t = ops.d1.T * ops.wq[None, :]

    zeta = 1 - ops.xq

    def rhs(tt: float, y: Array) -> Array:
        # scalar calls (no broadcasting helpers: this runs ~1e5 times per solve); P broadcasts itself
        ell, lp, lpp = (float(np.asarray(g(tt), dtype=float)) for g in (length, rate, accel))
        f = lp / ell
        P = np.asarray(tension(ell * zeta, tt), dtype=float)
        q, p = y[:n], y[n:]
        acc = (
            ops.c1 @ ((lpp / ell - 2 * f * f + kappa * f) * q + 2 * f * p)
            + f * f * (ops.c2 @ q)
            + d1t @ (P * (ops.d1 @ q)) / ell**2  # (P ψ_i', ψ_j') q without forming the matrix
            + k4 @ q / ell**4
            + kappa * p
        )
        return np.concatenate([p, -acc])

    scale = max(float(np.max(np.abs(y0))), 1e-300)
    sol = solve_ivp(
        rhs, (0.0, float(t[-1])), y0, method="DOP853", t_eval=t, rtol=rtol, atol=rtol * 1e-2 * scale
    )
    if not sol.success or sol.y.shape[1] != t.size or not np.all(np.isfinite(sol.y)):
        raise ConvergenceError(
            f"DOP853 failed on the beam Galerkin system ({n} modes): {sol.message}"
        )
    return sol.y[:n].T


def _confirmed_in_time(what: str, args: tuple, rtol: float, tol: float, xi: Array, out: Array, u: Array,
                       ch: float, sc: float, N: int, history: list) -> BeamSolution:
    """The solve at ``N`` modes (``args`` of :func:`_integrate`, times last) once more at ``rtol/10``: its
    change is added to the ``N`` change ``ch`` (relative to ``sc``); ConvergenceError naming ``what`` when
    the sum exceeds ``tol``."""
    t = args[-1]
    q2 = _integrate(*args, rtol / 10)
    u2 = q2 @ out.T
    total = ch + float(np.max(np.abs(u2 - u))) / sc
    history.append((N, total))
    if total > tol:
        raise ConvergenceError(f"{what} changed by {total - ch:.3g} when rtol was cut to {rtol / 10:g}: the time "
                               "integration is not converged (tighten rtol)")
    return BeamSolution(t, xi, u2, q2, N, total, tuple(history))


def solve_beam(
    length: Fn,
    length_rate: Fn,
    length_accel: Fn,
    tension: Callable[[Array, Array], Array],
    eta: float,
    u0: ArrayLike | Fn,
    u1: ArrayLike | Fn,
    t: ArrayLike,
    xi: ArrayLike,
    *,
    bc: str | tuple[str, str] = "pinned",
    damping: float = 0.0,
    modes: int = 12,
    tol: float = 1e-6,
    rtol: float = 1e-10,
    max_modes: int = 64,
) -> BeamSolution:
    """Solve the full beam problem (module docstring); return u at x = ξ l(t) with its error estimate.

    ``length``, ``length_rate``, ``length_accel``: l, l', l'' (vectorised callables of t);
    ``tension(zeta, t)``: P >= 0 in the material coordinate ζ = l − x; ``eta`` > 0: bending
    stiffness; ``u0``, ``u1``: u(x, 0) and ∂u/∂t(x, 0) as sine coefficients on [0, l(0)] or as
    callables of ξ = x/l(0); ``t``: increasing output times from 0; ``xi``: output fractions
    x/l(t); ``bc``: 'pinned', 'clamped' or a (top, bottom) pair; ``damping``: κ >= 0 of κ Du/Dt;
    ``modes``: starting number K of Galerkin modes (grown ×1.5 until converged, at most
    ``max_modes``); ``tol``: required relative change; ``rtol``: DOP853 tolerance (<= 1e-8; the finest
    solve is repeated at rtol/10).
    """
    ends = _ends(bc)
    t, xi = _output_grid(t, xi, "solve_beam")
    if not tol > 0 or not 0 < rtol <= 1e-8:
        raise _err(
            f"need tol > 0 and 0 < rtol <= 1e-8 (got tol={tol:g}, rtol={rtol:g})",
            "defaults: tol = 1e-6, rtol = 1e-10",
        )
    eta, damping = float(eta), float(damping)
    _check(length, length_rate, length_accel, tension, eta, damping, float(t[-1]))
    l0 = float(_f(length, np.zeros(1))[0])
    r0 = float(_f(length_rate, np.zeros(1))[0])
    f0, f1 = _data(u0, l0, "u0"), _data(u1, l0, "u1")
    xs = np.linspace(0.0, 1.0, 201)
    v0, v1 = f0(xs), f1(xs)
    if not (np.all(np.isfinite(v0)) and np.all(np.isfinite(v1))):
        raise _err("the initial data are not finite on [0, 1]", "pass finite data")
    scale = max(float(np.max(np.abs(v0))), float(np.max(np.abs(v1))), 0.0)
    if scale == 0:
        raise _err("the initial data are identically zero", "give nonzero u0 or u1")
    for f, name in ((f0, "u0"), (f1, "u1")):
        _check_ends(f, ends, name, scale)

    N = max(int(modes), 4)
    prev: Array | None = None
    history: list[tuple[int, float]] = []
    fixed = _fixed_coefficients(length, length_rate, tension, float(t[-1]))
    while N <= max_modes:
        ops, _ = _modal_operators(N, ends, tension, eta, l0)
        # w(ξ, 0) = u0, w_t(ξ, 0) = u_t + ξ l'(0) u_x = u1 + ξ (l'(0)/l0) ∂ξ u0
        g0 = f0(ops.xq)
        g1 = f1(ops.xq) + ops.xq * (r0 / l0) * _derivative(g0, ops)
        pw = ops.phi * ops.wq[:, None]
        y0 = np.concatenate([pw.T @ g0, pw.T @ g1])
        out = ops.values(xi)
        args = (ops, length, length_rate, length_accel, tension, eta, damping, y0, t)
        q = _modal_solution(ops, fixed, tension, eta, damping, y0, t) if fixed else _integrate(*args, rtol)
        u = q @ out.T
        if prev is not None:
            sc = max(float(np.max(np.abs(u))), 1e-300)
            ch = float(np.max(np.abs(u - prev))) / sc
            history.append((N, ch))
            if ch <= tol and fixed:            # exact in time: the K change is the whole estimate
                return BeamSolution(t, xi, u, q, N, ch, tuple(history))
            if ch <= tol:
                return _confirmed_in_time("the beam solve", args, rtol, tol, xi, out, u, ch, sc, N, history)
        prev = u
        N = (3 * N) // 2 + (3 * N) % 2
    raise ConvergenceError(
        f"the beam solver did not reach a relative change <= {tol:g} by {max_modes} modes "
        f"(history {history}); raise max_modes or tol, or shorten the run"
    )


class SineBasis:
    """The L²(0, 1)-orthonormal sines φ_j = √2 sin(jπξ), j = 1..N: every one meets the pinned end
    conditions (φ = φ'' = 0 at ξ = 0, 1), and they are the exact modes of the pinned beam with constant
    tension, so no spurious stiff modes arise (no restriction as in :func:`_modal_operators`)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.k = np.pi * np.arange(1, n + 1)

    def values(self, xi: Array, d: int = 0) -> Array:
        """φ_j^{(d)}(ξ): shape (len(xi), N)."""
        arg = np.multiply.outer(np.atleast_1d(np.asarray(xi, dtype=float)), self.k)
        f = (np.sin, np.cos, lambda z: -np.sin(z), lambda z: -np.cos(z))[d % 4]
        return np.sqrt(2.0) * self.k**d * f(arg)


def _sine_operators(n: int) -> _Operators:
    """:class:`_Operators` on the sine basis, Gauss-Legendre quadrature on 4N + 40 nodes (the integrands
    are trigonometric of frequency <= 2Nπ times polynomials of degree <= 2: resolved to round-off)."""
    basis = SineBasis(n)
    z, w = L.leggauss(4 * n + 40)
    xq, wq = (z + 1) / 2, w / 2
    phi, d1, d2 = (basis.values(xq, d) for d in (0, 1, 2))
    pw = phi * wq[:, None]
    return _Operators(basis, xq, wq, phi, d1, pw.T @ ((1 - xq)[:, None] * d1),
                      pw.T @ (((1 - xq) ** 2)[:, None] * d2), np.diag(basis.k**4), np.eye(n))


def _fixed_coefficients(length: Fn, rate: Fn, tension: Callable, t_end: float) -> float:
    """The length ``l0`` if the problem has constant coefficients on ``[0, t_end]`` (``l' = 0`` and a
    tension independent of ``t``, on a grid of 201 times x 17 positions), else ``0.0``."""
    ts = np.linspace(0.0, t_end, 201)
    ell, lp = _f(length, ts), _f(rate, ts)
    if np.any(lp != 0) or np.any(ell != ell[0]):
        return 0.0
    z = np.linspace(0.0, float(ell[0]), 17)
    P = _f(tension, z[None, :], ts[:, None])
    return float(ell[0]) if np.all(P == P[:1]) else 0.0


def _modal_solution(ops: _Operators, ell: float, tension: Callable, eta: float, kappa: float, y0: Array,
                    t: Array) -> Array:
    """q(t) of ``q'' + kappa q' + K q = 0`` with the constant symmetric ``K`` (:func:`_stiffness`), exactly:
    ``K = Q diag(lambda) Q^T`` decouples it into damped oscillators ``r'' + kappa r' + lambda r = 0``,
    solved in closed form (``e^{-kappa t/2}(r0 cos(w t) + (r0' + kappa r0/2) sin(w t)/w)``,
    ``w = sqrt(lambda - kappa^2/4)``; the over-damped case through complex ``w``)."""
    n = ops.c1.shape[0]
    P = _f(tension, ell * (1 - ops.xq), np.zeros_like(ops.xq))
    K = _stiffness(ops, P, ell, eta)
    return _damped_modes(K, kappa, y0[:n], y0[n:], t)


def _damped_modes(K: Array, kappa: float, q0: Array, v0: Array, t: Array) -> Array:
    """q(t) of ``q'' + kappa q' + K q = 0``, ``q(0) = q0``, ``q'(0) = v0``, for a constant symmetric ``K``:
    ``K = Q diag(lambda) Q^T`` decouples it into damped oscillators, each in closed form
    ``e^{-kappa t/2}(r0 cos(w t) + (r0' + kappa r0/2) sin(w t)/w)``, ``w = sqrt(lambda - kappa^2/4)``
    (complex when over-damped; ``sin(w t)/w -> t`` at ``w = 0``)."""
    lam, Q = np.linalg.eigh(0.5 * (K + K.T))
    r0, r1 = Q.T @ q0, Q.T @ v0
    w = np.sqrt((lam - kappa**2 / 4).astype(complex))
    tt = t[:, None]
    sinc = np.where(np.abs(w) > 0, np.sin(w * tt) / np.where(np.abs(w) > 0, w, 1), tt)
    r = np.exp(-kappa * tt / 2) * (r0 * np.cos(w * tt) + (r1 + kappa * r0 / 2) * sinc)
    return np.real(r) @ Q.T


def solve_beam_sine(
    length: Fn,
    length_rate: Fn,
    length_accel: Fn,
    tension: Callable[[Array, Array], Array],
    eta: float,
    a: ArrayLike,
    b: ArrayLike,
    t: ArrayLike,
    xi: ArrayLike,
    *,
    damping: float = 0.0,
    modes: int = 8,
    tol: float = 1e-6,
    rtol: float = 1e-10,
    max_modes: int = 96,
) -> BeamSolution:
    """The full pinned beam problem (module docstring) by sine-Galerkin in ξ: the cheap reference for
    pinned ends.

    Same equation and fixed-domain form as :func:`solve_beam`, on the orthonormal sines
    :class:`SineBasis` (exact modes of the constant-tension pinned beam: the Galerkin matrices are
    ``C1``, ``C2``, ``K_P`` by quadrature and ``K4 = diag((jπ)⁴)``), integrated by DOP853; the same proof
    of convergence (N grown ×1.5 from ``modes`` until two solutions differ by <= ``tol``·max|u|, then
    the finest repeated at rtol/10).  The data are **sine coefficients of the fixed-domain field**:
    ``w(ξ, 0) = Σ a_k sin kπξ`` and ``∂_t w(ξ, 0)|_ξ = Σ b_k sin kπξ`` (the time derivative at fixed
    ξ = x/l(t), the multiple-scales derivation's convention); they meet the pinned ends at t = 0
    (``u_t`` at fixed ``x`` would not on a moving domain: ``u_t + l' u_x = 0`` at ``x = l``).  For sine
    data the coefficients of the solution decay fast (measured in benchmarks/beam_sine.py).
    """
    t, xi = _output_grid(t, xi, "solve_beam_sine")
    if not tol > 0 or not 0 < rtol <= 1e-8:
        raise _err(f"need tol > 0 and 0 < rtol <= 1e-8 (got tol={tol:g}, rtol={rtol:g})",
                   "defaults: tol = 1e-6, rtol = 1e-10", "solve_beam_sine")
    eta, damping = float(eta), float(damping)
    _check(length, length_rate, length_accel, tension, eta, damping, float(t[-1]))
    coef = []
    for c, name in ((a, "a"), (b, "b")):
        c = np.atleast_1d(np.asarray(c, dtype=float))
        if c.ndim != 1 or not np.all(np.isfinite(c)):
            raise _err(f"{name} must be a 1-D array of finite sine coefficients",
                       f"{name}[k-1] multiplies sin(k pi xi)", "solve_beam_sine")
        coef.append(c)
    if not (np.any(coef[0]) or np.any(coef[1])):
        raise _err("the initial data are identically zero", "give nonzero a or b", "solve_beam_sine")
    N = max(int(modes), len(coef[0]), len(coef[1]), 4)
    prev: Array | None = None
    history: list[tuple[int, float]] = []
    fixed = _fixed_coefficients(length, length_rate, tension, float(t[-1]))
    while N <= max_modes:
        ops = _sine_operators(N)
        y0 = np.concatenate([np.pad(c, (0, N - c.size)) / np.sqrt(2.0) for c in coef])
        out = ops.values(xi)
        args = (ops, length, length_rate, length_accel, tension, eta, damping, y0, t)
        q = _modal_solution(ops, fixed, tension, eta, damping, y0, t) if fixed else _integrate(*args, rtol)
        u = q @ out.T
        if prev is not None:
            sc = max(float(np.max(np.abs(u))), 1e-300)
            ch = float(np.max(np.abs(u - prev))) / sc
            history.append((N, ch))
            if ch <= tol and fixed:            # exact in time: the N change is the whole estimate
                return BeamSolution(t, xi, u, q, N, ch, tuple(history))
            if ch <= tol:
                return _confirmed_in_time("the sine-Galerkin beam solve", args, rtol, tol, xi, out, u, ch, sc,
                                          N, history)
        prev = u
        N = (3 * N) // 2 + (3 * N) % 2
    raise ConvergenceError(
        f"the sine-Galerkin beam solver did not reach a relative change <= {tol:g} by {max_modes} modes "
        f"(history {history}); raise max_modes or tol, or shorten the run")


def solve_beam_modes(
    modes: Callable[[Array, int, int], tuple[Array, Array]],
    ell: float,
    tension: Callable[[Array, Array], Array],
    eta: float,
    a: ArrayLike,
    b: ArrayLike,
    t: ArrayLike,
    xi: ArrayLike,
    *,
    damping: float = 0.0,
    start: int = 8,
    tol: float = 1e-8,
    max_modes: int = 192,
    nodes: int | None = None,
) -> BeamSolution:
    """The full beam on a fixed length ``ell`` with a time-independent tension, by Galerkin on given
    orthonormal modes (e.g. the clamped modes of a generated evaluator), exact in time.

    ``modes(z, K, d)`` returns ``(omega (K,), d-th derivatives of the shapes at z (K, len(z)))`` of K
    L²(0, 1)-orthonormal functions meeting the end conditions.  The Galerkin matrices are computed
    afresh by Gauss-Legendre on ``nodes`` (default 8K + 64) points: the mass ``(φ_i, φ_j)`` must be the
    identity (to 1e-10, else refused: the modes are not orthonormal), the stiffness
    ``S = l⁻² (P φ_i', φ_j') + η l⁻⁴ (φ_i'', φ_j'')`` with the full tension P (every coupling kept);
    ``q'' + κ q' + S q = 0`` is solved exactly by the eigenvectors of S (:func:`_damped_modes`, as
    :func:`_modal_solution`).  The data ``a``, ``b`` are coefficients of ``w(ξ, 0)``, ``w_t(ξ, 0)`` on the modes.  K grows
    ×1.5 from ``start`` until two solutions differ by <= ``tol``·max|u| (``change``).  No polynomial
    eigenproblem is involved, so K is not limited by its conditioning (:func:`solve_beam`, ~60 modes).
    """
    t, xi = _output_grid(t, xi, "solve_beam_modes")
    if not (np.isfinite(ell) and ell > 0 and np.isfinite(eta) and eta > 0 and np.isfinite(damping)
            and damping >= 0 and tol > 0):
        raise _err(f"need ell > 0, eta > 0, damping >= 0, tol > 0 (got {ell}, {eta}, {damping}, {tol})",
                   "pass the scaled fixed-length problem", "solve_beam_modes")
    ts = np.linspace(0.0, float(t[-1]), 201)
    z = np.linspace(0.0, float(ell), 17)
    P0 = _f(tension, z[None, :], ts[:, None])
    if not np.all(P0 == P0[:1]):
        raise _err("the tension depends on t: solve_beam_modes is exact in time for constant coefficients only",
                   "use solve_beam (DOP853)", "solve_beam_modes")
    coef = [np.atleast_1d(np.asarray(c, dtype=float)) for c in (a, b)]
    if any(c.ndim != 1 or not np.all(np.isfinite(c)) for c in coef) or not any(np.any(c) for c in coef):
        raise _err("a, b must be finite 1-D mode coefficients, not all zero", "a[k-1] multiplies phi_k",
                   "solve_beam_modes")
    K = max(int(start), coef[0].size, coef[1].size, 4)
    prev: Array | None = None
    history: list[tuple[int, float]] = []
    while K <= max_modes:
        zq, wq = L.leggauss(nodes or 8 * K + 64)
        xq, wq = (zq + 1) / 2, wq / 2
        _, ph = modes(xq, K, 0)
        _, d1 = modes(xq, K, 1)
        _, d2 = modes(xq, K, 2)
        mass = (ph * wq) @ ph.T
        if np.max(np.abs(mass - np.eye(K))) > 1e-10:
            raise _err(f"the given modes are not orthonormal on [0, 1] (mass matrix off by "
                       f"{np.max(np.abs(mass - np.eye(K))):.2e})", "pass L2-orthonormal modes", "solve_beam_modes")
        P = _f(tension, ell * (1 - xq), np.zeros_like(xq))
        S = (d1 * (P * wq)) @ d1.T / ell**2 + (eta / ell**4) * (d2 * wq) @ d2.T
        q = _damped_modes(S, damping, *(np.pad(c, (0, K - c.size)) for c in coef), t)
        u = q @ modes(xi, K, 0)[1]
        if prev is not None:
            sc = max(float(np.max(np.abs(u))), 1e-300)
            ch = float(np.max(np.abs(u - prev))) / sc
            history.append((K, ch))
            if ch <= tol:
                return BeamSolution(t, xi, u, q, K, ch, tuple(history))
        prev = u
        K = (3 * K) // 2 + (3 * K) % 2
    raise ConvergenceError(f"the modal beam solver did not reach a relative change <= {tol:g} by {max_modes} "
                           f"modes (history {history}); raise max_modes or tol")


def beam_modes(
    eta: float,
    *,
    bc: str | tuple[str, str] = "pinned",
    tension: Callable[[Array], Array] | None = None,
    length: float = 1.0,
    n: int = 48,
    xi: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Frequencies ω_k (ascending) and L²(0, 1)-normalised mode shapes of the fixed beam.

    Solves −l⁻² (P w')' + η l⁻⁴ w'''' = ω² w on 0 < ξ < 1 (ξ = x/l, P = ``tension(zeta)`` with
    ζ = l(1 − ξ), default 1; ``tension`` may be 0 for a pure beam) with the Galerkin basis of size n
    (the lower half of the spectrum is accurate).  Returns (omega of shape (n,), shapes of shape
    (n, len(xi)) at ``xi``, default 101 points), each shape with a positive slope or value near ξ=0.
    """
    ends = _ends(bc)
    if not (np.isfinite(eta) and eta > 0) or not (np.isfinite(length) and length > 0):
        raise _err(
            f"need eta > 0 and length > 0 (got eta={eta:g}, length={length:g})",
            "for eta = 0 the modes are the string's",
            "beam_modes",
        )
    ops = _operators(int(n), ends)
    P = np.ones_like(ops.xq) if tension is None else _f(tension, length * (1 - ops.xq))
    if not np.all(np.isfinite(P)) or np.min(P) < 0:
        raise _err("the tension is negative or not finite", "pass P(zeta) >= 0", "beam_modes")
    A = _stiffness(ops, P, length, eta)
    lam, vec = np.linalg.eigh(0.5 * (A + A.T))
    xi = np.linspace(0.0, 1.0, 101) if xi is None else np.asarray(xi, dtype=float).ravel()
    shapes = (ops.basis.values(xi) @ vec).T
    probe = ops.basis.values(np.array([0.05])) @ vec
    shapes *= np.sign(probe[0])[:, None]
    return np.sqrt(np.maximum(lam, 0.0)), shapes


__all__ = ["BeamSolution", "SineBasis", "beam_modes", "solve_beam", "solve_beam_modes", "solve_beam_sine"]
