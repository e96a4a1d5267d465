r"""Exact solution of infinite linear three-term chains of amplitude equations.

A resonance that couples every mode ``k`` to its neighbours gives the infinite system

.. math::
    \frac{dA_k}{d\tau} = p(k,\tau) A_{k+1} + q(k,\tau) A_{k-1} + r(k) A_k,\qquad k = 1, 2, \dots,
    \quad A_0 \equiv 0,

with ``p, q, r`` closed-form expressions in a symbolic integer ``k`` (and parameters).  This module turns
them, with no knowledge of where they came from, into a closed-form solution of the *infinite* system:

1. **Gauge.**  ``p = p_0(k) e^{\lambda_p\tau}``, ``q = q_0(k) e^{\lambda_q\tau}`` (detuning phases).  If
   ``\lambda_p + \lambda_q = 0`` the substitution ``A_k = e^{\phi k\tau} B_k``, ``\phi = -\lambda_p``, makes the
   chain autonomous, with diagonal ``r - \phi k``.
2. **Normal form.**  ``p, q, r`` must be polynomials of degree ``\le 1`` in ``k``.  The half-chain is closed
   at ``k = 1`` when ``p(0) = 0`` (nothing flows into ``k = 0``) or ``q(1) = 0``; in the second case the
   rescaling ``A_k = c_k B_k``, ``c_k = \Gamma(1+s)\Gamma(k)/\Gamma(k+s)``, ``s = p(0)/p_1``, gives
   ``\hat p(k) = p_1 k`` and ``\hat q(k) = q(k) c_{k-1}/c_k``, again linear.  Write
   ``\hat p = p_1 k``, ``\hat q = q_1 k + q_0``, ``\hat r = r_1 k + r_0``.
3. **Generating function.**  ``F(z,\tau) = \sum_{k\ge1} B_k z^{k-1}`` satisfies the first-order PDE
   ``F_\tau = a(z) F_z + b(z) F`` with ``a = p_1 + r_1 z + q_1 z^2`` and
   ``b = r_1 + r_0 + (2q_1 + q_0) z`` (checked term by term on ``z^{m-1}`` for symbolic ``m``).
4. **Characteristics.**  ``dw/d\tau = a(w)`` is a Riccati equation, linearised by ``w = X/Y``,
   ``(X, Y)' = N (X, Y)`` with ``N = [[r_1/2, p_1], [-q_1, -r_1/2]]``.  Since ``N^2 = \lambda^2 I``,
   ``e^{\tau N} = \cosh(\lambda\tau) I + \lambda^{-1}\sinh(\lambda\tau) N =: [[A, B], [C, D]]`` and the flow is
   the Möbius map ``\Phi_\tau(z) = (Az + B)/(Cz + D)``, with
   ``\lambda^2 = r_1^2/4 - p_1 q_1 = \Delta/4``, ``\Delta`` the discriminant of ``a``.  The solution is
   ``F(z,\tau) = e^{\kappa\tau} (Cz + D)^{-\nu} F(\Phi_\tau(z), 0)``,
   ``\nu = (2q_1 + q_0)/q_1``, ``\kappa = r_0 - q_0 r_1/(2 q_1)``.
5. **Kernel.**  Expanding in ``z`` gives ``B_k(\tau) = \sum_j \hat K_{kj}(\tau) B_j(0)``, a finite sum
   ``\hat K_{kj} = e^{\kappa\tau}\sum_{m} \binom{j-1}{m} A^m B^{j-1-m} D^{-e} (-1)^n (e)_n/n!\,(C/D)^n``,
   ``n = k-1-m``, ``e = j-1+\nu``.
6. **The dichotomy.**  ``\alpha = i r_1/\sqrt{-p_1 q_1}`` (invariant under gauge and rescaling) gives
   ``\lambda^2 = -p_1 q_1 (1 - \alpha^2/4)``.  For a conservative chain (``-p_1 q_1 > 0``, ``\alpha`` real):
   ``|\alpha| < 2`` — hyperbolic Möbius flow, two fixed points on the unit circle; the characteristics
   pile up at the attracting one, and the energy spreads to modes ``k \sim e^{2\lambda\tau}``;
   ``|\alpha| > 2`` — elliptic flow, periodic with period ``2\pi/|\lambda|``: energy stays bounded and
   returns; ``|\alpha| = 2`` — parabolic, algebraic spreading.
7. **Conserved quantity.**  ``\sum_k w_k |B_k|^2`` is conserved when ``\mathrm{Re}\, r = 0`` and
   ``w_k p(k) = -\overline{w_{k+1} q(k+1)}`` with real ``w_k``: ``w_{k+1}/w_k = -p(k)/\overline{q(k+1)}``
   must be real (parameters are taken real).

8.  **The mode sum.**  When ``k c_k = 1`` (then ``\nu = 2``; the string's chain), the generating sum of the
   amplitudes is closed: ``\sum_k A_k \zeta^k = e^{\kappa\tau}[S_0(\Phi_\tau(z)) - S_0(B/D)]``,
   ``z = e^{\phi\tau}\zeta``, ``S_0(\zeta) = \sum_j A_j(0)\zeta^j`` (:meth:`ChainSolution.mode_sum_formula`), so a
   field ``\sum_k A_k e^{ik\psi}\sin k\theta`` is two polynomial evaluations at Möbius images of points of
   the unit circle, whatever number of modes the solution occupies.

Galerkin truncation replaces the infinite chain by ``k \le N``: it conserves the same quantity, but
reflects at ``N`` what the exact solution carries to ever higher modes (see
:mod:`perturb.continuum.chain_numeric`).
"""

from __future__ import annotations

from dataclasses import field

import sympy as sp

from ..core.frozen import record
from ..core.linear import exp_flow
from ..errors import NoClosedFormError, UnsupportedError
from ..ir import Block
from ..ir.field import ChainBlock, ChainNumbers
from ..log import Derivation

__all__ = ["ChainSolution", "chain_block", "chain_data", "chain_exprs", "solve_chain", "solve_stepped_chain"]

_A = sp.Function("A")
_B = sp.Function("B")


def _opposite_phases(p: sp.Expr, q: sp.Expr, r: sp.Expr, tau: sp.Symbol, k: sp.Symbol
                     ) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """``(p0, q0, r0, lp)`` with ``p = p0 e^{lp tau}``, ``q = q0 e^{-lp tau}``, ``r = r0``: the chain's slow
    phases, refused by name unless r has none and those of p and q are opposite (so a gauge removes them)."""
    p0, lp = _exp_rate(p, tau, k, "p")
    q0, lq = _exp_rate(q, tau, k, "q")
    r0e, lr = _exp_rate(r, tau, k, "r")
    if lr != 0:
        raise NoClosedFormError(f"diagonal chain coefficient r = {r} depends on tau", where="chain")
    if sp.simplify(lp + lq) != 0:
        raise NoClosedFormError(
            f"the phases of p (rate {lp}) and q (rate {lq}) are not opposite: no gauge makes the chain autonomous",
            where="chain")
    return p0, q0, r0e, lp


