"""Verification harness: hold an approximation against a converged solve of the full problem.

A derivation's ``problem.sample(module, eps, ...)`` returns a :class:`Sample`: the maximum error
``e(ε) = max_{x, t in [0, T/ε]} |u_approx - u_ref|`` and the reference solver's own measured
accuracy ``ref_change`` (relative change of the reference when its resolution or tolerance is
refined).  A sweep over several ε fits ``log e = p log ε + c`` by least squares (``np.polyfit``)
and passes when

* the fitted slope p lies in the band (default ``expected ± 0.2``: 0.8-1.2 for a first-order
  approximation, whose error on t = O(1/ε) is O(ε); 1.8-2.2 for second order), **and**
* every reference is proven converged: ``ref_change * max|u_ref| < 0.1 * error``, approximated by
  ``ref_change < 0.1 * error`` for references normalised to O(1) amplitude (the contract), so the
  reference error cannot be what the sweep measures.

:func:`check` runs one derivation end to end (sweep, table, figures) for ``perturb check``.

Stored verification records (``perturb check NAME --record``)
-----------------------------------------------------------------

A :class:`Record` is the result of one sweep, tagged with what it verified, stored as deterministic
text next to the generated files, ``generated/NAME_verification.json`` (:func:`record_path`):

* ``save_record(record, root) -> Path`` writes it (JSON, sorted keys, two-space indent, ``\n`` line
  ends; floats rounded to 7 significant digits when the Record is made, so ``save(load(save(r)))`` is
  byte-identical);
* ``load_record(name, root) -> Record | None`` reads it back (None when there is no file; a file that
  is not a record raises :class:`~perturb.errors.SpecError` naming it);
* ``current_record(name, root, sha256, order) -> Record | None`` the record only when it is current:
  its ``sha256`` equals the spec's (``perturb.registry.sha256(name, root)``, the hash in the generated
  header) **and** its ``order`` equals the order the appendix states; otherwise None, and the
  appendix must say plainly that no current verification record exists;
* ``record_status(record, sha256, order) -> str``: ``"current"``, or why not (``"missing"``, ``"stale:
  spec changed"``, ``"stale: order 1, derived order 2"``) — the words ``regen --check`` prints.

Fields of :class:`Record` (all plain Python values; fields may be added later with defaults, never
renamed): ``name``, ``sha256`` (of ``derivations/NAME.py``), ``order`` (checked order N),
``expected`` (expected slope, = N), ``band`` (lo, hi), ``slope`` and ``intercept`` of the fit
``log error = slope log ε + intercept``, ``ok`` (the verdict), ``tmax`` (t in [0, tmax/ε]; None when
the spec did not say), ``ref_factor`` (reference converged when ``ref_change < ref_factor * error``),
``version`` (perturb's), ``rows`` — one :class:`RecordRow` per ε in sweep order with ``eps``,
``error`` (max |approximation − reference|), ``ratio`` (error/ε^expected), ``ref_change`` (the
reference's own change under refinement), ``converged`` and ``resolution`` (text); ``cases`` — the
records of the spec's further ``check_cases`` (each with its ``label`` and ``tmax``; ``ok`` holds only
when they hold too; both keys are written only when used).  Convenience:
``record.eps``, ``record.errors`` (tuples in row order), ``record.failures`` (why not ok).
Wall times are not stored: re-running the same check rewrites the same bytes.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from numpy.typing import ArrayLike

from . import __version__
from .errors import SpecError

REF_FACTOR = 0.1
"""A reference counts as converged when ref_change < REF_FACTOR * error."""


@dataclass(frozen=True)
class Sample:
    """One ε of a sweep: approximation error against a converged reference.

    ``traces`` holds arrays for figures: ``"t"`` (times), ``"approx"`` and ``"reference"`` (shape
    (len(t),) or (len(t), k) for k points/components), optionally ``"x"`` (the k positions) and
    ``"labels"`` (k names).
    """

    eps: float
    error: float
    ref_change: float
    resolution: str
    seconds: float
    traces: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def converged(self) -> bool:
        """True when the reference is far more accurate than the error it measures."""
        return bool(np.isfinite(self.ref_change) and self.ref_change < REF_FACTOR * self.error)


@dataclass(frozen=True)
class Sweep:
    """An ε-sweep with its fitted log-log slope; ``ok`` is the verdict CI relies on."""

    samples: tuple[Sample, ...]
    slope: float
    intercept: float
    expected: float
    band: tuple[float, float]
    ok: bool
    cases: tuple = ()
    """Further check cases of the same derivation (``check_cases`` of the spec): ``(label, tmax, Sweep)``;
    ``ok`` holds only when every case holds too."""

    @property
    def failures(self) -> list[str]:
        """Why the sweep failed (empty when ``ok``)."""
        out = [f"[{label}] {f}" for label, _, case in self.cases for f in case.failures]
        if not (self.band[0] <= self.slope <= self.band[1]):
            out.append(
                f"fitted slope {self.slope:.3f} outside [{self.band[0]:g}, {self.band[1]:g}]"
            )
        for s in self.samples:
            if not s.converged:
                out.append(
                    f"eps={s.eps:g}: reference not converged (change {s.ref_change:.2e} "
                    f">= {REF_FACTOR:g} x error {s.error:.2e})"
                )
        return out


def fit_slope(eps: ArrayLike, err: ArrayLike) -> tuple[float, float]:
    """Least-squares fit ``log err = slope * log eps + intercept``; returns (slope, intercept)."""
    e = np.asarray(eps, dtype=float)
    r = np.asarray(err, dtype=float)
    if e.size < 2 or e.shape != r.shape:
        raise SpecError(
            "fit_slope needs at least two (eps, error) pairs of equal length",
            hint="sweep at least two eps values (four by default)",
            where="verify",
        )
    if np.any(e <= 0) or np.any(~np.isfinite(r)) or np.any(r <= 0):
        raise SpecError(
            "fit_slope needs positive eps and positive finite errors",
            hint="an error of 0 or NaN means the comparison itself is broken",
            where="verify",
        )
    slope, intercept = np.polyfit(np.log(e), np.log(r), 1)
    return float(slope), float(intercept)


ProgressArg = bool | TextIO | Callable[[str], None] | None


class Progress:
    """A line-per-step progress display for long runs (stderr by default).

    ``target``: None/False (silent), True (stderr), a text stream, or a callable taking a line.
    """

    def __init__(
        self, target: ProgressArg = True, total: int | None = None, label: str = ""
    ) -> None:
        if target is True:
            target = sys.stderr
        self._emit: Callable[[str], None] | None
        if not target:
            self._emit = None
        elif callable(target) and not hasattr(target, "write"):
            self._emit = target  # type: ignore[assignment]
        else:
            stream = target

            def emit(line: str) -> None:
                stream.write(line + "\n")  # type: ignore[union-attr]
                stream.flush()  # type: ignore[union-attr]

            self._emit = emit
        self.total = total
        self.label = label
        self.start = time.perf_counter()
        self.count = 0

    def step(self, message: str) -> None:
        """Report one finished step, with the step count and the elapsed wall time."""
        self.count += 1
        if self._emit is None:
            return
        of = f"/{self.total}" if self.total else ""
        elapsed = time.perf_counter() - self.start
        self._emit(
            f"[{self.label}{' ' if self.label else ''}{self.count}{of}  {elapsed:7.1f}s] {message}"
        )


def run_sweep(
    sample_fn: Callable[[float], Sample],
    eps_values: Iterable[float],
    *,
    expected: float,
    band: tuple[float, float] | None = None,
    progress: ProgressArg = None,
) -> Sweep:
    """Evaluate ``sample_fn(eps)`` for each ε, fit the slope, judge the sweep (see module doc)."""
    eps_list = [float(e) for e in eps_values]
    if len(eps_list) < 2:
        raise SpecError(
            f"an eps sweep needs at least two values, got {eps_list}",
            hint="pass four eps values, e.g. 0.04 0.02 0.01 0.005",
            where="verify",
        )
    band = (expected - 0.2, expected + 0.2) if band is None else (float(band[0]), float(band[1]))
    bar = Progress(progress, total=len(eps_list), label="sweep")
    samples = []
    for eps in eps_list:
        t0 = time.perf_counter()
        s = sample_fn(eps)
        if not isinstance(s, Sample):
            raise TypeError(f"sample_fn must return perturb.verify.Sample, got {type(s).__name__}")
        samples.append(s)
        bar.step(
            f"eps={eps:<8g} error={s.error:.3e} ref_change={s.ref_change:.1e} "
            f"({s.resolution}) {time.perf_counter() - t0:.1f}s"
        )
    slope, intercept = fit_slope([s.eps for s in samples], [s.error for s in samples])
    ok = band[0] <= slope <= band[1] and all(s.converged for s in samples)
    return Sweep(tuple(samples), slope, intercept, float(expected), band, bool(ok))


def format_table(sweep: Sweep) -> str:
    """Plain-text table: ε, error, error/ε^p (p the expected order), ref change, resolution, time"""
    p = sweep.expected
    ratio = "error/eps" if p == 1 else f"error/eps^{p:g}"
    w = max([10] + [len(s.resolution) for s in sweep.samples])
    head = (
        f"{'eps':>9}  {'error':>10}  {ratio:>12}  {'ref change':>10}  {'resolution':<{w}} "
        f"{'time':>7}"
    )
    lines = [head, "-" * len(head)]
    for s in sweep.samples:
        mark = "" if s.converged else "  <- reference not converged"
        lines.append(
            f"{s.eps:9.4g}  {s.error:10.3e}  {s.error / s.eps**p:12.4g}  {s.ref_change:10.1e}  "
            f"{s.resolution:<{w}} {s.seconds:6.1f}s{mark}"
        )
    verdict = "OK" if sweep.ok else "FAIL: " + "; ".join(sweep.failures)
    lines.append(
        f"fitted slope {sweep.slope:.3f} (expected {p:g}, band [{sweep.band[0]:g}, "
        f"{sweep.band[1]:g}])  {verdict}"
    )
    return "\n".join(lines)


def _figure(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (6.4, 4.4)):
    from matplotlib.figure import Figure  # Agg canvas, no global pyplot state

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


_GREEK = frozenset((
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa", "lambda",
    "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi", "omega",
    "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Phi", "Psi", "Omega",
))


def math_name(name: str) -> str:
    r"""A parameter name as mathtext (no dollars): ``mu`` → ``\mu``, ``l0`` → ``l_{0}``, ``beta0`` →
    ``\beta_{0}``, ``a1_0`` → ``a_{1,0}``, ``eps`` → ``\varepsilon``."""
    import re

    if name in ("eps", "epsilon"):
        return r"\varepsilon"
    m = re.fullmatch(r"([A-Za-z]+?)_?(\d[\w]*|)", name) or re.fullmatch(r"([A-Za-z]+)_(\w+)", name)
    if m is None:
        return r"\mathrm{" + name.replace("_", r"\_") + "}"
    base, sub = m.group(1), m.group(2)
    if base not in _GREEK and len(base) > 1 and not sub:
        return r"\mathrm{" + base + "}"
    base = "\\" + base if base in _GREEK else base
    return base + (("_{" + sub.replace("_", ",") + "}") if sub else "")


def format_params(params: Mapping[str, Any] | None, eps: float | None = None) -> str:
    r"""``$\varepsilon = 0.005$, $\mu = 1$, $l_{0} = 0.5$`` for a figure title (sorted by name;
    sequences such as sine coefficients are shown as lists)."""
    parts = [] if eps is None else [rf"$\varepsilon = {eps:g}$"]
    for k in sorted(params or {}):
        v = params[k]
        if isinstance(v, (list, tuple, np.ndarray)):
            text = "[" + ", ".join(f"{float(x):g}" for x in np.ravel(v)) + "]"
        else:
            try:
                text = f"{float(v):g}"
            except (TypeError, ValueError):
                continue
        parts.append(f"${math_name(k)} = {text}$")
    return ", ".join(parts)


def plot_sweep(sweep: Sweep, path: str | Path, *, title: str = "", quantity: str = "x") -> Path:
    """Error against ε on log-log axes with the fitted line (its slope in the legend); writes a PNG.

    ``quantity`` names the compared field in the y-label (``x`` for an oscillator, ``u`` for a string).
    """
    fig, axes = _figure()
    ax = axes[0, 0]
    eps = np.array([s.eps for s in sweep.samples])
    err = np.array([s.error for s in sweep.samples])
    ax.loglog(eps, err, "o", label="maximum error")
    ref = np.array([s.ref_change for s in sweep.samples])
    if np.all(ref > 0):
        ax.loglog(eps, ref, "x", color="gray", label="reference: change under refinement")
    e = np.geomspace(eps.min(), eps.max(), 50)
    ax.loglog(
        e,
        np.exp(sweep.intercept) * e**sweep.slope,
        "-",
        label=f"fit: slope {sweep.slope:.3f} (expected {sweep.expected:g})",
    )
    q = math_name(quantity)
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_ylabel(rf"$\max_t\,|{q} - {q}_{{\mathrm{{ref}}}}|$")
    ax.set_title(title or ("verification: " + ("OK" if sweep.ok else "FAIL")), fontsize="medium")
    handles, labels = ax.get_legend_handles_labels()  # below the axes: never on the data
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize="small", frameon=False)
    ax.grid(True, which="both", alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def _columns(a: np.ndarray, nt: int) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim == 1:
        return a[:, None]
    if a.shape[0] != nt and a.shape[-1] == nt:
        a = a.T
    return a.reshape(nt, -1)


TRACE_POINTS_PER_CROSSING = 8
"""A trace is drawn as a line only when it has at least this many samples between zero crossings."""

TRACE_WINDOW_CROSSINGS = 10
"""Traces with more zero crossings than about 3x this are shown in two windows (start and end)."""


def _crossings(y: np.ndarray) -> int:
    y = y - np.mean(y)
    return int(np.count_nonzero(np.diff(np.signbit(y[np.abs(y) > 1e-12 * np.max(np.abs(y), initial=0)]))))


def _windows(t: np.ndarray, crossings: int) -> list[tuple[float, float]]:
    """The whole interval, or an early and a late window of about TRACE_WINDOW_CROSSINGS crossings."""
    t0, t1 = float(t[0]), float(t[-1])
    if crossings <= 3 * TRACE_WINDOW_CROSSINGS:
        return [(t0, t1)]
    width = (t1 - t0) * TRACE_WINDOW_CROSSINGS / crossings
    return [(t0, t0 + width), (t1 - width, t1)]


def plot_traces(sample: Sample, path: str | Path, *, max_points: int = 3, title: str = "") -> Path:
    r"""Approximation against reference over time at up to ``max_points`` points; writes a PNG.

    ``sample.traces``: ``t``, ``approx``, ``reference`` (see :class:`Sample`), optionally ``x``
    (positions, as fractions ξ = x/l(t) of the length for a moving string), ``labels`` (names of
    components, e.g. ``["x"]``), ``quantity`` (the field's name, default ``u``), ``approx_fn`` (a
    callable t → approximation at the same points, used to draw the approximation smoothly on a fine
    grid) and ``params`` (name → value, for the title).

    The y-label names the quantity in mathematical notation (``$x(t)$``, ``$u(0.5\,l(t),\,t)$``).
    A long trace (many oscillations) is shown in an early and a late window; a trace with fewer than
    :data:`TRACE_POINTS_PER_CROSSING` samples per zero crossing is drawn as markers at the sampled
    times (a line through them would show aliasing, not the solution), the approximation then as a
    line through ``approx_fn`` on a fine grid when available.  The legend sits below the panels.
    """
    tr = sample.traces
    if not {"t", "approx", "reference"} <= set(tr):
        raise SpecError(
            "Sample.traces needs 't', 'approx' and 'reference' arrays to plot",
            hint="fill traces in problem.sample()",
            where="verify",
        )
    t = np.asarray(tr["t"], dtype=float)
    ap, rf = _columns(tr["approx"], t.size), _columns(tr["reference"], t.size)
    k = ap.shape[1]
    pick = np.unique(np.linspace(0, k - 1, min(k, max_points)).round().astype(int))
    names = tr.get("labels")
    xs = tr.get("x")
    quantity = math_name(str(tr.get("quantity", "u")))
    fn = tr.get("approx_fn")
    crossings = max(_crossings(rf[:, j]) for j in pick)
    resolved = t.size >= TRACE_POINTS_PER_CROSSING * max(crossings, 1)
    windows = _windows(t, crossings)
    fig, axes = _figure(len(pick), len(windows), size=(4.2 * len(windows) + 1.6, 2.3 * len(pick) + 1.0))
    fine = None
    if fn is not None:
        n_fine = max(4000, 24 * (crossings + 1) * len(windows))
        fine = np.unique(np.concatenate([np.linspace(a, b, n_fine // len(windows)) for a, b in windows]))
        fine_vals = _columns(np.asarray(fn(fine), dtype=float), fine.size)
    for row, j in enumerate(pick):
        if names is not None:
            ylabel = f"${math_name(str(names[j]))}(t)$"
        elif xs is not None:
            ylabel = rf"${quantity}({np.ravel(xs)[j]:.3g}\,l(t),\,t)$"
        else:
            ylabel = f"component {j}"
        for col, (a, b) in enumerate(windows):
            ax = axes[row, col]
            inside = (t >= a) & (t <= b)
            if resolved:
                ax.plot(t[inside], rf[inside, j], "-", lw=1.1, color="C0", label="reference (full problem)")
            else:
                ax.plot(t[inside], rf[inside, j], "o", ms=3.5, color="C0", label="reference (full problem)")
            if fine is not None:
                sel = (fine >= a) & (fine <= b)
                ax.plot(fine[sel], fine_vals[sel, j], "--", lw=1.1, color="C1", label="approximation")
            elif resolved:
                ax.plot(t[inside], ap[inside, j], "--", lw=1.1, color="C1", label="approximation")
            else:
                ax.plot(t[inside], ap[inside, j], "x", ms=4, color="C1", label="approximation")
            ax.set_xlim(a, b)
            ax.grid(True, alpha=0.3)
            if col == 0:
                ax.set_ylabel(ylabel)
            if len(windows) > 1 and row == 0:
                ax.set_title(f"${a:.4g} \\leq t \\leq {b:.4g}$", fontsize="small")
    for ax in axes[-1, :]:
        ax.set_xlabel("$t$")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize="small", frameon=False)
    head = title or (
        (format_params(tr.get("params"), sample.eps) or rf"$\varepsilon = {sample.eps:g}$")
        + f": maximum error {sample.error:.2e}"
    )
    fig.suptitle(head, fontsize="medium")
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def plot_modal_energy(
    tau: ArrayLike,
    energies: Mapping[str, ArrayLike],
    path: str | Path,
    *,
    modes: int = 6,
    title: str = "modal energy over slow time",
    ylabel: str = r"$E_k(\tau)/E(0)$",
) -> Path:
    r"""Energy per mode over slow time, one panel per dataset (exact chain, N = 2, 5, …, full PDE).

    ``energies[label]`` has shape (len(tau), n_modes) (or (len(tau_label), n_modes) with
    ``energies[label + ":tau"]`` giving its own slow times); the first ``modes`` modes and the
    total are drawn on a common y-scale so truncations can be compared with the exact chain at a
    glance.  Each panel names its dataset in its corner; the y-axis (``ylabel``) is the mode energy
    over the initial total energy, :math:`E_k(\tau)/E(0)`, as :mod:`perturb.continuum.check` passes
    it; "total" is the sum over every mode of the dataset, not only the ``modes`` drawn; the legend
    sits below the panels, clear of the curves, and only the lowest panel labels the τ axis.
    """
    tau = np.asarray(tau, dtype=float)
    labels = [k for k in energies if not k.endswith(":tau")]
    if not labels:
        raise SpecError("plot_modal_energy needs at least one dataset", where="verify")
    fig, axes = _figure(len(labels), 1, size=(8.0, 2.0 * len(labels) + 1.2))
    top = 0.0
    for ax, lab in zip(axes[:, 0], labels):
        e = np.asarray(energies[lab], dtype=float)
        tt = np.asarray(energies.get(lab + ":tau", tau), dtype=float)
        e = _columns(e, tt.size)
        for k in range(min(modes, e.shape[1])):
            ax.plot(tt, e[:, k], lw=1.0, label=f"$E_{{{k + 1}}}$")
        ax.plot(tt, e.sum(axis=1), "k:", lw=1.2, label="total (all modes)")
        top = max(top, float(np.nanmax(e.sum(axis=1))))
        ax.text(0.01, 0.93, lab, transform=ax.transAxes, va="top", ha="left", fontsize="small",
                bbox={"boxstyle": "round", "fc": "white", "ec": "0.8", "alpha": 0.9})
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylim(0, 1.05 * top if top > 0 else 1)
        ax.set_xlim(float(tau.min()), float(tau.max()))
    for ax in axes[:-1, 0]:
        ax.tick_params(labelbottom=False)
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=min(len(names), 7), fontsize="small",
               frameon=False)
    fig.suptitle(title.replace("eps =", r"$\varepsilon$ ="), fontsize="medium")
    axes[-1, 0].set_xlabel(r"slow time $\tau = \varepsilon t$")
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def problem_params(problem: Any, opts: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The parameter values a check of ``problem`` uses, for figure titles: a continuum spec's
    ``sample_defaults`` (``params``, data ``a``, ``b``), an oscillator spec's parameter defaults and
    ``initial`` values, each overridden by ``opts`` (the options passed to ``sample``)."""
    opts = dict(opts or {})
    out: dict[str, Any] = {}
    pars = getattr(problem, "parameters", None)
    if isinstance(pars, Mapping):
        for sym, value in pars.items():
            default = value[1] if isinstance(value, tuple) and len(value) > 1 else None
            if default is not None:
                out[str(sym)] = default
    init = getattr(problem, "initial", None)
    if isinstance(init, Mapping):
        out.update({str(k): v for k, v in init.items()})
    sd = getattr(problem, "sample_defaults", None)
    if isinstance(sd, Mapping):
        out.update(dict(sd.get("params", {}) or {}))
        out.update({k: sd[k] for k in ("a", "b") if k in sd})
    out.update(dict(opts.pop("params", {}) or {}))
    out.update({k: v for k, v in opts.items() if k in out})
    return out


