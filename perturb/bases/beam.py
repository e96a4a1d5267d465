r"""The modal basis of a beam (or a string) from its leading operator and its boundary rows.

After the time scales the leading problem reads, divided by the coefficient of ``w_T0T0``,

    w_T0T0 + c_2 w_xixi + c_4 w_xixixixi = 0   on 0 < xi < 1,

with constant coefficients (``c_2 = -1`` for the unit-tension string or beam, ``c_4 = eta`` the bending
stiffness of the scaled beam; ``c_4 = 0`` is the string) and, at each end, the *boundary rows*
``d^d w/dxi^d = 0`` stated in the spec: ``(0,)`` (the string's fixed end), ``(0, 2)`` (pinned,
``u = u_xx = 0``) or ``(0, 1)`` (clamped, ``u = u_x = 0``).  (``d/dx = l^{-1} d/dxi``: a row in ``x``
is the same row in ``xi``.)

**Dispersion relation.**  Separating ``w = phi(xi) e^{i omega T0}`` gives ``c_4 phi'''' + c_2 phi'' =
omega^2 phi``.  Its characteristic polynomial ``c_4 s^4 + c_2 s^2 - omega^2`` has, for ``c_4 > 0 > c_2``,
the roots ``s = +-i alpha`` and ``s = +-beta`` with

    omega^2 = c_4 alpha^4 - c_2 alpha^2,     beta^2 = alpha^2 - c_2/c_4     (both from the polynomial),

so ``phi`` is a combination of ``cos alpha xi, sin alpha xi, cosh beta xi, sinh beta xi``.  The four
boundary rows are a linear system ``M(alpha, beta) c = 0``; :func:`frequency_condition` computes
``det M`` (trigonometric, factored).  Pinned ends give

    det M = -(alpha^2 + beta^2)^2 sin(alpha) sinh(beta),

whose factors other than ``sin(alpha)`` do not vanish for ``alpha, beta > 0``: the frequencies are
``alpha = n pi``, the null vector is ``sin(n pi xi)`` (checked), and

    omega_n = n pi sqrt(1 + eta n^2 pi^2)          (c_2 = -1, c_4 = eta),

derived, not typed in.  Clamped ends give a determinant with no ``sin(alpha)`` factor,
``2 alpha beta (1 - cos alpha cosh beta) + (beta^2 - alpha^2) sin alpha sinh beta`` up to sign: a
transcendental frequency condition with no closed-form roots and modes that are not sines, so the
projections for a symbolic index do not exist; :func:`leading_basis` refuses it by name.

**Small stiffness.**  With ``c_4 = 0`` (the stiffness ordered ``eps*eta`` enters at O(eps)) the leading
operator is the string's; its basis is :func:`perturb.bases.dirichlet.dirichlet_basis` (from the rows
``(0,)``), and each further row of the spec must hold for the leading modes: the pinned ``w_xixi = 0``
does (``sin'' = 0`` at both ends), the clamped ``w_xi = 0`` does not -- the true solution then turns in a
boundary layer of width ``sqrt(eps eta)`` whose frequency shift (of relative order ``sqrt(eps)``) the
engine does not derive, so that case is refused by name too.

The beam basis is a :class:`~perturb.bases.dirichlet.DirichletBasis` (shape ``sin(n pi xi)``, norm 2, the
same closed-form projection) with the dispersive ``omega_n``: ``basis.dispersive`` is true and
``frequency_unit()`` refuses, so resonances are found by :mod:`perturb.continuum.dispersive`.
"""

from __future__ import annotations

import functools

import sympy as sp

from ..core.frozen import record
from ..errors import UnsupportedError
from .dirichlet import A, Abar, DirichletBasis, dirichlet_basis

__all__ = ["END_NAMES", "BeamBasis", "NumericModes", "frequency_condition", "leading_basis", "leading_operator",
           "modal_basis", "numeric_modes"]

END_NAMES = {(0,): "fixed (u = 0)", (0, 2): "pinned (u = u_xx = 0)", (0, 1): "clamped (u = u_x = 0)"}
"""The boundary rows the spec may state at an end, by name."""

_ALPHA, _BETA = sp.symbols("alpha beta", positive=True)


@record
class BeamBasis(DirichletBasis):
    """A :class:`DirichletBasis` whose frequency is dispersive (a pinned beam): same shapes and
    projections, ``omega_n`` from :func:`leading_basis`; ``condition`` is the factored frequency
    determinant it was derived from (for the log)."""

    condition: sp.Expr = sp.S.Zero
    prose: str = ""


