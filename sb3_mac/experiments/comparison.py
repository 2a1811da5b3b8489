"""The comparison of FosterAC with SB3 baselines (``scripts/compare.py``): its settings, the runs it plans
(:func:`plan_comparison`), running them (:func:`run_planned`), and the numbers the report is read from
(:func:`summarise`, :func:`tuning_seed_steps`, :func:`status_table`, :func:`full_run_time`, :func:`round_costs`).

The markdown is built by :mod:`~sb3_mac.experiments.comparison_report`. Paths are the caller's: ``root`` is the
repository whose ``zoo_configs/`` hold the tuned and shipped configs (``Path(".")``, the working directory, by
default), and the defaults below are relative to it.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from sb3_mac.experiments.arguments import at_least, existing_input, quick_fixes
from sb3_mac.experiments.executor import Executor
from sb3_mac.experiments.learner_runs import row_spec
from sb3_mac.experiments.learners import (
    BUDGET,
    COMPARED_ROWS,
    COMPARISON_RULE,
    LEARNERS,
    is_foster_ac,
    is_verdict_row,
    parse_row,
    parse_task,
    replay_samples_per_step,
)
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import Outcome, RunResult, RunSpec, finished_results, run_all
from sb3_mac.experiments.scaling import SCALING_GRIDS, scaling_specs
from sb3_mac.experiments.statistics import (
    iqm_ci,
    iqm_is_bound,
    iqm_ratio_ci,
    km_median,
    km_median_is_bound,
    ratio_bound,
    restricted_mean,
    solve_values,
    solved_fraction_ci,
)
from sb3_mac.experiments.traces import traces_specs
from sb3_mac.experiments.tuning import best_trials, candidate_name, choice
from sb3_mac.experiments.widths import WIDER_CELLS, WIDTHS_ROW, widths_specs

#: The record of every finished run of the comparison, committed (``sb3_mac.experiments.record``), relative to
#: the repository.
RECORD = Path("docs") / "data" / "comparison_runs.jsonl"
#: The report, relative to the repository.
REPORT = Path("docs") / "comparison.md"
ENVS = (
    "CameraGrid-v0:20x20", "NavigationGrid-v0:21x21", "CameraGrid-v0:33x25", "NavigationGrid-v0:33x25",
    "CameraGrid-v0:64x48", "NavigationGrid-v0:64x48",
)  # fmt: skip
#: Grids of the comparison section where only the verdict rows run
#: (:func:`~sb3_mac.experiments.learners.is_verdict_row`): the largest, where every other row would cost most and
#: no verdict reads it.
VERDICT_ONLY_GRIDS = ((64, 48),)
#: Seeds on the paper's main grids; every other size gets ``--seeds-elsewhere``.
MAIN_GRIDS = ((20, 20), (21, 21))
#: FosterAC with the paper's settings and with its shipped config (set for every grid size), and the tuned
#: DQN and PPO.
SCALING_ROWS = ("foster_ac_winner:defaults", "foster_ac_population:shipped", "dqn:tuned", "ppo:tuned")
#: Every ``env:NXxNY`` of the scaling section.
ALL_SCALING_GRIDS = tuple(f"{env_id}:{nx}x{ny}" for env_id, grids in SCALING_GRIDS.items() for nx, ny in grids)
#: The report's sections, in order.
SECTIONS = ("comparison", "scaling", "traces", "widths")
#: The rows of ``--quick``: the cheap rows, and the tuned path through FosterAC's shipped config.
QUICK_PAIRS = (("foster_ac_winner", "defaults"), ("foster_ac_population", "tuned"), ("a2c", "defaults"))


def row_seeds(settings: ComparisonSettings, label: str, row: str, grid: tuple[int, int]) -> int:
    """The seeds of a row on a grid: ``settings.seeds`` on 20x20 and 21x21 and for a verdict row
    (:func:`~sb3_mac.experiments.learners.is_verdict_row`) everywhere, ``settings.seeds_elsewhere`` otherwise (and
    in the quick check).

    :param settings: the comparison.
    :param label: the learner.
    :param row: its row.
    :param grid: the env's grid.
    """
    verdict = is_verdict_row(label, row, tuple(grid)) and not settings.quick
    return settings.seeds if tuple(grid) in MAIN_GRIDS or verdict else settings.seeds_elsewhere


def row_name(label: str, row: str) -> str:
    """``<learner>:<row>``.

    :param label: the learner's label.
    :param row: one of its rows.
    """
    return f"{label}:{row}"


@dataclass(frozen=True)
class ComparisonSettings:
    """What a comparison runs (the command line of ``scripts/compare.py``).

    :param sections: the report's sections (of :data:`SECTIONS`).
    :param learners: the learners asked for (what a partial run leaves out is read against all of them).
    :param rows: the rows asked for.
    :param pairs: the ``(learner, row)`` pairs of the comparison section.
    :param envs: ``env:NXxNY`` entries of the comparison section.
    :param seeds: seeds on 20x20 and 21x21.
    :param traces_seeds: seeds per (gamma, lambda) pair of the traces section.
    :param seeds_elsewhere: seeds on every other size (and in the scaling section).
    :param budget: the env-step budget of every run.
    :param reference: the FosterAC row every ratio is taken to.
    :param scaling_rows: ``<learner>:<row>`` entries of the scaling section.
    :param scaling_grids: ``env:NXxNY`` entries of the scaling section.
    :param quick: the small end-to-end check (:func:`quick_settings`), which prints only.
    """

    sections: tuple[str, ...] = SECTIONS
    learners: tuple[str, ...] = tuple(LEARNERS)
    rows: tuple[str, ...] = COMPARED_ROWS
    pairs: tuple[tuple[str, str], ...] = tuple((label, row) for label in LEARNERS for row in COMPARED_ROWS)
    envs: tuple[str, ...] = ENVS
    seeds: int = 10
    traces_seeds: int = 20
    seeds_elsewhere: int = 5
    budget: int = BUDGET
    reference: str = "foster_ac_population:tuned"
    scaling_rows: tuple[str, ...] = SCALING_ROWS
    scaling_grids: tuple[str, ...] = ALL_SCALING_GRIDS
    quick: bool = False


def quick_settings(settings: ComparisonSettings) -> ComparisonSettings:
    """``settings`` made the quick check: FosterAC and A2C, 2 seeds, 3x3 and 5x5, 3,000 steps.

    :param settings: the settings asked for (their sections, learners and rows are kept).
    """
    return dataclasses.replace(
        settings, pairs=QUICK_PAIRS, envs=("CameraGrid-v0:5x5",), seeds=2, seeds_elsewhere=2, budget=3_000,
        traces_seeds=1, reference="foster_ac_winner:defaults", scaling_rows=("foster_ac_winner:defaults",),
        scaling_grids=("CameraGrid-v0:3x3", "CameraGrid-v0:5x5"), quick=True,
    )  # fmt: skip


#: The flags ``--quick`` sets itself (see :func:`quick_settings`): given with ``--quick``, they are refused.
QUICK_FIXES = {
    "--learners": "foster_ac_winner, foster_ac_population, a2c", "--rows": "their rows of QUICK_PAIRS",
    "--envs": "CameraGrid-v0:5x5", "--seeds": "2", "--seeds-elsewhere": "2", "--traces-seeds": "1",
    "--budget": "3,000", "--reference": "foster_ac_winner:defaults", "--scaling-rows": "foster_ac_winner:defaults",
    "--scaling-grids": "CameraGrid-v0:3x3 and 5x5",
}  # fmt: skip


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse a bad command line of ``scripts/compare.py`` before any work starts, ``--quick`` included: seeds and
    the budget below 1, workers below 0, an ``env:NXxNY`` entry that names no grid env, a flag ``--quick`` fixes
    (:data:`QUICK_FIXES`), and ``--report-only``/``--status`` over a ``--record`` that does not exist.

    :raises ValueError: one line naming the flag and its value.
    """
    at_least(args, 1, "--seeds", "--traces-seeds", "--seeds-elsewhere", what="seeds")
    at_least(args, 1, "--budget", what="env steps")
    at_least(args, 0, "--workers")
    for flag in ("--envs", "--scaling-grids"):
        for entry in getattr(args, flag[2:].replace("-", "_")):
            _task(entry, flag)
    quick_fixes(parser, args, QUICK_FIXES)
    if (args.report_only or args.status) and not args.quick:
        existing_input(args.record, "--record", "the record of finished runs the report is made from")


