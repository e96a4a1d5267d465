"""The harmonic string (case ii) to O(eps^2): the second-order chain for symbolic k, against the full PDE.

perturb.continuum.second_order_chain derives w_1 per source mode and shift, and the O(eps^2) solvability at
the harmonic z^k (stencil k-2..k+2, row 1 with conj(A_1)); its verification evaluator solves the
reconstituted chain by exp(tau G) outside the band.
"""

import importlib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from perturb.continuum.second_order_chain import STENCIL, evaluator
from perturb.errors import UnsupportedError
from perturb.numerics.string import paper_case_ii, solve_string

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def harmonic():
    """The shared spec (tests/conftest.py) and its order-2 record, memoised where resolve_order keeps it."""
    from perturb.continuum import second_order

    spec = importlib.import_module("derivations.vertical_string_harmonic").problem
    return spec, spec._memoised("second_order", lambda: second_order.derive(spec))


REFERENCE = ROOT / "tests" / "data" / "harmonic_second_order_reference.json"

#: the eps-sweeps of case (ii) outside the band (alpha = 3: delta = (2 pi beta alpha - pi mu)/4 = 5 pi/4), on
#: the grid of problem.sample; full-PDE solves at tol 1e-7 stored in HARMONIC2_REFERENCE
#: (python benchmarks/string_fixtures.py harmonic2, about 20 s)
HARMONIC2_SWEEPS = {
    "alpha3-mode1": {"params": {"beta": 1.0, "mu": 1.0, "delta": 5 * np.pi / 4, "gamma": 0.0}, "a": [1.0],
                     "b": [0.0], "eps": [0.04, 0.02, 0.01, 0.005], "tol": 1e-7},
    "alpha3-multimode": {"params": {"beta": 1.0, "mu": 1.0, "delta": 5 * np.pi / 4, "gamma": 0.0},
                         "a": [1.0, 0.5], "b": [0.0, 0.0, 2.0], "eps": [0.04, 0.02, 0.01, 0.005], "tol": 1e-7},
}
HARMONIC2_GRID = {"nt": 241, "nxi": 17}
HARMONIC2_REFERENCE = ROOT / "tests" / "data" / "harmonic2_sweep_references.npz"


def _harmonic2_description() -> str:
    import json
    return json.dumps({"cases": HARMONIC2_SWEEPS, "grid": HARMONIC2_GRID}, sort_keys=True)


def solve_harmonic2(case: str, eps: float):
    """The full-PDE solve of one sweep point, live: ``(t, xi, l(t), StringSolution)``."""
    c = HARMONIC2_SWEEPS[case]
    t = np.linspace(0.0, 1.0 / eps, HARMONIC2_GRID["nt"])
    xi = np.linspace(0.0, 1.0, HARMONIC2_GRID["nxi"])
    L, Ld, P = paper_case_ii(eps, **c["params"])
    return t, xi, L(t), solve_string(L, Ld, P, c["a"], c["b"], t, xi, tol=c["tol"])


def write_harmonic2_references() -> Path:
    """Solve every point of HARMONIC2_SWEEPS and store it (benchmarks/string_fixtures.py harmonic2)."""
    out = {"cases": np.array(_harmonic2_description())}
    for case, c in HARMONIC2_SWEEPS.items():
        for eps in c["eps"]:
            _t, _xi, length, ref = solve_harmonic2(case, eps)
            key = f"{case}@{eps!r}"
            out.update({key + ":u": ref.u, key + ":length": length, key + ":change": np.array(ref.change),
                        key + ":n": np.array(ref.n)})
            print(f"{key}: n={ref.n}, change {ref.change:.1e}", flush=True)
    np.savez_compressed(HARMONIC2_REFERENCE, **out)
    return HARMONIC2_REFERENCE


def harmonic2_reference(case: str, eps: float) -> dict:
    """The stored solve: ``t``, ``xi``, ``length``, ``u`` (nt x nxi), ``change``; refused when stale."""
    data = dict(np.load(HARMONIC2_REFERENCE))
    assert str(data["cases"]) == _harmonic2_description(), \
        "tests/data/harmonic2_sweep_references.npz is stale: run python benchmarks/string_fixtures.py harmonic2"
    key = f"{case}@{eps!r}"
    return {"t": np.linspace(0.0, 1.0 / eps, HARMONIC2_GRID["nt"]), "xi": np.linspace(0.0, 1.0, HARMONIC2_GRID["nxi"]),
            "length": data[key + ":length"], "u": data[key + ":u"], "change": float(data[key + ":change"])}


def test_stored_references_are_the_live_solves():
    """Two stored points recomputed live (the description of every case is checked on each load)."""
    for case, eps in (("alpha3-mode1", 0.04), ("alpha3-multimode", 0.02)):
        ref = harmonic2_reference(case, eps)
        _t, _xi, length, live = solve_harmonic2(case, eps)
        assert np.allclose(length, ref["length"], rtol=0, atol=1e-14)
        assert np.max(np.abs(live.u - ref["u"])) <= 1e-12