def leading_operator(order0: sp.Expr, w0: sp.Expr, xi: sp.Symbol, T0: sp.Symbol) -> dict[int, sp.Expr]:
    """``{d: c_d}`` of the leading equation ``w_T0T0 + sum_d c_d d^d w/dxi^d = 0`` (divided by the
    coefficient of ``w_T0T0``); refuses any other term (mixed or first-order time derivatives)."""
    expr = sp.expand(order0)
    lead = expr.coeff(w0.diff(T0, 2))
    if lead == 0:
        raise UnsupportedError("the leading problem has no second derivative in the fast time",
                               where="ordering", hint="the O(1) problem must be oscillatory")
    out, rest = {}, expr - lead * w0.diff(T0, 2)
    for d in (4, 3, 2, 1):
        c = sp.expand(rest).coeff(w0.diff(xi, d))
        rest = sp.expand(rest - c * w0.diff(xi, d))
        if c != 0:
            out[d] = sp.simplify(c / lead)
    c0 = sp.expand(rest).coeff(w0)
    if c0 != 0:
        out[0] = sp.simplify(c0 / lead)
    if sp.expand(rest - c0 * w0) != 0:
        raise UnsupportedError(f"the leading problem has terms {sp.expand(rest - c0 * w0)} that are not "
                               "spatial derivatives of w0 with coefficients", where="ordering",
                               hint="the O(1) problem must be w_T0T0 + c_2 w_xixi + c_4 w_xixixixi = 0")
    return out


def frequency_condition(rows: tuple[tuple[int, ...], tuple[int, ...]]) -> sp.Expr:
    """``det M(alpha, beta)`` (factored) of the boundary rows at ``xi = 0`` and ``xi = 1`` applied to
    ``cos alpha xi, sin alpha xi, cosh beta xi, sinh beta xi`` (module docstring); ``sin^2`` and
    ``sinh^2`` are reduced to ``cos`` and ``cosh`` so that the factors are canonical."""
    return _condition(tuple(tuple(r) for r in rows))


@functools.lru_cache(maxsize=8)
def _condition(rows):
    xi = sp.Symbol("xi")
    a, b = _ALPHA, _BETA
    funcs = (sp.cos(a * xi), sp.sin(a * xi), sp.cosh(b * xi), sp.sinh(b * xi))
    M = sp.Matrix([[f.diff(xi, d).subs(xi, x0) if d else f.subs(xi, x0) for f in funcs]
                   for x0, end in ((0, rows[0]), (1, rows[1])) for d in end])
    det = sp.expand(M.det(method="berkowitz"))
    det = sp.expand(det.subs({sp.sin(a) ** 2: 1 - sp.cos(a) ** 2, sp.sinh(b) ** 2: sp.cosh(b) ** 2 - 1}))
    return sp.factor(det)


def _describe(rows) -> str:
    return " and ".join(f"{END_NAMES.get(tuple(r), str(tuple(r)))} at xi = {x0}" for x0, r in zip((0, 1), rows))


