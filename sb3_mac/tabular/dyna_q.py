"""``DynaQ``: Tabular Dyna-Q (Sutton, 1990; Sutton & Barto, 2nd ed., section 8.2) on the node index."""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.type_aliases import GymEnv, Schedule

from sb3_mac.tabular import updates
from sb3_mac.tabular.base import (
    OPTIMISTIC_Q,
    LearnState,
    TabularAlgorithm,
    Transitions,
    checked_integer,
    shared_arguments,
)
from sb3_mac.tabular.policies import TabularPolicy


class DynaQ(TabularAlgorithm):
    """
    Tabular Dyna-Q: one-step Q-learning from each real transition, and ``n`` more from the model of what was seen.

    At every step, in every env (Sutton & Barto, 2nd ed., section 8.2, "Tabular Dyna-Q", steps (a)-(f)):

    1. ``a`` epsilon-greedy on ``Q(s, .)`` (ties broken at random); the env gives ``r`` and ``s'``;
    2. the direct update, one-step Q-learning: ``Q(s, a) += alpha (r + gamma max_b Q(s', b) - Q(s, a))`` (no
       bootstrap from a terminal ``s'``);
    3. the model's update: ``(s, a)`` led to ``s'`` with reward ``r`` (the mean reward, the last next state and
       whether it terminated; :class:`~sb3_mac.tabular.model.TransitionModel`);
    4. ``n = planning_steps`` planning updates: a state drawn uniformly from those seen, an action drawn uniformly
       from those taken there, and the same Q-learning update from the model's ``r, s'``.

    The model is deterministic (the last next state seen), as in the book; our grid envs are deterministic.
    ``planning_steps = 0`` is one-step Q-learning exactly (:class:`~sb3_mac.tabular.q_learning.QLearning`'s
    update). The table starts at the optimistic ``initial_q`` =
    :data:`~sb3_mac.tabular.base.OPTIMISTIC_Q` = 1 (see there). ``1 + n`` updates per env step
    (:attr:`updates_per_step`).

    :param learning_rate: ``alpha`` in ``(0, 1]``, a float or a schedule, for the direct and the planning updates.
    :param planning_steps: ``n``, planning updates per env step (the comparison runs 10 and 100).

    The other parameters, and their defaults, are :class:`~sb3_mac.tabular.base.TabularAlgorithm`'s.
    """

    def __init__(
        self,
        policy: str | type[TabularPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 0.5,
        gamma: float = 0.95,
        planning_steps: int = 10,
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
        self.planning_steps = checked_integer("planning_steps", planning_steps, 0)
        super().__init__(**shared_arguments(locals()))

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        uniforms = self._rng.random((len(step.actions), 2 * self.planning_steps))
        updates.dyna_q_step(
            state.q, *state.model, step.states, step.actions, step.rewards, step.next_states, step.terminated,
            self._alpha(), self.gamma, self.planning_steps, uniforms, state.stats,
        )  # fmt: skip

    def _record_train_logs(self) -> None:
        super()._record_train_logs()
        self.logger.record("train/planning_steps", self.planning_steps)
