"""A perturbation method is a named list of passes (in the spirit of Devito's ``iet`` passes).

A :class:`Pass` is a pure function ``run(records) -> (new records, steps)``: it reads the records made
by the passes before it (a read-only mapping, keys are record names), returns the records it makes (new
names only — a pass never replaces or edits a record it received) and the frozen derivation steps it
wrote.  A :class:`Method` is a name and, per problem class, the tuple of its passes in order; a pass
is found by name, so another method (e.g. Lindstedt--Poincaré) is this list with some passes replaced
(:meth:`Method.replace`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ..core.frozen import record
from ..core.steps import Steps

__all__ = ["Method", "Pass", "Records"]

Records = Mapping[str, Any]
"""The records made so far, by name (``"problem"`` and ``"order"`` are given by the driver)."""


@record
class Pass:
    """One stage: ``name``, what it ``reads`` and ``makes`` (record names) and the function ``run``."""

    name: str
    run: Callable[[Records], tuple[dict[str, Any], Steps]]
    reads: tuple[str, ...] = ()
    makes: tuple[str, ...] = ()
    doc: str = ""


@record
class Method:
    """A named list of passes per problem class (``passes``: ``((class kind, (Pass, ...)), ...)``)."""

    name: str
    passes: tuple[tuple[str, tuple[Pass, ...]], ...]

    def for_kind(self, kind: str) -> tuple[Pass, ...]:
        """The passes for problems of ``kind`` (``"oscillators"``, ``"field"``)."""
        for k, passes in self.passes:
            if k == kind:
                return passes
        from ..errors import UnsupportedError
        raise UnsupportedError(f"the method {self.name!r} has no passes for {kind} problems",
                               hint=f"available: {', '.join(k for k, _ in self.passes)}", where="method")

    def replace(self, name: str, kind: str, **passes: Pass) -> Method:
        """A new method named ``name`` with the passes of ``kind`` named in ``passes`` replaced."""
        out = []
        for k, ps in self.passes:
            if k == kind:
                unknown = set(passes) - {p.name for p in ps}
                if unknown:
                    raise KeyError(f"no pass named {sorted(unknown)} in {self.name}/{kind}")
                ps = tuple(passes.get(p.name, p) for p in ps)
            out.append((k, ps))
        return Method(name, tuple(out))
