"""Derivation steps: frozen records that stages return, and the writer a stage fills locally.

A stage never appends to a shared log.  It builds its own steps with a :class:`StepWriter` (local to
one call) and returns ``writer.steps`` (a tuple of frozen :class:`Step` records) beside its result
record; the driver (:func:`perturb.compiler.compile`) concatenates the steps of every stage, in stage
order, into the one :class:`~perturb.log.Derivation` of the derivation.
"""

from __future__ import annotations

import sympy as sp

from .frozen import record

__all__ = ["Step", "StepWriter", "Steps"]


@record
class Step:
    """One step of a derivation.

    Attributes
    ----------
    title:
        Short heading (plain text; it becomes a LaTeX ``\\subsection*``).
    prose:
        Explanatory text, LaTeX-ready (may contain inline math ``$...$``).
    equations:
        SymPy objects (``Eq``, relations or expressions) displayed one per line, in order.
    labels:
        Optional plain-text tags, one per equation (``""`` for none).
    """

    title: str
    prose: str = ""
    equations: tuple[sp.Basic, ...] = ()
    labels: tuple[str, ...] = ()

    def latex_lines(self) -> list[str]:
        """The step as lines of an ``aligned`` environment: its title, then one equation per line."""
        title = self.title.replace("\\", "").replace("{", "").replace("}", "")
        return [rf"&\textbf{{{title}}}"] + [rf"&{sp.latex(eq)}" for eq in self.equations]

    def _repr_latex_(self) -> str:
        return "$$\\begin{aligned}" + r" \\ ".join(self.latex_lines()) + "\\end{aligned}$$"


Steps = tuple[Step, ...]
"""What a stage returns beside its record."""


class StepWriter:
    """Collects the steps of one stage call (never shared between stages or calls).

    ``add`` has the signature of the wave-1 ``Derivation.add``, so stage code reads the same; a
    :class:`~perturb.log.Derivation` is also accepted wherever a writer is (e.g. ``solve_chain``).
    """

    def __init__(self, title: str = "") -> None:
        self.title = title
        self._steps: list[Step] = []

    def add(self, title: str, prose: str = "", *equations: sp.Basic, labels: tuple[str, ...] = ()) -> Step:
        """Record a step and return it."""
        step = Step(title, prose, tuple(equations), tuple(labels))
        self._steps.append(step)
        return step

    def extend(self, steps: Steps) -> None:
        """Record steps produced elsewhere (e.g. by a sub-stage), in order."""
        self._steps.extend(steps)

    @property
    def steps(self) -> Steps:
        """The steps recorded so far, frozen."""
        return tuple(self._steps)

    def __len__(self) -> int:
        return len(self._steps)