def _task(entry: str, option: str) -> tuple[str, tuple[int, int]]:
    try:
        return parse_task(entry)
    except ValueError as error:
        raise ValueError(f"{option}: {error}") from None


@dataclass
class Plan:
    """The runs of a comparison, by section.

    :param specs: every run, each once, in :func:`run_order` (the main grids' first, the costliest first in each).
    :param tasks: the comparison section's ``(env_id, grid)``.
    :param scaling: the scaling section's runs.
    :param traced: the traces section's ``(env_id, grid)``.
    :param traces: its runs.
    :param widths: the widths study's runs.
    :param widths_reference: the shipped and baseline rows the widths study is read with.
    :param missing: what the report cannot show, in words (a row without a config for an env, runs unfinished).
    :param missing_verdict_rows: the verdict rows among them (:func:`~sb3_mac.experiments.learners.is_verdict_row`)
        without a tuned entry for an env: a full run refuses to start without them (``scripts/compare.py``).
    """

    specs: list[RunSpec]
    tasks: list[tuple[str, tuple[int, int]]]
    scaling: list[RunSpec] = field(default_factory=list)
    traced: list[tuple[str, tuple[int, int]]] = field(default_factory=list)
    traces: list[RunSpec] = field(default_factory=list)
    widths: list[RunSpec] = field(default_factory=list)
    widths_reference: list[RunSpec] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    missing_verdict_rows: list[str] = field(default_factory=list)


