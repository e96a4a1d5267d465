"""Other resonances of the harmonic cable, Omega = 2 pi and 3 pi (issue 11): the chain on the whole line.

The engine continues the amplitudes to negative indices by A_(-n) = -conj(A_n), checks that the chain keeps
that reflection and that the low modes are the continued stencil (what differs is a named coupling, the
car-acceleration term at 2 pi), and solves the bi-infinite chain by transporting its generating function
with a circle map.  Checked here: the derived structure on the textbook chain (stated, not derived, as a
test may), the runtime against an independent Galerkin integration of the same equations, refusals by
name, and a fast eps-sweep of the shipped evaluator against the full PDE.
"""

from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.linalg import expm

from perturb.continuum.chain import solve_line_chain
from perturb.continuum.modes import A, Abar
from perturb.errors import NoClosedFormError
from perturb.runtime.line import LineChain

beta, mu, delta, gamma = sp.symbols("beta mu delta gamma", real=True)
k = sp.Symbol("k", integer=True, positive=True)
tau = sp.Symbol("tau", positive=True)


def _textbook(p: int):
    """The Omega = p pi chain of the harmonic cable (as the appendix derives it) and its low modes."""
    P = sp.pi * beta * (k + p) / 2 * sp.exp(-sp.I * delta * tau)
    Q = -sp.pi * beta * (k - p) / 2 * sp.exp(sp.I * delta * tau)
    R = -sp.I * sp.pi * k * mu / 4
    gen = P * A(k + p, tau) + Q * A(k - p, tau) + R * A(k, tau)
    low = []
    for kk in range(1, p):
        rhs = gen.subs(k, kk).replace(lambda e: isinstance(e, sp.Function) and e.func == A and e.args[0].is_Integer
                                      and e.args[0] <= 0, lambda e: -Abar(-e.args[0], tau))
        if p == 2:   # the car-acceleration tension: mode 1 with its own conjugate, pi gamma/4 (appendix)
            rhs += sp.pi * gamma / 4 * Abar(1, tau) * sp.exp(sp.I * delta * tau)
        low.append((kk, sp.expand(rhs)))
    return P, Q, R, tuple(low)


@pytest.mark.parametrize("p", [2, 3])
def test_line_chain_structure(p):
    P, Q, R, low = _textbook(p)
    sol = solve_line_chain(P, Q, R, k, tau, p, low=low)
    assert sol.verify()
    assert sp.simplify(sol.gauge - sp.I * delta / p) == 0
    assert sol.kappa == 0                                    # a pure transport
    # alpha_p as stated in the appendix's variants: (4 delta + p pi mu)/(2 p pi |beta|)
    assert sp.simplify(sol.alpha - (4 * delta + p * sp.pi * mu) / (2 * p * sp.pi * sp.Abs(beta))) == 0
    # the circle flow d theta/d tau = -pi beta sin(p theta) - delta/p - pi mu/4: band |alpha_p| <= 2
    assert sp.simplify(sol.lam2 - p**2 * sp.pi**2 * beta**2 / 4 * (1 - sol.alpha_squared / 4)) == 0
    if p == 2:   # one coupling outside the stencil and its mirror: B_1 <- -pi gamma/4 B_(-1)
        assert [(d.site, d.source) for d in sol.defects] == [(-1, 1), (1, -1)]
        assert all(sp.simplify(d.coefficient + sp.pi * gamma / 4) == 0 for d in sol.defects)
    else:        # at 3 pi the low modes are exactly the continued stencil
        assert sol.defects == ()


def test_line_chain_refusals_by_name():
    P, Q, R, _ = _textbook(2)
    with pytest.raises(NoClosedFormError, match="reflection"):       # p(-k) != conj q(k)
        solve_line_chain(2 * P, Q, R, k, tau, 2)
    with pytest.raises(NoClosedFormError, match="site k = 0"):       # q(2) != 0
        solve_line_chain(P, Q + sp.pi * beta * sp.exp(sp.I * delta * tau), R, k, tau, 2)
    with pytest.raises(NoClosedFormError, match="not linear|slow-time"):
        solve_line_chain(P, Q, R, k, tau, 2, low=((1, sp.pi * gamma * Abar(1, tau)),))


