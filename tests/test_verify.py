"""Tests of the verification harness itself: it must pass good sweeps and FAIL bad ones."""

from __future__ import annotations

import io

import numpy as np
import pytest

from perturb.errors import SpecError
from perturb.numerics import ConvergenceError
from perturb.numerics.ode import solve_reference
from perturb.verify import (
    Sample,
    Sweep,
    check,
    fit_slope,
    format_table,
    plot_modal_energy,
    plot_sweep,
    plot_traces,
    run_sweep,
)


def _sample(eps: float, power: float = 1.0, ref_change: float = 1e-12) -> Sample:
    t = np.linspace(0, 1 / eps, 50)
    ref = np.cos(t)
    return Sample(
        eps=eps,
        error=0.3 * eps**power,
        ref_change=ref_change,
        resolution="rtol=1e-11",
        seconds=0.0,
        traces={"t": t, "approx": ref + 0.3 * eps**power, "reference": ref},
    )


def test_fit_slope_recovers_power_law() -> None:
    eps = np.array([0.04, 0.02, 0.01, 0.005])
    slope, intercept = fit_slope(eps, 2.5 * eps**1.7)
    assert slope == pytest.approx(1.7, abs=1e-12)
    assert np.exp(intercept) == pytest.approx(2.5, rel=1e-12)


def test_fit_slope_rejects_zero_error() -> None:
    with pytest.raises(SpecError, match="positive"):
        fit_slope([0.1, 0.05], [1e-3, 0.0])


def test_sweep_passes_first_order() -> None:
    lines: list[str] = []
    sw = run_sweep(_sample, [0.04, 0.02, 0.01, 0.005], expected=1, progress=lines.append)
    assert sw.ok and sw.failures == []
    assert sw.slope == pytest.approx(1.0, abs=1e-9)
    assert sw.band == (0.8, 1.2)
    assert len(lines) == 4 and "4/4" in lines[-1] and "eps=0.005" in lines[-1]


def test_sweep_fails_for_wrong_slope() -> None:
    sw = run_sweep(lambda e: _sample(e, power=0.5), [0.04, 0.02, 0.01, 0.005], expected=1)
    assert not sw.ok
    assert "slope" in sw.failures[0]
    assert "FAIL" in format_table(sw)
    # second order expected but only first order delivered
    assert not run_sweep(_sample, [0.04, 0.02, 0.01], expected=2).ok


def test_sweep_fails_for_unconverged_reference() -> None:
    # slope is perfect, but at the smallest eps the reference changes by more than 0.1 x error
    def fn(e: float) -> Sample:
        return _sample(e, ref_change=1e-3 if e < 0.01 else 1e-12)

    sw = run_sweep(fn, [0.04, 0.02, 0.01, 0.005], expected=1)
    assert sw.slope == pytest.approx(1.0, abs=1e-9)
    assert not sw.ok
    assert any("not converged" in f for f in sw.failures)
    assert "reference not converged" in format_table(sw)


def test_sweep_rejects_bad_input() -> None:
    with pytest.raises(SpecError, match="at least two"):
        run_sweep(_sample, [0.01], expected=1)
    with pytest.raises(TypeError, match="Sample"):
        run_sweep(lambda e: e, [0.02, 0.01], expected=1)  # type: ignore[arg-type,return-value]


def test_table_and_figures(tmp_path) -> None:
    sw = run_sweep(_sample, [0.04, 0.02, 0.01], expected=1)
    table = format_table(sw)
    assert table.splitlines()[0].split()[:3] == ["eps", "error", "error/eps"]
    assert "0.3" in table.splitlines()[2]  # error/eps column = 0.3
    assert "OK" in table.splitlines()[-1]
    for p in (plot_sweep(sw, tmp_path / "s.png"), plot_traces(sw.samples[0], tmp_path / "t.png")):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    tau = np.linspace(0, 2, 30)
    e = np.abs(np.sin(np.outer(tau, np.arange(1, 5))))
    p = plot_modal_energy(
        tau,
        {"exact chain": e, "N = 2": e[:, :2], "full PDE": e[::2], "full PDE:tau": tau[::2]},
        tmp_path / "m.png",
    )
    assert p.stat().st_size > 1000


def test_check_runs_problem_protocol(tmp_path) -> None:
    class Toy:
        check_eps = (0.04, 0.02, 0.01, 0.005)

        def expected_slope(self, order):
            return 1.0 if order in (None, 1) else 2.0

        def sample(self, module, eps, *, order=None, tmax=1.0):
            assert module == "mod" and tmax == 2.0
            return _sample(eps)

    out, err = io.StringIO(), io.StringIO()
    sw = check(
        Toy(), "mod", order=None, outdir=tmp_path, progress=err, name="toy", out=out, tmax=2.0
    )
    assert isinstance(sw, Sweep) and sw.ok
    assert "fitted slope 1.000" in out.getvalue()
    assert err.getvalue().count("\n") == 4
    assert (tmp_path / "toy_sweep.png").exists() and (tmp_path / "toy_traces.png").exists()


