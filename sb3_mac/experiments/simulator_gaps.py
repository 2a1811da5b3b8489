"""Where our simulator and MuJoCo differ for the same controller, measured on the robots themselves, before any
unit drives them: how far one base action moves the robot and how far it turns it (ours: the commanded step with
the profile's stated noise; MuJoCo: wheels driven through actuators, with inertia and wheel-ground friction), and
how far the recognised landmark centre falls from the landmark's true projection (ours: flat colours; MuJoCo: a
lit and shaded ball, whose shaded side the colour threshold may cut off), at a distance and near the goal, where
the ball can fill the frame of a low camera and MuJoCo's near clipping plane can cut it.

    python scripts/simulator_gaps.py    # docs/simulator_gaps.md, docs/simulator_gaps.png and _near_goal.png

Each robot of a pair has the same motion steps in its profile (:data:`PAIRS`): a difference in the base actions is
the simulator's, not the profile's. Their cameras differ (the MuJoCo minibot's is higher and narrower), so the
near-goal section reads each robot on its own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import FORWARD, PAN_LEFT, PAN_RIGHT, ROTATE_LEFT
from mac_envs.platform import wrap_deg
from sb3_mac.experiments.simulators import close_robot, load_robot_profile, make_robot, robot_label
from sb3_mac.plotting import save_figure

#: Our simulator's robot and its MuJoCo counterpart (the same base steps and camera sizes in both profiles).
PAIRS = (("peoplebot", "mujoco-peoplebot"), ("minibot", "mujoco-minibot"))
#: The landmark's distances (m, pose to centre) and bearings (deg) at which recognition is measured.
RECOGNITION_DISTANCES = (0.8, 1.2, 1.8, 2.5)
RECOGNITION_BEARINGS = (-10.0, 0.0, 10.0)
#: Head-only ticks after the last forward action over which the base's further motion is measured.
COAST_TICKS = 10
#: Near the goal: the robot's front to the landmark (cm), the head off the landmark's centre by these tilts (deg,
#: positive: above it, as a head lagging a closing base is), and the navigation grid whose goal-entry distance is
#: shown beside them.
NEAR_GOAL_FRONT_CM = (1.0, 2.0, 3.0, 4.0, 6.0, 10.0)
NEAR_GOAL_TILT_OFFSETS_DEG = (-3.0, 0.0, 3.0, 6.0)
NEAR_GOAL_GRID = (21, 21)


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
    return wrap_deg(after - before)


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
                out.append({"distance_m": distance, "bearing_deg": bearing, "seed": seed, "found": found.visible,
                            "error_px": _centre_error(found, true)})  # fmt: skip
    return out


def _front_gap_m(profile: Any) -> float:
    """How much farther the landmark's centre is from the robot's pose than from its front (m): the body's own
    offset from its pose to its front, plus the landmark's radius, as the robot measures them."""
    body = make_robot(profile, 0.0, 1.0, 0)
    try:
        return 1.0 - body.distance_cm() / 100.0
    finally:
        close_robot(body)


def _near_goal_views(
    profile: Any, front_cm: float, offsets_deg: Sequence[float], gap_m: float
) -> list[tuple[np.ndarray, Any, float]]:
    """The frames of ``profile``'s robot with the landmark straight ahead and its front ``front_cm`` from it, the
    head at pan 0 and each of ``offsets_deg`` above the tilt that aims at the landmark's centre (clamped to the tilt
    range): per offset ``(image, the landmark centre's true projection, the front's distance as the robot measures
    it)``.

    :param gap_m: :func:`_front_gap_m` of the profile.
    """
    body = make_robot(profile, 0.0, gap_m + front_cm / 100.0, 0)
    try:
        aim = body.read_pan_tilt()[1]
    finally:
        close_robot(body)
    low, high = profile.camera.tilt_range_deg
    views = []
    for offset in offsets_deg:
        tilt = min(max(aim + offset, low), high)
        body = make_robot(profile, 0.0, gap_m + front_cm / 100.0, 0, tilt_deg=tilt)
        try:
            views.append((body.read_image(), body.landmark_pixel(), float(body.distance_cm())))
        finally:
            close_robot(body)
    return views


