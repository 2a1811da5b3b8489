"""The plan of the robot tests: which robots, sizes, starts, controllers and unit seeds (:class:`RobotTestPlan`),
the units they need (:func:`unit_jobs`) and every trial (:func:`trial_specs`). Run by
:func:`sb3_mac.experiments.robot_tests.main`; reported by :mod:`sb3_mac.experiments.robot_tests_report`.

Every trial is tagged with the part of the report it belongs to (:data:`PARTS`):

- ``"camera"``: the camera test (Tables 5-11) on the paper's bearings, the paper's protocol and ours;
- ``"paper"``: the full MAC test (Tables 12-14) on the paper's starts, under the paper's protocol (its units
  trained with :data:`~sb3_mac.experiments.unit_training.PAPER_NAVIGATION_GAMMA`);
- ``"held_out"``: our controller (:data:`~sb3_mac.mac.options.OURS`, gamma-0.9 units) on the held-out starts,
  every navigation unit of 9x7 and larger, units of several training seeds: the claim about our controller;
- ``"ablation"``: on the held-out starts, the paper's protocol, each addition of ours switched on alone, then
  all of them, per robot;
- ``"baseline"``: threshold coupling and the hand-coded controller beside the paper-start MAC runs;
- ``"finetune"``: the navigation unit fine-tuned on RobotNavigation-v0;
- ``"other"``: PPO and DQN units (several seeds) in the same controller.

A robot in MuJoCo runs the parts that test platform independence (:data:`MUJOCO_PARTS`: the camera test, the
paper-start MAC test and our controller on the held-out starts, with the same unit files); the ablation, the
baselines, fine-tuning and the PPO/DQN units run on our simulator's robots (:func:`robot_parts`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from mac_envs.contract import CAMERA_GRIDS, NAVIGATION_GRIDS, ROBOT_TEST_MAX_TICKS
from sb3_mac.experiments import paper
from sb3_mac.experiments.robot_trials import FineTune, TrialSpec, Unit, camera_budget
from sb3_mac.experiments.start_sets import held_out_starts, paper_starts
from sb3_mac.experiments.unit_training import NAVIGATION_GAMMA, PAPER_NAVIGATION_GAMMA
from sb3_mac.mac.options import ADDITIONS, OURS, PAPER, ControllerOptions
from sb3_mac.mac.robot import Start

#: The parts of the report a trial belongs to (see the module docstring).
PARTS = ("camera", "paper", "held_out", "ablation", "baseline", "finetune", "other")
#: The parts a robot in MuJoCo runs: the same unit files through the camera test, the paper-start MAC test and our
#: controller's held-out starts (what a second simulator can confirm or refute of the platform-independence claim).
MUJOCO_PARTS = ("camera", "paper", "held_out")
#: Fine-tuning (RobotNavigation-v0) and the coupling/baseline comparison: these robots (by the profile's name, so
#: a profile file of that name given by path too), this navigation grid.
FINE_TUNE_ROBOTS = ("aibo", "peoplebot")
FINE_TUNE_GRID = (9, 7)
#: PPO and DQN units (our zoo configs) in the same controller: camera 20x20, navigation 21x21.
OTHER_ALGOS = ("ppo", "dqn")
OTHER_CAMERA_GRID = (20, 20)
OTHER_NAVIGATION_GRID = (21, 21)
#: The camera units of the full MAC test and of the held-out runs.
MAC_CAMERAS = ((5, 5), (20, 20))
#: The navigation units our controller's goal is read on (9x7 and larger).
HELD_OUT_NAVIGATION = tuple(g for g in NAVIGATION_GRIDS if g[0] * g[1] >= 9 * 7)
#: The ablation's navigation units (a coarse and a fine one).
ABLATION_NAVIGATION = ((9, 7), (21, 21))
#: The ablation's name of the gamma-0.9 navigation units (an addition of ours that is not a controller option).
GAMMA_ADDITION = "gamma_0.9"
#: The run the pictures show: the paper-start runs of these units.
PICTURE_UNITS = ((20, 20), (11, 11))
#: The quick set's FosterAC units (the default set's settings, small budgets).
QUICK_TRAINING = {
    "camera": dict(n_timesteps=20_000, config="defaults", eval_freq=5_000, stop_when_solved=True),
    "navigation": dict(n_timesteps=20_000, config="defaults", eval_freq=20_000, stop_when_solved=False),
}


@dataclass(frozen=True)
class UnitKey:
    """Which unit: algorithm, role, grid, training seed and (FosterAC navigation units) the discount."""

    algo: str
    role: str
    grid: tuple[int, int]
    seed: int = 0
    gamma: float | None = None


@dataclass(frozen=True)
class RobotTestPlan:
    """What one invocation of the robot tests runs.

    :param robots: the robot profiles (names or paths).
    :param quick: the smoke set (few sizes, angles and seeds; its own report name).
    :param camera_sizes: the camera test's camera units.
    :param navigation_sizes: the paper-start full MAC test's navigation units.
    :param mac_cameras: the camera units of the full MAC test and of the held-out runs.
    :param camera_angles: the camera test's landmark bearings.
    :param orientations: the full MAC test's start bearings.
    :param seeds: camera-test trials per bearing (the paper: 5).
    :param mac_seeds: full-MAC-test trials per orientation (the paper: 5, so 25 runs per cell).
    :param unit_seeds: training seeds of the held-out runs' units (our controller's claim).
    :param held_out_navigation: the held-out runs' navigation units.
    :param ablation_navigation: the ablation's navigation units.
    :param held_out: the held-out starts (empty: no held-out part, no ablation).
    :param comparison_seeds: trials per orientation of threshold coupling and the hand-coded baseline.
    :param fine_tune_steps: fine-tuning steps (0: none).
    :param fine_tune_seeds: fine-tuning seeds per robot.
    :param max_steps: the tick limit of a full MAC run.
    :param other_algos: PPO/DQN units beside FosterAC's.
    :param other_seeds: training seeds of each of those.
    """

    robots: tuple[str, ...]
    quick: bool
    camera_sizes: tuple[tuple[int, int], ...]
    navigation_sizes: tuple[tuple[int, int], ...]
    mac_cameras: tuple[tuple[int, int], ...]
    camera_angles: tuple[int, ...]
    orientations: tuple[int, ...]
    seeds: int
    mac_seeds: int
    unit_seeds: tuple[int, ...]
    held_out_navigation: tuple[tuple[int, int], ...]
    ablation_navigation: tuple[tuple[int, int], ...]
    held_out: tuple[Start, ...]
    comparison_seeds: int
    fine_tune_steps: int
    fine_tune_seeds: int
    max_steps: int
    other_algos: tuple[str, ...] = ()
    other_seeds: int = 3

    def __post_init__(self) -> None:
        for name in ("seeds", "mac_seeds", "max_steps", "comparison_seeds", "fine_tune_seeds", "other_seeds"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"RobotTestPlan.{name} must be a positive integer, got {value!r}")
        if (
            isinstance(self.fine_tune_steps, bool)
            or not isinstance(self.fine_tune_steps, int)
            or self.fine_tune_steps < 0
        ):
            raise ValueError(f"RobotTestPlan.fine_tune_steps must be an integer >= 0, got {self.fine_tune_steps!r}")
        if not self.unit_seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in self.unit_seeds):
            raise ValueError(f"RobotTestPlan.unit_seeds must be training seeds >= 0, got {self.unit_seeds!r}")
        unknown = set(self.other_algos) - set(OTHER_ALGOS)
        if unknown:
            raise ValueError(f"RobotTestPlan.other_algos: expected some of {OTHER_ALGOS}, got {sorted(unknown)}")


def plan_from_args(args: argparse.Namespace) -> RobotTestPlan:
    """The plan of a command line (:func:`sb3_mac.experiments.robot_tests.parse_args`): robots of either simulator
    (:func:`sb3_mac.experiments.simulators.load_robot_profile`; by default our simulator's shipped ones); an unknown
    robot raises ``ValueError`` listing the known. A number not given (None) takes the default of its set (default
    or quick); one given is used as it is, 0 included (``--fine-tune-steps 0``: no fine-tuning).

    :param args: the parsed arguments.
    """
    from mac_envs.robots import known_profiles
    from sb3_mac.experiments.simulators import load_robot_profile

    robots = tuple(args.robots or known_profiles())  # by default our simulator's; MuJoCo's by name (--robots)
    for name in robots:
        load_robot_profile(name)  # either simulator's; an unknown name fails here, listing the known ones
    quick = bool(args.quick)

    def given(value, default: int, quick_default: int) -> int:  # None: not given; 0 is a value, never the default
        return (quick_default if quick else default) if value is None else value

    unit_seeds = given(args.unit_seeds, 3, 1)
    if quick:
        sizes = dict(camera_sizes=((5, 5),), navigation_sizes=((9, 7),), mac_cameras=((5, 5),))
        held_out = () if args.no_held_out else tuple(held_out_starts()[:2])
        more = dict(held_out_navigation=((9, 7),), ablation_navigation=((9, 7),), held_out=held_out)
        angles = dict(camera_angles=(-120, 0, 90), orientations=(0,))
    else:
        sizes = dict(camera_sizes=CAMERA_GRIDS, navigation_sizes=NAVIGATION_GRIDS, mac_cameras=MAC_CAMERAS)
        more = dict(
            held_out_navigation=HELD_OUT_NAVIGATION,
            ablation_navigation=ABLATION_NAVIGATION,
            held_out=() if args.no_held_out else tuple(held_out_starts()),
        )
        angles = dict(camera_angles=paper.CAMERA_TEST_ANGLES, orientations=paper.MAC_TEST_ORIENTATIONS)
    return RobotTestPlan(
        robots=robots,
        quick=quick,
        **sizes,
        **more,
        **angles,
        seeds=given(args.seeds, 5, 1),
        mac_seeds=given(args.mac_seeds, 5, 1),
        unit_seeds=tuple(range(unit_seeds)),
        comparison_seeds=given(args.comparison_seeds, 3, 1),
        fine_tune_steps=given(args.fine_tune_steps, 1000, 12),
        fine_tune_seeds=given(args.fine_tune_seeds, 3, 1),
        max_steps=given(args.max_steps, ROBOT_TEST_MAX_TICKS, 300),
        other_algos=() if quick else tuple(args.other_algos),
        other_seeds=given(args.other_seeds, 3, 1),
    )


def robot_parts(robot: str) -> tuple[str, ...]:
    """The parts of the report (:data:`PARTS`) a robot runs: every part in our simulator, :data:`MUJOCO_PARTS` in
    MuJoCo.

    :param robot: a profile's name or path (:func:`sb3_mac.experiments.simulators.simulator_of`).
    """
    from sb3_mac.experiments.simulators import MUJOCO, simulator_of

    return MUJOCO_PARTS if simulator_of(robot) == MUJOCO else PARTS


# ------------------------------------------------------------------------------------------ units
def unit_keys(plan: RobotTestPlan) -> list[UnitKey]:
    """Every unit a plan drives, each once, in a stable order."""
    keys = [UnitKey("foster_ac", "camera", g) for g in plan.camera_sizes]
    keys += [UnitKey("foster_ac", "camera", g, s) for g in plan.mac_cameras for s in plan.unit_seeds]
    keys += [UnitKey("foster_ac", "navigation", g, 0, PAPER_NAVIGATION_GAMMA) for g in plan.navigation_sizes]
    if plan.held_out:
        for gamma, grids in (
            (NAVIGATION_GAMMA, plan.held_out_navigation),
            (PAPER_NAVIGATION_GAMMA, plan.ablation_navigation),
        ):
            keys += [UnitKey("foster_ac", "navigation", g, s, gamma) for g in grids for s in plan.unit_seeds]
    keys += (
        [UnitKey("foster_ac", "navigation", FINE_TUNE_GRID, 0, PAPER_NAVIGATION_GAMMA)] if plan.fine_tune_steps else []
    )
    for algo in plan.other_algos:
        for seed in range(plan.other_seeds):
            keys += [
                UnitKey(algo, "camera", OTHER_CAMERA_GRID, seed),
                UnitKey(algo, "navigation", OTHER_NAVIGATION_GRID, seed),
            ]
    return list(dict.fromkeys(keys))


def unit_jobs(plan: RobotTestPlan, folder: str | Path) -> list[tuple]:
    """The unit trainings of a plan: ``(UnitKey, train_unit keyword arguments, folder)``, each unit once.

    :param plan: the plan.
    :param folder: the unit cache.
    """
    from sb3_mac.experiments.unit_training import mac_unit_training

    jobs = []
    for key in unit_keys(plan):
        if plan.quick and key.algo == "foster_ac":
            settings = dict(QUICK_TRAINING[key.role])
            if key.gamma is not None:
                settings["hyperparams"] = {"gamma": key.gamma}
        elif key.gamma is not None:
            settings = mac_unit_training(key.algo, key.role, key.grid, navigation_gamma=key.gamma)
        else:
            settings = mac_unit_training(key.algo, key.role, key.grid)
        jobs.append((key, settings, folder))
    return jobs


# ------------------------------------------------------------------------------------------ trials
def ablation_controllers() -> list[tuple[str, ControllerOptions, float]]:
    """The ablation's controllers ``(name, options, navigation units' gamma)``: the paper's protocol (gamma-0.7
    units), each addition alone (the gamma-0.9 units are :data:`GAMMA_ADDITION`), then all together (ours)."""
    rows = [("paper", PAPER, PAPER_NAVIGATION_GAMMA)]
    rows += [(f"paper+{name}", PAPER.with_(**{name: True}), PAPER_NAVIGATION_GAMMA) for name in ADDITIONS]
    rows += [(f"paper+{GAMMA_ADDITION}", PAPER, NAVIGATION_GAMMA), ("ours", OURS, NAVIGATION_GAMMA)]
    return rows


def trial_specs(
    plan: RobotTestPlan, units: dict[UnitKey, Unit], unsolved: frozenset[UnitKey] = frozenset()
) -> list[tuple[str, str, TrialSpec]]:
    """The plan's trials, in report order, each as ``(part, controller name, spec)`` (:data:`PARTS`; the
    controller's name is the ablation's, e.g. ``"paper+veto"``, ``"paper+gamma_0.9"``, ``"ours"``). A unit that
    did not solve its grid drives nothing: its trials are left out (the report lists it as unsolved).

    :param plan: the plan.
    :param units: every unit of :func:`unit_keys` by its key.
    :param unsolved: the units whose exhaustive grid error at the end of training was not 0.
    """
    from sb3_mac.experiments.simulators import load_robot_profile

    out: list[tuple[str, str, TrialSpec]] = []
    paper_gamma = PAPER_NAVIGATION_GAMMA

    def unit(role, grid, seed=0, gamma=None, algo="foster_ac") -> Unit:
        return units[UnitKey(algo, role, grid, seed, gamma)]

    def mac(part, name, robot, camera, navigation, starts, options, keep=False, kind="mac", coupling="concurrent"):
        for start in starts:
            spec = TrialSpec(kind, robot, start, camera, navigation, plan.max_steps, coupling=coupling,
                             options=options, keep_poses=keep and start.seed == 0)  # fmt: skip
            out.append((part, name, spec))

    def held_out_camera(index: int) -> tuple[int, int]:  # the held-out starts alternate the camera units
        return plan.mac_cameras[index % len(plan.mac_cameras)]

    starts = paper_starts(plan.mac_seeds)
    starts = [s for s in starts if s.bearing_deg in plan.orientations]
    nav_for_camera_test = unit("navigation", plan.navigation_sizes[0], 0, paper_gamma)
    for robot in plan.robots:
        budget = camera_budget(load_robot_profile(robot))
        for name, options in (("paper", PAPER), ("ours", OURS)):
            for grid in plan.camera_sizes:
                for angle in plan.camera_angles:
                    for seed in range(plan.seeds):
                        spec = TrialSpec("camera", robot, Start(angle, None, seed), unit("camera", grid),
                                         nav_for_camera_test, budget, options=options)  # fmt: skip
                        out.append(("camera", name, spec))
        for camera_grid in plan.mac_cameras:
            for navigation_grid in plan.navigation_sizes:
                keep = (camera_grid, navigation_grid) == PICTURE_UNITS or plan.quick
                navigation = unit("navigation", navigation_grid, 0, paper_gamma)
                mac("paper", "paper", robot, unit("camera", camera_grid), navigation, starts, PAPER, keep)
        if plan.held_out:
            for seed in plan.unit_seeds:
                for navigation_grid in plan.held_out_navigation:
                    for i, start in enumerate(plan.held_out):
                        camera = unit("camera", held_out_camera(i), seed)
                        navigation = unit("navigation", navigation_grid, seed, NAVIGATION_GAMMA)
                        mac("held_out", "ours", robot, camera, navigation, [start], OURS)
            for name, options, gamma in ablation_controllers():
                if name == "ours":
                    continue  # the held-out runs of seed 0 are the ablation's "all together"
                seeds = plan.unit_seeds if name == "paper" else plan.unit_seeds[:1]  # paper: the tie-break's too
                for seed in seeds:
                    for navigation_grid in plan.ablation_navigation:
                        for i, start in enumerate(plan.held_out):
                            camera = unit("camera", held_out_camera(i), seed)
                            navigation = unit("navigation", navigation_grid, seed, gamma)
                            mac("ablation", name, robot, camera, navigation, [start], options)
        # threshold coupling and the hand-coded baseline, beside the paper-start runs of the same units
        compare_camera, compare_nav = (
            unit("camera", plan.mac_cameras[-1]),
            unit("navigation", FINE_TUNE_GRID, 0, paper_gamma),
        )
        compare_starts = [s for s in starts if s.seed < plan.comparison_seeds]
        mac("baseline", "paper", robot, compare_camera, compare_nav, compare_starts, PAPER, coupling="threshold")
        mac("baseline", "hand-coded", robot, compare_camera, compare_nav, compare_starts, PAPER, kind="baseline")
        fine_tuned = load_robot_profile(robot).name in FINE_TUNE_ROBOTS[: 1 if plan.quick else None]  # a path too
        if fine_tuned and plan.fine_tune_steps > 0:
            settings = FineTune(
                steps=plan.fine_tune_steps,
                starts=((0.0, 1.0), (45.0, 1.0)) if plan.quick else None,
                orientations=plan.orientations,
                **(dict(max_moves=5, max_episode_steps=6) if plan.quick else {}),
            )
            for seed in range(plan.fine_tune_seeds):
                spec = TrialSpec("finetune", robot, Start(0, None, seed), compare_camera, compare_nav, plan.max_steps,
                                 fine_tune=settings)  # fmt: skip
                out.append(("finetune", "paper", spec))
        for algo in plan.other_algos:
            for seed in range(plan.other_seeds):
                camera = unit("camera", OTHER_CAMERA_GRID, seed, algo=algo)
                navigation = unit("navigation", OTHER_NAVIGATION_GRID, seed, algo=algo)
                for angle in [a for a in plan.camera_angles if abs(a) <= 90]:
                    spec = TrialSpec("camera", robot, Start(angle, None, 0), camera, navigation, budget)
                    out.append(("other", "paper", spec))
                mac("other", "paper", robot, camera, navigation, starts, PAPER)
                mac("other", "ours", robot, camera, navigation, starts, OURS)
    left_out = {units[key].digest for key in unsolved}
    parts = {robot: robot_parts(robot) for robot in plan.robots}
    return [
        t
        for t in out
        if t[0] in parts[t[2].profile] and t[2].camera.digest not in left_out and t[2].navigation.digest not in left_out
    ]
