"""Write tests/data/wave1_values.npz: the values of the wave-1 evaluators (commit 4fa5713) on the
calls of tests/data/wave1_cases.py, for tests/test_same_numbers.py.

    python benchmarks/wave1_values.py

Each ``generated/NAME.py`` of that commit is copied out of git into a temporary package (the wave-1
modules are self-contained) and imported; warnings are silenced (the cases stay inside the regimes).
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "data"))
import wave1_cases as W


def main() -> None:
    values = {}
    with tempfile.TemporaryDirectory() as tmp:
        pkg = Path(tmp) / "wave1_generated"
        pkg.mkdir()
        (pkg / "__init__.py").write_text("")
        for name in W.MODULES:
            src = subprocess.run(["git", "show", f"{W.WAVE1}:generated/{name}.py"], cwd=ROOT, check=True,
                                 capture_output=True).stdout
            (pkg / f"{name}.py").write_bytes(src)
        sys.path.insert(0, tmp)
        for case in W.CASES:
            module = importlib.import_module(f"wave1_generated.{case[1]}")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                values[case[0]] = W.evaluate(module, case)
    out = ROOT / "tests" / "data" / "wave1_values.npz"
    np.savez_compressed(out, **values)
    print(f"wrote {out.relative_to(ROOT)}: {len(values)} arrays, {out.stat().st_size} bytes")


if __name__ == "__main__":
    main()
