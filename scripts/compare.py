"""Compare FosterAC with SB3 baselines, default and tuned, on both units and several grid sizes, and how each scales.

    python scripts/compare.py                     # everything; writes docs/comparison.md and its figures
    python scripts/compare.py --sections comparison --envs CameraGrid-v0:20x20
    python scripts/compare.py --quick             # a small end-to-end check (seconds), prints only
    python scripts/compare.py --status            # how many planned runs are finished, and what is left
    tensorboard --logdir logs/compare             # every run side by side

Every run goes through the experiment runner (``sb3_mac.experiments``), i.e. the zoo's own training
on the batched ``GridVecEnv``, for the learners of ``sb3_mac.experiments.learners``: FosterAC in
winner mode (the paper) and in population mode, PPO and A2C (``MlpPolicy``), DQN, and PPO and DQN
over the place-cell extractor (the features FosterAC sees, on the env's grid). Each learner has two
rows: ``defaults`` (the constructor's defaults, on one env as SB3's own default) and ``tuned`` (its
entry for the env in ``zoo_configs/``, written by ``scripts/tune.py``; the configs tuned on 20x20 and
21x21 are reused at every other size). The comparison does not tune.

Every run has the same budget (``--budget``, 300,000 env steps) and the same solve rule: the
exhaustive error is checked every 1,000 env steps below 20,000 and every 5,000 after; a run is
solved at the first check with error <= 0.05 and every start reaching the goal that the next check
confirms, and it stops there. The report gives, per env and row, rliable's IQM with a 95%
stratified-bootstrap CI of steps-to-solve and of time-to-solve (the training's CPU seconds, on one thread;
unsolved runs count as the budget and their whole training time, so an IQM with unsolved runs is a lower bound; they are
counted in their own column), the ratio of each row's steps-to-solve IQM to FosterAC's (``--reference``)
with its CI, learning curves and performance profiles; and the scaling section: steps-to-solve and
time-to-solve against the number of nodes from 5x5 to 64x48 on both envs, on log-log axes,
with the exponent of a fitted power law and its CI, over the sizes where at least 80% of the
learner's runs solved; and the traces section: FosterAC in winner mode at the paper's gamma and at
larger ones, without and with eligibility traces (``sb3_mac.experiments.traces``), on the paper's main grids;
and the widths section: the shipped FosterAC config with wider place cells on the scaling grids, a sensitivity
study chosen after the scaling runs were seen, which does not count for the exponent target
(``sb3_mac.experiments.widths``).

Runs execute in parallel (``--workers``) and are resumable: a finished run is reused, so the
command can be interrupted and run again; ``--report-only`` writes the report from the runs finished so far.
Each finished run's result is also kept in ``docs/data/comparison_runs.jsonl`` (``--record``), which is
committed: the whole comparison takes more CPU hours than one machine session, so it is built up across
machines, and the report can be regenerated (``--report-only``) on any of them.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from sb3_mac.evaluation import SOLVED_MAX_ERROR
from sb3_mac.experiments import Outcome, RunResult, RunSpec, run_all
from sb3_mac.experiments.learners import (
    BUDGET,
    COARSE_EVAL_FREQ,
    COARSE_EVAL_FROM,
    COMPARED_ROWS,
    EVAL_FREQ,
    LEARNERS,
    ROWS,
    TUNING_CAP,
    TUNING_SEED,
    TUNING_STORAGE,
    is_foster_ac,
    parse_row,
    parse_task,
    replay_samples_per_step,
)
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import add_runner_arguments, display_path, finished_results
from sb3_mac.experiments.scaling import (
    FIT_SOLVED_SHARE,
    SCALING_GRIDS,
    exponent_table,
    exponent_verdicts,
    scaling_specs,
    size_table,
)
from sb3_mac.experiments.statistics import Estimate, iqm_ci, iqm_ratio_ci, solve_values, solved_fraction_ci
from sb3_mac.experiments.traces import TRACES_AIM, TRACES_GAMMAS, TRACES_LAMBDAS, traces_specs, traces_table
from sb3_mac.experiments.tuning import choice
from sb3_mac.experiments.widths import WIDER_CELLS, WIDTHS_ROW, widths_specs

ROOT = Path(__file__).resolve().parents[1]
#: The record of every finished run of the comparison, committed (``sb3_mac.experiments.record``).
RECORD = Path("docs") / "data" / "comparison_runs.jsonl"
ENVS = ("CameraGrid-v0:20x20", "NavigationGrid-v0:21x21", "CameraGrid-v0:33x25", "NavigationGrid-v0:33x25")
#: Seeds on the paper's main grids; every other size gets ``--seeds-elsewhere``.
MAIN_GRIDS = ((20, 20), (21, 21))
#: FosterAC with the paper's settings and with its shipped config (set for every grid size), and the tuned
#: DQN and PPO.
SCALING_ROWS = ("foster_ac_winner:defaults", "foster_ac_population:shipped", "dqn:tuned", "ppo:tuned")
#: Relative cost of a learner's env step, to start the slowest runs first and keep every worker busy.
#: Every ``env:NXxNY`` of the scaling section.
ALL_SCALING_GRIDS = tuple(f"{env_id}:{nx}x{ny}" for env_id, grids in SCALING_GRIDS.items() for nx, ny in grids)
#: The report's sections, in order.
SECTIONS = ("comparison", "scaling", "traces", "widths")
COST = {"ppo_placecells": 8, "dqn_placecells": 8, "dqn": 5, "ppo": 2, "a2c": 1}


def row_name(label: str, row: str) -> str:
    return f"{label}:{row}"


def parse_env(parser: argparse.ArgumentParser, entry: str, option: str = "--envs") -> tuple[str, tuple[int, int]]:
    try:
        return parse_task(entry)
    except ValueError as error:
        parser.error(f"{option}: {error}")


def check_row(parser: argparse.ArgumentParser, entry: str) -> tuple[str, str]:
    try:
        return parse_row(entry)
    except ValueError as error:
        parser.error(str(error))


def summarise(
    groups: dict[str, list[RunResult]], budget: int, reference: str, planned: int | None = None
) -> dict[str, dict]:
    """Per row: its runs solved (with a Wilson interval), its IQMs with CIs, its ratio to ``reference`` and its
    costs; ``planned`` is the runs planned for every row (default: those it has), to tell an unfinished row."""
    values = {name: solve_values(runs, budget) for name, runs in groups.items()}
    steps = iqm_ci({name: v[0] for name, v in values.items()})
    seconds = iqm_ci({name: v[1] for name, v in values.items()})
    finals = iqm_ci({name: [r.final_error for r in runs] for name, runs in groups.items()})
    summary = {}
    for name, runs in groups.items():
        solved = sum(r.solved for r in runs)
        ratio = iqm_ratio_ci(values[name][0], values[reference][0]) if reference in values else None
        summary[name] = {
            "n": len(runs),
            "planned": max(planned or 0, len(runs)),
            "solved": solved,
            "wilson": solved_fraction_ci(solved, len(runs)),
            "steps": steps[name],
            "ratio": ratio,
            "time_to_solve": seconds[name],
            "final": finals[name],
            "wall_median": float(np.median([r.wall_clock for r in runs])),
            "fps_median": float(np.median([r.num_timesteps / r.train_cpu for r in runs])),
            "replay": replay_samples_per_step(runs[0].spec.algo, runs[0].hyperparams),
        }
    return summary


def times(factor: float) -> str:
    """A factor to two decimals, rounded down: 2.996 reads 2.99x, not 3.00x beside an aim of 3x not met."""
    return f"{math.floor(factor * 100 + 1e-9) / 100:.2f}x"  # + 1e-9: 0.29 * 100 is 28.999...


def cis_apart(a: Estimate, b: Estimate) -> bool:
    """Whether two estimates' CIs do not overlap."""
    return a.high < b.low or b.high < a.low


