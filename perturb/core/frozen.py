"""Read-only containers for records that are frozen once their stage returns them, and :func:`record`, the
decorator that declares a record class.

:func:`record` is ``dataclasses.dataclass`` (frozen by default) with the same fields, ``__init__``,
``__eq__``, ``__hash__``, ``__repr__``, frozenness, ``__match_args__`` and ``dataclasses.fields`` /
``replace`` / ``asdict``.  It differs only in how the class is built: ``dataclass`` compiles every method
from source with its own ``exec`` (six for a frozen class), which costs about 0.7 ms per class on
Python 3.11, most of the import time of the oscillator stages, paid in every process (issue 12 measures
the whole process).  Here ``dataclass`` only collects the fields (no method), and every method is a
closure over the field names, with the same semantics as the generated one:

* ``__init__``: the ``init`` fields as positional-or-keyword parameters in field order, with their
  defaults (a factory called per instance, as for a field left out of ``__init__``), set with
  ``object.__setattr__`` when frozen, then ``__post_init__()``; its ``__signature__`` and annotations are
  the generated method's, so ``inspect.signature``, ``help()`` and the class docstring read the same;
* frozen: ``__setattr__``/``__delattr__`` raise ``FrozenInstanceError`` for the record's fields (for any
  name on the record class itself), and defer to the base class otherwise;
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
import inspect
import reprlib
import threading
import weakref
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
        with _BUILDING:         # one build at a time: the bases' frozen flags are thawed during the call
            bases = [b for b in cls.__mro__[1:] if dataclasses.is_dataclass(b)]
            if bases:                   # the rules dataclass applies, checked here: it is told frozen=False
                if any(_frozen(b) for b in bases) and not frozen:
                    raise TypeError("cannot inherit non-frozen dataclass from a frozen one")
                if not any(_frozen(b) for b in bases) and frozen:
                    raise TypeError("cannot inherit frozen dataclass from a non-frozen one")
            if frozen:
                for name in ("__setattr__", "__delattr__"):
                    if name in body:
                        raise TypeError(f"Cannot overwrite attribute {name} in class {cls.__name__}")
            thawed = [b.__dataclass_params__ for b in bases if b.__dataclass_params__.frozen]
            for params in thawed:       # (dataclass refuses a non-frozen class on a frozen base)
                params.frozen = False
            try:
                out = dataclasses.dataclass(cls, init=False, eq=False, repr=False, frozen=False)
            finally:
                for params in thawed:
                    params.frozen = True
            _FROZEN[out] = frozen
            params = out.__dataclass_params__
            for flag, value in (("init", True), ("eq", True), ("repr", True), ("frozen", frozen)):
                setattr(params, flag, value)        # what the class is: the dataclass(frozen=frozen)
        fields = dataclasses.fields(out)
        seen_default = False
        for f in fields:            # dataclass's own check (it runs in the __init__ it is not asked to build)
            if f.init:
                if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING:
                    seen_default = True
                elif seen_default:
                    raise TypeError(f"non-default argument {f.name!r} follows default argument")
        if "__init__" not in body:
            _method(out, _init(out, fields, frozen))
            if not body.get("__doc__"):          # dataclass's docstring, from the signature
                out.__doc__ = out.__name__ + str(inspect.signature(out)).replace(" -> None", "")
        if frozen:
            names = frozenset(f.name for f in fields)
            _method(out, _setattr(out, names))
            _method(out, _delattr(out, names))
        compare = tuple(f.name for f in fields if f.compare)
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


_BUILDING = threading.RLock()
_FROZEN: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Whether each record class is frozen, as declared: read by a build instead of the class's
``__dataclass_params__.frozen``, which a build in progress may have thawed (a build nested in another,
e.g. from code that dataclass runs, on the same base)."""


def _frozen(cls: type) -> bool:
    """Whether the dataclass ``cls`` is frozen (a record's declaration, else its dataclass parameters)."""
    declared = _FROZEN.get(cls)
    return cls.__dataclass_params__.frozen if declared is None else declared


