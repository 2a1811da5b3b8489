"""One way to run trainings: a :class:`RunSpec` per run, :func:`run` for one, :func:`run_all` for many.

Every script that trains (``scripts/benchmark.py``, ``compare.py``, ``tune.py``,
``reproduce_paper.py``) goes through this module, so that a training means the same
everywhere:

- **Through the zoo.** A run is the RL Baselines3 Zoo's own ``ExperimentManager``
  (the engine behind ``python -m sb3_mac.train``), in this process: the zoo reads the
  hyperparameters from ``zoo_configs/<algo>.yml`` (or from SB3's defaults, or another
  file), turns schedules (``lin_0.1``), ``policy_kwargs`` strings, ``n_envs`` and
  ``n_timesteps`` into the model's arguments, builds the model, trains and saves it in
  its usual layout. Nothing of the zoo's preprocessing is written again here. The one
  thing changed is :meth:`_ExperimentManager.create_envs`: for the algorithms that allow it
  the training env is ``mac_envs.make_grid_vec_env`` (the batched ``GridVecEnv``, a drop-in
  for ``make_vec_env`` + ``Monitor`` with identical transitions and seeded starts).
- **One definition of solved**: :func:`sb3_mac.evaluation.solved_at` over the exhaustive
  evaluations that :class:`~sb3_mac.callbacks.ExhaustiveEvalCallback` makes every
  ``eval_freq`` env steps; a run can stop once solved (:attr:`RunSpec.stop_when_solved`),
  optionally confirmed at the next check(s) (:attr:`RunSpec.confirm_checks`).
- **Resumable.** Each run lives in ``<results>/<spec.key>/``; its ``result.json`` is written
  last, to a temporary file that is then renamed. A folder without it is an unfinished run
  and is started afresh; a finished one is reused. A failed run leaves its traceback in
  ``train.log`` and touches no other folder. The folders stay on the machine that trained them;
  :func:`run_all` can also keep every finished result in a :class:`~sb3_mac.experiments.record.RunRecord`
  (one committed text file), and reuse what it holds, so that results travel with the repository.
- **Safe beside itself.** A run holds ``<results>/<spec.key>.lock`` (its process id) while it
  trains, so two invocations sharing a results folder (pieces of one comparison run side by
  side) never train the same run at once: the second waits, then reuses the first's result.
  A lock whose process is gone (a killed run) is taken over.
- **Parallel**: :func:`run_all` runs the specs in a pool of worker processes (2 by default),
  one training per process at a time, each with one torch thread.

Results folder layout::

    <results>/<spec.key>/
        spec.json                      # the spec and the hyperparameters it resolved to
        train.log                      # everything the run printed (and a traceback if it failed)
        zoo/<algo>/<env>_1/            # the zoo's run folder: <env>.zip, <env>/config.yml,
                                       #   monitor.csv, exhaustive_evaluations.npz
        tb/                            # TensorBoard logs (only with tensorboard=True)
        result.json                    # the RunResult, written last and atomically
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import yaml

from sb3_mac.evaluation import SOLVED_MAX_ERROR, ExhaustiveResult, first_solved_check, is_solved, solved_at
from sb3_mac.experiments.executor import Executor, executor_for
from sb3_mac.experiments.learners import LEARNERS, algorithm_property

if TYPE_CHECKING:
    from sb3_mac.experiments.record import RunRecord

#: Algorithms whose training env can be the batched ``GridVecEnv`` (``vec_env="auto"``): those of the learners
#: (:data:`~sb3_mac.experiments.learners.LEARNERS`) with ``grid_vec_env``.
GRID_VEC_ENV_ALGOS = frozenset(
    learner.algo for learner in LEARNERS.values() if algorithm_property(learner.algo, "grid_vec_env", False)
)
#: The policy a ``config="defaults"`` run uses for each algorithm, its learners' ``policy`` (any other algorithm:
#: ``MlpPolicy``).
DEFAULT_POLICIES = {
    learner.algo: algorithm_property(learner.algo, "policy", "MlpPolicy") for learner in LEARNERS.values()
}
#: Where a spec's hyperparameters can come from (or a path to a zoo-format ``.yml``).
CONFIG_SOURCES = ("zoo", "defaults")
VEC_ENVS = ("auto", "grid", "dummy")
RESULT_FILE = "result.json"

Item = TypeVar("Item")
Output = TypeVar("Output")


@functools.cache
def code_version() -> str:
    """The code this process trains with, as a run records it (:attr:`RunResult.code_version`).

    ``git:<commit>`` when ``sb3_mac`` is imported from a git checkout (the repository's own top level),
    with ``+dirty`` when tracked files differ from that commit; otherwise ``sb3-mac <version>`` (an installed
    copy). It is recorded, not hashed into the run's key (see :mod:`~sb3_mac.experiments.record`), so that a
    reader can tell which runs were made before a change to a learner, an env or the evaluation.
    """
    from sb3_mac import __version__

    checkout = Path(__file__).resolve().parents[2]

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-C", str(checkout), *args], capture_output=True, text=True, check=True, timeout=30
        ).stdout.strip()

    try:
        if Path(git("rev-parse", "--show-toplevel")).resolve() != checkout:  # a copy inside some other repository
            raise FileNotFoundError(checkout)
        commit = git("rev-parse", "--short=12", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return f"sb3-mac {__version__}"
    return f"git:{commit}{'+dirty' if dirty else ''}"


def _frozen(value: Any) -> Any:
    """``value`` with lists turned into tuples (recursively), so that a spec stays hashable."""
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, Mapping):
        raise ValueError(f"spec values must be scalars, strings or sequences, not a mapping: {value!r}")
    return value


def _items(value: Mapping[str, Any] | Iterable[tuple[str, Any]], name: str) -> tuple[tuple[str, Any], ...]:
    pairs = value.items() if isinstance(value, Mapping) else value
    try:
        return tuple(sorted((str(k), _frozen(v)) for k, v in pairs))
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a mapping of names to scalars or sequences, got {value!r}") from error


def _plain(value: Any) -> Any:
    """JSON-ready: tuples become lists."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True)
class RunSpec:
    """One training, small, hashable and serialisable.

    :param algo: the zoo name of the algorithm (``foster_ac``, ``ppo``, ``a2c``, ``dqn``, ...).
    :param env_id: a registered env id, e.g. ``CameraGrid-v0``.
    :param seed: the seed (model, env starts and action spaces, as ``python -m sb3_mac.train --seed``).
    :param n_timesteps: the env-step budget (overrides the config's ``n_timesteps``).
    :param env_kwargs: keyword arguments of the env, e.g. ``{"grid": (20, 20)}`` (override the config's).
    :param hyperparams: overrides on top of the config, in the zoo's ``-params`` form: numbers,
        schedule strings like ``"lin_0.1"``, ``policy_kwargs`` as a Python string.
    :param config: where the hyperparameters come from: ``"zoo"`` (our ``zoo_configs/<algo>.yml``,
        the entry for ``env_id``), ``"defaults"`` (the class defaults: only the policy is given) or
        the path of a zoo-format ``.yml`` file.
    :param n_envs: the number of training envs; None: the config's (1 if it has none).
    :param vec_env: ``"auto"`` (``GridVecEnv`` for :data:`GRID_VEC_ENV_ALGOS`, else the zoo's
        ``DummyVecEnv``), ``"grid"`` or ``"dummy"``.
    :param eval_freq: the exhaustive evaluation every this many env steps.
    :param coarse_eval_freq: if > 0, the evaluation every this many env steps from ``coarse_eval_from`` on
        (0: ``eval_freq`` throughout).
    :param coarse_eval_from: the env step from which ``coarse_eval_freq`` applies.
    :param max_error: the largest exhaustive error that counts as solved (with success 1.0).
    :param confirm_checks: how many following checks must confirm a solve (0: the first solved check counts).
    :param stop_when_solved: stop training once solved (and confirmed), instead of using the whole budget.
    :param label: the name results are grouped under (default: ``algo``), e.g. ``ppo_placecells``.
    """

    algo: str
    env_id: str
    seed: int
    n_timesteps: int
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    hyperparams: tuple[tuple[str, Any], ...] = ()
    config: str = "zoo"
    n_envs: int | None = None
    vec_env: str = "auto"
    eval_freq: int = 1000
    coarse_eval_freq: int = 0
    coarse_eval_from: int = 20_000
    max_error: float = SOLVED_MAX_ERROR
    confirm_checks: int = 0
    stop_when_solved: bool = False
    label: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "env_kwargs", _items(self.env_kwargs, "env_kwargs"))
        set_(self, "hyperparams", _items(self.hyperparams, "hyperparams"))
        set_(self, "label", self.label or self.algo)
        for name in ("seed", "n_timesteps", "eval_freq", "confirm_checks", "coarse_eval_freq", "coarse_eval_from"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"RunSpec.{name} must be an integer, got {value!r}")
        if self.n_timesteps < 1 or self.eval_freq < 1:
            raise ValueError(
                f"RunSpec needs n_timesteps >= 1 and eval_freq >= 1, got {self.n_timesteps} and {self.eval_freq}"
            )
        if self.confirm_checks < 0:
            raise ValueError(f"RunSpec.confirm_checks must be >= 0, got {self.confirm_checks}")
        if self.coarse_eval_freq < 0:
            raise ValueError(f"RunSpec.coarse_eval_freq must be >= 0 (0: none), got {self.coarse_eval_freq}")
        if self.n_envs is not None and (not isinstance(self.n_envs, int) or self.n_envs < 1):
            raise ValueError(f"RunSpec.n_envs must be None or a positive integer, got {self.n_envs!r}")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"RunSpec.vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if self.config not in CONFIG_SOURCES and not self.config.endswith((".yml", ".yaml")):
            raise ValueError(f"RunSpec.config must be one of {CONFIG_SOURCES} or a .yml path, got {self.config!r}")
        if not 0 <= self.max_error:
            raise ValueError(f"RunSpec.max_error must be >= 0, got {self.max_error!r}")

    @property
    def grid(self) -> tuple[int, int] | None:
        """The ``grid`` env kwarg, if the spec sets one."""
        return dict(self.env_kwargs).get("grid")

    @property
    def name(self) -> str:
        """A readable name: label, env, grid and seed."""
        grid = f"_{self.grid[0]}x{self.grid[1]}" if self.grid else ""
        return f"{self.label}_{self.env_id}{grid}_seed{self.seed}"

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields (``env_kwargs`` and ``hyperparams`` as dicts); :meth:`from_dict` inverts it.

        Without a coarse schedule its two fields are left out, so the keys of runs made before they
        existed stay the same.
        """
        data = {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}
        if not self.coarse_eval_freq:
            del data["coarse_eval_freq"], data["coarse_eval_from"]
        data["env_kwargs"] = {k: _plain(v) for k, v in self.env_kwargs}
        data["hyperparams"] = {k: _plain(v) for k, v in self.hyperparams}
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSpec:
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"unknown RunSpec fields {sorted(unknown)}; expected some of {sorted(names)}")
        return cls(**data)

    def config_path(self) -> Path | None:
        """The ``.yml`` file the hyperparameters are read from (None for ``config="defaults"``)."""
        if self.config == "defaults":
            return None
        if self.config == "zoo":
            from sb3_mac.zoo import default_config

            path = default_config(self.algo)
            if path is None:
                raise ValueError(f"no zoo_configs/{self.algo}.yml is shipped; use config='defaults' or a .yml path")
            return path
        return Path(self.config)

    def base_hyperparams(self) -> dict[str, Any]:
        """The config's entry for ``env_id`` (or ``default``), before the spec's overrides."""
        path = self.config_path()
        if path is None:
            return {"policy": DEFAULT_POLICIES.get(self.algo, "MlpPolicy"), "n_timesteps": self.n_timesteps}
        entries = yaml.safe_load(path.read_text()) or {}
        if self.env_id in entries:
            return dict(entries[self.env_id])
        if "default" in entries:
            return dict(entries["default"])
        raise ValueError(f"{path} has no entry for {self.env_id} (nor 'default')")

    @property
    def key(self) -> str:
        """The results folder name: :attr:`name` and a hash of the spec and the hyperparameters it resolves to.

        The hash covers the config's content, so editing ``zoo_configs/`` makes new runs
        instead of reusing results of the old values; of a config file's path only its name counts,
        so a run has the same key in every checkout of the repository.
        """
        spec = self.as_dict()
        if self.config not in CONFIG_SOURCES:  # where the file lies is no part of the run (its content is hashed)
            spec["config"] = Path(self.config).name
        payload = json.dumps({"spec": spec, "config": self.base_hyperparams()}, sort_keys=True, default=str)
        return f"{self.name}-{hashlib.sha1(payload.encode()).hexdigest()[:10]}"


@dataclass(frozen=True)
class RunResult:
    """What a finished run records (``result.json``).

    :param spec: the run.
    :param steps_to_solve: env steps at the solving check (:func:`~sb3_mac.evaluation.solved_at`), None if unsolved.
    :param wall_clock_to_solve: seconds of training (evaluations excluded) up to the solving check, None if unsolved.
    :param timesteps: env steps of each exhaustive check (the last one at the end of training).
    :param error: the exhaustive error at each check.
    :param success_rate: the exhaustive success rate at each check.
    :param train_wall_clock: seconds of training (evaluations excluded) at each check.
    :param num_timesteps: env steps trained.
    :param wall_clock: seconds of the whole run (set-up, training, evaluations, saving).
    :param hyperparams: the hyperparameters the run used, as the zoo saved them (``config.yml``).
    :param model_path: the saved model, relative to the run folder.
    :param train_cpu_time: CPU seconds of the run's process in training (evaluations excluded) at each
        check. A run trains on one thread, so on an idle core this is its wall clock; unlike the wall
        clock, it does not grow when other jobs share the machine, so runs made at different times and
        loads compare.
    :param cpu_time_to_solve: ``train_cpu_time`` at the solving check, None if unsolved.
    :param code_version: the code the run was made with (:func:`code_version`); empty for runs made before
        it was kept.
    :param reused: True when this invocation found the run finished and did not run it again.
    """

    spec: RunSpec
    steps_to_solve: int | None
    wall_clock_to_solve: float | None
    timesteps: tuple[int, ...]
    error: tuple[float, ...]
    success_rate: tuple[float, ...]
    train_wall_clock: tuple[float, ...]
    num_timesteps: int
    wall_clock: float
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    model_path: str = ""
    train_cpu_time: tuple[float, ...] = ()
    cpu_time_to_solve: float | None = None
    code_version: str = ""
    reused: bool = False

    @property
    def solved(self) -> bool:
        return self.steps_to_solve is not None

    @property
    def final_error(self) -> float:
        return self.error[-1]

    @property
    def final_success_rate(self) -> float:
        return self.success_rate[-1]

    @property
    def train_time(self) -> float:
        """Seconds of training, evaluations excluded."""
        return self.train_wall_clock[-1]

    @property
    def train_cpu(self) -> float:
        """CPU seconds of training, evaluations excluded."""
        return self.train_cpu_time[-1]

    def with_solve_rule(self) -> RunResult:
        """This result with its steps- and times-to-solve taken from its evaluation curve by the solve rule
        (:func:`~sb3_mac.evaluation.first_solved_check`, under the spec's ``max_error``, ``confirm_checks`` and
        budget): the one reading of a run's curve, for the runs trained now and those read back from a
        ``result.json`` or the record alike, so a run kept under an earlier reading of the same curve reads as
        one trained today. (A run that stopped once solved cannot be given the checks it did not make: this holds
        for rules that solve no earlier than the rule it stopped under.)"""
        solved = [is_solved(e, s, self.spec.max_error) for e, s in zip(self.error, self.success_rate)]
        steps = first_solved_check(self.timesteps, solved, self.spec.confirm_checks, self.spec.n_timesteps)
        if steps == self.steps_to_solve:
            return self
        index = self.timesteps.index(steps) if steps is not None else None
        return dataclasses.replace(
            self,
            steps_to_solve=steps,
            wall_clock_to_solve=self.train_wall_clock[index] if index is not None else None,
            cpu_time_to_solve=self.train_cpu_time[index] if index is not None and self.train_cpu_time else None,
        )

    def as_dict(self) -> dict[str, Any]:
        data = {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self) if f.name != "reused"}
        data["spec"] = self.spec.as_dict()
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], reused: bool = False) -> RunResult:
        """The result :meth:`as_dict` wrote, read by today's solve rule (:meth:`with_solve_rule`). Fields this
        version does not know (written by a newer one, to a record shared across checkouts) are left out, so an
        older checkout still reads a newer record; a field missing from an older one takes its default."""
        known = {f.name for f in dataclasses.fields(cls)} - {"reused"}
        data = {name: value for name, value in data.items() if name in known}
        data["spec"] = RunSpec.from_dict(data["spec"])
        for name in ("timesteps", "error", "success_rate", "train_wall_clock"):
            data[name] = tuple(data[name])
        data["train_cpu_time"] = tuple(data.get("train_cpu_time", ()))  # absent from runs made before it was kept
        return cls(**data, reused=reused).with_solve_rule()


@dataclass(frozen=True)
class RunFailure:
    """A run that raised: its spec, the error and the log holding the traceback."""

    spec: RunSpec
    message: str
    log: Path


@dataclass
class Outcome:
    """What :func:`run_all` did: the results of every finished run, how many were reused, what failed."""

    results: list[RunResult]
    failures: list[RunFailure]
    reused: int
    wall_clock: float

    @property
    def executed(self) -> int:
        return len(self.results) - self.reused


# --------------------------------------------------------------------------------------- one run
def _new_file_mode(path: Path) -> int:
    """The permissions ``path`` keeps: its own if it exists, else what ``open`` would give under the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0o022)  # the only portable way to read the umask is to set it and put it back
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it onto ``path``.

    A reader sees the old file or the new one, never half of one, and an interrupted write leaves the old file as
    it was. The new file gets the permissions ``path`` had (or, if it is new, those of a plain ``open``), not the
    owner-only ones of a temporary file.
    """
    mode = _new_file_mode(path)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=path.name, suffix=".tmp", delete=False) as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.chmod(f.name, mode)
    os.replace(f.name, path)


def load_result(run_dir: Path) -> RunResult | None:
    """The finished run in ``run_dir``, or None if it has not finished (or its result is unreadable)."""
    try:
        return RunResult.from_dict(json.loads((run_dir / RESULT_FILE).read_text()), reused=True)
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _make_manager_class():
    """The zoo's ``ExperimentManager`` with the batched ``GridVecEnv`` as training env where allowed."""
    from rl_zoo3.exp_manager import ExperimentManager

    class _ExperimentManager(ExperimentManager):
        use_grid_vec_env = False

        def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False):
            # GridVecEnv replaces make_vec_env + Monitor only; with any other zoo wrapping, the zoo's own path.
            plain = self.env_wrapper is None and self.vec_env_wrapper is None and self.frame_stack is None
            if not (self.use_grid_vec_env and plain and not self.normalize and not eval_env):
                return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
            from mac_envs import make_grid_vec_env

            return make_grid_vec_env(
                self.env_name.gym_id,
                n_envs=n_envs,
                seed=self.seed,
                monitor_dir=None if no_log else self.save_path,
                env_kwargs=self.env_kwargs,
            )

    return _ExperimentManager