def _numbers(p, values):
    P, Q, R, low = _textbook(p)
    sol = solve_line_chain(P, Q, R, k, tau, p, low=low)
    sub = {beta: values["beta"], mu: values["mu"], delta: values["delta"], gamma: values["gamma"]}

    def num(e):
        return complex(sp.N(sp.sympify(e).xreplace(sub)))

    chain = LineChain(step=p, gen=tuple(num(e) for e in sol.N), lam2=num(sol.lam2), gauge=num(sol.gauge),
                      kappa=num(sol.kappa), defects=tuple((d.site, d.source, num(d.coefficient)) for d in sol.defects))
    return chain, (P, Q, R, low), sub


def _galerkin(p, eqs, sub, a0, taus, N):
    """The same equations on k = -N..N (A frame, A_(-n) = -conj(A_n) rows), by a matrix exponential."""
    P, Q, R, low = eqs
    ks = np.arange(-N, N + 1)
    d = float(sub[delta])
    fp, fq, fr = (sp.lambdify((k, tau), e.xreplace(sub), "numpy") for e in (P, Q, R))
    lowd = dict(low)

    def mat(tv):
        M = np.zeros((ks.size, ks.size), dtype=complex)
        for i, kk in enumerate(ks):
            if kk <= 0:
                continue
            if kk in lowd:
                e = sp.expand(lowd[kk].xreplace(sub).subs(tau, tv))
                for x in e.atoms(A, Abar):
                    n = int(x.args[0])
                    c = complex(e.coeff(x))
                    j, c = (n, c) if x.func == A else (-n, -c)
                    M[i, j + N] += c
                continue
            for off, f in ((p, fp), (-p, fq), (0, fr)):
                if abs(kk + off) <= N:
                    M[i, kk + off + N] += complex(f(float(kk), tv))
        for i, kk in enumerate(ks):
            if kk < 0:
                M[i] = np.conj(M[N - kk])[::-1]
        return M

    # the detuning phases: A_k = e^{i delta k tau/p} B_k makes the equations autonomous (checked at tau = 1)
    G = mat(0.0) - 1j * d / p * np.diag(ks)
    rot = np.exp(1j * d * ks / p)
    assert np.allclose(np.conj(rot)[:, None] * mat(1.0) * rot[None, :] - 1j * d / p * np.diag(ks), G,
                       rtol=0, atol=1e-9)
    y0 = np.zeros(ks.size, dtype=complex)
    y0[N + 1: N + 1 + a0.size] = a0
    y0[N - a0.size: N][::-1] = -np.conj(a0)
    y = np.stack([np.exp(1j * d * ks / p * t) * (expm(t * G) @ y0) for t in taus], axis=1)
    return y[N + 1:], y


@pytest.mark.parametrize("p, alpha, g, tmax, N", [
    (2, 3.0, 0.0, 1.0, 200),    # outside the band: bounded energy
    (2, 3.0, 1.5, 1.0, 200),    # with the car-acceleration coupling (Duhamel + Volterra)
    (2, 1.0, 1.5, 0.3, 200),    # inside the band, while the truncation still holds the solution
    (3, 1.0, 0.0, 0.15, 200),
])
def test_runtime_matches_an_independent_galerkin_integration(p, alpha, g, tmax, N):
    # delta from alpha_p = (4 delta + p pi mu)/(2 p pi beta) with beta = mu = 1
    values = {"beta": 1.0, "mu": 1.0, "delta": (2 * p * np.pi * alpha - p * np.pi) / 4, "gamma": g}
    chain, eqs, sub = _numbers(p, values)
    a0 = np.array([1.0, 0.5 - 0.2j, 0.0, 0.3j])
    taus = np.linspace(0.0, tmax, 4)
    got = chain.coefficients(taus, a0, 30)[:30]
    ref, full = _galerkin(p, eqs, sub, a0, taus, N)
    tail = max(np.max(np.abs(full[:5])), np.max(np.abs(full[-5:])))     # k = -N..-N+4, N-4..N
    assert tail < 1e-10, tail                                          # the truncation holds the solution
    assert np.max(np.abs(got - ref[:30])) < 1e-9, np.max(np.abs(got - ref[:30]))


