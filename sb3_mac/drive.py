"""The whole mission in one command: train the two units on the grid envs, then drive simulated robots.

    python -m sb3_mac.drive

trains the camera unit (CameraGrid-v0 20x20) and the navigation unit (NavigationGrid-v0 11x11)
with FosterAC as the robot tests do (``sb3_mac.experiments.unit_training.mac_unit_training``: the class
defaults, the paper's settings; cached: a second run loads them), prints their exhaustive grid
errors, then drives the same two unit files, with no retraining, on the simulated PeopleBot and
Aibo from a few start bearings, the navigation unit's moves drawn from its policy (the paper's
Eq. 6; ``--navigation-moves greedy`` for argmax). It prints each robot's final distance to the
landmark and the units' hashes, and writes a top-down picture of the trajectories.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from mac_envs.contract import DRIVE_MAX_TICKS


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
    parser.add_argument("--algo", default="foster_ac", help="foster_ac, ppo or dqn (zoo configs)")
    parser.add_argument("--camera-grid", type=int, nargs=2, default=(20, 20))
    parser.add_argument("--navigation-grid", type=int, nargs=2, default=(11, 11))
    parser.add_argument(
        "--navigation-moves",
        default="sampled",
        choices=("sampled", "greedy"),
        help="the navigation unit's moves: drawn from its policy (Eq. 6) or greedy",
    )
    parser.add_argument("--coupling", default="concurrent", choices=("concurrent", "threshold"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=DRIVE_MAX_TICKS)
    parser.add_argument("--output", default="results/drive", help="folder for the units and the picture")
    args = parser.parse_args(argv)

    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.experiments.unit_training import train_mac_unit
    from sb3_mac.mac import MACController
    from sb3_mac.mac.units import seed_draws
    from sb3_mac.plotting import plot_trajectories

    profiles = [load_profile(name) for name in args.robots]  # an unknown name lists the known ones
    output = Path(args.output)
    camera, camera_path = train_mac_unit(args.algo, "camera", tuple(args.camera_grid), output / "units", args.seed)
    navigation, navigation_path = train_mac_unit(
        args.algo, "navigation", tuple(args.navigation_grid), output / "units", args.seed
    )
    for name, unit, path in (("camera", camera, camera_path), ("navigation", navigation, navigation_path)):
        print(
            f"{name} unit {'x'.join(map(str, unit.mac_grid))}: exhaustive grid error {unit.mac_grid_error:.3f}, "
            f"unit hash {unit.mac_hash} ({path.name})"
        )
    controller = MACController(
        camera, navigation, coupling=args.coupling, navigation_deterministic=args.navigation_moves == "greedy"
    )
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
