"""Where our simulator and MuJoCo differ for the same controller, measured on the robots themselves, before any
unit drives them: how far one base action moves the robot and how far it turns it (ours: the commanded step with
the profile's stated noise; MuJoCo: wheels driven through actuators, with inertia and wheel-ground friction), and
how far the recognised landmark centre falls from the landmark's true projection (ours: flat colours; MuJoCo: a
lit and shaded ball, whose shaded side the colour threshold may cut off).

    python scripts/simulator_gaps.py    # docs/simulator_gaps.md and docs/simulator_gaps.png

Each robot of a pair has the same motion steps in its profile (:data:`PAIRS`): a difference in the tables is the
simulator's, not the profile's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import FORWARD, PAN_LEFT, PAN_RIGHT, ROTATE_LEFT
from sb3_mac.experiments.simulators import close_robot, load_robot_profile, make_robot, robot_label

#: Our simulator's robot and its MuJoCo counterpart (the same base steps and camera sizes in both profiles).
PAIRS = (("peoplebot", "mujoco-peoplebot"), ("minibot", "mujoco-minibot"))
#: The landmark's distances (m, pose to centre) and bearings (deg) at which recognition is measured.
RECOGNITION_DISTANCES = (0.8, 1.2, 1.8, 2.5)
RECOGNITION_BEARINGS = (-10.0, 0.0, 10.0)
#: Head-only ticks after the last forward action over which the base's further motion is measured.
COAST_TICKS = 10


@dataclass(frozen=True)
class Motion:
    """One robot's base actions: per action, the displacement along its heading (m) and the heading change (deg).

    :param robot: the profile.
    :param forward_m: each forward action's displacement along the heading before it, ``(seeds, actions)``: the
        first column is the first action from rest.
    :param rotate_deg: each rotate-left action's heading change, ``(seeds, actions)``.
    :param step_m: the profile's commanded step.
    :param rotate_step_deg: the profile's commanded rotation.
    :param coast_m: how far the base moves on along its heading after the last forward action, while only the head
        acts (:data:`COAST_TICKS` ticks, pan left and back), ``(seeds,)``: what a controller that stops the base
        when the goal is seen does not command.
    """

    robot: str
    forward_m: np.ndarray
    rotate_deg: np.ndarray
    step_m: float
    rotate_step_deg: float
    coast_m: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _heading_change(before: float, after: float) -> float:
    return (after - before + 180.0) % 360.0 - 180.0


def base_motion(robot: str, seeds: Sequence[int] = range(8), actions: int = 10) -> Motion:
    """``actions`` forward actions and ``actions`` rotate-left actions from each seed's start (the landmark 4 m
    ahead, out of the way), each measured on the robot's own ground-truth pose.

    :param robot: a profile of either simulator.
    :param seeds: the robots' noise seeds.
    :param actions: actions of each kind per seed, >= 1.
    """
    if isinstance(actions, bool) or not isinstance(actions, int) or actions < 1:
        raise ValueError(f"actions must be a positive number of actions, got {actions!r}")
    profile = load_robot_profile(robot)
    forward, rotate, coast = [], [], []
    for seed in seeds:
        for action, runs in ((FORWARD, forward), (ROTATE_LEFT, rotate)):
            body, out = make_robot(profile, 0.0, 4.0, seed), []
            runs.append(out)
            try:
                for _ in range(actions):
                    x0, y0, h0 = body.pose
                    body.command_base(action)
                    x1, y1, h1 = body.pose
                    if action == FORWARD:
                        out.append(_along(h0, x1 - x0, y1 - y0))
                    else:
                        out.append(_heading_change(h0, h1))
                if action == FORWARD:  # the base stops being commanded; the head goes on (left, back, ...)
                    x0, y0, h0 = body.pose
                    for tick in range(COAST_TICKS):
                        body.command_pan_tilt(PAN_LEFT if tick % 2 == 0 else PAN_RIGHT)
                    x1, y1, _ = body.pose
                    coast.append(_along(h0, x1 - x0, y1 - y0))
            finally:
                close_robot(body)
    base = profile.base
    return Motion(robot, np.array(forward), np.array(rotate), base.step_m, base.rotate_step_deg, np.array(coast))


def _along(heading_deg: float, dx: float, dy: float) -> float:
    """A displacement's component along a heading (m)."""
    h = math.radians(heading_deg)
    return dx * math.cos(h) + dy * math.sin(h)


