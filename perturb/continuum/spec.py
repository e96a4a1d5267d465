"""Declarative spec of a string on a moving domain, and its checks.

A :class:`StringProblem` is the mathematics of the problem only: the dimensional linear PDE for
``u(x, t)`` on ``0 < x < l(t)`` (e.g. ``rho*D(D(u)) - (P*u_x)_x`` with the material derivative written out),
the prescribed length, the boundary conditions, the units, the ordering of the dimensionless groups
(``{group: eps*param}``; a frequency group maps to ``p*pi + eps*delta``), the module parameters and the
order.  Nothing in it is a projection, a secular term or an answer; :meth:`StringProblem.derive` runs
:func:`perturb.continuum.pipeline.run` and builds the :class:`~perturb.ir.ModuleIR`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from pathlib import Path
from typing import Any

import sympy as sp

from ..amplitude import Chain
from ..core.frozen import record
from ..errors import SpecError, UnsupportedError

__all__ = ["Parameter", "StringProblem"]


@record
class Parameter:
    """A scaled O(1) parameter of the problem: ``symbol``, one-line ``meaning``, ``default`` or None."""

    symbol: sp.Symbol
    meaning: str
    default: float | None = None


@record
class StringProblem:
    """A string on ``0 < x < l(t)``: see the module docstring.  ``check_eps`` is the default ε sweep."""

    name: str
    title: str
    equation: sp.Expr
    unknown: sp.Expr
    x: sp.Symbol
    t: sp.Symbol
    length: sp.Expr
    boundary: dict
    units: dict
    ordering: dict
    eps: sp.Symbol
    parameters: tuple[Parameter, ...]
    order: int = 1
    check_eps: tuple[float, ...] = (0.005, 0.01, 0.02, 0.04)
    regime: tuple[tuple[str, Any], ...] = ()
    sample_defaults: dict = field(default_factory=dict)
    claimed_tau: Any = 1  # the claim is 0 <= tau = eps t <= claimed_tau (< 1: e.g. to stop before a passage)
    check_cases: tuple[tuple[str, dict], ...] = ()  # further sweeps of `perturb check`: (label, sample options
    #                                                 over sample_defaults; tmax="validity": verify.validity_tmax)
    variants: tuple[tuple[str, dict], ...] = ()
    findings: tuple[tuple[str, str], ...] = ()
    map_axes: tuple[tuple[str, str], ...] = ()      # (derived function of the module, parameter it sets)
    map_compare: tuple = ()                         # map values drawn together (full problem vs theory)
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)
    """Results computed from this spec (it is immutable): owned by the spec, freed with it."""

    kind = "field"

    def __post_init__(self) -> None:
        self.validate()

    # -- the Problem protocol (perturb.problems.base) ------------------------------------------------
    def check_form(self) -> None:
        """Refuse an unsupported form before any derivation: the checks of :meth:`validate`, and the
        equation must be linear in ``u`` and of second order (a string; u_tt and u_xx present)."""
        self.validate()
        u, x, t = self.unknown, self.x, self.t
        eq = sp.sympify(self.equation)
        lam = sp.Dummy("lam")
        ders = sorted((d for d in eq.atoms(sp.Derivative) if d.expr == u), key=sp.default_sort_key)
        scaled = eq.xreplace({d: lam * d for d in ders} | {u: lam * u})
        if sp.expand(scaled - lam * eq) != 0:
            raise SpecError(f"the equation is not linear in {u}", where="equation",
                            hint="the string class accepts linear PDEs for u(x, t); nonlinear terms are "
                                 "not supported")
        high = [d for d in ders if d.derivative_count > 2 and d.variable_count != ((x, 4),)]
        if high:
            raise SpecError(f"the equation contains {high[0]}, a derivative of order {high[0].derivative_count}",
                            where="equation", hint="the string class accepts second-order (wave) operators "
                            "and the beam's bending term u_xxxx")
        self._check_ends(4 if any(d.variable_count == ((x, 4),) for d in ders) else 2)
        for var in (t, x):
            if not any(d.variable_count == ((var, 2),) for d in ders):
                raise SpecError(f"the equation has no second derivative of u in {var}", where="equation",
                                hint="the leading operator must be the wave operator u_tt - c^2 u_xx")

    def _check_ends(self, order: int) -> None:
        """The boundary rows fit the spatial order: one (u = 0) per end for a string, two per end for a
        beam, pinned (u = u_xx = 0); clamped ends are refused with the derived reason
        (:mod:`perturb.bases.beam`: a boundary layer for a small stiffness, a transcendental frequency
        condition for an O(1) one)."""
        from ..bases.beam import END_NAMES
        rows = self.boundary_rows()
        want = ((0,),) if order == 2 else ((0, 2), (0, 1))
        for end, r in zip((0, self.length), rows):
            if r not in want:
                raise SpecError(f"the boundary conditions at x = {end} (orders {r} of d^d u/dx^d = 0) do not fit "
                                f"an equation of order {order} in x", where="boundary",
                                hint="a string end is 0 (u = 0); a beam end is (u, u.diff(x, 2)) (pinned) -- "
                                     "two conditions per end for u_xxxx")
        if order == 4 and (0, 1) in rows:
            stiff = dict(self.scaled().coeffs).get((4, 0), sp.Integer(0))
            names = " and ".join(f"{END_NAMES[r]} at x = {e}" for e, r in zip((0, self.length), rows))
            if sp.sympify(stiff).subs(self.eps, 0) == 0:   # O(1) stiffness: numeric modes (bases.beam)
                why = ("with a small stiffness the leading modes are the string's sin(n pi xi), which do not meet "
                       "u_x = 0: the solution turns in a boundary layer of width sqrt(eps*eta) at a clamped end, "
                       "whose O(sqrt(eps)) frequency shift the engine does not derive (a singular perturbation "
                       "in space, outside multiple timescales in time)")
                raise SpecError(f"clamped beam ends are not supported ({names}): {why}", where="boundary",
                                hint="state pinned ends, boundary={0: (u, u.diff(x, 2)), l: (u, u.diff(x, 2))}, or "
                                     "order the stiffness as O(1) (numeric clamped modes); the clamped reference "
                                     "solver is perturb.numerics.beam.solve_beam(bc='clamped')")

    def resolve_order(self, order: int | None) -> int:
        """The order to derive (the spec's by default): 1, or 2 where :func:`.second_order.derive`
        succeeds (a diagonal string: w_1, its free waves and the O(eps^2) secular terms derived)."""
        order = self.order if order is None else order
        if order == 2 and any(d.variable_count == ((self.x, 4),) for d in sp.sympify(self.equation).atoms(sp.Derivative)):
            raise UnsupportedError("order 2 requested for a beam (u_xxxx): the second-order pass derives the O(eps) "
                                   "field w1 of the string's operator only", hint="use order=1", where="order")
        if order == 2:
            from .second_order import derive
            try:
                self._memoised("second_order", lambda: derive(self))
            except UnsupportedError as exc:
                raise UnsupportedError(f"order 2 requested; the string engine derives order 2 only where "
                                       f"the second-order pass does: {exc}", hint="use order=1",
                                       where="order") from exc
        elif order != 1:
            raise UnsupportedError(f"order {order} requested; the string engine derives orders 1 and 2 only",
                                   hint="use order=1 or 2", where="order")
        return order

    def default_method(self):
        from ..methods.multiple_scales import MULTIPLE_SCALES
        return MULTIPLE_SCALES

    def _memoised(self, key, make):
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    def scaled(self):
        """The nondimensionalised problem (:class:`~perturb.continuum.scaling.Scaled`), computed once."""
        from .scaling import nondimensionalise
        return self._memoised("scaled", lambda: nondimensionalise(
            self.equation, self.unknown, self.x, self.t, self.length, self.units, self.ordering, self.eps))

    def artefacts(self, order: int | None = None, *, lowered: bool = True):
        """:func:`perturb.compiler.compile` of this spec (memoised on the spec): every pass, or up to the
        analysis (``lowered=False``; an ordering whose solution has no evaluator still analyses)."""
        from ..compiler import compile
        order = self.resolve_order(order)
        analysed = self._memoised(("analysis", order), lambda: compile(self, order, stop_after="analysis"))
        if not lowered:
            return analysed
        return self._memoised(("ir", order), lambda: compile(self, order, resume=analysed))

    def validate(self) -> None:
        """Check the spec's shape (boundary conditions, unknown, ordering) with clear messages."""
        if not (isinstance(self.unknown, sp.Function) or getattr(self.unknown, "args", None) == (self.x, self.t)):
            raise SpecError(f"unknown {self.unknown} must be u(x, t)", where="unknown")
        ends = {sp.sympify(e) for e in self.boundary}
        if ends != {sp.Integer(0), sp.sympify(self.length)}:
            raise SpecError(f"boundary conditions are given at {sorted(map(str, ends))}; both ends 0 and "
                            f"l(t) = {self.length} are required", where="boundary",
                            hint="give boundary={0: 0, length: 0}")
        self.boundary_rows()
        c = sp.sympify(self.claimed_tau)
        if not (c.is_number and c.is_positive and c <= 1):
            raise SpecError(f"claimed_tau = {self.claimed_tau} must be a number in (0, 1]", where="claimed_tau",
                            hint="the approximation is claimed on 0 <= eps t <= claimed_tau (default 1)")
        if not self.ordering:
            raise SpecError("no ordering given", where="ordering",
                            hint="map every dimensionless group to eps*parameter or an O(1) parameter")
        for group, value in self.ordering.items():
            if not sp.sympify(value).has(self.eps) and not sp.sympify(value).free_symbols:
                raise SpecError(f"group {group} is ordered as the pure number {value}", where="ordering",
                                hint="give it a parameter (O(1)) or eps*parameter")

    def boundary_rows(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """The boundary rows at ``x = 0`` and ``x = l(t)``: the orders ``d`` of the conditions
        ``d^d u/dx^d = 0`` stated there.  An end is given as ``0`` (``u = 0``: a fixed string end) or as a
        tuple of the expressions that vanish there, each ``u`` or an x-derivative of it: ``(u, u_xx)``
        pinned, ``(u, u_x)`` clamped (a beam, :mod:`perturb.bases.beam`)."""
        rows = {}
        for end, value in self.boundary.items():
            items = tuple(value) if isinstance(value, (tuple, list)) else (value,)
            orders = []
            for item in items:
                e = sp.sympify(item)
                if (e == 0 and not isinstance(value, (tuple, list))) or e == self.unknown:
                    orders.append(0)
                elif (isinstance(e, sp.Derivative) and e.expr == self.unknown
                      and {v for v, _ in e.variable_count} == {self.x}):
                    orders.append(int(e.derivative_count))
                else:
                    raise SpecError(f"unsupported boundary condition {item} = 0 at x = {end}", where="boundary",
                                    hint="an end is 0 (u = 0, fixed) or a tuple of u and its x-derivatives that "
                                         "vanish there, e.g. (u, u.diff(x, 2)) for a pinned beam end")
            if len(set(orders)) != len(orders):
                raise SpecError(f"repeated boundary condition at x = {end}", where="boundary")
            rows[sp.sympify(end)] = tuple(sorted(orders))
        return rows[sp.Integer(0)], rows[sp.sympify(self.length)]

    def with_ordering(self, **changes: Any) -> StringProblem:
        """A copy with fields replaced (e.g. another resonance ``ordering``)."""
        return dataclasses.replace(self, **changes)

    def analyse(self, order: int | None = None):
        """The :class:`~perturb.continuum.pipeline.StringDerivation` (every pass up to the analysis).

        Computed once per spec and order (the spec is immutable, the result is kept on it), so
        ``derive``, ``map_overlay`` and the check figures share one derivation.
        """
        art = self.artefacts(order, lowered=False)
        return self._memoised(("analysed", art.order), lambda: dataclasses.replace(
            art["analysis"], steps=art.steps))

    def derive(self, order: int | None = None):
        """The :class:`~perturb.ir.ModuleIR` of the first-order approximation (with its own log)."""
        return self.artefacts(order).module_ir()

    def expected_slope(self, order: int | None = None) -> float:
        return float(self.order if order is None else order)

    def _split_opts(self, opts: dict) -> dict:
        """Merge ``sample_defaults`` and ``opts``; parameter names given as keywords go into ``params``."""
        opts = {**self.sample_defaults, **opts}
        params = dict(opts.pop("params", {}) or {})
        names = {p.symbol.name for p in self.parameters}
        for key in sorted(set(opts) & names):
            params[key] = opts.pop(key)
        opts["params"] = params
        return opts

    def check_figures(self, module, eps: float, outdir, name: str, **opts) -> list:
        """Figures beyond the sweep for ``perturb check`` (see :func:`perturb.continuum.check.modal_energy_figure`)."""
        from .check import modal_energy_figure
        made = modal_energy_figure(self, module, eps, Path(outdir) / f"{name}_modal_energy.png",
                                   **self._split_opts(opts))
        return [] if made is None else [made[0]]

    def sample(self, module, eps: float, *, order: int | None = None, **opts):
        """Error of ``module.u`` against the full PDE (see :func:`perturb.continuum.check.sample`).

        ``opts``: ``params`` (dict) or parameters by name, ``a``, ``b`` (sine coefficients), ``nt``, ``nxi``,
        ``tmax``, ``tol``, ``modes``; missing ones come from the spec's ``sample_defaults`` (``tmax``: the
        claimed interval, ``claimed_tau``, when it is shorter than 1).
        """
        from .check import sample
        opts = self._split_opts(opts)
        if sp.sympify(self.claimed_tau) != 1:
            opts.setdefault("tmax", float(self.claimed_tau))
        return sample(self, module, eps, order=order, **opts)

    def map_point(self, *, eps: float, **values: float) -> dict[str, float]:
        """One point of a parameter map (``perturb sweep``): see :func:`perturb.continuum.check.map_point`."""
        from .check import map_point
        return map_point(self, eps, values)

    def map_overlay(self, ax) -> None:
        """Draw the band the derivation predicts on a map over ``alpha``: the interval where the exact
        chain's flow is hyperbolic (:meth:`perturb.continuum.chain.ChainSolution.alpha_band`)."""
        sol = self.analyse().solution
        band = sol.chain.alpha_band() if isinstance(sol, Chain) else None
        if band is None:
            return
        name, (low, high) = "alpha", (float(band[0]), float(band[1]))
        label = f"predicted: {low:g} <= {name} <= {high:g}"
        if ax.get_xlabel() == name:
            ax.axvspan(low, high, color="C1", alpha=0.2, label=label)
            ax.axvline(low, color="C1", ls="--")
            ax.axvline(high, color="C1", ls="--")
        elif ax.get_ylabel() == name:
            ax.axhspan(low, high, color="C1", alpha=0.2, label=label)