def complete(row: dict) -> bool:
    """Whether all the runs planned for a row of :func:`summarise` have finished."""
    return row["n"] >= row.get("planned", row["n"])


def _interval(estimate: Estimate, n: int, spec: str) -> str:
    """An estimate with its CI; with one run there is no spread to bootstrap, so no CI."""
    if n < 2:
        return f"{estimate.value:{spec}} (one run, no CI)"
    return f"{estimate.value:{spec}} [{estimate.low:{spec}}, {estimate.high:{spec}}]"


def table(summary: dict[str, dict], reference: str) -> str:
    rows = [
        "| learner | row | runs solved (Wilson 95%) | steps-to-solve IQM [95% CI] "
        f"| ratio to {reference} [95% CI] | time-to-solve IQM [95% CI] (CPU s) | final error IQM [95% CI] "
        "| wall clock per run (median) | env-steps per CPU s (median, training only) |",
        "|---|---|---|---|---|---|---|---:|---:|",
    ]
    for name, s in summary.items():
        label, row = name.split(":")
        ratio, n = s["ratio"], s["n"]
        ratio_text = "-" if ratio is None or name == reference or n < 2 else _interval(ratio, n, ".2f")
        finished = "" if complete(s) else f", of {s['planned']} planned: unfinished"
        rows.append(
            f"| {label} | {row} | {s['solved']}/{n} [{s['wilson'].low:.2f}, {s['wilson'].high:.2f}]{finished} "
            f"| {_interval(s['steps'], n, ',.0f')} | {ratio_text} | {_interval(s['time_to_solve'], n, '.1f')} "
            f"| {_interval(s['final'], n, '.3f')} | {s['wall_median']:.1f} s | {s['fps_median']:,.0f} |"
        )
    return "\n".join(rows)


def solved_in(steps: int | None) -> str:
    """A tuning-seed outcome in words."""
    return f"solved in {steps:,} env steps" if steps else f"did not solve within {TUNING_CAP:,}"


