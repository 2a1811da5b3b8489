"""The paper's robot tests (Tables 5-14) on the simulated robots, with units trained only on the grid envs.

    python scripts/robot_tests.py                                        # the default set
    python scripts/robot_tests.py --quick                                # a smoke run (seconds)
    python scripts/robot_tests.py --other-algos ppo dqn --greedy-seeds 1 # docs/robot_tests.md as published

(a) Camera test (Tables 5-11): the landmark at -120 ... 120 deg, five noise seeds each; the camera
    starts with the landmark in view where the pan range allows it (``align_camera`` never moves
    the base); the budget is the paper's 60 s at the profile's slew rate. Success, "Dist" (all
    trials) and "S. error" (successful trials), and the pixel floor per camera size.
(b) Full MAC test (Tables 12-14): start orientations -90 ... 90 deg, five seeds, the navigation
    unit's moves drawn from its policy (Eq. 6); the final distance (cm) from the robot's front to
    the landmark, absolute and over the geometric floor.

The units are trained once on CameraGrid-v0 / NavigationGrid-v0 (FosterAC with the paper's
settings, PPO and DQN with our zoo configs; ``sb3_mac.experiments.unit_training.mac_unit_training``) and cached
under ``--results`` (so a second run, or an interrupted one, reuses them); the same files, shown
by hash, drive every robot. Trial results are cached there too (``trials.jsonl``), so an
interrupted run resumes. Writes docs/robot_tests.md and its pictures.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from mac_envs.contract import (
    CAMERA_GRIDS,
    CAMERA_TEST_SECONDS,
    NAVIGATION_GRIDS,
    ROBOT_TEST_MAX_TICKS,
    camera_budget_ticks,
)
from sb3_mac.evaluation import drawn_move_error
from sb3_mac.experiments.unit_training import ENV_IDS, NAVIGATION_GAMMA

ROOT = Path(__file__).resolve().parents[1]

CAMERA_ANGLES = (-120, -90, -45, 0, 45, 90, 120)
MAC_ORIENTATIONS = (-90, -45, 0, 45, 90)
CAMERA_SIZES, NAVIGATION_SIZES = CAMERA_GRIDS, NAVIGATION_GRIDS
#: The paper's S. error (px): Table 8 (PeopleBot) and Table 11 (Aibo).
PAPER_S_ERROR = {
    "peoplebot": dict(zip(CAMERA_SIZES, (30.1, 16.6, 19.2, 16.0, 6.5, 14.0))),
    "aibo": dict(zip(CAMERA_SIZES, (29.7, 16.6, 19.2, 16.0, 6.5, 14.5))),
}
#: The paper's final distances (cm), camera 5x5 and 20x20 columns: Table 13 (PeopleBot), Table 14 (Aibo).
PAPER_MAC = {
    "peoplebot": dict(zip(NAVIGATION_SIZES, ((30.4, 33.88), (2.64, 3.04), (1.8, 1.12), (0.08, 0.08), (0, 0), (0, 0)))),
    "aibo": dict(
        zip(
            NAVIGATION_SIZES,
            ((15.48, 13.28), (10.52, 10.64), (10.72, 10.52), (8.16, 7.92), (10.08, 10.16), (8.28, 8.08)),
        )
    ),
}
PAPER_SECONDS = CAMERA_TEST_SECONDS
#: Part of every cached trial's key: a trial run by older controller code is run again.
TRIALS_VERSION = "v6-hysteresis"
#: Fine-tuning (RobotNavigation-v0) and the coupling/baseline comparison: these robots, this navigation grid.
FINE_TUNE_ROBOTS = ("aibo", "peoplebot")
FINE_TUNE_GRID = (9, 7)
#: PPO and DQN units (our zoo configs) in the same controller: camera 20x20, navigation 21x21.
OTHER_ALGOS = ("ppo", "dqn")
OTHER_CAMERA_GRID = (20, 20)
OTHER_NAVIGATION_GRID = (21, 21)
#: The navigation unit's action selection in the full MAC test: greedy, and drawn from the unit's own policy
#: (FosterAC: the paper's Eq. 6 roulette wheel), see MACController(navigation_deterministic=...).
SELECTIONS = ("greedy", "sampled")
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


def size_name(grid) -> str:
    return f"{grid[0]}x{grid[1]}"


def camera_budget(profile) -> int:
    """Ticks equivalent to the paper's 60 s: as many camera steps as the head slews in 60 s."""
    camera = profile.camera
    return camera_budget_ticks(camera.slew_deg_per_s, camera.pan_step_deg, camera.tilt_step_deg)


# ---------------------------------------------------------------------------- trials (run in workers)
_MODELS: dict[str, object] = {}


def _model(path: str, algo: str, grid):
    if path not in _MODELS:
        from sb3_mac.experiments.unit_training import algorithm

        model = algorithm(algo).load(path, device="cpu")
        model.mac_grid = tuple(grid)
        _MODELS[path] = model
    return _MODELS[path]


