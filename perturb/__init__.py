"""perturb: asymptotic approximations by the method of multiple timescales, derived by machine.

Pipeline (each stage a function from one record to the next, each appending to a
:class:`~perturb.log.Derivation`):

spec -> ordering -> time scales -> order-by-order equations -> secular conditions -> amplitude equations
-> their solution -> :class:`~perturb.ir.ModuleIR` -> generated numpy module + LaTeX appendix
-> verification against a numerical solve of the full problem.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import NoClosedFormError, PerturbError, SpecError, UnsupportedError

__all__ = ["NoClosedFormError", "PerturbError", "SpecError", "UnsupportedError", "__version__"]
