"""``DynaQ``: Tabular Dyna-Q (Sutton, 1990; Sutton & Barto, 2nd ed., section 8.2) on the node index."""

from __future__ import annotations

import numbers
from typing import Any

import torch as th
from stable_baselines3.common.type_aliases import GymEnv, Schedule

from sb3_mac.tabular import updates
from sb3_mac.tabular.base import LearnState, TabularAlgorithm, Transitions
from sb3_mac.tabular.policies import TabularPolicy
from sb3_mac.tabular.q_learning import OPTIMISTIC_Q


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
    :data:`~sb3_mac.tabular.q_learning.OPTIMISTIC_Q` = 1 (see there). ``1 + n`` updates per env step
    (:attr:`updates_per_step`).

    :param policy: ``"TabularPolicy"``.
    :param env: the environment (see :class:`~sb3_mac.tabular.base.TabularAlgorithm`).
    :param learning_rate: ``alpha`` in ``(0, 1]``, a float or a schedule, for the direct and the planning updates.
    :param gamma: the discount factor in ``[0, 1]``.
    :param planning_steps: ``n``, planning updates per env step (the comparison runs 10 and 100).
    :param initial_q: every ``Q(s, a)`` before learning.
    :param exploration_initial_eps: epsilon at the start.
    :param exploration_final_eps: epsilon after ``exploration_fraction`` of the steps (the constant epsilon).
    :param exploration_fraction: the fraction of the steps over which epsilon falls linearly; 0: constant.
    :param stats_window_size: window size for the rollout logging (episodes).
    :param tensorboard_log: the log location for TensorBoard (if None, no logging).
    :param policy_kwargs: ``grid`` for a ``Box`` observation space (default the env's ``grid``).
    :param verbose: 0 no output, 1 info messages, 2 debug messages.
    :param seed: seed for the pseudo random generators.
    :param device: accepted for SB3's signature; the learner runs on the CPU.
    :param _init_setup_model: whether or not to build the table at the creation of the instance.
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
        if isinstance(planning_steps, bool) or not isinstance(planning_steps, numbers.Integral) or planning_steps < 0:
            raise ValueError(f"planning_steps must be an integer >= 0, got {planning_steps!r}")
        self.planning_steps = int(planning_steps)
        super().__init__(
            policy, env, learning_rate=learning_rate, gamma=gamma, initial_q=initial_q,
            exploration_initial_eps=exploration_initial_eps, exploration_final_eps=exploration_final_eps,
            exploration_fraction=exploration_fraction, stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log, policy_kwargs=policy_kwargs, verbose=verbose, seed=seed, device=device,
            _init_setup_model=_init_setup_model,
        )  # fmt: skip

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        uniforms = self._rng.random((len(step.actions), 2 * self.planning_steps))
        updates.dyna_q_step(
            state.q, *state.model, step.states, step.actions, step.rewards, step.next_states, step.terminated,
            self._alpha(), self.gamma, self.planning_steps, uniforms, state.stats,
        )  # fmt: skip

    def _record_train_logs(self) -> None:
        super()._record_train_logs()
        self.logger.record("train/planning_steps", self.planning_steps)
