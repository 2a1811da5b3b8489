"""``PlaceCellPolicy``: the paper's network (Fig. 8) as an SB3 policy.

A layer of place cells feeds one critic unit (weights ``w``) and one actor unit per
action (weights ``z``). The weights are torch parameters, so SB3's ``save``/``load``
and ``get_parameters``/``set_parameters`` handle them; FosterAC's online update
writes to them through numpy views that share their memory (:meth:`numpy_weights`).
The softmax's inverse temperature ``beta`` lives here too, as a buffer, so it is saved
and loaded with the weights and has no second copy.
"""

from __future__ import annotations

import math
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
    :param sigma: the Gaussian's width in node spacings (a scalar or one per dimension); default 1.0, one spacing.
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
        self.grid, self.sigma, self.mode = self.place_cells.grid, sigma, mode
        n_cells, n_actions = self.place_cells.n_cells, int(action_space.n)
        self.critic_weights = th.nn.Parameter(th.zeros(n_cells), requires_grad=False)
        self.actor_weights = th.nn.Parameter(th.zeros(n_actions, n_cells), requires_grad=False)
        #: ``beta`` as a saved buffer; FosterAC's compiled step reads it through a numpy view.
        self.register_buffer("softmax_beta", th.zeros(1, dtype=th.float64))
        self.beta = beta

    @property
    def beta(self) -> float:
        """The softmax inverse temperature of Eq. 6 (the paper's 2); any finite number."""
        return float(self.softmax_beta[0])

    @beta.setter
    def beta(self, value: float) -> None:
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"beta must be a finite number, got {value!r}") from None
        if not math.isfinite(value):
            raise ValueError(f"beta must be a finite number, got {value!r}")
        self.softmax_beta.fill_(value)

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
        """``beta * a(p)``: Eq. 5 scaled for the softmax of Eq. 6, ``(n, n_actions)``."""
        f = self.features_extractor(obs)
        return self.beta * (f @ self.actor_weights.T)

    def predict_values(self, obs: th.Tensor) -> th.Tensor:
        """The critic's ``C(p)`` (Eq. 2) of each observation, ``(n, 1)``, like ``ActorCriticPolicy.predict_values``.

        :param obs: observations inside the box, ``(n, obs_dim)``.
        """
        return (self.features_extractor(obs) @ self.critic_weights)[:, None]

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        logits = self.action_logits(observation)  # the place cells refuse non-finite or out-of-box observations
        if deterministic:
            return logits.argmax(dim=1)
        # Eq. 6 (softmax over beta * a_j) and a draw from it; the logits are finite (checked above), so the
        # distribution's own argument validation is skipped: it costs more than the draw, once per MAC tick
        return th.distributions.Categorical(logits=logits, validate_args=False).sample()
