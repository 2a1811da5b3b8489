"""The document of the tuning (``docs/tuning_results.md``): one row per study (:func:`tuning_table`), under
what every study shares (:func:`tuning_document`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import optuna

from sb3_mac.experiments.learners import LEARNERS, LEGACY_TUNING, TUNING
from sb3_mac.experiments.tuning import candidate_name, choice
from sb3_mac.experiments.tuning_rescore import RESCORE_SEEDS, RESCORE_TOP
from sb3_mac.experiments.tuning_studies import FINISHED, TuningSettings, counted


def tuning_table(tasks: Sequence[tuple[str, str]], studies: Mapping[tuple[str, str], optuna.Study]) -> str:
    """One row per study (a study not started yet says so).

    :param tasks: ``(learner, env:NXxNY)`` pairs, in the table's order.
    :param studies: the studies found, by pair.
    """
    rows = [
        "| learner | env | trials finished (complete / pruned / failed) | best score | best steps-to-solve "
        "| best trial | time in trials | best params | defaults: score (steps-to-solve) | chosen |",
        "|---|---|---|---:|---:|---:|---:|---|---:|---|",
    ]
    for label, task in tasks:
        study = studies.get((label, task))
        if study is None:
            rows.append(f"| {label} | {task} | 0 (not started) | - | - | - | - | - | - | - |")
            continue
        chosen = choice(study)
        defaults_text = "not run"
        if chosen is not None and chosen.defaults:
            solved = chosen.defaults["steps_to_solve"]
            defaults_text = f"{chosen.defaults['score']:,.0f} ({f'{solved:,}' if solved else 'unsolved'})"
        chosen_text = "-" if chosen is None else "the defaults" if chosen.source == "defaults" else "best trial"
        if chosen is not None and chosen.rescored is not None:
            chosen_text = "the defaults" if chosen.source == "defaults" else f"trial {chosen.number}"
            chosen_text += ", by its rescoring"
        states = [t.state for t in study.get_trials(deepcopy=False) if counted(t)]
        counts = [states.count(s) for s in FINISHED]
        complete = counts[0] > 0
        best = study.best_trial if complete else None
        spans = [  # not a trial left running by a killed process: its end is when a later start failed it
            t.datetime_complete - t.datetime_start
            for t in study.trials
            if counted(t) and t.datetime_start and t.datetime_complete
        ]
        wall = sum(span.total_seconds() for span in spans) / 60 if spans else math.nan
        params = (
            ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in best.params.items())
            if best
            else "-"
        )
        steps = best.user_attrs.get("steps_to_solve") if best else None
        rows.append(
            f"| {label} | {task} | {sum(counts)} ({' / '.join(map(str, counts))}) "
            f"| {f'{best.value:,.0f}' if best else '-'} | {f'{steps:,}' if steps else 'unsolved' if best else '-'} "
            f"| {best.number if best else '-'} | {'-' if math.isnan(wall) else f'{wall:.0f} min'} | {params} "
            f"| {defaults_text} | {chosen_text} |"
        )
    return "\n".join(rows)


def rescoring_table(tasks: Sequence[tuple[str, str]], studies: Mapping[tuple[str, str], optuna.Study]) -> str:
    """The second stage (:mod:`~sb3_mac.experiments.tuning_rescore`): per rescored study, each candidate (its best
    trials and the defaults, as written into the config) with its tuning score, its runs' steps-to-solve on the
    rescoring seeds, their IQM, restricted mean and runs solved, and which one the study chose; "" where no study
    has been rescored (or its rescoring is stale: a trial finished since beats one it rescored).

    :param tasks: ``(learner, env:NXxNY)`` pairs, in the table's order.
    :param studies: the studies found, by pair.
    """
    rows = [
        "| learner | env | candidate | tuning score | steps-to-solve per seed | IQM | restricted mean | solved "
        "| chosen |",
        "|---|---|---|---:|---|---:|---:|---:|---|",
    ]
    for label, task in tasks:
        study = studies.get((label, task))
        chosen = choice(study) if study is not None else None
        if chosen is None or chosen.rescored is None:
            continue
        kept = chosen.rescored
        for index, candidate in enumerate(kept["candidates"]):
            name = candidate_name(candidate)
            steps = ", ".join("unsolved" if v is None else f"{v:,}" for v in candidate["steps_to_solve"])
            rows.append(
                f"| {label} | {task} | {name} | {candidate['tuning_value']:,.0f} | {steps} | {candidate['iqm']:,.0f} "
                f"| {candidate['restricted_mean']:,.0f} | {candidate['solved']}/{len(candidate['steps_to_solve'])} "
                f"| {'**chosen**' if index == kept['chosen'] else ''} |"
            )
    if len(rows) == 2:
        return ""
    return "\n".join(rows)


def tuning_document(
    command: str,
    settings: TuningSettings,
    table: str,
    continue_command: str,
    root: Path = Path("."),
    rescoring: str = "",
) -> str:
    """The whole document: the protocol every study shares, then ``table``, then the rescoring's ``rescoring``.

    :param command: the command line it says it was generated by.
    :param settings: the tuning.
    :param table: :func:`tuning_table`.
    :param continue_command: the command that continues an unfinished study.
    :param root: the repository, which the storage's path is given relative to.
    :param rescoring: :func:`rescoring_table` ("": no study rescored yet).
    """
    storage = settings.storage_label(root)
    protocols = "\n".join(
        f"- {', '.join(label for label, learner in LEARNERS.items() if learner.tuning_protocol == protocol)}: "
        f"at most {settings.n_timesteps or protocol.cap:,} env steps per trial; {protocol.rule.describe()}; "
        f"study names end in `-steps-to-solve{protocol.suffix}`."
        for protocol in (TUNING, LEGACY_TUNING)
    )
    protocols += (
        "\n\nThe full-budget trials ran before the post-solve checks were counted from a solve's last confirming "
        "check: each went on for its 5 checks after its first solved check. A trial's score (its steps-to-solve, "
        "or its final error where it did not solve) is the same under both readings; only how far a solved trial "
        "trained past its solve differs, which no score reads."
    )
    rescoring_text = (
        f"Each study's {RESCORE_TOP} best complete trials and its defaults, each as the config entry it would be "
        f"written as, trained on seeds {', '.join(map(str, RESCORE_SEEDS))} (neither the comparison's nor the tuning "
        f"seed) for {settings.budget:,} env steps under the comparison's solve rule; a candidate's score is the IQM "
        "of its runs' steps-to-solve (an unsolved run counts as the budget; ties: the lower restricted mean, then the "
        "defaults, then the better trial), and the study chooses the lowest (`python scripts/tune.py --report-only "
        "--rescore --write-configs`; its runs are kept in `zoo_configs/optuna/rescore_runs.jsonl`).\n\n"
        + (rescoring or "No study has been rescored yet.")
    )
    return f"""# Tuning every learner on the same budget (Optuna, steps-to-solve)

