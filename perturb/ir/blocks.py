"""Typed, frozen IR blocks: one record per function of a generated module.

Every block is a frozen dataclass derived from :class:`Block`, validated on construction
(``__post_init__`` -> :meth:`Block.validate`), hashable (SymPy objects, str, int and tuples of them;
matrices are stored as ``ImmutableMatrix``).  Code generation dispatches on the block's class: the class
attribute :attr:`Block.macro` names the jinja2 macro that prints it, and the methods below tell the code
generator everything else it needs (which symbols are parameters, which are bound inside the function,
which names the module exports), so that no template ever tests an engine-specific macro name.

Core blocks (macros in ``perturb/templates/blocks.j2``):

:class:`ExprBlock` (``"expr"``)
    ``name(<args>, *, eps, <params>)`` returning ``outputs`` evaluated with numpy.
:class:`OdeBlock` (``"ode"``)
    ``name(tau, *, eps, <params>, <initial>)`` solving ``d states/d tau = rhs`` from ``tau = 0``
    (closed form ``exp(tau M)`` when ``matrix`` is given, else the runtime's piecewise Chebyshev
    collocation), plus ``name_rhs(tau, y, *, eps, <params>)``.
:class:`CompositeBlock` (``"composite"``)
    ``name(<args>, *, eps, <params>)`` evaluating ``outputs`` after obtaining ``states`` from the
    :class:`OdeBlock` named ``source`` at slow time ``tau_expr``.

Problem classes add their own subclasses (e.g. ``perturb/ir/field.py``) with their own macros.
"""

from __future__ import annotations

import keyword
from dataclasses import fields
from typing import Any, ClassVar

import sympy as sp

from ..core.frozen import record
from ..errors import PerturbError

Arg = tuple[str, sp.Symbol]
_TAU = sp.Symbol("tau")


class IRError(PerturbError):
    """An IR block was built with inconsistent data (an engine bug, reported by name)."""


def _fail(block: str, msg: str) -> None:
    raise IRError(f"IR block {block!r}: {msg}")


def freeze(value: Any) -> Any:
    """``value`` made hashable: lists -> tuples, matrices -> ``ImmutableMatrix`` (recursively)."""
    if isinstance(value, sp.MatrixBase):
        return sp.ImmutableMatrix(value)
    if isinstance(value, list | tuple):
        return tuple(freeze(v) for v in value)
    return value


def _identifier(block: str, name: Any, what: str) -> str:
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        _fail(block, f"{what} {name!r} is not a Python identifier")
    return name


def _free(exprs: Any) -> set:
    out: set = set()
    for e in exprs if isinstance(exprs, tuple | list) else (exprs,):
        if isinstance(e, sp.Basic | sp.MatrixBase):
            out |= e.free_symbols
        elif isinstance(e, tuple | list):
            out |= _free(e)
    return out


