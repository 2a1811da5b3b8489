"""The Gaussian place-cell layer (Eq. 1), for FosterAC and as an SB3 features extractor.

:class:`PlaceCells` is the numpy layer that FosterAC's online update uses;
:class:`PlaceCellExtractor` is the same layer as a ``BaseFeaturesExtractor``, so PPO,
A2C and DQN can learn over exactly the features FosterAC sees::

    PPO("MlpPolicy", env, policy_kwargs=dict(
        features_extractor_class=PlaceCellExtractor,
        features_extractor_kwargs=dict(grid=(9, 7), mode="population"),
    ))
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

MODES = ("winner", "population")


def place_cell_firing(p: np.ndarray, centres: np.ndarray, sigma: np.ndarray | float) -> np.ndarray:
    """Eq. 1: the firing rate of every place cell, ``f_i(p) = exp(-||p - s_i||^2 / (2 sigma^2))``.

    :param p: perceived positions, ``(n_envs, obs_dim)``.
    :param centres: the centres ``s_i``, ``(n_cells, obs_dim)``.
    :param sigma: the Gaussian's standard deviation, a scalar (as in the paper) or one
        value per observation dimension, ``(obs_dim,)``.
    :return: ``f``, ``(n_envs, n_cells)``.
    """
    scaled = (p[:, None, :] - centres[None, :, :]) / sigma
    return np.exp(-0.5 * np.einsum("ncd,ncd->nc", scaled, scaled))


def _check_box(observation_space: spaces.Space) -> spaces.Box:
    if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
        raise ValueError(f"place cells need a 1-D Box observation space, got {observation_space}")
    if not (np.all(np.isfinite(observation_space.low)) and np.all(np.isfinite(observation_space.high))):
        raise ValueError(f"place cells need a Box with finite bounds to tile, got {observation_space}")
    return observation_space


def check_place_cell_grid(grid: int | Sequence[int], obs_dim: int) -> tuple[int, ...]:
    """Validate a place-cell grid: one integer ``>= 2`` per observation dimension.

    :param grid: cells per dimension, e.g. ``(20, 20)``; an int means the same for every dimension.
    :param obs_dim: the observation's dimension.
    :return: the grid as a tuple of ints.
    """
    values = (grid,) * obs_dim if isinstance(grid, numbers.Integral) and not isinstance(grid, bool) else grid
    try:
        values = tuple(values)
    except TypeError:
        raise ValueError(f"place-cell grid must be {obs_dim} integers >= 2, got {grid!r}") from None
    if len(values) != obs_dim or not all(
        isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= 2 for v in values
    ):
        raise ValueError(
            f"place-cell grid must be {obs_dim} integers >= 2 (one per observation dimension), got {grid!r}"
        )
    return tuple(int(v) for v in values)


class PlaceCells:
    """A regular grid of Gaussian place cells over a Box observation space (Eq. 1).

    The centres ``s_i`` tile the box from ``low`` to ``high`` inclusive, so with the
    paper's normalised observations and ``grid`` equal to the env's grid, each cell
    sits exactly on one simulator node. Cells are numbered row-major with the first
    dimension fastest: for a 2-D grid ``(gx, gy)`` cell ``(x, y)`` is index
    ``y * gx + x``.

    :param observation_space: a 1-D ``Box`` with finite bounds.
    :param grid: cells per observation dimension.
    :param sigma: the Gaussian's standard deviation in observation units, a scalar or one
        per dimension; default: the node spacing, ``(high - low) / (grid - 1)`` per dimension.
    :param mode: ``"winner"``, a one-hot of the most active cell (the paper's Table 1), or
        ``"population"``, every cell's activation (Foster et al., 2000).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        grid: int | Sequence[int],
        sigma: float | Sequence[float] | None = None,
        mode: str = "winner",
    ) -> None:
        box = _check_box(observation_space)
        self.grid = check_place_cell_grid(grid, box.shape[0])
        if mode not in MODES:
            raise ValueError(f"place-cell mode must be one of {MODES}, got {mode!r}")
        self.mode = mode
        low, high = box.low.astype(np.float64), box.high.astype(np.float64)
        spacing = (high - low) / (np.array(self.grid) - 1)
        if sigma is None:
            sigma_arr = spacing
        else:
            sigma_arr = np.broadcast_to(np.asarray(sigma, dtype=np.float64), spacing.shape).copy()
            if not np.all(np.isfinite(sigma_arr)) or np.any(sigma_arr <= 0):
                raise ValueError(f"sigma must be > 0 (a scalar or one per dimension), got {sigma!r}")
        self.sigma = sigma_arr
        axes = [np.linspace(lo, hi, g) for lo, hi, g in zip(low, high, self.grid)]
        mesh = np.meshgrid(*axes[::-1], indexing="ij")  # last dimension slowest
        self.centres = np.stack([m.ravel() for m in mesh[::-1]], axis=1)
        self.n_cells = int(np.prod(self.grid))
        self._inv_spacing = 1.0 / spacing
        self._offset = low * self._inv_spacing + 0.5
        self._max_index = np.array(self.grid, dtype=np.float64) - 1
        self._strides = np.cumprod([1, *self.grid[:-1]]).astype(np.float64)  # exact for any realistic grid
        self._rows = np.arange(1)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """The layer's output for a batch, ``(n_envs, n_cells)``: Eq. 1, then winner-take-all in ``"winner"`` mode.

        :param observations: ``(n_envs, obs_dim)`` (or one observation, ``(obs_dim,)``).
        """
        observations = self.checked(observations)
        if self.mode == "population":
            return place_cell_firing(observations, self.centres, self.sigma)
        one_hot = np.zeros((len(observations), self.n_cells))
        if len(self._rows) != len(observations):
            self._rows = np.arange(len(observations))
        one_hot[self._rows, self.winner(observations)] = 1.0
        return one_hot

    def checked(self, observations: np.ndarray) -> np.ndarray:
        """``observations`` as a finite float64 batch ``(n_envs, obs_dim)``, or a ValueError saying what is wrong.

        :param observations: ``(n_envs, obs_dim)`` (or one observation, ``(obs_dim,)``).
        """
        observations = np.asarray(observations, dtype=np.float64)
        obs_dim = len(self.grid)
        if observations.shape[-1:] != (obs_dim,):
            raise ValueError(f"observations must have shape (n, {obs_dim}), got {observations.shape}")
        observations = observations.reshape(-1, obs_dim)
        if not math.isfinite(observations.sum()):
            raise ValueError(f"observations must be finite, got {observations.tolist()}")
        return observations

    def winner(self, observations: np.ndarray) -> np.ndarray:
        """The index of the most active cell for each observation, ``(n_envs,)`` int.

        The same as ``argmax_i f_i(p)`` of Eq. 1 (Table 1's "unit with the highest
        activation"), computed in O(1) per observation: on a regular grid with one
        sigma per axis the Gaussian is separable, so its peak is the nearest centre
        along each axis. A point exactly midway between two centres goes to the lower
        one, as ``argmax`` (first maximum) does.
        """
        # ceil(x - 0.5) per axis, so ties go down; clamped to the grid; then the row-major index.
        # Written as explicit in-place ufunc calls: this runs at every FosterAC step.
        nearest = np.multiply(observations, self._inv_spacing)
        np.subtract(nearest, self._offset, out=nearest)
        np.ceil(nearest, out=nearest)
        np.maximum(nearest, 0.0, out=nearest)
        np.minimum(nearest, self._max_index, out=nearest)
        return np.dot(nearest, self._strides).astype(np.intp)