def plan_comparison(settings: ComparisonSettings, root: Path = Path(".")) -> Plan:
    """Every run the settings ask for.

    :param settings: the comparison.
    :param root: the repository (its ``zoo_configs/`` hold the tuned and shipped configs).
    :raises ValueError: for a bad env or grid entry (naming its option), a seed count below 1 or a bad row.
    """
    scaling_grids: dict[str, tuple[tuple[int, int], ...]] = {}
    for env_id, grid in (_task(entry, "--scaling-grids") for entry in settings.scaling_grids):
        scaling_grids[env_id] = (*scaling_grids.get(env_id, ()), grid)
    for name in ("seeds", "seeds_elsewhere", "traces_seeds"):
        if getattr(settings, name) < 1:
            raise ValueError(
                f"--{name.replace('_', '-')} must be a positive number of seeds, got {getattr(settings, name)}"
            )
    parse_row(settings.reference)
    for entry in settings.scaling_rows:
        parse_row(entry)
    tasks = [_task(entry, "--envs") for entry in settings.envs]
    plan = Plan([], tasks)
    budget, sections = settings.budget, settings.sections
    if "comparison" in sections:
        for env_id, grid in tasks:
            for label, row in settings.pairs:
                if grid in VERDICT_ONLY_GRIDS and not is_verdict_row(label, row, grid):
                    continue
                seeds = row_seeds(settings, label, row, grid)
                runs = [row_spec(LEARNERS[label], row, env_id, grid, seed, budget, root) for seed in range(seeds)]
                if None in runs:
                    what = f"{row_name(label, row)} on {env_id} {grid[0]}x{grid[1]}"
                    plan.missing.append(f"{what} (no tuned entry for the env)")
                    if is_verdict_row(label, row, grid):
                        plan.missing_verdict_rows.append(what)
                plan.specs += [s for s in runs if s is not None]
    elsewhere = settings.seeds_elsewhere
    if "scaling" in sections:
        plan.scaling = rows_on_grids(
            settings.scaling_rows, scaling_grids, elsewhere, budget, plan.missing, "scaling", root
        )
        plan.specs += plan.scaling
    plan.traced = [(env_id, grid) for env_id, grid in tasks if grid in MAIN_GRIDS or settings.quick]
    if "traces" in sections:
        plan.traces = traces_specs(plan.traced, range(settings.traces_seeds), budget, root)
    plan.specs += plan.traces
    if "widths" in sections:
        widths_grids = {env_id: grids for env_id, grids in scaling_grids.items() if env_id in WIDER_CELLS}
        plan.widths = widths_specs(widths_grids, range(elsewhere), budget, root)
        read_with = dict.fromkeys([WIDTHS_ROW, *(e for e in settings.scaling_rows if not is_foster_ac(e))])
        plan.widths_reference = rows_on_grids(
            read_with, widths_grids, elsewhere, budget, plan.missing, "the widths study", root
        )
        plan.specs += plan.widths + plan.widths_reference
    plan.specs = sorted(dict.fromkeys(plan.specs), key=run_order)
    return plan


