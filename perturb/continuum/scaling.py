"""Nondimensionalisation and epsilon-ordering of a dimensional string equation.

Input: a linear PDE ``E[u] = 0`` in the dimensional unknown ``u(x, t)`` (the spec's equation, e.g.
``rho D^2u/Dt^2 - d/dx(P du/dx)`` with ``D/Dt = d/dt + l'(t) d/dx`` already written out by SymPy), the
units ``x = L X``, ``t = T s`` and the ordering: a map ``group -> value`` from dimensionless groups of the
dimensional symbols to their scaled form (``rho*L/m -> eps*mu``, ``omega*T -> pi + eps*delta``, an O(1)
ratio ``l0/L -> l0``).

Steps (each pure):

1. substitute ``x = L X``, ``t = T s``, ``d/dx = (1/L) d/dX``, ``d/dt = (1/T) d/ds``;
2. divide by the coefficient of ``u_ss`` (the equation is normalised so that it reads ``u_ss + ...``);
3. eliminate the dimensional symbols: the group definitions ``group_i = G_i`` are solved for as many
   dimensional symbols as there are groups (trying the symbol subsets in sorted order) and substituted;
   the result must contain the ``G_i`` only — otherwise a dimensional symbol has no ordering, and the
   engine says which;
4. apply the ordering ``G_i -> value_i``.

The same substitution maps the prescribed length ``l(t)`` to its dimensionless form.
"""

from __future__ import annotations

import functools
import itertools

import sympy as sp

from ..core.frozen import record
from ..errors import SpecError

__all__ = ["Scaled", "derivative_key", "nondimensionalise", "pde_expression"]


@record
class Scaled:
    """The dimensionless, ordered problem ``sum_(i,j) coeffs[(i,j)] d^i_X d^j_s U = 0`` on ``0<X<length``."""

    X: sp.Symbol
    s: sp.Symbol
    coeffs: tuple[tuple[tuple[int, int], sp.Expr], ...]
    length: sp.Expr
    groups: tuple[tuple[sp.Symbol, sp.Expr, sp.Expr], ...]   # (G, definition, ordered value)

    def equation(self, U: sp.Function) -> sp.Expr:
        """The PDE as a SymPy expression in ``U(X, s)``."""
        return pde_expression(self.coeffs, U(self.X, self.s), self.X, self.s)


def pde_expression(coeffs, f: sp.Expr, X: sp.Symbol, s: sp.Symbol) -> sp.Expr:
    """``sum_(i,j) c_ij d^i_X d^j_s f`` for ``coeffs = ((i, j), c_ij), ...``."""
    terms = []
    for (i, j), c in coeffs:
        counts = [(v, n) for v, n in ((X, i), (s, j)) if n]
        terms.append(c * (sp.Derivative(f, *counts) if counts else f))
    return sp.Add(*terms)


def derivative_key(d: sp.Expr, u: sp.Expr, x: sp.Symbol, t: sp.Symbol) -> tuple[int, int]:
    """``(i, j)`` for ``d = d^i_x d^j_t u``."""
    if d == u:
        return (0, 0)
    counts = dict(d.variable_count)
    return (int(counts.get(x, 0)), int(counts.get(t, 0)))


def linear_coefficients(equation: sp.Expr, u: sp.Expr, x: sp.Symbol, t: sp.Symbol
                        ) -> dict[tuple[int, int], sp.Expr]:
    """Split a linear PDE into ``{(i, j): coefficient of d^i_x d^j_t u}``; refuses nonlinear input."""
    eq = sp.expand(equation.doit())
    atoms = sorted({d for d in eq.atoms(sp.Derivative) if d.expr == u} | ({u} if eq.has(u) else set()),
                   key=sp.default_sort_key)
    coeffs: dict[tuple[int, int], sp.Expr] = {}
    rest = eq
    for d in sorted(atoms, key=lambda d: -sum(derivative_key(d, u, x, t))):
        c = rest.coeff(d)
        rest = sp.expand(rest - c * d)
        if c.has(u):
            raise SpecError(f"the equation is not linear in {u} (coefficient {c} of {d})",
                            hint="only linear string equations are supported", where="equation")
        coeffs[derivative_key(d, u, x, t)] = c
    if rest != 0:
        raise SpecError(f"the equation has terms free of the unknown: {rest}",
                        hint="write the homogeneous equation E[u] = 0", where="equation")
    return coeffs


