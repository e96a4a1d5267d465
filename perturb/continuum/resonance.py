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

from dataclasses import dataclass

import sympy as sp

from .modes import A, Abar

__all__ = ["Harmonic", "Resonances", "find_resonances", "split_harmonics"]


@dataclass(frozen=True)
class Harmonic:
    """The part of the forcing with amplitude sign ``s`` and coefficient harmonic ``q``."""

    s: int
    q: sp.Expr
    expr: sp.Expr    # xi- and tau-dependent part (the e^{i f pi T0} factor removed)


@dataclass(frozen=True)
class Resonances:
    """Resonant couplings for mode ``k``.

    ``offsets``: stencil offsets ``d`` (mode ``k`` is forced by ``A(k + d)``) with the least ``k`` for
    which the offset is admissible; ``conjugate``: ``(k, n)`` pairs (mode ``k`` forced by ``Abar(n)``).
    """

    offsets: tuple[tuple[int, int], ...]
    conjugate: tuple[tuple[int, int], ...]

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
        f = sp.cancel(sp.diff(term, T0) / (sp.I * unit * term)) if term.has(T0) else sp.Integer(0)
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
        if not h.q.is_Integer:
            continue
        q = int(h.q)
        if h.s == 1:
            offsets.append((-q, 1 + max(q, 0)))
        else:
            conj += [(k, q - k) for k in range(1, q)]
    return Resonances(tuple(sorted(set(offsets))), tuple(sorted(set(conj))))
