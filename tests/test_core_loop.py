"""The shared order loop (core/loop.py) and the shared eps-series (core/series.py)."""

import pytest
import sympy as sp

from perturb.core.loop import Hooks, Secular, Unknown, order_loop
from perturb.core.series import eps_series, truncate
from perturb.errors import SpecError, UnsupportedError


def test_order_loop_runs_the_stages_in_order_and_solves_each_condition():
    """A toy two-mode problem: condition ``2 D_j - c_j^n`` at order n gives ``D_j = c_j^n / 2``; the
    loop calls forcing -> resonant (per mode) -> particular -> record, and hands the records down."""
    c = sp.symbols("c0:2")
    D = sp.Symbol("D")
    calls = []

    def forcing(n, lower):
        calls.append(("forcing", n, len(lower)))
        return [ci ** n for ci in c]

    def resonant(n, R, j):
        calls.append(("resonant", n, j))
        return Secular(2 * D - R[j], Unknown(D, "D", f"condition {n}"))

    def particular(n, R, secular, slow, last):
        calls.append(("particular", n, last))
        return None if last else tuple(s * 3 for s in slow)

    out = order_loop(Hooks(forcing, lambda n: (0, 1), resonant, particular=particular), 2)
    assert [r[3] for r in out] == [(c[0] / 2, c[1] / 2), (c[0] ** 2 / 2, c[1] ** 2 / 2)]
    assert out[0][4] == (3 * c[0] / 2, 3 * c[1] / 2) and out[1][4] is None
    assert calls == [("forcing", 1, 0), ("resonant", 1, 0), ("resonant", 1, 1), ("particular", 1, False),
                     ("forcing", 2, 1), ("resonant", 2, 0), ("resonant", 2, 1), ("particular", 2, True)]


def test_order_loop_refuses_a_condition_that_is_not_linear_in_its_unknown():
    D = sp.Symbol("D")
    hooks = Hooks(lambda n, lower: None, lambda n: (0,),
                  lambda n, R, j: Secular(D ** 2 + D, Unknown(D, "D_1A", "the toy condition", where="toy")))
    with pytest.raises(UnsupportedError, match="the toy condition is not linear in D_1A"):
        order_loop(hooks, 1)


def test_both_classes_run_through_the_loop():
    """The oscillators' strategy and the string's first order are order_loop strategies."""
    from perturb.continuum.secular import FirstOrderModes
    from perturb.oscillators.secular import MultipleScalesOrders

    for cls in (MultipleScalesOrders, FirstOrderModes):
        assert all(callable(getattr(cls, name)) for name in
                   ("forcing", "modes", "resonant", "slow", "particular", "record"))


def test_eps_series_polynomial_rational_and_refused():
    eps, x, t = sp.symbols("eps x t")
    assert eps_series((x + eps) ** 2 / (t + 1), eps, 2) == [x**2 / (t + 1), 2 * x / (t + 1), 1 / (t + 1)]
    assert eps_series(1 / (1 + eps * x), eps, 2) == [1, -x, x**2]
    assert eps_series(sp.Integer(3), eps, 1) == [3, 0]
    with pytest.raises(SpecError, match="no power series"):
        eps_series(sp.sqrt(eps), eps, 1)
    with pytest.raises(SpecError, match="my message"):
        eps_series(x / eps, eps, 1, error=SpecError("my message"))
    assert truncate(1 + eps + eps**3 * x, eps, 2) == 1 + eps


def test_string_coefficient_with_fast_explicit_time_is_refused_by_the_shared_series():
    from perturb.continuum.timescales import _to_slow

    eps, t, tau, mu = sp.symbols("eps t tau mu", positive=True)
    assert _to_slow(mu * eps * t / (1 + eps * mu), t, eps, tau, 2) == sp.expand(mu * tau - eps * mu**2 * tau
                                                                             + eps**2 * mu**3 * tau)
    with pytest.raises(SpecError, match="neither slow"):
        _to_slow(mu * t, t, eps, tau, 1)


def test_eps_series_refuses_an_essential_singularity_by_name():
    """sin(t/eps) has no power series in eps: the caller's error (or a SpecError), not SymPy's PoleError."""
    import pytest
    import sympy as sp

    from perturb.core.series import eps_series
    from perturb.errors import SpecError

    t, eps = sp.symbols("t eps", positive=True)
    with pytest.raises(SpecError, match="no power series"):
        eps_series(sp.sin(t / eps), eps, 2)
    with pytest.raises(ValueError, match="mine"):
        eps_series(sp.sin(t / eps), eps, 2, error=ValueError("mine"))
