"""Typed IR blocks of modal fields and infinite chains (macros in ``perturb/templates/chain.j2`` and
``perturb/continuum/templates/string.j2``; numerics in ``perturb/runtime/{chain,field}.py``).

:class:`ChainNumbers`
    the SymPy numbers of an exact chain solution that the runtime's ``chain.Chain`` takes: generator
    ``N``, ``lambda^2``, ``kappa``, ``nu``, gauge ``phi``, rescaling shift ``s`` (``None``: ``c_k = 1``).
:class:`ChainBlock` (``"chain"``)
    ``name(tau, a, modes=None, *, eps, <params>)``: the exact ``A_k(tau)`` of a chain.
:class:`ModalAmplitudesBlock` (``"string_amplitudes"``)
    ``name(tau, *, eps, <params>, a, b, modes=None)``: slow mode amplitudes from the sine coefficients
    ``a, b`` of the initial data, diagonal (``growth``) or an exact chain (``chain``).
:class:`ModalFieldBlock` (``"string_field"``)
    ``name(x, t, *, eps, <params>, a, b, modes=None)``: ``u = sum_k 2 Re(A_k e^{i phase_k}) sin(k pi x/l)``
    with the amplitudes of the block named ``source``.
:class:`ScalarBlock` (``"string_scalar"``)
    ``name(<args>)``: a plain function of its arguments (no eps), refused where ``undefined`` holds.

:class:`SecondOrderTerms`
    the O(eps^2) data a :class:`ModalFieldBlock` carries at order 2 (diagonal string): closed forms in
    the symbolic mode index ``k``, summed over the data modes at run time (``field.SecondOrderField``).
:class:`HarmonicSecondOrderTerms`
    the O(eps^2) records of the harmonic string's chain (``ModalFieldBlock.harmonic2``): the first- and
    second-order chain coefficients in ``k``, row 1, the particular parts of ``w_1`` and the velocity
    operator of the data, summed at run time by ``harmonic2.HarmonicField``.

Conditions are ``(SymPy condition, message)`` pairs: ``refuse`` raises ``ValueError`` where the condition
holds anywhere, ``warn`` a ``ValidityWarning``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import sympy as sp

from ..core.frozen import record
from .blocks import Arg, Block, IRError

__all__ = ["ChainBlock", "ChainNumbers", "HarmonicSecondOrderTerms", "ModalAmplitudesBlock", "ModalFieldBlock",
           "ScalarBlock", "SecondOrderTerms"]

Condition = tuple[Any, str]
_TAU, _K, _AK, _BK = sp.symbols("tau k a_k b_k")


def _fail(block: str, msg: str) -> None:
    raise IRError(f"IR block {block!r}: {msg}")


def _check_conditions(block: str, conds: tuple, what: str) -> None:
    for item in conds:
        if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], str)
                and isinstance(item[0], sp.Basic)):
            _fail(block, f"{what} must be (SymPy condition, message) pairs (got {item!r})")


def _exprs(block: str, what: str, *values: Any) -> None:
    for v in values:
        if not isinstance(v, sp.Basic):
            _fail(block, f"{what} must be SymPy expressions (got {type(v).__name__})")


@record
class ChainNumbers:
    """The chain solution's numbers, as SymPy expressions in the parameters (see the module docstring)."""

    N: tuple
    lam2: Any
    kappa: Any
    nu: Any
    gauge: Any
    shift: Any = None
    max_fft: int = 2**22

    def __post_init__(self) -> None:
        object.__setattr__(self, "N", tuple(sp.sympify(e) for e in self.N))
        for name in ("lam2", "kappa", "nu", "gauge"):
            object.__setattr__(self, name, sp.sympify(getattr(self, name)))
        if self.shift is not None:
            object.__setattr__(self, "shift", sp.sympify(self.shift))
        if len(self.N) != 4:
            raise IRError(f"chain generator N needs four entries (got {len(self.N)})")
        if not (isinstance(self.max_fft, int) and self.max_fft >= 64 and self.max_fft & (self.max_fft - 1) == 0):
            raise IRError(f"max_fft must be a power of two >= 64 (got {self.max_fft!r})")

    @classmethod
    def of(cls, sol: Any, max_fft: int = 2**22) -> ChainNumbers:
        """From a :class:`perturb.continuum.chain.ChainSolution`."""
        return cls(tuple(sol.N), sol.lam2, sol.kappa, sol.nu, sol.gauge, sol.shift, max_fft)

    @property
    def nu_integer(self) -> bool:
        return bool(self.nu.is_integer)

    def exprs(self) -> tuple:
        """Every expression (for the parameter detection of code generation)."""
        return self.N + (self.lam2, self.kappa, self.nu, self.gauge) + (() if self.shift is None else (self.shift,))


