"""The intermediate representation handed from the derivation engine to code generation.

A derivation ends in a :class:`ModuleIR`: the parameters of the problem, a tuple of :class:`Block`
records (one per function of the generated module) and the :class:`~perturb.log.Derivation` log.
Templates only ever see this record and strings already printed from it; nothing downstream of the
IR does algebra.

Blocks
------
Each block is rendered by the jinja2 macro named ``block.macro`` (``perturb/templates``).  The core
macros and the ``data`` keys they read:

``"expr"`` — ``name(<args>, *, eps, <params>)`` returning ``outputs`` evaluated with numpy.
    ``args``: tuple of ``(pyname, Symbol)``, positional array arguments, broadcast together;
    ``outputs``: tuple of SymPy expressions or matrices (one output is returned bare, several as a tuple);
    ``output_names``: tuple of str, one per output (docstrings).

``"ode"`` — ``name(tau, *, eps, <params>, <initial>)``: solves the slow-flow system
    ``d states/d tau = rhs`` from ``tau = 0`` with numpy alone (piecewise Chebyshev collocation, Picard
    iteration, intervals accepted by the decay of their Chebyshev coefficients to 1e-13) and returns an
    array of shape ``(len(states),) + np.shape(tau)``.  Also emits ``name_rhs(tau, y, *, eps, <params>)``.
    ``states``: tuple of Symbols; ``rhs``: tuple of expressions in ``tau``, states and parameters;
    ``tau``: the slow-time Symbol; ``initial``: tuple of expressions in the parameters (e.g. ``a0*cos(beta0)``)
    giving the states at ``tau = 0``, in the order of ``states``; optional ``matrix``: the four entries of
    ``M`` when ``rhs = M states`` (two states, constant ``M``): then ``exp(tau M)`` in closed form.

``"composite"`` — ``name(<args>, *, eps, <params>)``: evaluates ``outputs`` after obtaining ``states``
    from the ``"ode"`` block named ``source`` at slow time ``tau_expr`` (an expression in the args, e.g.
    ``eps*t``).  ``args``, ``outputs``, ``output_names`` as for ``"expr"``; ``states``, ``source``,
    ``tau_expr``.

Every block may also carry ``time`` (the name of the argument checked against ``validity_time``; default
an argument called ``t``).  ``"expr"`` outputs may be matrices (returned with shape ``(rows, cols) +``
the broadcast shape) and a block may have no positional arguments.  Non-core blocks list the expressions
whose symbols are parameters in ``extra_exprs`` and their internal symbols in ``locals``.

Problem classes may add macros of their own (e.g. an infinite mode chain); the macro's file documents
the keys it reads.  All ``data`` values are SymPy objects, str, int, or tuples of these.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from .log import Derivation


@dataclass(frozen=True)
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


@dataclass(frozen=True)
class Block:
    """One function of a generated module (see the module docstring for the macros)."""

    macro: str
    name: str
    doc: str
    data: tuple[tuple[str, Any], ...]

    @classmethod
    def make(cls, macro: str, name: str, doc: str, **data: Any) -> "Block":
        """Build a block with ``data`` given as keywords (stored sorted, so it is hashable and ordered)."""
        return cls(macro, name, doc, tuple(sorted(data.items())))

    def __getitem__(self, key: str) -> Any:
        for k, v in self.data:
            if k == key:
                return v
        raise KeyError(f"block {self.name!r} ({self.macro}) has no data key {key!r}")

    def get(self, key: str, default: Any = None) -> Any:
        try:
            return self[key]
        except KeyError:
            return default


@dataclass(frozen=True)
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

    def block(self, name: str) -> Block:
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(f"module {self.name!r} has no block {name!r}")
