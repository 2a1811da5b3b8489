"""The one switch between compiled and plain Python for sb3-mac's hot loops.

:func:`jit` compiles a function with numba's ``njit`` when numba imports, and returns the
function itself when it does not: the same Python code runs either way. A compiled
function keeps the plain one as ``.py_func`` (numba's attribute), which is how the tests
run both and compare them.

numba's on-disk cache (``cache=True``) notices a change to a compiled function's own file
only. A compiled function that calls one from another file (``winner_step.learn`` calls
``place_cells.nearest_cell``) keeps the old callee until its own file changes: after
editing ``nearest_cell``, touch ``sb3_mac/foster_ac/winner_step.py`` (or delete the
``__pycache__/*.nbi`` and ``*.nbc`` files).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

try:
    from numba import njit
except ImportError:  # pragma: no cover - exercised only where numba is missing
    njit = None

#: Whether :func:`jit` compiles (numba imported).
AVAILABLE = njit is not None

F = TypeVar("F", bound=Callable)


def jit(function: F | None = None, *, inline: bool = False) -> F | Callable[[F], F]:
    """``numba.njit(cache=True, nogil=True)(function)`` when numba is available, else ``function`` unchanged.

    ``@jit(inline=True)`` marks a helper of other compiled functions to be inlined into them
    (numba's ``inline="always"``), so that splitting a hot loop into named pieces costs no call.

    :param function: a function written in the subset of Python and numpy that numba compiles.
    :param inline: inline the function into the compiled functions that call it.
    :return: the compiled dispatcher, or the function itself (or, without ``function``, the decorator).
    """
    if function is None:
        return lambda f: jit(f, inline=inline)
    if njit is None:  # pragma: no cover
        return function
    return njit(cache=True, nogil=True, inline="always" if inline else "never")(function)
