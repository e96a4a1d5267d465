r"""Exact solution of a chain on the whole line, ``k in Z``, evaluated with numpy.

The engine (:func:`perturb.continuum.chain.solve_line_chain`) continues the amplitudes of a chain with
offsets ``+-s`` to negative indices by ``A_{-n} = -conj(A_n)`` and gauges them, ``A_k = e^{phi k tau}
B_k``.  The generating function ``S(theta, tau) = sum_{k in Z} B_k e^{i k theta}`` is then transported:

.. math::  S(\theta, \tau) = e^{\kappa\tau} S_0(\Theta_\tau(\theta)),\qquad
           e^{i s \Theta_\tau} = \Phi_\tau(e^{i s\theta}) = \frac{A e^{is\theta} + B}{C e^{is\theta} + D},

``[[A, B], [C, D]] = exp(tau N)``, on the branch continuous from the identity:
``i s Theta = i s theta + log A + log1p(B/(A z)) - log D - log1p(C z/D)``, ``z = e^{i s theta}``, with
``log A(tau)``, ``log D(tau)`` continued from 0 along ``tau`` (requires ``|B| < |A|`` and ``|C| < |D|``,
true for a conservative chain, whose Möbius maps keep the unit circle).  The ``B_k`` are the Fourier
coefficients of ``S`` on the circle: an FFT whose size is doubled until the upper half of the spectrum
is below round-off.

Couplings outside the stencil (``defects``: ``dB_site += c B_source``) are solved by Duhamel's
principle: ``S(tau) = T_tau S_0 + int_0^tau T_{tau - sigma} G(sigma) d sigma`` with
``G = sum_d c_d B_{source_d}(sigma) e^{i site_d theta}``; the few source amplitudes obey a Volterra
equation of the second kind with smooth kernels ``K_{nk}(sigma) = [T_sigma e^{ik theta}]_n``, solved by
Chebyshev collocation on ``[0, tau_max]`` (Gauss--Legendre for the integrals), the number of nodes doubled
until the source amplitudes change by less than 1e-11 (relative).

Plain numpy, shipped verbatim to ``generated/_runtime/``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import field as _field
from .spectral import barycentric, exp_flow

__all__ = ["LineChain", "LineModes"]

#: the largest FFT on the circle before a clear error
MAX_FFT = 2**20
#: the most Chebyshev nodes of the Volterra collocation
MAX_NODES = 257


@dataclass(frozen=True)
class LineChain:
    """The numbers of one chain on the line for one set of parameter values.

    ``step`` = ``s``; ``gen`` ``(n11, n12, n21, n22)`` of the traceless ``N``; ``lam2 = -det N``;
    ``gauge`` ``phi``; ``kappa``; ``defects``: ``((site, source, c), ...)``; ``name``: for messages.
    """

    step: int
    gen: tuple
    lam2: complex
    gauge: complex
    kappa: complex
    defects: tuple = ()
    name: str = "amplitudes"

    @property
    def lam(self) -> complex:
        return complex(np.sqrt(complex(self.lam2)))

    # -- the circle map --------------------------------------------------------------------------
    def _logs(self, taus: np.ndarray) -> tuple[np.ndarray, ...]:
        """``A, B, C, D`` and the continuous ``log A``, ``log D`` at ``taus`` (1-D, finite, >= 0)."""
        taus = np.asarray(taus, dtype=float)
        mA, mB, mC, mD = exp_flow(self.lam, self.gen, taus)
        if np.any(np.abs(mB) >= np.abs(mA)) or np.any(np.abs(mC) >= np.abs(mD)):
            raise ValueError(f"{self.name}(): the Moebius flow does not keep the unit circle here (|B| >= |A| or "
                             "|C| >= |D|): the chain is not conservative for these parameters")
        tmax = float(np.max(taus)) if taus.size else 0.0
        rate = 2.0 * float(np.sum(np.abs(np.array(self.gen, dtype=complex)))) + 1.0
        n = int(np.ceil(8 * rate * tmax)) + 2
        for _ in range(8):
            grid = np.union1d(np.linspace(0.0, tmax, n), taus)
            gA, _, _, gD = exp_flow(self.lam, self.gen, grid)
            jumps = [np.abs(np.angle(v[1:] / v[:-1])) for v in (gA, gD)]
            if all(j.size == 0 or np.max(j) < np.pi / 4 for j in jumps):
                break
            n *= 4
        else:  # pragma: no cover - the rate bound above is generous
            raise RuntimeError(f"{self.name}(): could not follow arg A(tau) continuously")
        pos = np.searchsorted(grid, taus)
        out = []
        for v in (gA, gD):
            lg = np.log(np.abs(v)) + 1j * np.unwrap(np.angle(v))
            lg -= 1j * lg[0].imag   # log A(0) = log 1 = 0
            out.append(lg[pos])
        return mA, mB, mC, mD, out[0], out[1]

    def circle(self, taus, theta) -> np.ndarray:
        """``e^{i Theta_tau(theta)}``, shape ``(len(taus), len(theta))``."""
        mA, mB, mC, mD, lA, lD = self._logs(np.asarray(taus, dtype=float))
        z = np.exp(1j * self.step * np.asarray(theta, dtype=float))[None, :]
        expo = (lA[:, None] + np.log1p((mB / mA)[:, None] / z) - lD[:, None] - np.log1p((mC / mD)[:, None] * z))
        return np.exp(1j * np.asarray(theta, dtype=float))[None, :] * np.exp(expo / self.step)

    def _transport(self, E: np.ndarray, ks: np.ndarray, vals: np.ndarray) -> np.ndarray:
        """``sum_j vals_j E^{ks_j}`` (``ks`` nonzero integers) by Horner in ``E`` and ``1/E``."""
        out = np.zeros(E.shape, dtype=complex)
        for sign, base in ((1, E), (-1, 1.0 / E)):
            sel = ks * sign > 0
            if not np.any(sel):
                continue
            top = int(np.max(np.abs(ks[sel])))
            coef = np.zeros(top + 1, dtype=complex)
            np.add.at(coef, np.abs(ks[sel]), vals[sel])
            acc = np.full(E.shape, coef[top], dtype=complex)
            for c in coef[top - 1::-1]:
                acc = acc * base + c
            out += acc
        return out

    # -- the Volterra equation of the couplings outside the stencil ------------------------------
    def _kernel(self, sigma: np.ndarray, powers=None, srcs=None) -> tuple[np.ndarray, np.ndarray]:
        r"""``K[., n, k] = [T_sigma e^{i k theta}]_n`` for ``k`` in ``powers`` (default: the defect sites) and
        ``n`` in ``srcs`` (default: the defect sources): shape ``(len(sigma), len(srcs), len(powers))``, and
        the powers.

        In closed form: with ``b = B/A``, ``c = C/D``, ``e^{i k Theta} = e^{i k theta} (A/D)^{k/s}
        (1 + b/z)^{k/s} (1 + c z)^{-k/s}``, ``z = e^{i s theta}``, so the coefficient of ``e^{i n theta}``
        vanishes unless ``n = k + s j`` and is ``(A/D)^{k/s} sum_m binom(k/s, m) binom(-k/s, m + j) b^m
        c^{m+j}``, a series in ``bc`` (``|bc| < 1``) summed to round-off."""
        sites = np.array(sorted({d[0] for d in self.defects}) if powers is None else powers)
        srcs = self._sources() if srcs is None else np.asarray(srcs)
        sigma = np.asarray(sigma, dtype=float)
        mA, mB, mC, mD, lA, lD = self._logs(sigma)
        b, c = mB / mA, mC / mD
        q = np.max(np.abs(b * c)) if sigma.size else 0.0
        terms = 8 if q == 0 else int(min(np.ceil(np.log(1e-18) / np.log(q)) + 8, 10**6))
        out = np.zeros((sigma.size, srcs.size, sites.size), dtype=complex)
        s = self.step
        for jj, k in enumerate(sites):
            e = k / s
            lead = np.exp(e * (lA - lD))
            for ii, n in enumerate(srcs):
                if (n - k) % s:
                    continue
                j = (n - k) // s
                m0 = max(0, -j)
                # t_m = binom(e, m) binom(-e, m + j) b^m c^(m + j), from m0 by the ratio recurrence
                t = _binom(e, m0) * _binom(-e, m0 + j) * b**m0 * c ** (m0 + j)
                acc = t.copy()
                for m in range(m0, m0 + terms):
                    t = t * ((e - m) / (m + 1)) * ((-e - m - j) / (m + j + 1)) * (b * c)
                    acc += t
                    if m % 64 == 0 and np.all(np.abs(t) <= 1e-18 * np.maximum(np.abs(acc), 1e-300)):
                        break
                out[:, ii, jj] = lead * acc
        return out * np.exp(complex(self.kappa) * sigma)[:, None, None], sites

    def _sources(self) -> np.ndarray:
        return np.array(sorted({d[1] for d in self.defects}))

    def _coupling(self) -> np.ndarray:
        """``G[site index, source index] = c``."""
        sites = sorted({d[0] for d in self.defects})
        srcs = list(self._sources())
        G = np.zeros((len(sites), len(srcs)), dtype=complex)
        for site, src, c in self.defects:
            G[sites.index(site), srcs.index(src)] += complex(c)
        return G

    def _free_sources(self, taus, ks, b0, M=None) -> np.ndarray:
        """``[T_tau S_0]_n`` at the sources ``n``: shape ``(len(taus), D')`` (closed-form kernel)."""
        K, _ = self._kernel(np.asarray(taus, dtype=float), powers=ks)
        return K @ b0

    def history(self, tmax: float, ks, b0):
        """The source amplitudes ``B_n(sigma)`` on ``[0, tmax]`` as a callable (barycentric interpolation at
        Chebyshev points), from the Volterra equation (module docstring)."""
        G = self._coupling()
        nsrc = G.shape[1]
        prev = None
        n = 17
        while True:
            x = np.cos(np.pi * np.arange(n) / (n - 1))
            nodes = tmax * (1 - x) / 2
            w = (-1.0) ** np.arange(n)
            w[0], w[-1] = 0.5 * w[0], 0.5 * w[-1]
            gl, gw = np.polynomial.legendre.leggauss(n)
            f = self._free_sources(nodes, ks, b0)                          # (n, nsrc)
            # sigma_il = tau_i (1 + x_l)/2: K(tau_i - sigma_il), L_j(sigma_il)
            sig = nodes[:, None] * (1 + gl[None, :]) / 2
            K, _ = self._kernel((nodes[:, None] - sig).ravel())            # (n*n, nsrc, nsite)
            K = K.reshape(n, n, nsrc, -1) @ G                              # (n, n, nsrc, nsrc)
            L = barycentric(sig.ravel(), nodes, w).reshape(n, n, n)        # (i, l, j)
            wt = nodes[:, None] * gw[None, :] / 2                          # (i, l)
            # Mat[i, a, j, b] = sum_l wt[i,l] K[i,l,a,b] L[i,l,j]
            Mat = np.einsum("il,ilab,ilj->iajb", wt, K, L).reshape(n * nsrc, n * nsrc)
            sol = np.linalg.solve(np.eye(n * nsrc) - Mat, f.reshape(-1)).reshape(n, nsrc)
            if prev is not None:
                old = barycentric(nodes, prev[0], prev[1]) @ prev[2]
                scale = max(float(np.max(np.abs(sol))), 1e-300)
                if np.max(np.abs(old - sol)) <= 1e-11 * scale:
                    break
            if 2 * n - 1 > MAX_NODES:
                raise RuntimeError(f"{self.name}(): the Volterra equation of the couplings outside the stencil "
                                   f"did not converge with {n} Chebyshev nodes on 0 <= tau <= {tmax:g}")
            prev = (nodes, w, sol)
            n = 2 * n - 1
        nodes_f, w_f, sol_f = nodes, w, sol
        return (lambda s: barycentric(np.atleast_1d(s), nodes_f, w_f) @ sol_f), n

    # -- the coefficients -------------------------------------------------------------------------
    def coefficients(self, taus, a, want: int, gauged: bool = True) -> np.ndarray:
        """``A_k(tau)``, ``k = 1..K`` (``K >= want``: every mode the FFT resolves), shape ``(K, len(taus))``.

        ``a``: ``A_j(0)``, ``j = 1..J`` (complex); the line data are ``B_j = a_j``, ``B_{-j} = -conj(a_j)``.
        ``gauged=False``: the ``B_k = e^{-phi k tau} A_k`` instead.
        """
        taus = np.asarray(taus, dtype=float)
        a = np.asarray(a, dtype=complex)
        J = a.size
        ks = np.concatenate([np.arange(1, J + 1), -np.arange(1, J + 1)])
        b0 = np.concatenate([a, -np.conj(a)])
        nz = b0 != 0
        ks, b0 = ks[nz], b0[nz]
        hist = None
        if any(complex(d[2]) != 0 for d in self.defects) and taus.size and np.max(taus) > 0:
            hist, _ = self.history(float(np.max(taus)), ks, b0)
        kap = np.exp(complex(self.kappa) * taus)
        sizes = self._sizes(taus, int(np.max(np.abs(ks))) if ks.size else 1, want)
        rows: list = [None] * taus.size
        pending = np.arange(taus.size)
        while pending.size:   # rows of one FFT size at a time; a row whose spectrum is not resolved doubles
            M = int(np.min(sizes[pending]))
            if M > MAX_FFT:
                raise ValueError(f"{self.name}(): the exact solution occupies more than {MAX_FFT // 4} modes at "
                                 f"tau = {taus[pending[np.argmax(sizes[pending])]]:g}; evaluate at smaller tau")
            sel = pending[sizes[pending] == M]
            theta = 2 * np.pi * np.arange(M) / M
            vals = self._transport(self.circle(taus[sel], theta), ks, b0) * kap[sel, None]
            if hist is not None:
                vals = vals + self._duhamel(taus[sel], theta, hist)
            c = np.fft.fft(vals, axis=1) / M
            top = np.max(np.abs(c[:, M // 4: 3 * M // 4]), axis=1)
            bad = top > 1e-15 * np.maximum(np.max(np.abs(vals), axis=1), 1e-300)
            for i, row in zip(sel[~bad], c[~bad]):
                rows[i] = row[1: M // 4]
            sizes[sel[bad]] = 2 * M
            pending = np.setdiff1d(pending, sel[~bad])
        K = max(want, 1)
        for row in rows:
            cum = np.cumsum(np.abs(row) ** 2)
            if cum.size and cum[-1] > 0:
                K = max(K, int(np.argmax(cum >= (1 - 1e-13) * cum[-1])) + 1)
        out = np.zeros((K, taus.size), dtype=complex)
        for i, row in enumerate(rows):
            m = min(K, row.size)
            out[:m, i] = row[:m]
        if gauged:
            out *= np.exp(complex(self.gauge) * np.outer(np.arange(1, K + 1), taus))
        return out

    def _sizes(self, taus, J: int, want: int) -> np.ndarray:
        """First FFT size per tau: the circle map's coefficients fall like ``q^{n/s}``, ``q = max(|B/A|,
        |C/D|)`` (the branch points of ``(1 + b/z)^{1/s}``, ``(1 + cz)^{-1/s}``), so ``n = 40 s/log(1/q)``
        of them reach round-off; the size is the power of two ``>= 2 (n + J + want) + 64``."""
        mA, mB, mC, mD, _, _ = self._logs(taus)
        q = np.maximum(np.abs(mB / mA), np.abs(mC / mD))
        with np.errstate(divide="ignore"):
            n = np.where(q > 0, 40.0 * self.step / -np.log(np.where(q > 0, q, 0.5)), 0.0)
        need = 2 * (np.minimum(n, MAX_FFT) + J + want) + 64
        return (2 ** np.ceil(np.log2(need))).astype(np.int64)

    def table(self, vals, a, want: int) -> np.ndarray:
        """``A_k(tau)`` at the sorted distinct ``vals`` (as :meth:`coefficients`).  Many values (more than
        68): the ``B_k`` are analytic in tau, so they are interpolated at Chebyshev points of
        ``[min, max]`` (barycentric), their number doubled (nested points, 17, 33, ...) until the last
        three Chebyshev coefficients are below 1e-13 of the largest value; otherwise (or when that does
        not converge before the number of values is reached) one evaluation per value."""
        vals = np.asarray(vals, dtype=float)
        if vals.size <= 68 or vals[-1] <= vals[0]:
            return self.coefficients(vals, a, want)
        lo, hi = vals[0], vals[-1]
        n = 17
        while 2 * n - 1 <= vals.size:
            x = np.cos(np.pi * np.arange(n) / (n - 1))
            nodes = lo + (hi - lo) * (1 - x) / 2
            B = self.coefficients(nodes, a, want, gauged=False)
            ext = np.concatenate([B, B[:, -2:0:-1]], axis=1)
            cheb = np.fft.fft(ext, axis=1)[:, :n] / (n - 1)
            if np.max(np.abs(cheb[:, -3:])) <= 1e-13 * max(float(np.max(np.abs(B))), 1e-300):
                w = (-1.0) ** np.arange(n)
                w[0], w[-1] = 0.5 * w[0], 0.5 * w[-1]
                out = B @ barycentric(1 - 2 * (vals - lo) / (hi - lo), x, w).T
                k = np.arange(1, out.shape[0] + 1)
                return out * np.exp(complex(self.gauge) * np.outer(k, vals))
            n = 2 * n - 1
        return self.coefficients(vals, a, want)

    def _duhamel(self, taus, theta, hist) -> np.ndarray:
        """``int_0^tau T_{tau - sigma} G(sigma) d sigma`` on the grid ``theta``: shape ``(len(taus), M)``."""
        G = self._coupling()
        sites = np.array(sorted({d[0] for d in self.defects}))
        n = 48
        gl, gw = np.polynomial.legendre.leggauss(n)
        out = np.zeros((taus.size, theta.size), dtype=complex)
        for i, tau in enumerate(taus):
            if tau <= 0:
                continue
            sig = tau * (1 + gl) / 2
            src = hist(sig) @ G.T                                          # (n, nsite): c B_source
            E = self.circle(tau - sig, theta)                              # (n, M)
            grow = np.exp(complex(self.kappa) * (tau - sig)) * gw * tau / 2
            acc = np.zeros(theta.size, dtype=complex)
            for j, site in enumerate(sites):
                acc += (grow[:, None] * src[:, j: j + 1] * E ** int(site)).sum(axis=0)
            out[i] = acc
        return out


def _binom(e: float, m: int) -> float:
    """``binom(e, m)`` for real ``e`` and an integer ``m >= 0``."""
    out = 1.0
    for i in range(m):
        out *= (e - i) / (i + 1)
    return out


class LineModes:
    """``A_k(tau)`` of a chain on the line, for the runtime's :class:`.field.StringField`.

    ``initial(k, a_k, b_k, eps, **p)`` gives ``A_k(0)``; ``chain(eps, **p)`` the :class:`LineChain` of one
    set of parameter values.  ``modes=None``: ``K`` = the modes holding all but 1e-13 of
    ``sum_{k >= 1} |A_k|^2`` at every evaluated tau (the FFT resolves every mode to round-off).
    """

    def __init__(self, name: str, params: tuple[str, ...], initial, chain, refuse=None) -> None:
        self.name, self.params, self.initial, self.chain, self.refuse = name, tuple(params), initial, chain, refuse

    def initial_values(self, eps, p, a, b) -> np.ndarray:
        k = np.arange(1, a.size + 1, dtype=float)
        return self.initial(k, a, b, eps, **p) + 0j * k

    def provider(self, taus, eps, p, a, b, modes, fname):
        return _LineRows(self, np.asarray(taus, dtype=float), eps, p, a, b, modes)

    def amplitudes(self, tau, eps, p, a, b, modes):
        """The generated ``amplitudes()``: complex ``(K,) + broadcast shape of tau and p``."""
        return _field._amplitudes(self, tau, eps, p, a, b, modes)


class _LineRows:
    def __init__(self, model, taus, eps, p, a, b, modes):
        a, b = _field._data(model.name, a, b)
        groups, which = _field._groups(p, taus.size)
        self.K = modes if modes is not None else max(a.size, 1)
        parts = []
        for g, pv in enumerate(groups):
            idx = np.nonzero(which == g)[0]
            vals, pos = np.unique(taus[idx], return_inverse=True)
            a0 = model.initial_values(eps, pv, a, b)
            coef = model.chain(eps, **pv).table(vals, a0, 0 if modes is None else modes)
            parts.append((idx, np.ravel(pos), coef))
            if modes is None:
                self.K = max(self.K, coef.shape[0])
        self.table = np.zeros((self.K, taus.size), dtype=complex)
        for idx, pos, coef in parts:
            m = min(self.K, coef.shape[0])
            self.table[:m, idx] = coef[:m, pos]

    def rows(self, index) -> np.ndarray:
        return self.table[:, np.asarray(index, dtype=int)]
