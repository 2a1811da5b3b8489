"""The robot tests' report: robot_tests.md and its pictures, from the trial rows (:func:`sb3_mac.experiments.
robot_tests.report_row`), and :func:`results_summary`, the lines RESULTS.md quotes from the same rows.

Every outcome is read through :mod:`sb3_mac.experiments.trial_outcomes` (the signed excess, reaching, contact, the
two-sided "within 2 cm", the camera test's Dist). A measurement a robot could not make (no ground truth) is None in
a row and printed ``n/a``; it never enters a count as a number.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mac.experiments import paper
from sb3_mac.experiments.formatting import NOT_AVAILABLE, fmt, mean, size_name
from sb3_mac.experiments.robot_test_plan import (
    FINE_TUNE_GRID,
    GAMMA_ADDITION,
    MUJOCO_PARTS,
    OTHER_CAMERA_GRID,
    OTHER_NAVIGATION_GRID,
    PARTS,
    PICTURE_UNITS,
    RobotTestPlan,
    UnitKey,
    ablation_controllers,
    robot_parts,
)
from sb3_mac.experiments.robot_trials import Unit, camera_budget, controller_for, load_unit
from sb3_mac.experiments.start_sets import HELD_OUT_DIGEST
from sb3_mac.experiments.statistics import rate_difference_ci, solved_fraction_ci
from sb3_mac.experiments.trial_outcomes import (
    NOT_IN_VIEW_DIST,
    WITHIN_CM,
    camera_dist,
    counts,
    excess,
    on_target,
)
from sb3_mac.mac.options import OURS, OURS_ADDITIONS, PAPER
from sb3_mac.mac.units import seed_draws

#: Our controller's goal on the held-out starts: at least this share of runs per robot and navigation unit on
#: target, and no contact where the goal-entry distance is not contact.
GOAL_SHARE = 0.95
#: The same goal's share for a robot in MuJoCo, lower on purpose: real dynamics (actuators, inertia, wheel-ground
#: contact) add spread our simulator does not have.
MUJOCO_GOAL_SHARE = 0.90
#: What each addition is, in a few words (the ablation's rows).
ADDITION_WORDS = {
    "goal_band": "camera goal node 1.5 steps wide (not the uniform cut)",
    "head_lag_correction": "direction corrected by the landmark's pixel offset where the head lags",
    "pixel_direction": "tilt always from the landmark's pixel (not the head's steps)",
    "hysteresis": "navigation node hysteresis (0.3 node widths)",
    "veto": "lost-landmark veto",
    "camera_greedy": "greedy camera moves (not Eq. 6)",
    "navigation_greedy": "greedy navigation moves (not Eq. 6; not in ours)",
    "base_waits_for_camera": "the base waits until the camera has caught up",
    "goal_step_rounding": "stop one step early where that step overshoots more",
    "circle_fit": "a landmark cut off by the frame's edge centred by a fitted circle (not its centroid)",
    GAMMA_ADDITION: "gamma-0.9 navigation units (not 0.7)",
    "drawn_move_tie_break": "the seed of lowest drawn-move error per size",
}


# ------------------------------------------------------------------------------------------ helpers
def _select(rows: Sequence[dict], **match: Any) -> list[dict]:
    """The rows whose fields equal ``match`` (grids compared as tuples)."""

    def same(value, wanted) -> bool:
        return tuple(value) == tuple(wanted) if isinstance(wanted, tuple) else value == wanted

    return [r for r in rows if all(same(r.get(k), v) for k, v in match.items())]


def _rate(hits: int, runs: int) -> str:
    """``k/n (share) [Wilson 95%]``."""
    if runs == 0:
        return NOT_AVAILABLE
    ci = solved_fraction_ci(hits, runs)
    return f"{hits}/{runs} ({ci.value:.0%}) [{ci.low:.2f}, {ci.high:.2f}]"


def _ends(rows: Sequence[dict]) -> str:
    """How runs ended: ``reached 20, contact 3 (1 before the goal), step_limit 2``."""
    c = counts(rows)
    others = {}
    for r in rows:
        if r.get("status") not in ("reached", "contact", "step_limit"):
            others[r.get("status")] = others.get(r.get("status"), 0) + 1
    parts = [f"reached {sum(r.get('status') == 'reached' for r in rows)}"]
    if c["contact"]:
        parts.append(f"contact {c['contact']} ({c['bad_contact']} before the goal)")
    if c["step_limit"]:
        parts.append(f"step_limit {c['step_limit']}")
    parts += [f"{status} {n}" for status, n in sorted(others.items(), key=lambda kv: str(kv[0]))]
    return ", ".join(parts)


def _excess_range(rows: Sequence[dict]) -> str:
    values = [e for e in map(excess, rows) if e is not None]
    if not values:
        return NOT_AVAILABLE
    return f"{fmt(float(np.mean(values)))} [{fmt(min(values))}, {fmt(max(values))}]"


def _mac_cells(rows: Sequence[dict]) -> str:
    """A full-test cell: mean final (cm) / mean signed excess [range], on target, how runs ended."""
    if not rows:
        return NOT_AVAILABLE
    final = mean(r.get("final_distance_cm") for r in rows)
    return f"{fmt(final)} / {_excess_range(rows)}, on target {sum(map(on_target, rows))}/{len(rows)}; {_ends(rows)}"


def _running(plan: RobotTestPlan, part: str) -> list[str]:
    """The plan's robots that run ``part`` (:func:`~sb3_mac.experiments.robot_test_plan.robot_parts`)."""
    return [robot for robot in plan.robots if part in robot_parts(robot)]


