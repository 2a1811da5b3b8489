"""The one switch between compiled and plain Python for sb3-mac's hot loops.

:func:`jit` compiles a function with numba's ``njit`` when numba imports, and returns the
function itself when it does not: the same Python code runs either way. A compiled
function keeps the plain one as ``.py_func`` (numba's attribute), which is how the tests
run both and compare them.

numba's on-disk cache (``cache=True``) notices a change to a compiled function's own file
only, and a compiled function that calls one from another file (``winner_step.learn`` calls
``place_cells.nearest_cell``, ``winner_step.plan`` calls ``tabular.updates.draw_planned``) would
keep the old callee. So the compiled functions are cached in a folder of their own for each
version of the code they are compiled from (:func:`cache_folder`: a hash of every module of
``sb3_mac`` that compiles through this one): an edit to any of them compiles everything afresh,
once, and the cache can never serve a function built from other sources.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

#: The package whose modules that import this one are hashed into :func:`cache_folder`.
PACKAGE = Path(__file__).resolve().parent
#: The text that marks a module compiling through :func:`jit`.
_MARK = "from sb3_mac.jit import"


def jitted_sources_digest(package: Path = PACKAGE) -> str:
    """SHA-256 over the path and text of every module of ``package`` that imports :func:`jit` (and of this one), in
    path order: the code every compiled function of the package is built from.

    :param package: the package folder (``sb3_mac``'s).
    """
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        text = path.read_bytes()
        if path == package / "jit.py" or _MARK.encode() in text:
            digest.update(str(path.relative_to(package)).encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def cache_folder() -> Path:
    """Where numba caches the package's compiled functions: ``numba-<hash>`` (:func:`jitted_sources_digest`) under
    ``$NUMBA_CACHE_DIR`` if set, else under the package's ``__pycache__``."""
    base = os.environ.get("NUMBA_CACHE_DIR") or str(PACKAGE / "__pycache__")
    return Path(base) / f"numba-{jitted_sources_digest()[:16]}"


try:
    from numba import njit
    from numba.core import config as _numba_config
except ImportError:  # pragma: no cover - exercised only where numba is missing
    njit = None
else:
    try:  # a folder it can write, or numba's own choice (in-tree __pycache__, else a user-wide one)
        _folder = cache_folder()
        _folder.mkdir(parents=True, exist_ok=True)
        if os.access(_folder, os.W_OK):
            _numba_config.CACHE_DIR = str(_folder)
    except OSError:  # pragma: no cover - a read-only install
        pass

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
