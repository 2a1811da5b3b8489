"""Pictures of whole MAC runs on robots of either simulator (``scripts/draw_run_pictures.py``): one run's camera
frames as a strip (:func:`sb3_mac.plotting.frame_strip`) and as a GIF (imageio), and the top-down paths of every
run (:func:`sb3_mac.plotting.plot_trajectories`), with a short page that names what each picture shows.

The units are trained on the grid envs as ``python -m sb3_mac.drive`` trains them (the same cache layout, so a
drive run's units are reused) and drive every robot with no retraining; the robots come from
:func:`sb3_mac.experiments.simulators.make_robot`, so on a MuJoCo profile the frames are MuJoCo's own renders.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

#: Frames a :class:`FrameKeeper` holds at most (evenly spaced over the run; the last one always).
MAX_KEPT_FRAMES = 120
#: Frames in the strip.
STRIP_FRAMES = 6
#: The GIF's frames at most, its frame rate and its images' widest width (px; reduced by a whole factor).
GIF_FRAMES = 60
GIF_FPS = 8
GIF_MAX_WIDTH = 240


class FrameKeeper:
    """Wraps a robot and keeps the camera frames the controller reads, evenly spaced: every ``stride``-th frame,
    the stride doubled (and every second frame kept dropped) whenever more than ``cap`` are held, and always the
    last one. Everything else is the robot's.

    :param robot: the robot.
    :param cap: the most frames held (>= 2).
    """

    def __init__(self, robot: Any, cap: int = MAX_KEPT_FRAMES) -> None:
        if isinstance(cap, bool) or not isinstance(cap, int) or cap < 2:
            raise ValueError(f"cap must be an integer >= 2 (frames), got {cap!r}")
        self._robot, self._cap, self._stride = robot, cap, 1
        #: ``(index, frame)`` of the kept frames, in order (index: the frame's number in the run, from 0).
        self.kept: list[tuple[int, np.ndarray]] = []
        self.last: tuple[int, np.ndarray] | None = None
        self.count = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._robot, name)

    def read_image(self) -> np.ndarray:
        frame = self._robot.read_image()
        index, self.count = self.count, self.count + 1
        self.last = (index, frame)
        if index % self._stride == 0:
            self.kept.append((index, frame))
            if len(self.kept) > self._cap:
                self.kept, self._stride = self.kept[::2], 2 * self._stride
        return frame

    def frames(self) -> list[tuple[int, np.ndarray]]:
        """The kept frames and the last one, in order."""
        if self.last is None:
            return []
        return self.kept + ([self.last] if not self.kept or self.kept[-1][0] != self.last[0] else [])


@dataclass
class Run:
    """One MAC run, for the pictures.

    :param robot: the profile's name.
    :param bearing: the landmark's start bearing (deg, positive left).
    :param record: the run's :class:`~sb3_mac.mac.MACRecord`.
    :param frames: ``(index, frame)`` of the frames kept (only for the run the frames are drawn from).
    :param frame_count: the frames the controller read.
    :param simulator: where it ran (:func:`sb3_mac.experiments.simulators.robot_label`).
    :param landmark_xy: the landmark's position (world metres; the robot starts at the origin heading along x).
    """

    robot: str
    bearing: float
    record: Any
    frames: list[tuple[int, np.ndarray]] = field(default_factory=list)
    frame_count: int = 0
    simulator: str = ""
    landmark_xy: tuple[float, float] = (math.nan, math.nan)


def train_units(algo: str, options: Any, folder: str | Path, seed: int, grids: tuple) -> dict[str, Any]:
    """The camera and navigation units, trained on the grid envs as ``python -m sb3_mac.drive`` trains them (cached:
    a second call loads them): FosterAC with the class defaults, the paper's settings; navigation units of the
    paper's discount for the paper's protocol, gamma 0.9 with our additions.

    :param algo: the algorithm (a MAC algorithm of :func:`~sb3_mac.experiments.unit_training.mac_algorithms`).
    :param options: the controller's options (:func:`~sb3_mac.mac.options.options_named`).
    :param folder: the unit cache (drive's ``<output>/units``).
    :param seed: the training seed.
    :param grids: ``(camera grid, navigation grid)``.
    """
    from sb3_mac.experiments.unit_training import (
        NAVIGATION_GAMMA,
        PAPER_NAVIGATION_GAMMA,
        mac_unit_training,
        train_unit,
    )

    gamma = NAVIGATION_GAMMA if options.additions else PAPER_NAVIGATION_GAMMA
    units = {}
    for role, grid in zip(("camera", "navigation"), grids):
        settings = mac_unit_training(algo, role, tuple(grid), navigation_gamma=gamma)
        units[role], _ = train_unit(algo, role, tuple(grid), Path(folder), seed=seed, **settings)
    return units


def drive_runs(
    robots: Sequence[str],
    bearings: Sequence[float],
    units: dict[str, Any],
    options: Any,
    seed: int = 0,
    max_steps: int = 3000,
    frames_of: tuple[str, float] | None = None,
) -> list[Run]:
    """One MAC run per robot and bearing, the same two units on every robot, each robot closed after its run.

    :param robots: profiles of either simulator.
    :param bearings: the landmark's start bearings (deg).
    :param units: ``{"camera": unit, "navigation": unit}``.
    :param options: the controller's options.
    :param seed: the robots' and the drawn moves' seed.
    :param max_steps: the tick limit of a run.
    :param frames_of: ``(robot, bearing)`` of the run whose frames are kept (default: the first run).
    """
    from sb3_mac.experiments.simulators import close_robot, make_robot, robot_label
    from sb3_mac.mac import MACController
    from sb3_mac.mac.units import seed_draws

    frames_of = frames_of or (robots[0], bearings[0])
    controller = MACController(units["camera"], units["navigation"], options=options)
    runs = []
    for robot_name in robots:
        for bearing in bearings:
            seed_draws(seed, (units["camera"], units["navigation"]))
            robot = make_robot(robot_name, bearing, seed=seed)
            keeper = FrameKeeper(robot) if (robot_name, bearing) == tuple(frames_of) else None
            try:
                record = controller.run(keeper or robot, max_steps=max_steps)
            finally:
                close_robot(robot)
            x, y, _ = robot.world.landmark.footprint
            runs.append(
                Run(
                    robot_name,
                    float(bearing),
                    record,
                    keeper.frames() if keeper else [],
                    keeper.count if keeper else 0,
                    robot_label(robot_name),
                    (float(x), float(y)),
                )
            )
    return runs


def rotated(record: Any, bearing: float) -> Any:
    """``record`` with its poses rotated by ``-bearing``: every run's landmark straight ahead of its start."""
    from sb3_mac.mac import Trajectory

    c, s = math.cos(math.radians(-bearing)), math.sin(math.radians(-bearing))
    poses = [(c * x - s * y, s * x + c * y, h - bearing) for x, y, h in (p for p in record.trajectory.poses if p)]
    return SimpleNamespace(status=record.status, trajectory=Trajectory(poses=poses))


def gif_frames(frames: Sequence[np.ndarray], count: int = GIF_FRAMES, max_width: int = GIF_MAX_WIDTH) -> list:
    """At most ``count`` of ``frames``, evenly spaced (the last one included), each reduced by a whole factor to at
    most ``max_width`` pixels wide (every k-th pixel: no resampling, the rendered pixels themselves)."""
    if not frames:
        raise ValueError("gif_frames needs at least one frame")
    picks = np.unique(np.linspace(0, len(frames) - 1, min(count, len(frames))).round().astype(int))
    step = max(1, math.ceil(frames[0].shape[1] / max_width))
    return [np.ascontiguousarray(frames[i][::step, ::step]) for i in picks]


def write_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = GIF_FPS) -> Path:
    """A looping GIF of ``frames`` (RGB uint8) at ``fps`` frames per second (imageio)."""
    import imageio.v3 as iio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, np.stack(list(frames)), extension=".gif", duration=1000.0 / fps, loop=0)
    return path


