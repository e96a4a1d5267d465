"""The numpy-only integration of slow flows without closed form (the "ode" block of perturb/templates/blocks.j2).

Piecewise Chebyshev collocation (Picard iteration on 32 points per interval, intervals accepted by the decay
of their Chebyshev coefficients, barycentric output) against scipy's DOP853 at rtol 1e-13, on the committed
evaluators of the nonlinear slow flows; no scipy at run time; a singular flow is refused.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from generated import duffing_forced, internal_resonance_12

MODULES = [duffing_forced, internal_resonance_12]


@pytest.mark.parametrize("mod", MODULES, ids=lambda m: m.__name__.split(".")[-1])
def test_chebyshev_collocation_matches_dop853(mod):
    tau = np.sort(np.random.default_rng(2).uniform(0.0, 8.0, 400))
    got = mod.slow_flow(tau, eps=0.05)
    y0 = mod.slow_flow(np.array([0.0]), eps=0.05)[:, 0]
    ref = solve_ivp(lambda s, y: mod.slow_flow_rhs(s, y, eps=0.05), (0.0, 8.0), y0, t_eval=tau,
                    method="DOP853", rtol=1e-13, atol=1e-15).y
    assert np.max(np.abs(got - ref)) < 1e-11 * max(1.0, np.max(np.abs(ref)))
    assert np.max(np.abs(ref[:, -1] - y0)) > 0.1                  # the flow moved
    shuffled = np.random.default_rng(3).permutation(tau)             # any order and shape of tau
    np.testing.assert_array_equal(mod.slow_flow(shuffled.reshape(20, 20), eps=0.05),
                                  got[:, np.argsort(np.argsort(shuffled))].reshape(-1, 20, 20))


@pytest.mark.parametrize("mod", MODULES, ids=lambda m: m.__name__.split(".")[-1])
def test_no_scipy_at_run_time(mod):
    code = ("import sys; sys.modules['scipy'] = None; sys.modules['sympy'] = None\n"
            f"sys.path.insert(0, {str(Path(__file__).resolve().parents[1])!r})\n"
            f"import generated.{mod.__name__.split('.')[-1]} as m\n"
            "import numpy; print(numpy.shape(m.x([0.0, 3.0, 10.0], eps=0.1))[-1])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "3"


def test_singular_flow_is_refused_with_a_clear_error():
    # negative damping mu = -50: the amplitude grows like e^{50 tau} and its phase turns ever faster
    # (rate 3 a^2/8): refused early by the work bound, naming where
    start = time.perf_counter()
    with pytest.raises(RuntimeError, match=r"slow_flow\(\): the slow flow would take about .* near tau = 0\.[12]"):
        duffing_forced.slow_flow(np.array([1.0, 2.0]), eps=0.05, mu=-50.0)
    assert time.perf_counter() - start < 5.0   # a bound against hanging, not a timing assertion


def test_long_times_cost_follows_the_slow_time_and_fail_early():
    # issue 13: x(np.array([0, T])) took 12.6 s at T = 1e5 and never finished at T = 1e7.  The forced
    # flow is integrated in the frame where it is autonomous, settles, and takes ever longer intervals;
    # past validity it warns first.  An oscillating slow flow is refused early, by the work bound.
    for T in (1e5, 1e7):
        start = time.perf_counter()
        with pytest.warns(duffing_forced.ValidityWarning, match="leaves the validity interval"):
            far = duffing_forced.x(np.array([0.0, T - 2 * np.pi, T]), eps=0.1)
        assert time.perf_counter() - start < 5.0   # a bound against hanging, not a timing assertion
        # at the settled steady state the response is periodic: x(T) is x one forcing period earlier
        period = 2 * np.pi / (1 + 0.1 * 0.5)
        again = duffing_forced.x(np.array([T - period, T]), eps=0.1)
        assert abs(again[1] - again[0]) < 1e-6 and np.isfinite(far).all()
    start = time.perf_counter()
    with (pytest.warns(internal_resonance_12.ValidityWarning, match="leaves the validity interval"),
          pytest.raises(RuntimeError, match="ask for smaller times")):
        internal_resonance_12.x(np.array([0.0, 1e7]), eps=0.1)
    assert time.perf_counter() - start < 5.0


def test_stiff_settling_flow_takes_long_intervals():
    # strong damping: the flow settles, Newton's method takes intervals far longer than 1/L
    from perturb.runtime import collocation

    calls = []

    def f(s, y):
        calls.append(1)
        return -50.0 * (y - 1.0) + 0 * s

    tau = np.array([0.0, 0.5, 1e3])
    got = collocation.solve(f, [0.0], tau)
    assert np.max(np.abs(got[0] - (1 - np.exp(-50 * tau)))) < 1e-12
    assert len(calls) < 3000
