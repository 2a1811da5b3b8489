"""The plan of the paper's robot tests: which robots, sizes, bearings and seeds (:class:`RobotTestPlan`), the
units they need (:func:`unit_jobs`) and every trial (:func:`trial_specs`). Run by
:func:`sb3_mac.experiments.robot_tests.main`; reported by :mod:`sb3_mac.experiments.robot_tests_report`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from mac_envs.contract import CAMERA_GRIDS, NAVIGATION_GRIDS, ROBOT_TEST_MAX_TICKS
from sb3_mac.experiments import paper
from sb3_mac.experiments.robot_trials import SELECTIONS, FineTune, TrialSpec, Unit, camera_budget
from sb3_mac.experiments.unit_training import NAVIGATION_GAMMA
from sb3_mac.mac.robot import Start

#: Fine-tuning (RobotNavigation-v0) and the coupling/baseline comparison: these robots (by the profile's name, so
#: a profile file of that name given by path too), this navigation grid.
FINE_TUNE_ROBOTS = ("aibo", "peoplebot")
FINE_TUNE_GRID = (9, 7)
#: PPO and DQN units (our zoo configs) in the same controller: camera 20x20, navigation 21x21.
OTHER_ALGOS = ("ppo", "dqn")
OTHER_CAMERA_GRID = (20, 20)
OTHER_NAVIGATION_GRID = (21, 21)
#: Seeds per orientation of the coupling and hand-coded-baseline comparison (c), against the concurrent runs of
#: (b) with the same seeds.
COMPARISON_SEEDS = 2
#: The runs the pictures show.
PICTURE_SELECTION = "sampled"
#: The quick set's FosterAC units (the default set's settings, small budgets); the default set trains with
#: sb3_mac.experiments.unit_training.mac_unit_training.
QUICK_TRAINING = {
    "camera": dict(n_timesteps=20_000, config="defaults", eval_freq=5_000, stop_when_solved=True),
    "navigation": dict(
        n_timesteps=20_000,
        config="defaults",
        hyperparams={"gamma": NAVIGATION_GAMMA},
        eval_freq=20_000,
        stop_when_solved=False,
    ),
}


@dataclass(frozen=True)
class RobotTestPlan:
    """What one invocation of the robot tests runs.

    :param robots: the robot profiles (names or paths).
    :param quick: the smoke set (few sizes, angles and seeds; its own report name).
    :param camera_sizes: the camera units' grids.
    :param navigation_sizes: the navigation units' grids.
    :param mac_cameras: the camera units of the full MAC test.
    :param camera_angles: the camera test's landmark bearings.
    :param orientations: the full MAC test's start bearings.
    :param seeds: camera-test seeds per bearing.
    :param mac_seeds: full-MAC-test seeds per orientation, sampled moves.
    :param greedy_seeds: full-MAC-test seeds per orientation, greedy moves.
    :param fine_tune_steps: fine-tuning steps (0: none).
    :param max_steps: the tick limit of a full MAC run.
    :param other_algos: PPO/DQN units beside FosterAC's.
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
    greedy_seeds: int
    fine_tune_steps: int
    max_steps: int
    other_algos: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("seeds", "mac_seeds", "max_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"RobotTestPlan.{name} must be a positive integer, got {value!r}")
        for name in ("greedy_seeds", "fine_tune_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"RobotTestPlan.{name} must be an integer >= 0, got {value!r}")
        unknown = set(self.other_algos) - set(OTHER_ALGOS)
        if unknown:
            raise ValueError(f"RobotTestPlan.other_algos: expected some of {OTHER_ALGOS}, got {sorted(unknown)}")


def plan_from_args(args: argparse.Namespace) -> RobotTestPlan:
    """The plan of a command line (:func:`parse_args`); an unknown robot raises ``ValueError`` listing the known.
    A number not given (None) takes the default of its set (default or quick); one given is used as it is, 0
    included (``--fine-tune-steps 0``: no fine-tuning).

    :param args: the parsed arguments.
    """
    from mac_envs.robots import known_profiles, load_profile

    robots = tuple(args.robots or known_profiles())
    for name in robots:
        load_profile(name)  # an unknown name fails here, listing the known ones
    quick = bool(args.quick)

    def given(value, default: int, quick_default: int) -> int:  # None: not given; 0 is a value, never the default
        return (quick_default if quick else default) if value is None else value

    if quick:
        sizes = dict(camera_sizes=((5, 5),), navigation_sizes=((9, 7),), mac_cameras=((5, 5),))
        angles = dict(camera_angles=(-120, 0, 90), orientations=(0,))
    else:
        sizes = dict(camera_sizes=CAMERA_GRIDS, navigation_sizes=NAVIGATION_GRIDS, mac_cameras=((5, 5), (20, 20)))
        angles = dict(camera_angles=paper.CAMERA_TEST_ANGLES, orientations=paper.MAC_TEST_ORIENTATIONS)
    return RobotTestPlan(
        robots=robots,
        quick=quick,
        **sizes,
        **angles,
        seeds=given(args.seeds, 5, 1),
        mac_seeds=given(args.mac_seeds, 5, 1),
        greedy_seeds=given(args.greedy_seeds, 0, 1),  # the smoke run covers both move selections
        fine_tune_steps=given(args.fine_tune_steps, 1000, 12),
        max_steps=given(args.max_steps, ROBOT_TEST_MAX_TICKS, 300),
        other_algos=() if quick else tuple(args.other_algos),
    )


# ------------------------------------------------------------------------------------------ units
def unit_jobs(plan: RobotTestPlan, folder: str | Path) -> list[tuple]:
    """The unit trainings of a plan: ``(algo, role, grid, train_unit keyword arguments or None, folder)``.

    :param plan: the plan.
    :param folder: the unit cache.
    """
    training = QUICK_TRAINING if plan.quick else {}
    jobs = [("foster_ac", "camera", g, training.get("camera"), folder) for g in plan.camera_sizes]
    jobs += [("foster_ac", "navigation", g, training.get("navigation"), folder) for g in plan.navigation_sizes]
    for algo in plan.other_algos:
        jobs += [
            (algo, "camera", OTHER_CAMERA_GRID, None, folder),
            (algo, "navigation", OTHER_NAVIGATION_GRID, None, folder),
        ]
    return jobs


# ------------------------------------------------------------------------------------------ trials
def trial_specs(
    plan: RobotTestPlan,
    units: dict[tuple[str, tuple[int, int]], Unit],
    other_units: dict[tuple[str, str], Unit],
) -> list[TrialSpec]:
    """The plan's trials, in report order: per robot the camera test, the full MAC test (greedy, then sampled
    moves), threshold coupling and the hand-coded baseline, fine-tuning, then the other learners' units.

    :param plan: the plan.
    :param units: FosterAC's units by ``(role, grid)``.
    :param other_units: the other learners' units by ``(algo, role)``.
    """
    from mac_envs.robots import load_profile

    specs: list[TrialSpec] = []

    def mac_trials(robot, camera, navigation, n_seeds, keep=False, kind="mac", **extra) -> list[TrialSpec]:
        """The full MAC test's trials from every orientation (``keep``: the first seed keeps its poses)."""
        return [
            TrialSpec(kind, robot, Start(angle, None, seed), camera, navigation, plan.max_steps,
                      keep_poses=keep and seed == 0, **extra)
            for angle in plan.orientations
            for seed in range(n_seeds)
        ]  # fmt: skip

    nav0 = units["navigation", plan.navigation_sizes[0]]
    last_camera = units["camera", plan.mac_cameras[-1]]
    for robot in plan.robots:
        budget = camera_budget(load_profile(robot))
        for grid in plan.camera_sizes:
            for angle in plan.camera_angles:
                for seed in range(plan.seeds):
                    specs.append(
                        TrialSpec("camera", robot, Start(angle, None, seed), units["camera", grid], nav0, budget)
                    )
        pictured = plan.mac_cameras[-1], plan.navigation_sizes[len(plan.navigation_sizes) // 2], PICTURE_SELECTION
        for selection in SELECTIONS:
            n_seeds = plan.mac_seeds if selection == "sampled" else plan.greedy_seeds
            for camera_grid in plan.mac_cameras:
                for navigation_grid in plan.navigation_sizes:
                    keep = (camera_grid, navigation_grid, selection) == pictured
                    specs += mac_trials(
                        robot,
                        units["camera", camera_grid],
                        units["navigation", navigation_grid],
                        n_seeds,
                        keep=keep,
                        selection=selection,
                    )
        # threshold coupling and the hand-coded baseline, beside concurrent coupling (the MAC test's own runs)
        compare_seeds = min(plan.mac_seeds, COMPARISON_SEEDS)
        compare_nav = units["navigation", FINE_TUNE_GRID]
        specs += mac_trials(robot, last_camera, compare_nav, compare_seeds, coupling="threshold", selection="sampled")
        specs += mac_trials(robot, last_camera, compare_nav, compare_seeds, kind="baseline")
        fine_tuned = load_profile(robot).name in FINE_TUNE_ROBOTS[: 1 if plan.quick else None]  # a path too
        if fine_tuned and plan.fine_tune_steps > 0:
            settings = FineTune(
                steps=plan.fine_tune_steps,
                starts=((0.0, 1.0), (45.0, 1.0)) if plan.quick else None,
                orientations=plan.orientations,
                **(dict(max_moves=5, max_episode_steps=6) if plan.quick else {}),
            )
            specs.append(
                TrialSpec("finetune", robot, Start(0, None, 0), last_camera, compare_nav, plan.max_steps,
                          fine_tune=settings)
            )  # fmt: skip
        for algo in sorted({a for a, _ in other_units}):
            camera, navigation = other_units[algo, "camera"], other_units[algo, "navigation"]
            other_budget = camera_budget(load_profile(robot))
            for angle in [a for a in plan.camera_angles if abs(a) <= 90]:
                specs.append(TrialSpec("camera", robot, Start(angle, None, 0), camera, navigation, other_budget))
            for selection in SELECTIONS:
                n_seeds = plan.mac_seeds if selection == "sampled" else plan.greedy_seeds
                specs += mac_trials(robot, camera, navigation, n_seeds, selection=selection)
    return specs
