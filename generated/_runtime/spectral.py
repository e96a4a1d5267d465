"""Small spectral helpers shared by the runtime modules: ``exp(tau N)`` of a traceless 2x2 ``N`` and
barycentric interpolation at Chebyshev points.

Plain numpy-only Python, shipped verbatim to ``generated/_runtime/``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["barycentric", "exp_flow"]


def exp_flow(lam, n, tau):
    """``[[A, B], [C, D]] = exp(tau N) = cosh(lam tau) I + sinh(lam tau)/lam N`` for a traceless 2x2 ``N``.

    ``n = (n11, n12, n21, n22)`` (scalars or arrays broadcasting with ``tau``), ``lam = sqrt(-det N)``
    (complex), ``tau`` real.  ``sinh(lam tau)/lam`` is replaced by ``tau`` where ``|lam tau| < 1e-8``
    (no 0/0 at ``lam = 0``, the parabolic flow ``I + tau N``).  Returns the four entries as complex arrays
    of the broadcast shape.
    """
    lam = np.asarray(lam, dtype=complex)
    tau = np.asarray(tau, dtype=float)
    lt = lam * tau
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        S = np.where(np.abs(lt) < 1e-8, tau + 0j, np.sinh(lt) / np.where(lam == 0, 1, lam))
        ch = np.cosh(lt)
    mA, mB = ch + S * n[0], S * n[1] + 0 * lt
    mC, mD = S * n[2] + 0 * lt, ch + S * n[3]
    return mA, mB, mC, mD


def barycentric(s, x, w):
    """Matrix ``W`` (``len(s) x len(x)``) with ``values @ W.T`` the barycentric interpolant (second kind,
    weights ``w``) of ``values`` given at the nodes ``x``, evaluated at ``s``; exact at the nodes."""
    d = np.asarray(s)[:, None] - x[None, :]
    hit = d == 0
    W = w / np.where(hit, 1.0, d)
    rows = np.any(hit, axis=1)
    W[rows] = hit[rows]
    W /= np.sum(W, axis=1, keepdims=True)
    return W
