"""A committed record of finished runs: one JSON line per run, so that results outlive the machine they ran on.

A run's folder (:mod:`~sb3_mac.experiments.runner`) holds its model, logs and TensorBoard files, and it
stays on the machine that trained it. A comparison whose runs take more compute than one sitting
(``scripts/compare.py`` needs many CPU hours) is built up over several machines, so what its report
is made of must travel with the repository: each finished run's :class:`~sb3_mac.experiments.RunResult`
(its spec, its evaluation curve, steps- and time-to-solve; no model) is kept as one line of a
text file, under the run's :attr:`~sb3_mac.experiments.RunSpec.key`::

    {"key": "<spec.key>", "result": {<RunResult.as_dict()>}}

The key hashes the spec and the config it resolves to, so a record made with other hyperparameters
(an edited ``zoo_configs/`` entry) is simply not found, as with run folders. Lines are sorted by key,
so the file changes only where runs were added. :meth:`RunRecord.save` merges with the file as it is
at that moment, so two invocations that share a record lose nothing of each other's runs.

The key does not hash the code. A change to a learner, an env or the evaluation that changes what a run
measures makes the recorded runs stale: delete the record (and ``logs/compare``) and run again. A code hash
in the key would go stale at every edited comment, and force every run to be repeated for nothing. Each
run records the commit it was made with instead (:attr:`~sb3_mac.experiments.RunResult.code_version`), so
that the runs made before such a change can be found and dropped.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
from collections.abc import Iterable
from pathlib import Path

from sb3_mac.experiments.spec import CONFIG_SOURCES, RunResult, RunSpec, atomic_write


class RunRecord:
    """The finished runs kept in one JSON-lines file.

    :param path: the file; it need not exist yet (an empty record), and is written by :meth:`save` only.
    :param root: the repository: a run's config file below it is recorded by its path relative to it (so the
        record names no path of the machine it was made on) and read back below it.
    :raises ValueError: if the file holds a line that is not a recorded run (naming the file and line).
    """

    def __init__(self, path: str | os.PathLike, root: str | os.PathLike | None = None) -> None:
        self.path = Path(path)
        self.root = Path(root).resolve() if root is not None else None
        self._results: dict[str, RunResult] = _read(self.path, self.root)
        self._added: dict[str, RunResult] = {}

    def __len__(self) -> int:
        return len(self._results)

    def __contains__(self, spec: RunSpec) -> bool:
        return spec.key in self._results

    def get(self, spec: RunSpec) -> RunResult | None:
        """The recorded result of ``spec`` (marked ``reused``), or None."""
        return self._results.get(spec.key)

    def add(self, results: Iterable[RunResult]) -> int:
        """Keep ``results`` (written at the next :meth:`save`); a run recorded already is left as it is.

        :return: how many were new.
        """
        new = 0
        for result in results:
            key = result.spec.key
            if key not in self._results:
                result = dataclasses.replace(result, reused=True)
                self._results[key] = self._added[key] = result
                new += 1
        return new

    def save(self) -> None:
        """Write the record: the file as it is now (another invocation may have added runs to it) and the
        runs added here, sorted by key, atomically."""
        if not self._added and self.path.exists():
            return
        merged = {**_read(self.path, self.root), **self._results}
        self._results = merged
        self.path.parent.mkdir(parents=True, exist_ok=True)
        lines = (json.dumps({"key": key, "result": _portable(merged[key], self.root)}) for key in sorted(merged))
        atomic_write(self.path, "".join(f"{line}\n" for line in lines))
        self._added = {}


def _portable(result: RunResult, root: Path | None) -> dict:
    """``result`` as a dict, its config file relative to ``root`` when it lies below it."""
    data = result.as_dict()
    config = data["spec"]["config"]
    if root is not None and config not in CONFIG_SOURCES and Path(config).is_absolute():
        with contextlib.suppress(ValueError):
            data["spec"]["config"] = Path(config).resolve().relative_to(root).as_posix()
    return data


def _read(path: Path, root: Path | None) -> dict[str, RunResult]:
    if not path.exists():
        return {}
    results = {}
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
            config = entry["result"]["spec"].get("config", "zoo")
            if root is not None and config not in CONFIG_SOURCES and not Path(config).is_absolute():
                entry["result"]["spec"]["config"] = str(root / config)
            results[entry["key"]] = RunResult.from_dict(entry["result"], reused=True)
        except (ValueError, KeyError, TypeError) as error:
            raise ValueError(
                f"{path}, line {number}: expected a recorded run, {{'key': ..., 'result': ...}}, "
                f"but could not read it ({type(error).__name__}: {error})"
            ) from error
    return results
