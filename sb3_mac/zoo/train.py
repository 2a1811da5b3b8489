"""``python -m sb3_mac.train``: the RL Baselines3 Zoo's own ``train``, with FosterAC and our envs.

Every zoo flag works as documented by the zoo (``python -m sb3_mac.train -h``), and
the logs have the zoo's layout (``<log-folder>/<algo>/<env>_<run>/``). This module adds
four things and nothing else:

1. :func:`sb3_mac.zoo.register` puts ``foster_ac`` into the zoo's ``ALGOS`` and its
   Optuna sampler into ``HYPERPARAMS_SAMPLER``, and imports ``mac_envs``;
2. when the env is one of ours (``CameraGrid-v0``, ``NavigationGrid-v0``) and no
   ``-conf``/``--conf-file`` was given, ``-conf <zoo_configs>/<algo>.yml`` is put in
   front of the arguments before the zoo parses them (if we ship that file);
3. with ``-optimize --storage URL``, Optuna's tables are created (with retries) before
   the zoo starts, so several workers can start at once on a new database;
4. an error that comes from the hyperparameters (a key the algorithm does not take,
   broken YAML, a missing ``n_timesteps``, a value the constructor rejects) is re-raised
   as :class:`ZooConfigError`, whose message names the file, the env entry and the key.

Example::

    python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0
    python -m sb3_mac.train --algo ppo --env NavigationGrid-v0 --env-kwargs "grid:(9,7)" -tb tb
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Sequence
from types import TracebackType
from typing import Any

from sb3_mac.zoo import CONFIG_DIR_VARIABLE, OUR_ENV_IDS, default_config, register, zoo_config_dir

_CONF_LONG, _CONF_SHORT = "--conf-file", "-conf"
_ALGO_LONG = "--algo"
_ENV_LONG = "--env"
_DEFAULT_ALGO = "ppo"  # the zoo's default for --algo

# Zoo methods whose failures come from the hyperparameters (file, -params or a stored trial).
_CONFIG_STAGES = frozenset({"read_hyperparameters", "_preprocess_hyperparams", "_preprocess_schedules", "load_trial"})
# Zoo methods that build the model from those hyperparameters.
_MODEL_STAGES = frozenset({"setup_experiment", "objective", "_load_pretrained_agent"})
_UNEXPECTED_KWARG = re.compile(r"unexpected keyword argument '([^']+)'")


class ZooConfigError(ValueError):
    """The zoo could not use the hyperparameters; the message names the file and the key."""


def _option_name(token: str) -> str:
    return token.split("=", 1)[0]


def _is_conf_option(name: str) -> bool:
    """``-conf``/``--conf-file`` or an abbreviation argparse would accept for one of them."""
    if name.startswith("--"):
        return len(name) > 2 and _CONF_LONG.startswith(name)
    return name.startswith("-") and len(name) >= 2 and _CONF_SHORT.startswith(name)


def _option_value(argv: Sequence[str], matches: Any) -> str | None:
    """The value of the last option in ``argv`` whose name satisfies ``matches``."""
    value = None
    for i, token in enumerate(argv):
        if token == "--":
            break
        name = _option_name(token)
        if not token.startswith("-") or not matches(name):
            continue
        if "=" in token:
            value = token.split("=", 1)[1]
        elif i + 1 < len(argv):
            value = argv[i + 1]
    return value


def with_default_config(argv: Sequence[str]) -> list[str]:
    """``argv`` with ``-conf <zoo_configs>/<algo>.yml`` in front when that is the right default.

    Only when the env is one of ours, no ``-conf``/``--conf-file`` was given, and we ship
    a file for the algorithm; otherwise ``argv`` is returned unchanged, so the zoo uses
    its own ``hyperparams/<algo>.yml`` (and its own error if the env is not in it).
    """
    argv = list(argv)
    if any(token.startswith("-") and _is_conf_option(_option_name(token)) for token in argv):
        return argv
    env_id = _option_value(argv, lambda name: name == _ENV_LONG)
    if env_id not in OUR_ENV_IDS:
        return argv
    algo = _option_value(argv, lambda name: len(name) > 2 and _ALGO_LONG.startswith(name)) or _DEFAULT_ALGO
    if zoo_config_dir() is None:
        raise ZooConfigError(
            f"sb3-mac's zoo_configs folder was not found (neither inside the installed sb3_mac package nor next "
            f"to it in a source checkout), so there is no default config for --env {env_id}; pass -conf FILE or "
            f"set ${CONFIG_DIR_VARIABLE} to a folder of <algo>.yml files"
            + (
                f" (it is set to {os.environ[CONFIG_DIR_VARIABLE]!r}, not a folder)"
                if os.environ.get(CONFIG_DIR_VARIABLE)
                else ""
            )
        )
    config = default_config(algo)
    if config is None:
        return argv
    return [_CONF_SHORT, str(config), *argv]


def prepare_optuna_storage(argv: Sequence[str], attempts: int = 5) -> None:
    """Create the tables of an ``-optimize --storage`` database before the zoo opens it.

    Several workers started at the same moment on a new database race to create Optuna's
    tables, and all but one fail (SQLite: ``table ... already exists``). Here each worker
    retries the creation a few times, so they can all start at once; the zoo then finds
    the tables in place. Journal storages (``*.log``) and anything that still fails are
    left to the zoo, which reports its own error.
    """
    if not any(_option_name(t) in ("-optimize", "--optimize-hyperparameters") for t in argv):
        return
    url = _option_value(argv, lambda name: name == "--storage")
    if not url or url.endswith(".log"):
        return
    import random
    import time

    import optuna
    import sqlalchemy.exc

    for attempt in range(attempts):
        try:
            optuna.storages.RDBStorage(url)
            return
        except (sqlalchemy.exc.OperationalError, sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
            time.sleep(0.2 + random.random() * 0.5 * (attempt + 1))


def _zoo_frames(tb: TracebackType | None) -> list[tuple[str, dict[str, Any]]]:
    """``(function name, locals)`` of each frame of the zoo's ExperimentManager in a traceback, outermost first."""
    frames = []
    while tb is not None:
        frame = tb.tb_frame
        owner = frame.f_locals.get("self")
        if type(owner).__name__ == "ExperimentManager" or (
            owner is not None and any(c.__name__ == "ExperimentManager" for c in type(owner).__mro__)
        ):
            frames.append((frame.f_code.co_name, frame.f_locals))
        tb = tb.tb_next
    return frames