def _centre_error(found: Any, true: Any) -> float:
    """A detection's centre to the true projection, px; NaN if either is missing. The blob's centre is in pixel
    indices (a pixel's centre at its index); the projection is continuous (pixel j spans [j, j + 1)): both
    simulators' ``landmark_pixel``."""
    if not (found.visible and true):
        return math.nan
    return math.hypot(found.x_px + 0.5 - true[0], found.y_px + 0.5 - true[1])


def near_goal_recognition(
    robot: str,
    fronts_cm: Sequence[float] = NEAR_GOAL_FRONT_CM,
    offsets_deg: Sequence[float] = NEAR_GOAL_TILT_OFFSETS_DEG,
) -> dict[str, Any]:
    """The recognised centre near the goal, where the landmark can fill the frame: the landmark straight ahead,
    the robot's front ``fronts_cm`` from it, the head at pan 0 and the tilt that aims at its centre plus each
    offset (clamped to the tilt range). Per pose: the front distance as the robot measures it, the share of the
    frame's rows the blob spans, whether it touches the frame's edge, and the distance (px) from the true
    projection of the centroid (the paper's centre) and of the circle fit (``circle_fit``, ours).

    :param robot: a profile of either simulator.
    :param fronts_cm: front-to-landmark distances (cm).
    :param offsets_deg: tilt offsets from the aim (deg).
    :return: ``{"goal_entry_cm": ..., "rows": [...]}``, the goal entry for :data:`NEAR_GOAL_GRID`.
    """
    from sb3_mac.mac import LandmarkRecognizer
    from sb3_mac.mac.mappings import NavigationMapping

    profile = load_robot_profile(robot)
    centroid, fitted = LandmarkRecognizer.from_profile(profile), LandmarkRecognizer.from_profile(profile, True)
    gap_m = _front_gap_m(profile)
    body = make_robot(profile, 0.0, 1.0, 0)
    try:
        boundary = NavigationMapping.from_profile(profile, NEAR_GOAL_GRID).goal_tilt_boundary_deg
        goal_entry = float(body.goal_entry_distance_cm(boundary))
    finally:
        close_robot(body)
    rows = []
    for front in fronts_cm:
        for offset, (image, true, measured) in zip(offsets_deg, _near_goal_views(profile, front, offsets_deg, gap_m)):
            plain, circle = centroid.detect(image), fitted.detect(image)
            rows.append({"front_cm": measured, "offset_deg": offset, "found": plain.visible,
                         "rows_share": plain.bbox[3] / image.shape[0] if plain.visible else 0.0,
                         "cropped": plain.cropped, "centroid_px": _centre_error(plain, true),
                         "circle_px": _centre_error(circle, true)})  # fmt: skip
    return {"goal_entry_cm": goal_entry, "rows": rows}


#: The near-goal frame the picture shows: the robot, its front's distance (cm) and the head's tilt above the aim (deg).
NEAR_GOAL_FRAME = ("mujoco-minibot", 2.0, 6.0)
#: The frame that shows MuJoCo's default near clipping plane: the robot, its front's distance (cm), and the
#: distance (m) of a start whose room it stands in (the room, and with it the default plane, grows with the start).
CLIPPED_FRAME = ("mujoco-minibot", 6.0, 2.3)