def leading_basis(op: dict[int, sp.Expr], rows: tuple[tuple[int, ...], tuple[int, ...]], xi: sp.Symbol,
                  T0: sp.Symbol, tau: sp.Symbol, numeric: bool = False) -> DirichletBasis:
    """The modes of the leading operator ``op`` (:func:`leading_operator`) with the spec's boundary
    ``rows`` (module docstring): the string's Dirichlet basis for a second-order operator (further rows
    checked on its modes), the pinned beam's dispersive basis for a fourth-order one; refused by name
    otherwise (odd derivatives, coefficients that drift with the slow time).  A fourth-order operator
    whose frequency condition has no closed-form roots (clamped ends) gives, with ``numeric``, the
    :class:`NumericModes` of :func:`numeric_modes` (roots and projections at run time); without it, it
    is refused by name."""
    rows = tuple(tuple(sorted(r)) for r in rows)
    odd = sorted(d for d in op if d % 2)
    if odd:
        raise UnsupportedError(f"the leading operator has the odd derivative d^{odd[0]}/dxi^{odd[0]}: its modes "
                               "are not sines", where="ordering",
                               hint="only w_T0T0 + c_2 w_xixi + c_4 w_xixixixi has a sine basis")
    c2, c4 = sp.sympify(op.get(2, 0)), sp.sympify(op.get(4, 0))
    if any(c.has(tau) or c.has(xi) or c.has(T0) for c in (c2, c4)) or op.get(0, 0) != 0:
        raise UnsupportedError(f"the leading operator w_T0T0 + ({c2}) w_xixi + ({c4}) w_xixixixi has "
                               "coefficients that are not constant (or a zeroth-order term)", where="ordering",
                               hint="a dispersive leading operator needs constant coefficients")
    if any(0 not in r for r in rows):
        raise UnsupportedError(f"the boundary rows {_describe(rows)} do not fix u at each end", where="boundary",
                               hint="state u = 0 at both ends (fixed, pinned or clamped)")
    if c4 == 0:
        if not (c2.is_negative or sp.simplify(-c2).is_positive):
            raise UnsupportedError(f"the leading operator w_T0T0 + ({c2}) w_xixi is not a wave operator",
                                   where="ordering", hint="the leading tension must be positive")
        basis = dirichlet_basis(xi, T0, tau)
        for x0, r in zip((0, 1), rows):
            for d in r:
                if d and sp.simplify(basis.phi.diff(xi, d).subs(xi, x0)) != 0:
                    raise UnsupportedError(
                        f"the boundary row d^{d}u/dx^{d} = 0 at xi = {x0} ({END_NAMES.get(r, r)}) is not met by the "
                        f"leading (string) modes sin(n pi xi): with a small stiffness it holds only through a "
                        f"boundary layer of width sqrt(eps*stiffness), whose O(sqrt(eps)) frequency shift is not "
                        f"derived", where="boundary",
                        hint="pinned ends (u = u_xx = 0) need no boundary layer; clamped ends are not supported")
        return basis
    if len(rows[0]) != 2 or len(rows[1]) != 2:
        raise UnsupportedError(f"a fourth-order operator needs two boundary rows at each end, got {_describe(rows)}",
                               where="boundary", hint="pinned: (u, u_xx); clamped: (u, u_x)")
    if not (sp.simplify(c4).is_positive and sp.simplify(-c2).is_nonnegative):
        raise UnsupportedError(f"the leading beam operator has c_4 = {c4}, c_2 = {c2}: a positive stiffness and "
                               "a non-negative tension are required", where="ordering",
                               hint="order the stiffness group as a positive parameter")
    det = frequency_condition(rows)
    a = _ALPHA
    others = [f for f in sp.Mul.make_args(det) if f.has(sp.sin(a)) or f.has(sp.cos(a))]
    if [f for f in others if f != sp.sin(a) and not (f.is_Pow and f.base == sp.sin(a))] and numeric:
        return numeric_modes(c2, c4, rows, xi, T0, tau)
    if [f for f in others if f != sp.sin(a) and not (f.is_Pow and f.base == sp.sin(a))]:
        raise UnsupportedError(
            f"{_describe(rows)}: the frequency condition det M = {det} = 0 (roots +-i alpha, +-beta of the "
            f"characteristic polynomial) has no closed-form roots, so the modes are not sines and the "
            f"projections for a symbolic mode index do not exist", where="boundary",
            hint="state pinned ends (u = u_xx = 0) at both ends, whose modes are sin(n pi xi); the clamped "
                 "beam basis is not available (perturb.numerics.beam.beam_modes computes its modes numerically)")
    rest = sp.Mul(*[f for f in sp.Mul.make_args(det) if f not in others])
    if not (rest.is_positive or rest.is_negative):
        raise UnsupportedError(f"the factor {rest} of the frequency condition {det} may vanish",
                               where="boundary")
    n = sp.Symbol("n", integer=True, positive=True)
    alpha = n * sp.pi                                           # the positive roots of sin(alpha) = 0
    beta = sp.sqrt(alpha ** 2 - c2 / c4)
    xs = sp.Symbol("xi")
    funcs = (sp.cos(alpha * xs), sp.sin(alpha * xs), sp.cosh(beta * xs), sp.sinh(beta * xs))
    M = sp.Matrix([[f.diff(xs, d).subs(xs, x0) if d else f.subs(xs, x0) for f in funcs]
                   for x0, r in ((0, rows[0]), (1, rows[1])) for d in r])
    null = M.applyfunc(sp.simplify).nullspace()
    if len(null) != 1:
        raise UnsupportedError("the modes of the leading problem are not simple", where="boundary")
    shape = sp.simplify(sum((c * f for c, f in zip(null[0], funcs)), sp.Integer(0)).subs(xs, xi))
    phi = sp.sin(n * sp.pi * xi)
    if sp.simplify(shape / phi).has(xi):
        raise UnsupportedError(f"the mode {shape} is not a multiple of {phi}", where="boundary")
    omega2 = sp.factor(c4 * alpha ** 4 - c2 * alpha ** 2)       # s = i alpha in c_4 s^4 + c_2 s^2 - omega^2
    omega = sp.powdenest(sp.sqrt(omega2), force=True)
    residual = c4 * phi.diff(xi, 4) + c2 * phi.diff(xi, 2) - omega ** 2 * phi
    if sp.simplify(residual) != 0:                             # the mode solves its eigenproblem
        raise UnsupportedError(f"internal: sin(n pi xi) does not solve the beam eigenproblem ({residual})",
                               where="basis")
    term = (A(n, tau) * sp.exp(sp.I * omega * T0) + Abar(n, tau) * sp.exp(-sp.I * omega * T0)) * phi
    ends = _describe(rows).replace("xi", r"$\xi$")
    lhs = sp.Symbol("w_{T_0T_0}") + c2 * sp.Symbol(r"w_{\xi\xi}") + c4 * sp.Symbol(r"w_{\xi\xi\xi\xi}")
    prose = (rf"The leading problem is the beam equation ${sp.latex(lhs)} = 0$ with {ends}.  "
             r"On $\cos\alpha\xi, \sin\alpha\xi, \cosh\beta\xi, \sinh\beta\xi$ ($\pm i\alpha$, $\pm\beta$ the "
             r"roots of the characteristic polynomial) the boundary rows have the determinant "
             rf"${sp.latex(det)}$, which vanishes for $\alpha, \beta > 0$ only at $\sin\alpha = 0$, "
             r"$\alpha = n\pi$; the mode is $\sin n\pi\xi$ and the dispersion relation gives $\omega_n$:")
    return BeamBasis(n, xi, T0, tau, phi, omega, term, sp.Integer(2), condition=det, prose=prose)


