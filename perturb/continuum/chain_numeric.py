r"""Numerical evaluation of an exact infinite-chain solution, Galerkin truncations, and their comparison.

The exact solution (:mod:`perturb.continuum.chain`) is known as a closed-form generating function

.. math::  F(z,\tau) = e^{\kappa\tau} (Cz + D)^{-\nu}\, F_0\!\Big(\frac{Az+B}{Cz+D}\Big),\qquad
           F_0(w) = \sum_j B_j(0) w^{j-1},

analytic for ``|z| < R = |D/C|``.  Its Taylor coefficients are extracted by an FFT on the circle
``|z| = \rho`` (``\rho = 1`` when ``R > 1``, as for every conservative chain, whose Möbius maps keep the
unit disc); the aliasing error is ``O((\rho/R)^{n_{fft}})`` and ``n_{fft}`` is chosen so that it is below
round-off.  As the energy spreads (``|\alpha| < 2``), ``R \to 1`` and ``n_{fft}`` grows like
``e^{2\lambda\tau}`` — exactly the number of modes the solution occupies.

:class:`ChainEvaluator` does this with the evaluators' own runtime (:class:`perturb.runtime.chain.Chain`,
the code every generated chain evaluator runs) for parameter values given as SymPy numbers;
:func:`truncated_amplitudes` solves the ``N``-mode Galerkin
truncation by eigen-decomposition; :func:`truncation_study` compares the two (modal energies
``E_k = w_k |A_k|^2``, the conserved total, energy beyond mode ``N``, the deviation).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import mpmath
import numpy as np
import sympy as sp

from ..runtime.chain import Chain, exp_flow
from .chain import ChainSolution

__all__ = ["ChainEvaluator", "kernel_function", "kernel_mp", "truncated_amplitudes", "truncation_study"]

MAX_FFT = 2**22


def _values(sol: ChainSolution, values: dict[Any, float]) -> dict[sp.Symbol, Any]:
    names = {str(s): s for s in sol.params}
    out = {}
    for key, v in values.items():
        sym = names.get(key) if isinstance(key, str) else key
        if sym is None:
            raise KeyError(f"unknown chain parameter {key!r}; parameters are {sorted(names)}")
        out[sym] = v
    missing = [str(s) for s in sol.params if s not in out]
    if missing:
        raise KeyError(f"missing chain parameter(s) {missing}")
    return out


def _num(expr: sp.Expr, vals: dict) -> complex:
    return complex(sp.N(sp.sympify(expr).xreplace(vals), 30))


class ChainEvaluator:
    """numpy evaluator of the exact solution of a :class:`~perturb.continuum.chain.ChainSolution`
    for numeric parameter ``values`` (dict keyed by symbol or name)."""

    def __init__(self, sol: ChainSolution, values: dict[Any, float]) -> None:
        self.sol = sol
        vals = _values(sol, values)
        self.N = np.array([[_num(e, vals) for e in row] for row in sol.N.tolist()], dtype=complex)
        self.lam = np.sqrt(_num(sol.lam2, vals))
        self.kappa = _num(sol.kappa, vals)
        self.nu = _num(sol.nu, vals)
        self.phi = _num(sol.gauge, vals)
        self.shift = None if sol.shift is None else _num(sol.shift, vals)
        self.integer_nu = bool(sp.sympify(sol.nu).is_integer)
        k = sol.k
        self._weights = None
        if sol.weights is not None:  # w_1 and the rational ratio w_(k+1)/w_k (no Gamma overflow)
            w = sol.weights.xreplace(vals)
            ratio = sp.simplify(sp.expand_func(sp.gammasimp(w.subs(k, k + 1) / w)))
            self._weights = (complex(sp.N(w.subs(k, 1))).real, sp.lambdify(k, ratio, "numpy"))
        self.runtime = Chain(gen=tuple(self.N.ravel()), lam2=self.lam**2, kappa=self.kappa, nu=self.nu,
                             nu_integer=self.integer_nu, gauge=self.phi, shift=self.shift, max_fft=MAX_FFT,
                             name="ChainEvaluator")

    def scale(self, n: int) -> np.ndarray:
        """``c_k``, k = 1..n (``c_1 = 1``, ``c_{k+1} = c_k k/(k+s)``)."""
        return self.runtime.scale(n)

    def weights(self, n: int) -> np.ndarray:
        """``w_k``, k = 1..n (the conserved quantity is ``sum w_k |A_k|^2``)."""
        if self._weights is None:
            raise ValueError(f"the chain conserves no weighted energy: {self.sol.conserved_reason}")
        w1, ratio = self._weights
        steps = np.real(np.broadcast_to(ratio(np.arange(1, n, dtype=float)), (n - 1,)))
        return w1 * np.concatenate([[1.0], np.cumprod(steps)])

    def mobius(self, tau: float) -> np.ndarray:
        """``[[A, B], [C, D]] = exp(tau N)``."""
        mA, mB, mC, mD = exp_flow(self.lam, tuple(self.N.ravel()), tau)
        return np.array([[mA, mB], [mC, mD]])

    def coefficients(self, tau: float, a0: np.ndarray, min_size: int = 0) -> np.ndarray:
        """All amplitudes ``A_k(tau)``, k = 1..n_fft, that the FFT resolves (tail below round-off)."""
        return self.runtime.columns(np.array([float(tau)]), np.asarray(a0, dtype=complex), min_size)[0]

    def amplitudes(self, tau: Any, a0: Any, K: int) -> np.ndarray:
        """``A_k(tau)`` for k = 1..K: complex array of shape ``(K,) + shape(tau)`` (one FFT per tau)."""
        tau = np.asarray(tau, dtype=float)
        out = self.runtime.direct(tau.ravel(), np.asarray(a0, dtype=complex), K)
        return out.reshape((K,) + tau.shape)

    def moments(self, tau: Any, a0: Any) -> dict[str, np.ndarray]:
        """Over all resolved modes: ``conserved`` = sum w_k|A_k|^2, ``mean_mode`` = sum k w_k|A_k|^2 /
        sum w_k|A_k|^2, ``modes`` = number of modes holding all but 1e-12 of it."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        cons, mean, modes = (np.empty(tau.size) for _ in range(3))
        for i, c in enumerate(self.runtime.columns(tau, np.asarray(a0, dtype=complex), 0)):
            e = self.weights(c.size) * np.abs(c) ** 2
            cons[i] = e.sum()
            mean[i] = (np.arange(1, c.size + 1) * e).sum() / cons[i]
            cum = np.cumsum(e)
            modes[i] = 1 + np.searchsorted(cum, cons[i] * (1 - 1e-12))
        return {"tau": tau, "conserved": cons, "mean_mode": mean, "modes": modes}


