r"""The order loop of a field on a modal basis: forcing -> resonant part -> solvability -> particular solution.

The order equations (:mod:`perturb.continuum.timescales`) read ``r^2 (w_n,T0T0 - w_n,xixi) = -R_n`` with
``R_n`` built from ``w_0 .. w_{n-1}``.  For one mode ``k`` (symbolic) of the leading solution,

    w_0 = A_k(tau) phi_k(xi) e^{i omega_k T0},
    w_1 = (A_k P_1(xi, tau) + B_k(tau) phi_k(xi)) e^{i omega_k T0},

the loop :func:`modal_orders` runs ``n = 1 .. N`` (``N <= 2``) through the shared skeleton
:func:`perturb.core.loop.order_loop` (its stages as :class:`~perturb.core.loop.Hooks`):

1. forcing ``R_n / r^2`` with ``w_0 .. w_{n-1}`` substituted; its part at the fast harmonic
   ``e^{i omega_k T0}`` (found from ``basis.frequency``) is ``f_n(xi)``: ``w_n = W e^{i omega_k T0}``
   then solves ``W'' + omega_k^2 W = f_n``.  A forcing carrying *other*
   fast harmonics (coefficients periodic in T0: the harmonic string, where the modes chain) is refused
   by name — that second-order chain is not derived here;
2. solvability (:mod:`perturb.core.solvability`): the projection of ``f_n`` on ``phi_k`` vanishes,
   solved for ``dA_k/dtau = g A_k`` (n = 1) or ``dB_k/dtau = g B_k + c_2 A_k`` (n = 2);
3. particular solution (:mod:`perturb.core.particular`): ``W'' + omega_k^2 W = f_n``, ``W(0) = W(1) = 0``
   in closed form for symbolic ``k`` (``W(1) = 0`` is checked: it is the solvability condition again).

Reconstituted, ``Ahat_k = A_k + eps B_k`` obeys ``dAhat_k/dtau = (g + eps c_2) Ahat_k``, so

    Ahat_k(tau) = A_k(0) exp(int_0^tau g + eps int_0^tau c_2)

(the O(eps) correction of the phase is the next term of the stretched fast time).  The free waves of
``w_1`` (all modes, fixed by the initial data) are carried by :func:`free_wave_data`: when the first-order
growth is a pure phase linear in the mode index, ``g = i omega_k c(tau)``, the free waves are a
d'Alembert solution ``Phi(theta + xi) - Phi(theta - xi)`` in the shifted time ``theta = T0 + int c``,
with ``Phi`` 2-periodic and built from the w_1 data in closed form — this is where the kink of the
incompatible sine data lives (its slope jump comes from ``Phi'`` jumping at ``s = +-1``).
"""

from __future__ import annotations

import sympy as sp

from ..errors import UnsupportedError
from .fast_algebra import antiderivative_poly_trig, divide_terms
from .frozen import record
from .loop import Hooks, Secular, Unknown, order_loop
from .particular import particular_solution

__all__ = ["FreeWaveData", "ModalOrders", "free_wave_data", "modal_orders"]


@record
class ModalOrders:
    """The loop's records for mode ``k`` (all SymPy; ``A``/``B`` are functions of ``tau``).

    ``forcing[n-1]`` is ``f_n(xi)`` (``W_n'' + omega_k^2 W_n = f_n``); ``w1`` is ``P_1(xi, tau)``, the
    particular solution of order one per unit ``A_k``; ``growth`` is ``g`` (``dA_k/dtau = g A_k``);
    ``secular2`` is ``c_2`` (``dB_k/dtau = g B_k + c_2 A_k``; ``None`` when ``N = 1``); ``phase2`` is
    ``int_0^tau c_2``.
    """

    k: sp.Symbol
    xi: sp.Symbol
    tau: sp.Symbol
    A: sp.Expr
    B: sp.Expr
    forcing: tuple[sp.Expr, ...]
    growth: sp.Expr
    w1: sp.Expr
    secular2: sp.Expr | None
    phase2: sp.Expr | None


