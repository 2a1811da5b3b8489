"""Reproduce the paper's Tables 3 and 4: FosterAC's exhaustive error on all twelve grids.

    python scripts/reproduce_tables.py            # writes docs/reproduction.md
    python scripts/reproduce_tables.py --quick    # two small grids, prints only

For every paper grid size of both simulators and every paper gamma (0.6, 0.7, 0.9),
FosterAC with its default hyperparameters otherwise trains on one env until its
exhaustive error is <= ``--target`` with every start succeeding, or until ``--budget``
env steps, evaluated every ``--eval-freq`` steps. As in the paper, the table reports
the best network of each size (best of the gammas and seeds).

Every network is one run of the experiment runner (``sb3_mac.experiments``), in parallel
(``--workers``) and resumable: the runs finished in ``--log-folder`` are reused.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import sb3_mac
from mac_envs import CAMERA_GRIDS, NAVIGATION_GRIDS
from sb3_mac.experiments import RunSpec, run_all
from sb3_mac.experiments.runner import add_runner_arguments

ROOT = Path(__file__).resolve().parents[1]
PAPER_GAMMAS = (0.6, 0.7, 0.9)
#: The paper's errors (Tables 3 and 4), for comparison.
PAPER_ERROR = {
    "CameraGrid-v0": dict(zip(CAMERA_GRIDS, (0.0769, 0.0938, 0.18, 0.0991, 0.125, 0.0779))),
    "NavigationGrid-v0": dict(zip(NAVIGATION_GRIDS, (0.1538, 0.1875, 0.1639, 0.1892, 0.19, 0.0799))),
}


def make_spec(env_id: str, grid: tuple[int, int], gamma: float, seed: int, args: argparse.Namespace) -> RunSpec:
    """FosterAC's class defaults but gamma, one env, stopped once its error is <= the target."""
    return RunSpec(
        algo="foster_ac",
        env_id=env_id,
        seed=seed,
        n_timesteps=args.budget,
        env_kwargs={"grid": grid},
        hyperparams={"gamma": gamma},
        config="defaults",
        n_envs=1,
        eval_freq=args.eval_freq,
        max_error=args.target,
        stop_when_solved=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=1, help="runs per size and gamma (the paper made 5)")
    parser.add_argument("--budget", type=int, default=300_000)
    parser.add_argument("--eval-freq", type=int, default=10_000)
    parser.add_argument("--target", type=float, default=0.02)
    add_runner_arguments(parser, "logs/reproduction")
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "reproduction.md")
    parser.add_argument("--quick", action="store_true", help="the 5x5 grids only, prints only")
    args = parser.parse_args()
    grids = {"CameraGrid-v0": CAMERA_GRIDS, "NavigationGrid-v0": NAVIGATION_GRIDS}
    if args.quick:
        grids = {"CameraGrid-v0": ((5, 5),), "NavigationGrid-v0": ((5, 5),)}

    jobs = [
        (env_id, grid, gamma, seed)
        for env_id, sizes in grids.items()
        for grid in sizes
        for gamma in PAPER_GAMMAS
        for seed in range(args.seeds)
    ]
    jobs.sort(key=lambda job: -job[1][0] * job[1][1])  # the largest grids first, so the pool stays busy to the end
    specs = {make_spec(*job, args): job for job in jobs}
    outcome = run_all(specs, args.log_folder, workers=args.workers)
    if outcome.failures:
        for failure in outcome.failures:
            print(f"failed: {failure.spec.name}: {failure.message}", file=sys.stderr)
        sys.exit(1)
    results = {}
    for result in outcome.results:
        job = specs[result.spec]
        results[job] = (result.final_error, result.final_success_rate, result.timesteps[-1])
        print(
            f"{job[0]} {job[1]} gamma {job[2]} seed {job[3]}: error {results[job][0]:.4f}, "
            f"success {results[job][1]:.3f}, {results[job][2]:,} steps"
        )

    sections = []
    worst_best = 0.0
    for env_id, sizes in grids.items():
        lines = [
            "| grid | paper error | ours, best | best gamma | steps | "
            + " | ".join(f"gamma {g}" for g in PAPER_GAMMAS)
            + " |",
            "|---|---:|---:|---:|---:|" + "---:|" * len(PAPER_GAMMAS),
        ]
        for grid in sizes:
            # Sorted by job (gamma, seed), so that ties go to the lowest gamma whatever order the runs finished in.
            runs = {job: res for job, res in sorted(results.items()) if job[0] == env_id and job[1] == grid}
            best_job, (best_error, best_success, best_steps) = min(runs.items(), key=lambda kv: (kv[1][0], -kv[1][1]))
            worst_best = max(worst_best, best_error)
            per_gamma = []
            for gamma in PAPER_GAMMAS:
                errors = [res[0] for job, res in runs.items() if job[2] == gamma]
                per_gamma.append(f"{min(errors):.4f}")
            lines.append(
                f"| {grid[0]}x{grid[1]} | {PAPER_ERROR[env_id][grid]:.4f} | {best_error:.4f} "
                f"(success {best_success:.2f}) | {best_job[2]} | {best_steps:,} | " + " | ".join(per_gamma) + " |"
            )
        sections.append(f"### {env_id}\n\n" + "\n".join(lines))
    body = "\n\n".join(sections)
    print(body)
    print(f"largest best-of-gammas error: {worst_best:.4f} (target <= {args.target})")
    if args.quick:
        return
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(
        f"""# Reproduction of Tables 3 and 4 (exhaustive error of FosterAC)

Generated by `python scripts/reproduce_tables.py` (do not edit by hand), sb3-mac {sb3_mac.__version__}.

Error = wrong moves per test sample, exhaustively over every non-goal start node (a
move is wrong if it does not reduce the Manhattan distance to the goal). Each network:
FosterAC defaults but gamma, one env, {args.seeds} seed(s) per gamma, trained until
error <= {args.target} with success 1.0 (checked every {args.eval_freq:,} steps) or
{args.budget:,} env steps. "ours, best" is the best network of the size, as the paper's
tables report; "steps" is when it stopped.

{body}

Largest best-of-gammas error over all twelve grids: **{worst_best:.4f}** (target <= {args.target};
the paper's range was 0.077-0.19; the optimum is 0).
"""
    )
    print(f"wrote {args.output.relative_to(ROOT) if args.output.is_relative_to(ROOT) else args.output}")


if __name__ == "__main__":
    main()
