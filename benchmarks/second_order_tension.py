r"""Issue 10: the exact car-acceleration tension at second order (harmonic string, case ii).

    python benchmarks/second_order_tension.py [--quick] [--records PICKLE] [--sweep-only | --tongue-only]

**The ordering.**  The spec (``derivations/vertical_string_harmonic.py``) has the length amplitude
``b/l0 = eps beta`` and the car-acceleration tension factor ``(g - a)/g = 1 + eps gamma sin(Omega t)`` with
its own amplitude ``eps gamma = b_a omega^2/g``.  The exact model is ``b_a = beta_d``: ``eps gamma =
eps beta Omega^2/(eps mu)``, i.e. ``gamma = beta Omega^2/(eps mu)`` -- O(1/eps) in the paper's ordering.  It
fits the engine's ordering when the length amplitude is O(eps^2): ``B = eps^2 b2`` gives the engine's
parameters

    beta = eps b2,    gamma = b2 Omega^2/mu = b2 (pi + eps delta)^2/mu = O(1),

and the full PDE with the exact tension (``paper_case_ii(eps, beta=eps*b2, ..., exact_tension=True)``) IS the
spec's PDE at these parameters (no term is dropped).  In this ordering the second-order chain's leading new
terms are its gamma^2 terms (order eps in dA/dtau): ``c_0(k)`` gains ``-i pi gamma^2 k^3/(4(4k^2 - 1))``
(mode 1: ``-i pi gamma^2/12``) and row 1's ``conj(A_1)`` coefficient is ``i pi gamma^2/8 + O(eps)``: the second
Mathieu tongue at ``Omega = omega_1``, i.e. ``delta = -pi mu/4 + O(eps)`` -- the centre of the first-order
chain's band (alpha = (4 delta + pi mu)/(2 pi beta) = 0), whose coupling ``beta = eps b2`` is now of the same
order.  The first-order chain contains no gamma at all.

**The sweep** (``--sweep-only``): mode-1 data, b2 = 0.25, mu = 1 (gamma = 2.47), at delta = -pi mu/4 (the
tongue) and delta = 0; the max error over t <= 1/eps (161 x 17 points of xi) of the first-order
approximation, of the second-order approximation with the engine's gamma terms, and of the second-order
approximation with gamma set to 0 (the car acceleration left out), against ``solve_string`` (tol 1e-7; at
eps = 0.005 its change to tol 1e-9), eps = 0.04 .. 0.005, and the fitted slopes.  The approximation is
:class:`second_order_band.Approximation` (the engine's records; free waves transported exactly).

**The tongue** (``--tongue-only``): the growth rate of mode 1 per unit t against delta across the tongue,
from the O(eps^2) chain restricted to mode 1 and its conjugate (``eps * max Re eig`` of
``C' = (r_1 - i delta + eps c_0(1)) C + eps c_conj conj(C)``), from the full truncated chain, and the Floquet
exponent of the full PDE (:func:`floquet_growth`: a sine-Galerkin of the PDE on the fixed domain
xi = x/l(t), monodromy over one period 2 pi/Omega by RK4; independent of the engine).

**Measured** (``python benchmarks/second_order_tension.py``, 1 min 28 s at load 10; details in
/work/notes/issue10_band_tension.md): slopes of the second-order error 1.944 (delta = -pi/4) and 1.965
(delta = 0), err2/eps^2 = 3.0 .. 3.35, err2/err1 = 0.021 and 0.016 at eps = 0.01; first order 1.008 and 0.960;
the second order without its gamma terms 1.016 and 0.981.  Tongue (b2 = mu = 1): the 24-mode chain's growth
differs from the PDE's Floquet growth by 6.8e-3, 3.6e-3, 1.85e-3 of the peak for eps = 0.02, 0.01, 0.005 (slope
0.94); restricted to mode 1 the difference levels off at the ~3e-3 that the band coupling beta = eps b2 adds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from second_order_band import Approximation, Records, load_records, matrices

EPS = (0.04, 0.02, 0.01, 0.005)


def exact_values(eps: float, b2: float, mu: float, delta: float) -> dict:
    """The engine's parameters of the exact-tension problem with length amplitude B = eps^2 b2 (docstring)."""
    return {"beta": eps * b2, "mu": mu, "delta": delta, "gamma": b2 * (np.pi + eps * delta) ** 2 / mu}