@record
class Block:
    """Base class of every IR block: one function of the generated module.

    Attributes
    ----------
    name:
        The Python name of the function.
    doc:
        Its docstring (first line: a one-line summary for the module docstring).

    Subclasses set :attr:`macro` and override the methods below where the default does not fit.
    """

    name: str
    doc: str

    #: the jinja2 macro that prints this block (``perturb/templates/*.j2`` or an engine's templates)
    macro: ClassVar[str] = ""
    #: standard-library modules the printed function needs (``import math`` ...)
    stdlib: ClassVar[tuple[str, ...]] = ()
    #: modules of ``perturb/runtime`` the printed function calls (imported as ``_NAME``)
    runtime: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        _identifier(self.name, self.name, "function name")
        if self.name.startswith("_"):
            _fail(self.name, "function names must not start with '_'")
        if not isinstance(self.doc, str):
            _fail(self.name, f"doc must be a str (got {type(self.doc).__name__})")
        for f in fields(self):  # normalise to hashable values
            if f.name not in ("name", "doc"):
                object.__setattr__(self, f.name, freeze(getattr(self, f.name)))
        self.validate()

    def validate(self) -> None:
        """Check the block's data (raise :class:`IRError`); subclasses extend it."""

    # --- read access by field name (``block["outputs"]``, ``block.data``), for tests and tools ------
    @property
    def data(self) -> tuple[tuple[str, Any], ...]:
        """``((field, value), ...)`` sorted by field name (every field except ``name`` and ``doc``)."""
        return tuple(sorted((f.name, getattr(self, f.name)) for f in fields(self) if f.name not in ("name", "doc")))

    def __getitem__(self, key: str) -> Any:
        for k, v in self.data:
            if k == key:
                return v
        raise KeyError(f"block {self.name!r} ({type(self).__name__}) has no field {key!r}")

    def get(self, key: str, default: Any = None) -> Any:
        try:
            return self[key]
        except KeyError:
            return default

    # --- what code generation asks of every block ---------------------------------------------
    @property
    def arguments(self) -> tuple[Arg, ...]:
        """Positional arguments ``((pyname, Symbol), ...)``, broadcast together."""
        return ()

    def parameter_exprs(self) -> tuple:
        """Expressions whose free symbols (except :meth:`bound_symbols`) are module parameters."""
        return ()

    def bound_symbols(self) -> frozenset:
        """Symbols bound inside the function (arguments, states, slow time, mode index ...)."""
        return frozenset(s for _, s in self.arguments)

    def sources(self) -> tuple[str, ...]:
        """Names of earlier blocks this function calls (it takes their parameters too)."""
        return ()

    def time_argument(self) -> str | None:
        """The argument checked against the validity time (default: an argument called ``t``)."""
        return "t" if any(n == "t" for n, _ in self.arguments) else None

    def exported(self) -> tuple[str, ...]:
        """Names this block adds to the module's ``__all__``."""
        return (self.name,)

    def call_arguments(self) -> tuple[str, ...]:
        """Positional names shown in the module docstring's function list."""
        return tuple(n for n, _ in self.arguments)

    def formulas(self) -> tuple[tuple[str, Any], ...]:
        """``((lhs, expr), ...)`` shown in the module docstring (empty: none)."""
        return ()


def _check_args(block: str, args: tuple) -> None:
    names = set()
    for item in args:
        if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], sp.Symbol)):
            _fail(block, f"arguments must be (name, Symbol) pairs (got {item!r})")
        _identifier(block, item[0], "argument")
        if item[0] in names:
            _fail(block, f"argument {item[0]!r} given twice")
        names.add(item[0])


def _check_outputs(block: str, outputs: tuple, output_names: tuple) -> None:
    if not outputs:
        _fail(block, "needs at least one output")
    for o in outputs:
        if not isinstance(o, sp.Basic | sp.MatrixBase):
            _fail(block, f"outputs must be SymPy expressions or matrices (got {type(o).__name__})")
    if output_names and len(output_names) != len(outputs):
        _fail(block, f"{len(output_names)} output names for {len(outputs)} outputs")
    if not all(isinstance(n, str) for n in output_names):
        _fail(block, "output names must be str")


@record
class ExprBlock(Block):
    """``name(<args>, *, eps, <params>)`` returning ``outputs`` (one bare, several as a tuple).

    ``arguments``: ``((pyname, Symbol), ...)``, broadcast together (may be empty); ``outputs``: SymPy
    expressions or matrices (a matrix output has shape ``(rows, cols) +`` the broadcast shape);
    ``output_names``: one per output (docstrings); ``time``: the argument checked against the validity
    time (``None``: an argument called ``t`` if any).
    """

    args: tuple[Arg, ...] = ()
    outputs: tuple = ()
    output_names: tuple[str, ...] = ()
    time: str | None = None

    macro: ClassVar[str] = "expr"

    def validate(self) -> None:
        _check_args(self.name, self.args)
        _check_outputs(self.name, self.outputs, self.output_names)
        if self.time is not None and self.time not in [n for n, _ in self.args]:
            _fail(self.name, f"time argument {self.time!r} is not an argument")

    @property
    def arguments(self) -> tuple[Arg, ...]:
        return self.args

    def parameter_exprs(self) -> tuple:
        return self.outputs

    def time_argument(self) -> str | None:
        return self.time if self.time is not None else super().time_argument()

    def names_of_outputs(self) -> tuple[str, ...]:
        return self.output_names or ("result",) * len(self.outputs)

    def formulas(self) -> tuple[tuple[str, Any], ...]:
        return tuple(zip(self.names_of_outputs(), self.outputs))


