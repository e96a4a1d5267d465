"""The LaTeX printer of the appendix (:class:`AppendixLatexPrinter`) and its width measure.

Customised through ``_print_<Class>`` methods, never by editing printed strings:

* terms of a sum in textbook order (:meth:`AppendixLatexPrinter.term_key`): by power of the small
  parameter, then highest derivative first, then positive before negative, simple before long; the
  complex-conjugate marker ``cc`` last -- ``x'' + x + \\varepsilon x^3``, not SymPy's ``\\varepsilon x^3 + x + x''``;
* unknown functions without their argument lists (``x_0``, ``w_0``, ``A_{k+1}``: an integer first
  argument becomes a subscript), except where an equation defines the function (its left-hand side,
  :meth:`AppendixLatexPrinter.definition`; not for the terms ``x_n(T_0, T_1, ...)`` of a multiple-scales
  expansion, whose time scales the text states once) or an argument is not a bare symbol (``A_k(0)``);
  derivatives as ``\\frac{\\partial^2 w_0}{\\partial T_0^2}``;
* ``exp(-x)`` stays a factor ``e^{-x}`` (never ``1/e^{x}``); ``Re``/``Im`` upright;
* :meth:`AppendixLatexPrinter.lines` breaks long sums over several lines of an ``align``.
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.printing.latex import LatexPrinter
from sympy.printing.precedence import PRECEDENCE

_TEX_COMMAND = re.compile(r"\\(left|right|big|Big|bigg|Bigg)[lr]?(?![a-zA-Z])|\\(operatorname|mathrm|text)(?![a-zA-Z])")
_TEX_NAME = re.compile(r"\\[a-zA-Z]+")


def _brace_group(s: str, i: int) -> tuple[str, int]:
    """The ``{...}`` group starting at ``s[i]`` (or the single character there) and the index after it."""
    if i < len(s) and s[i] == "{":
        depth = 0
        for j in range(i, len(s)):
            depth += {"{": 1, "}": -1}.get(s[j], 0)
            if depth == 0:
                return s[i + 1:j], j + 1
        return s[i + 1:], len(s)
    return s[i:i + 1], i + 1


def visual_len(tex: str) -> float:
    """Rough printed width of a LaTeX math string, in units of one ordinary math character (~5.5 pt).

    Sizing commands and braces count nothing, any other command one character, characters in super-
    and subscripts 0.7, binary operators and relations (with their spacing) 2.4, ``\\frac{a}{b}`` the
    wider of a and b.
    """
    width, i = 0.0, 0
    while True:
        j = tex.find("\\frac", i)
        if j < 0:
            return width + _flat_len(tex[i:])
        width += _flat_len(tex[i:j])
        num, k = _brace_group(tex, j + 5)
        den, k = _brace_group(tex, k)
        width += max(visual_len(num), visual_len(den)) + 0.5
        i = k


def _flat_len(tex: str) -> float:
    s = _TEX_COMMAND.sub("", tex)
    s = s.replace("\\qquad", "MMMM").replace("\\quad", "MM")
    s = _TEX_NAME.sub("x", s)
    width, depth, script_depths, pending = 0.0, 0, [], False
    for c in s:
        if c in "^_":
            pending = True
            continue
        if c == "{":
            depth += 1
            if pending:
                script_depths.append(depth)
                pending = False
            continue
        if c == "}":
            if script_depths and script_depths[-1] == depth:
                script_depths.pop()
            depth -= 1
            continue
        if c == " " or c == "&":
            continue
        if pending or script_depths:
            width += 0.7
            pending = False
        elif c in "+-=<>":
            width += 2.4
        else:
            width += 1.0
    return width


class AppendixLatexPrinter(LatexPrinter):
    """LaTeX printer of the appendix.

    ``max_width`` is the budget, in characters of printed width (:func:`visual_len`), of one displayed
    line; :meth:`lines` breaks sums longer than that after whole terms.  ``eps`` is the small
    parameter, used to order the terms of a sum by its power.
    """

    def __init__(self, max_width: int = 80, eps: sp.Symbol | None = None, **settings) -> None:
        super().__init__(settings)
        self.max_width = max_width
        self.eps = eps
        self._full_args = False

    def _print_Symbol(self, expr: sp.Symbol, style: str = "plain") -> str:
        # the small parameter in the usual typography: epsilon_1 -> \varepsilon_{1}
        if expr.name == "epsilon" or expr.name.startswith("epsilon_"):
            return r"\varepsilon" + super()._print_Symbol(sp.Symbol("x" + expr.name[7:]), style=style)[1:]
        # trailing primes (``beta'``) would hide the Greek name from SymPy's name splitting
        name = expr.name
        primes = len(name) - len(name.rstrip("'"))
        if primes and name.rstrip("'"):
            return super()._print_Symbol(sp.Symbol(name.rstrip("'")), style=style) + "'" * primes
        return super()._print_Symbol(expr, style=style)

    # --- term order ----------------------------------------------------------------------------
    def term_key(self, term: sp.Expr) -> tuple:
        """Sort key of a term of a sum: (power of eps, -derivative order, sign, size, SymPy's key)."""
        if isinstance(term, sp.Symbol) and term.name == "cc":
            return (1 << 30,)
        power = 0
        if self.eps is not None and term.has(self.eps):
            for f in sp.Mul.make_args(term):
                if f == self.eps:
                    power += 1
                elif isinstance(f, sp.Pow) and f.base == self.eps and f.exp.is_number:
                    power += f.exp
        return (power, -_derivative_order(term), bool(term.could_extract_minus_sign()),
                sp.count_ops(term), sp.default_sort_key(term))

    def _as_ordered_terms(self, expr: sp.Expr, order=None) -> list:
        if isinstance(expr, sp.Add):
            terms = sorted(expr.args, key=self.term_key)
            numbers = [a for a in terms if a.is_number]
            if numbers and all(a.is_number or (a.as_coeff_Mul()[1].is_Symbol and a.is_integer)
                               for a in terms) and not any(
                                   a.could_extract_minus_sign() for a in terms if not a.is_number):
                # an index: k + 1, n - 2 (the constant last)
                return [a for a in terms if not a.is_number] + numbers
            return terms
        return super()._as_ordered_terms(expr, order=order)

    # --- functions and derivatives -------------------------------------------------------------
    def definition(self, expr: sp.Basic) -> str:
        """``expr`` printed with the argument lists of its functions (the left-hand side of a
        definition such as ``x_0(T_0, T_1) = ...``)."""
        saved, self._full_args = self._full_args, True
        try:
            return self.doprint(expr)
        finally:
            self._full_args = saved

    def _print_Function(self, expr: sp.Expr, exp=None) -> str:
        if not isinstance(expr, AppliedUndef):
            return super()._print_Function(expr, exp)
        name = self._print_Symbol(sp.Symbol(expr.func.__name__))
        args = list(expr.args)
        if len(args) > 1 and args[0].is_integer:
            name = _subscript(name, self._print(args[0]))
            args = args[1:]
        if exp is not None:
            name = f"{name}^{{{exp}}}"
        timescales = all(re.fullmatch(r"T_\{?\d+\}?", getattr(a, "name", "")) for a in args)
        if (self._full_args and not timescales) or not all(isinstance(a, sp.Symbol) for a in args):
            return name + r"\left(" + ", ".join(self._print(a) for a in args) + r"\right)"
        return name

    def _print_Derivative(self, expr: sp.Derivative) -> str:
        f = expr.expr
        if isinstance(f, sp.Symbol):
            d = "d"
        elif not isinstance(f, AppliedUndef):
            return super()._print_Derivative(expr)
        else:
            d = r"\partial" if len(f.args) - (1 if len(f.args) > 1 and f.args[0].is_integer else 0) > 1 else "d"
        saved, self._full_args = self._full_args, False
        try:
            head = self._print(f)
        finally:
            self._full_args = saved
        dim, below = 0, []
        for v, n in expr.variable_count:
            dim += n
            var = self._print(v)
            below.append(f"{d} {var}" if n == 1 else f"{d} {self.parenthesize_super(var)}^{{{n}}}")
        top = d if dim == 1 else f"{d}^{{{dim}}}"
        return r"\frac{" + f"{top} {head}" + "}{" + " ".join(below) + "}"

    def _print_Pow(self, expr: sp.Pow) -> str:
        # an unknown function raised to a power: x^{3}, not x^{3}(t)
        if isinstance(expr.base, AppliedUndef) and expr.exp.is_Integer and expr.exp > 1:
            return self._print_Function(expr.base, exp=self._print(expr.exp))
        return super()._print_Pow(expr)

    def _print_re(self, expr: sp.Expr, exp=None) -> str:
        return r"\operatorname{Re}\left(" + self._print(expr.args[0]) + r"\right)"

    def _print_im(self, expr: sp.Expr, exp=None) -> str:
        return r"\operatorname{Im}\left(" + self._print(expr.args[0]) + r"\right)"

    def _print_conjugate(self, expr: sp.Expr, exp=None) -> str:
        return r"\overline{" + self._print(expr.args[0]) + "}"

    # --- line breaking -------------------------------------------------------------------------
    #: width of the indentation of continuation lines (``\\qquad``)
    indent = 4.0

    def _fits(self, tex: str) -> bool:
        return visual_len(tex) <= self.max_width - self.indent

    def pieces(self, expr: sp.Basic) -> list[str]:
        """LaTeX chunks of ``expr`` between which a line may break (joined by spaces they print it).

        Sums break after whole terms; a product with a wide sum as a factor becomes
        ``c \\Bigl( term + term ... \\Bigr)`` (fixed-size delimiters may span lines), a quotient with a
        wide numerator ``\\frac{c}{d} \\Bigl( ... \\Bigr)``; recursion goes as deep as needed.
        """
        whole = self._print(expr)
        if self._fits(whole) or not isinstance(expr, sp.Expr):
            return [whole]
        if expr.is_Add:
            out: list[str] = []
            for i, term in enumerate(self._as_ordered_terms(expr, order=None)):
                neg = term.could_extract_minus_sign()
                sub = self.pieces(-term if neg else term)
                if not neg and sub[0].startswith("- "):   # an unevaluated product with a negative factor
                    neg, sub[0] = True, sub[0][2:]
                sub[0] = ("- " if neg else ("+ " if i else "")) + sub[0]
                out.extend(sub)
            return out
        if expr.is_Mul:
            if expr.could_extract_minus_sign():
                sub = self.pieces(-expr)
                sub[0] = "- " + sub[0]
                return sub
            num, den = sp.fraction(expr, exact=True)
            coeff, rest = num.as_coeff_Mul()
            if den != 1:
                out = [r"\frac{" + self._print(coeff) + "}{" + self._print(den) + "}"]
            else:
                out = [] if coeff == 1 else [self._print(coeff)]
            for f in sp.Mul.make_args(rest):
                out.extend(self._factor_pieces(f))
            return out
        if expr.is_Pow and expr.base.is_Add and expr.exp.is_Integer and expr.exp > 0:
            return self._wrapped(expr.base, "^{" + self._print(expr.exp) + "}")
        return [whole]

    def _wrapped(self, inner: sp.Expr, suffix: str = "") -> list[str]:
        sub = self.pieces(inner)
        sub[0] = r"\Bigl(" + sub[0]
        sub[-1] = sub[-1] + r"\Bigr)" + suffix
        return sub

    def _factor_pieces(self, f: sp.Expr) -> list[str]:
        tex = self._print(f)
        if f.is_Add:
            return self._wrapped(f) if not self._fits(tex) else [r"\left(" + tex + r"\right)"]
        if not self._fits(tex):
            return self.pieces(f)
        if isinstance(f, sp.Derivative | sp.Function | sp.Symbol | sp.Pow):
            return [tex]
        return [self.parenthesize(f, PRECEDENCE["Mul"])]

    def lines(self, expr: sp.Basic, lead: float = 0, first: float = 0) -> list[str]:
        """Print ``expr`` as one or more lines, none much wider than ``max_width`` (see :func:`visual_len`).

        ``lead`` is the width to the left of every line (the left column of an ``align``), ``first``
        extra width used on the first line only (e.g. ``= ``); continuation lines are indented by
        :attr:`indent`.  Pieces from :meth:`pieces` are packed greedily.
        """
        whole = self._print(expr)
        if visual_len(whole) + lead + first <= self.max_width or not isinstance(expr, sp.Expr):
            return [whole]
        budget_saved = self.max_width
        self.max_width = budget_saved - lead
        try:
            chunks = self.pieces(expr)
        finally:
            self.max_width = budget_saved
        out: list[str] = []
        current, width = "", first + lead
        for p in chunks:
            w = visual_len(p)
            if current and width + w > self.max_width:
                out.append(current)
                current, width = "", lead + self.indent
            current = f"{current} {p}" if current else p
            width += w
        out.append(current)
        return out


def latex(expr: sp.Basic) -> str:
    """One-line LaTeX of ``expr`` with the appendix printer."""
    return AppendixLatexPrinter().doprint(expr)


def _subscript(name: str, index: str) -> str:
    """``name`` with ``index`` appended to its subscript (``A`` -> ``A_{k}``, ``x_{1}`` -> ``x_{1,k}``)."""
    m = re.fullmatch(r"(.*)_\{(.*)\}", name)
    if m:
        return f"{m.group(1)}_{{{m.group(2)},{index}}}"
    return f"{name}_{{{index}}}"


def _derivative_order(term: sp.Basic) -> int:
    """Highest total order of a derivative in ``term`` (``D_0^2`` operator symbols counted too)."""
    best = 0
    for d in term.atoms(sp.Derivative):
        best = max(best, int(sum(n for _, n in d.variable_count)))
    for s in term.free_symbols:
        m = re.fullmatch(r"D_\{?(\d+)\}?(?:\^\{?(\d+)\}?)?(.*)", getattr(s, "name", ""))
        if m:
            best = max(best, int(m.group(2) or 1))
    return best