def _controller(task, coupling="concurrent"):
    from sb3_mac.mac import MACController

    camera = _model(task["camera_path"], task["camera_algo"], task["camera_grid"])
    navigation = _model(task["navigation_path"], task["navigation_algo"], task["navigation_grid"])
    return MACController(
        camera,
        navigation,
        coupling=task.get("coupling", coupling),
        navigation_deterministic=task.get("selection", "greedy") == "greedy",
    )


def _seed_draws(seed: int) -> None:
    """Seed the generators a unit's drawn actions use (torch for FosterAC and PPO, numpy for DQN's epsilon)."""
    import torch as th

    th.manual_seed(seed)
    np.random.seed(seed)  # noqa: NPY002 (SB3's DQN draws its epsilon from the legacy global generator)


def run_trial(task: dict) -> dict:
    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.experiments.robot_envs import camera_test_robot

    profile = load_profile(task["robot"])
    started = time.perf_counter()
    if task["kind"] == "finetune":
        return {**{k: v for k, v in task.items() if not k.endswith("_path")}, **fine_tune(task), "seconds": 0.0}
    if task["kind"] == "camera":
        robot = camera_test_robot(profile, task["angle"], task["seed"])
        record = _controller(task).align_camera(robot, max_steps=camera_budget(profile))
        result = {
            "status": record.status,
            "success": record.success,
            "pixel_error": record.pixel_error,
            "ticks": record.ticks,
            "vetoes": record.vetoes,
            "base_moves": 0,
        }
    else:
        robot = SimulatedRobot(profile, landmark_bearing_deg=task["angle"], seed=task["seed"])
        if task.get("controller") == "baseline":
            from sb3_mac.mac.baseline import HandCodedController

            record = HandCodedController(profile).run(robot, max_steps=task["max_steps"])
        else:
            _seed_draws(task["seed"])
            record = _controller(task).run(robot, max_steps=task["max_steps"])
        result = {
            "status": record.status,
            "final_distance_cm": record.final_distance_cm,
            "floor_cm": record.floor_cm,
            "ticks": record.ticks,
            "vetoes": record.vetoes,
            "lost_events": record.lost_events,
            "search_ticks": record.search_ticks,
            "contact": record.contact,
        }
        if task.get("keep_poses"):
            result["poses"] = [p for p in record.trajectory.poses if p is not None]
            result["landmark_xy"] = list(robot.world.landmark.footprint[:2])
    result["seconds"] = time.perf_counter() - started
    return {**{k: v for k, v in task.items() if not k.endswith("_path")}, **result}


def fine_tune(task: dict) -> dict:
    """The paper's remedy, measured: the navigation unit's wrong-move Error on RobotNavigation-v0 over its
    start states, for the grid unit, the grid unit fine-tuned for ``steps`` on the robot env, and a unit
    trained from scratch on the robot env for the same steps (seeded)."""
    from sb3_mac.experiments.runner import RunSpec
    from sb3_mac.experiments.unit_training import algorithm
    from sb3_mac.experiments.robot_envs import RobotNavigationEnv, robot_error

    cls = algorithm(task["navigation_algo"])
    grid, steps, seed = tuple(task["navigation_grid"]), int(task["steps"]), int(task["seed"])

    def env():
        return RobotNavigationEnv(
            task["robot"],
            grid=grid,
            camera_grid=tuple(task["camera_grid"]),
            max_moves=task.get("max_moves", 20),
            max_episode_steps=task.get("max_episode_steps"),
        )

    out, started = {}, time.perf_counter()
    grid_unit = cls.load(task["navigation_path"], device="cpu")
    starts = task.get("starts")
    out["before"] = robot_error(grid_unit, env(), seed=seed, starts=starts).as_dict()
    tuned = cls.load(task["navigation_path"], device="cpu")
    tuned.set_env(env())
    tuned.set_random_seed(seed)  # after set_env: seeds the robot env too
    tuned.learn(steps, reset_num_timesteps=False)
    out["after"] = robot_error(tuned, env(), seed=seed, starts=starts).as_dict()
    # The grid unit's own configuration (the class defaults), through the runner's one reading of configs.
    policy = RunSpec(task["navigation_algo"], ENV_IDS["navigation"], seed, steps, config="defaults")
    scratch = cls(policy.base_hyperparams()["policy"], env(), seed=seed, device="cpu")
    scratch.learn(steps)
    out["scratch"] = robot_error(scratch, env(), seed=seed, starts=starts).as_dict()
    # The fine-tuned navigation unit back in the controller, from the MAC test's orientations (greedy, seeded).
    from mac_envs.robots import SimulatedRobot
    from sb3_mac.mac import MACController

    camera = _model(task["camera_path"], task["camera_algo"], task["camera_grid"])
    out["mac"] = {}
    for name, unit in (("before", grid_unit), ("after", tuned)):
        controller = MACController(camera, unit, navigation_grid=grid)
        records = []
        for angle in task.get("orientations", MAC_ORIENTATIONS):
            record = controller.run(
                SimulatedRobot(task["robot"], landmark_bearing_deg=angle, seed=seed), task["max_steps"]
            )
            records.append(
                {
                    "status": record.status,
                    "final_distance_cm": record.final_distance_cm,
                    "floor_cm": record.floor_cm,
                    "ticks": record.ticks,
                    "lost_events": record.lost_events,
                }
            )
        out["mac"][name] = records
    out["fine_tune_seconds"] = time.perf_counter() - started
    return out


