"""The small number helpers every experiment report uses, defined once: means that skip missing values, and the
way a number (or its absence) is printed.

Two kinds of absence are told apart. ``NaN`` (or an empty set of values) is printed ``-``: nothing to show, for
example no successful trial. ``None`` is a measurement that could not be made, for example a final distance on a
robot without ground truth (:func:`sb3_mac.mac.robot.ground_truth`); it is printed ``n/a``, never as a number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["NOT_AVAILABLE", "count", "difference", "finite", "fmt", "mean", "size_name", "yes"]

#: How a value that could not be measured (None) is printed.
NOT_AVAILABLE = "n/a"


def size_name(grid: Sequence[int]) -> str:
    """A grid's name as the paper prints it: ``(9, 7)`` -> ``"9x7"``."""
    return f"{grid[0]}x{grid[1]}"


def _missing(value: object) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def finite(values: Iterable[float | None]) -> list[float]:
    """The values that are neither None nor NaN, as floats.

    :param values: numbers, None or NaN.
    """
    return [float(v) for v in values if not _missing(v)]


def mean(values: Iterable[float | None]) -> float | None:
    """The mean of the values that are neither None nor NaN.

    :param values: numbers, None (not measured) or NaN (no value).
    :return: the mean; NaN if there is no value at all; None if every value given was None (not measured).
    """
    values = list(values)
    kept = finite(values)
    if kept:
        return float(np.mean(kept))
    return None if values and all(v is None for v in values) else math.nan


def difference(a: float | None, b: float | None) -> float | None:
    """``a - b``, or None if either was not measured.

    :param a: a measurement or None.
    :param b: a measurement or None.
    """
    return None if a is None or b is None else a - b


def fmt(value: float | None, digits: int = 1) -> str:
    """A number with ``digits`` decimals; ``-`` for NaN, ``n/a`` for None (not measured).

    :param value: the number, NaN or None.
    :param digits: the decimals, >= 0.
    """
    if isinstance(digits, bool) or not isinstance(digits, int) or digits < 0:
        raise ValueError(f"digits must be an integer >= 0, got {digits!r}")
    if value is None:
        return NOT_AVAILABLE
    return "-" if isinstance(value, float) and math.isnan(value) else f"{value:.{digits}f}"


def yes(condition: object) -> str:
    """``yes`` or ``no``; ``n/a`` if the condition could not be judged (None).

    :param condition: a truth value or None.
    """
    return NOT_AVAILABLE if condition is None else ("yes" if condition else "no")


def count(values: Sequence[object], predicate) -> str:
    """``k/n``: how many of ``values`` satisfy ``predicate`` (values that are None are never counted as met).

    :param values: the values.
    :param predicate: a function of one value.
    """
    return f"{sum(v is not None and bool(predicate(v)) for v in values)}/{len(values)}"


def bounded_ratio(ratio, bound: str, exact: str) -> str:
    """A ratio of two IQMs as its censoring lets it be read (``bound``, :func:`~sb3_mac.experiments.statistics.
    ratio_bound`): "> x" (its CI's lower bound) where only the numerator is censored, "< x" (the upper) where only
    the denominator is, "n/a (both censored)" where both are, else ``exact`` (the ratio with its CI, as the caller
    prints it).

    :param ratio: the ratio's estimate, with ``low`` and ``high``.
    :param bound: ``"exact"``, ``"lower"``, ``"upper"`` or ``"none"``.
    :param exact: the text of an exact ratio.
    """
    return {"lower": f"> {ratio.low:.2f}", "upper": f"< {ratio.high:.2f}", "none": "n/a (both censored)"}.get(
        bound, exact
    )
