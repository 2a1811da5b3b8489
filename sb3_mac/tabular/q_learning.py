"""``QLearning``: one-step Q-learning (Watkins, 1989) on the node index, with an optimistic initial table."""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.type_aliases import GymEnv, Schedule

from sb3_mac.tabular import updates
from sb3_mac.tabular.base import LearnState, TabularAlgorithm, Transitions
from sb3_mac.tabular.policies import TabularPolicy

#: The optimistic initial value of every ``Q(s, a)``: 1, the largest return an episode of our grid envs can give
#: (one reward of 1, on the step that reaches the goal and ends the episode), so every untried action looks at least
#: as good as the best real one. For an env with rewards in ``[0, R]`` on every step, ``R / (1 - gamma)`` is the
#: bound that is optimistic everywhere.
OPTIMISTIC_Q = 1.0


class QLearning(TabularAlgorithm):
    """
    One-step Q-learning (Sutton & Barto, 2nd ed., section 6.5, eq. 6.8) over a table indexed by the node.

    At every step, in every env, from state ``s`` (:mod:`sb3_mac.tabular.states`):

    1. ``a`` epsilon-greedy on ``Q(s, .)``: with probability ``epsilon`` uniform over the actions, else one of the
       actions of largest value, ties broken at random;
    2. the env step gives ``r`` and ``s'``;
    3. ``Q(s, a) += alpha (r + gamma max_b Q(s', b) - Q(s, a))``, with no bootstrap (``r - Q(s, a)``) when ``s'``
       terminated the episode; after a truncation (the time limit) ``s'`` is the true final state and is
       bootstrapped from.

    **Optimistic initialisation:** every entry starts at ``initial_q`` = :data:`OPTIMISTIC_Q` = 1, the largest
    return an episode of our grid envs can give, so a greedy agent tries what it has not tried; ``epsilon``
    (0.1) adds undirected exploration on top. One update per env step (:attr:`updates_per_step` = 1).

    :param policy: ``"TabularPolicy"``.
    :param env: the environment (see :class:`~sb3_mac.tabular.base.TabularAlgorithm`).
    :param learning_rate: ``alpha`` in ``(0, 1]``, a float or a schedule.
    :param gamma: the discount factor in ``[0, 1]``.
    :param initial_q: every ``Q(s, a)`` before learning (:data:`OPTIMISTIC_Q`).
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
        super().__init__(
            policy, env, learning_rate=learning_rate, gamma=gamma, initial_q=initial_q,
            exploration_initial_eps=exploration_initial_eps, exploration_final_eps=exploration_final_eps,
            exploration_fraction=exploration_fraction, stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log, policy_kwargs=policy_kwargs, verbose=verbose, seed=seed, device=device,
            _init_setup_model=_init_setup_model,
        )  # fmt: skip

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        updates.q_learning_step(
            state.q, *state.model, step.states, step.actions, step.rewards, step.next_states, step.terminated,
            self._alpha(), self.gamma, state.stats,
        )  # fmt: skip