def trial(kind, robot, angle, seed, camera_grid, navigation_grid, algo="foster_ac", **extra) -> dict:
    """One camera-test or MAC-test trial (both units of ``algo``)."""
    return dict(
        kind=kind,
        robot=robot,
        angle=angle,
        seed=seed,
        camera_algo=algo,
        camera_grid=camera_grid,
        navigation_algo=algo,
        navigation_grid=navigation_grid,
        **extra,
    )


def task_key(task: dict) -> str:
    if task["kind"] == "finetune":
        parts = [TRIALS_VERSION, "finetune", task["robot"], size_name(task["navigation_grid"])]
        parts += [task["navigation_hash"], str(task["steps"]), str(task["seed"]), str(task.get("starts"))]
        return "/".join(parts)
    parts = [
        TRIALS_VERSION,
        task["kind"],
        task["robot"],
        task.get("controller", "mac"),
        task.get("coupling", "concurrent"),
        task.get("selection", "greedy"),
        task["camera_algo"],
        size_name(task["camera_grid"]),
        task["camera_hash"],
        task["navigation_algo"],
        size_name(task["navigation_grid"]),
        task["navigation_hash"],
        str(task["angle"]),
        str(task["seed"]),
    ]
    return "/".join(parts)


# ------------------------------------------------------------------------------------------ main
def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a smoke run: few sizes, angles and seeds")
    parser.add_argument("--robots", nargs="+", default=None, help="profiles to test (default: every shipped one)")
    parser.add_argument("--seeds", type=int, default=None, help="camera-test seeds per bearing (default 5; quick 1)")
    parser.add_argument(
        "--mac-seeds",
        type=int,
        default=None,
        help="full-MAC-test seeds per orientation, sampled moves (default 5; quick 1)",
    )
    parser.add_argument(
        "--greedy-seeds",
        type=int,
        default=0,
        help="full-MAC-test seeds per orientation with greedy moves too (default 0: none; docs/robot_tests.md is "
        "made with 1, to show the backward/rotation tie; quick: 1)",
    )
    parser.add_argument(
        "--fine-tune-steps", type=int, default=None, help="RobotNavigation-v0 steps of fine-tuning (default 1000)"
    )
    parser.add_argument("--results", default=str(ROOT / "results" / "robot_tests"), help="cache folder")
    parser.add_argument(
        "--other-algos",
        nargs="*",
        default=[],
        choices=OTHER_ALGOS,
        help="PPO/DQN units in the same controller, beside FosterAC's (default: none; docs/robot_tests.md is made "
        "with both: their training adds minutes)",
    )
    parser.add_argument("--units", default=None, help="unit cache folder (default: <results>/units)")
    parser.add_argument(
        "--docs", default=None, help="where robot_tests.md and pictures go (default docs/; quick: <results>/quick)"
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes for the trials")
    parser.add_argument("--max-steps", type=int, default=ROBOT_TEST_MAX_TICKS, help="tick limit of a full MAC run")
    parser.add_argument(
        "--time-limit", type=float, default=None, help="start no trial after this many seconds; report what is done"
    )
    args = parser.parse_args(argv)
    if args.docs is None:  # a smoke run never overwrites the published documents
        args.docs = str(Path(args.results) / "quick") if args.quick else str(ROOT / "docs")
    return args


def main(argv=None) -> int:
    from tqdm import tqdm

    from mac_envs.robots import known_profiles, load_profile
    from sb3_mac.mac import CameraMapping
    from sb3_mac.mac.floors import pixel_floor

    args = parse_args(argv)
    t0 = time.perf_counter()
    robots = list(args.robots or known_profiles())
    for name in robots:
        load_profile(name)  # an unknown name fails here, listing the known ones
    seeds = args.seeds or (1 if args.quick else 5)
    mac_seeds = args.mac_seeds or (1 if args.quick else 5)
    if args.quick:
        args.greedy_seeds = 1  # the smoke run covers both move selections
    fine_tune_steps = args.fine_tune_steps or (12 if args.quick else 1000)
    results = Path(args.results)
    units_dir = Path(args.units) if args.units else results / "units"
    if args.quick:
        camera_sizes, navigation_sizes, mac_cameras = ((5, 5),), ((9, 7),), ((5, 5),)
        camera_angles, orientations = (-120, 0, 90), (0,)
        training = QUICK_TRAINING
        args.max_steps = min(args.max_steps, 300)
    else:
        camera_sizes, navigation_sizes, mac_cameras = CAMERA_SIZES, NAVIGATION_SIZES, ((5, 5), (20, 20))
        camera_angles, orientations = CAMERA_ANGLES, MAC_ORIENTATIONS
        training = {}

    # 1. the units (grid envs only), cached; FosterAC: class defaults until solved; PPO/DQN: our zoo configs
    jobs = [("foster_ac", "camera", g, training.get("camera"), units_dir) for g in camera_sizes]
    jobs += [("foster_ac", "navigation", g, training.get("navigation"), units_dir) for g in navigation_sizes]
    for algo in () if args.quick else args.other_algos:
        jobs += [(algo, role, g, None, units_dir) for role, g in (("camera", OTHER_CAMERA_GRID),)]
        jobs += [(algo, "navigation", OTHER_NAVIGATION_GRID, None, units_dir)]
    units, grid_errors = {}, {}
    other_units = {}  # PPO and DQN, not in the quick set
    for (algo, role, grid, _, _), (path, digest, error) in zip(
        jobs,
        tqdm(
            map_jobs(train_job, jobs, 1 if args.quick else args.workers),
            total=len(jobs),
            desc="train units",
            leave=False,
        ),
    ):
        backward = backward_share(path, algo, grid) if role == "navigation" else None
        drawn = drawn_move_error(_model(path, algo, grid), ENV_IDS[role], {"grid": tuple(grid)})
        if algo == "foster_ac":
            units[role, grid] = (path, digest)
            grid_errors[role, grid] = (error, backward, drawn)
        else:
            other_units[algo, role] = (path, digest)
            grid_errors[f"{role} ({algo})", grid] = (error, backward, drawn)
        print(
            f"{algo} {role} {size_name(grid)}: exhaustive grid error {error:.3f} (drawn moves {drawn:.2f})"
            + ("" if backward is None else f", greedy backward at {backward:.0%} of the off-centre nodes")
        )

    # 2. the trials
    compare_grid = FINE_TUNE_GRID
    tasks = []

    def mac_trials(robot, camera_grid, navigation_grid, algo="foster_ac", n_seeds=mac_seeds, keep=False, **extra):
        """The full MAC test's trials from every orientation (``keep``: the first seed keeps its poses)."""
        return [
            trial("mac", robot, angle, seed, camera_grid, navigation_grid, algo, max_steps=args.max_steps,
                  keep_poses=keep and seed == 0, **extra)
            for angle in orientations
            for seed in range(n_seeds)
        ]  # fmt: skip

    for robot in robots:
        for grid in camera_sizes:
            for angle in camera_angles:
                for seed in range(seeds):
                    tasks.append(trial("camera", robot, angle, seed, grid, navigation_sizes[0]))

        pictured = mac_cameras[-1], navigation_sizes[len(navigation_sizes) // 2], PICTURE_SELECTION
        for selection in SELECTIONS:
            n_seeds = mac_seeds if selection == "sampled" else args.greedy_seeds
            for camera_grid in mac_cameras:
                for navigation_grid in navigation_sizes:
                    keep = (camera_grid, navigation_grid, selection) == pictured
                    tasks += mac_trials(
                        robot, camera_grid, navigation_grid, n_seeds=n_seeds, keep=keep, selection=selection
                    )
        # threshold coupling and the hand-coded baseline, beside concurrent coupling (the MAC test's own runs)
        compare_seeds = min(mac_seeds, COMPARISON_SEEDS)
        tasks += mac_trials(
            robot, mac_cameras[-1], compare_grid, n_seeds=compare_seeds, coupling="threshold", selection="sampled"
        )
        tasks += mac_trials(robot, mac_cameras[-1], compare_grid, n_seeds=compare_seeds, controller="baseline")
        if robot in FINE_TUNE_ROBOTS[: 1 if args.quick else None] and fine_tune_steps > 0:
            tasks.append(
                dict(
                    kind="finetune",
                    robot=robot,
                    seed=0,
                    steps=fine_tune_steps,
                    camera_algo="foster_ac",
                    camera_grid=mac_cameras[-1],
                    navigation_algo="foster_ac",
                    navigation_grid=FINE_TUNE_GRID,
                    starts=[(0.0, 1.0), (45.0, 1.0)] if args.quick else None,
                    orientations=orientations,
                    max_steps=args.max_steps,
                    **(dict(max_moves=5, max_episode_steps=6) if args.quick else {}),
                )
            )
        for algo in sorted({a for a, _ in other_units}):
            for angle in [a for a in camera_angles if abs(a) <= 90]:
                tasks.append(trial("camera", robot, angle, 0, OTHER_CAMERA_GRID, OTHER_NAVIGATION_GRID, algo))
            for selection in SELECTIONS:
                n_seeds = mac_seeds if selection == "sampled" else args.greedy_seeds
                tasks += mac_trials(
                    robot, OTHER_CAMERA_GRID, OTHER_NAVIGATION_GRID, algo, n_seeds=n_seeds, selection=selection
                )
    for task in tasks:
        for role in ("camera", "navigation"):
            algo = task[f"{role}_algo"]
            key = (role, tuple(task[f"{role}_grid"])) if algo == "foster_ac" else (algo, role)
            task[f"{role}_path"], task[f"{role}_hash"] = (units if algo == "foster_ac" else other_units)[key]
    for (algo, role), value in other_units.items():  # listed with the FosterAC units in the report
        units[f"{role} ({algo})", OTHER_CAMERA_GRID if role == "camera" else OTHER_NAVIGATION_GRID] = value
    done = load_trials(results / "trials.jsonl")
    todo = [t for t in tasks if task_key(t) not in done]
    with (
        open(results / "trials.jsonl", "a") as log,
        tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc="robot trials") as bar,
    ):
        deadline = math.inf if args.time_limit is None else t0 + args.time_limit
        for result in run_all(todo, args.workers, deadline):
            result["key"] = task_key(result)  # the key of the code that ran it (see load_trials)
            done[result["key"]] = result
            log.write(json.dumps(result) + "\n")
            log.flush()
            bar.update()
    rows = [done[task_key(t)] for t in tasks if task_key(t) in done]
    missing = len(tasks) - len(rows)
    if missing:
        print(f"time limit: {missing} of {len(tasks)} trials not run; the report covers the rest (run again to resume)")

    # 3. the report
    floors = {}
    for robot in robots:
        profile = load_profile(robot)
        for grid in camera_sizes:
            mapping = CameraMapping.from_profile(profile, grid)
            shift = (profile.camera.pixels_per_pan_step, profile.camera.pixels_per_tilt_step)
            floors[robot, grid] = pixel_floor(mapping, shift)
    report = write_report(
        args,
        robots,
        rows,
        units,
        floors,
        camera_sizes,
        navigation_sizes,
        mac_cameras,
        camera_angles,
        (seeds, mac_seeds),
        grid_errors,
    )
    pictures(args, robots, rows, units, mac_cameras, navigation_sizes)
    print(report["summary"])
    print(f"total {time.perf_counter() - t0:.1f} s")
    return 0


def backward_share(path: str, algo: str, grid) -> float:
    """The share of a navigation unit's off-centre nodes (landmark left or right) whose greedy move is
    "backward", asked through ``predict`` (Table 2: there backward ties with the rotation towards the landmark)."""
    from mac_envs.navigation_grid import BACKWARD
    from sb3_mac.mac.mappings import grid_observation
    from sb3_mac.mac.units import act

    model = _model(path, algo, grid)
    nodes = [(p, t) for p in range(grid[0]) for t in range(grid[1]) if p != grid[0] // 2]
    return sum(act(model, grid_observation(node, grid)) == BACKWARD for node in nodes) / len(nodes)


def train_job(job) -> tuple[str, str, float]:
    """Train (or load from the cache) one unit on its grid env: ``(path, hash, exhaustive grid error)``.
    ``job`` is ``(algo, role, grid, train_unit keyword arguments or None, folder)``; None:
    :func:`sb3_mac.experiments.unit_training.mac_unit_training`'s."""
    from sb3_mac.experiments.unit_training import mac_unit_training, train_unit
    from sb3_mac.mac.units import file_hash

    algo, role, grid, settings, folder = job
    model, path = train_unit(algo, role, grid, folder, seed=0, **(settings or mac_unit_training(algo, role, grid)))
    return str(path), file_hash(path), model.mac_grid_error


#: Worker processes start fresh ("spawn"): a worker forked from a parent that has run torch's thread pool (the
#: units' predict, in backward_share) can hang in its first torch call.
_SPAWN = multiprocessing.get_context("spawn")


def _one_thread() -> None:
    """A worker's initializer: one thread for torch and OpenCV. A trial's per-tick work (one small ``predict``,
    one frame) is too small to gain from threads, and the workers already use every core."""
    import cv2
    import torch as th

    th.set_num_threads(1)
    cv2.setNumThreads(1)


def map_jobs(fn, jobs, workers):
    """``fn`` over ``jobs`` in order, in ``workers`` processes (in this one when ``workers <= 1``)."""
    if workers <= 1 or len(jobs) < 2:
        yield from map(fn, jobs)
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=_SPAWN) as pool:
        yield from pool.map(fn, jobs)


def load_trials(path: Path) -> dict:
    path.parent.mkdir(parents=True, exist_ok=True)
    done = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:  # a line cut by an interruption
                continue
            done[row.get("key") or task_key(row)] = row
    return done


def run_all(tasks, workers, deadline=math.inf):
    """Run the trials, a first seed of every table first (so a time-limited run covers every table), the
    fine-tuning after it; start none after ``deadline``."""
    tasks = sorted(tasks, key=lambda t: (t["seed"] > 0, t["kind"] == "finetune"))
    if time.perf_counter() > deadline:
        return
    if workers <= 1 or len(tasks) < 8:
        for task in tasks:
            if time.perf_counter() > deadline:
                return
            yield run_trial(task)
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=_SPAWN, initializer=_one_thread) as pool:
        futures = [pool.submit(run_trial, task) for task in tasks]
        for future in as_completed(futures):
            if future.cancelled():
                continue
            yield future.result()
            if time.perf_counter() > deadline:
                for rest in futures:
                    rest.cancel()  # the ones not started; those running finish and are kept


