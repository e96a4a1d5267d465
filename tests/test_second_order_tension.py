r"""The car-acceleration tension at second order (issue 10): the engine's gamma terms of mode 1.

The second-order chain of the harmonic string (:func:`perturb.continuum.second_order_chain.derive`) gives row 1
``dB_1/dtau = ... + c_0(1) A_1 + c_conj e^{2 i delta tau} conj(A_1)``; restricted to mode 1 and its conjugate
(gauge ``A_1 = e^{i delta tau} C``) the reconstituted amplitude obeys

    C' = (r_1 - i delta + eps c_0(1)) C + eps c_conj conj(C),

whose growth ``sqrt(eps^2 |c_conj|^2 - (delta - Im(r_1 + eps c_0))^2)`` per unit tau (``r_1 + eps c_0`` imaginary) is
the second Mathieu tongue at ``Omega = omega_1``.  Checked here against

* the textbook: with ``beta = mu = 0`` mode 1 obeys ``x'' + pi^2 (1 + h sin Omega t) x = 0`` (``h = eps gamma``),
  a Mathieu equation ``x_ss + (a - 2 q cos 2s) x = 0`` with ``a = 4 pi^2/Omega^2``, ``q = 2 pi^2 h/Omega^2``, whose
  second tongue lies between the classical transition curves ``a = 4 - q^2/12`` and ``a = 4 + 5 q^2/12`` (e.g. the
  chapter on parametrically excited systems of Nayfeh & Mook, *Nonlinear Oscillations*): ``eps delta`` in
  ``[-5 pi h^2/24, pi h^2/24]`` to leading order;
* the full PDE with the EXACT tension (``b_a = beta_d``), in the ordering where it fits the engine's: length
  amplitude ``B = eps^2 b2``, i.e. ``beta = eps b2``, ``gamma = b2 Omega^2/mu``: the Floquet exponent of mode 1 from
  an independent sine-Galerkin monodromy of the PDE (``benchmarks/second_order_tension.py::floquet_growth``), at
  the tongue's centre for three eps, against the chain's growth; their relative difference falls like eps.
  The first-order chain has no gamma and no growth there.
"""

import importlib
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]


def _load(path: Path, name: str):
    s = importlib.util.spec_from_file_location(name, path)
    m = importlib.util.module_from_spec(s)
    s.loader.exec_module(m)
    return m


@pytest.fixture(scope="module")
def records():
    """The harmonic string's O(eps^2) records, memoised on the session's shared spec (tests/conftest.py)
    under the key tests/test_second_order_harmonic.py uses, so the suite derives them once."""
    from perturb.continuum import second_order

    spec = importlib.import_module("derivations.vertical_string_harmonic").problem
    return spec._memoised("second_order", lambda: second_order.derive(spec))


@pytest.fixture(scope="module")
def tension():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        return _load(ROOT / "benchmarks" / "second_order_tension.py", "_h4_second_order_tension")
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))


def _sym(h, name):
    return next(s for e in (*h.c2_row1.values(), *h.c2_conj.values()) for s in e.free_symbols if s.name == name)


def test_row_1_gamma_terms_are_the_second_mathieu_tongue(records):
    h = records
    beta, mu, gamma = (_sym(h, n) for n in ("beta", "mu", "gamma"))
    eps = sp.Symbol("epsilon", positive=True)
    zero = {beta: 0, mu: 0}
    c0 = sp.expand(h.c2_row1[0].subs(zero))
    cc = sp.expand(h.c2_conj[0].subs(zero))
    r1 = sp.expand(h.chain1[2].subs(h.k, 1).subs(zero))
    assert r1 == 0 and sp.re(c0) == 0
    # tongue edges of the restricted chain: delta = eps (Im c_0 -+ |c_conj|), i.e. eps delta = eps^2 (...)
    lo = eps**2 * (sp.im(c0) - sp.Abs(cc))
    hi = eps**2 * (sp.im(c0) + sp.Abs(cc))
    hh = eps * gamma
    assert sp.simplify(lo + 5 * sp.pi * hh**2 / 24) == 0
    assert sp.simplify(hi - sp.pi * hh**2 / 24) == 0
    # the same edges from the textbook curves a = 4 - q^2/12, 4 + 5 q^2/12 (a = 4 pi^2/Omega^2, q = 2 pi^2 h/Omega^2)
    x = sp.Symbol("x")      # eps delta
    a = 4 * sp.pi**2 / (sp.pi + x) ** 2
    q = 2 * sp.pi**2 * hh / (sp.pi + x) ** 2
    for curve, edge in ((a - 4 + q**2 / 12, hi), (a - 4 - 5 * q**2 / 12, lo)):
        # leading order in h: x = c h^2 + O(h^4), from the linear term of the curve in x
        c1 = sp.diff(curve, x).subs(x, 0)
        lead = sp.expand(-curve.subs(x, 0) / c1)
        assert sp.simplify(sp.limit(lead / hh**2, eps, 0) - edge / hh**2) == 0


def test_tongue_growth_against_the_full_pde_floquet_exponent(records, tension):
    """Exact tension, b2 = 1, mu = 1 (gamma ~ pi^2: the tongue dominates the band coupling beta = eps b2)."""
    b2, mu = 1.0, 1.0
    E = (0.02, 0.01, 0.005)
    rel, pde = [], []
    for eps in E:
        d = -np.pi * mu / 4
        for _ in range(3):       # the chain's tongue centre: Im(r_1 + eps c_0(1)) = delta, gamma at that delta
            nb = tension.Records(records, tension.exact_values(eps, b2, mu, d))
            d = float((complex(nb.r(1.0)) + eps * nb.row1[0]).imag)
        v = tension.exact_values(eps, b2, mu, d)
        nb = tension.Records(records, v)
        chain = tension.chain_growth(nb, eps, 24)
        first = tension.chain_growth(nb, eps, 24, order=1)      # M_1 alone: the first-order chain
        _, floq = tension.floquet_growth(eps, v["beta"], mu, d, v["gamma"], N=12, steps=1200)
        assert abs(first) < 1e-9 * chain
        rel.append(abs(chain - floq) / floq)
        pde.append(floq / (eps**2 * np.pi * v["gamma"] ** 2 / 8))
    # the PDE's growth is the tongue's, eps^2 pi gamma^2/8 per unit t to leading order (measured 0.989 .. 0.995),
    # and the O(eps^2) chain's growth is right to O(eps^3): relative error 3.9e-3, 2.2e-3, 1.2e-3
    assert all(abs(p - 1) < 0.015 for p in pde) and pde[0] < pde[1] < pde[2]
    assert np.polyfit(np.log(E), np.log(rel), 1)[0] > 0.7
    assert rel[-1] < 2e-3
