"""The whole mission in one command: train the two units on the grid envs, then drive simulated robots.

    python -m sb3_mac.drive
    python -m sb3_mac.drive --robots mujoco-peoplebot mujoco-minibot    # the same units on robots in MuJoCo

trains the camera unit (CameraGrid-v0 20x20) and the navigation unit (NavigationGrid-v0 11x11)
with FosterAC as the robot tests do (``sb3_mac.experiments.unit_training.mac_unit_training``: the class
defaults, the paper's settings; cached: a second run loads them), prints their exhaustive grid
errors, then drives the same two unit files, with no retraining, on the simulated PeopleBot and
Aibo (``--robots``: any of our simulator's profiles, or MuJoCo's, ``mujoco-peoplebot`` and ``mujoco-minibot``,
robots simulated in MuJoCo by ``mac_envs.mujoco_robots``; a profile file's path of either kind) from a few start
bearings, with the paper's controller (both units' moves drawn from their policies by Eq. 6, none of our
additions; ``--controller ours`` switches every addition on, see ``sb3_mac.mac.options``), and writes a top-down
picture of the trajectories.

It prints a short header (the units, their exhaustive grid errors and unit hashes, the controller and
the robots), one line per run (robot, the landmark's start bearing, status, the final distance from
the robot's front to the landmark, the robot's goal-entry distance, ticks, the robot's seconds and the
wall-clock seconds) and a summary line; while a unit trains, a progress bar on stderr when stderr is a
terminal. The goal-entry distance is where the centred landmark first maps into the navigation
unit's goal node (from the robot's geometry): a run that reached its goal ends near it. A unit's hash
is of its role, grid and weights (``sb3_mac.mac.units.unit_hash``): the same seed gives the same hash.
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from mac_envs.contract import DRIVE_MAX_TICKS
from sb3_mac.mac.options import ADDITIONS, options_named

#: The output's widest line (characters).
WIDTH = 100
#: What a run's status means (:class:`sb3_mac.mac.MACRecord`).
STATUS_MEANINGS = {
    "reached": "the landmark's direction in the goal node",
    "contact": "the base bumped into the landmark",
    "not_found": "the landmark never seen",
    "lost": "lost, not found again",
    "step_limit": "out of ticks",
}
#: The run table's columns: (heading, width); a run's line is :func:`run_line`.
COLUMNS = (
    ("robot", 10),
    ("bearing", 8),
    ("status", 10),
    ("final cm", 9),
    ("goal entry cm", 14),
    ("ticks", 6),
    ("robot s", 8),
    ("wall s", 7),
)


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list:
    """Check every argument (``parser.error``, exit 2, naming the bad one) before any training; return the
    robots' profiles. Sets ``args.camera_grid`` and ``args.navigation_grid`` to checked tuples."""
    from mac_envs import check_grid
    from sb3_mac.experiments.simulators import load_robot_profile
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
        return [load_robot_profile(name) for name in args.robots]  # either simulator's; an unknown name lists both
    except (OSError, ValueError) as error:
        parser.error(f"--robots: {error}")


def wrapped(text: str, indent: str = "  ") -> list[str]:
    """``text`` as lines of at most :data:`WIDTH` characters, the later ones indented by ``indent``."""
    return textwrap.wrap(text, WIDTH, subsequent_indent=indent, break_on_hyphens=False)


def unit_line(role: str, env_id: str, unit: Any) -> str:
    """A unit's header line: its role, env and grid, exhaustive grid error and unit hash (once)."""
    from sb3_mac.experiments.formatting import size_name

    where = f"{env_id} {size_name(unit.mac_grid)}"
    return f"  {role:<12}{where:<25}exhaustive grid error {unit.mac_grid_error:.3f}   unit hash {unit.mac_hash}"