def controller_words(controller: str) -> str:
    """A controller's name in a title: ``"our controller"``, ``"the paper's protocol"``, or ``"controller <name>"``."""
    return {"ours": "our controller", "paper": "the paper's protocol"}.get(controller, f"controller {controller}")


def draw(runs: Sequence[Run], folder: str | Path, controller: str, prefix: str = "run") -> dict[str, Path]:
    """The pictures of ``runs`` in ``folder``: ``<prefix>_frames.png`` (the strip of the run with frames),
    ``<prefix>_trajectories.png`` (every run, each rotated by its start bearing) and ``<prefix>.gif``.

    :param runs: from :func:`drive_runs` (one of them with frames).
    :param folder: where the pictures go.
    :param controller: the controller's name, for the titles.
    :param prefix: the files' prefix.
    :return: ``{"frames": ..., "trajectories": ..., "gif": ...}``.
    """
    from sb3_mac.experiments.simulators import load_robot_profile
    from sb3_mac.mac import LandmarkRecognizer
    from sb3_mac.plotting import frame_strip, plot_trajectories

    folder = Path(folder)
    shown = next((run for run in runs if run.frames), None)
    if shown is None:
        raise ValueError("draw needs a run whose frames were kept (drive_runs' frames_of)")
    robots = list(dict.fromkeys(run.robot for run in runs))
    where = " and ".join(sorted({run.simulator for run in runs}))
    trajectories = plot_trajectories(
        [(f"{run.robot} {run.bearing:+.0f} deg", rotated(run.record, run.bearing)) for run in runs],
        folder / f"{prefix}_trajectories.png",
        f"MAC, {controller_words(controller)}: the same two units on {', '.join(robots)} ({where}); each run rotated "
        "by its start bearing, so the landmark is straight ahead",
        (math.hypot(*shown.landmark_xy), 0.0),
    )
    recognizer = LandmarkRecognizer.from_profile(load_robot_profile(shown.robot))
    picks = np.unique(np.linspace(0, len(shown.frames) - 1, STRIP_FRAMES).round().astype(int))
    strip = [shown.frames[i] for i in picks]
    record = shown.record
    frames = frame_strip(
        [frame for _, frame in strip],
        [(d.x_px, d.y_px) for d in (recognizer.detect(frame) for _, frame in strip)],
        [f"frame {index + 1} of {shown.frame_count}" for index, _ in strip],
        folder / f"{prefix}_frames.png",
        f"{shown.robot} ({shown.simulator}), landmark at {shown.bearing:+.0f} deg, {controller_words(controller)}: "
        f"{record.status} after {record.ticks} ticks, final {record.final_distance_cm:.1f} cm (goal entry "
        f"{record.goal_entry_cm:.1f} cm); x: detected centre, +: image centre",
    )
    gif = write_gif(gif_frames([frame for _, frame in shown.frames]), folder / f"{prefix}.gif")
    return {"frames": frames, "trajectories": trajectories, "gif": gif}


