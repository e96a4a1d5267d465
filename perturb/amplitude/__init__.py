"""Solutions of the amplitude equations: one class per kind of solution (:mod:`.solutions`)."""

from .solutions import (
    Chain,
    ClosedForm,
    LinearConstant,
    Numeric,
    Solution,
    SubChain,
    UnsolvedAmplitudes,
)

__all__ = ["Chain", "ClosedForm", "LinearConstant", "Numeric", "Solution", "SubChain", "UnsolvedAmplitudes"]
