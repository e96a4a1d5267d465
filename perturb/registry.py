"""Finding the project and its derivations.

* :func:`find_root` — the project root: the nearest ancestor of the working directory that contains
  ``derivations/``; outside a project a SpecError (never silently the clone perturb is installed from;
  the hint names it and ``--root``).
* :func:`names` — the derivations, ``derivations/NAME.py`` (files starting with ``_`` excluded), sorted.
* :func:`load` — import ``derivations/NAME.py`` and return its module-level ``problem``.
* :func:`derive` — ``load(NAME).derive(order)``, checked to be a :class:`~perturb.ir.ModuleIR` named NAME.

Every failure a spec author can cause (syntax error, import error, no ``problem``, an exception while
loading or deriving) becomes one :class:`~perturb.errors.SpecError` naming the file.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import traceback
from pathlib import Path
from typing import Any

from .errors import PerturbError, SpecError
from .ir import ModuleIR


def find_root(start: Path | str | None = None) -> Path:
    """Nearest ancestor of ``start`` (default: cwd) that contains ``derivations/``."""
    here = Path(start or Path.cwd()).resolve()
    for d in (here, *here.parents):
        if (d / "derivations").is_dir():
            return d
    hint = "run perturb inside a perturb project (a directory with derivations/), or pass --root DIR"
    installed = Path(__file__).resolve().parent.parent
    if (installed / "derivations").is_dir():
        hint += f" (perturb is installed from the project {installed})"
    raise SpecError(f"no derivations/ directory in {here} or any parent", hint=hint)


def names(root: Path) -> list[str]:
    """Sorted names of the derivations in ``root/derivations``."""
    return sorted(p.stem for p in (root / "derivations").glob("*.py") if not p.stem.startswith("_"))


def source(name: str, root: Path) -> Path:
    """``root/derivations/NAME.py``; a SpecError naming the available ones if it does not exist."""
    path = root / "derivations" / f"{name}.py"
    if path.is_file() and not name.isidentifier():
        raise SpecError(f"the derivation name {name!r} is not a Python identifier",
                        hint=f"rename derivations/{name}.py (e.g. to {name.replace('-', '_')}.py): it becomes "
                             "the module generated/NAME.py", where=f"derivations/{name}.py")
    if not path.is_file():
        known = ", ".join(names(root)) or "none"
        raise SpecError(f"no derivation named {name!r}", hint=f"available: {known}", where="derivations")
    return path


def relative_source(name: str) -> str:
    """The path written into generated headers (never absolute)."""
    return f"derivations/{name}.py"


def sha256(name: str, root: Path) -> str:
    """Hex sha256 of the bytes of ``derivations/NAME.py``."""
    return hashlib.sha256(source(name, root).read_bytes()).hexdigest()


def _where(exc: BaseException, path: Path) -> str:
    """``derivations/NAME.py:LINE`` of the innermost traceback frame inside the spec file, if any."""
    line = None
    for frame in traceback.extract_tb(exc.__traceback__):
        if Path(frame.filename).resolve() == path.resolve():
            line = frame.lineno
    return f"derivations/{path.name}" + (f":{line}" if line else "")


_LOADED: dict[tuple[Path, str], Any] = {}


def load(name: str, root: Path) -> Any:
    """Import ``derivations/NAME.py`` and return its ``problem`` (cached per process and file content)."""
    path = source(name, root)
    key = (path.resolve(), hashlib.sha256(path.read_bytes()).hexdigest())
    if key in _LOADED:
        return _LOADED[key]
    modname = f"_perturb_derivation_{name}"
    spec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        sys.modules.pop(modname, None)
        raise SpecError(f"syntax error: {exc.msg} (line {exc.lineno})",
                        hint="fix the Python syntax of the spec", where=f"derivations/{name}.py") from None
    except PerturbError as exc:
        sys.modules.pop(modname, None)
        raise SpecError(str(exc), where=_where(exc, path)) from None
    except Exception as exc:  # noqa: BLE001 - any failure of the spec's own code is a spec error
        sys.modules.pop(modname, None)
        raise SpecError(f"loading the spec failed: {type(exc).__name__}: {exc}",
                        hint="the spec must import cleanly", where=_where(exc, path)) from None
    problem = getattr(module, "problem", None)
    if problem is None or not callable(getattr(problem, "derive", None)):
        raise SpecError("defines no module-level `problem` with a derive() method",
                        hint="end the spec with `problem = Problem(...)`", where=f"derivations/{name}.py")
    _LOADED[key] = problem
    return problem


def derive(name: str, root: Path, order: int | None = None) -> ModuleIR:
    """Derive ``derivations/NAME.py`` (at ``order``, default the spec's own) and check the result.

    SpecErrors are re-raised naming the file; other exceptions propagate (engine bugs).
    """
    problem = load(name, root)
    try:
        ir = problem.derive(order) if order is not None else problem.derive()
    except PerturbError as exc:
        where = getattr(exc, "where", None)
        prefix = f"derivations/{name}.py" + (f" ({where})" if where else "")
        if isinstance(exc, SpecError):
            raise type(exc)(exc.message, hint=exc.hint, where=prefix) from None
        raise SpecError(str(exc), where=prefix) from None
    if not isinstance(ir, ModuleIR):
        raise SpecError(f"problem.derive() returned {type(ir).__name__}, not a perturb.ir.ModuleIR",
                        where=f"derivations/{name}.py")
    if ir.name != name:
        raise SpecError(f"the derived module is named {ir.name!r}, not {name!r}",
                        hint=f"the ModuleIR name must equal the file stem {name!r}", where=f"derivations/{name}.py")
    return ir
