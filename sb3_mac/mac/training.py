"""Train (or load from the cache) the grid units the MAC drives, with our zoo configs.

The hyperparameters are those of ``zoo_configs/<algo>.yml`` for ``CameraGrid-v0`` /
``NavigationGrid-v0`` (the same as ``python -m sb3_mac.train --algo <algo> --env <id>``), with
the grid and, optionally, the number of steps overridden. Each unit is one run of the
experiment runner (:mod:`sb3_mac.experiments`), which keeps finished runs (resumable) and
never leaves a half-written one looking finished.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mac_envs import check_grid

ENV_IDS = {"camera": "CameraGrid-v0", "navigation": "NavigationGrid-v0"}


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
    :return: ``(model, path)``; ``model.mac_grid`` is the grid, ``model.mac_grid_error`` the exhaustive grid
        error at the end of training and ``model.mac_solved`` whether the run solved its grid.
    """
    from sb3_mac.experiments import RunSpec, run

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
        config=config,
        eval_freq=int(eval_freq or steps),
        stop_when_solved=stop_when_solved,
    )
    result = run(spec, folder)
    path = Path(folder) / spec.key / result.model_path
    model = cls.load(path, device="cpu")
    model.mac_grid = grid
    model.mac_grid_error = float(result.final_error)
    model.mac_solved = bool(result.solved)
    return model, path
