"""Input checks shared by every generated evaluator, and the one :class:`ValidityWarning`.

Plain numpy-only Python, shipped verbatim to ``generated/_runtime/checks.py`` by ``perturb regen``.
A generated module builds one :class:`Module` record (its name, ``PARAMETERS``, ``VALIDITY`` and the
parameter :class:`Condition` list derived from the spec) and decorates every function with
:meth:`Module.checked`, so that each call first goes through :meth:`Module.inputs`, which

* refuses unknown keywords and missing required parameters, naming the allowed ones;
* reads ``eps`` as a real finite scalar in ``(0, EPS_MAX]`` (a ``ValidityWarning`` above ``EPS_MAX``;
  a ``numpy.float32``/``float16`` value is read as the shortest decimal that rounds to it, so
  ``float32(0.1)`` is 0.1 and not 0.10000000149);
* reads every parameter and positional argument as a real, finite numeric array (strings, complex
  values, NaN and infinities refused by name);
* broadcasts the positional arguments together (parameters must broadcast with them);
* checks the parameter domain of the derivation (:class:`Condition`: refuse or warn, with the reason);
* warns when the time argument leaves ``[0, validity_time]``.
"""

from __future__ import annotations

import functools
import inspect
import textwrap
import warnings

import numpy

__all__ = ["ARGUMENTS", "EPS_MAX", "REQUIRED", "Condition", "Module", "ValidityWarning", "array", "eigenvalues",
           "eps_value", "full", "real_scalar", "shape", "stack"]

#: eps above this is "not small": a ValidityWarning
EPS_MAX = 0.3

#: the docstring lines of arguments that many evaluators share (entries of :meth:`Module.documented`)
ARGUMENTS = {
    "tau": "array_like, slow time eps*t",
    "eps": "float, the small parameter",
    "x, t": "array_like, physical positions 0 <= x <= l(t) and times (broadcast together)",
    "a, b": "1-D sequences of finite sine coefficients of u(x, 0) and u_t(x, 0) on the initial domain",
}


class ValidityWarning(UserWarning):
    """Inputs outside the regime where the approximation is claimed (eps not small, t past validity,
    a parameter outside the range the derivation assumed).  One class for every generated module, so
    one ``warnings.filterwarnings(..., category=ValidityWarning)`` covers them all."""


class _Required:
    def __repr__(self) -> str:
        return "<required>"


#: default of a parameter without default (``x(t, *, eps, mu=REQUIRED)``)
REQUIRED = _Required()


def _kind(value) -> str:
    return type(value).__name__


