"""The LaTeX appendices compile with pdflatex, without errors and without lines running off the page.

Every ``generated/NAME.tex`` (and fixture appendices, including one with deliberately huge equations)
is compiled with ``pdflatex -halt-on-error``; the log must have no ``!`` error and no ``Overfull \\hbox``
wider than OVERFULL_PT.  Without pdflatex these tests fail when ``CI`` is set and skip otherwise.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import sympy as sp
from codegen_fixtures import a, eps, harmonic_ir, logistic_ir, t

from perturb.codegen import render
from perturb.codegen.latex import escape
from perturb.log import Derivation

ROOT = Path(__file__).resolve().parent.parent
OVERFULL_PT = 3.0
PDFLATEX = shutil.which("pdflatex")


def need_pdflatex() -> None:
    if PDFLATEX is None:
        if os.environ.get("CI"):
            pytest.fail("pdflatex is not installed (CI must install texlive-latex-base)")
        pytest.skip("pdflatex not installed")


def compile_problems(tex: Path) -> list[str]:
    """Compile ``tex`` in its directory; return the LaTeX errors and the overfull boxes > OVERFULL_PT."""
    proc = subprocess.run([PDFLATEX, "-interaction=nonstopmode", "-halt-on-error", tex.name], cwd=tex.parent,
                          capture_output=True, text=True, errors="replace", timeout=120, check=False)
    log = tex.with_suffix(".log").read_text(errors="replace")
    problems = [line for line in log.splitlines() if line.startswith("!")]
    for m in re.finditer(r"Overfull \\hbox \(([0-9.]+)pt too wide\)([^\n]*)", log):
        if float(m.group(1)) > OVERFULL_PT:
            problems.append(m.group(0))
    if proc.returncode != 0 and not problems:
        problems.append(f"pdflatex exited with {proc.returncode}")
    if not tex.with_suffix(".pdf").is_file():
        problems.append("no PDF written")
    return problems


def long_ir():
    """A log with equations far wider than a page, to exercise line breaking."""
    b, c, d = sp.symbols("b c d")
    log = Derivation("Long equations")
    big = sp.expand((a + b + c + d + t) ** 5)
    log.add("A long sum", "Broken after whole terms.", sp.Eq(sp.Symbol("y"), big))
    log.add("A long product", "", sp.Eq(sp.Symbol("z"), sp.Rational(3, 7) * eps * sp.cos(t) * sp.expand((a + b + c) ** 5)))
    log.add("A long fraction", "", sp.Eq(sp.Symbol("w"), sp.expand((a + b + c + d) ** 4) / (1 + a**2)))
    log.add("A long left-hand side", "", sp.Eq(sp.expand((a + b + c + d) ** 4), 0), big)
    log.add("Several aligned", "with tags", sp.Eq(sp.Symbol("u"), a), sp.Eq(sp.Symbol("v"), sp.expand((a + b + c) ** 4)),
            labels=("short", "long"))
    ir = harmonic_ir("long")
    return type(ir)(**{**ir.__dict__, "derivation": log})


FIXTURES = {"harmonic": harmonic_ir, "logistic": logistic_ir, "long": long_ir}
GENERATED = sorted(p for p in (ROOT / "generated").glob("*.tex") if not p.name.endswith("_body.tex"))


@pytest.mark.parametrize("name", sorted(FIXTURES))
def test_fixture_appendix_compiles(name, tmp_path):
    need_pdflatex()
    ir = FIXTURES[name]()
    files = render(ir, source=f"derivations/{name}.py", sha256="0" * 64)
    (tmp_path / f"{name}.tex").write_bytes(files[f"{name}.tex"])
    assert compile_problems(tmp_path / f"{name}.tex") == []


@pytest.mark.parametrize("path", GENERATED, ids=[p.stem for p in GENERATED])
def test_generated_appendix_compiles(path, tmp_path):
    need_pdflatex()
    shutil.copy(path, tmp_path / path.name)
    assert compile_problems(tmp_path / path.name) == []


def test_bodies_input_into_a_paper(tmp_path):
    """The ``_body.tex`` files are \\input-able into a document of the author's (one run for all)."""
    need_pdflatex()
    bodies = []
    for name, make in sorted(FIXTURES.items()):
        files = render(make(), source=f"derivations/{name}.py", sha256="0" * 64)
        (tmp_path / f"{name}_body.tex").write_bytes(files[f"{name}_body.tex"])
        bodies.append(f"{name}_body")
    for p in sorted((ROOT / "generated").glob("*_body.tex")):
        shutil.copy(p, tmp_path / p.name)
        bodies.append(p.stem)
    paper = ("\\documentclass{article}\n\\usepackage{amsmath,amssymb,graphicx}\n\\begin{document}\n"
             "Main text.\n\\appendix\n" + "".join(f"\\input{{{b}}}\n" for b in bodies) + "\\end{document}\n")
    (tmp_path / "paper.tex").write_text(paper)
    problems = compile_problems(tmp_path / "paper.tex")
    assert [p for p in problems if not p.startswith("Overfull")] == []


def test_appendix_renders_every_step_of_the_log():
    ir = long_ir()
    tex = render(ir, source="derivations/long.py", sha256="0" * 64)["long.tex"].decode()
    for step in ir.derivation:
        assert f"\\subsection*{{{escape(step.title)}}}" in tex
    assert tex.count("\\begin{align*}") == len(ir.derivation) + 1   # a long left-hand side: own align
    assert "\\tag{short}" in tex and "\\tag{long}" in tex
    assert "\\usepackage{breqn}" not in tex and "\\documentclass" in tex
    body = render(ir, source="derivations/long.py", sha256="0" * 64)["long_body.tex"].decode()
    assert "\\documentclass" not in body and "\\begin{document}" not in body
    assert "IfFileExists" not in body and "out/" not in body        # nothing depends on out/
    assert "No current verification record exists" in body          # no record for a fixture


def test_tags():
    from perturb.codegen.latex import escape_tag

    assert escape_tag("O(eps^2), eq_1") == r"O($\varepsilon^{2}$), eq\_1"


def test_escape_plain_text_keeps_math():
    assert escape("a_b & 50% $x_1^2$ ε") == r"a\_b \& 50\% $x_1^2$ $\varepsilon$"
    assert escape("$\\varepsilon$-sweep") == "$\\varepsilon$-sweep"
