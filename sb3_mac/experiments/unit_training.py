"""Train (or load from the cache) the grid units the MAC drives.

The hyperparameters are those of ``zoo_configs/<algo>.yml`` for ``CameraGrid-v0`` /
``NavigationGrid-v0`` (the same as ``python -m sb3_mac.train --algo <algo> --env <id>``) or the
class defaults (``config="defaults"``), with the grid and, optionally, the number of steps
overridden; :func:`mac_unit_training` says which the MAC's scripts use. Each unit is one run of the
experiment runner (:mod:`sb3_mac.experiments`), which keeps finished runs (resumable) and
never leaves a half-written one looking finished.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mac_envs import check_grid
from mac_envs.contract import ENV_IDS
from sb3_mac.experiments.learners import algorithm_property


def algorithm(algo: str):
    """The model class of a zoo algorithm name (``foster_ac``, ``ppo``, ``dqn``, ...): the zoo's own ``ALGOS``,
    with FosterAC registered, the same table the runner trains with."""
    from sb3_mac.zoo import register

    register()
    from rl_zoo3 import ALGOS

    try:
        return ALGOS[algo]
    except KeyError:
        raise ValueError(f"algo must be one of the zoo's algorithms {sorted(ALGOS)}; got {algo!r}") from None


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
    :return: ``(model, path)``; ``model.mac_role`` is the role, ``model.mac_grid`` the grid, ``model.mac_hash``
        its :func:`~sb3_mac.mac.units.unit_hash` (role, grid and weights: the same seed gives the same hash),
        ``model.mac_grid_error`` the exhaustive grid error at the end of training and ``model.mac_solved``
        whether the run solved its grid.
    """
    from sb3_mac.experiments import RunSpec, run
    from sb3_mac.mac.units import unit_hash

    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
    grid = check_grid(grid)
    cls = algorithm(algo)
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
    result = run(spec, folder)
    path = Path(folder) / spec.key / result.model_path
    model = cls.load(path, device="cpu")
    model.mac_role = role
    model.mac_grid = grid
    model.mac_hash = unit_hash(model, role, grid)
    model.mac_grid_error = float(result.final_error)
    model.mac_solved = bool(result.solved)
    return model, path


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


def mac_unit_training(algo: str, role: str, grid) -> dict[str, Any]:
    """How the MAC's units are trained (the robot tests, ``python -m sb3_mac.drive``): :func:`train_unit`'s
    keyword arguments for one unit.

    - FosterAC: the class defaults (``config="defaults"``: the paper's settings, winner-take-all place
      cells: the units the paper's robots ran, not the population-mode ``zoo_configs/foster_ac.yml``).
      Camera: until solved (an exhaustive check every :data:`CAMERA_EVAL_FREQ` steps, at most
      :data:`CAMERA_BUDGET`). Navigation: :func:`navigation_budget` steps, with the paper's largest discount,
      ``gamma =`` :data:`NAVIGATION_GAMMA`.
    - Other algorithms (PPO, DQN, ...): our zoo config, its ``n_timesteps`` as the budget, checked ten
      times, stopped once solved.
    """
    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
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
        hyperparams={"gamma": NAVIGATION_GAMMA},
        eval_freq=steps,
        stop_when_solved=False,
    )


def train_mac_unit(algo: str, role: str, grid, folder: str | Path, seed: int = 0) -> tuple[Any, Path]:
    """:func:`train_unit` with :func:`mac_unit_training`'s settings: the units the MAC's scripts drive."""
    return train_unit(algo, role, grid, folder, seed=seed, **mac_unit_training(algo, role, grid))