def _run_name(path) -> str:
    """The runner's run folder holding a unit file (its name says the algorithm, env, grid and seed)."""
    for parent in Path(path).parents:
        if (parent / "spec.json").is_file():
            return parent.name
    return Path(path).name


def _camera_key(robot, camera_grid, navigation_grid, angle) -> tuple:
    """The report's grouping key of a camera-test trial (greedy camera unit)."""
    return "camera", robot, camera_grid, navigation_grid, angle, "greedy"


def _mean(values) -> float:
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(np.mean(values)) if values else math.nan


def _yes(condition) -> str:
    return "yes" if condition else "no"


def _fmt(value, digits=1) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def write_report(
    args, robots, rows, units, floors, camera_sizes, navigation_sizes, mac_cameras, camera_angles, seeds, errors=None
) -> dict:
    from mac_envs.robots import load_profile
    from sb3_mac.experiments.unit_training import (
        CAMERA_BUDGET,
        CAMERA_EVAL_FREQ,
        NAVIGATION_MIN_STEPS,
        NAVIGATION_STEPS_PER_NODE,
    )
    from sb3_mac.mac.mappings import GOAL_BAND_STEPS

    seeds, mac_seeds = seeds
    grid_errors = errors or {}

    lines = [
        "# The paper's robot tests on the simulated robots",
        "",
        "Generated by `python scripts/robot_tests.py"
        + "".join(f" {a}" for a in sys.argv[1:] if not a.startswith("/"))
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
    for (role, grid), (path, digest) in units.items():
        error, backward, drawn = grid_errors.get((role, grid), (math.nan, None, math.nan))
        lines.append(
            f"| {role} | {size_name(grid)} | `{_run_name(path)}` | `{digest}` | {_fmt(error, 2)} | {_fmt(drawn, 2)} | "
            + ("-" if backward is None else f"{backward:.0%}")
            + " |"
        )
    by = defaultdict(list)
    for row in rows:
        if row["kind"] == "finetune" or row.get("controller", "mac") != "mac" or row.get("coupling") == "threshold":
            continue
        if row["camera_algo"] != "foster_ac":
            continue
        key = row["kind"], row["robot"], tuple(row["camera_grid"]), tuple(row["navigation_grid"]), row["angle"]
        by[(*key, row.get("selection", "greedy"))].append(row)
    summary = [
        f"robot tests ({'quick' if args.quick else 'default'} set), unit hashes: "
        + ", ".join(f"{r}{size_name(g)}={d}" for (r, g), (_, d) in units.items())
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
            "| Dist (px) | "
            + " | ".join(_fmt(_mean(r["pixel_error"] for r in per_size[g])) for g in camera_sizes)
            + " |"
        )
        lines.append(
            "| S. error (px) | "
            + " | ".join(_fmt(_mean(r["pixel_error"] for r in succ[g])) for g in camera_sizes)
            + " |"
        )
        lines.append("| pixel floor (px) | " + " | ".join(_fmt(floors[robot, g]) for g in camera_sizes) + " |")
        s_error = {g: _mean(r["pixel_error"] for r in succ[g]) for g in camera_sizes}
        if robot in PAPER_S_ERROR:
            lines.append(
                "| paper's S. error | " + " | ".join(_fmt(PAPER_S_ERROR[robot][g]) for g in camera_sizes) + " |"
            )
            lines.append(
                "| S. error <= paper's | "
                + " | ".join(_yes(s_error[g] <= PAPER_S_ERROR[robot][g]) for g in camera_sizes)
                + " |"
            )
        else:
            lines.append(
                "| S. error within 1 px of the floor | "
                + " | ".join(_yes(abs(s_error[g] - floors[robot, g]) <= 1.0) for g in camera_sizes)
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
                    f"{ok}/{len(trials)}, {_fmt(_mean(r['pixel_error'] for r in trials))}"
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
                f"{size_name(g)} {_fmt(_mean(r['pixel_error'] for r in succ[g]))} (floor {_fmt(floors[robot, g])})"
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
        + f" deg, {mac_seeds} seed(s) each with sampled moves, {args.greedy_seeds} with greedy moves (reached: runs "
        "that ended 'reached' / runs). "
        "Final distance: the robot's front to the landmark's near surface (cm), "
        "mean over the trials. Floor: the robot's geometric floor for that navigation grid (the distance at "
        "which the centred landmark first maps into the goal node, bounded below by collision and occlusion). "
        "The run stops at the first tick at which the landmark's direction (the head's pan/tilt corrected by the "
        "landmark's pixel offset: the angles at which the camera would have it centred) maps into the navigation "
        "unit's goal node. Excess = final - floor; negative when the last move took the robot past the floor "
        "(up to one forward translation, plus gait noise). Within 2 cm: runs whose excess is at most 2 cm. "
        f"Tick limit {args.max_steps}.",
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
            "| navigation | move | floor (cm) | "
            + " | ".join(f"camera {size_name(c)}: final / excess (cm), reached, within 2 cm" for c in mac_cameras)
            + " | paper (5x5 / 20x20) |",
            "|---|---|---|" + "---|" * len(mac_cameras) + "---|",
        ]
        for n, selection in ((n, sel) for n in navigation_sizes for sel in SELECTIONS):
            if not any(by["mac", robot, c, n, a, selection] for c in mac_cameras for a in MAC_ORIENTATIONS):
                continue  # e.g. no greedy runs asked for
            cells, floor = [], math.nan
            for c in mac_cameras:
                trials = [r for a in {r.get("angle") for r in rows} for r in by["mac", robot, c, n, a, selection]]
                floor = _mean(r["floor_cm"] for r in trials)
                final = _mean(r["final_distance_cm"] for r in trials)
                excess = _mean(r["final_distance_cm"] - r["floor_cm"] for r in trials)
                reached = sum(r["status"] == "reached" for r in trials)
                worst = max((r["final_distance_cm"] - r["floor_cm"] for r in trials), default=math.nan)
                within = sum(r["final_distance_cm"] - r["floor_cm"] <= 2.0 for r in trials)
                cells.append(
                    f"{_fmt(final)} / {_fmt(excess)} (worst {_fmt(worst)}), {reached}/{len(trials)}, "
                    f"{within}/{len(trials)}"
                )
                summary.append(
                    f"{robot} MAC nav {size_name(n)} {selection} cam {size_name(c)}: final {_fmt(final)} cm, floor "
                    f"{_fmt(floor)}, excess mean {_fmt(excess)} worst {_fmt(worst)}, reached "
                    f"{reached}/{len(trials)}, within 2 cm {within}/{len(trials)}"
                )
            paper = PAPER_MAC.get(robot, {}).get(n)
            lines.append(
                f"| {size_name(n)} | {selection} | {_fmt(floor)} | "
                + " | ".join(cells)
                + " | "
                + (f"{paper[0]} / {paper[1]}" if paper else "-")
                + " |"
            )
    lines += comparison_section(rows, robots, summary, mac_cameras[-1])
    lines += fine_tuning_section(rows, summary)
    lines += other_learners_section(rows, robots, summary)
    lines += ["", "## Pictures", ""]
    for robot in robots:
        lines.append(f"![{robot} trajectories](robot_tests_trajectories_{robot}.png)")
    lines += ["", "![camera frames](robot_tests_frames.png)", ""]
    text = "\n".join(lines) + "\n"
    docs = Path(args.docs)
    docs.mkdir(parents=True, exist_ok=True)
    (docs / ("robot_tests_quick.md" if args.quick else "robot_tests.md")).write_text(text)
    return {"text": text, "summary": "\n".join(summary)}


def _stats(trials) -> dict:
    return {
        "reached": f"{sum(r['status'] == 'reached' for r in trials)}/{len(trials)}",
        "final": _mean(r["final_distance_cm"] for r in trials),
        "excess": _mean(r["final_distance_cm"] - r["floor_cm"] for r in trials),
        "ticks": _mean(r["ticks"] for r in trials),
        "lost": _mean(r["lost_events"] for r in trials),
        "worst": max((r["final_distance_cm"] for r in trials), default=math.nan),
    }


def comparison_section(rows, robots, summary, camera_grid) -> list[str]:
    """Concurrent vs threshold coupling, and the hand-coded baseline, on the same starts."""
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
        "The baseline's floor is the robot's floor at its lowest tilt; lost: landmark-lost events per run.",
    ]
    for robot in robots:
        lines += [
            "",
            f"### {robot}",
            "",
            "| controller | reached | final (cm) | excess over floor (cm) | worst final (cm) | ticks | lost events |",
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
                and r["navigation_algo"] == "foster_ac"
                and tuple(r["navigation_grid"]) == grid
                and (r.get("controller") == "baseline" or tuple(r["camera_grid"]) == tuple(camera_grid))
                and match(r)
            ]
            st = _stats(trials)
            lines.append(
                f"| {label} | {st['reached']} | {_fmt(st['final'])} | {_fmt(st['excess'])} | {_fmt(st['worst'])} | "
                f"{_fmt(st['ticks'], 0)} | {_fmt(st['lost'])} |"
            )
            summary.append(
                f"{robot} {label}: reached {st['reached']}, final {_fmt(st['final'])} cm, excess {_fmt(st['excess'])}, "
                f"ticks {_fmt(st['ticks'], 0)}, lost {_fmt(st['lost'])}"
            )
    return lines