def simulated(robot: str) -> str:
    """How the report says where a robot ran: ``"simulated"`` (our simulator) or ``"simulated in MuJoCo"``
    (:func:`sb3_mac.experiments.simulators.robot_label`). A profile file that is gone since its rows were made is
    read as ours (the rows do not say)."""
    from sb3_mac.experiments.simulators import LABELS, OURS, robot_label

    try:
        return robot_label(robot)
    except ValueError:
        return LABELS[OURS]


def in_mujoco(robot: str) -> bool:
    """Whether the robot ran in MuJoCo (see :func:`simulated`)."""
    from sb3_mac.experiments.simulators import LABELS, MUJOCO

    return simulated(robot) == LABELS[MUJOCO]


def robot_cell(robot: str) -> str:
    """A robot in a table's robot column: its name, and for a MuJoCo robot "(simulated in MuJoCo)"."""
    return f"{robot} ({simulated(robot)})" if in_mujoco(robot) else robot


def picture_label(robot: str) -> str:
    """A robot's name in picture file names: a shipped profile's name, or a profile file's stem (no path)."""
    return Path(robot).stem if robot.endswith((".yml", ".yaml")) or "/" in robot or "\\" in robot else robot


def _run_name(path) -> str:
    """The runner's run folder holding a unit file (its name says the algorithm, env, grid and seed)."""
    for parent in Path(path).parents:
        if (parent / "spec.json").is_file():
            return parent.name
    return Path(path).name


def write_rows(path: str | Path, rows: Sequence[dict]) -> Path:
    """Write the rows, one JSON line each, without the kept poses (the per-trial record committed beside the
    documents); replaced whole (atomically).

    :param path: the file.
    :param rows: the rows.
    """
    from sb3_mac.experiments.runner import atomic_write

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [
        json.dumps({k: v for k, v in r.items() if k not in ("poses", "landmark_xy")}, sort_keys=True) for r in rows
    ]
    atomic_write(path, "".join(line + "\n" for line in lines))
    return path


def read_rows(path: str | Path) -> list[dict]:
    """The rows of :func:`write_rows`.

    :param path: the file.
    """
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]


# ------------------------------------------------------------------------------------------ sections
def units_section(units: dict[UnitKey, Unit], errors: dict[UnitKey, tuple]) -> list[str]:
    from sb3_mac.experiments.unit_training import (
        CAMERA_BUDGET,
        CAMERA_EVAL_FREQ,
        NAVIGATION_GAMMA,
        NAVIGATION_MIN_STEPS,
        NAVIGATION_STEPS_PER_NODE,
        PAPER_NAVIGATION_GAMMA,
    )

    lines = [
        "## The units (the same files on every robot)",
        "",
        "FosterAC: the class defaults (the paper's settings: winner-take-all place cells, beta 2); camera units "
        f"trained until solved (an exhaustive check every {CAMERA_EVAL_FREQ:,} steps, at most {CAMERA_BUDGET:,}); "
        f"navigation units for {NAVIGATION_STEPS_PER_NODE:,} steps per node (at least {NAVIGATION_MIN_STEPS:,}), "
        f"with gamma {PAPER_NAVIGATION_GAMMA} (the class default: the paper protocol's units) or {NAVIGATION_GAMMA} "
        "(our addition: what the actor learns d moves from the goal scales with gamma^d). PPO and DQN: our zoo "
        "configs, stopped once solved. Grid error: the exhaustive error (wrong moves per start node, greedy) at the "
        "end of training; **a unit that is not solved (error above 0) drives no robot** and is marked so. Drawn-move "
        "error: the same error with the unit's own drawn moves (Eq. 6 for FosterAC; seeded). Backward: the share of "
        "off-centre navigation nodes whose greedy move is 'backward' (it ties with the rotation in Table 2).",
        "",
        "| unit | grid | seed | gamma | run (unit cache) | hash | grid error | drawn-move error | backward |",
        "|---|---|---:|---|---|---|---:|---:|---:|",
    ]
    for key, unit in units.items():
        error, backward, drawn = errors.get(key, (math.nan, None, math.nan))
        solved = "" if error == 0 else " (unsolved: not driven)"
        lines.append(
            f"| {key.role} ({key.algo}) | {size_name(key.grid)} | {key.seed} | "
            f"{'-' if key.gamma is None else key.gamma} | `{_run_name(unit.path)}` | `{unit.digest}` | "
            f"{fmt(error, 2)}{solved} | {fmt(drawn, 2)} | {'-' if backward is None else f'{backward:.0%}'} |"
        )
    return lines


