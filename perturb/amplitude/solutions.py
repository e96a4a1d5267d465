r"""Solutions of amplitude systems as classes (they replace the tagged tuples of wave 1).

Every amplitude system the engine derives is solved by exactly one of these, or refused by name:

* :class:`ClosedForm` — a diagonal system, ``dA_k/dtau = f(k, tau) A_k``:
  ``A_k(tau) = A_k(0) e^{G(k, tau)}``, ``G = int_0^tau f``;
* :class:`LinearConstant` — linear with constant coefficients, ``y' = M y``: ``y(tau) = e^{tau M} y(0)``
  (the exponential in closed form for two states, by Cayley--Hamilton);
* :class:`Chain` — the exact solution of an infinite three-term chain
  (wraps :class:`perturb.continuum.chain.ChainSolution`);
* :class:`SubChain` — offsets ``+-p``: the modes ``k = p j`` form a closed chain, solved exactly, while
  the other residue classes stay coupled to conjugate amplitudes (``unsolved`` says which);
* :class:`LineChain` — offsets ``+-p`` with the conjugate couplings of the low modes: every mode, as one
  chain on the whole line ``k in Z`` (``A_{-n} = -conj(A_n)``), solved exactly
  (wraps :class:`perturb.continuum.chain.LineChainSolution`);
* :class:`Numeric` — a slow flow without closed form, integrated numerically by the evaluator.

A system that none of them solves raises :class:`UnsolvedAmplitudes` (an
:class:`~perturb.errors.UnsupportedError`) naming the offsets and couplings it found — never a silent
"none" that fails later.  A solution that cannot be *lowered* to an evaluator (a :class:`SubChain`
gives no field for data in every mode) is refused by :meth:`Solution.refuse`, again by name.

For code written against the wave-1 tuples, a solution still unpacks like one
(``kind, sol = solution[:2]``); new code uses the attributes.
"""

from __future__ import annotations

from typing import Any, ClassVar

import sympy as sp

from ..core.frozen import record
from ..errors import UnsupportedError

__all__ = ["Chain", "ClosedForm", "LineChain", "LinearConstant", "Numeric", "Solution", "SubChain",
           "UnsolvedAmplitudes"]


class UnsolvedAmplitudes(UnsupportedError):
    """No solution class solves the derived amplitude system; ``reason`` names offsets and couplings."""

    def __init__(self, reason: str, *, hint: str | None = None, where: str | None = "amplitude equations"):
        self.reason = reason
        super().__init__(reason, hint=hint, where=where)


@record
class Solution:
    """Base class: ``kind`` names the class of solution (``"diagonal"``, ``"chain"``, ...)."""

    kind: ClassVar[str] = ""

    def legacy(self) -> tuple:
        """The wave-1 tagged tuple (for callers not yet moved to the attributes)."""
        raise NotImplementedError

    def describe(self) -> str:
        """One sentence (plain words, valid LaTeX prose) on how the system was solved."""
        raise NotImplementedError

    def refuse(self, what: str) -> UnsupportedError:
        """The error raised when ``what`` (e.g. "an evaluator of u") cannot be built from this solution."""
        return UnsupportedError(f"{what} is not derived for a {self.kind} solution: {self.describe()}",
                                where="amplitude equations")

    # -- the wave-1 tuple protocol ---------------------------------------------------------------
    def __iter__(self):
        return iter(self.legacy())

    def __getitem__(self, index: Any) -> Any:
        return self.legacy()[index]

    def __len__(self) -> int:
        return len(self.legacy())


@record
class ClosedForm(Solution):
    """``A_k(tau) = A_k(0) exp(growth)`` for the decoupled (diagonal) system; ``growth`` = int_0^tau f."""

    growth: sp.Expr
    k: sp.Symbol
    tau: sp.Symbol
    kind: ClassVar[str] = "diagonal"

    def amplitude(self, initial: sp.Expr) -> sp.Expr:
        """``A_k(tau)`` for the initial amplitude ``initial`` (an expression in ``k``)."""
        return initial * sp.exp(self.growth)

    def legacy(self) -> tuple:
        return ("diagonal", self.growth)

    def describe(self) -> str:
        return "the modes decouple and each amplitude equation integrates in closed form"


