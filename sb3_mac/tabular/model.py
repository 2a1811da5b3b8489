"""``TransitionModel``: what a tabular learner has seen of its env, per state-action, saved with the model.

Every tabular learner keeps one (Q-learning and Q(lambda) for their statistics only): how often each state-action
was tried, its mean reward, the last next state and termination it led to (a deterministic model, as Sutton &
Barto's Tabular Dyna-Q keeps, section 8.2), and the states seen and actions taken there in the order they were
first met (from which Dyna-Q draws its planning updates). Dyna-Q plans from it; R-max values its known pairs from
it. :func:`sb3_mac.tabular.updates.record` is the one function that writes it.

Its arrays are torch buffers, so that SB3's ``save`` and ``load`` keep them (as the Q-table in the policy);
the learners read and write them through numpy views that share their memory (:meth:`TransitionModel.arrays`).
"""

from __future__ import annotations

import numpy as np
import torch as th


class TransitionModel(th.nn.Module):
    """The transitions seen so far, per state-action.

    :param n_states: the number of states.
    :param n_actions: the number of actions.
    """

    #: The buffers in the order :meth:`arrays` returns them (the order the update functions take them).
    FIELDS = ("counts", "reward", "next_state", "terminal", "seen_states", "n_seen", "actions_of", "n_actions_of")

    def __init__(self, n_states: int, n_actions: int) -> None:
        super().__init__()
        self.n_states, self.n_actions = int(n_states), int(n_actions)
        shape = (self.n_states, self.n_actions)
        #: Tries of each state-action.
        self.register_buffer("counts", th.zeros(shape, dtype=th.int64))
        #: The mean reward of each state-action's tries (0 where untried).
        self.register_buffer("reward", th.zeros(shape, dtype=th.float64))
        #: The state each state-action last led to (-1 where untried).
        self.register_buffer("next_state", th.full(shape, -1, dtype=th.int64))
        #: Whether its last try ended the episode by termination (not by the time limit).
        self.register_buffer("terminal", th.zeros(shape, dtype=th.bool))
        #: The states seen (as the state of a transition), in the order first seen; ``n_seen[0]`` of them.
        self.register_buffer("seen_states", th.zeros(self.n_states, dtype=th.int64))
        self.register_buffer("n_seen", th.zeros(1, dtype=th.int64))
        #: Per state, the actions taken there in the order first taken; ``n_actions_of[s]`` of them.
        self.register_buffer("actions_of", th.zeros(shape, dtype=th.int64))
        self.register_buffer("n_actions_of", th.zeros(self.n_states, dtype=th.int64))

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The buffers of :data:`FIELDS` as numpy arrays sharing their memory (CPU only)."""
        return tuple(getattr(self, name).numpy() for name in self.FIELDS)

    @property
    def tried(self) -> np.ndarray:
        """Whether each state-action has been tried, ``(n_states, n_actions)`` bool."""
        return self.counts.numpy() > 0

    def forward(self, *args: object) -> None:  # pragma: no cover - a store, not a network
        raise TypeError("TransitionModel holds data; it is not called")
