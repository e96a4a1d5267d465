r"""Rewrites applied to every expression before it is printed as numpy code.

* :func:`stable_forms` — removable singularities in numerically stable form.  A quotient
  ``log(X)/D`` with ``X - 1 = c D`` (``c`` regular where ``D -> 0``) is rewritten
  ``c * log1p_ratio(X - 1)`` and ``(exp(Z) - 1)/D`` with ``Z = c D`` as ``c * expm1_ratio(Z)``, where
  ``log1p_ratio(z) = log(1 + z)/z`` and ``expm1_ratio(z) = (e^z - 1)/z`` are evaluated by the runtime
  (``perturb/runtime/stable.py``) without cancellation and with their limit 1 at ``z = 0``.  A
  ``Piecewise((limit, Eq(s, 0)), (e, True))`` whose ``e`` becomes regular at ``s = 0`` (its stable form
  takes the value ``limit`` there) is replaced by that stable form.  A difference of logarithms
  ``c log(X) - c log(Y)`` in a sum is one logarithm ``c log1p(z)``, ``z = (X - Y)/Y`` cancelled
  (``numpy.log1p``: no loss when ``X -> Y``), and ``log1p(z)/D`` with ``z = c D`` is
  ``c log1p_ratio(z)`` as above.  The pattern is found by algebra
  (``cancel``), never by matching printed text, so every module and every engine gets it.
* :func:`bounded` — split expressions of any size into flat statements: sums and products with many
  terms are summed in chunks, and any subexpression larger than a budget becomes a temporary, so that
  no generated statement nests deeper or runs longer than a fixed bound (the Python compiler refuses
  deeply nested expressions with ``RecursionError``).
"""

from __future__ import annotations

from collections.abc import Iterator

import sympy as sp
from sympy.codegen.cfunctions import log1p


class log1p_ratio(sp.Function):  # lower case: printed as the runtime function of the same name
    """``log(1 + z)/z``, 1 at ``z = 0``."""

    @classmethod
    def eval(cls, z):
        if z.is_zero:
            return sp.Integer(1)
        return None

    def _eval_rewrite_as_log(self, z, **kwargs):
        return sp.log(1 + z) / z


class expm1_ratio(sp.Function):  # lower case: printed as the runtime function of the same name
    """``(exp(z) - 1)/z``, 1 at ``z = 0``."""

    @classmethod
    def eval(cls, z):
        if z.is_zero:
            return sp.Integer(1)
        return None

    def _eval_rewrite_as_exp(self, z, **kwargs):
        return (sp.exp(z) - 1) / z


STABLE_FUNCTIONS = (log1p_ratio, expm1_ratio)


def _regular_ratio(num: sp.Expr, den: sp.Expr) -> sp.Expr | None:
    """``num/den`` when the quotient cancels a vanishing factor of ``den`` (``den`` divided by the part
    of it still dividing the quotient is not a number), else ``None``.  The rewrite is an identity in
    any case (``c log1p_ratio(z) = log(1 + z)/D`` wherever ``D != 0``); a factor of ``den`` left in
    the quotient's denominator (``l0`` in ``c = t/l0^2`` for ``D = eps v l0``) was singular in the
    original as well."""
    if den.is_number:
        return None
    ratio = sp.cancel(sp.together(num / den))
    if ratio.is_zero:
        return None
    _, rden = sp.fraction(ratio)
    try:
        removed = sp.cancel(den / sp.gcd(rden, den))
    except (sp.PolynomialError, NotImplementedError):
        return None
    if removed.is_number:
        return None
    return ratio


def _rewrite_mul(expr: sp.Mul) -> sp.Expr:
    num, den = sp.fraction(expr)
    if den == 1:
        return expr
    factors = list(sp.Mul.make_args(num))
    for i, f in enumerate(factors):
        rest = sp.Mul(*(factors[:i] + factors[i + 1:]))
        if isinstance(f, (sp.log, log1p)):
            z = sp.cancel(f.args[0] - 1) if isinstance(f, sp.log) else f.args[0]
            c = _regular_ratio(z, den)
            if c is not None:
                return rest * c * log1p_ratio(z)
        if f.is_Add and len(f.args) == 2 and sp.Integer(-1) in f.args:
            e = next(a for a in f.args if a != -1)
            if isinstance(e, sp.exp):
                z = e.args[0]
                c = _regular_ratio(z, den)
                if c is not None:
                    return rest * c * expm1_ratio(z)
    return expr


def _log_term(term: sp.Expr) -> tuple[sp.Expr, sp.Expr] | None:
    """``(c, X)`` when ``term = c log(X)`` with exactly one logarithm factor and ``c`` free of logs."""
    logs = [f for f in sp.Mul.make_args(term) if isinstance(f, sp.log)]
    if len(logs) != 1:
        return None
    c = sp.Mul(*[f for f in sp.Mul.make_args(term) if f is not logs[0]])
    return None if c.has(sp.log) else (c, logs[0].args[0])


