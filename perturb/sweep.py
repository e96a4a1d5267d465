"""Parameter maps: evaluate a per-point function over a grid of parameters on dask.distributed.

``perturb sweep NAME --grid alpha=-4:4:41 --grid mu=0:2:21 --eps 0.01`` evaluates, at every point of
the Cartesian product of the grids, a picklable function ``sample_fn(**params) -> float | dict``
(for a derivation: the full solve, the approximation error, a growth measure) and draws the map.

* Execution: by default a
  ``dask.distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``;
  ``scheduler="tcp://host:port"`` attaches to an existing cluster (thousands of solves scale out
  without code changes); ``scheduler="serial"`` runs in-process (debugging, no dask needed).
* Determinism: results are collected in grid order (C order over the axes as given), whatever order
  the workers finish in.
* dask is an optional dependency (``pip install 'perturb[sweep]'``), imported only when needed.
"""

from __future__ import annotations

import itertools
import logging
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import SpecError
from .verify import Progress, ProgressArg

_GRID = re.compile(r"^\s*([A-Za-z_][A-Za-z_0-9]*)\s*=\s*([^:]+):([^:]+):([^:]+)\s*$")


@dataclass(frozen=True)
class ParameterMap:
    """Values of a sweep: ``values[key]`` has shape ``tuple(len(a) for a in axes)``."""

    names: tuple[str, ...]
    axes: tuple[NDArray[np.float64], ...]
    values: dict[str, NDArray[np.float64]]
    seconds: float

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes)


def parse_grid(spec: str) -> tuple[str, NDArray[np.float64]]:
    """``"alpha=-4:4:41"`` -> ("alpha", linspace(-4, 4, 41))."""
    m = _GRID.match(spec)
    if not m:
        raise SpecError(
            f"cannot read grid spec {spec!r}",
            hint="write NAME=LO:HI:N, e.g. alpha=-4:4:41",
            where="--grid",
        )
    name, lo, hi, n = m.groups()
    try:
        lo_f, hi_f, n_i = float(lo), float(hi), int(n)
    except ValueError:
        raise SpecError(
            f"grid spec {spec!r}: LO and HI must be numbers and N an integer",
            hint="e.g. alpha=-4:4:41",
            where="--grid",
        ) from None
    if not (np.isfinite(lo_f) and np.isfinite(hi_f)):
        raise SpecError(
            f"grid spec {spec!r}: LO and HI must be finite numbers",
            hint="e.g. alpha=-4:4:41",
            where="--grid",
        )
    if n_i < 1 or (n_i > 1 and not hi_f > lo_f):
        raise SpecError(
            f"grid spec {spec!r}: need N >= 1 and HI > LO",
            hint="e.g. alpha=-4:4:41",
            where="--grid",
        )
    return name, np.linspace(lo_f, hi_f, n_i)