def near_goal_frame(robot: str, front_cm: float, offset_deg: float) -> dict[str, Any]:
    """One near-goal frame (posed as :func:`near_goal_recognition` poses it) with its three centres, for the
    picture: ``image``, ``true`` (the projection, continuous pixels), ``centroid`` and ``circle`` (pixel
    centres + 0.5)."""
    from sb3_mac.mac import LandmarkRecognizer

    profile = load_robot_profile(robot)
    ((image, true, _),) = _near_goal_views(profile, front_cm, (offset_deg,), _front_gap_m(profile))
    plain = LandmarkRecognizer.from_profile(profile).detect(image)
    circle = LandmarkRecognizer.from_profile(profile, circle_fit=True).detect(image)
    return {"image": image, "true": true, "centroid": (plain.x_px + 0.5, plain.y_px + 0.5),
            "circle": (circle.x_px + 0.5, circle.y_px + 0.5), "robot": robot, "front_cm": front_cm,
            "offset_deg": offset_deg}  # fmt: skip


def clipped_frame(robot: str, front_cm: float, start_m: float) -> dict[str, Any]:
    """The MuJoCo robot's frame with the landmark straight ahead, ``front_cm`` from its front, the head aimed at
    it, in the room of a start ``start_m`` from the landmark, rendered twice: with MuJoCo's default clipping planes
    (``visual/map`` and ``statistic`` left to MuJoCo: 1 % of the room's extent) and with ours
    (:data:`mac_envs.mujoco_robots.mjcf.NEAR_CLIP_M`): ``{"default": image, "ours": image, "default_near_m": ...}``.
    """
    import dataclasses
    import re

    from mac_envs.mujoco_robots import MujocoRobot, Scene, load_mujoco

    mujoco = load_mujoco()
    room = Scene.around(start_m, 0.0)
    gap_m = _front_gap_m(load_robot_profile(robot))
    scene = Scene(dataclasses.replace(room.landmark, x=gap_m + front_cm / 100.0), (), room.room_half_m)
    frames: dict[str, Any] = {}
    for which in ("ours", "default"):
        body = MujocoRobot(robot, scene=scene, seed=0)
        try:
            if which == "default":  # the same model compiled without our clipping: MuJoCo's own planes
                bare = re.sub(r"<map [^>]*/>", "", re.sub(r"<statistic [^>]*/>", "", body.mjcf))
                default = mujoco.MjModel.from_xml_string(bare)
                frames["default_near_m"] = float(default.vis.map.znear * default.stat.extent)
                body.model.vis.map.znear = frames["default_near_m"] / body.model.stat.extent
            frames[which] = body.read_image()
        finally:
            body.close()
    return {**frames, "robot": robot, "front_cm": front_cm, "start_m": start_m}


