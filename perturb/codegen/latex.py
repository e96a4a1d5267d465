"""Derivation log + module metadata → ``generated/NAME.tex`` and ``generated/NAME_body.tex``.

The appendix is a rendering of the engine's :class:`~perturb.log.Derivation`: one ``\\subsection*`` per
:class:`~perturb.log.Step` (title, prose, its equations in an ``align*`` with long sums broken after
whole terms by :meth:`~perturb.codegen.printing.AppendixLatexPrinter.lines`), then the module's
metadata (parameters, validity statement, the evaluator's functions) and the figure of the numerical
comparison written by ``perturb check`` (included through ``\\IfFileExists``, so the text stays
deterministic).  The standalone file needs only amsmath, amssymb, geometry, graphicx and hyperref.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jinja2
import sympy as sp

from .. import __version__, registry
from ..errors import PerturbError
from ..ir import ModuleIR
from .ascii_math import to_tex
from .latex_printing import AppendixLatexPrinter, visual_len
from .presentation import present
from .python import TEMPLATE_DIR


@functools.lru_cache(maxsize=1)
def latex_environment() -> jinja2.Environment:
    """jinja2 environment for the LaTeX templates, with delimiters that do not clash with TeX braces:
    ``<< var >>``, ``<% block %>``, ``<# comment #>``."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), undefined=jinja2.StrictUndefined,
        block_start_string="<%", block_end_string="%>", variable_start_string="<<",
        variable_end_string=">>", comment_start_string="<#", comment_end_string="#>",
        keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True, autoescape=False)