def _exp_rate(expr: sp.Expr, tau: sp.Symbol, k: sp.Symbol, what: str) -> tuple[sp.Expr, sp.Expr]:
    """Split ``expr = c(k) * exp(rate * tau)``; ``rate`` independent of ``k`` and ``tau``."""
    expr = sp.sympify(expr)
    if not expr.has(tau):
        return expr, sp.Integer(0)
    if expr == 0:
        return expr, sp.Integer(0)
    rate = sp.simplify(sp.diff(expr, tau) / expr)
    if rate.has(tau) or rate.has(k):
        raise NoClosedFormError(
            f"chain coefficient {what} = {expr} depends on the slow time other than through one factor "
            "exp(rate*tau) with a mode-independent rate",
            hint="only detuning phases exp(i*delta*tau) can be gauged away", where="chain")
    coeff = sp.simplify(expr * sp.exp(-rate * tau))
    if coeff.has(tau):
        raise NoClosedFormError(f"chain coefficient {what} = {expr}: could not separate exp(rate*tau)",
                                where="chain")
    return coeff, rate


def _linear(expr: sp.Expr, k: sp.Symbol, what: str) -> tuple[sp.Expr, sp.Expr]:
    """``(c1, c0)`` with ``expr = c1*k + c0``; UnsupportedError if not of degree <= 1 in ``k``."""
    e = sp.expand(sp.simplify(expr))
    try:
        poly = sp.Poly(e, k)
    except sp.PolynomialError:
        poly = None
    if poly is None or poly.degree() > 1 or any(c.has(k) for c in poly.all_coeffs()):
        raise UnsupportedError(
            f"chain coefficient {what} = {expr} is not a polynomial of degree <= 1 in {k}",
            hint="the generating-function method needs p, q, r linear in the mode index", where="chain")
    c1 = poly.coeff_monomial(k)
    c0 = poly.coeff_monomial(1)
    return sp.simplify(c1), sp.simplify(c0)


def _realify_params(exprs: list[sp.Expr], k: sp.Symbol) -> tuple[list[sp.Expr], dict]:
    """Replace parameters of unknown reality by real dummies (parameters are physical, real)."""
    free = sorted(set().union(*[sp.sympify(e).free_symbols for e in exprs]) - {k}, key=sp.default_sort_key)
    rep = {s: sp.Dummy(s.name, real=True) for s in free if s.is_real is None}
    back = {v: s for s, v in rep.items()}
    return [sp.sympify(e).xreplace(rep) for e in exprs], back