def modal_basis(oe, problem) -> DirichletBasis:
    """The basis of the leading problem of the order equations ``oe``
    (:class:`~perturb.continuum.timescales.OrderEquations`) with the boundary rows the ``problem``
    states (:meth:`~perturb.continuum.spec.StringProblem.boundary_rows`): :func:`leading_basis`."""
    op = leading_operator(oe.orders[0], oe.w[0], oe.xi, oe.scales.T0)
    rows = problem.boundary_rows() if hasattr(problem, "boundary_rows") else ((0,), (0,))
    return leading_basis(op, rows, oe.xi, oe.scales.T0, oe.scales.tau, numeric=True)


# ------------------------------------------------------------------ numeric modes (a transcendental condition)
PHI = sp.Function("phi")
"""``phi(n, xi)``: the abstract mode shape of a :class:`NumericModes` basis (its values come at run time)."""
DPHI = tuple(sp.Function("phi" + ("_" + "x" * d if d else "")) for d in range(5))
"""``DPHI[d](n, xi)``: ``d^d phi/dxi^d`` inside the projection integrals (``DPHI[0] = PHI``; a function,
not a ``Derivative``, so that the secular terms stay linear in one amplitude for the order loop)."""


class omega(sp.Function):   # lower case: the class name is the printed name, omega(k)
    """``omega(n)``: the abstract frequency of a :class:`NumericModes` basis (a root found at run time),
    typeset ``omega_n``."""

    nargs = 1

    def _latex(self, printer, exp=None):
        out = rf"\omega_{{{printer._print(self.args[0])}}}"
        return out if exp is None else f"{out}^{{{exp}}}"


OMEGA = omega


