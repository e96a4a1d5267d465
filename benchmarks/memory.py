"""Peak memory of the string evaluators on many scattered points (issue 13: O(block), not O(points x modes)).

    python benchmarks/memory.py            # every case, each in its own subprocess
    python benchmarks/memory.py --quick    # the acceptance case only (2e6 points x 32 modes, linear)

Each case runs in a fresh ``python`` subprocess that imports the generated module, builds its inputs,
records its peak resident set size (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) as the baseline, calls
the evaluator once, and reports the peak again; the increment is the evaluator's own.  Acceptance:
``vertical_string_linear.u`` on 2e6 scattered (x, t) with data in 32 modes stays under 1 GB peak RSS
(wave 1: ~3 GB; 15.1 GB for 1e7 points).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time, warnings
import numpy as np
sys.path.insert(0, {root!r})
import generated.{module} as m
warnings.simplefilter("ignore")
eps = 0.02
rng = np.random.default_rng(0)
t = rng.uniform(0, 1 / eps, {points})
xi = rng.uniform(0, 1, t.size)
x = xi * {length}
a = 1.0 / np.arange(1, {data} + 1) ** 2
b = np.zeros({data})
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
try:
    u = m.u(x, t, eps=eps, a=a, b=b, modes={modes}, **{params})
    ok, what = bool(np.all(np.isfinite(u))), ""
except (MemoryError, ValueError) as exc:
    ok, what = False, f"{{type(exc).__name__}}: {{exc}}"
seconds = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"base_mb": base / 1024, "peak_mb": peak / 1024, "seconds": seconds, "ok": ok, "error": what}}))
"""

LINEAR = {"module": "vertical_string_linear", "params": {"v": 1.0, "mu": 1.0, "l0": 0.5}, "length": "(0.5 + eps * t)"}
HARMONIC = {"module": "vertical_string_harmonic", "params": {"beta": 1.0, "mu": 1.0, "delta": 0.0, "order": 1},
            "length": "(1 + eps * np.sin(np.pi * t))"}

CASES = [
    ("linear u, 2e6 scattered points, data in 32 modes", LINEAR, 2_000_000, 32, None, 1024.0),
    ("harmonic u, 2e6 scattered points, 32-mode data, every mode (closed form)", HARMONIC, 2_000_000, 32, None,
     1024.0),
    ("harmonic u, 2e6 scattered points, modes=32", HARMONIC, 2_000_000, 32, 32, 1024.0),
    # wave 1 on 1e6 points: _ArrayMemoryError (30.5 GiB); the blocks make memory independent of the points
    # (the time is ~8 s per 2e4 points: 2048 complex exponentials and multiply-adds per point and mode)
    ("harmonic u, 1e5 scattered points, modes=2048", HARMONIC, 100_000, 32, 2048, 1024.0),
    ("linear u, 1e7 scattered points, data in 32 modes (wave 1: 15.1 GB)", LINEAR, 10_000_000, 32, None, None),
]


def run(case: dict, points: int, data: int, modes) -> dict:
    code = CHILD.format(root=str(ROOT), module=case["module"], points=points, length=case["length"], data=data,
                        modes=modes, params=case["params"])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    quick = "--quick" in sys.argv
    failed = False
    print(f"{'case':88s} {'peak RSS':>10s} {'evaluator':>10s} {'time':>8s}")
    for label, case, points, data, modes, limit in CASES[:1] if quick else CASES:
        r = run(case, points, data, modes)
        status = "" if r["ok"] else f"  ({r['error'] or 'non-finite values'})"
        if limit is not None:
            good = r["ok"] and r["peak_mb"] < limit
            failed |= not good
            status += f"  {'OK' if good else 'FAIL'} (< {limit:.0f} MB)"
        print(f"{label:88s} {r['peak_mb']:8.0f} MB {r['peak_mb'] - r['base_mb']:7.0f} MB {r['seconds']:7.1f}s{status}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
