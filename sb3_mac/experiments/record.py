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
import os
from collections.abc import Iterable
from pathlib import Path

from sb3_mac.experiments.keyed_lines import KeyedLines
from sb3_mac.experiments.spec import CONFIG_SOURCES, RunResult, RunSpec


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
