"""Bad specs: one clear SpecError naming what is wrong and how to fix it, and nothing written.

Also: a non-polynomial nonlinearity that the eps-series Taylor-expands (the pendulum with
x = sqrt(eps) u: u'' + sin(sqrt(eps) u)/sqrt(eps) = 0, omega = 1 - eps a^2/16) is derived, and the log
says it was expanded.
"""

import hashlib
import textwrap
from pathlib import Path

import pytest
import sympy as sp

from perturb.cli import main
from perturb.errors import SpecError
from perturb.oscillators import Oscillators

t, eps = sp.symbols("t epsilon", positive=True)
x = sp.Function("x")
mu, mu_hat, c = sp.symbols("mu mu_hat c", real=True)


def duffing(**kw):
    base = {"equations": [x(t).diff(t, 2) + x(t) + eps * x(t) ** 3], "unknowns": [x(t)], "time": t, "eps": eps}
    base.update(kw)
    return Oscillators(**base)


def test_unknown_symbol_in_the_ordering():
    with pytest.raises(SpecError, match=r"unknown symbol.*mu_hat.*ordering of mu") as e:
        duffing(equations=[x(t).diff(t, 2) + mu * x(t).diff(t) + x(t)], ordering={mu: eps * mu_hat}).run()
    assert "declare" in str(e.value)


def test_parameter_without_ordering():
    with pytest.raises(SpecError, match=r"\['mu'\].*no ordering") as e:
        duffing(equations=[x(t).diff(t, 2) + mu * x(t).diff(t) + x(t) + eps * x(t) ** 3]).run()
    assert "eps*mu_hat" in str(e.value)


def test_non_oscillatory_leading_problem_negative_stiffness():
    with pytest.raises(SpecError, match="not oscillatory"):
        duffing(equations=[x(t).diff(t, 2) - x(t) + eps * x(t) ** 3]).run()


def test_non_oscillatory_leading_problem_order_one_damping():
    with pytest.raises(SpecError, match="O\\(1\\) damping") as e:
        duffing(equations=[x(t).diff(t, 2) + c * x(t).diff(t) + x(t)], parameters={c: ("damping", 0.1)}).run()
    assert "ordering" in str(e.value)


def test_unreachable_order():
    with pytest.raises(SpecError, match="order 9 cannot be reached"):
        duffing(order=9)
    with pytest.raises(SpecError, match="cannot be reached"):
        duffing().derive(order=0)


def test_unknown_function():
    y = sp.Function("y")
    with pytest.raises(SpecError, match="unknown function"):
        duffing(equations=[x(t).diff(t, 2) + x(t) + eps * y(t)]).run()


def test_non_polynomial_nonlinearity_is_taylor_expanded_and_logged():
    u = sp.Function("u")
    p = Oscillators(equations=[u(t).diff(t, 2) + sp.sin(sp.sqrt(eps) * u(t)) / sp.sqrt(eps)], unknowns=[u(t)],
                    time=t, eps=eps, order=1)
    res = p.run()
    a = res.modulation.a[0]
    assert sp.expand(res.frequency[0].rhs - (1 - eps * a**2 / 16)) == 0     # pendulum: 1 - theta0^2/16
    assert any("Taylor" in s.title or "Taylor" in s.prose for s in res.log)


def test_non_polynomial_nonlinearity_without_small_amplitude_is_refused():
    with pytest.raises(SpecError, match="not polynomial") as e:
        duffing(equations=[x(t).diff(t, 2) + x(t) + eps * sp.sin(x(t))]).run()
    assert "sqrt(eps)" in str(e.value)


def _tree_digest(path: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(path.rglob("*")):
        h.update(str(f.relative_to(path)).encode())
        if f.is_file():
            h.update(f.read_bytes())
    return h.hexdigest()


@pytest.mark.parametrize("body,message", [
    ("equations=[x(t).diff(t, 2) + mu*x(t).diff(t) + x(t)]", "no ordering"),
    ("equations=[x(t).diff(t, 2) - x(t) + eps*x(t)**3]", "not oscillatory"),
    ("equations=[x(t).diff(t, 2) + x(t) + eps*x(t)**3], order=12", "cannot be reached"),
])
def test_cli_refuses_a_bad_spec_and_writes_nothing(tmp_path, capsys, body, message):
    (tmp_path / "derivations").mkdir()
    gen = tmp_path / "generated"
    gen.mkdir()
    (gen / "__init__.py").write_text("")
    (gen / "bad.py").write_text("# previous output\n")
    (tmp_path / "derivations" / "bad.py").write_text(textwrap.dedent(f"""
        from sympy import Function, symbols
        from perturb.oscillators import Oscillators
        t, eps = symbols("t epsilon", positive=True)
        mu = symbols("mu")
        x = Function("x")
        problem = Oscillators({body}, unknowns=[x(t)], time=t, eps=eps, name="bad")
    """))
    before = _tree_digest(gen)
    rc = main(["--root", str(tmp_path), "regen", "bad"])
    err = capsys.readouterr().err
    assert rc != 0
    assert message in err
    assert _tree_digest(gen) == before


@pytest.mark.parametrize("extra,message", [
    (x(t) ** 3, "O\\(1\\) nonlinearity"),
    (sp.cos(2 * t) * x(t), "O\\(1\\) parametric excitation"),
    (sp.cos(t), "O\\(1\\) forcing .* is resonant"),
])
def test_leading_problem_must_be_a_harmonic_oscillator(extra, message):
    with pytest.raises(SpecError, match=message) as e:
        duffing(equations=[x(t).diff(t, 2) + x(t) + extra]).run()
    assert "eps" in str(e.value)


def test_order_one_coupling_is_refused():
    y = sp.Function("y")
    with pytest.raises(SpecError, match="O\\(1\\) coupling") as e:
        Oscillators(equations=[x(t).diff(t, 2) + x(t) + y(t), y(t).diff(t, 2) + 4 * y(t)], unknowns=[x(t), y(t)],
                    time=t, eps=eps).run()
    assert "modal coordinates" in str(e.value)


def test_malformed_parameters_and_initial_values():
    with pytest.raises(SpecError, match="not \\(meaning, default\\)"):
        duffing(parameters={mu: 0.1})
    with pytest.raises(SpecError, match="unknown initial value.*a_0"):
        duffing(initial={"a_0": 1.0})


def test_pendulum_with_an_amplitude_scaling():
    """x'' + sin x = 0 with x = sqrt(eps) u: the sin is Taylor-expanded; omega = 1 - eps a^2/16 (Nayfeh 4.1),
    and the approximation of u converges at first order against the full pendulum."""
    from perturb.oscillators.reference import load
    from perturb.verify import run_sweep

    u = sp.Function("u")
    p = Oscillators(equations=[x(t).diff(t, 2) + sp.sin(x(t))], unknowns=[u(t)], time=t, eps=eps,
                    ordering={x(t): sp.sqrt(eps) * u(t)}, name="pendulum")
    res = p.run()
    assert sp.expand(res.frequency[0].rhs - (1 - eps * res.modulation.a[0] ** 2 / 16)) == 0
    assert [s.title for s in res.log][:2] == ["Problem", "Amplitude scaling"]
    mod = load(p)
    sweep = run_sweep(lambda e: p.sample(mod, e), (0.1, 0.05, 0.025, 0.0125), expected=1.0)
    assert all(s.converged for s in sweep.samples) and 0.8 <= sweep.slope <= 1.2, sweep.slope