@record
class ChainSolution:
    """Closed-form solution of ``dA_k/dtau = p A_{k+1} + q A_{k-1} + r A_k`` (see the module docstring).

    Attributes (all SymPy, exact):
    ``k, tau, z`` symbols; ``p, q, r`` the coefficients given; ``gauge`` ``phi`` (``A_k = e^{phi k tau}
    c_k B_k``); ``shift`` ``s`` of the rescaling (``None`` when ``p(0) = 0``); ``scale`` ``c_k``;
    ``p_hat, q_hat, r_hat`` the normal-form chain for ``B_k``; ``a, b`` the PDE coefficients;
    ``N`` the 2×2 generator; ``lam2`` = ``lambda^2``; ``discriminant`` of ``a``; ``mobius`` the matrix
    ``[[A, B], [C, D]](tau)``; ``kappa, nu``; ``alpha``, ``alpha_squared``; ``weights`` ``w_k`` (or
    ``None``) and ``conserved`` ``sum_k w_k |A_k|^2`` (or ``None``), with ``conserved_reason`` if none;
    ``derivation`` the log of what was done; ``mode_sum``: the generating sum has the closed form of
    :meth:`mode_sum_formula` (``k c_k = 1`` and ``nu = 2``).
    """

    k: sp.Symbol
    tau: sp.Symbol
    z: sp.Symbol
    p: sp.Expr
    q: sp.Expr
    r: sp.Expr
    gauge: sp.Expr
    shift: sp.Expr | None
    scale: sp.Expr
    p_hat: sp.Expr
    q_hat: sp.Expr
    r_hat: sp.Expr
    a: sp.Expr
    b: sp.Expr
    N: sp.Matrix
    lam2: sp.Expr
    discriminant: sp.Expr
    mobius: sp.Matrix
    kappa: sp.Expr
    nu: sp.Expr
    alpha: sp.Expr
    alpha_squared: sp.Expr
    weights: sp.Expr | None
    conserved: sp.Expr | None
    conserved_reason: str
    derivation: Derivation = field(compare=False)
    mode_sum: bool = False

    @property
    def params(self) -> tuple[sp.Symbol, ...]:
        """Free parameters of the chain, sorted."""
        free = set().union(*[sp.sympify(e).free_symbols for e in (self.p, self.q, self.r)])
        return tuple(sorted(free - {self.k, self.tau}, key=sp.default_sort_key))

    def generating_function(self, initial: sp.Expr) -> sp.Expr:
        """``F(z, tau)`` for the initial generating function ``initial(z) = sum_k B_k(0) z^(k-1)``."""
        A, B, C, D = self.mobius
        w = (A * self.z + B) / (C * self.z + D)
        f0 = sp.sympify(initial).subs(self.z, w)
        return sp.exp(self.kappa * self.tau) * (C * self.z + D) ** (-self.nu) * f0

    def kernel(self, k: sp.Expr, j: sp.Expr) -> sp.Expr:
        """``K_kj(tau)``: ``A_k(tau) = sum_j K_kj(tau) A_j(0)`` (a finite sum; see the module docstring)."""
        A, B, C, D = self.mobius
        m = sp.Dummy("m", integer=True, nonnegative=True)
        n = k - 1 - m
        e = j - 1 + self.nu
        term = (sp.binomial(j - 1, m) * A**m * B ** (j - 1 - m) * D ** (-e)
                * (-1) ** n * sp.RisingFactorial(e, n) / sp.factorial(n) * (C / D) ** n)
        hat = sp.exp(self.kappa * self.tau) * sp.Sum(term, (m, 0, sp.Min(j - 1, k - 1)))
        ck = self.scale.subs(self.k, k)
        cj = self.scale.subs(self.k, j)
        return sp.exp(self.gauge * k * self.tau) * ck / cj * hat

    def mode_sum_formula(self, zeta: sp.Symbol, initial_sum: sp.Expr) -> sp.Expr:
        r"""``S(zeta, tau) = sum_k A_k(tau) zeta^k`` in closed form (only when ``mode_sum``):
        ``e^{kappa tau} [S_0(Phi_tau(e^{phi tau} zeta)) - S_0(B/D)]`` for the initial generating sum
        ``initial_sum(zeta) = S_0(zeta) = sum_j A_j(0) zeta^j`` (a polynomial for data in finitely many
        modes), ``Phi_tau(z) = (Az + B)/(Cz + D)``.

        Why: with ``z = e^{phi tau} zeta``, ``sum_k A_k zeta^k = sum_k c_k B_k z^k = int_0^z F`` because
        ``k c_k = 1``; with ``nu = 2`` and ``det e^{tau N} = 1``, ``F(z) dz = e^{kappa tau} F(Phi(z), 0) dPhi``,
        and ``int F(w, 0) dw = S_0(w)`` since ``B_j(0) = j A_j(0)``.  Valid where the series converges,
        ``|C z| < |D|``.
        """
        if not self.mode_sum:
            raise NoClosedFormError("the mode sum has no closed form for this chain (needs k c_k = 1 and nu = 2)",
                                    where="chain")
        A, B, C, D = self.mobius
        z = sp.exp(self.gauge * self.tau) * zeta
        s0 = sp.Lambda(zeta, initial_sum)
        return sp.exp(self.kappa * self.tau) * (s0((A * z + B) / (C * z + D)) - s0(B / D))

    def alpha_band(self) -> tuple[sp.Expr, sp.Expr] | None:
        """The interval of ``alpha`` in which the flow is hyperbolic (energy spreads over all modes).

        ``N = [[r_1/2, p_1], [-q_1, -r_1/2]]`` (the normal-form chain's Möbius generator) has
        ``lambda^2 = -det N = r_1^2/4 - p_1 q_1``; writing ``r_1`` through ``alpha = i r_1/sqrt(-p_1 q_1)``
        and solving ``lambda^2 = 0`` for ``alpha`` gives the band's edges.  ``None`` when alpha is undefined.
        """
        if self.alpha is sp.zoo:
            return None
        k, A = self.k, sp.Dummy("alpha")
        p1, q1 = sp.diff(self.p_hat, k), sp.diff(self.q_hat, k)
        r1 = -sp.I * A * sp.sqrt(-p1 * q1)
        lam2 = -sp.Matrix([[r1 / 2, p1], [-q1, -r1 / 2]]).det()
        edges = sorted(sp.solve(sp.expand(lam2), A), key=sp.default_sort_key)
        if len(edges) != 2 or not all(e.is_real for e in edges):
            return None
        low, high = sorted(edges, key=float)
        return low, high

    def regime(self, values: dict) -> str:
        """``"hyperbolic"`` (spreading), ``"elliptic"`` (bounded), ``"parabolic"`` or ``"complex"``
        for numeric parameter ``values`` (by the sign of ``lambda^2``)."""
        lam2 = complex(self.lam2.subs(values))
        if abs(lam2.imag) > 1e-14 * max(1.0, abs(lam2)):
            return "complex"
        if abs(lam2.real) <= 1e-14:
            return "parabolic"
        return "hyperbolic" if lam2.real > 0 else "elliptic"

    def verify(self) -> bool:
        """Exact check that the closed form solves the chain (raises AssertionError otherwise).

        (i) ``(a d/dz + b) z^(m-1)`` reproduces the chain for symbolic ``m`` and ``p_hat(0) = 0``;
        (ii) ``N^2 = lambda^2 I`` so ``e^{tau N} = cosh I + sinh/lambda N`` solves ``M' = N M``, ``M(0)=I``;
        (iii) ``Phi_tau - a Phi_z = 0`` and ``E_tau - a E_z - b E = 0`` for ``E = e^{kappa tau}(Cz+D)^-nu``,
        as polynomial identities modulo ``cosh^2 - lambda^2 S^2 = 1`` (``S = sinh(lambda tau)/lambda``);
        (iv) the rescaling maps the chain for ``A`` onto the chain for ``B``.
        """
        k, z = self.k, self.z
        m = sp.Dummy("m", integer=True)
        lhs = sp.expand(self.a * sp.diff(z ** (m - 1), z) + self.b * z ** (m - 1))
        rhs = (self.p_hat.subs(k, m - 1) * z ** (m - 2) + self.r_hat.subs(k, m) * z ** (m - 1)
               + self.q_hat.subs(k, m + 1) * z**m)
        assert sp.simplify(sp.powsimp(sp.expand(lhs - rhs) / z ** (m - 2), force=True)) == 0
        assert sp.simplify(self.p_hat.subs(k, 0)) == 0
        N, lam2 = self.N, self.lam2
        assert sp.simplify(N * N - lam2 * sp.eye(2)) == sp.zeros(2, 2)
        ch, S = sp.symbols("ch S")
        M = ch * sp.eye(2) + S * N
        dM = lam2 * S * sp.eye(2) + ch * N
        assert sp.expand(dM - N * M - S * (lam2 * sp.eye(2) - N * N)) == sp.zeros(2, 2)
        A, B, C, D = M
        dA, dB, dC, dD = dM
        rel = ch**2 - lam2 * S**2 - 1

        def reduced(expr: sp.Expr) -> sp.Expr:
            return sp.simplify(sp.rem(sp.expand(expr), rel, ch))

        det = A * D - B * C
        assert reduced(det - 1) == 0
        flow = (dA * z + dB) * (C * z + D) - (A * z + B) * (dC * z + dD) - self.a * det
        assert reduced(flow) == 0
        weight = self.kappa * (C * z + D) - self.nu * (dC * z + dD) + self.a * self.nu * C - self.b * (C * z + D)
        assert reduced(weight) == 0
        c = self.scale
        ptil = sp.simplify(self.p_hat * sp.expand_func(c / c.subs(k, k + 1)))
        qtil = sp.simplify(self.q_hat * sp.expand_func(c / c.subs(k, k - 1)))
        p0, _ = _exp_rate(self.p, self.tau, k, "p")
        q0, _ = _exp_rate(self.q, self.tau, k, "q")
        assert sp.simplify(sp.gammasimp(ptil - p0)) == 0
        assert sp.simplify(sp.gammasimp(qtil - q0)) == 0 or sp.simplify(q0.subs(k, 1)) == 0
        if self.mode_sum:
            # (v) the closed mode sum: d/dz S_0(Phi(z)) = S_0'(Phi) det/(Cz + D)^2 with det = 1 (checked above)
            # equals F(Phi(z), 0) (Cz + D)^-nu exactly when nu = 2, and sum_k c_k B_k z^k = int F needs k c_k = 1
            dphi = sp.diff((A * z + B) / (C * z + D), z) - det / (C * z + D) ** 2
            assert sp.simplify(dphi) == 0 and sp.simplify(self.nu - 2) == 0
            assert sp.simplify(sp.gammasimp(k * self.scale)) == 1
        return True


