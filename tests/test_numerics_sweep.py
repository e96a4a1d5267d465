"""Parameter maps (perturb.sweep): grid parsing, grid-order results on dask, the figure."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from perturb.errors import SpecError
from perturb.sweep import parse_grid, parse_grids, plot_map, run_map


def cheap_point(alpha: float, mu: float, *, scale: float) -> dict[str, float]:
    """A cheap stand-in for a full solve: growth where |alpha| <= 2 (a toy band)."""
    if alpha > 100:
        raise ValueError("ill-posed corner")
    return {
        "growth": scale * float(np.cosh(np.sqrt(max(0.0, 4 - alpha**2)))) + mu,
        "error": alpha * mu,
    }


def test_parse_grid_specs() -> None:
    name, axis = parse_grid("alpha=-4:4:41")
    assert name == "alpha" and axis.size == 41 and axis[0] == -4 and axis[20] == 0
    grids = parse_grids(["alpha=-1:1:3", "mu=0:2:5"])
    assert list(grids) == ["alpha", "mu"] and grids["mu"][1] == 0.5
    for bad, what in [
        ("alpha=-4:4", "NAME=LO:HI:N"),
        ("alpha=a:4:3", "numbers"),
        ("alpha=4:-4:3", "HI > LO"),
        ("alpha=0:inf:3", "finite"),         # linspace(0, inf, 3) is [0, nan, inf]: never run it
        ("alpha=nan:1:3", "finite"),
        ("alpha=-inf:0:1", "finite"),
    ]:
        with pytest.raises(SpecError, match=what):
            parse_grid(bad)
    with pytest.raises(SpecError, match="twice"):
        parse_grids(["a=0:1:2", "a=0:1:3"])


def test_map_on_local_dask_cluster_is_in_grid_order(tmp_path) -> None:
    """Runs on a real LocalCluster (2 worker processes); results must equal the serial evaluation
    point by point, in grid order, whatever order the workers finished in."""
    grid = {"alpha": np.linspace(-3, 3, 7), "mu": np.array([0.0, 1.0, 2.0])}
    fn = functools.partial(cheap_point, scale=2.0)
    lines: list[str] = []
    pm = run_map(fn, grid, progress=lines.append)
    serial = run_map(fn, grid, scheduler="serial")
    assert pm.shape == (7, 3) and sorted(pm.values) == ["error", "growth"]
    for k in pm.values:
        np.testing.assert_array_equal(pm.values[k], serial.values[k])
    i, j = 1, 2  # alpha = -2, mu = 2
    assert pm.values["error"][i, j] == -4.0
    assert pm.values["growth"][3, 0] == pytest.approx(2 * np.cosh(2.0))
    assert len(lines) == 21 and "21/21" in lines[-1]
    png = plot_map(pm, tmp_path / "map.png", key="growth", contours=(3.0,))
    assert png.read_bytes()[:4] == b"\x89PNG"
    png1 = plot_map(
        run_map(fn, {"alpha": grid["alpha"]}, scheduler="serial", mu=0.0), tmp_path / "line.png"
    )
    assert png1.stat().st_size > 1000


def test_failed_points_become_nan_and_are_reported() -> None:
    lines: list[str] = []
    pm = run_map(
        functools.partial(cheap_point, scale=1.0),
        {"alpha": [0.0, 200.0], "mu": [1.0]},
        scheduler="serial",
        progress=lines.append,
    )
    assert np.isfinite(pm.values["growth"][0, 0]) and np.isnan(pm.values["growth"][1, 0])
    assert any("ill-posed corner" in ln for ln in lines)