def near_goal_figure(near: dict[str, dict[str, Any]], frame: dict[str, Any], clipped: dict[str, Any]) -> Any:
    """Three panels: the MuJoCo robot's near-goal frame with MuJoCo's default near clipping plane (a ring) and with
    ours; one near-goal frame with the landmark's true centre, its centroid and its circle fit marked; and each
    robot's centroid and circle-fit errors against the front's distance with the head
    :data:`NEAR_GOAL_TILT_OFFSETS_DEG`'s largest offset above the aim.

    :param near: each robot's :func:`near_goal_recognition`.
    :param frame: :func:`near_goal_frame`.
    :param clipped: :func:`clipped_frame`.
    """
    from matplotlib.figure import Figure

    from sb3_mac.plotting import MARKERS, MUTED_COLOURS, legend_right

    fig = Figure(figsize=(17, 4.6), layout="constrained")
    first, middle, right = fig.subplots(1, 3, width_ratios=(1.6, 1, 1.4))
    height, width = clipped["ours"].shape[:2]
    first.imshow(np.concatenate([clipped["default"], np.full((height, 6, 3), 255, np.uint8), clipped["ours"]], 1))
    first.set_title(
        f"{clipped['robot']}, its front {clipped['front_cm']:g} cm from the ball, head aimed at it",
        loc="left",
        fontsize=10,
    )
    first.set_xticks([width / 2, width * 1.5 + 6])
    first.set_xticklabels(
        [f"near plane {100 * clipped['default_near_m']:.1f} cm (MuJoCo's default)", "near plane 0.5 cm (ours)"]
    )
    first.set_yticks([])
    height, width = frame["image"].shape[:2]
    middle.imshow(frame["image"], extent=(0, width, height, 0))
    for key, marker, colour, label in (
        ("true", "x", "black", "true centre (projection)"),
        ("centroid", "o", "#D55E00", "centroid (the paper's)"),
        ("circle", "+", "#0072B2", "circle fit (ours)"),
    ):
        x, y = frame[key]
        middle.plot([x], [y], linestyle="none", marker=marker, markersize=12, markeredgewidth=2.5,
                    markerfacecolor="none", color=colour, label=label)  # fmt: skip
    middle.set_xlim(0, width)
    middle.set_ylim(height, 0)
    middle.set_title(
        f"front {frame['front_cm']:g} cm, head {frame['offset_deg']:g} deg above the ball", loc="left", fontsize=10
    )
    middle.set_xlabel("column (px)")
    middle.set_ylabel("row (px)")
    middle.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, fontsize=8, frameon=False)
    offset = max(NEAR_GOAL_TILT_OFFSETS_DEG)
    for i, (robot, result) in enumerate(near.items()):
        rows = sorted((r for r in result["rows"] if r["offset_deg"] == offset and r["found"]),
                      key=lambda r: r["front_cm"])  # fmt: skip
        colour, marker = MUTED_COLOURS[i % len(MUTED_COLOURS)], MARKERS[i % len(MARKERS)]
        fronts = [r["front_cm"] for r in rows]
        right.plot(fronts, [r["centroid_px"] for r in rows], color=colour, marker=marker,
                   label=f"{robot} ({robot_label(robot)}): centroid")  # fmt: skip
        right.plot(fronts, [r["circle_px"] for r in rows], color=colour, marker=marker, linestyle="--",
                   markerfacecolor="none", label=f"{robot}: circle fit")  # fmt: skip
    right.set_xlabel("the robot's front to the landmark (cm)")
    right.set_ylabel("recognised centre to true projection (px)")
    right.set_title(f"the head {offset:g} deg above the landmark's centre", loc="left", fontsize=10)
    right.grid(True, alpha=0.3)
    legend_right(right)
    return fig


def _spread(values: np.ndarray, scale: float = 1.0) -> str:
    v = values * scale
    return f"{v.mean():.2f} ± {v.std():.2f} [{v.min():.2f}, {v.max():.2f}]"