# ---------------------------------------------------------------------------------------------------------
# the independent reference: Floquet exponents of the full PDE by a sine-Galerkin monodromy
# ---------------------------------------------------------------------------------------------------------
def galerkin_matrices(N: int, nq: int | None = None) -> tuple[np.ndarray, ...]:
    r"""``A1, A2, C1`` (and ``C0 = diag(n^2 pi^2)``) of the sine-Galerkin of the PDE on xi = x/l(t):

    ``A1_mn = 2 int (1-xi) n pi cos(n pi xi) sin(m pi xi)``, ``A2_mn = -2 int (1-xi)^2 n^2 pi^2 sin sin``,
    ``C1_mn = 2 int xi n pi cos(n pi xi) m pi cos(m pi xi)`` (Gauss-Legendre, exact for these polynomials x trig
    at ``nq >= 2N + 8``)."""
    nq = nq or 4 * N + 16
    x, w = np.polynomial.legendre.leggauss(nq)
    x, w = 0.5 * (x + 1), 0.5 * w
    n = np.arange(1, N + 1)[:, None]
    S = np.sin(np.pi * n * x)
    Cn = np.pi * n * np.cos(np.pi * n * x)
    A1 = 2 * (S * w * (1 - x)) @ Cn.T
    A2 = -2 * (S * w * (1 - x) ** 2) @ (S * (np.pi * n) ** 2).T
    C1 = 2 * (Cn * w * x) @ Cn.T
    C0 = np.diag((np.pi * n.ravel()) ** 2)
    return A1, A2, C0, C1


def floquet_growth(eps: float, beta: float, mu: float, delta: float, gamma: float, *, N: int = 16,
                   steps: int = 2000) -> tuple[float, float]:
    r"""Floquet growth of the full PDE ``D^2u - d_x(P d_x u) = 0`` on ``0 < x < l(t) = 1 + eps beta sin(Omega t)``,
    ``P = [1 + eps mu (l - x - 1)] (1 + eps gamma sin(Omega t))``, ``Omega = pi + eps delta`` (the spec, and with
    ``beta = eps b2``, ``gamma = b2 Omega^2/mu`` the exact car-acceleration tension), per unit t.

    On xi = x/l, ``D = d_t + (l'/l)(1 - xi) d_xi``; with ``v = sum y_n sin(n pi xi)`` the Galerkin system is
    ``y'' = -2 (l'/l) A1 y' - [(l''/l - 2 l'^2/l^2) A1 + (l'/l)^2 A2] y - (q/l^2)[(1 - M + M l) C0 - M l C1] y``
    (``M = eps mu``, ``q`` the tension factor).  Its monodromy over ``2 pi/Omega`` (RK4, ``steps`` steps) gives the
    multipliers ``rho``; returned: ``(max ln|rho|/T, max ln|rho_1|/T)`` with ``rho_1`` over the multipliers whose
    eigenvectors have at least half the largest mode-1 energy share (the mode-1 pair).
    """
    A1, A2, C0, C1 = galerkin_matrices(N)
    B, M, om = eps * beta, eps * mu, np.pi + eps * delta
    G = eps * gamma
    Tp = 2 * np.pi / om
    h = Tp / steps
    I, Z = np.eye(N), np.zeros((N, N))

    def rhs(t: float) -> np.ndarray:
        s, c = np.sin(om * t), np.cos(om * t)
        ell, dl, ddl = 1 + B * s, B * om * c, -B * om**2 * s
        q = 1 + G * s
        K = (ddl / ell - 2 * (dl / ell) ** 2) * A1 + (dl / ell) ** 2 * A2 + q / ell**2 * (
            (1 - M + M * ell) * C0 - M * ell * C1)
        return np.block([[Z, I], [-K, -2 * (dl / ell) * A1]])

    Phi = np.eye(2 * N)
    for j in range(steps):
        t = j * h
        k1 = rhs(t)
        k2 = rhs(t + h / 2)
        k4 = rhs(t + h)
        # RK4 for a linear system: Phi <- (I + h k1/6 + ...) with the stages applied to Phi
        a1 = k1 @ Phi
        a2 = k2 @ (Phi + h / 2 * a1)
        a3 = k2 @ (Phi + h / 2 * a2)
        a4 = k4 @ (Phi + h * a3)
        Phi = Phi + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    rho, V = np.linalg.eig(Phi)
    rates = np.log(np.abs(rho)) / Tp
    nn = np.pi * np.arange(1, N + 1)[:, None]
    energy = np.abs(V[:N]) ** 2 + np.abs(V[N:]) ** 2 / nn**2       # per mode: |y_n|^2 + |y_n'|^2/(n pi)^2
    share = energy[0] / np.sum(energy, axis=0)
    one = share >= 0.5 * np.max(share)          # the mode-1 pair (both members: the growing one is wanted)
    return float(np.max(rates)), float(np.max(rates[one]))


