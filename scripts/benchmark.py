"""Throughput and steps-to-solve of FosterAC against SB3's PPO and A2C, side by side.

    python scripts/benchmark.py                   # writes docs/benchmark.md
    python scripts/benchmark.py --quick           # a smoke run, prints only

Part 1, throughput: in one process, on ``CameraGrid-v0`` 20x20 with the same
``n_envs`` and the same env-step budget, ``learn()`` of FosterAC, PPO and A2C
(``MlpPolicy``, SB3 defaults), and raw VecEnv stepping with random actions (the
physical limit). Each is timed by wall clock; the table gives env-steps/s and the
ratios, which are what carries over between machines.

Part 2, steps-to-solve: each learner with its default hyperparameters and a single
env, over several seeds, evaluated with the paper's exhaustive error every
``--eval-freq`` steps; "solved" means error <= 0.05 and every start reaching the goal.
Runs execute in parallel on the available cores.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import stable_baselines3
import torch as th
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_mac
from sb3_mac.callbacks import ExhaustiveEvalCallback
from sb3_mac.foster_ac import FosterAC

ENV_ID = "CameraGrid-v0"
LEARNERS = {"FosterAC": (FosterAC, "PlaceCellPolicy"), "PPO": (PPO, "MlpPolicy"), "A2C": (A2C, "MlpPolicy")}


def make_env(grid: tuple[int, int], n_envs: int, seed: int):
    return make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs={"grid": grid})


def time_raw_stepping(grid: tuple[int, int], n_envs: int, steps: int, seed: int) -> float:
    """Env-steps/s of the VecEnv alone, stepped with uniformly random actions."""
    env = make_env(grid, n_envs, seed)
    rng = np.random.default_rng(seed)
    env.reset()
    start, done_steps = time.perf_counter(), 0
    while done_steps < steps:
        env.step(rng.integers(0, 4, size=n_envs))
        done_steps += n_envs
    return done_steps / (time.perf_counter() - start)


def time_learner(name: str, grid: tuple[int, int], n_envs: int, steps: int, seed: int) -> float:
    """Env-steps/s of ``learn()``, construction excluded."""
    cls, policy = LEARNERS[name]
    model = cls(policy, make_env(grid, n_envs, seed), seed=seed, device="cpu")
    start = time.perf_counter()
    model.learn(steps)
    return model.num_timesteps / (time.perf_counter() - start)


def steps_to_solve(args: tuple[str, tuple[int, int], int, int, int]) -> int | None:
    """The first evaluated step at which ``name`` solves the grid, or None within ``budget``."""
    name, grid, seed, budget, eval_freq = args
    th.set_num_threads(1)
    cls, policy = LEARNERS[name]
    model = cls(policy, make_env(grid, 1, seed), seed=seed, device="cpu")
    callback = ExhaustiveEvalCallback(ENV_ID, {"grid": grid}, eval_freq=eval_freq, stop_when_solved=True)
    model.learn(budget, callback=callback)
    return callback.solved_at


def throughput_table(grid, n_envs, steps, seed, repeats) -> tuple[str, dict[str, float]]:
    # Raw stepping and FosterAC are cheap: interleave `repeats` timings of each and keep
    # the best, which is the least disturbed by other load. PPO and A2C run once.
    fps = {"raw VecEnv stepping": 0.0, "FosterAC": 0.0}
    for _ in range(repeats):
        fps["raw VecEnv stepping"] = max(fps["raw VecEnv stepping"], time_raw_stepping(grid, n_envs, steps, seed))
        fps["FosterAC"] = max(fps["FosterAC"], time_learner("FosterAC", grid, n_envs, steps, seed))
    for name in ("PPO", "A2C"):
        fps[name] = time_learner(name, grid, n_envs, steps, seed)
    raw, ours = fps["raw VecEnv stepping"], fps["FosterAC"]
    lines = [
        f"| {n_envs} envs, {steps} steps | env-steps/s | FosterAC / this | this / raw stepping |",
        "|---|---:|---:|---:|",
    ]
    for name, value in fps.items():
        lines.append(f"| {name} | {value:,.0f} | {ours / value:.1f}x | {value / raw:.2f} |")
    return "\n".join(lines), fps


def solve_table(grid, seeds, budgets, eval_freqs, workers) -> tuple[str, dict[str, list[int | None]]]:
    # The slow baselines first, so the pool stays busy to the end.
    jobs = [
        (name, grid, seed, budgets[name], eval_freqs[name])
        for name in ("PPO", "A2C", "FosterAC")
        for seed in range(seeds)
    ]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(steps_to_solve, jobs))
    solved: dict[str, list[int | None]] = {name: [] for name in LEARNERS}
    for (name, *_), result in zip(jobs, results):
        solved[name].append(result)
    lines = [
        f"| learner (1 env, defaults) | budget | checked every | solved | median steps-to-solve | range "
        f"| per seed (0..{seeds - 1}) |",
        "|---|---:|---:|---:|---:|---|---|",
    ]
    for name, values in solved.items():
        budget = budgets[name]
        # An unsolved run counts as "more than the budget": the median is then a lower bound.
        as_numbers = [v if v is not None else np.inf for v in values]
        median = np.median(as_numbers)
        median_text = f"{median:,.0f}" if np.isfinite(median) else f"> {budget:,}"
        finite = [v for v in values if v is not None]
        low = f"{min(finite):,}" if finite else "-"
        high = f"{max(as_numbers):,.0f}" if all(v is not None for v in values) else f"> {budget:,}"
        per_seed = ", ".join(f"{v:,}" if v is not None else f">{budget:,}" for v in values)
        lines.append(
            f"| {name} | {budget:,} | {eval_freqs[name]:,} | {len(finite)}/{len(values)} | {median_text} "
            f"| {low} to {high} | {per_seed} |"
        )
    return "\n".join(lines), solved


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grid", type=int, nargs=2, default=(20, 20))
    parser.add_argument("--n-envs", type=int, default=8, help="envs for the throughput part (same for all)")
    parser.add_argument("--steps", type=int, default=32768, help="env-step budget of the throughput part")
    parser.add_argument("--repeats", type=int, default=3, help="timings of raw stepping and FosterAC (best kept)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds of the steps-to-solve part")
    parser.add_argument("--eval-freq", type=int, default=1000, help="FosterAC: exhaustive evaluation every N steps")
    parser.add_argument("--baseline-eval-freq", type=int, default=5000, help="PPO and A2C: evaluation every N steps")
    parser.add_argument("--foster-budget", type=int, default=100_000)
    parser.add_argument("--baseline-budget", type=int, default=200_000)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--output", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "benchmark.md")
    parser.add_argument("--quick", action="store_true", help="tiny budgets, print only")
    args = parser.parse_args()
    grid = tuple(args.grid)
    if args.quick:
        args.steps, args.seeds, args.foster_budget, args.baseline_budget = 4096, 2, 20_000, 4_000

    throughput, _ = throughput_table(grid, args.n_envs, args.steps, seed=0, repeats=args.repeats)
    print(throughput, flush=True)
    budgets = {"FosterAC": args.foster_budget, "PPO": args.baseline_budget, "A2C": args.baseline_budget}
    eval_freqs = {"FosterAC": args.eval_freq, "PPO": args.baseline_eval_freq, "A2C": args.baseline_eval_freq}
    solve, _ = solve_table(grid, args.seeds, budgets, eval_freqs, args.workers)
    print(solve, flush=True)
    if args.quick:
        return

    text = f"""# Benchmark: FosterAC against PPO and A2C on CameraGrid-v0 {grid[0]}x{grid[1]}

Generated by `python scripts/benchmark.py` (do not edit by hand). Machine:
{os.cpu_count()} cores, Python {platform.python_version()}, torch {th.__version__},
stable-baselines3 {stable_baselines3.__version__}, sb3-mac {sb3_mac.__version__}.

## Throughput of `learn()`

All measured in one process, one after another, on the same VecEnv set-up (DummyVecEnv
with Monitor). Raw stepping and FosterAC: best of {args.repeats} interleaved timings;
PPO and A2C: one timing each. Absolute speeds vary with the machine; the ratios are
what to compare.

{throughput}

## Steps to solve

Solved = exhaustive error (the paper's wrong moves per sample, over all
{grid[0] * grid[1] - 1} start nodes) <= 0.05 and success 1.0, checked every "checked every"
env steps (finer for FosterAC, whose runs are short; a coarser check can only make a
baseline's count larger by less than one interval). Default hyperparameters (SB3's for
PPO and A2C, `MlpPolicy`), one env. An unsolved run counts as "more than the budget".

{solve}
"""
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
