r"""Reference solver for the full (un-truncated) moving-string PDE.

Problem (contract 4), on 0 < x < l(t), x measured from the fixed top:

    D²u/Dt² − ∂x(P ∂x u) = 0,   D/Dt = ∂t + l'(t) ∂x,   u(0, t) = u(l(t), t) = 0,
    u(x, 0) = Σ a_k sin(kπx/l(0)),   u_t(x, 0) = Σ b_k sin(kπx/l(0)).

**Material coordinate.**  With ζ = l(t) − x (distance from the car end) and u(x, t) = w(ζ, t),
∂t|ζ = ∂t|x + l'∂x = D/Dt and ∂x = −∂ζ, so the problem is the variable-speed wave equation

    w_tt = ∂ζ(P(ζ, t) ∂ζ w),  0 < ζ < l(t),  w(0, t) = 0 (car),  w(l(t), t) = 0 (top, moving),

with w(ζ, 0) = u(l0 − ζ, 0) and w_t(ζ, 0) = u_t + l'(0) u_x.  (Sine data violate w_t(0, 0) = 0: the
kink starts at the car end, as the issue says: u_t(l0, 0) = −l'(0) u_x(l0, 0) is not satisfied.)

**Separable tension, travel-time coordinates.**  For P = p(ζ) q(t) (both paper cases:
P = 1 + Mζ, and P = [1 + M(ζ − 1)](1 + γ sin Ωt); q is normalised to q(0) = 1), put

    s = ∫_0^ζ dζ'/√p  (travel time),    τ = ∫_0^t √q dt'  (rescaled time),

which turns the equation into w_ττ + a w_τ = w_ss + b w_s with a = ∂τ ln √q and b = ∂s ln √p, and
the Liouville substitution w = p^{-1/4} q^{-1/4} v removes the first-order terms:

    v_ττ − v_ss = W v,   W = [q_tt/(4q²) − 5q_t²/(16q³)] − [p_ζζ/4 − p_ζ²/(16p)],

a unit-speed wave equation with a small potential (W = M²/(16(1 + Mζ)) in case (i), O(γ) in
case (ii)) on 0 < s < s_b(τ) = s(l(t(τ))).  It is solved by the characteristic-lattice scheme of
:mod:`perturb.numerics.characteristics` (exact for W = 0, second order otherwise, with every kink on
lattice lines, hence full order on the incompatible data).  All scalar maps (s, τ, their inverses,
s_b, W) are piecewise Chebyshev fits at ~1e-14.

**Proof of convergence.**  The lattice is refined N → 2N → 4N …: when two successive solutions
differ by at most ``tol`` × max|u| the finer one is returned; otherwise Richardson extrapolation
R_N = (4u_{2N} − u_N)/3 (fourth order) is formed and returned once two successive R differ by at
most ``tol``.  ``change`` is that measured relative difference; ConvergenceError if it is not
reached by ``max_n``.

**Damping.**  With ``damping`` = κ >= 0 the equation is D²u + κ Du/Dt − ∂x(P ∂x u) = 0: viscous
damping of the material (transverse) velocity Du/Dt = w_t (for a fixed length simply u_t; on a
moving domain the two differ by l' u_x, which is O(ε²) when κ and l' are both O(ε)).  Then
w_tt + κ w_t = ∂ζ(P ∂ζ w), and ŵ = e^{κt/2} w solves ŵ_tt = ∂ζ(P ∂ζ ŵ) + (κ²/4) ŵ, so the same
reduction gives v_ττ − v_ss = (W + κ²/(4q)) v with v_τ(s, 0) built from ŵ_t(ζ, 0) = w1 + κ w0/2,
and u = e^{−κt/2} p^{-1/4} q^{-1/4} v.  A fixed-length mode decays at the rate κ/2 in amplitude,
with frequency √(ω² − κ²/4).  κ = 0 (the default) runs exactly the code path of the undamped
problem.

**Ill-posed input** raises SpecError: l(t) <= 0 (a cable retracted to nothing), a tension that
is not positive on 0 <= ζ <= l(t) (e.g. the exact car-acceleration tension 1 + γ sin Ωt with
|γ| >= 1), a damping coefficient that is negative or not finite, an end that moves as fast as the waves, inconsistent ``length_rate``; a non-separable
tension raises UnsupportedError.  The functions are evaluated slightly outside [0, max t] (a short margin before
t = 0 and after the last output time), where they must stay well defined.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecError, UnsupportedError
from . import ConvergenceError
from .characteristics import BACK_LEVELS, N_MIN, RangeExceeded, Reduced, march, moore_inverse
from .cheb import Piecewise

Array = NDArray[np.float64]
Fn = Callable[[Array], Array]


@dataclass(frozen=True)
class StringSolution:
    """u[i, j] = u(x = xi[j] l(t[i]), t[i]); n = lattice resolution used; change = measured
    change relative to max|u|; history = ((N, change on reaching N), …)."""

    t: Array
    xi: Array
    u: Array
    n: int
    change: float
    history: tuple[tuple[int, float], ...] = ()


@dataclass
class _Maps:
    length: Fn
    p: Piecewise  # p(ζ)
    q: Piecewise  # q(t), q(0) = 1
    s_of_zeta: Piecewise
    inv_sqrt_p: Piecewise
    tau_of_t: Piecewise
    sqrt_q: Piecewise

    def zeta_of_s(self, s: Array) -> Array:
        return self.s_of_zeta.inverse(s, self.inv_sqrt_p)

    def t_of_tau(self, tau: Array) -> Array:
        return self.tau_of_t.inverse(tau, self.sqrt_q)


def _err(msg: str, hint: str) -> SpecError:
    return SpecError(msg, hint=hint, where="solve_string")


def _call(f: Callable, *args: Array) -> Array:
    shape = np.broadcast(*args).shape
    return np.broadcast_to(
        np.asarray(f(*[np.broadcast_to(a, shape) for a in args]), dtype=float), shape
    )


def _check_problem(
    length: Fn, length_rate: Fn, tension: Callable, t_end: float
) -> tuple[float, float, float]:
    """Refuse ill-posed input on [0, t_end]; return (l0, max l, min q) for sizing the maps."""
    ts = np.linspace(0.0, t_end, max(2001, int(60 * t_end) + 1))
    ell = _call(length, ts)
    if not np.all(np.isfinite(ell)) or np.min(ell) <= 0:
        bad = int(np.argmax(~np.isfinite(ell) | (ell <= 0)))
        raise _err(
            f"the length l(t) = {ell[bad]:.4g} is not positive at t = {ts[bad]:.4g}; "
            "the string has no domain there",
            "a retracting cable (l' < 0) is valid only while l(t) stays positive and of order one: "
            f"end the run before t = {ts[bad]:.4g} (or make the retraction slower)",
        )
    rate = _call(length_rate, ts)
    d = 1e-5
    fd = (_call(length, ts + d) - _call(length, ts - d)) / (2 * d)
    if np.max(np.abs(rate - fd)) > 1e-6 * max(1.0, float(np.max(np.abs(rate)))):
        k = int(np.argmax(np.abs(rate - fd)))
        raise _err(
            f"length_rate({ts[k]:.4g}) = {rate[k]:.6g} but the derivative of length there "
            f"is {fd[k]:.6g}",
            "pass length_rate = dl/dt of the same length function",
        )
    frac = np.linspace(0.0, 1.0, 9)
    zz = ell[:, None] * frac[None, :]
    tt = np.broadcast_to(ts[:, None], zz.shape)
    P = _call(tension, zz, tt)
    if not np.all(np.isfinite(P)) or np.min(P) <= 0:
        i, j = np.unravel_index(int(np.argmin(np.where(np.isfinite(P), P, -np.inf))), P.shape)
        raise _err(
            f"the tension P(zeta={zz[i, j]:.4g}, t={ts[i]:.4g}) = {P[i, j]:.4g} is not positive: "
            "the string goes slack and the wave problem is ill-posed",
            "the tension factor must stay positive, e.g. 1 + gamma sin(Omega t) needs |gamma| < 1; "
            "with "
            "the exact car-acceleration tension gamma = beta_dim omega^2/g = pi^2 B/M, so reduce "
            "the "
            "length amplitude (or increase the mass ratio M)",
        )
    P00 = float(_call(tension, np.zeros(1), np.zeros(1))[0])
    sep = P * P00 - _call(tension, zz, np.zeros_like(zz)) * _call(tension, np.zeros_like(zz), tt)
    if np.max(np.abs(sep)) > 1e-10 * float(np.max(np.abs(P * P00))):
        raise UnsupportedError(
            "the tension P(zeta, t) is not a product p(zeta) q(t); the characteristic "
            "scheme needs a separable tension",
            hint="both paper cases are separable: P = 1 + M zeta and "
            "P = [1 + M(zeta - 1)](1 + gamma sin Omega t)",
            where="solve_string",
        )
    speed = np.abs(rate) / np.sqrt(np.min(P, axis=1))
    if np.max(speed) >= 0.9:
        raise _err(
            f"the end moves at {np.max(speed):.3g} times the wave speed",
            "the reference solver needs |l'(t)| < 0.9 sqrt(P) (a slowly moving end)",
        )
    return float(ell[0]), float(np.max(ell)), float(np.min(P[:, 0]) / P00)


def _reduce(
    length: Fn,
    length_rate: Fn,
    tension: Callable,
    w0: Fn,
    w1: Fn,
    t_end: float,
    margin: float = 1.0,
    damping: float = 0.0,
) -> tuple[Reduced, _Maps]:
    """Build the travel-time maps, the end motion s_b(τ), the potential W and the data for v.

    With ``damping`` κ the unknown is ŵ = e^{κt/2} w (module docstring, *Damping*): W gains
    κ²/(4q(t)) and the velocity data κ/2 w0.
    """
    _, lmax, qmin = _check_problem(length, length_rate, tension, t_end)
    P00 = float(_call(tension, np.zeros(1), np.zeros(1))[0])
    pmin_est = float(np.min(_call(tension, np.linspace(0, lmax, 65), np.zeros(65)))) / P00
    sb_max = lmax / np.sqrt(pmin_est * P00)
    back = 1.3 * (BACK_LEVELS + 8) * sb_max / N_MIN
    t_lo = -back / np.sqrt(qmin)
    t_hi = t_end + margin * (1.2 * sb_max + 0.1) / np.sqrt(qmin)
    ts = np.linspace(t_lo, t_hi, max(4001, int(60 * (t_hi - t_lo))))
    lmax = max(lmax, float(np.max(_call(length, ts)))) * 1.02
    pfun = lambda z: _call(tension, z, np.zeros_like(z))
    qfun = lambda t: _call(tension, np.zeros_like(t), t) / P00
    p = Piecewise.fit(pfun, 0.0, lmax)
    q = Piecewise.fit(qfun, t_lo, t_hi, panel_width=0.5)
    with np.errstate(invalid="ignore"):
        isp = Piecewise.fit(lambda z: 1.0 / np.sqrt(pfun(z)), 0.0, lmax, panel_width=0.25)
        sqq = Piecewise.fit(lambda t: np.sqrt(qfun(t)), t_lo, t_hi, panel_width=0.5)
    maps = _Maps(length, p, q, isp.antideriv(0.0), isp, sqq.antideriv(0.0), sqq)
    tau_lo, tau_hi = (float(v) for v in maps.tau_of_t(np.array([t_lo, t_hi])))
    sb = Piecewise.fit(
        lambda tau: maps.s_of_zeta(_call(length, maps.t_of_tau(tau))),
        tau_lo,
        tau_hi,
        panel_width=0.5,
        rtol=1e-14,
        atol=1e-15,
    )

    pd = p.deriv()
    pdd = pd.deriv()
    qd = q.deriv()
    qdd = qd.deriv()
    wsz = lambda z: pdd(z) / 4 - pd(z) ** 2 / (16 * p(z))
    wtt = lambda t: qdd(t) / (4 * q(t) ** 2) - 5 * qd(t) ** 2 / (16 * q(t) ** 3)
    if damping:
        wtt_0 = wtt
        wtt = lambda t: wtt_0(t) + damping**2 / (4 * q(t))
    s_hi = float(maps.s_of_zeta(np.array([lmax]))[0])
    zs = np.linspace(0, lmax, 257)
    tt = np.linspace(t_lo, t_hi, 4001)
    ws = wt = wt_d = None
    if np.max(np.abs(wsz(zs))) > 1e-11:
        ws = Piecewise.fit(
            lambda s: wsz(maps.zeta_of_s(s)), 0.0, s_hi, panel_width=0.25, rtol=1e-9, atol=1e-10
        )
    if np.max(np.abs(wtt(tt))) > 1e-11:
        wt = Piecewise.fit(
            lambda tau: wtt(maps.t_of_tau(tau)),
            tau_lo,
            tau_hi,
            panel_width=0.5,
            rtol=1e-9,
            atol=1e-10,
        )
        wt_d = wt.deriv()
    qd0 = float(qd(np.array([0.0]))[0])

    def v0(s: Array) -> Array:
        z = maps.zeta_of_s(s)
        return w0(z) * p(z) ** 0.25

    def v1(s: Array) -> Array:
        z = maps.zeta_of_s(s)
        if damping:
            return p(z) ** 0.25 * (w1(z) + 0.5 * damping * w0(z) + 0.25 * qd0 * w0(z))
        return p(z) ** 0.25 * (w1(z) + 0.25 * qd0 * w0(z))

    return Reduced(sb, sb.deriv(), wt, wt_d, ws, v0, v1), maps


def solve_string_data(
    length: Fn,
    length_rate: Fn,
    tension: Callable[[Array, Array], Array],
    w0: Fn,
    w1: Fn,
    t: ArrayLike,
    xi: ArrayLike,
    *,
    n: int | None = None,
    tol: float = 1e-6,
    max_n: int = 2048,
    damping: float = 0.0,
) -> StringSolution:
    """Like :func:`solve_string` but with initial data in the material coordinate.

    w0(ζ) = u and w1(ζ) = Du/Dt at t = 0: vectorised callables on 0 <= ζ <= l(0), both vanishing at
    ζ = l(0), w0 also at ζ = 0.
    """
    t = np.asarray(t, dtype=float).ravel()
    xi = np.asarray(xi, dtype=float).ravel()
    if t.size == 0 or not np.all(np.isfinite(t)) or np.min(t) < 0:
        raise _err(
            "output times t must be a non-empty 1-D array of finite values >= 0",
            "e.g. np.linspace(0, 1/eps, 2001)",
        )
    if xi.size == 0 or np.min(xi) < 0 or np.max(xi) > 1:
        raise _err("output positions xi = x/l(t) must lie in [0, 1]", "e.g. np.linspace(0, 1, 33)")
    if not tol > 0:
        raise _err(f"tol must be positive, got {tol}", "the default is 1e-6")
    damping = float(damping)
    if not (np.isfinite(damping) and damping >= 0):
        raise _err(
            f"the damping coefficient kappa = {damping:g} is not a finite number >= 0",
            "pass damping = eps*kappa >= 0 (the coefficient of Du/Dt); 0 means undamped",
        )
    margin = 1.0
    while True:
        try:
            return _solve(
                length, length_rate, tension, w0, w1, t, xi, n, tol, max_n, margin, damping
            )
        except (
            RangeExceeded
        ):  # the lattice is stretched (resonant end motion): fit the maps further out
            margin *= 3.0
            if margin > 100:
                raise


def _solve(
    length: Fn,
    length_rate: Fn,
    tension: Callable,
    w0: Fn,
    w1: Fn,
    t: Array,
    xi: Array,
    n: int | None,
    tol: float,
    max_n: int,
    margin: float,
    damping: float = 0.0,
) -> StringSolution:
    red, maps = _reduce(length, length_rate, tension, w0, w1, float(np.max(t)), margin, damping)
    T, X = np.meshgrid(t, xi, indexing="ij")
    zeta = _call(length, T) * (1.0 - X)
    s = maps.s_of_zeta(zeta)
    tau = maps.tau_of_t(T)
    factor = maps.p(zeta) ** -0.25 * maps.q(T) ** -0.25
    if damping:
        factor = factor * np.exp(-0.5 * damping * T)

    alpha, beta = moore_inverse(red, (tau + s).ravel()), moore_inverse(red, (tau - s).ravel())

    N = max(N_MIN, int(n) + int(n) % 2) if n else 64
    sols: list[Array] = []
    history: list[tuple[int, float]] = []
    while N <= max_n:
        u = march(red, N, alpha, beta).reshape(T.shape) * factor
        sols.append(u)
        scale = max(float(np.max(np.abs(u))), 1e-300)
        raw = float(np.max(np.abs(u - sols[-2]))) / scale if len(sols) >= 2 else np.inf
        if len(sols) >= 3:  # Richardson: R = (4 u_2N − u_N)/3 removes the h² term
            r_new = (4 * u - sols[-2]) / 3
            r_old = (4 * sols[-2] - sols[-3]) / 3
            ch = float(np.max(np.abs(r_new - r_old))) / scale
            history.append((N, ch))
            if ch <= tol:
                return StringSolution(t, xi, r_new, N, ch, tuple(history))
        elif len(sols) == 2:
            history.append((N, raw))
        if raw <= tol:
            return StringSolution(t, xi, u, N, raw, tuple(history))
        N *= 2
    raise ConvergenceError(
        f"the string solver did not reach a relative change <= {tol:g} by N = {max_n} "
        f"(history {history}); raise max_n or tol, or shorten the run"
    )


def _sine_data(a: Array, b: Array, l0: float, rate0: float) -> tuple[Fn, Fn]:
    k = np.arange(1, max(a.size, b.size) + 1)
    a = np.pad(a, (0, k.size - a.size))
    b = np.pad(b, (0, k.size - b.size))
    sign = (-1.0) ** (k + 1)  # sin(kπ(l0 − ζ)/l0) = (−1)^{k+1} sin(kπζ/l0)

    def w0(z: Array) -> Array:
        return np.sin(np.multiply.outer(z, k * np.pi / l0)) @ (a * sign)

    def w1(z: Array) -> Array:  # Du/Dt = u_t + l'(0) u_x at t = 0, x = l0 − ζ
        kz = np.multiply.outer(z, k * np.pi / l0)
        return np.sin(kz) @ (b * sign) + rate0 * (np.cos(kz) @ (a * k * np.pi / l0 * -sign))

    return w0, w1


def solve_string(
    length: Fn,
    length_rate: Fn,
    tension: Callable[[Array, Array], Array],
    a: ArrayLike,
    b: ArrayLike,
    t: ArrayLike,
    xi: ArrayLike,
    *,
    n: int | None = None,
    tol: float = 1e-6,
    max_n: int = 2048,
    damping: float = 0.0,
) -> StringSolution:
    """Solve the full moving-string problem (module docstring) and return u at x = ξ l(t).

    ``length(t)``, ``length_rate(t)``: l and l' (vectorised); ``tension(zeta, t)``: P in the
    material coordinate ζ = l(t) − x; ``a``, ``b``: sine coefficients of u and u_t at t = 0 on
    [0, l(0)]; ``t``: output times; ``xi``: output fractions x/l(t); ``n``: starting lattice
    resolution (cells across the string; default from the highest mode present); ``tol``: required
    relative change; ``damping``: the viscous coefficient κ >= 0 of the term κ Du/Dt (module
    docstring, *Damping*; 0, the default, is the undamped problem, computed exactly as before).
    """
    a = np.atleast_1d(np.asarray(a, dtype=float))
    b = np.atleast_1d(np.asarray(b, dtype=float))
    if a.ndim != 1 or b.ndim != 1 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise _err(
            "a and b must be 1-D arrays of finite sine coefficients",
            "a[k-1] multiplies sin(k pi x/l0)",
        )
    if not (np.any(a) or np.any(b)):
        raise _err("the initial data are identically zero", "give a nonzero a or b")
    l0 = float(_call(length, np.zeros(1))[0])
    rate0 = float(_call(length_rate, np.zeros(1))[0])
    if not l0 > 0:
        raise _err(f"the initial length l(0) = {l0:g} is not positive", "l(0) must be > 0")
    kmax = 1 + int(max(np.max(np.nonzero(a)[0], initial=0), np.max(np.nonzero(b)[0], initial=0)))
    if n is None:
        n = max(N_MIN, 1 << int(np.ceil(np.log2(12 * kmax))))
    w0, w1 = _sine_data(a, b, l0, rate0)
    return solve_string_data(
        length, length_rate, tension, w0, w1, t, xi, n=n, tol=tol, max_n=max_n, damping=damping
    )


def paper_case_i(eps: float, *, v: float, mu: float, l0: float) -> tuple[Fn, Fn, Callable]:
    """(length, length_rate, tension) of case (i): l = l0 + εv t, P = 1 + εμ ζ (dimensionless)."""
    V, M = eps * v, eps * mu
    return (
        lambda t: l0 + V * np.asarray(t, dtype=float),
        lambda t: V + 0.0 * np.asarray(t, dtype=float),
        lambda z, t: 1.0 + M * np.asarray(z, dtype=float) + 0.0 * np.asarray(t, dtype=float),
    )


def paper_case_ii(
    eps: float,
    *,
    beta: float,
    mu: float,
    delta: float,
    gamma: float = 0.0,
    exact_tension: bool = False,
) -> tuple[Fn, Fn, Callable]:
    """(length, length_rate, tension) of case (ii): l = 1 + εβ sin Ωt, Ω = π + εδ,
    P = [1 + εμ(ζ − 1)](1 + γ_tot sin Ωt) with γ_tot = ε·gamma (the paper's regime) or, with
    ``exact_tension``, the exact car-acceleration factor (g − a)/g = 1 − l''/M, i.e.
    γ_tot = BΩ²/M.
    """
    B, M, om = eps * beta, eps * mu, np.pi + eps * delta
    g = B * om**2 / M if exact_tension else eps * gamma
    return (
        lambda t: 1.0 + B * np.sin(om * np.asarray(t, dtype=float)),
        lambda t: B * om * np.cos(om * np.asarray(t, dtype=float)),
        lambda z, t: (
            (1.0 + M * (np.asarray(z, dtype=float) - 1.0))
            * (1.0 + g * np.sin(om * np.asarray(t, dtype=float)))
        ),
    )


def modal_coefficients(
    length: Fn,
    length_rate: Fn,
    tension: Callable[[Array, Array], Array],
    a: ArrayLike,
    b: ArrayLike,
    t: ArrayLike,
    modes: int,
    *,
    nxi: int = 513,
    dt: float = 1e-3,
    tol: float = 1e-6,
    damping: float = 0.0,
) -> tuple[Array, Array, StringSolution]:
    """Sine coefficients of the full-PDE solution on the current domain and their time derivatives.

    p_k(t) = 2 ∫_0^1 u(ξ l(t), t) sin(kπξ) dξ (trapezoid on ``nxi`` points; u has kinks, so the
    error is O(nxi^-2)), ṗ_k by the one-sided 3-point formula with step ``dt`` (O(dt²)).  With
    ω_k = kπ/l(t), the modal energy is E_k = ½(ṗ_k² + ω_k² p_k²) (per unit l/2) and the complex
    modal amplitude p_k − iṗ_k/ω_k, for comparisons with amplitude equations (e.g. the harmonic
    string's exact chain vs its truncations vs this full PDE).  ``damping`` as in solve_string.  Returns (p, ṗ) of shape (len(t),
    modes) and the underlying solution (for its ``change``).
    """
    t = np.asarray(t, dtype=float).ravel()
    xi = np.linspace(0.0, 1.0, nxi)
    tt = np.concatenate([t, t + dt, t + 2 * dt])
    sol = solve_string(length, length_rate, tension, a, b, tt, xi, tol=tol, damping=damping)
    k = np.arange(1, modes + 1)
    w = np.full(nxi, 1.0 / (nxi - 1))
    w[[0, -1]] *= 0.5
    proj = (sol.u * w) @ (2 * np.sin(np.pi * np.outer(xi, k)))
    p0, p1, p2 = np.split(proj, 3)
    return p0, (-3 * p0 + 4 * p1 - p2) / (2 * dt), sol


__all__ = [
    "StringSolution",
    "modal_coefficients",
    "paper_case_i",
    "paper_case_ii",
    "solve_string",
    "solve_string_data",
]
