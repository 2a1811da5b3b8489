"""The tuning's second stage: a study's best trials and the learner's defaults, each run again on fresh seeds at the
comparison's full budget, and the config chosen by the IQM of those runs (``scripts/tune.py --rescore``).

One trial on one seed, capped below the budget, chooses a lucky config: the best of 20 single-seed trials can need
ten times its tuning score over other seeds. So each study's :data:`RESCORE_TOP` best complete trials (by the
objective) and its defaults are rescored alike: every candidate is the zoo config entry it would be written as
(:func:`~sb3_mac.experiments.tuning_configs.chosen_entry`: DQN's exploration rescaled, the learner's overrides), run
on :data:`RESCORE_SEEDS` (neither the comparison's seeds nor the tuning seed) for the comparison's budget under the
comparison's solve rule, through the experiment runner (so the runs resume and are shared with any other command that
makes the same spec), and kept in a committed record of runs (``scripts/tune.py --rescore-record``,
:class:`~sb3_mac.experiments.record.RunRecord`), so that a rescoring longer than one sitting resumes on another
machine. A candidate's score is the IQM of its runs' steps-to-solve, an unsolved run counting as the
budget; ties go to the lower restricted mean, then to the defaults, then to the better trial. The outcome is kept in
the study (:data:`RESCORED_ATTR`), and :func:`~sb3_mac.experiments.tuning.choice` takes it over the tuning seed's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna

from sb3_mac.experiments.executor import Executor
from sb3_mac.experiments.learner_runs import learner_spec
from sb3_mac.experiments.learners import LEARNERS, parse_task
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import RunSpec, run_all
from sb3_mac.experiments.statistics import iqm, restricted_mean
from sb3_mac.experiments.tuning import DEFAULTS_ATTR, RESCORED_ATTR, Choice, best_trials
from sb3_mac.experiments.tuning_configs import chosen_entry
from sb3_mac.experiments.tuning_studies import TuningSettings

#: The seeds of the rescoring runs: not the comparison's (0-9), not the tuning seed (1000).
RESCORE_SEEDS = (2000, 2001, 2002)
#: How many of a study's best complete trials are rescored, beside its defaults.
RESCORE_TOP = 3
#: The keys of a zoo config entry that are not the learner's hyperparameters.
_ENTRY_KEYS = ("env_kwargs", "n_envs", "n_timesteps", "policy")


@dataclass(frozen=True)
class Candidate:
    """A config a study may choose: one of its trials, or the learner's defaults.

    :param source: ``"trial"`` or ``"defaults"``.
    :param number: the trial's number (None for the defaults).
    :param params: the trial's Optuna params (empty for the defaults).
    :param value: the trial's objective on the tuning seed (the defaults' score).
    """

    source: str
    number: int | None
    params: dict[str, Any]
    value: float


def candidates(study: optuna.Study, top: int = RESCORE_TOP) -> list[Candidate]:
    """The study's ``top`` best complete trials (by their objective, then their number) and its defaults (where the
    study ran them).

    :param study: the study.
    :param top: how many trials, >= 1.
    """
    if isinstance(top, bool) or not isinstance(top, int) or top < 1:
        raise ValueError(f"top must be a positive number of trials, got {top!r}")
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    out = [Candidate("trial", t.number, dict(t.params), float(t.value)) for t in best_trials(complete, top)]
    defaults = study.user_attrs.get(DEFAULTS_ATTR)
    if defaults is not None:
        out.append(Candidate("defaults", None, {}, float(defaults["score"])))
    return out


def candidate_spec(label: str, task: str, candidate: Candidate, seed: int, settings: TuningSettings) -> RunSpec:
    """The rescoring run of one candidate on one seed: its zoo config entry, for the comparison's budget.

    :param label: the learner.
    :param task: ``env:NXxNY``.
    :param candidate: the candidate.
    :param seed: the run's seed.
    :param settings: the tuning (the comparison's budget, the cap the entry's exploration is rescaled from).
    """
    learner, (env_id, grid) = LEARNERS[label], parse_task(task)
    as_choice = Choice(candidate.source, candidate.value, None, float("nan"), candidate.number, candidate.params)
    entry = chosen_entry(learner, as_choice, env_id, grid, settings)
    hyperparams = {k: v for k, v in entry.items() if k not in _ENTRY_KEYS}
    rule = learner.tuning_protocol.rule
    return learner_spec(
        learner, env_id, grid, seed, settings.budget, base=hyperparams, n_envs=entry["n_envs"], rule=rule
    )


def score_runs(steps: Sequence[int | None], budget: int) -> tuple[float, float, int]:
    """A candidate's rescoring score: ``(IQM, restricted mean, runs solved)`` of its runs' steps-to-solve, an
    unsolved run (None) counting as ``budget``.

    :param steps: per run, its steps-to-solve or None.
    :param budget: the env-step budget.
    """
    values = [float(budget if s is None else s) for s in steps]
    return float(iqm(values)), restricted_mean(values, budget), sum(s is not None for s in steps)


def rescore(
    studies: dict[tuple[str, str], optuna.Study],
    settings: TuningSettings,
    folder: str | Path,
    workers: int | Executor = 2,
    seeds: Sequence[int] = RESCORE_SEEDS,
    top: int = RESCORE_TOP,
    record: RunRecord | None = None,
) -> dict[tuple[str, str], dict[str, Any]]:
    """Rescore every study's candidates (:func:`candidates`) on ``seeds`` at the comparison's budget, in one round of
    the runner over all studies (``folder``: the runs, reused when an interrupted rescoring runs again), and keep each
    study's outcome in its :data:`RESCORED_ATTR`.

    :param studies: ``(learner, env:NXxNY)`` -> its study.
    :param settings: the tuning.
    :param folder: the runs' folder.
    :param workers: worker processes, or an executor.
    :param seeds: the rescoring seeds.
    :param top: trials rescored per study.
    :param record: a record of finished runs: the runs it holds (made by the same code) are reused, and every run
        that finishes is added to it (saved as the runner saves a record: every few minutes and at the end).
    :return: per study, the outcome it now keeps.
    """
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct seeds, at least one, got {list(seeds)!r}")
    plan = {
        key: [(c, [candidate_spec(*key, c, seed, settings) for seed in seeds]) for c in candidates(study, top)]
        for key, study in studies.items()
    }
    specs = [spec for rows in plan.values() for _, specs in rows for spec in specs]
    outcome = run_all(specs, folder, workers=workers, progress=False, record=record)
    results = {result.spec: result for result in outcome.results}
    out = {}
    for key, rows in plan.items():
        scored = []
        for candidate, specs in rows:
            if not all(spec in results for spec in specs):
                continue  # a run failed: this candidate is not scored (the runner reported it)
            steps = [results[spec].steps_to_solve for spec in specs]
            value, mean, solved = score_runs(steps, settings.budget)
            scored.append({
                "source": candidate.source, "number": candidate.number, "params": candidate.params,
                "tuning_value": candidate.value, "steps_to_solve": steps, "iqm": value, "restricted_mean": mean,
                "solved": solved,
            })  # fmt: skip
        if not scored:
            continue
        best = min(scored, key=lambda c: (c["iqm"], c["restricted_mean"], c["source"] != "defaults", c["tuning_value"]))
        kept = {"seeds": list(seeds), "budget": settings.budget, "candidates": scored, "chosen": scored.index(best)}
        studies[key].set_user_attr(RESCORED_ATTR, kept)
        out[key] = kept
    return out
