"""The derivation log: the record of what the engine did, step by step.

Stages return frozen :class:`~perturb.core.steps.Step` records; the driver
(:func:`perturb.compiler.compile`) assembles them once into a :class:`Derivation`
(:meth:`Derivation.of`).  The LaTeX appendix is a rendering of this log, so the appendix says exactly
what the engine did.  ``Derivation.add`` remains for logs written by hand (test fixtures).
"""

from __future__ import annotations

from dataclasses import field

import sympy as sp

from .core.frozen import record
from .core.steps import Step

__all__ = ["Derivation", "Step"]


@record(frozen=False)
class Derivation:
    """Log of :class:`Step` records, in the order the stages produced them."""

    title: str
    steps: list[Step] = field(default_factory=list)

    @classmethod
    def of(cls, title: str, steps) -> Derivation:
        """A new log holding ``steps`` (its own list: appending to it changes no stage record)."""
        return cls(title, list(steps))

    def add(self, title: str, prose: str = "", *equations: sp.Basic, labels: tuple[str, ...] = ()) -> Step:
        """Append a step and return it."""
        step = Step(title, prose, tuple(equations), tuple(labels))
        self.steps.append(step)
        return step

    def _repr_latex_(self) -> str:
        """All steps, for notebooks (the appendix is the typeset version: ``perturb latex NAME``)."""
        lines = [line for step in self.steps for line in step.latex_lines()]
        return "$$\\begin{aligned}" + r" \\ ".join(lines) + "\\end{aligned}$$"

    def __iter__(self):
        return iter(self.steps)

    def __len__(self) -> int:
        return len(self.steps)
