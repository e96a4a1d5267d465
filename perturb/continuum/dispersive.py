r"""Resonances of a dispersive basis (a beam): ``s omega_n + nu = omega_k`` over finite sets.

The order-one forcing of mode ``n`` is a sum of terms ``c(xi, tau) {A_n, Abar_n, ...} e^{i f T0}`` with
the fast frequency ``f = s omega_n + nu``: ``s = +1`` for ``A`` (``e^{+i omega_n T0}``), ``s = -1`` for
``Abar``, ``nu`` the frequency a coefficient harmonic contributes (``0`` for slow coefficients).  For the
string ``omega_n = n pi`` and these are the integer equations of :mod:`.resonance`; for a beam
``omega_n = n pi sqrt(1 + eta n^2 pi^2)`` is not linear in ``n`` and mode ``k`` is forced secularly by
mode ``n`` when

    s omega_n + nu = omega_k,      n, k >= 1.

* ``nu = 0``, ``s = +1``: ``omega_n = omega_k``; ``omega_n`` increases strictly with ``n`` (checked:
  ``omega_{n+1}^2 - omega_n^2`` is a positive expression), so ``n = k``: each mode forces itself only;
* ``nu = 0``, ``s = -1``: ``omega_n + omega_k = 0`` has no solution (``omega > 0``);
* ``nu != 0``: ``omega_n / n`` increases with ``n``, hence ``omega_k - omega_{k-1} >= omega_1`` and grows
  without bound, and ``omega_k + omega_n >= omega_k``: the solutions lie in a finite box, searched at
  sample parameter values (the bound ``omega_k - omega_{k-1} > |nu|`` or ``omega_k > |nu|``), and each
  candidate is confirmed symbolically.  Coincidences at special parameter values (internal resonances
  of the beam, e.g. ``omega_2 - omega_1 = nu`` at one stiffness) are not located, so a harmonic against
  frequencies that depend on a free parameter is refused by name (an O(1) error there otherwise).

A finite resonant set with ``nu != 0`` couples a few modes (e.g. parametric resonance ``Omega = 2
omega_1``) to each other or to conjugate amplitudes; that amplitude system is refused by name (the
string's solution classes are stencils in ``k``), after the sets are found.

**Numeric modes** (clamped ends, :class:`perturb.bases.beam.NumericModes`): the frequencies are roots found
at run time, so only ``nu = 0`` is accepted (coefficients that do not oscillate in ``T0``); the forcing of
mode ``n`` at ``+omega_n`` is then secular for mode ``k`` exactly when ``omega_k = omega_n``, i.e. ``k = n``
for a simple spectrum, which the evaluator checks (and refuses where it fails); ``-omega_n`` meets no
``omega_k > 0``.  A coefficient harmonic (``nu != 0``) is refused by name: its resonant sets depend on the
numeric roots.
"""

from __future__ import annotations

import sympy as sp

from ..errors import UnsupportedError
from .modes import A
from .resonance import Harmonic, Resonances

__all__ = ["dispersive_resonances"]

_SAMPLES = (sp.Rational(1, 7), sp.Rational(3, 2), sp.Rational(11, 3))


def _groups(R: sp.Expr, basis, T0: sp.Symbol) -> dict[tuple[int, sp.Expr], sp.Expr]:
    """``{(s, nu): xi/tau part}`` of the forcing of mode ``n`` (the factor ``e^{i f T0}`` removed)."""
    n, omega = basis.n, basis.omega
    R = R.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(T0), lambda e: e.rewrite(sp.exp))
    R = sp.expand(sp.powsimp(sp.expand(R)))
    groups: dict[tuple[int, sp.Expr], sp.Expr] = {}
    for term in sp.Add.make_args(R):
        f = sp.cancel(sp.diff(term, T0) / (sp.I * term)) if term.has(T0) else sp.Integer(0)
        if f.has(T0):
            raise ValueError(f"forcing term {term} is not harmonic in {T0}")
        rest = sp.powsimp(sp.expand(term * sp.exp(-sp.I * f * T0)))
        if rest.has(T0):  # pragma: no cover - guarded above
            raise ValueError(f"could not separate the fast phase of {term}")
        s = 1 if rest.has(A) else -1
        nu = sp.simplify(f - s * omega)
        if nu.has(n):
            raise UnsupportedError(f"the forcing frequency {f} of mode n is not +-omega_n plus a constant",
                                   where="resonance")
        groups[(s, nu)] = groups.get((s, nu), 0) + rest
    return groups


def _increasing(omega: sp.Expr, n: sp.Symbol) -> bool:
    """``omega_{n+1}^2 - omega_n^2 > 0`` and ``(omega_{n+1}/(n+1))^2 - (omega_n/n)^2 >= 0`` for n >= 1."""
    m = sp.Symbol("m", nonnegative=True)          # n = m + 1
    d1 = sp.expand((omega.subs(n, n + 1) ** 2 - omega ** 2).subs(n, m + 1))
    d2 = sp.expand(((omega.subs(n, n + 1) / (n + 1)) ** 2 - (omega / n) ** 2).subs(n, m + 1))
    return bool(d1.is_positive) and bool(d2.is_nonnegative)


