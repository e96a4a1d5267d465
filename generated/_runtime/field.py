r"""Modal fields of a string on a moving domain, evaluated with numpy in blocks.

A first-order string evaluator is

.. math::  u(x, t) = \sum_{k\ge1} 2\,\mathrm{Re}\big(A_k(\tau) e^{i\,\mathrm{phase}_k(t)}\big)\,
           \sin\frac{k\pi x}{l(t)},\qquad \tau = \varepsilon t,

with slow amplitudes ``A_k`` from a diagonal closed form (:class:`DiagonalModes`:
``A_k(tau) = A_k(0) e^{g(k, tau)}``) or from the exact solution of an infinite chain
(:class:`ChainModes`, :mod:`.chain`).  A generated module prints the expressions of its derivation
(``l(t)``, ``phase_k(t)``, ``A_k(0)``, ``g``, the chain's numbers, the refusal and warning conditions) as
small functions and hands them to the classes here; everything numerical happens in this module.

Summation (:class:`StringField`):

* **closed mode sum** (chains with ``k c_k = 1``, ``nu = 2``): ``u = Im e^{kappa tau}[S_0(w+) - S_0(w-)]``,
  ``S_0(w) = sum_j A_j(0) w^j``, ``w+- = Phi_tau(e^{phi tau} e^{i(psi +- theta)})``, every mode at once,
  while ``|C e^{phi tau}| < |D|`` holds in floating point (see :data:`CLOSED_MARGIN`);
* **tensor grids** of times and angles (``x = xi l(t)``, detected by strides): one matrix product
  ``sin(theta k) @ c(t)`` per block of times;
* **scattered points**: Clenshaw's recurrence ``b_k = c_k + 2 cos(theta) b_{k+1} - b_{k+2}``,
  ``u = b_1 sin(theta)``, over blocks of points sorted by time.

Memory is ``O(block)``: at most about :data:`BLOCK_BYTES` of mode coefficients at a time, never
``points x modes``.

To O(eps^2) (modes that do not couple) a module adds :class:`SecondOrderField`: ``eps w_1``, the
particular response ``P_1`` of each data mode and the free waves ``Phi(theta + xi) - Phi(theta - xi)``
of all of them (the kink of sine data on a moving end), with the reconstituted amplitudes
``Ahat_k = A_k(0) exp(int g + eps int c_2)``; the leading sum with ``Ahat_k`` is a :class:`StringField`
over a :class:`DiagonalModes` of that exponent.
"""

from __future__ import annotations

import numbers
import os
import warnings
from collections.abc import Callable

import numpy as np

from . import chain as _chain
from .checks import ValidityWarning

__all__ = ["ChainModes", "DiagonalModes", "SecondOrderField", "StringField", "check_data", "check_modes",
           "check_order", "closed_tau_limit", "real_arrays", "refuse_where"]

#: bytes of mode coefficients per block (amplitudes, phases, coefficients)
BLOCK_BYTES = 1 << 26
#: times per block of the free waves on a tensor grid: a dozen (positions x times) arrays live at once,
#: kept in the cache (at 256 positions 1.5 MiB; blocks of BLOCK_BYTES ran 1.3-1.5x slower on this host)
PHI_TIMES = 64
#: the free waves' table (:class:`PhiTable`): its interpolation error bound at most this times the sum of the
#: coefficients' magnitudes (about the rounding of the exact series), in at most PHI_CELLS_MAX cells (else the
#: exact series point by point)
PHI_TABLE_TOL = 1e-12
PHI_CELLS_MAX = 1 << 18
#: the largest number of modes of a converged chain sum (modes=None)
MAX_MODES = 32768
#: the closed mode sum is evaluated where 1 - |C e^{phi tau}/D| exceeds this (about 45 ulp), i.e. while
#: the Möbius images stay inside the unit circle in floating point; for a hyperbolic flow
#: 1 - |C/D| ~ e^{-2 Re(lambda) tau}, so this is Re(lambda) tau < ~16 (the solution then occupies
#: ~1e14 modes).  Inside, the absolute error is ~1e-11 of the data (measured against extended
#: precision); relative to |u|, which decays like 1/<k>, it grows like 1e-16/(1 - |C/D|).
CLOSED_MARGIN = 1e-14


def _fail(fname: str, msg: str) -> None:
    raise ValueError(f"{fname}(): {msg}")


def check_data(fname: str, name: str, values) -> np.ndarray:
    """A 1-D float array of finite sine coefficients (``a`` or ``b``); refuses anything else by name."""
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"{fname}(): {name} must be a 1-D sequence of real sine coefficients "
                        f"(got {type(values).__name__})") from None
    if arr.ndim != 1:
        _fail(fname, f"{name} must be a 1-D sequence of sine coefficients (got shape {arr.shape})")
    bad = np.nonzero(~np.isfinite(arr))[0]
    if bad.size:
        _fail(fname, f"{name} must be finite: {name}[{bad[0]}] = {arr[bad[0]]}")
    return arr


def check_modes(fname: str, modes) -> int | None:
    """``None`` or a positive int."""
    if modes is None:
        return None
    if (isinstance(modes, bool) or not isinstance(modes, numbers.Real) or not np.isfinite(modes)
            or int(modes) != modes or modes < 1):
        _fail(fname, f"modes must be None or a positive int (got {modes!r})")
    return int(modes)


def _finite(fname: str, name: str, value) -> None:
    if not np.all(np.isfinite(value)):
        _fail(fname, f"{name} must be finite (got {value!r})" if np.ndim(value) == 0 else f"{name} must be finite")


def _check_memory(fname: str, count: int, what: str) -> None:
    """A clear MemoryError before allocating ``count`` complex values that cannot fit."""
    need = 16.0 * count
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        total = float("inf")
    if need > 0.5 * total:
        raise MemoryError(f"{fname}(): {what} needs {need / 2**30:.1f} GiB, more than half of this "
                          f"machine's memory ({total / 2**30:.1f} GiB); pass fewer points or a smaller "
                          "modes= (u() evaluates in blocks and needs no such array)")


def _data(fname: str, a, b) -> tuple[np.ndarray, np.ndarray]:
    a, b = check_data(fname, "a", a), check_data(fname, "b", b)
    J = max(a.size, b.size)
    return np.concatenate([a, np.zeros(J - a.size)]), np.concatenate([b, np.zeros(J - b.size)])


def _take(p: dict, index) -> dict:
    return {n: (v if np.ndim(v) == 0 else v[index]) for n, v in p.items()}


def _groups(p: dict, size: int) -> tuple[list[dict], np.ndarray]:
    """Distinct rows of parameter values: ``([values of group g], group of each point)``."""
    if all(np.ndim(v) == 0 for v in p.values()):
        return [p], np.zeros(size, dtype=int)
    names = list(p)
    table = np.stack([np.broadcast_to(p[n], (size,)) for n in names], axis=-1)
    rows, which = np.unique(table, axis=0, return_inverse=True)
    return [dict(zip(names, row)) for row in rows], np.ravel(which)


