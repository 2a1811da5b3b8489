"""The paper end to end (``scripts/reproduce_paper.py``): train, select, evaluate under two protocols, robot tests.

1. **Training** through the one experiment runner (:func:`sb3_mac.experiments.run_all`, the zoo's own
   training, as ``python -m sb3_mac.train``): every paper size of both units x gamma in {0.6, 0.7, 0.9}
   x 5 seeds, FosterAC's class defaults otherwise (``config="defaults"``: winner mode, beta = 2), each
   for a fixed budget per size (:data:`BUDGETS`), never stopped early. PPO and DQN units with our zoo
   configs at 20x20 / 21x21 are the baselines.
2. **Selection**: the best network per size (:func:`select_best`), as the paper did.
3. **Tables 3-4** under two test-start protocols (:func:`protocol_errors`): exhaustive (every non-goal
   start) and the paper's (a random ceil(nx*ny/2) of them, many draws).
4. **Robot tests** (Tables 5-14) with the selected units on every robot, as
   :class:`~sb3_mac.experiments.robot_trials.TrialSpec` trials (:func:`robot_trial_specs`) kept in one
   trial record (:func:`run_robot_trials`), so a killed run resumes where it stopped.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import ENV_IDS, ROBOT_TEST_MAX_TICKS
from sb3_mac.experiments import paper
from sb3_mac.experiments.robot_trials import TrialRecord, TrialSpec, Unit, camera_budget, run_trials
from sb3_mac.experiments.runner import RunResult, RunSpec
from sb3_mac.experiments.unit_training import UNIT_ENVS, navigation_budget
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
#: The baseline units: PPO and DQN with our zoo configs, on these grids (the tuned ones).
BASELINE_GRIDS = {"CameraGrid-v0": (20, 20), "NavigationGrid-v0": (21, 21)}
#: Baselines are trained up to their config's budget, stopped once solved and confirmed at the next check.
BASELINE_EVAL_FREQ = 10_000
#: Full-MAC-test trials per start orientation (the paper's cells are means of 5 orientations x 5 trials). Two
#: keep all 36 camera x navigation pairs on three robots (1,080 runs) inside the 30-minute budget on 2 cores;
#: the robot tests (:mod:`sb3_mac.experiments.robot_tests`) run five for its 12 pairs per robot.
MAC_SEEDS = 2
#: The tick limit of a full MAC run, as in the robot tests (150 s of a 10 Hz robot). The slowest
#: FosterAC pairs take about half of it (Tables 13-14 list each unit's median and most ticks).
MAC_MAX_STEPS = ROBOT_TEST_MAX_TICKS
#: Random draws of the paper's test-start protocol per network.
PROTOCOL_DRAWS = 2_000


@dataclass(frozen=True)
class Plan:
    """What one reproduction runs.

    :param sizes: the grid sizes per env id.
    :param gammas: the discount factors.
    :param seeds: seeds per size and gamma.
    :param budgets: env steps per env id and size.
    :param baselines: the baseline algorithms (zoo names), trained on :data:`BASELINE_GRIDS`.
    :param baseline_steps: the baselines' step budget; None: their zoo config's ``n_timesteps``.
    :param robots: the robot profiles of the robot tests.
    :param camera_angles: the camera test's landmark bearings (Table 5).
    :param camera_seeds: camera-test trials per bearing.
    :param orientations: the full MAC test's start orientations (Table 12).
    :param mac_seeds: MAC-test trials per orientation.
    :param max_steps: the tick limit of a full MAC run.
    :param draws: random draws of the paper's test-start protocol.
    """

    sizes: Mapping[str, tuple[tuple[int, int], ...]]
    gammas: tuple[float, ...] = paper.GAMMAS
    seeds: int = paper.SEEDS
    budgets: Mapping[str, Mapping[tuple[int, int], int]] = field(default_factory=lambda: BUDGETS)
    baselines: tuple[str, ...] = ("ppo", "dqn")
    baseline_steps: int | None = None
    robots: tuple[str, ...] = ("peoplebot", "aibo", "minibot")
    camera_angles: tuple[int, ...] = paper.CAMERA_TEST_ANGLES
    camera_seeds: int = 5
    orientations: tuple[int, ...] = paper.MAC_TEST_ORIENTATIONS
    mac_seeds: int = MAC_SEEDS
    max_steps: int = MAC_MAX_STEPS
    draws: int = PROTOCOL_DRAWS

    def __post_init__(self) -> None:
        for name in ("seeds", "camera_seeds", "mac_seeds", "max_steps", "draws"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"Plan.{name} must be a positive integer, got {value!r}")
        for env_id, sizes in self.sizes.items():
            if env_id not in self.budgets or any(grid not in self.budgets[env_id] for grid in sizes):
                raise ValueError(f"Plan: no budget for every size of {env_id} in {sizes}; budgets: {self.budgets}")


def full_plan(mac_seeds: int = MAC_SEEDS, camera_seeds: int = 5, max_steps: int = MAC_MAX_STEPS) -> Plan:
    """The paper's grid: six sizes per unit, three gammas, five seeds; every robot; PPO and DQN baselines."""
    return Plan(
        sizes={"CameraGrid-v0": paper.CAMERA_SIZES, "NavigationGrid-v0": paper.NAVIGATION_SIZES},
        mac_seeds=mac_seeds,
        camera_seeds=camera_seeds,
        max_steps=max_steps,
    )


