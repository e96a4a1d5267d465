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


def _ratio(z, direct, series):
    """``direct(z)`` away from 0, the Taylor polynomial with coefficients ``series`` below ``_SERIES``."""
    z = numpy.asarray(z)
    small = numpy.abs(z) < _SERIES
    safe = numpy.where(small, 1.0, z)
    with numpy.errstate(divide="ignore", invalid="ignore", over="ignore"):
        far = direct(safe)
    near = sum(c * z**k for k, c in enumerate(series))
    return numpy.where(small, near, far)


def _log1p(z):
    """``log(1 + z)`` to round-off, real or complex.  numpy's complex ``log1p`` is ``log(1 + z)``
    (relative error ~1e-16/|z|); here ``Re = log|1 + z| = log1p(x (2 + x) + y^2)/2`` and
    ``Im = atan2(y, 1 + x)``, both without cancellation."""
    if not numpy.iscomplexobj(z):
        return numpy.log1p(z)
    x, y = z.real, z.imag
    return 0.5 * numpy.log1p(x * (2 + x) + y * y) + 1j * numpy.arctan2(y, 1 + x)


def log1p_ratio(z):
    """``log(1 + z)/z`` (1 at ``z = 0``), accurate to round-off for ``z > -1``, real or complex."""
    return _ratio(z, lambda u: _log1p(u) / u, (1.0, -1 / 2, 1 / 3, -1 / 4))


def expm1_ratio(z):
    """``(exp(z) - 1)/z`` (1 at ``z = 0``), accurate to round-off, real or complex."""
    return _ratio(z, lambda u: numpy.expm1(u) / u, (1.0, 1 / 2, 1 / 6, 1 / 24))
