"""The robot tests' report: robot_tests.md (units, (a) camera test, (b) full MAC test, (c) coupling and the
hand-coded baseline, (d) fine-tuning, (e) other learners) and its pictures, from the trial rows
(:meth:`sb3_mac.experiments.robot_trials.TrialResult.row`).

A measurement a robot could not make (no ground truth: final distance, goal-entry distance) is None in a row and printed
``n/a`` (:func:`sb3_mac.experiments.formatting.fmt`); it never enters a count as a number.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mac.experiments import paper
from sb3_mac.experiments.formatting import NOT_AVAILABLE, fmt, mean, size_name, yes
from sb3_mac.experiments.learners import algo_is_foster_ac
from sb3_mac.experiments.robot_test_plan import (
    COMPARISON_SEEDS,
    FINE_TUNE_GRID,
    OTHER_CAMERA_GRID,
    OTHER_NAVIGATION_GRID,
    PICTURE_SELECTION,
    RobotTestPlan,
)
from sb3_mac.experiments.robot_trials import SELECTIONS, Unit, camera_budget, controller_for, excess, load_unit
from sb3_mac.experiments.unit_training import NAVIGATION_GAMMA
from sb3_mac.mac.units import seed_draws

#: The paper's S. error (px) per camera size: Table 8 (PeopleBot) and Table 11 (Aibo).
PAPER_S_ERROR = {
    robot: {grid: float(value) for grid, value in table["s_error"].items()}
    for robot, table in paper.CAMERA_SUMMARY.items()
}
#: The paper's final distances (cm) as printed, camera 5x5 and 20x20 columns: Table 13 (PeopleBot), Table 14 (Aibo).
PAPER_MAC = {
    robot: {n: (table["cm"][n, (5, 5)], table["cm"][n, (20, 20)]) for n in paper.NAVIGATION_SIZES}
    for robot, table in paper.MAC_TABLES.items()
}


def _within(rows: Sequence[dict], cm: float = 2.0) -> int:
    return sum(e is not None and e <= cm for e in map(excess, rows))


def _worst(values) -> float | None:
    values = list(values)
    kept = [v for v in values if v is not None]
    if values and not kept:
        return None
    return max(kept, default=math.nan)


def pixel_floors(robots: Sequence[str], camera_sizes: Sequence[tuple[int, int]]) -> dict:
    """The pixel floor per robot and camera grid: the mean error at which an ideal camera unit stops.

    :param robots: the robot profiles.
    :param camera_sizes: the camera grids.
    :return: ``{(robot, grid): px}``.
    """
    from mac_envs.robots import load_profile
    from sb3_mac.mac import CameraMapping
    from sb3_mac.mac.floors import pixel_floor

    floors = {}
    for robot in robots:
        profile = load_profile(robot)
        for grid in camera_sizes:
            mapping = CameraMapping.from_profile(profile, grid)
            shift = (profile.camera.pixels_per_pan_step, profile.camera.pixels_per_tilt_step)
            floors[robot, grid] = pixel_floor(mapping, shift)
    return floors


def _run_name(path) -> str:
    """The runner's run folder holding a unit file (its name says the algorithm, env, grid and seed)."""
    for parent in Path(path).parents:
        if (parent / "spec.json").is_file():
            return parent.name
    return Path(path).name


def _not_reached(trials: Sequence[dict]) -> str:
    """How the runs that did not reach the landmark ended (`` step_limit 2, not_found 1``), or nothing."""
    ends = Counter(r["status"] for r in trials if r["status"] != "reached")
    return "".join(f" {status} {n}" for status, n in sorted(ends.items()))


def picture_label(robot: str) -> str:
    """A robot's name in picture file names: a shipped profile's name, or a profile file's stem (no path)."""
    return Path(robot).stem if robot.endswith((".yml", ".yaml")) or "/" in robot or "\\" in robot else robot


def _camera_key(robot, camera_grid, navigation_grid, angle) -> tuple:
    """The report's grouping key of a camera-test trial (greedy camera unit)."""
    return "camera", robot, camera_grid, navigation_grid, angle, "greedy"


