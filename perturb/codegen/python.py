"""ModuleIR → the source of ``generated/NAME.py``.

Stage: :func:`render_module` takes a :class:`~perturb.ir.ModuleIR` (plus the derivation file's relative
path and sha256) and returns the module's source text.  Each block is rendered by the jinja2 macro named
``block.macro``, looked up in the template files of ``perturb/templates`` and of any
``perturb/<engine>/templates`` directory (sorted, first match wins).  A macro is called with one
argument, a :class:`FunctionContext`: the block, the Python signature and input checks already worked
out, and methods to print expressions (:meth:`FunctionContext.print`) and share common subexpressions
(:meth:`FunctionContext.cse`).  Templates see nothing but the IR and printed strings.
"""

from __future__ import annotations

import functools
import textwrap
from pathlib import Path
from typing import Any

import jinja2

from .. import __version__
from ..ir import ExprBlock, ModuleIR
from .context import (
    FunctionContext,
    ModuleContext,
    _check_identifier,
    _wrap,
    docstring_text,
    pyliteral,
)
from .printing import CodegenError

TEMPLATE_DIR = Path(__file__).resolve().parent.parent / "templates"
_PAGE_TEMPLATES = {"module.py.j2", "appendix.tex.j2", "body.tex.j2"}


@functools.lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """The jinja2 environment: core templates first, then engines' ``perturb/*/templates``."""
    dirs = [TEMPLATE_DIR] + sorted(p for p in TEMPLATE_DIR.parent.glob("*/templates") if p.is_dir())
    env = jinja2.Environment(
        loader=jinja2.ChoiceLoader([jinja2.FileSystemLoader(str(d)) for d in dirs]),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )
    env.filters["py"] = lambda value: pyliteral(value)   # a Python literal (repr of str, float, ...)
    return env


@functools.cache
def find_macro(name: str) -> Any:
    """The jinja2 macro called ``name`` from the first macro file (sorted) that defines it."""
    env = environment()
    for tname in sorted(env.list_templates(filter_func=lambda n: n.endswith(".j2"))):
        if tname in _PAGE_TEMPLATES:
            continue
        module = env.get_template(tname).module
        macro = getattr(module, name, None)
        if macro is not None and callable(macro):
            return macro
    raise CodegenError(f"no template macro named {name!r} (looked in {TEMPLATE_DIR} and perturb/*/templates)")


def make_contexts(mod: ModuleContext) -> list[FunctionContext]:
    """One :class:`FunctionContext` per block, with the parameters each function takes.

    Everything is asked of the block (:class:`~perturb.ir.Block`): its arguments, the expressions whose
    symbols are parameters, the symbols it binds, the earlier blocks it calls, its time argument."""
    ir = mod.ir
    base = mod.param_names()
    contexts = mod.contexts
    for block in ir.blocks:
        _check_identifier(block.name, "function")
        names = dict(base)
        args = [(_check_identifier(n, "argument"), s) for n, s in block.arguments]
        for n, s in args:
            names[s] = n
        own = mod.params_of(list(block.parameter_exprs()), set(block.bound_symbols()) | {s for _, s in args})
        inherited = set()
        for src in block.sources():
            if src not in contexts:
                raise CodegenError(f"block {block.name!r}: source {src!r} must be an earlier block")
            inherited |= set(contexts[src].params)
        params = [p for p in ir.params if p in own or p in inherited]
        fc = FunctionContext(mod, block, [n for n, _ in args], params, names)
        if block.time_argument() is not None:
            vt = [p for p in mod.params_of([ir.validity_time], set()) if p not in fc.params]
            fc.params = [p for p in ir.params if p in fc.params or p in vt]
        contexts[block.name] = fc
    return list(contexts.values())


def _dunder_all_order(name: str) -> tuple[int, str]:
    """ruff's RUF022 order of ``__all__``: SCREAMING_CASE, then CamelCase, then the rest."""
    if name.isupper():
        return 0, name
    return (1 if name[0].isupper() else 2), name


def render_module(ir: ModuleIR, *, source: str, sha256: str) -> str:
    """Source text of ``generated/NAME.py`` for ``ir``.

    ``source`` is the derivation file relative to the project root (``derivations/NAME.py``) and
    ``sha256`` the hex digest of its bytes; both go into the header.
    """
    mod = ModuleContext(ir, source, sha256)
    contexts = make_contexts(mod)
    functions = []
    for fc in contexts:
        macro = find_macro(fc.block.macro)
        functions.append(macro(fc).strip("\n"))
    vt_params = mod.params_of([ir.validity_time], set())
    vt_ctx = FunctionContext(mod, ExprBlock("validity_time", "", outputs=(ir.validity_time,)), [], vt_params, mod.param_names())
    text = environment().get_template("module.py.j2").render(
        mod=mod, ir=ir, functions=functions, contexts=contexts, vt=vt_ctx,
        stdlib=sorted({m for fc in contexts for m in fc.block.stdlib if m != "warnings"}),
        runtime=sorted({"checks"} | {m for fc in contexts for m in fc.block.runtime} | mod.runtime_used),
        condition_lines=mod.condition_lines(),
        defaults="{" + ", ".join(f"{p.name!r}: {float(p.default)!r}" for p in ir.params
                                 if p.default is not None) + "}",
        exports="__all__ = [" + ", ".join(repr(n) for n in sorted([
            *(n for fc in contexts for n in fc.block.exported()), "validity_time", "PARAMETERS", "DEFAULTS",
            "VALIDITY", "VALIDITY_CONDITIONS", "ValidityWarning", *(n for n, _ in ir.constants)],
            key=_dunder_all_order)) + "]",
        constants=[(n, pyliteral(v)) for n, v in ir.constants],
        wrap=_wrap, para=lambda text: textwrap.wrap(text, width=100, break_long_words=False,
                                                    break_on_hyphens=False), sstr=mod.text, doc=docstring_text, version=__version__,
    )
    return "\n".join(line.rstrip() for line in text.splitlines()) + "\n"