def test_evaluator_sweep_outside_the_band():
    """The shipped evaluator against the full PDE at alpha_2 = 3, mode 1 (a live subset of the check case
    "outside the band, mode 1"; inside the band: the stored references below)."""
    import generated.vertical_string_harmonic_2pi as mod
    from derivations import vertical_string_harmonic_2pi as spec

    eps = (0.04, 0.02)
    opts = dict(dict(spec.problem.check_cases)["outside the band, mode 1"])
    errs = [spec.problem.sample(mod, e, **opts, tmax=1.0, nt=121).error for e in eps]
    slope = np.polyfit(np.log(eps), np.log(errs), 1)[0]
    assert 0.8 <= slope <= 1.2, (errs, slope)


# --- inside the band (alpha_2 = 1): the check cases on the evaluator's own horizon, stored references ---

BAND_REFERENCE = Path(__file__).parent / "data" / "harmonic_2pi_band_references.npz"
"""The full-PDE solutions of the in-band check cases of vertical_string_harmonic_2pi (``check_cases`` with
``tmax="validity"``) on the check's grid, every eps of ``check_eps``: ``python benchmarks/string_fixtures.py
band`` rebuilds it (about half a minute)."""


def band_cases():
    """``(label, options, T)`` of the in-band check cases, T derived from the evaluator's validity_time."""
    import generated.vertical_string_harmonic_2pi as mod
    from derivations import vertical_string_harmonic_2pi as spec
    from perturb.verify import validity_tmax

    eps = spec.problem.check_eps
    return [(label, opts, validity_tmax(spec.problem, mod, eps, opts))
            for label, opts in spec.problem.check_cases if opts.get("tmax") == "validity"]


def band_grid(T: float, eps: float, nt: int = 241, nxi: int = 17):
    """The sample grid of ``perturb.continuum.check.sample`` (its defaults nt = 241, nxi = 17)."""
    return np.linspace(0.0, T / eps, nt), np.linspace(0.0, 1.0, nxi)


def band_reference(opts: dict, T: float, eps: float):
    """The full-PDE solve of ``check.sample`` for one case and eps (its tolerance default, 1e-5)."""
    from derivations import vertical_string_harmonic_2pi as spec
    from perturb.continuum.check import reference_damping, reference_problem
    from perturb.numerics.string import solve_string

    length, rate, tension = reference_problem(spec.problem, opts["params"], eps)
    t, xi = band_grid(T, eps)
    ref = solve_string(length, rate, tension, opts["a"], opts["b"], t, xi, tol=1e-5,
                       damping=reference_damping(spec.problem, opts["params"], eps))
    return t, xi, length(t), ref


def _band_key(label: str, eps: float) -> str:
    return f"{label}|{eps:g}"


def write_band_references() -> Path:
    """Solve every in-band case and eps and store the solutions (benchmarks/string_fixtures.py band)."""
    from derivations import vertical_string_harmonic_2pi as spec

    out = {}
    for label, opts, T in band_cases():
        out[label + "|T"] = np.array(T)
        for eps in spec.problem.check_eps:
            _t, _xi, _length, ref = band_reference(opts, T, eps)
            key = _band_key(label, eps)
            out.update({key + ":u": ref.u, key + ":change": np.array(ref.change)})
            print(f"{key}: T = {T:.6g}, n={ref.n}, change {ref.change:.1e}", flush=True)
    np.savez_compressed(BAND_REFERENCE, **out)
    return BAND_REFERENCE