Generated by `{command}` (do not edit by hand).

One Optuna study per learner and env, {settings.n_trials} finished trials each (complete, pruned or failed),
each trial one training on seed {settings.seed} (not one of the comparison's seeds), the TPE sampler
({settings.n_startup_trials} random start-up trials) and the median pruner (no check reported, so none pruned,
before {settings.n_warmup_steps:,} env steps or before the trial's first update). Search spaces: the zoo's samplers
for PPO, A2C and DQN (also under the place-cell extractor; PPO's training envs are searched too, one of
{", ".join(map(str, LEARNERS["ppo"].n_envs_choices))}), `sb3_mac/zoo/hyperparams_opt.py` for FosterAC (its mode
fixed per learner) and the tabular baselines (Dyna-Q's planning steps fixed per learner). Two protocols, by
whether a verdict of the comparison reads the learner's rows:

{protocols}

Score (minimised): the steps-to-solve; for an unsolved trial
`cap * (1 + e / (1 + e))`, with `e` its final exhaustive error, so it ranks below every solved trial.
Each study also scores the constructor's defaults (on the learner's training envs; on one env where the envs are
searched) under the same protocol;
`zoo_configs/` holds each study's choice: its best trial, or the defaults where they scored lower; once the study
is rescored (below), the candidate of the lowest IQM there.
Studies: `sqlite:///{storage}` (study names `<learner>-<env>-<NX>x<NY>-steps-to-solve...`).
A study with fewer than {settings.n_trials} finished trials is unfinished: `{continue_command}` continues it.

{table}

## The rescoring

{rescoring_text}
"""
