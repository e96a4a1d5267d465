"""The IR block of the slow amplitudes of a chain on the whole line (macro ``line_amplitudes`` in
``perturb/continuum/templates/line.j2``; numerics in ``perturb/runtime/line.py``).

:class:`LineAmplitudesBlock` (``"line_amplitudes"``)
    ``name(tau, *, eps, <params>, a, b, modes=None)``: ``A_k(tau)`` of the chain with offsets ``+-step``
    continued to ``k in Z`` by ``A_{-n} = -conj(A_n)`` (:func:`perturb.continuum.chain.solve_line_chain`):
    generator ``N``, ``lam2``, gauge ``phi``, ``kappa`` and the couplings outside the stencil
    ``defects`` ``((site, source, coefficient), ...)``; ``A_k(0) = initial(k, a_k, b_k)``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import sympy as sp

from ..core.frozen import record
from .blocks import Block, IRError

__all__ = ["LineAmplitudesBlock"]

_TAU, _K, _AK, _BK = sp.symbols("tau k a_k b_k")


@record
class LineAmplitudesBlock(Block):
    """Slow amplitudes of every mode from the exact chain on the line (see the module docstring)."""

    tau: sp.Symbol = _TAU
    k: sp.Symbol = _K
    ak: sp.Symbol = _AK
    bk: sp.Symbol = _BK
    initial: Any = None
    step: int = 1
    N: tuple = ()
    lam2: Any = None
    gauge: Any = None
    kappa: Any = None
    defects: tuple = ()
    refuse: tuple = ()

    macro: ClassVar[str] = "line_amplitudes"
    runtime: ClassVar[tuple[str, ...]] = ("field", "line")

    def validate(self) -> None:
        def fail(msg: str) -> None:
            raise IRError(f"IR block {self.name!r}: {msg}")

        if not (isinstance(self.step, int) and self.step >= 1):
            fail(f"step must be a positive int (got {self.step!r})")
        if len(self.N) != 4:
            fail(f"the generator N needs four entries (got {len(self.N)})")
        for e in (self.initial, self.lam2, self.gauge, self.kappa, *self.N):
            if not isinstance(e, sp.Basic):
                fail(f"chain numbers must be SymPy expressions (got {type(e).__name__})")
        for d in self.defects:
            if not (isinstance(d, tuple) and len(d) == 3 and isinstance(d[0], int) and isinstance(d[1], int)
                    and isinstance(d[2], sp.Basic)):
                fail(f"defects must be (site, source, SymPy coefficient) triples (got {d!r})")
        for item in self.refuse:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], sp.Basic)
                    and isinstance(item[1], str)):
                fail(f"refuse must be (SymPy condition, message) pairs (got {item!r})")

    @classmethod
    def of(cls, sol: Any, name: str, doc: str, **kw: Any) -> LineAmplitudesBlock:
        """From a :class:`perturb.continuum.chain.LineChainSolution` (``kw``: ``tau, k, ak, bk, initial,
        refuse``)."""
        return cls(name, doc, step=int(sol.step), N=tuple(sol.N), lam2=sol.lam2, gauge=sol.gauge, kappa=sol.kappa,
                   defects=tuple((d.site, d.source, d.coefficient) for d in sol.defects), **kw)

    def numbers(self) -> tuple:
        return tuple(self.N) + (self.lam2, self.gauge, self.kappa) + tuple(d[2] for d in self.defects)

    def parameter_exprs(self) -> tuple:
        return (self.initial,) + self.numbers() + tuple(c for c, _ in self.refuse)

    def bound_symbols(self) -> frozenset:
        return frozenset({self.tau, self.k, self.ak, self.bk})

    def time_argument(self) -> str | None:
        return None

    def call_arguments(self) -> tuple[str, ...]:
        return ("tau",)