def write_report(
    docs: str | Path,
    plan: RobotTestPlan,
    rows: Sequence[dict],
    units: dict[Any, Unit],
    errors: dict[Any, tuple] | None = None,
    command: Sequence[str] = (),
) -> dict[str, str]:
    """Write robot_tests.md (robot_tests_quick.md for the quick set) into ``docs``.

    :param docs: the folder the document goes into (created if missing).
    :param plan: the plan the rows come from.
    :param rows: the finished trials' rows (:meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`).
    :param units: the units by ``(role, grid)`` (other learners' by ``("<role> (<algo>)", grid)``).
    :param errors: per unit key: ``(exhaustive grid error, backward share or None, drawn-move error)``.
    :param command: the command's arguments, shown in the document (absolute paths left out).
    :return: ``{"text": the document, "summary": one line per table}``.
    """
    from mac_envs.robots import load_profile
    from sb3_mac.experiments.unit_training import (
        CAMERA_BUDGET,
        CAMERA_EVAL_FREQ,
        NAVIGATION_MIN_STEPS,
        NAVIGATION_STEPS_PER_NODE,
    )
    from sb3_mac.mac.mappings import GOAL_BAND_STEPS

    robots, camera_sizes, navigation_sizes = plan.robots, plan.camera_sizes, plan.navigation_sizes
    mac_cameras, camera_angles, seeds, mac_seeds = plan.mac_cameras, plan.camera_angles, plan.seeds, plan.mac_seeds
    floors = pixel_floors(robots, camera_sizes)
    grid_errors = errors or {}

    lines = [
        "# The paper's robot tests on the simulated robots",
        "",
        "Generated by `python scripts/robot_tests.py"
        + "".join(f" {'<path>' if a.startswith('/') else a}" for a in command)  # no machine path in a document
        + "`; do not edit.",
        "Units trained only on the grid envs (FosterAC with the paper's settings; PPO and DQN with our zoo configs) "
        "drive every robot with no retraining.",
        "Orientations and landmark bearings are in this project's convention: positive = left.",
        "",
        "The camera mapping (`sb3_mac.mac.mappings.CameraMapping`): the camera unit's goal node is a band "
        f"{GOAL_BAND_STEPS} pan/tilt steps' image shift wide around the image centre, on each axis; the other nodes "
        "share the rest of the image equally, on either side, so the mapping is monotone and the goal node "
        "straddles the centre on every grid, odd or even. The band is wider than one step, so a camera stepping "
        "towards the centre always lands in it, and narrow, so the pixel error at which a unit stops is set by "
        "the step's image shift, not by the grid. The navigation mapping cuts the pan and tilt ranges into equal "
        "cells, the goal column centred on pan 0 and the goal row the lowest tilts.",
        "",
        "## The units (the same files on every robot)",
        "",
        "FosterAC: the class defaults (the paper's settings: winner-take-all place cells, beta 2), camera units "
        f"trained until solved (an exhaustive check every {CAMERA_EVAL_FREQ:,} steps, at most {CAMERA_BUDGET:,}), "
        f"navigation units with gamma {NAVIGATION_GAMMA} (the largest of the paper's three: what the actor learns d "
        "moves from the goal scales with gamma^d, and with 0.7 the drawn moves far from the goal on the large grids "
        f"stay close to uniform) for {NAVIGATION_STEPS_PER_NODE:,} steps per node (at least "
        f"{NAVIGATION_MIN_STEPS:,}: the greedy policy is solved long before, the drawn moves need the longer "
        "training). PPO and DQN: our zoo configs, stopped once "
        "solved (see `sb3_mac.experiments.unit_training.mac_unit_training`). Grid error: the exhaustive error "
        "(wrong moves per start node, greedy) on the unit's grid env at the end of training; every unit must be "
        "solved there before it drives a robot. Drawn-move error: the same error with the unit's own drawn moves "
        "(`predict(deterministic=False)`, FosterAC's Eq. 6; seeded), what the MAC's sampled moves make of it. "
        "Backward: the share of off-centre navigation nodes whose greedy "
        "move is 'backward' (ties with the rotation in Table 2).",
        "",
        "| unit | grid | run (unit cache) | SHA-256 (12) | grid error | drawn-move error | backward |",
        "|---|---|---|---|---|---|---|",
    ]
    for (role, grid), unit in units.items():
        path, digest = unit.path, unit.digest
        error, backward, drawn = grid_errors.get((role, grid), (math.nan, None, math.nan))
        lines.append(
            f"| {role} | {size_name(grid)} | `{_run_name(path)}` | `{digest}` | {fmt(error, 2)} | {fmt(drawn, 2)} | "
            + ("-" if backward is None else f"{backward:.0%}")
            + " |"
        )
    by = defaultdict(list)
    for row in rows:
        if row["kind"] == "finetune" or row.get("controller", "mac") != "mac" or row.get("coupling") == "threshold":
            continue
        if not algo_is_foster_ac(row["camera_algo"]):
            continue
        key = row["kind"], row["robot"], tuple(row["camera_grid"]), tuple(row["navigation_grid"]), row["angle"]
        by[(*key, row.get("selection", "greedy"))].append(row)
    summary = [
        f"robot tests ({'quick' if plan.quick else 'default'} set), unit hashes: "
        + ", ".join(f"{r}{size_name(g)}={d}" for (r, g), d in ((k, u.digest) for k, u in units.items()))
    ]
    nav0 = navigation_sizes[0]
    # (a) camera test
    lines += [
        "",
        "## (a) Camera test (Tables 5-11)",
        "",
        f"Landmark bearings {', '.join(str(a) for a in camera_angles)} deg, {seeds} seed(s) each. "
        "A trial succeeds when the landmark's centre is in the camera unit's goal node within the paper's 60 s "
        "(ticks = 60 s x slew rate / step angle). Dist: mean pixel distance from the landmark's centre to the "
        "image centre over all trials (NaN-free: trials with the landmark out of view are left out); "
        "S. error: over the successful trials; pixel floor: the mean error at which an ideal unit stops, "
        "given the goal node's size and one step's image shift.",
    ]
    for robot in robots:
        profile = load_profile(robot)
        cam = profile.camera
        lines += [
            "",
            f"### {robot}: {cam.image_size[0]}x{cam.image_size[1]} px, pan {cam.pan_range_deg} deg, "
            f"step {cam.pan_step_deg}/{cam.tilt_step_deg} deg = {cam.pixels_per_pan_step:.1f}/"
            f"{cam.pixels_per_tilt_step:.1f} px, budget {camera_budget(profile)} ticks",
            "",
        ]
        header = "| | " + " | ".join(size_name(g) for g in camera_sizes) + " |"
        lines += [header, "|---|" + "---|" * len(camera_sizes)]
        per_size = {g: [r for a in camera_angles for r in by[_camera_key(robot, g, nav0, a)]] for g in camera_sizes}
        succ = {g: [r for r in per_size[g] if r["success"]] for g in camera_sizes}
        lines.append("| successes | " + " | ".join(f"{len(succ[g])}/{len(per_size[g])}" for g in camera_sizes) + " |")
        lines.append(
            "| Dist (px) | " + " | ".join(fmt(mean(r["pixel_error"] for r in per_size[g])) for g in camera_sizes) + " |"
        )
        lines.append(
            "| S. error (px) | " + " | ".join(fmt(mean(r["pixel_error"] for r in succ[g])) for g in camera_sizes) + " |"
        )
        lines.append("| pixel floor (px) | " + " | ".join(fmt(floors[robot, g]) for g in camera_sizes) + " |")
        s_error = {g: mean(r["pixel_error"] for r in succ[g]) for g in camera_sizes}
        if robot in PAPER_S_ERROR:
            lines.append(
                "| paper's S. error | " + " | ".join(fmt(PAPER_S_ERROR[robot][g]) for g in camera_sizes) + " |"
            )
            lines.append(
                "| S. error <= paper's | "
                + " | ".join(yes(s_error[g] <= PAPER_S_ERROR[robot][g]) for g in camera_sizes)
                + " |"
            )
        else:
            lines.append(
                "| S. error within 1 px of the floor | "
                + " | ".join(yes(abs(s_error[g] - floors[robot, g]) <= 1.0) for g in camera_sizes)
                + " |"
            )
        lines += [
            "",
            "Per bearing (successes / trials, mean Dist px):",
            "",
            "| bearing | " + " | ".join(size_name(g) for g in camera_sizes) + " |",
            "|---|" + "---|" * len(camera_sizes),
        ]
        for angle in camera_angles:
            cells = []
            for g in camera_sizes:
                trials = by[_camera_key(robot, g, nav0, angle)]
                ok = sum(r["success"] for r in trials)
                statuses = sorted({r["status"] for r in trials if not r["success"]})
                cells.append(
                    f"{ok}/{len(trials)}, {fmt(mean(r['pixel_error'] for r in trials))}"
                    + (f" ({', '.join(statuses)})" if statuses else "")
                )
            lines.append(f"| {angle} | " + " | ".join(cells) + " |")
        inside = [
            r for g in camera_sizes for a in camera_angles if abs(a) <= 90 for r in by[_camera_key(robot, g, nav0, a)]
        ]
        outside = [
            r for g in camera_sizes for a in camera_angles if abs(a) > 90 for r in by[_camera_key(robot, g, nav0, a)]
        ]
        summary.append(
            f"{robot} camera: {sum(r['success'] for r in inside)}/{len(inside)} succeed within +-90, "
            f"{sum(r['success'] for r in outside)}/{len(outside)} past it; S. error "
            + ", ".join(
                f"{size_name(g)} {fmt(mean(r['pixel_error'] for r in succ[g]))} (floor {fmt(floors[robot, g])})"
                for g in camera_sizes
            )
        )
    # (b) MAC test
    lines += [
        "",
        "## (b) Full MAC test (Tables 12-14)",
        "",
        "Start with the landmark at bearing "
        + ", ".join(str(a) for a in sorted({r["angle"] for r in rows if r["kind"] == "mac"}))
        + f" deg, {mac_seeds} seed(s) each with sampled moves, {plan.greedy_seeds} with greedy moves (reached: runs "
        "that ended 'reached' / runs). "
        "Final distance: the robot's front to the landmark's near surface (cm), "
        "mean over the trials. Goal entry: the robot's goal-entry distance for that navigation grid (the "
        "distance at which the centred landmark first maps into the goal node, bounded below by collision and "
        "occlusion). "
        "The run stops at the first tick at which the landmark's direction (the head's pan/tilt corrected by the "
        "landmark's pixel offset: the angles at which the camera would have it centred) maps into the navigation "
        "unit's goal node. Excess = final - goal entry; negative when the last move took the robot past the "
        "goal-entry distance "
        "(up to one forward translation, plus gait noise). Within 2 cm: runs whose excess is at most 2 cm. "
        f"Tick limit {plan.max_steps}.",
        "",
        "Navigation unit's move: **greedy** (`predict(deterministic=True)`) or **sampled** "
        "(`predict(deterministic=False)`: FosterAC's Eq. 6 softmax with the roulette wheel of Table 1, the only "
        "action selection the paper describes; seeded per run). In Table 2 'backward' moves the pan node towards "
        "the centre exactly as the rotation towards the landmark does, so on the grid the two tie at every "
        "off-centre node and a grid-trained unit's greedy choice between them is arbitrary (about half of the "
        "off-centre nodes pick backward, see the units table). On a robot, backward hardly turns the bearing and "
        "adds distance, and a greedy unit repeats it for as long as its node lasts: some runs back away until the "
        "tick limit. A sampled move mixes the tied actions, so no node repeats backward for long; it also makes "
        "wrong moves where the unit's policy is still flat (the larger grids, fewer visits per node).",
    ]
    for robot in robots:
        lines += [
            "",
            f"### {robot}",
            "",
            "| navigation | move | goal entry (cm) | "
            + " | ".join(f"camera {size_name(c)}: final / excess (cm), reached, within 2 cm" for c in mac_cameras)
            + " | paper (5x5 / 20x20) |",
            "|---|---|---|" + "---|" * len(mac_cameras) + "---|",
        ]
        for n, selection in ((n, sel) for n in navigation_sizes for sel in SELECTIONS):
            if not any(by["mac", robot, c, n, a, selection] for c in mac_cameras for a in paper.MAC_TEST_ORIENTATIONS):
                continue  # e.g. no greedy runs asked for
            cells, goal_entry = [], math.nan
            for c in mac_cameras:
                trials = [r for a in {r.get("angle") for r in rows} for r in by["mac", robot, c, n, a, selection]]
                goal_entry = mean(r["goal_entry_cm"] for r in trials)
                final = mean(r["final_distance_cm"] for r in trials)
                excess_cm = mean(map(excess, trials))
                reached = sum(r["status"] == "reached" for r in trials)
                worst = _worst(map(excess, trials))
                within = _within(trials)
                ends = _not_reached(trials)  # e.g. " not_found 1": a landmark never seen
                cells.append(
                    f"{fmt(final)} / {fmt(excess_cm)} (worst {fmt(worst)}), {reached}/{len(trials)}{ends}, "
                    f"{within}/{len(trials)}"
                )
                summary.append(
                    f"{robot} MAC nav {size_name(n)} {selection} cam {size_name(c)}: final {fmt(final)} cm, goal "
                    f"entry {fmt(goal_entry)}, excess mean {fmt(excess_cm)} worst {fmt(worst)}, reached "
                    f"{reached}/{len(trials)}{ends}, within 2 cm {within}/{len(trials)}"
                )
            printed = PAPER_MAC.get(robot, {}).get(n)
            lines.append(
                f"| {size_name(n)} | {selection} | {fmt(goal_entry)} | "
                + " | ".join(cells)
                + " | "
                + (f"{printed[0]} / {printed[1]}" if printed else "-")
                + " |"
            )
    lines += comparison_section(rows, robots, summary, mac_cameras[-1])
    lines += fine_tuning_section(rows, summary)
    lines += other_learners_section(rows, robots, summary)
    lines += ["", "## Pictures", ""]
    for robot in robots:
        lines.append(f"![{robot} trajectories](robot_tests_trajectories_{picture_label(robot)}.png)")
    lines += ["", "![camera frames](robot_tests_frames.png)", ""]
    text = "\n".join(lines) + "\n"
    docs = Path(docs)
    docs.mkdir(parents=True, exist_ok=True)
    (docs / ("robot_tests_quick.md" if plan.quick else "robot_tests.md")).write_text(text)
    return {"text": text, "summary": "\n".join(summary)}