def verdicts(
    summary: dict[str, dict], reference: str, tuning: dict[str, TuningSeed] | None = None, tuned_here: bool = True
) -> str:
    """What the table shows: FosterAC against the best tuned baseline, and each tuned row against its defaults
    (with, from ``tuning``, how the two did on the tuning seed, where the choice between them was made).

    :param tuned_here: whether the tuned configs were tuned on this grid; elsewhere they are reused, and a tuned
        row behind its defaults says that the config does not carry over to this size."""
    lines = []
    tuned = {n: s for n, s in summary.items() if n.endswith(":tuned") and not is_foster_ac(n)}
    baselines = {n: s for n, s in tuned.items() if complete(s)}  # a row half run would stand for its fastest runs
    if reference in summary and baselines:
        ours = summary[reference]
        best_name, best = min(baselines.items(), key=lambda item: item[1]["steps"].value)
        factor = best["steps"].value / ours["steps"].value
        apart = cis_apart(ours["steps"], best["steps"])
        met = factor >= 3 and ours["steps"].high < best["steps"].low
        if factor >= 1:
            lead = f"{reference} needs {times(factor)} fewer env steps (IQM {ours['steps'].value:,.0f})"
        else:
            lead = f"it needs {times(1 / factor)} fewer env steps than {reference} (IQM {ours['steps'].value:,.0f})"
        line = (
            f"- The best tuned baseline is {best_name} (steps-to-solve IQM {best['steps'].value:,.0f}); {lead}, "
            f"{'with CIs that do not overlap' if apart else 'with overlapping CIs'}. "
            f"The aim of a >= 3x lower IQM with non-overlapping CIs is {'met' if met else 'not met'} here."
        )
        if best["solved"] < best["n"]:
            line += f" {best_name}'s IQM is a lower bound: {best['n'] - best['solved']} of its runs did not solve."
        if ours["solved"] < ours["n"]:
            line += f" {reference}'s IQM is a lower bound: {ours['n'] - ours['solved']} of its runs did not solve."
        if not complete(ours):
            line += f" Provisional: {reference} has {ours['n']} of its {ours['planned']} runs finished."
        line += (
            f" In training CPU time, {reference} solves in {ours['time_to_solve'].value:.1f} s (IQM) against "
            f"{best_name}'s {best['time_to_solve'].value:.1f} s."
        )
        lines.append(line)
        if not met:
            lines.append(gap(reference, ours, best_name, best, (tuning or {}).get(reference)))
        lines += fewest_steps_line(summary, reference, best_name, best)
    for name, s in tuned.items():
        if not complete(s):
            lines.append(
                f"- {name} is left out of the best tuned baseline until all its runs have finished ({s['n']} of "
                f"{s['planned']}; IQM so far {s['steps'].value:,.0f}): the runs still to finish may be its slowest."
            )
    for name, s in summary.items():
        label, row = name.split(":")
        default = summary.get(row_name(label, "defaults"))
        if row != "tuned" or default is None:
            continue
        if s["steps"].value > default["steps"].value:
            why = (
                f" The defaults need more env steps than a tuning trial has ({TUNING_CAP:,}), so no trial could "
                "show a config that solves as late as they do; where no trial solved, the tuned config is the trial "
                "that came closest within the cap."
                if default["steps"].value > TUNING_CAP
                else ""
            )
            seen = (tuning or {}).get(name)
            if seen is not None and seen.defaults_run:
                envs = LEARNERS[label].n_envs
                where = f" (on its {envs} envs; the defaults row has 1)" if envs > 1 else ""
                why += (
                    f" On the tuning seed ({TUNING_SEED}) the tuned config {solved_in(seen.chosen)} and the "
                    f"defaults{where} {solved_in(seen.defaults)}; a config is chosen on that one seed, and the "
                    "defaults replace the best trial only where they score lower there."
                )
            cause = (
                "its tuning has not found a config that beats the defaults on this env (docs/tuning_results.md "
                "gives its trials)"
                if tuned_here
                else "its config was tuned on another size of this env and does not carry over to this one (the "
                "section of the tuning size compares the two rows there)"
            )
            unfinished = [
                f"{r['n']} of {r['planned']} runs of {label}:{which}"
                for which, r in (("tuned", s), ("defaults", default))
                if not complete(r)
            ]
            if unfinished:
                why += f" Provisional: {' and '.join(unfinished)} have finished."
            lines.append(
                f"- {label}: the tuned row needs more env steps than the defaults "
                f"({s['steps'].value:,.0f} against {default['steps'].value:,.0f}): {cause}.{why}"
            )
    return "\n".join(lines)


def fewest_steps_line(summary: dict[str, dict], reference: str, best_name: str, best: dict) -> list[str]:
    """When another FosterAC row than the reference has the lowest steps-to-solve IQM, a line that says how it
    stands against the best tuned baseline; the aim stays read on the reference, the row fixed before the runs."""
    ours = {n: s for n, s in summary.items() if is_foster_ac(n) and complete(s)}
    if not ours:
        return []
    fewest_name, fewest = min(ours.items(), key=lambda item: item[1]["steps"].value)
    if fewest_name == reference or fewest["steps"].value >= summary[reference]["steps"].value:
        return []
    factor = best["steps"].value / fewest["steps"].value
    apart = cis_apart(fewest["steps"], best["steps"])
    against = (
        f"{times(factor)} fewer env steps than {best_name}"
        if factor >= 1
        else f"{times(1 / factor)} more than {best_name}"
    )
    return [
        f"- Of the FosterAC rows, {fewest_name} needs the fewest env steps here (IQM {fewest['steps'].value:,.0f} "
        f"[{fewest['steps'].low:,.0f}, {fewest['steps'].high:,.0f}]): {against}, "
        f"{'with CIs that do not overlap' if apart else 'with overlapping CIs'}. The aim is read on {reference}, "
        "the row chosen before the runs; picking the best of the FosterAC rows after them would favour FosterAC."
    ]