class DiagonalModes:
    """``A_k(tau) = A_k(0) exp(g(k, tau))`` for modes that do not couple.

    ``initial(k, a_k, b_k, eps, **p)`` and ``growth(k, tau, eps, **p)`` are the printed expressions
    (parameters passed as complex arrays); ``params`` the names they take.
    """

    def __init__(self, name: str, params: tuple[str, ...], initial: Callable, growth: Callable,
                 refuse: Callable | None = None) -> None:
        self.name, self.params, self.initial, self.growth = name, tuple(params), initial, growth
        self.refuse = refuse

    def provider(self, taus, eps, p, a, b, modes, fname):
        """The amplitudes at the points ``taus`` (1-D) with parameters ``p`` (scalars or 1-D)."""
        return _DiagonalRows(self, np.asarray(taus, dtype=float), eps, p, a, b, modes)

    def amplitudes(self, tau, eps, p, a, b, modes):
        """The generated ``amplitudes()``: complex ``(K,) + broadcast shape of tau and p``."""
        return _amplitudes(self, tau, eps, p, a, b, modes)


class _DiagonalRows:
    def __init__(self, model, taus, eps, p, a, b, modes):
        a, b = _data(model.name, a, b)
        J = a.size
        self.K = J if modes is None else modes
        self.a = np.concatenate([a, np.zeros(max(self.K - J, 0))])[: self.K]
        self.b = np.concatenate([b, np.zeros(max(self.K - J, 0))])[: self.K]
        self.model, self.taus, self.eps = model, taus, eps
        self.p = {n: np.asarray(v, dtype=complex) for n, v in p.items()}

    def rows(self, index) -> np.ndarray:
        k = np.arange(1, self.K + 1, dtype=float)[:, None]
        p = {n: (v if v.ndim == 0 else v[index][None, :]) for n, v in self.p.items()}
        tau = self.taus[index][None, :]
        init = self.model.initial(k, self.a[:, None], self.b[:, None], self.eps, **p)
        return init * np.exp(self.model.growth(k, tau, self.eps, **p)) + 0 * tau


class ChainModes:
    """``A_k(tau)`` from the exact solution of an infinite chain (:class:`.chain.Chain`).

    ``initial(k, a_k, b_k, eps, **p)`` gives ``A_k(0)``; ``chain(eps, **p)`` the :class:`.chain.Chain` of
    one set of parameter values (also called with parameter arrays by the closed mode sum);
    ``weights(k, eps, **p)`` the ``w_k`` of the conserved ``sum_k w_k |A_k|^2``.  ``modes=None``: ``K`` =
    the modes holding all but 1e-13 of ``sum_k |A_k|^2`` at the evaluated tau, doubled until
    ``sum_{k<=K} w_k |A_k|^2`` holds the conserved total to 1e-10 (relative) at every tau (at most
    :data:`MAX_MODES`).
    """

    def __init__(self, name: str, params: tuple[str, ...], initial: Callable, chain: Callable,
                 weights: Callable, refuse: Callable | None = None) -> None:
        self.name, self.params, self.refuse = name, tuple(params), refuse
        self.initial, self.chain, self.weights = initial, chain, weights

    def initial_values(self, eps, p, a, b) -> np.ndarray:
        k = np.arange(1, a.size + 1, dtype=float)
        return self.initial(k, a, b, eps, **p) + 0j * k

    def provider(self, taus, eps, p, a, b, modes, fname):
        return _ChainRows(self, np.asarray(taus, dtype=float), eps, p, a, b, modes, fname)

    def amplitudes(self, tau, eps, p, a, b, modes):
        return _amplitudes(self, tau, eps, p, a, b, modes)