def recognition_errors(
    robot: str,
    distances: Sequence[float] = RECOGNITION_DISTANCES,
    bearings: Sequence[float] = RECOGNITION_BEARINGS,
    seeds: Sequence[int] = range(3),
) -> list[dict[str, Any]]:
    """The recognised landmark centre against the landmark centre's true projection, for the head at pan 0 and the
    tilt that aims at the landmark: per start ``(distance, bearing, seed)``, whether the landmark was found and the
    distance (px) between the two centres.

    :param robot: a profile of either simulator.
    :param distances: pose-to-landmark-centre distances (m).
    :param bearings: landmark bearings (deg).
    :param seeds: the robots' noise seeds.
    """
    from sb3_mac.mac import LandmarkRecognizer

    profile = load_robot_profile(robot)
    recognizer = LandmarkRecognizer.from_profile(profile)
    out = []
    for distance in distances:
        for bearing in bearings:
            for seed in seeds:
                body = make_robot(profile, bearing, distance, seed)
                try:
                    found = recognizer.detect(body.read_image())
                    true = body.landmark_pixel()
                finally:
                    close_robot(body)
                # The blob's centroid is in pixel indices (a pixel's centre at its index); the projection is
                # continuous (pixel j spans [j, j + 1)): both simulators' landmark_pixel.
                error = (
                    math.hypot(found.x_px + 0.5 - true[0], found.y_px + 0.5 - true[1])
                    if found.visible and true
                    else math.nan
                )
                out.append({"distance_m": distance, "bearing_deg": bearing, "seed": seed, "found": found.visible,
                            "error_px": error})  # fmt: skip
    return out


def _spread(values: np.ndarray, scale: float = 1.0) -> str:
    v = values * scale
    return f"{v.mean():.2f} ± {v.std():.2f} [{v.min():.2f}, {v.max():.2f}]"