def cached_legacy_results(
    specs: Sequence[RunSpec], log_folder: Path, record: RunRecord | None
) -> dict[RunSpec, RunResult]:
    """The tiered run's cache: each recorded run of a row no verdict reads (under
    :data:`~sb3_mac.experiments.learners.LEGACY_RULE`), whatever code recorded it; such a row runs once.

    :param specs: the planned runs.
    :param log_folder: the runs' folders.
    :param record: the committed record of finished runs, or None.
    """
    legacy = [spec for spec in specs if spec.solve_rule != COMPARISON_RULE]
    found = finished_results(legacy, log_folder, record, any_code=True)
    return {spec: result for spec, result in zip(legacy, found) if result is not None}


def reusable_results(specs: Sequence[RunSpec], log_folder: Path, record: RunRecord | None) -> list[RunResult | None]:
    """Each planned run's result that a round reuses, None where the round runs it: a legacy row's from
    :func:`cached_legacy_results`; a verdict row's only where its run key matches (the learner's code, its config
    and the library versions), so it reruns after a change to any of them.

    :param specs: the planned runs.
    :param log_folder: the runs' folders.
    :param record: the committed record of finished runs, or None.
    """
    cached = cached_legacy_results(specs, log_folder, record)
    rest = [spec for spec in specs if spec not in cached]
    found = dict(zip(rest, finished_results(rest, log_folder, record)))
    return [cached[spec] if spec in cached else found[spec] for spec in specs]


def run_planned(
    plan: Plan,
    log_folder: Path,
    record: RunRecord | None,
    workers: int | Executor,
    tensorboard: bool = True,
    report_only: bool = False,
) -> Outcome:
    """Run the plan's runs (those finished already are reused; a legacy row's, under
    :data:`~sb3_mac.experiments.learners.LEGACY_RULE`, whatever code recorded it: it runs once), or with
    ``report_only`` only gather the finished ones: runs finished in ``log_folder`` but not yet in ``record`` are
    added to it, and the runs not finished are named in :attr:`Plan.missing`.

    :param plan: the runs.
    :param log_folder: the runs' folders.
    :param record: the committed record of finished runs, or None.
    :param workers: worker processes.
    :param tensorboard: whether the runs write TensorBoard logs.
    :param report_only: train nothing; the report reads every recorded run, whatever code made it (it counts
        them per code version).
    """
    specs = plan.specs
    if not report_only:
        # The tiered run: a legacy row's recorded run is kept whatever code made it; the runner reuses the rest by
        # their run keys (as reusable_results reads them for --status).
        cached = cached_legacy_results(specs, log_folder, record)
        outcome = run_all(
            [spec for spec in specs if spec not in cached], log_folder, workers=workers, tensorboard=tensorboard,
            record=record,
        )  # fmt: skip
        return Outcome(
            [*outcome.results, *cached.values()], outcome.failures, outcome.reused + len(cached), outcome.wall_clock
        )
    results = [r for r in finished_results(specs, log_folder, record, any_code=True) if r is not None]
    if record is not None:  # runs finished in the folder but not yet recorded
        record.add(results)
        record.save()
    plan.missing.append(f"{len(specs) - len(results)} of the {len(specs)} runs, not finished yet")
    return Outcome(results, [], len(results), 0.0)


