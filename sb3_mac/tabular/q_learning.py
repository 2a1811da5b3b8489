"""``QLearning``: one-step Q-learning (Watkins, 1989) on the node index, with an optimistic initial table."""

from __future__ import annotations

from sb3_mac.tabular import updates
from sb3_mac.tabular.base import (
    OPTIMISTIC_Q,  # noqa: F401 (re-exported: QLearning's optimistic default)
    LearnState,
    TabularAlgorithm,
    Transitions,
)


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

    Its parameters are those of :class:`~sb3_mac.tabular.base.TabularAlgorithm`, with the same defaults:
    ``learning_rate`` is ``alpha`` in ``(0, 1]``, ``exploration_final_eps`` the constant epsilon.
    """

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        updates.q_learning_step(
            state.q, *state.model, step.states, step.actions, step.rewards, step.next_states, step.terminated,
            self._alpha(), self.gamma, state.stats,
        )  # fmt: skip