def _innermost_frame_name(tb: TracebackType | None) -> str | None:
    name = None
    while tb is not None:
        name = tb.tb_frame.f_code.co_name
        tb = tb.tb_next
    return name


def explain_config_error(exc: BaseException) -> ZooConfigError | None:
    """A :class:`ZooConfigError` naming file, env entry and key, if ``exc`` came from the hyperparameters."""
    import yaml

    frames = _zoo_frames(exc.__traceback__)
    if not frames:
        return None
    stage, frame_locals = frames[-1]
    manager = frame_locals["self"]
    config = getattr(manager, "config", "?")
    algo = getattr(manager, "algo", "?")
    env_id = getattr(getattr(manager, "env_name", None), "gym_id", "?")
    custom = getattr(manager, "custom_hyperparams", None) or {}
    where = f"the hyperparameters for --algo {algo} --env {env_id} (file {config}, entry '{env_id}' or 'default'"
    where += f"; -params {custom})" if custom else ")"

    if isinstance(exc, yaml.YAMLError):
        return ZooConfigError(f"hyperparameter file {config} is not valid YAML: {exc}")
    if stage in _CONFIG_STAGES:
        if isinstance(exc, KeyError):
            return ZooConfigError(f"{where} lack the required key {exc}")
        return ZooConfigError(f"{where} could not be read: {type(exc).__name__}: {exc}")
    if stage not in _MODEL_STAGES:
        return None
    from rl_zoo3.utils import ALGOS
    from stable_baselines3.common.base_class import BaseAlgorithm

    algo_class = ALGOS.get(algo)
    match = _UNEXPECTED_KWARG.search(str(exc))
    if isinstance(exc, TypeError) and match and _innermost_frame_name(exc.__traceback__) == stage:
        # Raised at the zoo's `ALGOS[algo](..., **hyperparams)` call itself: a key the class does not take.
        key = match.group(1)
        source = "-params" if key in custom else f"{config} (entry '{env_id}' or 'default')"
        accepted = ""
        if algo_class is not None:
            import inspect

            names = [
                p
                for p in inspect.signature(algo_class.__init__).parameters
                if p not in ("self", "env") and not p.startswith("_")
            ]
            accepted = f"; {algo_class.__name__} accepts: {', '.join(names)}"
        return ZooConfigError(
            f"unknown hyperparameter '{key}' for --algo {algo} --env {env_id}, from {source}. "
            f"It is not an argument of {getattr(algo_class, '__name__', algo)} and not a zoo key "
            f"(n_timesteps, n_envs, policy, env_kwargs, normalize, env_wrapper, callback, ...){accepted}"
        )
    # Raised while the algorithm (or its policy) was being built from the hyperparameters: the outermost
    # frame of the model is its constructor (not `learn`, whose errors are not about the config).
    tb, building = exc.__traceback__, False
    while tb is not None:
        if isinstance(tb.tb_frame.f_locals.get("self"), BaseAlgorithm):
            building = tb.tb_frame.f_code.co_name in ("__init__", "_setup_model")
            break
        tb = tb.tb_next
    if building:
        return ZooConfigError(
            f"{where} were rejected by {getattr(algo_class, '__name__', algo)}: {type(exc).__name__}: {exc}"
        )
    return None


def main(argv: Sequence[str] | None = None) -> None:
    """Run the zoo's ``train`` with FosterAC registered and our default configs."""
    register()
    import rl_zoo3.train

    arguments = list(sys.argv[1:] if argv is None else argv)
    try:
        arguments = with_default_config(arguments)
    except ZooConfigError as exc:
        raise SystemExit(f"sb3_mac.train: error: {exc}") from None
    prepare_optuna_storage(arguments)
    sys.argv = [sys.argv[0], *arguments]
    try:
        rl_zoo3.train.train()
    except Exception as exc:
        clearer = explain_config_error(exc)
        if clearer is None:
            raise
        raise clearer from exc


if __name__ == "__main__":
    main()
