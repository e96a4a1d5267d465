"""Resonance analysis as integer arithmetic.

The order-one forcing ``R[w0]`` of mode ``n`` is a sum of terms

    c(xi, tau) * {A(n,tau), Abar(n,tau), their tau-derivatives} * e^{i f pi T0},   f = s n + q,

with ``s = +1`` for ``A`` (which carries ``e^{+i n pi T0}``), ``s = -1`` for ``Abar``, and ``q`` the
harmonic the coefficient contributes (``e^{+- i p pi T0}`` from ``sin(p pi T0 + delta tau)``).  The term
forces mode ``k`` secularly when ``f = k``: the small integer equation ``s n + q = k`` is solved for
``n``:

* ``s = +1``: ``n = k - q`` for every ``k >= 1 + max(q, 0)`` — a *stencil* offset ``d = -q``;
  a nonzero offset couples every mode to ``k - q``, i.e. an infinite chain;
* ``s = -1``: ``n = q - k >= 1``, possible only for the finitely many ``k <= q - 1``: a coupling of a
  low mode to the conjugate amplitude of mode ``q - k`` (parametric resonance of low modes).

Non-integer ``q`` (an incommensurate frequency) has no integer solution and never resonates.
"""

from __future__ import annotations

import sympy as sp

from ..core.frozen import record
from ..errors import UnsupportedError
from .modes import A, Abar

__all__ = ["Drifting", "Harmonic", "Resonances", "drifting_harmonics", "find_resonances", "split_harmonics"]


@record
class Harmonic:
    """The part of the forcing with amplitude sign ``s`` and coefficient harmonic ``q``."""

    s: int
    q: sp.Expr
    expr: sp.Expr    # xi- and tau-dependent part (the e^{i f pi T0} factor removed)


@record
class Resonances:
    """Resonant couplings for mode ``k``.

    ``offsets``: stencil offsets ``d`` (mode ``k`` is forced by ``A(k + d)``) with the least ``k`` for
    which the offset is admissible; ``conjugate``: ``(k, n)`` pairs (mode ``k`` forced by ``Abar(n)``).
    """

    offsets: tuple[tuple[int, int], ...]
    conjugate: tuple[tuple[int, int], ...]
    passage: tuple = ()
    """Stretched fast time only: the :class:`perturb.core.resonance.Passage` s the slow drift may reach
    (parameter-dependent; the evaluator refuses past them)."""

    @property
    def infinite_chain(self) -> bool:
        return any(d != 0 for d, _ in self.offsets)

    def describe(self) -> str:
        """Plain words (no markup characters, so the text is also valid LaTeX prose)."""
        parts = []
        for d, kmin in self.offsets:
            if d == 0:
                parts.append("by itself")
            else:
                parts.append(f"by mode k{d:+d} (from k = {kmin} on)")
        text = "mode k is forced secularly " + ", ".join(parts)
        if self.conjugate:
            text += "; low modes also by conjugate amplitudes: " + ", ".join(
                f"mode {k} by the conjugate of mode {n}" for k, n in self.conjugate)
        if self.infinite_chain:
            text += ". Every mode couples to its neighbours: the amplitude equations form an infinite chain"
        return text


def _log_rate(term: sp.Expr, s: sp.Symbol) -> sp.Expr:
    """``d log(term)/ds``: the sum of the exponents' derivatives when ``s`` enters only through
    exponentials (no cancellation of the whole, possibly large, term), else ``term'/term``."""
    rate = sp.Integer(0)
    for factor in sp.Mul.make_args(term):
        if not factor.has(s):
            continue
        base, e = factor.as_base_exp()
        if base is not sp.E or not isinstance(factor, sp.exp):
            return sp.diff(term, s) / term
        rate += sp.diff(e, s)
    return rate


def _linear_exp_rate(e: sp.Expr, T0: sp.Symbol) -> sp.Expr | None:
    """``a`` if ``e = exp(a T0)`` with ``a`` free of ``T0``, else ``None``."""
    if not isinstance(e, sp.exp):
        return None
    arg = e.args[0]
    a = arg.diff(T0)
    if a.has(T0) or sp.expand(arg - a * T0) != 0:
        return None
    return a


def _fast_phase(term: sp.Expr, T0: sp.Symbol) -> tuple[sp.Expr, sp.Expr] | None:
    """``(rate, rest)`` with ``term = rest * e^{rate T0}``, read off the factors of ``term``, or ``None``.

    The factors that carry ``T0`` must be ``exp(a T0)`` or an integer power of a sum whose every term
    carries the same ``exp(a T0)`` once (the expanded forcing puts ``e^{-i omega T0}`` in such a
    denominator): ``(sum_i c_i E)^m = E^m (sum_i c_i)^m``.  ``rest`` is free of ``T0``; the caller
    cancels it, which gives what cancelling ``term e^{-rate T0}`` gives (the exponentials are gone
    before, not after) -- tests/test_continuum_fast_algebra.py compares the two.
    """
    rate, rest = sp.Integer(0), []
    for factor in sp.Mul.make_args(term):
        if not factor.has(T0):
            rest.append(factor)
            continue
        a = _linear_exp_rate(factor, T0)
        if a is not None:
            rate += a
            continue
        if not (factor.is_Pow and factor.exp.is_Integer and factor.base.is_Add):
            return None
        E, parts = None, []
        for t in factor.base.args:
            carried = [g for g in sp.Mul.make_args(t) if g.has(T0)]
            if len(carried) != 1 or (E is not None and carried[0] != E):
                return None
            E = carried[0]
            parts.append(sp.Mul(*[g for g in sp.Mul.make_args(t) if g != E]))
        a = _linear_exp_rate(E, T0)
        if a is None:
            return None
        rate += factor.exp * a
        rest.append(sp.Pow(sp.Add(*parts), factor.exp))
    return rate, sp.Mul(*rest)


