"""Input checks shared by the reference solvers."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def derivative_mismatch(f: Callable[[Array], Array], df: Callable[[Array], Array], ts: Array, *,
                        step: float = 1e-5, rtol: float = 1e-6) -> tuple[int, float, float] | None:
    """Whether ``df`` is the derivative of ``f`` on the sample times ``ts``.

    ``df(t)`` is compared with the central difference ``(f(t + h) - f(t - h))/(2h)``, ``h = step``; they
    agree when ``max |df - fd| <= rtol max(1, max |df|)`` and ``df`` is finite.  Returns ``None`` when
    they agree, else ``(k, df(ts[k]), fd(ts[k]))`` at the worst sample (a non-finite one first), for the
    caller's message.  ``f`` and ``df`` take and return float arrays of the shape of their argument.
    """
    v = df(ts)
    fd = (f(ts + step) - f(ts - step)) / (2 * step)
    if np.all(np.isfinite(v)) and np.max(np.abs(v - fd)) <= rtol * max(1.0, float(np.max(np.abs(v)))):
        return None
    k = int(np.argmax(np.where(np.isfinite(v), np.abs(v - fd), np.inf)))
    return k, float(v[k]), float(fd[k])