def check(
    problem: Any,
    module: Any,
    eps_values: Sequence[float] | None = None,
    *,
    order: int | None = None,
    outdir: str | Path | None = None,
    progress: ProgressArg = True,
    band: tuple[float, float] | None = None,
    name: str | None = None,
    out: TextIO | None = None,
    **sample_opts: Any,
) -> Sweep:
    """Run the ε-sweep of one derivation, print the table, write the figures; return the Sweep.

    ``problem`` follows contract 1 (``sample``, ``check_eps``, ``expected_slope``); ``module`` is
    the imported generated evaluator.  Figures (when ``outdir`` is given): ``NAME_sweep.png`` (error
    vs ε with the fitted slope) and ``NAME_traces.png`` (approximation vs reference at the smallest
    ε). Extra keyword arguments (e.g. ``tmax``) are passed to ``problem.sample``.

    ``problem.check_cases`` (optional): ``(label, options)`` pairs, each a further sweep with those sample
    options over the spec's defaults (its own table and ``NAME_<label>_sweep.png``; ``tmax="validity"``:
    :func:`validity_tmax`, the evaluator's own horizon), returned in ``Sweep.cases``.
    """
    eps_values = (
        tuple(getattr(problem, "check_eps", ())) if eps_values is None else tuple(eps_values)
    )
    name = name or getattr(module, "__name__", "problem").rsplit(".", 1)[-1]
    expected = float(problem.expected_slope(order))
    sweep = run_sweep(
        lambda e: problem.sample(module, e, order=order, **sample_opts),
        eps_values,
        expected=expected,
        band=band,
        progress=progress,
    )
    stream = out if out is not None else sys.stdout
    stream.write(
        f"{name}: order {order if order is not None else 'default'}\n{format_table(sweep)}\n"
    )
    if outdir is not None:
        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        smallest = min(sweep.samples, key=lambda s: s.eps)
        tr = smallest.traces
        labels = tr.get("labels")
        quantity = str(labels[0]) if labels is not None and len(labels) == 1 else str(tr.get("quantity", "u"))
        params = tr.get("params") or problem_params(problem, sample_opts)
        order_text = f"order {order}" if order is not None else f"order {expected:g}"
        head = f"{name} ({order_text})" + (f": {format_params(params)}" if params else "")
        plot_sweep(sweep, outdir / f"{name}_sweep.png", title=head, quantity=quantity)
        if {"t", "approx", "reference"} <= set(tr):
            if "params" not in tr and params:
                smallest = Sample(smallest.eps, smallest.error, smallest.ref_change, smallest.resolution,
                                  smallest.seconds, traces={**tr, "params": params})
            plot_traces(smallest, outdir / f"{name}_traces.png")
        extra = getattr(problem, "check_figures", None)
        if callable(extra):  # problem-specific figures, e.g. modal energies of a mode chain
            extra(module, smallest.eps, outdir, name, **sample_opts)
    cases = []
    for label, case_opts in tuple(getattr(problem, "check_cases", ()) or ()):
        opts = {**sample_opts, **dict(case_opts)}
        if opts.get("tmax") == "validity":
            opts["tmax"] = validity_tmax(problem, module, eps_values, opts)
        case = run_sweep(lambda e, opts=opts: problem.sample(module, e, order=order, **opts), eps_values,
                         expected=expected, band=band, progress=progress)
        tmax = opts.get("tmax")
        stream.write(f"{name} [{label}]" + ("" if tmax is None else f", t <= {float(tmax):.4g}/eps") +
                     f"\n{format_table(case)}\n")
        if outdir is not None:
            slug = "".join(c if c.isalnum() else "_" for c in label).strip("_")
            plot_sweep(case, Path(outdir) / f"{name}_{slug}_sweep.png", title=f"{name} ({label})",
                       quantity=str(smallest.traces.get("quantity", "u")))
        cases.append((str(label), None if tmax is None else float(tmax), case))
    if cases:
        import dataclasses

        sweep = dataclasses.replace(sweep, cases=tuple(cases), ok=sweep.ok and all(c.ok for _, _, c in cases))
    return sweep