def summarise(
    groups: dict[str, list[RunResult]], budget: int, reference: str, planned: int | Mapping[str, int] | None = None
) -> dict[str, dict]:
    """Per row: its runs solved (with a Wilson interval), its IQMs with CIs, its ratio to ``reference`` and its
    costs. An unsolved run is censored at the budget (``steps_censored``, per run): ``steps_bound`` says whether that
    makes the steps-to-solve IQM a lower bound, ``ratio_bound`` what the ratio then is
    (:func:`~sb3_mac.experiments.statistics.ratio_bound`), and the Kaplan-Meier median (None: beyond the budget)
    and the restricted mean stand beside the IQM. The CIs of the IQMs and of the ratio hold whatever the censored
    runs' true values are (:func:`~sb3_mac.experiments.statistics.iqm_ratio_ci`).

    :param groups: ``<learner>:<row>`` -> its runs.
    :param budget: the env-step budget (an unsolved run counts as it).
    :param reference: the row every ratio is taken to.
    :param planned: the runs planned for every row, or per row (default: those it has), to tell an unfinished row.
    """
    values = {name: solve_values(runs, budget) for name, runs in groups.items()}
    censored = {name: np.array([not r.solved for r in runs]) for name, runs in groups.items()}
    steps = iqm_ci({name: v[0] for name, v in values.items()}, censored=censored)
    seconds = iqm_ci({name: v[1] for name, v in values.items()}, censored=censored)
    finals = iqm_ci({name: [r.final_error for r in runs] for name, runs in groups.items()})
    summary = {}
    bound = {name: iqm_is_bound(sum(not r.solved for r in runs), len(runs)) for name, runs in groups.items()}
    for name, runs in groups.items():
        solved = sum(r.solved for r in runs)
        ratio = (
            iqm_ratio_ci(values[name][0], values[reference][0], 0, censored[name], censored[reference])
            if reference in values
            else None
        )
        summary[name] = {
            "n": len(runs),
            "planned": max((planned.get(name, 0) if isinstance(planned, Mapping) else planned) or 0, len(runs)),
            "solved": solved,
            "wilson": solved_fraction_ci(solved, len(runs)),
            "steps": steps[name],
            "steps_bound": bound[name],
            "km_median": km_median(values[name][0], [r.solved for r in runs]),
            "km_bound": km_median_is_bound(values[name][0], [r.solved for r in runs]),
            "restricted_mean": restricted_mean(values[name][0], budget),
            "ratio": ratio,
            "ratio_bound": ratio_bound(bound[name], bound[reference]) if reference in values else None,
            "time_to_solve": seconds[name],
            "final": finals[name],
            "wall_median": float(np.median([r.wall_clock for r in runs])),
            "fps_median": float(np.median([r.num_timesteps / r.train_cpu for r in runs])),
            "replay": replay_samples_per_step(runs[0].spec.algo, runs[0].hyperparams),
            "updates": _median_or_none([r.updates_per_step for r in runs]),
            "steps_values": values[name][0],
            "steps_censored": censored[name],
            "cpu_median": float(np.median([r.train_cpu for r in runs])),
            "cpu_values": np.array([r.train_cpu for r in runs], float),
            "legacy": any(r.spec.solve_rule != COMPARISON_RULE for r in runs),
            "unlearned": unlearning(runs),
        }
    return summary


def _median_or_none(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.median(known)) if known else None


def unlearning(runs: Sequence[RunResult]) -> tuple[int, int] | None:
    """Post-solve unlearning of a row: ``(runs unsolved at one of the checks after their solve was confirmed,
    runs that solved with at least one check after it)`` (:attr:`~sb3_mac.experiments.spec.RunResult.unlearned`);
    None where its runs make no post-solve checks (the legacy rule).

    :param runs: the row's runs.
    """
    seen = [r.unlearned for r in runs if r.spec.post_solve_checks]
    if not seen:
        return None
    measured = [value for value in seen if value is not None]
    return sum(measured), len(measured)


#: The best trials of a study the report shows where a tuned row's IQM is far above its tuning score.
SHOWN_TRIALS = 5


class TuningSeed(NamedTuple):
    """A tuned row's outcome in its tuning: the steps-to-solve of its config (the study's choice) and of the
    learner's defaults on the tuning seed under the same protocol (None: not solved within the cap;
    ``defaults_run`` False: the study never ran them), the study's best complete trials ``(number, score)``, best
    first, and, where the study was rescored (:mod:`~sb3_mac.experiments.tuning_rescore`), the choice's score
    there, ``(IQM, runs solved, runs)`` on the rescoring seeds, and every rescored candidate ``(name, IQM)``."""

    chosen: int | None
    defaults: int | None = None
    defaults_run: bool = False
    trials: tuple[tuple[int, float], ...] = ()
    rescored: tuple[float, int, int] | None = None
    candidates: tuple[tuple[str, float], ...] = ()

    @property
    def score(self) -> int | float | None:
        """The score the config was chosen by: its rescored IQM where it was rescored, else its steps-to-solve on
        the tuning seed (None: unsolved there)."""
        return self.rescored[0] if self.rescored is not None else self.chosen


