"""Weakly nonlinear oscillators ``x_j'' + omega_j^2 x_j + eps f_j(x, x', t) + ... = 0`` (a Problem).

The class lives in :mod:`perturb.oscillators.spec` (``from perturb.oscillators import Oscillators`` keeps
working); this module is its place in the :mod:`perturb.problems` family.
"""

from ..oscillators.spec import MAX_ORDER, Oscillators

__all__ = ["MAX_ORDER", "Oscillators"]