def _stats(trials) -> dict:
    return {
        "reached": f"{sum(r['status'] == 'reached' for r in trials)}/{len(trials)}",
        "final": mean(r["final_distance_cm"] for r in trials),
        "excess": mean(map(excess, trials)),
        "ticks": mean(r["ticks"] for r in trials),
        "lost": mean(r["lost_events"] for r in trials),
        "worst": _worst(r["final_distance_cm"] for r in trials),
    }


def comparison_section(
    rows: Sequence[dict], robots: Sequence[str], summary: list[str], camera_grid: tuple[int, int]
) -> list[str]:
    """Section (c): concurrent vs threshold coupling, and the hand-coded baseline, on the same starts.

    :param rows: the trial rows.
    :param robots: the robots, in report order.
    :param summary: the summary lines; this section's are appended.
    :param camera_grid: the camera unit's grid of the MAC runs compared.
    :return: the section's lines.
    """
    grid = FINE_TUNE_GRID
    lines = [
        "",
        "## (c) Coupling and the hand-coded baseline",
        "",
        f"Starts of (b) with seeds below {COMPARISON_SEEDS}, navigation unit {size_name(grid)}, sampled moves: the MAC "
        "with concurrent coupling (both units "
        "every tick, the paper's choice), with threshold coupling (the navigation unit acts only while the landmark "
        "is within one camera node of the goal node), and the hand-coded, robot-specific controller "
        "(`sb3_mac.mac.baseline`: a proportional pan/tilt tracker slewing as far as the head can per tick, and a "
        "bearing-driven base: turn while |pan| > 1.5 rotation steps, else forward), tuned per robot from its profile. "
        "The baseline's goal-entry distance is the robot's at its lowest tilt; lost: landmark-lost events per run.",
    ]
    for robot in robots:
        lines += [
            "",
            f"### {robot}",
            "",
            "| controller | reached | final (cm) | excess over goal entry (cm) | worst final (cm) | ticks | "
            "lost events |",
            "|---|---|---|---|---|---|---|",
        ]
        for label, match in (
            (
                "MAC, concurrent",
                lambda r: (
                    r.get("controller", "mac") == "mac"
                    and r.get("coupling", "concurrent") == "concurrent"
                    and r.get("selection", "greedy") == "sampled"
                    and r["seed"] < COMPARISON_SEEDS
                ),
            ),
            ("MAC, threshold", lambda r: r.get("controller", "mac") == "mac" and r.get("coupling") == "threshold"),
            ("hand-coded baseline", lambda r: r.get("controller") == "baseline"),
        ):
            trials = [
                r
                for r in rows
                if r["kind"] == "mac"
                and r["robot"] == robot
                and algo_is_foster_ac(r["navigation_algo"])
                and tuple(r["navigation_grid"]) == grid
                and (r.get("controller") == "baseline" or tuple(r["camera_grid"]) == tuple(camera_grid))
                and match(r)
            ]
            st = _stats(trials)
            lines.append(
                f"| {label} | {st['reached']} | {fmt(st['final'])} | {fmt(st['excess'])} | {fmt(st['worst'])} | "
                f"{fmt(st['ticks'], 0)} | {fmt(st['lost'])} |"
            )
            summary.append(
                f"{robot} {label}: reached {st['reached']}, final {fmt(st['final'])} cm, excess {fmt(st['excess'])}, "
                f"ticks {fmt(st['ticks'], 0)}, lost {fmt(st['lost'])}"
            )
    return lines


