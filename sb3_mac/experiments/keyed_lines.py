"""The experiments' files on disk, written so that nothing is lost: :func:`atomic_write` (a file is the old one
or the new one, never half of one) and :class:`KeyedLines`, the one implementation of a record of JSON lines (the
runs' :class:`~sb3_mac.experiments.record.RunRecord`, the robot trials'
:class:`~sb3_mac.experiments.robot_trials.TrialRecord`).

It imports nothing of ours, so a record can be kept by code whose cache key must not reach the runner (a robot
trial's, :func:`~sb3_mac.experiments.robot_trials.trial_code_key`).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Generic, TypeVar


def _new_file_mode(path: Path) -> int:
    """The permissions ``path`` keeps: its own if it exists, else what ``open`` would give under the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0o022)  # the only portable way to read the umask is to set it and put it back
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it onto ``path``.

    A reader sees the old file or the new one, never half of one, and an interrupted write leaves the old file as
    it was. The new file gets the permissions ``path`` had (or, if it is new, those of a plain ``open``), not the
    owner-only ones of a temporary file.
    """
    mode = _new_file_mode(path)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=path.name, suffix=".tmp", delete=False) as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.chmod(f.name, mode)
    os.replace(f.name, path)


Value = TypeVar("Value")


class KeyedLines(Generic[Value]):
    """A file of JSON lines, one entry per key: the one implementation of the experiments' records (the runs'
    :class:`RunRecord` and the robot trials' :class:`~sb3_mac.experiments.robot_trials.TrialRecord`).

    A subclass says how an entry is read (:meth:`decode`) and written (:meth:`encode`). Entries are written
    either one line at a time, appended and flushed at once (:meth:`append`: an interrupted writer loses at
    most the line it was writing), or all together, sorted by key and merged with what the file holds at
    that moment, atomically (:meth:`rewrite`: a committed file that changes only where entries were added).

    :param path: the file; it need not exist yet.
    :param strict: a line that cannot be read raises a ValueError naming the file and the line; otherwise it is
        skipped (a line cut by an interruption, or one written by older code) and counted in :attr:`skipped`.
    :param what: what a line holds, for that error message.
    """

    def __init__(self, path: str | os.PathLike, strict: bool, what: str) -> None:
        self.path = Path(path)
        self.strict = strict
        self.what = what
        self.skipped = 0
        self._entries: dict[str, Value] = self.read()

    def decode(self, entry: dict) -> tuple[str, Value]:
        """``(key, value)`` of one line's JSON object; raises ValueError, KeyError or TypeError if it is not one."""
        raise NotImplementedError

    def encode(self, key: str, value: Value) -> dict:
        """One line's JSON object for ``value`` under ``key``."""
        raise NotImplementedError

    def __len__(self) -> int:
        return len(self._entries)

    def read(self) -> dict[str, Value]:
        """The entries the file holds now (a later line of a key wins)."""
        if not self.path.is_file():
            return {}
        entries: dict[str, Value] = {}
        for number, line in enumerate(self.path.read_text().splitlines(), start=1):
            if not line.strip():
                continue
            try:
                key, value = self.decode(json.loads(line))
            except (ValueError, KeyError, TypeError, AttributeError) as error:
                if self.strict:
                    raise ValueError(
                        f"{self.path}, line {number}: expected {self.what}, but could not read it "
                        f"({type(error).__name__}: {error})"
                    ) from error
                self.skipped += 1
                continue
            entries[key] = value
        return entries

    def append(self, key: str, value: Value, **extra: object) -> None:
        """Keep ``value`` under ``key``, written at once as one appended line (with ``extra`` fields beside it,
        kept in the file for its readers, not read back)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a") as file:
            file.write(json.dumps({**self.encode(key, value), **extra}) + "\n")
            file.flush()
        self._entries[key] = value

    def rewrite(self, added: Mapping[str, Value]) -> None:
        """Write every entry, sorted by key, atomically: those read at the start, then what the file holds now
        (another writer's), then ``added``, each later one winning."""
        merged = {**self._entries, **self.read(), **added}
        self._entries = merged
        self.path.parent.mkdir(parents=True, exist_ok=True)
        lines = (json.dumps(self.encode(key, merged[key])) for key in sorted(merged))
        atomic_write(self.path, "".join(f"{line}\n" for line in lines))
