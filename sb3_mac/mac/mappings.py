"""The two mappings of the MAC layer: the only platform-specific numbers the controller reads.

- :class:`CameraMapping`: the landmark's centre pixel -> the camera unit's grid node
  (CameraGrid-v0's ``(x, y)``: x to the right, y down the image, goal ``(nx // 2, ny // 2)``).
- :class:`NavigationMapping`: the camera's ``(pan, tilt)`` -> the navigation unit's grid node
  (NavigationGrid-v0's ``(p, t)``: ``p = 0`` panned fully left, ``t = 0`` tilted fully up,
  goal ``(nx // 2, ny - 1)``: straight ahead at the lowest tilt).

Both scale to any grid size, so a unit trained on one grid drives any robot, and both give
the observation the grid envs give for that node (``node / (n - 1)``), so a unit sees
exactly the inputs it was trained on.

Centring. Each axis is cut into ``n`` equal cells, placed so that the goal cell is centred on
the axis's reference value (the image centre; pan 0). For an odd ``n`` that is the naive
``floor(u / cell)``. For an even ``n`` (10x10, 20x20) the naive cut would start the goal
node ``n // 2`` at the image's centre line, leaving the centred landmark on the edge of two
nodes; here the goal node straddles the centre instead, and the two edge nodes are half a
cell narrower and wider (``0`` covers half a cell, ``n - 1`` a cell and a half).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mac_envs import check_grid

Node = tuple[int, int]


def _cell_index(value: float, reference: float, cell: float, n: int) -> int:
    """The cell of ``value`` on an axis of ``n`` cells of width ``cell``, cell ``n // 2`` centred on ``reference``."""
    index = math.floor((value - reference) / cell + n // 2 + 0.5)
    return min(max(index, 0), n - 1)


def grid_observation(node: Node, grid: Node) -> np.ndarray:
    """A node's observation as the grid envs give it: ``(x / (nx - 1), y / (ny - 1))``, float32."""
    return np.array([node[0] / (grid[0] - 1), node[1] / (grid[1] - 1)], dtype=np.float32)


@dataclass(frozen=True)
class CameraMapping:
    """Pixels -> the camera unit's grid.

    :param image_size: ``(width, height)`` in pixels.
    :param grid: the camera unit's ``(nx, ny)``.
    """

    image_size: tuple[int, int]
    grid: Node

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", check_grid(self.grid))
        width, height = self.image_size
        if width < 1 or height < 1:
            raise ValueError(f"image_size must be two positive pixel counts (width, height), got {self.image_size}")

    @classmethod
    def from_profile(cls, profile, grid: Node) -> CameraMapping:
        return cls(tuple(int(v) for v in profile.camera.image_size), grid)

    @property
    def goal(self) -> Node:
        return self.grid[0] // 2, self.grid[1] // 2

    @property
    def cell_px(self) -> tuple[float, float]:
        """The size ``(width, height)`` of one node's region in pixels."""
        return self.image_size[0] / self.grid[0], self.image_size[1] / self.grid[1]

    def node(self, x_px: float, y_px: float) -> Node:
        """The node holding pixel ``(x_px, y_px)`` (pixel index units: column, row)."""
        width, height = self.image_size
        cw, ch = self.cell_px
        return (
            _cell_index(x_px + 0.5, width / 2, cw, self.grid[0]),
            _cell_index(y_px + 0.5, height / 2, ch, self.grid[1]),
        )

    def continuous_node(self, x_px: float, y_px: float) -> tuple[float, float]:
        """The pixel in node units, without rounding (the goal node's centre is the image centre)."""
        width, height = self.image_size
        cw, ch = self.cell_px
        return (x_px + 0.5 - width / 2) / cw + self.grid[0] // 2, (y_px + 0.5 - height / 2) / ch + self.grid[1] // 2

    def observation(self, node: Node) -> np.ndarray:
        return grid_observation(node, self.grid)

    def goal_region_px(self) -> tuple[float, float, float, float]:
        """The goal node's region ``(left, top, right, bottom)`` in continuous pixel coordinates."""
        width, height = self.image_size
        cw, ch = self.cell_px
        return width / 2 - cw / 2, height / 2 - ch / 2, width / 2 + cw / 2, height / 2 + ch / 2


@dataclass(frozen=True)
class NavigationMapping:
    """Pan/tilt angles -> the navigation unit's grid.

    :param pan_range_deg: ``(min, max)`` pan (positive left); pan 0 (straight ahead) is the centre column.
    :param tilt_range_deg: ``(min, max)`` tilt (positive up); row ``0`` is the top of the range,
        row ``ny - 1`` (the goal row) the bottom.
    :param grid: the navigation unit's ``(nx, ny)``.
    """

    pan_range_deg: tuple[float, float]
    tilt_range_deg: tuple[float, float]
    grid: Node

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", check_grid(self.grid))
        for name, (low, high) in (("pan_range_deg", self.pan_range_deg), ("tilt_range_deg", self.tilt_range_deg)):
            if not low < high:
                raise ValueError(f"{name} must be (min, max) with min < max, got {(low, high)}")

    @classmethod
    def from_profile(cls, profile, grid: Node) -> NavigationMapping:
        camera = profile.camera
        return cls(tuple(camera.pan_range_deg), tuple(camera.tilt_range_deg), grid)

    @property
    def goal(self) -> Node:
        return self.grid[0] // 2, self.grid[1] - 1

    @property
    def cell_deg(self) -> tuple[float, float]:
        """One node's extent ``(pan, tilt)`` in degrees."""
        (p0, p1), (t0, t1) = self.pan_range_deg, self.tilt_range_deg
        return (p1 - p0) / self.grid[0], (t1 - t0) / self.grid[1]

    def node(self, pan_deg: float, tilt_deg: float) -> Node:
        pan_cell, tilt_cell = self.cell_deg
        nx, ny = self.grid
        p = _cell_index(-pan_deg, 0.0, pan_cell, nx)  # index grows to the right (negative pan)
        t = min(max(math.floor((self.tilt_range_deg[1] - tilt_deg) / tilt_cell), 0), ny - 1)
        return p, t

    def continuous_node(self, pan_deg: float, tilt_deg: float) -> tuple[float, float]:
        """The angles in node units, unrounded (centre of the goal column at pan 0; row ``t`` spans [t, t+1))."""
        pan_cell, tilt_cell = self.cell_deg
        return -pan_deg / pan_cell + self.grid[0] // 2, (self.tilt_range_deg[1] - tilt_deg) / tilt_cell

    @property
    def goal_tilt_boundary_deg(self) -> float:
        """The tilt below which the camera's orientation maps into the goal row (the row's upper edge)."""
        return self.tilt_range_deg[0] + self.cell_deg[1]

    def observation(self, node: Node) -> np.ndarray:
        return grid_observation(node, self.grid)
