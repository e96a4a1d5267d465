"""Wall time of ``perturb check NAME`` with the committed generated/ module against a fresh derivation.

    python benchmarks/check_reuse.py                          # vertical_string_linear
    python benchmarks/check_reuse.py duffing mathieu          # other derivations

For each NAME, in the same run and one after the other: ``perturb check NAME`` (imports
generated/NAME.py when its spec hash is current) and ``perturb check NAME --rederive`` (derives the spec
first, as every check did before), each in a fresh interpreter with figures into a temporary directory.
Prints both wall times and their ratio; the absolute times depend on the machine's load, the ratio much
less.  Exits 1 if generated/NAME.py is not current (then both runs derive, and the ratio means nothing).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed(args: list[str]) -> tuple[float, str]:
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "perturb.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"perturb {' '.join(args)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return time.perf_counter() - start, proc.stderr


def main(names: list[str]) -> int:
    print(f"{'derivation':<26} {'reuse':>8} {'rederive':>9} {'ratio':>6}")
    for name in names:
        with tempfile.TemporaryDirectory() as out:
            reuse, log = timed(["check", name, "--out", out])
            if "not re-derived" not in log:
                print(f"{name}: generated/{name}.py is not current; run `perturb regen {name}` first")
                return 1
            fresh, _ = timed(["check", name, "--rederive", "--out", out])
        print(f"{name:<26} {reuse:7.1f}s {fresh:8.1f}s {fresh / reuse:5.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["vertical_string_linear"]))
