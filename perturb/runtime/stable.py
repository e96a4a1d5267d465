"""Numerically stable forms of removable singularities, for the printed expressions.

Plain numpy-only Python, shipped verbatim to ``generated/_runtime/``.  Code generation
(``perturb/codegen/stable.py``) rewrites ``log(1 + z)/z``- and ``(e^z - 1)/z``-type quotients found in
any expression into these functions, so that an evaluator stays accurate, and free of 0/0, as ``z -> 0``
(e.g. the phase ``log(1 + eps v t/l0)/(eps v)`` of a cable moving at speed ``v -> 0``).
"""

from __future__ import annotations

import numpy

__all__ = ["expm1_ratio", "log1p_ratio"]

#: below this |z| the ratios are summed as Taylor series (error < 1e-17 relative)
_SERIES = 1e-4


def log1p_ratio(z):
    """``log(1 + z)/z`` (1 at ``z = 0``), accurate to round-off for ``z > -1``, real or complex."""
    z = numpy.asarray(z)
    small = numpy.abs(z) < _SERIES
    safe = numpy.where(small, 1.0, z)
    with numpy.errstate(divide="ignore", invalid="ignore"):
        direct = numpy.log1p(safe) / safe
    series = 1 - z / 2 + z * z / 3 - z * z * z / 4
    return numpy.where(small, series, direct)


def expm1_ratio(z):
    """``(exp(z) - 1)/z`` (1 at ``z = 0``), accurate to round-off, real or complex."""
    z = numpy.asarray(z)
    small = numpy.abs(z) < _SERIES
    safe = numpy.where(small, 1.0, z)
    with numpy.errstate(over="ignore", invalid="ignore"):
        direct = numpy.expm1(safe) / safe
    series = 1 + z / 2 + z * z / 6 + z * z * z / 24
    return numpy.where(small, series, direct)
