"""The one switch between compiled and plain Python for sb3-mac's hot loops.

:func:`jit` compiles a function with numba's ``njit`` when numba imports, and returns the
function itself when it does not: the same Python code runs either way. A compiled
function keeps the plain one as ``.py_func`` (numba's attribute), which is how the tests
run both and compare them.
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


def jit(function: F) -> F:
    """``numba.njit(cache=True, nogil=True)(function)`` when numba is available, else ``function`` unchanged.

    :param function: a function written in the subset of Python and numpy that numba compiles.
    :return: the compiled dispatcher, or the function itself.
    """
    if njit is None:  # pragma: no cover
        return function
    return njit(cache=True, nogil=True)(function)
