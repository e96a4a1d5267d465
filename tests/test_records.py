"""``perturb.core.frozen.record`` is ``dataclasses.dataclass``: the same classes, built with fewer compiled methods.

Every class shape the package declares is built twice, once with ``dataclasses.dataclass`` and once with
``record``, and the two are compared: the ``__init__`` signature and the generated docstring, equality,
hash values, ``repr`` (recursion included), frozenness, ``__match_args__``, ``dataclasses.fields`` /
``replace`` / ``asdict``, ``__post_init__`` validation, inheritance, methods written in the class body, and a
pickle round trip.
"""

from __future__ import annotations

import dataclasses
import inspect
import pickle
import sys
from dataclasses import field

import pytest

from perturb.core.frozen import record


def _shapes(decorate, frozen=True):
    """The class shapes, decorated by ``decorate(frozen)`` (``dataclass`` or ``record``)."""
    deco = decorate(frozen)

    @deco
    class Plain:
        """A record."""

        a: int
        b: tuple = ()
        c: object = None

    @deco
    class Factory:
        """Defaults from factories, a field left out of __init__, of comparison, of repr and of the hash."""

        name: str
        items: tuple = field(default_factory=tuple)
        cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)
        note: str = field(default="", compare=False)
        weight: int = field(default=1, hash=False)

    @deco
    class Checked:
        """Validated on construction."""

        n: int

        def __post_init__(self):
            if self.n < 0:
                raise ValueError("n must be >= 0")

    class Undocumented:
        x: int
        y: float = 0.5

    Undocumented = deco(Undocumented)

    @deco
    class Own:
        """__eq__, __hash__ and __repr__ written in the body are kept."""

        v: int

        def __eq__(self, other):
            return isinstance(other, Own) and self.v % 10 == other.v % 10

        def __hash__(self):
            return self.v % 10

        def __repr__(self):
            return f"Own<{self.v}>"

    @deco
    class OwnEq:
        """Only __eq__ in the body: dataclass adds the field hash to a frozen class."""

        v: int

        def __eq__(self, other):
            return isinstance(other, OwnEq) and self.v == other.v

    @deco
    class Child(Plain):
        """Inherits the fields of Plain."""

        d: str = "child"

    return {c.__name__: c for c in (Plain, Factory, Checked, Undocumented, Own, OwnEq, Child)}


STD = {frozen: _shapes(lambda fr: dataclasses.dataclass(frozen=fr), frozen) for frozen in (True, False)}
REC = {frozen: _shapes(lambda fr: record(frozen=fr), frozen) for frozen in (True, False)}
ARGS = {"Plain": [(1,), (1, (2, 3), "c")], "Factory": [("n",), ("n", (1,), )], "Checked": [(3,)],
        "Undocumented": [(1,), (2, 1.5)], "Own": [(3,), (13,)], "OwnEq": [(4,)], "Child": [(1,), (1, (), None, "x")]}


