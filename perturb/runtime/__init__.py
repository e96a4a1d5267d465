"""The evaluator runtime: numpy-only Python shared by every generated module.

``perturb regen`` copies each module of this package byte for byte to ``generated/_runtime/`` (with a
version- and hash-stamped ``__init__.py``, :mod:`perturb.codegen.runtime`), and generated modules import
them as ``from ._runtime import checks as _checks``.  Nothing here imports SymPy or perturb itself, and
the modules import each other only relatively (``from . import checks``).

* :mod:`.checks` — input checks and the one :class:`~.checks.ValidityWarning` of all evaluators;
* :mod:`.collocation` — slow flows by piecewise Chebyshev collocation, ``exp(tau M)`` in closed form;
* :mod:`.chain`, :mod:`.field` — the infinite mode chain and the string fields.
"""
