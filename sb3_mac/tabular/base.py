"""``TabularAlgorithm``: what every tabular learner shares, laid out as FosterAC and SB3's algorithms lay it out.

One SB3 ``BaseAlgorithm`` holds the machinery: the states of the observations (:mod:`sb3_mac.tabular.states`),
the Q-table (:class:`~sb3_mac.tabular.policies.TabularPolicy`), the model of the transitions seen
(:class:`~sb3_mac.tabular.model.TransitionModel`), epsilon-greedy action selection
(:func:`~sb3_mac.tabular.updates.act`), the loop of ``learn()`` over a VecEnv of any number of envs, episode
bookkeeping, logging, seeding and save/load, and the constructor's arguments with their checks. A learner adds
only its update of one vectorized step (:meth:`TabularAlgorithm._learn_step`, from :class:`Transitions`), its
hyperparameters and its constants. Its constructor checks its own hyperparameters and hands the shared ones on with
``super().__init__(**shared_arguments(locals()))``.
"""

from __future__ import annotations

import inspect
import math
import numbers
import sys
import time
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Image, TensorBoardOutputFormat
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import LinearSchedule, safe_mean
from stable_baselines3.common.vec_env import VecEnv

from sb3_mac.drawing_clock import drawing
from sb3_mac.tabular import updates
from sb3_mac.tabular.model import TransitionModel
from sb3_mac.tabular.policies import TabularPolicy
from sb3_mac.tabular.states import env_grid
from sb3_mac.tabular.updates import N_STATS, STAT_ABS_TD_ERROR, STAT_BACKUPS, STAT_Q, STAT_STEPS

SelfTabularAlgorithm = TypeVar("SelfTabularAlgorithm", bound="TabularAlgorithm")

#: The optimistic initial value of every ``Q(s, a)`` (``initial_q``'s default): 1, the largest return an episode of
#: our grid envs can give (one reward of 1, on the step that reaches the goal and ends the episode), so every untried
#: action looks at least as good as the best real one. For an env with rewards in ``[0, R]`` on every step,
#: ``R / (1 - gamma)`` is the bound that is optimistic everywhere.
OPTIMISTIC_Q = 1.0


@dataclass
class LearnState:
    """What ``learn()`` keeps from one step to the next; built by each ``learn()``, never saved.

    :param q: the Q-table, a numpy view of ``policy.q_table``.
    :param model: the model's arrays, numpy views of ``transition_model``'s buffers
        (:meth:`~sb3_mac.tabular.model.TransitionModel.arrays`).
    :param states: the state of each env's current observation, ``(n_envs,)`` int64.
    :param actions: a reused buffer for this step's actions, ``(n_envs,)`` int64.
    :param greedy: a reused buffer: whether each action is greedy.
    :param stats: the running sums since the last ``dump_logs`` (``updates.STAT_*``).
    :param extra: what a learner keeps besides (Q(lambda)'s traces and next actions).
    """

    q: np.ndarray
    model: tuple[np.ndarray, ...]
    states: np.ndarray
    actions: np.ndarray
    greedy: np.ndarray
    stats: np.ndarray
    extra: dict[str, Any]


@dataclass
class Transitions:
    """The transitions of one vectorized step, one per env, as a learner's update
    (:meth:`TabularAlgorithm._learn_step`) takes them; built by each ``train_step``.

    :param states: ``s``, the state each env was in, ``(n_envs,)`` int64.
    :param actions: ``a``, ``(n_envs,)`` int64.
    :param rewards: ``r``, ``(n_envs,)`` float64.
    :param next_states: ``s'``, the true next state (after a truncation, of the final observation).
    :param terminated: whether ``s'`` ended the episode by termination (nothing is bootstrapped from it).
    :param dones: whether the episode ended (terminated or truncated).
    :param new_states: the state each env is in now (after an episode's end, its new start).
    """

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    terminated: np.ndarray
    dones: np.ndarray
    new_states: np.ndarray


