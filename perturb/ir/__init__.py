"""The intermediate representation handed from the derivation engine to code generation.

A derivation ends in a :class:`ModuleIR`: the parameters of the problem, a tuple of typed, frozen
blocks (:mod:`.blocks`; one per function of the generated module) and the
:class:`~perturb.log.Derivation` log.  Templates only ever see this record and strings already printed
from it; nothing downstream of the IR does algebra.

Core blocks: :class:`ExprBlock`, :class:`OdeBlock`, :class:`CompositeBlock` (:mod:`.blocks`); problem
classes subclass :class:`Block` (e.g. ``perturb/ir/field.py``).
"""

from __future__ import annotations

from dataclasses import field
from typing import Any

import sympy as sp

from ..core.frozen import record
from ..log import Derivation
from .blocks import (
    Block,
    CompositeBlock,
    ExprBlock,
    IRError,
    OdeBlock,
    freeze,
)

__all__ = ["Block", "CompositeBlock", "Condition", "ExprBlock", "IRError", "ModuleIR", "OdeBlock", "Param",
           "freeze"]


@record
class Param:
    """A parameter of a generated module.

    ``name`` is the keyword in generated code, ``symbol`` the SymPy symbol standing for it in every
    expression of the IR, ``meaning`` a one-line description, ``default`` a default value or ``None``
    (required).
    """

    name: str
    symbol: sp.Symbol
    meaning: str
    default: float | None = None


@record
class Condition:
    """A parameter domain the derivation assumes, checked by every evaluator that takes its symbols.

    ``test``: a SymPy relational or boolean in ``eps`` and module parameters, *true outside* the domain
    (e.g. ``omega_1 <= 0``, ``eps*a_0**2 > 3/10``); ``message``: why, and what to change (``{value}`` is
    replaced by the largest ``measure`` where the test holds); ``refuse``: ``ValueError`` instead of a
    ``ValidityWarning``.
    """

    test: sp.Basic
    message: str
    refuse: bool = False
    measure: sp.Expr | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.test, sp.Basic) or not isinstance(self.message, str):
            raise IRError(f"condition {self.test!r}: test must be a SymPy boolean and message a str")


@record
class ModuleIR:
    """Everything code generation needs to write ``generated/NAME.py`` and ``generated/NAME.tex``.

    Attributes
    ----------
    name:
        Module name (the derivation's file stem).
    title:
        Human title, e.g. ``"Free Duffing oscillator"``.
    kind:
        ``"oscillator"`` or ``"continuum"``.
    eps:
        The small-parameter symbol.
    params:
        Module parameters (``eps`` excluded), in the order they are documented.
    blocks:
        Functions of the module, in output order.
    derivation:
        The engine's log; the appendix renders it.
    validity_time:
        Expression in ``eps`` (and parameters) for the time up to which the approximation is claimed
        (``T/eps``); evaluators warn past it.
    order:
        Expansion order the derivation was carried to.
    summary:
        A few lines (plain text) on what was derived, for ``perturb list`` and the module docstring.
    constants:
        Named numeric or symbolic constants to export (e.g. ``("FREQUENCY_CORRECTION", expr)``).
    conditions:
        :class:`Condition` records: the parameter domain of the derivation (refused or warned).
    """

    name: str
    title: str
    kind: str
    eps: sp.Symbol
    params: tuple[Param, ...]
    blocks: tuple[Block, ...]
    derivation: Derivation
    validity_time: sp.Expr
    order: int
    summary: str = ""
    constants: tuple[tuple[str, Any], ...] = field(default_factory=tuple)
    conditions: tuple[Condition, ...] = ()

    def __post_init__(self) -> None:
        names = [b.name for b in self.blocks]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise IRError(f"module {self.name!r}: block name(s) {', '.join(dup)} used twice")
        for b in self.blocks:
            if not isinstance(b, Block):
                raise IRError(f"module {self.name!r}: {b!r} is not an IR block")
        object.__setattr__(self, "blocks", tuple(self.blocks))
        object.__setattr__(self, "params", tuple(self.params))
        object.__setattr__(self, "constants", freeze(tuple(self.constants)))
        object.__setattr__(self, "conditions", tuple(self.conditions))

    def block(self, name: str) -> Block:
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(f"module {self.name!r} has no block {name!r}")