def gap(reference: str, ours: dict, best_name: str, best: dict, tuned: TuningSeed | None) -> str:
    """What would close the gap to the aim: the IQM the reference would need, and what the table shows of
    why it is not there (the best baseline's sample reuse; the reference's tuning seed against its IQM)."""
    need = best["steps"].value / 3
    if ours["steps"].value > need:
        text = (
            f"- What would close the gap: {reference}'s steps-to-solve IQM would have to fall to {need:,.0f} "
            f"({ours['steps'].value / need:.1f}x fewer env steps than its {ours['steps'].value:,.0f}), with its CI "
            f"below {best_name}'s ({best['steps'].low:,.0f} and up)."
        )
    else:
        text = (
            f"- What would close the gap: the IQMs are 3x apart already, but the CIs overlap: {reference}'s upper "
            f"bound ({ours['steps'].high:,.0f}) would have to fall below {best_name}'s lower one "
            f"({best['steps'].low:,.0f}); more seeds narrow both."
        )
    if best.get("replay"):
        text += (
            f" {best_name} samples {best['replay']:,.0f} stored transitions from its replay buffer per env step "
            "(batch_size x gradient_steps / train_freq), where FosterAC makes one online update per env step, as "
            "in the paper: reuse of experience, which FosterAC does not have, is what buys those env steps; "
            "a FosterAC with replay or planning would no longer be the paper's learner."
        )
    if tuned is not None and tuned.chosen and ours["steps"].value >= 2 * tuned.chosen:
        text += (
            f" The tuning leaves room too: {reference}'s tuned config solved its tuning seed ({TUNING_SEED}) in "
            f"{tuned.chosen:,} env steps, {ours['steps'].value / tuned.chosen:.1f}x fewer than its IQM here; scoring "
            "every trial over several seeds, for every learner alike, would choose configs for the env rather than "
            "for one seed."
        )
    return text


class TuningSeed(NamedTuple):
    """A tuned row's outcome on the tuning seed: the steps-to-solve of its config (the study's choice) and of
    the learner's defaults under the same protocol (None: not solved within the cap; ``defaults_run`` False:
    the study never ran them)."""

    chosen: int | None
    defaults: int | None = None
    defaults_run: bool = False


def tuning_seed_steps(
    names: Sequence[str], env_id: str, grid: tuple[int, int], storage_path: Path
) -> dict[str, TuningSeed]:
    """Each tuned row's outcome on the tuning seed: its study's choice, the one its config holds
    (``scripts/tune.py --write-configs``, :func:`~sb3_mac.experiments.tuning.choice`), and the defaults'.
    Rows whose study is not in the storage (or a storage that does not exist) are left out.

    :param names: ``<learner>:<row>`` names; only the ``tuned`` ones are looked up.
    :param storage_path: the tuning's SQLite file.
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
            found[name] = TuningSeed(chosen.steps_to_solve, chosen.defaults["steps_to_solve"] if ran else None, ran)
    return found


def tuning_seed_table(summary: dict[str, dict], tuning_steps: dict[str, TuningSeed]) -> str:
    """The tuned rows' steps-to-solve on the tuning seed beside their IQM on the comparison's seeds, and how
    many times the one the other is: a large factor means the config fits its tuning seed, not the env."""
    rows = [
        f"| tuned row | steps-to-solve on the tuning seed ({TUNING_SEED}) | IQM on these seeds | IQM / tuning seed |",
        "|---|---:|---:|---:|",
    ]
    for name, outcome in tuning_steps.items():
        if name not in summary:
            continue
        steps, iqm = outcome.chosen, summary[name]["steps"].value
        tuned = f"{steps:,}" if steps else f"unsolved within {TUNING_CAP:,}"
        factor = f"{iqm / steps:.1f}x" if steps else "-"
        rows.append(f"| {name} | {tuned} | {iqm:,.0f} | {factor} |")
    return "\n".join(rows) if len(rows) > 2 else ""


def extended_curves(runs: Sequence[RunResult], end: int) -> list[tuple[list, list, list]]:
    """Each run's curve; a run that stopped once solved is carried on at its last evaluation to ``end`` (the budget):
    its policy stays the one it stopped with. The longest run comes first: its checks are the curves' common steps."""
    curves = []
    for r in sorted(runs, key=lambda r: -len(r.timesteps)):
        steps, errors, successes = list(r.timesteps), list(r.error), list(r.success_rate)
        if steps[-1] < end:
            steps, errors, successes = [*steps, end], [*errors, errors[-1]], [*successes, successes[-1]]
        curves.append((steps, errors, successes))
    return curves