def run_lines(runs: Sequence[Run]) -> list[str]:
    """One markdown table row per run: robot, where it ran, bearing, status, ticks, final and goal-entry distance."""
    from sb3_mac.experiments.formatting import fmt

    lines = [
        "| robot | simulator | bearing | status | ticks | final (cm) | goal entry (cm) |",
        "|---|---|---:|---|---:|---:|---:|",
    ]
    for run in runs:
        r = run.record
        lines.append(
            f"| {run.robot} | {run.simulator} | {run.bearing:+.0f} deg | {r.status} | {r.ticks} | "
            f"{fmt(r.final_distance_cm)} | {fmt(r.goal_entry_cm)} |"
        )
    return lines


def page(
    runs: Sequence[Run],
    paths: dict[str, Path],
    units: dict[str, Any],
    command: str,
    settings: str,
    controller: str,
    seed: int,
    max_steps: int,
) -> str:
    """The page beside the pictures: what made them, every run's outcome, and what each picture shows.

    :param runs: from :func:`drive_runs`.
    :param paths: from :func:`draw` (the pictures lie in ``pictures/`` beside the page).
    :param units: the units (their hashes are printed).
    :param command: the command that made it.
    :param settings: the units' algorithm and grids, in words.
    :param controller: the controller's name.
    :param seed: the runs' seed.
    :param max_steps: the tick limit of a run.
    """
    shown = next(run for run in runs if run.frames)
    robots = list(dict.fromkeys(run.robot for run in runs))
    hashes = ", ".join(f"{role} {unit.mac_hash}" for role, unit in units.items())
    return "\n".join(
        [
            f"# MAC runs on {', '.join(robots)}",
            "",
            f"Generated by `{command}` (do not edit by hand). The same two unit files ({settings}; unit hashes "
            f"{hashes}), trained only on the grid envs, drive every robot with no retraining, with "
            f"{controller_words(controller)} (`{controller}`, `sb3_mac.mac.options`), seed {seed}, at most "
            f"{max_steps} ticks a run. A MuJoCo robot's frames are MuJoCo's own renders (`mac_envs.mujoco_robots`).",
            "",
            *run_lines(runs),
            "",
            "Every run's path, seen from above, rotated by its start bearing so that the landmark is straight ahead "
            "(start: dot; final heading: arrow):",
            "",
            f"![trajectories](pictures/{paths['trajectories'].name})",
            "",
            f"Six of the {shown.frame_count} camera frames of {shown.robot} at {shown.bearing:+.0f} deg, as the "
            "controller saw them (x: the landmark's detected centre, +: the image centre):",
            "",
            f"![frames](pictures/{paths['frames'].name})",
            "",
            f"The same run as a GIF ({GIF_FRAMES} frames at most, evenly spaced, at most {GIF_MAX_WIDTH} px wide):",
            "",
            f"![run](pictures/{paths['gif'].name})",
            "",
        ]
    )