def validity_tmax(problem: Any, module: Any, eps_values: Sequence[float], opts: Mapping[str, Any]) -> float:
    """``T`` of a check case with ``tmax="validity"``: the largest with ``T/eps <= validity_time(eps)`` for
    every ``eps`` of the sweep (the evaluator's own horizon, at the case's parameters), i.e.
    ``min_eps eps * module.validity_time(eps=eps, **params)``."""
    names = set(getattr(module, "PARAMETERS", {}))
    params = {k: v for k, v in problem_params(problem, opts).items() if k in names}
    T = min(float(e) * float(np.min(module.validity_time(eps=float(e), **params))) for e in eps_values)
    if not (np.isfinite(T) and T > 0):
        raise SpecError(f"the evaluator claims no interval at these parameters (eps * validity_time = {T:g})",
                        where="check_cases", hint="use smaller eps values or a numeric tmax")
    return T



# --- stored verification records ---------------------------------------------------------------------

RECORD_SUFFIX = "_verification.json"
RECORD_FORMAT = 1
"""Format number written into each record file (bumped only on an incompatible change)."""


def _q(x: float) -> float:
    """``x`` rounded to 7 significant digits (so a record's text is stable under load/save)."""
    x = float(x)
    return float(f"{x:.6e}") if np.isfinite(x) else x