def header_lines(
    args: argparse.Namespace, profiles: Sequence[Any], units: Mapping[str, Any], folder: Path, config: str
) -> list[str]:
    """The output's header: the units (hashes once), the controller, the robots and what the columns mean.

    :param args: the checked arguments.
    :param profiles: the robots' profiles.
    :param units: role -> its unit (``mac_grid``, ``mac_grid_error``, ``mac_hash``).
    :param folder: the units' cache.
    :param config: where the units' hyperparameters came from (``"defaults"``: the class defaults).
    """
    from mac_envs.contract import ENV_IDS

    settings = "the class defaults" if config == "defaults" else "our zoo config"
    if args.algo == "foster_ac" and config == "defaults":
        settings += " (the paper's settings)"
    bearings = ", ".join(f"{b:+.0f}" for b in args.bearings)
    robots = ", ".join(f"{p.name} ({p.base.tick_s:g} s a tick)" for p in profiles)
    lines = wrapped(f"units: {args.algo}, {settings}, cached in {folder}")
    lines += [unit_line(role, ENV_IDS[role], unit) for role, unit in units.items()]
    lines += wrapped(
        f"controller: {args.controller}, coupling {args.coupling}; a run: at most {args.max_steps} ticks of one "
        "camera + one base command"
    )
    lines += wrapped(f"robots: {robots}; landmark bearings {bearings} deg (+: left)")
    lines += wrapped("final cm: the robot's front to the landmark at the end of the run")
    lines += wrapped("goal entry cm: the goal-entry distance, where the centred landmark enters the goal node")
    lines.append("  ".join(f"{name:>{width}}" if i > 2 else f"{name:<{width}}" for i, (name, width) in
                           enumerate(COLUMNS)).rstrip())  # fmt: skip
    return lines


def run_line(robot: str, bearing: float, record: Any, tick_s: float, seconds: float) -> str:
    """One run's line (at most :data:`WIDTH` characters), under :func:`header_lines`' column headings.

    :param robot: the robot's name.
    :param bearing: the landmark's start bearing, deg.
    :param record: the run's :class:`~sb3_mac.mac.MACRecord`.
    :param tick_s: the robot's seconds per tick.
    :param seconds: the run's wall-clock seconds.
    """
    from sb3_mac.experiments.formatting import fmt

    cells = (
        robot[:10],
        f"{bearing:+.0f} deg",
        record.status,
        fmt(record.final_distance_cm),
        fmt(record.goal_entry_cm),
        f"{record.ticks}",
        f"{record.ticks * tick_s:.1f}",
        f"{seconds:.1f}",
    )
    return "  ".join(f"{c:>{w}}" if i > 2 else f"{c:<{w}}" for i, (c, (_, w)) in enumerate(zip(cells, COLUMNS)))


def summary_lines(records: Sequence[Any], seconds: float) -> list[str]:
    """The summary: how many runs reached their goal (and ended within 2 cm of the goal-entry distance), the
    statuses and their meanings, the wall-clock time.

    :param records: every run's :class:`~sb3_mac.mac.MACRecord`.
    :param seconds: the runs' wall-clock seconds.
    """
    from sb3_mac.experiments.trial_outcomes import WITHIN_CM, on_target, reaches

    rows = [
        {"status": r.status, "final_distance_cm": r.final_distance_cm, "goal_entry_cm": r.goal_entry_cm}
        for r in records
    ]
    statuses = sorted({r.status for r in records}, key=list(STATUS_MEANINGS).index)
    by_status = ", ".join(f"{sum(r.status == s for r in records)} {s}" for s in statuses)
    meanings = "; ".join(f"{s} = {STATUS_MEANINGS[s]}" for s in statuses)
    lines = wrapped(f"summary: {len(rows)} runs in {seconds:.1f} s: {by_status}")
    lines += wrapped(
        f"  goal reached in {sum(map(reaches, rows))}/{len(rows)}; ended within {WITHIN_CM:g} cm of the goal-entry "
        f"distance in {sum(on_target(row) for row in rows)}/{len(rows)}"
    )
    return lines + wrapped(f"status: {meanings}")


