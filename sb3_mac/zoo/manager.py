"""The one RL Zoo ``ExperimentManager`` of sb3-mac, used by ``python -m sb3_mac.train`` and by the experiment runner.

:class:`MacExperimentManager` subclasses the zoo's :class:`~rl_zoo3.exp_manager.ExperimentManager`
and overrides only public methods:

1. **One config-lookup rule.** The file: :func:`default_config_for` (our ``zoo_configs/<algo>.yml``
   for the env ids this project registers, when no ``-conf`` is given); the entry: :func:`read_config_entry`
   (the entry named for the env, else ``atari`` for an Atari env, else ``default``, as the zoo reads it).
   The runner's :meth:`~sb3_mac.experiments.spec.RunSpec.base_hyperparams` reads its entry with the same two
   functions, so a run's key hashes what the zoo then trains with.
2. **Checked hyperparameters**: the YAML syntax, the env entry, every key against the algorithm's
   constructor signature plus the zoo's own keys (:data:`ZOO_KEYS`), the constructor's required arguments
   and ``n_timesteps``; a value the env or the algorithm rejects is re-raised. All are a
   :class:`ZooConfigError` naming the file, the entry and the key.
3. **The batched training env**: on our grid envs the training env is ``mac_envs.make_grid_vec_env``
   (``GridVecEnv``, a drop-in for ``make_vec_env`` + ``Monitor`` with identical transitions and seeded
   starts) whenever the zoo would build a plain ``DummyVecEnv`` (no wrapper, normalisation, frame stack or
   monitor keywords); :attr:`MacExperimentManager.use_grid_vec_env` overrides the choice (the runner's
   ``RunSpec.vec_env``). Evaluation envs are always the zoo's own.
4. **Run folders**: each run claims its ``<env>_<n>`` folder atomically (:func:`claim_run_folder`), and a
   run that fails before it has trained anything removes the folder it created.
5. with ``-optimize --storage URL``, Optuna's tables are created (with retries) before the zoo opens the study.
"""

from __future__ import annotations

import copy
import difflib
import functools
import inspect
import os
import random
import shutil
import time
from pathlib import Path
from typing import Any

import yaml
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.utils import get_latest_run_id

from sb3_mac.zoo import CONFIG_DIR_VARIABLE, OUR_ENV_IDS, default_config, zoo_config_dir

#: Hyperparameter keys the zoo consumes itself (and removes) before it calls the algorithm's
#: constructor: those ``ExperimentManager`` deletes from the hyperparameters in rl_zoo3 2.9
#: (``tests/test_zoo_train.py`` checks this list against the installed zoo's code).
ZOO_KEYS = frozenset(
    {
        "n_timesteps",
        "n_envs",
        "env_kwargs",
        "normalize",
        "monitor_kwargs",
        "frame_stack",
        "env_wrapper",
        "vec_env_wrapper",
        "callback",
        "noise_type",
        "noise_std",
    }
)
#: Constructor arguments the zoo passes itself, from its own flags; a config may not set them.
ZOO_SUPPLIED = {
    "env": "--env",
    "tensorboard_log": "-tb",
    "seed": "--seed",
    "verbose": "--verbose",
    "device": "--device",
}
#: Files the zoo writes at start-up that record the arguments, not results.
_RECORD_FILES = frozenset({"config.yml", "args.yml", "command.txt"})


class ZooConfigError(ValueError):
    """The zoo could not use the hyperparameters; the message names the file, the entry and the key."""


def default_config_for(algo: str, env_id: str) -> Path | None:
    """Our ``zoo_configs/<algo>.yml`` when it is the default for ``--algo algo --env env_id``.

    :param algo: the zoo name of the algorithm.
    :param env_id: the Gymnasium id.
    :return: the file, or None when the zoo's own ``hyperparams/<algo>.yml`` is the default
        (the env is not one of ours, or we ship no file for ``algo``).
    :raises ZooConfigError: the env is ours but no ``zoo_configs`` folder was found.
    """
    if env_id not in OUR_ENV_IDS:
        return None
    if zoo_config_dir() is None:
        override = os.environ.get(CONFIG_DIR_VARIABLE)
        raise ZooConfigError(
            f"sb3-mac's zoo_configs folder was not found (neither inside the installed sb3_mac package nor next "
            f"to it in a source checkout), so there is no default config for --env {env_id}; pass -conf FILE or "
            f"set ${CONFIG_DIR_VARIABLE} to a folder of <algo>.yml files"
            + (f" (it is set to {override!r}, not a folder)" if override else "")
        )
    return default_config(algo)


