"""Train (or load from the cache) the grid units the MAC drives.

The hyperparameters are those of ``zoo_configs/<algo>.yml`` for ``CameraGrid-v0`` /
``NavigationGrid-v0`` (the same as ``python -m sb3_mac.train --algo <algo> --env <id>``) or the
class defaults (``config="defaults"``), with the grid and, optionally, the number of steps
overridden; :func:`mac_unit_training` says which the MAC's scripts use. Each unit is one run of the
experiment runner (:mod:`sb3_mac.experiments`), which keeps finished runs (resumable) and
never leaves a half-written one looking finished.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mac_envs import check_grid
from mac_envs.contract import ENV_IDS
from sb3_mac.experiments.formatting import size_name
from sb3_mac.experiments.learners import algorithm_property
from sb3_mac.experiments.unit_files import (  # noqa: F401 (the units' names, as before)
    UNIT_RECORD,
    algorithm,
    load_unit,
    read_unit_record,
    unit_record_path,
)


def mac_algorithms() -> tuple[str, ...]:
    """The algorithms the MAC's units can be trained with (:func:`mac_unit_training`), sorted: those of the learner
    table (:data:`~sb3_mac.experiments.learners.LEARNERS`) that are in the zoo's ``ALGOS`` and either train as the
    paper's units do or have a zoo config for both grid envs."""
    from sb3_mac.experiments.learners import LEARNERS

    algorithm("foster_ac")  # the zoo's table, FosterAC registered
    from rl_zoo3 import ALGOS

    usable = []
    for algo in sorted({learner.algo for learner in LEARNERS.values()} & set(ALGOS)):
        if not algorithm_property(algo, "paper_unit_training", False):
            try:
                for role in ENV_IDS:
                    zoo_hyperparameters(algo, role)["n_timesteps"]
            except (ValueError, KeyError, OSError):
                continue
        usable.append(algo)
    return tuple(usable)


def zoo_hyperparameters(algo: str, role: str) -> dict[str, Any]:
    """The ``zoo_configs/<algo>.yml`` entry for the role's grid env, as a dict (the runner's reading of it)."""
    from sb3_mac.experiments import RunSpec

    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
    return RunSpec(algo=algo, env_id=ENV_IDS[role], seed=0, n_timesteps=1).base_hyperparams()