def solve_chain(p: sp.Expr, q: sp.Expr, r: sp.Expr, k: sp.Symbol, tau: sp.Symbol, *,
                derivation: Derivation | None = None) -> ChainSolution:
    r"""Solve ``dA_k/dtau = p A_{k+1} + q A_{k-1} + r A_k`` (``k >= 1``, ``A_0 = 0``) exactly.

    ``p, q, r``: SymPy expressions in the integer symbol ``k``, the slow time ``tau`` and parameters;
    ``p, q`` may carry one factor ``exp(rate*tau)`` each (rates opposite), ``r`` none; after the gauge
    they must be polynomials of degree <= 1 in ``k`` with ``p(0) = 0`` or ``q(1) = 0``.  Raises
    :class:`~perturb.errors.UnsupportedError` / :class:`~perturb.errors.NoClosedFormError` otherwise.
    Appends its steps to ``derivation`` (a new log if ``None``).
    """
    log = derivation if derivation is not None else Derivation("Infinite chain")
    p, q, r = (sp.sympify(e) for e in (p, q, r))
    z = sp.Symbol("z")

    def Ak(kk: sp.Expr) -> sp.Expr:
        return _A(kk, tau)

    log.add("The infinite chain",
            r"The solvability conditions couple every mode to its neighbours; the amplitude equations form "
            r"an infinite chain $dA_k/d\tau = p(k) A_{k+1} + q(k) A_{k-1} + r(k) A_k$, solved here exactly (not "
            r"truncated), with $A_0 \equiv 0$.",
            sp.Eq(sp.Derivative(Ak(k), tau), p * Ak(k + 1) + q * Ak(k - 1) + r * Ak(k)))
    p0, q0, r0e, lp = _opposite_phases(p, q, r, tau, k)
    phi = sp.simplify(-lp)
    rt = sp.expand(r0e - phi * k)
    if phi != 0:
        log.add("Gauge transformation",
                r"The substitution $A_k = e^{\phi k \tau} B_k$ removes the slow phases of the couplings and "
                r"moves them into the diagonal term, which becomes linear in $k$; $p$, $q$, $r$ denote the "
                r"coefficients of $B_{k+1}$, $B_{k-1}$, $B_k$ from here on, $p(k) = p_1 k + p_c$, $r(k) = r_1 k + r_c$.",
                sp.Eq(Ak(k), sp.exp(phi * k * tau) * _B(k, tau)),
                sp.Eq(sp.Derivative(_B(k, tau), tau), p0 * _B(k + 1, tau) + q0 * _B(k - 1, tau) + rt * _B(k, tau)))
    p1, pc = _linear(p0, k, "p")
    _linear(q0, k, "q")  # q must be linear in k too
    r1, rc = _linear(rt, k, "r")
    if sp.simplify(pc) == 0:
        shift, scale = None, sp.Integer(1)
        ph, qh = p0, q0
    elif sp.simplify(q0.subs(k, 1)) == 0 and p1 != 0:
        shift = sp.simplify(pc / p1)
        if shift.is_integer and shift.is_negative:
            raise NoClosedFormError(f"p(k) = {p0} vanishes at k = {-shift} >= 1: the chain splits there",
                                    hint="solve the finite chain below that mode as a matrix system",
                                    where="chain")
        scale = sp.gammasimp(sp.gamma(1 + shift) * sp.gamma(k) / sp.gamma(k + shift))
        ph = sp.expand(p1 * k)
        qh = sp.expand(sp.cancel(sp.factor(q0) * (k - 1 + shift) / (k - 1)))  # c_(k-1)/c_k
        log.add("Rescaling to a closed half-chain",
                r"Since $p(0) \neq 0$ but $q(1) = 0$, the rescaling $B_k = c_k C_k$ makes nothing flow into "
                r"$k = 0$ while keeping the coefficients linear in $k$:",
                sp.Eq(sp.Symbol("c_k"), scale), sp.Eq(sp.Symbol(r"\hat{p}(k)"), ph),
                sp.Eq(sp.Symbol(r"\hat{q}(k)"), qh))
    else:
        raise NoClosedFormError(
            f"the half-chain is not closed at k = 1: p(0) = {p0.subs(k, 0)} and q(1) = {q0.subs(k, 1)} are both nonzero",
            hint="the generating function then carries a boundary term A_1(tau); not supported", where="chain")
    qh1, qh0 = _linear(qh, k, "q_hat")
    ph1 = p1
    rh = rt
    if qh1 == 0 and qh0 != 0:
        raise UnsupportedError(f"q_hat(k) = {qh} is a nonzero constant: the characteristic flow is affine and "
                               "the weight factor is not implemented", where="chain")
    a = sp.expand(ph1 + r1 * z + qh1 * z**2)
    b = sp.expand(r1 + rc + (2 * qh1 + qh0) * z)
    F = sp.Function("F")
    log.add("Generating function",
            r"With $F(z,\tau) = \sum_{k \ge 1} B_k(\tau) z^{k-1}$ the chain becomes one first-order linear PDE "
            r"(multiply the $k$-th equation by $z^{k-1}$ and sum; $\hat p(0) = 0$ closes it at $k = 1$), "
            r"$\partial_\tau F = a(z)\,\partial_z F + b(z) F$ with $a(z) = p_1 + r_1 z + \hat q_1 z^2$ "
            r"($p_1$, $r_1$, $\hat q_1$ the coefficients of $k$ in $\hat p$, $r$, $\hat q$):",
            sp.Eq(sp.Derivative(F(z, tau), tau), a * sp.Derivative(F(z, tau), z) + b * F(z, tau)))
    N = sp.Matrix([[r1 / 2, ph1], [-qh1, -r1 / 2]])
    lam2 = sp.simplify(r1**2 / 4 - ph1 * qh1)
    disc = sp.simplify(sp.discriminant(a, z)) if qh1 != 0 else sp.simplify(r1**2)
    # e^{tau N} by Cayley-Hamilton (N has trace 0, N^2 = lambda^2 I): the shared perturb.core.linear;
    # each entry of the flow over one denominator: exact and cheap (simplify cost ~1 s per chain)
    M = exp_flow(N, tau, lam2=lam2).matrix.applyfunc(sp.together)
    if qh1 != 0:
        nu = sp.simplify((2 * qh1 + qh0) / qh1)
        kappa = sp.simplify(rc - qh0 * r1 / (2 * qh1))
    else:
        nu, kappa = sp.Integer(0), sp.simplify(r1 + rc)
    w = sp.Symbol("w")
    log.add("Characteristics",
            r"Along $dw/d\tau = a(w)$ (a Riccati equation, linearised by $w = X/Y$) the solution is transported; "
            r"the flow is the Möbius map $\Phi_\tau(z) = (Az+B)/(Cz+D)$ with $\begin{pmatrix} A & B \\ C & D \end{pmatrix} "
            r"= e^{\tau N}$, and $F(z,\tau) = e^{\kappa\tau}(Cz + D)^{-\nu} F(\Phi_\tau(z), 0)$ with constants "
            r"$\kappa$, $\nu$ fixed by $b(z)$:",
            sp.Eq(sp.Derivative(w, tau), a.subs(z, w)), sp.Eq(sp.Symbol("N"), N, evaluate=False),
            sp.Eq(sp.Symbol(r"\lambda^{2}"), lam2),
            sp.Eq(F(z, tau), sp.exp(kappa * tau) * (sp.Symbol("C") * z + sp.Symbol("D")) ** (-nu)
                  * F((sp.Symbol("A") * z + sp.Symbol("B")) / (sp.Symbol("C") * z + sp.Symbol("D")), 0)))
    if ph1 != 0 and qh1 != 0:
        alpha = sp.simplify(sp.I * r1 / sp.sqrt(-ph1 * qh1))
        alpha2 = sp.simplify(r1**2 / (ph1 * qh1))
    else:
        alpha, alpha2 = sp.zoo, sp.zoo
    log.add("The parameter that decides",
            r"The discriminant of $a(z)$ is $\Delta = r_1^2 - 4 p_1 \hat q_1 = 4\lambda^2 = -4p_1\hat q_1(1 - \alpha^2/4)$ "
            r"with $\alpha = i r_1/\sqrt{-p_1 \hat q_1}$.  For $|\alpha| < 2$ the flow is hyperbolic (fixed points on the unit "
            r"circle, energy spreads to modes $k \sim e^{2\lambda\tau}$); for $|\alpha| > 2$ it is elliptic "
            r"(periodic, bounded energy); $|\alpha| = 2$ is parabolic.",
            sp.Eq(sp.Symbol(r"\Delta"), disc), sp.Eq(sp.Symbol(r"\alpha"), alpha))
    weights, conserved, reason = _conserved(p0, q0, rt, phi, k, tau, log)
    mode_sum = bool(sp.simplify(sp.gammasimp(k * scale)) == 1 and sp.simplify(nu - 2) == 0)
    if mode_sum:
        zeta, S0 = sp.Symbol("zeta"), sp.Function("S_0")
        Am, Bm, Cm, Dm = sp.symbols("A B C D")
        zz = sp.exp(phi * tau) * zeta
        log.add("The mode sum in closed form",
                r"Here $k c_k = 1$ and $\nu = 2$, so with $z = e^{\phi\tau}\zeta$ the generating sum of the "
                r"amplitudes is an integral of $F$, $\sum_k A_k \zeta^k = \int_0^z F\,dz'$, and since "
                r"$\det e^{\tau N} = 1$ gives $F\,dz = e^{\kappa\tau} F(\Phi_\tau(z), 0)\,d\Phi_\tau$, it is the "
                r"initial sum $S_0(\zeta) = \sum_j A_j(0)\zeta^j$ (a polynomial for data in finitely many modes) "
                r"carried by the Möbius flow: every mode of the exact solution in one formula, valid where "
                r"$|Cz| < |D|$ (the disc of convergence).",
                sp.Eq(sp.Sum(Ak(k) * zeta**k, (k, 1, sp.oo)),
                      sp.exp(kappa * tau) * (S0((Am * zz + Bm) / (Cm * zz + Dm)) - S0(Bm / Dm))))
    return ChainSolution(k=k, tau=tau, z=z, p=p, q=q, r=r, gauge=phi, shift=shift, scale=scale,
                         p_hat=ph, q_hat=qh, r_hat=rh, a=a, b=b, N=N, lam2=lam2, discriminant=disc,
                         mobius=M, kappa=kappa, nu=nu, alpha=alpha, alpha_squared=alpha2, weights=weights,
                         conserved=conserved, conserved_reason=reason, derivation=log, mode_sum=mode_sum)


