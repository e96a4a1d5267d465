"""Numerical points on the multi-dof steady states, for tests and benchmarks against the full ODE.

The steady-state records (:mod:`.steady`) and the generated evaluator of a derivation give, at a
parameter point, the states that :func:`.locked.sample` turns into a motion, and the growth rates that
a full-ODE run can be held against:

* :func:`branch_points` — the points (a_1, a_2, gamma_1, gamma_2) of a coupled branch (the 1:2
  saturation branch): the saturated amplitude and each positive root of the other amplitude squared
  from the generated ``coupled_branch``, the phases from the branch's own (sin, cos) of each gamma
  (the first from its sub-system, then the other given the first);
* :func:`stable_branch_point` — the first of them (largest amplitude first) whose generated polar
  ``jacobian`` has every eigenvalue in the left half-plane;
* :func:`single_mode_forcing` — (F, gamma) on a forced single mode of amplitude a: its sin and cos of
  gamma are proportional to 1/F, so F = |(sin, cos)| at F = 1;
* :func:`mode_sample` — :func:`.locked.sample` on a phase-locked coupled mode, at the detuning on the mode
  and with beta_1' = (omega - omega_1)/eps from the generated ``mode_<tag>`` (omega_1 = 1);
* :func:`transverse_growth` — the growth rate in tau of the envelope of the zero oscillator in the full
  ODE started on a single mode along the unstable eigenvector of ``transverse_matrix_<J>``.

Parameter values may be keyed by symbol or by name (the spec's parameters are matched by name).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp


def _by_name(spec, values: Mapping) -> tuple[dict, dict]:
    """({symbol: value}, {name: value}) of ``values`` keyed by symbols or names."""
    syms = {s.name: s for s in spec.parameters}
    by_sym = {(syms[k] if isinstance(k, str) else k): v for k, v in values.items()}
    return by_sym, {str(k): v for k, v in by_sym.items()}


def branch_points(res, mod, values: Mapping, eps: float = 0.05) -> list[tuple[dict, dict]]:
    """``[({a_1: ., a_2: .}, {gamma_1: ., gamma_2: .}), ...]`` on the coupled branch of ``res`` (one per
    positive root of the other amplitude squared, largest first); ``mod`` the generated evaluator."""
    (cb,) = res.steady.coupled_branches
    m = res.modulation
    a1, a2 = m.a
    by_sym, kw = _by_name(res.normal.spec, values)
    with np.errstate(invalid="ignore"):
        fixed, *sq = mod.coupled_branch(eps=eps, **kw)
    (g1, s1, c1), (g2, s2, c2) = cb.phase_sin_cos
    out = []
    for r in sorted((float(s) for s in sq if np.isfinite(s) and s > 0), reverse=True):
        point = by_sym | {a1: np.sqrt(r), a2: float(fixed)}
        gv1 = float(np.arctan2(float(s1.xreplace(point)), float(c1.xreplace(point))))
        first = {sp.sin(g1): np.sin(gv1), sp.cos(g1): np.cos(gv1)}
        gv2 = float(np.arctan2(float(s2.xreplace(point).xreplace(first)),
                               float(c2.xreplace(point).xreplace(first))))
        out.append(({a1: np.sqrt(r), a2: float(fixed)}, {g1: gv1, g2: gv2}))
    return out


def branch_jacobian(res, mod, amplitudes: Mapping, gammas: Mapping, values: Mapping,
                    eps: float = 0.05) -> np.ndarray:
    """The generated polar ``jacobian`` at a branch point (float array)."""
    m = res.modulation
    _by_sym, kw = _by_name(res.normal.spec, values)
    args = [amplitudes[a] for a in m.a] + [gammas[g] for g in m.gammas]
    return np.asarray(mod.jacobian(*args, eps=eps, **kw), dtype=float)


def stable_branch_point(res, mod, values: Mapping, eps: float = 0.05) -> tuple[dict, dict]:
    """The first point of :func:`branch_points` whose polar Jacobian has every eigenvalue in the left
    half-plane; AssertionError when there is none."""
    for amps, gam in branch_points(res, mod, values, eps):
        if max(np.linalg.eigvals(branch_jacobian(res, mod, amps, gam, values, eps)).real) < 0:
            return amps, gam
    raise AssertionError(f"no stable point on the saturation branch for {values}")


def single_mode_forcing(res, a: float, values: Mapping, forcing: sp.Symbol | str = "F") -> tuple[float, float]:
    """(F, gamma) of the forced single-mode steady state of amplitude ``a`` (module docstring)."""
    (sm,) = res.steady.single_modes
    spec = res.normal.spec
    by_sym, _kw = _by_name(spec, values)
    f_sym = _by_name(spec, {forcing: 1.0})[0]
    point = by_sym | f_sym | {res.modulation.a[sm.dof]: a}
    s1, c1 = (float(e.xreplace(point)) for e in sm.steady.sin_cos)
    f = float(np.hypot(s1, c1))
    return f, float(np.arctan2(s1 / f, c1 / f))


def mode_sample(res, mod, gamma0, amplitudes: tuple[float, float], values: Mapping, e: float, *,
                tmax: float | None = None, drop_shift: bool = False):
    """:func:`.locked.sample` on the coupled mode gamma = ``gamma0`` (0: in phase, pi: anti-phase) at
    amplitudes (a_1, a_2): the detuning on the mode and its frequency omega from the generated
    ``mode_<tag>``, beta_1' = (omega - 1)/eps (0 with ``drop_shift``: the wrong frequency)."""
    from . import locked

    m = res.modulation
    (cm,) = [cm for cm in res.steady.coupled_modes if cm.gamma0 == gamma0]
    tag = "in_phase" if cm.gamma0 == 0 else "anti_phase"
    by_sym, kw = _by_name(res.normal.spec, values)
    s_mode, omega = getattr(mod, f"mode_{tag}")(*amplitudes, eps=e, **kw)
    rate = 0.0 if drop_shift else (float(omega) - 1.0) / e
    return locked.sample(res, dict(zip(m.a, amplitudes)), {m.gammas[0]: float(cm.gamma0)},
                         by_sym | {cm.detuning: float(s_mode)}, e, rates={m.beta[0]: rate}, tmax=tmax)


def transverse_growth(spec, mod, values: Mapping, a: float, e: float, *, tau_end: float, rtol: float,
                      points: int = 2001, block: int = 2) -> float:
    """Growth rate in tau of the envelope sqrt(x_1^2 + x_1'^2) of the full ODE started on the single mode
    x_2 = a (at rest) with x_1 = 1e-6 along the unstable eigenvector (P, Q) of
    ``transverse_matrix_<block>`` (x_1 = P cos t - Q sin t: the frame phase is 0 at t = 0 with
    beta_2(0) = 0); two oscillators, the second alone."""
    from scipy.integrate import solve_ivp

    from .reference import full_rhs

    by_sym, kw = _by_name(spec, values)
    f = full_rhs(spec, by_sym | {spec.eps: e})
    w, v = np.linalg.eig(getattr(mod, f"transverse_matrix_{block}")(a, eps=e, **kw))
    vec = v[:, int(np.argmax(w.real))].real
    P, Q = 1e-6 * vec / np.hypot(*vec)
    tt = np.linspace(0.0, tau_end / e, points)
    s = solve_ivp(f, (0.0, tt[-1]), [P, a, -Q, 0.0], method="DOP853", rtol=rtol, atol=rtol * 1e-5, t_eval=tt)
    return float(np.polyfit(e * tt, np.log(np.hypot(s.y[0], s.y[2])), 1)[0])
