"""Compare FosterAC with tuned SB3 baselines on the paper's simulators, with honest statistics.

    python scripts/compare.py                      # defaults: CameraGrid-v0 20x20, 10 seeds
    python scripts/compare.py --seeds 3 --n-timesteps 20000 --report report.md
    python scripts/compare.py --quick              # a tiny end-to-end check, prints only
    tensorboard --logdir logs/compare              # every algo and seed side by side

Every run goes through the experiment runner (``sb3_mac.experiments``): the zoo's
training with its algorithm's config from ``zoo_configs/`` (FosterAC's, and the tuned
PPO/A2C/DQN of docs/tuning.md), the same env, grid, env-step budget and evaluation
schedule for all, on the batched ``GridVecEnv``. "ppo_placecells" is PPO (its zoo
config) over the very features FosterAC sees: ``policy_kwargs`` set to a
``PlaceCellExtractor`` on the env's grid, population mode. Each run's exhaustive error
over every start node is recorded every ``--eval-freq`` env steps.

Runs execute in parallel (``--workers``) and are resumable: a finished run is reused.
The report (markdown, under docs/) gives per algorithm, with rliable's statistics:
steps-to-solve and wall-clock-to-solve as IQM with a 95% stratified-bootstrap CI
(unsolved runs count as the budget, so their IQM is a lower bound; how many did not
solve is shown), the ratio of each baseline's steps-to-solve IQM to FosterAC's, the final
exhaustive error, the fraction of runs solved (Wilson 95% interval), and wall-clock and
env-steps/s. PNG figures: learning curves (IQM over seeds with its CI) and performance
profiles (the fraction of runs solved within each env-step count).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from sb3_mac.evaluation import SOLVED_MAX_ERROR
from sb3_mac.experiments import RunResult, RunSpec, run_all
from sb3_mac.experiments.runner import add_runner_arguments, display_path
from sb3_mac.experiments.statistics import iqm_ci, iqm_ratio_ci, solved_fraction_ci

ROOT = Path(__file__).resolve().parents[1]
ALGOS = ("foster_ac", "ppo", "a2c", "dqn", "ppo_placecells")
#: Run order, slowest first, so that every worker stays busy until the end.
SLOWEST_FIRST = ("ppo_placecells", "dqn", "ppo", "a2c", "foster_ac")


def make_spec(algo: str, env_id: str, grid: tuple[int, int], seed: int, args: argparse.Namespace) -> RunSpec:
    hyperparams = {}
    if algo == "ppo_placecells":
        hyperparams["policy_kwargs"] = (
            "dict(features_extractor_class=__import__('sb3_mac').PlaceCellExtractor, "
            f"features_extractor_kwargs=dict(grid={tuple(grid)}, mode='population'))"
        )
    return RunSpec(
        algo="ppo" if algo == "ppo_placecells" else algo,
        env_id=env_id,
        seed=seed,
        n_timesteps=args.n_timesteps,
        env_kwargs={"grid": grid},
        hyperparams=hyperparams,
        eval_freq=args.eval_freq,
        label=algo,
    )


def solve_values(runs: list[RunResult], budget: int) -> tuple[np.ndarray, np.ndarray]:
    """Steps-to-solve and wall-clock-to-solve per run; an unsolved run counts as the budget (its whole training)."""
    steps = np.array([r.steps_to_solve if r.solved else budget for r in runs], float)
    wall = np.array([r.wall_clock_to_solve if r.solved else r.train_time for r in runs], float)
    return steps, wall


def summarise(results: list[RunResult], budget: int) -> dict[str, dict]:
    groups = {algo: [r for r in results if r.spec.label == algo] for algo in ALGOS}
    groups = {algo: runs for algo, runs in groups.items() if runs}
    values = {algo: solve_values(runs, budget) for algo, runs in groups.items()}
    steps = iqm_ci({algo: v[0] for algo, v in values.items()})
    walls = iqm_ci({algo: v[1] for algo, v in values.items()})
    finals = iqm_ci({algo: [r.final_error for r in runs] for algo, runs in groups.items()})
    summary = {}
    for algo, runs in groups.items():
        solved = sum(r.solved for r in runs)
        ratio = iqm_ratio_ci(values[algo][0], values["foster_ac"][0]) if "foster_ac" in values else None
        summary[algo] = {
            "n": len(runs),
            "solved": solved,
            "wilson": solved_fraction_ci(solved, len(runs)),
            "steps": steps[algo],
            "ratio": ratio,
            "wall_to_solve": walls[algo],
            "final": finals[algo],
            "wall_median": float(np.median([r.wall_clock for r in runs])),
            "fps_median": float(np.median([r.num_timesteps / r.train_time for r in runs])),
        }
    return summary


def plot(results: list[RunResult], budget: int, path_curves: Path, path_profile: Path, title: str) -> None:
    """The learning curves and the performance profiles of every learner, through :mod:`sb3_mac.plotting`."""
    from sb3_mac.plotting import plot_learning_curves, plot_performance_profiles

    groups = {algo: [r for r in results if r.spec.label == algo] for algo in ALGOS}
    groups = {algo: runs for algo, runs in groups.items() if runs}
    curves = {algo: [(r.timesteps, r.error, r.success_rate) for r in runs] for algo, runs in groups.items()}
    plot_learning_curves(curves, path_curves, title, budget=budget, solved_error=SOLVED_MAX_ERROR)
    steps = {algo: [r.steps_to_solve for r in runs] for algo, runs in groups.items()}
    plot_performance_profiles(steps, np.linspace(0, budget, 101), path_profile, f"Performance profiles, {title}")


def overlap_sentence(summary: dict[str, dict]) -> str:
    if "foster_ac" not in summary:
        return ""
    ours = summary["foster_ac"]
    lines = []
    for algo, s in summary.items():
        if algo == "foster_ac":
            continue
        if ours["steps"].high < s["steps"].low:
            verdict = "solves in fewer env steps, with non-overlapping CIs"
        elif ours["steps"].value < s["steps"].value:
            verdict = "solves in fewer env steps by IQM, but the CIs overlap"
        else:
            verdict = "does **not** solve in fewer env steps"
        censored = (
            f" ({algo}'s IQM is a lower bound: {s['n'] - s['solved']} of its runs did not solve within the budget)"
            if s["solved"] < s["n"]
            else ""
        )
        lines.append(f"- vs {algo}: FosterAC {verdict}{censored}.")
    return "\n".join(lines)


def table(summary: dict[str, dict]) -> str:
    rows = [
        "| algo | runs solved (Wilson 95%) | steps-to-solve IQM [95% CI] | ratio to FosterAC [95% CI] "
        "| wall-clock-to-solve IQM [95% CI] | final error IQM [95% CI] | wall-clock per run (median) "
        "| env-steps/s (median, training only) |",
        "|---|---|---|---|---|---|---:|---:|",
    ]
    for algo, s in summary.items():
        ratio = s["ratio"]
        ratio_text = (
            "-" if ratio is None or algo == "foster_ac" else f"{ratio.value:.2f} [{ratio.low:.2f}, {ratio.high:.2f}]"
        )
        rows.append(
            f"| {algo} | {s['solved']}/{s['n']} [{s['wilson'].low:.2f}, {s['wilson'].high:.2f}] "
            f"| {s['steps'].value:,.0f} [{s['steps'].low:,.0f}, {s['steps'].high:,.0f}] | {ratio_text} "
            f"| {s['wall_to_solve'].value:.1f} s [{s['wall_to_solve'].low:.1f}, {s['wall_to_solve'].high:.1f}] "
            f"| {s['final'].value:.3f} [{s['final'].low:.3f}, {s['final'].high:.3f}] "
            f"| {s['wall_median']:.1f} s | {s['fps_median']:,.0f} |"
        )
    return "\n".join(rows)


def parse_tasks(parser: argparse.ArgumentParser, entries: list[str]) -> list[tuple[str, tuple[int, int]]]:
    tasks = []
    for entry in entries:
        env_id, _, size = entry.partition(":")
        try:
            nx, ny = (int(v) for v in size.lower().split("x"))
        except ValueError:
            parser.error(f"--envs entries look like CameraGrid-v0:20x20, got {entry!r}")
        tasks.append((env_id, (nx, ny)))
    return tasks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    parser.add_argument("--envs", nargs="+", default=["CameraGrid-v0:20x20"], help="env:NXxNY entries")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--n-timesteps", type=int, default=24_000, help="the same env-step budget for every run")
    parser.add_argument("--eval-freq", type=int, default=2_000, help="exhaustive evaluation every N env steps")
    add_runner_arguments(parser, "logs/compare")
    parser.add_argument("--report", type=Path, default=ROOT / "docs" / "comparison.md")
    parser.add_argument("--no-tensorboard", action="store_true", help="do not write TensorBoard logs")
    parser.add_argument("--quick", action="store_true", help="2 seeds of FosterAC and A2C on 5x5, 2,000 steps; prints")
    args = parser.parse_args()
    if args.quick:
        args.algos, args.envs, args.seeds, args.n_timesteps, args.eval_freq = (
            ["foster_ac", "a2c"], ["CameraGrid-v0:5x5"], 2, 2_000, 500
        )  # fmt: skip
        args.log_folder = args.log_folder / "quick"
    tasks = parse_tasks(parser, args.envs)
    algos = sorted(args.algos, key=SLOWEST_FIRST.index)
    specs = [make_spec(a, e, g, s, args) for e, g in tasks for a in algos for s in range(args.seeds)]
    outcome = run_all(specs, args.log_folder, workers=args.workers, tensorboard=not args.no_tensorboard)

    sections = []
    for env_id, grid in tasks:
        results = [r for r in outcome.results if r.spec.env_id == env_id and r.spec.grid == grid]
        if not results:
            continue
        summary = summarise(results, args.n_timesteps)
        tag = f"{env_id}_{grid[0]}x{grid[1]}"
        curves, profile = (args.report.parent / f"comparison_{tag}{s}.png" for s in ("", "_profile"))
        if not args.quick:
            plot(results, args.n_timesteps, curves, profile, f"{env_id} {grid[0]}x{grid[1]}")
        sections.append(
            f"## {env_id} {grid[0]}x{grid[1]}\n\n{table(summary)}\n\n{overlap_sentence(summary)}\n\n"
            f"![learning curves]({curves.name})\n\n![performance profiles]({profile.name})\n"
        )

    failed = "\n".join(f"- {f.spec.name}: {f.message} (log: `{display_path(f.log, ROOT)}`)" for f in outcome.failures)
    reused_note = f" ({outcome.reused} reused from an earlier, resumed invocation)" if outcome.reused else ""
    command = " ".join(["python scripts/compare.py", *sys.argv[1:]])
    report = f"""# FosterAC against tuned SB3 baselines

