"""From observations to table rows: the one rule by which every tabular learner numbers its states.

A tabular learner needs an observation space whose observations name a state:

- ``Discrete(n, start=s)``: observation ``o`` is state ``o - s``, ``n`` states;
- a 1-D ``Box`` with finite bounds, on a regular grid of nodes (``grid``, one count per dimension): each
  observation is the nearest node of that grid, the nodes along axis ``d`` being
  ``low_d + k (high_d - low_d) / (grid_d - 1)`` for ``k = 0 .. grid_d - 1`` (a point exactly midway goes to the
  lower node), numbered row-major with the first dimension fastest. On our grid envs (``CameraGrid-v0``,
  ``NavigationGrid-v0``: ``Box(0, 1, (2,))``, observation ``(x / (nx - 1), y / (ny - 1))``) with ``grid`` the
  env's own ``(nx, ny)``, that is node ``(x, y)`` exactly, state ``y * nx + x``: the env's own node index
  (``env.unwrapped.tables.index_of``), and the cell FosterAC's winner-mode place cells pick
  (:class:`~sb3_mac.place_cells.PlaceCellGeometry`, whose nearest-node rule is the one used here).

Every other space (``MultiDiscrete``, images, ``Dict``, an unbounded or multi-dimensional ``Box``, ...) is refused
with a ValueError naming it. An observation outside the box, or not finite, is refused too.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from sb3_mac.place_cells import PlaceCellGeometry, check_place_cell_grid

#: The largest table a tabular learner builds, in state-action entries (about 128 MB of float64 per table).
MAX_TABLE_ENTRIES = 1 << 24


def env_grid(env: Any) -> tuple[int, ...] | None:
    """The ``grid`` attribute of a (vectorized) env's first env, or None if it has none.

    :param env: a VecEnv (``get_attr``), a Gymnasium env, or None.
    """
    if env is None:
        return None
    try:
        grid = env.get_attr("grid")[0] if hasattr(env, "get_attr") else env.unwrapped.grid
        return tuple(int(g) for g in grid)
    except (AttributeError, TypeError, ValueError, IndexError):
        return None


class NodeIndex:
    """The state index of each observation, for one observation space (see the module for the rule).

    :param observation_space: a ``Discrete`` space, or a 1-D ``Box`` with finite bounds.
    :param grid: nodes per observation dimension, for a ``Box`` (an int means the same on every dimension);
        ignored (and may be None) for ``Discrete``.
    :raises ValueError: for any other space, for a ``Box`` without a usable ``grid``, or for a table of more than
        :data:`MAX_TABLE_ENTRIES` entries.
    """

    def __init__(self, observation_space: spaces.Space, grid: int | Sequence[int] | None = None) -> None:
        self.observation_space = observation_space
        self.geometry: PlaceCellGeometry | None = None
        if isinstance(observation_space, spaces.Discrete):
            self.grid: tuple[int, ...] | None = None
            self.start = int(observation_space.start)
            self.n_states = int(observation_space.n)
        elif _is_finite_vector_box(observation_space):
            if grid is None:
                raise ValueError(
                    f"a tabular learner on a Box observation space ({observation_space}) needs the grid of nodes its "
                    f"observations lie on: an env with a 'grid' attribute (as CameraGrid-v0 and NavigationGrid-v0 "
                    f"have), or policy_kwargs=dict(grid=(n1, ..., n{observation_space.shape[0]}))"
                )
            self.grid = check_place_cell_grid(grid, observation_space.shape[0])
            self.geometry = PlaceCellGeometry.from_box(observation_space, self.grid)
            self.start = 0
            self.n_states = self.geometry.n_cells
        else:
            raise ValueError(
                f"tabular learners need observations that name a state: a Discrete observation space, or a 1-D Box "
                f"with finite bounds on a grid of nodes (as CameraGrid-v0 and NavigationGrid-v0 give); got "
                f"{observation_space} ({type(observation_space).__name__})"
            )

    def describe(self) -> str:
        """The mapping in words, e.g. ``"Discrete(25): state = observation"``."""
        if self.geometry is None:
            shift = f" - {self.start}" if self.start else ""
            return f"{self.observation_space}: state = observation{shift}"
        return f"{self.observation_space}: state = the nearest node of the grid {self.grid}, row-major"

    def __call__(self, observations: Any) -> np.ndarray:
        """The state of each observation, ``(n,)`` int64.

        :param observations: a batch (``(n,)`` for ``Discrete``, ``(n, obs_dim)`` for a ``Box``) or one observation.
        :raises ValueError: naming an observation that is out of the space (or not finite).
        """
        if self.geometry is not None:
            return self.geometry.nearest_cells(observations)
        values = np.asarray(observations)
        flat = values.reshape(-1)
        if flat.dtype.kind not in "iu":
            if flat.dtype.kind != "f" or not np.all(np.isfinite(flat)) or np.any(flat != np.round(flat)):
                raise ValueError(f"observations of {self.observation_space} must be integers, got {values.tolist()}")
        states = flat.astype(np.int64) - self.start
        bad = (states < 0) | (states >= self.n_states)
        if bad.any():
            raise ValueError(
                f"observation {flat[np.flatnonzero(bad)[0]]!r} lies outside the observation space "
                f"{self.observation_space}"
            )
        return states


def _is_finite_vector_box(space: spaces.Space) -> bool:
    return (
        isinstance(space, spaces.Box)
        and len(space.shape) == 1
        and bool(np.all(np.isfinite(space.low)))
        and bool(np.all(np.isfinite(space.high)))
    )


def check_table_size(n_states: int, n_actions: int) -> None:
    """A ValueError if a table of ``n_states x n_actions`` entries is larger than :data:`MAX_TABLE_ENTRIES`."""
    if n_states * n_actions > MAX_TABLE_ENTRIES:
        raise ValueError(
            f"a table of {n_states:,} states x {n_actions} actions ({n_states * n_actions:,} entries) is larger "
            f"than the {MAX_TABLE_ENTRIES:,} entries a tabular learner builds; use a coarser grid"
        )