def plot_section(groups: dict[str, list[RunResult]], budget: int, tag: str, title: str, folder: Path) -> list[Path]:
    """Learning curves and performance profiles of one env, with a log env-step axis."""
    from sb3_mac.plotting import plot_learning_curves, plot_performance_profiles, save_figure

    curves_path, profile_path = folder / f"comparison_{tag}.png", folder / f"comparison_{tag}_profile.png"
    curves = plot_learning_curves(
        {name: extended_curves(runs, budget) for name, runs in groups.items()}, None, title, budget=budget
    )
    for ax in curves.axes[:2]:
        ax.set_xscale("log")
        ax.set_xlim(EVAL_FREQ, budget * 1.05)
    save_figure(curves, curves_path)
    steps = {name: [r.steps_to_solve for r in runs] for name, runs in groups.items()}
    taus = np.geomspace(EVAL_FREQ, budget, 101)
    profile = plot_performance_profiles(steps, taus, None, f"Performance profiles, {title}")
    profile.axes[0].set_xscale("log")
    save_figure(profile, profile_path)
    return [curves_path, profile_path]


def scaling_section(specs: list[RunSpec], outcome: Outcome, budget: int, figure_folder: Path | None) -> str:
    """The scaling table of exponents and its log-log plot (:mod:`sb3_mac.experiments.scaling`)."""
    table_text, panels = exponent_table(specs, outcome, budget)
    lines = [
        table_text,
        "The IQM per size (over the runs finished so far); a fit takes the sizes whose runs have all finished, "
        f"at least {FIT_SOLVED_SHARE:.0%} of them solved:\n\n" + size_table(specs, outcome, budget),
    ]
    verdicts = exponent_verdicts(specs, outcome, budget)
    if verdicts:
        lines.append(
            "The aim: FosterAC's steps-to-solve exponent at most every baseline's. Each pair below is fitted "
            "again over the sizes both rows resolve (in both fits, and both IQMs above the first check, from above the "
            "largest size in both fits where one of them is at the first check), so that both "
            "exponents describe the same grids and neither is flattened by sizes solved at the first check. Each pair "
            "also gives the CI of the difference of its two exponents (both rows' runs resampled, within each size): "
            "where it lies above or below 0 the two differ at the 95% level, which the overlap of their own CIs "
            "does not tell.\n\n" + verdicts
        )
    if figure_folder is not None and all(panels.values()):
        from sb3_mac.plotting import plot_scaling

        plot_scaling(panels, figure_folder / "comparison_scaling.png", "Scaling with the grid")
        lines.append("![scaling](comparison_scaling.png)")
    return "\n\n".join(lines)


def widths_section(widths: list[RunSpec], reference: list[RunSpec], outcome: Outcome, budget: int, seeds: int) -> str:
    """The place-cell widths study (:mod:`sb3_mac.experiments.widths`), read as the scaling section is."""
    envs = sorted({spec.env_id for spec in widths})
    shipped = {s.env_id: dict(s.hyperparams).get("policy_kwargs") for s in reference if s.label == WIDTHS_ROW}
    shown = "; ".join(
        f"{env_id}: {', '.join(map(str, WIDER_CELLS[env_id]))}, where the shipped config has `{shipped.get(env_id)}`"
        for env_id in envs
    )
    lines = [
        "## Place-cell width and scaling (a sensitivity study)\n\n"
        f"The shipped config ({WIDTHS_ROW}) with its place cells' sigma set wider ({shown}; sigma in node "
        "spacings, (pan, tilt) where two), on the "
        f"scaling grids, {seeds} seeds per size, the comparison's budget and solve rule. **This study was chosen "
        "after the scaling runs were seen**, so it does not count for the exponent target above: it measures how "
        "much of FosterAC's exponent is the width of its cells, that is, what a width chosen for scale would buy.",
        exponent_table(widths, outcome, budget)[0],
        "The IQM per size:\n\n" + size_table(widths + reference, outcome, budget),
    ]
    wider = sorted({spec.label for spec in widths})  # the shipped row's verdict is the scaling section's
    verdicts = exponent_verdicts(widths + reference, outcome, budget, rows=wider, post_hoc=True)
    if verdicts:
        lines.append(
            "Each width's exponent against the baselines', fitted again over the sizes both rows resolve, as in the "
            "scaling section:\n\n" + verdicts
        )
    return "\n\n".join(lines) + "\n"


def status_table(specs: Sequence[RunSpec], found: Sequence[RunResult | None]) -> str:
    """How far the planned runs are: per env, grid and row, the runs finished (in the folder or the record) of
    those planned, the worker-minutes they took, and the minutes the rest would take at their mean (unknown
    for a row with none finished yet)."""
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
    return "\n".join(rows) + (
        f"\n\n{finished} of {len(specs)} runs finished, {total_taken:.0f} worker-minutes taken; the rest: about "
        f"{total_left:.0f} worker-minutes{f' and {unknown} runs of rows with none finished yet' if unknown else ''}."
        f"\nThe code of the finished runs: {code_versions([r for r in found if r is not None])}."
    )


#: The aim for the whole comparison: every planned run within this many minutes on this many cores.
FULL_RUN_AIM = (90, 2)


def full_run_time(results: Sequence[RunResult], planned: int) -> str:
    """How the whole comparison stands against :data:`FULL_RUN_AIM`: the wall clock its finished runs alone
    would take on its cores, one run per core, and the rows whose runs cost the most."""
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