def tuning_seed_steps(
    names: Sequence[str], env_id: str, grid: tuple[int, int], storage_path: Path
) -> dict[str, TuningSeed]:
    """Each tuned row's outcome in its tuning: its study's choice, the one its config holds
    (``scripts/tune.py --write-configs``, :func:`~sb3_mac.experiments.tuning.choice`), on the tuning seed and,
    where the study was rescored, on the rescoring seeds; and the defaults' on the tuning seed.
    Rows whose study is not in the storage (or a storage that does not exist) are left out.

    :param names: ``<learner>:<row>`` names; only the ``tuned`` ones are looked up.
    :param storage_path: the tuning's SQLite file.
    :param env_id: the env.
    :param grid: its grid.
    """
    import optuna

    found: dict[str, TuningSeed] = {}
    if not storage_path.is_file():  # opening a missing SQLite file would create it
        return found
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    for name in names:
        label, row = parse_row(name)
        if row != "tuned":
            continue
        try:
            study = optuna.load_study(
                study_name=LEARNERS[label].study_name(env_id, grid), storage=f"sqlite:///{storage_path}"
            )
        except KeyError:  # no such study
            continue
        chosen = choice(study)
        if chosen is not None:
            ran = chosen.defaults is not None
            complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
            best = tuple((t.number, float(t.value)) for t in best_trials(complete, SHOWN_TRIALS))
            rescored, scored = chosen.rescored_candidate, ()
            if rescored is not None:
                scored = tuple((candidate_name(c), float(c["iqm"])) for c in chosen.rescored["candidates"])
                rescored = (float(rescored["iqm"]), int(rescored["solved"]), len(rescored["steps_to_solve"]))
            found[name] = TuningSeed(
                chosen.steps_to_solve, chosen.defaults["steps_to_solve"] if ran else None, ran, best, rescored, scored
            )
    return found


def extended_curves(runs: Sequence[RunResult], end: int) -> list[tuple[list, list, list]]:
    """Each run's curve; a run that stopped once solved is carried on at its last evaluation to ``end`` (the budget):
    its policy stays the one it stopped with. The longest run comes first: its checks are the curves' common steps.

    :param runs: one row's runs.
    :param end: the env step the curves are carried on to (the budget).
    """
    curves = []
    for r in sorted(runs, key=lambda r: -len(r.timesteps)):
        steps, errors, successes = list(r.timesteps), list(r.error), list(r.success_rate)
        if steps[-1] < end:
            steps, errors, successes = [*steps, end], [*errors, errors[-1]], [*successes, successes[-1]]
        curves.append((steps, errors, successes))
    return curves


def status_table(specs: Sequence[RunSpec], found: Sequence[RunResult | None]) -> str:
    """How far the planned runs are: per env, grid and row, the runs finished (in the folder or the record) of
    those planned, the worker-minutes they took, and the minutes the rest would take at their mean (unknown
    for a row with none finished yet); and how many of the runs to go are of verdict rows.

    :param specs: the planned runs.
    :param found: each one's result, or None where it has not finished.
    """
    groups: dict[tuple[str, str, str], list[RunResult | None]] = {}
    for spec, result in zip(specs, found):
        grid = f"{spec.grid[0]}x{spec.grid[1]}" if spec.grid else "-"
        groups.setdefault((spec.env_id, grid, spec.label), []).append(result)
    rows = [
        "| env | grid | row | finished | worker-min taken | worker-min to go (est.) |",
        "|---|---|---|---:|---:|---:|",
    ]
    total_taken, total_left, unknown = 0.0, 0.0, 0
    for (env_id, grid, label), results in sorted(groups.items()):
        done = [r for r in results if r is not None]
        taken = sum(r.wall_clock for r in done) / 60
        left = (len(results) - len(done)) * taken / len(done) if done else None
        total_taken += taken
        if left is None:
            unknown += len(results)
        else:
            total_left += left
        rows.append(
            f"| {env_id} | {grid} | {label} | {len(done)}/{len(results)} | {taken:.1f} "
            f"| {'?' if left is None else f'{left:.1f}'} |"
        )
    finished = sum(r is not None for r in found)
    left = [spec for spec, result in zip(specs, found) if result is None]
    verdict_left = sum(spec.solve_rule == COMPARISON_RULE for spec in left)
    return "\n".join(rows) + (
        f"\n\nTo run: {verdict_left} runs of verdict rows (the comparison's solve rule) and "
        f"{len(left) - verdict_left} of legacy rows."
        f"\n{finished} of {len(specs)} runs finished, {total_taken:.0f} worker-minutes taken; the rest: about "
        f"{total_left:.0f} worker-minutes{f' and {unknown} runs of rows with none finished yet' if unknown else ''}."
        f"\nThe code of the finished runs: {code_versions([r for r in found if r is not None])}."
    )


