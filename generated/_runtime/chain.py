r"""Exact solution of an infinite three-term chain of amplitude equations, evaluated with numpy.

The engine (:mod:`perturb.continuum.chain`) solves ``dA_k/dtau = p A_{k+1} + q A_{k-1} + r A_k``,
``k = 1, 2, ...``, in closed form: with the gauge ``A_k = e^{phi k tau} c_k B_k`` the generating function
``F(z, tau) = sum_k B_k(tau) z^{k-1}`` is

.. math::  F(z,\tau) = e^{\kappa\tau} (Cz + D)^{-\nu} F_0\Big(\frac{Az + B}{Cz + D}\Big),\qquad
           F_0(w) = \sum_j \frac{A_j(0)}{c_j} w^{j-1},

``[[A, B], [C, D]] = exp(tau N) = cosh(lam tau) I + sinh(lam tau)/lam N`` (``N`` traceless,
``lam^2 = -det N``).  This module holds the numerical side only — plain numpy, no SymPy — and is shipped
verbatim to the generated package (``generated/_runtime/``): a generated evaluator prints the numbers
``N, lam^2, kappa, nu, phi, s`` of its chain and calls :class:`Chain`.

* :func:`exp_flow` (from :mod:`.spectral`) — ``exp(tau N)`` for arrays of ``tau``, free of 0/0 at ``lam = 0``;
* :meth:`Chain.columns` — the Taylor coefficients of ``F`` by FFT on a circle inside the disc of
  convergence, sized by the order of the singularity of ``F`` and checked a posteriori;
* :meth:`Chain.table` / :class:`TauTable` — ``A_k(tau)`` at many ``tau``: Chebyshev interpolation in
  ``tau`` (gauge oscillation taken out) of the FFT values at Chebyshev points, evaluated in blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .spectral import barycentric, exp_flow

__all__ = ["Chain", "TauTable", "amplitudes", "barycentric", "exp_flow", "fft_sizes"]

#: rows x FFT points per block of FFTs (cache-sized)
FFT_BLOCK = 1 << 16
#: distinct tau above which ``A_k(tau)`` is interpolated in tau (4 x the first Chebyshev grid)
INTERPOLATE_ABOVE = 4 * 17


def fft_sizes(R, rho, order, J, want, max_fft):
    r"""FFT size per row for the Taylor coefficients of ``F`` on ``|z| = rho``, below ``R = |D/C|``.

    ``F`` is singular of order ``p = order`` (``Re nu + deg F_0``) at ``z = -D/C``, so its coefficients
    behave like ``n^{p-1}/Gamma(p) (rho/R)^n``: the size ``M`` is the first power of two
    ``>= max(64, 2 (J + want))`` past that hump, ``n log(R/rho) >= max(2 (p - 1), 50)`` for
    ``n = M - J - want``, and where ``rho < 1`` (no a-posteriori check possible) also with
    ``n^{p-1}/Gamma(p) (rho/R)^n < e^{-39.2}``.  ``2 * max_fft`` where none fits, and where
    ``|R - 1| <= 1e-12`` (the solution then occupies more than 1e12 modes).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.where(np.isfinite(R), np.log(R / rho), np.inf)
    powers = np.left_shift(1, np.arange(6, int(max_fft).bit_length()))
    n = (powers - J - want)[None, :].astype(float)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        fits = ((powers[None, :] >= max(64, 2 * (J + want))) & (n > 0)
                & (n * gap[:, None] >= max(2 * (order - 1), 50.0))
                & ((rho[:, None] == 1.0) | ((order - 1) * np.log(np.maximum(n, 1.0)) - math.lgamma(order)
                                            - n * gap[:, None] <= -39.2)))
    sizes = np.where(np.any(fits, axis=1), powers[np.argmax(fits, axis=1)], 2 * powers[-1])
    # |R - 1| <= 1e-12: the singularity sits on the unit circle to round-off; the coefficients decay
    # like R^-n, i.e. the solution occupies more than 1e12 modes (a smaller circle would only amplify
    # round-off by (R/rho)^n): beyond any FFT
    return np.where(np.abs(R - 1.0) <= 1e-12, 2 * powers[-1], sizes)