def test_in_band_horizon_is_the_chains_spreading_time():
    """validity_time inside the band: a fixed slow-time interval, e^{2 lam tau} <= 3 (SPREAD_MODES), with
    lam = (p pi beta/2) sqrt(1 - alpha^2/4) (the textbook rate of the circle flow), the same tau for every
    eps (a horizon growing with log(1/eps) let the error at its end stay O(1)); 1/eps outside; u warns past
    it; no warning from numpy at the band's edge.  And the reason, measured: the energy-weighted mean mode
    number of the exact chain grows like e^{2 lam tau}."""
    import warnings

    import generated.vertical_string_harmonic_2pi as mod
    from perturb.verify import validity_tmax

    lam = np.pi * np.sqrt(1 - 1 / 4)                         # p = 2, beta = 1, alpha_2 = 1
    for eps in (0.2, 0.04, 0.005):
        T = eps * mod.validity_time(eps=eps, beta=1.0, mu=1.0, delta=np.pi / 2)
        assert abs(T - np.log(3.0) / (2 * lam)) < 1e-12, T
    assert abs(0.04 * mod.validity_time(eps=0.04, beta=1.0, mu=1.0, delta=5 * np.pi / 2) - 1.0) < 1e-15
    with warnings.catch_warnings():                      # the band's edge alpha_2 = 2 (delta = 3 pi/2): lam = 0
        warnings.simplefilter("error")
        assert abs(0.04 * mod.validity_time(eps=0.04, beta=1.0, mu=1.0, delta=1.5 * np.pi) - 1.0) < 1e-12
    with pytest.warns(mod.ValidityWarning, match="leaves the validity interval"):
        mod.u(0.5, 0.3 / 0.04, eps=0.04, beta=1.0, mu=1.0, delta=np.pi / 2, a=[1.0], b=[0.0])
    tau = np.array([0.5, 1.0])
    A = mod.amplitudes(tau, eps=0.01, beta=1.0, mu=1.0, delta=np.pi / 2, a=[1.0], b=[0.0])
    k = np.arange(1, A.shape[0] + 1)[:, None]
    E = k**2 * np.abs(A) ** 2
    k_mean = (k * E).sum(0) / E.sum(0)
    rate = np.log(k_mean[1] / k_mean[0]) / (tau[1] - tau[0])
    assert abs(rate / (2 * lam) - 1) < 0.05, (k_mean, rate, 2 * lam)
    from derivations import vertical_string_harmonic_2pi as spec
    T = validity_tmax(spec.problem, mod, (0.2, 0.1, 0.005), {"params": {"beta": 1.0, "mu": 1.0, "delta": np.pi / 2}})
    assert abs(T - np.log(3.0) / (2 * lam)) < 1e-12


def test_in_band_sweeps_on_the_horizon_against_stored_references():
    """The in-band check cases (mode 1 and multi-mode, alpha_2 = 1, t <= T/eps with T the evaluator's own
    horizon at the largest eps) against the stored full-PDE solves: slope in [0.8, 1.2], every reference
    converged (change < 0.1 x error); the stored T is the one derived now, and the eps = 0.04 solve of the
    multi-mode case is recomputed live and agrees with the stored one."""
    import generated.vertical_string_harmonic_2pi as mod
    from derivations import vertical_string_harmonic_2pi as spec
    from perturb.verify import REF_FACTOR, fit_slope

    data = np.load(BAND_REFERENCE)
    eps_values = spec.problem.check_eps
    cases = band_cases()
    assert [c[0] for c in cases] == ["inside the band, mode 1", "inside the band, multi-mode"]
    for label, opts, T in cases:
        rebuild = "stored references are of another horizon: python benchmarks/string_fixtures.py band"
        assert abs(float(data[label + "|T"]) - T) < 1e-12, (rebuild, T)
        errs = []
        for eps in eps_values:
            key = _band_key(label, eps)
            t, xi = band_grid(T, eps)
            length = 1 + eps * opts["params"]["beta"] * np.sin((2 * np.pi + eps * opts["params"]["delta"]) * t)
            approx = mod.u(xi[None, :] * length[:, None], t[:, None], eps=eps, a=opts["a"], b=opts["b"],
                           **opts["params"])
            errs.append(float(np.max(np.abs(approx - data[key + ":u"]))))
            assert float(data[key + ":change"]) < REF_FACTOR * errs[-1], (key, errs[-1])
        slope, _ = fit_slope(eps_values, errs)
        assert 0.8 <= slope <= 1.2, (label, errs, slope)
    label, opts, T = cases[1]
    t, _xi, length, ref = band_reference(opts, T, 0.04)
    assert np.allclose(length, 1 + 0.04 * np.sin((2 * np.pi + 0.04 * np.pi / 2) * t), rtol=0, atol=1e-14)
    assert np.max(np.abs(ref.u - data[_band_key(label, 0.04) + ":u"])) < 1e-12


