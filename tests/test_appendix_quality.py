"""The appendices read like a journal appendix, not a machine log (issue 14).

Over every ``generated/*_body.tex``: no SymPy booleans, no ASCII mathematics in the prose, no words in
capitals for emphasis, no script paths, a verification section; and unit tests of the presentation
pass (closed forms in textbook shape, booleans refused), of the ASCII-maths typesetter and of the
verification section (current record, stale record, none).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import sympy as sp

from perturb import verify
from perturb.codegen.ascii_math import to_tex
from perturb.codegen.latex import error_plot, verification
from perturb.codegen.latex_printing import AppendixLatexPrinter
from perturb.codegen.presentation import PresentationError, closed_form, present
from perturb.log import Step

ROOT = Path(__file__).resolve().parent.parent
BODIES = sorted((ROOT / "generated").glob("*_body.tex"))

#: acronyms that may stand in capitals
ACRONYMS = {"ODE", "ODES", "PDE", "PDES", "FFT", "DOP853", "RK45", "LATEX", "NUMPY", "JSON", "IVP"}

_MATH_ENVS = re.compile(r"\\begin\{(align\*|picture|tabular)\}.*?\\end\{\1\}", re.DOTALL)
_INLINE = re.compile(r"\$[^$]*\$")
_TEXTTT = re.compile(r"\\texttt\{[^}]*\}")


def prose_of(tex: str) -> str:
    """The running text of a body: comments, display maths, inline maths and \\texttt removed."""
    tex = "\n".join(line for line in tex.splitlines() if not line.lstrip().startswith("%"))
    tex = _MATH_ENVS.sub(" ", tex)
    tex = _INLINE.sub(" ", tex)
    tex = _TEXTTT.sub(" ", tex)
    tex = re.sub(r"\\label\{[^}]*\}", " ", tex)
    return re.sub(r"\\[A-Za-z]+\*?", " ", tex)     # commands (\subsection*, \item) are not prose


def test_there_are_bodies():
    assert len(BODIES) >= 7


@pytest.mark.parametrize("path", BODIES, ids=[p.stem for p in BODIES])
def test_no_sympy_booleans(path):
    tex = path.read_text()
    assert r"\text{False}" not in tex and r"\text{True}" not in tex


@pytest.mark.parametrize("path", BODIES, ids=[p.stem for p in BODIES])
def test_no_ascii_maths_in_prose(path):
    text = prose_of(path.read_text())
    bad = []
    for pattern in (r"\*", r"\bepsi?\b", r"\w\.\.\w", r"\b[A-Za-z]\w*_\w", r"\b[A-Za-z]\w* ?= ?[A-Za-z0-9]\w*\b",
                    r"\b(tau|beta|gamma|alpha|delta|omega|mu|rho|sqrt)\b", r"\^", r"<=|>="):
        bad += [m.group(0) for m in re.finditer(pattern, text)]
    assert bad == []


@pytest.mark.parametrize("path", BODIES, ids=[p.stem for p in BODIES])
def test_no_shouted_words(path):
    text = prose_of(path.read_text())
    shouted = {w for w in re.findall(r"\b[A-Z][A-Z0-9]{3,}\b", text) if w not in ACRONYMS}
    assert shouted == set()


@pytest.mark.parametrize("path", BODIES, ids=[p.stem for p in BODIES])
def test_no_script_paths(path):
    name = path.stem[: -len("_body")]
    tex = "\n".join(line for line in path.read_text().splitlines() if not line.startswith("%"))
    # the spec and the evaluator are named (as \texttt); no other file, and no benchmark script
    tex = tex.replace(r"\allowbreak{}", "")                 # the break points of long file names
    tex = tex.replace(f"derivations/{name}.py", "").replace(f"generated/{name}.py", "")
    tex = tex.replace(name.replace("_", r"\_"), name)
    tex = tex.replace(f"derivations/{name}.py", "").replace(f"generated/{name}.py", "")
    assert "benchmarks/" not in tex and ".py" not in tex


@pytest.mark.parametrize("path", BODIES, ids=[p.stem for p in BODIES])
def test_verification_section_present_and_plain(path):
    tex = path.read_text()
    assert r"\subsection*{Verification}" in tex
    assert "out/" not in tex and "IfFileExists" not in tex     # nothing depends on what out/ holds
    assert ("No current verification record exists" in tex) != (r"\begin{picture}" in tex)


# --- the presentation pass ---------------------------------------------------------------------

a0, tau, eps, beta0 = sp.symbols("a_0 tau epsilon beta_0", positive=True)
P = AppendixLatexPrinter(eps=eps)


def test_van_der_pol_amplitude_in_textbook_shape():
    derived = a0 / sp.sqrt(-a0**2 * (-1 + sp.exp(-tau)) / 4 + sp.exp(-tau))
    shown = closed_form(derived)
    assert P.doprint(shown) == r"\frac{2 a_{0}}{\sqrt{a_{0}^{2} + \left(4 - a_{0}^{2}\right) e^{- \tau}}}"
    assert sp.simplify(shown - derived) == 0


def test_constant_terms_merged_with_the_initial_value():
    S = a0**2 * sp.exp(tau) - a0**2 + 4
    derived = (-7 * a0**2 * eps / 64 - 7 * a0**2 * eps / (-16 * a0**2 + 16 * a0**2 * sp.exp(-tau) - 64 * sp.exp(-tau))
               + beta0 - eps * tau / 16 - eps * sp.log(4 * sp.exp(tau) / S) / 16)
    shown = closed_form(derived)
    constants = [t for t in sp.Add.make_args(shown) if not t.has(tau)]
    assert constants == [beta0]                      # three constant terms became beta_0 alone
    for point in ({a0: 0.7, tau: 0.3, eps: 0.1, beta0: 0.2}, {a0: 1.9, tau: 2.5, eps: 0.05, beta0: -1.0}):
        assert abs(complex((shown - derived).evalf(30, subs=point))) < 1e-20


def test_closed_form_never_takes_a_negative_content_out_of_a_root():
    """(c X)^p = c^p X^p only for c > 0: 1/sqrt(a0^2 e^{-tau} - 4) is real and positive for a0 = 3,
    tau = 0.1 (a0^2 e^{-tau} > 4), and must not become -i/sqrt(4 - a0^2 e^{-tau}) (= minus the value)."""
    for derived in (1 / sp.sqrt(a0**2 * sp.exp(-tau) - 4), sp.sqrt(sp.exp(-tau) - 1) * a0,
                    (a0**2 * sp.exp(-tau) - 4) ** sp.Rational(1, 3)):
        shown = closed_form(derived)
        for point in ({a0: 3.0, tau: 0.1}, {a0: 1.0, tau: 0.5}, {a0: 2.5, tau: 2.0}):
            assert abs(complex((shown - derived).evalf(30, subs=point))) < 1e-20, (derived, shown, point)


def test_closed_form_leaves_what_it_cannot_improve():
    e = a0 * sp.cos(tau) + 1
    assert closed_form(e) == e


def test_a_sympy_boolean_is_refused_by_name():
    with pytest.raises(PresentationError, match="Characteristics"):
        present([Step("Characteristics", "", (sp.false,))], eps=eps, order=1, line_width=72)


def test_solvability_steps_get_a_sentence():
    D1A = sp.Symbol("D_1A")
    (shown,) = present([Step("Solvability at order 1", "", (sp.Eq(D1A, a0, evaluate=False),))], eps=eps, order=1,
                       line_width=72)
    assert shown.prose


def test_long_pde_collected_truncated_and_named():
    x, t = sp.symbols("x t")
    u = sp.Function("u")(x, t)
    expr = (u.diff(t, 2) + sp.expand((1 + eps * x + eps**2 * x**2 + eps**3) * (1 + a0 + beta0 + x + t) ** 3)
            * sp.sin(t * (sp.pi + eps)) * u.diff(x, 2) + eps * u.diff(x))
    (shown,) = present([Step("Scaled", "", (sp.Eq(expr, 0, evaluate=False),))], eps=eps, order=1, line_width=72)
    main = shown.equations[0]
    assert isinstance(main.rhs, sp.Order)                 # expanded to the derivation's order
    assert not main.lhs.has(eps**2)
    names = [e.lhs.name for e in shown.equations[2:] if isinstance(e, sp.Eq)]
    assert "Omega" in names and "c_{20}" in names           # phase kept whole, long coefficient named


def test_term_order_as_written():
    t = sp.Symbol("t")
    x = sp.Function("x")(t)
    assert P.doprint(x.diff(t, 2) + x + eps * x**3) == r"\frac{d^{2} x}{d t^{2}} + x + \varepsilon x^{3}"
    assert P.doprint(sp.exp(-sp.I * tau) / 2) == r"\frac{e^{- i \tau}}{2}"


# --- plain-text descriptions -----------------------------------------------------------------

@pytest.mark.parametrize("text, tex", [
    ("scaled length amplitude, beta_d/l0 = eps*beta", r"scaled length amplitude, $\beta_{d}/l_{0} = \varepsilon \beta$"),
    ("The approximation x(t) = x_0 + eps x_1 + ... with the amplitudes",
     r"The approximation $x(t) = x_{0} + \varepsilon x_{1} + \dots$ with the amplitudes"),
    ("Autonomous polar modulation equations gamma = 2*beta.", r"Autonomous polar modulation equations $\gamma = 2 \beta$."),
    ("initial first-harmonic amplitude a(0)", r"initial first-harmonic amplitude $a(0)$"),
    ("a linear system (closed form)", "a linear system (closed form)"),
])
def test_ascii_maths_typeset(text, tex):
    assert to_tex(text) == tex


# --- the verification section --------------------------------------------------------------------

def _record(order: int, sha: str) -> verify.Record:
    rows = tuple(verify.RecordRow(e, 0.05 * e**order, 0.05, 1e-10, True, "DOP853") for e in (0.1, 0.05, 0.025))
    return verify.Record(name="demo", sha256=sha, order=order, expected=float(order), band=(order - 0.2, order + 0.2),
                         slope=float(order), intercept=-3.0, ok=True, tmax=None, rows=rows)


def test_verification_from_a_current_record(tmp_path):
    verify.save_record(_record(2, "a" * 64), tmp_path)
    v = verification("demo", 2, "a" * 64, tmp_path)
    assert v["current"] and len(v["rows"]) == 3 and r"\begin{picture}" in v["plot"]
    assert verification("demo", 2, "a" * 64, tmp_path) == v          # deterministic text


@pytest.mark.parametrize("order, sha, why", [(1, "a" * 64, "order 2, derived order 1"),
                                             (2, "b" * 64, "spec changed")])
def test_a_stale_record_is_not_shown(tmp_path, order, sha, why):
    verify.save_record(_record(2, "a" * 64), tmp_path)
    v = verification("demo", order, sha, tmp_path)
    assert not v["current"] and "No current verification record exists" in v["text"] and why in v["text"]


def test_no_record(tmp_path):
    v = verification("demo", 1, "a" * 64, tmp_path)
    assert not v["current"] and "none is stored" in v["text"]


def test_error_plot_is_deterministic_text():
    p = error_plot((0.1, 0.05), (1e-3, 2.6e-4), 1.94, -2.4, 2.0)
    assert p == error_plot((0.1, 0.05), (1e-3, 2.6e-4), 1.94, -2.4, 2.0)
    assert p.startswith(r"\setlength{\unitlength}") and p.count(r"\circle*{1.6}") == 2