def train_unit(
    algo: str,
    role: str,
    grid,
    folder: str | Path,
    seed: int = 0,
    n_timesteps: int | None = None,
    config: str = "zoo",
    eval_freq: int | None = None,
    stop_when_solved: bool = False,
    hyperparams: dict[str, Any] | None = None,
    n_envs: int | None = None,
    progress: Callable[[int], object] | None = None,
) -> tuple[Any, Path]:
    """Train a unit on its grid env with the zoo config through the experiment runner, or load it if it is cached.

    The training is one run of :mod:`sb3_mac.experiments` (the zoo's own training, on the batched
    ``GridVecEnv``), with one exhaustive evaluation at its end; the runner keeps finished runs,
    so a second call loads the unit instead of retraining it.

    :param algo: ``foster_ac``, ``ppo``, ``dqn`` or ``a2c``.
    :param role: ``"camera"`` or ``"navigation"``.
    :param grid: the unit's grid ``(nx, ny)``.
    :param folder: the runner's results folder (the unit cache).
    :param seed: the training seed.
    :param n_timesteps: the step budget; default the config's ``n_timesteps``.
    :param config: where the hyperparameters come from (:attr:`RunSpec.config`): ``"zoo"`` (our zoo configs)
        or ``"defaults"`` (the class defaults; for FosterAC the paper's settings: winner-take-all cells).
    :param eval_freq: the exhaustive evaluation every this many steps; default once, at the end.
    :param stop_when_solved: stop training at the first solved evaluation instead of using the whole budget.
    :param hyperparams: overrides on top of the config (:attr:`RunSpec.hyperparams`), e.g. ``{"gamma": 0.9}``.
    :param n_envs: the number of training envs (:attr:`RunSpec.n_envs`); None: the config's.
    :param progress: called with the env steps trained so far while the unit trains (a progress bar's hook,
        :func:`sb3_mac.experiments.runner.run`'s ``on_steps``); never called for a cached unit.
    :return: ``(model, path)``; ``model.mac_role`` is the role, ``model.mac_grid`` the grid, ``model.mac_hash``
        its :func:`~sb3_mac.mac.units.unit_hash` (role, grid and weights: the same seed gives the same hash),
        ``model.mac_grid_error`` the exhaustive grid error at the end of training and ``model.mac_solved``
        whether the run solved its grid.
    :raises UnitMismatch: if the cached file is not this unit (:func:`load_unit`). The unit is recorded
        (:data:`UNIT_RECORD`, beside its model) the first time; a cached run from before records were kept is
        checked by its exhaustive grid error (it must be the one its ``result.json`` holds), then recorded.
    """
    from sb3_mac.experiments import RunSpec, run

    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
    grid = check_grid(grid)
    algorithm(algo)
    if n_timesteps is None:
        if config != "zoo":
            raise ValueError(f"n_timesteps must be given with config={config!r} (only the zoo configs carry one)")
        n_timesteps = zoo_hyperparameters(algo, role)["n_timesteps"]
    steps = int(n_timesteps)
    spec = RunSpec(
        algo=algo,
        env_id=ENV_IDS[role],
        seed=seed,
        n_timesteps=steps,
        env_kwargs={"grid": grid},
        hyperparams=hyperparams or {},
        config=config,
        n_envs=n_envs,
        eval_freq=int(eval_freq or steps),
        stop_when_solved=stop_when_solved,
    )
    result = run(spec, folder, on_steps=progress)
    path = Path(folder) / spec.key / result.model_path
    recorded = unit_record_path(path).exists()
    model = load_unit(path, algo, role, grid, recorded=recorded)
    if not recorded:  # trained just now, or cached before units were recorded: check the file, then record it
        if result.reused:
            _check_grid_error(model, path, role, grid, float(result.final_error))
        write_unit_record(path, algo, role, grid, model.mac_hash)
    model.mac_grid_error = float(result.final_error)
    model.mac_solved = bool(result.solved)
    return model, path


def write_unit_record(path: str | Path, algo: str, role: str, grid, digest: str) -> Path:
    """Record the unit in model file ``path`` (its algorithm, role, grid and unit hash) beside it, atomically.

    :return: the record's path.
    """
    from sb3_mac.experiments.keyed_lines import atomic_write

    record = unit_record_path(path)
    fields = {"algo": algo, "role": role, "grid": list(check_grid(grid)), "unit_hash": digest, "model": Path(path).name}
    atomic_write(record, json.dumps(fields, indent=1) + "\n")
    return record


def _check_grid_error(model: Any, path: Path, role: str, grid, recorded_error: float) -> None:
    """For a cached unit with no record (trained before units were recorded): the file's exhaustive error on its
    grid must be the one its run recorded, else the file is not the run's unit."""
    from sb3_mac.evaluation import evaluate_exhaustive
    from sb3_mac.mac.units import UnitMismatch

    error = float(evaluate_exhaustive(model, ENV_IDS[role], {"grid": grid}).error)
    if not math.isclose(error, recorded_error, rel_tol=1e-9, abs_tol=1e-9):
        raise UnitMismatch(
            f"{path}: its exhaustive grid error on {ENV_IDS[role]} {size_name(grid)} is {error:.4f}, but "
            f"its run recorded {recorded_error:.4f} (result.json): the file is not the run's unit; delete its run "
            "folder to retrain"
        )


