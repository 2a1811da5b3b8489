"""The simulated world: a floor, one coloured landmark, distractors, and the solids' ray intersections.

World frame: x forward at heading 0, y to the left, z up, metres; the floor is ``z = 0``.
Every solid answers the same two questions for the camera: where its bounding box is (to
find the pixels it may cover) and where a batch of rays hits it (``intersect``). Ray
directions need not be unit vectors; hit distances are in units of the direction's length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

RGB = tuple[int, int, int]

#: Direction towards the light (from above, slightly from the front-left), unit length.
LIGHT = np.array([0.4, 0.3, 0.866], dtype=np.float64) / np.linalg.norm([0.4, 0.3, 0.866])
#: Shading = AMBIENT + DIFFUSE * max(0, normal . LIGHT); between 0.5 and 1.
AMBIENT, DIFFUSE = 0.5, 0.5


def _shade(normal_dot_light: np.ndarray) -> np.ndarray:
    return AMBIENT + DIFFUSE * np.maximum(normal_dot_light, 0.0)


@dataclass(frozen=True)
class Sphere:
    """
    A ball.

    :param centre: ``(x, y, z)`` in metres.
    :param radius: metres.
    :param rgb: its colour under white light.
    """

    centre: tuple[float, float, float]
    radius: float
    rgb: RGB

    @property
    def footprint(self) -> tuple[float, float, float]:
        """``(x, y, radius)`` of the circle it covers on the floor (for collisions)."""
        return (self.centre[0], self.centre[1], self.radius)

    @cached_property
    def corners(self) -> np.ndarray:
        """The 8 corners of its axis-aligned bounding box, ``(8, 3)``."""
        return _box_corners(np.asarray(self.centre) - self.radius, np.asarray(self.centre) + self.radius)

    def intersect(self, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        :param origin: ``(3,)`` the rays' common origin.
        :param dirs: ``(..., 3)`` ray directions.
        :return: ``(t, shade)``: the hit distance (``inf`` on a miss) and the shading factor, both ``dirs.shape[:-1]``.
        """
        oc = origin - np.asarray(self.centre)
        a = np.einsum("...k,...k->...", dirs, dirs)
        half_b = dirs @ oc
        c = float(oc @ oc) - self.radius**2
        disc = half_b * half_b - a * c
        hit = disc >= 0
        t = np.where(hit, (-half_b - np.sqrt(np.where(hit, disc, 0.0))) / a, np.inf)
        t = np.where(t > 0, t, np.inf)
        t0 = np.where(np.isfinite(t), t, 0.0)
        normal_dot_light = (float(oc @ LIGHT) + t0 * (dirs @ LIGHT)) / self.radius
        return t, _shade(normal_dot_light)