def camera_section(rows: Sequence[dict], plan: RobotTestPlan, summary: list[str]) -> list[str]:
    from sb3_mac.experiments.simulators import load_robot_profile
    from sb3_mac.mac import CameraMapping
    from sb3_mac.mac.floors import pixel_floor

    lines = [
        "",
        "## (a) Camera test (Tables 5-11), simulated robots",
        "",
        f"Landmark bearings {', '.join(str(a) for a in plan.camera_angles)} deg, {plan.seeds} trials each; every "
        "(bearing, trial) is a start of its own (its pan offset and tilt steps are drawn from both). A trial "
        "succeeds when the landmark's centre is in the camera unit's goal node within the paper's 60 s. "
        "**Dist**: the mean pixel distance of the landmark's centre from the image centre over *all* trials, as the "
        f"paper's; a trial whose landmark is never in view counts {NOT_IN_VIEW_DIST} (the same rule for every "
        "robot). **S. error**: over the successful trials. **paper**: the uniform cut of the image into the unit's "
        "nodes, moves drawn by Eq. 6. **ours**: every addition on (the goal node a band 1.5 steps wide, greedy "
        "camera moves, the veto). Pixel floor: the mean error at which an ideal unit stops in that goal node.",
    ]
    for robot in plan.robots:
        profile = load_robot_profile(robot)
        cam = profile.camera
        width = int(cam.image_size[0])
        name = profile.name
        lines += [
            "",
            f"### {robot} ({simulated(robot)}): {cam.image_size[0]}x{cam.image_size[1]} px, pan "
            f"{tuple(cam.pan_range_deg)} deg, one step {cam.pixels_per_pan_step:.1f} px, budget "
            f"{camera_budget(profile)} ticks",
            "",
            "| protocol | | " + " | ".join(size_name(g) for g in plan.camera_sizes) + " |",
            "|---|---|" + "---|" * len(plan.camera_sizes),
        ]
        table = paper.CAMERA_SUMMARY.get(name)
        if table:
            lines.append(
                f"| paper ({table['name']}) | Dist / S. error (px) | "
                + " | ".join(f"{table['error'][g]} / {table['s_error'][g]}" for g in plan.camera_sizes)
                + " |"
            )
        for protocol, options in (("paper", PAPER), ("ours", OURS)):
            cells, floors, worse = [], [], []
            for grid in plan.camera_sizes:
                trials = _select(rows, part="camera", robot=robot, controller_name=protocol, camera_grid=grid)
                ok = [r for r in trials if r.get("success")]
                dist = mean(camera_dist(r, width) for r in trials)
                s_error = mean(r["pixel_error"] for r in ok)
                cells.append(f"{len(ok)}/{len(trials)}: {fmt(dist)} / {fmt(s_error)}")
                mapping = CameraMapping.from_profile(profile, grid, goal_band=options.goal_band)
                floors.append(fmt(pixel_floor(mapping, (cam.pixels_per_pan_step, cam.pixels_per_tilt_step))))
                if table and dist is not None and s_error is not None:
                    worse.append((dist > float(table["error"][grid])) + (s_error > float(table["s_error"][grid])))
            lines.append(f"| {protocol} | succeeded: Dist / S. error (px) | " + " | ".join(cells) + " |")
            lines.append(f"| {protocol} | pixel floor (px) | " + " | ".join(floors) + " |")
            if table:
                summary.append(
                    f"{robot} camera test ({protocol}): Dist and S. error worse than the paper's in "
                    f"{sum(worse)} of {2 * len(worse)} size cells"
                )
        lines += ["", "Per bearing, the paper's protocol (successes / trials, Dist px):", ""]
        lines += ["| bearing | " + " | ".join(size_name(g) for g in plan.camera_sizes) + " |"]
        lines += ["|---|" + "---|" * len(plan.camera_sizes)]
        for angle in plan.camera_angles:
            cells = []
            for grid in plan.camera_sizes:
                trials = _select(
                    rows, part="camera", robot=robot, controller_name="paper", camera_grid=grid, angle=angle
                )
                ends = sorted({r["status"] for r in trials if not r.get("success")})
                cells.append(
                    f"{sum(bool(r.get('success')) for r in trials)}/{len(trials)}, "
                    f"{fmt(mean(camera_dist(r, width) for r in trials))}" + (f" ({', '.join(ends)})" if ends else "")
                )
            lines.append(f"| {angle} | " + " | ".join(cells) + " |")
    return lines


def paper_mac_section(rows: Sequence[dict], plan: RobotTestPlan, summary: list[str]) -> list[str]:
    lines = [
        "",
        "## (b) Full MAC test on the paper's starts (Tables 12-14), simulated robots, the paper's protocol",
        "",
        f"Start orientations {', '.join(str(a) for a in plan.orientations)} deg, {plan.mac_seeds} trials each "
        f"({len(plan.orientations) * plan.mac_seeds} runs per cell, the paper's 25), tick limit {plan.max_steps}; "
        "gamma-0.7 navigation units, seed 0; both units' moves drawn by Eq. 6, the uniform camera cut, the paper's "
        "(calibrated) tilt cut, no addition of ours. Each cell: the mean final distance (cm, the robot's front to "
        "the landmark: the paper's measure) / the mean signed excess over the goal-entry distance [its range] "
        f"(negative: closer than the goal node begins); on target: reached and |excess| <= {WITHIN_CM:g} cm; how "
        "the runs ended (contact: the base refused to drive into the landmark; 'before the goal': where the "
        "goal-entry distance is above contact, so the run did not stop at its goal).",
    ]
    for robot in plan.robots:
        table = paper.MAC_TABLES.get(Path(robot).stem)
        lines += [
            "",
            f"### {robot} ({simulated(robot)})" + (f" beside {table['name']}" if table else " (no paper table)"),
            "",
            "| navigation | goal entry (cm) | "
            + " | ".join(f"camera {size_name(c)}" for c in plan.mac_cameras)
            + (" | paper (" + " / ".join(size_name(c) for c in plan.mac_cameras) + ") |" if table else " |"),
            "|---|---:|" + "---|" * len(plan.mac_cameras) + ("---|" if table else ""),
        ]
        for grid in plan.navigation_sizes:
            cells, goal, finals = [], None, []
            for camera in plan.mac_cameras:
                trials = _select(rows, part="paper", robot=robot, camera_grid=camera, navigation_grid=grid)
                goal = mean(r.get("goal_entry_cm") for r in trials) if trials else goal
                finals.append(mean(r.get("final_distance_cm") for r in trials))
                cells.append(_mac_cells(trials))
            printed = [table["cm"].get((grid, c), "-") for c in plan.mac_cameras] if table else []
            lines.append(
                f"| {size_name(grid)} | {fmt(goal)} | "
                + " | ".join(cells)
                + (" | " + " / ".join(printed) + " |" if table else " |")
            )
            if table:
                paper_mean = float(np.mean([float(v) for v in printed]))
                ours = mean(finals)
                if ours is not None:
                    verdict = "farther than" if ours > paper_mean + WITHIN_CM else (
                        "closer than" if ours < paper_mean - WITHIN_CM else "within 2 cm of"
                    )  # fmt: skip
                    summary.append(
                        f"{robot} full test, navigation {size_name(grid)}: ours {fmt(ours)} cm, {verdict} the paper's "
                        f"{paper_mean:.2f}"
                    )
    return lines


