"""The whole mission in one command: train the two units on the grid envs, then drive simulated robots.

    python -m sb3_mac.drive

trains the camera unit (CameraGrid-v0 20x20) and the navigation unit (NavigationGrid-v0 11x11)
with FosterAC as the robot tests do (``sb3_mac.experiments.unit_training.mac_unit_training``: the class
defaults, the paper's settings; cached: a second run loads them), prints their exhaustive grid
errors, then drives the same two unit files, with no retraining, on the simulated PeopleBot and
Aibo from a few start bearings, with the paper's controller (both units' moves drawn from their
policies by Eq. 6, none of our additions; ``--controller ours`` switches every addition on, see
``sb3_mac.mac.options``). It prints each robot's final distance to the
landmark and the units' hashes, and writes a top-down picture of the trajectories.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from mac_envs.contract import DRIVE_MAX_TICKS
from sb3_mac.mac.options import ADDITIONS, options_named


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list:
    """Check every argument (``parser.error``, exit 2, naming the bad one) before any training; return the
    robots' profiles. Sets ``args.camera_grid`` and ``args.navigation_grid`` to checked tuples."""
    from mac_envs import check_grid
    from mac_envs.robots import load_profile
    from sb3_mac.experiments.unit_training import mac_algorithms

    algorithms = mac_algorithms()
    if args.algo not in algorithms:
        parser.error(f"--algo {args.algo!r} is not one of the MAC's algorithms: {', '.join(algorithms)}")
    for name in ("camera_grid", "navigation_grid"):
        try:
            setattr(args, name, check_grid(tuple(getattr(args, name))))
        except ValueError as error:
            parser.error(f"--{name.replace('_', '-')}: {error}")
    bad = [b for b in args.bearings if not (math.isfinite(b) and -180.0 <= b <= 180.0)]
    if bad:
        parser.error(f"--bearings must be angles in [-180, 180] deg, got {', '.join(f'{b:g}' for b in bad)}")
    if args.max_steps < 1:
        parser.error(f"--max-steps must be a number of ticks >= 1, got {args.max_steps}")
    try:
        args.options = options_named(args.controller)
    except ValueError as error:
        parser.error(f"--controller: {error}")
    if not 0 <= args.seed < 2**32:
        parser.error(f"--seed must be an integer >= 0 (and < 2**32), got {args.seed}")
    try:
        return [load_profile(name) for name in args.robots]  # an unknown name lists the known ones
    except (OSError, ValueError) as error:
        parser.error(f"--robots: {error}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sb3_mac.drive", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--robots", nargs="+", default=["peoplebot", "aibo"], help="profile names or YAML paths")
    parser.add_argument(
        "--bearings",
        nargs="+",
        type=float,
        default=[-45.0, 0.0, 45.0],
        help="the landmark's start bearings (deg, positive = left)",
    )
    parser.add_argument(
        "--algo", default="foster_ac", help="foster_ac (the paper's settings), or ppo, a2c, dqn (our zoo configs)"
    )
    parser.add_argument("--camera-grid", type=int, nargs=2, default=(20, 20))
    parser.add_argument("--navigation-grid", type=int, nargs=2, default=(11, 11))
    parser.add_argument(
        "--controller",
        default="paper",
        help="the controller's options: 'paper' (the paper's protocol), 'ours' (every addition of ours), or "
        "'paper+<addition>+...' with additions from " + ", ".join(ADDITIONS),
    )
    parser.add_argument("--coupling", default="concurrent", choices=("concurrent", "threshold"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=DRIVE_MAX_TICKS)
    parser.add_argument("--output", default="results/drive", help="folder for the units and the picture")
    args = parser.parse_args(argv)
    profiles = check_arguments(parser, args)  # every argument, before any training

    from mac_envs.robots import SimulatedRobot
    from sb3_mac.experiments.formatting import size_name
    from sb3_mac.experiments.unit_training import (
        NAVIGATION_GAMMA,
        PAPER_NAVIGATION_GAMMA,
        mac_unit_training,
        train_mac_unit,
        train_unit,
    )
    from sb3_mac.mac import MACController
    from sb3_mac.mac.units import UnitMismatch, seed_draws
    from sb3_mac.plotting import plot_trajectories

    output = Path(args.output)
    try:
        camera, camera_path = train_mac_unit(args.algo, "camera", args.camera_grid, output / "units", args.seed)
        # the paper's protocol drives units of the paper's discount; ours, gamma-0.9 units (an addition of ours)
        gamma = NAVIGATION_GAMMA if args.options.additions else PAPER_NAVIGATION_GAMMA
        settings = mac_unit_training(args.algo, "navigation", args.navigation_grid, navigation_gamma=gamma)
        navigation, navigation_path = train_unit(
            args.algo, "navigation", args.navigation_grid, output / "units", seed=args.seed, **settings
        )
    except UnitMismatch as error:  # a cached unit file that is not the unit asked for
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 1
    for name, unit, path in (("camera", camera, camera_path), ("navigation", navigation, navigation_path)):
        print(
            f"{name} unit {size_name(unit.mac_grid)}: exhaustive grid error {unit.mac_grid_error:.3f}, "
            f"unit hash {unit.mac_hash} ({path.name})"
        )
    controller = MACController(camera, navigation, coupling=args.coupling, options=args.options)
    runs = []
    for profile in profiles:
        for bearing in args.bearings:
            seed_draws(args.seed, (camera, navigation))  # the drawn moves' generators, DQN's included
            robot = SimulatedRobot(profile, landmark_bearing_deg=bearing, seed=args.seed)
            record = controller.run(robot, max_steps=args.max_steps)
            runs.append((f"{profile.name} {bearing:+.0f} deg", record))
            print(
                f"{profile.name:>10} landmark at {bearing:+6.1f} deg: {record.status:>10}, final distance "
                f"{record.final_distance_cm:6.1f} cm (goal entry {record.goal_entry_cm:4.1f} cm), {record.ticks} ticks"
            )
    picture = plot_trajectories(
        runs,
        output / "trajectories.png",
        f"MAC: the same units on {', '.join(p.name for p in profiles)} (robot frame at start)",
    )
    print(f"trajectories: {picture}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
