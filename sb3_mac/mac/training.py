"""Train (or load from a cache) the grid units the MAC drives, with our zoo configs.

The hyperparameters are those of ``zoo_configs/<algo>.yml`` for ``CameraGrid-v0`` /
``NavigationGrid-v0`` (the same as ``python -m sb3_mac.train --algo <algo> --env <id>``), with
the grid and, optionally, the number of steps overridden. Training is in-process, so a
script can train the dozen small units it needs in seconds each.

Units are saved as ``<folder>/<algo>_<role>_<nx>x<ny>_s<seed>_<steps>.zip``; an existing file is
loaded instead of retrained (resumable), and a unit is written to a temporary file first and
renamed, so an interrupted run never leaves a broken file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from mac_envs import check_grid

ENV_IDS = {"camera": "CameraGrid-v0", "navigation": "NavigationGrid-v0"}
#: The zoo's own keys of a config entry, which are not constructor arguments.
_ZOO_KEYS = (
    "n_timesteps",
    "n_envs",
    "env_kwargs",
    "policy",
    "normalize",
    "frame_stack",
    "env_wrapper",
    "callback",
    "vec_env_wrapper",
)


def algorithm(algo: str):
    """The model class of a zoo algorithm name (``foster_ac``, ``ppo``, ``dqn``, ``a2c``)."""
    if algo == "foster_ac":
        from sb3_mac.foster_ac import FosterAC

        return FosterAC
    import stable_baselines3

    try:
        return {"ppo": stable_baselines3.PPO, "dqn": stable_baselines3.DQN, "a2c": stable_baselines3.A2C}[algo]
    except KeyError:
        raise ValueError(f"algo must be one of foster_ac, ppo, dqn, a2c; got {algo!r}") from None


def zoo_hyperparameters(algo: str, role: str) -> dict[str, Any]:
    """The ``zoo_configs/<algo>.yml`` entry for the role's grid env, as a dict."""
    from sb3_mac.zoo import default_config

    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
    path = default_config(algo)
    if path is None:
        raise ValueError(f"no zoo config zoo_configs/{algo}.yml found")
    with open(path) as handle:
        config = yaml.safe_load(handle)
    if ENV_IDS[role] not in config:
        raise ValueError(f"{path} has no entry for {ENV_IDS[role]}")
    return dict(config[ENV_IDS[role]])


def _constructor_kwargs(hyperparameters: dict[str, Any]) -> dict[str, Any]:
    import torch as th

    kwargs = {k: v for k, v in hyperparameters.items() if k not in _ZOO_KEYS}
    if isinstance(kwargs.get("policy_kwargs"), str):  # as the zoo does: a Python expression
        kwargs["policy_kwargs"] = eval(kwargs["policy_kwargs"], {"dict": dict, "th": th, "nn": th.nn})
    return kwargs


def unit_path(folder: str | Path, algo: str, role: str, grid, seed: int, n_timesteps: int) -> Path:
    nx, ny = check_grid(grid)
    return Path(folder) / f"{algo}_{role}_{nx}x{ny}_s{seed}_{n_timesteps}.zip"


def train_unit(
    algo: str,
    role: str,
    grid,
    folder: str | Path,
    seed: int = 0,
    n_timesteps: int | None = None,
) -> tuple[Any, Path]:
    """Train a unit on its grid env with the zoo config, or load it if it is cached.

    :param algo: ``foster_ac``, ``ppo``, ``dqn`` or ``a2c``.
    :param role: ``"camera"`` or ``"navigation"``.
    :param grid: the unit's grid ``(nx, ny)``.
    :param folder: the cache folder.
    :param seed: the training seed.
    :param n_timesteps: the step budget; default the config's ``n_timesteps``.
    :return: ``(model, path)``; ``model.mac_grid`` is the grid.
    """
    from stable_baselines3.common.env_util import make_vec_env

    import mac_envs  # noqa: F401  (registers the grid envs)

    grid = check_grid(grid)
    hyperparameters = zoo_hyperparameters(algo, role)
    steps = int(n_timesteps if n_timesteps is not None else hyperparameters["n_timesteps"])
    path = unit_path(folder, algo, role, grid, seed, steps)
    cls = algorithm(algo)
    if path.is_file():
        model = cls.load(path, device="cpu")
    else:
        env_kwargs = {**hyperparameters.get("env_kwargs", {}), "grid": grid}
        env = make_vec_env(
            ENV_IDS[role], n_envs=int(hyperparameters.get("n_envs", 1)), seed=seed, env_kwargs=env_kwargs
        )
        model = cls(
            hyperparameters.get("policy", "MlpPolicy"),
            env,
            seed=seed,
            device="cpu",
            **_constructor_kwargs(hyperparameters),
        )
        model.learn(steps)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.stem + ".partial")
        model.save(partial)
        os.replace(partial.with_suffix(".partial.zip") if not partial.exists() else partial, path)
    model.mac_grid = grid
    return model, path