def _init(cls: type, fields: tuple, frozen: bool) -> Any:
    """The ``__init__`` of ``fields`` (module docstring): positional-or-keyword ``init`` fields in order."""
    missing_ = dataclasses.MISSING
    if any(f.kw_only is True for f in fields if hasattr(f, "kw_only")):
        raise TypeError(f"{cls.__name__}: record does not build keyword-only fields; use dataclass")
    if any(f._field_type is dataclasses._FIELD_INITVAR for f in cls.__dataclass_fields__.values()):
        raise TypeError(f"{cls.__name__}: record does not build InitVar fields; use dataclass")
    if any(f.name == "self" for f in fields):
        raise TypeError(f"{cls.__name__}: record does not build a field named 'self'; use dataclass")
    order = tuple(f.name for f in fields if f.init)
    position = {name: i for i, name in enumerate(order)}
    plan = []                   # (name, position or None, default or MISSING, factory or MISSING)
    for f in fields:
        if f.init or f.default_factory is not missing_:
            plan.append((f.name, position.get(f.name), f.default if f.init else missing_, f.default_factory))
    required = tuple(f.name for f in fields if f.init and f.default is missing_ and f.default_factory is missing_)
    store = object.__setattr__ if frozen else setattr
    sentinel = dataclasses._HAS_DEFAULT_FACTORY
    post_init = hasattr(cls, "__post_init__")
    where = f"{cls.__qualname__}.__init__()"
    least = len(required) + 1
    takes = (f"from {least} to {len(order) + 1} positional arguments" if least < len(order) + 1 else
             f"{least} positional argument{'s' if least > 1 else ''}")

    def __init__(self, *args, **kwargs):
        n = len(args)
        for key in kwargs:          # in CPython's order: keywords, then the positional count, then missing
            i = position.get(key)
            if i is None:
                raise TypeError(f"{where} got an unexpected keyword argument {key!r}")
            if i < n:
                raise TypeError(f"{where} got multiple values for argument {key!r}")
        if n > len(order):
            raise TypeError(f"{where} takes {takes} but {n + 1} were given")
        lacking = [name for name in required if position[name] >= n and name not in kwargs]
        if lacking:
            raise TypeError(f"{where} missing {len(lacking)} required positional argument"
                            f"{'s' if len(lacking) > 1 else ''}: {_names(lacking)}")
        for name, i, default, factory in plan:
            if i is None:                               # a field left out of __init__
                value = factory()
            elif i < n:
                value = args[i]
            elif name in kwargs:
                value = kwargs[name]
            else:
                value = default if factory is missing_ else factory()
            if value is sentinel and factory is not missing_:     # dataclass's marker of "the factory"
                value = factory()
            store(self, name, value)
        if post_init:
            self.__post_init__()

    empty = inspect.Parameter.empty
    kind = inspect.Parameter.POSITIONAL_OR_KEYWORD
    by_name = {f.name: f for f in fields}
    __init__.__signature__ = inspect.Signature(
        [inspect.Parameter("self", kind)]
        + [inspect.Parameter(name, kind, annotation=by_name[name].type,
                             default=(by_name[name].default if by_name[name].default is not missing_ else
                                      sentinel if by_name[name].default_factory is not missing_ else empty))
           for name in order], return_annotation=None)
    __init__.__annotations__ = {**{name: by_name[name].type for name in order}, "return": None}
    return __init__


def _names(names: list[str]) -> str:
    """Python's listing of missing arguments: 'a', 'a' and 'b', 'a', 'b', and 'c'."""
    quoted = [repr(n) for n in names]
    if len(quoted) == 1:
        return quoted[0]
    if len(quoted) == 2:
        return f"{quoted[0]} and {quoted[1]}"
    return ", ".join(quoted[:-1]) + f", and {quoted[-1]}"


def _setattr(cls: type, names: frozenset) -> Any:
    def __setattr__(self, name, value):
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    return __setattr__


def _delattr(cls: type, names: frozenset) -> Any:
    def __delattr__(self, name):
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    return __delattr__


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