TrigParts = tuple[tuple[tuple[int, str], sp.Expr], ...]


def trig_parts(expr: sp.Expr, xi: sp.Symbol, k: sp.Symbol) -> tuple[TrigParts, sp.Expr] | None:
    r"""``expr = sum c_{j,f}(k, ...) xi^j f(w k xi)``, ``f`` in ``{1, sin, cos}``, as
    ``(((j, f), c_{j,f}), ...), w)`` (sorted by ``(j, f)``; ``w`` a number, e.g. ``pi``), or ``None``
    when ``expr`` is not of that form (another trigonometric argument, a power of a trigonometric
    factor, a non-polynomial dependence on ``xi``).

    This is the form of the string's ``P_1`` and free-wave data on the Dirichlet basis (particular
    solutions of ``W'' + omega^2 W = poly(xi) trig``); the runtime sums each part as a sine or
    cosine series in ``w k xi`` with ``xi^j`` outside the sum, so no trigonometric function is
    evaluated per mode.  The recombined sum is checked equal to ``expr``.
    """
    e = sp.expand(expr)
    atoms = {a for a in e.atoms(sp.sin, sp.cos) if a.has(xi)}
    args = {a.args[0] for a in atoms}
    if len(args) > 1:
        return None
    w = sp.Integer(1)
    if args:
        w = sp.cancel(args.pop() / (k * xi))
        if not w.is_number or w.is_zero:
            return None
    parts: dict[tuple[int, str], sp.Expr] = {}
    for term in sp.Add.make_args(e):
        if term == 0:
            continue
        factors = sp.Mul.make_args(term)
        trig = [f for f in factors if f in atoms]
        if len(trig) > 1:
            return None
        kind = "1" if not trig else ("sin" if isinstance(trig[0], sp.sin) else "cos")
        rest = sp.Mul(*[f for f in factors if f not in atoms])
        c, j = rest.as_coeff_exponent(xi)
        if c.has(xi) or not (j.is_Integer and j >= 0):
            return None
        parts[(int(j), kind)] = parts.get((int(j), kind), sp.Integer(0)) + c
    out = tuple(sorted(((key, c) for key, c in parts.items() if c != 0), key=lambda kv: kv[0]))
    trig = {"1": lambda a: 1, "sin": sp.sin, "cos": sp.cos}
    back = sp.Add(*[c * xi ** j * trig[f](w * k * xi) for (j, f), c in out])
    if sp.expand(back - e) != 0:
        return None
    return out, w


#: the tables of :func:`trig_tables`: ``sin(w k xi)`` and ``cos(w k xi)`` (the names of the printed arguments)
TABLE_SIN, TABLE_COS = sp.Symbol("sin_kxi", real=True), sp.Symbol("cos_kxi", real=True)


