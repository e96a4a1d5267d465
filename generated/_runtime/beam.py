r"""Numeric modes of a beam whose frequency condition is transcendental (clamped ends), numpy only.

The engine (:func:`perturb.bases.beam.numeric_modes`) prints, for the leading operator
``c_4 phi'''' + c_2 phi'' = omega^2 phi`` and the spec's boundary rows:

* ``beta(alpha)`` and ``omega(alpha)`` (the characteristic roots ``+-i alpha``, ``+-beta``);
* ``condition(alpha, beta)`` = ``det M'``, the boundary rows on the stable functions
  ``cos alpha xi, sin alpha xi, e^{-beta(1 - xi)}, e^{-beta xi}`` (no exponential grows on [0, 1]);
* ``matrix(alpha, beta)`` = ``M'`` and ``functions(xi, alpha, beta)``: the xi-derivatives ``d = 0..4`` of
  the four functions;
* the integrands of the secular projections (in ``xi`` and ``phi^(d)``, ``d = 0..4``), the growth rate
  ``g_k`` in those integrals ``I_j`` and ``omega_k``, and ``A_k(0)`` in ``a_k, b_k, omega_k``.

:class:`NumericModes` computes, for the first ``K`` modes:

* **roots**: ``condition(alpha, beta(alpha))/alpha`` (the factor ``alpha`` of the trivial root removed) is
  sampled on ``alpha = alpha_0 + j h``, ``h = pi/16``, from ``alpha_0 = h/64`` until ``K`` sign changes
  are found; each bracket is bisected to round-off (the final bracket width <= 4 ulp is checked).  The
  scan is repeated at ``h/2``: the same ``K`` roots (to 1e-12, relative) or the evaluator refuses (two roots
  closer than the grid, which a sign-change scan could miss).  A pair of roots inside one cell gives no
  sign change at either step; it is caught by the **oscillation check**: the n-th mode of
  ``c_4 phi'''' + c_2 phi'' = omega^2 phi`` (``c_4 > 0 >= c_2``) with ends that fix ``phi`` has exactly
  ``n - 1`` simple zeros in (0, 1) (the oscillation theorem of Leighton and Nehari for fourth-order
  self-adjoint problems), so each shape's sign changes on a grid of 48 points per mode are counted and a
  count other than ``n - 1`` (a missed or spurious root shifts the numbering) is refused;
* **shapes**: the null vector of ``M'(alpha_n)`` by SVD; the smallest singular value must be below 1e-9 of
  the largest (a true root) and the second above 1e-8 (a simple mode); ``phi_n = sum_j c_j f_j``,
  normalised to ``int_0^1 phi_n^2 = 1`` and signed so that its first non-vanishing derivative at
  ``xi = 0`` is positive;
* **simple spectrum**: ``omega_n`` strictly increasing (relative gaps > 1e-8), else refused: two modes at
  one frequency force each other, which the diagonal amplitude equations leave out;
* **projections**: Gauss-Legendre on ``n_q = 2(alpha_K + beta_K) + 48`` nodes and again on ``n_q + 32``;
  the integrals must agree to 1e-11 (relative, at least absolute 1e-11), else refused.

The modes are orthonormal in ``L^2(0, 1)`` (a self-adjoint problem with a simple spectrum); the data ``a``,
``b`` of the evaluators are the coefficients of ``u(x, 0)`` and ``u_t(x, 0)`` on these ``phi_n``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["NumericModes", "check_conditions"]

_H = math.pi / 16
_MAX_MODES = 256
_MAX_NODES = 3072   # Gauss-Legendre nodes of the projections (leggauss is O(n^3): ~5 s at 3072 under load 7)


def _fail(fname: str, msg: str) -> None:
    raise ValueError(f"{fname}(): {msg}")


class NumericModes:
    """The numeric modes, projections and amplitudes of one generated module (module docstring).

    Every callable takes its own arguments, then ``eps`` and the parameters as keywords."""

    def __init__(self, name: str, params: tuple[str, ...], *, beta: Callable, omega: Callable,
                 condition: Callable, matrix: Callable, functions: Callable, integrands: Callable,
                 growth: Callable, initial: Callable, refuse: Callable) -> None:
        self.name, self.params = name, params
        self.beta, self.omega, self.condition, self.matrix = beta, omega, condition, matrix
        self.functions, self.integrands, self.growth, self.initial = functions, integrands, growth, initial
        self.refuse = refuse
        self._cache: dict = {}

    # ------------------------------------------------------------------------------------------ roots
    def _f(self, al: np.ndarray, eps: float, p: dict) -> np.ndarray:
        with np.errstate(over="ignore", under="ignore"):
            return np.asarray(self.condition(al, self.beta(al, eps, **p), eps, **p) + 0 * al, dtype=float) / al

    def _scan(self, K: int, h: float, eps: float, p: dict, fname: str) -> np.ndarray:
        a0 = _H / 64
        s0, s1 = np.sign(self._f(np.array([a0, a0 / 2]), eps, p))
        if s0 == 0 or s0 != s1:
            _fail(fname, f"the frequency condition changes sign near alpha = 0 ({a0:g}); its lowest root is "
                         "not resolved by the scan")
        found: list[float] = []
        lo, chunk = a0, 512
        while len(found) < K:
            if lo > 8 * math.pi * (K + 8):
                _fail(fname, f"found only {len(found)} roots of the frequency condition below alpha = {lo:.4g} "
                             f"({K} asked)")
            grid = lo + h * np.arange(chunk + 1)
            F = self._f(grid, eps, p)
            if not np.all(np.isfinite(F)):
                _fail(fname, "the frequency condition is not finite on the scan (parameters out of range?)")
            sgn = np.sign(F)
            for j in np.nonzero(sgn[:-1] * sgn[1:] <= 0)[0]:
                if sgn[j] == 0 and j > 0:
                    continue                                  # counted as the right end of the previous cell
                found.append(self._bisect(grid[j], grid[j + 1], eps, p, fname))
            lo = grid[-1]
        return np.array(found[:K])

    def _bisect(self, lo: float, hi: float, eps: float, p: dict, fname: str) -> float:
        flo = self._f(np.array([lo]), eps, p)[0]
        if flo == 0:
            return lo
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            fm = self._f(np.array([mid]), eps, p)[0]
            if fm == 0:
                return mid
            if np.sign(fm) == np.sign(flo):
                lo, flo = mid, fm
            else:
                hi = mid
        if hi - lo > 4 * np.spacing(hi):
            _fail(fname, f"bisection of the frequency condition did not converge on [{lo!r}, {hi!r}]")
        return 0.5 * (lo + hi)

    # ------------------------------------------------------------------------------------------ table
    def table(self, K: int, eps: float, p: dict, fname: str = "") -> dict:
        """``alpha, beta, omega`` (K,), ``coef`` (K, 4), ``growth`` (K,) complex, the quadrature check."""
        fname = fname or self.name
        if K > _MAX_MODES:
            _fail(fname, f"at most {_MAX_MODES} numeric modes (asked {K})")
        key = (K, float(eps), tuple(sorted((n, float(v)) for n, v in p.items())))
        if key not in self._cache:
            self._cache.clear() if len(self._cache) > 32 else None
            self._cache[key] = self._table(K, eps, p, fname)
        return self._cache[key]

    def _table(self, K: int, eps: float, p: dict, fname: str) -> dict:
        for cond, msg in self.refuse(eps, **p):
            if np.any(cond):
                _fail(fname, msg)
        with np.errstate(over="ignore", under="ignore"):
            be0 = float(np.asarray(self.beta(np.array([_H / 64]), eps, **p), dtype=float).ravel()[0])
        self._node_budget(int(2 * be0) + 48, be0, p, fname)     # before the scan: the boundary layers alone
        al = self._scan(K, _H, eps, p, fname)
        al2 = self._scan(K, _H / 2, eps, p, fname)
        if np.max(np.abs(al2 - al) / al) > 1e-12:
            _fail(fname, "the roots of the frequency condition differ between the scan steps pi/16 and pi/32 "
                         f"(by {np.max(np.abs(al2 - al) / al):.3g}): two roots are closer than the scan resolves")
        be = np.asarray(self.beta(al, eps, **p) + 0 * al, dtype=float)
        om = np.asarray(self.omega(al, eps, **p) + 0 * al, dtype=float)
        if K > 1 and not np.all(np.diff(om) > 1e-8 * om[1:]):
            j = int(np.argmin(np.diff(om)))
            _fail(fname, f"the spectrum is not simple: omega_{j + 1} = {om[j]!r} and omega_{j + 2} = {om[j + 1]!r} "
                         "coincide, so these modes force each other (not derived)")
        coef = np.empty((K, 4))
        for i in range(K):
            with np.errstate(over="ignore", under="ignore"):
                M = np.array([[float(np.asarray(e)) for e in row] for row in self.matrix(al[i], be[i], eps, **p)])
            _, sv, vt = np.linalg.svd(M)
            if sv[-1] > 1e-9 * sv[0] or sv[-2] < 1e-8 * sv[0]:
                _fail(fname, f"mode {i + 1}: the boundary matrix at alpha = {al[i]!r} has singular values {sv}: "
                             "not a simple root")
            coef[i] = vt[-1]
        nq = int(2 * (al[-1] + be[-1])) + 48
        self._node_budget(nq, float(be[-1]), p, fname)
        rules: dict = {}                                          # each Gauss-Legendre rule built once
        ints = [self._integrals(nq + extra, al, be, coef, eps, p, rules) for extra in (0, 32)]
        (norm, I), (norm2, I2) = ints
        if np.any(np.abs(I2 - I) > 1e-11 * np.maximum(1.0, np.abs(I2))) or \
                np.any(np.abs(norm2 - norm) > 1e-11 * norm2):
            _fail(fname, f"the Gauss-Legendre projections on {nq} and {nq + 32} nodes differ by more than 1e-11")
        coef = coef / np.sqrt(norm2)[:, None]
        coef *= self._signs(al, be, coef, eps, p)[:, None]
        grid = np.linspace(0.0, 1.0, 48 * K + 2)[1:-1]
        ph = self._derivatives(grid, al, be, coef, eps, p)[0]
        zeros = np.sum(np.signbit(ph[:, 1:]) != np.signbit(ph[:, :-1]), axis=1)
        bad = np.nonzero(zeros != np.arange(K))[0]
        if bad.size:
            i = int(bad[0])
            _fail(fname, f"mode {i + 1} (alpha = {al[i]!r}) has {zeros[i]} zeros in (0, 1), not {i}: a root of the "
                         "frequency condition was missed (two roots closer than the scan) or is spurious")
        _, I = self._integrals(nq + 32, al, be, coef, eps, p, rules)
        g = np.array([complex(self.growth(*I[:, i], om[i], eps, **p)) for i in range(K)])
        return {"alpha": al, "beta": be, "omega": om, "coef": coef, "growth": g, "nodes": nq + 32,
                "quadrature_change": float(np.max(np.abs(ints[1][1] - ints[0][1]), initial=0.0))}

    def _derivatives(self, xi: np.ndarray, al, be, coef, eps, p) -> list[np.ndarray]:
        """``[phi^(d)]`` for d = 0..4, each (K, len(xi))."""
        with np.errstate(over="ignore", under="ignore"):
            F = self.functions(xi[None, :], al[:, None], be[:, None], eps, **p)
        return [sum(coef[:, j][:, None] * (np.asarray(F[d][j]) + 0 * xi[None, :] + 0 * al[:, None])
                    for j in range(4)) for d in range(5)]

    @staticmethod
    def _node_budget(nq: int, be: float, p: dict, fname: str) -> None:
        """Refuse projections that need more than :data:`_MAX_NODES` Gauss-Legendre nodes (``nq`` and
        ``nq + 32`` are compared; ``nq = 2 (alpha_K + beta_K) + 48``): the boundary layers
        ``exp(-beta xi)``, ``exp(-beta (1 - xi))`` have width ``1/beta`` (``beta ~ 1/sqrt(stiffness)``)."""
        if nq + 32 > _MAX_NODES:
            at = ", ".join(f"{n} = {v:.6g}" for n, v in sorted(p.items()))
            _fail(fname, f"the mode projections need {nq + 32} Gauss-Legendre nodes, more than the budget "
                         f"{_MAX_NODES} (O(n^3) to build): at {at} the boundary layers at the ends have width "
                         f"1/beta = {1 / be:.3g} (beta = {be:.4g}); take a larger stiffness eta (wider boundary "
                         "layers) or fewer modes; a small stiffness is the small-stiffness ordering (the string's "
                         "modes with boundary layers of width sqrt(eps*eta)), which these numeric modes do not "
                         "resolve")

    def _integrals(self, nq: int, al, be, coef, eps, p, rules: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        rules = {} if rules is None else rules
        if nq not in rules:
            rules[nq] = np.polynomial.legendre.leggauss(nq)
        z, w = rules[nq]
        x, w = 0.5 * (z + 1), 0.5 * w
        ph = self._derivatives(x, al, be, coef, eps, p)
        parts = self.integrands(x[None, :], *ph, eps, **p)
        I = np.array([np.asarray(e + 0 * ph[0]) @ w for e in parts])
        return (ph[0] ** 2) @ w, I

    def _signs(self, al, be, coef, eps, p) -> np.ndarray:
        d0 = self._derivatives(np.zeros(1), al, be, coef, eps, p)
        out = np.ones(al.size)
        for i in range(al.size):
            for d in range(4):
                v = d0[d][i, 0]
                if abs(v) > 1e-6 * (al[i] + be[i]) ** d:
                    out[i] = np.sign(v)
                    break
        return out

    # ------------------------------------------------------------------------------------- evaluation
    def shapes(self, xi, K: int, eps: float, p: dict, derivative: int = 0, fname: str = "") -> np.ndarray:
        """``phi_k^(derivative)(xi)`` for k = 1..K: shape (K,) + shape(xi)."""
        tb = self.table(K, eps, p, fname)
        xi = np.asarray(xi, dtype=float)
        ph = self._derivatives(xi.ravel(), tb["alpha"], tb["beta"], tb["coef"], eps, p)[derivative]
        return ph.reshape((K,) + xi.shape)

    def modes(self, xi, count, derivative, eps: float, p: dict, fname: str = "") -> tuple:
        """``(omega, g, shapes)`` of the first ``count`` modes (the public ``modes()`` of a module)."""
        fname = fname or self.name
        for name, v in (("count", count), ("derivative", derivative)):
            if isinstance(v, bool) or not np.isscalar(v) or int(v) != v:
                _fail(fname, f"{name} must be an int (got {v!r})")
        if not 1 <= int(count) <= _MAX_MODES or not 0 <= int(derivative) <= 4:
            _fail(fname, f"need 1 <= count <= {_MAX_MODES} and 0 <= derivative <= 4 (got {count}, {derivative})")
        xi = np.asarray(xi, dtype=float)
        if not np.all(np.isfinite(xi)) or (xi.size and (np.min(xi) < 0 or np.max(xi) > 1)):
            _fail(fname, "xi must be finite and lie in [0, 1]")
        tb = self.table(int(count), eps, p, fname)
        return tb["omega"].copy(), tb["growth"].copy(), self.shapes(xi, int(count), eps, p, int(derivative), fname)

    def count(self, a, b, modes, fname: str) -> tuple[int, np.ndarray, np.ndarray]:
        a, b = _data(fname, a), _data(fname, b)
        J = max(a.size, b.size)
        a, b = np.concatenate([a, np.zeros(J - a.size)]), np.concatenate([b, np.zeros(J - b.size)])
        if modes is not None:
            if isinstance(modes, bool) or int(modes) != modes or modes < 1:
                _fail(fname, f"modes must be None or a positive int (got {modes!r})")
            J = int(modes)
            a, b = np.concatenate([a, np.zeros(max(0, J - a.size))])[:J], \
                np.concatenate([b, np.zeros(max(0, J - b.size))])[:J]
        return J, a, b

    def amplitudes(self, tau, eps: float, p: dict, a, b, modes, fname: str = "") -> np.ndarray:
        """``A_k(tau)``, shape (K,) + shape(tau) (the modes do not couple)."""
        fname = fname or self.name
        K, a, b = self.count(a, b, modes, fname)
        tb = self.table(K, eps, p, fname)
        A0 = np.asarray(self.initial(a, b, tb["omega"], eps, **p), dtype=complex)
        tau = np.asarray(tau, dtype=float)
        return A0.reshape((K,) + (1,) * tau.ndim) * np.exp(np.multiply.outer(tb["growth"], tau))

    def field(self, x, t, eps: float, p: dict, a, b, modes, fname: str = "") -> np.ndarray:
        """``u(x, t) = sum_k 2 Re(A_k(eps t) e^{i omega_k t}) phi_k(x)`` on the unit length."""
        fname = fname or self.name
        x, t = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
        if x.size and (np.min(x) < -1e-12 or np.max(x) > 1 + 1e-12):
            _fail(fname, "x must lie in [0, l] = [0, 1]")
        K, a, b = self.count(a, b, modes, fname)
        tb = self.table(K, eps, p, fname)
        A = self.amplitudes(eps * t.ravel(), eps, p, a, b, K, fname)
        c = 2 * np.real(A * np.exp(1j * np.multiply.outer(tb["omega"], t.ravel())))
        ph = self._derivatives(np.clip(x.ravel(), 0.0, 1.0), tb["alpha"], tb["beta"], tb["coef"], eps, p)[0]
        return np.sum(c * ph, axis=0).reshape(x.shape)


def check_conditions(fname: str, refuse, warn, warning: type) -> None:
    """``ValueError`` with the message of the first ``refuse`` condition that holds anywhere; a
    ``warning`` for each ``warn`` condition that does."""
    import warnings

    for cond, msg in refuse:
        if np.any(cond):
            _fail(fname, msg)
    for cond, msg in warn:
        if np.any(cond):
            warnings.warn(f"{fname}(): {msg}", warning, stacklevel=3)


def _data(fname: str, values) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"{fname}(): the data must be 1-D sequences of real mode coefficients "
                        f"(got {type(values).__name__})") from None
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        _fail(fname, "the data a, b must be 1-D sequences of finite mode coefficients")
    return arr