def parse_grids(specs: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    """Several ``--grid`` specs, in the order given (the axes' order); names must be distinct."""
    out: dict[str, NDArray[np.float64]] = {}
    for spec in specs:
        name, axis = parse_grid(spec)
        if name in out:
            raise SpecError(
                f"grid parameter {name!r} given twice",
                hint="one --grid per parameter",
                where="--grid",
            )
        out[name] = axis
    if not out:
        raise SpecError("no grid given", hint="add --grid NAME=LO:HI:N", where="--grid")
    return out


def _client(scheduler: str | None, n_workers: int):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - exercised only without dask
        raise SpecError(
            "parameter maps run on dask.distributed, which is not installed",
            hint="pip install 'perturb[sweep]' (or pass scheduler='serial')",
            where="sweep",
        ) from exc
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


def _as_dict(r: Any) -> dict[str, float]:
    if isinstance(r, Mapping):
        return {str(k): float(v) for k, v in r.items()}
    return {"value": float(r)}


def run_map(
    sample_fn: Callable[..., Any],
    grid: Mapping[str, Sequence[float] | NDArray],
    *,
    scheduler: str | None = None,
    n_workers: int = 2,
    progress: ProgressArg = None,
    **fixed: Any,
) -> ParameterMap:
    """Evaluate ``sample_fn(**fixed, **point)`` at every grid point; return the map in grid order.

    ``sample_fn`` must be picklable (a module-level function or a functools.partial of one) and
    return a float or a dict of floats with the same keys everywhere.  A point that raises is
    recorded as NaN (and its error reported through ``progress``) so one ill-posed corner does not
    lose a whole map.
    """
    names = tuple(grid)
    axes = tuple(np.asarray(grid[n], dtype=float).ravel() for n in names)
    points = [dict(zip(names, map(float, p))) for p in itertools.product(*axes)]
    if not points:
        raise SpecError("the grid is empty", hint="give N >= 1 in every --grid", where="sweep")
    bar = Progress(progress, total=len(points), label="map")
    start = time.perf_counter()
    results: list[Any] = [None] * len(points)

    def record(i: int, value: Any, error: BaseException | None) -> None:
        results[i] = error if error is not None else value
        where = ", ".join(f"{k}={v:g}" for k, v in points[i].items())
        bar.step(f"{where}: " + (f"failed ({type(error).__name__}: {error})" if error else "done"))

    if scheduler == "serial":
        for i, p in enumerate(points):
            try:
                record(i, sample_fn(**fixed, **p), None)
            except Exception as exc:  # noqa: BLE001 - recorded as NaN, reported
                record(i, None, exc)
    else:
        from dask.distributed import as_completed

        client, cluster = _client(scheduler, n_workers)
        try:
            futures = [client.submit(sample_fn, **fixed, **p, pure=False) for p in points]
            index = {f.key: i for i, f in enumerate(futures)}
            for fut in as_completed(futures):
                i = index[fut.key]
                if fut.status == "error":
                    record(i, None, fut.exception())
                else:
                    record(i, fut.result(), None)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    good = [_as_dict(r) for r in results if not isinstance(r, BaseException)]
    keys = sorted(good[0]) if good else ["value"]
    shape = tuple(a.size for a in axes)
    values = {}
    for k in keys:
        arr = np.array(
            [
                np.nan if isinstance(r, BaseException) else _as_dict(r).get(k, np.nan)
                for r in results
            ]
        )
        values[k] = arr.reshape(shape)
    return ParameterMap(names, axes, values, time.perf_counter() - start)


def plot_map(
    pmap: ParameterMap,
    path: str | Path,
    *,
    key: str | Sequence[str] | None = None,
    title: str = "",
    log: bool = False,
    contours: Sequence[float] = (),
    overlay: Callable[[Any], None] | None = None,
) -> Path:
    """Draw one value of a map: a colour map for two axes, a curve for one; writes a PNG.

    ``key`` names the value to draw; over one parameter it may be several names, drawn as curves on
    one axes (e.g. a growth measure from the full problem beside the one the derivation predicts).

    ``contours`` draws level lines (e.g. growth = 1); ``overlay(ax)`` may add e.g. the band a
    derivation predicts (|α| <= 2) beside the computed one.
    """
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    keys = (key,) if isinstance(key, str) else tuple(key or (min(pmap.values),))
    if len(keys) > 1 and len(pmap.axes) != 1:
        raise SpecError(
            "several values can share a map only over one parameter",
            hint="draw one value per map, or sweep one parameter",
            where="sweep",
        )
    key = keys[0]
    z = pmap.values[key]
    fig = Figure(figsize=(7.0, 4.8), layout="constrained")
    ax = fig.subplots()
    if len(pmap.axes) == 1:
        for k in keys:
            ax.plot(pmap.axes[0], pmap.values[k], "o-", ms=3, label=k)
        ax.set_xlabel(pmap.names[0])
        ax.set_ylabel(key if len(keys) == 1 else ", ".join(keys))
        if log:
            ax.set_yscale("log")
        for c in contours:
            ax.axhline(c, color="k", lw=0.8, ls=":")
    elif len(pmap.axes) == 2:
        x, y = pmap.axes[0], pmap.axes[1]
        norm = LogNorm() if log else None
        im = ax.pcolormesh(x, y, z.T, shading="nearest", norm=norm)
        fig.colorbar(im, ax=ax, label=key)
        if contours and min(x.size, y.size) > 1:
            ax.contour(x, y, z.T, levels=sorted(contours), colors="w", linewidths=1.0)
        ax.set_xlabel(pmap.names[0])
        ax.set_ylabel(pmap.names[1])
    else:
        raise SpecError(
            f"can draw maps over one or two parameters, got {len(pmap.axes)}",
            hint="fix the other parameters",
            where="sweep",
        )
    if overlay is not None:
        overlay(ax)
    if len(keys) > 1:
        ax.legend(loc="best")
    ax.set_title(title or f"{', '.join(keys)} over {' x '.join(pmap.names)}")
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


__all__ = ["ParameterMap", "parse_grid", "parse_grids", "plot_map", "run_map"]
