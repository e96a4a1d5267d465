"""The driver: every problem class goes through :func:`compile`, one stage after the other.

``compile(problem, order)`` checks the problem's form, then runs the passes of its method (by default
the method of multiple scales, :mod:`perturb.methods.multiple_scales`) in order.  Each pass is a pure
function ``(records) -> (new records, steps)``; the driver keeps the records (frozen, by name) and
concatenates the steps, in pass order, into the derivation log.  Nothing writes into a record after it
is made.

Stages of the method of multiple scales (input -> output record, where it lives):

Oscillators (``kind = "oscillators"``)

1. ``normal``: problem -> ``normal`` (:class:`~perturb.oscillators.normal.Normal`: ordering applied,
   fast exponentials split, O(1) checks) — :func:`perturb.oscillators.normal.normalize`;
   steps: the problem, scaling, ordering, detuning, Taylor expansions, time scales, order 0.
2. ``basis``: normal -> ``basis`` (:class:`~perturb.bases.finite.FiniteBasis`: mode j, omega_j).
3. ``expansion``: normal, basis -> ``expansion`` (:class:`~perturb.oscillators.expand.Expansion`: the
   multiple-scales series x_j = sum eps^n x_jn, slow derivatives D_m A_j, frozen) and ``orders``
   (one :class:`~perturb.oscillators.secular.OrderResult` per order: forcing R_n, secular terms,
   solvability D_n A, particular solution x_n) — :func:`perturb.oscillators.secular.solve_orders`.
4. ``modulation``: expansion -> ``modulation`` (:class:`~perturb.oscillators.polar.Modulation`:
   complex, polar, autonomous and Cartesian amplitude equations) — :mod:`perturb.oscillators.polar`.
5. ``steady``: normal, modulation -> ``steady`` (:class:`~perturb.oscillators.steady.SteadyStates`).
6. ``result``: every record above -> ``result`` (:class:`~perturb.oscillators.pipeline.Result`);
   steps: amplitude equations, backbone, steady states, stability, transition curves.
7. ``lower``: result -> ``ir`` (:class:`~perturb.ir.ModuleIR`) — :func:`perturb.oscillators.ir.build_ir`.

Fields on a moving domain (``kind = "field"``, the string)

1. ``problem``: the spec as written (a step only).
2. ``scale``: problem -> ``scaled`` (:class:`~perturb.continuum.scaling.Scaled`: units, groups, ordering).
3. ``fix_domain``: scaled -> ``fixed`` (:class:`~perturb.continuum.domain.FixedDomain`, xi = x/l(t)).
4. ``timescales``: fixed -> ``orders`` (:class:`~perturb.continuum.timescales.OrderEquations`: T0 with
   dT0/dt = r(tau), tau = eps t, the order equations).
5. ``basis``: problem, orders -> ``basis`` (:class:`~perturb.bases.dirichlet.DirichletBasis`: modes,
   frequencies, projection for a symbolic index; :func:`perturb.bases.beam.modal_basis` derives it from the
   leading operator and the spec's boundary rows: the string's, or the pinned beam's dispersive one).
6. ``resonance``: orders, basis -> ``harmonics``, ``resonances`` (integer equations)
   — :mod:`perturb.continuum.resonance`.
7. ``secular``: -> ``amplitude`` (:class:`~perturb.continuum.pipeline.AmplitudeSystem`: the generic
   equation for symbolic k and the low modes) — :mod:`perturb.continuum.secular`.
8. ``initial``: -> ``initial`` (A_k(0) from the data a_k, b_k).
9. ``solve``: amplitude -> ``solution`` (a :mod:`perturb.amplitude` class, or refused by name).
10. ``variants``: -> ``variants`` (the same passes under the spec's other orderings).
11. ``analysis``: every record -> ``analysis``
    (:class:`~perturb.continuum.pipeline.StringDerivation`).
12. ``lower``: analysis -> ``ir`` — :func:`perturb.continuum.ir.build_ir`.

The result is an :class:`Artefacts` record: the records by name, the steps of each pass, the ModuleIR
and the assembled :class:`~perturb.log.Derivation`.
"""

from __future__ import annotations

import dataclasses
import sys
from types import MappingProxyType
from typing import Any

import sympy as sp

from .core.frozen import FrozenDict, record
from .core.steps import Steps
from .errors import SpecError
from .log import Derivation
from .methods.base import Method

__all__ = ["Artefacts", "compile"]


