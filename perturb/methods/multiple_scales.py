"""The method of multiple scales as a named list of passes, per problem class.

Oscillators: ``normal`` -> ``basis`` -> ``expansion`` -> ``modulation`` -> ``steady`` -> ``result`` -> ``lower``.
Fields (the string): ``problem`` -> ``scale`` -> ``fix_domain`` -> ``timescales`` -> ``basis`` ->
``resonance`` -> ``secular`` -> ``initial`` -> ``solve`` -> ``variants`` -> ``analysis`` -> ``second_order``
(order 2: w_1 and the O(eps^2) secular terms, :mod:`perturb.continuum.second_order`) -> ``lower``.

What each pass reads and makes is listed in :mod:`perturb.compiler`.  A method that differs in a few
stages (Lindstedt--Poincaré: the ``expansion`` and ``secular`` passes) is
``MULTIPLE_SCALES.replace("lindstedt", kind, expansion=..., ...)``.  Both passes run the shared order
loop (:func:`perturb.core.loop.order_loop`) with a class strategy (``MultipleScalesOrders``,
``FirstOrderModes``); a Lindstedt strategy changes only its forcing (the strained time ``s = omega t``,
``omega = sum eps^n omega_n``) and the :class:`~perturb.core.loop.Unknown` of each secular condition
(``omega_n`` instead of ``D_n A``).
"""

from __future__ import annotations

from ..oscillators import pipeline as osc
from .base import Method, Pass


class _LazyPasses:
    """The passes of a module imported at their first call, so that an oscillator derivation never loads
    the field stages (``field.scale_pass`` is a function that imports :mod:`perturb.continuum.pipeline`
    and calls its ``scale_pass``)."""

    def __init__(self, module: str) -> None:
        self._module = module

    def __getattr__(self, name: str):
        module = self._module

        def run(records):
            import importlib

            return getattr(importlib.import_module(module), name)(records)

        run.__name__ = run.__qualname__ = name
        run.__doc__ = f"{module}.{name} (imported at the first call)"
        return run


field = _LazyPasses("perturb.continuum.pipeline")
second_order_pass = _LazyPasses("perturb.continuum.second_order").second_order_pass

__all__ = ["FIELD_PASSES", "MULTIPLE_SCALES", "OSCILLATOR_PASSES"]

OSCILLATOR_PASSES = (
    Pass("normal", osc.normal_pass, ("problem", "order"), ("normal",)),
    Pass("basis", osc.basis_pass, ("normal",), ("basis",)),
    Pass("expansion", osc.expansion_pass, ("normal", "basis"), ("expansion", "orders")),
    Pass("modulation", osc.modulation_pass, ("expansion",), ("modulation",)),
    Pass("steady", osc.steady_pass, ("normal", "modulation"), ("steady",)),
    Pass("result", osc.result_pass, ("normal", "expansion", "orders", "modulation", "steady"), ("result",)),
    Pass("lower", osc.lower_pass, ("problem", "result"), ("ir",)),
)

FIELD_PASSES = (
    Pass("problem", field.problem_pass, ("problem",), ()),
    Pass("scale", field.scale_pass, ("problem",), ("scaled",)),
    Pass("fix_domain", field.fix_domain_pass, ("scaled",), ("fixed",)),
    Pass("timescales", field.timescales_pass, ("problem", "order", "fixed"), ("orders",)),
    Pass("basis", field.basis_pass, ("problem", "orders"), ("basis",)),
    Pass("resonance", field.resonance_pass, ("orders", "basis"), ("harmonics", "resonances")),
    Pass("secular", field.secular_pass, ("orders", "basis", "harmonics", "resonances"), ("amplitude",)),
    Pass("initial", field.initial_pass, ("orders", "amplitude"), ("initial",)),
    Pass("solve", field.solve_pass, ("amplitude", "resonances", "orders"), ("solution",)),
    Pass("variants", field.variants_pass, ("problem", "order"), ("variants",)),
    Pass("analysis", field.analysis_pass, ("scaled", "fixed", "orders", "basis", "harmonics", "resonances",
                                           "amplitude", "initial", "solution", "variants"), ("analysis",)),
    Pass("second_order", second_order_pass, ("problem", "order", "analysis"), ("second_order",)),
    Pass("lower", field.lower_pass, ("problem", "analysis", "second_order"), ("ir",)),
)

MULTIPLE_SCALES = Method("multiple scales", (("oscillators", OSCILLATOR_PASSES), ("field", FIELD_PASSES)))
"""The method of multiple timescales (the default of every problem class)."""
