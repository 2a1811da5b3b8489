"""Running experiments: :mod:`~sb3_mac.experiments.runner` (one way to train, resumable and parallel)
and :mod:`~sb3_mac.experiments.statistics` (rliable's IQM, stratified bootstrap CIs and performance profiles).

The package itself imports nothing: ``import sb3_mac.experiments.statistics`` loads the statistics alone.
The runner's names below are loaded on first use (``from sb3_mac.experiments import RunSpec`` imports the
runner then).
"""

from __future__ import annotations

from typing import Any

#: The names this package offers: a spec and a result (:mod:`~sb3_mac.experiments.spec`), and the runner's.
_SPEC_NAMES = ("RunResult", "RunSpec")
_RUNNER_NAMES = ("Outcome", "RunFailure", "load_result", "run", "run_all")

__all__ = sorted(_SPEC_NAMES + _RUNNER_NAMES)


def __getattr__(name: str) -> Any:
    """The name ``name`` of the spec or the runner, imported on first use (PEP 562).

    :raises AttributeError: for any other name (a submodule is then imported by the import system).
    """
    if name in _SPEC_NAMES:
        from sb3_mac.experiments import spec as module
    elif name in _RUNNER_NAMES:
        from sb3_mac.experiments import runner as module
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(module, name)
    globals()[name] = value
    return value