class TabularAlgorithm(BaseAlgorithm):
    """
    The shared base of the tabular learners; not a learner itself.

    Each ``learn()`` step, in every env: the state ``s`` of the observation (:mod:`sb3_mac.tabular.states`), an
    action (:meth:`_choose_actions`: epsilon-greedy with ties broken at random), the env step, and the learner's
    update (:meth:`_learn_step`) from ``(s, a, r, s', terminated)``. ``s'`` is the true next state: after a
    truncation (the time limit) it is that of ``infos[i]["terminal_observation"]`` and is bootstrapped from; after
    termination (the goal) nothing is bootstrapped from it. With ``n_envs > 1`` the transitions of one step are
    learned from one after another, in env order. Every transition goes into the model
    (:class:`~sb3_mac.tabular.model.TransitionModel`).

    :param policy: ``"TabularPolicy"``.
    :param env: the environment to learn from (a registered id works too): a ``Discrete`` observation space, or a
        1-D ``Box`` with finite bounds on a grid (the env's ``grid`` attribute, as our grid envs have, or
        ``policy_kwargs=dict(grid=...)``), and a ``Discrete`` action space.
    :param learning_rate: the step size ``alpha``, in ``(0, 1]``; a float or a schedule of the remaining progress.
    :param gamma: the discount factor, in ``[0, 1]``.
    :param initial_q: every ``Q(s, a)`` before learning (:data:`OPTIMISTIC_Q`).
    :param exploration_initial_eps: epsilon at the start, in ``[0, 1]``.
    :param exploration_final_eps: epsilon at the end of ``exploration_fraction``, in ``[0, 1]``.
    :param exploration_fraction: the fraction of ``learn()``'s steps over which epsilon goes linearly from its
        initial to its final value (SB3's DQN schedule); 0 keeps it at ``exploration_final_eps``.
    :param stats_window_size: window size for the rollout logging (episodes).
    :param tensorboard_log: the log location for TensorBoard (if None, no logging).
    :param policy_kwargs: ``grid`` (nodes per observation dimension, for a ``Box``; default the env's ``grid``).
    :param verbose: 0 no output, 1 info messages, 2 debug messages.
    :param seed: seed for the pseudo random generators.
    :param device: accepted for SB3's signature; the learners always run on the CPU.
    :param _init_setup_model: whether or not to build the table at the creation of the instance.
    """

    policy_aliases: ClassVar[dict[str, type[TabularPolicy]]] = {"TabularPolicy": TabularPolicy}
    policy: TabularPolicy
    transition_model: TransitionModel
    #: How a learner's ``gamma`` may be chosen: ``gamma < 1`` when False (R-max's ``R_max / (1 - gamma)``).
    gamma_may_be_one: ClassVar[bool] = True

    def __init__(
        self,
        policy: str | type[TabularPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 0.5,
        gamma: float = 0.95,
        initial_q: float = OPTIMISTIC_Q,
        exploration_initial_eps: float = 0.1,
        exploration_final_eps: float = 0.1,
        exploration_fraction: float = 0.0,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        if policy_kwargs is not None and "initial_value" in policy_kwargs:
            raise ValueError(
                f"the table's initial value is an argument of the learner (initial_q), not a policy_kwargs key; got "
                f"policy_kwargs={policy_kwargs}"
            )
        if not callable(learning_rate):
            learning_rate = checked_number("learning_rate", learning_rate, 0.0, 1.0, low_open=True)
        super().__init__(
            policy=policy,
            env=env,
            learning_rate=learning_rate,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device="cpu",
            support_multi_env=True,
            seed=seed,
            supported_action_spaces=(spaces.Discrete,),
        )
        self.gamma = checked_number("gamma", gamma, 0.0, 1.0, high_open=not self.gamma_may_be_one)
        self.initial_q = checked_number("initial_q", initial_q, -math.inf, math.inf)  # any finite number
        self.exploration_initial_eps = checked_number("exploration_initial_eps", exploration_initial_eps, 0.0, 1.0)
        self.exploration_final_eps = checked_number("exploration_final_eps", exploration_final_eps, 0.0, 1.0)
        self.exploration_fraction = checked_number("exploration_fraction", exploration_fraction, 0.0, 1.0)
        self.exploration_rate = self.exploration_initial_eps if exploration_fraction > 0 else exploration_final_eps
        #: Running totals over every ``learn()`` (saved): transitions learned from and Q-table entries changed.
        self._totals = np.zeros(N_STATS)
        self._learn_state: LearnState | None = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ set-up
    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        if self.exploration_fraction > 0:
            self.exploration_schedule = LinearSchedule(
                self.exploration_initial_eps, self.exploration_final_eps, self.exploration_fraction
            )
        else:
            self.exploration_schedule = LinearSchedule(self.exploration_final_eps, self.exploration_final_eps, 1.0)
        super().set_random_seed(self.seed)  # the generator is set just below: load() brings back the saved one
        if getattr(self, "_rng", None) is None:
            self._rng = np.random.default_rng(self.seed)
        policy_kwargs = dict(self.policy_kwargs)
        if isinstance(self.observation_space, spaces.Box) and policy_kwargs.get("grid") is None:
            grid = env_grid(self.env)
            if grid is not None:
                policy_kwargs["grid"] = grid
        self.policy_kwargs = policy_kwargs  # saved with the model, so load() rebuilds the same table
        self.policy = self.policy_class(
            self.observation_space, self.action_space, self.lr_schedule, initial_value=self._initial_value(),
            **policy_kwargs,
        )  # fmt: skip
        self.transition_model = TransitionModel(self.policy.n_states, self.policy.n_actions)
        self._check_env_grid(self.env)
        self._learn_state = None

    def _initial_value(self) -> float:
        """Every ``Q(s, a)`` before learning: ``initial_q`` (R-max: ``R_max / (1 - gamma)``)."""
        return self.initial_q

    def _check_env_grid(self, env: VecEnv | None) -> None:
        """Refuse an env whose ``grid`` differs from the one the table was built for (envs without one pass)."""
        grid = env_grid(env)
        if grid is not None and self.policy.grid is not None and grid != self.policy.grid:
            raise ValueError(
                f"this {type(self).__name__} model's table was built for an env with grid {self.policy.grid}, but the "
                f"env has grid {grid}; use an env with grid {self.policy.grid}, or train a new model for grid {grid}"
            )

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        """As SB3's ``set_env``; the env must have the ``grid`` the table was built for (if it has one), and may have
        any number of envs (nothing is kept per env between ``learn()`` calls).

        :param env: the environment for learning a policy.
        :param force_reset: force a ``reset()`` before training.
        """
        env = self._wrap_env(env, self.verbose)
        self._check_env_grid(env)
        self.n_envs = env.num_envs
        super().set_env(env, force_reset=force_reset)

    def set_random_seed(self, seed: int | None = None) -> None:
        """As SB3's ``set_random_seed`` (python, numpy and torch, the action space and the env), and the learner's
        own generator, from which its exploration and planning draw: a model seeded again repeats its learning.

        :param seed: the seed; None leaves every generator as it is.
        """
        super().set_random_seed(seed)
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_learn_state", "exploration_schedule"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "transition_model"], []

    # ---------------------------------------------------------------- counts
    @property
    def updates_per_step(self) -> float:
        """Backups per env step, over every ``learn()`` so far (NaN before the first step).

        One backup is one computed update of one ``Q(s, a)``, whether or not it changes the entry (a TD error of 0
        counts): 1 per step for one-step Q-learning, ``1 + n`` for Dyna-Q with ``n`` planning steps, the number of
        traced pairs (up to ``1 / (1 - gamma lambda)``-ish) for Q(lambda), and the known pairs backed up in every
        value-iteration sweep for R-max (its last sweep, which only confirms convergence, included; the unknown
        pairs it resets to the optimistic value each sweep are not counted, so as compute it understates R-max).
        Logged as ``train/updates_per_step``.
        """
        totals = self._totals + (self._learn_state.stats if self._learn_state is not None else 0.0)
        return float(totals[STAT_BACKUPS] / totals[STAT_STEPS]) if totals[STAT_STEPS] > 0 else math.nan

    @property
    def tried_fraction(self) -> float:
        """The share of state-actions tried at least once."""
        return float(self.transition_model.tried.mean())

    # ---------------------------------------------------------------- learning
    def learn(
        self: SelfTabularAlgorithm,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int | None = 100,
        tb_log_name: str = "",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTabularAlgorithm:
        """
        Return a trained model.

        :param total_timesteps: the total number of env steps to train on (summed over envs).
        :param callback: callback(s) called at every step with the state of the algorithm.
        :param log_interval: dump the logs every this many finished episodes (None: never).
        :param tb_log_name: the name of the run for TensorBoard logging (default: the class's name).
        :param reset_num_timesteps: whether or not to reset the current timestep number (used in logging).
        :param progress_bar: display a progress bar using tqdm and rich.
        :return: the trained model.
        """
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name or type(self).__name__, progress_bar
        )
        callback.on_training_start(locals(), globals())
        assert self.env is not None and self._last_obs is not None
        self._learn_state = self._new_learn_state(self._last_obs)
        episodes_at_dump = self._episode_num
        callback.on_rollout_start()
        try:
            while self.num_timesteps < total_timesteps:
                self._update_current_progress_remaining(self.num_timesteps, total_timesteps)
                if not self.train_step(callback):
                    break
                if log_interval is not None and self._episode_num - episodes_at_dump >= log_interval:
                    self.dump_logs()
                    episodes_at_dump = self._episode_num
        finally:
            self._fold_stats()
        callback.on_rollout_end()
        callback.on_training_end()
        return self

    def _new_learn_state(self, observations: np.ndarray) -> LearnState:
        """The state of a new ``learn()``: views of the table and the model, the current states, buffers."""
        states = self.policy.state_of(observations)
        n_envs = len(states)
        return LearnState(
            q=self.policy.numpy_q(),
            model=self.transition_model.arrays(),
            states=states,
            actions=np.zeros(n_envs, dtype=np.int64),
            greedy=np.zeros(n_envs, dtype=bool),
            stats=np.zeros(N_STATS),
            extra=self._new_extra(n_envs),
        )

    def _new_extra(self, n_envs: int) -> dict[str, Any]:
        """What a learner keeps from step to step besides the shared state (nothing here)."""
        return {}

    def _fold_stats(self) -> None:
        """Add the running sums since the last dump to the saved totals (:attr:`updates_per_step`)."""
        if self._learn_state is not None:
            self._totals += self._learn_state.stats
            self._learn_state.stats[:] = 0.0

    def train_step(self, callback: BaseCallback) -> bool:
        """One step in every env: act, observe, learn (:meth:`_learn_step`), then ``callback.on_step()``.

        :param callback: called after the update (``on_step``), with this method's locals.
        :return: False if a callback asked to stop training.
        """
        state = self._learn_state
        assert self.env is not None and state is not None
        self.exploration_rate = float(self.exploration_schedule(self._current_progress_remaining))
        actions = self._choose_actions(state)

        new_obs, rewards, dones, infos = self.env.step(actions)
        self.num_timesteps += self.env.num_envs

        new_states = self.policy.state_of(new_obs)
        next_states, terminated = self._end_episodes(new_states, dones, infos)
        transitions = Transitions(state.states, actions, np.asarray(rewards, dtype=np.float64), next_states,
                                  terminated, dones, new_states)  # fmt: skip
        self._learn_step(state, transitions)
        state.states = new_states

        self._last_obs = new_obs
        self._last_episode_starts = dones
        callback.update_locals(locals())
        return callback.on_step()

    def _choose_actions(self, state: LearnState) -> np.ndarray:
        """Epsilon-greedy actions at the current states (:func:`~sb3_mac.tabular.updates.act`), ``(n_envs,)``."""
        uniforms = self._rng.random((len(state.states), 3))
        updates.act(state.q, state.states, self.exploration_rate, uniforms, state.actions, state.greedy)
        return state.actions.copy()

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        """The learner's update from one vectorized step.

        :param state: the learn state (the table, the model, the running sums, the learner's ``extra``).
        :param step: this step's transitions, ``(s, a, r, s', terminated)`` and more, one per env.
        """
        raise NotImplementedError

    def _alpha(self) -> float:
        """``alpha`` at the current progress, or a ValueError if it is not in ``(0, 1]``."""
        alpha = self.lr_schedule(self._current_progress_remaining)
        if not 0.0 < alpha <= 1.0:  # also False for NaN
            raise ValueError(
                f"learning_rate ({self.learning_rate!r}) gave {alpha!r} at progress_remaining="
                f"{self._current_progress_remaining} (step {self.num_timesteps}); the step size must be in (0, 1]"
            )
        return float(alpha)

    def _end_episodes(
        self, new_states: np.ndarray, dones: np.ndarray, infos: list[dict[str, Any]]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Count the finished episodes; return the true next states and which envs terminated.

        :return: ``next_states`` (``new_states`` with each finished env's row replaced by the state of its final
            observation, ``infos[i]["terminal_observation"]``) and ``terminated`` (done, and not
            ``infos[i]["TimeLimit.truncated"]``).
        """
        if not dones.any():
            return new_states, dones
        done_envs = np.flatnonzero(dones).tolist()
        self._episode_num += len(done_envs)
        self._update_info_buffer([infos[i] for i in done_envs], dones[done_envs])
        next_states, terminated = new_states.copy(), dones.copy()
        for i in done_envs:
            truncated = bool(infos[i].get("TimeLimit.truncated", False))
            terminated[i] = not truncated
            final = infos[i].get("terminal_observation")
            if final is None:
                if truncated:
                    raise ValueError(
                        f"env {i} was truncated at step {self.num_timesteps} without infos[{i}]['terminal_observation']"
                        "; a tabular learner bootstraps from the true final state (SB3's VecEnvs give it)"
                    )
                continue  # terminated: nothing is bootstrapped from it; the model keeps the state it reset to
            next_states[i] = self.policy.state_of(np.asarray(final)[None])[0]
        return next_states, terminated

    # ---------------------------------------------------------------- acting
    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """The greedy action with ``deterministic=True`` (the first action of largest value); else epsilon-greedy
        at the current ``exploration_rate`` with ties broken at random (numpy's global generator, as SB3's DQN).

        :param observation: the input observation (one, or a batch).
        :param state: unused (no recurrent state).
        :param episode_start: unused.
        :param deterministic: whether to return the greedy action.
        :return: the actions and None.
        """
        if deterministic:
            return self.policy.predict(observation, state, episode_start, deterministic=True)
        vectorized = self.policy.is_vectorized_observation(np.asarray(observation))
        batch = np.asarray(observation).reshape((-1, *self.observation_space.shape))
        states = self.policy.state_of(batch)
        actions = np.zeros(len(states), dtype=np.int64)
        greedy = np.zeros(len(states), dtype=bool)
        uniforms = np.random.random((len(states), 3))  # noqa: NPY002 (numpy's global generator, as SB3's DQN)
        updates.act(self.policy.numpy_q(), states, self.exploration_rate, uniforms, actions, greedy)
        return (actions if vectorized else actions[0]), None

    # ----------------------------------------------------------------- logging
    def dump_logs(self) -> None:
        """Write the rollout, time and train statistics since the last dump (and, to TensorBoard, the value and
        policy map on our grid envs)."""
        assert self.ep_info_buffer is not None and self.ep_success_buffer is not None
        time_elapsed = max((time.time_ns() - self.start_time) / 1e9, sys.float_info.epsilon)
        fps = int((self.num_timesteps - self._num_timesteps_at_start) / time_elapsed)
        if len(self.ep_info_buffer) > 0 and len(self.ep_info_buffer[0]) > 0:
            self.logger.record("rollout/ep_rew_mean", safe_mean([ep_info["r"] for ep_info in self.ep_info_buffer]))
            self.logger.record("rollout/ep_len_mean", safe_mean([ep_info["l"] for ep_info in self.ep_info_buffer]))
        if len(self.ep_success_buffer) > 0:
            self.logger.record("rollout/success_rate", safe_mean(self.ep_success_buffer))
        self.logger.record("time/episodes", self._episode_num, exclude="tensorboard")
        self.logger.record("time/fps", fps)
        self.logger.record("time/time_elapsed", int(time_elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        stats = self._learn_state.stats if self._learn_state is not None else np.zeros(N_STATS)
        steps = stats[STAT_STEPS]
        if steps > 0:
            if self._has_td_errors:
                self.logger.record("train/abs_td_error", float(stats[STAT_ABS_TD_ERROR] / steps))
                self.logger.record("train/q_value", float(stats[STAT_Q] / steps))
            self.logger.record("train/updates_per_step", float(stats[STAT_BACKUPS] / steps))
        self._fold_stats()
        self.logger.record("train/n_updates", int(self._totals[STAT_BACKUPS]))
        self.logger.record("train/tried_fraction", self.tried_fraction)
        self._record_train_logs()
        if any(isinstance(fmt, TensorBoardOutputFormat) for fmt in self.logger.output_formats):
            self._log_policy_map()
        self.logger.dump(step=self.num_timesteps)

    #: Whether the learner makes direct TD updates (``train/abs_td_error``, ``train/q_value``); R-max does not.
    _has_td_errors: ClassVar[bool] = True

    def _record_train_logs(self) -> None:
        """The learner's own ``train/`` entries: here the step size and epsilon."""
        self.logger.record("train/learning_rate", self.lr_schedule(self._current_progress_remaining))
        self.logger.record("train/exploration_rate", self.exploration_rate)

    def _log_policy_map(self) -> None:
        """The value and policy map (:mod:`sb3_mac.plotting`) as the TensorBoard image ``train/value_and_policy``,
        on our grid envs only, drawn lazily and at most 10% of the time (as FosterAC's); its time is the model's
        drawing clock (:mod:`sb3_mac.drawing_clock`), not training time."""
        with drawing(self):
            from sb3_mac.plotting import is_grid_env, throttled_policy_map_image

            if not is_grid_env(self.env):
                return
            image = throttled_policy_map_image(
                self, self.env, f"{type(self).__name__} after {self.num_timesteps:,} env steps"
            )
        if image is not None:
            self.logger.record("train/value_and_policy", Image(image, "HWC"), exclude=("stdout", "log", "json", "csv"))


def shared_arguments(arguments: dict[str, Any]) -> dict[str, Any]:
    """Those of a learner constructor's ``arguments`` (its ``locals()``) that :class:`TabularAlgorithm`'s
    constructor takes, by name: ``super().__init__(**shared_arguments(locals()))`` hands them on and leaves the
    learner's own hyperparameters (and ``self``) behind."""
    return {name: arguments[name] for name in _SHARED_PARAMETERS if name in arguments}


#: The parameters of :class:`TabularAlgorithm`'s constructor, after ``self``.
_SHARED_PARAMETERS = tuple(inspect.signature(TabularAlgorithm.__init__).parameters)[1:]


def checked_integer(name: str, value: Any, low: int) -> int:
    """``value`` as an int if it is an integer (not a bool) ``>= low``, else a ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def checked_number(
    name: str, value: Any, low: float, high: float, low_open: bool = False, high_open: bool = False
) -> float:
    """``value`` as a float if it is a real number in the interval, else a ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r} ({type(value).__name__})")
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if below or above:
        interval = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
        raise ValueError(f"{name} must be in {interval}, got {value!r}")
    return float(value)
