"""Mathieu equation x'' + (delta + eps cos 2t) x = 0 near delta = 1 (Nayfeh, Perturbation Methods, 6.3).

Textbook: 2i D1A + delta_1 A + Abar/2 = 0 (the parametric term e^{2iT0} Abar e^{-iT0} is secular), and
the transition curves through delta = 1 are delta = 1 +- eps/2 - eps^2/32.
"""

import numpy as np
import pytest
import sympy as sp

from derivations.mathieu import delta1, problem
from perturb.errors import SpecError
from perturb.oscillators import Oscillators
from perturb.oscillators.reference import evaluator
from perturb.verify import run_sweep

EPS = (0.1, 0.05, 0.025, 0.0125)


def test_transition_curves_to_second_order():
    eps = problem.eps
    st = problem.run(order=2).steady
    assert st.transition_param == sp.Symbol("delta", real=True)
    got = sorted((sp.expand(c) for c in st.transition), key=sp.default_sort_key)
    want = sorted((sp.expand(1 + s * eps / 2 - eps**2 / 32) for s in (1, -1)), key=sp.default_sort_key)
    assert got == want
    st1 = problem.run(order=1).steady
    assert sorted(st1.transition_terms) == [(-sp.Rational(1, 2),), (sp.Rational(1, 2),)]


def test_trap_explicit_time_is_not_a_constant():
    """cos 2t must enter as e^{+-2iT0}: it makes Abar e^{-iT0} secular (parametric resonance)."""
    res = problem.run(order=1)
    A, Ab = res.modulation.A[0], res.modulation.Ab[0]
    assert sp.expand(res.modulation.F[0] - sp.I / 2 * (delta1 * A + Ab / 2)) == 0


def test_trap_frequency_with_an_ordering_is_split_into_time_scales():
    """cos(Omega t) with Omega = 2 + eps s (given as an ordering) -> e^{2iT0} e^{i s T1}, no t sin t terms."""
    t, eps = problem.time, problem.eps
    Om, s = sp.symbols("Omega s", real=True)
    x = sp.Function("x")
    p = Oscillators(equations=[x(t).diff(t, 2) + (1 + eps * sp.cos(Om * t)) * x(t)], unknowns=[x(t)], time=t,
                    eps=eps, parameters={s: ("detuning", 0.0)}, ordering={Om: 2 + eps * s})
    F = p.run().modulation.F[0]
    tau = sp.Symbol("tau", real=True)
    assert sp.expand(F - sp.I / 4 * p.run().modulation.Ab[0] * sp.exp(sp.I * s * tau)) == 0


def test_explicit_time_outside_periodic_functions_is_refused():
    t, eps = problem.time, problem.eps
    x = sp.Function("x")
    with pytest.raises(SpecError, match="explicit time"):
        Oscillators(equations=[x(t).diff(t, 2) + x(t) + eps * t * x(t)], unknowns=[x(t)], time=t, eps=eps).run()


@pytest.mark.parametrize("order,band,d1", [(1, (0.8, 1.2), 0.0), (1, (0.8, 1.2), 1.0), (2, (1.8, 2.2), 1.0)])
def test_sweep_against_full_ode(order, band, d1):
    """delta_1 = 0: inside the unstable tongue (growing); delta_1 = 1: outside (bounded)."""
    mod = evaluator(problem, order)
    b0 = np.pi / 4 if d1 == 0.0 else 0.3      # pi/4: along the growing direction of the tongue
    sweep = run_sweep(lambda e: problem.sample(mod, e, order=order, delta_1=d1, beta0=b0), EPS,
                      expected=order, band=band)
    assert all(s.converged for s in sweep.samples), sweep.failures()
    assert all(s.ref_change < 1e-3 * s.error for s in sweep.samples)     # reference far below the error
    assert band[0] <= sweep.slope <= band[1], sweep.slope
    if d1 == 0.0:   # the solution grows like e^{eps t/4}
        ref = sweep.samples[-1].traces["reference"][:, 0]
        assert np.max(np.abs(ref[-200:])) > 1.2 * np.max(np.abs(ref[:200]))
        a, _ = mod.amplitudes(np.array([0.0, 1.0]), eps=0.05, delta_1=0.0, beta0=b0)
        assert abs(a[1] / a[0] - np.exp(0.25)) < 0.01