@record
class OdeBlock(Block):
    """``name(tau, *, eps, <params>)`` solving ``d states/d tau = rhs`` from ``states(0) = initial``.

    ``states``: Symbols; ``rhs``: expressions in ``tau``, the states and parameters; ``tau``: the
    slow-time Symbol; ``initial``: expressions in the parameters, one per state; ``matrix``: ``None`` or
    the four entries of a constant ``M`` with ``rhs = M states`` (two states): then ``exp(tau M)`` in
    closed form.  ``frame``: ``None`` or rotation rates ``omega_j`` (one per pair of states
    ``(p_j, q_j)``, states ordered ``p_1..p_n, q_1..q_n``) of a frame
    ``P_j + i Q_j = (p_j + i q_j) e^{-i omega_j tau}`` in which the flow is autonomous;
    ``frame_rhs``: its right-hand side in the same state symbols (standing for ``P, Q``), integrated
    instead and rotated back.
    """

    states: tuple[sp.Symbol, ...] = ()
    rhs: tuple = ()
    tau: sp.Symbol = _TAU
    initial: tuple = ()
    matrix: tuple | None = None
    frame: tuple | None = None
    frame_rhs: tuple | None = None

    macro: ClassVar[str] = "ode"
    runtime: ClassVar[tuple[str, ...]] = ("collocation",)

    def validate(self) -> None:
        if not self.states or not all(isinstance(s, sp.Symbol) for s in self.states):
            _fail(self.name, "states must be a non-empty tuple of Symbols")
        if len(set(self.states)) != len(self.states):
            _fail(self.name, "states repeat")
        if len(self.rhs) != len(self.states) or len(self.initial) != len(self.states):
            _fail(self.name, f"{len(self.states)} states need as many rhs and initial values "
                  f"(got {len(self.rhs)} and {len(self.initial)})")
        if not isinstance(self.tau, sp.Symbol) or self.tau in self.states:
            _fail(self.name, "tau must be a Symbol distinct from the states")
        if _free(self.initial) & (set(self.states) | {self.tau}):
            _fail(self.name, "initial values must not depend on the states or tau")
        if self.matrix is not None:
            if len(self.states) != 2 or len(self.matrix) != 4:
                _fail(self.name, "a closed-form matrix needs two states and four entries")
            if _free(self.matrix) & (set(self.states) | {self.tau}):
                _fail(self.name, "the matrix must be constant (free of the states and tau)")
        if (self.frame is None) != (self.frame_rhs is None):
            _fail(self.name, "frame and frame_rhs go together")
        if self.frame is not None:
            if len(self.states) % 2 or len(self.frame) != len(self.states) // 2 or len(self.frame_rhs) != len(self.states):
                _fail(self.name, "a rotating frame needs pairs of states, one rate per pair and a full rhs")
            if _free(self.frame) & (set(self.states) | {self.tau}) or self.tau in _free(self.frame_rhs):
                _fail(self.name, "the frame's rates must be constant and its rhs free of tau")

    def parameter_exprs(self) -> tuple:
        return self.rhs + self.initial + (self.matrix or ()) + (self.frame or ()) + (self.frame_rhs or ())

    def bound_symbols(self) -> frozenset:
        return frozenset(self.states) | {self.tau}

    def time_argument(self) -> str | None:
        return None

    def exported(self) -> tuple[str, ...]:
        return (f"{self.name}_rhs", self.name)

    def call_arguments(self) -> tuple[str, ...]:
        return ("tau",)

    def rate_names(self) -> tuple[str, ...]:
        return tuple(f"d{s}/d{self.tau}" for s in self.states)

    def formulas(self) -> tuple[tuple[str, Any], ...]:
        return tuple(zip(self.rate_names(), self.rhs))


@record
class CompositeBlock(ExprBlock):
    """``name(<args>, *, eps, <params>)``: ``outputs`` after ``states = source(tau_expr)``.

    ``source`` names an earlier :class:`OdeBlock`; ``tau_expr`` is an expression in the arguments (e.g.
    ``eps*t``); ``states`` the source's states, as they occur in ``outputs``.
    """

    states: tuple[sp.Symbol, ...] = ()
    source: str = ""
    tau_expr: Any = None

    macro: ClassVar[str] = "composite"

    def validate(self) -> None:
        super().validate()
        _identifier(self.name, self.source, "source")
        if not self.states or not all(isinstance(s, sp.Symbol) for s in self.states):
            _fail(self.name, "states must be a non-empty tuple of Symbols")
        if not isinstance(self.tau_expr, sp.Basic):
            _fail(self.name, "tau_expr must be a SymPy expression")

    def parameter_exprs(self) -> tuple:
        return self.outputs + (self.tau_expr,)

    def bound_symbols(self) -> frozenset:
        return super().bound_symbols() | frozenset(self.states)

    def sources(self) -> tuple[str, ...]:
        return (self.source,)