def test_ode_reference_is_accurate_and_reports_change() -> None:
    t = np.linspace(0, 50, 501)
    sol = solve_reference(lambda t, y: [y[1], -y[0]], [1.0, 0.0], t)
    exact = np.cos(t)
    assert np.max(np.abs(sol.y[0] - exact)) < 1e-9
    assert 0 < sol.change < 1e-9  # the measured change bounds the true error's size class
    assert sol.y.shape == (2, t.size) and sol.rtol == 1e-11


def test_ode_reference_refuses_loose_tolerance_and_reports_failure() -> None:
    with pytest.raises(SpecError, match="rtol"):
        solve_reference(lambda t, y: -y, [1.0], [0, 1], rtol=1e-6)
    with pytest.raises(ConvergenceError):
        solve_reference(lambda t, y: y**2, [1.0], [0.0, 2.0])  # blows up at t = 1


# --- stored verification records -------------------------------------------------------------------

def _record(tmp_path, sha="a" * 64, order=1):
    from perturb.verify import record_from_sweep

    sweep = run_sweep(_sample, [0.04, 0.02, 0.01], expected=1.0)
    return record_from_sweep(sweep, name="demo", sha256=sha, order=order, tmax=1.0)


def test_record_round_trip_is_byte_identical(tmp_path) -> None:
    from perturb.verify import load_record, record_path, save_record

    rec = _record(tmp_path)
    path = save_record(rec, tmp_path)
    assert path == record_path("demo", tmp_path) == tmp_path / "generated" / "demo_verification.json"
    text = path.read_bytes()
    back = load_record("demo", tmp_path)
    assert back == rec
    save_record(back, tmp_path)
    assert path.read_bytes() == text                 # rewriting gives the same bytes
    assert rec.eps == (0.04, 0.02, 0.01) and rec.ok and rec.order == 1
    np.testing.assert_allclose(rec.errors, [0.012, 0.006, 0.003])
    np.testing.assert_allclose([r.ratio for r in rec.rows], [0.3, 0.3, 0.3])
    assert abs(rec.slope - 1.0) < 1e-6 and rec.band == (0.8, 1.2)
    assert list(tmp_path.joinpath("generated").iterdir()) == [path]   # no temporary file left


def test_record_status_names_missing_stale_and_order(tmp_path) -> None:
    from perturb.verify import current_record, load_record, record_status, save_record

    assert load_record("demo", tmp_path) is None
    assert record_status(None, "a" * 64, 1) == "missing"
    save_record(_record(tmp_path), tmp_path)
    rec = load_record("demo", tmp_path)
    assert record_status(rec, "a" * 64, 1) == "current"
    assert record_status(rec, "b" * 64, 1) == "stale: spec changed"
    assert record_status(rec, "a" * 64, 2) == "stale: order 1, derived order 2"
    assert current_record("demo", tmp_path, "a" * 64, 1) == rec
    assert current_record("demo", tmp_path, "b" * 64, 1) is None


def test_a_broken_record_file_is_refused_by_name(tmp_path) -> None:
    from perturb.verify import load_record

    (tmp_path / "generated").mkdir()
    (tmp_path / "generated" / "demo_verification.json").write_text("{not json")
    with pytest.raises(SpecError, match="demo_verification.json"):
        load_record("demo", tmp_path)


# --- figures that read on their own ------------------------------------------------------------------

@pytest.fixture
def saved(monkeypatch):
    """The matplotlib Figures written by the plotting functions (savefig still writes the file)."""
    from matplotlib.figure import Figure

    figures, real = [], Figure.savefig

    def keep(self, *args, **kwargs):
        figures.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


def test_oscillator_traces_name_the_quantity_and_keep_the_legend_off_the_curves(tmp_path, saved) -> None:
    s = _sample(0.05)
    s = Sample(s.eps, s.error, s.ref_change, s.resolution, s.seconds,
               traces={**s.traces, "labels": ["x"], "params": {"a0": 1.0, "beta0": 0.0}})
    plot_traces(s, tmp_path / "t.png")
    fig = saved[-1]
    ax = fig.axes[0]
    assert ax.get_ylabel() == "$x(t)$" and ax.get_xlabel() == "$t$"
    assert ax.get_legend() is None and len(fig.legends) == 1            # one legend, outside the panels
    title = fig.get_suptitle()
    assert r"$\varepsilon = 0.05$" in title and r"$a_{0} = 1$" in title and r"$\beta_{0} = 0$" in title
    assert "eps" not in title.replace(r"\varepsilon", "")
    assert [line.get_linestyle() for line in ax.get_lines()] == ["-", "--"]   # resolved: lines