def array(fname: str, name: str, value) -> numpy.ndarray:
    """``value`` as a real, finite float array; ``TypeError`` for non-numeric or complex input,
    ``ValueError`` for NaN or infinities (naming ``name`` and the first bad entry)."""
    if isinstance(value, str | bytes):
        raise TypeError(f"{fname}(): {name} must be a real number or array (got {_kind(value)} {value!r})")
    try:
        arr = numpy.asarray(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{fname}(): {name} must be a real number or array ({exc})") from None
    if arr.dtype.kind == "c":
        raise TypeError(f"{fname}(): {name} must be real (got complex values)")
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{fname}(): {name} must be a real number or array (got {_kind(value)})")
    if arr.dtype.kind != "f" or arr.dtype.itemsize < 8:
        arr = arr.astype(float)
    if arr.size and not numpy.all(numpy.isfinite(arr)):
        bad = numpy.argwhere(~numpy.isfinite(arr))[0]
        where = f" at index {tuple(int(i) for i in bad)}" if arr.ndim else ""
        raise ValueError(f"{fname}(): {name} must be finite (got {float(arr[tuple(bad)])!r}{where})")
    return arr


def real_scalar(fname: str, name: str, value) -> float:
    """A real finite scalar (see :func:`array`)."""
    arr = array(fname, name, value)
    if arr.ndim != 0:
        raise ValueError(f"{fname}(): {name} must be a scalar (got shape {arr.shape})")
    return float(arr)


def eps_value(fname: str, eps) -> float:
    """The small parameter: a real finite scalar, > 0 (else ``ValueError``), warned above ``EPS_MAX``.

    A float32 or float16 value is read as the shortest decimal that rounds to it in its own precision
    (``float32(0.1)`` -> 0.1), so that the validity time ``1/eps`` is what the user typed."""
    if isinstance(eps, numpy.ndarray) and eps.ndim == 0:
        eps = eps[()]                     # a 0-d array: its scalar (float32 read as typed, below)
    if isinstance(eps, numpy.floating) and eps.dtype.itemsize < 8 and numpy.isfinite(eps):
        eps = float(numpy.format_float_positional(eps, unique=True, trim="-"))
    value = real_scalar(fname, "eps", eps)
    if not value > 0:
        raise ValueError(f"{fname}(): eps must be > 0 (got {value!r})")
    if value > EPS_MAX:
        warnings.warn(f"{fname}(): eps = {value!r} is not small (> {EPS_MAX}): the asymptotic approximation is "
                      "not to be trusted", ValidityWarning, stacklevel=4)
    return value


def full(value, shape) -> numpy.ndarray:
    """``value`` broadcast to ``shape`` (a fresh float or complex array)."""
    value = numpy.asarray(value)
    if value.dtype.kind in "biu":
        value = value.astype(float)
    return value if value.shape == shape else numpy.broadcast_to(value, shape).copy()


def shape(*values) -> tuple:
    """The broadcast shape of ``values``."""
    return numpy.broadcast_shapes(*(numpy.shape(v) for v in values))


def stack(*rows) -> numpy.ndarray:
    """``rows`` broadcast together and stacked along a new first axis."""
    return numpy.stack(numpy.broadcast_arrays(*rows))


def eigenvalues(matrix) -> tuple:
    """``(lam, growth, verdict)`` of a real square matrix of shape ``(n, n) + shape`` (an evaluator's matrix
    output): its n eigenvalues (``numpy.linalg.eigvals``), shape ``(n,) + shape``, by decreasing real
    part (ties: increasing imaginary part); ``growth``, the largest real part; ``verdict`` 1 where
    growth > tol (unstable), -1 where growth < -tol (stable), 0 in between (neutral at this order), with
    tol = 1e-10 (1 + max |M_ij|)."""
    m = numpy.asarray(matrix, dtype=float)
    lam = numpy.linalg.eigvals(numpy.moveaxis(m, (0, 1), (-2, -1)))
    lam = numpy.take_along_axis(lam, numpy.lexsort((lam.imag, -lam.real), axis=-1), axis=-1)
    growth = lam.real[..., 0]
    tol = 1e-10 * (1.0 + numpy.max(numpy.abs(m), axis=(0, 1)))
    verdict = numpy.where(growth > tol, 1.0, numpy.where(growth < -tol, -1.0, 0.0))
    return numpy.moveaxis(lam, -1, 0), growth, verdict


class Condition:
    """A parameter domain of the derivation: ``test(*values)`` true somewhere means the inputs are
    outside it; ``refuse`` raises ``ValueError``, else a ``ValidityWarning``.  ``measure`` (optional,
    same arguments) is the quantity shown in the message (``{value}`` in ``message``)."""

    def __init__(self, names: tuple[str, ...], test, message: str, refuse: bool, measure=None) -> None:
        self.names, self.test, self.message, self.refuse, self.measure = names, test, message, refuse, measure

    def check(self, fname: str, values: dict) -> None:
        if not all(n in values for n in self.names):
            return
        args = [values[n] for n in self.names]
        with numpy.errstate(all="ignore"):
            bad = numpy.asarray(self.test(*args))
            if not numpy.any(bad):
                return
            shown = ""
            if self.measure is not None:
                m = numpy.asarray(self.measure(*args), dtype=float)
                shown = f"{float(numpy.max(numpy.where(numpy.broadcast_to(bad, m.shape), m, -numpy.inf))):.6g}"
        text = f"{fname}(): " + self.message.replace("{value}", shown)
        if self.refuse:
            raise ValueError(text)
        warnings.warn(text, ValidityWarning, stacklevel=4)


class Module:
    """What the checks need to know about one generated module; :meth:`checked` decorates its functions.

    ``name``; ``parameters`` (``PARAMETERS``: name -> meaning); ``validity`` (``VALIDITY``, the text of
    the validity time); ``conditions``: :class:`Condition` records of the parameter domain;
    ``defaults`` (``DEFAULTS``); ``validity_time`` (``validity_time(eps, **validity_params)``, unchecked;
    set by :meth:`validity_function`).
    """

    def __init__(self, name: str, parameters: dict, validity: str, conditions: tuple = (), defaults=None,
                 validity_time=None, validity_params: tuple[str, ...] = ()) -> None:
        self.name, self.parameters, self.validity = name, parameters, validity
        self.validity_time, self.validity_params, self.conditions = validity_time, validity_params, conditions
        self.defaults = dict(defaults or {})

    def validity_function(self, fn):
        """The public ``validity_time(*, eps, <params>)`` of ``fn(eps, *params)`` (a lambda whose
        argument names are ``eps`` and the parameters), checked like every function; registered for
        the time checks."""
        code = fn.__code__
        params = tuple(code.co_varnames[1:code.co_argcount])
        self.validity_time = lambda eps, **kw: fn(eps, *(kw[n] for n in params))
        self.validity_params = params

        def validity_time(*, eps, **other):
            given = {n: other.pop(n, self.defaults.get(n, REQUIRED)) for n in params}
            eps, values, _, _ = self.inputs("validity_time", eps, given, other)
            return fn(eps, *values)

        validity_time.__doc__ = f"Time up to which the approximation is claimed: {self.validity}."
        validity_time.__qualname__ = validity_time.__name__ = "validity_time"
        return validity_time

    def checked(self, fname: str, *, time: str | None = None, slow: str | None = None, scalar: bool = False,
                free: tuple[str, ...] = ()):
        """Decorator of a generated function ``f(<args>, *, eps, <params>, **other)``: every call goes
        through :meth:`inputs` and ``f`` receives the checked values (positional arguments broadcast
        together, except those named in ``free``, which are only made real finite arrays).  The
        undecorated function stays available as ``__wrapped__``."""
        def wrap(fn):
            sig = inspect.signature(fn)
            kinds = inspect.Parameter
            positional = [n for n, p in sig.parameters.items() if p.kind is kinds.POSITIONAL_OR_KEYWORD]
            keywords = [n for n, p in sig.parameters.items() if p.kind is kinds.KEYWORD_ONLY and n != "eps"]

            @functools.wraps(fn)
            def run(*args, **kwargs):
                try:
                    bound = sig.bind(*args, **kwargs)
                except TypeError as exc:
                    raise TypeError(f"{fname}(): {exc}") from None
                bound.apply_defaults()
                v = bound.arguments
                broadcast = {n: v[n] for n in positional if n not in free}
                eps, params, arrays, _ = self.inputs(fname, v["eps"], {n: v[n] for n in keywords}, v.get("other", {}),
                                                     broadcast, time=time, slow=slow, scalar=scalar)
                checked = dict(zip(broadcast, arrays))
                call = [checked[n] if n in checked else array(fname, n, v[n]) for n in positional]
                return fn(*call, eps=eps, **dict(zip(keywords, params)))

            return run

        return wrap

    def keywords(self, fname: str, given: dict, other: dict) -> None:
        """Refuse unknown keywords and missing required parameters, naming the allowed ones."""
        unknown = sorted(k for k in other if k not in self.parameters)
        if unknown:
            allowed = ", ".join(["eps", *self.parameters])
            raise TypeError(f"{fname}() got unknown parameter(s) {', '.join(unknown)}; allowed: {allowed}")
        missing = [k for k, v in given.items() if v is REQUIRED]
        if missing:
            what = "; ".join(f"{k} ({self.parameters[k]})" for k in missing)
            raise TypeError(f"{fname}() missing required parameter(s): {what}")

    def inputs(self, fname: str, eps, params: dict, other: dict, args: dict | None = None,
               time: str | None = None, slow: str | None = None, scalar: bool = False):
        """All checks of one call; returns ``(eps, params, args, shape)``: the checked parameter values
        and positional arguments (tuples, in the order given) and the broadcast shape of all of them.

        ``time`` names the argument checked against ``validity_time``, ``slow`` one checked against
        ``eps * validity_time`` (a slow time); ``scalar``: parameters must be scalars (functions that
        integrate a flow)."""
        self.keywords(fname, params, other)
        eps = eps_value(fname, eps)
        conv = real_scalar if scalar else array
        values = {n: conv(fname, n, v) for n, v in params.items()}
        scope = {"eps": eps, **values}
        for c in self.conditions:
            c.check(fname, scope)
        arrays = self.broadcast(fname, args or {}, values)
        full_shape = shape(*arrays, *values.values())
        if time is not None or slow is not None:
            name = time if time is not None else slow
            self.check_time(fname, arrays[list(args).index(name)], eps, values, name=name, slow=slow is not None)
        return eps, tuple(values.values()), arrays, full_shape

    def broadcast(self, fname: str, args: dict, params: dict) -> tuple:
        """The positional arguments as real finite arrays broadcast together; the parameters must
        broadcast with them."""
        arrays = {n: array(fname, n, v) for n, v in args.items()}
        try:
            common = shape(*arrays.values())
            numpy.broadcast_shapes(common, *(numpy.shape(v) for v in params.values()))
        except ValueError:
            shapes = ", ".join(f"{n} {numpy.shape(v)}" for n, v in [*arrays.items(), *params.items()])
            raise ValueError(f"{fname}(): shapes do not broadcast together: {shapes}") from None
        return tuple(numpy.broadcast_to(v, common) for v in arrays.values())

    def check_time(self, fname: str, t: numpy.ndarray, eps: float, values: dict, name: str = "t",
                   slow: bool = False) -> None:
        """Warn when ``t`` leaves ``[0, validity_time]`` (``slow``: ``[0, eps * validity_time]``)."""
        if t.size == 0 or self.validity_time is None:
            return
        if not all(n in values for n in self.validity_params):
            return
        limit = float(numpy.min(self.validity_time(eps=eps, **{n: values[n] for n in self.validity_params})))
        limit *= eps if slow else 1.0
        t_min, t_max = float(numpy.min(t)), float(numpy.max(t))
        if t_min < 0 or t_max > limit * (1 + 1e-9):
            text = f"eps*({self.validity})" if slow else self.validity
            warnings.warn(f"{fname}(): {name} in [{t_min:.6g}, {t_max:.6g}] leaves the validity interval "
                          f"0 <= {name} <= {text} = {limit:.6g}", ValidityWarning, stacklevel=3)

    def module_doc(self, doc: str | None, functions: tuple[str, ...], derived: str, order: int) -> str | None:
        """The module docstring: ``doc`` (the title and the summary, as the module writes them) and two
        paragraphs assembled from this record: where it was ``derived`` (``"perturb VERSION from
        derivations/NAME.py"``) to which ``order``, the ``functions`` with the validity range; and every
        parameter with its meaning and default (``PARAMETERS``, ``DEFAULTS``)."""
        if doc is None:                 # python -OO
            return None
        where = " in the parameter domain (VALIDITY_CONDITIONS)" if self.conditions else ""
        names = ", ".join((*functions, "validity_time"))
        meanings = [f"{n} = {m}" + (f" (default {self.defaults[n]!r})" if n in self.defaults else "")
                    for n, m in self.parameters.items()]
        listing = (f"Derived by {derived} (multiple timescales, order {order}; every step in generated/"
                   f"{self.name}.tex).  "
                   f"Functions: {names} (help() gives the formulas).  Small parameter eps in (0, {EPS_MAX:g}] "
                   f"(warns above); valid for t in [0, {self.validity}]{where}.  Needs numpy and "
                   f"generated/_runtime/ (`perturb export {self.name}`: one file).")
        paragraphs = (listing, f"Parameters: {'; '.join(meanings) or 'none'}.")
        wrapped = (textwrap.fill(p, 100, break_long_words=False, break_on_hyphens=False) for p in paragraphs)
        return doc.rstrip() + "\n\n" + "\n\n".join(wrapped) + "\n"

    def documented(self, *entries: str, returns: str = ""):
        """Decorator: completes the function's docstring with its numpydoc ``Parameters`` section and
        the ``returns`` line.  Each entry, in order, is a key of :data:`ARGUMENTS`, ``"PARAMETERS"``
        (the function's keyword-only arguments that are module parameters, in signature order, with
        their meanings and defaults) or a whole ``"name : text"`` line.  The function is returned
        itself (nothing wraps it)."""
        def wrap(fn):
            if fn.__doc__ is None:      # python -OO
                return fn
            lines = ["Parameters", "----------"]
            for entry in entries:
                if entry == "PARAMETERS":
                    for n, p in inspect.signature(fn).parameters.items():
                        if p.kind is p.KEYWORD_ONLY and n in self.parameters:
                            default = "" if p.default is REQUIRED else f" (default {p.default!r})"
                            lines.append(f"{n} : {self.parameters[n]}{default}")
                else:
                    lines.append(f"{entry} : {ARGUMENTS[entry]}" if entry in ARGUMENTS else entry)
            lines += ["", returns] if returns else []
            body = [line for line in fn.__doc__.splitlines()[1:] if line.strip()]
            pad = " " * min((len(line) - len(line.lstrip()) for line in body), default=4)   # the docstring's own
            fn.__doc__ = (fn.__doc__.rstrip() + "\n\n" + "\n".join(pad + line if line else "" for line in lines)
                          + "\n" + pad)
            return fn

        return wrap
