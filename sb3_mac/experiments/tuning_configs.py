"""The zoo configs that tuning writes (``scripts/tune.py --write-configs``): each study's choice
(:func:`~sb3_mac.experiments.tuning.choice`) as the entry for its env of ``zoo_configs/<learner>.yml``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import optuna
import yaml

from sb3_mac.experiments.learners import LEARNERS, Learner, parse_task
from sb3_mac.experiments.tuning import Choice, choice
from sb3_mac.experiments.tuning_studies import (
    TuningSettings,
    constructor_defaults,
    defaults_n_envs,
    finished,
    sampled_hyperparams,
    trial_n_envs,
)


def chosen_entry(
    learner: Learner, chosen: Choice, env_id: str, grid: tuple[int, int], settings: TuningSettings
) -> dict[str, Any]:
    """The zoo config entry of a study's choice (a trial's sample, or the constructor's defaults), for the
    comparison's budget.

    :param learner: the learner.
    :param chosen: the study's choice.
    :param env_id: the env.
    :param grid: its grid.
    :param settings: the tuning (its cap and the comparison's budget).
    """
    if chosen.source == "trial":
        hyperparams = sampled_hyperparams(learner, chosen.params, None)
    else:  # the defaults; DQN's exploration_fraction is a fraction of the budget, so it is written out
        hyperparams = {k: v for k, v in constructor_defaults(learner.algo).items() if k == "exploration_fraction"}
    hyperparams.update(learner.overrides(grid, hyperparams))
    if "exploration_fraction" in hyperparams:  # a fraction of the budget: keep the env step at which it ends
        fraction = hyperparams["exploration_fraction"]
        hyperparams["exploration_fraction"] = fraction * settings.cap(learner) / settings.budget
    n_envs = trial_n_envs(learner, chosen.params) if chosen.source == "trial" else defaults_n_envs(learner)
    entry = {"env_kwargs": {"grid": list(grid)}, "n_envs": n_envs, "n_timesteps": settings.budget}
    entry["policy"] = learner.policy
    entry.update(hyperparams)
    return entry


def write_configs(
    studies: dict[tuple[str, str], optuna.Study], settings: TuningSettings, root: Path = Path(".")
) -> list[Path]:
    """Each study's choice (:func:`~sb3_mac.experiments.tuning.choice`: its best trial, or the defaults where
    they scored lower) into the entry for its env of ``<root>/zoo_configs/<learner>.yml`` (other entries kept),
    once the study has ``settings.configs_min_trials`` finished trials and a complete trial or a defaults outcome.

    The best trial is the best by the objective, solved or not: a study none of whose trials solved
    within the cap still found its lowest final error, and the config file says it did not solve.

    :param studies: ``(learner, env:NXxNY)`` -> its study.
    :param settings: the tuning.
    :param root: the repository, whose ``zoo_configs/`` the files go to, and which the storage's path is given
        relative to.
    """
    written = []
    enough = settings.configs_min_trials
    for label in dict.fromkeys(label for (label, _), study in studies.items() if finished(study) >= enough):
        learner = LEARNERS[label]
        path = learner.config_path(root)
        entries = yaml.safe_load(path.read_text()) if path.is_file() else {}
        entries = entries or {}
        notes = []
        for (study_label, task), study in studies.items():
            if study_label != label:
                continue
            env_id, grid = parse_task(task)
            kept = "the entry is the earlier one, not from this study" if env_id in entries else "no entry written"
            if finished(study) < settings.configs_min_trials:
                notes.append(f"# {env_id}: study {study.study_name} has {finished(study)} finished trials; {kept}.")
                continue
            chosen = choice(study)
            if chosen is None:
                notes.append(f"# {env_id}: no trial of study {study.study_name} has completed; {kept}.")
                continue
            entries[env_id] = chosen_entry(learner, chosen, env_id, grid, settings)
            complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
            steps = chosen.steps_to_solve
            outcome = (
                f"solved in {steps:,} env steps"
                if steps is not None
                else f"no trial solved within {settings.cap(learner):,} env steps; this one came closest "
                f"(final error {chosen.final_error:.3f})"
            )
            trials = f"{finished(study)} finished trials, {len(complete)} complete"
            if chosen.source == "trial":
                what = f"trial {chosen.number} of study {study.study_name} ({trials})"
            else:
                beaten = (
                    f"its best trial, {chosen.best_trial[0]}, scored {chosen.best_trial[1]:,.0f}"
                    if chosen.best_trial
                    else "no trial completed"
                )
                what = f"the constructor's defaults, scored as a trial of study {study.study_name} ({trials}; {beaten})"
            rescored = chosen.rescored_candidate
            if rescored is not None:
                seeds, n = chosen.rescored["seeds"], len(chosen.rescored["candidates"])
                outcome += (
                    f"; rescored on seeds {', '.join(map(str, seeds))} at {chosen.rescored['budget']:,} env steps: "
                    f"IQM {rescored['iqm']:,.0f} ({rescored['solved']}/{len(seeds)} solved), the lowest of the {n} "
                    "candidates (the study's best trials and the defaults)"
                )
            notes.append(f"# {env_id}: {what}, score {chosen.value:,.0f}: {outcome}.")
        header = [
            f"# RL Baselines3 Zoo hyperparameters for {learner.label} (--algo {learner.algo}) on the paper's grids.",
            "# Written by `python scripts/tune.py --write-configs` from the Optuna studies in "
            f"{settings.storage_label(root)}",
            "# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.",
            (
                "# n_envs is tuned (one of " + ", ".join(map(str, learner.n_envs_choices)) + "); n_timesteps is not:"
                if learner.n_envs_choices
                else "# n_envs and n_timesteps are not tuned;"
            )
            + " n_timesteps is the comparison's budget.",
            *notes,
        ]
        if learner.placecells:
            header.append(
                "# The place-cell extractor's grid follows the env: scripts/compare.py sets it for every size."
            )
        path.write_text("\n".join(header) + "\n\n" + yaml.safe_dump(entries, sort_keys=False, width=120))
        written.append(path)
    return written
