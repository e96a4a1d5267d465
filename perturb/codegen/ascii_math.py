"""Plain-text descriptions with ASCII mathematics -> LaTeX prose (for the appendix only).

Docstrings and parameter meanings are written for Python users (``"scaled length amplitude,
beta_d/l0 = eps*beta"``, ``"The approximation x(t) = x_0 + eps x_1 + ..."``).  :func:`to_tex` finds
the mathematical runs in such text and typesets them: ``"scaled length amplitude,
$\\beta_d/l_0 = \\varepsilon \\beta$"``.

A run is a maximal sequence of math items (identifiers with a subscript, digit or prime, Greek names,
single letters other than the articles *a*/*A*/*I*, numbers, calls ``f(args)``, parenthesised groups of
math) joined by operators (``= < > <= >= + - * / ^ |`` and ``...``) and spaces; an English word ends
it.  A lone article or a hyphen between words stays text.  Inside a run: Greek names become their
letters (``eps`` -> ``\\varepsilon``), ``l0`` -> ``l_0``, ``vbar`` -> ``\\bar{v}``, ``*`` juxtaposes,
``<=`` -> ``\\le``, ``...`` -> ``\\dots``, ``sqrt(x)`` -> ``\\sqrt{x}``, other words ``\\mathrm{...}``.
"""

from __future__ import annotations

import re

GREEK = {
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa", "lambda", "mu",
    "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi", "omega", "Gamma", "Delta",
    "Theta", "Lambda", "Xi", "Pi", "Sigma", "Phi", "Psi", "Omega",
}
_TEX_GREEK = {"epsilon": r"\varepsilon", "eps": r"\varepsilon", "phi": r"\varphi"}
_TOKEN = re.compile(r"""(?P<word>[A-Za-z][A-Za-z0-9_']*)|(?P<num>\d+(?:\.\d+)?)|(?P<op><=|>=|\.\.\.|[=<>+\-*/^|])
                        |(?P<open>\()|(?P<close>\))|(?P<comma>,)|(?P<space>\s+)|(?P<other>.)""", re.VERBOSE)
_ARTICLES = {"a", "A", "I"}
_FUNCS = {"sqrt", "exp", "log", "sin", "cos", "tan", "sinh", "cosh", "tanh", "Re", "Im"}


def _mathword(w: str) -> bool:
    """An identifier that is mathematics on its own (not an English word)."""
    base = w.rstrip("'")
    stem = base.split("_")[0]
    return ("_" in base or w != base or stem in GREEK or bool(re.fullmatch(r"d[a-z]", base)) or stem == "eps" or bool(re.fullmatch(r"[A-Za-z]\d+", base))
            or (len(base) == 1 and base not in _ARTICLES) or base.endswith("bar") and len(base) == 4)


def _tokens(text: str) -> list[tuple[str, str]]:
    return [(m.lastgroup, m.group()) for m in _TOKEN.finditer(text)]


def _group_end(toks: list[tuple[str, str]], i: int) -> int:
    """Index after the ``)`` matching the ``(`` at ``toks[i]`` (len(toks) when unbalanced)."""
    depth = 0
    for j in range(i, len(toks)):
        depth += {"open": 1, "close": -1}.get(toks[j][0], 0)
        if depth == 0:
            return j + 1
    return len(toks)


def _is_math(toks: list[tuple[str, str]]) -> bool:
    """Every word of ``toks`` is mathematics (math words, single letters, numbers, operators, commas,
    groups): the content of a parenthesised group or of a call."""
    return bool(toks) and all(k != "word" or _mathword(v) or v in _FUNCS or len(v) == 1 for k, v in toks) and not any(
        k == "other" for k, _ in toks)


def _ident(w: str) -> str:
    primes = len(w) - len(w.rstrip("'"))
    base = w.rstrip("'")
    head, _, sub = base.partition("_")
    m = re.fullmatch(r"([A-Za-z]+?)(\d+)", head)
    if m and not sub and m.group(1) not in ("x",) or (m and not sub):
        head, sub = m.group(1), m.group(2)
    if re.fullmatch(r"d[a-z]", head) and not sub:
        tex = rf"\mathrm{{d}}{head[1]}"
    elif len(head) == 4 and head.endswith("bar"):
        tex = rf"\bar{{{head[0]}}}"
    elif head in GREEK or head == "eps":
        tex = _TEX_GREEK.get(head, "\\" + head)
    elif len(head) == 1:
        tex = head
    else:
        tex = rf"\mathrm{{{head}}}"
    if sub:
        tex += "_{" + " ".join(_ident(s) if s.isalpha() and len(s) > 1 else s for s in [sub]) + "}"
    return tex + "'" * primes