def test_evaluator_refuses_and_names_the_band():
    import generated.vertical_string_harmonic_2pi as mod
    assert mod.RESONANCES.startswith("mode k is forced secularly")
    assert abs(mod.alpha(1.0, 1.0, np.pi / 2) - 1.0) < 1e-12
    with pytest.raises(ValueError, match="beta must be >= 0"):
        mod.u(0.5, 1.0, eps=0.01, beta=-1.0, mu=1.0, delta=0.0, a=[1.0], b=[0.0])
    # the conjugate relation: A_1 of mode-1 data changes at once through the parametric coupling
    A0 = mod.amplitudes(np.array([0.0, 0.1]), eps=0.01, beta=1.0, mu=1.0, delta=0.0, a=[1.0], b=[0.0])
    assert A0.shape[0] > 3 and abs(A0[0, 0] - 0.5) < 1e-15 and abs(A0[2, 1]) > 1e-3


def test_stored_record_holds_every_check_case():
    """`perturb check vertical_string_harmonic_2pi --record` stores the further check cases in the record
    (label, tmax, slope, rows), read back byte-identically; the in-band cases ran on the derived horizon."""
    from derivations import vertical_string_harmonic_2pi as spec
    from perturb.verify import Record, load_record, record_path

    root = Path(__file__).resolve().parents[1]
    rec = load_record("vertical_string_harmonic_2pi", root)
    text = record_path("vertical_string_harmonic_2pi", root).read_text(encoding="utf-8")
    assert Record.from_json(text) == rec and rec.to_json() == text
    assert [c.label for c in rec.cases] == [label for label, _ in spec.problem.check_cases]
    horizon = {label: T for label, _, T in band_cases()}
    for case in rec.cases:
        assert case.ok and 0.8 <= case.slope <= 1.2 and all(r.converged for r in case.rows), case
        assert case.eps == tuple(spec.problem.check_eps)
        if case.label in horizon:
            assert abs(case.tmax - horizon[case.label]) < 1e-6 * horizon[case.label], (case.tmax, horizon)
    assert rec.ok and not rec.failures


def test_check_cases_run_as_sweeps_of_their_own():
    """verify.check runs a spec's check_cases after its own sweep (generic: a stand-in problem): each case
    has its own table and verdict, tmax="validity" becomes min over eps of eps * validity_time, and a
    failing case fails the check, named by its label."""
    import io
    import types

    from perturb.verify import Sample, check, record_from_sweep

    seen = []

    class Problem:
        check_eps = (0.04, 0.02, 0.01)
        check_cases = (("good", {"slope": 1.0, "tmax": "validity"}), ("bad", {"slope": 0.5, "tmax": 0.5}))

        def expected_slope(self, order):
            return 1.0

        def sample(self, module, eps, order=None, slope=1.0, tmax=1.0):
            seen.append((eps, tmax))
            return Sample(eps=eps, error=3.0 * eps**slope, ref_change=0.0, resolution="exact", seconds=0.0)

    module = types.SimpleNamespace(PARAMETERS={}, validity_time=lambda eps: 0.2 / eps - 1.0)
    out = io.StringIO()
    sweep = check(Problem(), module, progress=False, out=out)
    T = min(e * (0.2 / e - 1.0) for e in Problem.check_eps)               # 0.16, at eps = 0.04
    assert [(label, tmax) for label, tmax, _ in sweep.cases] == [("good", T), ("bad", 0.5)]
    assert {tm for e, tm in seen[3:6]} == {T} and {tm for e, tm in seen[6:]} == {0.5}
    assert sweep.cases[0][2].ok and not sweep.cases[1][2].ok and not sweep.ok
    assert any(f.startswith("[bad] fitted slope 0.500") for f in sweep.failures)
    assert "[good], t <= 0.16/eps" in out.getvalue()
    rec = record_from_sweep(sweep, name="stand_in", sha256="0" * 64, order=1)
    assert [(c.label, c.ok) for c in rec.cases] == [("good", True), ("bad", False)] and not rec.ok
    assert abs(rec.cases[0].tmax - T) < 1e-6 and rec.cases[1].tmax == 0.5
    assert any(f.startswith("[bad] fitted slope") for f in rec.failures)
