"""Regenerate the cached references of tests/test_chain_numeric.py (tests/data/*.npz).

    python benchmarks/chain_fixtures.py            # rewrite tests/data/chain_singularity_reference.npz

The reference of ``test_fft_size_accounts_for_the_order_of_the_singularity`` is the 3000-mode Galerkin
truncation (eigen-decomposition of a 3000 x 3000 Hermitian matrix, about two minutes) of the string's chain
with alpha = 1/2, data a_j = 0.5/j^2 in 32 modes, at tau = 0.3, 0.86, 1.0 (the solution occupies about 500
modes there, so the truncation holds it to round-off).  The test compares the FFT evaluators with it in
milliseconds; the file stores the inputs too, and the test checks them against its own.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_chain_numeric import SINGULARITY, string_chain

from perturb.continuum.chain_numeric import truncated_amplitudes


def main() -> None:
    case = SINGULARITY
    trunc = truncated_amplitudes(string_chain(), case["values"], case["a"], case["N"], case["tau"])[: case["K"]]
    out = ROOT / "tests" / "data" / "chain_singularity_reference.npz"
    out.parent.mkdir(exist_ok=True)
    np.savez_compressed(out, amplitudes=trunc, tau=case["tau"], a=case["a"], N=case["N"],
                        values=np.array([case["values"][n] for n in sorted(case["values"])]))
    print(f"wrote {out.relative_to(ROOT)}: {trunc.shape}")


if __name__ == "__main__":
    main()
