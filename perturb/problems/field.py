"""Fields on a moving (or fixed) domain: the string ``u(x, t)`` on ``0 < x < l(t)`` (a Problem).

The class lives in :mod:`perturb.continuum.spec` (``from perturb.continuum.spec import StringProblem``
keeps working in ``derivations/*.py``); this module is its place in the :mod:`perturb.problems` family.
"""

from ..continuum.spec import Parameter, StringProblem

__all__ = ["Parameter", "StringProblem"]