def _solutions(s: int, nu: sp.Expr, omega: sp.Expr, n: sp.Symbol) -> list[tuple[int, int]]:
    """``(k, n)`` with ``s omega_n + nu = omega_k`` for all parameter values (module docstring)."""
    free = sorted((omega.free_symbols | nu.free_symbols) - {n}, key=sp.default_sort_key)
    found = None
    for j, val in enumerate(_SAMPLES):
        vals = {p: _SAMPLES[(j + i) % len(_SAMPLES)] for i, p in enumerate(free)}
        om = sp.lambdify(n, omega.subs(vals), "math")
        v = float(nu.subs(vals))
        here, k = set(), 1
        while True:      # the box: omega_k - omega_{k-1} > |nu| (s = +1), omega_k > |nu| (s = -1)
            wk = om(k)
            for m in range(1, k + 1):
                wm = om(m)
                if s == 1 and abs(wm + v - wk) < 1e-9 * max(1.0, wk):
                    here.add((k, m))                  # omega_m + nu = omega_k
                if s == 1 and abs(wk + v - wm) < 1e-9 * max(1.0, wk):
                    here.add((m, k))                  # omega_k + nu = omega_m (nu < 0)
                if s == -1 and abs(-wm + v - wk) < 1e-9 * max(1.0, wk):
                    here |= {(k, m), (m, k)}          # -omega_m + nu = omega_k
            if (s == 1 and k > 1 and wk - om(k - 1) > abs(v) + 1) or (s == -1 and wk > abs(v) + 1):
                break
            k += 1
        found = here if found is None else found & here
    return sorted((k, m) for k, m in found if sp.simplify(s * omega.subs(n, m) + nu - omega.subs(n, k)) == 0)


def dispersive_resonances(R: sp.Expr, basis, T0: sp.Symbol) -> tuple[tuple[Harmonic, ...], Resonances, str]:
    """The resonant harmonics, the :class:`~.resonance.Resonances` and a sentence for the log (plain
    words) of the forcing ``R`` of mode ``n`` against a dispersive ``basis`` (module docstring)."""
    n, omega = basis.n, basis.omega
    if getattr(basis, "numeric", False):
        return _numeric_resonances(R, basis, T0)
    if not _increasing(omega, n):
        raise UnsupportedError(f"omega_n = {omega} is not shown to increase with n (with omega_n/n)",
                               where="basis", hint="the dispersive resonance search needs it")
    groups = _groups(R, basis, T0)
    harmonics, found = [], []
    for (s, nu), expr in sorted(groups.items(), key=lambda kv: (kv[0][0], sp.default_sort_key(kv[0][1]))):
        if nu == 0:
            if s == 1:
                harmonics.append(Harmonic(1, sp.Integer(0), sp.expand(expr)))
            continue
        sols = _solutions(s, nu, omega, n)
        found += [(s, nu, k, m) for k, m in sols]
    if found:
        sets = "; ".join(f"omega_{k} = {'' if s == 1 else '-'}omega_{m} + ({nu})" for s, nu, k, m in found)
        raise UnsupportedError(f"the dispersive resonance conditions s omega_n + nu = omega_k have the finite "
                               f"solutions {sets}: those modes couple to each other (or to conjugate "
                               "amplitudes), an amplitude system that is derived only for stencils in k",
                               where="resonance",
                               hint="move the coefficient frequency off these resonances, or use a small "
                                    "stiffness (EI/(m g L^2) = eps*eta), whose resonances are integer equations")
    others = sorted({str(nu) for (s, nu) in groups if nu != 0})
    params = sorted(map(str, omega.free_symbols - {n}))
    if others and params:
        raise UnsupportedError(
            f"coefficient harmonics nu in {{{', '.join(others)}}} against the dispersive frequencies omega_n = "
            f"{omega}: no resonance s omega_n + nu = omega_k holds identically in {', '.join(params)}, but each "
            "finite set can hold at isolated values of them (internal resonances of the beam, e.g. "
            "omega_2 - omega_1 = nu at one stiffness), where the first-order approximation fails by O(1); "
            "those values are not located, so no approximation is given", where="resonance",
            hint=f"give {', '.join(params)} numeric values (the search is then exact), or remove the harmonic")
    text = ("the forcing of mode n carries the fast frequencies +-omega_n"
            + (f" and +-omega_n + nu with nu in {{{', '.join(others)}}}" if others else "")
            + "; omega_n increases strictly with n, so omega_n = omega_k only for n = k, and -omega_n meets no "
              "omega_k (all are positive)"
            + ("; s omega_n + nu = omega_k has no solution in the finite box where one could lie (omega_k - "
               "omega_(k-1) and omega_k grow past |nu|) identically in the parameters, so those terms are not "
               "secular (isolated parameter values where one holds are not excluded)" if others else "")
            + ": mode k is forced secularly by itself")
    return tuple(harmonics), Resonances(((0, 1),), ()), text


def _numeric_resonances(R: sp.Expr, basis, T0: sp.Symbol) -> tuple[tuple[Harmonic, ...], Resonances, str]:
    """:func:`dispersive_resonances` for numeric modes (module docstring): ``nu = 0`` only."""
    groups = _groups(R, basis, T0)
    others = sorted({str(nu) for (s, nu) in groups if nu != 0})
    if others:
        raise UnsupportedError(f"coefficient harmonics nu in {{{', '.join(others)}}} against numeric modes (a "
                               "transcendental frequency condition): the resonances s omega_n + nu = omega_k "
                               "depend on roots found only at run time and are not searched", where="resonance",
                               hint="numeric (clamped) modes take coefficients that do not oscillate in the fast "
                                    "time; state pinned ends for a harmonic coefficient")
    harmonics = tuple(Harmonic(1, sp.Integer(0), sp.expand(e)) for (s, nu), e in sorted(
        groups.items(), key=lambda kv: (kv[0][0], sp.default_sort_key(kv[0][1]))) if s == 1)
    text = ("the forcing of mode n carries only the fast frequencies +-omega_n (the coefficients do not "
            "oscillate in T0); omega_n = omega_k only for n = k where the spectrum is simple (checked by the "
            "evaluator, which refuses otherwise), and -omega_n meets no omega_k > 0: mode k is forced secularly "
            "by itself")
    return harmonics, Resonances(((0, 1),), ()), text