def held_out_section(
    rows: Sequence[dict], plan: RobotTestPlan, summary: list[str], errors: dict | None = None
) -> list[str]:
    if not plan.held_out:
        return []
    unsolved = sorted(
        f"{key.role} {size_name(key.grid)} seed {key.seed}"
        for key, (error, *_) in (errors or {}).items()
        if key.algo == "foster_ac" and key.seed in plan.unit_seeds and error != 0
    )
    lines = [
        "",
        "## (c) Our controller on held-out starts, simulated robots",
        "",
        f"{len(plan.held_out)} starts per robot drawn once from a fixed seed and frozen in "
        f"`sb3_mac.experiments.start_sets` (digest `{HELD_OUT_DIGEST}`; bearings -110 ... 110 deg, distances "
        "0.8 ... 2.5 m): no choice of ours was made on them. Our controller (`OURS`), gamma-0.9 "
        f"navigation units of training seeds {', '.join(map(str, plan.unit_seeds))} (the documented rule, "
        "`mac_unit_training`), the starts alternating the 5x5 and 20x20 camera units of the same seed. "
        f"**Goal**: at least {GOAL_SHARE:.0%} of the runs of every robot and navigation unit on target (reached, "
        f"|excess| <= {WITHIN_CM:g} cm; {MUJOCO_GOAL_SHARE:.0%} for a robot in MuJoCo, whose real dynamics add "
        "spread), and no run ending by contact before its goal. Rates with their Wilson 95% interval."
        + (
            f" Units that did not solve their grid drive nothing: {', '.join(unsolved)}; the starts they would have "
            "driven are left out (hence fewer runs for those seeds)."
            if unsolved
            else ""
        ),
        "",
        "| robot | navigation | on target [95% CI] | per training seed | excess mean [range] (cm) | ends | goal met |",
        "|---|---|---|---|---|---|---|",
    ]
    for robot in plan.robots:
        failing = []
        for grid in plan.held_out_navigation:
            trials = _select(rows, part="held_out", robot=robot, navigation_grid=grid)
            if not trials:
                continue
            c = counts(trials)
            met = goal_met(trials, c)
            if not met:
                failing.append(size_name(grid))
            per_seed = ", ".join(
                f"{s}: {sum(map(on_target, t))}/{len(t)}"
                for s in plan.unit_seeds
                if (t := [r for r in trials if r.get("navigation_seed") == s])
            )
            lines.append(
                f"| {robot_cell(robot)} | {size_name(grid)} | {_rate(c['on_target'], c['runs'])} | {per_seed} | "
                f"{_excess_range(trials)} | {_ends(trials)} | {'yes' if met else '**no**'} |"
            )
        summary.append(
            f"{robot} held-out goal (ours, >= {goal_share(robot):.0%} on target, no contact before the goal): "
            + ("met for every navigation unit" if not failing else f"NOT met for {', '.join(failing)}")
        )
    return lines


def ablation_section(rows: Sequence[dict], plan: RobotTestPlan, errors: dict, summary: list[str]) -> list[str]:
    if not plan.held_out or not _running(plan, "ablation"):
        return []
    navs = plan.ablation_navigation
    lines = [
        "",
        "## (d) Ablation of our additions, on the held-out starts",
        "",
        "Each addition switched on alone against the paper's protocol, then all together (ours), per robot: "
        f"navigation units {', '.join(size_name(g) for g in navs)} of training seed {plan.unit_seeds[0]}, the "
        "held-out starts alternating the 5x5 and 20x20 camera units. Effect: the on-target rate minus the paper "
        "protocol's, with its 95% interval (Newcombe's hybrid score interval). The drawn-move tie-break (in the "
        "reproduction's network selection) is read here on the paper protocol's runs of every training seed: the "
        "unit of the seed with the lowest drawn-move error per size against the seed-0 unit.",
    ]
    for robot in _running(plan, "ablation"):
        lines += [
            "",
            f"### {robot} ({simulated(robot)})",
            "",
            "| controller | what is on | on target [95% CI] | effect vs the paper's protocol [95% CI] | "
            "excess mean [range] (cm) | ends |",
            "|---|---|---|---|---|---|",
        ]

        def rows_of(
            name: str, seed: int | Callable[[tuple[int, int]], int] = plan.unit_seeds[0], robot: str = robot
        ) -> list[dict]:
            part = "held_out" if name == "ours" else "ablation"
            out = []
            for grid in navs:
                s = seed(grid) if callable(seed) else seed
                out += _select(
                    rows, part=part, robot=robot, controller_name=name, navigation_grid=grid, navigation_seed=s
                )
            return out

        base = rows_of("paper")
        base_hits = sum(map(on_target, base))
        entries = [(name, rows_of(name)) for name, _, _ in ablation_controllers()]

        def best_seed(grid: tuple[int, int]) -> int:
            from sb3_mac.experiments.unit_training import PAPER_NAVIGATION_GAMMA

            drawn = {
                s: errors.get(UnitKey("foster_ac", "navigation", grid, s, PAPER_NAVIGATION_GAMMA), (0, 0, math.inf))[2]
                for s in plan.unit_seeds
            }
            return min(drawn, key=lambda s: (drawn[s], s))

        entries.insert(-1, ("paper+drawn_move_tie_break", rows_of("paper", best_seed)))
        for name, trials in entries:
            hits = sum(map(on_target, trials))
            added = name.removeprefix("paper+") if name.startswith("paper+") else None
            what = {None: "none" if name == "paper" else "all of the above"}.get(added) or ADDITION_WORDS[added]
            if name == "paper" or not trials or not base:
                effect = "-"
            else:
                d = rate_difference_ci(hits, len(trials), base_hits, len(base))
                effect = f"{d.value:+.2f} [{d.low:+.2f}, {d.high:+.2f}]"
                summary.append(f"{robot} ablation {name}: on target {hits}/{len(trials)}, effect {effect}")
            lines.append(
                f"| {name} | {what} | {_rate(hits, len(trials))} | {effect} | {_excess_range(trials)} | "
                f"{_ends(trials) if trials else NOT_AVAILABLE} |"
            )
    return lines