def kernel_function(sol: ChainSolution, values: dict[Any, Any], k: int, j: int) -> Callable[[Any], Any]:
    """``tau -> K_kj(tau)`` from the closed-form finite sum, as an mpmath function (any precision)."""
    vals = _values(sol, values)
    if sp.simplify(sol.lam2.xreplace(vals)) == 0:  # parabolic: e^{tau N} = I + tau N (no 0/0)
        sol = dataclasses.replace(sol, mobius=sp.eye(2) + sol.tau * sol.N)
    expr = sol.kernel(sp.Integer(k), sp.Integer(j)).doit().xreplace(vals)
    return sp.lambdify(sol.tau, expr, "mpmath")


def kernel_mp(sol: ChainSolution, values: dict[Any, Any], k: int, j: int, tau: Any,
              dps: int = 40) -> mpmath.mpc:
    """``K_kj(tau)`` (``A_k(tau) = sum_j K_kj(tau) A_j(0)``) evaluated with mpmath at ``dps`` digits."""
    f = kernel_function(sol, values, k, j)
    with mpmath.workdps(dps):
        return mpmath.mpc(f(mpmath.mpf(tau)))


def chain_matrix(sol: ChainSolution, values: dict[Any, float], N: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``N x N`` Galerkin matrix ``T`` of the gauged autonomous chain for ``B_k = e^{-phi k tau} A_k``
    and the gauge rates ``phi*k``."""
    vals = _values(sol, values)
    p = sp.simplify(sol.p * sp.exp(sol.gauge * sol.tau)).xreplace(vals)
    q = sp.simplify(sol.q * sp.exp(-sol.gauge * sol.tau)).xreplace(vals)
    r = sp.expand(sol.r - sol.gauge * sol.k).xreplace(vals)
    k = np.arange(1, N + 1)
    fp, fq, fr = (np.broadcast_to(np.asarray(sp.lambdify(sol.k, e, "numpy")(k.astype(float)), dtype=complex), (N,))
                  for e in (p, q, r))
    T = np.diag(fr) + np.diag(fp[:-1], 1) + np.diag(fq[1:], -1)
    return T, _num(sol.gauge, vals) * k


def truncated_amplitudes(sol: ChainSolution, values: dict[Any, float], a0: Any, N: int,
                         tau: Any) -> np.ndarray:
    """Galerkin truncation to modes 1..N: ``A_k(tau)``, shape ``(N, len(tau))``, via the eigen-decomposition
    of the (weight-symmetrised, Hermitian when the chain is conservative) truncated matrix."""
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    T, rates = chain_matrix(sol, values, N)
    b0 = np.zeros(N, dtype=complex)
    a0 = np.asarray(a0, dtype=complex)[:N]
    b0[: a0.size] = a0
    if sol.weights is not None:
        ev = ChainEvaluator(sol, values)
        sw = np.sqrt(np.abs(ev.weights(N)))
        H = 1j * (sw[:, None] * T / sw[None, :])
        H = 0.5 * (H + H.conj().T)
        lam, V = np.linalg.eigh(H)
        y = V.conj().T @ (sw * b0)
        b = (V @ (np.exp(-1j * np.outer(lam, tau)) * y[:, None])) / sw[:, None]
    else:  # non-normal: eigenvectors may be ill-conditioned, use the matrix exponential
        from scipy.sparse import csr_matrix
        from scipy.sparse.linalg import expm_multiply

        Ts = csr_matrix(T)
        b = np.stack([expm_multiply(t * Ts, b0) for t in tau], axis=1)
    return np.exp(np.outer(rates, tau)) * b


def truncation_study(sol: ChainSolution, values: dict[Any, float], a0: Any, tau: Any,
                     truncations: tuple[int, ...] = (2, 5, 20, 100), K: int = 120,
                     mode_weight: Callable[[np.ndarray], np.ndarray] | None = None) -> dict[str, Any]:
    """Exact infinite chain vs Galerkin truncations: arrays for the modal-energy figure and the table.

    ``mode_weight(k)`` (default: the conserved weights ``w_k``) defines the modal energy
    ``E_k = mode_weight(k) |A_k|^2`` (e.g. ``lambda k: k**2`` for a string's physical mode energy); the
    ``conserved``, ``tail`` and ``deviation`` entries always use ``w_k``.

    Returns ``tau``; ``k`` (1..K); ``exact`` ``E_k`` (K × len(tau)); ``conserved`` (exact,
    all resolved modes); ``mean_mode`` and ``modes`` (exact); and per truncation ``N`` in ``truncated[N]``:
    ``E`` (N × len(tau)), ``conserved`` (its own sum), ``tail`` (exact energy in modes > N),
    ``deviation`` (max_k |A_k^N - A_k| / sqrt(E(0))), ``mean_mode``.
    """
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    ev = ChainEvaluator(sol, values)
    nmax = max(K, max(truncations))
    exact = ev.amplitudes(tau, a0, nmax)
    w = ev.weights(nmax)
    kk = np.arange(1, nmax + 1, dtype=float)
    mw = w if mode_weight is None else np.broadcast_to(np.asarray(mode_weight(kk), dtype=float), (nmax,))
    E = w[:, None] * np.abs(exact) ** 2
    Em = mw[:, None] * np.abs(exact) ** 2
    mom = ev.moments(tau, a0)
    e0 = mom["conserved"][0]
    out: dict[str, Any] = {"tau": tau, "k": np.arange(1, K + 1), "exact": Em[:K], "conserved": mom["conserved"],
                           "mean_mode": mom["mean_mode"], "modes": mom["modes"], "truncated": {}}
    for N in truncations:
        At = truncated_amplitudes(sol, values, a0, N, tau)
        Et = w[:N, None] * np.abs(At) ** 2
        ct = Et.sum(axis=0)
        out["truncated"][N] = {
            "E": mw[:N, None] * np.abs(At) ** 2, "conserved": ct,
            "tail": mom["conserved"] - E[:N].sum(axis=0),
            "deviation": np.max(np.abs(At - exact[:N]), axis=0) / np.sqrt(e0),
            "mean_mode": (np.arange(1, N + 1)[:, None] * Et).sum(axis=0) / ct,
        }
    return out
