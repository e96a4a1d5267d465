"""IR blocks of the oscillators' own (macros in ``perturb/oscillators/templates/oscillators.j2``).

:class:`EigenvaluesBlock` (``"eigenvalues"``)
    ``name(<args>, *, eps, <params>)`` -> ``(lam, growth, verdict)``: the eigenvalues of the square
    matrix ``outputs[0]`` computed numerically at each point (``numpy.linalg.eigvals`` in the runtime,
    :func:`perturb.runtime.checks.eigenvalues`), the largest real part and the stable (-1) / neutral (0) /
    unstable (1) verdict.  For a matrix whose eigenvalues have no bounded closed form (the transverse
    block of several oscillators at zero: a characteristic polynomial of degree 4 or more).
"""

from __future__ import annotations

from typing import Any, ClassVar

import sympy as sp

from ..core.frozen import record
from ..ir import ExprBlock
from ..ir.blocks import _fail


@record
class EigenvaluesBlock(ExprBlock):
    """The eigenvalues of one square matrix, numerically (module docstring)."""

    macro: ClassVar[str] = "eigenvalues"

    def validate(self) -> None:
        super().validate()
        if len(self.outputs) != 1 or not isinstance(self.outputs[0], sp.MatrixBase) \
                or self.outputs[0].shape[0] != self.outputs[0].shape[1]:
            _fail(self.name, "needs exactly one output, a square matrix")

    def names_of_outputs(self) -> tuple[str, ...]:
        return self.output_names or ("M",)

    def formulas(self) -> tuple[tuple[str, Any], ...]:
        return (("M", self.outputs[0]),)