def _is_atari(env_id: str) -> bool:
    """The zoo's ``is_atari``; False for an id Gymnasium does not know (the zoo names an unknown env itself)."""
    try:
        return ExperimentManager.is_atari(env_id)
    except KeyError:
        return False


def _read_yaml(path: str | os.PathLike) -> Any:
    """The parsed content of the YAML file ``path``, a copy of its own for the caller to change. Each distinct
    content is parsed once (a plan's specs read the same few configs thousands of times); the file itself is read
    every time, so an edit is always seen.

    :raises ZooConfigError: the file cannot be read or is not YAML.
    """
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ZooConfigError(f"hyperparameter file {path} cannot be read: {exc.strerror}") from exc
    try:
        return copy.deepcopy(_parsed_yaml(text))
    except yaml.YAMLError as exc:
        raise ZooConfigError(f"hyperparameter file {path} is not valid YAML: {exc}") from exc


@functools.lru_cache(maxsize=64)
def _parsed_yaml(text: str) -> Any:
    """:func:`_read_yaml`'s cache: ``text`` parsed (safely; by libyaml where PyYAML has it)."""
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def find_config_entry(path: str | os.PathLike, env_id: str, algo: str) -> tuple[str, dict[str, Any]] | None:
    """The entry of a YAML hyperparameter file that the zoo will use for ``env_id``, or None if it has none.

    The one rule by which an entry is found, for the zoo's training, the runner's specs and the comparison's
    rows alike: the entry named ``env_id``, else ``atari`` for an Atari env, else ``default`` (the zoo's own
    order). An empty file has no entry.

    :param path: the ``.yml`` file.
    :param env_id: the Gymnasium id.
    :param algo: the zoo name of the algorithm (named in the errors).
    :return: ``(entry name, entry)``, or None.
    :raises ZooConfigError: the file is missing, is not YAML, is not a mapping, or its entry is not a mapping.
    """
    data = _read_yaml(path)
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ZooConfigError(
            f"hyperparameter file {path} must map env ids (or 'default') to hyperparameters, "
            f"got a {type(data).__name__}"
        )
    candidates = [env_id, *(["atari"] if _is_atari(env_id) else []), "default"]
    name = next((c for c in candidates if c in data), None)
    if name is None:
        return None
    if not isinstance(data[name], dict):
        raise ZooConfigError(
            f"entry '{name}' of hyperparameter file {path} must be a mapping of hyperparameters, got {data[name]!r}"
        )
    return name, data[name]


def read_config_entry(path: str | os.PathLike, env_id: str, algo: str) -> tuple[str, dict[str, Any]]:
    """The entry of a YAML hyperparameter file that the zoo will use for ``env_id`` (:func:`find_config_entry`).

    :param path: the ``.yml`` file.
    :param env_id: the Gymnasium id.
    :param algo: the zoo name of the algorithm (named in the errors).
    :return: ``(entry name, entry)``.
    :raises ZooConfigError: as :func:`find_config_entry`, and when the file has no entry for ``env_id``.
    """
    found = find_config_entry(path, env_id, algo)
    if found is None:
        keys = sorted(map(str, _read_yaml(path) or {}))
        raise ZooConfigError(
            f"hyperparameter file {path} has no entry for --algo {algo} --env {env_id}: expected a key "
            f"'{env_id}' or 'default', found {keys}"
        )
    return found


def accepted_keys(algo_class: type) -> tuple[set[str], set[str], bool]:
    """``(accepted, required, takes_any)``: the hyperparameter keys a config may give ``algo_class``.

    ``accepted`` is every argument of ``algo_class.__init__`` that the zoo does not supply itself,
    plus :data:`ZOO_KEYS`; ``required`` the constructor's arguments without a default (``policy``);
    ``takes_any`` is True if the constructor has ``**kwargs``.
    """
    parameters = inspect.signature(algo_class.__init__).parameters
    named = {
        name: p
        for name, p in parameters.items()
        if name != "self"
        and not name.startswith("_")
        and p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    }
    accepted = {name for name in named if name not in ZOO_SUPPLIED} | ZOO_KEYS
    required = {name for name, p in named.items() if p.default is inspect.Parameter.empty and name not in ZOO_SUPPLIED}
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())
    return accepted, required, takes_any