# ---------------------------------------------------------------------------------------------------------
# the chain's growth rates
# ---------------------------------------------------------------------------------------------------------
def _real_form(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    return np.block([[M.real + K.real, -M.imag + K.imag], [M.imag + K.imag, M.real - K.real]])


def chain_growth(nb: Records, eps: float, N: int = 1, order: int = 2) -> float:
    """Growth per unit t, ``eps max Re eig``, of the reconstituted O(eps^2) chain on modes 1..N (N = 1: mode 1 and
    its conjugate only; gauged, constant coefficients); ``order=1``: the first-order chain ``M_1`` alone."""
    M1, M2, K2 = matrices(nb, max(N, 3))
    e2 = eps if order == 2 else 0.0
    M = (M1 + e2 * M2)[:N, :N]
    K = (e2 * K2)[:N, :N]
    return float(eps * np.max(np.linalg.eigvals(_real_form(M, K)).real))


def tongue_table(h, E=(0.02, 0.01, 0.005), b2: float = 1.0, mu: float = 1.0, xs=(-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5),
                 N: int = 16) -> dict:
    """Growth of mode 1 across the tongue: delta = delta_c + x eps |c_conj| (``delta_c``, ``c_conj`` of the restricted
    chain at the exact-tension gamma); rates divided by ``eps^2 |c_conj|`` (the restricted chain's peak)."""
    print(f"tongue: exact tension, b2 = {b2}, mu = {mu} (gamma = b2 Omega^2/mu = {b2 * np.pi**2 / mu:.3f} at eps -> 0); "
          f"growth per unit t / (eps^2 |c_conj|); PDE = Floquet of the sine-Galerkin (N = {N}, check 2N)")
    out = {}
    for eps in E:
        d0 = -np.pi * mu / 4
        for _ in range(3):                     # the centre with gamma(delta) at the centre
            nb = Records(h, exact_values(eps, b2, mu, d0))
            cc = abs(nb.conj[0])
            shift = complex(nb.r(1.0)) + eps * nb.row1[0]
            d0 = float(shift.imag)             # Im(r_1 + eps c_0(1)) - delta = 0
        rows = []
        for x in xs:
            d = d0 + x * eps * cc
            nb = Records(h, exact_values(eps, b2, mu, d))
            v = exact_values(eps, b2, mu, d)
            r1 = chain_growth(nb, eps, 1)
            rN = chain_growth(nb, eps, 24)
            fmax, f1 = floquet_growth(eps, v["beta"], mu, d, v["gamma"], N=N)
            scale = eps**2 * cc
            rows.append((x, d, r1 / scale, rN / scale, f1 / scale, fmax / scale))
        fN = floquet_growth(eps, exact_values(eps, b2, mu, d0)["beta"], mu, d0,
                            exact_values(eps, b2, mu, d0)["gamma"], N=2 * N)[1] / (eps**2 * cc)
        print(f"  eps = {eps}: delta_c = {d0:.6f} (-pi mu/4 = {-np.pi * mu / 4:.6f}), |c_conj| = {cc:.4f}; "
              f"PDE at the centre with 2N modes: {fN:.5f}")
        print("      x      delta      chain(mode 1)  chain(24 modes)  PDE(mode 1)  PDE(max)")
        for x, d, r1, rN, f1, fm in rows:
            print(f"    {x:5.2f}  {d:.6f}   {r1:10.5f}   {rN:12.5f}   {f1:10.5f}  {fm:9.5f}")
        mid = [r for r in rows if abs(r[0]) <= 0.5]        # the edges are sqrt-singular in delta: not used
        dev1 = max(abs(r[2] - r[4]) for r in mid)
        devN = max(abs(r[3] - r[4]) for r in mid)
        print(f"    max over |x| <= 0.5 of |chain - PDE| / (eps^2 |c_conj|): mode 1 {dev1:.5f}, 24 modes {devN:.5f}",
              flush=True)
        out[eps] = (rows, dev1, devN)
    if len(E) >= 2:
        for j, name in ((1, "mode 1"), (2, "24 modes")):
            s = np.polyfit(np.log(E), np.log([out[e][j] for e in E]), 1)[0]
            print(f"  slope of that relative tongue error ({name}) against eps: {s:.3f} "
                  "(1: the growth is right to O(eps^3) per unit t)")
    return out


# ---------------------------------------------------------------------------------------------------------
# the eps-sweep against the full PDE with the exact tension
# ---------------------------------------------------------------------------------------------------------
def sweep(h, E=EPS, b2: float = 0.25, mu: float = 1.0, deltas=None, NA: int = 64, NB: int = 1 << 12,
          fine: bool = True) -> dict:
    from perturb.numerics.string import paper_case_ii, solve_string

    deltas = deltas if deltas is not None else (-np.pi * mu / 4, 0.0)
    a, b = [1.0], [0.0]
    out = {}
    for d in deltas:
        print(f"exact tension, mode 1: b2 = {b2}, mu = {mu}, delta = {d:.6f} (beta = eps b2, gamma = b2 Omega^2/mu)")
        errs: dict[str, list[float]] = {"order 1": [], "order 2": [], "order 2, gamma = 0": []}
        for eps in E:
            t0 = time.perf_counter()
            v = exact_values(eps, b2, mu, d)
            L, Ld, P = paper_case_ii(eps, beta=v["beta"], mu=mu, delta=d, exact_tension=True)
            P2 = paper_case_ii(eps, **v)[2]
            t = np.linspace(0, 1 / eps, 161)
            xi = np.linspace(0, 1, 17)
            zz = np.linspace(0, 1, 5)[:, None] * L(t)[None, :]
            same = float(np.max(np.abs(P(zz, t[None, :]) - P2(zz, t[None, :]))))
            ref = solve_string(L, Ld, P, a, b, t, xi, tol=1e-7)
            ap = Approximation(h, v, a, b)
            ap0 = Approximation(h, {**v, "gamma": 0.0}, a, b)
            u2, dA, dB = ap.checked(t, xi, eps, 2, NA, NB)
            u1 = ap.field(t, xi, eps, 1, NA)
            u0 = ap0.field(t, xi, eps, 2, NA, NB)
            for key, u in (("order 1", u1), ("order 2", u2), ("order 2, gamma = 0", u0)):
                errs[key].append(float(np.max(np.abs(u - ref.u))))
            line = (f"  eps={eps:<6} eps*gamma={eps * v['gamma']:.4f} " + " ".join(f"{k}: {e[-1]:.3e}" for k, e in errs.items())
                    + f"  err2/eps^2={errs['order 2'][-1] / eps**2:.2f}  |P_exact - P_spec| = {same:.0e}"
                    + f"  N_A->2N_A {dA:.0e} N_B->2N_B {dB:.0e} ref n={ref.n} change {ref.change:.0e}")
            if fine and eps == min(E):
                r9 = solve_string(L, Ld, P, a, b, t, xi, tol=1e-9)
                line += f" |ref(1e-7)-ref(1e-9)|={float(np.max(np.abs(r9.u - ref.u))):.1e}"
            print(line + f" [{time.perf_counter() - t0:.1f} s]", flush=True)
        slopes = {k: float(np.polyfit(np.log(E), np.log(e), 1)[0]) for k, e in errs.items()}
        i1 = list(E).index(0.01) if 0.01 in E else -1
        print("  slopes: " + ", ".join(f"{k} {s:.3f}" for k, s in slopes.items())
              + f"; err2/err1 at eps = {E[i1]}: {errs['order 2'][i1] / errs['order 1'][i1]:.4f}")
        out[d] = (errs, slopes)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="eps = 0.04, 0.02, 0.01; tongue at 0.02, 0.01")
    ap.add_argument("--records", default=None, help="pickle of the derived records (read if present, else written)")
    ap.add_argument("--sweep-only", action="store_true")
    ap.add_argument("--tongue-only", action="store_true")
    ns = ap.parse_args()
    h, dt = load_records(ns.records)
    print(f"records: derive {dt:.1f} s")
    if not ns.tongue_only:
        sweep(h, EPS[:3] if ns.quick else EPS, fine=not ns.quick)
    if not ns.sweep_only:
        tongue_table(h, (0.02, 0.01) if ns.quick else (0.02, 0.01, 0.005))


if __name__ == "__main__":
    main()