def _stats_line(trials: Sequence[dict]) -> str:
    return (
        f"{sum(map(on_target, trials))}/{len(trials)} | {fmt(mean(r.get('final_distance_cm') for r in trials))} | "
        f"{_excess_range(trials)} | {fmt(mean(r.get('ticks') for r in trials), 0)} | {_ends(trials)}"
    )


def baseline_section(rows: Sequence[dict], plan: RobotTestPlan, summary: list[str]) -> list[str]:
    if not _running(plan, "baseline"):
        return []
    lines = [
        "",
        "## (e) Coupling and the hand-coded baseline, simulated robots",
        "",
        f"The paper's starts, {plan.comparison_seeds} trials per orientation, camera {size_name(plan.mac_cameras[-1])}"
        f" and navigation {size_name(FINE_TUNE_GRID)} (gamma 0.7, seed 0), the paper's protocol: concurrent "
        "coupling (the paper's), threshold coupling (the navigation unit acts only while the landmark is within one "
        "camera node of the goal), and the hand-coded, robot-specific controller (`sb3_mac.mac.baseline`: a "
        "proportional tracker and a bearing-driven base), which drives until its lowest tilt or contact.",
        "",
        "| robot | controller | on target | final (cm) | excess mean [range] (cm) | ticks | ends |",
        "|---|---|---|---|---|---|---|",
    ]
    for robot in _running(plan, "baseline"):
        concurrent = [
            r
            for r in _select(
                rows, part="paper", robot=robot, camera_grid=plan.mac_cameras[-1], navigation_grid=FINE_TUNE_GRID
            )
            if r["seed"] < plan.comparison_seeds
        ]
        for label, trials in (
            ("MAC, concurrent", concurrent),
            ("MAC, threshold", _select(rows, part="baseline", robot=robot, controller="mac")),
            ("hand-coded baseline", _select(rows, part="baseline", robot=robot, controller="baseline")),
        ):
            if trials:
                lines.append(f"| {robot_cell(robot)} | {label} | {_stats_line(trials)} |")
                summary.append(
                    f"{robot} {label}: on target {sum(map(on_target, trials))}/{len(trials)}, final "
                    f"{fmt(mean(r.get('final_distance_cm') for r in trials))} cm"
                )
    return lines


def fine_tuning_section(rows: Sequence[dict], summary: list[str]) -> list[str]:
    tuned = _select(rows, part="finetune")
    if not tuned:
        return []
    lines = [
        "",
        "## (f) Fine-tuning on the robot (RobotNavigation-v0), simulated robots",
        "",
        "The paper's remedy for units that transfer imperfectly: further training on the robot, one seed per row. "
        "`RobotNavigation-v0` has NavigationGrid-v0's spaces; one step repeats a base move until the navigation node "
        "changes, the camera kept centred by a proportional tracker. Error: the paper's wrong moves per start state "
        "(greedy, the env's starts). Then the grid-trained and the tuned unit in the MAC controller (the paper's "
        "protocol) from the paper's orientations.",
        "",
        "| robot | seed | unit | steps on the robot | Error | reached | backward | MAC: on target | MAC: final (cm) |",
        "|---|---:|---|---:|---:|---:|---:|---|---:|",
    ]
    for r in tuned:
        if r.get("status") == "not_found":
            lines.append(
                f"| {robot_cell(r['robot'])} | {r['seed']} | not run: the landmark is never seen (not_found) | 0 | "
                + " | ".join([NOT_AVAILABLE] * 5)
                + " |"
            )
            summary.append(
                f"{r['robot']} fine-tuning seed {r['seed']}: not run, the landmark is never seen (not_found)"
            )
            continue
        for label, key, steps in (
            ("grid-trained", "before", 0),
            ("fine-tuned", "after", r["steps"]),
            ("from scratch", "scratch", r["steps"]),
        ):
            e = r[key]
            runs = r.get("mac", {}).get(key, [])
            mac_cells = (
                f"{sum(map(on_target, runs))}/{len(runs)} | {fmt(mean(x.get('final_distance_cm') for x in runs))}"
            )
            lines.append(
                f"| {robot_cell(r['robot'])} | {r['seed']} | {label} | {steps} | {fmt(e['error'])} | "
                f"{e['success_rate']:.0%} | {e['backward_fraction']:.0%} | {mac_cells if runs else ' - | -'} |"
            )
        summary.append(
            f"{r['robot']} fine-tuning seed {r['seed']}: Error {fmt(r['before']['error'])} -> "
            f"{fmt(r['after']['error'])} (from scratch {fmt(r['scratch']['error'])})"
        )
    return lines


