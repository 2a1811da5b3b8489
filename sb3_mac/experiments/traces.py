"""Do eligibility traces pay for themselves? FosterAC in winner mode, without and with traces, at several gammas.

The runs are the comparison's ``foster_ac_winner:defaults`` row (the paper's settings, one env) with
``gamma`` and ``trace_decay`` (lambda) set over it (:func:`~sb3_mac.experiments.learner_runs.row_spec`),
under the comparison's budget and the legacy solve rule (a variant is never a verdict row:
:data:`~sb3_mac.experiments.learners.LEGACY_RULE`); each (gamma, lambda) pair is a row of its own. The gammas
run from the paper's 0.7, at which the critic's reach is short (0.7**10 is 0.03) and a trace has little
to carry, to 0.97, at which the value of the goal reaches across the grid and a one-step update spends
many episodes carrying each TD error back along the path, which a trace does in one.

:func:`traces_table` gives, per env, gamma and lambda > 0, the runs solved and the median steps-to-solve
at lambda = 0 and at lambda, and the ratio of the medians with its 95% bootstrap CI, against the aim
that some lambda > 0 cuts the median by :data:`TRACES_AIM` or more at the same gamma. Every pair measured
is shown: with several pairs, one above the aim by its median alone may be chance, so the verdict says
which pairs' CIs lie above the aim.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from pathlib import Path

from sb3_mac.experiments.learner_runs import row_spec
from sb3_mac.experiments.learners import LEARNERS
from sb3_mac.experiments.runner import Outcome, RunResult, RunSpec
from sb3_mac.experiments.statistics import Estimate, median_ratio_ci, solve_values

#: The gammas of the ablation: the paper's, and two at which the goal's value reaches further.
TRACES_GAMMAS = (0.7, 0.9, 0.97)
#: The trace decays (lambda) each set against none (lambda = 0) at the same gamma.
TRACES_LAMBDAS = (0.5, 0.8, 0.95)
#: The aim: at the same gamma, a lambda > 0 cuts the median steps-to-solve by at least this factor.
TRACES_AIM = 1.5
#: The row the ablation sets gamma and lambda over: the paper's settings in winner mode.
TRACES_ROW = ("foster_ac_winner", "defaults")


def traces_specs(
    tasks: Iterable[tuple[str, tuple[int, int]]], seeds: Iterable[int], n_timesteps: int, root: Path
) -> list[RunSpec]:
    """One run per env, gamma, lambda (0 and each of :data:`TRACES_LAMBDAS`) and seed.

    :param tasks: ``(env_id, grid)`` pairs.
    :param seeds: the seeds.
    :param n_timesteps: the env-step budget of every run.
    :param root: the repository.
    """
    label, row = TRACES_ROW
    return [
        row_spec(
            LEARNERS[label], row, env_id, grid, seed, n_timesteps, root, {"gamma": gamma, "trace_decay": trace_decay}
        )
        for env_id, grid in tasks
        for gamma in TRACES_GAMMAS
        for trace_decay in (0.0, *TRACES_LAMBDAS)
        for seed in seeds
    ]


def _median_text(runs: Sequence[RunResult], budget: int) -> str:
    steps = solve_values(runs, budget)[0]
    return f"{sum(r.solved for r in runs)}/{len(runs)}, {statistics.median(steps):,.0f}"


def _verdict(env: str, cuts: Sequence[tuple[float, float, Estimate]]) -> str:
    """Which (gamma, lambda) pairs of an env meet the aim, and which of them their CIs resolve."""
    met = [(g, lam, r) for g, lam, r in cuts if r.value >= TRACES_AIM]
    g, lam, best = max(cuts, key=lambda cut: cut[2].value)
    text = (
        f"- {env}: the largest cut is {best.value:.2f}x [{best.low:.2f}, {best.high:.2f}] (gamma {g}, lambda {lam}); "
    )
    if not met:
        return text + f"no pair meets the aim of >= {TRACES_AIM}x."
    resolved = [f"gamma {g}, lambda {lam}" for g, lam, r in met if r.low >= TRACES_AIM]
    return (
        text
        + f"{len(met)} of the {len(cuts)} pairs meet the aim of >= {TRACES_AIM}x by the medians; "
        + (
            f"the CI lies above {TRACES_AIM}x for {'; '.join(resolved)}."
            if resolved
            else f"no pair's CI lies above {TRACES_AIM}x."
        )
    )


def traces_table(specs: Sequence[RunSpec], outcome: Outcome, budget: int) -> str:
    """A markdown table of the ablation, a row per env, gamma and lambda > 0, then one verdict line per env.

    An unsolved run counts as its censoring value (:func:`~sb3_mac.experiments.statistics.censoring_steps`, at most
    the budget), so a median over unsolved runs is a lower bound (the "solved" count says so); a pair with no
    finished run is left out.
    """
    results = {r.spec: r for r in outcome.results}
    groups: dict[tuple[str, tuple[int, int], float, float], list[RunResult]] = {}
    for spec in specs:
        if spec in results:
            params = dict(spec.hyperparams)
            key = (spec.env_id, spec.grid, params["gamma"], params["trace_decay"])
            groups.setdefault(key, []).append(results[spec])
    lines = [
        "| env | gamma | lambda | lambda = 0: solved, median steps-to-solve | lambda: solved, median "
        f"| median at lambda = 0 / at lambda [95% CI] | >= {TRACES_AIM}x |",
        "|---|---:|---:|---|---|---|---|",
    ]
    cuts: dict[str, list[tuple[float, float, Estimate]]] = {}
    for env_id, grid, gamma, trace_decay in groups:
        without, with_traces = groups.get((env_id, grid, gamma, 0.0)), groups[(env_id, grid, gamma, trace_decay)]
        if trace_decay == 0.0 or not without:
            continue
        ratio = median_ratio_ci(
            solve_values(without, budget)[0],
            solve_values(with_traces, budget)[0],
            0,
            [not r.solved for r in without],
            [not r.solved for r in with_traces],
        )
        env = f"{env_id} {grid[0]}x{grid[1]}"
        cuts.setdefault(env, []).append((gamma, trace_decay, ratio))
        met = ("yes, CI above" if ratio.low >= TRACES_AIM else "yes") if ratio.value >= TRACES_AIM else "no"
        lines.append(
            f"| {env} | {gamma} | {trace_decay} | {_median_text(without, budget)} "
            f"| {_median_text(with_traces, budget)} | {ratio.value:.2f} [{ratio.low:.2f}, {ratio.high:.2f}] | {met} |"
        )
    return "\n".join([*lines, "", *(_verdict(env, env_cuts) for env, env_cuts in cuts.items())])
