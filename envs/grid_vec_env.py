"""A batched VecEnv for the grid simulators: all envs stepped at once through their lookup tables.

SB3's :class:`~stable_baselines3.common.vec_env.DummyVecEnv` steps its envs one Python
object at a time (plus a wrapper chain and a deep copy of every info dict). For the
paper's simulators a step is a table lookup, so that bookkeeping is nearly all of the
cost. :class:`GridVecEnv` keeps the state of all its envs in arrays, as Gymnasium's
``CartPoleVectorEnv`` does, and steps them with one call of the simulators' own
transition (:func:`mac_envs.grid_env.transition`) on the shared
:class:`~mac_envs.grid_env.GridTables`. It returns exactly what a ``DummyVecEnv`` of the
same envs returns: the same observations, rewards, dones and info entries (``node``,
``landmark_lost``, ``TimeLimit.truncated``, ``terminal_observation``), and the same
random starts for the same seeds (one generator per env, seeded as ``Env.reset`` seeds
its own, drawing with the simulators' own start rule).

Use :func:`make_grid_vec_env` where you would use SB3's ``make_vec_env``; it adds a
:class:`~stable_baselines3.common.vec_env.VecMonitor` for the episode statistics
(``info["episode"]``) that ``make_vec_env``'s per-env ``Monitor`` would give::

    from mac_envs import make_grid_vec_env
    env = make_grid_vec_env("CameraGrid-v0", n_envs=8, seed=0, env_kwargs={"grid": (20, 20)})
    PPO("MlpPolicy", env).learn(100_000)

Nothing here knows about learners.
"""

from __future__ import annotations

import numbers
import os
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from mac_envs.grid_env import GridLandmarkEnv, GridTables, check_max_episode_steps, start_index, step_info, transition

#: Wrappers that ``gym.make`` adds and that do not change what a step returns after the
#: first one; any other wrapper would be skipped by the batched step, so it is refused.
_TRANSPARENT_WRAPPERS = (OrderEnforcing, PassiveEnvChecker)

#: The simulator methods GridVecEnv does the work of; a subclass that overrides one is refused.
_REPLACED_METHODS = ("step", "reset", "render")

#: The state GridVecEnv owns, by attribute name: what ``get_attr`` returns for it.
_OWNED_STATE = ("node", "np_random", "np_random_seed")
#: The env objects' own copies of that state (never used inside a GridVecEnv).
_PRIVATE_STATE = ("_index", "_elapsed_steps", "_np_random", "_np_random_seed")


def _simulator(env: gym.Env, rank: int) -> GridLandmarkEnv:
    """The grid simulator inside ``env``, after checking that no wrapper or method would be skipped."""
    if not isinstance(env.unwrapped, GridLandmarkEnv):
        raise ValueError(f"GridVecEnv needs grid simulators (GridLandmarkEnv), got env {rank}: {env.unwrapped!r}")
    for method in _REPLACED_METHODS:
        if getattr(type(env.unwrapped), method) is not getattr(GridLandmarkEnv, method):
            raise ValueError(
                f"GridVecEnv steps through the rule tables, so env {rank}'s own {type(env.unwrapped).__name__}."
                f"{method} would be skipped; expected a simulator that only defines its rules (_rule) and goal"
            )
    layer = env
    while isinstance(layer, gym.Wrapper):
        if not isinstance(layer, _TRANSPARENT_WRAPPERS):
            raise ValueError(
                f"GridVecEnv steps the simulators' tables directly, so env {rank}'s wrapper "
                f"{type(layer).__name__} would be skipped; expected an unwrapped grid env (or gym.make's "
                f"default wrappers) and VecEnv wrappers on top instead (e.g. VecMonitor, as make_grid_vec_env adds)"
            )
        layer = layer.env
    return env.unwrapped