def trig_tables(exprs: tuple, xi: sp.Symbol, k: sp.Symbol, checks: int = 3) -> tuple[tuple, sp.Expr] | None:
    r"""``exprs`` in the two tables ``S = sin(w k xi)``, ``C = cos(w k xi)`` (:data:`TABLE_SIN`, :data:`TABLE_COS`)
    and functions of ``xi`` alone: every ``sin``/``cos`` whose argument depends on ``k`` must have the argument
    ``w k xi + b xi`` (``w`` a nonzero number common to all, ``b`` a number), and is expanded by the addition
    theorem, ``sin(w k xi + b xi) = S cos(b xi) + C sin(b xi)``, ``cos(w k xi + b xi) = C cos(b xi) - S sin(b xi)``.
    Returns ``(rewritten, w)``, or None when ``exprs`` are not of that form.

    This is the form of the harmonic string's ``P_{k,s}`` (harmonics ``(k + s) pi xi`` of the particular
    solutions): the runtime evaluates two trigonometric tables per grid instead of one per distinct argument,
    and shares the sine table with the modal sum.  Checked: the rewritten expressions, with ``S`` and ``C``
    put back, equal the originals to 1e-25 at ``checks`` points of ``(k, xi)`` and the other symbols (rational
    values, 40 digits)."""
    exprs = tuple(sp.sympify(e) for e in exprs)
    atoms = set().union(*(e.atoms(sp.sin, sp.cos) for e in exprs)) if exprs else set()
    w, rep = None, {}
    for a in sorted(atoms, key=sp.default_sort_key):
        arg = sp.expand(a.args[0])
        if not arg.has(k):
            continue
        if not arg.has(xi):
            return None
        coeffs = sp.Poly(arg, k, xi).as_dict() if arg.is_polynomial(k, xi) else None
        if coeffs is None or set(coeffs) - {(1, 1), (0, 1)} or not all(c.is_number for c in coeffs.values()):
            return None
        wa, b = coeffs.get((1, 1), sp.Integer(0)), coeffs.get((0, 1), sp.Integer(0))
        if w is None:
            w = wa
        if wa != w or wa == 0:
            return None
        cb, sb = sp.cos(b * xi), sp.sin(b * xi)
        rep[a] = TABLE_SIN * cb + TABLE_COS * sb if isinstance(a, sp.sin) else TABLE_COS * cb - TABLE_SIN * sb
    if w is None:
        return None
    out = tuple(sp.expand(e.xreplace(rep)) for e in exprs)
    # no function of xi and k is left (another trigonometric or hyperbolic function, an exponential, ...): the
    # coefficients of the tables are rational in k and functions of xi alone
    if any(f.has(k) and f.has(xi) for e in out for f in e.atoms(sp.Function)):
        return None
    if any(p_.exp.has(k) and p_.base.has(xi) or p_.exp.has(xi) and p_.base.has(k) for e in out for p_ in e.atoms(sp.Pow)):
        return None
    out = tuple(_collect_tables(e) for e in out)
    back = {TABLE_SIN: sp.sin(w * k * xi), TABLE_COS: sp.cos(w * k * xi)}
    others = sorted(set().union(*(e.free_symbols for e in exprs)) - {xi, k}, key=sp.default_sort_key)
    for j in range(checks):
        pt = {k: sp.Integer(2 + 5 * j), xi: sp.Rational(3 + 2 * j, 11)}
        pt.update({q: sp.Rational(7 + 3 * i + j, 13 + i) for i, q in enumerate(others)})
        for e, r in zip(exprs, out):
            d = sp.N((e - r.xreplace(back)).xreplace(pt), 40)
            size = max(abs(sp.N(e.xreplace(pt), 40)), 1)
            if not abs(d) <= sp.Float("1e-25") * size:
                return None
    return out, w


def _collect_tables(e: sp.Expr, limit: int = 400) -> sp.Expr:
    """``S c_S + C c_C + c_1`` with each coefficient factored (a small polynomial in ``k``, ``xi`` and the
    trigonometric functions of ``xi``: one product per table in the printed code); the expanded ``e`` when a
    coefficient has more than ``limit`` operations (factoring is then not attempted)."""
    parts = sp.collect(e, [TABLE_SIN, TABLE_COS], evaluate=False)
    if set(parts) - {TABLE_SIN, TABLE_COS, sp.Integer(1)} or any(sp.count_ops(c) > limit for c in parts.values()):
        return e
    def factored(c):                          # terms of one denominator together, each group factored
        groups: dict = {}
        for term in sp.Add.make_args(sp.expand(c)):
            n, d = sp.fraction(sp.together(term))
            groups[d] = groups.get(d, sp.Integer(0)) + n
        return sp.Add(*[sp.factor(n) / d for d, n in sorted(groups.items(), key=lambda kv: sp.default_sort_key(kv[0]))])

    return sp.Add(*[factored(c) * (1 if t == 1 else t) for t, c in sorted(parts.items(), key=lambda kv: str(kv[0]))])