def test_records_are_the_stored_derivation(harmonic):
    """The chain's records equal those of the derivation before its representation changed (slow phases as
    powers of zeta, sums in a polynomial ring; tests/data/harmonic_second_order_reference.json, srepr of
    the prototype's results of 2026-12-17): c_s(k), row 1, the conjugate coefficients, the first-order
    chain, P_{k,s}, P_{1,-1} and the velocity operator, each identical as an expression."""
    import json

    _, h = harmonic
    ref = json.loads(REFERENCE.read_text())
    load = lambda text: eval(text, vars(sp))  # the srepr text of SymPy objects
    assert h.k == load(ref["k"]) and h.delta == load(ref["delta"])
    assert tuple(h.chain1) == tuple(load(e) for e in ref["chain1"])
    for name in ("c2", "c2_row1", "c2_conj", "P"):
        got = getattr(h, name)
        assert sorted(map(str, got)) == sorted(ref[name])
        for s, e in got.items():
            assert e == load(ref[name][str(s)]), (name, s)
    assert h.P_edge == load(ref["P_edge"])
    assert h.velocity == load(ref["velocity"])


def _vals(alpha, beta=1.0, mu=1.0):
    return {"beta": beta, "mu": mu, "delta": (2 * np.pi * beta * alpha - np.pi * mu) / 4, "gamma": 0.0}


def test_first_order_chain_is_the_first_order_engine_s(harmonic):
    import generated.vertical_string_harmonic as gen
    _, h = harmonic
    k = h.k
    names = {s.name: s for s in (h.chain1[0].free_symbols | h.chain1[2].free_symbols | {h.delta})}
    tau = h.orders_eq.scales.tau
    loc = {**names, "k": k, "tau": tau, "I": sp.I, "pi": sp.pi}
    p, q, r = (sp.sympify(e, locals=loc) for e in (gen.CHAIN_P, gen.CHAIN_Q, gen.CHAIN_R))
    assert sp.simplify(p - h.chain1[0] * sp.exp(-sp.I * h.delta * tau)) == 0
    assert sp.simplify(q - h.chain1[1] * sp.exp(sp.I * h.delta * tau)) == 0
    assert sp.simplify(r - h.chain1[2]) == 0


def test_w1_parts_solve_their_two_point_problems(harmonic):
    _, h = harmonic
    xi, k = h.orders_eq.xi, h.k
    for s, P in h.P.items():
        for kk in (1, 2, 5) if s >= 0 else (2, 5):
            Pk = P.subs(k, kk)
            Pk = Pk.subs({sym: 0.7 for sym in Pk.free_symbols - {xi}})
            assert abs(complex(Pk.subs(xi, 0))) < 1e-12 and abs(complex(Pk.subs(xi, 1))) < 1e-12
    assert sp.simplify(h.P_edge.subs(xi, 0)) == 0 and sp.simplify(h.P_edge.subs(xi, 1)) == 0


def test_second_order_stencil_and_hand_checks(harmonic):
    """Stencil k-2..k+2; the symbolic row at k = 1 is the integer row 1 (which adds conj(A_1) only);
    with beta = gamma = 0 the diagonal is the linear string's c_2 at v = 0, l = 1 (derived in wave 10):
    -i (6 pi^2 k^2 + 3) mu^2 / (96 pi k); c_{-2} vanishes at k = 2 (no mode 0)."""
    _, h = harmonic
    k = h.k
    assert sorted(h.c2) == list(STENCIL)
    beta, mu, gamma = (next(s for s in h.c2[0].free_symbols if s.name == n) for n in ("beta", "mu", "gamma"))
    for s in (0, 1, 2):
        assert sp.simplify(h.c2[s].subs(k, 1) - h.c2_row1[s]) == 0
    assert h.c2_conj[0] != 0
    lin = -sp.I * (6 * sp.pi**2 * k**2 + 3) * mu**2 / (96 * sp.pi * k)
    assert sp.simplify(h.c2[0].subs({beta: 0, gamma: 0}) - lin) == 0
    assert h.c2[-2].subs(k, 2) == 0
    for s in STENCIL:
        assert not h.c2[s].has(h.orders_eq.scales.tau)


def test_band_is_refused_by_name(harmonic):
    spec, h = harmonic
    with pytest.raises(UnsupportedError, match="inside the band"):
        evaluator(spec, h, _vals(1.0), [1.0], [0.0])


def _sweep(spec, h, case, E):
    """Both orders of the verification evaluator (64 modes) against the stored full-PDE solves."""
    c = HARMONIC2_SWEEPS[case]
    u = evaluator(spec, h, c["params"], c["a"], c["b"], modes=64)
    errs = {1: [], 2: []}
    for eps in E:
        ref = harmonic2_reference(case, eps)
        x = ref["xi"][None, :] * ref["length"][:, None]
        for o in (1, 2):
            errs[o].append(float(np.max(np.abs(u(x, ref["t"][:, None], eps, order=o) - ref["u"]))))
    return {o: (np.polyfit(np.log(E), np.log(errs[o]), 1)[0], errs[o]) for o in (1, 2)}


def test_eps_sweep_outside_the_band_mode_one(harmonic):
    spec, h = harmonic
    out = _sweep(spec, h, "alpha3-mode1", [0.04, 0.02, 0.01])
    assert 0.9 <= out[1][0] <= 1.2
    assert out[2][0] >= 1.8
    assert out[2][1][2] <= out[1][1][2] / 4


def test_eps_sweep_outside_the_band_multimode(harmonic):
    spec, h = harmonic
    out = _sweep(spec, h, "alpha3-multimode", [0.04, 0.02, 0.01])
    assert out[2][0] >= 1.8
    assert out[2][1][2] <= out[1][1][2] / 4
