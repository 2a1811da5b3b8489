"""Compare FosterAC with tuned SB3 baselines on the paper's simulators, with honest statistics.

    python scripts/compare.py                      # defaults: CameraGrid-v0 20x20, 10 seeds
    python scripts/compare.py --seeds 3 --n-timesteps 20000 --report /tmp/report.md
    tensorboard --logdir logs/compare/tb            # every algo and seed side by side

Every run is one ``python -m sb3_mac.train`` (the rl_zoo3 CLI) with the same env, grid,
env-step budget and evaluation schedule, with its algorithm's config from
``zoo_configs/`` (FosterAC's defaults, and the tuned PPO/A2C/DQN of docs/tuning.md).
"ppo_placecells" is PPO (its zoo config) over the very features FosterAC sees:
``policy_kwargs`` set to a ``PlaceCellExtractor`` on the env's grid, population mode.
Each run logs to TensorBoard (one run folder per algo and seed), to the zoo's ``evaluations.npz`` and, through
``ExhaustiveEvalCallback``, to ``exhaustive_evaluations.npz``: the paper's error over
every start node, every ``--eval-freq`` steps.

Runs execute in parallel (one per core), show a progress bar, and are resumable: a run
whose ``result.json`` exists is not run again. The report (markdown, under docs/) gives
per algorithm: steps-to-solve (error <= 0.05 and every start succeeding) as IQM with a
95% bootstrap CI (one task, so the stratified bootstrap is the plain bootstrap over
seeds; unsolved runs count as the budget, so their IQM is a lower bound), the final
exhaustive error (IQM, CI), the fraction of runs solved (Wilson 95% interval), and
wall-clock time and env-steps/s. PNG learning curves plot the exhaustive error against
env steps: median over seeds with a 95% bootstrap band.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
ALGOS = ("foster_ac", "ppo", "a2c", "dqn", "ppo_placecells")
SOLVED_ERROR = 0.05


@dataclass(frozen=True)
class Run:
    algo: str
    env_id: str
    grid: tuple[int, int]
    seed: int

    @property
    def name(self) -> str:
        return f"{self.algo}_{self.env_id}_{self.grid[0]}x{self.grid[1]}_seed{self.seed}"


def run_command(run: Run, args: argparse.Namespace, run_dir: Path) -> list[str]:
    """The ``python -m sb3_mac.train`` command line of one run."""
    zoo_algo = "ppo" if run.algo == "ppo_placecells" else run.algo
    grid = f"({run.grid[0]}, {run.grid[1]})"
    callback = (
        "[{'sb3_mac.callbacks.ExhaustiveEvalCallback': "
        f"dict(env='{run.env_id}', env_kwargs=dict(grid={grid}), eval_freq={args.eval_freq}, "
        f"max_error={SOLVED_ERROR}, log_path='{run_dir.as_posix()}')}}]"
    )
    command = [
        sys.executable, "-m", "sb3_mac.train",
        "--algo", zoo_algo,
        "--env", run.env_id,
        "--env-kwargs", f"grid:{grid}",
        "--seed", str(run.seed),
        "-n", str(args.n_timesteps),
        "-f", str(run_dir / "zoo"),
        "-tb", str(args.log_folder / "tb" / f"{run.algo}_seed{run.seed}"),
        "--eval-freq", str(args.zoo_eval_freq),
        "--eval-episodes", "5",
        "--num-threads", "1",
        "--log-interval", "-1",
        "-params", f"callback:{callback}",
    ]  # fmt: skip
    if run.algo == "ppo_placecells":
        command[command.index("-params") + 1 : command.index("-params") + 1] = [
            "policy_kwargs:dict(features_extractor_class=__import__('sb3_mac').PlaceCellExtractor, "
            f"features_extractor_kwargs=dict(grid={grid}, mode='population'))"
        ]
    return command


def execute(run: Run, args: argparse.Namespace) -> dict:
    """Run one training (unless its result exists) and return its result."""
    run_dir = args.log_folder / "runs" / run.name
    result_file = run_dir / "result.json"
    if result_file.exists():  # resuming: this run finished in an earlier invocation
        return {**json.loads(result_file.read_text()), "reused": True}
    run_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with open(run_dir / "train.log", "w") as log:
        process = subprocess.run(run_command(run, args, run_dir), stdout=log, stderr=subprocess.STDOUT, check=False)
    wall = time.perf_counter() - start
    if process.returncode != 0:
        raise RuntimeError(f"{run.name} failed (exit {process.returncode}); see {run_dir / 'train.log'}")
    curve = np.load(run_dir / "exhaustive_evaluations.npz")
    solved = (curve["error"] <= SOLVED_ERROR) & (curve["success_rate"] == 1.0)
    result = {
        "algo": run.algo,
        "env_id": run.env_id,
        "grid": list(run.grid),
        "seed": run.seed,
        "n_timesteps": args.n_timesteps,
        "wall_clock_s": wall,
        "steps_to_solve": int(curve["timesteps"][np.argmax(solved)]) if solved.any() else None,
        "final_error": float(curve["error"][-1]),
        "final_success_rate": float(curve["success_rate"][-1]),
        "timesteps": curve["timesteps"].tolist(),
        "error": curve["error"].tolist(),
    }
    tmp = result_file.with_suffix(".tmp")
    tmp.write_text(json.dumps(result))
    tmp.replace(result_file)  # written last and atomically: a run is done only when this exists
    return result


def iqm(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean (Agarwal et al., 2021): the mean of the middle 50%."""
    return stats.trim_mean(values, 0.25, axis=axis)


