"""The time a model spends drawing its TensorBoard pictures, kept apart from its training time.

FosterAC and the tabular learners draw a value and policy map at a TensorBoard log dump
(:func:`sb3_mac.plotting.throttled_policy_map_image`; the first drawing in a process imports matplotlib). That is
logging, not learning: :func:`drawing` times it, per model, and the experiment runner leaves :func:`drawing_clock`
out of a run's training time, as it leaves out the exhaustive checks, so a run's CPU time is the same with
TensorBoard on or off (SB3's own learners log only numbers).
"""

from __future__ import annotations

import contextlib
import time
import weakref
from collections.abc import Iterator
from typing import Any

import numpy as np

#: Per model: wall-clock and process-CPU seconds spent in :func:`drawing` so far (held weakly).
_CLOCKS: weakref.WeakKeyDictionary[Any, np.ndarray] = weakref.WeakKeyDictionary()


def now() -> np.ndarray:
    """The wall clock and the process's CPU clock, in seconds: ``(perf_counter, process_time)``."""
    return np.array((time.perf_counter(), time.process_time()))


@contextlib.contextmanager
def drawing(model: Any) -> Iterator[None]:
    """Charge the block's wall-clock and CPU time to ``model``'s drawing clock.

    :param model: the model whose picture is drawn.
    """
    start = now()
    try:
        yield
    finally:
        _CLOCKS[model] = _CLOCKS.get(model, np.zeros(2)) + (now() - start)


def drawing_clock(model: Any) -> np.ndarray:
    """The wall-clock and CPU seconds ``model``'s pictures have taken so far, ``(2,)``; zeros if it drew none.

    :param model: the model.
    """
    return _CLOCKS.get(model, np.zeros(2)).copy()