@pytest.mark.parametrize("frozen", [True, False])
@pytest.mark.parametrize("name", sorted(ARGS))
def test_record_is_the_dataclass(name, frozen):
    std, rec = STD[frozen][name], REC[frozen][name]
    assert str(inspect.signature(rec)) == str(inspect.signature(std))
    assert rec.__doc__ == std.__doc__
    assert rec.__match_args__ == std.__match_args__
    assert [(f.name, f.type, f.default, f.init, f.repr, f.compare, f.hash) for f in dataclasses.fields(rec)] == \
        [(f.name, f.type, f.default, f.init, f.repr, f.compare, f.hash) for f in dataclasses.fields(std)]
    params = (rec.__dataclass_params__, std.__dataclass_params__)
    assert [(p.init, p.repr, p.eq, p.order, p.unsafe_hash, p.frozen) for p in params[:1]] == \
        [(p.init, p.repr, p.eq, p.order, p.unsafe_hash, p.frozen) for p in params[1:]]
    assert (rec.__hash__ is None) == (std.__hash__ is None)
    for args in ARGS[name]:
        r, s, r2, s2 = rec(*args), std(*args), rec(*args), std(*args)
        assert repr(r) == repr(s)
        assert list(vars(r)) == list(vars(s))          # the fields set in the same order
        assert (r == r2) == (s == s2) and (r != r2) == (s != s2)
        assert (r == object()) is False and r.__eq__(object()) is NotImplemented or name in ("Own", "OwnEq")
        if std.__hash__ is not None:
            assert hash(r) == hash(s)
        assert dataclasses.asdict(r) == dataclasses.asdict(s)
        if name != "Factory":    # a field left out of __init__ cannot be passed to replace()
            assert repr(dataclasses.replace(r)) == repr(dataclasses.replace(s))
        first = dataclasses.fields(rec)[0].name
        if frozen:
            with pytest.raises(dataclasses.FrozenInstanceError):
                setattr(r, first, 0)
            with pytest.raises(dataclasses.FrozenInstanceError):
                delattr(r, first)
        else:
            setattr(r, first, 7)
            setattr(s, first, 7)
            assert repr(r) == repr(s)
    if len(ARGS[name]) > 1:
        a, b = (rec(*args) for args in ARGS[name])
        c, d = (std(*args) for args in ARGS[name])
        assert (a == b) == (c == d)


def test_validation_and_inheritance():
    for shapes in (REC[True], REC[False]):
        with pytest.raises(ValueError, match="n must be >= 0"):
            shapes["Checked"](-1)
        child, plain = shapes["Child"](1), shapes["Plain"](1)
        assert [f.name for f in dataclasses.fields(child)] == ["a", "b", "c", "d"]
        assert child != plain and plain != child           # equality needs the same class, as in dataclass
    with pytest.raises(TypeError, match="non-frozen"):    # the frozen flag is what dataclass checks
        dataclasses.dataclass(type("Bad", (REC[True]["Plain"],), {"__annotations__": {"z": "int"}, "z": 0}))


def _error(make, *args) -> str:
    """The message of the TypeError that ``make(*args)`` raises."""
    with pytest.raises(TypeError) as info:
        make(*args)
    return str(info.value)


@pytest.mark.parametrize("frozen", [True, False])
def test_wrong_calls_fail_as_the_dataclass_ones_do(frozen):
    """The closure ``__init__`` refuses what the generated one refuses, with the same message."""
    calls = [lambda c: c(), lambda c: c(1, (), None, 4), lambda c: c(1, a=2), lambda c: c(1, z=2),
             lambda c: c(1, (), None, 4, z=2), lambda c: c(1, (), None, 4, a=2), lambda c: c(b=1, z=2)]
    for call in calls:
        assert _error(call, REC[frozen]["Plain"]) == _error(call, STD[frozen]["Plain"])
    for name, call in (("Factory", lambda c: c()), ("Factory", lambda c: c("n", cache={})),
                       ("Child", lambda c: c(b=1)), ("Undocumented", lambda c: c(y=1))):
        assert _error(call, REC[frozen][name]) == _error(call, STD[frozen][name]), name
    r = REC[frozen]["Factory"]("n")
    assert r.cache == {} and r.cache is not REC[frozen]["Factory"]("n").cache   # a factory per instance


