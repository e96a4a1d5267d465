"""The calls on which every shipped evaluator must give the wave-1 numbers (``tests/test_same_numbers.py``).

``CASES`` is a list of ``(key, module, function, args, kwargs)``; ``benchmarks/wave1_values.py``
evaluates them with the modules of commit 4fa5713 (``git show 4fa5713:generated/NAME.py``) and stores
the results in ``tests/data/wave1_values.npz`` under ``key``.  Grids: a few hundred points over the
validity interval, plus a parameter point off the defaults.
"""

from __future__ import annotations

import numpy as np

WAVE1 = "4fa5713"
MODULES = ("duffing", "duffing_forced", "internal_resonance_12", "mathieu", "van_der_pol",
           "vertical_string_linear", "vertical_string_harmonic")

_t = np.linspace(0.0, 10.0, 201)
_tau = np.linspace(0.0, 1.0, 39)
_a = np.linspace(0.1, 2.0, 39)
_beta = np.linspace(-1.0, 1.0, 39)

CASES: list = []


def _add(module, function, *args, **kwargs):
    key = f"{module}.{function}.{sum(1 for c in CASES if c[1] == module and c[2] == function)}"
    CASES.append((key, module, function, args, kwargs))


# --- oscillators ---------------------------------------------------------------------------------
for _m in ("duffing", "duffing_forced", "internal_resonance_12", "mathieu", "van_der_pol"):
    _add(_m, "x", _t, eps=0.1)
    _add(_m, "xdot", _t, eps=0.1)
    _add(_m, "amplitudes", _tau, eps=0.1)
    _add(_m, "validity_time", eps=0.05)
_add("duffing", "x", _t, eps=0.05, a0=0.7, beta0=0.4)
_add("duffing", "modulation", _tau, _a, _beta, eps=0.1)
_add("duffing", "backbone", _a, eps=0.1)
_add("duffing_forced", "x", _t * 2, eps=0.05, mu=0.3, alpha=-0.5, k=2.0, sigma=-0.7, a0=0.4, beta0=1.0)
_add("duffing_forced", "slow_flow", _tau * 3, eps=0.1, a0=0.2, beta0=0.5)
_add("duffing_forced", "modulation", _tau, _a, _beta, eps=0.1)
_add("duffing_forced", "modulation_autonomous", _a, _beta, eps=0.1)
_add("duffing_forced", "jacobian", _a, _beta, eps=0.1)
_add("duffing_forced", "backbone", _a, eps=0.1)
_add("duffing_forced", "frequency_response", _a, eps=0.1)
_add("duffing_forced", "detuning_branches", _a, eps=0.1)
_add("duffing_forced", "stability", _a, eps=0.1)
_add("internal_resonance_12", "x", _t, eps=0.08, sigma=-0.3, a1_0=0.6, a2_0=0.9, beta2_0=0.7)
_add("internal_resonance_12", "slow_flow", _tau * 2, eps=0.1)
_add("internal_resonance_12", "modulation", _tau, _a, _a[::-1], _beta, _beta[::-1], eps=0.1)
_add("internal_resonance_12", "modulation_autonomous", _a, _a[::-1], _beta, eps=0.1)
_add("internal_resonance_12", "jacobian", _a, _a[::-1], _beta, eps=0.1)
_add("mathieu", "x", _t, eps=0.1, delta_1=0.2, delta_2=0.5)
_add("mathieu", "slow_flow", _tau * 3, eps=0.1, delta_1=0.25)
_add("mathieu", "modulation", _tau, _a, _beta, eps=0.1)
_add("mathieu", "modulation_autonomous", _a, _beta, eps=0.1)
_add("mathieu", "jacobian", _a, _beta, eps=0.1)
_add("mathieu", "transition_curves", eps=0.1)
_add("van_der_pol", "x", _t, eps=0.1, a0=1.5, beta0=-0.3)
_add("van_der_pol", "modulation", _tau, _a, _beta, eps=0.1)
_add("van_der_pol", "backbone", _a, eps=0.1)
_add("van_der_pol", "steady_states", eps=0.1)

# --- strings -------------------------------------------------------------------------------------
_x = np.linspace(0.0, 0.5, 11)[:, None]
_ts = np.linspace(0.0, 40.0, 17)[None, :]
_lin = {"eps": 0.02, "v": 1.0, "mu": 1.0, "l0": 0.5, "a": [1.0, 0.5], "b": [0.3]}
_add("vertical_string_linear", "u", _x, _ts, **_lin)
_add("vertical_string_linear", "u", _x * 0.18, _ts, **{**_lin, "v": -0.5, "a": [0.2, 0.1, 0.05]})
_add("vertical_string_linear", "amplitudes", _tau * 0.8, eps=0.02, mu=1.0, l0=0.5, a=[1.0, 0.5], b=[0.3])
_add("vertical_string_linear", "validity_time", eps=0.02)
_har = {"eps": 0.02, "beta": 0.5, "mu": 1.0, "delta": 0.3, "a": [1.0, 0.5], "b": [0.2]}
_xh = np.linspace(0.0, 0.9, 10)[:, None]
_add("vertical_string_harmonic", "u", _xh, _ts, **_har)
_add("vertical_string_harmonic", "u", _xh, _ts, **_har, modes=16)
_add("vertical_string_harmonic", "u", _xh, _ts, **{**_har, "beta": 3.0, "delta": 0.1}, gamma=0.4)
_add("vertical_string_harmonic", "amplitudes", _tau * 0.8, **_har, modes=24)
_add("vertical_string_harmonic", "alpha", np.array([0.5, 1.0, 3.0]), np.array([1.0, 2.0, 0.5]),
     np.array([0.3, -0.2, 1.0]))


def evaluate(module, case) -> np.ndarray:
    """The result of one case as one float/complex array (tuples of outputs are stacked)."""
    _, _, function, args, kwargs = case
    out = getattr(module, function)(*args, **kwargs)
    if isinstance(out, tuple):
        out = np.stack([np.asarray(o, dtype=complex if np.iscomplexobj(o) else float) for o in out])
    return np.asarray(out)