@dataclass(frozen=True)
class Chain:
    """The numbers of one exact chain solution (for one set of parameter values).

    ``gen``: ``(n11, n12, n21, n22)`` of the traceless generator ``N``; ``lam2 = lambda^2 = -det N``;
    ``kappa, nu``: exponents of the weight ``e^{kappa tau} (Cz + D)^{-nu}``; ``nu_integer``: ``nu`` is an
    integer (no branch of ``log D`` to follow); ``gauge``: ``phi``; ``shift``: ``s`` of the rescaling
    ``c_1 = 1, c_{k+1} = c_k k/(k + s)`` (``None``: ``c_k = 1``); ``max_fft``: the largest FFT before a
    clear error; ``name``: the generated function, for messages.
    """

    gen: tuple
    lam2: complex
    kappa: complex
    nu: complex
    nu_integer: bool
    gauge: complex
    shift: complex | None = None
    max_fft: int = 2**22
    name: str = "amplitudes"

    @property
    def lam(self) -> complex:
        return complex(np.sqrt(complex(self.lam2)))

    def scale(self, count: int) -> np.ndarray:
        """``c_k``, ``k = 1..count``."""
        c = np.ones(count, dtype=complex)
        if self.shift is not None:
            kk = np.arange(1, count)
            c[1:] = np.cumprod(kk / (kk + complex(self.shift)))
        return c

    def _log_d(self, flat: np.ndarray) -> np.ndarray:
        """``log D(tau)`` continuous from ``log D(0) = 0``, unwrapped along a fine grid through 0."""
        good = flat[np.isfinite(flat)]
        tmin = min(0.0, float(np.min(good))) if good.size else 0.0
        tmax = max(0.0, float(np.max(good))) if good.size else 0.0
        gen = np.array(self.gen, dtype=complex)
        rate = abs(self.lam) + float(np.sum(np.abs(gen))) + 1.0
        grid = np.union1d(np.linspace(tmin, tmax, int(np.ceil(8 * rate * (tmax - tmin))) + 2),
                          np.append(good, 0.0))
        d = exp_flow(self.lam, self.gen, grid)[3]
        logd = np.log(np.abs(d)) + 1j * np.unwrap(np.angle(d))
        logd -= 2j * np.pi * np.round(logd[np.searchsorted(grid, 0.0)].imag / (2 * np.pi))
        return logd[np.searchsorted(grid, np.where(np.isfinite(flat), flat, 0.0))]

    def columns(self, flat, a, want: int) -> list[np.ndarray]:
        """``A_k(tau)``, ``k = 1..n_fft``, for each entry of the 1-D float array ``flat``.

        ``a``: the initial amplitudes ``A_j(0)`` (complex, 1-D).  Every mode the FFT resolves (at least
        ``want``) is returned; beyond ``n_fft`` the solution is below round-off.  A non-finite ``tau``
        gives NaN.  The Möbius flow is taken at every ``tau`` at once, then one FFT per row, in blocks of
        rows of one size; a row on ``|z| = 1`` whose upper half of coefficients is not below
        ``1e-14 max |F|`` is redone at twice the size.
        """
        flat = np.asarray(flat, dtype=float)
        a = np.asarray(a, dtype=complex)
        b0 = a / self.scale(a.size)
        nu = round(complex(self.nu).real) if self.nu_integer else complex(self.nu)
        kappa, phi = complex(self.kappa), complex(self.gauge)
        logd = None if self.nu_integer else self._log_d(flat)
        good = np.isfinite(flat)
        sv = np.where(good, flat, 0.0)
        mA, mB, mC, mD = exp_flow(self.lam, self.gen, sv)
        with np.errstate(divide="ignore", invalid="ignore"):
            R = np.where(mC == 0, np.inf, np.abs(mD / np.where(mC == 0, 1, mC)))
            rho = np.where(R > 1.0 + 1e-12, 1.0, R / 1.1)
        nz = np.nonzero(b0)[0]
        order = max(1.0, float(np.real(nu)) + (nz[-1] if nz.size else 0))
        sizes = np.where(good, fft_sizes(R, rho, order, a.size, want, self.max_fft), 0)
        columns = [np.full(max(want, 1), np.nan, dtype=complex)] * flat.size
        while np.any(sizes > 0):
            size = int(np.min(sizes[sizes > 0]))
            if size > self.max_fft:
                s = flat[np.nonzero(sizes > self.max_fft)[0][0]]
                raise ValueError(f"{self.name}(): at tau = {s:g} the exact solution occupies more than "
                                 f"{self.max_fft} modes; evaluate at smaller tau")
            rows = np.nonzero(sizes == size)[0]
            sizes[rows] = 0
            unit = np.exp(2j * np.pi * np.arange(size) / size)
            k = np.arange(1, size + 1)
            scale = self.scale(size)
            for block in np.array_split(rows, max(1, (rows.size * size) // FFT_BLOCK)):
                r = rho[block][:, None]
                zs = r * unit[None, :]
                den = mC[block][:, None] * zs + mD[block][:, None]
                w = (mA[block][:, None] * zs + mB[block][:, None]) / den
                if self.nu_integer:
                    factor = den ** (-nu)
                else:
                    factor = np.exp(-nu * logd[block])[:, None] * (1 + (mC[block] / mD[block])[:, None] * zs) ** (-nu)
                values = np.exp(kappa * flat[block])[:, None] * factor * np.polyval(b0[::-1], w)
                coef = np.fft.fft(values, axis=1) / size
                redo = ((rho[block] == 1.0)
                        & (np.max(np.abs(coef[:, size // 2:]), axis=1) > 1e-14 * np.max(np.abs(values), axis=1)))
                sizes[block[redo]] = 2 * size
                out = np.exp(phi * k[None, :] * flat[block][:, None]) * scale[None, :] * (coef / r ** np.arange(size)[None, :])
                for i, row in zip(block[~redo], out[~redo]):
                    columns[i] = row
        return columns

    def direct(self, taus, a, K: int | None) -> np.ndarray:
        """``A_k(tau)``, ``k = 1..K``, one FFT per tau: shape ``(K, taus.size)``.  ``K = None``: every mode
        holding more than 1e-13 of ``sum |A_k|^2`` at some tau (at least ``len(a)``)."""
        a = np.asarray(a, dtype=complex)
        cols = self.columns(taus, a, a.size if K is None else K)
        if K is None:
            K = a.size
            for col in cols:
                cum = np.cumsum(np.abs(col) ** 2)
                K = max(K, int(np.searchsorted(cum, cum[-1] * (1 - 1e-13))) + 1)
        out = np.zeros((K, len(cols)), dtype=complex)
        for i, col in enumerate(cols):
            m = min(K, col.size)
            out[:m, i] = col[:m]
        return out

    def table(self, flat, a, K: int | None) -> np.ndarray:
        """``A_k(tau)``, ``k = 1..K``, at every entry of ``flat``: shape ``(K, flat.size)``, NaN where tau is
        not finite (see :class:`TauTable` for the method and ``K = None``)."""
        flat = np.asarray(flat, dtype=float)
        good = np.isfinite(flat)
        vals, inv = np.unique(flat[good], return_inverse=True)
        tab = TauTable(self, vals, a, K)
        out = np.full((tab.K, flat.size), np.nan, dtype=complex)
        out[:, good] = tab.at_unique(np.arange(vals.size))[:, np.ravel(inv)]
        return out


class TauTable:
    r"""``A_k(tau)`` of one :class:`Chain` at the sorted distinct values ``vals``, ``k = 1..K``.

    Few distinct tau (``<= 68``): one FFT evaluation each (:meth:`Chain.direct`).  Many: the amplitudes
    are analytic in tau, so ``e^{-i Im(phi k + kappa) tau} A_k(tau)`` (the gauge oscillation taken out)
    is interpolated at Chebyshev points of ``[min tau, max tau]``, their number doubled (nested points)
    until the last three Chebyshev coefficients are below 1e-14 of the largest value; it is then accurate
    to the round-off of the FFT values.  When that does not converge, one FFT per tau.  ``K = None``:
    every mode holding more than 1e-13 of ``sum |A_k|^2`` at some evaluated tau (at least ``len(a)``).

    Built once for all the values; :meth:`at_unique` evaluates any subset (in blocks: memory
    ``O(K x len(subset))``).
    """

    def __init__(self, chain: Chain, vals, a, K: int | None) -> None:
        self.chain, self.vals, self.a = chain, np.asarray(vals, dtype=float), np.asarray(a, dtype=complex)
        self._p, self._q = complex(chain.gauge).imag, complex(chain.kappa).imag
        self.values = None
        K0, vals, n = K, self.vals, 17
        if vals.size > INTERPOLATE_ABOVE and vals[-1] > vals[0]:
            lo, hi = vals[0], vals[-1]
            x = np.cos(np.pi * np.arange(n) / (n - 1))
            nodes = lo + (hi - lo) * (1 - x) / 2
            values = chain.direct(nodes, self.a, K)
            K = values.shape[0]
            values *= self._turn(nodes, K, -1)
            while True:
                ext = np.concatenate([values, values[:, -2:0:-1]], axis=1)
                cheb = np.fft.fft(ext, axis=1)[:, :n] / (n - 1)
                converged = np.max(np.abs(cheb[:, -3:])) <= 1e-14 * np.max(np.abs(values))
                if converged or 2 * (2 * n - 1) > vals.size:
                    break
                # nested Chebyshev points: the old ones are the even points of 2n - 1
                x2 = np.cos(np.pi * np.arange(1, 2 * n - 1, 2) / (2 * n - 2))
                new = lo + (hi - lo) * (1 - x2) / 2
                more = chain.direct(new, self.a, K) * self._turn(new, K, -1)
                both = np.zeros((K, 2 * n - 1), dtype=complex)
                both[:, ::2], both[:, 1::2] = values, more
                values, x, n = both, np.cos(np.pi * np.arange(2 * n - 1) / (2 * n - 2)), 2 * n - 1
            if converged:
                w = (-1.0) ** np.arange(n)
                w[0], w[-1] = 0.5 * w[0], 0.5 * w[-1]
                self.values, self.nodes, self.weights, self.lo, self.hi = values, x, w, lo, hi
        if self.values is None:
            K = K0
            if K is None:   # the mode count from every tau (in blocks)
                K = self.a.size
                for block in _blocks(vals.size, 256):
                    K = max(K, chain.direct(vals[block], self.a, None).shape[0])
        self.K = int(K)

    def _turn(self, taus, K, sign):
        return np.exp(sign * 1j * (self._p * np.arange(1, K + 1)[:, None] + self._q) * taus[None, :])

    def at_unique(self, index) -> np.ndarray:
        """``A_k(vals[index])``, shape ``(K, len(index))``."""
        taus = self.vals[np.asarray(index, dtype=int)]
        if self.values is None:
            return self.chain.direct(taus, self.a, self.K)
        out = np.empty((self.K, taus.size), dtype=complex)
        s = 1 - 2 * (taus - self.lo) / (self.hi - self.lo)
        n = self.nodes.size
        for block in _blocks(taus.size, max(1, (1 << 16) // n)):
            out[:, block] = self.values @ barycentric(s[block], self.nodes, self.weights).T
        out *= self._turn(taus, self.K, 1)
        return out


def amplitudes(fname: str, chain: Chain, tau, a, modes) -> np.ndarray:
    """The generated ``NAME(tau, a, modes)`` of a chain block: ``A_k(tau)``, ``k = 1..K``, complex
    ``(K,) + shape(tau)``; ``tau`` finite and ``>= 0``, ``a`` a non-empty finite 1-D array, ``modes``
    ``None`` (every mode that holds the solution) or a positive int."""
    tau = np.asarray(tau)
    if tau.dtype.kind not in "biuf":
        raise TypeError(f"{fname}(): tau must be real (got dtype {tau.dtype})")
    tau = tau.astype(float)
    if tau.size and (not np.all(np.isfinite(tau)) or np.min(tau) < 0):
        raise ValueError(f"{fname}(): tau must be finite and >= 0")
    a = np.asarray(a)
    if a.ndim != 1 or a.size == 0 or a.dtype.kind not in "biufc":
        raise ValueError(f"{fname}(): a must be a non-empty 1-D numeric array of initial amplitudes "
                         f"(got shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{fname}(): a must be finite: a[{int(np.nonzero(~np.isfinite(a))[0][0])}] is not")
    if modes is not None and (isinstance(modes, bool) or int(modes) != modes or modes < 1):
        raise ValueError(f"{fname}(): modes must be None or a positive integer (got {modes!r})")
    for name in ("lam2", "kappa", "nu", "gauge"):
        if not np.isfinite(complex(getattr(chain, name))):
            raise ValueError(f"{fname}(): the chain's {name} is not finite for these parameters")
    out = chain.table(tau.ravel(), a.astype(complex), None if modes is None else int(modes))
    return out.reshape((out.shape[0],) + tau.shape)


def _blocks(size: int, step: int) -> list[slice]:
    return [slice(r, min(r + step, size)) for r in range(0, size, max(1, step))]
