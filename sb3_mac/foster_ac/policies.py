"""``PlaceCellPolicy``: the paper's network (Fig. 8) as an SB3 policy.

A layer of place cells feeds one critic unit (weights ``w``) and one actor unit per
action (weights ``z``). The weights are torch parameters, so SB3's ``save``/``load``
and ``get_parameters``/``set_parameters`` handle them; FosterAC's online update
writes to them through numpy views that share their memory (:meth:`numpy_weights`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy

from sb3_mac.foster_ac.equations import PAPER_BETA
from sb3_mac.place_cells import PlaceCellExtractor, PlaceCells


class PlaceCellPolicy(BasePolicy):
    """Place cells, a linear critic (Eq. 2) and a linear softmax actor (Eq. 5-6).

    :param observation_space: a 1-D ``Box`` with finite bounds.
    :param action_space: a ``Discrete`` space.
    :param lr_schedule: unused (the weights are not trained by a torch optimizer);
        accepted for SB3's policy signature.
    :param grid: place cells per observation dimension.
    :param sigma: the Gaussian's width; default the node spacing.
    :param mode: ``"winner"`` (the paper's Table 1) or ``"population"`` (Foster et al.).
    :param beta: the softmax inverse temperature of Eq. 6 (the paper's 2).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        grid: int | Sequence[int] = 10,
        sigma: float | Sequence[float] | None = None,
        mode: str = "winner",
        beta: float = PAPER_BETA,
    ) -> None:
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"PlaceCellPolicy needs a Discrete action space, got {action_space}")
        super().__init__(observation_space, action_space)
        self.features_extractor = PlaceCellExtractor(observation_space, grid, sigma, mode)
        self.place_cells: PlaceCells = self.features_extractor.cells  # one layer, numpy and torch views of it
        self.grid, self.sigma, self.mode, self.beta = self.place_cells.grid, sigma, mode, float(beta)
        n_cells, n_actions = self.place_cells.n_cells, int(action_space.n)
        self.critic_weights = th.nn.Parameter(th.zeros(n_cells), requires_grad=False)
        self.actor_weights = th.nn.Parameter(th.zeros(n_actions, n_cells), requires_grad=False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(grid=self.grid, sigma=self.sigma, mode=self.mode, beta=self.beta)
        return data

    def numpy_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """``(w, z)`` as numpy arrays sharing memory with the torch parameters (CPU only)."""
        return self.critic_weights.data.numpy(), self.actor_weights.data.numpy()

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic)

    def action_logits(self, obs: th.Tensor) -> th.Tensor:
        """``beta * a(p)``: Eq. 5 scaled for the softmax of Eq. 6."""
        f = self.features_extractor(obs)
        return self.beta * (f @ self.actor_weights.T)

    def critic_value(self, obs: th.Tensor) -> th.Tensor:
        """``C(p)``, Eq. 2."""
        return self.features_extractor(obs) @ self.critic_weights

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        if not th.isfinite(observation).all():
            raise ValueError(f"observations must be finite, got {observation.tolist()}")
        logits = self.action_logits(observation)
        if deterministic:
            return logits.argmax(dim=1)
        return th.distributions.Categorical(logits=logits).sample()