def test_string_traces_are_smooth_windows_with_the_reference_at_its_samples(tmp_path, saved) -> None:
    eps = 0.005
    t = np.linspace(0, 1 / eps, 241)                  # ~1.2 samples per period of cos(2 pi t): aliased

    def approx_fn(tt):
        return np.cos(2 * np.pi * tt) * (1 + 0.01 * eps * tt)

    s = Sample(eps, 0.01, 1e-7, "n=128", 0.0,
               traces={"t": t, "approx": approx_fn(t), "reference": np.cos(2 * np.pi * t), "x": np.array([0.5]),
                       "quantity": "u", "approx_fn": approx_fn, "params": {"mu": 1.0, "l0": 0.5}})
    plot_traces(s, tmp_path / "s.png")
    fig = saved[-1]
    axes = [a for a in fig.axes if a.get_lines()]
    assert len(axes) == 2                                       # an early and a late window
    assert axes[0].get_ylabel() == r"$u(0.5\,l(t),\,t)$"
    early, late = axes[0].get_xlim(), axes[1].get_xlim()
    assert early[0] == 0 and late[1] == pytest.approx(1 / eps) and early[1] < late[0]
    ref_line, approx_line = axes[1].get_lines()
    assert ref_line.get_linestyle() == "None" and ref_line.get_marker() == "o"   # markers at the samples
    x = approx_line.get_xdata()
    periods = (x.max() - x.min())                               # period 1: >= 20 points per period
    assert len(x) >= 20 * periods
    assert r"$\mu = 1$" in fig.get_suptitle() and r"$l_{0} = 0.5$" in fig.get_suptitle()


def test_sweep_figure_uses_epsilon_and_names_the_error(tmp_path, saved) -> None:
    sweep = run_sweep(_sample, [0.04, 0.02, 0.01], expected=1.0)
    plot_sweep(sweep, tmp_path / "w.png", title="demo", quantity="u")
    fig = saved[-1]
    ax = fig.axes[0]
    assert ax.get_xlabel() == r"$\varepsilon$"
    assert ax.get_ylabel() == r"$\max_t\,|u - u_{\mathrm{ref}}|$"
    assert ax.get_legend() is None and len(fig.legends) == 1    # the legend is outside the axes
    assert "slope 1.000 (expected 1)" in [t.get_text() for t in fig.legends[0].get_texts()][-1]


def test_check_titles_carry_the_parameter_values(tmp_path, saved) -> None:
    class Field:
        check_eps = (0.04, 0.02, 0.01)

        def __init__(self):
            self.sample_defaults = {"params": {"mu": 1.0, "l0": 0.5}, "a": [1.0, 0.4]}

        def expected_slope(self, order):
            return 1.0

        def sample(self, module, eps, order=None, **opts):
            return _sample(eps)

    check(Field(), None, outdir=tmp_path, name="demo", progress=False, out=io.StringIO())
    titles = [f.get_suptitle() or f.axes[0].get_title() for f in saved]
    assert all(r"$\mu = 1$" in t and r"$l_{0} = 0.5$" in t and "$a = [1, 0.4]$" in t for t in titles), titles
    assert (tmp_path / "demo_sweep.png").is_file() and (tmp_path / "demo_traces.png").is_file()


def test_modal_energy_figure_names_the_energy_and_keeps_the_legend_off(tmp_path, saved) -> None:
    tau = np.linspace(0, 1, 11)
    e = np.outer(1 + tau, [0.5, 0.3, 0.2])
    plot_modal_energy(tau, {"exact chain": e, "N = 2": e[:, :2]}, tmp_path / "m.png",
                      title="modal energy (eps = 0.02)")
    fig = saved[-1]
    axes = [a for a in fig.axes if a.get_lines()]
    assert [a.get_ylabel() for a in axes] == [r"$E_k(\tau)/E(0)$"] * 2
    assert axes[-1].get_xlabel() == r"slow time $\tau = \varepsilon t$" and axes[0].get_xlabel() == ""
    assert all(a.get_legend() is None for a in axes) and len(fig.legends) == 1
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["$E_{1}$", "$E_{2}$", "$E_{3}$", "total (all modes)"]
    assert fig.get_suptitle() == r"modal energy ($\varepsilon$ = 0.02)"
    assert [t.get_text() for t in axes[1].texts] == ["N = 2"]          # each panel names its dataset