class _ChainRows:
    def __init__(self, model, taus, eps, p, a, b, modes, fname):
        a, b = _data(model.name, a, b)
        self.model, self.taus, self.eps, self.p = model, taus, eps, p
        groups, self.which = _groups(p, taus.size)
        self.parts = []
        for g, pv in enumerate(groups):
            idx = np.nonzero(self.which == g)[0]
            vals, pos = np.unique(taus[idx], return_inverse=True)
            a0 = model.initial_values(eps, pv, a, b)
            ch = model.chain(eps, **pv)
            self.parts.append([pv, a0, ch, vals, np.ravel(pos), idx])
        self.pos = np.zeros(taus.size, dtype=int)
        for _, _, _, _, pos, idx in self.parts:
            self.pos[idx] = pos
        self._tables(modes)
        if modes is None:
            self._converge(a.size, fname)

    def _tables(self, K):
        self.tables = [_chain.TauTable(ch, vals, a0, K) for _, a0, ch, vals, _, _ in self.parts]
        self.K = max([t.K for t in self.tables] + [self.parts[0][1].size if K is None else K])

    def _converge(self, J, fname):
        self.K = min(self.K, MAX_MODES)
        while True:
            ok = True
            for (pv, a0, _, _, _, idx), tab in zip(self.parts, self.tables):
                total = np.sum(np.real(self.model.weights(np.arange(1.0, J + 1), self.eps, **pv)) * np.abs(a0) ** 2)
                w = np.real(self.model.weights(np.arange(1.0, self.K + 1), self.eps, **pv))[:, None]
                step = max(1, BLOCK_BYTES // (16 * self.K))
                for r in range(0, tab.vals.size, step):
                    amp = tab.at_unique(np.arange(r, min(r + step, tab.vals.size)))[: self.K]
                    held = np.sum(w[: amp.shape[0]] * np.abs(amp) ** 2, axis=0)
                    if total != 0 and not np.all(np.abs(held - total) <= 1e-10 * total):
                        ok = False
                        break
                if not ok:
                    break
            if ok:
                return
            if self.K >= MAX_MODES:
                raise RuntimeError(f"{fname}(): {self.K} modes do not hold the conserved quantity to 1e-10 "
                                   "(energy has spread too far for this tau); pass modes= explicitly")
            self._tables(min(2 * self.K, MAX_MODES))

    def rows(self, index) -> np.ndarray:
        index = np.asarray(index, dtype=int)
        out = np.zeros((self.K, index.size), dtype=complex)
        which = self.which[index]
        for g, tab in enumerate(self.tables):
            sel = np.nonzero(which == g)[0] if len(self.tables) > 1 else np.arange(index.size)
            if sel.size:
                part = tab.at_unique(self.pos[index[sel]])[: self.K]
                out[: part.shape[0], sel] = part
        return out


def _amplitudes(model, tau, eps, p, a, b, modes):
    """``A_k(tau)`` at every point of ``broadcast(tau, p)``: complex ``(K,) + shape``."""
    fname = model.name
    modes = check_modes(fname, modes)
    _finite(fname, "eps", eps)
    tau = np.asarray(tau, dtype=float)
    _finite(fname, "tau", tau)
    for n, v in p.items():
        _finite(fname, n, v)
    if model.refuse is not None:
        refuse_where(fname, model.refuse(eps, **p))
    arrays = np.broadcast_arrays(tau, *p.values())
    shape = arrays[0].shape
    flat = arrays[0].ravel()
    pf = {n: (v if np.ndim(v) == 0 else arr.ravel()) for (n, v), arr in zip(p.items(), arrays[1:])}
    rows = model.provider(flat, eps, pf, a, b, modes, fname)
    _check_memory(fname, rows.K * flat.size, f"the array of {rows.K} modes at {flat.size} times")
    out = np.empty((rows.K, flat.size), dtype=complex)
    step = max(1, BLOCK_BYTES // (16 * max(rows.K, 1)))
    for r in range(0, flat.size, step):
        sl = np.arange(r, min(r + step, flat.size))
        out[:, sl] = rows.rows(sl)
    return out.reshape((rows.K,) + shape)


def closed_tau_limit(lam) -> float:
    """The slow time beyond which the closed mode sum fails in floating point: ``1 - |C/D|`` falls like
    ``e^{-2 Re(lam) tau}`` and reaches :data:`CLOSED_MARGIN` at ``tau = log(1/CLOSED_MARGIN)/(2 Re lam)``
    (``inf`` for an elliptic or parabolic flow)."""
    re = float(np.real(np.sqrt(complex(lam))) if np.ndim(lam) == 0 else np.min(np.real(lam)))
    return float(np.log(1 / CLOSED_MARGIN) / (2 * re)) if re > 0 else float("inf")


class StringField:
    """``u(x, t)`` of a string: ``sum_k 2 Re(A_k(eps t) e^{i phase_k(t)}) sin(k pi x/l(t))``.

    ``length(t, eps, **p)``, ``phase(k, t, eps, **p)``: the printed ``l(t)`` and ``phase_k(t)``;
    ``modes``: the :class:`DiagonalModes` / :class:`ChainModes` of the amplitudes (it takes the parameters
    named in its ``params``); ``refuse(t, eps, **p)`` / ``warn(t, eps, **p)``: tuples of
    ``(condition array, message)`` — ``ValueError`` / ``ValidityWarning`` where the condition holds;
    ``rate(t, eps, **p)``: ``psi(t) = phase_k(t)/k`` when the chain's mode sum is closed (else ``None``).

    Summation: a matrix product on tensor grids of times and angles, else Clenshaw's recurrence, in
    blocks of points (memory independent of points x modes); modes below 1e-17 of the largest at every
    time are left out.  ``modes=None`` on a closed chain: the whole infinite sum in closed form, with
    ``psi = phase_k/k``, ``theta = pi x/l(t)`` and ``S_0(w) = sum_j A_j(0) w^j``,
    ``u = Im exp(kappa tau) [S_0(w+) - S_0(w-)]``, ``w+- = Phi_tau(exp(gauge tau) exp(i (psi +- theta)))``,
    ``Phi_tau(z) = (A z + B)/(C z + D)``, ``[[A, B], [C, D]] = exp(tau N)``; it holds while
    ``|C exp(gauge tau)| < (1 - 1e-14) |D|`` in floating point (``Re(lambda) tau < ~16``, absolute error
    ~1e-11 of the data) and raises a ``ValueError`` naming the limit beyond it (the solution then
    occupies ~1e14 modes and no sum represents it).
    """

    def __init__(self, name: str, *, length: Callable, phase: Callable, modes, refuse: Callable,
                 warn: Callable, rate: Callable | None = None, warning: type = ValidityWarning) -> None:
        self.name, self.length, self.phase, self.modes = name, length, phase, modes
        self.refuse, self.warn, self.rate, self.warning = refuse, warn, rate, warning

    def __call__(self, x, t, eps, p: dict, a, b, modes, shape):
        """Evaluate at the broadcast arrays ``x, t`` (parameters ``p``: scalars or arrays broadcasting
        with them); returns a float array of ``shape``."""
        fname = self.name
        modes = check_modes(fname, modes)
        a, b = _data(fname, a, b)
        _finite(fname, "eps", eps)
        for n, v in p.items():
            _finite(fname, n, v)
        # l(t) on the distinct layout of t only (a broadcast t repeats its values along stride-0 axes)
        tc = t[tuple(slice(None) if st or n == 1 else slice(0, 1) for st, n in zip(t.strides, t.shape))]
        if not np.all(np.isfinite(tc)):      # (a non-finite x shows in theta below)
            _fail(fname, "x and t must be finite")
        with np.errstate(divide="ignore", invalid="ignore"):
            ell = self.length(tc, eps, **p) + 0 * tc
            refuse_where(fname, self.refuse(tc, eps, **p))
            for cond, msg in self.warn(tc, eps, **p):
                if np.any(cond):
                    warnings.warn(f"{fname}(): {msg}", self.warning, stacklevel=3)
        theta = x * (np.pi / ell)
        if theta.size:
            lo, hi = np.min(theta), np.max(theta)
            if not np.isfinite(lo + hi):
                _fail(fname, "x and t must be finite")
            if lo < -1e-12 * np.pi or hi > np.pi * (1 + 1e-12):
                _fail(fname, "x must lie in the domain 0 <= x <= l(t)")
        if a.size == 0:
            return np.zeros(shape)
        scalar = all(np.ndim(v) == 0 for v in p.values())
        tensor = _tensor_axis(t, theta) if scalar else None
        if tensor is not None:
            axis, tu, angles = tensor
            pts = None
        elif scalar:
            # amplitudes and phases once per distinct time; points sorted by time, in blocks
            tflat = np.broadcast_to(t, shape).ravel()
            order = np.argsort(tflat, kind="stable")
            ts = tflat[order]
            new = np.empty(ts.size, dtype=bool)
            new[:1] = True
            np.not_equal(ts[1:], ts[:-1], out=new[1:])
            tu = ts[new]
            pts = (order, np.cumsum(new) - 1)
            del ts, new
        else:
            # parameter arrays: every point has its own time and parameter values
            arrays = np.broadcast_arrays(x, t, theta, *p.values())
            tu = arrays[1].ravel()
            p = {n: arr.ravel() for n, arr in zip(p, arrays[3:])}
            pts = (np.arange(tu.size), np.arange(tu.size))
        theta_flat = None if tensor is not None else np.broadcast_to(theta, shape).ravel()
        if modes is None and self.rate is not None:
            return self._closed(tu, eps, p, a, b, tensor, theta_flat, pts, shape)
        pa = {n: p[n] for n in self.modes.params}
        rows = self.modes.provider(eps * tu, eps, pa, a, b, modes, fname)
        if tensor is not None:
            return _tensor_sum(self, rows, tu, eps, p, angles, axis, shape)
        return _clenshaw(self, rows, tu, eps, p, theta_flat, pts, shape)

    def coefficients(self, rows, index, tu, eps, p):
        """Real mode coefficients ``c_k(t) = 2 Re(A_k(tau) e^{i phase_k(t)})`` at ``tu[index]`` (one row
        per mode), with the modes below 1e-17 of the largest at every time dropped from the top."""
        amp = rows.rows(index)
        k = np.arange(1.0, amp.shape[0] + 1)[:, None]
        pk = _take(p, index)
        pk = {n: (v if np.ndim(v) == 0 else v[None, :]) for n, v in pk.items()}
        tb = tu[index][None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            phase = self.phase(k, tb, eps, **pk) + 0 * tb
        coef = 2 * np.real(amp * (np.exp(1j * phase) if np.iscomplexobj(phase) else _cis(phase)))
        size = np.max(np.abs(coef), axis=1) if coef.size else np.zeros(0)
        keep = np.nonzero(size > 1e-17 * (np.max(size) if size.size else 0.0))[0]
        return coef[: keep[-1] + 1 if keep.size else 0]

    def _closed(self, tu, eps, p, a, b, tensor, theta_flat, pts, shape):
        """Every mode of the exact chain at once (``ChainSolution.mode_sum_formula``)."""
        fname, model = self.name, self.modes
        pa = {n: p[n] for n in model.params}
        s0 = model.initial_values(eps, pa, a, b)

        def _s0(w):
            out = np.full(w.shape, s0[-1])
            for c in s0[-2::-1]:
                out *= w
                out += c
            return out * w

        def flow(index):
            tt = tu[index]
            pk = _take(p, index)
            ch = model.chain(eps, **{n: pk[n] for n in model.params})
            tau = eps * tt
            lam = np.sqrt(np.asarray(ch.lam2, dtype=complex))
            mA, mB, mC, mD = _chain.exp_flow(lam, ch.gen, tau)
            rot = np.exp(ch.gauge * tau + 1j * (self.rate(tt, eps, **pk) + 0 * tt))
            grow = np.exp(ch.kappa * tau + 0j * tau)
            mA, mC = mA * rot, mC * rot
            # the series converges on |zeta| = 1 where |C e^{gauge tau}| < |D|, in floating point with margin
            with np.errstate(divide="ignore", invalid="ignore"):
                bad = ~(np.abs(mC) < (1 - CLOSED_MARGIN) * np.abs(mD))
            if np.any(bad):
                i = int(np.nonzero(bad)[0][0])
                lim = closed_tau_limit(np.broadcast_to(lam, tau.shape)[i] ** 2)
                _fail(fname, f"at t = {tt[i]:g} (tau = {tau[i]:g}) the exact chain solution is beyond the "
                      f"floating-point range of its closed mode sum: the Moebius image of the unit circle "
                      f"reaches the circle itself (1 - |C/D| < {CLOSED_MARGIN:g}), which happens once "
                      f"Re(lambda) tau exceeds about {np.log(1 / CLOSED_MARGIN) / 2:.1f}, here for tau > "
                      f"~{lim:.4g} (t > ~{lim / eps:.4g}); the solution then occupies ~1e14 modes and no "
                      f"modal sum can represent it either; evaluate at smaller t")
            return mA, mB, mC, mD, grow

        def total(A, B, C, D, g, e):
            # Im g [S_0(Phi(e)) - S_0(Phi(conj e))] for |e| = 1, with the rotation folded into A and C
            ec = e.conj()
            return np.imag(g * (_s0((A * e + B) / (C * e + D)) - _s0((A * ec + B) / (C * ec + D))))

        step = 16384
        if tensor is not None:
            axis, _, angles = tensor
            e = np.exp(1j * angles)[None, :]
            table = np.empty((tu.size, angles.size))
            rows = max(1, step // max(angles.size, 1))
            mA, mB, mC, mD, g = flow(np.arange(tu.size))    # one time axis: O(times) memory
            for r in range(0, tu.size, rows):
                sl = slice(r, r + rows)
                table[sl] = total(mA[sl, None], mB[sl, None], mC[sl, None], mD[sl, None], g[sl, None], e)
            return _out(table if axis == 1 else table.T, shape)
        order, ids = pts
        out = np.empty(theta_flat.size)
        for r in range(0, out.size, step):
            sl = slice(r, r + step)
            where, uid = order[sl], ids[sl]
            first = int(uid[0])
            mA, mB, mC, mD, g = flow(np.arange(first, int(uid[-1]) + 1))
            j = uid - first
            out[where] = total(mA[j], mB[j], mC[j], mD[j], g[j], np.exp(1j * theta_flat[where]))
        return out.reshape(shape)


def check_order(fname: str, order, highest: int) -> int:
    """``order`` as an int in ``1 .. highest`` (the module's ORDER), else a ValueError naming both."""
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= order <= highest:
        _fail(fname, f"order must be an int from 1 to {highest} (the orders this module derives), got {order!r}")
    return int(order)


def _trig_table(w: float, kb: np.ndarray, xs: np.ndarray, b: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """``(sin(w k xi), cos(w k xi))`` on the grid of the modes ``kb`` (rows) and positions ``xs`` (columns).  For
    consecutive integer modes as ``e^{i w k xi} = e^{i w m b xi} e^{i w j xi}``, ``k = m b + j``, ``0 <= j < b``: both
    factors by ``cos`` and ``sin``, one complex product per entry (``sin`` and ``cos`` of a float cost some 20 ns
    each here, a complex product 2 ns; the same numbers whichever block of modes ``k`` is in; within a few ulp of
    the largest argument ``w k xi`` of the direct values, which its rounding already leaves undetermined); else
    by ``sin`` and ``cos``."""
    J = kb.size
    k0 = kb[0] if J else 0.0
    if J < 2 * b or k0 < 0 or k0 != np.round(k0) or not np.array_equal(kb, k0 + np.arange(J)):
        ang = np.multiply.outer(w * kb, xs)
        return np.sin(ang), np.cos(ang)
    k0 = int(k0)
    m0, m1 = k0 // b, (k0 + J - 1) // b
    coarse = _cis(np.multiply.outer((w * b) * np.arange(m0, m1 + 1), xs))
    fine = _cis(np.multiply.outer(w * np.arange(b), xs))
    E = np.multiply(coarse[:, None, :], fine[None, :, :]).reshape(-1, xs.size)[k0 - m0 * b:k0 - m0 * b + J]
    return np.ascontiguousarray(E.imag), np.ascontiguousarray(E.real)


def _cis(arg: np.ndarray) -> np.ndarray:
    """``e^{i arg}`` for real ``arg``: ``cos`` and ``sin`` written into the parts of one complex array (the complex
    ``exp`` and ``cos + 1j sin`` cost several times more)."""
    out = np.empty(np.shape(arg), dtype=complex)
    np.cos(arg, out=out.real)
    np.sin(arg, out=out.imag)
    return out


def _powers_shape(M: int) -> tuple[int, int]:
    """``(m, b)`` of :func:`_powers`: ``b = ceil(sqrt(M))`` powers ``z^1..z^b`` and ``m = ceil(M/b)`` powers of ``z^b``."""
    b = max(1, int(np.ceil(np.sqrt(M))))
    return -(-M // b), b


def _powers(z: np.ndarray, M: int, out: np.ndarray | None = None) -> np.ndarray:
    """``z^m``, ``m = 1..M``: ``(M, len(z))``, ``z^{m b + j} = (z^b)^m z^j`` (``j = 1..b``, ``b ~ sqrt(M)``) from
    two running products of ``b`` and ``M/b`` steps (relative error below ``2 sqrt(M)`` ulp; ``2 sqrt(M)`` row
    operations instead of ``M``).  ``out``: a complex buffer of ``m b`` rows (:func:`_powers_shape`), filled."""
    m, b = _powers_shape(M)
    low = np.empty((b, z.size), dtype=complex)          # z^1 .. z^b
    low[0] = z
    for j in range(1, b):
        np.multiply(low[j - 1], z, out=low[j])
    high = np.empty((m, z.size), dtype=complex)         # z^0, z^b, .., z^{(m-1) b}
    high[0] = 1.0
    for i in range(1, m):
        np.multiply(high[i - 1], low[b - 1], out=high[i])
    out = np.empty((m * b, z.size), dtype=complex) if out is None else out
    view = out.reshape(m, b, z.size)                     # a view for a buffer's leading columns (checked)
    np.multiply(high[:, None, :], low[None, :, :], out=view)
    if not np.may_share_memory(view, out):
        out[...] = view.reshape(out.shape)
    return out[:M]


class PhiTable:
    r"""``Phi(z) = sgn(z) g(|z|) + i(|z|)`` on ``[-1, 1)``, 2-periodic, by cubic Hermite interpolation on ``Q`` cells
    of width ``h = 2/Q`` (``Q`` a power of two: ``z = 0`` and ``z = +-1``, where ``Phi`` has kinks, are nodes, so
    that every cell lies on one entire piece ``+-g + i``).  ``gi(s)`` gives ``(g, g', i, i')`` at the points
    ``s`` in ``[0, 1]``; per cell the one-sided values and slopes of its piece, ``Phi' = g'(s) + sgn i'(s)``.  The
    error is at most ``h^4/384 max|Phi^(4)|`` (:attr:`bound`, from the caller's bound ``d4`` of ``Phi^(4)``).
    Lookup: the cell ``floor((z + 1)/h) mod Q``, one gather of its four cubic coefficients, Horner."""

    def __init__(self, gi: Callable, Q: int, d4: float = 0.0) -> None:
        if Q < 4 or Q & (Q - 1):
            raise ValueError(f"PhiTable: Q = {Q} must be a power of two >= 4")
        h = 2.0 / Q
        half = Q // 2
        s = np.arange(half + 1) * h                          # |z| at the nodes
        g, dg, i, di = (np.asarray(v, dtype=float) for v in gi(s))
        # cells m = 0..Q-1 on [z_m, z_m+1], z_m = -1 + m h: the cells m < half have sgn -1 (s from 1 to 0), the
        # others sgn +1 (s from 0 to 1)
        m = np.arange(Q)
        neg = m < half
        sa = np.where(neg, half - m, m - half)               # the node index of s at the cell's left end
        sb = np.where(neg, sa - 1, sa + 1)
        sgn = np.where(neg, -1.0, 1.0)
        y0, y1 = sgn * g[sa] + i[sa], sgn * g[sb] + i[sb]
        d0, d1 = (dg[sa] + sgn * di[sa]) * h, (dg[sb] + sgn * di[sb]) * h   # slopes per cell
        self.coef = np.stack([y0, d0, 3 * (y1 - y0) - 2 * d0 - d1, 2 * (y0 - y1) + d0 + d1], axis=1)
        self.Q, self.h = Q, h
        self.bound = h**4 / 384 * d4

    def __call__(self, z: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``Phi(z)`` (``z`` any real array; not modified)."""
        c = np.add(z, 1.0)
        c *= 1.0 / self.h
        return self.at_cells(c, out)

    def at_cells(self, c: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``Phi`` at the cell coordinates ``c = (z + 1)/h`` (overwritten)."""
        jf = np.floor(c)
        c -= jf
        j = jf.astype(np.intp)
        j &= self.Q - 1
        a = np.take(self.coef, j, axis=0, mode="clip")      # j in [0, Q): "clip" only skips the bounds check
        out = np.multiply(a[..., 3], c, out=out)
        out += a[..., 2]
        out *= c
        out += a[..., 1]
        out *= c
        out += a[..., 0]
        return out


class SecondOrderField:
    r"""The O(eps) field ``w_1`` of a string to O(eps^2), ``u_2 = u_leading(Ahat) + eps w_1`` with

    .. math:: w_1 = \sum_k 2\,\mathrm{Re}\big[\hat A_k e^{i\,\mathrm{phase}_k} P_1(\xi, \tau; k)\big]
              + \Phi(\theta + \xi) - \Phi(\theta - \xi),\qquad \xi = x/l(t),

    ``theta = phase_1(t)/pi + shift(tau)``, ``Phi(s) = sign(s) G(|s|)/2 + I(|s|)/2`` on ``[-1, 1]``,
    2-periodic, ``G, I = sum_k 2 Re[A_k(0) (displacement_k, antiderivative_k)]``, the sums over the
    data modes (``modes=K`` truncates them).  The callables are the printed expressions:
    ``length(t, eps, **p)``, ``phase(k, t, eps, **p)``, ``initial(k, a_k, b_k, eps, **p)``,
    ``exponent(k, tau, eps, **p)``, ``p1(k, xi, tau, eps, **p)``, ``free(k, xi, eps, **p)`` ->
    ``(displacement, antiderivative)``, ``shift(tau, eps, **p)``.  Points are taken in blocks of
    :data:`BLOCK_BYTES`; inputs are checked by the :class:`StringField` call that precedes this one.
    """

    def __init__(self, name: str, *, length: Callable, phase: Callable, initial: Callable, exponent: Callable,
                 p1: Callable, free: Callable, shift: Callable, parts: tuple | None = None) -> None:
        self.name, self.length, self.phase, self.initial = name, length, phase, initial
        self.exponent, self.p1, self.free, self.shift = exponent, p1, free, shift
        self.parts = parts
        self.free_bound = None          # after a call by parts: the free waves' table bound in w_1 (PhiTable)

    def __call__(self, x, t, eps, p: dict, a, b, modes, shape) -> np.ndarray:
        fname = self.name
        modes = check_modes(fname, modes)
        a, b = _data(fname, a, b)
        _finite(fname, "eps", eps)
        if modes is not None:
            a, b = a[:modes], b[:modes]
        data = [(j + 1.0, a[j], b[j]) for j in range(a.size) if a[j] != 0 or b[j] != 0]
        size = int(np.prod(shape, dtype=np.int64))
        out = np.zeros(size)
        if not data or size == 0:
            return out.reshape(shape)
        if self.parts is not None and all(np.ndim(v) == 0 for v in p.values()):
            out = self._by_parts(np.asarray(x, dtype=float), np.asarray(t, dtype=float), eps, p,
                                 a[: int(data[-1][0])], b[: int(data[-1][0])], shape)
            if not np.all(np.isfinite(out)):
                _fail(fname, "the O(eps) field is not finite here (parameters outside the derivation's domain?)")
            return out
        arrays = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float),
                                     *(np.asarray(v, dtype=float) for v in p.values()))
        arrays = [np.broadcast_to(arr, shape).ravel() for arr in arrays]
        step = max(1, BLOCK_BYTES // (16 * 8 * max(1, len(data))))
        for lo in range(0, size, step):
            sl = slice(lo, lo + step)
            xs, ts = arrays[0][sl], arrays[1][sl]
            ps = {n: (v[sl] if np.ndim(p[n]) else float(p[n])) for n, v in zip(p, arrays[2:])}
            with np.errstate(divide="ignore", invalid="ignore"):
                xi = xs / (self.length(ts, eps, **ps) + 0 * ts)
                tau = eps * ts
                theta = self.phase(1.0, ts, eps, **ps) / np.pi + self.shift(tau, eps, **ps)
                acc = np.zeros(xs.shape)
                for k, ak, bk in data:
                    a0 = self.initial(k, ak, bk, eps, **ps)
                    amp = a0 * np.exp(self.exponent(k, tau, eps, **ps) + 1j * self.phase(k, ts, eps, **ps))
                    acc += 2 * np.real(amp * self.p1(k, xi, tau, eps, **ps))
                    for sign, z in ((1.0, theta + xi), (-1.0, theta - xi)):
                        z = np.mod(z + 1.0, 2.0) - 1.0
                        disp, anti = self.free(k, np.abs(z), eps, **ps)
                        acc += sign * (np.where(z >= 0, 1.0, -1.0) * np.real(a0 * disp) + np.real(a0 * anti))
            out[sl] = acc
        if not np.all(np.isfinite(out)):
            _fail(fname, "the O(eps) field is not finite here (parameters outside the derivation's domain?)")
        return out.reshape(shape)

    def _by_parts(self, x, t, eps, p, a, b, shape) -> np.ndarray:
        r"""``w_1`` summed by parts (scalar parameters): with ``P_1 = sum c_{j,f}(k, tau) xi^j f(w k xi)``
        and the free-wave data split the same way (``parts = (p1_keys, p1_parts, disp_keys, anti_keys,
        free_parts, w)``, the printed coefficient functions of :func:`perturb.ir.field.trig_parts`),

        .. math:: \sum_k 2\mathrm{Re}[\hat A_k e^{i\,\mathrm{phase}_k} P_1]
                  = \sum_{j,f} \xi^j \sum_k C_{j,f,k}(t)\, f(w k \xi),\qquad
                  C_{j,f,k} = 2\mathrm{Re}[\hat A_k e^{i\,\mathrm{phase}_k} c_{j,f}(k, \tau)],

        each inner sum a sine or cosine series: a matrix product on a tensor grid of times and
        positions, else over a table of ``f(w k xi)`` built by the recurrence ``f_{k+1} = 2 cos f_k - f_{k-1}`` in blocks
        of points sorted by time.  The free waves ``Phi`` (a fixed 2-periodic function: constant coefficients) from a
        :class:`PhiTable` of the fewest cells whose bound ``h^4/384 max|Phi''''|`` is :data:`PHI_TABLE_TOL` of the
        coefficients' size (``Phi''''`` bounded term by term, ``sum_k |c_k| (|w| k + j)^4``; ``free_bound`` records
        twice the table's bound, the error in ``w_1``), else (more than :data:`PHI_CELLS_MAX` cells) the same series
        point by point.  No trigonometric function is evaluated per mode and point."""
        p1_keys, p1_parts, disp_keys, anti_keys, free_parts, w = self.parts
        K = a.size
        ks = np.arange(1.0, K + 1)
        with np.errstate(divide="ignore", invalid="ignore"):
            a0 = self.initial(ks, a, b, eps, **p) + 0j * ks
            disp, anti = free_parts(ks, eps, **p)
        live = ((a != 0) | (b != 0)).astype(float)
        a0 = a0 * live                                     # modes without data carry nothing
        kt = ks[:, None]

        def coefficients(tt):  # (parts, K, times): C_{j,f,k}(t)
            tb = tt[None, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                amp = a0[:, None] * np.exp(self.exponent(kt, eps * tb, eps, **p) + 0 * tb
                                           + 1j * (self.phase(kt, tb, eps, **p) + 0 * tb))
                cs = p1_parts(kt, eps * tb, eps, **p)
            return np.stack([2 * np.real(amp * (np.asarray(c) + 0 * tb)) for c in cs])

        def free_coef(parts_):  # (parts, K): Re[A_k(0) c_{j,f}(k)]
            return np.stack([np.real(a0 * (np.asarray(c) + 0 * ks)) for c in parts_])

        # the free waves: Phi = sign G/2 + I/2 = sum_f sum_k f(w k s) [sign sum_j cG_{j,f,k} s^j + ...];
        # per kind f one matrix of coefficients (K, columns) so that a single matrix product reads the
        # table f(w k s) once for all powers of G and I
        cd, ca = free_coef(disp), free_coef(anti)
        free_cols: dict[str, list] = {"1": [], "sin": [], "cos": []}
        for keys, coef, odd in ((disp_keys, cd, True), (anti_keys, ca, False)):
            for (j, f), c in zip(keys, coef):
                free_cols[f].append((j, odd, c))
        free_mats = {f: np.stack([c for _, _, c in cols], axis=1) for f, cols in free_cols.items() if cols}

        def series(keys, coef, s, tables):  # sum_{j,f} s^j sum_k coef[part, k, pts] f(w k s)
            out = np.zeros(s.shape)
            for (j, f), c in zip(keys, coef):
                val = c.sum(axis=0) if f == "1" else np.einsum("kp,kp->p", c, tables[f])
                out += val * s ** j if j else val
            return out

        def trig_tables(angle):  # sin/cos(k angle), k = 1..K: f_{k+1} = 2 cos(angle) f_k - f_{k-1}
            s1, c1 = np.sin(angle), np.cos(angle)
            two = 2 * c1
            sn, cn = np.empty((K,) + angle.shape), np.empty((K,) + angle.shape)
            sn[0], cn[0] = s1, c1
            if K > 1:
                np.multiply(two, s1, out=sn[1])
                np.multiply(two, c1, out=cn[1])
                cn[1] -= 1.0
            for i in range(2, K):
                np.multiply(two, sn[i - 1], out=sn[i])
                sn[i] -= sn[i - 2]
                np.multiply(two, cn[i - 1], out=cn[i])
                cn[i] -= cn[i - 2]
            return {"sin": sn, "cos": cn}

        def phi(z):  # Phi(z) = sign(z) G(|z|)/2 + I(|z|)/2 on [-1, 1], 2-periodic
            z = np.mod(np.ravel(z) + 1.0, 2.0) - 1.0
            sz = np.abs(z)
            sign = np.where(z >= 0, 1.0, -1.0)
            tables = trig_tables(w * sz)
            powers = [np.ones(sz.shape), sz]
            parts_ = {True: np.zeros(sz.shape), False: np.zeros(sz.shape)}   # G (odd) and I (even)
            for f, mat in free_mats.items():
                vals = mat.sum(axis=0)[:, None] if f == "1" else mat.T @ tables[f]   # (columns, points)
                for col, (j, odd, _) in enumerate(free_cols[f]):
                    while len(powers) <= j:
                        powers.append(powers[-1] * sz)
                    parts_[odd] += vals[col] * powers[j] if j else vals[col]
            return sign * parts_[True] + parts_[False]

        # Phi = sign G/2 + I/2 with G = sum_j s^j (sign S^G_j + C^G_j), I = sum_j s^j (sign S^I_j + C^I_j)
        # (S: the sine series, sin(k pi s) = sign sin(k pi z); C: the cosine series, cos(k pi s) =
        # cos(k pi z)), so Phi = sum_j s^j (E_j + sign O_j), E_j = S^G_j + C^I_j, O_j = C^G_j + S^I_j:
        # per power j two coefficient vectors per kind, summed in one matrix product each
        degree = max([j for j, _, _ in (c for cols in free_cols.values() for c in cols)] + [0])
        zero = np.zeros(K)
        even = {f: [zero.copy() for _ in range(degree + 1)] for f in ("1", "sin", "cos")}
        odd_ = {f: [zero.copy() for _ in range(degree + 1)] for f in ("1", "sin", "cos")}
        for f, cols in free_cols.items():
            for j, odd, c in cols:         # G (odd) pairs its sines with E, I pairs its cosines with E
                into = (even if (f == "sin") == odd or f == "1" and not odd else odd_)
                into[f][j] = into[f][j] + c

        def phi_tensor(theta, xs, tables):  # Phi(theta_t + xi_j) - Phi(theta_t - xi_j), shape (xi, t)
            # sum_k cs sin(k pi z) + cc cos(k pi z) at z = theta +- xi is
            #   cos(k pi xi) @ (cs sin(k pi theta) + cc cos(k pi theta))
            #   +- sin(k pi xi) @ (cs cos(k pi theta) - cc sin(k pi theta)),
            # so the two signs share two products per coefficient vector (half the products of one per
            # sign), and each sign's Horner sum in s = |wrap(z)| is updated in place
            if theta.size > PHI_TIMES:        # in blocks of times whose dozen arrays stay in the cache
                return np.concatenate([phi_tensor(theta[r:r + PHI_TIMES], xs, tables)
                                       for r in range(0, theta.size, PHI_TIMES)], axis=1)
            kt_ = np.pi * ks[:, None] * theta[None, :]
            st, ct = np.sin(kt_), np.cos(kt_)
            lc, ls = tables["cos"].T, tables["sin"].T                        # (xi, K) each
            shape_ = (xs.size, theta.size)
            sz, sign = [], []
            for pm in (1.0, -1.0):
                z = np.add.outer(pm * xs, theta)
                z += 1.0
                np.mod(z, 2.0, out=z)
                z -= 1.0
                sign.append(np.copysign(1.0, z))     # z >= 0 -> 1 (z is never -0.0 here)
                np.abs(z, out=z)
                sz.append(z)
            out = [None, None]
            o = [np.empty(shape_), np.empty(shape_)]
            for j in range(degree, -1, -1):          # Horner in s = |z|
                pe, qe = halves(even, j, st, ct, lc, ls)
                po, qo = halves(odd_, j, st, ct, lc, ls)
                for i, combine in enumerate((np.add, np.subtract)):     # z = theta + xi, theta - xi
                    e = combine(pe, qe)
                    combine(po, qo, out=o[i])
                    if ones[j][1]:
                        o[i] += ones[j][1]
                    o[i] *= sign[i]
                    e += o[i]
                    if ones[j][0]:
                        e += ones[j][0]
                    if out[i] is None:
                        out[i] = e
                    else:
                        out[i] *= sz[i]
                        out[i] += e
            out[0] -= out[1]
            return out[0]

        ones = [(float(even["1"][j].sum()), float(odd_["1"][j].sum())) for j in range(degree + 1)]

        def halves(part, j, st, ct, lc, ls):
            # (cos(k pi xi) @ (cs st + cc ct), sin(k pi xi) @ (cs ct - cc st)): the two halves of the
            # series of power j at z = theta + xi (their sum) and z = theta - xi (their difference)
            cs, cc = part["sin"][j][:, None], part["cos"][j][:, None]
            return lc @ (cs * st + cc * ct), ls @ (cs * ct - cc * st)

        # g and i (Phi = sign g + i; free_cols: odd -> g, even -> i) and their slopes as polynomials in s whose
        # coefficients are sine and cosine series: per kind f one product of the stacked coefficient vectors with the
        # table f(w k s) (values) and one with f' (slopes), then Horner in s
        degree_gi = max([j for cols in free_cols.values() for j, _, _ in cols] + [0])
        gi_cols = {f: (np.stack([c for _, _, c in cols]), [(j, odd) for j, odd, _ in cols])
                   for f, cols in free_cols.items() if cols}

        def gi(s):  # (g, g', i, i') at the points s, in blocks
            out = np.empty((4, s.size))
            step_ = max(64, (1 << 15) // max(K, 1))     # cache-sized blocks (fresh pages cost ~5 us each here)
            for r0 in range(0, s.size, step_):
                sb = s[r0:r0 + step_]
                # V[j, part]: the series of power j; part 0, 1: g, g' (from the values and slopes), 2, 3: i, i'
                V = np.zeros((degree_gi + 1, 4, sb.size))
                if any(f != "1" for f in gi_cols):
                    E = _powers(_cis(w * sb), K)             # e^{i w k s}, k = 1..K
                    tab = {"sin": np.ascontiguousarray(E.imag), "cos": np.ascontiguousarray(E.real)}
                    del E
                for f, (mat, keys) in gi_cols.items():
                    if f == "1":
                        vals, dvals = mat.sum(axis=1)[:, None] + 0 * sb, None
                    else:
                        vals = mat @ tab[f]
                        dvals = (mat * (w * ks)) @ tab["cos"] if f == "sin" else -((mat * (w * ks)) @ tab["sin"])
                    for n_, (j, odd) in enumerate(keys):
                        row = 0 if odd else 2
                        V[j, row] += vals[n_]
                        if dvals is not None:
                            V[j, row + 1] += dvals[n_]
                        if j:                              # d/ds s^j = j s^(j-1): into the slope of power j - 1
                            V[j - 1, row + 1] += j * vals[n_]
                acc_ = V[degree_gi].copy()
                for j in range(degree_gi - 1, -1, -1):     # Horner in s
                    acc_ *= sb
                    acc_ += V[j]
                out[:, r0:r0 + sb.size] = acc_
            return out

        # Phi'''' <= sum over the terms of sum_k |c_k| (|w| k + j)^4 (s <= 1), the coefficients' size S = sum |c_k|:
        # the table of the fewest cells (a power of two) whose bound h^4/384 Phi'''' is PHI_TABLE_TOL S at most
        d4 = sum(float(np.sum(np.abs(c) * (abs(float(w)) * ks * (f != "1") + j) ** 4))
                 for f, cols in free_cols.items() for j, _, c in cols)
        size_c = sum(float(np.sum(np.abs(c))) for cols in free_cols.values() for _, _, c in cols)
        cells = 1024
        while cells <= PHI_CELLS_MAX and (2.0 / cells) ** 4 / 384 * d4 > PHI_TABLE_TOL * size_c:
            cells *= 2
        table = PhiTable(gi, cells, d4) if cells <= PHI_CELLS_MAX and size_c > 0 else None
        self.free_bound = 2 * table.bound if table is not None else 0.0

        def phi_table_tensor(theta, xs, acc):  # acc += Phi(theta_t + xi_j) - Phi(theta_t - xi_j), (xi, t)
            # in table cells: (theta -+ xi + 1)/h = (theta + 1)/h -+ xi/h, one sum per point
            xh, th_all = xs * (1.0 / table.h), (theta + 1.0) * (1.0 / table.h)
            for r0 in range(0, theta.size, PHI_TIMES):
                th = th_all[r0:r0 + PHI_TIMES]
                blk = acc[:, r0:r0 + th.size]
                blk += table.at_cells(np.add.outer(xh, th))
                blk -= table.at_cells(np.add.outer(-xh, th))
            return acc

        xb, tb_ = np.broadcast_arrays(x, t)
        with np.errstate(divide="ignore", invalid="ignore"):
            # l(t) on the distinct layout of t only (a broadcast t repeats its values along stride-0 axes)
            tc = tb_[tuple(slice(None) if st or n == 1 else slice(0, 1) for st, n in zip(tb_.strides, tb_.shape))]
            xi_all = xb / (self.length(tc, eps, **p) + 0 * tc)
        tensor = _tensor_axis(tb_, xi_all)
        nparts = len(p1_keys) + 2
        if tensor is not None:
            axis, tu, xs = tensor
            out = np.empty((xs.size, tu.size))
            # w = pi: f(k pi |wrap(z)|) for z = theta +- xi separates into f(k pi theta) and f(k pi xi), so
            # the free waves on the grid are matrix products too (sin(k pi s) = sign(z) sin(k pi z),
            # cos(k pi s) = cos(k pi z), both 2-periodic in z for integer k)
            periodic = abs(float(w) - np.pi) <= 1e-15 * np.pi
            tables = {"sin": np.sin(w * ks[:, None] * xs[None, :]), "cos": np.cos(w * ks[:, None] * xs[None, :])}
            p1_degree = max([j for j, _ in p1_keys] + [0])
            p1_by_power = [[i for i, (jj, f) in enumerate(p1_keys) if jj == j and f != "1"]
                           for j in range(p1_degree + 1)]
            p1_ones = [[i for i, (jj, f) in enumerate(p1_keys) if jj == j and f == "1"]
                       for j in range(p1_degree + 1)]
            left_p1 = [np.concatenate([tables[p1_keys[i][1]] for i in idx]).T if idx else None
                       for idx in p1_by_power]
            step = max(1, BLOCK_BYTES // (8 * (K * nparts + xs.size * (2 * K + 8))))
            for r in range(0, tu.size, step):
                tt = tu[r:r + step]
                C = coefficients(tt)
                acc = None
                for j in range(p1_degree, -1, -1):   # Horner in xi: sum_f (f(k pi xi) table) @ C_{j,f}
                    rows_ = [C[i] for i in p1_by_power[j]]
                    val = (left_p1[j] @ np.concatenate(rows_)) if rows_ else np.zeros((xs.size, tt.size))
                    if p1_ones[j]:
                        val += sum(C[i].sum(axis=0) for i in p1_ones[j])[None, :]
                    acc = val if acc is None else acc * xs[:, None] + val
                theta = self.phase(1.0, tt, eps, **p) / np.pi + self.shift(eps * tt, eps, **p) + 0 * tt
                if table is not None:
                    phi_table_tensor(theta, xs, acc)
                elif periodic:
                    acc += phi_tensor(theta, xs, tables)
                else:
                    acc += (phi(theta[None, :] + xs[:, None]) - phi(theta[None, :] - xs[:, None])).reshape(acc.shape)
                out[:, r:r + step] = acc
            return _out(out if axis == 0 else out.T, shape)
        tflat, xflat = tb_.ravel(), xi_all.ravel()
        order = np.argsort(tflat, kind="stable")
        out = np.empty(tflat.size)
        step = max(256, BLOCK_BYTES // (8 * K * (nparts + 2)))
        for r in range(0, out.size, step):
            where = order[r:r + step]
            tt, xs = tflat[where], xflat[where]
            tu, uid = np.unique(tt, return_inverse=True)
            C = coefficients(tu)[:, :, uid]
            tables = trig_tables(w * xs)
            val = series(p1_keys, C, xs, tables)
            theta = self.phase(1.0, tt, eps, **p) / np.pi + self.shift(eps * tt, eps, **p) + 0 * tt
            if table is not None:
                out[where] = val + table(theta + xs) - table(theta - xs)
            else:
                out[where] = val + phi(theta + xs) - phi(theta - xs)
        return out.reshape(shape)


def refuse_where(fname: str, conditions) -> None:
    """``ValueError`` with the message of the first ``(condition, message)`` that holds anywhere."""
    for cond, msg in conditions:
        if np.any(cond):
            _fail(fname, msg)


def real_arrays(fname: str, names, values) -> tuple:
    """Float arrays of the arguments ``values``; non-numeric or non-finite ones refused by name."""
    out = []
    for name, value in zip(names, values):
        arr = np.asarray(value)
        if arr.dtype.kind not in "biuf":
            raise TypeError(f"{fname}(): {name} must be real (got {type(value).__name__})")
        arr = arr.astype(float)
        _finite(fname, name, arr)
        out.append(arr)
    return tuple(out)


def _out(value, shape):
    value = np.asarray(value, dtype=float)
    return value if value.shape == shape else np.broadcast_to(value, shape).copy()


def _tensor_axis(t, theta):
    """``(axis, times, angles)`` when ``t`` varies along one axis only and ``theta`` along the other
    (a tensor grid of times and angles, e.g. ``x = xi l(t)`` from ``xi[:, None], t[None, :]``)."""
    if t.ndim != 2 or t.size < 4096:
        return None
    for axis in sorted((0, 1), key=lambda ax: t.strides[ax] != 0):   # a broadcast (stride-0) axis first
        if ((t.strides[axis] == 0 or np.all(np.ptp(t, axis=axis) == 0))
                and np.all(np.ptp(theta, axis=1 - axis) <= 1e-14)):
            tu = t[0] if axis == 0 else t[:, 0]
            angles = theta[:, 0] if axis == 0 else theta[0]
            return axis, np.ascontiguousarray(tu), np.ascontiguousarray(angles)
    return None


def _tensor_sum(field, rows, tu, eps, p, angles, axis, shape):
    """``u[angle, time] = sum_k sin(k theta) c_k(t)``: a matrix product per block of times."""
    K = max(rows.K, 1)
    out = np.empty((angles.size, tu.size))
    step = max(1, BLOCK_BYTES // (32 * K))
    sines, width = None, -1
    for r in range(0, tu.size, step):
        sl = np.arange(r, min(r + step, tu.size))
        coef = field.coefficients(rows, sl, tu, eps, p)
        if coef.shape[0] != width:
            width = coef.shape[0]
            sines = np.sin(angles[:, None] * np.arange(1.0, width + 1)[None, :])
        out[:, sl] = sines @ coef
    return _out(out if axis == 0 else out.T, shape)


def _clenshaw(field, rows, tu, eps, p, theta_flat, pts, shape):
    """``sum_k c_k sin(k theta)`` by Clenshaw's recurrence, over blocks of points sorted by time."""
    order, ids = pts
    K = max(rows.K, 1)
    out = np.empty(theta_flat.size)
    step = max(256, BLOCK_BYTES // (32 * K))
    for r in range(0, out.size, step):
        where, uid = order[r:r + step], ids[r:r + step]
        first = int(uid[0])
        coef = field.coefficients(rows, np.arange(first, int(uid[-1]) + 1), tu, eps, p)
        j = uid - first
        theta = theta_flat[where]
        two_cos = 2 * np.cos(theta)
        b1 = np.zeros(theta.size)
        b2 = np.zeros(theta.size)
        for row in coef[::-1]:
            b1, b2 = row[j] + two_cos * b1 - b2, b1
        out[where] = b1 * np.sin(theta)
    return out.reshape(shape)
