"""Checks of the experiment commands' arguments, run before any work starts: numbers in range (0 is a value,
never "the default"), flags that ``--quick`` fixes, and a report's input that must exist. Each check raises
``ValueError`` with one line naming the flag and the value; the commands turn it into ``parser.error``.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path


def _value(args: argparse.Namespace, flag: str) -> object:
    """The parsed value of ``flag`` as written on the command line (``"--n-trials"`` is ``args.n_trials``)."""
    return getattr(args, _dest(flag))


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def at_least(args: argparse.Namespace, minimum: float, *flags: str, what: str | None = None) -> None:
    """Refuse a flag below ``minimum`` (None, the flag's "not given", passes; NaN never does).

    :param args: the parsed arguments.
    :param minimum: the smallest value allowed.
    :param flags: the flags, as written on the command line (``"--n-trials"``).
    :param what: what the flags count (``"seeds"``), for the message.
    :raises ValueError: naming the first flag out of range and its value.
    """
    for flag in flags:
        value = _value(args, flag)
        if value is not None and not (value >= minimum):  # NaN fails every comparison
            shown = int(minimum) if float(minimum).is_integer() else minimum
            bound = "a positive number" if shown == 1 else f"a number >= {shown}"
            raise ValueError(f"{flag} must be {bound}" + (f" of {what}" if what else "") + f", got {value!r}")


def finite(args: argparse.Namespace, *flags: str) -> None:
    """Refuse a float flag that is infinite or NaN (None passes)."""
    for flag in flags:
        value = _value(args, flag)
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{flag} must be a finite number, got {value!r}")


def given(parser: argparse.ArgumentParser, args: argparse.Namespace, flags: Iterable[str]) -> list[str]:
    """The flags whose value differs from the parser's default (those given on the command line, in effect)."""
    return [f for f in flags if _value(args, f) != parser.get_default(_dest(f))]


def quick_fixes(parser: argparse.ArgumentParser, args: argparse.Namespace, fixed: Mapping[str, str]) -> None:
    """Refuse a flag that ``--quick`` sets itself, when it is given with ``--quick``.

    :param fixed: ``{flag: what --quick sets it to}``.
    :raises ValueError: naming the flag: ``--quick`` fixes it.
    """
    if not getattr(args, "quick", False):
        return
    for flag in given(parser, args, fixed):
        raise ValueError(f"{flag}: --quick fixes it ({fixed[flag]}); leave {flag} out or drop --quick")


def existing_input(path: str | os.PathLike, flag: str, what: str) -> Path:
    """Refuse a report's input that does not exist (a mistyped path would report nothing over a good document).

    :param path: the input file.
    :param flag: its flag (``"--record"``).
    :param what: what the file is, for the message.
    :raises ValueError: naming the flag and the path.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{flag} {path}: no such file ({what}); nothing written")
    return path
