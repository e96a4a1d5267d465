r"""Issue 10: the harmonic string (case ii) to O(eps^2) INSIDE the band, alpha = 1 -- is it uniform on t <= T/eps?

    python benchmarks/second_order_band.py [--quick] [--smaller] [--multi] [--grid-check] [--records PICKLE]

Case (ii), l = 1 + eps beta sin(Omega t), Omega = pi + eps delta, beta = mu = 1, alpha = 1 (delta = pi/4),
mode-1 data a = (1), b = 0 (``--multi``: a = (1, 0.5), b_3 = 2).  The max error over 65 points xi = x/l(t) and
the times t <= f/eps, f = 0.25, 0.5, 1 (step 0.05 on [0, 1/eps]; inside the band the field has fronts of width
~ 1/k(tau), so a coarse grid under-samples the sup: ``--grid-check`` halves dt and xi's step at eps = 0.01),
then against tau = eps t with the law err2 ~ (eps k(tau))^2, err1 ~ eps k(tau), k(tau) = e^{2 lambda tau},
of the first- and second-order approximations against the full
PDE (:func:`perturb.numerics.string.solve_string`, tol 1e-7; its change at tol 1e-9 is printed: the proof
that the reference converged far below the errors), for eps = 0.04, 0.02, 0.01, 0.005.

**The approximation** is the engine's (:func:`perturb.continuum.second_order_chain.derive`: the records
``chain1``, ``c2``, ``c2_row1``, ``c2_conj``, ``P``, ``P_edge``, ``velocity``), summed here without the
truncation problems of the prototype evaluator inside the band:

* ``Atilde`` (data ``A(0)``): the reconstituted chain ``C' = (M_1 + eps M_2) C + eps K_2 conj(C)`` (gauge
  ``Ahat_k = e^{i k delta tau} C_k``) on ``N_A`` modes, by ``expm`` of its real form on the time step;
  ``N_A`` and ``2 N_A`` are both run and their difference printed.
* ``w_1``'s particular part ``sum_k sum_s Atilde_k e^{i s delta tau} P_{k,s}(xi) z^{k+s}`` on the same modes.
* ``Btilde`` (the free waves of ``w_1``, ``|B_n(0)| ~ 1/n^2``, the kink) under the first-order chain
  ``M_1`` EXACTLY, for every mode: the engine's first-order chain is ``p(n) = P (n + 1)``,
  ``q(n) = Q (n - 1)``, ``r(n) - i n delta = R n`` (checked on the records), so the generating function
  ``F(z, tau) = sum_n C_n z^n`` obeys ``F_tau = a(z) F_z``, ``a(z) = P + R z + Q z^2``, and
  ``F(z, tau) = F_0(Z_tau(z))`` with ``Z`` the flow of ``dZ/dtau = a(Z)`` (a Riccati equation: a Moebius map
  in closed form, checked against RK4; it keeps ``|Z| = 1``, checked).  The field is ``Im[F(w e^{i pi xi}) - F(w e^{-i pi xi})]``, ``w = e^{i(pi t + delta tau)}``.
  ``F_0`` is the series of ``B_n(0)`` truncated at ``N_B`` (sup error ``~ sum_{n > N_B} |B_n|``, preserved by
  the flow): ``N_B`` and ``2 N_B`` are printed.  ``B_n(0)``: the projections of ``w_1``'s data
  (``w_1(xi, 0) = 0``, ``d_T0 w_1 + d_tau w_0 = V[w_0]``) by a sine transform with the end values of the
  velocity datum subtracted in closed form (so ``n`` up to 2^15 is exact to round-off).
* order 1: the same with ``M_2 = K_2 = 0``, no ``w_1``; for mode-1 data it is exactly ``A_1(0) Z_tau(z)``.

**Measured** (``python benchmarks/second_order_band.py --smaller``, 1 min 55 s at load 9 without ``--smaller``;
details and the statement for the README in /work/notes/issue10_band_tension.md): max err2/eps^2 on t <= T/eps
converges as eps -> 0 for each T (T = 0.25: 9.1, 10.4, 11.4, 11.7, 11.8 for eps = 0.04 .. 0.0025; T = 1: 310,
318, 370, 412, 425), so the correction is O(eps^2) uniformly on t <= T/eps for fixed T, but not uniformly in T:
err2 = (0.9 .. 4.1) (eps k(tau))^2 and err1 = (1.2 .. 1.55) eps k(tau) at every tau <= 1, k(tau) = e^{2 lambda tau},
2 lambda = pi beta sqrt(1 - alpha^2/4) = 2.72: the expansion is in eps k(tau), and err2/err1 ~ 1.2 eps k(tau).
Slopes over eps = 0.04 .. 0.005: 1.88, 1.86, 1.86 (order 1: 0.91, 1.00, 0.91) on t <= 0.25, 0.5, 1 /eps.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from pathlib import Path

import numpy as np
import sympy as sp
from scipy.fft import dst
from scipy.linalg import expm

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from perturb.errors import UnsupportedError

EPS = (0.04, 0.02, 0.01, 0.005)
FRACS = (0.25, 0.5, 1.0)
TAUS = (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0)


def band_values(alpha: float = 1.0, beta: float = 1.0, mu: float = 1.0, gamma: float = 0.0) -> dict:
    """Parameters at the chain parameter alpha = (4 delta + pi mu)/(2 pi beta) (the first-order engine's)."""
    return {"beta": beta, "mu": mu, "delta": (2 * np.pi * beta * alpha - np.pi * mu) / 4, "gamma": gamma}


class Records:
    """The engine's O(eps^2) records at one parameter point, as numpy callables."""

    def __init__(self, h, values: dict[str, float]):
        k, xi = h.k, h.orders_eq.xi
        free = set()
        for e in (*h.chain1, *h.c2.values(), *h.c2_row1.values(), *h.c2_conj.values(), h.P_edge, h.velocity,
                  *h.P.values()):
            free |= e.free_symbols
        syms = {s: float(values[s.name]) for s in free if s.name in values}
        missing = sorted(s.name for s in free - set(syms) - {k, xi})
        if missing:
            raise UnsupportedError(f"parameters {missing} have no value", where="second_order_band")
        self.values = dict(values)
        self.delta = float(values[h.delta.name])
        self.beta = float(values["beta"])
        kf = lambda e: sp.lambdify(k, sp.sympify(e).subs(syms), "numpy")
        self.p, self.q, self.r = (kf(c) for c in h.chain1)
        # the generating-function form of the first-order chain (checked): p = P(n+1), q = Q(n-1), r = R0 n
        p, q, r = (sp.sympify(c).subs(syms) for c in h.chain1)
        cP, cQ, cR = sp.cancel(p / (k + 1)), sp.cancel(q / (k - 1)), sp.cancel(r / k)
        if any(c.has(k) for c in (cP, cQ, cR)):
            raise UnsupportedError(f"the first-order chain {h.chain1} is not p = P(k+1), q = Q(k-1), r = R k",
                                   where="second_order_band")
        self.gP, self.gQ = complex(cP), complex(cQ)
        self.gR = complex(cR) - 1j * self.delta
        self.c2 = {s: kf(c) for s, c in h.c2.items()}
        self.row1 = {s: complex(sp.sympify(c).subs(syms)) for s, c in h.c2_row1.items()}
        self.conj = {s: complex(sp.sympify(c).subs(syms)) for s, c in h.c2_conj.items()}
        self.P = {s: sp.lambdify((k, xi), P.subs(syms), "numpy") for s, P in h.P.items()}
        self.P_edge = sp.lambdify(xi, h.P_edge.subs(syms), "numpy")
        wph = sp.Function("w")(xi)
        self.V = sp.lambdify(xi, h.velocity.subs(syms).subs(wph.diff(xi), 1), "numpy")

    def front_rate(self) -> float:
        """``2 lambda = |Re a'(Z*)|`` at the fixed points of ``dZ/dtau = P + R Z + Q Z^2`` (``sqrt(R^2 - 4PQ)``):
        inside the band the flow steepens the field like ``e^{2 lambda tau}`` at its repelling fixed point."""
        return float(abs(np.sqrt(complex(self.gR**2 - 4 * self.gP * self.gQ)).real))

    @staticmethod
    def vec(f, n: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(f(n.astype(float)), complex), n.shape).copy()

    def Pmat(self, s: int, N: int, X: np.ndarray) -> np.ndarray:
        """``P_{k,s}(X)`` for k = 1..N (rows); ``P_{1,-1}`` is the harmonic z^0 (``P_edge``)."""
        kk = np.arange(1, N + 1, dtype=float)[:, None]
        out = np.broadcast_to(np.asarray(self.P[s](kk, X[None, :]), complex), (N, X.size)).copy()
        if s == -1:
            out[0] = np.broadcast_to(np.asarray(self.P_edge(X), complex), X.shape)
        return out


def matrices(nb: Records, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauged ``(M1, M2, K2)`` on modes 1..N (``C_k = e^{-i k delta tau} Ahat_k``)."""
    n = np.arange(1, N + 1)
    p, q, r = (nb.vec(f, n) for f in (nb.p, nb.q, nb.r))
    M1 = np.diag(r - 1j * n * nb.delta) + np.diag(p[:-1], 1) + np.diag(q[1:], -1)
    M2 = np.zeros((N, N), complex)
    rows = np.arange(N)
    for s, f in nb.c2.items():
        c = nb.vec(f, n)
        ok = (rows + s >= 0) & (rows + s < N)
        M2[rows[ok], rows[ok] + s] = c[ok]
    M2[0, :] = 0
    for s, c in nb.row1.items():
        if s < N:
            M2[0, s] = c
    K2 = np.zeros((N, N), complex)
    for s, c in nb.conj.items():
        if s < N:
            K2[0, s] = c
    return M1, M2, K2


def initial_amplitudes(a, b, N: int) -> np.ndarray:
    n = np.arange(1, N + 1)
    aa, bb = np.zeros(N), np.zeros(N)
    aa[:len(a)], bb[:len(b)] = a, b
    return aa / 2 - 1j * bb / (2 * n * np.pi)


def evolve(M: np.ndarray, K: np.ndarray, C0: np.ndarray, dtau: float, steps: int) -> np.ndarray:
    """``C(j dtau)``, j = 0..steps, of ``C' = M C + K conj(C)`` (real form, one ``expm`` of the step)."""
    G = np.block([[M.real + K.real, -M.imag + K.imag], [M.imag + K.imag, M.real - K.real]])
    E = expm(G * dtau)
    y = np.concatenate([C0.real, C0.imag]).astype(float)
    out = np.empty((steps + 1, y.size))
    out[0] = y
    for j in range(steps):
        y = E @ y
        out[j + 1] = y
    N = M.shape[0]
    return out[:, :N] + 1j * out[:, N:]


def sine_coefficients(f, N: int, M: int) -> np.ndarray:
    """``2 int_0^1 f sin(n pi xi) d xi``, n = 1..N: the end values' linear part in closed form, the rest by a
    DST-I on M points (it vanishes at the ends: its coefficients decay like n^-3)."""
    ends = np.asarray(f(np.array([0.0, 1.0])), float)
    n = np.arange(1, N + 1)
    lin = 2 * (ends[0] + (-1.0) ** (n + 1) * ends[1]) / (n * np.pi)
    x = np.arange(1, M) / M
    rest = np.asarray(f(x), float) - (ends[0] * (1 - x) + ends[1] * x)
    c = dst(rest, type=1) / M      # DST-I: 2 sum_j f_j sin(pi (n) j / M), n = 1..M-1
    return lin + c[:N]


def free_waves(nb: Records, A0: np.ndarray, N: int) -> np.ndarray:
    """``B_n(0)``, n = 1..N: ``w_1(xi, 0) = 0`` and ``d_T0 w_1 + d_tau w_0 = V[w_0]`` at t = 0."""
    live = np.nonzero(A0)[0]
    K = int(live.max()) + 1
    M1, _, _ = matrices(nb, K + 1)
    n = np.arange(1, K + 2)
    A = np.zeros(K + 1, complex)
    A[:K] = A0[:K]
    dA0 = M1 @ A + 1j * n * nb.delta * A          # dA/dtau at tau = 0 (ungauged first-order chain)
    kk = np.arange(1, K + 1)

    def parts(X):
        X = np.atleast_1d(np.asarray(X, float))
        Ps = {s: nb.Pmat(s, K, X) for s in (-1, 0, 1)}
        G = 2 * np.real(sum(A[:K, None] * Ps[s] for s in Ps)).sum(axis=0)
        dT = 2 * np.real(sum(A[:K, None] * 1j * np.pi * (kk[:, None] + s) * Ps[s] for s in Ps)).sum(axis=0)
        phi = np.sin(np.pi * n[:, None] * X[None, :])
        dphi = np.pi * n[:, None] * np.cos(np.pi * n[:, None] * X[None, :])
        V = np.broadcast_to(np.asarray(nb.V(X), float), X.shape)
        H = V * (2 * np.real(A[:, None] * dphi)).sum(axis=0) - (2 * np.real(dA0[:, None] * phi)).sum(axis=0) - dT
        return G, H

    Mq = max(1 << 16, 4 * N)
    g = sine_coefficients(lambda X: parts(X)[0], N, Mq)
    hh = sine_coefficients(lambda X: parts(X)[1], N, Mq)
    m = np.arange(1, N + 1)
    return -g / 2 - 1j * hh / (2 * m * np.pi)


def flow(nb: Records, z0: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``Z_tau(z0)`` of the Riccati equation ``dZ/dtau = P + R Z + Q Z^2``, elementwise, in closed form: ``Z = y1/y2``
    with ``y' = A y``, ``A = [[R/2, P], [-Q, -R/2]]`` (traceless, ``A^2 = w^2 I``, ``w^2 = R^2/4 - P Q``), so
    ``e^{tau A} = cosh(w tau) I + sinh(w tau)/w A``: a Moebius map (:func:`table` prints its difference from
    :func:`flow_rk4`)."""
    P, Q, R = nb.gP, nb.gQ, nb.gR
    w = np.sqrt(complex(R * R / 4 - P * Q))
    ch = np.cosh(w * tau)
    sh = np.sinh(w * tau) / w if abs(w) > 0 else tau + 0j
    m11, m12, m21, m22 = ch + sh * R / 2, sh * P, -sh * Q, ch - sh * R / 2
    return (m11 * z0 + m12) / (m21 * z0 + m22)


def flow_rk4(nb: Records, z0: np.ndarray, tau: np.ndarray, steps: int = 400) -> np.ndarray:
    """The same flow by RK4 (``steps`` steps of ``tau/steps``): the check of :func:`flow`."""
    a = lambda Z: nb.gP + nb.gR * Z + nb.gQ * Z * Z
    Z = z0.astype(complex)
    h = tau / steps
    for _ in range(steps):
        k1 = a(Z)
        k2 = a(Z + 0.5 * h * k1)
        k3 = a(Z + 0.5 * h * k2)
        k4 = a(Z + h * k3)
        Z = Z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return Z


def series(c: np.ndarray, Z: np.ndarray, block: int = 2048) -> np.ndarray:
    """``sum_{n=1}^{N} c_n Z^n`` for |Z| = 1, directly (by blocks of n)."""
    out = np.zeros(Z.shape, complex)
    lnZ = np.log(Z)
    for j in range(0, c.size, block):
        n = np.arange(j + 1, min(j + block, c.size) + 1)
        out += np.exp(np.multiply.outer(lnZ, n)) @ c[n - 1]
    return out


def series_table(c: np.ndarray, Z: np.ndarray, over: int = 64) -> np.ndarray:
    """The same sum from a table: the trigonometric polynomial on ``M = over N`` equispaced angles (one FFT) and
    linear interpolation in the angle; error <= (2 pi/M)^2/8 sum n^2 |c_n| (printed by the callers' checks)."""
    N = c.size
    M = 1 << int(np.ceil(np.log2(over * N)))
    coef = np.zeros(M, complex)
    coef[1:N + 1] = c
    table = np.fft.ifft(coef) * M                  # F(e^{2 pi i j/M}) = sum_n c_n e^{2 pi i n j/M}
    theta = np.mod(np.angle(Z), 2 * np.pi) * (M / (2 * np.pi))
    j0 = np.floor(theta).astype(int) % M
    f = theta - np.floor(theta)
    return table[j0] * (1 - f) + table[(j0 + 1) % M] * f


def transported(nb: Records, c: np.ndarray, t: np.ndarray, xi: np.ndarray, eps: float, table: bool = True
                ) -> np.ndarray:
    """``sum_n 2 Re[C_n(tau) e^{i n (pi t + delta tau)}] sin(n pi xi)`` for C under the exact first-order chain
    with ``C(0) = c``: ``Im[F(w e^{i pi xi}) - F(w e^{-i pi xi})]`` (module docstring; ``table``: F interpolated
    from its FFT table, else summed directly).  Shape (t, xi)."""
    tau = eps * t
    w = np.exp(1j * (np.pi * t + nb.delta * tau))[:, None]
    Z = np.stack([w * np.exp(1j * np.pi * xi)[None, :], w * np.exp(-1j * np.pi * xi)[None, :]])
    Zt = flow(nb, Z, np.broadcast_to(tau[:, None], Z.shape[1:])[None])
    dev = float(np.max(np.abs(np.abs(Zt) - 1)))
    if dev > 1e-9:
        raise UnsupportedError(f"the flow leaves the unit circle by {dev:.1e}", where="second_order_band")
    Zt = Zt / np.abs(Zt)
    F = series_table(c, Zt) if table else series(c, Zt)
    return np.imag(F[0] - F[1])


class Approximation:
    """The first- and second-order approximations on a grid ``(t, xi)`` with uniform t from 0."""

    def __init__(self, h, values: dict, a, b):
        self.nb = Records(h, values)
        self.a, self.b = list(a), list(b)

    def field(self, t: np.ndarray, xi: np.ndarray, eps: float, order: int, NA: int, NB: int = 0,
              parts: bool = False):
        """The approximation of ``order`` on the grid: ``lead + eps w1_particular + eps free`` (``parts``: the
        three terms; ``NB = 0``: without the free waves)."""
        nb = self.nb
        if not np.allclose(np.diff(t), t[1] - t[0]) or t[0] != 0:
            raise UnsupportedError("t must be uniform from 0", where="second_order_band")
        tau = eps * t
        M1, M2, K2 = matrices(nb, NA)
        A0 = initial_amplitudes(self.a, self.b, NA)
        e2 = eps if order == 2 else 0.0
        C = evolve(M1 + e2 * M2, e2 * K2, A0, float(tau[1] - tau[0]), t.size - 1)   # (t, N)
        n = np.arange(1, NA + 1)
        Ah = C * np.exp(1j * np.outer(nb.delta * tau, n))
        phase = np.exp(1j * np.pi * np.outer(t, n))
        phi = np.sin(np.pi * np.outer(n, xi))
        lead = 2 * np.real(Ah * phase) @ phi
        if order == 1:
            return (lead, 0 * lead, 0 * lead) if parts else lead
        w1 = np.zeros_like(lead)
        for s in (-1, 0, 1):
            Ps = nb.Pmat(s, NA, xi)
            fac = Ah * np.exp(1j * (s * nb.delta * tau[:, None] + np.pi * (n[None, :] + s) * t[:, None]))
            w1 += 2 * np.real(fac @ Ps)
        free = self.free(t, xi, eps, NB) if NB else 0 * lead
        if parts:
            return lead, eps * w1, free
        return lead + eps * w1 + free

    def free(self, t: np.ndarray, xi: np.ndarray, eps: float, NB: int) -> np.ndarray:
        """``eps`` times the free waves of ``w_1`` (``N_B`` terms of their series) under the exact first-order chain."""
        B0 = free_waves(self.nb, initial_amplitudes(self.a, self.b, max(NB, len(self.a), len(self.b))), NB)
        return eps * transported(self.nb, B0, t, xi, eps)

    def checked(self, t, xi, eps: float, order: int, NA: int, NB: int) -> tuple[np.ndarray, float, float]:
        """The field and its changes when ``N_A`` and (order 2) ``N_B`` are doubled."""
        lead, w1, fr = self.field(t, xi, eps, order, NA, NB if order == 2 else 0, parts=True)
        l2, w2, _ = self.field(t, xi, eps, order, 2 * NA, 0, parts=True)
        dA = float(np.max(np.abs(l2 + w2 - lead - w1)))
        dB = float(np.max(np.abs(self.free(t, xi, eps, 2 * NB) - fr))) if order == 2 else 0.0
        return lead + w1 + fr, dA, dB


def reference(values: dict, a, b, t, xi, eps: float, tol: float):
    from perturb.numerics.string import paper_case_ii, solve_string

    L, Ld, P = paper_case_ii(eps, **values)
    return solve_string(L, Ld, P, a, b, t, xi, tol=tol, max_n=16384)


def load_records(path: str | None):
    """The engine's records: derived now (``derive``), or read from a pickle of them (``--records``)."""
    if path and Path(path).exists():
        with open(path, "rb") as fh:
            return pickle.load(fh), 0.0
    from derivations.vertical_string_harmonic import problem
    from perturb.continuum.second_order_chain import derive

    start = time.perf_counter()
    h = derive(problem)
    if path:
        with open(path, "wb") as fh:
            pickle.dump(h, fh)
    return h, time.perf_counter() - start


def grid(eps: float, dt: float, nxi: int) -> tuple[np.ndarray, np.ndarray]:
    """Times ``0 .. 1/eps`` with step about ``dt`` (the fronts are ~1/k(tau) wide: the sup needs a fine grid), and
    ``nxi`` points of xi."""
    return np.linspace(0, 1 / eps, round(1 / (eps * dt)) + 1), np.linspace(0, 1, nxi)


def table(h, E=EPS, NA: int = 256, NB: int = 1 << 11, fine: bool = True, dt: float = 0.05, nxi: int = 65,
          data=((1.0,), (0.0,))) -> dict:
    v, a, b = band_values(1.0), list(data[0]), list(data[1])
    ap = Approximation(h, v, a, b)
    z = np.exp(1j * np.linspace(0, 2 * np.pi, 41))
    fl = float(np.max(np.abs(flow(ap.nb, z, np.linspace(0, 1, 41)) - flow_rk4(ap.nb, z, np.linspace(0, 1, 41)))))
    print(f"inside the band: alpha = 1, {v}, data a = {a}, b = {b}; N_A = {NA}, N_B = {NB} (changes at 2N printed); "
          f"grid: dt = {dt}, {nxi} points of xi; Moebius flow - RK4: {fl:.1e}")
    out = {}
    for eps in E:
        t, xi = grid(eps, dt, nxi)
        t0 = time.perf_counter()
        ref = reference(v, a, b, t, xi, eps, 1e-7)
        u2, dA, dB = ap.checked(t, xi, eps, 2, NA, NB)
        u1, d1, _ = ap.checked(t, xi, eps, 1, NA, NB)
        e2 = np.max(np.abs(u2 - ref.u), axis=1)
        e1 = np.max(np.abs(u1 - ref.u), axis=1)
        c2, c1 = [], []
        for f in FRACS:
            m = t <= f / eps + 1e-9
            c2.append(float(np.max(e2[m])))
            c1.append(float(np.max(e1[m])))
        line = (f"  {eps:<6} " + "  ".join(f"{x:.3e} {x / eps**2:7.2f}" for x in c2) + "  "
                + "  ".join(f"{x:.3e} {x / eps:6.2f}" for x in c1))
        extra = f"    N_A->2N_A {dA:.1e} (order 1 {d1:.1e}), N_B->2N_B {dB:.1e}; ref n={ref.n} change {ref.change:.1e}"
        if fine and eps == 0.005:
            r9 = reference(v, a, b, t, xi, eps, 1e-9)
            extra += f", |ref(1e-7) - ref(1e-9)| = {float(np.max(np.abs(ref.u - r9.u))):.1e}"
        print(line + "\n" + extra + f"  [{time.perf_counter() - t0:.1f} s]", flush=True)
        out[eps] = {"err2": c2, "err1": c1, "dA": dA, "dB": dB, "e2t": e2, "e1t": e1, "t": t}
    S = [e for e in E if e in EPS]
    for j, f in enumerate(FRACS):
        s2 = np.polyfit(np.log(S), np.log([out[e]["err2"][j] for e in S]), 1)[0]
        s1 = np.polyfit(np.log(S), np.log([out[e]["err1"][j] for e in S]), 1)[0]
        print(f"  slopes over eps = {S} on t <= {f}/eps: order 2 {s2:.3f}, order 1 {s1:.3f}")
    lam2 = ap.nb.front_rate()
    print(f"  error against tau = eps t: max over t <= tau/eps; 2 lambda = |Re sqrt(R^2 - 4PQ)| = {lam2:.4f} "
          "(the Moebius flow's rate at its fixed points: the front steepens like k(tau) = e^{2 lambda tau})")
    print("  eps     tau:" + "".join(f"{T:>7}" for T in TAUS))
    for eps in E:
        o = out[eps]
        tau = eps * o["t"]
        c2 = [np.max(o["e2t"][tau <= T + 1e-9]) / eps**2 for T in TAUS]
        c1 = [np.max(o["e1t"][tau <= T + 1e-9]) / eps for T in TAUS]
        k = [np.exp(lam2 * T) for T in TAUS]
        print(f"  {eps:<6} err2/e^2     " + "".join(f"{x:7.1f}" for x in c2))
        print(f"  {'':6} err2/(e k)^2 " + "".join(f"{x / kk**2:7.2f}" for x, kk in zip(c2, k)))
        print(f"  {'':6} err1/e       " + "".join(f"{x:7.2f}" for x in c1))
        print(f"  {'':6} err1/(e k)   " + "".join(f"{x / kk:7.2f}" for x, kk in zip(c1, k)))
        print(f"  {'':6} err2/err1    " + "".join(f"{x * eps / y:7.3f}" for x, y in zip(c2, c1))
              + "   eps k(tau): " + " ".join(f"{eps * kk:.3f}" for kk in k))
    return out


def grid_check(h, eps: float = 0.01, dt: float = 0.05, nxi: int = 65, NA: int = 256, NB: int = 1 << 11) -> None:
    """The sampled sup against the grid: (dt, nxi), (dt/2, nxi), (dt, 2 nxi - 1) at one eps."""
    v, a, b = band_values(1.0), [1.0], [0.0]
    ap = Approximation(h, v, a, b)
    print(f"grid check at eps = {eps}: max err2/eps^2 (err1/eps) over t <= tau/eps, tau = " + ", ".join(map(str, FRACS)))
    for d, n in ((dt, nxi), (dt / 2, nxi), (dt, 2 * nxi - 1)):
        t, xi = grid(eps, d, n)
        ref = reference(v, a, b, t, xi, eps, 1e-7)
        e2 = np.max(np.abs(ap.field(t, xi, eps, 2, NA, NB) - ref.u), axis=1)
        e1 = np.max(np.abs(ap.field(t, xi, eps, 1, NA) - ref.u), axis=1)
        c = [f"{np.max(e2[eps * t <= f + 1e-9]) / eps**2:.1f} ({np.max(e1[eps * t <= f + 1e-9]) / eps:.2f})" for f in FRACS]
        print(f"  dt = {d:<6} nxi = {n:<4} " + "  ".join(c), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="eps = 0.04, 0.02, 0.01 only, no tol-1e-9 references")
    ap.add_argument("--smaller", action="store_true", help="also eps = 0.0025 (the tau table's eps -> 0 limit)")
    ap.add_argument("--multi", action="store_true", help="multi-mode data a = (1, 0.5), b = (0, 0, 2)")
    ap.add_argument("--grid-check", action="store_true", help="only the sampled sup against the grid at eps = 0.01")
    ap.add_argument("--records", default=None, help="pickle of the derived records (read if present, else written)")
    ns = ap.parse_args()
    h, dt = load_records(ns.records)
    print(f"records: derive {dt:.1f} s")
    if ns.grid_check:
        grid_check(h)
        return
    E = EPS[:3] if ns.quick else EPS + ((0.0025,) if ns.smaller else ())
    data = ((1.0, 0.5), (0.0, 0.0, 2.0)) if ns.multi else ((1.0,), (0.0,))
    table(h, E, fine=not ns.quick, data=data)


if __name__ == "__main__":
    main()
