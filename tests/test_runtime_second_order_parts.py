"""The order-2 string field summed by parts (runtime ``SecondOrderField._by_parts``) equals the
point-by-point sum of the printed ``P_1`` and free-wave expressions, on tensor grids and scattered
points, and the IR's split (``perturb.ir.field.trig_parts``) is exact or refused."""

import sys

import numpy as np
import pytest
import sympy as sp

from perturb.ir.field import TABLE_COS, TABLE_SIN, trig_parts, trig_tables


def test_trig_parts_splits_polynomial_times_trig_and_refuses_other_forms():
    xi, k, tau, mu = sp.symbols("xi k tau mu")
    e = sp.pi * k * mu * xi**2 * sp.cos(sp.pi * k * xi) / 4 - sp.I * mu / 2 + tau * sp.sin(sp.pi * k * xi) / k
    parts, w = trig_parts(e, xi, k)
    assert w == sp.pi
    assert dict(parts) == {(0, "1"): -sp.I * mu / 2, (0, "sin"): tau / k, (2, "cos"): sp.pi * k * mu / 4}
    assert trig_parts(sp.sin(sp.pi * k * xi) ** 2, xi, k) is None                   # a power of a sine
    assert trig_parts(sp.sin(sp.pi * k * xi) + sp.cos(2 * sp.pi * k * xi), xi, k) is None  # two arguments
    assert trig_parts(sp.exp(xi) * sp.sin(sp.pi * k * xi), xi, k) is None          # not polynomial in xi
    assert trig_parts(sp.sin(sp.pi * k * xi) / xi, xi, k) is None                  # negative power


def test_trig_tables_expand_the_shifted_harmonics_and_refuse_other_forms():
    """``sin/cos(w k xi + b xi)`` by the addition theorem in the tables S = sin(w k xi), C = cos(w k xi): the
    harmonic string's shifted harmonics (k -+ 1) pi xi come out in S, C times functions of xi alone, equal to
    the original at random points; other arguments are refused."""
    xi, k, beta, gamma = sp.symbols("xi k beta gamma", real=True)
    e = (beta * k * xi * sp.cos(sp.pi * k * xi - sp.pi * xi) - gamma * k**2 * sp.sin(sp.pi * k * xi) / (4 * k + 2)
         + sp.sin(sp.pi * xi + sp.pi * k * xi) * xi**2 + sp.cos(sp.pi * xi))
    (out,), w = trig_tables((e,), xi, k)
    assert w == sp.pi
    assert not any(t.has(k) for t in out.atoms(sp.sin, sp.cos))          # only sin/cos of multiples of xi
    back = out.subs({TABLE_SIN: sp.sin(sp.pi * k * xi), TABLE_COS: sp.cos(sp.pi * k * xi)})
    rng = np.random.default_rng(3)
    for _ in range(5):
        pt = {xi: sp.Rational(int(rng.integers(1, 99)), 100), k: int(rng.integers(1, 40)),
              beta: sp.Rational(int(rng.integers(-50, 50)), 17), gamma: sp.Rational(int(rng.integers(-50, 50)), 19)}
        assert abs(complex(sp.N((e - back).subs(pt), 30))) < 1e-20
    assert trig_tables((sp.sin(sp.pi * k * xi) + sp.cos(2 * sp.pi * k * xi),), xi, k) is None  # two multiples of k
    assert trig_tables((sp.sin(sp.pi * k * xi**2),), xi, k) is None                          # not linear in xi
    assert trig_tables((sp.sin(sp.pi * k * xi + k),), xi, k) is None                         # a k term outside k xi
    assert trig_tables((sp.sin(sp.pi * k),), xi, k) is None                                  # no xi
    assert trig_tables((xi**2 + 1,), xi, k) is None                                          # nothing to tabulate
    for other in (sp.tan(sp.pi * k * xi), sp.sinh(sp.pi * k * xi), sp.exp(k * xi), xi**k):  # other functions of k xi
        assert trig_tables((other + sp.sin(sp.pi * k * xi),), xi, k) is None


@pytest.fixture(scope="module")
def second():
    import generated.vertical_string_linear as m

    assert m._u_second.parts is not None, "the linear string's w_1 is not split by parts: run perturb regen"
    return m._u_second


DATA = [(1 / np.arange(1, 33) ** 2, np.zeros(32)), ([1.0, 0.0, 0.4], [0.0, 1.0]), ([0, 0, 0, 0.3], [0.2])]