def _conserved(p0: sp.Expr, q0: sp.Expr, rt: sp.Expr, phi: sp.Expr, k: sp.Symbol, tau: sp.Symbol,
               log: Derivation) -> tuple[sp.Expr | None, sp.Expr | None, str]:
    r"""Weights ``w_k`` with ``d/dtau sum w_k |B_k|^2 = 0`` (module docstring, item 7), or a reason."""
    (pr, qr, rr), back = _realify_params([p0, q0, rt], k)
    kr = sp.Dummy("k", integer=True, positive=True)
    pr, qr, rr = (e.subs(k, kr) for e in (pr, qr, rr))
    if sp.simplify(sp.re(rr)) != 0:
        return None, None, f"Re r(k) = {sp.simplify(sp.re(rr)).xreplace(back).subs(kr, k)} is not zero"
    ratio = sp.simplify(-pr / sp.conjugate(qr.subs(kr, kr + 1)))
    if sp.simplify(sp.im(ratio)) != 0:
        return None, None, f"w_(k+1)/w_k = {ratio.xreplace(back).subs(kr, k)} is not real"
    j = sp.Dummy("j", integer=True, positive=True)
    wk = sp.simplify(sp.gammasimp(sp.product(ratio.subs(kr, j), (j, 1, kr - 1))))
    check = sp.simplify(sp.expand_func(sp.gammasimp(wk.subs(kr, kr + 1) / wk)) - ratio)
    if check != 0:
        return None, None, f"weight recursion could not be closed (residual {check})"
    wk = wk.xreplace(back).subs(kr, k)
    mag = sp.Abs(sp.exp(-phi * k * tau) * _A(k, tau)) ** 2
    conserved = sp.Sum(wk * mag, (k, 1, sp.oo))
    log.add("Conserved quantity",
            r"With $\mathrm{Re}\,r = 0$ and real weights obeying $w_k p(k) = -\overline{w_{k+1} q(k+1)}$ the terms of "
            r"$\frac{d}{d\tau}\sum_k w_k |B_k|^2$ cancel in pairs, so the chain conserves",
            sp.Eq(sp.Symbol("w_k"), wk), sp.Eq(sp.Symbol("E"), conserved))
    return wk, conserved, ""


def chain_data(sol: ChainSolution, *, max_fft: int = 2**22) -> dict:
    """The data keys of the numerical evaluation (``perturb/templates/chain.j2``, macro ``chain_columns``):
    ``N, lam2, kappa, nu, nu_integer, gauge, shift, rescaled, max_fft``."""
    shift = sol.shift if sol.shift is not None else sp.Integer(0)
    return {"N": tuple(sol.N), "lam2": sol.lam2, "kappa": sol.kappa, "nu": sol.nu,
            "nu_integer": int(bool(sp.sympify(sol.nu).is_integer)), "gauge": sol.gauge, "shift": shift,
            "rescaled": int(sol.shift is not None), "max_fft": int(max_fft)}


