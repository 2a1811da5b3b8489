"""How steps-to-solve and time-to-solve grow with the grid: one set of runs and its two readings.

The runs are the comparison's rows (``<learner>:<row>``, :func:`~sb3_mac.experiments.learner_runs.row_spec`)
on grids of every size, under the comparison's budget and solve rule. Two scripts read them:

- ``scripts/compare.py`` (its scaling section): :func:`exponent_table`, the IQM per size, the exponent
  of a fitted power law with its CI, and the points of the log-log plot;
- ``scripts/scaling_check.py``: :func:`seed_table`, each seed's steps-to-solve and any divergence, e.g.
  of the shipped FosterAC config from 3x3 to 64x48.

Both build their runs with :func:`scaling_specs`, into the same log folder by default
(``logs/compare``), so a run that either has made is reused by the other.
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mac.experiments.formatting import bounded_ratio
from sb3_mac.experiments.learner_runs import row_spec
from sb3_mac.experiments.learners import LEARNERS, is_foster_ac, parse_row
from sb3_mac.experiments.runner import Outcome, RunResult, RunSpec
from sb3_mac.experiments.statistics import (
    Estimate,
    iqm_ci,
    iqm_is_bound,
    iqm_per_point,
    iqm_ratio_ci,
    ratio_bound,
    scaling_exponent_ci,
    scaling_exponent_difference_ci,
    solve_values,
)

#: The comparison's scaling grids per env: the paper's sizes and beyond its largest (33x25).
SCALING_GRIDS: dict[str, tuple[tuple[int, int], ...]] = {
    "CameraGrid-v0": ((5, 5), (10, 10), (20, 20), (33, 25), (48, 36), (64, 48)),
    "NavigationGrid-v0": ((5, 5), (11, 11), (21, 21), (33, 25), (48, 36), (64, 48)),
}
#: Every grid the shipped config is checked on: from the smallest to beyond the paper's largest.
CHECK_GRIDS = ((3, 3), (5, 5), (9, 7), (10, 10), (11, 11), (17, 13), (20, 20), (21, 21), (33, 25), (48, 36), (64, 48))
#: The rows ``scripts/scaling_check.py`` checks by default: the shipped FosterAC config (``zoo_configs/foster_ac.yml``),
#: one of the comparison's scaling rows.
CHECK_ROWS = ("foster_ac_population:shipped",)
#: A size enters the exponent's fit when at least this share of the row's runs solved there.
FIT_SOLVED_SHARE = 0.8
#: The scaling plot's y labels, with their units: steps-to-solve, then time-to-solve (:func:`exponent_table`'s panels).
MEASURE_LABELS = ("steps-to-solve (env steps)", "time-to-solve (CPU s)")

#: A point of the scaling plot: nodes, the IQM with its CI, and whether the size is in the fit.
ScalingPoint = tuple[int, Estimate, bool]


def scaling_specs(
    rows: Iterable[str],
    grids: Mapping[str, Iterable[Sequence[int]]],
    seeds: Iterable[int],
    n_timesteps: int,
    root: Path,
    hyperparams: Mapping[str, Any] | None = None,
) -> list[RunSpec]:
    """One run per row, env, grid and seed; the largest grids first (they take longest).

    :param rows: ``<learner>:<row>`` entries, e.g. ``"foster_ac_population:shipped"``.
    :param grids: env id -> its grids ``(nx, ny)``.
    :param seeds: the seeds.
    :param n_timesteps: the env-step budget of every run.
    :param root: the repository (its ``zoo_configs/`` holds the tuned and shipped rows' configs).
    :param hyperparams: overrides on top of every row (a row with overrides is a row of its own).
    :raises ValueError: for a bad row, or a row whose config has no entry for one of the envs.
    """
    specs = []
    for entry in rows:
        label, row = parse_row(entry)
        for env_id, env_grids in grids.items():
            for grid in sorted((tuple(g) for g in env_grids), key=lambda g: -g[0] * g[1]):
                for seed in seeds:
                    spec = row_spec(LEARNERS[label], row, env_id, grid, seed, n_timesteps, root, hyperparams)
                    if spec is None:
                        raise ValueError(
                            f"{entry} has no config entry for {env_id} in zoo_configs/ (a tuned row's "
                            "file is written by scripts/tune.py --write-configs)"
                        )
                    specs.append(spec)
    return specs


def _groups(specs: Sequence[RunSpec]) -> dict[tuple[str, str], dict[tuple[int, int], list]]:
    """(label, env) -> grid -> the specs of that size, smallest grid first."""
    groups: dict[tuple[str, str], dict[tuple[int, int], list]] = {}
    for spec in sorted(specs, key=lambda s: (s.grid[0] * s.grid[1], s.seed)):
        groups.setdefault((spec.label, spec.env_id), {}).setdefault(spec.grid, []).append(spec)
    return groups


def seed_table(specs: Sequence[RunSpec], outcome: Outcome) -> str:
    """A markdown table: per row, env and grid, each seed's steps-to-solve, their median and any failed run.

    An unsolved run shows as ``>budget`` (and counts as its censoring value in the median, a lower bound then);
    a failed run (a divergence stops training with a ValueError) shows its error.
    """
    results = {r.spec: r for r in outcome.results}
    failures = {f.spec: f.message for f in outcome.failures}
    lines = [
        "| row | env | grid | nodes | steps-to-solve per seed | median | final error (max) | failed |",
        "|---|---|---|---:|---|---:|---:|---|",
    ]
    for (label, env_id), sizes in sorted(_groups(specs).items()):
        for grid, group in sizes.items():
            done = [results[s] for s in group if s in results]
            steps = [r.steps_to_solve if r.solved else r.spec.n_timesteps for r in done]
            shown = [f"{r.steps_to_solve:,}" if r.solved else f">{r.spec.n_timesteps:,}" for r in done]
            failed = [f"seed {s.seed}: {failures[s][:80]}" for s in group if s in failures]
            median = f"{statistics.median(steps):,.0f}" if steps else "-"
            error = f"{max(r.final_error for r in done):.3f}" if done else "-"
            lines.append(
                f"| {label} | {env_id} | {grid[0]}x{grid[1]} | {grid[0] * grid[1]} | {', '.join(shown) or '-'} "
                f"| {median} | {error} | {'; '.join(failed) or 'none'} |"
            )
    return "\n".join(lines)


def _per_size(
    specs: Sequence[RunSpec], outcome: Outcome, complete: bool = False
) -> dict[tuple[str, str], list[tuple[tuple[int, int], list]]]:
    """(row, env) -> its sizes with finished runs, smallest first, each with those runs; with ``complete``, only
    the sizes where every planned run has finished (the ones a fit may take: a fit's bootstrap draws as many
    runs at every size, and a size half run would stand for its fastest seeds)."""
    results: dict[RunSpec, RunResult] = {r.spec: r for r in outcome.results}
    sized = {}
    for key, sizes in _groups(specs).items():
        per_size = [(g, [results[s] for s in group if s in results], len(group)) for g, group in sizes.items()]
        kept = [(g, runs) for g, runs, planned in per_size if runs and (len(runs) == planned or not complete)]
        if kept:
            sized[key] = kept
    return sized


def _in_fit(per_size: Sequence[tuple[tuple[int, int], list]]) -> list[tuple[tuple[int, int], list]]:
    """The sizes where at least :data:`FIT_SOLVED_SHARE` of the runs solved."""
    return [(g, runs) for g, runs in per_size if np.mean([r.solved for r in runs]) >= FIT_SOLVED_SHARE]


def _fit(sizes: Sequence[tuple[tuple[int, int], list]], budget: int, measure: int = 0) -> Estimate | None:
    """The exponent over ``sizes`` of steps-to-solve (``measure`` 0) or time-to-solve (1), or None where it
    cannot be fitted (fewer than two sizes, or sizes with different numbers of runs)."""
    if len(sizes) < 2 or len({len(runs) for _, runs in sizes}) != 1:
        return None
    values = np.stack([solve_values(runs, budget)[measure] for _, runs in sizes], axis=1)
    return scaling_exponent_ci(values, [g[0] * g[1] for g, _ in sizes])


def _fit_difference(
    sizes: Sequence[tuple[tuple[int, int], list]], others: Sequence[tuple[tuple[int, int], list]], budget: int
) -> Estimate:
    """The steps-to-solve exponent over ``sizes`` minus that over ``others`` (the same sizes, each fittable by
    :func:`_fit`), with its CI (:func:`~sb3_mac.experiments.statistics.scaling_exponent_difference_ci`)."""
    values, other_values = (np.stack([solve_values(runs, budget)[0] for _, runs in s], axis=1) for s in (sizes, others))
    return scaling_exponent_difference_ci(values, other_values, [g[0] * g[1] for g, _ in sizes])


def _unsolved(runs: Sequence[RunResult]) -> list[bool]:
    """Per run, whether it is censored at the budget (unsolved)."""
    return [not r.solved for r in runs]


def _steps_iqm(runs: Sequence[RunResult], budget: int) -> float:
    """The IQM of the runs' steps-to-solve (an unsolved run counts as its censoring value, at most the budget)."""
    return float(iqm_per_point(solve_values(runs, budget)[0].reshape(-1, 1, 1))[0])


def _resolved(sizes: Sequence[tuple[tuple[int, int], list]], budget: int) -> set[tuple[int, int]]:
    """The sizes whose steps-to-solve IQM lies above the first check (``eval_freq``): at the first check, the
    runs solved at or before it, and how much earlier is not measured."""
    return {g for g, runs in sizes if _steps_iqm(runs, budget) > min(r.spec.eval_freq for r in runs)}


def _above_the_floor(
    sizes: Sequence[tuple[tuple[int, int], list]],
    others: Sequence[tuple[tuple[int, int], list]],
    resolved: set[tuple[int, int]],
) -> list[tuple[int, int]]:
    """The sizes of a pair's refit, smallest first: those in both fits that both rows resolve, above the largest
    size in both fits that either does not. A fit over 5x5 and 20x20 with 10x10 (solved at the first check by
    one row) left out would draw a line across a bend in the curve, where no size between says which way it went."""
    both = sorted({g for g, _ in sizes} & {g for g, _ in others}, key=lambda g: g[0] * g[1])
    floor = max((g[0] * g[1] for g in both if g not in resolved), default=0)
    return [g for g in both if g in resolved and g[0] * g[1] > floor]


def _two_decimals(value: float) -> str:
    return f"{round(value, 2) + 0.0:.2f}"  # + 0.0: a slope of -3e-16 is 0.00, not -0.00


def _shown(estimate: Estimate) -> str:
    return f"{_two_decimals(estimate.value)} [{_two_decimals(estimate.low)}, {_two_decimals(estimate.high)}]"


def exponent_table(
    specs: Sequence[RunSpec], outcome: Outcome, budget: int
) -> tuple[str, dict[str, dict[str, list[ScalingPoint]]]]:
    """Per row and env: the sizes in the fit, the fitted exponents of steps-to-solve and time-to-solve
    with their CIs (:func:`~sb3_mac.experiments.statistics.scaling_exponent_ci`) and the runs solved per size.

    A size is in the fit when all its planned runs have finished and at least :data:`FIT_SOLVED_SHARE` of them
    solved (an unsolved run there counts as its censoring value); a fit needs two such sizes with as many runs.

    :return: the markdown table and the plot's panels (measure's y label, :data:`MEASURE_LABELS` -> ``"<row> <env>"``
        -> its points).
    """
    panels: dict[str, dict[str, list[ScalingPoint]]] = {label: {} for label in MEASURE_LABELS}
    complete = _per_size(specs, outcome, complete=True)
    rows = [
        "| env | learner | row | sizes in the fit (>= 80% solved) | steps-to-solve exponent [95% CI] "
        "| time-to-solve exponent [95% CI] | runs solved per size |",
        "|---|---|---|---|---|---|---|",
    ]
    for (name, env_id), per_size in sorted(
        _per_size(specs, outcome).items(), key=lambda item: (item[0][1], item[0][0])
    ):
        fitted = _in_fit(complete.get((name, env_id), []))
        finished = {g for g, _ in complete.get((name, env_id), [])}
        counts = ", ".join(
            f"{g[0]}x{g[1]}: {sum(r.solved for r in runs)}/{len(runs)}" + ("" if g in finished else " (unfinished)")
            for g, runs in per_size
        )
        exponents = [_shown(e) if (e := _fit(fitted, budget, k)) else "-" for k in (0, 1)]
        label, _, row = name.partition(":")
        fit_sizes = ", ".join(f"{g[0]}x{g[1]}" for g, _ in fitted) or "none"
        rows.append(f"| {env_id} | {label} | {row} | {fit_sizes} | {exponents[0]} | {exponents[1]} | {counts} |")
        in_fit = {g for g, _ in fitted}
        for k, panel in enumerate(panels.values()):
            panel[f"{name} {env_id}"] = [
                (g[0] * g[1], iqm_ci({"x": solve_values(runs, budget)[k]})["x"], g in in_fit) for g, runs in per_size
            ]
    return "\n".join(rows), panels


def size_table(specs: Sequence[RunSpec], outcome: Outcome, budget: int) -> str:
    """Per env, a markdown table of each row's steps-to-solve IQM per size, with its runs solved: the points
    the exponents are fitted to, to read where a fit bends (an unsolved run counts as its censoring value, at most
    the budget)."""
    sized = _per_size(specs, outcome)
    tables = []
    for env_id in sorted({env for _, env in sized}):
        rows = {name: dict(per_size) for (name, env), per_size in sized.items() if env == env_id}
        grids = sorted({g for per_size in rows.values() for g in per_size}, key=lambda g: g[0] * g[1])
        lines = [
            f"| {env_id}: steps-to-solve IQM (runs solved) | " + " | ".join(f"{g[0]}x{g[1]}" for g in grids) + " |",
            "|---|" + "---:|" * len(grids),
        ]
        for name in sorted(rows):
            cells = []
            for grid in grids:
                runs = rows[name].get(grid)
                if not runs:
                    cells.append("-")
                    continue
                cells.append(f"{_steps_iqm(runs, budget):,.0f} ({sum(r.solved for r in runs)}/{len(runs)})")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        tables.append("\n".join(lines))
    return "\n\n".join(tables)


def local_slopes_table(specs: Sequence[RunSpec], outcome: Outcome, budget: int) -> str:
    """Per env, each row's local slope between adjacent sizes: ``log(IQM_b / IQM_a) / log(nodes_b / nodes_a)``
    of the steps-to-solve IQMs (over the sizes whose runs have all finished), so that where a row's growth bends
    reads off without a fit over a chosen range of sizes. A slope into a size where the IQM is a lower bound (its
    censored runs inside the IQM's middle half) prints ">= x"; out of one, "<= x"; between two, "n/a"; a slope
    between sizes run under different solve rules says so.

    :param specs: the scaling runs.
    :param outcome: the finished runs.
    :param budget: the env-step budget (an unsolved run counts as it).
    """
    sized = _per_size(specs, outcome, complete=True)
    tables = []
    for env_id in sorted({env for _, env in sized}):
        rows = {name: per_size for (name, env), per_size in sized.items() if env == env_id}
        lines = [f"| {env_id}: local slope | between adjacent sizes |", "|---|---|"]
        for name in sorted(rows):
            cells = []
            for (grid_a, runs_a), (grid_b, runs_b) in itertools.pairwise(rows[name]):
                bound_a, bound_b = (
                    iqm_is_bound(sum(not r.solved for r in runs), len(runs)) for runs in (runs_a, runs_b)
                )
                slope = math.log(_steps_iqm(runs_b, budget) / _steps_iqm(runs_a, budget)) / math.log(
                    (grid_b[0] * grid_b[1]) / (grid_a[0] * grid_a[1])
                )
                shown = "n/a" if bound_a and bound_b else f"{'>= ' if bound_b else '<= ' if bound_a else ''}{slope:.2f}"
                if {r.spec.solve_rule for r in runs_a} != {r.spec.solve_rule for r in runs_b}:
                    shown += " (the two sizes' solve rules differ)"  # PPO: a verdict row up to 33x25 only
                cells.append(f"{grid_a[0]}x{grid_a[1]} to {grid_b[0]}x{grid_b[1]}: {shown}")
            lines.append(f"| {name} | {'; '.join(cells) or '-'} |")
        tables.append("\n".join(lines))
    return "\n\n".join(tables)


def largest_size_ratios(
    specs: Sequence[RunSpec], outcome: Outcome, budget: int, baseline: str = "dqn:tuned"
) -> list[str]:
    """At each env's largest grid, IQM(``baseline``) / IQM(row) of every FosterAC row with its 95% CI: how many
    times fewer env steps the row needs there than the baseline (tuned DQN, the best baseline at 20x20 and 21x21);
    "> x" where only the baseline's IQM is a lower bound, "< x" where only the row's is.

    :param specs: the scaling runs.
    :param outcome: the finished runs.
    :param budget: the env-step budget.
    :param baseline: the row the ratios are taken over.
    """
    sized = _per_size(specs, outcome, complete=True)
    lines = []
    for env_id in sorted({env for _, env in sized}):
        grids = {g for (_, env), per_size in sized.items() if env == env_id for g, _ in per_size}
        largest = max(grids, key=lambda g: g[0] * g[1])
        at = {name: dict(per_size).get(largest) for (name, env), per_size in sized.items() if env == env_id}
        base = at.get(baseline)
        if not base:
            lines.append(f"- {env_id} {largest[0]}x{largest[1]}: {baseline} has no finished runs there; no ratio.")
            continue
        for name, runs in sorted(at.items()):
            if not runs or name == baseline or not is_foster_ac(name):
                continue
            ratio = iqm_ratio_ci(
                solve_values(base, budget)[0], solve_values(runs, budget)[0], 0, _unsolved(base), _unsolved(runs)
            )
            bound = ratio_bound(*(iqm_is_bound(sum(not r.solved for r in x), len(x)) for x in (base, runs)))
            shown = bounded_ratio(ratio, bound, f"{ratio.value:.2f} [{ratio.low:.2f}, {ratio.high:.2f}]")
            lines.append(f"- {env_id} {largest[0]}x{largest[1]}: IQM({baseline}) / IQM({name}) = {shown}.")
    return lines


def exponent_verdicts(
    specs: Sequence[RunSpec], outcome: Outcome, budget: int, rows: Iterable[str] | None = None, post_hoc: bool = False
) -> str:
    """Per env, whether each FosterAC row's steps-to-solve exponent is at most each baseline's.

    Each pair is fitted again over the sizes that both rows resolve: in both rows' fits (at least
    :data:`FIT_SOLVED_SHARE` solved) and with both IQMs above the first check, from above the largest size in
    both fits where one of them does not (:func:`_above_the_floor`). So the two exponents describe the same,
    unbroken range of grids, and neither is flattened by sizes it solved at the first check, where how much
    earlier it solved is not measured. Each FosterAC row meets the aim when its exponent is at most every baseline's,
    each pair giving the CI of the difference of the two exponents (both rows' runs resampled), which says
    whether they differ at the 95% level, as the overlap of their two CIs does not. A pair with fewer than two
    such sizes (with as many runs), or a planned baseline with no finished runs, cannot be read, and the
    verdict says so, as it does for a row with no baseline to compare with.

    :param specs: the planned runs, FosterAC rows and baselines.
    :param outcome: the finished runs.
    :param budget: the env-step budget (an unsolved run counts as it).
    :param rows: the FosterAC rows to give verdicts for (default: every one among ``specs``).
    :param post_hoc: the rows were chosen after their runs were seen, so none meets the aim: each is said to be
        at most (or above) the baselines' exponents, not to meet it.
    """
    sized = _per_size(specs, outcome, complete=True)
    lines = []
    for env_id in sorted({spec.env_id for spec in specs}):
        planned = sorted({spec.label for spec in specs if spec.env_id == env_id})
        ours = [n for n in planned if is_foster_ac(n) and (n, env_id) in sized and (rows is None or n in rows)]
        baselines = [n for n in planned if not is_foster_ac(n)]
        fitted = {n: _in_fit(sized[n, env_id]) for n in planned if (n, env_id) in sized}
        resolved = {n: _resolved(sizes, budget) for n, sizes in fitted.items()}
        for name in ours:
            if not baselines:
                lines.append(f"- {env_id}, {name}: not readable, no baseline among the rows to compare with.")
                continue
            pairs, verdict = [], []
            for base in baselines:
                if base not in fitted:
                    verdict.append(None)
                    pairs.append(f"against {base}: not readable, no size has all its runs finished yet")
                    continue
                common = _above_the_floor(fitted[name], fitted[base], resolved[name] & resolved[base])
                ours_sizes, their_sizes = (
                    [(g, runs) for g, runs in fitted[row] if g in common] for row in (name, base)
                )
                ours_fit, theirs = _fit(ours_sizes, budget), _fit(their_sizes, budget)
                where = ", ".join(f"{g[0]}x{g[1]}" for g in common) or "none"
                if ours_fit is None or theirs is None:
                    verdict.append(None)
                    pairs.append(f"against {base}: not readable, sizes both resolve: {where}")
                    continue
                difference = _fit_difference(ours_sizes, their_sizes, budget)
                if _two_decimals(ours_fit.value) == _two_decimals(theirs.value):
                    word = "the same to two decimals"
                else:
                    word = "lower" if ours_fit.value < theirs.value else "higher"
                if difference.low > 0 or difference.high < 0:
                    side = f"lies {'above' if difference.low > 0 else 'below'} 0"
                else:
                    side = "holds 0: the two are not told apart at 95%"
                verdict.append(word != "higher")  # as the pair reads: equal to two decimals is at most
                pairs.append(
                    f"against {base}, over {where}: {_shown(ours_fit)} against {_shown(theirs)}, {word}; "
                    f"the difference's CI, {_shown(difference)}, {side}"
                )
            if False in verdict:
                outcome_text = "above a baseline's (post hoc)" if post_hoc else "not met"
            elif None in verdict:
                outcome_text = "not readable yet against every baseline"
            else:
                outcome_text = "at most every baseline's (post hoc: not the aim's verdict)" if post_hoc else "met"
            above = verdict.count(False)
            lines.append(
                f"- {env_id}, {name}: {outcome_text}; its exponent is above {above} of {len(baselines)} baselines'."
            )
            lines += [f"  - {pair}." for pair in pairs]
    return "\n".join(lines)
