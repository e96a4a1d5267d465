r"""Slow flows ``dy/dtau = f(tau, y)``, ``y(0) = y0``, solved with numpy alone.

Plain numpy-only Python, shipped verbatim to ``generated/_runtime/``.

* :func:`solve` — piecewise Chebyshev collocation: on each interval ``[a, a + h]`` the solution is the
  degree-31 polynomial through 32 Chebyshev points that satisfies the integral form
  ``Y = y(a) + \int_a^s f(Y)`` exactly at the points (matrix ``Q``: exact integration of the interpolant).
  The collocation equations are solved by Picard iteration, and where that does not converge (an
  interval long against the flow's rate) by a simplified Newton iteration (the Jacobian of ``f`` at the
  interval's start, by finite differences, diagonalised: ``m`` small solves per iteration), so the
  interval length is limited by accuracy alone where the flow settles: an interval is accepted when its
  last three
  Chebyshev coefficients are below ``1e-13 max(1, |Y|)``, else halved; the next one is tried twice as
  long.  A flow settling to an equilibrium therefore costs O(log tau) intervals; an oscillating one
  O(tau / period).  Output by barycentric interpolation on each interval (spectrally accurate at every
  ``tau``).  The work is bounded: when the intervals so far extrapolate to more than ``max_intervals``
  up to the largest ``tau``, the call fails at once with the numbers.
* :func:`linear_flow` — ``exp(tau M) y0`` for a constant 2x2 ``M`` in closed form (Cayley--Hamilton).
"""

from __future__ import annotations

import functools

import numpy

from .spectral import barycentric, exp_flow

__all__ = ["linear_flow", "nodes", "rotate", "solve"]

#: Chebyshev points per interval
N_POINTS = 32


@functools.lru_cache(maxsize=4)
def nodes(n: int = N_POINTS):
    """``(x, Q, Vinv, w)``: the ``n`` Chebyshev points on [-1, 1] (``x_0 = -1``), the integration
    matrix (``(Q @ f)_i = int_{-1}^{x_i}`` of the interpolant of ``f``, so ``Q[0] = 0``), the inverse of
    the Chebyshev-Vandermonde matrix (values -> coefficients) and the barycentric weights."""
    j = numpy.arange(n)
    x = -numpy.cos(numpy.pi * j / (n - 1))
    V = numpy.cos(numpy.outer(numpy.arccos(numpy.clip(x, -1.0, 1.0)), numpy.arange(n + 1)))
    Vinv = numpy.linalg.inv(V[:, :n])
    B = numpy.zeros((n + 1, n))          # Chebyshev coefficients -> those of the antiderivative
    B[1, 0] = 1.0
    for k in range(1, n + 1):
        if k >= 2 and k - 1 < n:
            B[k, k - 1] = 1.0 / (2 * k)
        if k + 1 < n:
            B[k, k + 1] = -1.0 / (2 * k)
    B[0] = -((-1.0) ** numpy.arange(n + 1)) @ B
    Q = V @ B @ Vinv
    Q[0] = 0.0
    w = (-1.0) ** j
    w[0], w[-1] = 0.5 * w[0], 0.5 * w[-1]
    for a in (x, Q, Vinv, w):
        a.setflags(write=False)
    return x, Q, Vinv, w


def _jacobian(f, s, Y, F):
    """``J[i, j, k] = d f_i / d y_j`` at node ``k`` by forward differences (one call of ``f`` on all
    ``m`` perturbed copies side by side)."""
    m, n = Y.shape
    d = 1e-7 * numpy.maximum(1.0, numpy.abs(Y))                          # (m, n)
    Yd = numpy.tile(Y, (1, m))                                          # copy j in columns j*n:(j+1)*n
    for j in range(m):
        Yd[j, j * n:(j + 1) * n] += d[j]
    Fd = f(numpy.tile(s, m), Yd).reshape(m, m, n)                       # [i, j, k]
    return (Fd - F[:, None, :]) / d[None, :, :]


def _accept(Y, Vinv) -> bool:
    scale = max(1.0, float(numpy.max(numpy.abs(Y))))
    return bool(numpy.max(numpy.abs((Y @ Vinv.T)[:, -3:])) <= 1e-13 * scale)