@record
class SecondOrderTerms:
    r"""The string to O(eps^2) for modes that do not couple, per mode ``k`` (symbolic), ``xi = x/l(t)``:

        u = sum_k 2 Re[Ahat_k e^{i phase_k} (sin(k pi xi) + eps P_1(xi, tau))]
            + eps [Phi(theta + xi) - Phi(theta - xi)],
        Ahat_k = initial(k, a_k, b_k) exp(exponent(k, tau)),  exponent = int g + eps int c_2,
        theta = phase_1/pi + shift(tau),
        Phi(s) = +-G(|s|)/2 + I(|s|)/2 on [-1, 1] (sign of s), 2-periodic,
        G = sum_k 2 Re[A_k(0) displacement_k(xi)],  I = sum_k 2 Re[A_k(0) antiderivative_k(xi)].

    ``p1``, ``displacement``, ``antiderivative`` are in ``xi``, ``k`` (``p1`` also ``tau``) and the
    parameters; ``initial`` in ``k, a_k, b_k``; ``exponent`` in ``k, tau``, ``eps``; ``shift`` in ``tau``.
    """

    xi: sp.Symbol
    tau: sp.Symbol
    k: sp.Symbol
    ak: sp.Symbol
    bk: sp.Symbol
    initial: Any
    exponent: Any
    p1: Any
    displacement: Any
    antiderivative: Any
    shift: Any

    def __post_init__(self) -> None:
        for name in ("initial", "exponent", "p1", "displacement", "antiderivative", "shift"):
            object.__setattr__(self, name, sp.sympify(getattr(self, name)))
        for name in ("xi", "tau", "k", "ak", "bk"):
            if not isinstance(getattr(self, name), sp.Symbol):
                raise IRError(f"second-order terms: {name} must be a Symbol")
        own = {"initial": {self.k, self.ak, self.bk}, "exponent": {self.k, self.tau},
               "p1": {self.k, self.xi, self.tau}, "displacement": {self.k, self.xi},
               "antiderivative": {self.k, self.xi}, "shift": {self.tau}}
        bound = {self.xi, self.tau, self.k, self.ak, self.bk}
        for name, allowed in own.items():
            e = getattr(self, name)
            if e.has(sp.zoo, sp.nan, sp.oo) or e.atoms(sp.core.function.AppliedUndef):
                raise IRError(f"second-order terms: {name} is not a closed form ({e})")
            stray = (e.free_symbols & bound) - allowed
            if stray:
                raise IRError(f"second-order terms: {name} depends on {sorted(map(str, stray))}")

    def exprs(self) -> tuple:
        """Every expression (for the parameter detection of code generation)."""
        return (self.initial, self.exponent, self.p1, self.displacement, self.antiderivative, self.shift)

    @property
    def parts(self) -> tuple[TrigParts, TrigParts, TrigParts, sp.Expr] | None:
        """``(p1, displacement, antiderivative, w)`` split by :func:`trig_parts` on one common
        argument ``w k xi``, or ``None`` (the runtime then evaluates the expressions point by point)."""
        split = [trig_parts(e, self.xi, self.k) for e in (self.p1, self.displacement, self.antiderivative)]
        if any(s is None for s in split):
            return None
        ws = {w for parts, w in split if any(f != "1" for (_, f), _ in parts)}
        if len(ws) > 1:
            return None
        w = ws.pop() if ws else sp.Integer(1)
        return split[0][0], split[1][0], split[2][0], w

    def bound(self) -> frozenset:
        return frozenset({self.xi, self.tau, self.k, self.ak, self.bk})