def _harmonic_part(R: sp.Expr, T0: sp.Symbol, E: sp.Expr) -> sp.Expr:
    """The coefficient of ``E = e^{i omega_k T0}`` in ``R``; refuse any other T0 dependence by name."""
    part = divide_terms(sp.expand(R), E)
    if part.has(T0):
        raise UnsupportedError(
            "the forcing couples other fast harmonics (coefficients periodic in T0): this strategy follows one "
            "harmonic; the second-order chain of a harmonic coefficient has its own strategy "
            "(perturb.continuum.second_order_chain.HarmonicChainOrders, which second_order.derive chooses)",
            where="order loop",
            hint="derive the string to O(eps^2) through perturb.continuum.second_order.derive")
    return part


def _linear_terms(S: sp.Expr, unknowns: tuple[sp.Expr, ...]) -> bool:
    """Every term of the sum ``S`` is free of ``unknowns`` or has exactly one of them as a plain factor
    (then ``S.coeff(u)`` of each, over a common divisor, is the coefficient of the quotient)."""
    for term in sp.Add.make_args(S):
        factors = sp.Mul.make_args(term)
        plain = [u for u in unknowns if u in factors]
        if len(plain) > 1 or sp.Mul(*[f for f in factors if f not in plain]).has(*unknowns):
            return False
    return True


def modal_orders(orders: tuple[sp.Expr, ...], w: tuple[sp.Expr, ...], basis, rate: sp.Expr, T0: sp.Symbol,
                 tau: sp.Symbol, k: sp.Symbol, N: int) -> ModalOrders:
    """Run the order loop n = 1..N for mode ``k`` (module docstring)."""
    if N not in (1, 2) or len(orders) < N + 1:
        raise UnsupportedError(f"order {N}: the field order loop derives orders 1 and 2", where="order loop")
    xi = basis.xi
    Af, Bf = sp.Function("A")(tau), sp.Function("B")(tau)
    omega, phi = basis.frequency(k), basis.shape(k)
    E = sp.exp(sp.I * omega * T0)
    Dp = sp.Symbol("D")            # the unknown slow derivative of the order's solvability condition
    forcing, W1, g, c2, phase2 = [], sp.Integer(0), None, None, None

    def forcing_n(n: int, lower: tuple) -> sp.Expr:       # loop stage 1: R_n / r^2 from w_0 .. w_{n-1}
        known = {w[0]: Af * phi * E}
        if n >= 2:
            known[w[1]] = (Af * W1 + Bf * phi) * E
        return orders[n].subs(w[n], 0).subs(known).doit() / rate ** 2

    def resonant(n: int, R: sp.Expr, mode: sp.Symbol) -> Secular:   # stage 2: e^{i omega_k T0} part on phi_k
        part = _harmonic_part(R, T0, E)
        unknown = Af if n == 1 else Bf
        if n >= 2:   # slow derivatives of A from order 1 (g may depend on tau)
            part = part.subs(sp.Derivative(Af, (tau, 2)), (g ** 2 + g.diff(tau)) * Af)
            part = part.subs(sp.Derivative(Af, tau), g * Af)
        part = sp.expand(part.subs(sp.Derivative(unknown, tau), Dp))
        S = sp.expand(basis.project(part, k))
        return Secular(S, Unknown(Dp, f"d{unknown}/dtau", f"the O(eps^{n}) solvability condition",
                                  where="order loop"), part)

    def particular(n: int, R: sp.Expr, secular: tuple, slow: tuple, last: bool) -> None:   # stage 4
        nonlocal W1, g, c2, phase2
        # stage 3 (the loop): D = -rest/a of S = a D + rest, kept as (a, rest): each coefficient below is
        # cancelled from -rest_X/a (the same rational function as D's, without expanding over a)
        part, ((a, rest),) = secular[0].extra, slow
        if n == 1:
            g = sp.cancel(-rest / (a * Af))
            if g.has(Af):
                raise UnsupportedError("the first-order amplitude equation is not diagonal", where="order loop")
            f = sp.expand(part.subs(Dp, g * Af) / Af)
            W1, W1_end = particular_solution(f, xi, omega)
            if W1_end != 0:
                raise UnsupportedError(f"the O(eps) particular solution misses w(1) = 0 by {W1_end}",
                                       where="order loop")
        else:
            linear = _linear_terms(rest, (Af, Bf))     # else: the coefficients of D itself
            D = None if linear else sp.expand(-rest / a)
            cB = sp.cancel(-rest.coeff(Bf) / a) if linear else sp.cancel(D.coeff(Bf))
            if sp.cancel(cB - g) != 0:
                raise UnsupportedError(f"the O(eps^2) condition gives dB/dtau = {cB} B + ..., not g B",
                                       where="order loop")
            c2 = sp.cancel(-rest.coeff(Af) / a) if linear else sp.cancel(sp.expand(D - cB * Bf).coeff(Af))
            f = sp.expand(part.subs(Dp, g * Bf + c2 * Af))
            phase2 = sp.integrate(sp.apart(sp.expand(c2), tau), (tau, 0, tau), conds="none")
        forcing.append(f)

    order_loop(Hooks(forcing_n, lambda n: (k,), resonant, slow=lambda n, mode, a, rest, sec: (a, rest),
                     particular=particular), N)
    return ModalOrders(k, xi, tau, Af, Bf, tuple(forcing), g, sp.expand(W1), c2, phase2)