def _floquet_trace(delta: float, eps: float) -> float:
    """Trace of the monodromy matrix of the full Mathieu equation over its period pi (|tr| = 2: transition)."""
    from scipy.integrate import solve_ivp

    def f(t, y):
        return [y[1], -(delta + eps * np.cos(2 * t)) * y[0]]

    cols = [solve_ivp(f, (0, np.pi), y0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1] for y0 in ([1, 0], [0, 1])]
    return cols[0][0] + cols[1][1]


def test_generated_transition_curves_against_floquet_theory_of_the_full_equation():
    """On the exact transition curve |tr M| = 2.  The engine's first-order curves miss it by O(eps^3)
    in |tr| - 2, the second-order ones by O(eps^4): one order better, and far closer."""
    from perturb.verify import fit_slope

    mod1, mod2 = evaluator(problem, 1), evaluator(problem, 2)
    eps = np.array([0.2, 0.1, 0.05, 0.025])
    miss1 = [max(abs(abs(_floquet_trace(float(d), e)) - 2) for d in mod1.transition_curves(eps=e)) for e in eps]
    miss2 = [max(abs(abs(_floquet_trace(float(d), e)) - 2) for d in mod2.transition_curves(eps=e)) for e in eps]
    s1, _ = fit_slope(eps, miss1)
    s2, _ = fit_slope(eps, miss2)
    assert 2.8 <= s1 <= 3.2 and 3.8 <= s2 <= 4.2, (s1, s2)
    assert all(b < 0.05 * a for a, b in zip(miss1, miss2))


@pytest.mark.parametrize("order", [1, 2])
def test_slow_flow_closed_form_against_integration(order):
    """The Cartesian slow flow is linear with constant coefficients: the engine ships exp(tau M) in closed
    form (numpy only).  Inside the tongue (lambda^2 > 0), outside (< 0) and on the transition (= 0)."""
    import subprocess
    import sys

    from scipy.integrate import solve_ivp

    mod = evaluator(problem, order)
    eps = 0.05
    d2_edge = (16 - 3 * eps) / (32 * eps) if order == 2 else 0.0     # lambda^2 = 0 at delta_1 = 0 (order 2)
    cases = [{"delta_1": 0.1}, {"delta_1": 1.3}, {"delta_1": 0.5 if order == 1 else 0.0, "delta_2": d2_edge}]
    tau = np.linspace(0.0, 3.0, 31)
    for p in cases:
        got = mod.slow_flow(tau, eps=eps, a0=0.8, beta0=0.4, **p)
        y0 = got[:, 0]

        def rhs(s, y, p=p):
            return mod.slow_flow_rhs(s, y, eps=eps, **p)

        ref = solve_ivp(rhs, (0, 3.0), y0, t_eval=tau, method="DOP853", rtol=1e-12, atol=1e-14).y
        assert np.max(np.abs(got - ref)) < 1e-10, p
    from perturb.oscillators.reference import _render

    src = _render(problem.derive(order)).decode()  # exactly what perturb regen writes
    assert "scipy" not in src
    code = ("import sys, types; sys.modules['scipy'] = None; sys.modules['sympy'] = None\n"
            "m = types.ModuleType('m'); exec(compile(sys.stdin.read(), 'm', 'exec'), m.__dict__)\n"
            "import numpy; print(numpy.shape(m.x([0.0, 5.0], eps=0.1)))")
    # one self-contained file (perturb export), numpy only
    from perturb.codegen.runtime import export

    out = subprocess.run([sys.executable, "-c", code], input=export(src), capture_output=True, text=True,
                         check=False)
    assert out.returncode == 0 and out.stdout.strip() == "(2,)", out.stderr


def test_output_names_never_reuse_a_parameter_name():
    """help(transition_curves) showed 'delta_1 = 1 - eps/2 - eps^2/32' although delta_1 is the module's
    first-order detuning (delta = 1 + eps delta_1): the curves are values of delta, named apart."""
    ir = problem.derive()
    params = {p.name for p in ir.params}
    assert {"delta_1", "delta_2"} <= params
    for blk in ir.blocks:
        clash = set(getattr(blk, "output_names", ()) or ()) & params
        assert not clash, (blk.name, clash)
