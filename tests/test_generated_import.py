"""Every generated module imports in a fresh interpreter with the default limits (issue 12: a 1.44 MB
module failed with RecursionError during compilation), with numpy as its only third-party import."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODULES = sorted(p.stem for p in (ROOT / "generated").glob("*.py") if p.stem != "__init__")


def test_there_are_generated_modules():
    assert len(MODULES) >= 7


@pytest.mark.parametrize("name", MODULES)
def test_imports_in_a_fresh_interpreter(name):
    code = ("import sys\n"
            "assert sys.getrecursionlimit() == 1000, sys.getrecursionlimit()\n"
            "for blocked in ('sympy', 'scipy', 'mpmath', 'jinja2', 'perturb'):\n"
            "    sys.modules[blocked] = None\n"
            f"import generated.{name} as m\n"
            "print(len(m.__all__))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout) > 0