Generated by `{command}` (do not edit by hand):
{args.seeds} seeds, {args.n_timesteps:,} env steps per run for every algorithm, the
exhaustive error every {args.eval_freq:,} steps; {len(outcome.results)} runs, {outcome.executed} of them
run by this invocation in {outcome.wall_clock / 60:.1f} min on {args.workers} workers{reused_note}.
Solved = exhaustive error <= {SOLVED_MAX_ERROR} with every start reaching the goal, at the first check that
shows it. Steps-to-solve of an unsolved run is counted as the budget (and its wall-clock-to-solve as its
whole training time), so an algorithm with unsolved runs has an IQM that is a lower bound; the "runs
solved" column says how many. IQMs and their 95% CIs are rliable's (stratified bootstrap over seeds).
Wall-clock-to-solve and env-steps/s count training only, not the exhaustive evaluations; the wall-clock
per run includes set-up, evaluations and saving. Every run trains on the batched `GridVecEnv`
(`mac_envs.make_grid_vec_env`). Configs: `zoo_configs/`; logs and models: `{display_path(args.log_folder, ROOT)}`.

{chr(10).join(sections)}
Failed runs: {failed or "none"}
"""
    if args.quick:
        print(report)
    else:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text(report)
        print(report)
        print(f"wrote {display_path(args.report, ROOT)}")
    if outcome.failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