@record
class NumericModes(DirichletBasis):
    r"""Finitely many modes of ``w_T0T0 + c_2 w_xixi + c_4 w_xixixixi = 0`` whose frequency condition has
    no closed-form roots (clamped ends): the engine derives the condition and the shapes as formulas in
    the wavenumbers ``alpha`` (of ``cos, sin alpha xi``) and ``beta`` (of ``e^{-beta(1 - xi)}, e^{-beta xi}``);
    the roots ``alpha_n``, the null vectors and the projections are numbers of the evaluator.

    ``phi = phi(n, xi)`` and ``omega = omega(n)`` are abstract (:data:`PHI`, :data:`OMEGA`);
    :meth:`project` returns the projection as unevaluated integrals ``int_0^1 (...) phi_k dxi`` (norm 1:
    the secular condition is solved for ``dA/dtau``, so the norm cancels).

    ``alpha``, ``beta``: the symbols; ``beta_of``: ``beta(alpha)``, ``dispersion``: ``omega(alpha)``;
    ``condition``: ``det M'(alpha, beta)`` on the stable functions (``-2 e^{-beta} det M``, no growing
    exponential); ``matrix``: ``M'`` (rows: the boundary rows, columns: the functions);
    ``functions[d]``: the ``d``-th xi-derivatives of the four functions, ``d = 0..4``."""

    alpha: sp.Symbol = _ALPHA
    beta: sp.Symbol = _BETA
    beta_of: sp.Expr = sp.S.Zero
    dispersion: sp.Expr = sp.S.Zero
    condition: sp.Expr = sp.S.Zero
    matrix: tuple = ()
    functions: tuple = ()
    rows: tuple = ()
    prose: str = ""

    numeric: bool = True

    secular_prose = (r"Projecting the resonant forcing on $\phi_k(\xi)\,e^{i\omega_k T_0}$ (the mode shapes "
                     r"abstract: the integrals $\int_0^1 (\cdot)\,\phi_k\,d\xi$ are evaluated by the evaluator's "
                     r"Gauss-Legendre quadrature on the numeric modes) and setting it to zero gives, for ")
    initial_prose = (r"At leading order $w_0(\xi,0) = \sum a_k \phi_k(\xi)$ and $\partial_t w_0(\xi, 0) = "
                     r"\sum b_k \phi_k(\xi)$ ($a_k$, $b_k$ the coefficients on the orthonormal numeric modes) give")

    def project(self, expr: sp.Expr, k: sp.Expr, *, k_min: int = 1) -> sp.Expr:
        """``int_0^1 expr phi_k dxi`` as a sum of (xi-free factor) * Integral(xi part) (unevaluated), the
        xi-derivatives of ``phi`` written as :data:`DPHI`."""
        xi = self.xi
        groups: dict = {}
        body = sp.expand(expr * self.shape(k)).replace(
            lambda e: isinstance(e, sp.Derivative) and e.expr.func == PHI,
            lambda e: DPHI[e.variable_count[0][1]](*e.expr.args))
        for term in sp.Add.make_args(body):
            outside = sp.Mul(*[f for f in sp.Mul.make_args(term) if not f.has(xi)])
            inside = sp.Mul(*[f for f in sp.Mul.make_args(term) if f.has(xi)])
            groups[outside] = groups.get(outside, sp.Integer(0)) + inside
        return sp.Add(*[c * sp.Integral(g, (xi, 0, 1))
                        for c, g in sorted(groups.items(), key=lambda kv: sp.default_sort_key(kv[0]))])