def _rewrite_add(expr: sp.Add) -> sp.Expr:
    """Pairs ``c log(X) - c log(Y)`` of a sum as ``c log1p(z)``, ``z = (X - Y)/Y`` (or ``(Y - X)/X``
    with ``-c``, whichever is smaller), in a deterministic order."""
    terms = list(sp.Add.make_args(expr))
    logs = {i: lt for i, t in enumerate(terms) if (lt := _log_term(t)) is not None}
    if len(logs) < 2:
        return expr
    used: set[int] = set()
    out = []
    for i in sorted(logs):
        if i in used:
            continue
        c, X = logs[i]
        for j in sorted(logs):
            if j <= i or j in used or sp.expand(logs[j][0] + c) != 0:
                continue
            Y = logs[j][1]
            if not (X.is_extended_real and Y.is_extended_real):   # complex logs: log X - log Y may differ
                continue                                        # from log(X/Y) by 2 pi i
            try:
                z1, z2 = sp.cancel((X - Y) / Y), sp.cancel((Y - X) / X)
            except (sp.PolynomialError, NotImplementedError):
                continue
            if z1.is_zero or z1.has(sp.zoo, sp.nan) or z2.has(sp.zoo, sp.nan):
                continue
            first = sp.count_ops(z1) <= sp.count_ops(z2)
            out.append(c * log1p(z1) if first else -c * log1p(z2))
            used |= {i, j}
            break
    if not used:
        return expr
    return sp.Add(*[t for i, t in enumerate(terms) if i not in used], *out)


def _rewrite_piecewise(expr: sp.Piecewise) -> sp.Expr:
    if len(expr.args) != 2:
        return expr
    (lim, cond), (other, default) = expr.args
    if default != sp.true or not isinstance(cond, sp.Eq):
        return expr
    lhs, rhs = cond.args
    sym = lhs if isinstance(lhs, sp.Symbol) and rhs == 0 else rhs if isinstance(rhs, sp.Symbol) and lhs == 0 else None
    if sym is None or not other.has(*STABLE_FUNCTIONS):
        return expr
    at_zero = other.xreplace({sym: sp.Integer(0)})
    if at_zero.has(sp.zoo, sp.nan) or sp.simplify(at_zero - lim) != 0:
        return expr
    return other


def stable_forms(expr):
    """``expr`` with removable singularities of the ``log(1 + z)/z`` and ``(e^z - 1)/z`` kinds in
    stable form (see the module docstring); applied bottom-up."""
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(stable_forms)
    if not isinstance(expr, sp.Basic) or expr.is_Atom or not expr.has(sp.log, sp.exp):
        return expr
    args = [stable_forms(a) for a in expr.args]
    if args != list(expr.args):
        expr = expr.func(*args)
    if isinstance(expr, sp.Add):
        expr = _rewrite_add(expr)
    if isinstance(expr, sp.Mul):
        return _rewrite_mul(expr)
    if isinstance(expr, sp.Piecewise):
        return _rewrite_piecewise(expr)
    return expr


#: terms per chunk of a long sum or product, and node budget of one statement
CHUNK = 24
BUDGET = 400


def _size(expr: sp.Basic, memo: dict) -> int:
    if expr in memo:
        return memo[expr]
    n = 1 + sum(_size(a, memo) for a in expr.args)
    memo[expr] = n
    return n


def bounded(exprs: list, temps: Iterator[sp.Symbol], chunk: int = CHUNK,
            budget: int = BUDGET) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list]:
    """Split ``exprs`` into ``(assignments, reduced)`` such that no assignment or reduced expression
    has more than about ``budget`` nodes nor a sum or product of more than ``chunk`` terms; new
    temporaries are taken from ``temps`` (in a deterministic order: depth first, arguments in order)."""
    out: list[tuple[sp.Symbol, sp.Expr]] = []
    memo: dict = {}

    def visit(e):
        if not isinstance(e, sp.Basic) or e.is_Atom or _size(e, memo) <= budget and len(e.args) <= chunk:
            return e
        args = [visit(a) for a in e.args]
        while (e.is_Add or e.is_Mul) and len(args) > chunk:   # a tree of partial sums (products)
            parts = []
            for i in range(0, len(args), chunk):
                t = next(temps)
                out.append((t, e.func(*args[i:i + chunk], evaluate=False)))
                parts.append(t)
            args = parts
        new = e.func(*args, evaluate=False) if (e.is_Add or e.is_Mul) else e.func(*args)
        if _size(new, memo) > budget:
            t = next(temps)
            out.append((t, new))
            return t
        return new

    reduced = []
    for e in exprs:
        if isinstance(e, sp.MatrixBase):
            reduced.append(e.applyfunc(visit))
        else:
            reduced.append(visit(e))
    return out, reduced