def fine_tuning_section(rows: Sequence[dict], summary: list[str]) -> list[str]:
    """Section (d): the navigation unit fine-tuned on RobotNavigation-v0 (none without fine-tuning rows).

    :param rows: the trial rows.
    :param summary: the summary lines; this section's are appended.
    :return: the section's lines.
    """
    tuned = [r for r in rows if r["kind"] == "finetune"]
    if not tuned:
        return []
    lines = [
        "",
        "## (d) Fine-tuning on the robot (RobotNavigation-v0)",
        "",
        "The paper's remedy for units that transfer imperfectly: further training on the robot. "
        "`RobotNavigation-v0` has NavigationGrid-v0's spaces; one step repeats a base move until the navigation node "
        "changes, the camera is kept centred by the proportional tracker, the reward is 1 at the goal minus 0.01 per "
        "base move. Error: the paper's wrong moves per start state (a step is wrong when it does not bring the robot "
        "closer to its goal: fewer rotations to face the landmark plus steps to the goal-entry distance), greedy, "
        "over the env's start states (bearings -90 ... 90 deg at 1.0 and 1.5 m). Backward: the fraction of steps "
        "that were 'backward' (the grid-trained units' habit: in Table 2 backward ties with rotation). Seeded.",
        "",
        "| robot | navigation unit | steps on the robot | Error | reached | backward | final distance (cm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in tuned:
        if r.get("status") == "not_found":  # the landmark is never seen: nothing was fine-tuned or measured
            cells = " | ".join([NOT_AVAILABLE] * 4)
            lines.append(f"| {r['robot']} | {size_name(r['navigation_grid'])} grid-trained | 0 | {cells} |")
            summary.append(f"{r['robot']} fine-tuning: not run, the landmark is never seen (not_found)")
            continue
        for label, key, steps in (
            ("grid-trained (transfer)", "before", 0),
            ("grid-trained, fine-tuned", "after", r["steps"]),
            ("from scratch on the robot", "scratch", r["steps"]),
        ):
            e = r[key]
            lines.append(
                f"| {r['robot']} | {size_name(r['navigation_grid'])} {label} | {steps} | {fmt(e['error'])} | "
                f"{e['success_rate']:.0%} | {e['backward_fraction']:.0%} | {fmt(e['mean_final_distance_cm'])} |"
            )
            summary.append(
                f"{r['robot']} fine-tuning {label}: Error {fmt(e['error'])}, reached {e['success_rate']:.0%}, "
                f"backward {e['backward_fraction']:.0%}, final {fmt(e['mean_final_distance_cm'])} cm"
            )
    if any(r.get("status") == "not_found" for r in tuned):
        lines += [
            "",
            "Not fine-tuned: "
            + ", ".join(r["robot"] for r in tuned if r.get("status") == "not_found")
            + " (the landmark is never seen by the camera, status not_found: no start state to train or measure on).",
        ]
    lines += [
        "",
        "The same navigation units in the MAC controller (camera unit as in (c)), from the orientations of (b):",
        "",
        "| robot | navigation unit | reached | final (cm) | excess over goal entry (cm) | worst final (cm) | ticks | "
        "lost |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in (r for r in tuned if r.get("status") != "not_found"):
        for label, key in (("grid-trained", "before"), (f"fine-tuned ({r['steps']} steps)", "after")):
            st = _stats(r.get("mac", {}).get(key, []))
            lines.append(
                f"| {r['robot']} | {size_name(r['navigation_grid'])} {label} | {st['reached']} | {fmt(st['final'])} | "
                f"{fmt(st['excess'])} | {fmt(st['worst'])} | {fmt(st['ticks'], 0)} | {fmt(st['lost'])} |"
            )
            summary.append(
                f"{r['robot']} MAC with the {label} navigation unit: reached {st['reached']}, final "
                f"{fmt(st['final'])} cm, worst {fmt(st['worst'])} cm"
            )
    return lines


def other_learners_section(rows: Sequence[dict], robots: Sequence[str], summary: list[str]) -> list[str]:
    """Section (e): PPO and DQN units in the same controller, with FosterAC's units of the same grids alongside.

    :param rows: the trial rows.
    :param robots: the robots, in report order.
    :param summary: the summary lines; this section's are appended.
    :return: the section's lines (none without other learners' rows).
    """
    others = [r for r in rows if r["kind"] != "finetune" and not algo_is_foster_ac(r["camera_algo"])]
    if not others:
        return []
    cam, nav = OTHER_CAMERA_GRID, OTHER_NAVIGATION_GRID
    lines = [
        "",
        "## (e) PPO and DQN units in the same controller",
        "",
        f"Units trained on the grid envs (camera {size_name(cam)}, navigation {size_name(nav)}) with our zoo configs "
        "(their `n_timesteps` as the budget, stopped once solved; exhaustive grid errors in the units table), one "
        "seed, the camera test at -90 ... 90 deg (1 seed) and the full MAC test from the orientations of (b), with "
        "greedy and sampled navigation moves. FosterAC's rows are its units of the same grids, from (a) and (b) "
        "(camera test: its 5 seeds).",
        "",
        "| robot | units | move | camera: aligned | S. error (px) | MAC: reached | within 2 cm of goal entry | "
        "final (cm) | excess (cm) | ticks | lost |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for robot in robots:
        for algo in ["foster_ac", *sorted({r["camera_algo"] for r in others})]:
            mine = [
                r
                for r in rows
                if r["kind"] != "finetune"
                and r["robot"] == robot
                and r["camera_algo"] == algo
                and r.get("controller", "mac") == "mac"
                and r.get("coupling", "concurrent") == "concurrent"
                and tuple(r["camera_grid"]) == cam
            ]
            camera = [r for r in mine if r["kind"] == "camera" and abs(r["angle"]) <= 90]
            ok = [r for r in camera if r["success"]]
            s_err = mean(r["pixel_error"] for r in ok)
            shown = False  # the camera cells go on the algorithm's first row
            for selection in SELECTIONS:
                mac = [
                    r
                    for r in mine
                    if r["kind"] == "mac"
                    and tuple(r["navigation_grid"]) == nav
                    and r.get("selection", "greedy") == selection
                ]
                if not mac:
                    continue  # e.g. no greedy runs asked for
                st = _stats(mac)
                within = _within(mac)
                camera_cells = "|" if shown else f"{len(ok)}/{len(camera)} | {fmt(s_err)}"
                shown = True
                lines.append(
                    f"| {robot} | {algo} | {selection} | {camera_cells} | {st['reached']} | {within}/{len(mac)} | "
                    f"{fmt(st['final'])} | {fmt(st['excess'])} | {fmt(st['ticks'], 0)} | {fmt(st['lost'])} |"
                )
                summary.append(
                    f"{robot} {algo} units ({selection}): camera {len(ok)}/{len(camera)} S. error {fmt(s_err)}; MAC "
                    f"reached {st['reached']}, within 2 cm {within}/{len(mac)}, final {fmt(st['final'])} cm, "
                    f"excess {fmt(st['excess'])}"
                )
    return lines


class _FrameKeeper:
    """Wraps a robot and keeps every frame it is asked for (for the frame strip)."""

    def __init__(self, robot):
        self._robot, self.frames = robot, []

    def __getattr__(self, name):
        return getattr(self._robot, name)

    def read_image(self):
        frame = self._robot.read_image()
        self.frames.append(frame)
        return frame


def pictures(docs: str | Path, plan: RobotTestPlan, rows: Sequence[dict], units: dict[Any, Unit]) -> None:
    """The trajectories of the runs that kept their poses (one picture per robot) and one run's camera frames.

    :param docs: the folder the pictures go into.
    :param plan: the plan.
    :param rows: the finished trials' rows.
    :param units: the units by ``(role, grid)``.
    """
    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.mac import LandmarkRecognizer
    from sb3_mac.plotting import frame_strip, plot_trajectories

    robots, mac_cameras, navigation_sizes = plan.robots, plan.mac_cameras, plan.navigation_sizes
    docs = Path(docs)
    suffix = "_quick" if plan.quick else ""
    for robot in robots:
        kept = [r for r in rows if r["kind"] == "mac" and r["robot"] == robot and r.get("poses")]
        runs = [(f"{r['angle']} deg", _PosesRecord(r)) for r in sorted(kept, key=lambda r: r["angle"])]
        landmark = (math.hypot(*kept[0]["landmark_xy"]), 0.0) if kept else None
        grid = size_name(kept[0]["navigation_grid"]) if kept else "?"
        plot_trajectories(
            runs,
            docs / f"robot_tests_trajectories_{picture_label(robot)}{suffix}.png",
            f"{robot}: camera {size_name(mac_cameras[-1])}, navigation {grid} ({PICTURE_SELECTION} moves)\n"
            "(each run rotated by its start bearing)",
            landmark,
        )
    # One run's camera frames, with the detected centre marked.
    robot_name = "aibo" if "aibo" in robots else robots[0]
    profile = load_profile(robot_name)
    robot = _FrameKeeper(SimulatedRobot(profile, landmark_bearing_deg=45.0, seed=0))
    camera_unit, navigation_unit = units["camera", mac_cameras[-1]], units["navigation", navigation_sizes[-1]]
    seed_draws(0, (load_unit(camera_unit), load_unit(navigation_unit)))
    controller = controller_for(camera_unit, navigation_unit, selection=PICTURE_SELECTION)
    record = controller.run(robot, max_steps=plan.max_steps)
    recognizer = LandmarkRecognizer.from_profile(profile)
    picks = np.linspace(0, len(robot.frames) - 1, 6).round().astype(int)
    frames = [robot.frames[i] for i in picks]
    centres = [(d.x_px, d.y_px) for d in map(recognizer.detect, frames)]
    frame_strip(
        frames,
        centres,
        [f"frame {i}" for i in picks],
        docs / f"robot_tests_frames{suffix}.png",
        f"{robot_name}, landmark at 45 deg: {record.status}, final {record.final_distance_cm:.1f} cm "
        "(x: detected centre, +: image centre)",
    )


class _PosesRecord:
    def __init__(self, row):
        from sb3_mac.mac import Trajectory

        # Rotated by the start bearing, so that every run's landmark is at the same point, straight ahead.
        self.status = row["status"]
        c, s = math.cos(math.radians(-row["angle"])), math.sin(math.radians(-row["angle"]))
        self.trajectory = Trajectory(
            poses=[(c * x - s * y, s * x + c * y, h - row["angle"]) for x, y, h in row["poses"]]
        )