@pytest.mark.parametrize("a, b", DATA)
@pytest.mark.parametrize("v", [1.0, -0.25])
def test_by_parts_equals_the_pointwise_sum(second, a, b, v):
    eps, p = 0.02, {"v": v, "mu": 0.8, "l0": 0.5}
    xi = np.linspace(0.0, 1.0, 97)
    t = np.linspace(0.0, 1 / eps, 61)
    X = xi[None, :] * (0.5 + eps * v * t)[:, None]
    T = np.broadcast_to(t[:, None], X.shape)
    rng = np.random.default_rng(3)
    ts = rng.uniform(0, 1 / eps, 500)
    xs = rng.uniform(0, 1, 500) * (0.5 + eps * v * ts)
    parts = second.parts
    try:
        fast = [second(X, T, eps, p, a, b, None, X.shape), second(xs, ts, eps, p, a, b, None, xs.shape)]
        second.parts = None
        slow = [second(X, T, eps, p, a, b, None, X.shape), second(xs, ts, eps, p, a, b, None, xs.shape)]
    finally:
        second.parts = parts
    for f, s in zip(fast, slow):
        assert np.max(np.abs(s)) > 1e-3                       # a field that is not trivially zero
        assert np.max(np.abs(f - s)) <= 1e-12 * np.max(np.abs(s))


def test_phi_table_interpolates_within_its_bound():
    """PhiTable: Phi(z) = sgn(z) g(|z|) + i(|z|), 2-periodic, by cubic Hermite on Q cells whose nodes include the
    kinks z = 0, +-1: against the exact function at random points, at the nodes and kinks and beyond [-1, 1]
    (periodicity), within h^4/384 max|Phi''''| (that bound computed here from the fourth derivatives on a fine
    grid), and the bound is met with a margin that is not vacuous."""
    from perturb.runtime.field import PhiTable

    s_ = sp.Symbol("s")
    g = s_ * (1 - s_) * sp.sin(3 * sp.pi * s_) + sp.Rational(3, 10) * sp.sin(7 * sp.pi * s_)
    i = s_**2 * sp.cos(5 * sp.pi * s_) + sp.Rational(1, 10)
    fs = [sp.lambdify(s_, e, "numpy") for e in (g, g.diff(s_), i, i.diff(s_))]
    d4 = [sp.lambdify(s_, e.diff(s_, 4), "numpy") for e in (g, i)]
    grid = np.linspace(0, 1, 20001)
    bound4 = 1.01 * (np.max(np.abs(d4[0](grid))) + np.max(np.abs(d4[1](grid))))
    table = PhiTable(lambda s: [f(s) + 0 * s for f in fs], 4096, bound4)

    def exact(z):
        w = np.mod(z + 1.0, 2.0) - 1.0
        return np.sign(w) * fs[0](np.abs(w)) + fs[2](np.abs(w))

    rng = np.random.default_rng(11)
    z = np.concatenate([rng.uniform(-3, 3, 20000), np.linspace(-1, 1, 4097)[1:-1], [0.0, 1e-300, -1e-300, 2.0 - 1e-15]])
    err = np.max(np.abs(table(z) - exact(z)))
    assert err <= table.bound, (err, table.bound)
    assert table.bound < 1e-9 and err > 1e-3 * table.bound


def test_phi_table_gives_the_exact_series_and_falls_back_past_its_cells(second, monkeypatch):
    """The linear string's free waves from the table (the default) equal the exact series (the table off: more
    cells than PHI_CELLS_MAX would be needed) to 1e-12, and the table's bound is recorded (free_bound)."""
    import perturb.runtime.field as F

    eps, p = 0.02, {"v": 1.0, "mu": 0.8, "l0": 0.5}
    a, b = 1 / np.arange(1, 33) ** 2, np.zeros(32)
    xi = np.linspace(0.0, 1.0, 97)
    t = np.linspace(0.0, 1 / eps, 61)
    X = xi[None, :] * (0.5 + eps * t)[:, None]
    T = np.broadcast_to(t[:, None], X.shape)
    fast = second(X, T, eps, p, a, b, None, X.shape)
    assert 0 < second.free_bound < 1e-9
    monkeypatch.setattr(sys.modules[type(second).__module__], "PHI_CELLS_MAX", 512)
    exact = second(X, T, eps, p, a, b, None, X.shape)
    assert second.free_bound == 0.0
    assert np.max(np.abs(fast - exact)) <= 1e-12 * np.max(np.abs(exact))
    assert F.PHI_CELLS_MAX >= 1 << 15
