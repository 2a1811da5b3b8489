"""The paper end to end (``scripts/reproduce_paper.py``): train, select, evaluate under two protocols, robot tests,
all under the paper's protocol.

1. **Training** through the one experiment runner (:func:`sb3_mac.experiments.run_all`, the zoo's own
   training, as ``python -m sb3_mac.train``): every paper size of both units x gamma in {0.6, 0.7, 0.9}
   x 5 seeds, FosterAC's class defaults otherwise (``config="defaults"``: winner mode, beta = 2), each
   for a fixed budget per size (:data:`BUDGETS`), never stopped early.
2. **Selection**: the best network per size (:func:`select_best`), by the paper's rule (the lowest error);
   our drawn-move tie-break is an option.
3. **Tables 3-4** under two test-start protocols (:func:`protocol_errors`): exhaustive (every non-goal
   start) and the paper's (a random ceil(nx*ny/2) of them, many draws).
4. **Robot tests** (Tables 5-14) with the selected units on the paper's two robots, as
   :class:`~sb3_mac.experiments.robot_trials.TrialSpec` trials (:func:`robot_trial_specs`) kept in one
   trial record (:func:`run_robot_trials`), so a killed run resumes where it stopped. Every trial runs the
   paper's controller (:data:`~sb3_mac.mac.options.PAPER`) at the paper's counts: 7 bearings x 5 trials per
   camera unit (each (bearing, trial) an independent start), 5 orientations x 5 trials per camera x navigation
   cell; and a reduced set with the former uniform tilt cut beside it (:data:`UNIFORM_CUT_CAMERAS`).

Our own controller (:data:`~sb3_mac.mac.options.OURS`), PPO/DQN units, the hand-coded baseline, fine-tuning and
the held-out starts are the robot tests' (``scripts/robot_tests.py``, ``docs/robot_tests.md``), not this run's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import ROBOT_TEST_MAX_TICKS
from sb3_mac.experiments import paper
from sb3_mac.experiments.executor import Executor
from sb3_mac.experiments.robot_trial_runs import run_trials
from sb3_mac.experiments.robot_trials import TrialRecord, TrialSpec, Unit, camera_budget
from sb3_mac.experiments.runner import RunResult, RunSpec
from sb3_mac.experiments.unit_training import UNIT_ENVS, navigation_budget
from sb3_mac.mac.options import PAPER, ControllerOptions
from sb3_mac.mac.robot import Start

#: The fixed training budget (env steps) of every network of a size.
#: - Camera: chosen from a one-seed probe of steps-to-solve (error 0) at gamma 0.6 and 0.9: about the slower
#:   gamma's steps for the small grids and below it for the large ones, so that some networks of each size are
#:   still imperfect (the spread is real).
#: - Navigation: the robot tests' budget (:func:`sb3_mac.experiments.unit_training.navigation_budget`: 1,000 steps per
#:   node, at least 50,000). The greedy policy is solved far sooner, but the robot tests drive the navigation
#:   unit with its own drawn moves (Eq. 6), which stay close to uniform at rarely visited nodes until about
#:   this much training (see the drawn-move error).
BUDGETS = {
    "CameraGrid-v0": dict(zip(paper.CAMERA_SIZES, (2_000, 4_000, 6_000, 25_000, 50_000, 100_000))),
    "NavigationGrid-v0": {grid: navigation_budget(grid) for grid in paper.NAVIGATION_SIZES},
}
#: Exhaustive checks per run (the learning curve); the last is at the end of the budget.
CHECKS_PER_RUN = 4
#: The robots of the reproduction: the paper's two (Tables 8, 11, 13 and 14). The third shipped robot (the
#: minibot) has no paper table; the robot tests drive it.
PAPER_ROBOTS = ("peoplebot", "aibo")
#: Camera-test trials per bearing (Tables 6, 7, 9, 10: five trials per bearing).
CAMERA_TRIALS = 5
#: Full-MAC-test trials per start orientation: the paper's cells are means of 5 orientations x 5 trials = 25 runs
#: (every cell of Tables 13-14 is a multiple of 1/25 cm).
MAC_TRIALS = 5
#: The tick limit of a full MAC run, as in the robot tests (150 s of a 10 Hz robot).
MAC_MAX_STEPS = ROBOT_TEST_MAX_TICKS
#: Random draws of the paper's test-start protocol per network.
PROTOCOL_DRAWS = 2_000
#: The camera units of the reduced run set with the former uniform tilt cut (``PAPER.with_(tilt_cut="uniform")``),
#: beside the paper cut's runs of the same cells: every navigation unit with these camera units. The camera unit
#: hardly changes the final distance (the paper's Tables 13-14).
UNIFORM_CUT_CAMERAS = ((20, 20),)
#: Trials per orientation of that reduced set (not a paper table: below the paper's five, to fit the time budget).
UNIFORM_CUT_TRIALS = 2


@dataclass(frozen=True)
class Plan:
    """What one reproduction runs; the defaults are the paper's protocol.

    :param sizes: the grid sizes per env id.
    :param gammas: the discount factors.
    :param seeds: seeds per size and gamma.
    :param budgets: env steps per env id and size.
    :param robots: the robot profiles of the robot tests.
    :param camera_angles: the camera test's landmark bearings (Table 5).
    :param camera_seeds: camera-test trials per bearing (each (bearing, trial) an independent start).
    :param orientations: the full MAC test's start orientations (Table 12).
    :param mac_seeds: MAC-test trials per orientation.
    :param max_steps: the tick limit of a full MAC run.
    :param draws: random draws of the paper's test-start protocol.
    :param options: the controller of every robot trial (default the paper's, :data:`~sb3_mac.mac.options.PAPER`).
    :param uniform_cut_cameras: the camera grids of the reduced uniform-tilt-cut run set (empty: none).
    :param uniform_cut_trials: that set's trials per orientation.
    :param drawn_tie_break: select networks tied on the paper's rule by their drawn-move error (ours) instead of
        the lowest gamma and seed (the paper's rule, the default).
    """

    sizes: Mapping[str, tuple[tuple[int, int], ...]]
    gammas: tuple[float, ...] = paper.GAMMAS
    seeds: int = paper.SEEDS
    budgets: Mapping[str, Mapping[tuple[int, int], int]] = field(default_factory=lambda: BUDGETS)
    robots: tuple[str, ...] = PAPER_ROBOTS
    camera_angles: tuple[int, ...] = paper.CAMERA_TEST_ANGLES
    camera_seeds: int = CAMERA_TRIALS
    orientations: tuple[int, ...] = paper.MAC_TEST_ORIENTATIONS
    mac_seeds: int = MAC_TRIALS
    max_steps: int = MAC_MAX_STEPS
    draws: int = PROTOCOL_DRAWS
    options: ControllerOptions = PAPER
    uniform_cut_cameras: tuple[tuple[int, int], ...] = UNIFORM_CUT_CAMERAS
    uniform_cut_trials: int = UNIFORM_CUT_TRIALS
    drawn_tie_break: bool = False

    def __post_init__(self) -> None:
        for name in ("seeds", "camera_seeds", "mac_seeds", "max_steps", "draws", "uniform_cut_trials"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"Plan.{name} must be a positive integer, got {value!r}")
        for env_id, sizes in self.sizes.items():
            if env_id not in self.budgets or any(grid not in self.budgets[env_id] for grid in sizes):
                raise ValueError(f"Plan: no budget for every size of {env_id} in {sizes}; budgets: {self.budgets}")
        if not isinstance(self.options, ControllerOptions):
            raise ValueError(f"Plan.options must be a ControllerOptions, got {self.options!r}")
        cameras = self.sizes.get("CameraGrid-v0", ())
        missing = [g for g in self.uniform_cut_cameras if g not in cameras]
        if missing:
            raise ValueError(f"Plan.uniform_cut_cameras {missing} are not camera sizes of the plan {cameras}")

    @property
    def uniform_cut_options(self) -> ControllerOptions:
        """The controller of the uniform-tilt-cut run set: the plan's, with the former equal-rows cut."""
        return self.options.with_(tilt_cut="uniform")


def full_plan(
    mac_seeds: int = MAC_TRIALS,
    camera_seeds: int = CAMERA_TRIALS,
    max_steps: int = MAC_MAX_STEPS,
    robots: Sequence[str] = PAPER_ROBOTS,
    drawn_tie_break: bool = False,
) -> Plan:
    """The paper's grid: six sizes per unit, three gammas, five seeds; the paper's robots and trial counts."""
    return Plan(
        sizes={"CameraGrid-v0": paper.CAMERA_SIZES, "NavigationGrid-v0": paper.NAVIGATION_SIZES},
        robots=tuple(robots),
        mac_seeds=mac_seeds,
        camera_seeds=camera_seeds,
        max_steps=max_steps,
        drawn_tie_break=drawn_tie_break,
    )


def quick_plan() -> Plan:
    """A reduced set for the test suite (seconds): 5x5 units, one seed per gamma, few bearings."""
    return Plan(
        sizes={"CameraGrid-v0": ((5, 5),), "NavigationGrid-v0": ((5, 5),)},
        seeds=1,
        camera_angles=(-120, -45, 0, 90),
        camera_seeds=1,
        orientations=(45,),
        mac_seeds=1,
        max_steps=300,
        draws=200,
        uniform_cut_cameras=((5, 5),),
        uniform_cut_trials=1,
    )


# ------------------------------------------------------------------------------------------ training
@dataclass(frozen=True)
class Network:
    """One trained network of the grid: its env, size, gamma and seed."""

    env_id: str
    grid: tuple[int, int]
    gamma: float
    seed: int


def training_specs(plan: Plan) -> dict[RunSpec, Network]:
    """FosterAC's class defaults but gamma, a fixed budget per size (never stopped early), on the MAC units'
    :data:`~sb3_mac.experiments.unit_training.UNIT_ENVS` envs stepped together."""
    specs = {}
    for env_id, sizes in plan.sizes.items():
        for grid in sizes:
            budget = plan.budgets[env_id][grid]
            for gamma in plan.gammas:
                for seed in range(plan.seeds):
                    spec = RunSpec(
                        algo="foster_ac",
                        env_id=env_id,
                        seed=seed,
                        n_timesteps=budget,
                        env_kwargs={"grid": grid},
                        hyperparams={"gamma": gamma},
                        config="defaults",
                        n_envs=UNIT_ENVS,
                        eval_freq=max(1, budget // CHECKS_PER_RUN),
                        max_error=0.0,
                    )
                    specs[spec] = Network(env_id, grid, gamma, seed)
    return specs


def model_path(result: RunResult, results_dir: str | Path) -> Path:
    """The saved model of a finished run."""
    return Path(results_dir) / result.spec.key / result.model_path


def select_best(
    results: Mapping[Network, RunResult], drawn_error: Callable[[Network], float] | None = None
) -> dict[tuple[str, tuple[int, int]], Network]:
    """The best network of each env and size. The paper's rule (the default): the lowest final exhaustive error,
    then the highest success rate, then the lowest gamma, then the lowest seed (so the choice does not depend on
    the order runs finished in).

    Our tie-break (an option, ``--drawn-tie-break``): with ``drawn_error``, networks tied on error and success
    (often all at error 0) are first told apart by the lowest error with the network's own drawn moves
    (:func:`sb3_mac.evaluation.drawn_move_error`, what the robot tests drive), then by gamma and seed.

    :param results: each network's run result.
    :param drawn_error: a network's drawn-move error, asked only for the networks tied at the top; None: the
        paper's rule.
    """
    best = {}
    for key, tied in tied_at_top(results).items():
        if drawn_error is not None and len(tied) > 1:
            scores = {n: drawn_error(n) for n in tied}
            tied = [n for n in tied if scores[n] == min(scores.values())]
        best[key] = tied[0]
    return best


def tied_at_top(results: Mapping[Network, RunResult]) -> dict[tuple[str, tuple[int, int]], list[Network]]:
    """Per env and size, the networks tied at the top of the paper's rule (the lowest error, then the highest
    success rate), in the order of its last keys (gamma, then seed).

    :param results: each network's run result.
    """
    groups: dict[tuple[str, tuple[int, int]], list[Network]] = {}
    for net in sorted(results, key=lambda n: (n.env_id, n.grid, n.gamma, n.seed)):
        groups.setdefault((net.env_id, net.grid), []).append(net)
    tied = {}
    for key, nets in groups.items():
        top = min((results[n].final_error, -results[n].final_success_rate) for n in nets)
        tied[key] = [n for n in nets if (results[n].final_error, -results[n].final_success_rate) == top]
    return tied


# ------------------------------------------------------------------------------------------ protocols
@dataclass(frozen=True)
class ProtocolErrors:
    """A network's error under the two test-start protocols.

    :param exhaustive: wrong moves per sample over every non-goal start (no sampling noise).
    :param success_rate: the fraction of starts whose greedy episode reached the goal.
    :param starts: the number of non-goal starts.
    :param half: ceil(nx*ny/2), the paper's number of test starts.
    :param draws: the paper's protocol's error for each random draw of ``half`` starts.
    """

    exhaustive: float
    success_rate: float
    starts: int
    half: int
    draws: np.ndarray

    @property
    def mean(self) -> float:
        return float(self.draws.mean())

    def interval(self) -> tuple[float, float]:
        """The central 95% of the draws."""
        low, high = np.percentile(self.draws, [2.5, 97.5])
        return float(low), float(high)

    def share_at_most(self, value: float) -> float:
        """The fraction of draws whose error is <= ``value``."""
        return float(np.mean(self.draws <= value + 1e-12))


def protocol_errors(model: Any, env_id: str, grid: tuple[int, int], draws: int, seed: int = 0) -> ProtocolErrors:
    """Exhaustive error, and the paper's protocol: ``draws`` random sets of ceil(nx*ny/2) distinct non-goal
    starts (seeded), each scored as wrong moves per start, from one greedy episode per start."""
    import mac_envs  # noqa: F401  (registers the grid envs)
    from sb3_mac.evaluation import greedy_from_every_start

    outcomes = greedy_from_every_start(model, env_id, {"grid": grid})
    summary = outcomes.summary()
    half = paper.half_nodes(grid)
    wrong = outcomes.wrong_moves
    if half > len(wrong):
        raise ValueError(f"grid {grid}: the paper's {half} test starts exceed the {len(wrong)} non-goal nodes")
    rng = np.random.default_rng(seed)
    picks = np.argsort(rng.random((draws, len(wrong))), axis=1)[:, :half]
    return ProtocolErrors(summary.error, summary.success_rate, len(wrong), half, wrong[picks].sum(axis=1) / half)


# ------------------------------------------------------------------------------------------ robot tests
#: The trial record's file name in the log folder.
TRIALS_FILE = "robot_trials.jsonl"


def robot_trial_specs(
    plan: Plan, cameras: Mapping[tuple[int, int], Unit], navigations: Mapping[tuple[int, int], Unit]
) -> list[TrialSpec]:
    """The robot-test trials, every one with the plan's controller (:attr:`Plan.options`, the paper's by default:
    both units' moves drawn by Eq. 6, seeded per trial): the camera test of every camera unit (Tables 5-11:
    every bearing x :attr:`Plan.camera_seeds` trials, each (bearing, trial) its own start), the full MAC test of
    all camera x navigation combinations (Tables 12-14: every orientation x :attr:`Plan.mac_seeds` trials), and
    the full MAC test of :attr:`Plan.uniform_cut_cameras` x every navigation unit with the former uniform tilt
    cut (:attr:`Plan.uniform_cut_options`, every orientation x :attr:`Plan.uniform_cut_trials` trials).

    :param plan: the plan (robots, bearings, trial counts, tick limit, controller).
    :param cameras: the selected camera units by grid.
    :param navigations: the selected navigation units by grid.
    """
    from mac_envs.robots import load_profile

    specs: list[TrialSpec] = []
    nav0 = navigations[min(navigations, key=lambda g: g[0] * g[1])]

    def mac_test(robot: str, camera: Unit, navigation: Unit, options: ControllerOptions, trials: int):
        return [
            TrialSpec("mac", robot, Start(a, None, s), camera, navigation, plan.max_steps, options=options)
            for a in plan.orientations
            for s in range(trials)
        ]

    for robot in plan.robots:
        budget = camera_budget(load_profile(robot))
        for camera in cameras.values():
            specs += [
                TrialSpec("camera", robot, Start(a, None, s), camera, nav0, budget, options=plan.options)
                for a in plan.camera_angles
                for s in range(plan.camera_seeds)
            ]
        for camera in cameras.values():
            for navigation in navigations.values():
                specs += mac_test(robot, camera, navigation, plan.options, plan.mac_seeds)
        for grid in plan.uniform_cut_cameras:
            for navigation in navigations.values():
                specs += mac_test(robot, cameras[grid], navigation, plan.uniform_cut_options, plan.uniform_cut_trials)
    return specs


def run_robot_trials(specs: Sequence[TrialSpec], folder: str | Path, workers: int | Executor) -> list[dict]:
    """Every trial's row (:meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`), in the order of ``specs``:
    those in the trial record ``<folder>/``:data:`TRIALS_FILE` reused, the rest run in ``workers`` processes
    and added to it (:func:`~sb3_mac.experiments.robot_trial_runs.run_trials`).

    :param specs: the trials.
    :param folder: the log folder holding the trial record.
    :param workers: worker processes (0 or 1: in this process).
    :raises RuntimeError: if trials failed (the finished ones are kept).
    """
    record = TrialRecord(Path(folder) / TRIALS_FILE)
    reused = sum(spec in record for spec in dict.fromkeys(specs))
    print(f"{len(specs)} robot trials: reusing {reused}, running the rest", flush=True)
    done = run_trials(specs, record, workers)
    return [done[spec].row(spec) for spec in specs]