def chain_exprs(data: dict) -> tuple:
    """The SymPy expressions of :func:`chain_data` (for the parameter detection of code generation)."""
    return tuple(data["N"]) + (data["lam2"], data["kappa"], data["nu"], data["gauge"], data["shift"])


def chain_block(sol: ChainSolution, name: str, doc: str, *, max_fft: int = 2**22) -> Block:
    """The IR block (:class:`perturb.ir.field.ChainBlock`, ``perturb/templates/chain.j2``) of the generated function
    ``name(tau, a, modes=None, *, eps, <params>)`` returning the exact ``A_k(tau)``."""
    return ChainBlock(name, doc, chain=ChainNumbers.of(sol, max_fft), tau=sol.tau, k=sol.k)


def solve_stepped_chain(p: sp.Expr, q: sp.Expr, r: sp.Expr, k: sp.Symbol, tau: sp.Symbol, step: int, *,
                        derivation: Derivation | None = None) -> dict[int, ChainSolution]:
    r"""Solve ``dA_k/dtau = p A_{k+step} + q A_{k-step} + r A_k`` (``A_k = 0`` for ``k <= 0``).

    The modes split into ``step`` independent residue classes ``k = step (m - 1) + rho``, ``rho = 1..step``,
    ``m = 1, 2, ...``; each is a three-term chain in ``m`` (coefficients still linear in ``m``) solved by
    :func:`solve_chain` with ``k`` replaced by the new index (the returned solutions use the symbol ``k``
    for ``m``).  Returns ``{rho: ChainSolution}``.  (Only for chains without conjugate couplings.)
    """
    if int(step) != step or step < 1:
        raise UnsupportedError(f"chain step must be a positive integer (got {step})", where="chain")
    log = derivation if derivation is not None else Derivation("Stepped chain")
    log.add("Residue classes",
            rf"Mode $k$ couples only to $k \pm {step}$: the chain splits into {step} independent chains "
            rf"$k = {step}(m-1) + \rho$, $\rho = 1, \dots, {step}$, each solved exactly.")
    out = {}
    for rho in range(1, int(step) + 1):
        sub = {k: int(step) * (k - 1) + rho}
        out[rho] = solve_chain(*(sp.expand(sp.sympify(e).subs(sub)) for e in (p, q, r)), k, tau,
                               derivation=log)
    return out


# ------------------------------------------------------------------------------ chains on the whole line
@record
class LineDefect:
    """A coupling of the extended chain that the stencil does not give: ``dB_site/dtau += coefficient *
    B_source`` (gauged and autonomous; indices on the whole line, ``B_{-n} = -conj(B_n)``)."""

    site: int
    source: int
    coefficient: sp.Expr


@record
class LineChainSolution:
    r"""Exact solution of ``dA_k/dtau = p A_{k+s} + q A_{k-s} + r A_k`` on the whole line ``k in Z`` with
    the reflection ``A_{-n} = -conj(A_n)`` (see :func:`solve_line_chain`).

    ``step`` = ``s``; ``gauge`` ``phi`` (``A_k = e^{phi k tau} B_k``); ``p0, q0, r0`` the autonomous
    coefficients of ``B``; ``zeta`` and the generating-function PDE ``S_tau = V(zeta) zeta S_zeta +
    W(zeta) S`` (``velocity`` = V, ``weight`` = W, a constant ``kappa`` when solved); ``z = zeta^s`` and
    the Riccati right-hand side ``a(z)``; ``N`` its traceless generator, ``lam2``, ``mobius`` =
    ``e^{tau N}``; ``alpha`` (as for the half-chain); ``defects``: the low-mode couplings outside the
    stencil (:class:`LineDefect`), each solved by Duhamel's principle at run time.
    """

    k: sp.Symbol
    tau: sp.Symbol
    step: int
    p: sp.Expr
    q: sp.Expr
    r: sp.Expr
    gauge: sp.Expr
    p0: sp.Expr
    q0: sp.Expr
    r0: sp.Expr
    zeta: sp.Symbol
    z: sp.Symbol
    velocity: sp.Expr
    weight: sp.Expr
    a: sp.Expr
    N: sp.Matrix
    lam2: sp.Expr
    mobius: sp.Matrix
    kappa: sp.Expr
    alpha: sp.Expr
    alpha_squared: sp.Expr
    defects: tuple[LineDefect, ...]
    derivation: Derivation = field(compare=False)

    @property
    def params(self) -> list[sp.Symbol]:
        free = set().union(*(sp.sympify(e).free_symbols for e in (self.p, self.q, self.r)))
        free |= set().union(set(), *(sp.sympify(d.coefficient).free_symbols for d in self.defects))
        return sorted(free - {self.k, self.tau}, key=sp.default_sort_key)

    def verify(self) -> bool:
        """Re-check the derivation: (i) the generating function's PDE term by term on ``zeta^m`` for
        symbolic ``m``; (ii) the reflection ``B_{-n} = -conj(B_n)`` maps the equation for ``k`` to that of
        ``-k``; (iii) ``e^{tau N}`` solves ``M' = N M``; (iv) ``z = zeta^s`` turns ``zeta V(zeta)`` into
        ``a(z)/(s z^{s-1})``."""
        k, tau, s, zeta = self.k, self.tau, self.step, self.zeta
        m = sp.Symbol("m", integer=True)
        lhs = self.velocity * zeta * sp.diff(zeta**m, zeta) + self.weight * zeta**m
        rhs = (self.p0.subs(k, m - s) * zeta ** (m - s) + self.q0.subs(k, m + s) * zeta ** (m + s)
               + self.r0.subs(k, m) * zeta**m)
        assert sp.simplify(sp.powsimp(sp.expand((lhs - rhs) / zeta**m), force=True)) == 0
        assert _reflection_residue(self.p0, self.q0, self.r0, k) == []
        M = self.mobius
        assert sp.simplify(sp.diff(M, tau) - self.N * M) == sp.zeros(2, 2)
        z = self.z
        assert sp.simplify(sp.expand(s * zeta**s * self.velocity - self.a.subs(z, zeta**s))) == 0
        return True


