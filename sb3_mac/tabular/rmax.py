"""``RMax``: an optimistic model-based learner after R-max (Brafman & Tennenholtz, 2002) on the node index."""

from __future__ import annotations

import warnings
from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import GymEnv

from sb3_mac.tabular import updates
from sb3_mac.tabular.base import (
    LearnState,
    TabularAlgorithm,
    Transitions,
    checked_integer,
    checked_number,
    shared_arguments,
)
from sb3_mac.tabular.policies import TabularPolicy

#: R-max's known-count threshold ``m``: a state-action is *known* once it has been tried this many times. One try
#: gives the outcome of a deterministic env exactly (ours are); a stochastic env needs more.
KNOWN_THRESHOLD = 1
#: The largest reward of one step, ``R_max``: 1, the goal reward of our grid envs.
R_MAX = 1.0


class RMax(TabularAlgorithm):
    """
    An optimistic model-based learner, R-max style: plan on the learned model, valuing what is unknown at the most
    any policy could get.

    - **The model**: per state-action, the tries, the mean reward and the next state and termination of its first
      ``m`` tries (:class:`~sb3_mac.tabular.model.TransitionModel`, frozen once known; a deterministic model, as
      our envs are).
    - **Known**: a state-action tried at least ``m = known_threshold`` times (:data:`KNOWN_THRESHOLD` = 1).
    - **Values**: an unknown state-action is worth ``v_max = R_max / (1 - gamma)`` (:data:`R_MAX` = 1, so 20 at
      ``gamma = 0.95``), the most any policy can get; a known one ``r(s, a) + gamma max_b Q(s', b)``, or ``r(s, a)``
      if it terminated the episode. The table starts at ``v_max`` everywhere.
    - **The cadence of planning**: value iteration on the learned model (Gauss-Seidel sweeps from the current
      table, :func:`~sb3_mac.tabular.updates.value_iteration`) after every env step at which a state-action became
      known (the model changes only then), until no value changes by more than ``vi_tolerance`` or after
      ``vi_max_sweeps`` sweeps (a ``RuntimeWarning`` then, counted in ``vi_unconverged``); and once at the start of
      each ``learn()``.
    - **Acting**: greedy on the table, ties broken at random; no epsilon (optimism explores). ``predict`` with
      ``deterministic=True`` takes the first action of largest value.

    With ``m = 1`` on a deterministic env, the greedy policy heads for the nearest (discounted) untried
    state-action until none can be reached, and then for the goal: every state-action reachable without passing
    the goal is tried (``tests/test_tabular.py`` bounds the steps it takes on 5x5). :attr:`updates_per_step` counts
    the known pairs backed up by every sweep.

    :param gamma: the discount factor in ``[0, 1)``.
    :param known_threshold: ``m``, the tries after which a state-action is known (:data:`KNOWN_THRESHOLD`).
    :param r_max: the largest reward of one step (:data:`R_MAX`); ``v_max = r_max / (1 - gamma)``. A larger reward
        seen while learning is refused: the values would not be optimistic.
    :param vi_tolerance: value iteration stops once no value changes by more than this.
    :param vi_max_sweeps: and after at most this many sweeps.

    The other parameters, and their defaults, are :class:`~sb3_mac.tabular.base.TabularAlgorithm`'s; it has no
    ``learning_rate``, ``initial_q`` or epsilon (its table is set by value iteration, and it acts greedily).
    """

    gamma_may_be_one: ClassVar[bool] = False
    _has_td_errors: ClassVar[bool] = False

    def __init__(
        self,
        policy: str | type[TabularPolicy],
        env: GymEnv | str | None,
        gamma: float = 0.95,
        known_threshold: int = KNOWN_THRESHOLD,
        r_max: float = R_MAX,
        vi_tolerance: float = 1e-6,
        vi_max_sweeps: int = 10_000,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        self.known_threshold = checked_integer("known_threshold", known_threshold, 1)
        self.r_max = checked_number("r_max", r_max, 0.0, float("inf"))
        self.vi_tolerance = checked_number("vi_tolerance", vi_tolerance, 0.0, float("inf"), low_open=True)
        self.vi_max_sweeps = checked_integer("vi_max_sweeps", vi_max_sweeps, 1)
        #: Value iterations run, their sweeps, and those stopped at ``vi_max_sweeps`` unconverged, over every
        #: ``learn()`` (saved).
        self.value_iterations, self.vi_sweeps, self.vi_unconverged = 0, 0, 0
        super().__init__(
            **shared_arguments(locals()), learning_rate=1.0, initial_q=0.0, exploration_initial_eps=0.0,
            exploration_final_eps=0.0, exploration_fraction=0.0,
        )  # fmt: skip

    @property
    def v_max(self) -> float:
        """The value of an unknown state-action, ``r_max / (1 - gamma)``."""
        return self.r_max / (1.0 - self.gamma)

    @property
    def known(self) -> np.ndarray:
        """Whether each state-action is known (tried at least ``known_threshold`` times), ``(n_states, n_actions)``."""
        return self.transition_model.counts.numpy() >= self.known_threshold

    def _initial_value(self) -> float:
        return self.v_max

    def _new_learn_state(self, observations: np.ndarray) -> LearnState:
        state = super()._new_learn_state(observations)
        self._plan(state)  # the table follows the model, e.g. after load() with a changed gamma or r_max
        return state

    def _plan(self, state: LearnState) -> None:
        """Value iteration on the learned model (:func:`~sb3_mac.tabular.updates.value_iteration`); a warning when
        it stops at ``vi_max_sweeps`` before converging (counted in :attr:`vi_unconverged`)."""
        counts, reward, next_state, terminal = state.model[:4]
        sweeps, change = updates.value_iteration(
            state.q, counts, reward, next_state, terminal, self.known_threshold, self.v_max, self.gamma,
            self.vi_tolerance, self.vi_max_sweeps, state.stats,
        )  # fmt: skip
        self.vi_sweeps += sweeps
        self.value_iterations += 1
        if change > self.vi_tolerance:
            self.vi_unconverged += 1
            warnings.warn(
                f"R-max's value iteration stopped at vi_max_sweeps={self.vi_max_sweeps} (step {self.num_timesteps}) "
                f"with a value still changing by {change:.3g} > vi_tolerance={self.vi_tolerance:g}: the table is not "
                "converged on the model; raise vi_max_sweeps (or vi_tolerance)",
                RuntimeWarning,
                stacklevel=2,
            )

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        largest = float(step.rewards.max()) if step.rewards.size else -np.inf
        if largest > self.r_max:
            raise ValueError(
                f"a reward of {largest!r} at step {self.num_timesteps} is above r_max={self.r_max!r}: R-max's "
                "optimism needs r_max >= every one-step reward of the env (its largest reward)"
            )
        became_known = updates.rmax_record(
            *state.model, step.states, step.actions, step.rewards, step.next_states, step.terminated,
            self.known_threshold, state.stats,
        )  # fmt: skip
        if became_known:
            self._plan(state)

    def _record_train_logs(self) -> None:
        self.logger.record("train/known_fraction", float(self.known.mean()))
        self.logger.record("train/value_iterations", self.value_iterations)
        self.logger.record("train/vi_sweeps", self.vi_sweeps)
        self.logger.record("train/vi_unconverged", self.vi_unconverged)