def nondimensionalise(equation: sp.Expr, u: sp.Expr, x: sp.Symbol, t: sp.Symbol, length: sp.Expr,
                      units: dict[str, sp.Expr], ordering: dict[sp.Expr, sp.Expr],
                      eps: sp.Symbol) -> Scaled:
    """Scale, normalise and order the dimensional equation (see the module docstring)."""
    for key in ("length", "time"):
        if key not in units:
            raise SpecError(f"units has no {key!r} scale", hint="give units=dict(length=L, time=T)",
                            where="units")
    groups = sorted(ordering.items(), key=lambda kv: sp.default_sort_key(kv[0]))
    X, s, coeffs, ell, Gs = _in_groups(equation, u, x, t, sp.sympify(length), units["length"],
                                       units["time"], tuple(d for d, _ in groups))
    coeffs = dict(coeffs)
    values = {G: v for G, (_, v) in zip(Gs, groups)}
    out = {}
    for key, c in sorted(coeffs.items()):
        c = _trig_args(sp.cancel(sp.expand(c.subs(values))))
        if c != 0:
            out[key] = c
    ell = _trig_args(sp.cancel(sp.expand(ell.subs(values))))
    allowed = {X, s, eps} | set().union(*[sp.sympify(v).free_symbols for v in values.values()])
    for c in list(out.values()) + [ell]:
        extra = c.free_symbols - allowed
        if extra:
            raise SpecError(f"symbols {sorted(map(str, extra))} survive nondimensionalisation",
                            hint="give each dimensionless group an ordering", where="ordering")
    return Scaled(X, s, tuple(sorted(out.items())), ell,
                  tuple((G, d, v) for G, (d, v) in zip(Gs, groups)))


@functools.lru_cache(maxsize=32)
def _in_groups(equation, u, x, t, length, L, T, group_defs):
    """Steps 1-3 (cached: orderings that differ only in the *values* of the groups share them)."""
    X, s = sp.Symbol("x", real=True), sp.Symbol("t", real=True, nonnegative=True)
    raw = linear_coefficients(equation, u, x, t)
    if (0, 2) not in raw:
        raise SpecError("the equation has no second time derivative", where="equation",
                        hint="a string equation reads rho*D^2u/Dt^2 - d/dx(P du/dx) = 0")
    back = {x: L * X, t: T * s}
    coeffs = {(i, j): sp.sympify(c).subs(back) / (L ** i * T ** j) for (i, j), c in raw.items()}
    norm = coeffs[(0, 2)]
    coeffs = {key: _tidy(c / norm) for key, c in coeffs.items()}
    ell = length.subs(t, T * s) / L
    Gs = tuple(sp.Dummy(f"G{i}", positive=True) for i in range(len(group_defs)))
    dims = sorted(set().union(*[c.free_symbols for c in coeffs.values()], ell.free_symbols) - {X, s},
                  key=sp.default_sort_key)
    sub = _eliminate(dims, [(d, None) for d in group_defs], list(Gs), list(coeffs.values()) + [ell],
                     {X, s}) if dims else {}
    coeffs = tuple(sorted((key, _tidy(c.subs(sub))) for key, c in coeffs.items()))
    return X, s, coeffs, _tidy(ell.subs(sub)), Gs


@functools.lru_cache(maxsize=512)   # by value: _eliminate tidies each expression it accepts, _in_groups again
def _tidy(e: sp.Expr) -> sp.Expr:
    """Cheap exact normalisation: dimensional symbols are positive, so powers may be combined.

    Bases of fractional powers are first brought to a canonical rational form (so ``sqrt(a) sqrt(a')``
    with ``a == a'`` collapses), then powers are combined and the result is cancelled.
    """
    e = sp.expand(e)
    e = e.replace(lambda q: q.is_Pow and not q.exp.is_Integer, _canonical_power)
    e = sp.powsimp(sp.powdenest(e, force=True), force=True)
    return _trig_args(sp.cancel(e))


@functools.lru_cache(maxsize=1024)   # by value: the same roots recur in every coefficient
def _canonical_power(p: sp.Pow) -> sp.Expr:
    """``p`` with its base in factored cancelled form."""
    return sp.Pow(sp.factor(sp.cancel(p.base)), p.exp)


@functools.lru_cache(maxsize=1024)   # by value: the same phases recur in every coefficient
def _factored_argument(q: sp.Expr) -> sp.Expr:
    """``sin``/``cos`` ``q`` with its argument in factored cancelled form."""
    return type(q)(sp.factor(sp.cancel(q.args[0])))


def _trig_args(e: sp.Expr) -> sp.Expr:
    """Bring the arguments of sin/cos to factored rational form (``(pi + eps delta) t``)."""
    return e.replace(lambda q: isinstance(q, (sp.sin, sp.cos)), _factored_argument)


def _eliminate(dims, groups, Gs, exprs, keep) -> dict:
    """Solve ``group_i = G_i`` for a subset of ``dims`` such that ``exprs`` contain only ``G_i``."""
    n = len(groups)
    eqs = [sp.Eq(d, G) for (d, _), G in zip(groups, Gs)]
    for combo in itertools.combinations(dims, min(n, len(dims))):
        try:
            sols = sp.solve(eqs, list(combo), dict=True)
        except NotImplementedError:
            continue
        for sol in sols:
            ok = True
            for e in exprs:
                free = _tidy(e.subs(sol)).free_symbols - keep - set(Gs)
                if free:
                    ok = False
                    break
            if ok:
                return sol
    missing = [str(d) for d in dims if not any(dd.has(d) for dd, _ in groups)]
    raise SpecError(
        "the equation cannot be written in the declared dimensionless groups"
        + (f"; symbols {missing} appear in no group" if missing else ""),
        hint="declare an ordering for every independent dimensionless group (and check the units)",
        where="ordering")