@dataclass(frozen=True)
class RecordRow:
    """One ε of a stored sweep (see the module docstring)."""

    eps: float
    error: float
    ratio: float
    ref_change: float
    converged: bool
    resolution: str


@dataclass(frozen=True)
class Record:
    """A stored ε-sweep tagged with the spec hash and order it verified (see the module docstring)."""

    name: str
    sha256: str
    order: int
    expected: float
    band: tuple[float, float]
    slope: float
    intercept: float
    ok: bool
    tmax: float | None
    rows: tuple[RecordRow, ...]
    ref_factor: float = REF_FACTOR
    version: str = __version__
    label: str = ""
    """A check case's label (empty for the spec's own sample data)."""
    cases: tuple = ()
    """The records of the further check cases (``Sweep.cases``), each with its ``label`` and ``tmax``."""

    @property
    def eps(self) -> tuple[float, ...]:
        return tuple(r.eps for r in self.rows)

    @property
    def errors(self) -> tuple[float, ...]:
        return tuple(r.error for r in self.rows)

    @property
    def failures(self) -> list[str]:
        """Why the recorded sweep failed (empty when ``ok``)."""
        out = []
        if not (self.band[0] <= self.slope <= self.band[1]):
            out.append(f"fitted slope {self.slope:.3f} outside [{self.band[0]:g}, {self.band[1]:g}]")
        out += [f"eps={r.eps:g}: reference not converged" for r in self.rows if not r.converged]
        return out + [f"[{c.label}] {f}" for c in self.cases for f in c.failures]

    def to_json(self) -> str:
        """The record file's text (deterministic: sorted keys, fixed layout, trailing newline)."""
        import json

        return json.dumps(self._data(), sort_keys=True, indent=2, ensure_ascii=False) + "\n"

    def _data(self) -> dict:
        data = {
            "format": RECORD_FORMAT,
            "name": self.name,
            "sha256": self.sha256,
            "order": self.order,
            "expected": self.expected,
            "band": list(self.band),
            "slope": self.slope,
            "intercept": self.intercept,
            "ok": self.ok,
            "tmax": self.tmax,
            "ref_factor": self.ref_factor,
            "version": self.version,
            "rows": [
                {"eps": r.eps, "error": r.error, "ratio": r.ratio, "ref_change": r.ref_change,
                 "converged": r.converged, "resolution": r.resolution}
                for r in self.rows
            ],
        }
        if self.label:   # keys only when used: records without cases keep their bytes
            data["label"] = self.label
        if self.cases:
            data["cases"] = [c._data() for c in self.cases]
        return data

    @classmethod
    def from_json(cls, text: str, *, where: str = "record") -> Record:
        """Parse :meth:`to_json` output; anything else raises SpecError naming ``where``."""
        import json

        try:
            return cls._parse(json.loads(text))
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            raise SpecError(f"not a perturb verification record: {exc}",
                            hint="delete it and run `perturb check NAME --record`", where=where) from None

    @classmethod
    def _parse(cls, d: dict) -> Record:
        """The Record of a parsed record file (its nested cases too)."""
        if d.get("format") != RECORD_FORMAT:
            raise ValueError(f"format {d.get('format')!r}, expected {RECORD_FORMAT}")
        rows = tuple(
            RecordRow(float(r["eps"]), float(r["error"]), float(r["ratio"]),
                      float(r["ref_change"]), bool(r["converged"]), str(r["resolution"]))
            for r in d["rows"]
        )
        return cls(
            name=str(d["name"]), sha256=str(d["sha256"]), order=int(d["order"]),
            expected=float(d["expected"]), band=(float(d["band"][0]), float(d["band"][1])),
            slope=float(d["slope"]), intercept=float(d["intercept"]), ok=bool(d["ok"]),
            tmax=None if d["tmax"] is None else float(d["tmax"]), rows=rows,
            ref_factor=float(d["ref_factor"]), version=str(d["version"]), label=str(d.get("label", "")),
            cases=tuple(cls._parse(c) for c in d.get("cases", ())),
        )


