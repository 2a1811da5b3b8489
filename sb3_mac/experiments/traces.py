"""Do eligibility traces pay for themselves? FosterAC in winner mode, without and with traces, at one gamma.

The runs are the comparison's ``foster_ac_winner:defaults`` row (the paper's settings, one env) with
``gamma`` and ``trace_decay`` (lambda) set over it (:meth:`~sb3_mac.experiments.learners.Learner.row_spec`),
under the comparison's budget and solve rule; each (gamma, lambda) pair is a row of its own. Two gammas:

- the paper's 0.7, at which the critic's reach is short (0.7**10 is 0.03) and a trace has little to carry;
- 0.9, at which the value of the goal reaches across the grid, so that spreading each TD error back along
  the path (lambda > 0) should save the episodes a one-step update spends carrying it there.

:func:`traces_table` gives, per env and gamma, each lambda's runs solved and median steps-to-solve, and the
ratio of the medians (lambda = 0 over lambda > 0) with its 95% bootstrap CI, against the aim that a
lambda > 0 cuts the median by :data:`TRACES_AIM` or more at the same gamma.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from pathlib import Path

from sb3_mac.experiments.learners import LEARNERS
from sb3_mac.experiments.runner import Outcome, RunResult, RunSpec
from sb3_mac.experiments.statistics import Estimate, median_ratio_ci, solve_values

#: The gammas of the ablation: the paper's, and one at which the goal's value reaches across the grid.
TRACES_GAMMAS = (0.7, 0.9)
#: The trace decay (lambda) set against none.
TRACES_LAMBDA = 0.8
#: The aim: at the same gamma, a lambda > 0 cuts the median steps-to-solve by at least this factor.
TRACES_AIM = 1.5
#: The row the ablation sets gamma and lambda over: the paper's settings in winner mode.
TRACES_ROW = ("foster_ac_winner", "defaults")


def traces_specs(
    tasks: Iterable[tuple[str, tuple[int, int]]], seeds: Iterable[int], n_timesteps: int, root: Path
) -> list[RunSpec]:
    """One run per env, gamma, lambda (0 and :data:`TRACES_LAMBDA`) and seed.

    :param tasks: ``(env_id, grid)`` pairs.
    :param seeds: the seeds.
    :param n_timesteps: the env-step budget of every run.
    :param root: the repository.
    """
    label, row = TRACES_ROW
    return [
        LEARNERS[label].row_spec(
            row, env_id, grid, seed, n_timesteps, root, {"gamma": gamma, "trace_decay": trace_decay}
        )
        for env_id, grid in tasks
        for gamma in TRACES_GAMMAS
        for trace_decay in (0.0, TRACES_LAMBDA)
        for seed in seeds
    ]


def _median_text(runs: Sequence[RunResult], budget: int) -> str:
    steps = solve_values(runs, budget)[0]
    return f"{sum(r.solved for r in runs)}/{len(runs)}, {statistics.median(steps):,.0f}"


def _verdict(env: str, ratio: Estimate, gamma: float) -> str:
    """Whether the largest cut of an env meets the aim, and whether its CI resolves it."""
    text = f"- {env}: the largest cut is {ratio.value:.2f}x [{ratio.low:.2f}, {ratio.high:.2f}], at gamma {gamma}; "
    if ratio.value < TRACES_AIM:
        return text + f"the aim of >= {TRACES_AIM}x at one gamma is not met."
    if ratio.low >= TRACES_AIM:
        return text + f"the aim of >= {TRACES_AIM}x at one gamma is met, and the CI lies above {TRACES_AIM}x."
    resolved = "below 1x: these seeds do not resolve the cut" if ratio.low < 1 else f"below {TRACES_AIM}x"
    return text + f"the aim of >= {TRACES_AIM}x at one gamma is met by the medians, but the CI reaches {resolved}."


def traces_table(specs: Sequence[RunSpec], outcome: Outcome, budget: int) -> str:
    """A markdown table of the ablation, a row per env and gamma, then one verdict line per env.

    An unsolved run counts as the budget, so a median over unsolved runs is a lower bound (the
    "solved" count says so); a (gamma, lambda) pair with no finished run is left out.
    """
    results = {r.spec: r for r in outcome.results}
    groups: dict[tuple[str, tuple[int, int], float, float], list[RunResult]] = {}
    for spec in specs:
        if spec in results:
            params = dict(spec.hyperparams)
            key = (spec.env_id, spec.grid, params["gamma"], params["trace_decay"])
            groups.setdefault(key, []).append(results[spec])
    lines = [
        f"| env | gamma | lambda = 0: solved, median steps-to-solve | lambda = {TRACES_LAMBDA}: solved, median "
        f"| median at lambda = 0 / at lambda = {TRACES_LAMBDA} [95% CI] | >= {TRACES_AIM}x |",
        "|---|---:|---|---|---|---|",
    ]
    best: dict[str, tuple[Estimate, float]] = {}
    for env_id, grid, gamma in dict.fromkeys((k[0], k[1], k[2]) for k in groups):
        without, with_traces = groups.get((env_id, grid, gamma, 0.0)), groups.get((env_id, grid, gamma, TRACES_LAMBDA))
        if not without or not with_traces:
            continue
        ratio = median_ratio_ci(solve_values(without, budget)[0], solve_values(with_traces, budget)[0])
        env = f"{env_id} {grid[0]}x{grid[1]}"
        if env not in best or ratio.value > best[env][0].value:
            best[env] = (ratio, gamma)
        met = "yes" if ratio.value >= TRACES_AIM else "no"
        lines.append(
            f"| {env} | {gamma} | {_median_text(without, budget)} | {_median_text(with_traces, budget)} "
            f"| {ratio.value:.2f} [{ratio.low:.2f}, {ratio.high:.2f}] | {met} |"
        )
    verdicts = [_verdict(env, ratio, gamma) for env, (ratio, gamma) in best.items()]
    return "\n".join([*lines, "", *verdicts])