def test_class_rules_are_the_dataclass_ones():
    """What ``dataclass`` refuses at class creation, ``record`` refuses with the same message (it tells
    ``dataclass`` frozen=False and checks these itself), and a base stays frozen after a subclass is built."""
    def both(bases, ns, frozen):
        def build(deco, base):
            return deco(type("K", (base,), {"__annotations__": {"z": "int"}, "z": 0, **ns}))

        return [_error(build, record(frozen=frozen), bases[0]),
                _error(build, dataclasses.dataclass(frozen=frozen), bases[1])]

    rec, std = both((REC[True]["Plain"], STD[True]["Plain"]), {}, frozen=False)
    assert rec == std == "cannot inherit non-frozen dataclass from a frozen one"
    rec, std = both((REC[False]["Plain"], STD[False]["Plain"]), {}, frozen=True)
    assert rec == std == "cannot inherit frozen dataclass from a non-frozen one"
    rec, std = both((object, object), {"__setattr__": lambda self, n, v: None}, frozen=True)
    assert rec == std == "Cannot overwrite attribute __setattr__ in class K"
    rec, std = (_error(deco, type("K", (base,), {"__annotations__": {"z": "int"}}))   # z without a default
                for deco, base in ((record, REC[True]["Plain"]), (dataclasses.dataclass(frozen=True),
                                                                   STD[True]["Plain"])))
    assert rec == std == "non-default argument 'z' follows default argument"
    own = {"__annotations__": {"a": "int", "b": "int"}, "a": 0, "__init__": lambda self: None}
    assert _error(record, type("O", (), dict(own))) == _error(dataclasses.dataclass, type("O", (), dict(own)))
    with pytest.raises(TypeError, match="record does not build InitVar fields"):
        record(type("V", (), {"__annotations__": {"a": "int", "s": dataclasses.InitVar[int]}}))
    assert REC[True]["Plain"].__dataclass_params__.frozen and REC[True]["Child"].__dataclass_params__.frozen


def test_recursive_repr_and_pickle():
    loop = Node("a", [])
    loop.children.append(loop)
    assert repr(loop) == "Node(label='a', children=[...])"
    twin = pickle.loads(pickle.dumps(Leaf(2, ("x",))))
    assert twin == Leaf(2, ("x",)) and hash(twin) == hash(Leaf(2, ("x",)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        twin.n = 3


@record(frozen=False)
class Node:
    """A non-frozen record that can contain itself."""

    label: str
    children: list


@record
class Leaf:
    """A frozen record (module level, so that it pickles by reference)."""

    n: int
    tags: tuple = ()


def test_generated_methods_read_as_the_dataclass_ones_in_help():
    """The closures have the signatures of the generated methods and the class's module (so ``help()`` and
    ``inspect.getdoc`` show them as it shows a dataclass's)."""
    for name in ("__init__", "__setattr__", "__delattr__", "__eq__", "__hash__", "__repr__"):
        std, rec = getattr(STD[True]["Plain"], name), getattr(REC[True]["Plain"], name)
        assert str(inspect.signature(rec)) == str(inspect.signature(std)), name
        assert rec.__module__ == std.__module__ and rec.__qualname__ == std.__qualname__
        assert inspect.getdoc(rec) == inspect.getdoc(std)


def test_builds_from_threads_see_their_bases_frozen():
    """Record subclasses of one frozen base built from three threads at once all succeed (a build thaws the
    bases' dataclass flags while dataclass collects the fields; builds are serialised and read the declared
    frozenness), and the base stays frozen."""
    import threading

    base = REC[True]["Plain"]
    failures: list = []

    def work(tag: int) -> None:
        for i in range(400):
            try:
                record(type(f"T{tag}_{i}", (base,), {"__annotations__": {"z": "int"}, "z": 0}))
            except Exception as exc:            # noqa: BLE001 - collected and asserted below
                failures.append(repr(exc))

    threads = [threading.Thread(target=work, args=(k,)) for k in range(3)]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)             # switch threads inside builds (unserialised: hundreds fail)
    try:
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(interval)
    assert failures == [] and base.__dataclass_params__.frozen


def test_what_record_does_not_build_is_refused_by_name():
    """A field named ``self`` (dataclass renames its own parameter then) is refused with a TypeError that names
    it, and the factory marker passed explicitly means "the factory", as in dataclass."""
    with pytest.raises(TypeError, match="field named 'self'"):
        record(type("S", (), {"__annotations__": {"self": "int"}}))
    marker = dataclasses._HAS_DEFAULT_FACTORY
    assert REC[True]["Factory"]("n", marker).items == STD[True]["Factory"]("n", marker).items == ()