def _math(toks: list[tuple[str, str]]) -> str:
    """TeX of a math run."""
    out, i = [], 0
    while i < len(toks):
        k, v = toks[i]
        if k == "word" and v == "sqrt" and i + 1 < len(toks) and toks[i + 1][0] == "open":
            j = _group_end(toks, i + 1)
            out.append(r"\sqrt{" + _math(toks[i + 2:j - 1]) + "}")
            i = j
            continue
        if k == "word":
            out.append("\\" + v if v in _FUNCS and v not in ("Re", "Im") else _ident(v))
            if i + 1 < len(toks) and toks[i + 1][0] == "word":
                out.append(" ")
        elif k == "op":
            out.append({"<=": r" \le ", ">=": r" \ge ", "...": r"\dots", "*": " ", "=": " = ", "<": " < ",
                        ">": " > ", "+": " + ", "-": " - ", "|": "|"}.get(v, v))
        elif k == "space":
            out.append(" ")
        elif k == "comma":
            out.append(", ")
        else:
            out.append(v)
        i += 1
    tex = "".join(out)
    tex = re.sub(r" +", " ", tex).strip()
    return tex


def _strong(toks: list[tuple[str, str]]) -> bool:
    return (any(k == "op" and v != "-" for k, v in toks) or any(k == "word" and _mathword(v) for k, v in toks)
            or any(k == "open" for k, _ in toks) and any(k == "word" for k, _ in toks))


def _strict(toks: list[tuple[str, str]]) -> bool:
    """A run that is surely mathematics in running prose: an operator between two items, or an
    identifier with a subscript, digit or prime (a lone letter stays text)."""
    items = sum(1 for k, _ in toks if k in ("word", "num"))
    return (items >= 2 and any(k == "op" for k, _ in toks)) or any(
        k == "word" and ("_" in v or "'" in v or re.fullmatch(r"[A-Za-z]\d+", v)) for k, v in toks)


def to_tex(text: str, escape=lambda s: s, strict: bool = False) -> str:
    """``text`` with its ASCII mathematics typeset as ``$...$`` (the rest passed through ``escape``);
    ``strict`` (for running prose) typesets only runs :func:`_strict` accepts."""
    toks = _tokens(text)
    out: list[str] = []
    i = 0
    plain: list[str] = []

    def flush() -> None:
        if plain:
            out.append(escape("".join(plain)))
            plain.clear()

    while i < len(toks):
        span_end = _run(toks, i)
        if span_end > i:
            run = toks[i:span_end]
            while run and (run[-1][0] in ("space", "comma") or run[-1][1] in ("-", "+", "=", "*", "/")):
                run.pop()
                span_end -= 1
            if run and (_strict(run) if strict else _strong(run)) and not (len(run) == 1 and run[0][0] == "num"):
                flush()
                out.append("$" + _math(run) + "$")
                i = span_end
                continue
        plain.append(toks[i][1])
        i += 1
    flush()
    return "".join(out)


def _item_end(toks: list[tuple[str, str]], i: int) -> int:
    """End of the math item at ``i`` (i when there is none)."""
    k, v = toks[i]
    if k == "op" and v == "...":
        return i + 1
    if k == "op" and v == "|" and i + 1 < len(toks) and _item_end(toks, i + 1) > i + 1:
        return i + 1
    called = k == "word" and v in _ARTICLES and i + 1 < len(toks) and toks[i + 1][0] == "open"
    if k == "word" and (_mathword(v) or v in _FUNCS or called):
        j = i + 1
        if j < len(toks) and toks[j][0] == "open":
            end = _group_end(toks, j)
            inner = toks[j + 1:end - 1]
            if all(kk != "word" or _mathword(vv) or vv in _FUNCS or vv.isalpha() for kk, vv in inner) and not any(
                    kk == "other" for kk, _ in inner) and (_is_math(inner) or len(v) <= 2):
                return end
        return j
    if k == "num":
        return i + 1
    if k == "open":
        end = _group_end(toks, i)
        if _is_math(toks[i + 1:end - 1]):
            return end
    return i


def _run(toks: list[tuple[str, str]], i: int) -> int:
    """End of the math run starting at ``i`` (i when none starts there)."""
    end = _item_end(toks, i)
    if end == i:
        return i
    j = end
    while j < len(toks):
        k = toks[j][0]
        if k == "space" or (k == "op" and toks[j][1] != "..."):
            j += 1
            continue
        nxt = _item_end(toks, j)
        if nxt == j:
            break
        end = j = nxt
    return end