#: Called after every exhaustive check with ``(env steps, result)``; returning False stops training.
CheckHook = Callable[[int, ExhaustiveResult], bool]


def _make_recorder(evaluator, spec: RunSpec, on_check: CheckHook | None = None):
    """A callback that runs ``evaluator`` (the exhaustive evaluation), times training apart from it,
    and stops training once the spec's solve rule is met (when ``spec.stop_when_solved``) or
    ``on_check`` returns False."""
    from stable_baselines3.common.callbacks import BaseCallback

    def clocks() -> np.ndarray:
        """Now, on the wall clock and on the process's CPU clock."""
        return np.array((time.perf_counter(), time.process_time()))

    class _Recorder(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.evaluator = evaluator
            self.trained: list[np.ndarray] = []  # seconds of training at each check, wall clock and CPU
            self._start = self._evaluating = np.zeros(2)
            self.stopped = False  # True once the solve rule stopped training

        @property
        def train_clock(self) -> list[float]:
            return [float(t[0]) for t in self.trained]

        @property
        def train_cpu(self) -> list[float]:
            return [float(t[1]) for t in self.trained]

        def _init_callback(self) -> None:
            self.evaluator.init_callback(self.model)

        def _on_training_start(self) -> None:
            self.evaluator.on_training_start(self.locals, self.globals)
            self._start, self._evaluating = clocks(), np.zeros(2)

        def evaluate_now(self) -> None:
            """One more check, outside the schedule (at the end of training)."""
            before = clocks()
            self.evaluator.num_timesteps = self.model.num_timesteps
            self.evaluator.evaluate()
            self._record(before)

        def _record(self, before: np.ndarray) -> None:
            """Note the training time up to the check begun at ``before`` (:func:`clocks`), and the check's own."""
            self.trained.append(before - self._start - self._evaluating)
            self._evaluating = self._evaluating + clocks() - before

        def _on_step(self) -> bool:
            self.evaluator.update_locals(self.locals)
            checks, before = len(self.evaluator.history), clocks()
            self.evaluator.on_step()
            if len(self.evaluator.history) == checks:
                return True
            self._record(before)
            solved = solved_at(self.evaluator.history, spec.max_error, spec.confirm_checks, spec.n_timesteps)
            self.stopped = spec.stop_when_solved and solved is not None
            if not self.stopped and on_check is not None:
                self.stopped = not on_check(*self.evaluator.history[-1])
            return not self.stopped

    return _Recorder()


def _train(spec: RunSpec, run_dir: Path, tensorboard: bool, on_check: CheckHook | None = None) -> RunResult:
    """Train ``spec`` in this process, in ``run_dir`` (output already redirected)."""
    import torch as th
    from stable_baselines3.common.utils import set_random_seed

    from sb3_mac.callbacks import ExhaustiveEvalCallback
    from sb3_mac.zoo import register

    register()
    set_random_seed(spec.seed)  # as the zoo's train() does before it builds the ExperimentManager
    th.set_num_threads(1)
    started = time.perf_counter()
    config = spec.config_path()
    if config is None:  # class defaults: a one-entry zoo file with only the policy
        config = run_dir / "defaults.yml"
        config.write_text(yaml.safe_dump({spec.env_id: spec.base_hyperparams()}))
    custom = dict(spec.hyperparams)
    if spec.n_envs is not None:
        custom["n_envs"] = spec.n_envs
    manager = _make_manager_class()(
        argparse.Namespace(**spec.as_dict()),
        spec.algo,
        spec.env_id,
        log_folder=str(run_dir / "zoo"),
        tensorboard_log=str(run_dir / "tb") if tensorboard else "",
        n_timesteps=spec.n_timesteps,
        eval_freq=-1,  # the exhaustive evaluation replaces the zoo's EvalCallback
        hyperparams=custom,
        env_kwargs=dict(spec.env_kwargs),
        config=str(config),
        seed=spec.seed,
        log_interval=-1,  # the zoo CLI's default: the algorithm's own log interval
        verbose=0,
        device="cpu",
    )
    manager.use_grid_vec_env = spec.vec_env == "grid" or (spec.vec_env == "auto" and spec.algo in GRID_VEC_ENV_ALGOS)
    model, saved_hyperparams = manager.setup_experiment()
    evaluator = ExhaustiveEvalCallback(
        spec.env_id,
        manager.env_kwargs,
        eval_freq=spec.eval_freq,
        coarse_eval_freq=spec.coarse_eval_freq or None,
        coarse_from=spec.coarse_eval_from,
        max_error=spec.max_error,
        log_path=manager.save_path,
    )
    recorder = _make_recorder(evaluator, spec, on_check)
    manager.callbacks.append(recorder)
    manager.learn(model)  # the zoo swallows KeyboardInterrupt here: a short run is caught just below
    if model.num_timesteps < spec.n_timesteps and not recorder.stopped:
        raise RuntimeError(
            f"{spec.name}: training ended at {model.num_timesteps} of {spec.n_timesteps} env steps without being "
            "solved (interrupted?); it is not recorded as finished"
        )
    if not evaluator.history or evaluator.history[-1][0] != model.num_timesteps:
        recorder.evaluate_now()  # the final error is always that of the final model
    manager.save_trained_model(model)
    history: Sequence[tuple[int, ExhaustiveResult]] = evaluator.history
    return RunResult(
        spec=spec,
        steps_to_solve=None,  # read from the curve just below, by the one solve rule
        wall_clock_to_solve=None,
        timesteps=tuple(int(t) for t, _ in history),
        error=tuple(float(r.error) for _, r in history),
        success_rate=tuple(float(r.success_rate) for _, r in history),
        train_wall_clock=tuple(recorder.train_clock),
        num_timesteps=int(model.num_timesteps),
        wall_clock=time.perf_counter() - started,
        hyperparams=json.loads(json.dumps(dict(saved_hyperparams), default=str)),
        model_path=os.path.relpath(f"{manager.save_path}/{manager.env_name}.zip", run_dir),
        train_cpu_time=tuple(recorder.train_cpu),
        cpu_time_to_solve=None,
        code_version=code_version(),
    ).with_solve_rule()


def run(
    spec: RunSpec, results_dir: str | os.PathLike, tensorboard: bool = False, on_check: CheckHook | None = None
) -> RunResult:
    """Run one training, or return its result if ``results_dir`` holds it finished already.

    :param spec: the run.
    :param results_dir: the results folder; the run uses ``<results_dir>/<spec.key>/``.
    :param tensorboard: also write TensorBoard logs (to the run folder's ``tb/``).
    :param on_check: called after every exhaustive check with ``(env steps, result)``; when it returns
        False training stops there (an Optuna pruner's hook). The run is then recorded as finished,
        short of its budget.
    :return: the result (``reused=True`` if it was found finished).
    :raises Exception: whatever the training raised; its traceback is also in the run's ``train.log``,
        and nothing is left that looks finished.
    """
    run_dir = Path(results_dir) / spec.key
    finished = load_result(run_dir)
    if finished is not None:
        return finished
    with _run_lock(Path(results_dir) / f"{spec.key}.lock"):
        return _run_locked(spec, run_dir, tensorboard, on_check)


#: Seconds between two looks at a lock that another process holds.
LOCK_POLL = 5.0


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


@contextlib.contextmanager
def _run_lock(path: Path) -> Iterator[None]:
    """Hold ``path`` (created exclusively, holding this process's id) for the block; wait while a live
    process holds it, and take it over from a process that is gone."""
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                holder = int(path.read_text() or "0")
            except (OSError, ValueError):
                holder = 0  # unreadable, or being written this instant: look again
            if holder and not _pid_alive(holder):
                path.unlink(missing_ok=True)  # left by a killed run
                continue
            time.sleep(LOCK_POLL)
            continue
        with os.fdopen(fd, "w") as file:
            file.write(str(os.getpid()))
        break
    try:
        yield
    finally:
        path.unlink(missing_ok=True)


def _run_locked(spec: RunSpec, run_dir: Path, tensorboard: bool, on_check: CheckHook | None) -> RunResult:
    finished = load_result(run_dir)  # another process may have finished it while this one waited
    if finished is not None:
        return finished
    if run_dir.exists():  # an earlier attempt that was interrupted or failed: start afresh
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    (run_dir / "spec.json").write_text(
        json.dumps({"spec": spec.as_dict(), "config": spec.base_hyperparams()}, indent=1, default=str)
    )
    with open(run_dir / "train.log", "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        try:
            result = _train(spec, run_dir, tensorboard, on_check)
        except BaseException:
            traceback.print_exc(file=log)
            raise
    atomic_write(run_dir / RESULT_FILE, json.dumps(result.as_dict()))  # last: the run counts as finished now
    return result


def _run_in_worker(job: tuple[RunSpec, str, bool]) -> RunResult:
    return run(*job)


# --------------------------------------------------------------------------------------- many runs
def map_in_workers(
    function: Callable[[Item], Output], items: Sequence[Item], workers: int | Executor = 2
) -> Iterator[tuple[Item, Output | BaseException]]:
    """Apply ``function`` to every item through an executor, yielding ``(item, output)`` as each finishes
    (``output`` is the exception if it raised).

    The one way this project runs jobs in parallel: trainings (:func:`run_all`), robot trials and tuning
    studies alike. ``workers`` is a :class:`~sb3_mac.experiments.executor.Executor`, or a number of local
    worker processes (a :class:`~sb3_mac.experiments.executor.LocalPool`; 0 runs in this process).
    ``function`` must be importable.
    """
    yield from executor_for(workers).map(function, items)


def run_all(
    specs: Iterable[RunSpec],
    results_dir: str | os.PathLike,
    workers: int | Executor = 2,
    tensorboard: bool = False,
    progress: bool = True,
    record: RunRecord | None = None,
) -> Outcome:
    """Run every spec (reusing those finished in ``results_dir`` or kept in ``record``), ``workers`` at a time.

    Specs run in the order given (put the slowest first to keep the pool busy to the end).
    It prints how many finished runs it reused, and shows a progress bar.

    :param specs: the runs; duplicates are run once.
    :param results_dir: the results folder (see the module docstring for its layout).
    :param workers: an :class:`~sb3_mac.experiments.executor.Executor`, or a number of local worker
        processes (0: in this process, one after another).
    :param tensorboard: also write TensorBoard logs per run.
    :param progress: show a progress bar.
    :param record: a :class:`~sb3_mac.experiments.record.RunRecord`: runs it holds are reused, and every
        finished run is added to it; it is saved at least every :data:`RECORD_EVERY` seconds and at the end,
        also when the invocation is interrupted.
    :return: the results (in the order of ``specs``), the failures and how many runs were reused.
    """
    from tqdm import tqdm

    started = time.perf_counter()
    results_dir = Path(results_dir)
    specs = list(dict.fromkeys(specs))
    keys = {spec: spec.key for spec in specs}
    done = {spec: result for spec, result in zip(specs, finished_results(specs, results_dir, record)) if result}
    todo = [spec for spec in specs if spec not in done]
    print(
        f"{len(specs)} runs in {display_path(results_dir)}"
        + (f" and {display_path(record.path)}" if record is not None else "")
        + f": reusing {len(done)} finished, running {len(todo)} on {_workers_text(workers)}",
        flush=True,
    )
    failures = []
    jobs = [(spec, str(results_dir), tensorboard) for spec in todo]
    bar = tqdm(total=len(jobs), desc="runs", unit="run", disable=not progress or not jobs)
    with _recording(record, done) as keep:
        for (spec, *_), output in map_in_workers(_run_in_worker, jobs, workers):
            bar.update()
            if isinstance(output, BaseException):
                log = results_dir / keys[spec] / "train.log"
                failures.append(RunFailure(spec, f"{type(output).__name__}: {output}", log))
                bar.write(f"{spec.name} failed ({type(output).__name__}: {output}); see {display_path(log)}")
            else:
                done[spec] = output
                keep(output)
    bar.close()
    results = [done[spec] for spec in specs if spec in done]
    return Outcome(results, failures, sum(r.reused for r in results), time.perf_counter() - started)


def _workers_text(workers: int | Executor) -> str:
    return f"{workers} worker(s)" if isinstance(workers, int) else repr(workers)


#: Seconds between two saves of a :class:`~sb3_mac.experiments.record.RunRecord` while runs finish.
RECORD_EVERY = 60.0


def finished_results(
    specs: Sequence[RunSpec], results_dir: str | os.PathLike, record: RunRecord | None = None
) -> list[RunResult | None]:
    """Each spec's finished result, from its folder in ``results_dir`` or else from ``record``; None where
    neither holds it. Nothing is trained."""
    results = [load_result(Path(results_dir) / spec.key) for spec in specs]
    if record is not None:
        results = [result or record.get(spec) for spec, result in zip(specs, results)]
    return results


@contextlib.contextmanager
def _recording(record: RunRecord | None, done: Mapping[RunSpec, RunResult]) -> Iterator[Callable[[RunResult], None]]:
    """A ``keep(result)`` for the block that adds each finished run to ``record`` and saves it now and then;
    at the end (also on an interrupt) every result in ``done`` is added and the record saved."""
    last = time.perf_counter()

    def keep(result: RunResult) -> None:
        nonlocal last
        if record is None:
            return
        record.add([result])
        if time.perf_counter() - last >= RECORD_EVERY:
            record.save()
            last = time.perf_counter()

    try:
        yield keep
    finally:
        if record is not None:
            record.add(done.values())
            record.save()


def add_runner_arguments(parser: argparse.ArgumentParser, log_folder: str) -> None:
    """The options every script that runs trainings shares: ``--workers`` and ``--log-folder``."""
    parser.add_argument("--workers", type=int, default=2, help="worker processes (0: in this process)")
    parser.add_argument(
        "--log-folder", type=Path, default=Path(log_folder), help="the results folder; its finished runs are reused"
    )


def display_path(path: str | os.PathLike, root: str | os.PathLike | None = None) -> str:
    """``path`` relative to ``root`` (default: the working directory) when it lies below it, for messages
    and published documents, which must not carry this machine's absolute paths."""
    try:
        return Path(path).resolve().relative_to(Path(root or Path.cwd()).resolve()).as_posix()
    except ValueError:
        return Path(path).as_posix()
