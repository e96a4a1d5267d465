"""The objects block macros see: :class:`FunctionContext` (one generated function) and
:class:`ModuleContext` (the module), plus small helpers for literals and docstrings.

A macro (``perturb/templates/*.j2`` or ``perturb/<engine>/templates/*.j2``) is called with one
:class:`FunctionContext` ``f`` and may use: ``f.block`` (the typed IR block, :mod:`perturb.ir.blocks`), ``f.name``,
``f.args`` (positional names), ``f.params`` (the :class:`~perturb.ir.Param` records the function takes),
``f.signature(leading=None, params=None)``, ``f.check_lines(scalar_params=False)``,
``f.broadcast_lines()``, ``f.time_lines()``, ``f.shape_line()``, ``f.bind(symbol, pyname)``,
``f.print(expr)``, ``f.cse(exprs, real=True, full=None)``, ``f.formula_lines(names, exprs)``,
``f.text(expr)``, ``f.subset(exprs)``, ``f.given(params)``, ``f.module_source_params(name)``.
"""

from __future__ import annotations

import keyword
import textwrap
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from .. import __version__
from ..ir import Block, ModuleIR, Param
from .printing import CodegenError, print_numpy, realify
from .stable import STABLE_FUNCTIONS, bounded, stable_forms


def _check_identifier(name: str, what: str) -> str:
    if not name.isidentifier() or keyword.iskeyword(name) or name.startswith("_") or name == "other":
        raise CodegenError(f"{what} name {name!r} is not usable as a Python keyword argument")
    return name


def _sstr(expr: Any) -> str:
    return sp.sstr(expr) if isinstance(expr, sp.Basic) else str(expr)


def _wrap(text: str, indent: str, width: int = 96) -> list[str]:
    return textwrap.wrap(text, width=width, initial_indent=indent, subsequent_indent=indent + "    ",
                         break_long_words=False, break_on_hyphens=False) or [indent]


def wrap_code(line: str, indent: str = "    ", width: int = 100) -> str:
    """Break a long line of generated expression code at spaces inside brackets (implicit line
    joining), continuation lines indented four more; ``line`` must hold no string literals.
    An assignment ``x = expr`` gets its right-hand side parenthesised so that it can break."""
    if len(indent) + len(line) <= width:
        return line
    lhs, sep, rhs = line.partition(" = ")
    if sep and lhs.isidentifier() and not _one_group(rhs):
        line = f"{lhs} = ({rhs})"
    out, current, depth = [], "", 0
    for token in line.split(" "):
        candidate = f"{current} {token}" if current else token
        if current and depth > 0 and len(indent) + 4 * bool(out) + len(candidate) > width:
            out.append(current)
            current = token
        else:
            current = candidate
        depth += token.count("(") + token.count("[") - token.count(")") - token.count("]")
    out.append(current)
    return ("\n" + indent + "    ").join(out)


def _one_group(code: str) -> bool:
    """True when ``code`` is one bracketed group ``( ... )`` (its first bracket closes at the end)."""
    if not (code.startswith("(") and code.endswith(")")):
        return False
    depth = 0
    for i, c in enumerate(code):
        depth += {"(": 1, ")": -1}.get(c, 0)
        if depth == 0:
            return i == len(code) - 1
    return False


def docstring_text(text: str) -> str:
    """Make ``text`` safe inside a raw triple-quoted docstring."""
    return text.replace('"""', "'''")