@record
class HarmonicSecondOrderTerms:
    r"""The O(eps^2) records of the harmonic string (coupled modes; ``perturb.continuum.second_order_chain``)
    that the runtime ``harmonic2.HarmonicField`` sums, per symbolic mode ``k`` and ``xi = x/l(t)``:

    * ``first``: ``(p, q, r)(k)`` of the first-order chain, ungauged:
      ``dA_k/dtau = p e^{-i delta tau} A_{k+1} + q e^{i delta tau} A_{k-1} + r A_k``;
    * ``second``: ``(c_-2 .. c_2)(k)`` of the second-order chain (rows ``k >= 2``; ``c_s`` multiplies
      ``e^{-i s delta tau} A_{k+s}``); ``row1``: row 1's ``(c_0, c_1, c_2)``; ``conj1``: row 1's
      coefficients ``(d_0, d_1)`` of ``e^{i (2+s) delta tau} conj(A_{1+s})``;
    * ``particular``: ``(P_{k,-1}, P_{k,0}, P_{k,1})(xi)`` of ``w_1`` per unit ``A_k e^{i s delta tau}``
      (harmonic ``z^{k+s}``); ``edge``: ``P_{1,-1}(xi)`` (harmonic ``z^0``);
    * ``velocity``: ``v(xi)`` with the O(eps) velocity operator ``V[w] = v(xi) w_xi`` at ``t = 0`` (the
      free waves' data);
    * ``delta``: the detuning parameter (``Omega = pi + eps delta``); ``alpha``: the first-order chain's
      parameter (``|alpha| <= 2``: the band, where the runtime refuses the truncation by name).
    """

    xi: sp.Symbol
    k: sp.Symbol
    delta: sp.Symbol
    first: tuple
    second: tuple
    row1: tuple
    conj1: tuple
    particular: tuple
    edge: Any
    velocity: Any
    alpha: Any

    def __post_init__(self) -> None:
        for name in ("first", "second", "row1", "conj1", "particular"):
            object.__setattr__(self, name, tuple(sp.sympify(e) for e in getattr(self, name)))
        for name in ("edge", "velocity", "alpha"):
            object.__setattr__(self, name, sp.sympify(getattr(self, name)))
        for name in ("xi", "k", "delta"):
            if not isinstance(getattr(self, name), sp.Symbol):
                raise IRError(f"harmonic second-order terms: {name} must be a Symbol")
        sizes = {"first": 3, "second": 5, "row1": 3, "conj1": 2, "particular": 3}
        for name, n in sizes.items():
            if len(getattr(self, name)) != n:
                raise IRError(f"harmonic second-order terms: {name} needs {n} entries (got {len(getattr(self, name))})")
        own = {"first": {self.k}, "second": {self.k}, "row1": set(), "conj1": set(),
               "particular": {self.k, self.xi}, "edge": {self.xi}, "velocity": {self.xi}, "alpha": set()}
        for name, allowed in own.items():
            for e in (getattr(self, name) if isinstance(getattr(self, name), tuple) else (getattr(self, name),)):
                if e.has(sp.zoo, sp.nan, sp.oo) or e.atoms(sp.core.function.AppliedUndef):
                    raise IRError(f"harmonic second-order terms: {name} is not a closed form ({e})")
                stray = (e.free_symbols & self.bound()) - allowed
                if stray:
                    raise IRError(f"harmonic second-order terms: {name} depends on {sorted(map(str, stray))}")

    def exprs(self) -> tuple:
        """Every expression (for the parameter detection of code generation)."""
        return self.first + self.second + self.row1 + self.conj1 + self.particular + (self.edge, self.velocity,
                                                                                     self.delta, self.alpha)

    def bound(self) -> frozenset:
        return frozenset({self.xi, self.k})

    def parts(self) -> tuple:
        """``(Re P_{k,-1}, Im P_{k,-1}, .., Im P_{k,1})`` (the parameters real)."""
        return tuple(c for P in self.particular for c in P.as_real_imag())

    @staticmethod
    def table_symbols() -> tuple[sp.Symbol, sp.Symbol]:
        """The symbols of the tables ``sin(w k xi)``, ``cos(w k xi)`` in :meth:`tables`."""
        return TABLE_SIN, TABLE_COS

    def tables(self) -> tuple[tuple, sp.Expr] | None:
        """:meth:`parts` in the tables ``sin(w k xi)``, ``cos(w k xi)`` (:func:`trig_tables`), or None."""
        return trig_tables(self.parts(), self.xi, self.k)