def _num(x: float, digits: int = 3) -> str:
    """A float for a table: ``1.234 \\cdot 10^{-3}`` style, deterministic (``digits`` significant)."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    e = math.floor(math.log10(abs(x)))
    m = x / 10**e
    if round(abs(m), digits - 1) >= 10:
        m, e = m / 10, e + 1
    if -2 <= e <= 2:
        return f"{x:.{max(digits - 1 - e, 0)}f}"
    return f"{m:.{digits - 1}f}\\cdot 10^{{{e}}}"


#: size of the error plot (picture environment, unit 1 mm)
PLOT_W, PLOT_H = 66.0, 36.0


def error_plot(eps: tuple[float, ...], errors: tuple[float, ...], slope: float, intercept: float,
               expected: float) -> str:
    """A log--log plot of ``errors`` against ``eps`` in LaTeX's own ``picture`` environment (no
    package beyond the kernel: points as ``\\circle*``, the fitted line as a ``\\qbezier``, the
    expected slope dotted through the middle point).  Text with fixed decimals: deterministic."""
    lx = [math.log10(e) for e in eps]
    ly = [math.log10(e) for e in errors]
    fit = [slope * x + intercept / math.log(10) for x in lx]   # intercept is of log (natural) error
    x0, x1 = math.floor(min(lx) * 2) / 2 - 0.1, math.ceil(max(lx) * 2) / 2 + 0.1
    ys = ly + fit
    y0, y1 = math.floor(min(ys)), math.ceil(max(ys))
    if y1 - y0 < 1:
        y1 = y0 + 1
    X = lambda v: (v - x0) / (x1 - x0) * PLOT_W
    Y = lambda v: (v - y0) / (y1 - y0) * PLOT_H
    f = lambda v: f"{v:.2f}"
    out = [r"\setlength{\unitlength}{1mm}", rf"\begin{{picture}}({f(PLOT_W + 16)},{f(PLOT_H + 12)})(-14,-9)",
           rf"\put(0,0){{\line(1,0){{{f(PLOT_W)}}}}}", rf"\put(0,0){{\line(0,1){{{f(PLOT_H)}}}}}",
           rf"\put(0,{f(PLOT_H)}){{\line(1,0){{{f(PLOT_W)}}}}}", rf"\put({f(PLOT_W)},0){{\line(0,1){{{f(PLOT_H)}}}}}"]
    for d in range(math.ceil(x0), math.floor(x1) + 1):
        out.append(rf"\put({f(X(d))},0){{\line(0,1){{1.5}}}}")
        out.append(rf"\put({f(X(d))},-2){{\makebox(0,0)[t]{{\small $10^{{{d}}}$}}}}")
    for d in range(y0, y1 + 1):
        out.append(rf"\put(0,{f(Y(d))}){{\line(1,0){{1.5}}}}")
        out.append(rf"\put(-1.5,{f(Y(d))}){{\makebox(0,0)[r]{{\small $10^{{{d}}}$}}}}")
    out.append(rf"\put({f(PLOT_W / 2)},-7.5){{\makebox(0,0)[t]{{$\varepsilon$}}}}")
    out.append(rf"\put(-12,{f(PLOT_H / 2)}){{\makebox(0,0)[r]{{}}}}")
    a, b = (X(lx[0]), Y(fit[0])), (X(lx[-1]), Y(fit[-1]))
    out.append(rf"\qbezier({f(a[0])},{f(a[1])})({f((a[0] + b[0]) / 2)},{f((a[1] + b[1]) / 2)})({f(b[0])},{f(b[1])})")
    # expected slope, dotted, through the middle of the data
    xm, ym = sum(lx) / len(lx), sum(ly) / len(ly)
    n = 40
    xa, xb = lx[0], lx[-1]
    ya, yb = ym + expected * (xa - xm), ym + expected * (xb - xm)
    if Y(ya) > -0.5 and Y(yb) > -0.5 and Y(ya) < PLOT_H + 0.5 and Y(yb) < PLOT_H + 0.5:
        dx, dy = (X(xb) - X(xa)) / n, (Y(yb) - Y(ya)) / n
        out.append(rf"\multiput({f(X(xa))},{f(Y(ya))})({f(dx)},{f(dy)}){{{n + 1}}}{{\circle*{{0.35}}}}")
    for x, y in zip(lx, ly):
        out.append(rf"\put({f(X(x))},{f(Y(y))}){{\circle*{{1.6}}}}")
    out.append(r"\end{picture}")
    return "\n".join(out)


def verification(name: str, order: int, sha256: str, root: Path | None) -> dict:
    """The appendix's verification section from the stored record (``perturb check NAME --record``):
    ``{"current": bool, "text": ..., "rows": [...], "plot": ...}``; when no current record exists the
    text says so and why (missing, spec changed, other order)."""
    from .. import verify

    try:
        folder = root if root is not None else registry.find_root()
        record = verify.load_record(name, folder)
    except PerturbError:
        record = None
    status = verify.record_status(record, sha256, order)
    command = rf"\texttt{{perturb check {escape(name)} --record}}"
    if record is None or status != "current":
        why = {"missing": "none is stored"}.get(status, status.replace("stale: ", "the stored one is stale: "))
        return {"current": False, "rows": [], "plot": "",
                "text": (f"No current verification record exists for this derivation ({escape(why)}); the "
                         f"error of the approximation has not been measured for this version of the spec. "
                         f"Run {command} to measure it and regenerate the appendix.")}
    rows = [{"eps": _num(r.eps), "error": _num(r.error), "ratio": _num(r.ratio),
             "ref": _num(r.ref_change, 2), "res": escape(r.resolution)} for r in record.rows]
    expected = f"{record.expected:g}"
    tmax = "1" if record.tmax in (None, 1.0) else f"{record.tmax:g}"
    verdict = ("within" if record.ok else "outside") + f" the accepted band $[{record.band[0]:g}, {record.band[1]:g}]$"
    text = (f"Maximum error on $0 \\le t \\le {tmax}/\\varepsilon$ against a converged numerical solution of the "
            f"full problem ({command}, stored with this spec's hash): it scales as "
            f"$\\varepsilon^{{{record.slope:.3f}}}$ (least-squares slope), against $\\varepsilon^{{{expected}}}$ "
            f"expected at order {record.order}, {verdict}.")
    if record.cases:
        text += "  Further sweeps stored in the same record: " + "; ".join(
            f"{escape(c.label)}, on $0 \\le t \\le {'1' if c.tmax in (None, 1.0) else f'{c.tmax:.3g}'}/\\varepsilon$, "
            f"slope {c.slope:.3f} ({'within' if c.ok else 'outside'} $[{c.band[0]:g}, {c.band[1]:g}]$)"
            for c in record.cases) + "."
    if not record.ok:
        text += "  The check failed: " + escape("; ".join(record.failures)) + "."
    plot = error_plot(record.eps, record.errors, record.slope, record.intercept, record.expected)
    return {"current": True, "rows": rows, "plot": plot, "text": text, "expected": expected,
            "slope": f"{record.slope:.3f}"}


#: width budget of one displayed line, in units of :func:`~perturb.codegen.printing.visual_len`
#: (about 5.5 pt each: 72 units leave a margin on the 472 pt text width of the appendix)
LINE_WIDTH = 72
#: a left-hand side wider than this fraction of the line goes into the right column of the align
LHS_FRACTION = 0.45

_UNICODE = {
    "ε": r"$\varepsilon$", "α": r"$\alpha$", "β": r"$\beta$", "γ": r"$\gamma$", "δ": r"$\delta$",
    "ω": r"$\omega$", "Ω": r"$\Omega$", "σ": r"$\sigma$", "τ": r"$\tau$", "μ": r"$\mu$", "π": r"$\pi$",
    "ρ": r"$\rho$", "θ": r"$\theta$", "φ": r"$\varphi$", "ξ": r"$\xi$", "ζ": r"$\zeta$", "λ": r"$\lambda$",
    "—": "---", "–": "--", "≤": r"$\le$", "≥": r"$\ge$", "≈": r"$\approx$", "→": r"$\to$",
    "×": r"$\times$", "·": r"$\cdot$", "²": r"$^2$", "³": r"$^3$", "½": r"$\frac12$", "’": "'",
    "“": "``", "”": "''", "±": r"$\pm$", "∞": r"$\infty$",
}
_UNICODE_MATH = {k: v.strip("$") for k, v in _UNICODE.items() if v.startswith("$")}
_SPECIAL = {"&": r"\&", "%": r"\%", "#": r"\#", "_": r"\_", "{": r"\{", "}": r"\}",
            "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "\\": r"\textbackslash{}",
            "<": r"\textless{}", ">": r"\textgreater{}", "|": r"\textbar{}"}


def unicode_to_tex(text: str, math: bool = False) -> str:
    """Replace the common non-ASCII characters by LaTeX (inside math: without the ``$``)."""
    table = _UNICODE_MATH if math else _UNICODE
    return "".join(table.get(c, c) for c in text)


def escape(text: str) -> str:
    """Plain text → LaTeX: special characters escaped outside ``$...$`` math, which is kept."""
    parts = re.split(r"(\$[^$]*\$)", text)
    out = []
    for part in parts:
        if part.startswith("$") and part.endswith("$") and len(part) > 1:
            out.append("$" + unicode_to_tex(part[1:-1], math=True) + "$")
        else:
            out.append(unicode_to_tex("".join(_SPECIAL.get(c, c) for c in part)))
    return "".join(out)


def described(text: str) -> str:
    """A plain-text description (a docstring line, a parameter's meaning) for the appendix: its ASCII
    mathematics typeset (:func:`perturb.codegen.ascii_math.to_tex`), the rest escaped."""
    return unicode_to_tex(to_tex(text, escape=escape), math=False)


_TEXT_ONLY_ERRORS = re.compile(r"(?<!\\)([_#&%^<>|])")
_TEXT_SYMBOLS = {"^": r"\textasciicircum{}", "<": r"\textless{}", ">": r"\textgreater{}", "|": r"\textbar{}"}


def prose(text: str) -> str:
    """LaTeX-ready prose, made robust: unicode replaced, and outside ``$...$`` the characters that are
    always errors in running text (``_ # & % ^`` not already escaped) are escaped."""
    parts = re.split(r"(\$[^$]*\$)", text)
    out = []
    for p in parts:
        if p.startswith("$") and p.endswith("$") and len(p) > 1:
            out.append("$" + unicode_to_tex(p[1:-1], math=True) + "$")
        else:
            p = to_tex(p, strict=True)          # ASCII mathematics of engine prose ("k = 2", "k-1")
            if "$" in p:
                out.append(prose(p))
                continue
            fixed = _TEXT_ONLY_ERRORS.sub(lambda m: _TEXT_SYMBOLS.get(m.group(1), "\\" + m.group(1)), p)
            out.append(unicode_to_tex(fixed))
    return "".join(out)


_REL = {sp.Eq: "=", sp.Ne: r"\neq", sp.Lt: "<", sp.Le: r"\le", sp.Gt: ">", sp.Ge: r"\ge"}


@dataclass
class Display:
    """Rows of an ``align*`` for one equation (``&`` included) and its tag."""

    rows: list[str]
    tag: str = ""


def _relation(eq: Any) -> str | None:
    return next((sym for cls, sym in _REL.items() if isinstance(eq, cls)), None)


def step_math(equations: tuple, tags: list[str], printer: AppendixLatexPrinter) -> str:
    """The display math of one step: relations aligned at their sign, long sides broken.

    All rows of an ``align`` share one left column, whose width (the widest left-hand side) is
    charged to every line.  So consecutive equations with short left-hand sides share one ``align*``,
    and an equation whose left-hand side is wider than LHS_FRACTION of the line gets an ``align*`` of
    its own, written in one column: the left-hand side (broken if need be), then ``= rhs``.
    """
    if any(isinstance(eq, str) and eq.startswith("\\intertext") for eq in equations):
        parts, current_eqs, current_tags = [], [], []
        for eq, tag in zip(equations, tags):
            if isinstance(eq, str) and eq.startswith("\\intertext"):
                if current_eqs:
                    parts.append(step_math(tuple(current_eqs), current_tags, printer))
                parts.append(eq[len("\\intertext{"):-1])
                current_eqs, current_tags = [], []
            else:
                current_eqs.append(eq)
                current_tags.append(tag)
        if current_eqs:
            parts.append(step_math(tuple(current_eqs), current_tags, printer))
        return "\n".join(parts)
    limit = LHS_FRACTION * printer.max_width
    groups: list[list[tuple[Any, str]]] = []
    current: list[tuple[Any, str]] = []
    for eq, tag in zip(equations, tags):
        if _relation(eq) is not None and visual_len(_lhs(eq, printer)) > limit:
            if current:
                groups.append(current)
                current = []
            groups.append([(eq, tag)])
        else:
            current.append((eq, tag))
    if current:
        groups.append(current)
    return "\n".join(_align([_display(eq, tag, printer, _lead(group, printer, limit)) for eq, tag in group])
                     for group in groups)


def _lhs(eq: Any, printer: AppendixLatexPrinter) -> str:
    """The left-hand side: a function standing alone there is being defined, so its arguments show."""
    if isinstance(eq.lhs, sp.Function | sp.MatrixBase):
        return printer.definition(eq.lhs)
    return printer.doprint(eq.lhs)


def _lead(group: list[tuple[Any, str]], printer: AppendixLatexPrinter, limit: float) -> float:
    widths = [visual_len(_lhs(eq, printer)) for eq, _ in group if _relation(eq) is not None]
    return max([w for w in widths if w <= limit], default=0.0)


def _display(eq: Any, tag: str, printer: AppendixLatexPrinter, lead: float) -> Display:
    cont = r"&\qquad "
    tag = escape_tag(tag) if tag else ""
    rel = _relation(eq)
    if isinstance(eq, str):
        return Display(["&" + eq], tag)
    if rel is None:
        lines = printer.lines(sp.sympify(eq), lead=lead)
        return Display(["&" + lines[0]] + [cont + line for line in lines[1:]], tag)
    lhs = _lhs(eq, printer)
    if visual_len(lhs) <= LHS_FRACTION * printer.max_width:
        rhs = printer.lines(eq.rhs, lead=lead, first=3)
        return Display([f"{lhs} &{rel} " + rhs[0]] + [cont + line for line in rhs[1:]], tag)
    lhs_lines = printer.lines(eq.lhs)
    rows = ["&" + lhs_lines[0]] + [cont + line for line in lhs_lines[1:]]
    rhs = printer.lines(eq.rhs, first=3)
    last = visual_len(lhs_lines[-1]) + (printer.indent if len(lhs_lines) > 1 else 0)
    if len(rhs) == 1 and last + visual_len(rhs[0]) + 3 <= printer.max_width:
        rows[-1] += f" {rel} " + rhs[0]
    else:
        rows += [f"&{rel} " + rhs[0]] + [cont + line for line in rhs[1:]]
    return Display(rows, tag)


def escape_tag(tag: str) -> str:
    """A plain-text equation tag: escaped, with ``eps^n`` / ``eps`` typeset as the small parameter."""
    tag = re.sub(r"\beps\^\{?(-?\d+)\}?", r"$\\varepsilon^{\1}$", tag)
    tag = re.sub(r"\beps\b", r"$\\varepsilon$", tag)
    return escape(tag)


#: equations narrower than this fraction of the line are set two to a row
PAIR_FRACTION = 0.42


def _paired(displays: list[Display]) -> list[Display]:
    """Four or more consecutive short one-row, untagged equations (``lhs &= rhs``) set two to a row
    (``lhs &= rhs & lhs &= rhs``): an ordering or a list of conditions does not take a line each."""
    short = [len(d.rows) == 1 and not d.tag and d.rows[0].count("&") == 1 and not d.rows[0].startswith("&")
             and visual_len(d.rows[0]) <= PAIR_FRACTION * LINE_WIDTH for d in displays]
    if len(displays) < 4 or not all(short):
        return displays
    out = []
    for i in range(0, len(displays), 2):
        pair = displays[i:i + 2]
        out.append(Display([r" & \qquad ".join(d.rows[0] for d in pair)]))
    return out


def _align(displays: list[Display]) -> str:
    """One ``align*``; a little extra space between equations, none within a broken one."""
    parts = []
    for d in _paired(displays):
        rows = [d.rows[0] + (f" \\tag{{{d.tag}}}" if d.tag else "")] + d.rows[1:]
        parts.append(" \\\\\n".join(rows))
    return "\\begin{align*}\n" + " \\\\[4pt]\n".join(parts) + "\n\\end{align*}"


def _breakable(tex: str) -> str:
    r"""A file name for ``\texttt`` that may break after ``/`` and ``_`` (long names overfilled the line)."""
    return tex.replace("/", "/\\allowbreak{}").replace("\\_", "\\_\\allowbreak{}")


def render_appendix(ir: ModuleIR, *, source: str, sha256: str, root: Path | None = None) -> tuple[str, str]:
    """``(standalone, body)`` LaTeX of the appendix for ``ir``; the verification record is read from
    ``root/generated`` (default: the project root, :func:`perturb.registry.find_root`)."""
    printer = AppendixLatexPrinter(max_width=LINE_WIDTH, eps=ir.eps)
    steps = []
    for step in present(ir.derivation, eps=ir.eps, order=ir.order, line_width=LINE_WIDTH):
        labels = list(step.labels) + [""] * (len(step.equations) - len(step.labels))
        math = step_math(step.equations, labels, printer) if step.equations else ""
        steps.append({"title": escape(step.title), "prose": prose(step.prose.strip()), "math": math})
    params = [{"name": escape(p.name), "symbol": printer.doprint(p.symbol), "meaning": described(p.meaning),
               "default": "" if p.default is None else f"{p.default:g}"} for p in ir.params]
    functions = [{"name": escape(b.name), "doc": described(b.doc.strip().splitlines()[0] if b.doc.strip() else b.macro)}
                 for b in ir.blocks]
    header = (f"% generated by perturb {__version__} from {source} (sha256 {sha256}) -- do not edit; "
              f"run `perturb regen {ir.name}`")
    ctx = {"ir": ir, "header": header, "steps": steps, "params": params, "functions": functions,
               "title": escape(ir.title), "summary": described(ir.summary.strip()), "name": ir.name,
               "name_tex": _breakable(escape(ir.name)), "eps": printer.doprint(ir.eps),
               "validity": printer.doprint(ir.validity_time), "source": _breakable(escape(source)),
               "order": ir.order,
               "verification": verification(ir.name, ir.order, sha256, root)}
    env = latex_environment()
    body = env.get_template("body.tex.j2").render(**ctx)
    full = env.get_template("appendix.tex.j2").render(body=body, **ctx)
    clean = lambda s: "\n".join(line.rstrip() for line in s.splitlines()) + "\n"
    return clean(full), clean(body)