@record
class FreeWaveData:
    """The free waves of ``w_1``: ``Phi(theta + xi) - Phi(theta - xi)``, ``theta = T0 + shift(tau)``.

    For one mode ``k`` with ``A_k(0)`` (symbol ``A0``), per unit of it and its conjugate:
    ``displacement`` is the mode's part of ``G(xi) = w_1^free(xi, 0)``, ``antiderivative`` of
    ``int_0^xi H`` with ``H = d_theta w_1^free(xi, 0)`` (each ``2 Re`` of the expression).  ``Phi`` on
    ``[-1, 1]``: ``Phi(s) = G(s)/2 + I(s)/2``, ``Phi(-s) = -G(s)/2 + I(s)/2`` (``0 <= s <= 1``),
    extended 2-periodically.
    """

    A0: sp.Symbol
    shift: sp.Expr
    displacement: sp.Expr
    velocity: sp.Expr
    antiderivative: sp.Expr


def free_wave_data(mo: ModalOrders, basis, rate0: sp.Expr, velocity_shift: sp.Expr) -> FreeWaveData:
    """The w_1 data of mode ``k``: ``w_1(xi, 0) = 0`` and the O(eps) velocity condition.

    ``d/dt w = r d_T0 w + eps d_tau w``; the data are prescribed for ``u_t`` at fixed ``x``, and
    ``d_t w|_xi = u_t|_x + eps velocity_shift[w]`` (``velocity_shift`` the O(eps) operator at t = 0 as
    an expression in a placeholder ``Function('w')(xi)``, e.g. ``xi l_tau/l w_xi``).  So at t = 0:
    ``r_0 d_T0 w_1 + d_tau w_0 = velocity_shift[w_0]``.
    """
    k, xi, tau = mo.k, mo.xi, mo.tau
    omega, phi = basis.frequency(k), basis.shape(k)
    c = sp.simplify(mo.growth / (sp.I * omega))
    if c.has(k) or c.has(sp.I):
        raise UnsupportedError(f"the first-order growth {mo.growth} is not i omega_k c(tau): the free waves of "
                               "w_1 are not a d'Alembert solution", where="free waves")
    shift = sp.integrate(c, (tau, 0, tau), conds="none")
    A0 = sp.Symbol("A0")
    P0 = mo.w1.subs(tau, 0)
    G = sp.expand(-A0 * P0)
    wph = sp.Function("w")(xi)
    w0 = A0 * phi
    shifted = velocity_shift.subs(wph, w0).doit()
    H = sp.expand((shifted - mo.growth.subs(tau, 0) * w0) / rate0 - sp.I * omega * A0 * P0)
    s = sp.Symbol("s", real=True)
    I = antiderivative_poly_trig(H.subs(xi, s), s, xi)    # closed form; None -> the general integral
    if I is None:
        I = sp.expand(sp.integrate(H.subs(xi, s), (s, 0, xi), conds="none").rewrite(sp.cos))
    return FreeWaveData(A0, sp.simplify(shift), G, H, I)