def _reflection_residue(p0: sp.Expr, q0: sp.Expr, r0: sp.Expr, k: sp.Symbol) -> list[str]:
    """What fails of ``p(-k) = conj q(k)``, ``q(-k) = conj p(k)``, ``r(-k) = conj r(k)`` (real
    parameters): the conditions under which ``B_{-n} = -conj(B_n)`` is kept by the chain on the line."""
    (pr, qr, rr), back = _realify_params([p0, q0, r0], k)
    kr = sp.Dummy("k", integer=True)
    pr, qr, rr = (e.subs(k, kr) for e in (pr, qr, rr))
    bad = []
    for name, lhs, rhs in (("p(-k) - conj(q(k))", pr.subs(kr, -kr), sp.conjugate(qr)),
                           ("q(-k) - conj(p(k))", qr.subs(kr, -kr), sp.conjugate(pr)),
                           ("r(-k) - conj(r(k))", rr.subs(kr, -kr), sp.conjugate(rr))):
        d = sp.simplify(sp.expand(lhs - rhs))
        if d != 0:
            bad.append(f"{name} = {d.xreplace(back).subs(kr, k)}")
    return bad


def line_defects(generic_rhs: sp.Expr, low: tuple[tuple[int, sp.Expr], ...], k: sp.Symbol, tau: sp.Symbol,
                 gauge: sp.Expr) -> tuple[LineDefect, ...]:
    r"""Compare each low mode's derived equation ``(kk, rhs)`` with the generic stencil continued to the
    whole line (``A_0 = 0``, ``A_{-n} = -conj(A_n)``).  Whatever differs is a :class:`LineDefect` on the
    extended index (a term ``c conj(A_n)`` is ``-c A_{-n}``), gauged by ``A_k = e^{phi k tau} B_k``; a
    difference that is not linear in single amplitudes or keeps a slow-time dependence is refused."""
    from .modes import A as Af
    from .modes import Abar as Abf

    out = []
    for kk, rhs in low:
        gen = generic_rhs.subs(k, kk)
        gen = gen.replace(lambda e: isinstance(e, sp.Function) and e.func == Af and e.args[0].is_Integer
                          and e.args[0] <= 0,
                          lambda e: -Abf(-e.args[0], tau) if e.args[0] != 0 else sp.Integer(0))
        diff = sp.expand(rhs - gen)
        if diff == 0:
            continue
        amps = sorted(diff.atoms(Af, Abf), key=sp.default_sort_key)
        rest = sp.expand(diff - sum(diff.coeff(x) * x for x in amps))
        if rest != 0 or any(sp.diff(diff, x).has(Af, Abf) for x in amps):
            raise NoClosedFormError(f"mode {kk}: the difference {diff} from the continued stencil is not linear "
                                    "in single amplitudes", where="chain")
        for x in amps:
            c = diff.coeff(x)
            n = int(x.args[0])
            src, cA = (n, c) if x.func == Af else (-n, -c)
            cB = sp.simplify(sp.powsimp(sp.expand(cA * sp.exp(gauge * (src - kk) * tau)), force=True))
            if cB.has(tau):
                raise NoClosedFormError(f"mode {kk}: the coupling {c}*{x} keeps a slow-time phase after the "
                                        "gauge (no autonomous chain on the line)", where="chain")
            if sp.simplify(cB) != 0:
                # and its mirror: dB_(-k) = -conj(dB_k) holds c-bar B_(-n) (parameters real)
                (cr,), back = _realify_params([cB], k)
                out += [LineDefect(int(kk), int(src), cB),
                        LineDefect(-int(kk), -int(src), sp.simplify(sp.conjugate(cr)).xreplace(back))]
    return tuple(sorted(out, key=lambda d: (d.site, d.source)))