@record
class Artefacts:
    """What :func:`compile` produced: ``records`` (name -> frozen record), ``pass_steps``
    (``(pass name, steps)`` in order), ``ir`` (``None`` if the run stopped before lowering)."""

    problem: Any
    order: int
    method: str
    records: FrozenDict
    pass_steps: tuple[tuple[str, Steps], ...]
    ir: Any = None

    @property
    def steps(self) -> Steps:
        """Every step, in pass order."""
        return tuple(s for _, steps in self.pass_steps for s in steps)

    def steps_until(self, name: str) -> Steps:
        """The steps of the passes before the pass ``name``."""
        out = []
        for pname, steps in self.pass_steps:
            if pname == name:
                break
            out.extend(steps)
        return tuple(out)

    @property
    def log(self) -> Derivation:
        """The derivation log, assembled once from the steps (a new object on every access)."""
        return Derivation.of(self.problem.title or self.problem.name, self.steps)

    def module_ir(self) -> Any:
        """The ModuleIR with its own log (a caller may append to it without changing these artefacts)."""
        if self.ir is None:
            raise ValueError("this compile run stopped before lowering: no ModuleIR")
        return dataclasses.replace(self.ir, derivation=self.log)

    def __getitem__(self, name: str) -> Any:
        return self.records[name]


def compile(problem: Any, order: int | None = None, *, method: Method | None = None,
            stop_after: str | None = None, resume: Artefacts | None = None,
            check_pure: bool = False) -> Artefacts:
    """Run the passes of ``method`` (default: the problem's, multiple scales) on ``problem``.

    ``stop_after`` ends the run after the named pass; ``resume`` continues a run that stopped (its
    records and steps are reused, nothing is recomputed).  With ``check_pure`` every pass's input
    records are deep-copied before it runs and compared after: a pass that mutates a record it was given
    raises ``AssertionError`` (the tests run every derivation this way).
    """
    problem.check_form()
    order = problem.resolve_order(order)
    method = method or problem.default_method()
    passes = method.for_kind(problem.kind)
    names = [p.name for p in passes]
    if stop_after is not None and stop_after not in names:
        raise SpecError(f"no pass named {stop_after!r}", hint=f"passes: {', '.join(names)}", where="compile")
    if resume is not None:
        if resume.problem is not problem or resume.order != order or resume.method != method.name:
            raise ValueError("resume= must come from compile() of the same problem, order and method")
        records = dict(resume.records)
        done = [n for n, _ in resume.pass_steps]
        pass_steps = list(resume.pass_steps)
    else:
        records = {"problem": problem, "order": order}
        done, pass_steps = [], []
    for p in passes:
        if p.name in done:
            continue
        view = MappingProxyType(records)
        before = _snapshot(records) if check_pure else None
        made, steps = p.run(view)
        if check_pure:
            _assert_unchanged(p.name, before, records)
        clash = sorted(set(made) & set(records))
        if clash:
            raise RuntimeError(f"pass {p.name!r} re-made the record(s) {clash}: records are never replaced")
        records.update(made)
        pass_steps.append((p.name, tuple(steps)))
        if p.name == stop_after:
            break
    return Artefacts(problem, order, method.name, FrozenDict(records), tuple(pass_steps), records.get("ir"))


def _snapshot(records: dict) -> dict:
    return {k: _freeze_view(v) for k, v in records.items()}


def _freeze_view(value: Any, depth: int = 0) -> Any:
    """A hashable-free, immutable picture of a record: its mutable containers copied, recursively.

    SymPy objects are immutable and kept as they are; problems (anything with ``check_form``) are kept by
    reference (they own caches that passes fill legitimately).  Comparing the picture taken before a
    pass with one taken after shows whether the pass changed a record it received.
    """
    if isinstance(value, sp.MatrixBase) and not isinstance(value, sp.Basic):
        return (type(value), sp.ImmutableMatrix(value))      # a mutable Matrix: copied, not by reference
    np = sys.modules.get("numpy")         # no array can exist before numpy is imported (kept lazy)
    if np is not None and isinstance(value, np.ndarray):
        return (np.ndarray, value.dtype.str, value.shape, value.tobytes())
    if depth > 60 or isinstance(value, (sp.Basic, str, int, float, complex, bool, type(None))):
        return value
    if hasattr(value, "check_form"):
        return ("problem", value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value), tuple(_freeze_view(getattr(value, f.name), depth + 1)
                                   for f in dataclasses.fields(value)))
    if isinstance(value, dict):
        return (dict, tuple((k, _freeze_view(v, depth + 1)) for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return (type(value), tuple(_freeze_view(v, depth + 1) for v in value))
    if isinstance(value, (set, frozenset)):
        return (type(value), frozenset(value))
    if (type(value).__module__ or "").startswith("perturb.") and hasattr(value, "__dict__"):
        return (type(value), _freeze_view(vars(value), depth + 1))
    return value


def _assert_unchanged(name: str, before: dict, records: dict) -> None:
    for key, old in before.items():
        if old != _freeze_view(records[key]):
            raise AssertionError(f"pass {name!r} mutated the record {key!r} it received")