def split_harmonics(R: sp.Expr, n: sp.Symbol, T0: sp.Symbol, unit: sp.Expr = sp.pi) -> tuple[Harmonic, ...]:
    """Split the forcing of mode ``n`` by (amplitude sign, coefficient harmonic).

    ``unit``: the basis frequency per mode index (``omega_n = unit * n``; ``pi`` for the string), so
    that a term ``e^{i unit f T0}`` has the fast frequency ``f = s n + q`` in units of it.
    """
    R = R.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(T0), lambda e: e.rewrite(sp.exp))
    R = sp.expand(sp.powsimp(sp.expand(R)))
    groups: dict[tuple[int, sp.Expr], sp.Expr] = {}
    for term in sp.Add.make_args(R):
        # T0 enters only through exponentials (wherever they sit, numerator or denominator), so the
        # logarithmic derivative is the constant i*pi*f
        fast = _fast_phase(term, T0) if term.has(T0) else None
        if fast is not None:   # the phase read off the factors: the same f and rest, no cancel of T0
            f, rest = sp.cancel(fast[0] / (sp.I * unit)), sp.cancel(fast[1])
        else:
            f = sp.cancel(_log_rate(term, T0) / (sp.I * unit)) if term.has(T0) else sp.Integer(0)
            if f.has(T0):
                raise ValueError(f"forcing term {term} is not harmonic in {T0}")
            rest = sp.cancel(sp.powsimp(term * sp.exp(-sp.I * unit * f * T0)))
        rest = sp.powsimp(sp.expand(rest))
        if rest.has(T0):  # pragma: no cover - guarded by the check above
            raise ValueError(f"could not separate the fast phase of {term}")
        s = 1 if rest.has(A) else -1
        if rest.has(A) and rest.has(Abar):  # pragma: no cover - linear problem
            raise ValueError("term mixes A and Abar")
        q = sp.expand(f - s * n)
        groups[(s, q)] = groups.get((s, q), 0) + rest
    return tuple(Harmonic(s, q, sp.expand(e)) for (s, q), e in
                 sorted(groups.items(), key=lambda kv: (kv[0][0], sp.default_sort_key(kv[0][1]))))


def find_resonances(harmonics: tuple[Harmonic, ...]) -> Resonances:
    """Solve ``s n + q = k`` in positive integers for every harmonic (see the module docstring)."""
    offsets, conj = [], []
    for h in harmonics:
        if not h.q.is_number:
            free = ", ".join(sorted(map(str, h.q.free_symbols)))
            raise UnsupportedError(
                f"a coefficient harmonic e^(i q pi T0) with q = {h.q} carries a free parameter ({free}): whether it "
                "resonates (s n + q = k in integers: parametric or combination resonance of the modes) depends "
                "on its value, so no first-order approximation holds for all of them", where="resonances",
                hint="order the forcing frequency as p*pi + eps*delta with a number p (a resonance, the "
                     "detuning delta free), or give it a numeric value away from the resonances")
        if not h.q.is_Integer:
            continue
        q = int(h.q)
        if h.s == 1:
            offsets.append((-q, 1 + max(q, 0)))
        else:
            conj += [(k, q - k) for k in range(1, q)]
    return Resonances(tuple(sorted(set(offsets))), tuple(sorted(set(conj))))


@record
class Drifting:
    """The forcing's terms ``e^{i nu t}`` of constant frequency ``nu`` against a stretched fast time:
    ``frequencies`` (``nu > 0``), their drifting ``indices`` ``Q(tau)`` and the ``passages`` the slow
    drift may reach; ``rest`` is the forcing without them (they are not secular away from a passage)."""

    frequencies: tuple[sp.Expr, ...]
    indices: tuple[sp.Expr, ...]
    passages: tuple
    rest: sp.Expr


def drifting_harmonics(R: sp.Expr, S: sp.Symbol, rate: sp.Expr, unit: sp.Expr, tau: sp.Symbol,
                       tau_max: sp.Expr, slow: sp.Expr) -> Drifting:
    """Separate the terms of ``R`` that carry ``e^{i nu S}`` (``S`` = the unstretched fast time ``t``).

    Each frequency's passages through resonance on ``0 <= tau <= tau_max`` are found by
    :func:`perturb.core.resonance.passage_conditions` (which refuses a certain passage by name); the
    terms themselves are non-secular off the passages and are removed from the forcing.
    """
    from ..core.resonance import drifting_index, passage_conditions

    R = R.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(S), lambda e: e.rewrite(sp.exp))
    R = sp.expand(R)   # no powsimp: the rest is normalised by split_harmonics, the rates are per factor
    rest, freqs = [], set()
    for term in sp.Add.make_args(R):
        if not term.has(S):
            rest.append(term)
            continue
        nu = sp.cancel(_log_rate(term, S) / sp.I)
        if nu.has(S):
            raise ValueError(f"forcing term {term} is not harmonic in {S}")
        freqs.add(sp.Abs(nu) if nu.is_real is not False else nu)
    freqs = tuple(sorted(freqs, key=sp.default_sort_key))
    passages = tuple(p for nu in freqs for p in passage_conditions(nu, rate, unit, tau, tau_max, slow))
    return Drifting(freqs, tuple(drifting_index(nu, rate, unit) for nu in freqs), passages, sp.Add(*rest))
