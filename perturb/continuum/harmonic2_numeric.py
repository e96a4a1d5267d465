r"""The harmonic string's O(eps^2) runtime (:mod:`perturb.runtime.harmonic2`) fed from the engine's records.

:func:`field` turns a :class:`perturb.continuum.second_order_chain.HarmonicSecondOrder` into the numpy
callables of :class:`perturb.runtime.harmonic2.HarmonicField` (by lambdify; the generated module prints
the same records), so the runtime can be verified without the generated module:

* ``length``: the record's ``l(T_0, tau)`` at ``T_0 = t``, ``tau = eps t``;
* ``chain``: the first-order chain solved by :func:`perturb.continuum.chain.solve_chain` (its Möbius
  numbers, as :class:`perturb.runtime.chain.Chain`);
* ``first``, ``second``, ``row1``, ``conj1``, ``particular``, ``edge``, ``velocity``: the records
  ``chain1``, ``c2``, ``c2_row1``, ``c2_conj``, ``P``, ``P_edge``, ``velocity`` (``V[w] = v(xi) w_xi``);
  ``parts``: the real and imaginary parts of ``P`` (``as_real_imag``, as the generated module prints them);
* ``initial``: ``A_k(0) = a_k/2 - i b_k/(2 k pi)`` (sine data at fixed length one; the first-order engine's);
* ``alpha``: the chain's ``alpha``.

:func:`evaluator` wraps it as ``u(x, t, eps, order=2)`` with the parameter values fixed (the signature of
:func:`perturb.continuum.second_order_chain.evaluator`, for the benchmarks and tests).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ..errors import UnsupportedError
from ..ir.field import TABLE_COS, TABLE_SIN, trig_tables
from ..runtime.chain import Chain
from ..runtime.harmonic2 import HarmonicField
from .chain import solve_chain

__all__ = ["evaluator", "field"]


def _params(spec) -> list[sp.Symbol]:
    return [prm.symbol for prm in spec.parameters]


def field(spec, h, name: str = "u", band: bool = False, tables: bool = True) -> HarmonicField:
    """The :class:`HarmonicField` of the records ``h`` of ``spec`` (module docstring); ``tables``: the parts of
    ``P_{k,s}`` also from the two trigonometric tables of :func:`perturb.ir.field.trig_tables` when they split so
    (as the generated module; False: the parts only)."""
    k, xi, tau = h.k, h.orders_eq.xi, h.orders_eq.scales.tau
    T0, eps = h.orders_eq.scales.T0, spec.eps
    prm = _params(spec)
    names = [s.name for s in prm]
    t = sp.Symbol("t", real=True)

    def lam(args, expr):
        f = sp.lambdify(list(args) + prm, expr, "numpy")
        return lambda *a, **p: f(*a, *(p[n] for n in names))

    p1, q1, r1 = h.chain1
    sol = solve_chain(p1 * sp.exp(-sp.I * h.delta * tau), q1 * sp.exp(sp.I * h.delta * tau), r1, k, tau)
    if not sol.mode_sum:
        raise UnsupportedError("the first-order chain has no closed mode sum", where="harmonic2_numeric")
    nums = [sp.sympify(e) for e in (*tuple(sol.N), sol.lam2, sol.kappa, sol.nu, sol.gauge, sol.shift)]
    numf = lam([eps], sp.Tuple(*nums))

    def chain(eps_value, **p):
        v = [complex(x) for x in numf(eps_value, **p)]
        return Chain(gen=tuple(v[:4]), lam2=v[4], kappa=v[5], nu=v[6].real, nu_integer=True, gauge=v[7],
                     shift=v[8], name=name)

    length = lam([t, eps], h.orders_eq.length.subs({T0: t, tau: eps * t}))
    first = lam([k, eps], sp.Tuple(p1, q1, r1))
    second = lam([k, eps], sp.Tuple(*[h.c2[s] for s in (-2, -1, 0, 1, 2)]))
    row1 = lam([eps], sp.Tuple(*[h.c2_row1.get(s, 0) for s in (0, 1, 2)]))
    conj1 = lam([eps], sp.Tuple(*[h.c2_conj.get(s, 0) for s in (0, 1)]))
    particular = lam([k, xi, eps], sp.Tuple(*[h.P[s] for s in (-1, 0, 1)]))
    part_exprs = tuple(c for s in (-1, 0, 1) for c in h.P[s].as_real_imag())
    parts = lam([k, xi, eps], sp.Tuple(*part_exprs))
    split = trig_tables(part_exprs, xi, k) if tables else None
    table_f = None if split is None else lam([k, xi, TABLE_SIN, TABLE_COS, eps], sp.Tuple(*split[0]))
    edge = lam([xi, eps], h.P_edge)
    wph = sp.Function("w")(xi)
    vel = sp.expand(h.velocity).coeff(wph.diff(xi))
    if sp.expand(h.velocity - vel * wph.diff(xi)) != 0:
        raise UnsupportedError(f"the velocity operator {h.velocity} is not v(xi) w_xi", where="harmonic2_numeric")
    velocity = lam([xi, eps], vel)
    alpha = lam([eps], sp.re(sol.alpha) if sol.alpha.has(sp.I) else sol.alpha)
    kk, ak, bk = sp.symbols("k a_k b_k")
    initial = lam([kk, ak, bk, eps], ak / 2 - sp.I * bk / (2 * kk * sp.pi))
    return HarmonicField(name, length=length, chain=chain, initial=initial, first=first, second=second,
                         row1=row1, conj1=conj1, particular=particular, edge=edge, velocity=velocity,
                         detuning=h.delta.name, alpha=alpha, band=band, parts=parts, tables=table_f,
                         table_w=None if split is None else float(split[1]))


def evaluator(spec, h, values: dict[str, float], a: Sequence[float], b: Sequence[float], *,
              modes: int | None = None, band: bool = False) -> Callable[..., np.ndarray]:
    """``u(x, t, eps, order=2)`` of the runtime with the parameters ``values`` (defaults from the spec);
    ``u.modes_used`` and ``u.free_bound`` record the last call."""
    hf = field(spec, h, band=band)
    p = {}
    for prm in spec.parameters:
        v = values.get(prm.symbol.name, prm.default)
        if v is None:
            raise UnsupportedError(f"parameter {prm.symbol.name} missing", where="harmonic2_numeric")
        p[prm.symbol.name] = float(v)

    def u(x, t, eps_value: float, order: int = 2) -> np.ndarray:
        x, t = np.broadcast_arrays(np.asarray(x, float), np.asarray(t, float))
        out = hf(x, t, eps_value, p, a, b, modes, x.shape, order=order)
        u.modes_used, u.free_bound = hf.modes_used, hf.free_bound
        return out

    u.field = hf
    u.alpha = float(hf.alpha(0.1, **p))
    return u