def claim_run_folder(log_path: str, env_name: str, suffix: str = "") -> str:
    """Create ``<log_path>/<env_name>_<n><suffix>`` for the first free ``n`` after the latest run, atomically.

    ``os.mkdir`` fails if the folder exists, so of several runs that picked the same number, one
    gets it and the others move on to the next number: no two runs ever share a folder.

    :return: the folder created.
    """
    os.makedirs(log_path, exist_ok=True)
    number = get_latest_run_id(log_path, env_name) + 1
    while True:
        path = os.path.join(log_path, f"{env_name}_{number}{suffix}")
        try:
            os.mkdir(path)
            return path
        except FileExistsError:
            number += 1


def holds_nothing_of_value(run_folder: str | Path, params_path: str | Path) -> bool:
    """True if ``run_folder`` holds only empty folders, monitor files without an episode, and
    the zoo's ``config.yml``/``args.yml``/``command.txt`` in ``params_path``."""
    params_path = Path(params_path)
    for path in Path(run_folder).rglob("*"):
        if path.is_dir() and not path.is_symlink():
            continue
        if path.name.endswith("monitor.csv") and path.is_file():
            with open(path) as f:  # a "#{...}" line, the "r,l,t" header, then one row per episode
                if sum(1 for _ in f) <= 2:
                    continue
        if path.parent == params_path and path.name in _RECORD_FILES:
            continue
        return False
    return True


def grid_vec_env_default(env_id: str) -> bool:
    """Whether a zoo training on ``env_id`` runs on the batched ``GridVecEnv`` unless told otherwise: on the grid
    envs this project registers (:data:`~sb3_mac.zoo.OUR_ENV_IDS`), whose transitions it batches.

    :param env_id: the Gymnasium id.
    """
    return env_id in OUR_ENV_IDS