def pyliteral(value: Any) -> str:
    """A deterministic Python literal for a constant (numbers as floats, formulas as strings)."""
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, int | sp.Integer):
        return repr(int(value))
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, tuple | list):
        inner = ", ".join(pyliteral(v) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    if isinstance(value, sp.Basic):
        if value.is_number:
            c = complex(sp.N(value, 17))
            return repr(c.real) if c.imag == 0 else repr(c)
        return repr(sp.sstr(value))
    raise CodegenError(f"cannot export constant {value!r} of type {type(value).__name__}")


@dataclass
class FunctionContext:
    """What a block macro needs to write one function (see the module docstring).

    Attributes: ``module``; ``block``; ``args`` (positional Python names); ``params`` (the module
    :class:`~perturb.ir.Param` records this function takes, in module order); ``names`` (symbol →
    Python name used by :meth:`print` and :meth:`cse`).  Methods return code strings or lines; the
    macro does the indentation.
    """

    module: ModuleContext
    block: Block
    args: list[str]
    params: list[Param]
    names: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.block.name

    def signature(self, leading: str | None = None, params: list[Param] | None = None) -> str:
        """``t, *, eps, a=_checks.REQUIRED, beta=0.0, **other`` (``leading`` replaces the positional args)."""
        parts = [leading] if leading else list(self.args)
        parts.append("*")
        parts.append("eps")
        for p in self.params if params is None else params:
            default = "_checks.REQUIRED" if p.default is None else repr(float(p.default))
            parts.append(f"{p.name}={default}")
        parts.append("**other")
        return ", ".join(parts)

    def subset(self, exprs: Any) -> list[Param]:
        """This function's params that occur in ``exprs``."""
        free: set = set()
        for e in _flatten(exprs):
            if isinstance(e, sp.Basic | sp.MatrixBase):
                free |= e.free_symbols
        return [p for p in self.params if p.symbol in free]

    def module_source_params(self, name: str) -> list[Param]:
        """Params of the (earlier) function ``name`` of this module."""
        return self.module.contexts[name].params

    def given(self, params: list[Param] | None = None) -> str:
        """``{'a': a, ...}`` source (the parameters as the runtime checks take them)."""
        return self._given(params)

    def _given(self, params: list[Param] | None = None) -> str:
        return "{" + ", ".join(f"{p.name!r}: {p.name}" for p in (self.params if params is None else params)) + "}"

    def input_lines(self, scalar_params: bool = False, args: list[str] | None = None,
                    params: list[Param] | None = None, slow: bool = False, fname: str | None = None) -> list[str]:
        """One call of the runtime's :meth:`Module.inputs` (``perturb/runtime/checks.py``): keywords, eps,
        parameters (and their domain), positional arguments broadcast together, the time argument
        against the validity time; binds ``eps``, the parameters, the arguments and ``_shape``.
        ``slow``: the (only) argument is a slow time, checked against ``eps * validity_time``; ``fname``:
        the function name in messages (default: the block's)."""
        params = self.params if params is None else params
        args = self.args if args is None else args
        names = ", ".join(p.name for p in params) + ("," if len(params) == 1 else "")
        targets = ", ".join(args) + ("," if len(args) == 1 else "")
        call = f"_M.inputs({fname or self.name!r}, eps, {self._given(params)}, other"
        if args:
            call += ", {" + ", ".join(f"{a!r}: {a}" for a in args) + "}"
        tname = self.block.time_argument()
        if slow and args:
            call += f", slow={args[0]!r}"
        elif tname is not None and tname in args:
            call += f", time={tname!r}"
        if scalar_params:
            call += ", scalar=True"
        return [f"eps, ({names}), ({targets}), _shape = {call})"]

    def decorator(self, fname: str | None = None, scalar_params: bool = False, slow: str | None = None,
                  free: tuple[str, ...] = ()) -> str:
        """``@_M.checked('name', ...)``: the runtime's input checks (:meth:`Module.checked` in
        ``perturb/runtime/checks.py``) around the function, with its time argument (the block's
        :meth:`~perturb.ir.Block.time_argument`), or ``slow``, a slow-time argument."""
        opts = []
        tname = self.block.time_argument()
        if slow is not None:
            opts.append(f"slow={slow!r}")
        elif tname is not None:
            opts.append(f"time={tname!r}")
        if scalar_params:
            opts.append("scalar=True")
        if free:
            opts.append(f"free={tuple(free)!r}")
        return f"@_M.checked({', '.join([repr(fname or self.name), *opts])})"

    def argument_doc(self, leading: str | None = None, returns: str = "") -> list[str]:
        """Docstring lines: the positional arguments (``leading`` replaces them), the keywords, ``returns``."""
        args = leading or (f"{', '.join(self.args)} (array_like, broadcast together)" if self.args else "none")
        keywords = ", ".join(["eps (0 < eps <= 0.3)"] + [p.name for p in self.params])
        return _wrap(f"Arguments: {args}; keywords: {keywords} (see PARAMETERS).{returns}", "    ")

    def shape_of(self, args: list[str] | None = None, params: list[Param] | None = None) -> str:
        """``_checks.shape(<args>, <params>)`` source: the broadcast shape inside a checked function."""
        names = list(self.args if args is None else args) + [p.name for p in (self.params if params is None
                                                                             else params)]
        return "_checks.shape(" + ", ".join(names) + ")"

    def call_keywords(self, params: list[Param] | None = None) -> str:
        """``eps=eps, mu=mu, ...`` (to call a source's undecorated function)."""
        return ", ".join(["eps=eps"] + [f"{p.name}={p.name}" for p in (self.params if params is None else params)])

    # the four steps of :meth:`input_lines` one by one (for block macros that need them apart)
    def check_lines(self, scalar_params: bool = False) -> list[str]:
        """Keyword, required-parameter, eps and parameter (value and domain) checks."""
        names = ", ".join(p.name for p in self.params) + ("," if len(self.params) == 1 else "")
        flag = ", scalar=True" if scalar_params else ""
        return [f"eps, ({names}), _, _ = _M.inputs({self.name!r}, eps, {self._given()}, other{flag})"]

    def broadcast_lines(self) -> list[str]:
        """Broadcast the positional args together (and check the parameters' shapes against them)."""
        if not self.args:
            return []
        targets = ", ".join(self.args) + ("," if len(self.args) == 1 else "")
        args = "{" + ", ".join(f"{a!r}: {a}" for a in self.args) + "}"
        return [f"({targets}) = _M.broadcast({self.name!r}, {args}, {self._given()})"]

    def time_lines(self) -> list[str]:
        """Warn when the time argument leaves [0, validity_time]."""
        tname = self.block.time_argument()
        if tname is None:
            return []
        return [f"_M.check_time({self.name!r}, {tname}, eps, {self._given()})"]

    def bind(self, symbol: sp.Symbol, pyname: str) -> str:
        """Make ``symbol`` print as ``pyname`` in this function; returns ``""`` (for templates)."""
        self.names[symbol] = pyname
        return ""

    def _prepare(self, expr: Any) -> Any:
        """``expr`` with removable singularities in stable form; notes the runtime modules it needs."""
        expr = stable_forms(sp.sympify(expr))
        if isinstance(expr, sp.Basic | sp.MatrixBase) and expr.has(*STABLE_FUNCTIONS):
            self.module.runtime_used.add("stable")
        return expr

    def print(self, expr: Any) -> str:
        """numpy code of ``expr`` with this function's symbol names (stable forms, :mod:`.stable`)."""
        return print_numpy(self._prepare(expr), self.names)

    def cse(self, exprs: Any, real: bool = True, full: str | None = None) -> tuple[list[tuple[str, str]], list[str]]:
        """Common subexpressions of ``exprs``: ``([(temp, code), ...], [output code, ...])``.

        Temporaries are ``_x0, _x1, ...`` (deterministic).  With ``real``, conjugate pairs are folded
        into real parts first (:func:`~perturb.codegen.printing.realify`).  With ``full`` (the name of
        a shape variable), each output is wrapped in ``_checks.full(..., shape)``; a matrix output becomes an
        array of shape ``(rows, cols) + shape``.
        """
        exprs = [sp.sympify(e) for e in (exprs if isinstance(exprs, tuple | list) else (exprs,))]
        if real:
            exprs = [realify(e) for e in exprs]
        exprs = [self._prepare(e) for e in exprs]
        symbols = sp.numbered_symbols("_x")
        temps, reduced = sp.cse(exprs, symbols=symbols, order="canonical")
        flat = []   # every statement flat and of bounded size (stable.bounded)
        for sym, value in temps:
            extra, (value,) = bounded([value], symbols)
            flat += [*extra, (sym, value)]
        extra, reduced = bounded(list(reduced), symbols)
        flat += extra
        names = dict(self.names)
        lines = []
        for sym, value in flat:
            lines.append((str(sym), print_numpy(value, names)))
            names[sym] = str(sym)
        def one(original: Any, e: Any) -> str:
            code = print_numpy(e, names)
            if _needs_real(e) and isinstance(original, sp.Expr) and original.is_extended_real:
                code = f"numpy.real({code})"
            return f"_checks.full({code}, {full})" if full else code

        outs = []
        for original, e in zip(exprs, reduced):
            if isinstance(e, sp.MatrixBase):
                rows = ["[" + ", ".join(one(original[i, j], e[i, j]) for j in range(e.cols)) + "]"
                        for i in range(e.rows)]
                outs.append("numpy.array([" + ", ".join(rows) + "])")
            else:
                outs.append(one(original, e))
        return lines, outs

    def call_summary(self) -> str:
        """``name(t, *, eps, ...)`` for the module docstring."""
        return f"{self.name}({', '.join([*self.block.call_arguments(), '*', 'eps', '...'])})"

    def summary_lines(self) -> list[str]:
        """Formula lines of this function for the module docstring (the block's :meth:`formulas`)."""
        pairs = self.block.formulas()
        return self.formula_lines([n for n, _ in pairs], [e for _, e in pairs], indent="    ")

    def states_line(self) -> str:
        """``_s0, _s1 = source.__wrapped__(_checks.full(tau_expr, shape), eps=eps, p=p, ...)`` of a composite
        block (the source's undecorated function: the inputs were checked here)."""
        source = self.block.source
        kw = self.call_keywords(self.module_source_params(source))
        states = ", ".join(f"_s{i}" for i in range(len(self.block.states)))
        states += "," if len(self.block.states) == 1 else ""
        # the parameters are scalars (the source integrates a flow) and the arguments broadcast
        # together: the states have the shape of the first argument
        first = self.block.arguments[0][0]
        tau = f"_checks.full({self.print(self.block.tau_expr)}, {first}.shape)"
        return f"{states} = {source}.__wrapped__({tau}, {kw})"

    def codes(self, exprs: Any) -> list[str]:
        """:meth:`print` of each of ``exprs``."""
        return [self.print(e) for e in _flatten(exprs)]

    def texts(self, exprs: Any) -> list[str]:
        """:meth:`text` of each of ``exprs``."""
        return [self.text(e) for e in _flatten(exprs)]

    def line(self, code: str, indent: str = "    ") -> str:
        """``code`` (an expression line, no string literals) wrapped to 100 columns at ``indent``."""
        return wrap_code(code, indent)

    def rate_names(self) -> list[str]:
        """``["dr/dtau", ...]`` for an ode block's docstring."""
        return list(self.block.rate_names())

    def shape_line(self) -> str:
        """``_shape = _checks.shape(...)``: the broadcast shape of the args and params."""
        names = list(self.args) + [p.name for p in self.params]
        return "_shape = _checks.shape(" + ", ".join(names) + ")"

    def formula_lines(self, lhs: list[str], exprs: Any, indent: str = "    ") -> list[str]:
        """Docstring lines ``lhs = formula`` (plain text, wrapped); a formula of more than
        :data:`FORMULA_NODES` nodes is named, not shown (the appendix has it)."""
        out = []
        for name, e in zip(lhs, exprs):
            size = _nodes(e)
            text = None
            if size <= FORMULA_NODES:
                try:
                    text = self.text(e)
                except RecursionError:
                    text = None
            if text is None:
                text = (f"(a formula of {size} nodes, too large to show here; generated/{self.module.ir.name}.tex "
                        "has the derivation)")
            out += _wrap(f"{name} = {text}", indent)
        return out

    def text(self, expr: Any) -> str:
        """Plain-text formula in this function's argument and parameter names."""
        return self.module.text(expr, {s: n for s, n in self.names.items()
                                       if n.isidentifier() and not n.startswith("_")})


@dataclass
class ModuleContext:
    """Module-wide data for the templates."""

    ir: ModuleIR
    source: str
    sha256: str
    contexts: dict = field(default_factory=dict)
    runtime_used: set = field(default_factory=set)   # runtime modules the printed expressions call

    @property
    def header(self) -> str:
        return (f"# generated by perturb {__version__} from {self.source} (sha256 {self.sha256}) — do not edit; "
                f"run `perturb regen {self.ir.name}`")

    def text(self, expr: Any, extra: dict | None = None) -> str:
        """Plain-text formula with symbols renamed to their Python keywords (``epsilon`` → ``eps``)."""
        if isinstance(expr, sp.MatrixBase):
            return str(sp.Matrix(expr))  # Matrix([[...]]), as wave 1 printed it
        if not isinstance(expr, sp.Basic):
            return str(expr)
        names = {**self.param_names(), **(extra or {})}
        rename = {s: sp.Symbol(n) for s, n in names.items() if isinstance(s, sp.Symbol) and s.name != n
                  and n.isidentifier()}
        return sp.sstr(expr.xreplace(rename))

    def condition_lines(self) -> list[str]:
        """``_checks.Condition(names, test, message, refuse, measure)`` source, one per condition of the IR."""
        order = [self.ir.eps] + [p.symbol for p in self.ir.params]
        names = self.param_names()
        out = []
        for c in self.ir.conditions:
            exprs = [c.test] + ([c.measure] if c.measure is not None else [])
            self.params_of(exprs, set())  # undeclared symbols refused
            free = set().union(*(e.free_symbols for e in exprs))
            syms = [s for s in order if s in free]
            args = ", ".join(names[s] for s in syms)
            tup = "(" + ", ".join(repr(names[s]) for s in syms) + ("," if len(syms) == 1 else "") + ")"
            test = f"lambda {args}: {print_numpy(c.test, names)}"
            measure = "None" if c.measure is None else f"lambda {args}: {print_numpy(c.measure, names)}"
            out.append(f"_checks.Condition({tup}, {test}, {c.message!r}, {c.refuse!r}, {measure})")
        return out

    def param_names(self) -> dict[sp.Symbol, str]:
        names = {self.ir.eps: "eps"}
        for p in self.ir.params:
            names[p.symbol] = _check_identifier(p.name, "parameter")
        return names

    def params_of(self, exprs: list[Any], exclude: set) -> list[Param]:
        """Module params whose symbols occur in ``exprs``, in module order."""
        free: set = set()
        for e in exprs:
            if isinstance(e, sp.Basic | sp.MatrixBase):
                free |= e.free_symbols
        unknown = free - exclude - {self.ir.eps} - {p.symbol for p in self.ir.params}
        if unknown:
            bad = ", ".join(sorted(str(s) for s in unknown))
            raise CodegenError(f"module {self.ir.name}: expressions use undeclared symbol(s) {bad}; "
                               "declare them as module params or block args")
        return [p for p in self.ir.params if p.symbol in free and p.symbol not in exclude]


#: formulas larger than this are not printed into docstrings
FORMULA_NODES = 3000


def _nodes(expr: Any) -> int:
    """Number of nodes of ``expr`` (a SymPy tree or matrix), iteratively (no recursion limit)."""
    if isinstance(expr, sp.MatrixBase):
        return sum(_nodes(e) for e in expr)
    if not isinstance(expr, sp.Basic):
        return 1
    count, stack = 0, [expr]
    while stack:
        e = stack.pop()
        count += 1
        stack.extend(e.args)
    return count


def _needs_real(expr: Any) -> bool:
    """True when ``expr`` still has complex parts outside the real parts taken by ``realify``."""
    if not isinstance(expr, sp.Basic):
        return False
    stripped = expr.replace(lambda e: isinstance(e, sp.re | sp.im), lambda e: sp.Symbol("_real"))
    return stripped.has(sp.I) or stripped.has(sp.conjugate)


def _flatten(values: Any) -> list[Any]:
    return list(values) if isinstance(values, tuple | list) else [values]
