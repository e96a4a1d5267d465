"""Slow length change combined with oscillation: passage through resonance (issue 11).

l = l0 + vbar t + beta_d sin(omega t) with omega = 1.5 pi/l0: against the stretched fast time the
harmonic's index Q(tau) = 1.5 l(tau) drifts and equals 2 at l = 4/3 (modes two apart resonate).  The
engine must see it (a silent wrong number before), refuse a certain passage by name at derive time (the
hint naming the interval before it), let the evaluator refuse times past a parameter-dependent one, and
derive and verify the interval before the passage when the spec claims only that (claimed_tau).
"""

import pytest
import sympy as sp

from perturb.compiler import compile
from perturb.continuum.spec import Parameter, StringProblem
from perturb.core.resonance import passage_conditions
from perturb.errors import UnsupportedError

x, t = sp.symbols("x t", real=True)
m, rho, g, l0, b, w = sp.symbols("m rho g l_0 beta_d omega", positive=True)
vbar = sp.Symbol("vbar", real=True)
eps = sp.Symbol("epsilon", positive=True)
mu, beta, v, delta = sp.symbols("mu beta v delta", real=True)
u = sp.Function("u")(x, t)
ell = l0 + vbar * t + b * sp.sin(w * t)


def _D(f):
    return f.diff(t) + ell.diff(t) * f.diff(x)


def spec(p, speed=eps * v):
    P = (m + rho * (ell - x)) * g
    T = l0 * sp.sqrt(rho / (m * g))
    params = [Parameter(beta, "length amplitude"), Parameter(mu, "mass ratio"), Parameter(delta, "detuning", 0.0)]
    if speed.has(v):
        params.insert(2, Parameter(v, "drift speed"))
    return StringProblem(
        name="combined", title="combined length law", equation=rho * _D(_D(u)) - (P * u.diff(x)).diff(x),
        unknown=u, x=x, t=t, length=ell, boundary={0: 0, ell: 0}, units={"length": l0, "time": T},
        ordering={rho * l0 / m: eps * mu, b / l0: eps * beta, vbar * sp.sqrt(rho / (m * g)): speed,
                  w * T: p + eps * delta},
        eps=eps, parameters=tuple(params))


def test_index_of_a_constant_frequency_drifts_and_its_passages_are_located():
    tau, vv = sp.Symbol("tau"), sp.Symbol("v")
    rate, slow = 1 / (1 + vv * tau), 1 + vv * tau
    ps = passage_conditions(sp.Rational(3, 2) * sp.pi, rate, sp.pi, tau, 1, slow)
    assert [(p.m, p.at, p.tau_star) for p in ps] == [(2, sp.Rational(4, 3), 1 / (3 * vv)),
                                                     (1, sp.Rational(2, 3), -1 / (3 * vv))]
    assert "l = 4/3" in ps[0].message and "tau = 1/(3*v)" in ps[0].message
    # numeric drift: certain passage on 0 <= tau <= 1 is refused; a small drift never reaches Q = 2
    with pytest.raises(UnsupportedError, match=r"l = 4/3, tau = 1/3"):
        passage_conditions(sp.Rational(3, 2) * sp.pi, rate.subs(vv, 1), sp.pi, tau, 1, slow.subs(vv, 1))
    assert passage_conditions(sp.Rational(3, 2) * sp.pi, rate.subs(vv, sp.Rational(1, 4)), sp.pi, tau, 1,
                              slow.subs(vv, sp.Rational(1, 4))) == ()


def test_combined_law_through_l_4_3_is_refused_with_its_location():
    with pytest.raises(UnsupportedError, match=r"modes 2 apart.*l = 4/3, tau = 1/3") as exc:
        compile(spec(sp.Rational(3, 2) * sp.pi, speed=eps), 1, stop_after="resonance")
    # the hint names the interval that can be claimed, and how
    assert "on 0 <= tau < 1/3 (l between 1 and 4/3)" in str(exc.value) and "claimed_tau < 1/3" in str(exc.value)


