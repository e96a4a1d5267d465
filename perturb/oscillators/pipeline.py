"""The oscillators' stages: each a pure function (records) -> (new records, steps).

normal form (:func:`normal_pass`) -> the finite basis (:func:`basis_pass`) -> expansion and orders
(:func:`expansion_pass`) -> modulation
equations (:func:`modulation_pass`) -> steady states (:func:`steady_pass`) -> :class:`Result`
(:func:`result_pass`) -> ModuleIR (:func:`lower_pass`).  The driver is :func:`perturb.compiler.compile`
(the list of passes: :data:`perturb.methods.multiple_scales.MULTIPLE_SCALES`).  :class:`Result` exposes
every stage as SymPy objects for interactive use (``res.amplitude_equations``, ``res.polar``,
``res.frequency``, ...).
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any

import sympy as sp

from ..bases.finite import finite_basis
from ..core.frozen import record
from ..core.steps import Steps, StepWriter
from ..log import Derivation
from ..methods.base import Records
from .expand import Expansion
from .normal import Normal, normalize
from .polar import Modulation, modulation
from .secular import OrderResult, solve_orders
from .steady import SteadyStates, analyse


def _Eq(lhs, rhs):
    """An unevaluated equation for display (no equality test: that costs assumption queries)."""
    return sp.Eq(lhs, rhs, evaluate=False)


class _Latex:
    """A list of SymPy relations with a LaTeX rendering for notebooks."""

    def __init__(self, items: list) -> None:
        self.items = list(items)

    def __iter__(self):
        return iter(self.items)

    def __getitem__(self, i):
        return self.items[i]

    def __len__(self) -> int:
        return len(self.items)

    def __repr__(self) -> str:
        return "\n".join(str(e) for e in self.items)

    def _repr_latex_(self) -> str:
        return "$\\displaystyle " + " \\\\ ".join(sp.latex(e) for e in self.items) + "$"


@record
class Result:
    """Every stage of one derivation.  ``log``: the steps of the derivation (complete on the Result that
    :meth:`Oscillators.run` returns; empty inside the driver, where the steps are kept apart)."""

    normal: Normal
    expansion: Expansion
    orders: tuple[OrderResult, ...]
    modulation: Modulation
    steady: SteadyStates
    log: Derivation = field(default_factory=lambda: Derivation(""))
    ir: Any = None

    @property
    def amplitude_equations(self) -> _Latex:
        """dA_j/dtau = F_j (complex form, tau = eps t)."""
        m = self.modulation
        return _Latex([_Eq(sp.Derivative(sp.Function(str(A))(m.tau), m.tau), F) for A, F in zip(m.A, m.F)])

    @property
    def polar(self) -> _Latex:
        """a_j' and beta_j' (polar form, A = a e^{i beta}/2)."""
        m, out = self.modulation, []
        for a, b, da, db in zip(m.a, m.beta, m.da, m.dbeta):
            out += [_Eq(sp.Symbol(f"{a}'"), da), _Eq(sp.Symbol(f"{b}'"), db)]
        return _Latex(out)

    @property
    def autonomous(self) -> _Latex:
        m = self.modulation
        return _Latex([_Eq(sp.Symbol(f"{s}'"), r) for s, r in zip(m.auto_states, m.auto_rhs)])

    @property
    def frequency(self) -> _Latex:
        """Nonlinear frequency omega_j(a) (free problems)."""
        return _Latex([_Eq(sp.Symbol(f"omega_{j + 1}" if len(self.steady.backbone) > 1 else "omega"), w)
                       for j, w in enumerate(self.steady.backbone)])

    @property
    def steady_states(self) -> SteadyStates:
        return self.steady

    def _repr_latex_(self) -> str:
        parts = list(self.amplitude_equations) + list(self.polar) + list(self.frequency)
        return _Latex(parts)._repr_latex_()


def normal_pass(r: Records) -> tuple[dict, Steps]:
    """problem -> ``normal``: ordering, fast exponentials, O(1) checks; the problem's steps."""
    from .logsteps import log_problem

    nm, w = normalize(r["problem"], r["order"]), StepWriter()
    log_problem(nm, w)
    return {"normal": nm}, w.steps


def basis_pass(r: Records) -> tuple[dict, Steps]:
    """normal -> ``basis``: the trivial finite basis of the O(1) oscillators (mode j, frequency omega_j)."""
    return {"basis": finite_basis(r["normal"].omegas)}, ()


def expansion_pass(r: Records) -> tuple[dict, Steps]:
    """normal, basis -> ``expansion`` (frozen after the last order), ``orders``: forcing, secular terms,
    solvability and particular solution at each order."""
    ex, w = Expansion(r["normal"]), StepWriter()
    orders = solve_orders(ex, w, r["basis"])
    return {"expansion": ex, "orders": orders}, w.steps


def modulation_pass(r: Records) -> tuple[dict, Steps]:
    """expansion -> ``modulation``: complex, polar, autonomous and Cartesian amplitude equations."""
    return {"modulation": modulation(r["expansion"])}, ()


def steady_pass(r: Records) -> tuple[dict, Steps]:
    """normal, modulation -> ``steady``: backbone, steady states, stability, transition curves."""
    return {"steady": analyse(r["normal"], r["modulation"])}, ()


def result_pass(r: Records) -> tuple[dict, Steps]:
    """every record -> ``result`` (:class:`Result`); the steps of the amplitude equations and after."""
    from .logsteps import log_results

    res = Result(r["normal"], r["expansion"], r["orders"], r["modulation"], r["steady"])
    w = StepWriter()
    log_results(res, w)
    return {"result": res}, w.steps


def lower_pass(r: Records) -> tuple[dict, Steps]:
    """result -> ``ir`` (:func:`.ir.build_ir`); the steps it writes are returned, not appended."""
    from .ir import build_ir

    scratch = Derivation(r["problem"].title or r["problem"].name)
    ir = build_ir(dataclasses.replace(r["result"], log=scratch))
    return {"ir": ir}, tuple(ir.derivation.steps)


def run(spec, order: int) -> Result:
    """Derive everything for ``spec`` at ``order``; the Result carries the whole log and the IR."""
    from ..compiler import compile

    art = compile(spec, order)
    return dataclasses.replace(art["result"], log=art.log, ir=art.module_ir())
