"""Running experiments: :mod:`~sb3_mac.experiments.runner` (one way to train, resumable and parallel)
and :mod:`~sb3_mac.experiments.statistics` (rliable's IQM, stratified bootstrap CIs and performance profiles)."""

from sb3_mac.experiments.runner import Outcome, RunFailure, RunResult, RunSpec, load_result, run, run_all

__all__ = ["Outcome", "RunFailure", "RunResult", "RunSpec", "load_result", "run", "run_all"]
