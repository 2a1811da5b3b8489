"""The Gaussian place-cell layer (Eq. 1), for FosterAC and as an SB3 features extractor.

:class:`PlaceCellGeometry` is where the cells sit (a regular grid over a Box) and the one
nearest-cell rule, :func:`nearest_cell`, that finds Table 1's most active cell. The numpy
layer :class:`PlaceCells`, the torch :class:`PlaceCellExtractor` and FosterAC's winner-mode
step (:mod:`sb3_mac.foster_ac.winner_step`) all read that one frozen object and run that one
rule, so they always pick the same cell. :class:`PlaceCellExtractor` lets PPO, A2C and DQN
learn over exactly the features FosterAC sees::

    PPO("MlpPolicy", env, policy_kwargs=dict(
        features_extractor_class=PlaceCellExtractor,
        features_extractor_kwargs=dict(grid=(9, 7), mode="population", sigma=1.6),
    ))

The Gaussian's width ``sigma`` is given in node spacings (1.0, the default, is one spacing on
every axis), so a width tuned on one grid means the same on another.

The cells tile the observation box and nothing outside it: an observation that is not
finite or lies outside ``[low, high]`` is refused with a ValueError (it is compared with
the bounds in float64, so an observation of the box's own dtype exactly on a bound is inside).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_mac.jit import jit

#: The place-cell layer's modes: a one-hot of the most active cell (the paper's Table 1), or every cell's firing rate.
MODES = ("winner", "population")

#: The rows of :attr:`PlaceCellGeometry.table`, the form in which :func:`nearest_cell` reads the geometry.
LOW, HIGH, INV_SPACING, OFFSET, LAST, STRIDE = range(6)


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


@jit
def nearest_cell(p: np.ndarray, table: np.ndarray) -> int:
    """Table 1's "State Space unit with the highest activation" for one observation: the index of the nearest centre.

    On a regular grid with one sigma per axis the Gaussian of Eq. 1 is separable, so its
    most active cell is the nearest centre along each axis: ``ceil(x / spacing - 0.5)``
    from the low bound (a point exactly midway goes to the lower cell, as ``argmax``'s
    first maximum does), then the row-major index. The same as ``argmax_i f_i(p)``, in
    O(obs_dim) instead of O(n_cells).

    :param p: one observation, ``(obs_dim,)``.
    :param table: :attr:`PlaceCellGeometry.table`.
    :return: the cell's index, or -1 if ``p`` is not finite or lies outside ``[low, high]``.
    """
    index = 0
    for d in range(p.shape[0]):
        x = np.float64(p[d])  # np.float64, not float: numba keeps a float32 as float32
        if not table[LOW, d] <= x <= table[HIGH, d]:  # also refuses NaN
            return -1
        nearest = min(max(math.ceil(x * table[INV_SPACING, d] - table[OFFSET, d]), 0), int(table[LAST, d]))
        index += nearest * int(table[STRIDE, d])
    return index


@jit
def _nearest_cells(observations: np.ndarray, table: np.ndarray, out: np.ndarray) -> int:
    """:func:`nearest_cell` for each row into ``out``; the first refused row, or -1 if none."""
    for i in range(observations.shape[0]):
        out[i] = nearest_cell(observations[i], table)
        if out[i] < 0:
            return i
    return -1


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


@dataclass(frozen=True, eq=False)
class PlaceCellGeometry:
    """Where the place cells sit: a regular grid over a Box, with :func:`nearest_cell` to find the most active one.

    The centres ``s_i`` tile the box from ``low`` to ``high`` inclusive, so with the
    paper's normalised observations and ``grid`` equal to the env's grid, each cell sits
    exactly on one simulator node. Cells are numbered row-major with the first dimension
    fastest: for a 2-D grid ``(gx, gy)`` cell ``(x, y)`` is index ``y * gx + x``. Every
    array is read-only. Build it with :meth:`from_box`.

    :param grid: cells per observation dimension.
    :param low: the box's low bound, ``(obs_dim,)`` float64.
    :param high: the box's high bound, ``(obs_dim,)`` float64.
    :param spacing: the distance between neighbouring centres, ``(high - low) / (grid - 1)``.
    :param strides: how far the cell index moves per step along each axis, ``(obs_dim,)`` int64.
    :param centres: the centres ``s_i``, ``(n_cells, obs_dim)`` float64.
    :param table: the same geometry as :func:`nearest_cell` reads it, ``(6, obs_dim)`` float64:
        rows ``LOW``, ``HIGH``, ``INV_SPACING`` (``1 / spacing``), ``OFFSET`` (``low / spacing + 0.5``),
        ``LAST`` (``grid - 1``) and ``STRIDE``.
    """

    grid: tuple[int, ...]
    low: np.ndarray
    high: np.ndarray
    spacing: np.ndarray
    strides: np.ndarray
    centres: np.ndarray
    table: np.ndarray

    def __post_init__(self) -> None:
        for name in ("low", "high", "spacing", "strides", "centres", "table"):
            getattr(self, name).flags.writeable = False

    @classmethod
    def from_box(cls, observation_space: spaces.Space, grid: int | Sequence[int]) -> PlaceCellGeometry:
        """The geometry of ``grid`` cells tiling a 1-D Box with finite bounds.

        :param observation_space: the Box to tile.
        :param grid: cells per observation dimension (an int means the same for every dimension).
        """
        box = _check_box(observation_space)
        grid = check_place_cell_grid(grid, box.shape[0])
        low, high = box.low.astype(np.float64), box.high.astype(np.float64)
        spacing = (high - low) / (np.array(grid) - 1)
        axes = [np.linspace(lo, hi, g) for lo, hi, g in zip(low, high, grid)]
        mesh = np.meshgrid(*axes[::-1], indexing="ij")  # last dimension slowest
        centres = np.stack([m.ravel() for m in mesh[::-1]], axis=1)
        strides = np.cumprod([1, *grid[:-1]]).astype(np.int64)
        inv_spacing = 1.0 / spacing
        last = np.array(grid, np.float64) - 1
        table = np.stack([low, high, inv_spacing, low * inv_spacing + 0.5, last, strides.astype(np.float64)])
        return cls(grid, low, high, spacing, strides, centres, table)

    @property
    def n_cells(self) -> int:
        """The number of place cells."""
        return int(np.prod(self.grid))

    def as_batch(self, observations: np.ndarray) -> np.ndarray:
        """``observations`` as a contiguous float batch ``(n, obs_dim)``, or a ValueError naming the wrong shape.

        :param observations: ``(n, obs_dim)`` or one observation ``(obs_dim,)``.
        """
        observations = np.asarray(observations)
        if observations.dtype not in (np.float32, np.float64):
            observations = observations.astype(np.float64)
        obs_dim = len(self.grid)
        if observations.shape[-1:] != (obs_dim,):
            raise ValueError(f"observations must have shape (n, {obs_dim}), got {observations.shape}")
        return np.ascontiguousarray(observations.reshape(-1, obs_dim))

    def nearest_cells(self, observations: np.ndarray) -> np.ndarray:
        """The most active cell of each observation (:func:`nearest_cell`), ``(n,)`` int64.

        :param observations: ``(n, obs_dim)`` or one observation ``(obs_dim,)``.
        :raises ValueError: naming the observation, if one is not finite or lies outside the box.
        """
        observations = self.as_batch(observations)
        cells = np.empty(len(observations), dtype=np.int64)
        refused = _nearest_cells(observations, self.table, cells)
        if refused >= 0:
            raise self._refusal(observations[refused], refused)
        return cells

    def _refusal(self, observation: np.ndarray, row: int) -> ValueError:
        """The error for an observation that :func:`nearest_cell` refuses: what it is and what was expected."""
        if not np.all(np.isfinite(observation)):
            return ValueError(f"observations must be finite, got {observation.tolist()} (row {row} of the batch)")
        return ValueError(
            f"observation {observation.tolist()} (row {row} of the batch) lies outside the observation box: "
            f"the place cells tile low <= p <= high with low={self.low.tolist()} and high={self.high.tolist()}"
        )


class PlaceCells:
    """A regular grid of Gaussian place cells over a Box observation space (Eq. 1), in numpy.

    :param observation_space: a 1-D ``Box`` with finite bounds.
    :param grid: cells per observation dimension (see :class:`PlaceCellGeometry`).
    :param sigma: the Gaussian's standard deviation in node spacings, a scalar or one per
        dimension (default 1.0: one node spacing, ``(high - low) / (grid - 1)``, on every axis).
        A width in spacings means the same on every grid: ``sigma=1.6`` covers 1.6 nodes on 20x20
        and on 64x48 alike. The width in observation units is :attr:`sigma`.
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
        #: Where the cells sit, shared with the torch extractor and FosterAC's winner-mode step.
        self.geometry = PlaceCellGeometry.from_box(observation_space, grid)
        if mode not in MODES:
            raise ValueError(f"place-cell mode must be one of {MODES}, got {mode!r}")
        self.mode = mode
        #: The width in node spacings, ``(obs_dim,)``, as given.
        self.sigma_spacings = np.ones(len(self.grid)) if sigma is None else _check_sigma(sigma, len(self.grid))
        #: The width in observation units, ``(obs_dim,)``: what Eq. 1 divides by.
        self.sigma = self.sigma_spacings * self.geometry.spacing

    @property
    def grid(self) -> tuple[int, ...]:
        """Cells per observation dimension."""
        return self.geometry.grid

    @property
    def centres(self) -> np.ndarray:
        """The centres ``s_i``, ``(n_cells, obs_dim)``."""
        return self.geometry.centres

    @property
    def n_cells(self) -> int:
        """The number of place cells."""
        return self.geometry.n_cells

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """The layer's output for a batch, ``(n, n_cells)``: Eq. 1, then winner-take-all in ``"winner"`` mode.

        :param observations: ``(n, obs_dim)`` (or one observation, ``(obs_dim,)``), inside the box.
        """
        observations = self.geometry.as_batch(observations)
        cells = self.geometry.nearest_cells(observations)  # in population mode too: it refuses bad observations
        if self.mode == "population":
            return place_cell_firing(observations.astype(np.float64), self.centres, self.sigma)
        one_hot = np.zeros((len(observations), self.n_cells))
        one_hot[np.arange(len(observations)), cells] = 1.0
        return one_hot

    def winner(self, observations: np.ndarray) -> np.ndarray:
        """The index of the most active cell for each observation, ``(n,)`` int64: ``argmax_i f_i(p)`` of Eq. 1.

        :param observations: ``(n, obs_dim)`` (or one observation), inside the box.
        """
        return self.geometry.nearest_cells(observations)