@record
class ChainBlock(Block):
    """``name(tau, a, modes=None, *, eps, <params>)`` -> the exact ``A_k(tau)``, ``(K,) + shape(tau)``."""

    chain: ChainNumbers = None  # type: ignore[assignment]
    tau: sp.Symbol = _TAU
    k: sp.Symbol = _K

    macro: ClassVar[str] = "chain"
    runtime: ClassVar[tuple[str, ...]] = ("chain",)

    def validate(self) -> None:
        if not isinstance(self.chain, ChainNumbers):
            _fail(self.name, "chain must be ChainNumbers")
        if not isinstance(self.tau, sp.Symbol) or not isinstance(self.k, sp.Symbol):
            _fail(self.name, "tau and k must be Symbols")

    def parameter_exprs(self) -> tuple:
        return self.chain.exprs()

    def bound_symbols(self) -> frozenset:
        return frozenset({self.tau, self.k})

    def time_argument(self) -> str | None:
        return None

    def call_arguments(self) -> tuple[str, ...]:
        return ("tau", "a")


@record
class ModalAmplitudesBlock(Block):
    """Slow mode amplitudes from sine coefficients: ``A_k(0) = initial(k, a_k, b_k)``, then either
    ``A_k(tau) = A_k(0) exp(growth)`` (``growth`` given) or the exact chain (``chain`` given, with the
    rescaling ``scale`` = ``c_k`` and the conserved ``weights`` = ``w_k``).  ``refuse``: parameter domain."""

    tau: sp.Symbol = _TAU
    k: sp.Symbol = _K
    ak: sp.Symbol = _AK
    bk: sp.Symbol = _BK
    initial: Any = None
    growth: Any = None
    chain: ChainNumbers | None = None
    scale: Any = None
    weights: Any = None
    refuse: tuple[Condition, ...] = ()

    macro: ClassVar[str] = "string_amplitudes"

    @property
    def runtime(self) -> tuple[str, ...]:  # type: ignore[override]
        """The runtime modules the printed function calls: the chain's only for a chain solution."""
        return ("field",) if self.growth is not None else ("chain", "field")

    def validate(self) -> None:
        _exprs(self.name, "initial", self.initial)
        if (self.growth is None) == (self.chain is None):
            _fail(self.name, "exactly one of growth (diagonal) and chain must be given")
        if self.growth is not None:
            _exprs(self.name, "growth", self.growth)
        else:
            if not isinstance(self.chain, ChainNumbers):
                _fail(self.name, "chain must be ChainNumbers")
            _exprs(self.name, "scale and weights", self.scale, self.weights)
        _check_conditions(self.name, self.refuse, "refuse")

    @property
    def kind(self) -> str:
        return "diagonal" if self.chain is None else "chain"

    def parameter_exprs(self) -> tuple:
        own = (self.initial,) + ((self.growth,) if self.chain is None else
                                 self.chain.exprs() + (self.scale, self.weights))
        return own + tuple(c for c, _ in self.refuse)

    def bound_symbols(self) -> frozenset:
        return frozenset({self.tau, self.k, self.ak, self.bk})

    def time_argument(self) -> str | None:
        return None

    def call_arguments(self) -> tuple[str, ...]:
        return ("tau",)


