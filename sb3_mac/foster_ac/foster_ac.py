"""FosterAC: the online actor-critic of Muse & Wermter (2009), Table 1, after Foster et al. (2000)."""

from __future__ import annotations

import math
import sys
import time
import warnings
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Image, TensorBoardOutputFormat
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, safe_mean

from sb3_mac.foster_ac import winner_step
from sb3_mac.foster_ac.equations import (
    PAPER_BETA,
    action_probabilities,
    actor_activations,
    actor_activations_winner,
    actor_update,
    actor_update_winner,
    critic,
    critic_update,
    critic_update_winner,
    critic_winner,
    sample_action,
    td_error,
)
from sb3_mac.foster_ac.policies import PlaceCellPolicy
from sb3_mac.plotting import is_grid_env, throttled_policy_map_image

SelfFosterAC = TypeVar("SelfFosterAC", bound="FosterAC")


class FosterAC(BaseAlgorithm):
    """
    The Foster-style actor-critic of Muse & Wermter (2009): online TD(0) over a layer of
    Gaussian place cells, one update per environment step, exactly as in their Table 1.

    At every step, for the place-cell activity ``f(p)`` (Eq. 1):

    1. ``C(p) = w . f(p)`` (Eq. 2) and ``a_j(p) = z_j . f(p)`` (Eq. 5);
    2. an action is drawn from ``P_j ∝ exp(beta a_j)`` (Eq. 6) by Table 1's roulette wheel;
    3. ``delta = R + gamma C(p') - C(p)`` (Eq. 3), with ``C(p') = 0`` when the episode
       terminated at the goal, and ``p'`` the true final observation
       (``infos[i]["terminal_observation"]``) when it was truncated;
    4. ``w += eta_c delta f(p)`` (Eq. 4) and, for the chosen action only,
       ``z_j += eta_a delta f(p)`` (Eq. 7);
    5. the lost-landmark rule: if the env reports the action as not executed
       (``info["landmark_lost"]``), ``z_j -= lost_penalty * f(p)`` as well (the paper's 0.1).

    With ``n_envs > 1`` the updates of all envs at one step are summed.

    The weights live in a :class:`~sb3_mac.foster_ac.policies.PlaceCellPolicy` as torch parameters
    (so save/load work as in SB3); the per-step update runs on numpy views of them. In
    winner mode it is one numba-compiled call per step
    (:mod:`sb3_mac.foster_ac.winner_step`); in population mode, or without numba, the numpy
    functions of :mod:`sb3_mac.foster_ac.equations`. Everything runs on the CPU.

    :param policy: the policy model to use; ``"PlaceCellPolicy"``.
    :param env: the environment to learn from (a Box observation space with finite
        bounds and a Discrete action space); a registered env id works too.
    :param learning_rate: the actor's learning rate ``eta_a`` (Eq. 7); a float or a
        schedule of the remaining progress (from 1 to 0).
    :param critic_learning_rate: the critic's learning rate ``eta_c`` (Eq. 4); a float or a schedule.
    :param gamma: the discount factor (the paper uses 0.6, 0.7 and 0.9).
    :param beta: the softmax inverse temperature of Eq. 6 (the paper's 2).
    :param lost_penalty: how much a not-executed action's weight is lowered (the paper's 0.1).
    :param stats_window_size: window size for the rollout logging (episodes).
    :param tensorboard_log: the log location for TensorBoard (if None, no logging).
    :param policy_kwargs: ``grid``, ``sigma`` and ``mode`` of the place cells (see
        :class:`~sb3_mac.place_cells.PlaceCells`). ``grid`` defaults to the env's ``grid``
        attribute when the env has one, else 10 cells per observation dimension.
    :param verbose: 0 no output, 1 info messages, 2 debug messages.
    :param seed: seed for the pseudo random generators.
    :param device: accepted for SB3's signature; the learner always runs on the CPU.
    :param _init_setup_model: whether or not to build the network at the creation of the instance.
    """

    policy_aliases: ClassVar[dict[str, type[PlaceCellPolicy]]] = {"PlaceCellPolicy": PlaceCellPolicy}
    policy: PlaceCellPolicy
    #: Winner mode runs Table 1's step as one numba-compiled call when numba is available
    #: (:mod:`sb3_mac.foster_ac.winner_step`); False forces the numpy functions everywhere.
    #: The compiled step picks each next action at the end of a step, before the callbacks'
    #: ``on_step``: a callback that edits the weights or ``beta`` takes effect one step later
    #: than with the numpy functions, and its ``locals`` hold no ``delta`` or ``probabilities``.
    compiled_step: ClassVar[bool] = True

    def __init__(
        self,
        policy: str | type[PlaceCellPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 0.5,
        critic_learning_rate: float | Schedule = 0.5,
        gamma: float = 0.7,
        beta: float = PAPER_BETA,
        lost_penalty: float = 0.1,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        if th.device(device if device != "auto" else "cpu").type != "cpu":
            warnings.warn(f"FosterAC runs on the CPU; device={device!r} is ignored", stacklevel=2)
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
        )
        if self.env is not None and not isinstance(self.action_space, spaces.Discrete):
            raise ValueError(f"FosterAC supports Discrete action spaces only, got {self.action_space}")
        for name, rate in (("learning_rate", learning_rate), ("critic_learning_rate", critic_learning_rate)):
            if not callable(rate) and not rate > 0.0:
                raise ValueError(f"{name} must be > 0 (a float or a schedule), got {rate!r}")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma}")
        if not np.isfinite(beta):
            raise ValueError(f"beta must be a finite number, got {beta}")
        if not lost_penalty >= 0.0:
            raise ValueError(f"lost_penalty must be >= 0, got {lost_penalty}")
        self.critic_learning_rate = critic_learning_rate
        self.gamma = float(gamma)
        self.beta = float(beta)
        self.lost_penalty = float(lost_penalty)
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ set-up
    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.critic_lr_schedule = FloatSchedule(self.critic_learning_rate)
        self.set_random_seed(self.seed)
        self._rng = np.random.default_rng(self.seed)
        # The compiled step's uniform numbers for the next action, drawn but not yet used (see learn()).
        self._pending_uniforms: np.ndarray | None = None
        policy_kwargs = dict(self.policy_kwargs)
        if "beta" in policy_kwargs:
            raise ValueError(
                f"beta is a FosterAC argument (FosterAC(..., beta={policy_kwargs['beta']!r})), not a policy_kwargs key"
            )
        if "grid" not in policy_kwargs:
            policy_kwargs["grid"] = self._default_grid()
        self.policy_kwargs = policy_kwargs  # saved with the model, so load() rebuilds the same cells
        self.policy = self.policy_class(
            self.observation_space, self.action_space, self.lr_schedule, beta=self.beta, **self.policy_kwargs
        )
        self.policy = self.policy.to(self.device)
        self._reset_stats()

    def _default_grid(self) -> tuple[int, ...]:
        """The env's ``grid`` attribute when it has a usable one, else 10 cells per dimension."""
        obs_dim = int(np.prod(self.observation_space.shape))
        if self.env is not None:
            try:
                grid = tuple(int(g) for g in self.env.get_attr("grid")[0])
            except (AttributeError, TypeError, ValueError):
                grid = ()
            if len(grid) == obs_dim and all(g >= 2 for g in grid):
                return grid
        return (10,) * obs_dim

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_activity",
            "_weights",
            "_winner_mode",
            "_compiled",
            "_next_actions",
            "_none_truncated",
            "_lost",
            "_cell_geometry",
            "_spare_activity",
            "_delta",
            "_entropy",
            "_spare_entropy",
            "_stats",
            "_stat_sums",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy"], []

    def set_parameters(
        self,
        load_path_or_dict: str | dict[str, Any],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        """Load parameters like SB3 does, but say clearly when the place-cell grid does not match."""
        params = load_path_or_dict
        if not isinstance(params, dict):
            from stable_baselines3.common.save_util import load_from_zip_file

            _, params, _ = load_from_zip_file(load_path_or_dict, device=device)
        state = params.get("policy", {}) if isinstance(params, dict) else {}
        mine = self.policy.state_dict()
        for name in ("critic_weights", "actor_weights"):
            if name in state and tuple(state[name].shape) != tuple(mine[name].shape):
                raise ValueError(
                    f"the loaded {name} have shape {tuple(state[name].shape)} but this model's place-cell grid "
                    f"{self.policy.grid} needs {tuple(mine[name].shape)}; build the model with the loaded model's "
                    f"grid (policy_kwargs=dict(grid=...)) or use FosterAC.load()"
                )
        super().set_parameters(params, exact_match=exact_match, device=device)

    # ---------------------------------------------------------------- learning
    def learn(
        self: SelfFosterAC,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int | None = 100,
        tb_log_name: str = "FosterAC",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfFosterAC:
        """
        Return a trained model.

        :param total_timesteps: the total number of env steps to train on (summed over envs).
        :param callback: callback(s) called at every step with the state of the algorithm.
        :param log_interval: dump the logs every this many finished episodes (None: never).
        :param tb_log_name: the name of the run for TensorBoard logging.
        :param reset_num_timesteps: whether or not to reset the current timestep number (used in logging).
        :param progress_bar: display a progress bar using tqdm and rich.
        :return: the trained model.
        """
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        callback.on_training_start(locals(), globals())
        assert self.env is not None and self._last_obs is not None
        self._weights = self.policy.numpy_weights()
        self._winner_mode = self.policy.place_cells.mode == "winner"
        self._activity = self._place_cell_activity(self._last_obs)
        self._compiled = self._winner_mode and self.compiled_step and winner_step.AVAILABLE
        self._lost = np.zeros(len(self._activity), dtype=bool)
        if self._compiled:  # buffers, and the first action: later ones come out of each compiled step
            n_envs = len(self._activity)
            self._cell_geometry = winner_step.cell_geometry(self.policy.place_cells)
            self._spare_activity, self._delta = np.empty_like(self._activity), np.empty(n_envs)
            self._none_truncated = np.zeros(n_envs, dtype=bool)
            # The uniform numbers the last compiled step drew for the action it did not get to
            # take; using them keeps learn(a) + learn(b) the same run as learn(a + b).
            pending = self._pending_uniforms
            uniforms = pending if pending is not None and len(pending) == n_envs else self._rng.random(n_envs)
            self._next_actions, self._entropy = winner_step.first_actions(
                self._weights[1], self._activity, self.beta, uniforms
            )
            self._pending_uniforms, self._spare_entropy = uniforms, np.empty(n_envs)
        episodes_at_dump = self._episode_num
        callback.on_rollout_start()
        while self.num_timesteps < total_timesteps:
            self._update_current_progress_remaining(self.num_timesteps, total_timesteps)
            if not self.train_step(callback):
                break
            if log_interval is not None and self._episode_num - episodes_at_dump >= log_interval:
                self.dump_logs()
                episodes_at_dump = self._episode_num
        self._fold_stats()
        callback.on_rollout_end()
        callback.on_training_end()
        return self

    def train_step(self, callback: BaseCallback) -> bool:
        """One step of Table 1 in every env: act, observe, and update critic and actor.

        In winner mode this runs :func:`sb3_mac.foster_ac.winner_step.winner_step` (the
        same step as one compiled call); otherwise, or without numba, the numpy functions
        of :mod:`sb3_mac.foster_ac.equations`, as written here.

        :param callback: called after the update (``on_step``).
        :return: False if a callback asked to stop training.
        """
        if self._compiled:
            return self._compiled_train_step(callback)
        assert self.env is not None
        activity = self._activity  # Eq. 1 at p_t, computed when p_t was observed
        critic_now = self._critic(activity)  # Eq. 2
        probabilities = action_probabilities(self._actor_activations(activity), self.beta)  # Eq. 5, 6
        actions = sample_action(probabilities, self._rng.random(len(critic_now)))

        new_obs, rewards, dones, infos = self.env.step(actions)
        self.num_timesteps += self.env.num_envs

        next_activity = self._place_cell_activity(new_obs)  # Eq. 1 at p_t+1
        critic_next = self._critic(next_activity)  # Eq. 2 at p_t+1, before the update
        terminated = dones
        if dones.any():
            terminated, final_obs, truncated = self._end_episodes(dones, infos, new_obs)
            if truncated is not None:  # bootstrap from the true final observation, not the reset one
                critic_next[truncated] = self._critic(self._place_cell_activity(final_obs[truncated]))
        delta = td_error(rewards, self.gamma, critic_next, critic_now, terminated)  # Eq. 3
        if not math.isfinite(np.add.reduce(delta)):
            raise self._divergence_error(delta)
        lost = self._landmark_lost(infos)
        self._update(activity, actions, delta, lost)  # Eq. 4, Eq. 7 and the lost-landmark rule

        self._activity = next_activity
        self._last_obs = new_obs
        self._last_episode_starts = dones
        self._stats.append((delta, critic_now, probabilities, int(lost.sum())))
        if len(self._stats) >= 1024:  # bounded memory, also when logs are never dumped
            self._fold_stats()

        callback.update_locals(locals())
        return callback.on_step()

    def _compiled_train_step(self, callback: BaseCallback) -> bool:
        """:meth:`train_step` in winner mode, as one compiled call after the env step."""
        assert self.env is not None
        actions = self._next_actions  # chosen by the previous compiled step (Eq. 5, 6, roulette wheel)
        new_obs, rewards, dones, infos = self.env.step(actions)
        self.num_timesteps += len(actions)

        terminated, final_obs, truncated = dones, new_obs, None
        if dones.any():
            terminated, final_obs, truncated = self._end_episodes(dones, infos, new_obs)
        if truncated is None:
            truncated = self._none_truncated
        lost = self._landmark_lost(infos)
        self._compiled_update(actions, rewards, new_obs, final_obs, truncated, terminated, lost)

        self._last_obs = new_obs
        self._last_episode_starts = dones
        callback.update_locals(locals())
        return callback.on_step()

    def _compiled_update(
        self,
        actions: np.ndarray,
        rewards: np.ndarray,
        new_obs: np.ndarray,
        final_obs: np.ndarray,
        truncated: np.ndarray,
        terminated: np.ndarray,
        lost: np.ndarray,
    ) -> None:
        """Eq. 1-7 and the lost-landmark rule for this step, and the next actions, in one compiled call."""
        progress = self._current_progress_remaining
        w, z = self._weights
        # Double buffers for the cells (p_t in, p_t+1 out); the actions are a new array each step.
        next_activity, self._spare_activity = self._spare_activity, self._activity
        self._next_actions = np.empty(len(actions), dtype=np.int64)
        next_entropy, self._spare_entropy = self._spare_entropy, self._entropy
        self._pending_uniforms = self._rng.random(len(actions))  # the next step's roulette wheel
        code = winner_step.winner_step(
            w, z, self._activity, actions, rewards, new_obs, final_obs, truncated, terminated, lost,
            self.gamma, self.critic_lr_schedule(progress), self.lr_schedule(progress), self.lost_penalty, self.beta,
            self._pending_uniforms, self._cell_geometry, self._entropy, next_activity, self._next_actions,
            next_entropy, self._delta, self._stat_sums,
        )  # fmt: skip
        if code == winner_step.NON_FINITE_OBSERVATION:
            raise ValueError(f"observations must be finite, got {final_obs.tolist()} (after {new_obs.tolist()})")
        if code == winner_step.NON_FINITE_TD_ERROR:
            raise self._divergence_error(self._delta)
        self._activity, self._entropy = next_activity, next_entropy

    def _landmark_lost(self, infos: list[dict[str, Any]]) -> np.ndarray:
        """Whether each env's action was not executed (``info["landmark_lost"]``), in a reused bool buffer."""
        lost = self._lost
        lost[:] = False
        for i, info in enumerate(infos):
            if info.get("landmark_lost", False):
                lost[i] = True
        return lost

    def _divergence_error(self, delta: np.ndarray) -> ValueError:
        return ValueError(
            f"FosterAC diverged at step {self.num_timesteps}: the TD error is {delta.tolist()}. Lower "
            f"learning_rate ({self.learning_rate}) or critic_learning_rate ({self.critic_learning_rate}), "
            f"or use winner mode or a smaller sigma (policy_kwargs={self.policy_kwargs})"
        )

    # The place-cell activity f(p) is the winning cell's index per env in winner mode (a
    # one-hot f, Table 1), and the firing rates (n_envs, n_cells) in population mode (Eq. 1).
    def _place_cell_activity(self, observations: np.ndarray) -> np.ndarray:
        cells = self.policy.place_cells
        return cells.winner(cells.checked(observations)) if self._winner_mode else cells(observations)

    def _critic(self, activity: np.ndarray) -> np.ndarray:
        w = self._weights[0]
        return critic_winner(w, activity) if self._winner_mode else critic(w, activity)

    def _actor_activations(self, activity: np.ndarray) -> np.ndarray:
        z = self._weights[1]
        return actor_activations_winner(z, activity) if self._winner_mode else actor_activations(z, activity)

    def _end_episodes(
        self, dones: np.ndarray, infos: list[dict[str, Any]], new_obs: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Count the finished episodes and tell termination from truncation.

        :return: ``terminated`` (C(p_t+1) = 0 there), the observations to bootstrap from
            (``new_obs`` with each truncated env's row replaced by its true final observation,
            ``infos[i]["terminal_observation"]``), and ``truncated`` (None if no env was).
        """
        done_envs = np.flatnonzero(dones).tolist()
        self._episode_num += len(done_envs)
        self._update_info_buffer([infos[i] for i in done_envs], dones[done_envs])
        truncated_envs = [i for i in done_envs if infos[i].get("TimeLimit.truncated", False)]
        if not truncated_envs:
            return dones, new_obs, None
        terminated, truncated, final_obs = dones.copy(), np.zeros_like(dones), new_obs.copy()
        for i in truncated_envs:
            terminated[i], truncated[i] = False, True
            final_obs[i] = infos[i]["terminal_observation"]
        return terminated, final_obs, truncated

    def _update(self, activity: np.ndarray, actions: np.ndarray, delta: np.ndarray, lost: np.ndarray) -> None:
        """Eq. 4 and Eq. 7 at the learning rates of the current progress, then the lost-landmark rule."""
        w, z = self._weights
        progress = self._current_progress_remaining
        critic_lr, actor_lr = self.critic_lr_schedule(progress), self.lr_schedule(progress)
        if self._winner_mode:
            critic_update_winner(w, critic_lr, delta, activity)  # Eq. 4
            actor_update_winner(z, actor_lr, delta, activity, actions)  # Eq. 7
            if lost.any():  # the lost-landmark rule: z_j -= lost_penalty at the active cell
                np.subtract.at(z, (actions[lost], activity[lost]), self.lost_penalty)
        else:
            critic_update(w, critic_lr, delta, activity)  # Eq. 4
            actor_update(z, actor_lr, delta, activity, np.eye(len(z))[actions])  # Eq. 7, g_j(t) one-hot
            if lost.any():  # the lost-landmark rule: z_j -= lost_penalty * f(p)
                np.subtract.at(z, actions[lost], self.lost_penalty * activity[lost])

    # ----------------------------------------------------------------- logging
    def _reset_stats(self) -> None:
        # One (delta, C(p), P, number of lost actions) per step, folded every 1024 steps into
        # the sums of (env steps, |delta|, C(p), entropy of P, lost actions) since the last dump.
        self._stats: list[tuple[np.ndarray, np.ndarray, np.ndarray, int]] = []
        self._stat_sums = np.zeros(5)

    def _fold_stats(self) -> None:
        if not self._stats:
            return
        deltas, values, probabilities, lost = zip(*self._stats)
        p = np.concatenate(probabilities).astype(np.float64)
        entropy = -(p * np.log(np.maximum(p, 1e-300))).sum()
        self._stat_sums += (
            len(p),
            np.abs(np.concatenate(deltas)).sum(),
            np.concatenate(values).sum(),
            entropy,
            sum(lost),
        )
        self._stats = []

    def dump_logs(self) -> None:
        """Write the rollout, time and train statistics since the last dump, and the value/policy maps."""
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
        self._fold_stats()
        steps, abs_delta, value, entropy, lost = self._stat_sums
        if steps > 0:
            self.logger.record("train/td_error", float(abs_delta / steps))
            self.logger.record("train/critic_value", float(value / steps))
            self.logger.record("train/entropy", float(entropy / steps))
            self.logger.record("train/lost_actions", float(lost / steps))
        self.logger.record("train/learning_rate", self.lr_schedule(self._current_progress_remaining))
        self.logger.record("train/critic_learning_rate", self.critic_lr_schedule(self._current_progress_remaining))
        if is_grid_env(self.env) and any(
            isinstance(fmt, TensorBoardOutputFormat) for fmt in self.logger.output_formats
        ):
            image = throttled_policy_map_image(self, self.env, f"FosterAC after {self.num_timesteps:,} env steps")
            if image is not None:  # at most 10% of the time goes into drawing it
                self.logger.record(
                    "train/value_and_policy", Image(image, "HWC"), exclude=("stdout", "log", "json", "csv")
                )
        self.logger.dump(step=self.num_timesteps)
        self._reset_stats()