class GridVecEnv(VecEnv):
    """``n`` copies of one grid simulator, with their state in arrays, stepped together with numpy.

    A drop-in replacement for ``DummyVecEnv`` for :class:`~mac_envs.GridLandmarkEnv` envs;
    see the module docstring. All envs must be the same simulator (class, grid and goal);
    each keeps its own time limit.

    **State and env objects.** The VecEnv owns the state: each env's node index, step count
    and random generator (seeded by :meth:`seed` + :meth:`reset` as ``make_vec_env`` seeds
    its envs). The env objects made by ``env_fns`` (in :attr:`envs`) hold only the
    configuration: grid, goal, rules, time limit, render mode. They are never reset or
    stepped, so their own ``node`` stays None. Hence:

    - ``get_attr("node")``, ``get_attr("np_random")`` and ``get_attr("np_random_seed")`` return
      the VecEnv's state; any other attribute is read from the env objects.
    - ``set_attr`` sets configuration on the env objects (as ``DummyVecEnv`` does, on the
      outermost object) and the VecEnv follows it: the goal (the same for every env) and
      each env's ``max_episode_steps``. A value that would leave the envs different
      simulators, or a bad time limit, is refused and undone. Setting the state
      (``node``, ``np_random``, ...) or the ``grid`` is refused: move the landmark with
      ``env_method("reset", options={"start": node}, indices=...)``.
    - ``env_method("reset", seed=..., options=...)`` and ``env_method("render")`` act on the
      VecEnv's state, as they would on the envs in a ``DummyVecEnv``;
      ``env_method("step")`` is refused (step the VecEnv). Any other method is called on
      the env objects; those that read the state (it is None there) are not supported.

    Bad ``reset`` options (a bad ``start``, a non-dict) raise ``ValueError`` before any env
    changes.

    :param env_fns: functions that each return a new grid env (unwrapped, or wrapped only
        by ``gym.make``'s ``OrderEnforcing``/``PassiveEnvChecker``).
    :raises ValueError: for another wrapper, another kind of env, or envs that differ.
    """

    actions: np.ndarray

    def __init__(self, env_fns: list[Callable[[], gym.Env]]) -> None:
        self.envs = [fn() for fn in env_fns]
        if len({id(env.unwrapped) for env in self.envs}) != len(self.envs):
            raise ValueError(
                "GridVecEnv needs a new env from every function, but some returned the same instance; "
                "use a function that creates the env (e.g. lambda: gym.make(...)), not lambda: env"
            )
        self.simulators = [_simulator(env, rank) for rank, env in enumerate(self.envs)]
        n_envs = len(self.envs)
        self._index = np.full(n_envs, -1, dtype=np.int64)  # -1: not reset yet
        self._elapsed = np.zeros(n_envs, dtype=np.int64)
        self._max_steps = np.zeros(n_envs, dtype=np.int64)
        self._np_random: list[np.random.Generator | None] = [None] * n_envs
        self._np_random_seed: list[int | None] = [None] * n_envs
        self._needs_reset = True
        self._read_configuration()
        first = self.envs[0]
        super().__init__(n_envs, first.observation_space, first.action_space)
        self.metadata = first.metadata
        self._n_actions = int(first.action_space.n)

    @property
    def tables(self) -> GridTables:
        """The simulators' shared lookup tables (all envs are one simulator, see :meth:`_read_configuration`)."""
        return self.simulators[0].tables

    # ------------------------------------------------------------ the batched step
    def step_async(self, actions: np.ndarray) -> None:
        self.actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._needs_reset:
            raise RuntimeError("GridVecEnv: call reset() before step(), as with a Monitor-wrapped DummyVecEnv")
        tables = self.tables
        index, obs, rewards, terminated, truncated, lost, elapsed = transition(
            tables.batched, self._index, self._checked_actions(self.actions), self._elapsed, self._max_steps
        )
        dones = terminated | truncated
        nodes = tables.nodes
        infos = [step_info(nodes[i], was_lost) for i, was_lost in zip(index.tolist(), lost.tolist())]
        for info, was_truncated in zip(infos, truncated.tolist()):
            info["TimeLimit.truncated"] = was_truncated
        self._index, self._elapsed = index, elapsed
        for rank in np.flatnonzero(dones).tolist():
            infos[rank]["terminal_observation"] = obs[rank].copy()
            obs[rank], self.reset_infos[rank] = self._reset_env(rank, None)
        return obs, rewards, dones, infos

    def _checked_actions(self, actions: Any) -> np.ndarray:
        array = np.asarray(actions)
        if array.shape != (self.num_envs,) and array.size == self.num_envs:
            array = array.reshape(self.num_envs)
        valid = array.shape == (self.num_envs,) and array.dtype.kind in "iu"
        if valid:
            # Negative actions become huge unsigned ones, so one bound check covers both ends.
            unsigned = array.astype(np.uint64)
            valid = bool((unsigned < self._n_actions).all())
        if not valid:
            raise ValueError(
                f"actions must be {self.num_envs} integers in 0..{self._n_actions - 1} (one per env), got {actions!r}"
            )
        return array.astype(np.int64, copy=False)

    # ------------------------------------------------------------------- resets
    def reset(self) -> VecEnvObs:
        indices = range(self.num_envs)
        results = self._reset_envs(indices, self._seeds, [options or None for options in self._options])
        # Seeds and options are only used once
        self._reset_seeds()
        self._reset_options()
        return np.stack([obs for obs, _ in results])

    def _reset_envs(
        self, indices: Sequence[int], seeds: Sequence[int | None], options: Sequence[Any]
    ) -> list[tuple[np.ndarray, dict[str, Any]]]:
        """Reset the envs ``indices``, after checking every seed and option (so a bad one changes nothing)."""
        starts = [self.simulators[rank].start_option(option) for rank, option in zip(indices, options)]
        generators = [None if seed is None else seeding.np_random(seed) for seed in seeds]
        for rank, generator in zip(indices, generators):
            if generator is not None:
                self._np_random[rank], self._np_random_seed[rank] = generator
        results = []
        for rank, start in zip(indices, starts):
            results.append(self._reset_env(rank, start))
            self.reset_infos[rank] = results[-1][1]
        self._needs_reset = bool((self._index < 0).any())
        return results

    def _reset_env(self, rank: int, start: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new episode of env ``rank`` (from ``start``, a checked index, or at random)."""
        tables = self.tables
        index = start_index(tables, start, lambda: self._generator(rank))
        self._index[rank] = index
        self._elapsed[rank] = 0
        return tables.observations[index].copy(), step_info(tables.nodes[index], False)

    def _generator(self, rank: int) -> np.random.Generator:
        """Env ``rank``'s generator, created unseeded on first use (as ``Env.np_random`` is)."""
        if self._np_random[rank] is None:
            self._np_random[rank], self._np_random_seed[rank] = seeding.np_random()
        return self._np_random[rank]

    # ---------------------------------------------------------------- configuration
    def _read_configuration(self) -> None:
        """Check that the envs are still copies of one simulator, and read their time limits."""
        key = self.simulators[0].tables_key()
        for rank, simulator in enumerate(self.simulators):
            if simulator.tables_key() != key:
                raise ValueError(
                    f"GridVecEnv needs copies of one simulator; env 0 is (class, grid, goal) = {key} "
                    f"but env {rank} is {simulator.tables_key()}"
                )
        self._max_steps[:] = [check_max_episode_steps(s.max_episode_steps) for s in self.simulators]

    def _get_target_envs(self, indices: VecEnvIndices) -> list[gym.Env]:
        return [self.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Return an attribute of the envs; ``node``, ``np_random`` and ``np_random_seed`` are the VecEnv's state."""
        if attr_name in _PRIVATE_STATE:
            raise AttributeError(f"GridVecEnv keeps its envs' state itself, so their {attr_name!r} is not used")
        if attr_name in _OWNED_STATE:
            ranks = list(self._get_indices(indices))
            if attr_name == "node":
                nodes = self.tables.nodes
                return [None if self._index[rank] < 0 else nodes[self._index[rank]] for rank in ranks]
            generators = [self._generator(rank) for rank in ranks]  # created on first use, as Env.np_random is
            return generators if attr_name == "np_random" else [self._np_random_seed[rank] for rank in ranks]
        return [env.get_wrapper_attr(attr_name) for env in self._get_target_envs(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set a configuration attribute on the envs (see the class docstring for what is followed and refused)."""
        if attr_name in _OWNED_STATE or attr_name in _PRIVATE_STATE or attr_name == "grid":
            raise ValueError(
                f"GridVecEnv cannot set {attr_name!r}: it owns its envs' state, and the grid is fixed at "
                f"construction; move the landmark with env_method('reset', options={{'start': node}}, indices=...)"
            )
        targets = self._get_target_envs(indices)
        missing = object()
        previous = [getattr(env, attr_name, missing) for env in targets]
        for env in targets:
            setattr(env, attr_name, value)
        try:
            self._read_configuration()
        except ValueError:
            for env, old in zip(targets, previous):
                if old is missing:
                    delattr(env, attr_name)
                else:
                    setattr(env, attr_name, old)
            raise

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        """Call a method of the envs; ``reset`` and ``render`` act on the VecEnv's state, ``step`` is refused."""
        ranks = list(self._get_indices(indices))
        if method_name == "reset":
            return self._env_reset(ranks, *method_args, **method_kwargs)
        if method_name == "render":
            return [self._render(rank) for rank in ranks]
        if method_name == "step":
            raise ValueError("GridVecEnv steps its envs together: call step() on the VecEnv, not env_method('step')")
        methods = [env.get_wrapper_attr(method_name) for env in self._get_target_envs(ranks)]
        results = [method(*method_args, **method_kwargs) for method in methods]
        self._read_configuration()
        return results

    def _env_reset(self, ranks: list[int], *, seed: int | None = None, options: Any = None) -> list[Any]:
        return self._reset_envs(ranks, [seed] * len(ranks), [options] * len(ranks))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [is_wrapped(env, wrapper_class) for env in self._get_target_envs(indices)]

    # ---------------------------------------------------------------- rendering
    def _render(self, rank: int) -> Any:
        index = self._index[rank]
        return self.simulators[rank].render_at(None if index < 0 else self.tables.nodes[index])

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            warnings.warn(
                f"The render mode is {self.render_mode}, but this method assumes it is `rgb_array` to obtain images.",
                stacklevel=2,
            )
            return [None for _ in self.envs]
        return [self._render(rank) for rank in range(self.num_envs)]

    def close(self) -> None:
        for env in self.envs:
            env.close()


def make_grid_vec_env(
    env_id: str | Callable[..., gym.Env],
    n_envs: int = 1,
    seed: int | None = None,
    start_index: int = 0,
    monitor_dir: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> VecMonitor:
    """Like SB3's ``make_vec_env``, but batched: a :class:`GridVecEnv` under a ``VecMonitor``.

    Seeds as ``make_vec_env`` does, so both give the same starts: env ``i`` is reset
    with seed ``seed + i`` and its action space seeded with ``seed + start_index + i``.

    :param env_id: a registered id (e.g. ``"CameraGrid-v0"``) or a grid env class.
    :param n_envs: the number of envs, ``>= 1``.
    :param seed: the base seed (None: unseeded).
    :param start_index: the rank of the first env (offsets the action-space seeds).
    :param monitor_dir: where ``VecMonitor`` writes its episode log (None: not written).
    :param env_kwargs: keyword arguments of the env, e.g. ``{"grid": (9, 7)}``.
    :return: the monitored VecEnv.
    """
    if isinstance(n_envs, bool) or not isinstance(n_envs, numbers.Integral) or n_envs < 1:
        raise ValueError(f"n_envs must be a positive integer, got {n_envs!r}")
    env_kwargs = dict(env_kwargs or {})

    def make_env(rank: int) -> Callable[[], gym.Env]:
        def _init() -> gym.Env:
            if isinstance(env_id, str):
                env = gym.make(env_id, **{"render_mode": "rgb_array", **env_kwargs})
            else:
                env = env_id(**env_kwargs)
            if seed is not None:
                env.action_space.seed(seed + rank)
            return env

        return _init

    vec_env = GridVecEnv([make_env(start_index + i) for i in range(int(n_envs))])
    vec_env.seed(seed)
    filename = None
    if monitor_dir is not None:  # one monitor.csv for all envs, where load_results(monitor_dir) finds it
        os.makedirs(monitor_dir, exist_ok=True)
        filename = os.path.join(monitor_dir, "monitor.csv")
    return VecMonitor(vec_env, filename=filename)