#: FosterAC's navigation units: training steps per grid node (the budget grows with the grid), at least
#: NAVIGATION_MIN_STEPS (:func:`navigation_budget`). The greedy policy is solved long before, but the unit's
#: own drawn moves (Eq. 6, what the MAC's sampled moves use) stay flat at rarely visited nodes until about
#: this much training: with gamma 0.9, 33x25's drawn-move error is 1.9 after 1,000 steps per node.
NAVIGATION_STEPS_PER_NODE = 1000
NAVIGATION_MIN_STEPS = 50_000
#: FosterAC's navigation units: the discount, the largest of the paper's three (0.6, 0.7, 0.9). What the actor
#: learns d moves from the goal scales with gamma^d; a 33x25 navigation path is up to about 40 moves, where
#: the class default 0.7 leaves 0.7^40 = 6e-7 and 0.9 leaves 0.015. The greedy policy is solved either way,
#: but with 0.7 the drawn moves (Eq. 6) far from the goal stay close to uniform, and a robot driven by them
#: wanders (see docs/robot_tests.md, the units' drawn-move error).
NAVIGATION_GAMMA = 0.9
#: The discount of the paper protocol's navigation units in the robot tests: FosterAC's class default, the middle of
#: the paper's three. :data:`NAVIGATION_GAMMA` is our addition, measured against it.
PAPER_NAVIGATION_GAMMA = 0.7
#: FosterAC's units: training envs, stepped together (``GridVecEnv``); FosterAC learns from each env's transition
#: in turn, so the per-step cost of Python is shared by this many transitions.
UNIT_ENVS = 8
#: FosterAC's camera units: trained until solved, checked every this many steps, within this budget.
CAMERA_EVAL_FREQ, CAMERA_BUDGET = 50_000, 1_000_000


def navigation_budget(grid) -> int:
    """A FosterAC navigation unit's training steps: :data:`NAVIGATION_STEPS_PER_NODE` per node, at least
    :data:`NAVIGATION_MIN_STEPS`, rounded up to 10,000 (the robot tests' units and the reproduction's networks)."""
    grid = check_grid(grid)
    return max(NAVIGATION_MIN_STEPS, -(-NAVIGATION_STEPS_PER_NODE * grid[0] * grid[1] // 10_000) * 10_000)


def mac_unit_training(algo: str, role: str, grid, navigation_gamma: float = NAVIGATION_GAMMA) -> dict[str, Any]:
    """How the MAC's units are trained (the robot tests, ``python -m sb3_mac.drive``): :func:`train_unit`'s
    keyword arguments for one unit.

    - FosterAC: the class defaults (``config="defaults"``: the paper's settings, winner-take-all place
      cells: the units the paper's robots ran, not the population-mode ``zoo_configs/foster_ac.yml``).
      Camera: until solved (an exhaustive check every :data:`CAMERA_EVAL_FREQ` steps, at most
      :data:`CAMERA_BUDGET`). Navigation: :func:`navigation_budget` steps, with ``navigation_gamma`` (default
      the paper's largest discount, :data:`NAVIGATION_GAMMA`; the robot tests' paper protocol trains with
      :data:`PAPER_NAVIGATION_GAMMA`).
    - Other algorithms (PPO, DQN, ...): our zoo config, its ``n_timesteps`` as the budget, checked ten
      times, stopped once solved.
    """
    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
    if (
        isinstance(navigation_gamma, bool)
        or not isinstance(navigation_gamma, (int, float))
        or not 0 < navigation_gamma < 1
    ):
        raise ValueError(f"navigation_gamma must be a discount in (0, 1), got {navigation_gamma!r}")
    grid = check_grid(grid)
    if not algorithm_property(algo, "paper_unit_training", False):
        steps = int(zoo_hyperparameters(algo, role)["n_timesteps"])
        return dict(n_timesteps=steps, config="zoo", eval_freq=max(steps // 10, 1), stop_when_solved=True)
    if role == "camera":
        return dict(
            n_timesteps=CAMERA_BUDGET,
            config="defaults",
            n_envs=UNIT_ENVS,
            eval_freq=CAMERA_EVAL_FREQ,
            stop_when_solved=True,
        )
    steps = navigation_budget(grid)
    return dict(
        n_timesteps=steps,
        config="defaults",
        n_envs=UNIT_ENVS,
        hyperparams={"gamma": float(navigation_gamma)},
        eval_freq=steps,
        stop_when_solved=False,
    )


def train_mac_unit(
    algo: str, role: str, grid, folder: str | Path, seed: int = 0, progress: Callable[[int], object] | None = None
) -> tuple[Any, Path]:
    """:func:`train_unit` with :func:`mac_unit_training`'s settings: the units the MAC's scripts drive."""
    return train_unit(algo, role, grid, folder, seed=seed, progress=progress, **mac_unit_training(algo, role, grid))