def solve_line_chain(p: sp.Expr, q: sp.Expr, r: sp.Expr, k: sp.Symbol, tau: sp.Symbol, step: int, *,
                     low: tuple[tuple[int, sp.Expr], ...] = (),
                     derivation: Derivation | None = None) -> LineChainSolution:
    r"""Solve ``dA_k/dtau = p A_{k+s} + q A_{k-s} + r A_k`` for every mode, ``s = step``, on the whole line.

    With offsets ``+-s`` the low modes ``k < s`` couple to conjugate amplitudes (``k + k' = s``).  Since
    ``sin(-n pi xi) = -sin(n pi xi)``, ``A_{-n} = -conj(A_n)`` continues the amplitudes to ``k in Z``; when
    the chain keeps that reflection (``p(-k) = conj q(k)``, ``q(-k) = conj p(k)``, ``r(-k) = conj r(k)``,
    checked) and the low modes' equations ``low`` are the stencil continued (differences become
    :class:`LineDefect` s), every residue class is one chain on ``Z`` for free complex unknowns.  After
    the gauge ``A_k = e^{phi k tau} B_k`` its generating function ``S(zeta, tau) = sum_{k in Z} B_k zeta^k``
    (a Fourier series on ``|zeta| = 1``: no boundary, no closure condition) obeys

        S_tau = V(zeta) zeta S_zeta + W(zeta) S,   V = p_1 zeta^{-s} + r_1 + q_1 zeta^s,
        W = (p_c - s p_1) zeta^{-s} + r_c + (q_c + s q_1) zeta^s

    (``p = p_1 k + p_c`` etc.).  When ``W = kappa`` is constant it is a transport: ``S(zeta, tau) =
    e^{kappa tau} S(Psi_tau(zeta), 0)`` with ``Psi_tau`` the flow of ``zeta' = zeta V``; in ``z = zeta^s`` that
    flow is the Riccati equation ``z' = a(z) = s (p_1 + r_1 z + q_1 z^2)``, the Möbius map of ``e^{tau N}``,
    and ``Psi_tau(zeta) = Phi_tau(zeta^s)^{1/s}`` on the branch continuous from the identity.  Otherwise
    refused by name.  ``q(s) = 0`` is required (the site ``k = 0`` feeds no mode).
    """
    log = derivation if derivation is not None else Derivation("Chain on the line")
    s = int(step)
    if s != step or s < 1:
        raise UnsupportedError(f"chain step must be a positive integer (got {step})", where="chain")
    p, q, r = (sp.sympify(e) for e in (p, q, r))
    p0, q0, r0e, lp = _opposite_phases(p, q, r, tau, k)
    phi = sp.simplify(-lp / s)
    rt = sp.expand(r0e - phi * k)
    p1, pc = _linear(p0, k, "p")
    q1, qc = _linear(q0, k, "q")
    r1, rc = _linear(rt, k, "r")
    if sp.simplify(q0.subs(k, s)) != 0:
        raise NoClosedFormError(f"q(k) = {q0} does not vanish at k = {s}: the site k = 0 of the line would "
                                f"feed mode {s}, which the physical modes (k >= 1) do not have", where="chain")
    bad = _reflection_residue(p0, q0, rt, k)
    if bad:
        raise NoClosedFormError("the chain does not keep the reflection A_(-n) = -conj(A_n) on the line ("
                                + "; ".join(bad) + ")", where="chain")
    defects = line_defects(sp.expand(p * _A(k + s, tau) + q * _A(k - s, tau) + r * _A(k, tau)), low, k, tau, phi)
    zeta, z = sp.Symbol("zeta"), sp.Symbol("z")
    V = sp.expand(p1 * zeta ** (-s) + r1 + q1 * zeta**s)
    W = sp.expand((pc - s * p1) * zeta ** (-s) + rc + (qc + s * q1) * zeta**s)
    Sf = sp.Function("S")
    log.add("The chain on the whole line",
            rf"Offsets $\pm {s}$ couple the low modes $k < {s}$ to conjugate amplitudes.  Since "
            r"$\sin(-n\pi\xi) = -\sin(n\pi\xi)$, the continuation $A_{-n} = -\bar A_n$ (and $A_0 = 0$ for the "
            r"physical modes) writes those couplings as the same stencil at negative indices; the chain "
            r"keeps the reflection ($p(-k) = \overline{q(k)}$, $q(-k) = \overline{p(k)}$, "
            r"$r(-k) = \overline{r(k)}$, checked), so every residue class is one chain on $k \in \mathbb{Z}$ "
            r"for free complex unknowns, a bi-infinite chain, not a finite system.  With the gauge "
            r"$A_k = e^{\phi k\tau} B_k$:",
            sp.Eq(_A(k, tau), sp.exp(phi * k * tau) * _B(k, tau)),
            sp.Eq(sp.Derivative(_B(k, tau), tau),
                  p0 * _B(k + s, tau) + q0 * _B(k - s, tau) + rt * _B(k, tau)))
    if defects:
        log.add("Couplings outside the stencil",
                r"The equations of the low modes differ from the continued stencil by these couplings (in $B$, on "
                r"the extended index); they are solved exactly by Duhamel's principle: the transported "
                r"solution plus the transported history of these sources, a Volterra equation for the few "
                r"source amplitudes (solved at run time).",
                *[sp.Eq(sp.Symbol(rf"\Delta\dot B_{{{d.site}}}"), d.coefficient * _B(d.source, tau))
                  for d in defects], labels=tuple("mirror" if d.site < 0 else "" for d in defects))
    if sp.simplify(W.diff(zeta)) != 0:
        raise NoClosedFormError(f"the generating function on the line carries the weight W(zeta) = {W}, not a "
                                "constant: not implemented", where="chain",
                                hint="the transport solution needs p(k - s) = p_1 k and q(k + s) = q_1 k")
    kappa = sp.simplify(W)
    a = sp.expand(s * (p1 + r1 * z + q1 * z**2))
    N = sp.Matrix([[s * r1 / 2, s * p1], [-s * q1, -s * r1 / 2]])
    lam2 = sp.simplify(s**2 * (r1**2 / 4 - p1 * q1))
    M = exp_flow(N, tau, lam2=lam2).matrix.applyfunc(sp.together)
    Psi = sp.Symbol(r"\Psi_{\tau}(\zeta)")
    log.add("Generating function on the line",
            r"With $S(\zeta,\tau) = \sum_{k\in\mathbb{Z}} B_k(\tau)\zeta^k$ (a Fourier series on $|\zeta| = 1$: "
            r"no boundary term, no closure condition) the chain is one first-order PDE; its weight is the "
            r"constant $\kappa$, so it is a transport along $d\zeta/d\tau = \zeta V(\zeta)$, which in "
            rf"$z = \zeta^{{{s}}}$ is a Riccati equation, the Möbius flow of $e^{{\tau N}}$:",
            sp.Eq(sp.Derivative(Sf(zeta, tau), tau),
                  V * zeta * sp.Derivative(Sf(zeta, tau), zeta) + kappa * Sf(zeta, tau)),
            sp.Eq(sp.Derivative(z, tau), a), sp.Eq(sp.Symbol("N"), N, evaluate=False),
            sp.Eq(sp.Symbol(r"\lambda^{2}"), lam2),
            sp.Eq(Sf(zeta, tau), sp.exp(kappa * tau) * Sf(Psi, 0)),
            sp.Eq(Psi ** s, (sp.Symbol("A") * zeta**s + sp.Symbol("B"))
                  / (sp.Symbol("C") * zeta**s + sp.Symbol("D"))))
    if p1 != 0 and q1 != 0:
        alpha = sp.simplify(sp.I * r1 / sp.sqrt(-p1 * q1))
        alpha2 = sp.simplify(r1**2 / (p1 * q1))
    else:
        alpha, alpha2 = sp.zoo, sp.zoo
    theta = sp.Symbol("theta", real=True)
    rate = sp.simplify(sp.expand(V.subs(zeta, sp.exp(sp.I * theta)).rewrite(sp.cos) / sp.I))
    log.add("The band",
            r"On $|\zeta| = 1$, $\zeta = e^{i\theta}$, the flow is real when the chain is conservative: the "
            r"initial Fourier series is composed with a circle map.  Its fixed points exist, and the "
            r"composition steepens without bound (energy spreads to modes $k \sim e^{2\lambda\tau}$), exactly "
            r"when $|\alpha| \le 2$, with $\alpha = i r_1/\sqrt{-p_1 q_1}$ as for the half-chain; for "
            r"$|\alpha| > 2$ the circle map is periodic in $\tau$ and the energy stays bounded.",
            sp.Eq(sp.Derivative(theta, tau), rate), sp.Eq(sp.Symbol(rf"\alpha_{{{s}}}"), alpha))
    return LineChainSolution(k=k, tau=tau, step=s, p=p, q=q, r=r, gauge=phi, p0=p0, q0=q0, r0=rt, zeta=zeta,
                             z=z, velocity=V, weight=W, a=a, N=N, lam2=lam2, mobius=M, kappa=kappa,
                             alpha=alpha, alpha_squared=alpha2, defects=defects, derivation=log)



def line_solution(generic, special, step: int, k: sp.Symbol, tau: sp.Symbol, log):
    """The :class:`~perturb.amplitude.solutions.LineChain` of an amplitude system with offsets ``+-step``
    (``generic``/``special``: :class:`~.secular.AmplitudeEquation` s); its steps go to ``log`` (a
    ``StepWriter`` or ``Derivation``) only when it succeeds.  Raises what :func:`solve_line_chain` raises."""
    from ..amplitude.solutions import LineChain
    from ..core.steps import StepWriter

    scratch = StepWriter()
    sol = solve_line_chain(generic.coefficient("A", step), generic.coefficient("A", -step),
                           generic.coefficient("A", 0), k, tau, step,
                           low=tuple((int(s.k), s.rhs(tau)) for s in special), derivation=scratch)
    for st in scratch.steps:
        log.add(st.title, st.prose, *st.equations, labels=st.labels)
    return LineChain(step, sol)