def _compare_camera(rows):
    return next(
        tuple(r["camera_grid"]) for r in rows if r.get("controller") == "baseline" or r.get("coupling") == "threshold"
    )


def fine_tuning_section(rows, summary) -> list[str]:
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
        "closer to its goal: fewer rotations to face the landmark plus steps to the floor), greedy, over the env's "
        "start states (bearings -90 ... 90 deg at 1.0 and 1.5 m). Backward: the fraction of steps that were "
        "'backward' (the grid-trained units' habit: in Table 2 backward ties with rotation). Seeded.",
        "",
        "| robot | navigation unit | steps on the robot | Error | reached | backward | final distance (cm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in tuned:
        for label, key, steps in (
            ("grid-trained (transfer)", "before", 0),
            ("grid-trained, fine-tuned", "after", r["steps"]),
            ("from scratch on the robot", "scratch", r["steps"]),
        ):
            e = r[key]
            lines.append(
                f"| {r['robot']} | {size_name(r['navigation_grid'])} {label} | {steps} | {_fmt(e['error'])} | "
                f"{e['success_rate']:.0%} | {e['backward_fraction']:.0%} | {_fmt(e['mean_final_distance_cm'])} |"
            )
            summary.append(
                f"{r['robot']} fine-tuning {label}: Error {_fmt(e['error'])}, reached {e['success_rate']:.0%}, "
                f"backward {e['backward_fraction']:.0%}, final {_fmt(e['mean_final_distance_cm'])} cm"
            )
    lines += [
        "",
        "The same navigation units in the MAC controller (camera unit as in (c)), from the orientations of (b):",
        "",
        "| robot | navigation unit | reached | final (cm) | excess over floor (cm) | worst final (cm) | ticks | lost |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in tuned:
        for label, key in (("grid-trained", "before"), (f"fine-tuned ({r['steps']} steps)", "after")):
            st = _stats(r.get("mac", {}).get(key, []))
            lines.append(
                f"| {r['robot']} | {size_name(r['navigation_grid'])} {label} | {st['reached']} | {_fmt(st['final'])} | "
                f"{_fmt(st['excess'])} | {_fmt(st['worst'])} | {_fmt(st['ticks'], 0)} | {_fmt(st['lost'])} |"
            )
            summary.append(
                f"{r['robot']} MAC with the {label} navigation unit: reached {st['reached']}, final "
                f"{_fmt(st['final'])} cm, worst {_fmt(st['worst'])} cm"
            )
    return lines


def other_learners_section(rows, robots, summary) -> list[str]:
    """PPO and DQN units in the same controller, with FosterAC's units of the same grids alongside."""
    others = [r for r in rows if r["kind"] != "finetune" and r["camera_algo"] != "foster_ac"]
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
        "| robot | units | move | camera: aligned | S. error (px) | MAC: reached | within 2 cm of floor | final (cm) "
        "| excess (cm) | ticks | lost |",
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
            s_err = _mean(r["pixel_error"] for r in ok)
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
                within = sum(r["final_distance_cm"] - r["floor_cm"] <= 2.0 for r in mac)
                camera_cells = "|" if shown else f"{len(ok)}/{len(camera)} | {_fmt(s_err)}"
                shown = True
                lines.append(
                    f"| {robot} | {algo} | {selection} | {camera_cells} | {st['reached']} | {within}/{len(mac)} | "
                    f"{_fmt(st['final'])} | {_fmt(st['excess'])} | {_fmt(st['ticks'], 0)} | {_fmt(st['lost'])} |"
                )
                summary.append(
                    f"{robot} {algo} units ({selection}): camera {len(ok)}/{len(camera)} S. error {_fmt(s_err)}; MAC "
                    f"reached {st['reached']}, within 2 cm {within}/{len(mac)}, final {_fmt(st['final'])} cm, "
                    f"excess {_fmt(st['excess'])}"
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


def pictures(args, robots, rows, units, mac_cameras, navigation_sizes) -> None:
    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.mac import LandmarkRecognizer
    from sb3_mac.plotting import frame_strip, plot_trajectories

    docs = Path(args.docs)
    suffix = "_quick" if args.quick else ""
    for robot in robots:
        kept = [r for r in rows if r["kind"] == "mac" and r["robot"] == robot and r.get("poses")]
        runs = [(f"{r['angle']} deg", _PosesRecord(r)) for r in sorted(kept, key=lambda r: r["angle"])]
        landmark = (math.hypot(*kept[0]["landmark_xy"]), 0.0) if kept else None
        grid = size_name(kept[0]["navigation_grid"]) if kept else "?"
        plot_trajectories(
            runs,
            docs / f"robot_tests_trajectories_{robot}{suffix}.png",
            f"{robot}: camera {size_name(mac_cameras[-1])}, navigation {grid} ({PICTURE_SELECTION} moves)\n"
            "(each run rotated by its start bearing)",
            landmark,
        )
    # One run's camera frames, with the detected centre marked.
    robot_name = "aibo" if "aibo" in robots else robots[0]
    task = {
        "camera_path": units["camera", mac_cameras[-1]][0],
        "camera_algo": "foster_ac",
        "camera_grid": mac_cameras[-1],
        "navigation_path": units["navigation", navigation_sizes[-1]][0],
        "navigation_algo": "foster_ac",
        "navigation_grid": navigation_sizes[-1],
        "selection": PICTURE_SELECTION,
    }
    profile = load_profile(robot_name)
    robot = _FrameKeeper(SimulatedRobot(profile, landmark_bearing_deg=45.0, seed=0))
    _seed_draws(0)
    record = _controller(task).run(robot, max_steps=args.max_steps)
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


if __name__ == "__main__":
    sys.exit(main())
