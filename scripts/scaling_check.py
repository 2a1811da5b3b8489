"""Steps-to-solve of FosterAC's shipped zoo config on grids of every size, for both units.

    python scripts/scaling_check.py --workers 1                       # both envs, 3x3 .. 64x48, seed 0
    python scripts/scaling_check.py --grids 5x5 64x48 --seeds 0 1 2 --envs CameraGrid-v0
    python scripts/scaling_check.py --hyperparams gamma=0.9 trace_decay=0.5   # on top of the config

Each run is the zoo's training with ``zoo_configs/foster_ac.yml`` (the entry of its env) and only
the env's ``grid`` changed, as ``python -m sb3_mac.train --algo foster_ac --env <env> --env-kwargs
"grid:(nx,ny)"`` does, through the experiment runner (``sb3_mac.experiments``): exhaustive
evaluations every ``--eval-freq`` env steps (default by grid size, :func:`eval_freq_for`), stopped
once solved (exhaustive error <= 0.05 with success 1.0) and confirmed at the next check, within a
budget of ``--n-timesteps`` (300k). It prints one row per env and grid: the steps-to-solve of each
seed and their median, the final error, and any run that failed (a divergence stops training with
a ValueError that the row shows). Finished runs in ``--log-folder`` are reused.

:func:`scaling_specs` and :func:`scaling_table` are the pieces for other scripts (the comparison's
scaling plot) to run and read the same check.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from sb3_mac.experiments import RunSpec, run_all
from sb3_mac.experiments.learners import parse_grid
from sb3_mac.experiments.runner import Outcome, add_runner_arguments

ENVS = ("CameraGrid-v0", "NavigationGrid-v0")
#: From the smallest grid to beyond the paper's largest (33x25).
GRIDS = ((3, 3), (5, 5), (9, 7), (10, 10), (17, 13), (20, 20), (21, 21), (33, 25), (64, 48))
BUDGET = 300_000


def eval_freq_for(grid: Sequence[int]) -> int:
    """Env steps between exhaustive checks: 1,000 below 500 nodes, 2,000 below 1,500, else 5,000.

    An exhaustive check runs the greedy policy from every node; on 64x48 that is 3,071 episodes.
    """
    nodes = grid[0] * grid[1]
    return 1000 if nodes < 500 else 2000 if nodes < 1500 else 5000


def scaling_specs(
    env_ids: Iterable[str] = ENVS,
    grids: Iterable[Sequence[int]] = GRIDS,
    seeds: Iterable[int] = (0,),
    n_timesteps: int = BUDGET,
    hyperparams: Mapping[str, Any] | None = None,
    config: str = "zoo",
    eval_freq: int | None = None,
) -> list[RunSpec]:
    """One run per env, grid and seed of FosterAC with ``config`` and only the grid changed; largest grid first.

    :param env_ids: the envs.
    :param grids: the grids ``(nx, ny)``.
    :param seeds: the seeds.
    :param n_timesteps: the env-step budget of each run.
    :param hyperparams: overrides on top of the config (the zoo's ``-params`` form).
    :param config: ``"zoo"`` (the shipped ``zoo_configs/foster_ac.yml``), ``"defaults"`` or a ``.yml`` path.
    :param eval_freq: env steps between exhaustive checks; None: :func:`eval_freq_for` the grid.
    """
    grids = sorted((tuple(g) for g in grids), key=lambda g: -g[0] * g[1])
    return [
        RunSpec(
            algo="foster_ac",
            env_id=env_id,
            seed=seed,
            n_timesteps=n_timesteps,
            env_kwargs={"grid": grid},
            hyperparams=dict(hyperparams or {}),
            config=config,
            eval_freq=eval_freq or eval_freq_for(grid),
            confirm_checks=1,
            stop_when_solved=True,
        )
        for env_id in env_ids
        for grid in grids
        for seed in seeds
    ]


def scaling_table(specs: Sequence[RunSpec], outcome: Outcome) -> str:
    """A markdown table of :func:`scaling_specs` runs: per env and grid, each seed's steps-to-solve and the median.

    Unsolved runs show as ``>budget`` (and count as the budget in the median, so it is a lower bound);
    failed runs (a divergence) show as ``failed`` with their error.
    """
    results = {r.spec: r for r in outcome.results}
    failures = {f.spec: f.message for f in outcome.failures}
    rows = {}
    for spec in specs:
        rows.setdefault((spec.env_id, spec.grid), []).append(spec)
    lines = [
        "| env | grid | nodes | steps-to-solve per seed | median | final error (max) | failed |",
        "|---|---|---:|---|---:|---:|---|",
    ]
    for (env_id, grid), group in sorted(rows.items(), key=lambda item: (item[0][0], item[0][1][0] * item[0][1][1])):
        done = [results[s] for s in group if s in results]
        steps = [r.steps_to_solve if r.solved else r.spec.n_timesteps for r in done]
        shown = [f"{r.steps_to_solve:,}" if r.solved else f">{r.spec.n_timesteps:,}" for r in done]
        failed = [f"seed {s.seed}: {failures[s][:80]}" for s in group if s in failures]
        median = f"{statistics.median(steps):,.0f}" if steps else "-"
        error = f"{max(r.final_error for r in done):.3f}" if done else "-"
        lines.append(
            f"| {env_id} | {grid[0]}x{grid[1]} | {grid[0] * grid[1]} | {', '.join(shown) or '-'} | {median} | "
            f"{error} | {'; '.join(failed) or 'none'} |"
        )
    return "\n".join(lines)


def _hyperparam(text: str) -> tuple[str, Any]:
    """``name=value`` with the value read as a number where it is one."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"hyperparameters are written name=value, got {text!r}")
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    return name, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=list(ENVS), help="env ids")
    parser.add_argument("--grids", nargs="+", type=parse_grid, default=list(GRIDS), help="grids, e.g. 3x3 64x48")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0], help="seeds")
    parser.add_argument("--n-timesteps", type=int, default=BUDGET, help="env-step budget per run")
    parser.add_argument("--eval-freq", type=int, default=None, help="env steps between checks (default: by grid)")
    parser.add_argument("--config", default="zoo", help='"zoo" (the shipped config), "defaults" or a .yml path')
    parser.add_argument("--hyperparams", nargs="*", type=_hyperparam, default=[], help="overrides, name=value")
    add_runner_arguments(parser, "logs/scaling_check")
    parser.set_defaults(workers=1)
    args = parser.parse_args()
    specs = scaling_specs(
        args.envs, args.grids, args.seeds, args.n_timesteps, dict(args.hyperparams), args.config, args.eval_freq
    )
    outcome = run_all(specs, args.log_folder, workers=args.workers)
    print(scaling_table(specs, outcome))


if __name__ == "__main__":
    main()