def other_learners_section(
    rows: Sequence[dict], plan: RobotTestPlan, units: dict, errors: dict, summary: list[str]
) -> list[str]:
    if not plan.other_algos or not _running(plan, "other"):
        return []
    lines = [
        "",
        "## (g) PPO and DQN units in the same controller, simulated robots",
        "",
        f"Units on the grid envs (camera {size_name(OTHER_CAMERA_GRID)}, navigation {size_name(OTHER_NAVIGATION_GRID)})"
        f" with our zoo configs, training seeds 0-{plan.other_seeds - 1}; a pair drives only if both units solved "
        "their grid. Camera test at -90 ... 90 deg (one trial per bearing, the paper's protocol); the full MAC test "
        "on the paper's starts under the paper's protocol and ours.",
        "",
        "| robot | units | seed | camera: aligned | S. error (px) | controller | MAC: on target | final (cm) | "
        "excess mean [range] (cm) | ends |",
        "|---|---|---:|---|---:|---|---|---:|---|---|",
    ]
    for algo in plan.other_algos:
        for seed in range(plan.other_seeds):
            keys = [
                UnitKey(algo, role, g, seed)
                for role, g in (("camera", OTHER_CAMERA_GRID), ("navigation", OTHER_NAVIGATION_GRID))
            ]
            bad = [k.role for k in keys if errors.get(k, (math.nan,))[0] != 0]
            if bad:
                lines.append(f"| all | {algo} | {seed} | unsolved ({', '.join(bad)} unit): not driven | | | | | | |")
                summary.append(f"{algo} seed {seed}: unsolved {', '.join(bad)} unit, not driven")
    for robot in _running(plan, "other"):
        for algo in plan.other_algos:
            for seed in range(plan.other_seeds):
                mine = _select(rows, part="other", robot=robot, camera_algo=algo, camera_seed=seed)
                if not mine:
                    continue
                camera = [r for r in mine if r["kind"] == "camera"]
                ok = [r for r in camera if r.get("success")]
                for name in ("paper", "ours"):
                    mac = [r for r in mine if r["kind"] == "mac" and r["controller_name"] == name]
                    lines.append(
                        f"| {robot_cell(robot)} | {algo} | {seed} | {len(ok)}/{len(camera)} | "
                        f"{fmt(mean(r['pixel_error'] for r in ok))} | {name} | {sum(map(on_target, mac))}/{len(mac)} | "
                        f"{fmt(mean(r.get('final_distance_cm') for r in mac))} | {_excess_range(mac)} | {_ends(mac)} |"
                    )
        for algo in plan.other_algos:
            for name in ("paper", "ours"):
                mac = [r for r in _select(rows, part="other", robot=robot, camera_algo=algo) if r["kind"] == "mac"]
                mac = [r for r in mac if r["controller_name"] == name]
                if mac:
                    summary.append(
                        f"{robot} {algo} units ({name}): on target {sum(map(on_target, mac))}/{len(mac)} over "
                        f"{len({r['camera_seed'] for r in mac})} seeds"
                    )
    return lines


def cost_section(rows: Sequence[dict]) -> list[str]:
    """What the trials cost: per part, the trials and their summed time (each trial's own wall clock in its worker,
    kept in its record), and the wall clock that total takes on 2 workers kept busy; rows made before their seconds
    were kept are counted apart.

    :param rows: the trials' rows.
    """
    timed = [r for r in rows if isinstance(r.get("seconds"), (int, float))]
    if not timed:
        return []
    lines = [
        "",
        "## What the trials cost",
        "",
        "Each trial's own wall clock in its worker (its record's `seconds`: the robot, the controller and the units' "
        "`predict`, not the units' training; it grows with the machine's load), summed per part. Two workers kept "
        "busy take half the total; N workers of a cluster (`--executor ray`, docs/cluster.md) about the total over N.",
        "",
        "| part | trials | time in the workers (min) | per trial (s, mean) |",
        "|---|---:|---:|---:|",
    ]
    for part in PARTS:
        mine = [r["seconds"] for r in timed if r.get("part") == part]
        if mine:
            lines.append(f"| {part} | {len(mine)} | {sum(mine) / 60:,.1f} | {sum(mine) / len(mine):.2f} |")
    total = sum(r["seconds"] for r in timed)
    lines.append(f"| all | {len(timed)} | {total / 60:,.1f} | {total / len(timed):.2f} |")
    lines += ["", f"On 2 workers kept busy these trials take {total / 120:,.0f} min of wall clock."]
    if len(timed) < len(rows):
        lines.append(f"{len(rows) - len(timed)} rows were made before their trials' seconds were kept: not counted.")
    return lines


# ------------------------------------------------------------------------------------------ the document
def simulators_sentence(robots: Sequence[str]) -> str:
    """The document's sentence on where its robots ran: our ray-cast simulator, and MuJoCo for the robots labelled
    "simulated in MuJoCo"."""
    mujoco = [robot for robot in robots if in_mujoco(robot)]
    if not mujoco:
        return "Every robot here is simulated (our ray-cast simulator, `mac_envs.robots`)."
    ours = [robot for robot in robots if robot not in mujoco]
    where = f"{', '.join(ours)} in our ray-cast simulator (`mac_envs.robots`); " if ours else ""
    parts = ", ".join(f"({chr(ord('a') + PARTS.index(part))})" for part in MUJOCO_PARTS)
    return (
        f"Every robot here is simulated: {where}{', '.join(mujoco)} **simulated in MuJoCo** (`mac_envs.mujoco_robots`, "
        "a physics engine we did not write: wheel-ground contact, actuators with inertia, a rendered and shaded "
        f"camera), labelled so in every table. The robots in MuJoCo run parts {parts} with the same unit files; "
        "the ablation, the baselines, fine-tuning and the PPO/DQN units run in our simulator. Where the two "
        "simulators differ for the same controller, measured on the robots: [simulator_gaps.md](simulator_gaps.md)."
    )


