"""Regenerate the cached string references of the tests (tests/data/*.npz).

    python benchmarks/string_fixtures.py              # both files below
    python benchmarks/string_fixtures.py kernels      # tests/data/harmonic_kernel_reference.npz
    python benchmarks/string_fixtures.py sweeps       # tests/data/string_sweep_references.npz
    python benchmarks/string_fixtures.py harmonic2    # tests/data/harmonic2_sweep_references.npz
    python benchmarks/string_fixtures.py band         # tests/data/harmonic_2pi_band_references.npz

*Sweeps* (tests/test_string_verify.py, tests/test_second_order.py): the full moving-string PDE of the
linear string's eps-sweeps (``STRING_SWEEPS`` in tests/codegen_fixtures.py: paper_case_i, solve_string at
tol 1e-7 on 241 x 17 points, eleven solves, a few minutes); the tests check the stored case description
against their own and recompute two of the solves live.

*Kernels*:
``test_generated_harmonic_amplitudes_match_the_mpmath_kernel_up_to_tau_6`` compares the generated harmonic
evaluator with the derivation's closed-form chain kernels K_kj(tau) (``chain_numeric.kernel_function``:
the finite sums of the exact solution, evaluated by mpmath at 50 digits), for k in (1, 2, 10, 100, 1000,
2000), j = 1..8 and tau in (2, 4, 6, -1) at beta = 1/2, mu = 2/5, delta = 3/10 (``KERNELS`` in the test
file).  Building the 48 sums takes about half a minute; the file stores them (rounded to complex128: the
test's tolerance is 1e-10) with their inputs, and ``test_cached_kernels_are_the_closed_form_sums``
recomputes two of them and checks the inputs against its own.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mpmath
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from test_string_engine import KERNEL_REFERENCE, KERNELS, kernel_case

from perturb.continuum.chain_numeric import kernel_function


def kernels() -> None:
    from derivations.vertical_string_harmonic import problem

    sol, vals = kernel_case(problem.analyse())
    table = np.zeros((len(KERNELS["tau"]), len(KERNELS["k"]), len(KERNELS["j"])), dtype=complex)
    for ik, kk in enumerate(KERNELS["k"]):
        for ij, j in enumerate(KERNELS["j"]):
            f = kernel_function(sol, vals, kk, j)
            for it, t in enumerate(KERNELS["tau"]):
                with mpmath.workdps(50):
                    table[it, ik, ij] = complex(f(mpmath.mpf(t)))
    KERNEL_REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(KERNEL_REFERENCE, kernel=table,
                        exact=np.array([KERNELS["exact"][n] for n in sorted(KERNELS["exact"])]),
                        **{key: np.array(KERNELS[key]) for key in ("k", "j", "tau")})
    print(f"wrote {KERNEL_REFERENCE.relative_to(ROOT)}: {table.shape}")


def sweeps() -> None:
    from codegen_fixtures import write_sweep_references

    print(f"wrote {write_sweep_references().relative_to(ROOT)}")


def harmonic2() -> None:
    """The harmonic string's order-1/order-2 eps-sweeps at alpha = 3 (tests/test_second_order_harmonic.py
    HARMONIC2_SWEEPS: eight full-PDE solves at tol 1e-7, about 20 s)."""
    from test_second_order_harmonic import write_harmonic2_references

    print(f"wrote {write_harmonic2_references().relative_to(ROOT)}")


def band() -> None:
    """The in-band check cases of vertical_string_harmonic_2pi (tests/test_continua_2pi.py: alpha_2 = 1,
    mode-1 and multi-mode data on t <= T/eps, T the evaluator's own horizon (perturb.verify.validity_tmax),
    every eps of check_eps on the check's grid: eight full-PDE solves, about half a minute)."""
    from test_continua_2pi import write_band_references

    print(f"wrote {write_band_references().relative_to(ROOT)}")


def main(argv: list[str]) -> None:
    for what in argv or ["kernels", "sweeps", "harmonic2"]:
        {"kernels": kernels, "sweeps": sweeps, "harmonic2": harmonic2, "band": band}[what]()


if __name__ == "__main__":
    main(sys.argv[1:])
