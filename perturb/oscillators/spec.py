"""The problem spec of weakly nonlinear oscillators, as the user writes it.

    t, eps = symbols("t epsilon", positive=True); x = Function("x")
    problem = Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps*x(t)**3], unknowns=[x(t)], time=t,
                          eps=eps, order=2, name="duffing", title="Free Duffing oscillator")

Each equation is ``x_j'' + omega_j^2 x_j + eps f_j(x, x', t) + eps^2 g_j + ... = 0`` (an ``Eq`` or an
expression equal to zero).  ``parameters`` declares the O(1) parameters ``{symbol: (meaning, default)}``;
``ordering`` maps the spec's own parameters to their epsilon-scaled forms (``{mu: eps*mu_hat}``), and may
scale an amplitude (``{x(t): sqrt(eps)*u(t)}`` with ``unknowns=[u(t)]``: small oscillations of
x'' + sin x = 0, whose sin is then Taylor-expanded by the eps-series);
``detuning`` relates frequencies (``{Omega: 1 + eps*sigma}`` or ``{omega_2: 2*omega_1 + eps*sigma}``):
a detuned frequency stays a symbol in every coefficient, and in the fast exponentials
``Omega t = Omega_0 T0 + sigma T1 + ...``.  Nothing else is declared: the resonances are found by the
engine from the frequency content of the right-hand sides.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import field
from typing import Any

import sympy as sp

from ..core.frozen import record
from ..errors import SpecError

MAX_ORDER = 6
"""Highest expansion order the engine carries (cost grows quickly beyond it)."""


@record(frozen=False)
class Oscillators:
    """A system of weakly nonlinear oscillators (see the module docstring).

    Parameters
    ----------
    equations, unknowns:
        One equation per unknown ``x_j(t)``.
    time, eps:
        The time symbol and the small parameter.
    order:
        Expansion order N: the modulation equations to O(eps^N), the approximation
        x = x_0 + ... + eps^{N-1} x_{N-1}.
    name, title:
        Module name (the derivation file stem) and human title.
    parameters:
        ``{symbol: (meaning, default)}`` for every O(1) parameter of the scaled problem.
    ordering, detuning:
        See the module docstring.
    initial:
        Defaults of the initial amplitudes/phases, by generated name (``a0``, ``beta0``; ``a1_0``...
        for coupled systems).
    check_eps:
        Default epsilon sweep of the verification.
    tmax:
        The approximation is checked (and claimed) on t in [0, tmax/eps].
    """

    equations: Sequence[Any]
    unknowns: Sequence[Any]
    time: sp.Symbol
    eps: sp.Symbol
    order: int = 1
    name: str = "oscillator"
    title: str = ""
    parameters: Mapping[sp.Symbol, tuple[str, float | None]] = field(default_factory=dict)
    ordering: Mapping[sp.Symbol, Any] = field(default_factory=dict)
    detuning: Mapping[sp.Symbol, Any] = field(default_factory=dict)
    initial: Mapping[str, float] = field(default_factory=dict)
    check_eps: tuple[float, ...] = (0.1, 0.05, 0.025, 0.0125)
    tmax: float = 1.0
    _runs: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.equations) != len(self.unknowns) or not self.equations:
            raise SpecError(f"{len(self.equations)} equations for {len(self.unknowns)} unknowns",
                            hint="give exactly one equation x_j'' + omega_j^2 x_j + ... = 0 per unknown",
                            where="equations")
        self.equations = tuple(sp.sympify(e.lhs - e.rhs) if isinstance(e, sp.Equality) else sp.sympify(e)
                               for e in self.equations)
        self.unknowns = tuple(self.unknowns)
        for u in self.unknowns:
            if not (isinstance(u, sp.core.function.AppliedUndef) and u.args == (self.time,)):
                raise SpecError(f"unknown {u} is not a function of the time {self.time} alone",
                                hint="write unknowns as x(t) with x = Function('x')", where="unknowns")
        if not isinstance(self.order, int) or not 1 <= self.order <= MAX_ORDER:
            raise SpecError(f"order {self.order!r} cannot be reached by this engine",
                            hint=f"choose an integer order between 1 and {MAX_ORDER}", where="order")
        self.parameters = dict(self.parameters)
        for sym, entry in self.parameters.items():
            if not isinstance(sym, sp.Symbol) or not (isinstance(entry, tuple) and len(entry) == 2
                                                      and isinstance(entry[0], str)):
                raise SpecError(f"parameter {sym!r}: {entry!r} is not (meaning, default)",
                                hint="write parameters={mu_hat: ('damping coefficient', 0.1)}",
                                where="parameters")
        n = len(self.unknowns)
        known = {"a0", "beta0"} if n == 1 else {f"{v}{j + 1}_0" for j in range(n) for v in ("a", "beta")}
        bad = sorted(set(self.initial) - known)
        if bad:
            raise SpecError(f"unknown initial value(s) {bad}", hint=f"use {sorted(known)}", where="initial")
        self.ordering = {sp.sympify(k): sp.sympify(v) for k, v in dict(self.ordering).items()}
        # amplitude scalings x(t) -> c(eps) u(t): applied to the equations once, here
        self.scalings = {k: v for k, v in self.ordering.items() if isinstance(k, sp.core.function.AppliedUndef)}
        self.original_equations = self.equations
        if self.scalings:
            for k, v in self.scalings.items():
                if k.args != (self.time,) or not any(v.has(u) for u in self.unknowns):
                    raise SpecError(f"amplitude scaling {k} -> {v} must map a function of {self.time} to a "
                                    "multiple of one of the unknowns", hint="e.g. ordering={x(t): sqrt(eps)*u(t)} "
                                    "with unknowns=[u(t)]", where="ordering")
            self.equations = tuple(e.subs(self.scalings).doit() for e in self.equations)
            self.ordering = {k: v for k, v in self.ordering.items() if k not in self.scalings}
        self.detuning = {sp.sympify(k): sp.sympify(v) for k, v in dict(self.detuning).items()}

    # -- the Problem protocol (perturb.problems.base) ----------------------------------------------
    kind = "oscillators"

    def check_form(self) -> None:
        """Refuse, before deriving, an equation that is not ``x_j'' + omega_j^2 x_j + eps f_j = 0``.

        Each equation must contain the second derivative of its own unknown and no higher derivative of
        any unknown.  (The shape of the fields is checked in ``__post_init__``; the O(1) problem — harmonic
        oscillators, polynomial after the eps-series — by the normal-form pass.)
        """
        for j, (e, u) in enumerate(zip(self.equations, self.unknowns)):
            for d in sorted(e.atoms(sp.Derivative), key=sp.default_sort_key):
                if d.expr in self.unknowns and d.derivative_count > 2:
                    raise SpecError(f"equation {j + 1} contains {d}, a derivative of order "
                                    f"{d.derivative_count}", where="equations",
                                    hint="the oscillator class accepts second-order equations "
                                         "x_j'' + omega_j^2 x_j + eps f_j(x, x', t) = 0")
            if not e.has(sp.Derivative(u, self.time, 2)):
                raise SpecError(f"equation {j + 1} has no second derivative of its unknown {u}",
                                where="equations",
                                hint=f"write equation {j + 1} as {u.func}'' + omega^2 {u.func} + eps*f = 0 "
                                     "(one equation per unknown, in the order of unknowns)")

    def resolve_order(self, order: int | None) -> int:
        return self._order(order)

    def default_method(self):
        from ..methods.multiple_scales import MULTIPLE_SCALES
        return MULTIPLE_SCALES

    def artefacts(self, order: int | None = None):
        """:func:`perturb.compiler.compile` of this problem at ``order`` (kept on the problem: the spec is
        immutable in use, so each order is derived once)."""
        from ..compiler import compile

        order = self._order(order)
        if order not in self._runs:
            self._runs[order] = compile(self, order)
        return self._runs[order]

    # -- the pipeline -------------------------------------------------------------------------------
    def run(self, order: int | None = None) -> Any:
        """Run the whole derivation; returns a :class:`~perturb.oscillators.pipeline.Result`."""
        import dataclasses

        art = self.artefacts(order)
        return dataclasses.replace(art["result"], log=art.log, ir=art.module_ir())

    def derive(self, order: int | None = None) -> Any:
        """Derive and return the :class:`perturb.ir.ModuleIR` of this problem (contract 1).

        Each call returns its own record with its own log, assembled from the frozen steps, so a caller
        that appends to the log (e.g. a figure step) cannot alter later derivations.
        """
        return self.artefacts(order).module_ir()

    def sample(self, module: Any, eps: float, *, order: int | None = None, **opts: Any) -> Any:
        """One verification sample against the full ODE (see :func:`.reference.sample`)."""
        from .reference import sample

        return sample(self, module, eps, order=self._order(order), **opts)

    def expected_slope(self, order: int | None = None) -> float:
        """Error of the order-N approximation on t in [0, T/eps] is O(eps^N)."""
        return float(self._order(order))

    def _order(self, order: int | None) -> int:
        if order is None:
            return self.order
        if not isinstance(order, int) or not 1 <= order <= MAX_ORDER:
            raise SpecError(f"order {order!r} cannot be reached by this engine",
                            hint=f"choose an integer order between 1 and {MAX_ORDER}", where="order")
        return order
