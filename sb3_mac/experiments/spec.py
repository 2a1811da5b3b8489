"""What a training is and what it gave: :class:`RunSpec` and :class:`RunResult`, shared by the runner
(:mod:`~sb3_mac.experiments.runner`, which trains specs) and the record (:mod:`~sb3_mac.experiments.record`,
which keeps results), so that neither imports the other.

A spec's hyperparameters are found by the zoo's one config-lookup rule (:mod:`sb3_mac.zoo.manager`): the file
is :func:`~sb3_mac.zoo.manager.default_config_for` (``config="zoo"``) or the spec's ``.yml`` path, and the entry
:func:`~sb3_mac.zoo.manager.read_config_entry`, exactly as ``python -m sb3_mac.train`` reads them.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import subprocess
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_mac.evaluation import (
    SOLVED_MAX_ERROR,
    SolveRule,
    check_growth,
    first_solved_check,
    is_solved,
    unlearned_after_solve,
)
from sb3_mac.experiments.learners import LEARNERS, algorithm_property, policy_kwargs_value

#: Where a spec's hyperparameters can come from (or a path to a zoo-format ``.yml``).
CONFIG_SOURCES = ("zoo", "defaults")
#: The training envs a spec can ask for (see :attr:`RunSpec.vec_env`).
VEC_ENVS = ("auto", "grid", "dummy")
#: The policy a ``config="defaults"`` run uses for each algorithm, its learners' ``policy``
#: (:data:`~sb3_mac.experiments.learners.LEARNERS`; any other algorithm: ``MlpPolicy``).
DEFAULT_POLICIES = {
    learner.algo: algorithm_property(learner.algo, "policy", "MlpPolicy") for learner in LEARNERS.values()
}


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


#: The zoo's hyperparameter keys that name classes or functions by their dotted path.
_NAMED_KEYS = ("env_wrapper", "vec_env_wrapper", "callback")


def named_modules(hyperparams: Mapping[str, Any]) -> tuple[str, ...]:
    """Our modules (:func:`~sb3_mac.experiments.code_key.is_own_module`) that zoo hyperparameters name, sorted:
    those defining the classes and functions in ``policy_kwargs`` (a dict or the zoo's string, evaluated as the
    zoo does) and the dotted names in ``env_wrapper``, ``vec_env_wrapper`` and ``callback``.

    :param hyperparams: a run's zoo hyperparameters.
    :raises ValueError: for a ``policy_kwargs`` string that the zoo could not evaluate either.
    """
    from sb3_mac.experiments.code_key import is_own_module

    found: set[str] = set()

    def objects(value: Any) -> None:
        if isinstance(value, Mapping):
            for item in value.values():
                objects(item)
        elif isinstance(value, (list, tuple)):
            for item in value:
                objects(item)
        elif isinstance(value, type) or callable(value):
            found.add(str(getattr(value, "__module__", "") or ""))

    def names(value: Any) -> None:
        if isinstance(value, str):
            found.add(value.rpartition(".")[0])
        elif isinstance(value, Mapping):
            for key in value:
                names(key)
        elif isinstance(value, (list, tuple)):
            for item in value:
                names(item)

    objects(policy_kwargs_value(hyperparams.get("policy_kwargs")))
    for key in _NAMED_KEYS:
        names(hyperparams.get(key))
    return tuple(sorted(m for m in found if m and is_own_module(m)))


def _plain(value: Any) -> Any:
    """JSON-ready: tuples become lists."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def rule_fields(rule: SolveRule) -> dict[str, Any]:
    """The :class:`RunSpec` fields of a solve rule (the spec keeps them flat, so keys of runs recorded before the
    rule had a name stay the same; :attr:`RunSpec.solve_rule` reads them back).

    :param rule: the rule.
    """
    return {
        "eval_freq": rule.eval_freq,
        "coarse_eval_freq": rule.late_freq,
        "coarse_eval_from": rule.late_from,
        "eval_growth": rule.late_growth,
        "confirm_checks": rule.confirm_checks,
        "post_solve_checks": rule.post_solve_checks,
        "max_error": rule.max_error,
    }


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
    :param vec_env: ``"auto"`` (``GridVecEnv`` for :data:`~sb3_mac.experiments.runner.GRID_VEC_ENV_ALGOS`, else
        the zoo's ``DummyVecEnv``), ``"grid"`` or ``"dummy"``.
    :param eval_freq: the exhaustive evaluation every this many env steps.
    :param coarse_eval_freq: if > 0, the evaluation every this many env steps from ``coarse_eval_from`` on
        (0: ``eval_freq`` throughout).
    :param coarse_eval_from: the env step from which ``coarse_eval_freq`` and ``eval_growth`` apply.
    :param eval_growth: from ``coarse_eval_from`` on, each spacing of the checks is this times the one before
        (1: a fixed spacing); see :class:`~sb3_mac.evaluation.SolveRule`.
    :param max_error: the largest exhaustive error that counts as solved (with success 1.0).
    :param confirm_checks: how many following checks must confirm a solve (0: the first solved check counts).
    :param post_solve_checks: with ``stop_when_solved``, the checks a run makes after its solve's last confirming
        check before it stops (0: it stops once solved and confirmed); :attr:`RunResult.unlearned` reads them.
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
    eval_growth: float = 1.0
    max_error: float = SOLVED_MAX_ERROR
    confirm_checks: int = 0
    post_solve_checks: int = 0
    stop_when_solved: bool = False
    label: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "env_kwargs", _items(self.env_kwargs, "env_kwargs"))
        set_(self, "hyperparams", _items(self.hyperparams, "hyperparams"))
        set_(self, "label", self.label or self.algo)
        names = ("seed", "n_timesteps", "eval_freq", "confirm_checks", "post_solve_checks", "coarse_eval_freq")
        for name in (*names, "coarse_eval_from"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"RunSpec.{name} must be an integer, got {value!r}")
        if self.n_timesteps < 1 or self.eval_freq < 1:
            raise ValueError(
                f"RunSpec needs n_timesteps >= 1 and eval_freq >= 1, got {self.n_timesteps} and {self.eval_freq}"
            )
        if self.confirm_checks < 0 or self.post_solve_checks < 0:
            raise ValueError(
                f"RunSpec.confirm_checks and post_solve_checks must be >= 0, got {self.confirm_checks} and "
                f"{self.post_solve_checks}"
            )
        check_growth(self.eval_growth, "RunSpec.eval_growth")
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
    def solve_rule(self) -> SolveRule:
        """The spec's solve rule: its checks' schedule and what counts as solved."""
        return SolveRule(
            eval_freq=self.eval_freq,
            late_from=self.coarse_eval_from,
            late_freq=self.coarse_eval_freq,
            late_growth=self.eval_growth,
            confirm_checks=self.confirm_checks,
            post_solve_checks=self.post_solve_checks,
            max_error=self.max_error,
        )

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

        Fields added after runs were recorded are left out at their defaults (the coarse schedule's two, unless
        one of them is used; ``eval_growth``; ``post_solve_checks``), so the keys of runs made before they existed
        stay the same.
        """
        data = {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}
        if not self.coarse_eval_freq and self.eval_growth == 1.0:
            del data["coarse_eval_freq"], data["coarse_eval_from"]
        for name, default in (("eval_growth", 1.0), ("post_solve_checks", 0)):
            if data[name] == default:
                del data[name]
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
        """The ``.yml`` file the hyperparameters are read from (None for ``config="defaults"``).

        :raises ValueError: for ``config="zoo"`` when no ``zoo_configs/<algo>.yml`` is the zoo's default for
            ``env_id`` (:func:`~sb3_mac.zoo.manager.default_config_for`).
        """
        if self.config == "defaults":
            return None
        if self.config == "zoo":
            from sb3_mac.zoo.manager import default_config_for

            path = default_config_for(self.algo, self.env_id)
            if path is None:
                raise ValueError(
                    f"no zoo_configs/{self.algo}.yml is shipped for {self.env_id}; use config='defaults' or a .yml path"
                )
            return path
        return Path(self.config)

    def base_hyperparams(self) -> dict[str, Any]:
        """The config's entry for ``env_id``, before the spec's overrides: the entry the zoo trains with
        (:func:`~sb3_mac.zoo.manager.read_config_entry`: the env's, else ``default``).

        :raises ValueError: the file is unreadable or has no entry for ``env_id``
            (a :class:`~sb3_mac.zoo.manager.ZooConfigError`).
        """
        path = self.config_path()
        if path is None:
            return {"policy": DEFAULT_POLICIES.get(self.algo, "MlpPolicy"), "n_timesteps": self.n_timesteps}
        from sb3_mac.zoo.manager import read_config_entry

        return dict(read_config_entry(str(path), self.env_id, self.algo)[1])

    @property
    def spec_key(self) -> str:
        """:attr:`name` and a hash of the spec and the hyperparameters it resolves to: what the run is, whatever
        code makes it (the key a :class:`~sb3_mac.experiments.record.RunRecord` files it under).

        The hash covers the config's content, so editing ``zoo_configs/`` makes new runs
        instead of reusing results of the old values; of a config file's path only its name counts,
        so a run has the same key in every checkout of the repository.
        """
        spec = self.as_dict()
        if self.config not in CONFIG_SOURCES:  # where the file lies is no part of the run (its content is hashed)
            spec["config"] = Path(self.config).name
        payload = json.dumps({"spec": spec, "config": self.base_hyperparams()}, sort_keys=True, default=str)
        return f"{self.name}-{hashlib.sha1(payload.encode()).hexdigest()[:10]}"

    def code_modules(self) -> tuple[str, ...]:
        """Our modules that the run's hyperparameters (the config's entry with the spec's overrides) name, sorted:
        the modules of our classes in ``policy_kwargs`` (the place-cell extractor under an SB3 policy) and of our
        names in the zoo's ``env_wrapper``, ``vec_env_wrapper`` and ``callback``; part of :attr:`code_key`."""
        return named_modules({**self.base_hyperparams(), **dict(self.hyperparams)})

    @property
    def code_key(self) -> str:
        """The hash of the code the run is made by (:func:`~sb3_mac.experiments.code_key.run_code_key`): the import
        closure of its learner's module, of the modules every run shares (the zoo manager, the grid envs, the
        evaluation, the callbacks) and of :meth:`code_modules`, and the versions of
        :data:`~sb3_mac.experiments.code_key.LIBRARIES`. Runs of other learners do not share it: editing one learner
        retrains its own runs only."""
        from sb3_mac.experiments.code_key import run_code_key

        return run_code_key(self.algo, self.code_modules())

    @property
    def key(self) -> str:
        """The run's folder name and cache key: :attr:`spec_key` and :attr:`code_key`, so a finished run is
        reused only by the same spec made by the same code."""
        return f"{self.spec_key}-{self.code_key[:8]}"


@dataclass(frozen=True)
class RunResult:
    """What a finished run records (``result.json``).

    :param spec: the run.
    :param steps_to_solve: env steps at the solving check (:func:`~sb3_mac.evaluation.solved_at`), None if unsolved.
    :param wall_clock_to_solve: seconds of training (evaluations excluded) up to the solving check, None if unsolved.
    :param timesteps: env steps of each exhaustive check (the last one at the end of training).
    :param error: the exhaustive error at each check.
    :param success_rate: the exhaustive success rate at each check.
    :param train_wall_clock: seconds of training (the checks and the TensorBoard pictures excluded:
        :class:`~sb3_mac.callbacks.RunRecorder`) at each check.
    :param num_timesteps: env steps trained.
    :param wall_clock: seconds of the whole run (set-up, training, evaluations, saving).
    :param hyperparams: the hyperparameters the run used, as the zoo saved them (``config.yml``).
    :param model_path: the saved model, relative to the run folder.
    :param train_cpu_time: CPU seconds of the run's process in training (the checks and the TensorBoard
        pictures excluded) at each check. A run trains on one thread, so on an idle core this is its wall
        clock; unlike the wall clock, it does not grow when other jobs share the machine, so runs made at
        different times and loads compare.
    :param cpu_time_to_solve: ``train_cpu_time`` at the solving check, None if unsolved.
    :param code_version: the code the run was made with (:func:`code_version`); empty for runs made before
        it was kept.
    :param code_key: the hash of that code (:attr:`RunSpec.code_key`); empty for runs made before it was kept,
        which are never reused for a run, only read by reports.
    :param host: the machine that trained it (its host name); empty for runs made before it was kept.
    :param libraries: the versions of the libraries in its code key (:data:`~sb3_mac.experiments.code_key.LIBRARIES`)
        where it trained; empty for runs made before they were kept.
    :param updates_per_step: the learner's own count of its updates per env step over the run (the tabular
        learners' Q-table changes, FosterAC's critic-and-actor updates); None for SB3's learners and older runs.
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
    code_key: str = ""
    host: str = ""
    libraries: Mapping[str, str] = field(default_factory=dict)
    updates_per_step: float | None = None
    reused: bool = False

    @property
    def solved(self) -> bool:
        return self.steps_to_solve is not None

    @property
    def _solved(self) -> list[bool]:
        """Whether each check of the curve was solved (:func:`~sb3_mac.evaluation.is_solved`, the spec's bound)."""
        return [is_solved(e, s, self.spec.max_error) for e, s in zip(self.error, self.success_rate)]

    @property
    def unlearned(self) -> bool | None:
        """Post-solve unlearning: whether one of the spec's ``post_solve_checks`` checks after the solve's last
        confirming check was unsolved (:func:`~sb3_mac.evaluation.unlearned_after_solve`); None where it is not
        measured (no post-solve checks in the spec), the run did not solve, or no check followed its solve."""
        if not self.spec.post_solve_checks:
            return None
        return unlearned_after_solve(
            self.timesteps, self._solved, self.spec.post_solve_checks, self.spec.n_timesteps, self.spec.confirm_checks
        )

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
        steps = first_solved_check(self.timesteps, self._solved, self.spec.confirm_checks, self.spec.n_timesteps)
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
