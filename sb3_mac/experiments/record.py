"""A committed record of finished runs: one JSON line per run, so that results outlive the machine they ran on.

A run's folder (:mod:`~sb3_mac.experiments.runner`) holds its model, logs and TensorBoard files, and it
stays on the machine that trained it. A comparison whose runs take more compute than one sitting
(``scripts/compare.py`` needs many CPU hours) is built up over several machines, so what its report
is made of must travel with the repository: each finished run's :class:`~sb3_mac.experiments.RunResult`
(its spec, its evaluation curve, steps- and time-to-solve; no model) is kept as one line of a
text file, under the run's :attr:`~sb3_mac.experiments.RunSpec.key`::

    {"key": "<spec.spec_key>", "result": {<RunResult.as_dict()>}}

The key (:attr:`~sb3_mac.experiments.RunSpec.spec_key`) hashes the spec and the config it resolves to, so a
record made with other hyperparameters (an edited ``zoo_configs/`` entry) is simply not found. Lines are sorted
by key, so the file changes only where runs were added. :meth:`RunRecord.save` merges with the file as it is
at that moment, so two invocations that share a record lose nothing of each other's runs.

Each result also holds the code it was made by: :attr:`~sb3_mac.experiments.RunResult.code_key` (the hash of
the learner's and the envs' import closure and of the library versions, :mod:`~sb3_mac.experiments.code_key`)
and the commit (``code_version``). Two readings follow:

- :meth:`RunRecord.get`, what the runner reuses instead of training: only a result made by the same code
  (the same code key). A run made by other code is trained again, and its new result replaces the old one.
- :meth:`RunRecord.get_any`, what a report reads: the recorded result whatever code made it. The comparison
  report counts its runs per code version, so that runs made before a change can be seen.

Results recorded before code keys were kept have an empty one: reports read them, the runner never reuses them.
So do results recorded under an earlier form of the key (every run had one key, before each learner had its own,
:func:`~sb3_mac.experiments.code_key.run_code_key`): no run has that key now, so they are trained again once.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Generic, TypeVar

from sb3_mac.experiments.spec import CONFIG_SOURCES, RunResult, RunSpec, atomic_write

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


class RunRecord(KeyedLines[RunResult]):
    """The finished runs kept in one JSON-lines file, sorted by key and rewritten by :meth:`save`.

    :param path: the file; it need not exist yet (an empty record), and is written by :meth:`save` only.
    :param root: the repository: a run's config file below it is recorded by its path relative to it (so the
        record names no path of the machine it was made on) and read back below it.
    :raises ValueError: if the file holds a line that is not a recorded run (naming the file and line).
    """

    def __init__(self, path: str | os.PathLike, root: str | os.PathLike | None = None) -> None:
        self.root = Path(root).resolve() if root is not None else None
        self._added: dict[str, RunResult] = {}
        super().__init__(path, strict=True, what="a recorded run, {'key': ..., 'result': ...}")

    def decode(self, entry: dict) -> tuple[str, RunResult]:
        config = entry["result"]["spec"].get("config", "zoo")
        if self.root is not None and config not in CONFIG_SOURCES and not Path(config).is_absolute():
            entry["result"]["spec"]["config"] = str(self.root / config)
        return entry["key"], RunResult.from_dict(entry["result"], reused=True)

    def encode(self, key: str, value: RunResult) -> dict:
        return {"key": key, "result": _portable(value, self.root)}

    def __contains__(self, spec: RunSpec) -> bool:
        return self.get(spec) is not None

    def get(self, spec: RunSpec) -> RunResult | None:
        """The recorded result of ``spec`` made by the code that would make it now (marked ``reused``), or None:
        what may stand in for training it."""
        result = self._entries.get(spec.spec_key)
        return result if result is not None and result.code_key == spec.code_key else None

    def get_any(self, spec: RunSpec) -> RunResult | None:
        """The recorded result of ``spec`` whatever code made it (marked ``reused``), or None: what a report reads."""
        return self._entries.get(spec.spec_key)

    def add(self, results: Iterable[RunResult]) -> int:
        """Keep ``results`` (written at the next :meth:`save`). A run recorded already by the same code is left as
        it is; one recorded by other code is replaced by the new result.

        :return: how many were new or replaced.
        """
        new = 0
        for result in results:
            key = result.spec.spec_key
            recorded = self._entries.get(key)
            if recorded is None or (recorded.code_key != result.code_key and result.code_key):
                result = dataclasses.replace(result, reused=True)
                self._entries[key] = self._added[key] = result
                new += 1
        return new

    def save(self) -> None:
        """Write the record: the file as it is now (another invocation may have added runs to it) and the
        runs added here, sorted by key, atomically."""
        if not self._added and self.path.exists():
            return
        self.rewrite(self._added)
        self._added = {}


def _portable(result: RunResult, root: Path | None) -> dict:
    """``result`` as a dict, its config file relative to ``root`` when it lies below it."""
    data = result.as_dict()
    config = data["spec"]["config"]
    if root is not None and config not in CONFIG_SOURCES and Path(config).is_absolute():
        with contextlib.suppress(ValueError):
            data["spec"]["config"] = Path(config).resolve().relative_to(root).as_posix()
    return data