@record
class LinearConstant(Solution):
    """``y' = M y`` with constant ``M`` over ``states``: ``y(tau) = e^{tau M} y(0)``."""

    matrix: sp.Matrix
    states: tuple[sp.Symbol, ...]
    tau: sp.Symbol
    kind: ClassVar[str] = "linear"

    def __post_init__(self) -> None:
        M = sp.ImmutableMatrix(self.matrix)
        if M.shape != (len(self.states),) * 2:
            raise ValueError(f"matrix of shape {M.shape} for {len(self.states)} states")
        if M.free_symbols & (set(self.states) | {self.tau}):
            raise ValueError("the matrix of a LinearConstant solution depends on the states or on tau")
        object.__setattr__(self, "matrix", M)

    @classmethod
    def find(cls, rhs, states, tau) -> LinearConstant | None:
        """The solution of ``states' = rhs`` when ``rhs = M states`` with constant ``M`` (else ``None``)."""
        from ..core.linear import constant_matrix

        M = constant_matrix(rhs, states, tau)
        return None if M is None else cls(M, tuple(states), tau)

    def flow(self):
        """``e^{tau M}`` in closed form (:func:`perturb.core.linear.exp_flow`, two states)."""
        from ..core.linear import exp_flow

        return exp_flow(self.matrix, self.tau)

    def legacy(self) -> tuple:
        return ("linear", self.matrix)

    def describe(self) -> str:
        return "the amplitude equations are linear with constant coefficients, y(tau) = exp(tau M) y(0)"


@record
class Chain(Solution):
    """The exact solution of the infinite three-term chain (``chain``: a ``ChainSolution``)."""

    chain: Any
    kind: ClassVar[str] = "chain"

    def legacy(self) -> tuple:
        return ("chain", self.chain)

    def describe(self) -> str:
        return "every mode couples to its neighbours; the infinite chain is solved exactly"


@record
class SubChain(Solution):
    """Offsets ``+-step``: the closed chain of the modes ``k = step*j`` (``chain`` in the index ``j``).

    ``unsolved`` describes what stays without a solution (the other residue classes and the
    conjugate couplings that reach them).
    """

    step: int
    chain: Any
    unsolved: str = ""
    kind: ClassVar[str] = "subchain"

    def legacy(self) -> tuple:
        return ("subchain", self.step, self.chain)

    def describe(self) -> str:
        text = (f"the modes k = {self.step}j form a closed infinite chain, solved exactly")
        return text + (f"; {self.unsolved}" if self.unsolved else "")

    def refuse(self, what: str) -> UnsupportedError:
        return UnsupportedError(
            f"{what} is not derived: {self.describe()}, so the field for general initial data has no "
            "solution", where="ordering",
            hint=f"use this ordering as a variant (variants=...) of a spec whose resonance couples every "
                 f"mode (e.g. Omega = pi + eps*delta), or derive the modes k = {self.step}j alone")


@record
class LineChain(Solution):
    """Offsets ``+-step`` with conjugate couplings of the low modes: every residue class continued to
    ``k in Z`` by ``A_{-n} = -conj(A_n)`` is one bi-infinite chain, solved exactly by the transport of its
    generating function (``chain``: a ``LineChainSolution``; its ``defects`` are solved by Duhamel's
    principle)."""

    step: int
    chain: Any
    kind: ClassVar[str] = "line"

    def legacy(self) -> tuple:
        return ("line", self.step, self.chain)

    def describe(self) -> str:
        text = (f"every mode is solved: with A_(-n) = -conj(A_n) the residue classes modulo {self.step} form "
                "chains on the whole line (bi-infinite), solved exactly by transporting their generating "
                "function (a Fourier series) with a circle map")
        if self.chain.defects:
            text += (f"; the {len(self.chain.defects)} coupling(s) of the low modes outside the stencil are solved "
                     "by Duhamel's principle (a Volterra equation for their source amplitudes)")
        return text


@record
class Numeric(Solution):
    """A slow flow ``states' = rhs`` without closed form, integrated numerically from ``initial``."""

    states: tuple[sp.Symbol, ...]
    rhs: tuple[sp.Expr, ...]
    tau: sp.Symbol
    initial: tuple[sp.Expr, ...] = ()
    reason: str = "no closed form was found"
    kind: ClassVar[str] = "numeric"

    def __post_init__(self) -> None:
        if len(self.states) != len(self.rhs):
            raise ValueError(f"{len(self.rhs)} right-hand sides for {len(self.states)} states")

    def legacy(self) -> tuple:
        return ("numeric", self.rhs)

    def describe(self) -> str:
        return f"{self.reason}; the slow flow is integrated numerically"
