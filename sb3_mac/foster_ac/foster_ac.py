"""FosterAC: the online actor-critic of Muse & Wermter (2009), Table 1, after Foster et al. (2000)."""

from __future__ import annotations

import io
import math
import numbers
import pathlib
import pickle
import struct
import sys
import time
import warnings
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Image, TensorBoardOutputFormat
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, safe_mean
from stable_baselines3.common.vec_env import VecEnv

from sb3_mac.drawing_clock import drawing
from sb3_mac.foster_ac import population_step, winner_step
from sb3_mac.foster_ac.equations import (
    PAPER_BETA,
    actor_update,
    critic,
    critic_update,
    normalised_lms,
    td_error,
)
from sb3_mac.foster_ac.policies import PlaceCellPolicy
from sb3_mac.foster_ac.winner_step import (
    STAT_ABS_TD_ERROR,
    STAT_CRITIC,
    STAT_ENTROPY,
    STAT_LOST,
    STAT_PLANNED,
    STAT_STEPS,
)
from sb3_mac.tabular import updates as tabular_updates
from sb3_mac.tabular.model import TransitionModel
from sb3_mac.tabular.states import env_grid

#: How many steps' roulette-wheel uniforms are drawn at once (one generator call instead of one per step).
_UNIFORM_BLOCK = 256

SelfFosterAC = TypeVar("SelfFosterAC", bound="FosterAC")