def code_versions(results: Sequence[RunResult]) -> str:
    """Which code the runs were made with (:attr:`RunResult.code_version`): each version and its count,
    the most runs first; runs made before a run kept it are counted as such ("none" for no runs)."""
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
) -> list[RunSpec]:
    """The runs of each ``<learner>:<row>`` entry on each env's grids (:func:`scaling_specs`); a row with no
    config for an env is left out there, and named in ``missing``."""
    specs = []
    for entry in entries:
        for env_id, env_grids in grids.items():
            try:
                specs += scaling_specs([entry], {env_id: env_grids}, range(seeds), budget, ROOT)
            except ValueError:
                missing.append(f"{entry} on {env_id} in {section} (no tuned entry for the env)")
    return specs


def run_order(spec: RunSpec) -> float:
    """The expected cost of a run, to start the slowest first."""
    label = spec.label.split(":")[0]
    nodes = spec.grid[0] * spec.grid[1] if spec.grid else 1
    return -COST.get(label, 0.2) * nodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sections", nargs="+", default=list(SECTIONS), choices=list(SECTIONS))
    parser.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=list(LEARNERS))
    parser.add_argument("--rows", nargs="+", default=list(COMPARED_ROWS), choices=list(ROWS))
    parser.add_argument("--envs", nargs="+", default=list(ENVS), help="env:NXxNY entries of the comparison")
    parser.add_argument("--seeds", type=int, default=10, help="seeds on 20x20 and 21x21")
    parser.add_argument(
        "--traces-seeds", type=int, default=20, help="seeds per (gamma, lambda) pair of the traces section (cheap runs)"
    )
    parser.add_argument("--seeds-elsewhere", type=int, default=5, help="seeds on every other size (and in scaling)")
    parser.add_argument("--budget", type=int, default=BUDGET, help="the same env-step budget for every run")
    parser.add_argument(
        "--reference", default="foster_ac_population:tuned", help="the FosterAC row every ratio is taken to"
    )
    parser.add_argument(
        "--scaling-rows",
        nargs="+",
        default=list(SCALING_ROWS),
        help="<learner>:<row> entries; its baselines are also those the widths section is read against",
    )
    parser.add_argument(
        "--scaling-grids",
        nargs="+",
        default=list(ALL_SCALING_GRIDS),
        help="env:NXxNY entries of the scaling section (default: 5x5 to 64x48 on both envs)",
    )
    add_runner_arguments(parser, "logs/compare")
    parser.add_argument("--report", type=Path, default=ROOT / "docs" / "comparison.md")
    parser.add_argument(
        "--record",
        type=Path,
        default=ROOT / RECORD,
        help="the committed record of finished runs (their results, no models): runs it holds are reused, "
        "and every finished run is added to it",
    )
    parser.add_argument("--report-only", action="store_true", help="report the finished runs only; train nothing")
    parser.add_argument(
        "--status",
        action="store_true",
        help="print how many of the planned runs are finished and what is left; train and write nothing",
    )
    parser.add_argument("--no-tensorboard", action="store_true", help="do not write TensorBoard logs")
    parser.add_argument(
        "--quick", action="store_true", help="FosterAC and A2C, 2 seeds, 3x3 and 5x5, 3,000 steps; prints only"
    )
    args = parser.parse_args()
    command = " ".join(["python scripts/compare.py", *sys.argv[1:]])
    pairs = [(label, row) for label in args.learners for row in args.rows]
    if args.quick:  # the cheap rows: the tuned path through FosterAC's shipped config
        pairs = [("foster_ac_winner", "defaults"), ("foster_ac_population", "tuned"), ("a2c", "defaults")]
        args.envs, args.seeds, args.seeds_elsewhere, args.budget = ["CameraGrid-v0:5x5"], 2, 2, 3_000
        args.traces_seeds = 1
        args.reference, args.scaling_rows = "foster_ac_winner:defaults", ["foster_ac_winner:defaults"]
        args.scaling_grids = ["CameraGrid-v0:3x3", "CameraGrid-v0:5x5"]
        args.log_folder = args.log_folder / "quick"
    scaling_grids: dict[str, tuple[tuple[int, int], ...]] = {}
    for env_id, grid in (parse_env(parser, entry, "--scaling-grids") for entry in args.scaling_grids):
        scaling_grids[env_id] = (*scaling_grids.get(env_id, ()), grid)
    record = None if args.quick else RunRecord(args.record, root=ROOT)
    for name in ("seeds", "seeds_elsewhere", "traces_seeds"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be a positive number of seeds, got {getattr(args, name)}")
    check_row(parser, args.reference)
    for entry in args.scaling_rows:
        check_row(parser, entry)
    tasks = [parse_env(parser, entry) for entry in args.envs]

    specs, missing, scaling = [], [], []
    if "comparison" in args.sections:
        for env_id, grid in tasks:
            seeds = args.seeds if grid in MAIN_GRIDS else args.seeds_elsewhere
            for label, row in pairs:
                runs = [LEARNERS[label].row_spec(row, env_id, grid, seed, args.budget, ROOT) for seed in range(seeds)]
                if None in runs:
                    missing.append(f"{row_name(label, row)} on {env_id} (no tuned entry for the env)")
                specs += [s for s in runs if s is not None]
    if "scaling" in args.sections:
        scaling = rows_on_grids(args.scaling_rows, scaling_grids, args.seeds_elsewhere, args.budget, missing, "scaling")
        specs += scaling
    traced = [(env_id, grid) for env_id, grid in tasks if grid in MAIN_GRIDS or args.quick]
    traces = traces_specs(traced, range(args.traces_seeds), args.budget, ROOT) if "traces" in args.sections else []
    specs += traces
    widths, widths_reference = [], []  # the widths study's runs, and the shipped and baseline rows it is read with
    if "widths" in args.sections:
        widths_grids = {env_id: grids for env_id, grids in scaling_grids.items() if env_id in WIDER_CELLS}
        widths = widths_specs(widths_grids, range(args.seeds_elsewhere), args.budget, ROOT)
        read_with = dict.fromkeys([WIDTHS_ROW, *(e for e in args.scaling_rows if not is_foster_ac(e))])
        widths_reference = rows_on_grids(
            read_with, widths_grids, args.seeds_elsewhere, args.budget, missing, "the widths study"
        )
        specs += widths + widths_reference
    specs = sorted(dict.fromkeys(specs), key=run_order)
    if args.status:
        print(status_table(specs, finished_results(specs, args.log_folder, record)))
        return
    if args.report_only:  # the finished runs only, nothing trained
        results = [r for r in finished_results(specs, args.log_folder, record) if r is not None]
        if record is not None:  # runs finished in the folder but not yet recorded
            record.add(results)
            record.save()
        outcome = Outcome(results, [], len(results), 0.0)
        missing.append(f"{len(specs) - len(results)} of the {len(specs)} runs, not finished yet")
    else:
        outcome = run_all(
            specs, args.log_folder, workers=args.workers, tensorboard=not args.no_tensorboard, record=record
        )
    figures = None if args.quick else args.report.parent

    sections = []
    if "comparison" in args.sections:
        for env_id, grid in tasks:
            results = [r for r in outcome.results if r.spec.env_id == env_id and r.spec.grid == grid]
            seeds = args.seeds if grid in MAIN_GRIDS else args.seeds_elsewhere
            names = [row_name(label, row) for label, row in pairs]
            groups = {n: [r for r in results if r.spec.label == n and r.spec.seed < seeds] for n in names}
            groups = {n: runs for n, runs in groups.items() if runs}
            if not groups:
                continue
            summary = summarise(groups, args.budget, args.reference, planned=seeds)
            text = f"## {env_id} {grid[0]}x{grid[1]}\n\n{table(summary, args.reference)}\n\n"
            tuning = tuning_seed_steps(list(groups), env_id, grid, ROOT / TUNING_STORAGE)
            text += verdicts(summary, args.reference, tuning, tuned_here=grid in MAIN_GRIDS) + "\n"
            gap = tuning_seed_table(summary, tuning)
            if gap:
                text += (
                    f"\nEach tuned config was chosen by its steps-to-solve on one seed ({TUNING_SEED}, one "
                    "training per trial). Its IQM on the comparison's seeds, set against that, shows how well the "
                    "choice carries over to other seeds; a tuning that scored each trial over several seeds would "
                    "choose for the env rather than for one seed.\n\n" + gap + "\n"
                )
            if figures is not None:
                tag = f"{env_id}_{grid[0]}x{grid[1]}"
                paths = plot_section(groups, args.budget, tag, f"{env_id} {grid[0]}x{grid[1]}", figures)
                text += "\n" + "\n\n".join(f"![{p.stem}]({p.name})" for p in paths) + "\n"
            sections.append(text)
    if "scaling" in args.sections:
        sections.append(
            "## Scaling with the grid\n\n"
            f"Rows: {', '.join(args.scaling_rows)}. A `shipped` row is the config `python -m sb3_mac.train` takes "
            "with no `-conf` (`zoo_configs/<algo>.yml`); FosterAC's is set by hand for every grid size, where its "
            "`tuned` rows were tuned on one size each. "
            f"{args.seeds_elsewhere} seeds per size, the comparison's budget and solve rule; the exponent is the "
            "slope of log IQM against log nodes, its CI rliable's stratified bootstrap over the runs of each size, "
            "fitted over the sizes whose runs have all finished, "
            f"at least {FIT_SOLVED_SHARE:.0%} of them solved (an unsolved run there "
            f"counts as the budget). Steps-to-solve is resolved to the check schedule: a run solved at the first check "
            f"({EVAL_FREQ:,} env steps) may have solved earlier, which flattens a fit that includes such sizes.\n\n"
            + scaling_section(scaling, outcome, args.budget, figures)
            + "\n"
        )

    if "traces" in args.sections and traces:
        where = ", ".join(f"{env_id} {grid[0]}x{grid[1]}" for env_id, grid in traced)
        sections.append(
            "## Eligibility traces\n\n"
            f"FosterAC in winner mode, the paper's settings with gamma set to {', '.join(map(str, TRACES_GAMMAS))} "
            f"and trace_decay (lambda) to 0 and {', '.join(map(str, TRACES_LAMBDAS))}, on {where}; "
            f"{args.traces_seeds} seeds per pair, the comparison's budget and solve rule. The aim: at one gamma, "
            f"traces cut the median steps-to-solve by >= {TRACES_AIM}x. An unsolved run counts as the budget. "
            "The ratio's CI is rliable's bootstrap over the seeds of both rows.\n\n"
            + traces_table(traces, outcome, args.budget)
            + "\n"
        )
    if "widths" in args.sections and widths:
        sections.append(widths_section(widths, widths_reference, outcome, args.budget, args.seeds_elsewhere))
    scaling_run = "scaling" in args.sections  # what it leaves out of the scaling section, when it has one
    left_out = [
        f"{what}: {', '.join(sorted(set(full) - set(chosen)))}"
        for what, full, chosen in (
            ("learners", LEARNERS, args.learners),
            ("rows", COMPARED_ROWS, args.rows),
            ("envs", ENVS, args.envs),
            ("sections", SECTIONS, args.sections),
            ("scaling rows", SCALING_ROWS, args.scaling_rows if scaling_run else SCALING_ROWS),
            ("scaling grids", ALL_SCALING_GRIDS, args.scaling_grids if scaling_run else ALL_SCALING_GRIDS),
        )
        if set(full) - set(chosen)
    ]
    partial = (
        f"**A partial run**, which leaves out {'; '.join(left_out)}. The whole comparison is "
        "`python scripts/compare.py`.\n"
        if left_out and not args.quick
        else ""
    )
    failed = "\n".join(f"- {f.spec.name}: {f.message} (log: `{display_path(f.log, ROOT)}`)" for f in outcome.failures)
    worker_minutes = sum(r.wall_clock for r in outcome.results) / 60
    kept = (
        f"each run's result (spec, evaluation curve, steps- and time-to-solve) is kept in "
        f"`{display_path(record.path, ROOT)}`, from which this report can be regenerated anywhere."
        if record is not None
        else ""
    )
    made_with = code_versions(outcome.results)
    report = f"""# FosterAC against SB3 baselines, default and tuned

Generated by `{command}` (do not edit by hand).
{partial}
Every run: {args.budget:,} env steps at most, the exhaustive error (every non-goal start, greedy)
every {EVAL_FREQ:,} env steps below {COARSE_EVAL_FROM:,} and every {COARSE_EVAL_FREQ:,} after. A run is
solved at the first check with error <= {SOLVED_MAX_ERROR} and every start reaching the goal that the next
check confirms, and stops there; its steps-to-solve and time-to-solve are those of that first check.
A check past the budget (PPO and A2C end their last rollout a little beyond it) neither solves nor confirms.
An unsolved run counts as the budget (and its whole training time), so an IQM over unsolved runs is a
lower bound; the "runs solved" column says how many. IQMs and their 95% CIs are rliable's (stratified
bootstrap over seeds); the ratio column divides a row's steps-to-solve IQM by {args.reference}'s.
Seeds: {args.seeds} on 20x20 and 21x21, {args.seeds_elsewhere} elsewhere. Rows: `defaults` is the
algorithm's constructor defaults (SB3's; the paper's for FosterAC) on one env, with only what defines the
learner (the place-cell extractor; FosterAC's mode); `tuned` is its entry in `zoo_configs/`
(docs/tuning_results.md), tuned on CameraGrid-v0 20x20 and NavigationGrid-v0 21x21 with 8 envs for PPO
and A2C (1 otherwise) and reused at the other sizes. Time-to-solve and env-steps per second count training only, not
the evaluations, in CPU seconds of the run's process: every run trains on one thread, so on an idle
core that is its wall clock. It grows far less than the wall clock when runs share the machine, but it
does grow with the contention for caches and memory: the same runs, with the same steps-to-solve, can take
several times as long in CPU time on a busier machine. Steps-to-solve are exact and repeat bit for bit;
read CPU times as ratios between rows, which ran side by side under the same load.

{len(outcome.results)} runs; {outcome.executed} run by this invocation in {outcome.wall_clock / 60:.1f} min
on {args.workers} worker(s){f", {outcome.reused} reused from earlier invocations" if outcome.reused else ""}.
All runs together took {worker_minutes:.0f} worker-minutes (about {worker_minutes / max(args.workers, 1):.0f} min
of wall clock on {args.workers} worker(s); a run's wall clock grows with the load of the machine it ran on, its
CPU time far less). Logs and models: `{display_path(args.log_folder, ROOT)}`, on the machine that trained them;
{kept}
The code they were made with (the commit, `+dirty` if it had uncommitted changes): {made_with}.
{full_run_time(outcome.results, len(specs)) if not left_out and not args.quick else ""}
{"Not in this document: " + "; ".join(missing) + "." if missing else ""}

{chr(10).join(sections)}
Failed runs: {failed or "none"}
"""
    if not args.quick:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text(report)
    print(report)
    if not args.quick:
        print(f"wrote {display_path(args.report, ROOT)}")
    if outcome.failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
