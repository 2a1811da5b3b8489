"""A batched VecEnv for the grid simulators: all envs stepped at once through their lookup tables.

SB3's :class:`~stable_baselines3.common.vec_env.DummyVecEnv` steps its envs one Python
object at a time (plus a wrapper chain and a deep copy of every info dict). For the
paper's simulators a step is a table lookup, so that bookkeeping is nearly all of the
cost. :class:`GridVecEnv` steps every env with a few numpy operations on the shared
:class:`~mac_envs.grid_env.GridTables`, and returns exactly what a ``DummyVecEnv`` of
the same envs returns: the same observations, rewards, dones and info entries
(``node``, ``landmark_lost``, ``TimeLimit.truncated``, ``terminal_observation``), and
the same random starts for the same seeds, since resets still go through each env's
own ``reset`` and ``np_random``.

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
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from mac_envs.grid_env import GridLandmarkEnv, GridTables

#: Wrappers that ``gym.make`` adds and that do not change what a step returns after the
#: first one; any other wrapper would be skipped by the batched step, so it is refused.
_TRANSPARENT_WRAPPERS = (OrderEnforcing, PassiveEnvChecker)


def _simulator(env: gym.Env, rank: int) -> GridLandmarkEnv:
    """The grid simulator inside ``env``, after checking that no wrapper would be skipped."""
    if not isinstance(env.unwrapped, GridLandmarkEnv):
        raise ValueError(f"GridVecEnv needs grid simulators (GridLandmarkEnv), got env {rank}: {env.unwrapped!r}")
    for method in ("step", "_info"):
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


class GridVecEnv(DummyVecEnv):
    """``n`` copies of one grid simulator, stepped together with numpy.

    A drop-in replacement for ``DummyVecEnv`` for :class:`~mac_envs.GridLandmarkEnv` envs;
    see the module docstring. All envs must be the same simulator (class, grid and goal);
    each keeps its own time limit. Between steps the batched state lives in arrays; each env object's
    ``node`` and step count are brought up to date before ``get_attr``, ``env_method``
    and rendering, and read back after ``set_attr``, ``env_method`` and ``reset``.

    :param env_fns: functions that each return a new grid env (unwrapped, or wrapped only
        by ``gym.make``'s ``OrderEnforcing``/``PassiveEnvChecker``).
    :raises ValueError: for another wrapper, another kind of env, or envs that differ.
    """

    def __init__(self, env_fns: list[Callable[[], gym.Env]]) -> None:
        super().__init__(env_fns)
        self.simulators = [_simulator(env, rank) for rank, env in enumerate(self.envs)]
        self._n_actions = int(self.simulators[0].action_space.n)
        self._index = np.zeros(self.num_envs, dtype=np.int64)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._max_steps = np.zeros(self.num_envs, dtype=np.int64)
        self._needs_reset = True
        self._pull_state()

    @property
    def tables(self) -> GridTables:
        """The simulators' shared lookup tables (all envs are one simulator, see :meth:`_pull_state`)."""
        return self.simulators[0].tables

    # ------------------------------------------------------------ the batched step
    def step_wait(self) -> VecEnvStepReturn:
        if self._needs_reset:
            raise RuntimeError("GridVecEnv: call reset() before step(), as with a Monitor-wrapped DummyVecEnv")
        tables = self.tables
        actions = self._checked_actions(self.actions)
        target = tables.next_index[self._index, actions]  # the rule table; -1: the landmark would be lost
        lost = target < 0
        index = np.where(lost, self._index, target)  # the out-of-view rule: a losing action is not executed
        self._elapsed += 1
        terminated = index == tables.goal_index
        truncated = (self._elapsed >= self._max_steps) & ~terminated
        dones = terminated | truncated
        rewards = terminated.astype(np.float32)
        obs = tables.observations[index]
        nodes = tables.nodes
        infos: list[dict[str, Any]] = [
            {"node": nodes[i], "landmark_lost": was_lost, "TimeLimit.truncated": was_truncated}
            for i, was_lost, was_truncated in zip(index.tolist(), lost.tolist(), truncated.tolist())
        ]
        self._index = index
        if dones.any():
            for rank in np.flatnonzero(dones).tolist():
                infos[rank]["terminal_observation"] = obs[rank].copy()
                obs[rank], self.reset_infos[rank] = self.envs[rank].reset()
                self._index[rank] = tables.index_of[self.simulators[rank].node]
                self._elapsed[rank] = 0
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
        return array

    # ------------------------------------------------------- env objects in sync
    def _push_state(self) -> None:
        """Write the batched state into the env objects."""
        if not hasattr(self, "simulators"):  # during DummyVecEnv.__init__ (it reads render_mode)
            return
        nodes = self.tables.nodes
        for simulator, index, elapsed in zip(self.simulators, self._index.tolist(), self._elapsed.tolist()):
            simulator.node = nodes[index]
            simulator._elapsed_steps = elapsed

    def _pull_state(self) -> None:
        """Read the env objects' state into the batched arrays (and check they are still one simulator)."""
        if not hasattr(self, "simulators"):
            return
        key = self.simulators[0]._tables_key()
        for rank, simulator in enumerate(self.simulators):
            if simulator._tables_key() != key:
                raise ValueError(
                    f"GridVecEnv needs copies of one simulator; env 0 is (class, grid, goal) = {key} "
                    f"but env {rank} is {simulator._tables_key()}"
                )
            self._index[rank] = self.tables.index_of[simulator.node]
            self._elapsed[rank] = simulator._elapsed_steps
            self._max_steps[rank] = simulator.max_episode_steps

    def reset(self):
        obs = super().reset()
        self._pull_state()
        self._needs_reset = False
        return obs

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        self._push_state()
        return super().get_attr(attr_name, indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._push_state()
        super().set_attr(attr_name, value, indices)
        self._pull_state()

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        self._push_state()
        result = super().env_method(method_name, *method_args, indices=indices, **method_kwargs)
        self._pull_state()
        return result

    def get_images(self) -> Sequence[np.ndarray | None]:
        self._push_state()
        return super().get_images()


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