def _check_sigma(sigma: float | Sequence[float], obs_dim: int) -> np.ndarray:
    """``sigma`` (in node spacings) as ``(obs_dim,)`` float64, or a ValueError saying what a sigma must be."""
    expected = (
        f"sigma must be a number > 0 or {obs_dim} of them (one per observation dimension), in node spacings, "
        f"got {sigma!r}"
    )
    try:
        values = np.asarray(sigma, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(expected) from None
    if values.ndim == 0:
        values = np.full(obs_dim, float(values))
    if values.shape != (obs_dim,) or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ValueError(expected)
    return values


class PlaceCellExtractor(BaseFeaturesExtractor):
    """Gaussian place cells (Eq. 1) as an SB3 features extractor.

    ``features_dim`` is the number of cells. It has no trainable parameters; the
    centres and widths are buffers, so they are saved with the policy. In ``"winner"``
    mode the one-hot comes from :func:`nearest_cell` run on a CPU copy of the batch (a
    one-hot has no gradient to keep), so it is the very cell FosterAC's learner picks.
    Both modes refuse observations outside the box, as :class:`PlaceCells` does.

    :param observation_space: a 1-D ``Box`` with finite bounds.
    :param grid: cells per observation dimension; default 10 per dimension.
    :param sigma: Gaussian width in node spacings; default 1.0 (one spacing). See :class:`PlaceCells`.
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
        self.geometry = cells.geometry
        self.grid = cells.grid
        self.mode = cells.mode
        self.register_buffer("centres", th.as_tensor(cells.centres.astype(np.float32)))
        #: The width in observation units (``cells.sigma``), saved with the policy.
        self.register_buffer("sigma", th.as_tensor(cells.sigma.astype(np.float32)))
        # The centres' coordinates along each axis, for the separable form of Eq. 1 (derived, not saved).
        for d, (low, high, n) in enumerate(zip(self.geometry.low, self.geometry.high, self.grid)):
            axis = th.as_tensor(np.linspace(low, high, n).astype(np.float32))
            self.register_buffer(f"_axis{d}", axis, persistent=False)

    def _load_from_state_dict(self, state_dict: dict[str, th.Tensor], prefix: str, *args: Any, **kwargs: Any) -> None:
        """As torch's, after checking that a saved ``sigma`` is the width this layer was built with.

        The buffer holds the width in observation units. Models saved before ``sigma`` was given in node
        spacings rebuild their layer from a ``sigma`` in observation units read as spacings, so the two
        disagree: that is refused with the ``sigma`` (in spacings) that rebuilds the saved layer.
        """
        saved = state_dict.get(prefix + "sigma")
        if saved is not None and tuple(saved.shape) == tuple(self.sigma.shape):
            saved = saved.detach().cpu().double().numpy()
            if not np.allclose(saved, self.cells.sigma, rtol=1e-5, atol=0.0):
                spacings = [float(f"{s:.6g}") for s in saved / self.geometry.spacing]
                raise ValueError(
                    f"the saved place cells have width sigma={saved.tolist()} in observation units, but this "
                    f"layer was built with sigma={self.cells.sigma_spacings.tolist()} node spacings "
                    f"(= {self.cells.sigma.tolist()} in observation units). sigma is now given in node spacings; "
                    f"a model saved by an older sb3-mac gave it in observation units: load it with its "
                    f"policy_kwargs' sigma set to {spacings} (e.g. custom_objects={{'policy_kwargs': "
                    f"{{..., 'sigma': {spacings}}}}})"
                )
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        observations = observations.flatten(1)
        winners = self.geometry.nearest_cells(observations.detach().cpu().numpy())  # refuses bad observations
        if self.mode == "winner":
            winners = th.as_tensor(winners, device=observations.device)
            return th.nn.functional.one_hot(winners, self.features_dim).to(th.float32)
        # Eq. 1 on a regular grid with one sigma per axis is a product over the axes, exp(-d_x^2 / 2 sigma_x^2)
        # exp(-d_y^2 / 2 sigma_y^2): n_cells products of per-axis factors instead of n_cells exponentials.
        observations, firing = observations.float(), None
        for d in range(len(self.grid)):
            scaled = (observations[:, d : d + 1] - getattr(self, f"_axis{d}")[None]) / self.sigma[d]
            along = th.exp(-0.5 * scaled * scaled)  # (n, grid[d])
            firing = along if firing is None else (along[:, :, None] * firing[:, None, :]).flatten(1)  # d slower
        return firing