def numeric_modes(c2: sp.Expr, c4: sp.Expr, rows, xi: sp.Symbol, T0: sp.Symbol, tau: sp.Symbol) -> NumericModes:
    r"""The :class:`NumericModes` of ``c_4 phi'''' + c_2 phi'' = omega^2 phi`` with the boundary ``rows``.

    * The characteristic polynomial ``c_4 s^4 + c_2 s^2 - omega^2`` in ``X = s^2`` has the roots
      ``X = -alpha^2`` (``s = +-i alpha``) and ``X = beta^2`` (``s = +-beta``); from ``s = i alpha``,
      ``omega^2 = c_4 alpha^4 - c_2 alpha^2``, and by Vieta ``beta^2 - alpha^2 = -c_2/c_4`` (``1/eta`` for
      ``c_2 = -1``, ``c_4 = eta``) and ``alpha^2 beta^2 = omega^2/c_4`` (both checked).
    * On ``cos alpha xi, sin alpha xi, e^{-beta(1 - xi)}, e^{-beta xi}`` (no exponential grows on
      ``[0, 1]``) the boundary rows are ``M'(alpha, beta) c = 0``; ``det M' = -2 e^{-beta} det M``, ``det M``
      the condition on ``cosh, sinh`` (:func:`frequency_condition`; checked).  The frequencies are its
      positive roots ``alpha_n``: transcendental, found by the evaluator.
    """
    a, b = _ALPHA, _BETA
    n = sp.Symbol("n", integer=True, positive=True)
    s, X, w = sp.Symbol("s"), sp.Symbol("X"), sp.Symbol("omega", positive=True)
    poly = c4 * s**4 + c2 * s**2 - w**2
    omega2 = sp.expand(c4 * a**4 - c2 * a**2)                   # s = i alpha: c_4 alpha^4 - c_2 alpha^2 = omega^2
    if sp.expand(poly.subs(s, sp.I * a).subs(w, sp.sqrt(omega2))) != 0:
        raise UnsupportedError("internal: s = i alpha does not solve the characteristic polynomial", where="basis")
    roots = sp.solve(sp.expand(c4 * X**2 + c2 * X - omega2), X)   # X = s^2
    if len(roots) != 2 or not any(sp.simplify(r + a**2) == 0 for r in roots):
        raise UnsupportedError(f"internal: the roots {roots} in s^2 do not include -alpha^2", where="basis")
    beta2 = next(r for r in roots if sp.simplify(r + a**2) != 0)
    if sp.simplify(beta2 - a**2 + c2 / c4) != 0 or sp.simplify(-a**2 * beta2 + omega2 / c4) != 0:
        raise UnsupportedError(f"internal: Vieta fails for beta^2 = {beta2}", where="basis")
    beta_of = sp.sqrt(sp.expand(beta2))
    funcs = (sp.cos(a * xi), sp.sin(a * xi), sp.exp(b * (xi - 1)), sp.exp(-b * xi))
    Mp = sp.Matrix([[f.diff(xi, d).subs(xi, x0) for f in funcs] for x0, r in ((0, rows[0]), (1, rows[1]))
                    for d in r])
    detp = sp.expand(sp.expand(Mp.det(method="berkowitz")).subs(sp.sin(a) ** 2, 1 - sp.cos(a) ** 2))
    det = frequency_condition(rows)
    if sp.simplify(sp.expand((detp + 2 * sp.exp(-b) * det).rewrite(sp.exp))) != 0:
        raise UnsupportedError("internal: det M' is not -2 exp(-beta) det M", where="basis")
    functions = tuple(tuple(sp.diff(f, xi, d) for f in funcs) for d in range(5))
    phi = PHI(n, xi)
    omega = OMEGA(n)
    term = (A(n, tau) * sp.exp(sp.I * omega * T0) + Abar(n, tau) * sp.exp(-sp.I * omega * T0)) * phi
    ends = _describe(rows).replace("xi", r"$\xi$")
    lhs = sp.Symbol("w_{T_0T_0}") + c2 * sp.Symbol(r"w_{\xi\xi}") + c4 * sp.Symbol(r"w_{\xi\xi\xi\xi}")
    prose = (rf"The leading problem is the beam equation ${sp.latex(lhs)} = 0$ with {ends}.  The "
             r"characteristic polynomial $c_4 s^4 + c_2 s^2 - \omega^2$ has the roots $s = \pm i\alpha$, $\pm\beta$ "
             rf"with $\omega^2 = {sp.latex(omega2)}$ and $\beta^2 = {sp.latex(sp.expand(beta2))}$.  On the functions "
             r"$\cos\alpha\xi, \sin\alpha\xi, e^{-\beta(1-\xi)}, e^{-\beta\xi}$ (no exponential grows on "
             r"$[0, 1]$) the boundary rows have the determinant "
             rf"$\det M' = -2e^{{-\beta}}\left({sp.latex(det)}\right)$, which has no closed-form roots: the "
             r"frequencies $\omega_n = \omega(\alpha_n)$ are its positive roots $\alpha_n$, found by the evaluator "
             r"(bracketed on a grid, bisected to round-off), and the mode $\phi_n$ is the null vector of $M'$ "
             r"(normalised, $\int_0^1 \phi_n^2 = 1$).  The spectrum must be simple for each mode to force only "
             r"itself; the evaluator checks it.")
    return NumericModes(n, xi, T0, tau, phi, omega, term, sp.Integer(1), alpha=a, beta=b, beta_of=beta_of,
                        dispersion=sp.sqrt(omega2), condition=detp, matrix=tuple(tuple(r) for r in Mp.tolist()),
                        functions=functions, rows=tuple(tuple(r) for r in rows), prose=prose)