def progress_bar(role: str, grid: tuple[int, int], steps: int, stream: TextIO) -> tuple[Any, Callable[[int], None]]:
    """A tqdm bar for a unit's training on ``stream``, shown only when ``stream`` is a terminal, and its hook.

    :param role: the unit's role.
    :param grid: its grid.
    :param steps: its step budget (the bar's end; a unit trained until solved stops before it).
    :param stream: where the bar goes (taken before training redirects the process's output to the run's log).
    :return: ``(bar, hook)``: ``hook(env steps so far)`` moves the bar (:func:`train_unit`'s ``progress``).
    """
    from tqdm import tqdm

    from sb3_mac.experiments.formatting import size_name

    shown = bool(getattr(stream, "isatty", lambda: False)())
    bar = tqdm(
        total=steps,
        desc=f"training the {role} unit {size_name(grid)}",
        unit="step",
        unit_scale=True,
        file=stream,
        leave=False,
        disable=not shown,
        dynamic_ncols=True,
    )

    def hook(done: int) -> None:
        bar.update(max(0, min(done, steps) - bar.n))

    return bar, hook


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sb3_mac.drive", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--robots",
        nargs="+",
        default=["peoplebot", "aibo"],
        help="profile names or YAML paths: our simulator's (peoplebot, aibo, minibot) or MuJoCo's (mujoco-peoplebot, "
        "mujoco-minibot)",
    )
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

    from sb3_mac.experiments.simulators import close_robot, make_robot
    from sb3_mac.experiments.unit_training import (
        NAVIGATION_GAMMA,
        PAPER_NAVIGATION_GAMMA,
        mac_unit_training,
        train_unit,
        zoo_hyperparameters,
    )
    from sb3_mac.mac import MACController
    from sb3_mac.mac.units import UnitMismatch, seed_draws
    from sb3_mac.plotting import plot_trajectories

    output = Path(args.output)
    # the paper's protocol drives units of the paper's discount; ours, gamma-0.9 units (an addition of ours)
    gamma = NAVIGATION_GAMMA if args.options.additions else PAPER_NAVIGATION_GAMMA
    units: dict[str, Any] = {}
    stream = sys.stderr  # the bars' stream: training sends the process's own output to the run's log
    for role, grid in (("camera", args.camera_grid), ("navigation", args.navigation_grid)):
        settings = mac_unit_training(args.algo, role, grid, navigation_gamma=gamma)
        steps = settings.get("n_timesteps") or zoo_hyperparameters(args.algo, role)["n_timesteps"]
        bar, hook = progress_bar(role, grid, int(steps), stream)
        try:
            units[role], _ = train_unit(
                args.algo, role, grid, output / "units", seed=args.seed, progress=hook, **settings
            )
        except UnitMismatch as error:  # a cached unit file that is not the unit asked for
            print(f"{parser.prog}: error: {error}", file=sys.stderr)
            return 1
        finally:
            bar.close()
    for line in header_lines(args, profiles, units, output / "units", settings.get("config", "zoo")):
        print(line)
    controller = MACController(units["camera"], units["navigation"], coupling=args.coupling, options=args.options)
    runs, started = [], time.perf_counter()
    for profile in profiles:
        for bearing in args.bearings:
            seed_draws(args.seed, (units["camera"], units["navigation"]))  # the drawn moves' generators, DQN's too
            robot = make_robot(profile, bearing, seed=args.seed)  # ours, or a MuJoCo robot for a MuJoCo profile
            begun = time.perf_counter()
            try:
                record = controller.run(robot, max_steps=args.max_steps)
            finally:
                close_robot(robot)  # a MuJoCo robot's renderer
            runs.append((f"{profile.name} {bearing:+.0f} deg", record))
            print(run_line(profile.name, bearing, record, profile.base.tick_s, time.perf_counter() - begun))
    for line in summary_lines([record for _, record in runs], time.perf_counter() - started):
        print(line)
    picture = plot_trajectories(
        runs,
        output / "trajectories.png",
        f"MAC: the same units on {', '.join(p.name for p in profiles)} (robot frame at start)",
    )
    print(f"trajectories: {picture}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