def _picard(f, s, h, y, Q, Vinv):
    """Picard iteration ``Y <- y + (h/2) f(Y) Q^T`` (cheap; converges like ``(L h)^k / k!``):
    ``(Y, accepted)``, or ``(None, False)`` when it does not converge."""
    Y = numpy.repeat(y[:, None], Q.shape[0], axis=1)
    with numpy.errstate(over="ignore", invalid="ignore"):
        for _ in range(60):
            new = y[:, None] + (h / 2) * (f(s, Y) @ Q.T)
            change = numpy.max(numpy.abs(new - Y))
            Y = new
            if not numpy.all(numpy.isfinite(Y)):
                return None, False
            if change <= 1e-15 * (1.0 + numpy.max(numpy.abs(Y))):
                return Y, _accept(Y, Vinv)
    return None, False


def _newton(f, s, h, y, Q, Vinv):
    """Simplified Newton iteration on the collocation equations ``G(Y) = Y - y - (h/2) f(Y) Q^T = 0``
    with the Jacobian ``J`` of ``f`` frozen at the start of the interval (finite differences) and
    diagonalised, ``J = V diag(lam) V^-1``: each iteration solves ``m`` systems ``(I - (h/2) lam_i Q)``
    of size ``n`` (stacked, no large dense solve), so it converges for intervals far longer than ``1/L``
    where the flow settles.  Falls back to no step (``(Y, False)``) if ``J`` is not diagonalisable
    with a well-conditioned ``V``."""
    n = Q.shape[0]
    Y = numpy.repeat(y[:, None], n, axis=1)
    with numpy.errstate(over="ignore", invalid="ignore", divide="ignore"):
        F = f(s, Y)
        J = _jacobian(f, s[:1], Y[:, :1], F[:, :1])[:, :, 0]
        if not numpy.all(numpy.isfinite(J)):
            return Y, False
        lam, V = numpy.linalg.eig(J)
        if numpy.linalg.cond(V) > 1e8:
            return Y, False
        Vi = numpy.linalg.inv(V)
        A = numpy.eye(n)[None, :, :] - (h / 2) * lam[:, None, None] * Q[None, :, :]    # (m, n, n)
        previous = numpy.inf
        for _ in range(40):
            G = Y - y[:, None] - (h / 2) * (F @ Q.T)
            if not numpy.all(numpy.isfinite(G)):
                return Y, False
            try:
                Z = numpy.linalg.solve(A, (Vi @ G)[:, :, None])[:, :, 0]      # in the eigenbasis of J
            except numpy.linalg.LinAlgError:
                return Y, False
            step = (V @ Z).real
            Y = Y - step
            size = float(numpy.max(numpy.abs(step)))
            if not numpy.all(numpy.isfinite(Y)) or size > 2 * previous:   # diverging: a shorter interval
                return Y, False
            previous = size
            if size <= 1e-14 * (1.0 + numpy.max(numpy.abs(Y))):
                return Y, _accept(Y, Vinv)
            F = f(s, Y)
    return Y, False


def _interval(f, a: float, h: float, y: numpy.ndarray, newton: bool = True):
    """Collocation solution on ``[a, a + h]`` from ``y``: ``(Y, accepted, newton_tried)``; Picard
    first, Newton (if ``newton``) when Picard does not converge (an interval long against the flow's
    rate)."""
    x, Q, Vinv, _ = nodes()
    s = a + (x + 1) * (h / 2)
    Y, ok = _picard(f, s, h, y, Q, Vinv)
    if Y is None and newton:
        Y, ok = _newton(f, s, h, y, Q, Vinv)
        return Y, ok, True
    return Y, ok, False