def quick_plan() -> Plan:
    """A reduced set for the test suite (seconds): 5x5 units, one seed per gamma, few bearings, no baselines."""
    return Plan(
        sizes={"CameraGrid-v0": ((5, 5),), "NavigationGrid-v0": ((5, 5),)},
        seeds=1,
        baselines=(),
        camera_angles=(-120, 0, 90),
        camera_seeds=1,
        orientations=(45,),
        mac_seeds=1,
        max_steps=300,
        draws=200,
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


def baseline_specs(plan: Plan) -> dict[RunSpec, tuple[str, str]]:
    """PPO and DQN units with our zoo configs (``config="zoo"``) on :data:`BASELINE_GRIDS`, seed 0."""
    from sb3_mac.experiments.unit_training import zoo_hyperparameters

    specs = {}
    for algo in plan.baselines:
        for role, env_id in ENV_IDS.items():
            steps = plan.baseline_steps or int(zoo_hyperparameters(algo, role)["n_timesteps"])
            spec = RunSpec(
                algo=algo,
                env_id=env_id,
                seed=0,
                n_timesteps=steps,
                env_kwargs={"grid": BASELINE_GRIDS[env_id]},
                eval_freq=min(BASELINE_EVAL_FREQ, steps),
                confirm_checks=1,
                stop_when_solved=True,
            )
            specs[spec] = (algo, role)
    return specs


def model_path(result: RunResult, results_dir: str | Path) -> Path:
    """The saved model of a finished run."""
    return Path(results_dir) / result.spec.key / result.model_path


def select_best(
    results: Mapping[Network, RunResult], drawn_error: Callable[[Network], float] | None = None
) -> dict[tuple[str, tuple[int, int]], Network]:
    """The best network of each env and size, as the paper's tables report: the lowest final exhaustive error,
    then the highest success rate. Networks tied on both (often all at error 0) are told apart by
    ``drawn_error`` when given: the lowest error with the network's own drawn moves
    (:func:`sb3_mac.evaluation.drawn_move_error`),
    what the robot tests drive. Remaining ties go to the lowest gamma, then the lowest seed (so the choice
    does not depend on the order runs finished in).

    :param results: each network's run result.
    :param drawn_error: a network's drawn-move error; asked only for the networks tied at the top.
    """
    groups: dict[tuple[str, tuple[int, int]], list[Network]] = {}
    for net in sorted(results, key=lambda n: (n.env_id, n.grid, n.gamma, n.seed)):
        groups.setdefault((net.env_id, net.grid), []).append(net)
    best = {}
    for key, nets in groups.items():
        top = min((results[n].final_error, -results[n].final_success_rate) for n in nets)
        tied = [n for n in nets if (results[n].final_error, -results[n].final_success_rate) == top]
        if drawn_error is not None and len(tied) > 1:
            scores = {n: drawn_error(n) for n in tied}
            tied = [n for n in tied if scores[n] == min(scores.values())]
        best[key] = tied[0]
    return best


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
    plan: Plan,
    cameras: Mapping[tuple[int, int], Unit],
    navigations: Mapping[tuple[int, int], Unit],
    baselines: Mapping[str, tuple[Unit, Unit]],
) -> list[TrialSpec]:
    """The robot-test trials: the camera test of every camera unit (Tables 5-11), the full MAC test of all
    camera x navigation combinations (Tables 12-14), and both tests with each baseline's pair of units. The
    navigation unit's moves are drawn from its policy (``selection="sampled"``: FosterAC's Eq. 6, the paper's
    action selection; see the robot tests).

    :param plan: the plan (robots, bearings, seeds, tick limit).
    :param cameras: the selected camera units by grid.
    :param navigations: the selected navigation units by grid.
    :param baselines: each baseline's ``(camera, navigation)`` units by algorithm.
    """
    from mac_envs.robots import load_profile

    specs: list[TrialSpec] = []
    nav0 = navigations[min(navigations, key=lambda g: g[0] * g[1])]

    def camera_test(robot: str, camera: Unit, navigation: Unit, budget: int) -> list[TrialSpec]:
        return [
            TrialSpec("camera", robot, Start(a, None, s), camera, navigation, budget)
            for a in plan.camera_angles
            for s in range(plan.camera_seeds)
        ]

    def mac_test(robot: str, camera: Unit, navigation: Unit) -> list[TrialSpec]:
        return [
            TrialSpec("mac", robot, Start(a, None, s), camera, navigation, plan.max_steps, selection="sampled")
            for a in plan.orientations
            for s in range(plan.mac_seeds)
        ]

    for robot in plan.robots:
        budget = camera_budget(load_profile(robot))
        for camera in cameras.values():
            specs += camera_test(robot, camera, nav0, budget)
        for camera in cameras.values():
            for navigation in navigations.values():
                specs += mac_test(robot, camera, navigation)
        for camera, navigation in baselines.values():
            specs += camera_test(robot, camera, navigation, budget)
            specs += mac_test(robot, camera, navigation)
    return specs


def run_robot_trials(specs: Sequence[TrialSpec], folder: str | Path, workers: int) -> list[dict]:
    """Every trial's row (:meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`), in the order of ``specs``:
    those in the trial record ``<folder>/``:data:`TRIALS_FILE` reused, the rest run in ``workers`` processes
    and added to it (:func:`~sb3_mac.experiments.robot_trials.run_trials`).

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