def near_goal_lines(near: dict[str, dict[str, Any]], default_near_m: float, picture: str) -> list[str]:
    """The document's section on the recognised centre near the goal (:func:`near_goal_recognition`).

    :param near: each robot's :func:`near_goal_recognition`.
    :param default_near_m: MuJoCo's default near clipping plane in the picture's room (:func:`clipped_frame`).
    :param picture: the near-goal picture's file name.
    """
    fronts = sorted({round(r["front_cm"]) for result in near.values() for r in result["rows"]})
    offsets = ", ".join(f"{o:+g}" for o in NEAR_GOAL_TILT_OFFSETS_DEG)
    lines = [
        "",
        "## Near the goal: a landmark that fills the frame",
        "",
        f"The landmark straight ahead, the robot's front {', '.join(f'{f:g}' for f in fronts)} cm from it, the head at "
        f"pan 0 and {offsets} deg from the tilt that aims at the landmark's centre (positive: above it, as a head "
        "lagging a closing base is). Per distance: the share of the frame's rows the blob spans with the head aimed, "
        "then the largest distance (px) over those tilts from the true projection to the blob's centroid (the "
        "paper's centre) / to the circle fit's centre (`circle_fit`, ours: only a blob that touches the frame's "
        f"edge is fitted). The goal-entry distance is the {NEAR_GOAL_GRID[0]}x{NEAR_GOAL_GRID[1]} navigation "
        "grid's.",
        "",
        "| robot | simulator | goal entry (cm) | " + " | ".join(f"{f:g} cm" for f in fronts) + " |",
        "|---|---|---:|" + "---|" * len(fronts),
    ]
    for robot, result in near.items():
        cells = []
        for front in fronts:
            rows = [r for r in result["rows"] if round(r["front_cm"]) == front and r["found"]]
            if not rows:
                cells.append("-")
                continue
            aimed = [r["rows_share"] for r in rows if r["offset_deg"] == 0.0] or [rows[0]["rows_share"]]
            worst = max(r["centroid_px"] for r in rows), max(r["circle_px"] for r in rows)
            cells.append(f"{aimed[0]:.0%}: {worst[0]:.1f} / {worst[1]:.1f}")
        lines.append(f"| {robot} | {robot_label(robot)} | {result['goal_entry_cm']:.1f} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Two effects at the MuJoCo minibot's goal, where its low camera's narrow lens sees the ball fill most of "
        "the frame: one MuJoCo's, one the robot's.",
        "",
        "- **MuJoCo's near clipping plane.** MuJoCo places it at 1 % of the model's extent, which grows with the "
        f"room: {100 * default_near_m:.1f} cm in the room of a start {CLIPPED_FRAME[2]:g} m from the landmark. A "
        "landmark nearer the lens than that loses its near side and is seen as a ring (picture, left), then as "
        "fragments that recognition takes for the landmark, then not at all: a robot closing in loses the "
        "landmark at its goal and searches. The generated model sets the plane to 0.5 cm "
        "(`mac_envs.mujoco_robots.mjcf.NEAR_CLIP_M`); our simulator has no such plane.",
        "- **The frame's edge.** Where the ball is larger than the frame, any offset of the head cuts it off, and "
        "the centroid of what is left lies toward the frame's middle (the table's first number): with the head "
        "above the ball, the frame's lower edge cuts it and the centroid reads it higher than it is, so a camera "
        "that centres it stops short of the ball's centre (picture, middle). The circle fit reads the centre from "
        "the outline inside the frame (the second number). Our simulator's minibot has a wider lens and its ball "
        "never fills its frame; its errors at 1-2 cm come from its deck hiding the ball's lower part, which the "
        "fit leaves alone.",
        "",
        f"![near the goal: the clipping plane, the cropped ball and the centre's error]({picture})",
    ]
    return lines


def gaps_document(
    motions: Sequence[Motion],
    recognition: dict[str, list[dict]],
    command: str,
    picture: str,
    near: Sequence[str] | None = None,
) -> str:
    """The document: the base actions and the recognition error of every robot, pair by pair.

    :param motions: each robot's :func:`base_motion`.
    :param recognition: each robot's :func:`recognition_errors`.
    :param command: the command that made it.
    :param picture: the picture's file name.
    :param near: the near-goal section's lines (:func:`near_goal_lines`), placed before the reading.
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
    lines += list(near or [])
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
    from matplotlib.figure import Figure

    from sb3_mac.plotting import MARKERS, MUTED_COLOURS, legend_right

    fig = Figure(figsize=(16, 4.2), layout="constrained")
    axes = fig.subplots(1, 3)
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
    near = {robot: near_goal_recognition(robot) for robot in robots}
    clipped = clipped_frame(*CLIPPED_FRAME)
    picture, near_picture = docs / "simulator_gaps.png", docs / "simulator_gaps_near_goal.png"
    save_figure(gaps_figure(motions, recognition), picture)
    save_figure(near_goal_figure(near, near_goal_frame(*NEAR_GOAL_FRAME), clipped), near_picture)
    document = docs / "simulator_gaps.md"
    section = near_goal_lines(near, clipped["default_near_m"], near_picture.name)
    document.write_text(gaps_document(motions, recognition, command, picture.name, section))
    return {"document": document, "picture": picture, "near_goal_picture": near_picture}
