"""Frames per second of the robots' cameras, our own simulator's and MuJoCo's side by side, and their base actions/s.

Each frame is one camera action (cycling tilt up, pan left, tilt down, pan right, so the head really moves) and one
rendered image; the second column adds the MAC layer's landmark recognition per frame. Our simulator's robots
(``mac_envs.robots.SimulatedRobot``) and the MuJoCo robots (``mac_envs.mujoco_robots.MujocoRobot``, with their
profiles' cheap visual settings) are measured in one run; a MuJoCo robot's ratio to ours is at the same image size.
The machine may be shared: every measurement is repeated and reported as median, min and max
(:mod:`sb3_mac.experiments.rendering_benchmark`).

Usage::

    python scripts/benchmark_rendering.py [--frames 500] [--repeats 5] [--robots NAME ...] [--markdown FILE]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mac_envs.mujoco_robots import known_mujoco_profiles
from mac_envs.robots import known_profiles
from sb3_mac.experiments.rendering_benchmark import measure, rendering_document, results_table


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=500, help="frames (and base actions) per measurement")
    parser.add_argument("--repeats", type=int, default=5, help="measurements per robot and kind (default 5)")
    parser.add_argument(
        "--robots", nargs="*", default=None, help="profile names, ours or MuJoCo's (default: every shipped one)"
    )
    parser.add_argument("--markdown", type=Path, default=None, help="also write the document to this file")
    args = parser.parse_args(argv)
    if args.frames < 1 or args.repeats < 1:
        parser.error(f"--frames and --repeats must be >= 1, got {args.frames} and {args.repeats}")
    names = args.robots or [*known_profiles(), *known_mujoco_profiles()]
    print(f"{args.frames} frames x {args.repeats} repeats per robot and kind: {', '.join(names)}")
    try:
        results = measure(names, args.frames, args.repeats, progress=print)
    except ValueError as error:
        parser.error(str(error))
    for line in results_table(results):
        print(line)
    if args.markdown is not None:
        command = "python scripts/benchmark_rendering.py"
        for flag, value, default in (("--frames", args.frames, 500), ("--repeats", args.repeats, 5)):
            if value != default:
                command += f" {flag} {value}"
        if args.robots:
            command += " --robots " + " ".join(args.robots)
        command += f" --markdown {args.markdown}"
        args.markdown.write_text(rendering_document(results, command, args.frames, args.repeats))
        print(f"wrote {args.markdown}")


if __name__ == "__main__":
    main()