def test_combined_law_with_drift_parameter_states_the_passages():
    art = compile(spec(sp.Rational(3, 2) * sp.pi), 1, stop_after="resonance")
    res = art["resonances"]
    assert not res.offsets or res.offsets == ((0, 1),)
    assert [p.at for p in res.passage] == [sp.Rational(4, 3), sp.Rational(2, 3)]
    titles = [s.title for s in art.steps]
    assert "Harmonics against the stretched fast time" in titles


def test_resonant_frequency_with_drifting_length_is_refused_for_the_true_reason():
    with pytest.raises(UnsupportedError, match="exactly resonant at tau = 0") as exc:
        compile(spec(sp.pi), 1, stop_after="resonance")
    assert "not of the form" not in str(exc.value)


def test_frequency_with_higher_powers_of_eps_is_refused_for_what_it_is():
    from perturb.core.timescales import detuned_frequency
    assert detuned_frequency(sp.pi + eps * delta, eps) == (sp.pi, delta)
    with pytest.raises(UnsupportedError, match="only up to the remainder"):
        detuned_frequency((sp.pi + eps * delta) / sp.sqrt(1 + eps), eps)


def test_display_factor_is_bounded():
    from perturb.continuum.secular import bounded
    y = sp.Symbol("y")
    small = y**2 - 1
    assert bounded(sp.factor, small) == (y - 1) * (y + 1)
    big = sp.expand((y + 1) ** 200 - 1)        # factor would work hard; above the bound it is returned as is
    assert bounded(sp.factor, big, limit=50) is big


def _module(ir):
    """The evaluator of ``ir`` as a module (as perturb regen writes it, not written to disk)."""
    import builtins
    import types

    import generated
    from perturb.codegen.python import render_module

    mod = types.ModuleType(f"generated.{ir.name}")
    mod.__package__ = generated.__name__
    src = render_module(ir, source=f"derivations/{ir.name}.py", sha256="0" * 64)
    exec(builtins.compile(src, ir.name, "exec"), mod.__dict__)  # noqa: S102 (the generated module)
    return mod


def test_the_interval_before_the_passage_is_claimed_derived_and_verified():
    """The law through l = 4/3 (tau = 1/3) with claimed_tau = 1/4: derived on 0 <= t <= 1/(4 eps), said so in
    the log, the evaluator warns past it, and its eps-sweep against the full PDE on that interval has slope 1."""
    import dataclasses

    from perturb.errors import SpecError
    from perturb.verify import fit_slope

    with pytest.raises(SpecError, match="claimed_tau"):
        dataclasses.replace(spec(sp.Rational(3, 2) * sp.pi, speed=eps), claimed_tau=2)
    prob = dataclasses.replace(spec(sp.Rational(3, 2) * sp.pi, speed=eps), claimed_tau=sp.Rational(1, 4))
    art = compile(prob, 1)
    prose = " ".join(s.prose for s in art.steps if s.title == "Harmonics against the stretched fast time")
    assert "claimed on this sub-interval only" in prose and r"\tau \le \frac{1}{4}" in prose
    mod = _module(art.module_ir())
    params = {"beta": 1.0, "mu": 1.0, "delta": 0.0}
    assert abs(mod.validity_time(eps=0.04, **params) - 0.25 / 0.04) < 1e-12
    with pytest.warns(mod.ValidityWarning, match="leaves the validity interval"):
        mod.u(0.5, 0.3 / 0.04, eps=0.04, a=[1.0], b=[0.0], **params)
    samples = [prob.sample(mod, e, params=params, a=[1.0], b=[0.0], nt=121) for e in (0.04, 0.02, 0.01)]
    assert all(s.converged for s in samples), samples
    assert all(abs(s.traces["t"][-1] * s.eps - 0.25) < 1e-12 for s in samples)    # the check's default: the claim
    slope, _ = fit_slope([s.eps for s in samples], [s.error for s in samples])
    assert 0.8 <= slope <= 1.2, (slope, samples)
