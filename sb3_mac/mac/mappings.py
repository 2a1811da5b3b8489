"""The two mappings of the MAC layer: the only platform-specific numbers the controller reads.

- :class:`CameraMapping`: the landmark's centre pixel -> the camera unit's grid node
  (CameraGrid-v0's ``(x, y)``: x to the right, y down the image, goal ``(nx // 2, ny // 2)``).
- :class:`NavigationMapping`: the camera's ``(pan, tilt)`` -> the navigation unit's grid node
  (NavigationGrid-v0's ``(p, t)``: ``p = 0`` panned fully left, ``t = 0`` tilted fully up,
  goal ``(nx // 2, ny - 1)``: straight ahead at the lowest tilt). The grid's orientation is
  that of the camera *with the landmark in the centre of its image* (the paper's Table 2
  simulator); :meth:`NavigationMapping.landmark_angles` corrects the head's angles by the
  landmark's pixel offset (the pinhole back-projection), for a camera still catching up with a
  turn of the base (the controller applies it where the head lags).

Both scale to any grid size, so a unit trained on one grid drives any robot, and both give
the observation the grid envs give for that node (``node / (n - 1)``), so a unit sees
exactly the inputs it was trained on.

Centring. On an even grid (10x10, 20x20) a naive cut would start the goal node ``n // 2`` at
the centre line, leaving the centred landmark on the edge of two nodes. Here the goal node
always straddles the reference value: the camera's goal node is the uniform cut's cell (the paper's)
or a narrow band (ours), centred on the image centre (see :class:`CameraMapping`); the navigation grid's
columns are equal cells with the goal column centred on pan 0 (the two edge columns half a cell narrower
and wider on even grids).

The tilt cut. The navigation grid's rows cut the tilt range with a power law (:class:`NavigationMapping`):
row edges, counted from the lowest tilt, at fractions ``(k / ny) ** exponent`` of the range. The paper does
not give its cut; its absolute distances (Table 13) constrain it, and :data:`PAPER_TILT_CUT_EXPONENT` is
calibrated on them (:mod:`sb3_mac.experiments.tilt_cut_calibration`). Exponent 1 is equal rows (``"uniform"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mac_envs import check_grid
from mac_envs.contract import normalise_node

Node = tuple[int, int]


def _cell_index(value: float, reference: float, cell: float, n: int) -> int:
    """The cell of ``value`` on an axis of ``n`` cells of width ``cell``, cell ``n // 2`` centred on ``reference``."""
    index = math.floor((value - reference) / cell + n // 2 + 0.5)
    return min(max(index, 0), n - 1)


#: A node's observation as the grid envs give it: ``(x / (nx - 1), y / (ny - 1))``, float32.
grid_observation = normalise_node


#: The camera goal node's width in pan/tilt steps' image shift, where the goal band is on (our addition, see
#: :class:`CameraMapping` and :class:`sb3_mac.mac.options.ControllerOptions`); also the offset beyond which the
#: head-lag correction applies.
GOAL_BAND_STEPS = 1.5
#: The exponent of the paper's tilt cut, a calibration: the value minimising the squared difference between the
#: PeopleBot profile's goal-entry distances and Table 13's row means over the six navigation sizes
#: (:func:`sb3_mac.experiments.tilt_cut_calibration.calibrate`; a test holds this constant to it). Only Table 13
#: is read; Table 14 (the Aibo) tests it.
PAPER_TILT_CUT_EXPONENT = 1.13
#: The navigation mapping's tilt cuts by name: the paper's (calibrated) and equal rows.
TILT_CUT_EXPONENTS = {"paper": PAPER_TILT_CUT_EXPONENT, "uniform": 1.0}


def _band_index(u: float, size: float, half_band: float, n: int) -> int:
    """The node of coordinate ``u`` on an axis of ``size``: node ``n // 2`` is ``[c - half_band, c + half_band]``
    around the centre ``c = size / 2``, the ``n // 2`` nodes below and ``n - 1 - n // 2`` above share the rest
    of the axis equally (monotone; clamped to ``0 .. n - 1`` off the axis)."""
    goal, centre = n // 2, size / 2
    offset = u - centre
    if abs(offset) <= half_band:
        return goal
    if offset < 0:
        width = (centre - half_band) / goal
        return min(max(math.floor(u / width), 0), goal - 1)
    width = (size - centre - half_band) / (n - 1 - goal)
    return min(max(goal + 1 + math.floor((offset - half_band) / width), goal + 1), n - 1)


def goal_band_px(profile) -> tuple[float, float]:
    """:data:`GOAL_BAND_STEPS` pan and tilt steps' image shift of a robot's camera, ``(x, y)`` pixels."""
    camera = profile.camera
    return GOAL_BAND_STEPS * camera.pixels_per_pan_step, GOAL_BAND_STEPS * camera.pixels_per_tilt_step


@dataclass(frozen=True)
class CameraMapping:
    """Pixels -> the camera unit's grid.

    The goal node ``(nx // 2, ny // 2)`` is a region around the image centre, ``goal_band_px`` wide
    on each axis; the other nodes share the rest of the image equally on either side, so the mapping
    is monotone and the goal node straddles the centre on any grid, odd or even.

    - The paper's cut (the default, ``goal_band_px=None``): the goal node is the uniform cut's cell,
      ``image_size / grid`` ("each node covers a region of the image 40x40 pixels" for 640x480 on
      16x12); on an odd grid every node is that cell. The pixel error at which a unit stops then
      falls with the grid's size, as in Table 8.
    - Our goal band (``from_profile(..., goal_band=True)``): :data:`GOAL_BAND_STEPS` (1.5) pan/tilt
      steps' image shift, at every size: wider than one step, so a camera stepping towards the centre
      always lands in it, and no wider, so the pixel error is set by the step, not by the grid.

    :param image_size: ``(width, height)`` in pixels.
    :param grid: the camera unit's ``(nx, ny)``.
    :param goal_band_px: the goal node's ``(width, height)`` in pixels; default the uniform cut's
        cell (``image_size / grid``).
    """

    image_size: tuple[int, int]
    grid: Node
    goal_band_px: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", check_grid(self.grid))
        width, height = self.image_size
        if width < 1 or height < 1:
            raise ValueError(f"image_size must be two positive pixel counts (width, height), got {self.image_size}")
        band = self.goal_band_px
        if band is None:
            band = (width / self.grid[0], height / self.grid[1])
        band = tuple(float(v) for v in band)
        if len(band) != 2 or not all(0 < b for b in band) or band[0] >= width or band[1] >= height:
            raise ValueError(
                f"goal_band_px must be a positive (width, height) smaller than the image {self.image_size}, "
                f"got {self.goal_band_px}"
            )
        object.__setattr__(self, "goal_band_px", band)

    @classmethod
    def from_profile(cls, profile, grid: Node, goal_band: bool = False) -> CameraMapping:
        """The mapping for a robot: the paper's uniform cut, or with ``goal_band`` ours (the goal node
        :data:`GOAL_BAND_STEPS` steps' image shift wide, :func:`goal_band_px`)."""
        if not isinstance(goal_band, bool):
            raise ValueError(f"goal_band must be True or False, got {goal_band!r}")
        band = goal_band_px(profile) if goal_band else None
        return cls(tuple(int(v) for v in profile.camera.image_size), grid, band)

    @property
    def goal(self) -> Node:
        return self.grid[0] // 2, self.grid[1] // 2

    def node(self, x_px: float, y_px: float) -> Node:
        """The node holding pixel ``(x_px, y_px)`` (pixel index units: column, row; its centre is ``+ 0.5``)."""
        (width, height), (bw, bh) = self.image_size, self.goal_band_px
        return (
            _band_index(x_px + 0.5, width, bw / 2, self.grid[0]),
            _band_index(y_px + 0.5, height, bh / 2, self.grid[1]),
        )

    def observation(self, node: Node) -> np.ndarray:
        return grid_observation(node, self.grid)

    def goal_region_px(self) -> tuple[float, float, float, float]:
        """The goal node's region ``(left, top, right, bottom)`` in continuous pixel coordinates."""
        (width, height), (bw, bh) = self.image_size, self.goal_band_px
        return width / 2 - bw / 2, height / 2 - bh / 2, width / 2 + bw / 2, height / 2 + bh / 2


@dataclass(frozen=True)
class NavigationMapping:
    """Pan/tilt angles -> the navigation unit's grid.

    :param pan_range_deg: ``(min, max)`` pan (positive left); pan 0 (straight ahead) is the centre column.
    :param tilt_range_deg: ``(min, max)`` tilt (positive up); row ``0`` is the top of the range,
        row ``ny - 1`` (the goal row) the bottom.
    :param grid: the navigation unit's ``(nx, ny)``.
    :param tilt_exponent: the tilt cut: the edges between rows, counted from the lowest tilt, at fractions
        ``(k / ny) ** tilt_exponent`` of the tilt range (1: equal rows; above 1 the rows near the goal are
        narrower). Default the paper's, :data:`PAPER_TILT_CUT_EXPONENT`.
    :param image_size: the camera's ``(width, height)`` in pixels, for :meth:`landmark_angles`; None: the
        head's angles are used as they are.
    :param fov_deg: the camera's ``(horizontal, vertical)`` field of view, with ``image_size``.
    """

    pan_range_deg: tuple[float, float]
    tilt_range_deg: tuple[float, float]
    grid: Node
    image_size: tuple[int, int] | None = None
    fov_deg: tuple[float, float] | None = None
    tilt_exponent: float = PAPER_TILT_CUT_EXPONENT

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", check_grid(self.grid))
        exponent = self.tilt_exponent
        if isinstance(exponent, bool) or not isinstance(exponent, (int, float)) or not 0.25 <= exponent <= 4:
            raise ValueError(f"tilt_exponent must be a number in [0.25, 4], got {exponent!r}")
        for name, (low, high) in (("pan_range_deg", self.pan_range_deg), ("tilt_range_deg", self.tilt_range_deg)):
            if not low < high:
                raise ValueError(f"{name} must be (min, max) with min < max, got {(low, high)}")
        if (self.image_size is None) != (self.fov_deg is None):
            raise ValueError(
                f"image_size and fov_deg go together (both or neither), got {self.image_size} and {self.fov_deg}"
            )
        if self.image_size is not None:
            if len(self.image_size) != 2 or min(self.image_size) < 1:
                raise ValueError(f"image_size must be two positive pixel counts (width, height), got {self.image_size}")
            if len(self.fov_deg) != 2 or not all(0 < f < 180 for f in self.fov_deg):
                raise ValueError(f"fov_deg must be two angles in (0, 180) degrees, got {self.fov_deg}")

    @classmethod
    def from_profile(cls, profile, grid: Node, tilt_cut: str = "paper") -> NavigationMapping:
        """The mapping for a robot, with the tilt cut of that name (:data:`TILT_CUT_EXPONENTS`)."""
        if tilt_cut not in TILT_CUT_EXPONENTS:
            raise ValueError(f"tilt_cut must be one of {', '.join(TILT_CUT_EXPONENTS)}, got {tilt_cut!r}")
        camera = profile.camera
        return cls(
            tuple(camera.pan_range_deg),
            tuple(camera.tilt_range_deg),
            grid,
            tuple(int(v) for v in camera.image_size),
            (float(camera.hfov_deg), float(camera.vfov_deg)),
            TILT_CUT_EXPONENTS[tilt_cut],
        )

    def landmark_angles(self, pan_deg: float, tilt_deg: float, x_px: float, y_px: float) -> tuple[float, float]:
        """The pan and tilt that would put the landmark seen at pixel ``(x_px, y_px)`` in the image centre.

        The ray through the pixel (pinhole, principal point at the image centre, pixel centres at ``+ 0.5``)
        is turned by the head's pan (about the vertical) and tilt (positive up), and its pan and tilt are
        read back; for a centred landmark they are ``(pan_deg, tilt_deg)``. Without the camera's
        ``image_size`` and ``fov_deg``, or without a pixel (NaN), the head's angles are returned as given.
        """
        if self.image_size is None or math.isnan(x_px) or math.isnan(y_px):
            return float(pan_deg), float(tilt_deg)
        (width, height), (hfov, vfov) = self.image_size, self.fov_deg
        left = -(x_px + 0.5 - width / 2) / ((width / 2) / math.tan(math.radians(hfov) / 2))
        up = -(y_px + 0.5 - height / 2) / ((height / 2) / math.tan(math.radians(vfov) / 2))
        pan, tilt = math.radians(pan_deg), math.radians(tilt_deg)
        forward, up = math.cos(tilt) - up * math.sin(tilt), math.sin(tilt) + up * math.cos(tilt)  # tilt the ray
        x, y = forward * math.cos(pan) - left * math.sin(pan), forward * math.sin(pan) + left * math.cos(pan)
        return math.degrees(math.atan2(y, x)), math.degrees(math.atan2(up, math.hypot(x, y)))

    @property
    def goal(self) -> Node:
        return self.grid[0] // 2, self.grid[1] - 1

    @property
    def cell_deg(self) -> tuple[float, float]:
        """One node's extent ``(pan, tilt)`` in degrees: the tilt one the mean row's (rows differ unless
        ``tilt_exponent`` is 1)."""
        (p0, p1), (t0, t1) = self.pan_range_deg, self.tilt_range_deg
        return (p1 - p0) / self.grid[0], (t1 - t0) / self.grid[1]

    def _tilt_position(self, tilt_deg: float) -> float:
        """The tilt in row units, unrounded: row ``t`` spans ``[t, t + 1)``, row 0 at the top of the range."""
        low, high = self.tilt_range_deg
        fraction = min(max((tilt_deg - low) / (high - low), 0.0), 1.0)  # from the lowest tilt
        return self.grid[1] * (1.0 - fraction ** (1.0 / self.tilt_exponent))

    def node(self, pan_deg: float, tilt_deg: float) -> Node:
        pan_cell, _ = self.cell_deg
        nx, ny = self.grid
        p = _cell_index(-pan_deg, 0.0, pan_cell, nx)  # index grows to the right (negative pan)
        t = min(max(math.floor(self._tilt_position(tilt_deg)), 0), ny - 1)
        return p, t

    def sticky_node(self, pan_deg: float, tilt_deg: float, previous: Node | None, margin: float) -> Node:
        """:meth:`node` with hysteresis: on each axis, the ``previous`` node's index is kept while the angle is
        within ``margin`` node widths beyond that node's edges (a Schmitt trigger), so that the node does not
        flip back and forth while the angle hovers at an edge. The goal node has no hysteresis: the result is
        the goal exactly when :meth:`node` is (so the robot's goal-entry distance stays the goal node's edge).
        Nor has the goal's row: a direction in it is its own node, so that a landmark that has drifted out of the
        goal column by the time the robot is that close (parallax grows the nearer it gets) is turned to, where
        keeping the row above and the centre column would drive the robot on into the landmark.
        ``previous=None`` or ``margin=0``: :meth:`node`.
        """
        node = self.node(pan_deg, tilt_deg)
        if previous is None or margin <= 0 or node[1] == self.goal[1]:
            return node
        # column p spans [p - 0.5, p + 0.5) of the continuous node, row t spans [t, t + 1)
        pan_pos, tilt_pos = self.continuous_node(pan_deg, tilt_deg)
        keep_pan = previous[0] - 0.5 - margin <= pan_pos < previous[0] + 0.5 + margin
        keep_tilt = previous[1] - margin <= tilt_pos < previous[1] + 1 + margin
        sticky = (previous[0] if keep_pan else node[0]), (previous[1] if keep_tilt else node[1])
        return node if sticky == self.goal else sticky  # kept on one axis, moved on the other: not the goal

    def continuous_node(self, pan_deg: float, tilt_deg: float) -> tuple[float, float]:
        """The angles in node units, unrounded (centre of the goal column at pan 0; row ``t`` spans [t, t+1))."""
        pan_cell, _ = self.cell_deg
        return -pan_deg / pan_cell + self.grid[0] // 2, self._tilt_position(tilt_deg)

    @property
    def goal_tilt_boundary_deg(self) -> float:
        """The tilt below which the camera's orientation maps into the goal row (the row's upper edge)."""
        low, high = self.tilt_range_deg
        return low + (high - low) * (1.0 / self.grid[1]) ** self.tilt_exponent

    def observation(self, node: Node) -> np.ndarray:
        return grid_observation(node, self.grid)
