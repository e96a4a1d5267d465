"""The LaTeX presentation pass: the derivation log as a journal appendix prints it.

:func:`present` maps the engine's :class:`~perturb.log.Step` records to display steps.  The mathematics
is unchanged (every rewrite is an identity, checked numerically at fixed rational points before it is
accepted); only its shape is chosen for a reader:

* **Closed forms** (:func:`closed_form`) in textbook shape: the exponentials of one slow time written as
  powers of ``E = e^{-s}``; every root or logarithm of a rational function of ``E`` brought to
  *content x primitive polynomial collected in E* (the van der Pol amplitude
  ``a0/sqrt(-a0^2(-1 + e^{-tau})/4 + e^{-tau})`` becomes ``2 a0/sqrt(a0^2 + (4 - a0^2) e^{-tau})``);
  ``log(c/q)`` with a constant ``c`` as ``-log(q/c)``; the constant terms of a sum merged with the
  rational terms' values at ``s = 0`` (``f = f(0) + (f - f(0))``), so the initial value stands alone.
* **Linear differential equations** wider than a line (:func:`collect_derivatives`): terms
  collected by derivative, each coefficient expanded in the small parameter only to the order of the
  derivation (``= O(eps^{N+1})``) with every eps-dependent harmonic phase kept whole and named
  (``sin(t(pi + eps delta))`` -> ``sin(Omega t)``, ``Omega = pi + eps delta``), and coefficients wider than
  :data:`NAME_WIDTH` named ``c_{ij}`` (the coefficient of the i-th derivative in the first variable and
  the j-th in the second) and defined below the equation; an equation ``= 0`` shown exactly is multiplied
  by the common denominator of its coefficients.
* A **Piecewise inside an expression** (never legible in an exponent) is named and defined below.
* A **SymPy boolean** among the equations (``Eq(N, Matrix)`` evaluates to ``False``) is an engine bug
  and raises :class:`~perturb.codegen.printing.CodegenError` naming the step.
* A step with equations but no prose whose title starts with *Solvability* gets its sentence.

Every rewrite is bounded: expressions with more than :data:`MAX_OPS` operations are shown as derived,
and only polynomial-time operations (expand, together, cancel, collect, factor of small polynomials)
are used -- the bound is on size, not wall time, so the output is the same on every machine.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.logic.boolalg import BooleanAtom

from ..errors import PerturbError
from ..log import Step

#: expressions with more operations than this are displayed as derived (no rewriting attempted)
MAX_OPS = 400
#: polynomials with more terms, or more symbols, than this are not factored
MAX_FACTOR_TERMS = 16
MAX_FACTOR_SYMBOLS = 5
#: sums with more distinct sines and cosines than this are not collected by them
MAX_TRIG_ATOMS = 8
#: a coefficient printed wider than this (units of :func:`~.latex_printing.visual_len`) is named
NAME_WIDTH = 16.0
#: fixed points (30-digit floats: exact rationals can make SymPy's arithmetic slow) at which every
#: rewrite is checked (deterministic)
_PROBES = tuple(sp.Float(x, 30) for x in ("0.4285714", "0.4545454", "0.1538461", "1.4", "0.4444444",
                                           "0.3529411", "0.4736842", "0.3478260", "0.3448275", "0.3870967"))


class PresentationError(PerturbError):
    """A log step cannot be typeset (an engine bug, e.g. a SymPy boolean among its equations)."""


def _ops(expr: sp.Basic) -> int:
    return int(sp.count_ops(expr))


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    """``a == b`` at three sets of fixed points (complex-valued expressions allowed; unknown
    functions and their derivatives are treated as independent symbols)."""
    if a.has(sp.Sum, sp.Integral) or b.has(sp.Sum, sp.Integral):
        return False                      # no numerical test of an infinite sum: keep what was derived
    opaque = sorted((a.atoms(sp.Derivative) | b.atoms(sp.Derivative)), key=sp.default_sort_key)
    rep = {d: sp.Dummy(f"d{i}") for i, d in enumerate(opaque)}
    a, b = a.xreplace(rep), b.xreplace(rep)
    funcs = sorted({f for e in (a, b) for f in e.atoms(AppliedUndef)}, key=sp.default_sort_key)
    rep = {f: sp.Dummy(f"f{i}") for i, f in enumerate(funcs)}
    a, b = a.xreplace(rep), b.xreplace(rep)
    syms = sorted(a.free_symbols | b.free_symbols, key=sp.default_sort_key)
    for shift, scale in ((0, 1), (3, 1), (5, 9)):
        # the third set leaves the narrow band (0.15, 1.4): symbols not known to be positive are
        # negative there and the others large, so a rewrite true only on part of the domain (a
        # branch of a root or logarithm chosen by sign) is refused
        point = {s: _PROBES[(i + shift) % len(_PROBES)] * (scale if s.is_positive or scale == 1 else -1)
                 for i, s in enumerate(syms)}
        try:
            va, vb = complex(a.xreplace(point).evalf(20)), complex(b.xreplace(point).evalf(20))
        except (TypeError, ValueError, ZeroDivisionError):
            return False
        if not (math.isfinite(abs(va)) and math.isfinite(abs(vb))):
            return False
        if abs(va - vb) > 1e-10 * max(1.0, abs(va)):
            return False
    return True


def _accept(old: sp.Expr, new: sp.Expr) -> sp.Expr:
    return new if new != old and _same(old, new) else old


# --- closed forms -------------------------------------------------------------------------------

def _even_factor(poly: sp.Expr) -> sp.Expr:
    """``factor`` that does not split squares: a symbol occurring only in even powers is factored as
    one variable (``4 - a^2 - 4E + a^2 E = (a^2 - 4)(E - 1)``, not ``(a - 2)(a + 2)(E - 1)``)."""
    if (len(sp.Add.make_args(poly)) > MAX_FACTOR_TERMS or _ops(poly) > MAX_OPS or poly.has(sp.I)
            or len(poly.free_symbols) + len(poly.atoms(AppliedUndef)) > MAX_FACTOR_SYMBOLS):
        return poly                       # multivariate (or Gaussian) factoring is not bounded enough
    back = {}
    work = poly
    for s in sorted(poly.free_symbols, key=sp.default_sort_key):
        z = sp.Dummy(s.name)
        trial = work.subs(s**2, z)
        if not trial.has(s) and trial.has(z):
            work, back[z] = trial, s**2
    try:
        return sp.factor(work).xreplace(back)
    except (sp.PolynomialError, NotImplementedError):
        return poly


def _shape(p: sp.Expr, E: sp.Symbol | None) -> tuple[sp.Expr, sp.Expr]:
    """``(content, primitive)`` of the polynomial ``p``: the primitive collected in ``E``, its sign
    chosen so that its E-free part reads positive."""
    p = sp.expand(p)
    c, prim = p.as_content_primitive()
    if prim.is_number:
        return c * prim, sp.Integer(1)
    if E is not None and prim.has(E):
        lead = prim.subs(E, 0)
        if lead != 0 and _negative(lead):
            c, prim = -c, sp.expand(-prim)
        prim = sp.collect(prim, E, func=_factor_if_product)
    return c, prim


def _negative(e: sp.Expr) -> bool:
    """Whether ``e`` reads with a leading minus (its numeric term, else the whole, extracts one)."""
    numbers = [a for a in sp.Add.make_args(e) if a.is_number]
    return bool((numbers[0] if numbers else e).could_extract_minus_sign())


def _factor_if_product(e: sp.Expr) -> sp.Expr:
    """``_even_factor(e)`` when it is a genuine product (not only a sign or a number pulled out)."""
    if not e.is_Add:
        return e
    f = _even_factor(e)
    if f.is_Mul and sum(1 for a in f.args if not a.is_number) >= 2:
        return f
    return e


def _quotient(num_c: sp.Expr, num: sp.Expr, den_c: sp.Expr, den: sp.Expr, back: dict | None = None) -> sp.Expr:
    """``(num_c num)/(den_c den)`` kept in that shape (SymPy would distribute the rational content);
    ``back`` (``{E: exp(-s)}``) is substituted first, since any later substitution re-evaluates."""
    num, den = sp.sympify(num), sp.sympify(den)
    if back:
        num, den = num.xreplace(back), den.xreplace(back)
    c = sp.Rational(1) * num_c / den_c
    parts = [x for x in (num,) if x != 1]
    if den != 1:
        parts.append(sp.Pow(den, -1, evaluate=False))
    body = sp.Mul(*parts, evaluate=False) if len(parts) > 1 else (parts[0] if parts else sp.Integer(1))
    if c == 1:
        return body
    if c == -1:
        return sp.Mul(-1, body, evaluate=False)
    return sp.Mul(c, body, evaluate=False)


def _polynomial_form(expr: sp.Expr, E: sp.Symbol | None) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """A rational function as ``(num content, num primitive, den content, den primitive)``."""
    num, den = sp.fraction(sp.together(expr))
    return (*_shape(num, E), *_shape(den, E))


def _positive_factors(expr: sp.Expr, E: sp.Symbol) -> sp.Expr:
    """A product with every sum factor written with its numeric term positive (``(1 - E)(4 - a^2)``);
    the signs taken out are collected in front."""
    sign, out = 1, []
    for f in sp.Mul.make_args(expr):
        base, exp = (f.base, f.exp) if isinstance(f, sp.Pow) else (f, sp.Integer(1))
        if base.is_Add and exp.is_Integer and _negative(base):
            base = sp.expand(-base)
            sign *= (-1) ** int(exp)
        out.append(sp.Pow(base, exp, evaluate=False) if exp != 1 else base)
    return sp.Mul(sign, *out, evaluate=False) if sign == -1 else sp.Mul(*out, evaluate=False)


def _exp_variable(expr: sp.Expr) -> tuple[sp.Expr, sp.Symbol] | None:
    """``(s, E)`` when every exponential in ``expr`` is ``exp(n s)`` for integers n and one ``s``."""
    args = sorted({e.args[0] for e in expr.atoms(sp.exp)}, key=sp.default_sort_key)
    if not args:
        return None
    s = -args[0] if args[0].could_extract_minus_sign() else args[0]
    for a in args:
        r = sp.cancel(a / s)
        if not r.is_Integer:
            return None
    return s, sp.Dummy("E")


def _merge_constants(expr: sp.Expr, E: sp.Symbol) -> sp.Expr:
    """``sum`` = its constant part plus the rational-in-E terms minus their value at E = 1 (s = 0)."""
    if not expr.is_Add:
        return expr
    rational, constant, other = [], [], []
    transcendental = (sp.log, sp.exp, sp.sin, sp.cos, sp.sinh, sp.cosh, AppliedUndef)
    for term in expr.args:
        if term.has(*transcendental) or any(not p.exp.is_Integer for p in term.atoms(sp.Pow)):
            other.append(term)
        elif term.has(E):
            rational.append(term)
        else:
            constant.append(term)
    if not rational or not constant:
        return expr
    r = sp.Add(*rational)
    r0 = sp.cancel(r.subs(E, 1))
    if r0 == 0 or r0.has(sp.zoo, sp.nan):
        return expr
    base = sp.Add(*constant)
    merged = sp.expand(base + r0)
    if len(sp.Add.make_args(merged)) >= len(sp.Add.make_args(base)):
        return expr                              # merging would not shorten the constant part
    num, den = sp.fraction(sp.together(r - r0))
    nc, nprim = sp.expand(num).as_content_primitive()
    dc, dprim = _shape(den, E)
    rest = _quotient(nc, _positive_factors(_even_factor(nprim), E), dc, dprim)
    return sp.Add(merged, rest, *other, evaluate=False)


def closed_form(expr: sp.Expr) -> sp.Expr:
    """``expr`` in textbook shape (see the module docstring); ``expr`` itself when nothing applies."""
    if not isinstance(expr, sp.Expr) or _ops(expr) > MAX_OPS or expr.has(sp.Piecewise, sp.Sum, sp.Integral):
        return expr
    found = _exp_variable(expr)
    if found is None:
        return expr
    s, E = found
    to_E = {e: E ** (-sp.cancel(e.args[0] / s)) for e in expr.atoms(sp.exp)}
    work = expr.xreplace(to_E)

    def visit(e: sp.Basic) -> sp.Basic:
        if e.is_Atom or not e.has(E):
            return e
        e = e.func(*[visit(a) for a in e.args])
        if isinstance(e, sp.Pow) and not e.exp.is_Integer and e.base.has(E):
            nc, num, dc, den = _polynomial_form(e.base, E)
            c = sp.Rational(1) * nc / dc
            if c.is_negative:         # (c X)^p = c^p X^p holds for c > 0 only: keep the sign inside
                c, num = -c, sp.Mul(-1, num, evaluate=False)
            return c ** e.exp * (num / den) ** e.exp
        if isinstance(e, sp.log):
            nc, num, dc, den = _polynomial_form(sp.cancel(e.args[0]), E)
            if num == 1 and den != 1 and (sp.Rational(1) * nc / dc).is_positive:
                return sp.Mul(-1, sp.log(_quotient(dc, den, nc, 1, back)), evaluate=False)
            return sp.log(_quotient(nc, num, dc, den, back))
        return e

    back = {E: sp.exp(-s)}
    out = _merge_constants(visit(work), E).xreplace(back)
    return _accept(expr, out)


# --- linear differential equations ---------------------------------------------------------------

def _derivative_key(d: sp.Basic) -> tuple:
    order = sum(n for _, n in d.variable_count) if isinstance(d, sp.Derivative) else 0
    return (-int(order), sp.default_sort_key(d))


def _taylor(expr: sp.Expr, eps: sp.Symbol, order: int) -> sp.Expr:
    """The Taylor polynomial of ``expr`` in ``eps`` to ``eps**order`` (by differentiation)."""
    out, d = sp.Integer(0), expr
    for n in range(order + 1):
        out += sp.cancel(d.subs(eps, 0)) * eps**n / sp.factorial(n)
        d = sp.diff(d, eps)
    return out


@dataclass
class _Names:
    """Names handed out in one appendix (so that a name is never defined twice)."""

    used: set[str] = field(default_factory=set)
    frequencies: dict[sp.Expr, sp.Symbol] = field(default_factory=dict)
    letters: dict[tuple, str] = field(default_factory=dict)
    entries: dict[sp.Expr, sp.Expr] = field(default_factory=dict)

    def fresh(self, candidates: Iterable[str]) -> sp.Symbol:
        for c in candidates:
            if c not in self.used:
                self.used.add(c)
                return sp.Symbol(c)
        raise PresentationError("no free display name left")  # pragma: no cover


def _phases(expr: sp.Expr, eps: sp.Symbol, names: _Names, where: list) -> sp.Expr:
    """Harmonic arguments ``t (c + eps d)`` -> ``Omega t``: the phase is never expanded in eps."""
    rep = {}
    for f in sorted(expr.atoms(sp.sin, sp.cos), key=sp.default_sort_key):
        arg = f.args[0]
        if not arg.has(eps) or not arg.is_Mul:
            continue
        indep, dep = arg.as_independent(eps)
        if not dep.is_Add or indep == 1:
            continue
        if dep not in names.frequencies:
            sym = names.fresh(["Omega", "Omega_1", "Omega_2", "Omega_3"])
            names.frequencies[dep] = sym
            where.append(sp.Eq(sym, dep, evaluate=False))
        rep[f] = f.func(names.frequencies[dep] * indep)
    return expr.xreplace(rep)


def _cleared(coeffs: dict) -> dict:
    """The coefficients of an equation ``sum c_D D = 0`` multiplied by their common denominator
    (when that is not a number): ``D/l^2 - D'/l^2 = 0`` is shown as ``D - D' = 0``."""
    dens = [sp.fraction(sp.together(c))[1] for c in coeffs.values()]
    if all(d.is_number for d in dens) or any(_ops(d) > MAX_OPS // 4 for d in dens):
        return coeffs
    common = sp.factor(sp.lcm_list(dens)) if len(dens) > 1 else dens[0]
    return {k: sp.factor(sp.cancel(c * common)) if _ops(c) < MAX_OPS // 2 else sp.cancel(c * common)
            for k, c in coeffs.items()}


def collect_derivatives(expr: sp.Expr, eps: sp.Symbol | None, order: int, names: _Names,
                        where: list, *, name_coefficients: bool, homogeneous: bool = False) -> sp.Expr | None:
    """``expr`` (linear in the derivatives of unknown functions) as sum c_D D, coefficients expanded to
    ``eps**order`` (the caller writes ``= O(eps^{order+1})``) and named when wide; None when ``expr``
    is not linear in them or too large."""
    from .latex_printing import AppendixLatexPrinter, visual_len

    if _ops(expr) > 4 * MAX_OPS:
        return None
    derivs = sorted(expr.atoms(sp.Derivative), key=_derivative_key)
    funcs = sorted((f for f in expr.atoms(AppliedUndef)), key=sp.default_sort_key)
    if not derivs:
        return None
    dummies = {d: sp.Dummy(f"d{i}") for i, d in enumerate(derivs + funcs)}
    work = expr.xreplace({d: dummies[d] for d in derivs}).xreplace({f: dummies[f] for f in funcs})
    if work.has(*derivs) or work.has(*funcs):
        return None
    coeffs = {}
    for key, d in dummies.items():
        c = sp.diff(work, d)
        if c.has(*dummies.values()):
            return None                         # not linear in the unknowns
        if c != 0:
            coeffs[key] = c
    rest = sp.expand(work.subs({d: 0 for d in dummies.values()}))
    if homogeneous and rest == 0 and eps is None:
        coeffs = _cleared(coeffs)
    printer = AppendixLatexPrinter(eps=eps)
    terms = []
    single = len({k.expr if isinstance(k, sp.Derivative) else k for k in coeffs}) == 1
    for key in sorted(coeffs, key=_derivative_key):
        c = coeffs[key]
        if eps is not None and c.has(eps):
            c = _phases(c, eps, names, where)
            c = _taylor(c, eps, order)
        c = sp.collect(sp.expand(c), eps, func=sp.factor_terms) if eps is not None else sp.factor_terms(c)
        if name_coefficients and single and visual_len(printer.doprint(c)) > NAME_WIDTH:
            sym = _coefficient_name(key, names, eps is not None)
            where.append(sp.Eq(sym, c, evaluate=False))
            c = sym
        terms.append(sp.Mul(c, key, evaluate=False) if c != 1 else key)
    if rest != 0:
        terms.append(rest)
    return sp.Add(*terms, evaluate=False)


def _coefficient_name(key: sp.Basic, names: _Names, truncated: bool) -> sp.Symbol:
    """``c_{ij}``: i, j the orders of the derivative in the function's arguments; ``C_{ij}`` for an
    equation shown exactly (no eps), accents for the next function; never a name used before."""
    f = key.expr if isinstance(key, sp.Derivative) else key
    counts = [0] * len(f.args)
    if isinstance(key, sp.Derivative):
        for v, n in key.variable_count:
            if v in f.args:
                counts[list(f.args).index(v)] += int(n)
    index = "".join(map(str, counts))
    slot = (f.func, truncated)
    letters = ([r"c", r"\tilde{c}", r"\hat{c}", r"\bar{c}", r"\check{c}"] if truncated else
               [r"C", r"\tilde{C}", r"\hat{C}", r"\bar{C}", r"\check{C}"])
    if slot not in names.letters:
        taken = set(names.letters.values())
        names.letters[slot] = next((x for x in letters if x not in taken), letters[-1])
    sym = sp.Symbol(f"{names.letters[slot]}_{{{index}}}")
    if sym.name in names.used:
        taken = set(names.letters.values())
        names.letters[slot] = next((x for x in letters if x not in taken and f"{x}_{{{index}}}" not in names.used),
                                   letters[-1])
        sym = sp.Symbol(f"{names.letters[slot]}_{{{index}}}")
    names.used.add(sym.name)
    return sym


# --- the pass ----------------------------------------------------------------------------------

def _nested_piecewise(expr: sp.Expr, names: _Names, where: list, defined: dict) -> sp.Expr:
    rep = {}
    for p in sorted(expr.atoms(sp.Piecewise), key=sp.default_sort_key):
        if p == expr:
            continue
        if p not in defined:
            defined[p] = names.fresh([r"theta", r"vartheta", r"psi"])
            where.append(sp.Eq(defined[p], p, evaluate=False))
        rep[p] = defined[p]
    return expr.xreplace(rep) if rep else expr


def _wide(expr: sp.Basic, eps: sp.Symbol | None, width: float) -> bool:
    from .latex_printing import AppendixLatexPrinter, visual_len

    return visual_len(AppendixLatexPrinter(eps=eps).doprint(expr)) > width


def present(steps: Iterable[Step], *, eps: sp.Symbol | None, order: int, line_width: float) -> list[Step]:
    """The display version of ``steps`` (see the module docstring)."""
    names = _Names()
    steps = list(steps)
    defined: dict = {}
    out = []
    for step in steps:
        eqs, labels = [], []
        step_labels = list(step.labels) + [""] * (len(step.equations) - len(step.labels))
        # names shown so far (a later step may refer to a name defined here: the fixed-domain step's
        # c_ij are the coefficients named in the scaled equation)
        names.used |= {x.name for eq in step.equations if isinstance(eq, sp.Basic) for x in eq.free_symbols}
        for eq, label in zip(step.equations, step_labels):
            if isinstance(eq, BooleanAtom) or eq is True or eq is False:
                raise PresentationError(
                    f"step {step.title!r} logs the SymPy boolean {eq} where an equation was meant (an "
                    "Eq that SymPy evaluated: log it with evaluate=False)")
            where: list = []
            shown = _equation(eq, eps, order, names, where, defined, line_width)
            eqs.append(shown)
            labels.append(label)
            if where:
                eqs.append(r"\intertext{where}")
                labels.append("")
                eqs.extend(where)
                labels.extend([""] * len(where))
        prose = step.prose
        if not prose.strip() and step.equations and step.title.startswith("Solvability"):
            prose = "The secular terms above vanish when"
        out.append(Step(step.title, prose, tuple(eqs), tuple(labels)))
    return out


def _known(expr: sp.Basic, names: _Names) -> sp.Basic:
    """Named phases (``sin(Omega t)``) and matrix entries (``M_{12}``) substituted where they occur."""
    if names.frequencies and isinstance(expr, sp.Basic):
        rep = {}
        for f in sorted(expr.atoms(sp.sin, sp.cos), key=sp.default_sort_key):
            for freq, sym in names.frequencies.items():
                q = sp.cancel(f.args[0] / freq)
                if q.is_Symbol:                      # sin(t (pi + eps delta)) -> sin(Omega t)
                    rep[f] = f.func(sym * q)
        expr = expr.xreplace(rep) if rep else expr
    if names.entries and isinstance(expr, sp.Basic):
        expr = expr.xreplace(names.entries)
    return expr


def _trig_shape(expr: sp.Expr, eps, width: float) -> sp.Expr:
    """A wide sum of sines and cosines: arguments factored (``pi xi + pi k xi`` -> ``pi xi (k + 1)``),
    terms collected by sine and cosine with factored coefficients; kept only when it prints narrower."""
    if not isinstance(expr, sp.Expr) or not expr.has(sp.sin, sp.cos) or _ops(expr) > MAX_OPS:
        return expr
    if not _wide(expr, eps, width):
        return expr
    trig = {f: f.func(sp.factor_terms(f.args[0])) for f in expr.atoms(sp.sin, sp.cos)}
    work = expr.xreplace(trig)

    def shape_sum(add: sp.Expr) -> sp.Expr:
        atoms = sorted(add.atoms(sp.sin, sp.cos), key=sp.default_sort_key)
        if not atoms or len(atoms) > MAX_TRIG_ATOMS or len(add.args) > 3 * MAX_FACTOR_TERMS:
            return add
        return sp.collect(sp.expand(add, deep=False), atoms, func=lambda c: _factor_if_product(sp.expand(c))
                          if len(sp.Add.make_args(sp.expand(c))) <= MAX_FACTOR_TERMS else c)

    if work.is_Add:
        work = shape_sum(work)
    elif work.is_Mul:
        work = sp.Mul(*[shape_sum(f) if f.is_Add else f for f in work.args])
    from .latex_printing import AppendixLatexPrinter, visual_len

    p = AppendixLatexPrinter(eps=eps)
    if visual_len(p.doprint(work)) < visual_len(p.doprint(expr)):
        return _accept(expr, work)
    return expr


def _matrix(eq: sp.Eq, names: _Names, where: list) -> sp.Eq:
    """``M = [[...]]`` with wide entries: the entries named ``M_{ij}`` and defined below; later
    equations show the names."""
    from .latex_printing import AppendixLatexPrinter, visual_len

    lhs, rhs = eq.lhs, eq.rhs
    if not isinstance(lhs, sp.Symbol) or not isinstance(rhs, sp.MatrixBase):
        return eq
    p = AppendixLatexPrinter()
    if not any(visual_len(p.doprint(e)) > NAME_WIDTH / 2 and e.is_Add for e in rhs):
        return eq
    out = rhs.as_mutable()
    for i in range(rhs.rows):
        for j in range(rhs.cols):
            e = rhs[i, j]
            if e.is_number or e.is_Symbol:
                continue
            sym = sp.Symbol(f"{lhs.name}_{{{i + 1}{j + 1}}}")
            names.used.add(sym.name)
            names.entries[e] = sym
            names.entries[sp.expand(-e)] = -sym
            where.append(sp.Eq(sym, e, evaluate=False))
            out[i, j] = sym
    return sp.Eq(lhs, sp.ImmutableMatrix(out), evaluate=False)


def _equation(eq, eps, order, names, where, defined, line_width):
    if isinstance(eq, str) or not isinstance(eq, sp.Basic):
        return eq
    if isinstance(eq, sp.Eq):
        if isinstance(eq.rhs, sp.MatrixBase) and isinstance(eq.lhs, sp.Symbol):
            return _matrix(eq, names, where)
        eq = sp.Eq(_known(eq.lhs, names), _known(eq.rhs, names), evaluate=False)
        lhs, rhs = eq.lhs, eq.rhs
        if isinstance(rhs, sp.MatrixBase) or isinstance(lhs, sp.MatrixBase):
            return eq
        rhs = _nested_piecewise(rhs, names, where, defined) if rhs.has(sp.Piecewise) else rhs
        if rhs == 0 and lhs.has(sp.Derivative) and (_wide(lhs, eps, line_width) or _fractional(lhs)):
            shown = _differential(lhs, eps, order, names, where)
            return sp.Eq(lhs, rhs, evaluate=False) if shown is None else shown
        rhs = _trig_shape(closed_form(rhs), eps, line_width)
        return sp.Eq(lhs, rhs, evaluate=False)
    if isinstance(eq, sp.Expr) and eq.has(sp.Derivative) and _wide(eq, eps, line_width):
        shown = _differential(eq, eps, order, names, where)
        return eq if shown is None else shown
    return eq


def _fractional(expr: sp.Expr) -> bool:
    """Whether every term of ``expr`` shares a non-numeric denominator (cleared for display)."""
    if _ops(expr) > MAX_OPS or not expr.is_Add:
        return False
    dens = [sp.fraction(t)[1] for t in expr.args]
    return all(not d.is_number for d in dens) and len(set(dens)) == 1


def _differential(expr, eps, order, names, where):
    truncate = eps is not None and expr.has(eps) and _eps_degree(expr, eps) > order
    local: list = []
    shown = collect_derivatives(expr, eps if truncate else None, order, names, local,
                                name_coefficients=True, homogeneous=not truncate)
    if shown is None:
        return None
    where.extend(local)
    rhs = sp.Order(eps ** (order + 1)) if truncate else sp.Integer(0)
    return sp.Eq(shown, rhs, evaluate=False)


def _eps_degree(expr: sp.Expr, eps: sp.Symbol) -> float:
    """Highest power of eps in ``expr`` as written (eps in a denominator: an infinite series)."""
    best: float = 0
    for p in sp.preorder_traversal(expr):
        if p == eps:
            best = max(best, 1)
        elif isinstance(p, sp.Pow) and p.base == eps and p.exp.is_Integer:
            best = max(best, int(p.exp))
        elif isinstance(p, sp.Pow) and p.exp.is_negative and p.base.has(eps):
            return math.inf
    return best