def bootstrap_ci(values: np.ndarray, statistic=iqm, seed: int = 0) -> tuple[float, float]:
    """95% percentile-bootstrap CI of ``statistic`` over runs."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2 or np.all(values == values[0]):
        return float(statistic(values)), float(statistic(values))
    ci = stats.bootstrap(
        (values,), statistic, n_resamples=2000, method="percentile", random_state=seed, vectorized=True
    ).confidence_interval
    return float(ci.low), float(ci.high)


def summarise(results: list[dict], budget: int) -> dict[str, dict]:
    summary = {}
    for algo in ALGOS:
        runs = [r for r in results if r["algo"] == algo]
        if not runs:
            continue
        solve = np.array([r["steps_to_solve"] if r["steps_to_solve"] is not None else budget for r in runs], float)
        solved = sum(r["steps_to_solve"] is not None for r in runs)
        final = np.array([r["final_error"] for r in runs])
        wilson = stats.binomtest(solved, len(runs)).proportion_ci(confidence_level=0.95, method="wilson")
        wall = np.array([r["wall_clock_s"] for r in runs])
        summary[algo] = {
            "n": len(runs),
            "solved": solved,
            "solve_iqm": float(iqm(solve)),
            "solve_ci": bootstrap_ci(solve),
            "final_iqm": float(iqm(final)),
            "final_ci": bootstrap_ci(final),
            "wilson": (float(wilson.low), float(wilson.high)),
            "wall_median": float(np.median(wall)),
            "fps_median": float(np.median(budget / wall)),
        }
    return summary


def plot_curves(results: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    rng = np.random.default_rng(0)
    for algo in ALGOS:
        runs = [r for r in results if r["algo"] == algo]
        if not runs:
            continue
        length = min(len(r["error"]) for r in runs)
        steps = np.array(runs[0]["timesteps"][:length])
        errors = np.array([r["error"][:length] for r in runs])  # (seeds, evals)
        median = np.median(errors, axis=0)
        resampled = errors[rng.integers(0, len(runs), size=(1000, len(runs)))]  # (1000, seeds, evals)
        low, high = np.percentile(np.median(resampled, axis=1), [2.5, 97.5], axis=0)
        (line,) = ax.plot(steps, median, label=f"{algo} (n={len(runs)})")
        ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.2)
    ax.axhline(SOLVED_ERROR, color="grey", linestyle="--", linewidth=0.8, label=f"solved ({SOLVED_ERROR})")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("env steps")
    ax.set_ylabel("exhaustive error (wrong moves per start)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def overlap_sentence(summary: dict[str, dict]) -> str:
    if "foster_ac" not in summary:
        return ""
    ours = summary["foster_ac"]
    lines = []
    for algo, s in summary.items():
        if algo == "foster_ac":
            continue
        if ours["solve_ci"][1] < s["solve_ci"][0]:
            verdict = "solves in fewer env steps, with non-overlapping CIs"
        elif ours["solve_iqm"] < s["solve_iqm"]:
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    parser.add_argument("--envs", nargs="+", default=["CameraGrid-v0:20x20"], help="env:NXxNY entries")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--n-timesteps", type=int, default=24_000, help="the same env-step budget for every run")
    parser.add_argument("--eval-freq", type=int, default=2_000, help="exhaustive evaluation every N env steps")
    parser.add_argument("--zoo-eval-freq", type=int, default=10_000, help="the zoo's EvalCallback frequency")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--log-folder", type=Path, default=Path("logs/compare"))
    parser.add_argument("--report", type=Path, default=ROOT / "docs" / "comparison.md")
    args = parser.parse_args()
    args.log_folder = args.log_folder.resolve()

    tasks = []
    for entry in args.envs:
        env_id, _, size = entry.partition(":")
        try:
            nx, ny = (int(v) for v in size.lower().split("x"))
        except ValueError:
            parser.error(f"--envs entries look like CameraGrid-v0:20x20, got {entry!r}")
        tasks.append((env_id, (nx, ny)))
    # The slowest algorithms first, so that both workers stay busy until the end.
    slowest_first = sorted(args.algos, key=("ppo_placecells", "dqn", "ppo", "a2c", "foster_ac").index)
    runs = [Run(a, e, g, s) for e, g in tasks for a in slowest_first for s in range(args.seeds)]

    started = time.perf_counter()
    results: list[dict] = []
    failures: list[str] = []
    with ThreadPoolExecutor(max_workers=args.workers) as pool:
        futures = {pool.submit(execute, run, args): run for run in runs}
        for future in tqdm(as_completed(futures), total=len(futures), desc="runs", unit="run"):
            try:
                results.append(future.result())
            except RuntimeError as error:
                failures.append(str(error))
    total = time.perf_counter() - started

    sections = []
    for env_id, grid in tasks:
        task_results = [r for r in results if r["env_id"] == env_id and tuple(r["grid"]) == grid]
        summary = summarise(task_results, args.n_timesteps)
        tag = f"{env_id}_{grid[0]}x{grid[1]}"
        png = args.report.parent / f"comparison_{tag}.png"
        plot_curves(task_results, png, f"{env_id} {grid[0]}x{grid[1]}, {args.n_timesteps:,} env steps")
        rows = [
            "| algo | runs solved (Wilson 95%) | steps-to-solve IQM [95% CI] | final error IQM [95% CI] "
            "| wall-clock per run (median) | env-steps/s (median, incl. start-up and evaluation) |",
            "|---|---|---|---|---:|---:|",
        ]
        for algo, s in summary.items():
            rows.append(
                f"| {algo} | {s['solved']}/{s['n']} [{s['wilson'][0]:.2f}, {s['wilson'][1]:.2f}] "
                f"| {s['solve_iqm']:,.0f} [{s['solve_ci'][0]:,.0f}, {s['solve_ci'][1]:,.0f}] "
                f"| {s['final_iqm']:.3f} [{s['final_ci'][0]:.3f}, {s['final_ci'][1]:.3f}] "
                f"| {s['wall_median']:.1f} s | {s['fps_median']:,.0f} |"
            )
        sections.append(
            f"## {env_id} {grid[0]}x{grid[1]}\n\n" + "\n".join(rows) + "\n\n" + overlap_sentence(summary)
            + f"\n\n![learning curves]({png.name})\n"
        )  # fmt: skip

    failed = "\n".join(f"- {f}" for f in failures) or "none"
    reused = sum(bool(r.get("reused")) for r in results)
    executed = len(results) - reused
    reused_note = f" ({reused} reused from an earlier, resumed invocation)" if reused else ""
    report = f"""# FosterAC against tuned SB3 baselines

Generated by `python scripts/compare.py {" ".join(sys.argv[1:])}` (do not edit by hand):
{args.seeds} seeds, {args.n_timesteps:,} env steps per run for every algorithm, the
exhaustive error every {args.eval_freq:,} steps; {len(results)} runs, {executed} of them
run by this invocation in {total / 60:.1f} min on {args.workers} workers{reused_note}.
Solved = exhaustive error <= {SOLVED_ERROR} with every start reaching the goal.
Steps-to-solve of an unsolved run is counted as the budget, so an algorithm with
unsolved runs has an IQM that is a lower bound. Configs: `zoo_configs/`;
logs: `{args.log_folder}`.

{chr(10).join(sections)}
Failed runs: {failed}
"""
    args.report.parent.mkdir(parents=True, exist_ok=True)
    args.report.write_text(report)
    print(report)
    if failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
