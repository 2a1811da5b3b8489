"""Pictures of MAC runs on robots of either simulator, by default the MuJoCo robots: a frame strip and a GIF of one
run (the frames MuJoCo rendered) and a top-down plot of every run's path, written under <docs>/pictures/, and a page
<docs>/<name>.md naming what each shows (sb3_mac.experiments.run_pictures).

    python scripts/draw_run_pictures.py                  # docs/pictures/mujoco_run*, docs/mujoco_run.md (a minute)
    python scripts/draw_run_pictures.py --robots peoplebot aibo --name ours_run --docs /tmp/pictures

The units are trained as `python -m sb3_mac.drive` trains them, into --units (default drive's cache,
results/drive/units, so a drive run's units are reused): the same two unit files drive every robot.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from mac_envs.contract import DRIVE_MAX_TICKS
from sb3_mac.experiments import run_pictures
from sb3_mac.experiments.formatting import size_name
from sb3_mac.experiments.simulators import load_robot_profile
from sb3_mac.mac.options import options_named

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", nargs="+", default=["mujoco-peoplebot", "mujoco-minibot"], help="profiles")
    parser.add_argument("--bearings", nargs="+", type=float, default=[-45.0, 0.0, 45.0], help="start bearings (deg)")
    parser.add_argument("--frames-of", nargs=2, metavar=("ROBOT", "BEARING"), default=None,
                        help="the run whose frames the strip and the GIF show (default: the first robot at the last "
                        "bearing)")  # fmt: skip
    parser.add_argument("--controller", default="ours", help="'paper', 'ours' or 'paper+<addition>+...'")
    parser.add_argument("--algo", default="foster_ac")
    parser.add_argument("--camera-grid", type=int, nargs=2, default=(20, 20))
    parser.add_argument("--navigation-grid", type=int, nargs=2, default=(11, 11))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=DRIVE_MAX_TICKS)
    parser.add_argument("--units", default="results/drive/units", help="the unit cache (default: drive's)")
    parser.add_argument("--docs", type=Path, default=ROOT / "docs", help="where <name>.md and pictures/ go")
    parser.add_argument("--name", default="mujoco_run", help="the page's and the pictures' name")
    args = parser.parse_args(argv)
    try:
        options = options_named(args.controller)
        for robot in args.robots:
            load_robot_profile(robot)
        if args.frames_of is None:
            frames_of = (args.robots[0], args.bearings[-1])
        else:
            frames_of = (args.frames_of[0], float(args.frames_of[1]))
            if frames_of not in {(r, b) for r in args.robots for b in args.bearings}:
                raise ValueError(f"--frames-of {args.frames_of}: expected one of --robots and one of --bearings")
        if not all(math.isfinite(b) and -180 <= b <= 180 for b in args.bearings) or args.max_steps < 1:
            raise ValueError(f"--bearings must lie in [-180, 180] deg and --max-steps be >= 1, got {args.bearings}, "
                             f"{args.max_steps}")  # fmt: skip
    except ValueError as error:
        parser.error(str(error))
    units = run_pictures.train_units(
        args.algo, options, args.units, args.seed, (tuple(args.camera_grid), tuple(args.navigation_grid))
    )
    runs = run_pictures.drive_runs(args.robots, args.bearings, units, options, args.seed, args.max_steps, frames_of)
    paths = run_pictures.draw(runs, args.docs / "pictures", args.controller, args.name)
    shown = "".join(f" {'<path>' if a.startswith('/') else a}" for a in (sys.argv[1:] if argv is None else argv))
    command = f"python scripts/draw_run_pictures.py{shown}"  # no machine path in a document
    settings = f"{args.algo}, camera {size_name(args.camera_grid)}, navigation {size_name(args.navigation_grid)}"
    page = run_pictures.page(runs, paths, units, command, settings, args.controller, args.seed, args.max_steps)
    (args.docs / f"{args.name}.md").write_text(page)
    print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