@dataclass
class LearnState:
    """What ``FosterAC.learn()`` keeps from one step to the next; built by each ``learn()``, never saved.

    The weights and ``beta`` are numpy views of the policy's tensors (the policy owns them);
    the random generator of the roulette wheel is the model's own, and is saved with it.

    :param winner: whether the place cells run in winner mode (the compiled step) or population mode.
    :param w: the critic weights, a view of ``policy.critic_weights``, ``(n_cells,)``.
    :param z: the actor weights, a view of ``policy.actor_weights``, ``(n_actions, n_cells)``.
    :param beta: a view of ``policy.softmax_beta``, ``(1,)``.
    :param table: the place-cell geometry as the compiled step reads it (``PlaceCellGeometry.table``).
    :param activity: ``f(p_t)``: the winning cell of each env, ``(n_envs,)`` int64, in winner mode;
        the firing rates, ``(n_envs, n_cells)``, in population mode.
    :param spare_activity: the second buffer of ``activity``, into which each step writes ``f(p_t+1)``.
    :param eligibility: population mode's buffer of each env's normalised LMS eligibility ``x``, ``(n_envs, n_cells)``
        (winner mode: empty).
    :param lost: a reused buffer: whether each env's action was not executed.
    :param none_truncated: ``(n_envs,)`` all False, for the steps where no episode was truncated.
    :param stats: the running sums since the last ``dump_logs`` (``winner_step.STAT_*``).
    :param traces: the eligibility traces, empty at the start of each ``learn()``; ``()`` for ``trace_decay = 0``.
        Winner mode: the compiled step's lists of recent visits (:func:`~sb3_mac.foster_ac.winner_step.new_traces`).
        Population mode: the dense traces of the critic ``(n_envs, n_cells)`` and the actor
        ``(n_envs, n_actions, n_cells)``.
    :param rates: ``(eta_c, eta_a)``, checked once, when both schedules are constant; None when either varies
        (then every step evaluates and checks them).
    :param total_timesteps: where this ``learn()`` stops, so that the roulette wheel's uniforms are drawn
        in blocks that never reach past it.
    :param uniforms: the current block of uniforms, ``(rows, n_envs)``; ``next_row`` is the next unused row.
        A block is the same stream of numbers as one draw per step, so the block size changes no result.
    """

    winner: bool
    w: np.ndarray
    z: np.ndarray
    beta: np.ndarray
    table: np.ndarray
    activity: np.ndarray
    spare_activity: np.ndarray
    eligibility: np.ndarray
    lost: np.ndarray
    none_truncated: np.ndarray
    stats: np.ndarray
    traces: tuple[np.ndarray, ...] = ()
    rates: tuple[float, float] | None = None
    total_timesteps: int = 0
    uniforms: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    next_row: int = 0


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

    Beyond the paper, as options whose defaults are the paper's:

    - **Population mode** (``policy_kwargs=dict(mode="population", sigma=...)``, Foster et al.'s
      graded place cells) uses normalised LMS
      (:func:`~sb3_mac.foster_ac.equations.normalised_lms`): ``f / sum_i f_i^2`` in place of ``f`` in
      Eq. 4 and 7 and the lost-landmark rule, so each update moves ``C(p)`` by ``eta_c delta`` and
      ``a_j(p)`` by ``eta_a delta`` as in winner mode, whatever the grid and the width. ``sigma`` is in
      node spacings, so a width tuned on one grid means the same on another.
    - **Eligibility traces** (``trace_decay`` lambda > 0): actor-critic with traces (Sutton & Barto,
      2nd ed., section 13.5, with the paper's actor rule, Eq. 7, as the actor's eligibility and no
      ``gamma^t`` factor). The traces are replacing traces
      (:func:`~sb3_mac.foster_ac.equations.critic_trace`, :func:`~sb3_mac.foster_ac.equations.actor_trace`):
      with a one-hot ``f``, a visit sets its cell's trace to 1 (clearing the other actions' at that cell),
      as is usual for a one-hot state (an accumulating trace grows past 1 on a cell the agent keeps
      revisiting, which a random early policy does). Each env has its own traces; they are emptied when
      its episode ends and at the start of each ``learn()``. Winner mode keeps each env's recent visits
      while ``(gamma lambda)^a >= 1e-8`` (:data:`~sb3_mac.foster_ac.winner_step.TRACE_CUTOFF`), population
      mode dense traces over every cell. ``trace_decay = 0`` is the paper's TD(0), run as before.

    - **Planning** (``planning_steps`` n > 0; Dyna, Sutton 1990; Sutton & Barto, 2nd ed., section 8.2): after each
      real step, ``n`` more TD(0) updates of critic and actor (Eq. 3, 4 and 7; no lost-landmark rule) per env, of
      state-actions drawn as Dyna-Q draws them from a model of the transitions seen
      (:class:`~sb3_mac.tabular.model.TransitionModel`, saved with the policy as ``policy.transition_model``). A
      state of the model is the nearest place cell of an observation (the env's node where the cells are the env's
      grid, the default); a planning update reads ``f`` at the cells' centres (one-hot in winner mode, the graded
      firing in population mode). The draws come from a generator of their own, so the actions of a run with
      planning are drawn as without it. ``planning_steps = 0`` (the default) is the paper's learner, unchanged.
      Winner mode plans in the compiled :func:`~sb3_mac.foster_ac.winner_step.plan`, population mode by the
      plain equations; ``1 + n`` updates per env step (:attr:`updates_per_step`). Replayed actor updates add up
      while the critic is still wrong: in winner mode at the paper's ``eta_a = 0.5``, ten planning updates per step
      drive the actor past what later TD errors undo (CameraGrid 9x7 unsolved in 6,000 steps, against 1,750
      without), while at ``learning_rate = 0.05`` it solves in fewer steps than without planning
      (``tests/test_foster_ac_planning.py``); population mode's normalised LMS keeps the paper's rates usable.

    **Choosing gamma and lambda for a grid.** What the actor learns at distance ``d`` from the goal is scaled
    by ``gamma^d``: with the paper's ``gamma = 0.7`` that is ``0.7^10 = 0.03`` ten moves out, but ``0.7^50 =
    2e-8`` across 64x48, where the actor then learns almost nothing far from the goal. Keep ``gamma^d_max``
    above about 0.002 for the longest path ``d_max`` (about ``nx + ny`` moves): ``gamma = 0.7`` up to about
    10x10 (``0.7^18 = 0.002``), ``0.9`` up to 33x25 (``0.9^58 = 0.002``), ``0.95`` up to 64x48 (``0.95^110 =
    0.004``) and ``0.98`` beyond. Traces pay where the value has far to travel: in winner mode with ``gamma =
    0.9`` on 20x20, ``trace_decay = 0.8`` (``gamma lambda = 0.72``) solves in about half the steps of TD(0);
    with ``gamma = 0.7`` the signal, not its travel, is what limits, and traces do not help. Population mode
    already spreads each update over the neighbouring cells and is run with ``trace_decay = 0``.

    **Choosing sigma for a task.** Population cells generalise over about ``sigma`` spacings, so the best action
    should not change within that width. On ``CameraGrid-v0`` it changes only across the goal's row and column,
    and ``sigma = 1.6`` on both axes works. On ``NavigationGrid-v0`` (Table 2) the tilt changes only at the
    centre pan column, where forward is the one right action and beside which it is wrong, while the best action
    does not depend on the tilt at all: its cells are narrow in pan and wide in tilt, ``sigma = (0.4, 4.0)``.
    With ``1.6`` on both axes the greedy policy went forward beside the centre column, away from it, and
    64x48 stayed unsolved; its paths, all down that column, are up to ``nx / 2 + ny`` moves (79 on 64x48), and
    ``gamma = 0.98`` learned them in fewer steps than 0.95. The shipped ``zoo_configs/foster_ac.yml``
    (population; camera ``sigma = 1.6``, ``gamma = 0.95``; navigation ``sigma = (0.4, 4.0)``, ``gamma =
    0.98``) is meant to run unchanged on any grid; ``scripts/scaling_check.py`` measures its steps-to-solve
    from 3x3 to 64x48.

    The weights and ``beta`` live in a :class:`~sb3_mac.foster_ac.policies.PlaceCellPolicy`
    as torch tensors (so save/load work as in SB3); the per-step update runs on numpy views
    of them. In winner mode each step is :func:`~sb3_mac.foster_ac.winner_step.act` and
    :func:`~sb3_mac.foster_ac.winner_step.learn`, compiled by numba when it is installed
    (the same Python functions otherwise); in population mode,
    :func:`~sb3_mac.foster_ac.population_step.act` and :func:`~sb3_mac.foster_ac.population_step.learn`, compiled
    alike and held to the dense equations of :mod:`sb3_mac.foster_ac.equations` to rounding
    (:mod:`sb3_mac.foster_ac.dense_step`). Everything runs on the CPU.

    Callbacks: every step picks its action first, then steps the envs, updates the weights
    and calls ``on_step``, in both modes; ``locals`` hold the same names either way
    (``actions``, ``new_obs``, ``rewards``, ``dones``, ``infos``, ``terminated``, ``truncated``,
    ``final_obs``, ``lost``, ``delta``), and a callback that edits the weights or ``beta`` in
    ``on_step`` changes the very next action.

    Training stops with a ValueError if an observation is not finite or lies outside the
    observation box, if a learning rate (or a schedule's value) is not finite and > 0, or if
    a TD error or a weight would become non-finite; the weights are then those of the last good step.

    :param policy: the policy model to use; ``"PlaceCellPolicy"``.
    :param env: the environment to learn from (a Box observation space with finite
        bounds and a Discrete action space); a registered env id works too.
    :param learning_rate: the actor's learning rate ``eta_a`` (Eq. 7); a float or a
        schedule of the remaining progress (from 1 to 0).
    :param critic_learning_rate: the critic's learning rate ``eta_c`` (Eq. 4); a float or a schedule.
    :param gamma: the discount factor (the paper uses 0.6, 0.7 and 0.9; see above for large grids).
    :param trace_decay: lambda, the decay of the eligibility traces of critic and actor, in ``[0, 1]``;
        0 (the default) is the paper's TD(0).
    :param beta: the softmax inverse temperature of Eq. 6 (the paper's 2); handed to the
        policy when the model is set up, and the policy owns it from then on (it is saved with
        the weights; ``model.beta`` reads and sets ``model.policy.beta``).
    :param lost_penalty: how much a not-executed action's weight is lowered (the paper's 0.1).
    :param planning_steps: Dyna-style planning updates per env step and env (see above); 0, the default, is the
        paper's learner.
    :param stats_window_size: window size for the rollout logging (episodes).
    :param tensorboard_log: the log location for TensorBoard (if None, no logging).
    :param policy_kwargs: ``grid``, ``sigma`` (in node spacings) and ``mode`` of the place cells (see
        :class:`~sb3_mac.place_cells.PlaceCells`). ``grid`` defaults to the env's ``grid``
        attribute when the env has one, else 10 cells per observation dimension.
    :param verbose: 0 no output, 1 info messages, 2 debug messages.
    :param seed: seed for the pseudo random generators.
    :param device: accepted for SB3's signature; the learner always runs on the CPU.
    :param _init_setup_model: whether or not to build the network at the creation of the instance.
    """

    policy_aliases: ClassVar[dict[str, type[PlaceCellPolicy]]] = {"PlaceCellPolicy": PlaceCellPolicy}
    policy: PlaceCellPolicy

    def __init__(
        self,
        policy: str | type[PlaceCellPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 0.5,
        critic_learning_rate: float | Schedule = 0.5,
        gamma: float = 0.7,
        trace_decay: float = 0.0,
        beta: float = PAPER_BETA,
        lost_penalty: float = 0.1,
        planning_steps: int = 0,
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
        if policy_kwargs is not None and "beta" in policy_kwargs:
            raise ValueError(
                f"beta is a FosterAC argument (FosterAC(..., beta={policy_kwargs['beta']!r})), not a policy_kwargs key"
            )
        # Checked here, not in _setup_model: load() may pass rates of 0 that are never trained with (the zoo's enjoy
        # loads with custom_objects={"learning_rate": 0.0}); learn() checks every rate it uses anyway.
        learning_rate = _checked_rate("learning_rate", learning_rate)
        critic_learning_rate = _checked_rate("critic_learning_rate", critic_learning_rate)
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
        if not _is_place_cell_policy(self.policy_class):
            raise ValueError(f"FosterAC needs a PlaceCellPolicy (or a subclass of it), got {self.policy_class!r}")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma}")
        if not lost_penalty >= 0.0:
            raise ValueError(f"lost_penalty must be >= 0, got {lost_penalty}")
        if isinstance(trace_decay, bool) or not isinstance(trace_decay, numbers.Real) or not 0.0 <= trace_decay <= 1.0:
            raise ValueError(f"trace_decay (lambda) must be a number in [0, 1], got {trace_decay!r}")
        self.trace_decay = float(trace_decay)
        if isinstance(planning_steps, bool) or not isinstance(planning_steps, numbers.Integral) or planning_steps < 0:
            raise ValueError(f"planning_steps must be an integer >= 0, got {planning_steps!r}")
        self.planning_steps = int(planning_steps)
        self.critic_learning_rate = critic_learning_rate
        self.gamma = float(gamma)
        self.lost_penalty = float(lost_penalty)
        #: The ``grid`` attribute of the env the model was built for (None if it had none); saved, so that
        #: ``load(path, env=...)`` and ``set_env`` refuse an env with another grid.
        self.env_grid = env_grid(self.env)
        self._learn_state: LearnState | None = None
        if _init_setup_model:
            self._setup_model()
            self.policy.beta = beta

    @property
    def updates_per_step(self) -> int:
        """Critic-and-actor updates per env step: the real one and ``planning_steps`` planned ones."""
        return 1 + self.planning_steps

    @property
    def beta(self) -> float:
        """The softmax inverse temperature of Eq. 6: the policy's ``policy.beta``, read and set here."""
        return self.policy.beta

    @beta.setter
    def beta(self, value: float) -> None:
        self.policy.beta = value

    # ------------------------------------------------------------------ set-up
    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.critic_lr_schedule = FloatSchedule(self.critic_learning_rate)
        self.set_random_seed(self.seed)
        self._rng = np.random.default_rng(self.seed)
        policy_kwargs = dict(self.policy_kwargs)
        if "grid" not in policy_kwargs:
            policy_kwargs["grid"] = self._default_grid()
        self.policy_kwargs = policy_kwargs  # saved with the model, so load() rebuilds the same cells
        self.policy = self.policy_class(self.observation_space, self.action_space, self.lr_schedule, **policy_kwargs)
        self.policy = self.policy.to(self.device)
        _add_transition_model(self.policy, self.planning_steps)
        # The planning's draws, from a stream of their own: the roulette wheel's numbers are those of the paper's run.
        self._planning_rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(1)[0])
        if self.policy.mode == "winner":
            winner_step.trace_length(self.gamma * self.trace_decay)  # a clear error if the trace lists cannot hold it
        self._check_env_grid(self.env)
        self._learn_state = None

    def _default_grid(self) -> tuple[int, ...]:
        """The env's ``grid`` attribute when it has a usable one, else 10 cells per dimension."""
        obs_dim = int(np.prod(self.observation_space.shape))
        grid = env_grid(self.env) or ()
        if len(grid) == obs_dim and all(g >= 2 for g in grid):
            return grid
        return (10,) * obs_dim

    def _check_env_grid(self, env: VecEnv | None) -> None:
        """Refuse an env whose ``grid`` differs from the one the model was built for (envs without one pass)."""
        reason = env_grid_mismatch(self.env_grid, env)
        if reason is not None:
            raise ValueError(f"this FosterAC model (place-cell grid {self.policy.grid}) {reason}")

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        """As SB3's ``set_env``, and the env must have the ``grid`` the model was built for (if it has one).

        Unlike SB3's on-policy algorithms, FosterAC keeps nothing per env between ``learn()`` calls (no rollout
        buffer; the learn-time state starts afresh with each ``learn()``), so the new env may have any number of
        envs: a unit trained on 8 grid envs fine-tunes on one robot env with ``model.set_env(robot_env)``.

        :param env: the environment for learning a policy.
        :param force_reset: force a ``reset()`` before training.
        """
        env = self._wrap_env(env, self.verbose)
        self._check_env_grid(env)
        self.n_envs = env.num_envs  # SB3's set_env insists on the old number; nothing here depends on it
        super().set_env(env, force_reset=force_reset)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_learn_state"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy"], []

    @classmethod
    def load(
        cls: type[SelfFosterAC],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs,
    ) -> SelfFosterAC:
        """As SB3's ``load``, after checking that ``path`` holds a readable FosterAC model (a clear ValueError if not).

        With ``env``, the env must have the ``grid`` the model was built for (if it has one).
        """
        _check_saved_model(path, custom_objects)
        return super().load(
            path,
            env=env,
            device=device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )

    def set_parameters(
        self,
        load_path_or_dict: str | dict[str, Any],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        """Load parameters like SB3 does, but say clearly when they do not fit this model (e.g. another grid)."""
        params = load_path_or_dict
        if not isinstance(params, dict):
            params = _read_zip(load_path_or_dict, device)[1]
        state = params.get("policy", {}) if isinstance(params, dict) else {}
        _check_policy_state(
            state, self.policy, "the loaded parameters", exact_match, "; build the model with the loaded model's "
            "grid (policy_kwargs=dict(grid=...)) or use FosterAC.load()"
        )  # fmt: skip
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
        self._learn_state = self._new_learn_state(self._last_obs, total_timesteps)
        episodes_at_dump = self._episode_num
        callback.on_rollout_start()
        while self.num_timesteps < total_timesteps:
            self._update_current_progress_remaining(self.num_timesteps, total_timesteps)
            if not self.train_step(callback):
                break
            if log_interval is not None and self._episode_num - episodes_at_dump >= log_interval:
                self.dump_logs()
                episodes_at_dump = self._episode_num
        callback.on_rollout_end()
        callback.on_training_end()
        return self

    def _new_learn_state(self, observations: np.ndarray, total_timesteps: int = 0) -> LearnState:
        """The state of a new ``learn()``: views of the weights, ``f(p_t)`` of the current observations, buffers."""
        cells = self.policy.place_cells
        winner = cells.mode == "winner"
        activity = cells.winner(observations) if winner else cells(observations)  # Eq. 1 at p_t
        w, z = self.policy.numpy_weights()
        n_envs = len(activity)
        previous = self._learn_state
        decay = self.gamma * self.trace_decay
        if self.trace_decay == 0.0:
            traces = ()  # TD(0): winner_step.learn and the plain equations, with no trace at all
        elif winner:
            traces = winner_step.new_traces(n_envs, decay)
        else:
            traces = (np.zeros((n_envs, cells.n_cells)), np.zeros((n_envs, *self.policy.actor_weights.shape)))
        return LearnState(
            winner=winner,
            w=w,
            z=z,
            beta=self.policy.softmax_beta.numpy(),
            table=cells.geometry.table,
            activity=activity,
            spare_activity=np.empty_like(activity),
            eligibility=np.empty((0, 0)) if winner else np.empty_like(activity),
            lost=np.zeros(n_envs, dtype=bool),
            none_truncated=np.zeros(n_envs, dtype=bool),
            stats=previous.stats if previous is not None else np.zeros(winner_step.N_STATS),
            traces=traces,
            rates=self._learning_rates() if self._constant_rates() else None,
            total_timesteps=total_timesteps,
        )

    def _constant_rates(self) -> bool:
        """Whether both learning-rate schedules are SB3 constants, so that one check holds for the whole ``learn()``."""
        schedules = (self.critic_lr_schedule, self.lr_schedule)
        return all(isinstance(s, FloatSchedule) and isinstance(s.value_schedule, ConstantSchedule) for s in schedules)

    def train_step(self, callback: BaseCallback) -> bool:
        """One step of Table 1 in every env: act, observe, update critic and actor, then ``callback.on_step()``.

        :param callback: called after the update (``on_step``), with this method's locals.
        :return: False if a callback asked to stop training.
        """
        state = self._learn_state
        assert self.env is not None and state is not None
        rates = state.rates or self._learning_rates()  # (eta_c, eta_a)
        actions = self._act(state)  # Eq. 5, Eq. 6 and the roulette wheel at p_t

        states = self.policy.place_cells.geometry.nearest_cells(self._last_obs) if self.planning_steps else None
        new_obs, rewards, dones, infos = self.env.step(actions)
        self.num_timesteps += self.env.num_envs

        terminated, final_obs, truncated = self._end_episodes(dones, infos, new_obs, state.none_truncated)
        lost = self._landmark_lost(infos, state.lost)
        delta = self._update(state, actions, rewards, new_obs, final_obs, truncated, terminated, lost, *rates)
        if self.planning_steps:
            self._plan(state, states, actions, rewards, final_obs, terminated, *rates)

        self._last_obs = new_obs
        self._last_episode_starts = dones
        callback.update_locals(locals())
        return callback.on_step()

    def _learning_rates(self) -> tuple[float, float]:
        """``(eta_c, eta_a)`` at the current progress, or a ValueError if either is not finite and > 0."""
        progress = self._current_progress_remaining
        try:
            critic_lr, actor_lr = self.critic_lr_schedule(progress), self.lr_schedule(progress)
        except (TypeError, ValueError) as error:
            raise ValueError(f"a learning-rate schedule gave no number at progress {progress}: {error}") from error
        if 0.0 < critic_lr < math.inf and 0.0 < actor_lr < math.inf:  # also False for NaN
            return critic_lr, actor_lr
        name, rate = ("learning_rate", actor_lr) if 0.0 < critic_lr < math.inf else ("critic_learning_rate", critic_lr)
        raise ValueError(
            f"{name} ({getattr(self, name)!r}) gave {rate!r} at progress_remaining={progress} "
            f"(step {self.num_timesteps}); a learning rate must be finite and > 0"
        )

    def _act(self, state: LearnState) -> np.ndarray:
        """Eq. 5, Eq. 6 and the roulette wheel at ``p_t``: each env's action, ``(n_envs,)`` int."""
        uniforms = self._uniforms(state)
        actions = np.empty(len(uniforms), dtype=np.int64)
        if state.winner:
            winner_step.act(state.z, state.activity, state.beta, uniforms, actions, state.stats)
        else:
            population_step.act(state.z, state.activity, state.beta, uniforms, actions, state.stats)
        return actions

    def _uniforms(self, state: LearnState) -> np.ndarray:
        """This step's roulette-wheel numbers, one per env, from blocks of the model's generator.

        A block holds at most the steps left in this ``learn()``, so the generator ends where one
        draw per step would leave it (unless a callback stops training early).
        """
        if state.next_row >= len(state.uniforms):
            n_envs = len(state.activity)
            steps_left = -(-(state.total_timesteps - self.num_timesteps) // n_envs)
            state.uniforms, state.next_row = self._rng.random((min(_UNIFORM_BLOCK, max(steps_left, 1)), n_envs)), 0
        state.next_row += 1
        return state.uniforms[state.next_row - 1]

    def _update(
        self,
        state: LearnState,
        actions: np.ndarray,
        rewards: np.ndarray,
        new_obs: np.ndarray,
        final_obs: np.ndarray,
        truncated: np.ndarray,
        terminated: np.ndarray,
        lost: np.ndarray,
        critic_lr: float,
        actor_lr: float,
    ) -> np.ndarray:
        """Eq. 1-4 and 7 and the lost-landmark rule after the env step; the TD errors, ``(n_envs,)``."""
        delta = np.empty(len(actions))
        if state.winner:
            step = winner_step.learn_with_traces if state.traces else winner_step.learn
            code = step(
                state.w, state.z, state.activity, actions, rewards, new_obs, final_obs, truncated, terminated, lost,
                self.gamma, critic_lr, actor_lr, self.lost_penalty, state.table, state.spare_activity, delta,
                state.stats, *state.traces,
            )  # fmt: skip
            if code != winner_step.OK:
                raise self._step_error(code, delta, new_obs, final_obs[truncated])
            state.activity, state.spare_activity = state.spare_activity, state.activity
            return delta
        cells = self.policy.place_cells
        if state.traces:
            step, traces = population_step.learn_with_traces, (self.gamma * self.trace_decay, *state.traces)
        else:
            step, traces = population_step.learn, ()
        code = step(
            state.w, state.z, state.activity, actions, rewards, new_obs, final_obs, truncated, terminated, lost,
            self.gamma, critic_lr, actor_lr, self.lost_penalty, cells.centres, cells.sigma, state.table,
            state.spare_activity, state.eligibility, delta, state.stats, *traces,
        )  # fmt: skip
        if code != winner_step.OK:
            raise self._step_error(code, delta, new_obs, final_obs[truncated])
        state.activity, state.spare_activity = state.spare_activity, state.activity
        return delta

    def _plan(
        self,
        state: LearnState,
        states: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        final_obs: np.ndarray,
        terminated: np.ndarray,
        critic_lr: float,
        actor_lr: float,
    ) -> None:
        """Dyna-style planning after the real step: each env's transition into the model, then ``planning_steps``
        TD(0) updates of state-actions drawn from it (the compiled :func:`~sb3_mac.foster_ac.winner_step.plan` in
        winner mode, the plain equations in population mode)."""
        cells, model = self.policy.place_cells, self.policy.transition_model.arrays()
        next_states = cells.geometry.nearest_cells(final_obs)  # a truncated episode's true final observation
        uniforms = self._planning_rng.random((len(actions), 2 * self.planning_steps))
        for i in range(len(actions)):
            tabular_updates.record(
                *model, int(states[i]), int(actions[i]), float(rewards[i]), int(next_states[i]), bool(terminated[i]), 0
            )
            if state.winner:
                code = winner_step.plan(state.w, state.z, *model[1:], uniforms[i], self.gamma, critic_lr, actor_lr)
            else:
                code = self._plan_dense(state, model, uniforms[i], critic_lr, actor_lr)
            if code != winner_step.OK:
                raise self._step_error(code, np.full(1, np.nan))
        state.stats[STAT_PLANNED] += len(actions) * self.planning_steps

    def _plan_dense(
        self, state: LearnState, model: tuple[np.ndarray, ...], uniforms: np.ndarray, critic_lr: float, actor_lr: float
    ) -> int:
        """Population mode's planning updates by the plain equations: Eq. 1 at the cells' centres, Eq. 2-4 and 7."""
        _, reward, next_state, terminal, seen_states, n_seen, actions_of, n_actions_of = model
        cells, w, z = self.policy.place_cells, state.w, state.z
        for k in range(len(uniforms) // 2):
            s, a = tabular_updates.draw_planned(
                seen_states, n_seen, actions_of, n_actions_of, uniforms[2 * k], uniforms[2 * k + 1]
            )
            f_now, f_next = cells(cells.centres[[s]]), cells(cells.centres[[next_state[s, a]]])
            delta = td_error(reward[[s], a], self.gamma, critic(w, f_next), critic(w, f_now), terminal[[s], a])
            if not np.all(np.isfinite(delta)):
                return winner_step.NON_FINITE_TD_ERROR
            before = w.copy(), z.copy()
            x = normalised_lms(f_now)
            critic_update(w, critic_lr, delta, x)  # Eq. 4
            actor_update(z, actor_lr, delta, x, np.eye(len(z))[[a]])  # Eq. 7
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(z))):
                w[:], z[:] = before
                return winner_step.NON_FINITE_WEIGHT
        return winner_step.OK

    def _step_error(self, code: int, delta: np.ndarray, *observations: np.ndarray) -> ValueError:
        """The error for a step that :func:`~sb3_mac.foster_ac.winner_step.learn` (or population mode) refused."""
        if code == winner_step.BAD_OBSERVATION:
            for batch in observations:
                self.policy.place_cells.winner(batch)  # raises the error that names the observation and the box
            return ValueError(f"an observation was refused at step {self.num_timesteps}")  # pragma: no cover
        if code == winner_step.NON_FINITE_TD_ERROR:
            what = f"the TD error is {delta.tolist()}"
        else:
            what = f"this step's update (TD errors {delta.tolist()}) would make a critic or actor weight non-finite"
        return ValueError(
            f"FosterAC diverged at step {self.num_timesteps}: {what}; the weights are left as they were. Lower "
            f"learning_rate ({self.learning_rate}) or critic_learning_rate ({self.critic_learning_rate}), "
            f"(each update moves C(p) by critic_learning_rate * delta: rates above 1 overshoot; "
            f"policy_kwargs={self.policy_kwargs})"
        )

    @staticmethod
    def _landmark_lost(infos: list[dict[str, Any]], lost: np.ndarray) -> np.ndarray:
        """Whether each env's action was not executed (``info["landmark_lost"]``), in the reused buffer ``lost``."""
        lost[:] = False
        for i, info in enumerate(infos):
            if info.get("landmark_lost", False):
                lost[i] = True
        return lost

    def _end_episodes(
        self, dones: np.ndarray, infos: list[dict[str, Any]], new_obs: np.ndarray, none_truncated: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Count the finished episodes and tell termination from truncation.

        :return: ``terminated`` (C(p_t+1) = 0 there), the observations to bootstrap from
            (``new_obs`` with each truncated env's row replaced by its true final observation,
            ``infos[i]["terminal_observation"]``), and ``truncated`` (``none_truncated`` if no env was).
        """
        if not dones.any():
            return dones, new_obs, none_truncated
        done_envs = np.flatnonzero(dones).tolist()
        self._episode_num += len(done_envs)
        self._update_info_buffer([infos[i] for i in done_envs], dones[done_envs])
        truncated_envs = [i for i in done_envs if infos[i].get("TimeLimit.truncated", False)]
        if not truncated_envs:
            return dones, new_obs, none_truncated
        terminated, truncated, final_obs = dones.copy(), np.zeros_like(dones), new_obs.copy()
        for i in truncated_envs:
            terminated[i], truncated[i] = False, True
            final_obs[i] = infos[i]["terminal_observation"]
        return terminated, final_obs, truncated

    # ----------------------------------------------------------------- logging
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
        stats = self._learn_state.stats if self._learn_state is not None else np.zeros(winner_step.N_STATS)
        steps = stats[STAT_STEPS]
        if steps > 0:
            self.logger.record("train/abs_td_error", float(stats[STAT_ABS_TD_ERROR] / steps))
            self.logger.record("train/critic_value", float(stats[STAT_CRITIC] / steps))
            self.logger.record("train/entropy", float(stats[STAT_ENTROPY] / steps))
            self.logger.record("train/lost_actions", float(stats[STAT_LOST] / steps))
            if self.planning_steps:
                self.logger.record("train/planned_updates", float(stats[STAT_PLANNED] / steps))
        stats[:] = 0.0
        self.logger.record("train/learning_rate", self.lr_schedule(self._current_progress_remaining))
        self.logger.record("train/critic_learning_rate", self.critic_lr_schedule(self._current_progress_remaining))
        if any(isinstance(fmt, TensorBoardOutputFormat) for fmt in self.logger.output_formats):
            self._log_policy_map()
        self.logger.dump(step=self.num_timesteps)

    def _log_policy_map(self) -> None:
        """The value and policy map (:mod:`sb3_mac.plotting`) as the TensorBoard image ``train/value_and_policy``.

        Only on our grid envs, and drawn lazily: matplotlib is imported on the first TensorBoard dump. The time it
        takes is the model's drawing clock (:mod:`sb3_mac.drawing_clock`), not training time.
        """
        with drawing(self):
            from sb3_mac.plotting import is_grid_env, throttled_policy_map_image

            if not is_grid_env(self.env):
                return
            image = throttled_policy_map_image(self, self.env, f"FosterAC after {self.num_timesteps:,} env steps")
        if image is not None:  # at most 10% of the time goes into drawing it
            self.logger.record("train/value_and_policy", Image(image, "HWC"), exclude=("stdout", "log", "json", "csv"))


# ------------------------------------------------------------ checks of input
def _checked_rate(name: str, rate: Any) -> float | Schedule:
    """A learning rate as FosterAC keeps it: a schedule as it is, a number as a float; else a ValueError."""
    if callable(rate):
        return rate
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real):
        raise ValueError(
            f"{name} must be a number > 0 or a schedule (a callable of the remaining progress, 1 to 0), "
            f"got {rate!r} of type {type(rate).__name__}"
        )
    if not 0.0 < rate < math.inf:
        raise ValueError(f"{name} must be > 0 and finite (a float or a schedule), got {rate!r}")
    return float(rate)


def env_grid_mismatch(built_for: Sequence[int] | None, env: VecEnv | None) -> str | None:
    """Why a model built for an env with grid ``built_for`` cannot run on ``env``, or None if it can.

    The one grid rule of FosterAC models: the env's ``grid`` attribute must be the grid of the env the
    model was built for (saved as ``env_grid``). Envs without a grid, and models built without one, pass.
    ``load(path, env=...)``, ``set_env`` and ``python -m sb3_mac.enjoy`` all apply it.

    :param built_for: the saved ``env_grid`` of the model.
    :param env: the (vectorized) env it is asked to run on.
    :return: a sentence naming both grids, or None.
    """
    grid = env_grid(env)
    if grid is None or built_for is None or grid == tuple(built_for):
        return None
    built_for = tuple(int(g) for g in built_for)
    return (
        f"was built for an env with grid {built_for}, but the env has grid {grid}; use an env with grid "
        f"{built_for}, or train a new model for grid {grid}"
    )


def _is_place_cell_policy(policy_class: Any) -> bool:
    return isinstance(policy_class, type) and issubclass(policy_class, PlaceCellPolicy)


def _read_zip(path: Any, device: th.device | str, custom_objects: dict[str, Any] | None = None) -> tuple[Any, Any]:
    """``(data, params)`` of a saved model, or a ValueError saying the file could not be read."""
    position = path.tell() if hasattr(path, "tell") else None  # a file-like object is read twice
    try:
        data, params, _ = load_from_zip_file(path, device=device, custom_objects=custom_objects)
    except (RuntimeError, EOFError, KeyError, struct.error, pickle.UnpicklingError, zipfile.BadZipFile) as error:
        raise ValueError(
            f"{path} is not a readable saved model: {type(error).__name__}: {error} (a damaged file, or a "
            f"policy.pth that is not a saved state dict?)"
        ) from error
    finally:
        if position is not None:
            path.seek(position)
    return data, params


def _add_transition_model(policy: PlaceCellPolicy, planning_steps: int) -> None:
    """With planning, the model of the transitions seen, per place cell and action, as the policy's
    ``transition_model``: saved and loaded with its weights."""
    if planning_steps:
        policy.transition_model = TransitionModel(policy.place_cells.n_cells, int(policy.action_space.n))


def _check_saved_model(path: Any, custom_objects: dict[str, Any] | None) -> None:
    """A clear ValueError unless ``path`` holds a FosterAC model whose parameters fit its own policy."""
    data, params = _read_zip(path, "cpu", custom_objects)
    if not isinstance(data, dict) or "policy_class" not in data:
        raise ValueError(f"{path} has no readable 'data' entry: it is not a model saved by an SB3 algorithm's save()")
    if not _is_place_cell_policy(data["policy_class"]):
        name = getattr(data["policy_class"], "__qualname__", repr(data["policy_class"]))
        raise ValueError(
            f"{path} is not a FosterAC model: its policy is {name}, not a PlaceCellPolicy. Load it with the "
            f"algorithm that saved it (e.g. PPO.load for an ActorCriticPolicy)"
        )
    if "policy" not in (params or {}):
        raise ValueError(f"{path} has no policy.pth: the model's weights are missing")
    policy_kwargs = {k: v for k, v in data.get("policy_kwargs", {}).items() if k != "device"}
    policy = data["policy_class"](data["observation_space"], data["action_space"], None, **policy_kwargs)
    _add_transition_model(policy, data.get("planning_steps", 0))
    _check_policy_state(params["policy"], policy, f"{path}: policy.pth", exact_match=True)
    policy.load_state_dict(params["policy"])  # the place cells refuse a sigma saved in observation units


def _check_policy_state(
    state: Any, policy: PlaceCellPolicy, source: str, exact_match: bool, hint: str = " (a damaged file?)"
) -> None:
    """A clear ValueError unless the state dict ``state`` fits ``policy``: the same names and shapes."""
    expected = policy.state_dict()
    if not isinstance(state, dict):
        raise ValueError(f"{source} is a {type(state).__name__}, not a state dict of {sorted(expected)}")
    missing, unexpected = sorted(expected.keys() - state.keys()), sorted(state.keys() - expected.keys())
    if exact_match and (missing or unexpected):
        raise ValueError(
            f"{source} do not fit a PlaceCellPolicy: missing {missing}, unexpected {unexpected} (expected "
            f"{sorted(expected)}){hint}"
        )
    for name in (name for name in expected if name in state):
        shape, needed = tuple(getattr(state[name], "shape", ())), tuple(expected[name].shape)
        if shape != needed:
            raise ValueError(
                f"{source}: {name} have shape {shape} but this model's place-cell grid {policy.grid} with "
                f"{policy.action_space.n} actions needs {needed}{hint}"
            )