class PlaceCellExtractor(BaseFeaturesExtractor):
    """Gaussian place cells (Eq. 1) as an SB3 features extractor.

    ``features_dim`` is the number of cells. It has no trainable parameters; the
    centres and widths are buffers, so they are saved with the policy.

    :param observation_space: a 1-D ``Box`` with finite bounds.
    :param grid: cells per observation dimension; default 10 per dimension.
    :param sigma: Gaussian width; default the node spacing. See :class:`PlaceCells`.
    :param mode: ``"winner"`` (one-hot of the most active cell) or ``"population"``.
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        grid: int | Sequence[int] = 10,
        sigma: float | Sequence[float] | None = None,
        mode: str = "population",
    ) -> None:
        cells = PlaceCells(observation_space, grid, sigma, mode)
        super().__init__(observation_space, features_dim=cells.n_cells)
        #: The numpy twin of this layer (FosterAC's online update uses it).
        self.cells = cells
        self.grid = cells.grid
        self.mode = cells.mode
        self.register_buffer("centres", th.as_tensor(cells.centres, dtype=th.float32))
        self.register_buffer("sigma", th.as_tensor(cells.sigma, dtype=th.float32))
        # For "winner" mode: the same nearest-centre rule as PlaceCells.winner, in float64,
        # so that the torch and numpy layers pick the same cell, ties included.
        self.register_buffer("offset", th.as_tensor(cells._offset, dtype=th.float64), persistent=False)
        self.register_buffer("inv_spacing", th.as_tensor(cells._inv_spacing, dtype=th.float64), persistent=False)
        self.register_buffer("max_index", th.as_tensor(cells._max_index, dtype=th.float64), persistent=False)
        self.register_buffer("strides", th.as_tensor(cells._strides, dtype=th.int64), persistent=False)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        observations = observations.flatten(1)
        if self.mode == "winner":
            nearest = th.ceil(observations.double() * self.inv_spacing - self.offset)  # as PlaceCells.winner
            nearest = th.minimum(th.clamp(nearest, min=0), self.max_index).long()
            winner = nearest @ self.strides
            return th.nn.functional.one_hot(winner, self.features_dim).to(th.float32)
        scaled = (observations.float()[:, None, :] - self.centres[None]) / self.sigma
        return th.exp(-0.5 * (scaled * scaled).sum(dim=-1))  # Eq. 1
