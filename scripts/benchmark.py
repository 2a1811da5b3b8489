"""Throughput and steps-to-solve of FosterAC against SB3's PPO and A2C, side by side.

    python scripts/benchmark.py                   # writes docs/benchmark.md
    python scripts/benchmark.py --quick           # a smoke run, prints only

Part 1, throughput: in one process, on ``CameraGrid-v0`` 20x20 with the same
``n_envs`` and the same env-step budget, ``learn()`` of FosterAC, PPO and A2C
(``MlpPolicy``, SB3 defaults), and raw VecEnv stepping with random actions (the
physical limit). It is measured on two VecEnvs: SB3's ``make_vec_env`` (a
``DummyVecEnv`` of ``Monitor``-wrapped envs) and ``mac_envs.make_grid_vec_env`` (the
batched ``GridVecEnv`` under a ``VecMonitor``). A do-nothing env in ``make_vec_env``
measures what the DummyVecEnv and Monitor bookkeeping alone cost. Each is timed by
wall clock (best of ``--repeats`` interleaved timings); the table gives env-steps/s
and the ratios, which are what carries over between machines.

Part 2, steps-to-solve: each learner with its default hyperparameters and a single
env, over several seeds, evaluated with the paper's exhaustive error every
``--eval-freq`` steps; "solved" means error <= 0.05 and every start reaching the goal
(``sb3_mac.evaluation.solved_at``). Each run is one run of the experiment runner
(``sb3_mac.experiments``, the zoo's training on ``GridVecEnv``), stopped once solved;
runs execute in parallel (``--workers``) and finished runs in ``--log-folder`` are reused.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch as th
from gymnasium import spaces
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_mac
from mac_envs import make_grid_vec_env
from sb3_mac.experiments import RunSpec, run_all
from sb3_mac.experiments.runner import add_runner_arguments
from sb3_mac.foster_ac import FosterAC

ENV_ID = "CameraGrid-v0"
LEARNERS = {"FosterAC": (FosterAC, "PlaceCellPolicy"), "PPO": (PPO, "MlpPolicy"), "A2C": (A2C, "MlpPolicy")}
#: The zoo name of each learner, for the runner.
ZOO_NAMES = {"FosterAC": "foster_ac", "PPO": "ppo", "A2C": "a2c"}
ROOT = Path(__file__).resolve().parents[1]


VEC_ENVS = {"DummyVecEnv": make_vec_env, "GridVecEnv": make_grid_vec_env}


class NullEnv(gym.Env):
    """Does nothing: CameraGrid's spaces, a constant observation and its 20x20 time limit.

    Stepped through ``make_vec_env``, it measures the cost of the DummyVecEnv and Monitor
    machinery itself, the floor under any env stepped that way.
    """

    observation_space = spaces.Box(0.0, 1.0, (2,), np.float32)
    action_space = spaces.Discrete(4)

    def __init__(self, grid: tuple[int, int] = (20, 20)) -> None:
        self.limit, self.t = 4 * sum(grid), 0
        self.obs = np.zeros(2, dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self.obs.copy(), {}

    def step(self, action):
        self.t += 1
        return self.obs.copy(), 0.0, False, self.t >= self.limit, {"node": (0, 0), "landmark_lost": False}


def make_env(grid: tuple[int, int], n_envs: int, seed: int, vec_env: str = "DummyVecEnv", env_id=ENV_ID):
    return VEC_ENVS[vec_env](env_id, n_envs=n_envs, seed=seed, env_kwargs={"grid": grid})


def time_raw_stepping(grid: tuple[int, int], n_envs: int, steps: int, seed: int, vec_env: str, env_id=ENV_ID) -> float:
    """Env-steps/s of the VecEnv alone, stepped with uniformly random actions."""
    env = make_env(grid, n_envs, seed, vec_env, env_id)
    actions = np.random.default_rng(seed).integers(0, 4, size=(steps // n_envs, n_envs))
    env.reset()
    start = time.perf_counter()
    for step_actions in actions:
        env.step(step_actions)
    return actions.size / (time.perf_counter() - start)


def time_learner(name: str, grid: tuple[int, int], n_envs: int, steps: int, seed: int, vec_env: str) -> float:
    """Env-steps/s of ``learn()``, construction excluded."""
    cls, policy = LEARNERS[name]
    model = cls(policy, make_env(grid, n_envs, seed, vec_env), seed=seed, device="cpu")
    start = time.perf_counter()
    model.learn(steps)
    return model.num_timesteps / (time.perf_counter() - start)


RAW = "raw VecEnv stepping"
NULL = "do-nothing env (DummyVecEnv + Monitor floor)"
#: The project's throughput goals: FosterAC's learn() at least this multiple of each row.
TARGETS = {"PPO": 50.0, "A2C": 10.0, RAW: 0.5}


def warm_up(grid: tuple[int, int], n_envs: int, seed: int) -> None:
    """Pay the one-time costs before any timing: numba compiling (or loading) FosterAC's
    compiled step, torch's first forward and backward passes, the envs' first steps."""
    for kind in VEC_ENVS:
        time_raw_stepping(grid, n_envs, 64 * n_envs, seed, kind)
        FosterAC("PlaceCellPolicy", make_env(grid, n_envs, seed, kind), seed=seed).learn(64 * n_envs)
        PPO("MlpPolicy", make_env(grid, n_envs, seed, kind), n_steps=8, batch_size=8 * n_envs, seed=seed).learn(16)
        A2C("MlpPolicy", make_env(grid, n_envs, seed, kind), seed=seed).learn(16 * n_envs)


def throughput(grid, n_envs, steps, seed, repeats) -> dict[str, dict[str, float]]:
    """``fps[vec_env][row]``, the best of ``repeats`` interleaved timings of each (after a warm-up)."""
    warm_up(grid, n_envs, seed)
    fps: dict[str, dict[str, float]] = {kind: {} for kind in VEC_ENVS}
    for _ in range(repeats):
        for kind, rows in fps.items():
            timings = {RAW: time_raw_stepping(grid, n_envs, steps, seed, kind)}
            for name in LEARNERS:
                timings[name] = time_learner(name, grid, n_envs, steps, seed, kind)
            if kind == "DummyVecEnv":
                timings[NULL] = time_raw_stepping(grid, n_envs, steps, seed, kind, env_id=NullEnv)
            for row, value in timings.items():
                rows[row] = max(rows.get(row, 0.0), value)
    return fps


def throughput_table(fps: dict[str, dict[str, float]], n_envs: int, steps: int) -> str:
    kinds = list(fps)
    header = f"| {n_envs} envs, {steps} steps | " + " | ".join(
        f"{kind} env-steps/s | FosterAC / this" for kind in kinds
    )
    lines = [header + " |", "|---|" + "---:|---:|" * len(kinds)]
    for row in (RAW, "FosterAC", "PPO", "A2C", NULL):
        cells = []
        for kind in kinds:
            value = fps[kind].get(row)
            cells.append("-- | --" if value is None else f"{value:,.0f} | {fps[kind]['FosterAC'] / value:.2f}x")
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def analysis(fps: dict[str, dict[str, float]]) -> str:
    """What the measurements say about the targets, in words (generated, like the tables)."""
    floor = fps["DummyVecEnv"][NULL] / fps["DummyVecEnv"]["PPO"]
    if floor < TARGETS["PPO"]:
        dummy = (
            f"On this machine the DummyVecEnv + Monitor machinery alone (the do-nothing env) steps at "
            f"{floor:.0f}x PPO's `learn()`, below 50x: with DummyVecEnv no learner, however cheap, can reach "
            f"50x PPO here."
        )
    else:
        dummy = f"The DummyVecEnv + Monitor machinery alone steps at {floor:.0f}x PPO's `learn()`."
    # Per env step, the learner's own cost is the time of learn() minus the time of raw stepping.
    texts = [dummy]
    for kind, rows in fps.items():
        learner_per_env = 1 / rows["FosterAC"] - 1 / rows[RAW]
        texts.append(
            f"On {kind}, FosterAC's own work (learn() minus raw stepping) costs {learner_per_env * rows[RAW]:.2f}x "
            f"the env step; half of raw stepping needs at most 1.00x."
        )
    return " ".join(texts)


def targets_table(fps: dict[str, dict[str, float]]) -> str:
    lines = ["| target | " + " | ".join(fps) + " |", "|---|" + "---|" * len(fps)]
    for row, target in TARGETS.items():
        cells = []
        for rows in fps.values():
            ratio = rows["FosterAC"] / rows[row]
            cells.append(f"{ratio:.2f}x, {'met' if ratio >= target else '**not met**'}")
        lines.append(f"| FosterAC >= {target:g}x {row} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def solve_table(grid, seeds, budgets, eval_freqs, workers, log_folder) -> tuple[str, dict[str, list[int | None]]]:
    """Steps-to-solve of each learner with its class defaults and one env, stopped once solved."""
    # The slow baselines first, so the pool stays busy to the end.
    specs = [
        RunSpec(
            algo=ZOO_NAMES[name],
            env_id=ENV_ID,
            seed=seed,
            n_timesteps=budgets[name],
            env_kwargs={"grid": grid},
            config="defaults",
            n_envs=1,
            eval_freq=eval_freqs[name],
            stop_when_solved=True,
            label=name,
        )
        for name in ("PPO", "A2C", "FosterAC")
        for seed in range(seeds)
    ]
    outcome = run_all(specs, log_folder, workers=workers)
    if outcome.failures:
        raise SystemExit(
            "steps-to-solve runs failed: " + "; ".join(f"{f.spec.name}: {f.message}" for f in outcome.failures)
        )
    solved: dict[str, list[int | None]] = {name: [] for name in LEARNERS}
    for result in sorted(outcome.results, key=lambda r: r.spec.seed):
        solved[result.spec.label].append(result.steps_to_solve)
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
    parser.add_argument("--steps", type=int, default=65536, help="env-step budget of the throughput part")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved timings of each row (best kept)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds of the steps-to-solve part")
    parser.add_argument("--eval-freq", type=int, default=1000, help="FosterAC: exhaustive evaluation every N steps")
    parser.add_argument("--baseline-eval-freq", type=int, default=5000, help="PPO and A2C: evaluation every N steps")
    parser.add_argument("--foster-budget", type=int, default=100_000)
    parser.add_argument("--baseline-budget", type=int, default=200_000)
    add_runner_arguments(parser, "logs/benchmark")
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "benchmark.md")
    parser.add_argument("--quick", action="store_true", help="tiny budgets, print only")
    parser.add_argument("--throughput-only", action="store_true", help="only part 1, print only (for a re-check)")
    args = parser.parse_args()
    grid = tuple(args.grid)
    if args.quick:
        args.steps, args.seeds, args.foster_budget, args.baseline_budget = 4096, 2, 20_000, 4_000

    fps = throughput(grid, args.n_envs, args.steps, seed=0, repeats=args.repeats)
    speeds, targets = throughput_table(fps, args.n_envs, args.steps), targets_table(fps)
    print(speeds, targets, analysis(fps), sep="\n\n", flush=True)
    if args.throughput_only:
        return
    budgets = {"FosterAC": args.foster_budget, "PPO": args.baseline_budget, "A2C": args.baseline_budget}
    eval_freqs = {"FosterAC": args.eval_freq, "PPO": args.baseline_eval_freq, "A2C": args.baseline_eval_freq}
    log_folder = args.log_folder / "quick" if args.quick else args.log_folder
    solve, _ = solve_table(grid, args.seeds, budgets, eval_freqs, args.workers, log_folder)
    print(solve, flush=True)
    if args.quick:
        return

    text = f"""# Benchmark: FosterAC against PPO and A2C on CameraGrid-v0 {grid[0]}x{grid[1]}