#: The aim for the whole comparison: every planned run within this many minutes on this many cores.
FULL_RUN_AIM = (90, 2)


def full_run_time(results: Sequence[RunResult], planned: int) -> str:
    """How the whole comparison stands against :data:`FULL_RUN_AIM`: the wall clock its finished runs alone
    would take on its cores, one run per core, and the rows whose runs cost the most.

    :param results: the finished runs.
    :param planned: how many runs are planned.
    """
    minutes, cores = FULL_RUN_AIM
    need = sum(r.wall_clock for r in results) / 60 / cores
    rows: dict[str, list[float]] = {}
    for r in results:
        grid = f"{r.spec.grid[0]}x{r.spec.grid[1]}" if r.spec.grid else "-"
        rows.setdefault(f"{r.spec.label} on {r.spec.env_id} {grid}", []).append(r.wall_clock / 60)
    costliest = sorted(rows.items(), key=lambda item: -sum(item[1]))[:3]
    named = "; ".join(f"{name}, {sum(m):.0f} worker-minutes over {len(m)} runs" for name, m in costliest)
    verdict = "met" if need <= minutes and len(results) == planned else "not met"
    return (
        f"The aim of the whole comparison within {minutes} min on {cores} cores is {verdict}: the {len(results)} "
        f"of {planned} planned runs finished so far alone take {need:.0f} min on {cores} cores, one run per core"
        f"{'' if len(results) == planned else ', and the rest take more'}. What costs most: {named}."
    )


#: The tiered run's aims: the verdict rows (the comparison's solve rule) from scratch within this many worker-hours,
#: and a round after a change to one learner's own code within ``(minutes, cores)``.
VERDICT_COST_AIM_HOURS = 12.0
ROUND_AIM = (90, 2)
#: The learners' own modules whose change a round is measured for: FosterAC's, and each tabular learner's.
ROUND_MODULES = (
    "sb3_mac.foster_ac.foster_ac",
    "sb3_mac.tabular.q_learning",
    "sb3_mac.tabular.q_lambda",
    "sb3_mac.tabular.dyna_q",
    "sb3_mac.tabular.rmax",
)


def run_closures(specs: Sequence[RunSpec]) -> list[frozenset[str]]:
    """Each run's code closure: the modules of ours its run key hashes
    (:func:`~sb3_mac.experiments.code_key.run_roots`), so a change to any of them reruns it.

    :param specs: the runs.
    """
    from sb3_mac.experiments.code_key import import_closure, run_roots

    closures: dict[tuple[str, ...], frozenset[str]] = {}
    out = []
    for spec in specs:
        roots = run_roots(spec.algo, spec.code_modules())
        if roots not in closures:
            closures[roots] = frozenset(import_closure(roots))
        out.append(closures[roots])
    return out


def reruns_after(specs: Sequence[RunSpec], module: str) -> list[bool]:
    """For each run, whether a change to ``module`` reruns it (``module`` is in its :func:`run_closures`).

    :param specs: the runs.
    :param module: one of our modules, e.g. ``"sb3_mac.tabular.q_learning"``.
    """
    return [module in closure for closure in run_closures(specs)]


