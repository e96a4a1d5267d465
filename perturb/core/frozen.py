"""Read-only containers for records that are frozen once their stage returns them, and :func:`record`, the
decorator that declares a record class.

:func:`record` is ``dataclasses.dataclass`` (frozen by default) with the same fields, ``__init__``,
``__eq__``, ``__hash__``, ``__repr__``, frozenness, ``__match_args__`` and ``dataclasses.fields`` /
``replace`` / ``asdict``.  It differs only in how the class is built: ``dataclass`` compiles every method
from source with its own ``exec`` (six for a frozen class), which costs about 0.7 ms per class on
Python 3.11.  That is a third of the import time of the oscillator stages, paid in every process
(issue 12 measures the whole process).  Here ``dataclass`` builds ``__init__`` and the frozen
``__setattr__``/``__delattr__``, and ``__eq__``, ``__hash__`` and ``__repr__`` are closures over the field
names, with the same semantics as the generated ones:

* ``a == b``: the tuples of the ``compare`` fields, when ``b`` is of the same class (else
  ``NotImplemented``);
* ``hash(a)`` (frozen): the hash of the tuple of the fields with ``hash=True``, or ``compare`` when
  ``hash`` is None; a non-frozen record is unhashable (``__hash__ = None``); a ``__hash__`` or ``__eq__``
  written in the class body is kept, as ``dataclass`` keeps it;
* ``repr(a)``: ``Qualname(f=value!r, ...)`` over the ``repr`` fields, ``...`` on recursion.

``tests/test_records.py`` checks all of it against ``dataclasses.dataclass`` on classes of every shape
the package uses.
"""

from __future__ import annotations

import copy
import dataclasses
import reprlib
from typing import Any, NoReturn

__all__ = ["FrozenDict", "freeze", "record"]


class FrozenDict(dict):
    """A dict that refuses every change after construction (a record's mapping field)."""

    def _refuse(self, *args: Any, **kwargs: Any) -> NoReturn:
        raise TypeError("this mapping belongs to a frozen record; build a new record instead")

    __setitem__ = __delitem__ = _refuse
    clear = pop = popitem = setdefault = update = __ior__ = _refuse

    def __deepcopy__(self, memo: dict) -> FrozenDict:
        return FrozenDict({copy.deepcopy(k, memo): copy.deepcopy(v, memo) for k, v in self.items()})

    def __copy__(self) -> FrozenDict:
        return self

    def __reduce__(self):
        return (FrozenDict, (dict(self),))


def freeze(value: Any) -> Any:
    """Lists become tuples and dicts FrozenDicts, recursively (other values are returned as they are)."""
    if isinstance(value, FrozenDict):
        return value
    if isinstance(value, dict):
        return FrozenDict({k: freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    return value


def record(cls: type | None = None, /, *, frozen: bool = True) -> Any:
    """``@dataclass(frozen=frozen)`` built with fewer compiled methods (module docstring); use as ``@record``
    or ``@record(frozen=False)``."""

    def build(cls: type) -> type:
        body = dict(cls.__dict__)
        out = dataclasses.dataclass(cls, frozen=frozen, eq=False, repr=False)
        fields = dataclasses.fields(out)
        compare = tuple(f.name for f in fields if f.compare)
        params = getattr(out, "__dataclass_params__", None)
        for flag in ("eq", "repr"):         # what the class is: a dataclass with eq and repr
            try:
                setattr(params, flag, True)
            except AttributeError:      # pragma: no cover - a Python whose params are read-only
                pass
        if "__eq__" not in body:
            _method(out, _eq(compare))
        explicit_hash = "__hash__" in body and not (body["__hash__"] is None and "__eq__" in body)
        if not explicit_hash:
            if frozen:
                _method(out, _hash(tuple(f.name for f in fields if (f.compare if f.hash is None else f.hash))))
            else:
                out.__hash__ = None
        if "__repr__" not in body:
            _method(out, _repr(tuple(f.name for f in fields if f.repr)))
        return out

    return build if cls is None else build(cls)


def _eq(names: tuple[str, ...]) -> Any:
    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return tuple([getattr(self, n) for n in names]) == tuple([getattr(other, n) for n in names])
        return NotImplemented

    return __eq__


def _hash(names: tuple[str, ...]) -> Any:
    def __hash__(self):
        return hash(tuple([getattr(self, n) for n in names]))

    return __hash__


def _repr(names: tuple[str, ...]) -> Any:
    @reprlib.recursive_repr()
    def __repr__(self):
        return f"{self.__class__.__qualname__}(" + ", ".join(f"{n}={getattr(self, n)!r}" for n in names) + ")"

    return __repr__


def _method(cls: type, fn: Any) -> None:
    """Attach ``fn`` as the class's method, named as ``dataclass`` names its own (``help()`` then lists it
    with the class's module and the inherited docstring)."""
    fn.__qualname__ = f"{cls.__qualname__}.{fn.__name__}"
    fn.__module__ = cls.__module__
    setattr(cls, fn.__name__, fn)