@dataclass(frozen=True)
class Cylinder:
    """
    An upright cylinder standing on the floor.

    :param x: axis position.
    :param y: axis position.
    :param radius: metres.
    :param height: metres.
    :param rgb: its colour under white light.
    """

    x: float
    y: float
    radius: float
    height: float
    rgb: RGB

    @property
    def footprint(self) -> tuple[float, float, float]:
        """``(x, y, radius)`` of the circle it covers on the floor (for collisions)."""
        return (self.x, self.y, self.radius)

    @property
    def centre(self) -> tuple[float, float, float]:
        """Its centre, half-way up the axis."""
        return (self.x, self.y, self.height / 2)

    @cached_property
    def corners(self) -> np.ndarray:
        """The 8 corners of its axis-aligned bounding box, ``(8, 3)``."""
        r = self.radius
        return _box_corners(np.array([self.x - r, self.y - r, 0.0]), np.array([self.x + r, self.y + r, self.height]))

    def intersect(self, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`Sphere.intersect`: the side and the top cap."""
        ox, oy, oz = origin[0] - self.x, origin[1] - self.y, origin[2]
        dx, dy, dz = dirs[..., 0], dirs[..., 1], dirs[..., 2]
        a = dx * dx + dy * dy
        half_b = dx * ox + dy * oy
        c = ox * ox + oy * oy - self.radius**2
        disc = half_b * half_b - a * c
        ok = (disc >= 0) & (a > 0)
        with np.errstate(all="ignore"):
            t_side = np.where(ok, (-half_b - np.sqrt(np.where(ok, disc, 0.0))) / np.where(ok, a, 1.0), np.inf)
            z_side = oz + t_side * dz
            t_side = np.where((t_side > 0) & (z_side >= 0) & (z_side <= self.height), t_side, np.inf)
            t_top = np.where(dz != 0, (self.height - oz) / np.where(dz != 0, dz, 1.0), np.inf)
            t_top0 = np.where(np.isfinite(t_top), t_top, 0.0)
            px, py = ox + t_top0 * dx, oy + t_top0 * dy
            t_top = np.where((t_top > 0) & (px * px + py * py <= self.radius**2), t_top, np.inf)
        side = t_side <= t_top
        t = np.minimum(t_side, t_top)
        t_side0 = np.where(np.isfinite(t_side), t_side, 0.0)
        side_ndl = ((ox + t_side0 * dx) * LIGHT[0] + (oy + t_side0 * dy) * LIGHT[1]) / self.radius
        normal_dot_light = np.where(side, side_ndl, LIGHT[2])
        return t, _shade(normal_dot_light)


@dataclass(frozen=True)
class Box:
    """
    A box standing on the floor, turned by ``yaw_deg`` about its vertical axis (the robot's body).

    :param x: centre of its footprint.
    :param y: centre of its footprint.
    :param yaw_deg: rotation counter-clockwise seen from above.
    :param length: extent along its own x.
    :param width: extent along its own y.
    :param height: metres.
    :param rgb: its colour under white light.
    """

    x: float
    y: float
    yaw_deg: float
    length: float
    width: float
    height: float
    rgb: RGB

    @cached_property
    def corners(self) -> np.ndarray:
        """The 8 corners of the box itself, ``(8, 3)`` (their hull contains it)."""
        local = _box_corners(
            np.array([-self.length / 2, -self.width / 2, 0.0]), np.array([self.length / 2, self.width / 2, self.height])
        )
        c, s = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return local @ rot.T + np.array([self.x, self.y, 0.0])

    def intersect(self, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`Sphere.intersect` (slab method in the box's frame); flat faces, top lit, sides darker."""
        c, s = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
        rel = origin - np.array([self.x, self.y, 0.0])
        o = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]])
        d = np.stack([c * dirs[..., 0] + s * dirs[..., 1], -s * dirs[..., 0] + c * dirs[..., 1], dirs[..., 2]], -1)
        lo = np.array([-self.length / 2, -self.width / 2, 0.0])
        hi = np.array([self.length / 2, self.width / 2, self.height])
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / np.where(d == 0, 1e-30, d)
        t1, t2 = (lo - o) * inv, (hi - o) * inv
        t_near = np.minimum(t1, t2)
        t_enter = t_near.max(axis=-1)
        t_exit = np.maximum(t1, t2).min(axis=-1)
        t = np.where((t_exit >= t_enter) & (t_enter > 0), t_enter, np.inf)
        top = t_near.argmax(axis=-1) == 2
        return t, np.where(top, 1.0, 0.75)


Solid = Sphere | Cylinder | Box


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


#: The landmark's colour: a saturated orange (OpenCV hue about 12), like a RoboCup ball. Red would
#: straddle the hue circle's 0/179 seam, which one ``cv2.inRange`` interval cannot span.
LANDMARK_RGB: RGB = (240, 110, 20)
#: The landmark: a ball of this radius resting on the floor.
LANDMARK_RADIUS_M = 0.05


@dataclass(frozen=True)
class World:
    """
    The scene the simulated camera sees.

    :param landmark: the coloured landmark.
    :param distractors: other solids, of other colours.
    :param floor_rgb: the floor's colour (grey, unsaturated).
    :param wall_rgb: what the camera sees above the horizon.
    :param body_rgb: the robot body's colour.
    """

    landmark: Sphere | Cylinder
    distractors: tuple[Solid, ...] = ()
    floor_rgb: RGB = (125, 122, 118)
    wall_rgb: RGB = (205, 205, 200)
    body_rgb: RGB = (60, 60, 66)
    obstacles: tuple[tuple[float, float, float], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        footprints = [self.landmark.footprint] + [d.footprint for d in self.distractors if hasattr(d, "footprint")]
        object.__setattr__(self, "obstacles", tuple(footprints))

    @classmethod
    def around(cls, landmark_x: float, landmark_y: float, distractors: bool = True) -> World:
        """
        The default world: the orange ball at ``(landmark_x, landmark_y)`` and two distractors beyond it.

        The distractors stand 1 m farther from the origin than the landmark, at +-35 deg of its bearing
        from the origin: a blue cylinder (OpenCV hue about 112) and a green ball (hue about 64). They are
        in view during pan sweeps but never on the straight way from the origin to the landmark.

        :param landmark_x: the landmark's centre, metres.
        :param landmark_y: the landmark's centre, metres.
        :param distractors: ``False`` for the landmark alone.
        """
        landmark = Sphere((landmark_x, landmark_y, LANDMARK_RADIUS_M), LANDMARK_RADIUS_M, LANDMARK_RGB)
        if not distractors:
            return cls(landmark)
        reach = math.hypot(landmark_x, landmark_y) + 1.0
        bearing = math.atan2(landmark_y, landmark_x)
        b1, b2 = bearing + math.radians(35), bearing - math.radians(35)
        blue = Cylinder(reach * math.cos(b1), reach * math.sin(b1), 0.06, 0.30, (40, 80, 200))
        green = Sphere((reach * math.cos(b2), reach * math.sin(b2), 0.07), 0.07, (50, 160, 70))
        return cls(landmark, (blue, green))