def gaps_document(motions: Sequence[Motion], recognition: dict[str, list[dict]], command: str, picture: str) -> str:
    """The document: the base actions and the recognition error of every robot, pair by pair.

    :param motions: each robot's :func:`base_motion`.
    :param recognition: each robot's :func:`recognition_errors`.
    :param command: the command that made it.
    :param picture: the picture's file name.
    """
    lines = [
        "# Where the two simulators differ, for the same controller",
        "",
        f"Generated by `{command}`; do not edit. Measured on the robots before any unit drives them "
        "(`sb3_mac.experiments.simulator_gaps`); each pair has the same base steps in its two profiles.",
        "",
        "## One base action",
        "",
        "Every action of ten in a row from rest, 8 noise seeds (mean ± sd [min, max]); the first action from rest "
        "on its own, as a share of what was commanded: where MuJoCo's actuators and the base's inertia show.",
        "",
        "| robot | simulator | commanded step (cm) | forward action: displacement (cm) | first from rest | "
        f"after the last, {COAST_TICKS} head-only ticks: it rolls on (cm) | "
        "commanded turn (deg) | rotate action: heading change (deg) | first from rest |",
        "|---|---|---:|---|---:|---|---:|---|---:|",
    ]
    for m in motions:
        first_forward, first_rotate = first_action_share(m)
        lines.append(
            f"| {m.robot} | {robot_label(m.robot)} | {100 * m.step_m:.1f} | {_spread(m.forward_m, 100)} | "
            f"{first_forward:.0%} | {_spread(m.coast_m, 100)} | {m.rotate_step_deg:.1f} | {_spread(m.rotate_deg)} "
            f"| {first_rotate:.0%} |"
        )
    lines += [
        "",
        "## The recognised landmark centre",
        "",
        "The distance between the centre the colour threshold finds and the landmark centre's true projection, "
        f"with the head at pan 0 and aimed at the landmark, at {', '.join(f'{d:g}' for d in RECOGNITION_DISTANCES)} m "
        f"and bearings {', '.join(f'{b:+g}' for b in RECOGNITION_BEARINGS)} deg, 3 noise seeds each.",
        "",
        "| robot | simulator | found | centre error (px): median | 90th percentile | max |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for robot, rows in recognition.items():
        errors = np.array([r["error_px"] for r in rows if r["found"]])
        found = f"{len(errors)}/{len(rows)}"
        if len(errors):
            q = np.percentile(errors, [50, 90, 100])
            lines.append(f"| {robot} | {robot_label(robot)} | {found} | {q[0]:.1f} | {q[1]:.1f} | {q[2]:.1f} |")
        else:
            lines.append(f"| {robot} | {robot_label(robot)} | {found} | - | - | - |")
    lines += ["", "## Reading", ""]
    by_robot = {m.robot: m for m in motions}
    for ours, theirs in PAIRS:
        if ours not in by_robot or theirs not in by_robot:
            continue
        (f_ours, r_ours), (f_mj, r_mj) = first_action_share(by_robot[ours]), first_action_share(by_robot[theirs])
        worst = max((r["error_px"] for r in recognition.get(theirs, []) if r["found"]), default=math.nan)
        lines.append(
            f"- {theirs} against {ours}: the first forward action from rest covers {f_mj:.0%} of its step in MuJoCo "
            f"({f_ours:.0%} in ours) and the first turn {r_mj:.0%} ({r_ours:.0%}): the actuators and the base's "
            "inertia lag the first command, the next ones catch up. A controller that stops and starts (a search, "
            "a veto, a centred landmark) moves less per command in MuJoCo. Once no more base actions come, the base "
            f"rolls on by {100 * by_robot[theirs].coast_m.mean():.2f} cm in MuJoCo "
            f"({100 * by_robot[ours].coast_m.mean():.2f} in ours): the step it lagged behind. The recognised centre "
            "is within "
            f"{worst:.1f} px of the true projection: "
            + (
                "the ball's shading moves it by less than a pixel here."
                if worst < 1
                else "the ball's shading moves it off the centre the controller aims at."
            )
        )
    lines += ["", f"![the two simulators' base actions and recognition]({picture})", ""]
    return "\n".join(lines)


def gaps_figure(motions: Sequence[Motion], recognition: dict[str, list[dict]]) -> Any:
    """Three panels: the forward actions' displacements and the rotate actions' heading changes against what was
    commanded (a box per robot), and the recognised centre's error against the landmark's distance.

    :param motions: each robot's :func:`base_motion`.
    :param recognition: each robot's :func:`recognition_errors`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sb3_mac.plotting import MARKERS, MUTED_COLOURS, legend_right

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2), layout="constrained")
    for ax, key, unit, title in (
        (axes[0], "forward", "displacement / commanded step", "forward actions from rest (band: min-max, 8 seeds)"),
        (axes[1], "rotate", "heading change / commanded turn", "rotate actions from rest (band: min-max, 8 seeds)"),
    ):
        for i, m in enumerate(motions):
            values = m.forward_m / m.step_m if key == "forward" else m.rotate_deg / m.rotate_step_deg
            index = np.arange(1, values.shape[1] + 1)
            colour, marker = MUTED_COLOURS[i % len(MUTED_COLOURS)], MARKERS[i % len(MARKERS)]
            ax.plot(
                index, values.mean(axis=0), color=colour, marker=marker, label=f"{m.robot} ({robot_label(m.robot)})"
            )
            ax.fill_between(index, values.min(axis=0), values.max(axis=0), color=colour, alpha=0.15, linewidth=0)
        ax.axhline(1.0, color="black", linestyle=":", linewidth=1, label="as commanded")
        ax.set_xlabel("action since rest")
        ax.set_ylabel(f"{unit} (mean)")
        ax.set_title(title, loc="left", fontsize=10)
        ax.grid(True, alpha=0.3)
    ax = axes[2]
    for i, (robot, rows) in enumerate(recognition.items()):
        found = [r for r in rows if r["found"]]
        ax.plot([r["distance_m"] for r in found], [r["error_px"] for r in found], linestyle="none",
                marker=MARKERS[i % len(MARKERS)], color=MUTED_COLOURS[i % len(MUTED_COLOURS)],
                label=f"{robot} ({robot_label(robot)})", alpha=0.8)  # fmt: skip
    ax.set_xlabel("landmark distance (m, pose to centre)")
    ax.set_ylabel("recognised centre to true projection (px)")
    ax.set_title("recognition", loc="left", fontsize=10)
    ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()  # the same colour and marker per robot in every panel
    legend_right(ax, handles, labels)
    return fig


def first_action_share(motion: Motion) -> tuple[float, float]:
    """The first action from rest as a share of what was commanded (mean over seeds): ``(forward, rotate)``."""
    return float(motion.forward_m[:, 0].mean() / motion.step_m), float(
        motion.rotate_deg[:, 0].mean() / motion.rotate_step_deg
    )


def write_gaps(docs: str | Path, command: str, seeds: Sequence[int] = range(8)) -> dict[str, Path]:
    """Measure every robot of :data:`PAIRS` and write ``simulator_gaps.md`` and ``simulator_gaps.png`` into ``docs``.

    :param docs: the folder.
    :param command: the command line, shown in the document.
    :param seeds: the base actions' noise seeds.
    """
    docs = Path(docs)
    docs.mkdir(parents=True, exist_ok=True)
    robots = [robot for pair in PAIRS for robot in pair]
    motions = [base_motion(robot, seeds) for robot in robots]
    recognition = {robot: recognition_errors(robot) for robot in robots}
    picture = docs / "simulator_gaps.png"
    figure = gaps_figure(motions, recognition)
    figure.savefig(picture, dpi=100)
    document = docs / "simulator_gaps.md"
    document.write_text(gaps_document(motions, recognition, command, picture.name))
    return {"document": document, "picture": picture}
