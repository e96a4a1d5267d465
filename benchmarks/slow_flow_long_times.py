"""Cost of the slow-flow evaluators at long times, against the wave-1 modules (commit 4fa5713), same run.

    python benchmarks/slow_flow_long_times.py

For T = 1e2 .. 1e7 (eps = 0.1) times ``duffing_forced.x(np.array([0, T]))`` and
``internal_resonance_12.x(...)`` with the current generated modules and with the wave-1 ones (copied
out of git; skipped for a T where wave 1 would take more than about a minute, i.e. T >= 1e6).
Prints seconds and the ratio wave-1 / now; 'refused' when the current evaluator stops at its work bound
(a RuntimeError naming it), which it does in well under a second.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _time(f, T):
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            f(np.array([0.0, T]), eps=0.1)
        return time.perf_counter() - start, "ok"
    except RuntimeError:
        return time.perf_counter() - start, "refused"


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        pkg = Path(tmp) / "wave1_generated"
        pkg.mkdir()
        (pkg / "__init__.py").write_text("")
        names = ("duffing_forced", "internal_resonance_12")
        for name in names:
            src = subprocess.run(["git", "show", f"4fa5713:generated/{name}.py"], cwd=ROOT, check=True,
                                 capture_output=True).stdout
            (pkg / f"{name}.py").write_bytes(src)
        sys.path.insert(0, tmp)
        print(f"{'module':24s} {'T':>8s} {'now [s]':>10s} {'wave 1 [s]':>11s} {'ratio':>8s}")
        for name in names:
            now = importlib.import_module(f"generated.{name}")
            old = importlib.import_module(f"wave1_generated.{name}")
            for T in (1e2, 1e3, 1e4, 1e5, 1e6, 1e7):
                t_now, state = _time(now.x, T)
                if T < 1e6:
                    t_old, _ = _time(old.x, T)
                    ratio = f"{t_old / t_now:8.1f}"
                    old_text = f"{t_old:11.3f}"
                else:
                    old_text, ratio = f"{'(skipped)':>11s}", f"{'':>8s}"
                print(f"{name:24s} {T:8.0e} {t_now:10.3f} {old_text} {ratio}  {state}")


if __name__ == "__main__":
    main()