def write_report(
    docs: str | Path,
    plan: RobotTestPlan,
    rows: Sequence[dict],
    units: dict[UnitKey, Unit],
    errors: dict[UnitKey, tuple] | None = None,
    command: Sequence[str] = (),
    planned: int | None = None,
) -> dict[str, str]:
    """Write robot_tests.md (robot_tests_quick.md for the quick set) into ``docs``.

    :param docs: the folder the document goes into (created if missing).
    :param plan: the plan the rows come from.
    :param rows: the finished trials' rows (:func:`sb3_mac.experiments.robot_tests.report_row`).
    :param units: the units by key.
    :param errors: per unit key: ``(exhaustive grid error, backward share or None, drawn-move error)``.
    :param command: the command's arguments, shown in the document (absolute paths left out).
    :param planned: the number of trials the plan has; where ``rows`` holds fewer (a run cut short), the document
        says how many are missing, and which parts they belong to.
    :return: ``{"text": the document, "summary": one line per finding}``.
    """
    errors = errors or {}
    summary: list[str] = []
    if planned is not None and len(rows) < planned:
        summary.append(
            f"**Incomplete: {len(rows)} of {planned} planned trials are in this report** (the run was cut short; the "
            "same command resumes it). Tables without rows print n/a; a part with fewer runs than its text says is "
            "partial: read its counts."
        )
    commits = sorted({r.get("commit") for r in rows if r.get("part") == "held_out" and r.get("commit")})
    if commits:
        summary.append(f"The held-out runs were made by commit(s) {', '.join(f'`{c}`' for c in commits)}.")
    shown = "".join(f" {'<path>' if a.startswith('/') else a}" for a in command)  # no machine path in a document
    body = [
        *units_section(units, errors),
        *camera_section(rows, plan, summary),
        *paper_mac_section(rows, plan, summary),
        *held_out_section(rows, plan, summary, errors),
        *ablation_section(rows, plan, errors, summary),
        *baseline_section(rows, plan, summary),
        *fine_tuning_section(rows, summary),
        *other_learners_section(rows, plan, units, errors, summary),
        *cost_section(rows),
    ]
    lines = [
        "# The paper's robot tests, our additions and held-out starts, on simulated robots",
        "",
        f"Generated by `python scripts/robot_tests.py{shown}`; do not edit. The per-trial rows are in "
        "[`data/robot_tests_trials.jsonl`](data/robot_tests_trials.jsonl).",
        simulators_sentence(plan.robots) + " Units trained only on the grid "
        "envs drive every robot with no retraining. Bearings are positive to the left.",
        "",
        "**The paper's protocol is the default** (`sb3_mac.mac.options.PAPER`): the camera image cut uniformly into "
        "the camera unit's nodes, the navigation unit's node read from the head's pan and tilt (the tilt range cut "
        "with the calibrated power law, `PAPER_TILT_CUT_EXPONENT`), both units' moves drawn by Eq. 6 (the only "
        "action selection the paper describes), every action executed as chosen. **Ours** (`OURS`) switches on "
        f"{', '.join(OURS_ADDITIONS)}, and uses gamma-0.9 navigation units (greedy navigation moves are measured "
        "in the ablation and left off). The paper's numbers are set "
        "only beside runs made under its protocol on its starts; claims about our controller are read on the "
        "held-out starts.",
        "",
        "## Findings",
        "",
        *[f"- {line}" for line in summary],
        "",
        *body,
    ]
    lines += ["", "## Pictures", ""]
    for robot in plan.robots:
        lines.append(f"![{robot} trajectories](robot_tests_trajectories_{picture_label(robot)}.png)")
    lines += ["", "![camera frames](robot_tests_frames.png)", ""]
    text = "\n".join(lines) + "\n"
    docs = Path(docs)
    docs.mkdir(parents=True, exist_ok=True)
    (docs / ("robot_tests_quick.md" if plan.quick else "robot_tests.md")).write_text(text)
    return {"text": text, "summary": "\n".join(summary)}


def goal_share(robot: str) -> float:
    """The share of on-target runs our controller's goal asks of a robot: :data:`GOAL_SHARE` in our simulator,
    :data:`MUJOCO_GOAL_SHARE` in MuJoCo."""
    return MUJOCO_GOAL_SHARE if in_mujoco(robot) else GOAL_SHARE


def goal_met(trials: Sequence[dict], ends: dict[str, int] | None = None) -> bool:
    """Whether one robot and navigation unit's held-out runs meet our controller's goal: at least
    :func:`goal_share` of its robot's runs on target and none ending by contact before its goal.

    :param trials: the rows of those runs (not empty; one robot).
    :param ends: their :func:`~sb3_mac.experiments.trial_outcomes.counts`, where the caller has them already.
    """
    c = counts(trials) if ends is None else ends
    return c["on_target"] >= goal_share(trials[0]["robot"]) * c["runs"] and c["bad_contact"] == 0


def held_out_goal_line(rows: Sequence[dict]) -> str | None:
    """One sentence on the held-out goal over every robot and navigation unit in ``rows`` (None without held-out
    rows): how many of the cells meet it, and which do not.

    :param rows: the rows of ``docs/data/robot_tests_trials.jsonl``.
    """
    held = _select(rows, part="held_out")
    cells = sorted({(r["robot"], tuple(r["navigation_grid"])) for r in held})
    if not cells:
        return None
    failing = [f"{robot} {size_name(grid)}" for robot, grid in cells
               if not goal_met(_select(held, robot=robot, navigation_grid=grid))]  # fmt: skip
    verdict = "met in every cell" if not failing else f"**not met**: it fails for {', '.join(failing)}"
    return (
        f"Our controller's goal on the held-out starts (at least {GOAL_SHARE:.0%} of the runs of every robot and "
        f"navigation unit within {WITHIN_CM:g} cm of the goal-entry distance, {MUJOCO_GOAL_SHARE:.0%} in MuJoCo, "
        "none ending by contact before it) is "
        f"{verdict} ({len(cells) - len(failing)} of {len(cells)} robot x navigation cells meet it)."
    )


