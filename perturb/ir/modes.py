"""Typed IR blocks of numeric modes (macros in ``perturb/continuum/templates/beam.j2``; numerics in
``perturb/runtime/beam.py``): a beam whose frequency condition has no closed-form roots (clamped ends).

:class:`NumericModesBlock` (``"numeric_modes"``)
    ``name(xi, *, eps, <params>, count=4, derivative=0)``: ``(omega_k, g_k, phi_k^(d)(xi))`` of the first
    ``count`` modes, from the engine's formulas (frequency condition, boundary matrix, stable functions,
    projection integrands, growth rate, initial amplitude), evaluated by the runtime's ``NumericModes``.
:class:`NumericFieldBlock` (``"numeric_field"``)
    ``name(x, t, *, eps, <params>, a, b, modes=None)``: ``u = sum_k 2 Re(A_k(eps t) e^{i omega_k t})
    phi_k(x)``, ``A_k = A_k(0) e^{g_k tau}``, on the unit length, with the modes of the block ``source``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import sympy as sp

from ..core.frozen import record
from .blocks import Arg, Block, IRError

__all__ = ["NumericFieldBlock", "NumericModesBlock"]

Condition = tuple[Any, str]
_ALPHA, _BETA, _XI, _OMEGA, _AK, _BK = sp.symbols("alpha beta xi omega_k a_k b_k")


def _fail(block: str, msg: str) -> None:
    raise IRError(f"IR block {block!r}: {msg}")


@record
class NumericModesBlock(Block):
    """The engine's formulas of numeric modes (module docstring).  Symbols: ``alpha``, ``beta`` (the
    wavenumbers), ``xi``, ``phis`` (``phi^(d)``, d = 0..4), ``integrals`` (``I_j``), ``omega`` (``omega_k``),
    ``ak``, ``bk``.  ``integrands[j]`` is the integrand of ``I_j`` (in ``xi``, ``phis``, parameters),
    ``growth`` the rate ``g_k`` (in ``integrals``, ``omega``), ``initial`` ``A_k(0)`` (``ak``, ``bk``,
    ``omega``); ``beta_of``, ``dispersion`` in ``alpha``; ``condition``, ``matrix`` (4 x 4) in ``alpha``,
    ``beta``; ``functions`` (5 x 4) in ``xi``, ``alpha``, ``beta``."""

    args: tuple[Arg, ...] = ()
    alpha: sp.Symbol = _ALPHA
    beta: sp.Symbol = _BETA
    xi: sp.Symbol = _XI
    phis: tuple = ()
    integrals: tuple = ()
    omega: sp.Symbol = _OMEGA
    ak: sp.Symbol = _AK
    bk: sp.Symbol = _BK
    beta_of: Any = None
    dispersion: Any = None
    condition: Any = None
    matrix: tuple = ()
    functions: tuple = ()
    integrands: tuple = ()
    growth: Any = None
    initial: Any = None
    refuse: tuple[Condition, ...] = ()

    macro: ClassVar[str] = "numeric_modes"
    runtime: ClassVar[tuple[str, ...]] = ("beam",)

    def validate(self) -> None:
        if [n for n, _ in self.args] != ["xi"]:
            _fail(self.name, "numeric modes take the argument (xi)")
        if len(self.phis) != 5 or len(self.functions) != 5 or any(len(r) != 4 for r in self.functions):
            _fail(self.name, "phis and functions need the derivatives d = 0..4 of the four functions")
        if len(self.matrix) != 4 or any(len(r) != 4 for r in self.matrix):
            _fail(self.name, "the boundary matrix must be 4 x 4")
        if len(self.integrals) != len(self.integrands):
            _fail(self.name, "one integrand per integral symbol")
        for what, exprs, allowed in (
                ("beta_of, dispersion", (self.beta_of, self.dispersion), {self.alpha}),
                ("condition, matrix", (self.condition, *[e for r in self.matrix for e in r]), {self.alpha, self.beta}),
                ("functions", tuple(e for r in self.functions for e in r), {self.xi, self.alpha, self.beta}),
                ("integrands", self.integrands, {self.xi, *self.phis}),
                ("growth", (self.growth,), {*self.integrals, self.omega}),
                ("initial", (self.initial,), {self.ak, self.bk, self.omega})):
            for e in exprs:
                if not isinstance(e, sp.Basic):
                    _fail(self.name, f"{what} must be SymPy expressions (got {type(e).__name__})")
                if e.atoms(sp.core.function.AppliedUndef) or e.has(sp.Integral, sp.Derivative):
                    _fail(self.name, f"{what}: {e} is not a formula of its symbols")
                stray = (e.free_symbols & self.bound_symbols()) - allowed
                if stray:
                    _fail(self.name, f"{what} depends on {sorted(map(str, stray))}")

    @property
    def arguments(self) -> tuple[Arg, ...]:
        return self.args

    def parameter_exprs(self) -> tuple:
        return (self.beta_of, self.dispersion, self.condition, *[e for r in self.matrix for e in r],
                *[e for r in self.functions for e in r], *self.integrands, self.growth, self.initial) + \
            tuple(c for c, _ in self.refuse)

    def bound_symbols(self) -> frozenset:
        return frozenset({self.alpha, self.beta, self.xi, *self.phis, *self.integrals, self.omega, self.ak,
                          self.bk})

    def time_argument(self) -> str | None:
        return None


@record
class NumericFieldBlock(Block):
    """``u(x, t)`` from the numeric modes of the block ``source`` (module docstring); ``refuse`` /
    ``warn``: conditions in ``t`` and the parameters."""

    args: tuple[Arg, ...] = ()
    tau_expr: Any = None
    source: str = ""
    refuse: tuple[Condition, ...] = ()
    warn: tuple[Condition, ...] = ()

    macro: ClassVar[str] = "numeric_field"
    runtime: ClassVar[tuple[str, ...]] = ("beam",)

    def validate(self) -> None:
        if [n for n, _ in self.args] != ["x", "t"]:
            _fail(self.name, "a field takes the arguments (x, t)")
        if not isinstance(self.tau_expr, sp.Basic):
            _fail(self.name, "tau_expr must be a SymPy expression")
        if not self.source.isidentifier():
            _fail(self.name, f"source {self.source!r} is not a function name")
        for c, m in self.refuse + self.warn:
            if not (isinstance(c, sp.Basic) and isinstance(m, str)):
                _fail(self.name, "refuse and warn must be (SymPy condition, message) pairs")

    @property
    def arguments(self) -> tuple[Arg, ...]:
        return self.args

    def parameter_exprs(self) -> tuple:
        return (self.tau_expr,) + tuple(c for c, _ in self.refuse + self.warn)

    def sources(self) -> tuple[str, ...]:
        return (self.source,)
