"""The harmonic string's order-2 derivation time, as ratios measured in one run (issue 10: under 30 s).

    python benchmarks/harmonic_order2_derivation.py [--old COMMIT]

Each timing is a fresh interpreter (no SymPy cache carried over), wall and CPU seconds (the machine is shared:
CPU time is the steadier figure; the ratios are of runs made one after the other here):

* ``order 1``: the spec's whole derivation at order 1 (``compile(spec, 1)``: every pass to the ModuleIR);
* ``order 2``: the same at order 2 (the order-2 pass runs the chain's order loop, ``HarmonicChainOrders``);
* ``chain (new)``: ``second_order_chain.derive(spec)`` alone (its own order-2 time scales included; the scaled
  problem excluded);
* ``chain (old)``: the same function of the SymPy-expression prototype (``--old``, default 105e01c, the commit
  before the representation changed; read from git history), when git can show it.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COMPILE = """
import sys; sys.path.insert(0, {root!r})
from perturb.registry import load
from pathlib import Path
load("vertical_string_harmonic", Path({root!r})).artefacts({order}).module_ir()
"""

CHAIN = """
import sys, importlib.util; sys.path.insert(0, {root!r})
import perturb.continuum
from perturb.registry import load
from pathlib import Path
if {path!r}:
    s = importlib.util.spec_from_file_location("perturb.continuum._old_chain", {path!r})
    mod = importlib.util.module_from_spec(s); sys.modules[s.name] = mod; s.loader.exec_module(mod)
else:
    import perturb.continuum.second_order_chain as mod
spec = load("vertical_string_harmonic", Path({root!r}))
spec.scaled()
import time; t0 = time.process_time(); mod.derive(spec); print(time.process_time() - t0)
"""


def _run(code: str) -> tuple[float, float, str]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), out.strip()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--old", default="105e01c", help="commit of the prototype chain derivation")
    args = ap.parse_args()
    rows = []
    for order in (1, 2):
        wall, cpu, _ = _run(COMPILE.format(root=str(ROOT), order=order))
        rows.append((f"order {order} (whole derivation)", wall, cpu))
    wall, cpu, inner = _run(CHAIN.format(root=str(ROOT), path=""))
    rows.append(("chain (new), derive() alone", wall, float(inner)))
    old = subprocess.run(["git", "-C", str(ROOT), "show", f"{args.old}:perturb/continuum/second_order_chain.py"],
                         check=False, capture_output=True, text=True)
    if old.returncode == 0:
        with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
            f.write(old.stdout)
        wall, cpu, inner = _run(CHAIN.format(root=str(ROOT), path=f.name))
        rows.append((f"chain (old, {args.old}), derive() alone", wall, float(inner)))
    print(f"{'run':40s} {'wall s':>8s} {'CPU s':>8s}")
    for name, wall, cpu in rows:
        print(f"{name:40s} {wall:8.1f} {cpu:8.1f}")
    print(f"order 2 / order 1 (CPU): {rows[1][2] / rows[0][2]:.2f}")
    if len(rows) > 3:
        print(f"chain old / new (CPU): {rows[3][2] / rows[2][2]:.2f}")


if __name__ == "__main__":
    main()
