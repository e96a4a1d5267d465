r"""The string to O(eps^2): the order loop (:mod:`perturb.core.orders`) on the string's own records.

:func:`derive` runs the first-order passes (scale, fixed domain, time scales to O(eps^2), basis) and then
the shared order loop for a symbolic mode ``k``; it returns a :class:`SecondOrder` record with

* ``orders``: the :class:`~perturb.core.orders.ModalOrders` (``f_1``, ``w_1 = A_k P_1 + B_k phi_k``, the
  first-order growth ``g`` and the O(eps^2) secular coefficient ``c_2``);
* ``free``: the :class:`~perturb.core.orders.FreeWaveData` (the free waves of ``w_1`` fixed by the data);
* ``initial``: ``A_k(0)`` in terms of ``a_k, b_k``.

The approximation to O(eps^2) on ``t <= T/eps`` is then (``xi = x/l(t)``, ``tau = eps t``)

    u = sum_k 2 Re[Ahat_k e^{i omega_k T0} (phi_k + eps P_1)] + eps [Phi(theta + xi) - Phi(theta - xi)],
    Ahat_k = A_k(0) exp(int g + eps int c_2),

:func:`evaluator` lambdifies it (a verification tool for the eps-sweeps; the shipped evaluator is
generated code).  What is not derived is refused by name: harmonic coefficients (the second-order chain),
a first-order growth that is not a pure phase linear in k (the free waves are then not d'Alembert).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ..bases.dirichlet import DirichletBasis, dirichlet_basis
from ..core.frozen import record
from ..core.orders import FreeWaveData, ModalOrders, free_wave_data, modal_orders
from ..core.steps import Steps, StepWriter
from ..errors import SpecError, UnsupportedError
from .domain import to_fixed_domain
from .second_order_chain import HarmonicSecondOrder, chain_orders
from .second_order_chain import steps as chain_steps
from .timescales import OrderEquations, introduce_timescales

__all__ = ["SecondOrder", "derive", "evaluator", "second_order_pass", "steps"]


@record
class SecondOrder:
    """Records of the O(eps^2) string derivation (module docstring)."""

    orders_eq: OrderEquations
    basis: DirichletBasis
    orders: ModalOrders
    free: FreeWaveData
    initial: sp.Expr
    ak: sp.Symbol
    bk: sp.Symbol


def harmonic_coefficients(oe: OrderEquations) -> bool:
    """The O(eps) operator has coefficients periodic in the fast time (the harmonic string): its modes
    chain, and the O(eps^2) derivation is :func:`.second_order_chain.chain_orders`."""
    T0 = oe.scales.T0
    return any(f.has(T0) for f in oe.orders[1].atoms(sp.sin, sp.cos, sp.exp))


def derive(spec) -> SecondOrder | HarmonicSecondOrder:
    """The string's O(eps^2) records (module docstring); UnsupportedError names what is not derived.

    Both kinds run the shared order loop (:func:`perturb.core.loop.order_loop`): modes that do not couple
    through :func:`perturb.core.orders.modal_orders`; the harmonic string's chain (coefficients periodic in
    the fast time) through :class:`.second_order_chain.HarmonicChainOrders`."""
    fd = to_fixed_domain(spec.scaled())
    oe = spec._memoised(("order_equations", 2), lambda: introduce_timescales(fd, spec.eps, 2)) \
        if hasattr(spec, "_memoised") else introduce_timescales(fd, spec.eps, 2)
    if harmonic_coefficients(oe):
        return chain_orders(oe, spec.eps)
    ts = oe.scales
    md = dirichlet_basis(oe.xi, ts.T0, ts.tau)
    k = sp.Symbol("k", integer=True, positive=True)
    mo = modal_orders(oe.orders, oe.w, md, ts.rate, ts.T0, ts.tau, k, 2)
    # d_t w|_xi = u_t|_x + xi l'/l w_xi, l' = eps l_tau: its O(eps) part at t = 0
    wph = sp.Function("w")(oe.xi)
    ell = oe.length
    if ell.has(ts.T0):
        raise UnsupportedError("a length oscillating on the fast time: the w_1 data are not derived",
                               where="second order")
    shift = (oe.xi * ell.diff(ts.tau) / ell).subs(ts.tau, 0) * wph.diff(oe.xi)
    r0 = ts.rate.subs(ts.tau, 0)
    free = free_wave_data(mo, md, r0, shift)
    ak, bk = sp.Symbol("a_k", real=True), sp.Symbol("b_k", real=True)
    initial = ak / 2 - sp.I * bk / (2 * r0 * md.frequency(k))
    return SecondOrder(oe, md, mo, free, initial, ak, bk)


def evaluator(spec, so: SecondOrder, values: dict[str, float], a: Sequence[float], b: Sequence[float]
              ) -> Callable[..., np.ndarray]:
    """``u(x, t, eps, order=2)`` for the given parameters and sine data (numpy, via lambdify).

    ``order=1`` gives the first-order approximation (the leading term with ``Ahat = A_k(0) e^{int g}``).
    """
    oe, mo, fw = so.orders_eq, so.orders, so.free
    ts, xi, k = oe.scales, oe.xi, mo.k
    tau = ts.tau
    syms = {p.symbol: float(values[p.symbol.name]) for p in spec.parameters}
    K = max(len(a), len(b))
    a = [float(x) for x in a] + [0.0] * (K - len(a))
    b = [float(x) for x in b] + [0.0] * (K - len(b))
    G_all, I_all, modes = sp.Integer(0), sp.Integer(0), []
    g_int = sp.integrate(mo.growth, (tau, 0, tau), conds="none")
    for j in range(K):
        if a[j] == 0 and b[j] == 0:
            continue
        kk = j + 1
        A0 = complex(so.initial.subs({so.ak: a[j], so.bk: b[j], k: kk}).subs(syms))
        G_all += 2 * sp.re(sp.expand(A0 * fw.displacement.subs(k, kk).subs(fw.A0, 1).subs(syms)))
        I_all += 2 * sp.re(sp.expand(A0 * fw.antiderivative.subs(k, kk).subs(fw.A0, 1).subs(syms)))
        f_P = sp.lambdify((xi, tau), mo.w1.subs(k, kk).subs(syms), "numpy")
        f_g = sp.lambdify(tau, g_int.subs(k, kk).subs(syms), "numpy")
        f_c = sp.lambdify(tau, mo.phase2.subs(k, kk).subs(syms), "numpy")
        f_phi = sp.lambdify(xi, so.basis.shape(kk), "numpy")
        modes.append((so.basis.frequency(kk), A0, f_P, f_g, f_c, f_phi))
    f_G = sp.lambdify(xi, G_all, "numpy")
    f_I = sp.lambdify(xi, I_all, "numpy")
    f_len = sp.lambdify(tau, oe.length.subs(syms), "numpy")
    fast = ts.fast_time.subs(syms)
    if fast.has(sp.zoo, sp.nan, sp.oo):
        raise SpecError(f"the fast time {ts.fast_time} is undefined at {values} (take the limit, e.g. v != 0)",
                        where="second order")
    f_fast = sp.lambdify(tau, fast, "numpy")
    f_shift = sp.lambdify(tau, fw.shift.subs(syms), "numpy")

    def Phi(z):
        z = np.mod(z + 1.0, 2.0) - 1.0
        zz = np.abs(z)
        return np.where(z >= 0, 0.5, -0.5) * f_G(zz) + 0.5 * f_I(zz)

    def u(x, t, eps_value: float, order: int = 2) -> np.ndarray:
        if order not in (1, 2):
            raise UnsupportedError(f"order {order}: orders 1 and 2 are derived", where="evaluator")
        x, t = np.asarray(x, float), np.asarray(t, float)
        T = eps_value * t
        X = x / f_len(T)
        T0 = f_fast(T) / eps_value
        out = np.zeros(np.broadcast(X, T).shape)
        e2 = eps_value if order == 2 else 0.0
        for om, A0, f_P, f_g, f_c, f_phi in modes:
            amp = A0 * np.exp(f_g(T) + e2 * f_c(T))
            term = f_phi(X) + e2 * f_P(X, T)
            out = out + 2 * np.real(amp * np.exp(1j * float(om) * T0) * term)
        if order == 2:
            th = T0 + f_shift(T)
            out = out + eps_value * (Phi(th + X) - Phi(th - X))
        return out

    return u


def steps(so: SecondOrder) -> Steps:
    """The appendix steps of the O(eps^2) derivation: the O(eps) problem, w_1, the secular terms and the
    amplitude equations to O(eps^2) (with the O(eps^2) frequency of mode k: the next term of the fast time)."""
    oe, mo, fw, md = so.orders_eq, so.orders, so.free, so.basis
    xi, tau, k, T0 = oe.xi, oe.scales.tau, mo.k, oe.scales.T0
    W = sp.Function("W_1")(xi)
    w = StepWriter()
    w.add(r"The $O(\varepsilon)$ problem",
          r"With $w_0 = A_k(\tau)\sin(k\pi\xi) e^{ik\pi T_0}$ and $dA_k/d\tau = g_k A_k$ (first order), "
          r"the part $W_1(\xi)e^{ik\pi T_0}$ of $w_1$ solves a two-point problem whose forcing is "
          r"polynomial times trigonometric in $\xi$:",
          sp.Eq(W.diff(xi, 2) + md.frequency(k) ** 2 * W, mo.A * mo.forcing[0]),
          sp.Eq(sp.Symbol("g_k"), mo.growth))
    w.add(r"The $O(\varepsilon)$ field",
          r"Its particular solution (undetermined coefficients for symbolic $k$, $W_1(0) = W_1(1) = 0$, no "
          r"$\sin k\pi\xi$ term) and the free waves of all modes fixed by the initial data, a d'Alembert "
          r"solution in the shifted fast time $\theta$; $\Phi$ is 2-periodic, built from $G = w_1^{free}(\xi, 0)$ "
          r"and $H = \partial_\theta w_1^{free}(\xi, 0)$ (per mode, $2\,\mathrm{Re}$ of the expressions "
          r"times $A_k(0)$): the slope jump of $\Phi$ at $\pm 1$ is the kink of the sine data.",
          sp.Eq(sp.Function("P_1")(xi, tau), mo.w1),
          sp.Eq(sp.Symbol("w_1"), sp.Symbol(r"\sum_k 2\mathrm{Re}[(A_k P_1 + B_k \sin k\pi\xi) e^{ik\pi T_0}]"
                                                r" + \Phi(\theta+\xi) - \Phi(\theta-\xi)")),
          sp.Eq(sp.Symbol(r"\theta"), T0 + fw.shift),
          sp.Eq(sp.Function("G_k")(xi), fw.displacement.subs(fw.A0, 1)),
          sp.Eq(sp.Function("H_k")(xi), fw.velocity.subs(fw.A0, 1)))
    B = mo.B
    w.add("Second-order secular terms and amplitude equations",
          r"The projection of the $O(\varepsilon^2)$ forcing at $e^{ik\pi T_0}$ on $\sin k\pi\xi$ vanishes when "
          r"$dB_k/d\tau = g_k B_k + c_2 A_k$; reconstituted, $\hat A_k = A_k + \varepsilon B_k$ obeys the "
          r"amplitude equation to $O(\varepsilon^2)$, integrated in closed form:",
          sp.Eq(sp.Derivative(B, tau), mo.growth * B + mo.secular2 * mo.A),
          sp.Eq(sp.Derivative(sp.Function(r"\hat{A}_k")(tau), tau),
                (mo.growth + sp.Symbol("epsilon") * mo.secular2) * sp.Function(r"\hat{A}_k")(tau)),
          sp.Eq(sp.Function(r"\hat{A}_k")(tau),
                sp.Symbol("A_k(0)") * sp.exp(sp.integrate(mo.growth, (tau, 0, tau)) + sp.Symbol("epsilon") * mo.phase2)))
    e = sp.Symbol("epsilon")
    im2 = sp.factor(sp.cancel(sp.im(sp.expand(mo.secular2))))
    omega_t = md.frequency(k) * oe.scales.rate + e * sp.im(mo.growth) + e ** 2 * im2
    w.add(r"The fast time to $O(\varepsilon^2)$",
          r"The phase of mode $k$ advances at $d\varphi_k/dt$ (the stretched fast time, the first-order drift "
          r"and the $O(\varepsilon^2)$ term: the next term of the stretched fast time); its amplitude changes at the "
          r"rate $\varepsilon^2\,\mathrm{Re}\,c_2$:",
          sp.Eq(sp.Symbol(r"\frac{d\varphi_k}{dt}"), omega_t),
          sp.Eq(sp.Symbol(r"\mathrm{Re}\,c_2"), sp.simplify(sp.re(sp.expand(mo.secular2)))))
    return w.steps


def second_order_pass(r) -> tuple[dict, Steps]:
    """problem -> ``second_order`` (a :class:`SecondOrder`) with its appendix steps: the pass a method
    list runs after ``analysis``; below order 2 it makes ``None`` and no steps.  The spec memoises the
    record (its :meth:`~.spec.StringProblem.resolve_order` derived it to admit order 2)."""
    if r.get("order", 2) < 2:
        return {"second_order": None}, ()
    spec = r["problem"]
    memo = getattr(spec, "_memoised", None)
    so = memo("second_order", lambda: derive(spec)) if memo is not None else derive(spec)
    return {"second_order": so}, (chain_steps(so) if isinstance(so, HarmonicSecondOrder) else steps(so))