def results_summary(rows: Sequence[dict]) -> list[str]:
    """The robot tests' findings RESULTS.md quotes, as markdown lines, from the committed rows (one set of numbers
    in both documents): our controller on the held-out starts, the ablation's effects, the hand-coded baseline,
    fine-tuning, PPO and DQN.

    :param rows: the rows of ``docs/data/robot_tests_trials.jsonl`` (:func:`read_rows`).
    """
    robots = list(dict.fromkeys(r["robot"] for r in rows))
    goal = held_out_goal_line(rows)
    lines = [f"- {goal}"] if goal else []
    for robot in robots:
        held = _select(rows, part="held_out", robot=robot)
        if held:
            navs = sorted({tuple(r["navigation_grid"]) for r in held})
            cells = []
            for grid in navs:
                c = counts(_select(held, navigation_grid=grid))
                cells.append(
                    f"{size_name(grid)} {c['on_target']}/{c['runs']} (contact before the goal {c['bad_contact']})"
                )
            lines.append(
                f"- **{robot} ({simulated(robot)}), ours on held-out starts**, on target per navigation unit: "
                + "; ".join(cells)
            )
        base = _select(rows, part="baseline", robot=robot, controller="baseline")
        if base:
            lines.append(
                f"- {robot} ({simulated(robot)}), hand-coded baseline: on target "
                f"{sum(map(on_target, base))}/{len(base)}, mean final "
                f"{fmt(mean(r.get('final_distance_cm') for r in base))} cm"
            )
        for r in _select(rows, part="finetune", robot=robot):
            if r.get("status") != "not_found":
                lines.append(
                    f"- {robot} ({simulated(robot)}), fine-tuning seed {r['seed']}: Error "
                    f"{fmt(r['before']['error'])} -> {fmt(r['after']['error'])} after {r['steps']} steps (from "
                    f"scratch {fmt(r['scratch']['error'])})"
                )
        for algo in sorted({r["camera_algo"] for r in _select(rows, part="other", robot=robot)}):
            mac = [r for r in _select(rows, part="other", robot=robot, camera_algo=algo) if r["kind"] == "mac"]
            for name in ("paper", "ours"):
                mine = [r for r in mac if r["controller_name"] == name]
                if mine:
                    lines.append(
                        f"- {robot} ({simulated(robot)}), {algo} units, {name} controller: on target "
                        f"{sum(map(on_target, mine))}/{len(mine)} over {len({r['camera_seed'] for r in mine})} seeds"
                    )
    return lines


# ------------------------------------------------------------------------------------------ pictures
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


class _PosesRecord:
    def __init__(self, row):
        from sb3_mac.mac import Trajectory

        # Rotated by the start bearing, so that every run's landmark is at the same point, straight ahead.
        self.status = row["status"]
        c, s = math.cos(math.radians(-row["angle"])), math.sin(math.radians(-row["angle"]))
        self.trajectory = Trajectory(
            poses=[(c * x - s * y, s * x + c * y, h - row["angle"]) for x, y, h in row["poses"]]
        )


def pictures(docs: str | Path, plan: RobotTestPlan, rows: Sequence[dict], units: dict[UnitKey, Unit]) -> None:
    """The trajectories of the paper-start runs that kept their poses (one picture per robot) and one run's
    camera frames.

    :param docs: the folder the pictures go into.
    :param plan: the plan.
    :param rows: the finished trials' rows.
    :param units: the units by key.
    """
    from sb3_mac.experiments.simulators import close_robot, load_robot_profile, make_robot
    from sb3_mac.experiments.unit_training import PAPER_NAVIGATION_GAMMA
    from sb3_mac.mac import LandmarkRecognizer
    from sb3_mac.plotting import frame_strip, plot_trajectories

    docs = Path(docs)
    suffix = "_quick" if plan.quick else ""
    for robot in plan.robots:
        kept = [r for r in _select(rows, part="paper", robot=robot) if r.get("poses")]
        runs = [(f"{r['angle']} deg: {r['status']}", _PosesRecord(r)) for r in sorted(kept, key=lambda r: r["angle"])]
        landmark = (math.hypot(*kept[0]["landmark_xy"]), 0.0) if kept else None
        grids = (size_name(kept[0]["camera_grid"]), size_name(kept[0]["navigation_grid"])) if kept else ("?", "?")
        plot_trajectories(
            runs,
            docs / f"robot_tests_trajectories_{picture_label(robot)}{suffix}.png",
            f"{robot} ({simulated(robot)}), the paper's protocol: camera {grids[0]}, navigation {grids[1]}\n"
            "(each run rotated by its start bearing)",
            landmark,
        )
    robot_name = "aibo" if "aibo" in plan.robots else plan.robots[0]
    profile = load_robot_profile(robot_name)
    robot = _FrameKeeper(make_robot(profile, 45.0, seed=0))
    camera_grid, navigation_grid = PICTURE_UNITS if not plan.quick else (plan.mac_cameras[0], plan.navigation_sizes[0])
    camera_unit = units[UnitKey("foster_ac", "camera", camera_grid)]
    navigation_unit = units[UnitKey("foster_ac", "navigation", navigation_grid, 0, PAPER_NAVIGATION_GAMMA)]
    seed_draws(0, (load_unit(camera_unit), load_unit(navigation_unit)))
    try:
        record = controller_for(camera_unit, navigation_unit, options=PAPER).run(robot, max_steps=plan.max_steps)
    finally:
        close_robot(robot)  # a MuJoCo robot's renderer (the frames are kept)
    recognizer = LandmarkRecognizer.from_profile(profile)
    picks = np.linspace(0, len(robot.frames) - 1, 6).round().astype(int)
    frames = [robot.frames[i] for i in picks]
    frame_strip(
        frames,
        [(d.x_px, d.y_px) for d in map(recognizer.detect, frames)],
        [f"frame {i}" for i in picks],
        docs / f"robot_tests_frames{suffix}.png",
        f"{robot_name} ({simulated(robot_name)}), landmark at 45 deg, the paper's protocol: {record.status}, final "
        f"{record.final_distance_cm:.1f} cm (x: detected centre, +: image centre)",
    )
