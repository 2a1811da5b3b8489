"""``TabularPolicy``: a Q-table over the node index, as an SB3 policy.

The table ``Q(s, a)`` is a torch parameter (float64, never trained by a torch optimizer), so SB3's ``save`` and
``load`` and ``get_parameters``/``set_parameters`` handle it; the learners update it through a numpy view that
shares its memory (:meth:`TabularPolicy.numpy_q`). Observations become states by the one rule of
:mod:`sb3_mac.tabular.states`. The policy itself is greedy (the first of the actions with the largest value);
exploration belongs to the algorithm, as in SB3's DQN.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy

from sb3_mac.tabular.states import NodeIndex, check_table_size


class TabularPolicy(BasePolicy):
    """A Q-table ``(n_states, n_actions)`` and the map from observations to its rows.

    :param observation_space: ``Discrete``, or a 1-D ``Box`` with finite bounds on a grid of nodes
        (:class:`~sb3_mac.tabular.states.NodeIndex`).
    :param action_space: a ``Discrete`` space.
    :param lr_schedule: unused (the table is not trained by a torch optimizer); accepted for SB3's policy signature.
    :param grid: nodes per observation dimension, for a ``Box`` (the learners pass the env's ``grid``).
    :param initial_value: every entry's value before learning (the learners set their own: see each one's
        ``initial_q``).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        grid: int | Sequence[int] | None = None,
        initial_value: float = 0.0,
    ) -> None:
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"a tabular policy needs a Discrete action space, got {action_space}")
        super().__init__(observation_space, action_space)
        self.states = NodeIndex(observation_space, grid)
        self.grid = self.states.grid
        self.n_states, self.n_actions = self.states.n_states, int(action_space.n)
        check_table_size(self.n_states, self.n_actions)
        self.initial_value = float(initial_value)
        self.q_table = th.nn.Parameter(
            th.full((self.n_states, self.n_actions), self.initial_value, dtype=th.float64), requires_grad=False
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(grid=self.grid, initial_value=self.initial_value)
        return data

    def numpy_q(self) -> np.ndarray:
        """The Q-table as a numpy array sharing memory with the parameter (CPU only)."""
        return self.q_table.data.numpy()

    def state_of(self, observations: Any) -> np.ndarray:
        """The state of each observation, ``(n,)`` int64 (:class:`~sb3_mac.tabular.states.NodeIndex`)."""
        return self.states(observations)

    def q_values(self, observations: Any) -> np.ndarray:
        """``Q(s, .)`` of each observation's state, ``(n, n_actions)``."""
        return self.numpy_q()[self.state_of(observations)]

    def q_net(self, obs: th.Tensor) -> th.Tensor:
        """``Q(s, .)`` of a batch of observations as a tensor, ``(n, n_actions)``: the name SB3's DQN gives its
        network, under which :func:`sb3_mac.plotting.value_estimates` reads ``max_a Q(s, a)``."""
        return th.as_tensor(self.q_values(obs.detach().cpu().numpy()))

    def forward(self, obs: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return self._predict(obs, deterministic)

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        """The greedy action (the first with the largest value) of each observation, whatever ``deterministic``."""
        return th.as_tensor(self.q_values(observation.detach().cpu().numpy()).argmax(axis=1))
