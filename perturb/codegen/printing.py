"""SymPy printer subclasses used by code generation.

Everything is customised through ``_print_<Class>`` methods (never by editing printed strings):

* :class:`NumpyCodePrinter` prints expressions as numpy code.  Symbols are printed through an explicit
  name map (argument, parameter, state or CSE temporary); a symbol outside the map is an error, so a
  generated function can never silently refer to an undefined name.  ``conjugate`` (unsupported by
  SymPy's printer) becomes ``numpy.conjugate`` and sums of complex-conjugate pairs ``z + conj(z)`` are
  printed as ``2*numpy.real(z)`` by :func:`realify`, the only place a real part is taken.
* :class:`AppendixLatexPrinter` (in :mod:`perturb.codegen.latex_printing`, re-exported here) prints
  LaTeX for the appendix.
"""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from ..errors import PerturbError
from .latex_printing import AppendixLatexPrinter, latex, visual_len  # noqa: F401 - re-exported


class CodegenError(PerturbError):
    """The IR cannot be turned into code (an engine bug or an unsupported construct)."""


def realify(expr: sp.Basic) -> sp.Basic:
    """Rewrite every sum containing a term ``z`` and its conjugate as ``... + 2*re(z)``.

    ``A e^{iT} + conj(A) e^{-iT}`` becomes ``2*re(A e^{iT})``: the printed code then computes the real
    solution exactly (no complex round-off left in the imaginary part, no ``.real`` taken blindly).
    Applied bottom-up; terms are paired in ``default_sort_key`` order, so the result is deterministic.
    """
    if not isinstance(expr, sp.Basic) or expr.is_Atom:
        return expr
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(realify)
    args = [realify(a) for a in expr.args]
    if args != list(expr.args):
        expr = expr.func(*args)
    if not expr.is_Add:
        return expr
    terms = sorted(expr.args, key=sp.default_sort_key)
    used = [False] * len(terms)
    where: dict = {}
    for i, term in enumerate(terms):
        where.setdefault(term, []).append(i)
    out = []
    for i, term in enumerate(terms):
        if used[i]:
            continue
        conj = sp.conjugate(term)
        partner = None
        if conj != term:   # the first unused later copy of the conjugate (linear time, not quadratic)
            partner = next((j for j in where.get(conj, ()) if j > i and not used[j]), None)
        if partner is None:
            out.append(term)
        else:
            used[partner] = True
            out.append(2 * sp.re(term, evaluate=False))
        used[i] = True
    return sp.Add(*out, evaluate=False) if len(out) > 1 else out[0]


class NumpyCodePrinter(NumPyPrinter):
    """numpy printer with an explicit symbol → Python-name map.

    Parameters
    ----------
    names:
        ``{Symbol: python_expression}``, e.g. ``{a: "a", x0: "_x0", A: "y[0]"}``.
    """


    def __init__(self, names: Mapping[sp.Symbol, str]) -> None:
        super().__init__({"fully_qualified_modules": True, "strict": True})
        self.names = dict(names)

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        try:
            return self.names[expr]
        except KeyError:
            known = ", ".join(sorted(str(s) for s in self.names if not str(s).startswith("_x")))
            raise CodegenError(
                f"expression uses the symbol {expr.name!r}, which is neither an argument, a parameter "
                f"nor a state of the function (known: {known})"
            ) from None

    _print_Dummy = _print_Symbol

    def _print_conjugate(self, expr: sp.Expr) -> str:
        return f"{self._module_format('numpy.conjugate')}({self._print(expr.args[0])})"

    def _print_re(self, expr: sp.Expr) -> str:
        return f"{self._module_format('numpy.real')}({self._print(expr.args[0])})"

    def _print_im(self, expr: sp.Expr) -> str:
        return f"{self._module_format('numpy.imag')}({self._print(expr.args[0])})"

    def _print_Rational(self, expr: sp.Rational) -> str:
        # exact rationals become a quotient of integer literals, evaluated in floating point
        return f"{expr.p}/{expr.q}"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return str(expr.p)

    def _nested(self, fn: str, expr: sp.Expr) -> str:
        # numpy.maximum(a, numpy.maximum(b, c)): SymPy's printer uses functools.reduce, which the
        # generated modules do not import (they import numpy only)
        args = sorted(expr.args, key=sp.default_sort_key)
        out = self._print(args[-1])
        for arg in reversed(args[:-1]):
            out = f"{self._module_format(fn)}({self._print(arg)}, {out})"
        return out

    def _print_Max(self, expr: sp.Expr) -> str:
        return self._nested("numpy.maximum", expr)

    def _print_Min(self, expr: sp.Expr) -> str:
        return self._nested("numpy.minimum", expr)

    def _print_log1p_ratio(self, expr: sp.Expr) -> str:
        # removable singularities in stable form (perturb/codegen/stable.py, perturb/runtime/stable.py)
        return f"_stable.log1p_ratio({self._print(expr.args[0])})"

    def _print_expm1_ratio(self, expr: sp.Expr) -> str:
        return f"_stable.expm1_ratio({self._print(expr.args[0])})"

    def _print_Function(self, expr: sp.Expr) -> str:
        raise CodegenError(
            f"expression contains the unevaluated function {expr.func.__name__}(...), which has no "
            "numpy equivalent; the engine must hand code generation symbols, not functions"
        )


def print_numpy(expr: sp.Basic, names: Mapping[sp.Symbol, str]) -> str:
    """Print ``expr`` as numpy code with the symbol map ``names`` (see :class:`NumpyCodePrinter`)."""
    printer = NumpyCodePrinter(names)
    try:
        return printer.doprint(expr)
    except CodegenError:
        raise
    except Exception as exc:  # noqa: BLE001 - PrintMethodNotImplementedError and friends
        raise CodegenError(f"cannot print {sp.sstr(expr)[:120]} as numpy code: {exc}") from None

