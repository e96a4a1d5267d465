"""The protocol every problem class implements, so that :func:`perturb.compiler.compile` can drive it.

A problem is the mathematics of one derivation, as the user writes it in ``derivations/NAME.py``:

* ``name``, ``title`` — the module name (file stem) and a human title;
* ``eps`` — the small parameter; ``parameters`` — the O(1) parameters of the scaled problem;
* ``ordering`` — how the spec's own groups/parameters scale with ``eps``; ``order`` — the default order;
* ``kind`` — the problem class (``"oscillators"``, ``"field"``): which passes of a method apply;
* :meth:`check_form` — refuses, before any derivation, a form the class does not accept, with a
  :class:`~perturb.errors.SpecError` naming the spec item (``where``) and the fix (``hint``), in the
  spirit of Dedalus's problem classes;
* :meth:`resolve_order` — the order to derive (the default or a requested one, refused if unreachable);
* :meth:`default_method` — the :class:`~perturb.methods.base.Method` (multiple scales);
* :meth:`derive` — the ModuleIR (through :func:`perturb.compiler.compile`).

Implementations: :class:`perturb.problems.oscillators.Oscillators` (weakly nonlinear oscillators) and
:class:`perturb.problems.field.StringProblem` (a field on a moving or fixed domain).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import sympy as sp

__all__ = ["Problem"]


@runtime_checkable
class Problem(Protocol):
    """See the module docstring."""

    name: str
    title: str
    eps: sp.Symbol
    order: int
    kind: str

    @property
    def parameters(self) -> Any: ...

    @property
    def ordering(self) -> Any: ...

    def check_form(self) -> None: ...

    def resolve_order(self, order: int | None) -> int: ...

    def default_method(self) -> Any: ...

    def derive(self, order: int | None = None) -> Any: ...