def solve(f, y0, tau, *, name: str = "slow_flow", max_intervals: int = 2000) -> numpy.ndarray:
    """``y(tau)`` of ``dy/dtau = f(tau, y)``, ``y(0) = y0``; ``f(s, Y)`` takes the points ``s`` (1-D) and
    the states ``Y`` (``(m, len(s))``) and returns ``(m, len(s))``.  ``tau``: finite, >= 0, any shape;
    returns ``(m,) + tau.shape``.  ``RuntimeError`` (naming ``name``) where the flow is not smooth, or
    when the work would exceed ``max_intervals`` intervals."""
    tau = numpy.asarray(tau, dtype=float)
    y0 = numpy.asarray(y0, dtype=float)
    grid = numpy.unique(tau.ravel())
    if grid.size and (not numpy.all(numpy.isfinite(grid)) or grid[0] < 0):
        raise ValueError(f"{name}(): tau must be finite and >= 0")
    if grid.size == 0 or grid[-1] == 0:
        return numpy.broadcast_to(y0.reshape((-1,) + (1,) * tau.ndim), (len(y0),) + tau.shape).copy()
    x, _, _, w = nodes()
    out = numpy.empty((len(y0), grid.size))
    end = float(grid[-1])
    a, y, h, done, count = 0.0, y0.copy(), min(1.0, end), 0, 0
    newton_below, streak = numpy.inf, 0   # Newton failed at this length: retried after 8 accepted intervals
    while done < grid.size:
        h = min(h, end - a)
        Y, ok, tried = _interval(f, a, h, y, newton=h < newton_below)
        count += 1
        if tried and not ok:
            newton_below, streak = h, 0
        if not ok:
            h /= 2
            if h < 1e-6 * max(1.0, end):
                raise RuntimeError(f"{name}(): integration of the slow flow failed near tau = {a:g} (the "
                                   "solution is not smooth there: a singularity of the modulation equations?)")
            continue
        stop = done + int(numpy.searchsorted(grid[done:], a + h, side="right")) if a + h < end else grid.size
        out[:, done:stop] = Y @ barycentric(2 * (grid[done:stop] - a) / h - 1, x, w).T
        # intervals still needed, once the step control has settled: at (twice) this length, and at the
        # average length so far (a flow settling to a fixed point takes ever longer intervals)
        ahead = max(count + (end - a - h) / (4 * h), count * end / (a + h)) if count >= 32 else 0
        done, a, y, h = stop, a + h, Y[:, -1], 2 * h
        streak += 1
        if streak >= 8:
            newton_below, streak = 2 * newton_below, 0
        if done < grid.size and ahead > max_intervals:
            raise RuntimeError(f"{name}(): the slow flow would take about {ahead:.3g} collocation intervals to "
                               f"reach tau = {end:.6g} (limit {max_intervals}; near tau = {a:.6g} it varies on a "
                               f"scale of {h / 2:.3g} in tau); the approximation is claimed for tau = O(1), "
                               "t = O(1/eps), only: ask for smaller times")
    index = numpy.searchsorted(grid, tau.ravel())
    return out[:, index].reshape((len(y0),) + tau.shape)


def linear_flow(M, y0, tau) -> numpy.ndarray:
    """``exp(tau M) y0`` for a constant real 2x2 ``M`` (nested sequence) and real ``tau >= 0`` (any
    shape): ``exp(h tau) [cosh(lam tau) I + sinh(lam tau)/lam (M - h I)] y0``, ``h = tr M/2``,
    ``lam^2 = h^2 - det M``, nan-free at ``lam = 0``.  Returns ``(2,) + tau.shape``."""
    M = numpy.asarray(M, dtype=float)
    tau = numpy.asarray(tau, dtype=float)
    y0 = numpy.asarray(y0, dtype=float)
    h = 0.5 * (M[0, 0] + M[1, 1])
    lam = numpy.sqrt(complex(h * h - (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0])))
    s = tau.ravel()
    mA, mB, mC, mD = exp_flow(lam, (M[0, 0] - h, M[0, 1], M[1, 0], M[1, 1] - h), s)
    grow = numpy.exp(h * s)
    out = numpy.stack([grow * (mA * y0[0] + mB * y0[1]).real, grow * (mC * y0[0] + mD * y0[1]).real])
    return out.reshape((2,) + tau.shape)


def rotate(Y, rates, tau) -> numpy.ndarray:
    """States ``(p_1..p_n, q_1..q_n)`` from those of the rotating frame ``(P, Q)``:
    ``p_j + i q_j = (P_j + i Q_j) e^{i omega_j tau}``; ``Y`` has shape ``(2n,) + tau.shape``."""
    Y = numpy.asarray(Y, dtype=float)
    tau = numpy.asarray(tau, dtype=float)
    n = len(rates)
    out = numpy.empty_like(Y)
    for j, w in enumerate(rates):
        c, s = numpy.cos(w * tau), numpy.sin(w * tau)
        out[j] = Y[j] * c - Y[n + j] * s
        out[n + j] = Y[j] * s + Y[n + j] * c
    return out