def record_from_sweep(sweep: Sweep, *, name: str, sha256: str, order: int,
                      tmax: float | None = None, label: str = "") -> Record:
    """The :class:`Record` of ``sweep`` for derivation ``name`` (spec hash ``sha256``, checked ``order``)."""
    p = sweep.expected
    rows = tuple(
        RecordRow(_q(s.eps), _q(s.error), _q(s.error / s.eps**p), _q(s.ref_change), s.converged,
                  str(s.resolution))
        for s in sweep.samples
    )
    cases = tuple(record_from_sweep(case, name=name, sha256=sha256, order=order, tmax=case_tmax, label=label)
                  for label, case_tmax, case in getattr(sweep, "cases", ()))
    return Record(name=name, sha256=sha256, order=int(order), expected=_q(p),
                  band=(_q(sweep.band[0]), _q(sweep.band[1])), slope=_q(sweep.slope),
                  intercept=_q(sweep.intercept), ok=bool(sweep.ok),
                  tmax=None if tmax is None else _q(tmax), rows=rows, label=label, cases=cases)


def record_path(name: str, root: str | Path) -> Path:
    """``root/generated/NAME_verification.json``."""
    return Path(root) / "generated" / f"{name}{RECORD_SUFFIX}"


def save_record(record: Record, root: str | Path) -> Path:
    """Write ``record`` to :func:`record_path` atomically (temporary file + ``os.replace``)."""
    import os

    from .codegen.writer import temp_file

    path = record_path(record.name, root)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temp_file(path.parent, path.name)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(record.to_json().encode("utf-8"))
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_record(name: str, root: str | Path) -> Record | None:
    """The stored record of ``name``, or None when there is none."""
    path = record_path(name, root)
    if not path.is_file():
        return None
    return Record.from_json(path.read_text(encoding="utf-8"), where=f"generated/{path.name}")


def record_status(record: Record | None, sha256: str, order: int) -> str:
    """``"current"``, ``"missing"``, ``"stale: spec changed"`` or ``"stale: order M, derived order N"``."""
    if record is None:
        return "missing"
    if record.sha256 != sha256:
        return "stale: spec changed"
    if record.order != int(order):
        return f"stale: order {record.order}, derived order {int(order)}"
    return "current"


def current_record(name: str, root: str | Path, sha256: str, order: int) -> Record | None:
    """The stored record of ``name`` when it verified this spec (``sha256``) at ``order``, else None."""
    rec = load_record(name, root)
    return rec if record_status(rec, sha256, order) == "current" else None


__all__ = [
    "RECORD_SUFFIX",
    "REF_FACTOR",
    "Progress",
    "Record",
    "RecordRow",
    "Sample",
    "Sweep",
    "check",
    "current_record",
    "fit_slope",
    "format_params",
    "format_table",
    "load_record",
    "math_name",
    "plot_modal_energy",
    "plot_sweep",
    "plot_traces",
    "problem_params",
    "record_from_sweep",
    "record_path",
    "record_status",
    "run_sweep",
    "save_record",
    "validity_tmax",
]