def round_costs(results: Sequence[RunResult], specs: Sequence[RunSpec]) -> str:
    """The tiered run's costs, summed from the record: the verdict rows' runs from scratch against
    :data:`VERDICT_COST_AIM_HOURS`, and, per module of :data:`ROUND_MODULES`, the round a change to it would take
    (the verdict runs it reruns, their worker time spread over the cores, or their longest run where that is
    longer) against :data:`ROUND_AIM`. Legacy rows run once and are in neither.

    :param results: the finished runs.
    :param specs: the planned runs.
    """
    verdict = [r for r in results if r.spec.solve_rule == COMPARISON_RULE]
    planned = sum(spec.solve_rule == COMPARISON_RULE for spec in specs)
    hours = sum(r.wall_clock for r in verdict) / 3600
    complete = len(verdict) == planned
    met = "met" if complete and hours <= VERDICT_COST_AIM_HOURS else "not met" if complete else "not read yet"
    lines = [
        f"The verdict rows from scratch, summed from the record: {hours:.1f} worker-hours over {len(verdict)} of their "
        f"{planned} planned runs (aim <= {VERDICT_COST_AIM_HOURS:g} worker-hours: {met}"
        f"{'' if complete else '; the rest are still to run'})."
    ]
    minutes_aim, cores = ROUND_AIM
    closures = run_closures([r.spec for r in verdict])
    for module in ROUND_MODULES:
        runs = [r for r, closure in zip(verdict, closures) if module in closure]
        if not runs:
            continue
        seconds = [r.wall_clock for r in runs]
        minutes = max(sum(seconds) / cores, max(seconds)) / 60
        ok = "met" if complete and minutes <= minutes_aim else "not met" if complete else "not read yet"
        lines.append(
            f"- A round after a change to `{module}` reruns {len(runs)} runs: {minutes:.0f} min on {cores} cores "
            f"(aim <= {minutes_aim} min: {ok})."
        )
    return "\n".join(lines)


def code_versions(results: Sequence[RunResult]) -> str:
    """Which code the runs were made with (:attr:`RunResult.code_version`): each version and its count,
    the most runs first; runs made before a run kept it are counted as such ("none" for no runs).

    :param results: the runs.
    """
    counts = Counter(r.code_version or "not kept (made before runs recorded it)" for r in results)
    ordered = sorted(counts.items(), key=lambda item: (-item[1], item[0]))
    return ", ".join(f"{version}: {n}" for version, n in ordered) or "none"


def rows_on_grids(
    entries: Sequence[str],
    grids: dict[str, tuple[tuple[int, int], ...]],
    seeds: int,
    budget: int,
    missing: list[str],
    section: str,
    root: Path = Path("."),
) -> list[RunSpec]:
    """The runs of each ``<learner>:<row>`` entry on each env's grids (:func:`scaling_specs`); a row with no
    config for an env is left out there, and named in ``missing``.

    :param entries: ``<learner>:<row>`` entries.
    :param grids: env id -> its grids.
    :param seeds: seeds per grid.
    :param budget: the env-step budget.
    :param missing: what the report cannot show; appended to.
    :param section: the section's name, for ``missing``.
    :param root: the repository.
    """
    specs = []
    for entry in entries:
        for env_id, env_grids in grids.items():
            try:
                specs += scaling_specs([entry], {env_id: env_grids}, range(seeds), budget, root)
            except ValueError:
                missing.append(f"{entry} on {env_id} in {section} (no tuned entry for the env)")
    return specs


def run_order(spec: RunSpec) -> tuple[int, float]:
    """The sort key that orders a comparison's runs: first the verdict rows' runs (under
    :data:`~sb3_mac.experiments.learners.COMPARISON_RULE`) on the paper's main grids (:data:`MAIN_GRIDS`, where the
    aims are read), then the verdict rows' other runs, then the legacy rows' (which no verdict reads; theirs on the
    main grids first), so that a
    run spread over several sittings can read its aims as soon as possible; within each, the slowest first (its
    learner's cost per env step, :attr:`~sb3_mac.experiments.learners.Learner.cost`, times its nodes), so that no
    long run is left last.

    :param spec: the run.
    """
    learner = LEARNERS.get(spec.label.split(":")[0])
    nodes = spec.grid[0] * spec.grid[1] if spec.grid else 1
    tier = (0 if spec.solve_rule == COMPARISON_RULE else 2) + (0 if spec.grid in MAIN_GRIDS else 1)
    return tier, -(learner.cost if learner is not None else 0.2) * nodes