Generated by `python scripts/benchmark.py` (do not edit by hand). Machine:
{os.cpu_count()} cores, Python {platform.python_version()}, torch {th.__version__},
stable-baselines3 {stable_baselines3.__version__}, sb3-mac {sb3_mac.__version__}.

## Throughput of `learn()`

All measured in one process, best of {args.repeats} interleaved timings of each row, after
a warm-up that pays the one-time costs (numba compiling or loading FosterAC's compiled
step, torch's first passes).
Absolute speeds vary with the machine and with load; the ratios are what to compare.
Two VecEnvs, the same envs in both (their transitions, infos and seeded starts are
identical, which `tests/test_grid_vec_env.py` checks):

- **DummyVecEnv**: SB3's `make_vec_env`, a `DummyVecEnv` of `Monitor`-wrapped envs, as
  the zoo uses. It steps the envs one Python object at a time and deep-copies every
  info dict. The do-nothing env row is that machinery alone.
- **GridVecEnv**: `mac_envs.make_grid_vec_env`, all envs stepped at once with numpy
  through the simulators' lookup tables, under a `VecMonitor`.

{speeds}

The project's throughput goals, FosterAC's `learn()` as a multiple of each:

{targets}

{analysis(fps)}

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
    print(f"wrote {args.output.relative_to(ROOT) if args.output.is_relative_to(ROOT) else args.output}")


if __name__ == "__main__":
    main()