@record
class ModalFieldBlock(Block):
    """``u(x, t) = sum_k 2 Re(A_k(tau) e^{i phase}) sin(k pi x/l(t))``, ``A_k`` from the block ``source``.

    ``args``: ``(("x", X), ("t", t))``; ``tau_expr``: ``eps t``; ``length``: ``l(t)``; ``phase``:
    ``phase_k(t)`` (in ``k``); ``rate``: ``psi(t) = phase_k/k`` when the source chain has a closed mode
    sum (else ``None``); ``refuse`` / ``warn``: conditions in ``t`` and the parameters.
    """

    args: tuple[Arg, ...] = ()
    k: sp.Symbol = _K
    tau_expr: Any = None
    length: Any = None
    phase: Any = None
    rate: Any = None
    source: str = ""
    refuse: tuple[Condition, ...] = ()
    warn: tuple[Condition, ...] = ()
    second: SecondOrderTerms | None = None
    harmonic2: HarmonicSecondOrderTerms | None = None

    macro: ClassVar[str] = "string_field"

    @property
    def runtime(self) -> tuple[str, ...]:  # type: ignore[override]
        """The runtime modules the printed function calls (``harmonic2`` at order 2 of coupled modes)."""
        return ("field",) if self.harmonic2 is None else ("field", "harmonic2")

    def validate(self) -> None:
        if [n for n, _ in self.args] != ["x", "t"]:
            _fail(self.name, "a field takes the arguments (x, t)")
        _exprs(self.name, "tau_expr, length and phase", self.tau_expr, self.length, self.phase)
        if self.rate is not None:
            _exprs(self.name, "rate", self.rate)
            if self.k in self.rate.free_symbols:
                _fail(self.name, "the closed-sum rate psi(t) must not depend on k")
        if not self.source.isidentifier():
            _fail(self.name, f"source {self.source!r} is not a function name")
        _check_conditions(self.name, self.refuse, "refuse")
        _check_conditions(self.name, self.warn, "warn")
        if self.second is not None:
            if not isinstance(self.second, SecondOrderTerms):
                _fail(self.name, "second must be SecondOrderTerms")
            if self.second.k != self.k:
                _fail(self.name, "the second-order terms must use the block's mode index k")
            if self.rate is not None:
                _fail(self.name, "second-order terms are derived for modes that do not couple (no chain sum)")
        if self.harmonic2 is not None:
            if not isinstance(self.harmonic2, HarmonicSecondOrderTerms):
                _fail(self.name, "harmonic2 must be HarmonicSecondOrderTerms")
            if self.second is not None:
                _fail(self.name, "a field carries one kind of second-order terms")
            if self.harmonic2.k != self.k:
                _fail(self.name, "the harmonic second-order terms must use the block's mode index k")

    @property
    def arguments(self) -> tuple[Arg, ...]:
        return self.args

    @property
    def order(self) -> int:
        """2 when the block carries the O(eps^2) terms, else 1."""
        return 1 if self.second is None and self.harmonic2 is None else 2

    def parameter_exprs(self) -> tuple:
        return (self.length, self.phase, self.tau_expr) + (() if self.rate is None else (self.rate,)) + \
            tuple(c for c, _ in self.refuse + self.warn) + (() if self.second is None else self.second.exprs()) + \
            (() if self.harmonic2 is None else self.harmonic2.exprs())

    def bound_symbols(self) -> frozenset:
        return super().bound_symbols() | {self.k} | (frozenset() if self.second is None else self.second.bound()) | \
            (frozenset() if self.harmonic2 is None else self.harmonic2.bound())

    def sources(self) -> tuple[str, ...]:
        return (self.source,)


@record
class ScalarBlock(Block):
    """``name(<args>)`` returning ``outputs[0]``; refuses the points where a condition of ``undefined``
    holds (e.g. a zero denominator), with its message."""

    args: tuple[Arg, ...] = ()
    outputs: tuple = ()
    undefined: tuple[Condition, ...] = ()

    macro: ClassVar[str] = "string_scalar"
    runtime: ClassVar[tuple[str, ...]] = ("field",)

    def validate(self) -> None:
        if len(self.outputs) != 1:
            _fail(self.name, "a scalar block has one output")
        _exprs(self.name, "outputs", *self.outputs)
        _check_conditions(self.name, self.undefined, "undefined")
        free = set().union(*(o.free_symbols for o in self.outputs))
        if not free <= {s for _, s in self.args}:
            _fail(self.name, f"output uses symbols that are not arguments: {sorted(map(str, free))}")

    @property
    def arguments(self) -> tuple[Arg, ...]:
        return self.args

    def parameter_exprs(self) -> tuple:
        return ()

    def time_argument(self) -> str | None:
        return None

    def formulas(self) -> tuple[tuple[str, Any], ...]:
        return ((self.name, self.outputs[0]),)