class MacExperimentManager(ExperimentManager):
    """The zoo's ``ExperimentManager`` with sb3-mac's default configs, checks and run folders.

    Takes exactly the zoo's constructor arguments; see the module docstring for what it adds.
    """

    #: Train on the batched ``GridVecEnv`` (True), on the zoo's own envs (False), or decide by the env
    #: (None: :func:`grid_vec_env_default`). The runner sets it per run from ``RunSpec.vec_env``.
    use_grid_vec_env: bool | None = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        bound = inspect.signature(ExperimentManager.__init__).bind(self, *args, **kwargs)
        arguments = bound.arguments
        if arguments.get("config") is None:
            config = default_config_for(arguments["algo"], arguments["env_id"])
            if config is not None:
                arguments["config"] = str(config)
                if hasattr(arguments["args"], "conf_file"):  # so that args.yml records the file used
                    arguments["args"].conf_file = str(config)
        self._mac_run_suffix = arguments.get("uuid_str", "")
        self._mac_cli_env_kwargs = bool(arguments.get("env_kwargs"))
        self._mac_entry: tuple[str, dict[str, Any]] | None = None
        self._mac_stage = "read"
        self._mac_created: list[str] = []  # folders this run created, innermost last
        super().__init__(*bound.args[1:], **bound.kwargs)

    # ------------------------------------------------------------------ where the hyperparameters come from
    def _mac_where(self) -> str:
        where = f"--algo {self.algo} --env {self.env_name.gym_id}, file {self.config}"
        if self._mac_entry is not None:
            where += f" (entry '{self._mac_entry[0]}')"
        if self.custom_hyperparams:
            where += f", -params {self.custom_hyperparams}"
        return where

    def _mac_source(self, key: str) -> str:
        if key in (self.custom_hyperparams or {}):
            entry = f", entry '{self._mac_entry[0]}'" if self._mac_entry is not None else ""
            return f"-params (applied over {self.config}{entry})"
        if self._mac_entry is not None and key in self._mac_entry[1]:
            return f"{self.config} (entry '{self._mac_entry[0]}')"
        if self.storage and self.study_name and self.trial_id:
            return f"the Optuna trial --trial-id {self.trial_id} of --study-name {self.study_name}"
        return str(self.config)

    def check_hyperparameters(self, hyperparams: dict[str, Any]) -> None:
        """Check the keys of the merged hyperparameters against the algorithm and the zoo.

        :raises ZooConfigError: a key neither the algorithm nor the zoo takes, a key the zoo sets
            from its own flag, a missing required argument, or no ``n_timesteps`` (and no ``-n``).
        """
        from rl_zoo3.utils import ALGOS

        algo_class = ALGOS[self.algo]
        accepted, required, takes_any = accepted_keys(algo_class)
        for key in hyperparams:
            if key in ZOO_SUPPLIED:
                raise ZooConfigError(
                    f"hyperparameter '{key}' for --algo {self.algo} --env {self.env_name.gym_id}, from "
                    f"{self._mac_source(key)}, is set by the zoo from its {ZOO_SUPPLIED[key]} flag; remove it"
                )
            if key not in accepted and not takes_any:
                close = difflib.get_close_matches(key, sorted(accepted), n=1)
                names = sorted(accepted - ZOO_KEYS)
                raise ZooConfigError(
                    f"unknown hyperparameter '{key}' for --algo {self.algo} --env {self.env_name.gym_id}, from "
                    f"{self._mac_source(key)}"
                    + (f" (did you mean '{close[0]}'?)" if close else "")
                    + f". It is not an argument of {algo_class.__name__} and not a zoo key "
                    f"({', '.join(sorted(ZOO_KEYS))}); {algo_class.__name__} accepts: {', '.join(names)}"
                )
        missing = sorted(required - set(hyperparams))
        if self.continue_training:
            missing = []  # the zoo loads the policy from the --trained-agent zip
        if self.n_timesteps <= 0 and "n_timesteps" not in hyperparams:
            missing.insert(0, "n_timesteps")
        if missing:
            raise ZooConfigError(
                f"the hyperparameters for {self._mac_where()} lack the required key '{missing[0]}'"
                + (" (or pass -n N)" if missing[0] == "n_timesteps" else "")
            )

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The zoo's ``read_hyperparameters``, with the file checked first and the result checked after."""
        if self.config.endswith((".yml", ".yaml")):
            self._mac_entry = read_config_entry(self.config, self.env_name.gym_id, self.algo)
        hyperparams, saved_hyperparams = super().read_hyperparameters()
        self.check_hyperparameters(hyperparams)
        self._mac_stage = "prepare"
        return hyperparams, saved_hyperparams

    # ------------------------------------------------------------------ the run folder
    def create_log_folder(self) -> None:
        """Claim a fresh ``<env>_<n>`` folder atomically (see :func:`claim_run_folder`)."""
        parent = Path(self.log_path)
        while not parent.exists():  # remember what we create, to remove it if the run fails at start-up
            self._mac_created.insert(0, str(parent))
            parent = parent.parent
        self.save_path = claim_run_folder(self.log_path, str(self.env_name), self._mac_run_suffix)
        self._mac_created.append(self.save_path)
        self.params_path = f"{self.save_path}/{self.env_name}"
        os.makedirs(self.params_path, exist_ok=True)
        self._mac_stage = "envs"

    def remove_unused_run_folder(self) -> bool:
        """Remove the run folder this run created if it holds nothing of value (and the parents it made).

        :return: True if the run folder was removed.
        """
        if not self._mac_created or not os.path.isdir(self.save_path):
            return False
        if not holds_nothing_of_value(self.save_path, self.params_path):
            return False
        shutil.rmtree(self.save_path)
        for folder in reversed(self._mac_created[:-1]):
            try:
                os.rmdir(folder)  # only if empty: another run may be using it
            except OSError:
                break
        self._mac_created = []
        return True

    # ------------------------------------------------------------------ building the run
    def trains_on_grid_vec_env(self, eval_env: bool = False) -> bool:
        """Whether :meth:`create_envs` builds the batched ``GridVecEnv``: for the training env only, when the zoo
        would build a plain ``DummyVecEnv`` (no env or VecEnv wrapper, normalisation, frame stack or monitor
        keywords), and :attr:`use_grid_vec_env` says so (None: on our grid envs, :func:`grid_vec_env_default`)."""
        from stable_baselines3.common.vec_env import DummyVecEnv

        plain = (
            self.env_wrapper is None
            and self.vec_env_wrapper is None
            and self.frame_stack is None
            and not self.normalize
            and not self.monitor_kwargs
            and self.vec_env_class is DummyVecEnv
        )
        wanted = self.use_grid_vec_env
        if wanted is None:
            wanted = grid_vec_env_default(self.env_name.gym_id)
        return bool(wanted) and plain and not eval_env

    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False):
        """The zoo's ``create_envs``, or ``mac_envs.make_grid_vec_env`` where :meth:`trains_on_grid_vec_env`;
        an env that rejects its ``env_kwargs`` is a :class:`ZooConfigError`."""
        try:
            if self.trains_on_grid_vec_env(eval_env):
                from mac_envs import make_grid_vec_env

                env = make_grid_vec_env(
                    self.env_name.gym_id,
                    n_envs=n_envs,
                    seed=self.seed,
                    monitor_dir=None if no_log else self.save_path,
                    env_kwargs=self.env_kwargs,
                )
            else:
                env = super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
        except (ValueError, TypeError) as exc:
            kwargs = self.eval_env_kwargs if eval_env else self.env_kwargs
            source = "--eval-env-kwargs" if eval_env and self._eval_env_kwargs_given() else None
            source = source or ("--env-kwargs" if self._mac_cli_env_kwargs else f"{self._mac_where()}")
            raise ZooConfigError(
                f"{self.env_name.gym_id} rejected the {'evaluation ' if eval_env else ''}env_kwargs {kwargs} "
                f"(from {source}): {type(exc).__name__}: {exc}"
            ) from exc
        if not eval_env and self._mac_stage == "envs":
            self._mac_stage = "model"  # next: the zoo builds (or loads) the model on this env
        return env

    def _eval_env_kwargs_given(self) -> bool:
        return bool(getattr(self.args, "eval_env_kwargs", None))

    def setup_experiment(self):
        """The zoo's ``setup_experiment``; config errors become :class:`ZooConfigError`, leftovers are removed."""
        try:
            return super().setup_experiment()
        except ZooConfigError:
            self.remove_unused_run_folder()
            raise
        except Exception as exc:
            self.remove_unused_run_folder()
            from rl_zoo3.utils import ALGOS

            name = getattr(ALGOS.get(self.algo), "__name__", self.algo)
            if self._mac_stage == "prepare":  # the zoo's own preprocessing (schedules, policy_kwargs strings, ...)
                raise ZooConfigError(
                    f"the hyperparameters for {self._mac_where()} could not be prepared by the zoo: "
                    f"{type(exc).__name__}: {exc}"
                ) from exc
            if self._mac_stage == "model" and isinstance(exc, (ValueError, TypeError)):
                action = f"{name}.load(--trained-agent {self.trained_agent})" if self.continue_training else name
                raise ZooConfigError(
                    f"the hyperparameters for {self._mac_where()} were rejected by {action}: "
                    f"{type(exc).__name__}: {exc}"
                ) from exc
            raise
        except BaseException:
            self.remove_unused_run_folder()
            raise

    def learn(self, model) -> None:
        """The zoo's ``learn`` (which saves on Ctrl-C); if training fails, an unused run folder is removed."""
        try:
            super().learn(model)
        except BaseException:
            self.remove_unused_run_folder()
            raise

    def hyperparameters_optimization(self) -> None:
        """The zoo's optimizer, after creating the ``--storage`` tables; the unused run folder is removed."""
        try:
            if self.storage and not self.storage.endswith(".log"):
                prepare_optuna_storage(self.storage)
            super().hyperparameters_optimization()
        finally:
            self.remove_unused_run_folder()  # the optimizer writes its trials elsewhere


def prepare_optuna_storage(url: str, attempts: int = 5) -> None:
    """Create the tables of an Optuna RDB storage before the zoo opens it.

    Several workers started at the same moment on a new database race to create Optuna's
    tables, and all but one fail (SQLite: ``table ... already exists``). Here each worker
    retries the creation a few times, so they can all start at once; the zoo then finds
    the tables in place. Anything that still fails is left to the zoo, which reports its own error.
    """
    import optuna
    import sqlalchemy.exc

    for attempt in range(attempts):
        try:
            optuna.storages.RDBStorage(url)
            return
        except (sqlalchemy.exc.OperationalError, sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
            time.sleep(0.2 + random.random() * 0.5 * (attempt + 1))
