"""The pinhole camera: projects world points to pixels and renders the RGB image by ray casting.

Camera frame: x along the optical axis, y to the image's left, z to the image's top.
Pixel ``(col, row)`` has its centre at ``(col + 0.5, row + 0.5)``; the principal point is
the image centre ``(w / 2, h / 2)``. A ray through pixel ``(u, v)`` has the direction
``(1, -(u - w/2) / fx, -(v - h/2) / fy)`` in the camera frame, where
``fx = (w / 2) / tan(hfov / 2)`` and ``fy = (h / 2) / tan(vfov / 2)``.

What is per camera and what is per frame: the per-pixel ray components (one row vector,
one column vector) and the noise bank are computed once per camera. Per frame, the
background (floor below the horizon, wall above it) is one linear function of the pixel
coordinates, and each solid is ray-cast only inside the pixel rectangle its bounding box
projects to; a depth buffer resolves overlaps.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from mac_envs.platform import focal_length_px
from mac_envs.robots.world import Solid

#: Points closer than this to the camera plane count as "behind" for projection.
_NEAR_M = 1e-6
#: The plane that bounding boxes are clipped at before projecting them (metres in front of the camera).
_CLIP_M = 1e-3
#: The 12 edges of a box given as 8 corners ordered ``4 * ix + 2 * iy + iz``.
_BOX_EDGES = np.array([(i, i | bit) for bit in (4, 2, 1) for i in range(8) if not i & bit])
#: Backgrounds kept per camera orientation (pitch, roll): they do not depend on yaw.
_BACKGROUND_CACHE = 64


def camera_rotation(yaw_deg: float, pitch_deg: float, roll_deg: float = 0.0) -> np.ndarray:
    """
    The camera's orientation in the world: the columns are the camera's x, y, z axes in world coordinates.

    :param yaw_deg: counter-clockwise from the world's x axis, seen from above (heading + pan).
    :param pitch_deg: positive up (tilt).
    :param roll_deg: positive turns the image counter-clockwise as the camera sees it.
    """
    y, p, r = (math.radians(a) for a in (yaw_deg, pitch_deg, roll_deg))
    cy, sy, cp, sp, cr, sr = math.cos(y), math.sin(y), math.cos(p), math.sin(p), math.cos(r), math.sin(r)
    yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    pitch = np.array([[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]])
    roll = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return yaw @ pitch @ roll


@functools.lru_cache(maxsize=8)
def _noise_bank(n: int, std: float) -> np.ndarray:
    """
    Twice ``n`` Gaussian noise values (std ``std``, clipped at 3 std, rounded), as int8 bit patterns in uint8.

    One bank per image size and noise level, from a fixed seed, shared by all cameras: a frame's noise is the
    window of ``n`` values at an offset drawn from the camera's own generator, so frames differ, the same
    seed gives the same frames, and building a camera costs no noise generation.
    """
    margin = math.ceil(3 * std)
    draws = np.random.default_rng(20090101).standard_normal(2 * n, dtype=np.float32) * std
    bank = np.clip(np.rint(draws), -margin, margin).astype(np.int8).view(np.uint8)
    bank.setflags(write=False)
    return bank


class PinholeCamera:
    """
    A pinhole camera of a given resolution and field of view.

    :param image_size: ``(width, height)`` in pixels.
    :param hfov_deg: horizontal field of view.
    :param vfov_deg: vertical field of view.
    :param colour_gain_rgb: the sensor's colour response, multiplied into every colour.
    :param noise_std: per-pixel, per-channel Gaussian noise in grey levels (clipped at 3 sigma).
    :param rng: generator for each frame's noise draw.
    """

    def __init__(
        self,
        image_size: tuple[int, int],
        hfov_deg: float,
        vfov_deg: float,
        colour_gain_rgb: Sequence[float] = (1.0, 1.0, 1.0),
        noise_std: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.width, self.height = (int(s) for s in image_size)
        self.fx, self.fy = focal_length_px(self.width, hfov_deg), focal_length_px(self.height, vfov_deg)
        self.cx, self.cy = self.width / 2, self.height / 2
        self.gain = np.asarray(colour_gain_rgb, dtype=np.float64)
        # Per-pixel ray components in the camera frame (x component is 1).
        self._ray_y = -(np.arange(self.width) + 0.5 - self.cx) / self.fx
        self._ray_z = -(np.arange(self.height) + 0.5 - self.cy) / self.fy
        self._rng = rng if rng is not None else np.random.default_rng()
        self._backgrounds: dict[tuple, np.ndarray] = {}
        self._plain: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        # The depth buffer, kept between frames: only the pixel windows a frame wrote are reset to inf.
        self._depth = np.full((self.height, self.width), np.inf)
        self._dirty: list[tuple[int, int, int, int]] = []
        # Each solid colour times the gain (float64), per colour.
        self._gained: dict[tuple, np.ndarray] = {}
        # Colours are kept inside [margin, 255 - margin], so that adding the noise in uint8
        # (modular arithmetic) never wraps: one pass per frame, no clipping.
        self._margin = math.ceil(3 * noise_std)
        self._noise = _noise_bank(self.width * self.height * 3, noise_std) if noise_std > 0 else None

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """
        Pixel coordinates ``(..., 2)`` = ``(u, v)`` (column, row; continuous) of camera-frame points ``(..., 3)``.

        Points at or behind the camera plane give ``nan``.
        """
        x = points_cam[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(x > _NEAR_M, self.cx - self.fx * points_cam[..., 1] / x, np.nan)
            v = np.where(x > _NEAR_M, self.cy - self.fy * points_cam[..., 2] / x, np.nan)
        return np.stack([u, v], axis=-1)

    def colour(self, rgb: Sequence[float] | np.ndarray) -> np.ndarray:
        """A scene colour as this sensor records it (gain applied, kept clear of the noise's wrap-around)."""
        out = np.asarray(rgb, dtype=np.float64) * self.gain
        return np.clip(np.rint(out), self._margin, 255 - self._margin).astype(np.uint8)

    def _windows(self, u: np.ndarray, v: np.ndarray) -> list[tuple[int, int, int, int] | None]:
        """Per row of projected points ``u, v`` ``(n, k)``: the pixel rectangle ``(r0, r1, c0, c1)`` that holds
        them, or None if it is off the image."""
        c0 = np.maximum(np.floor(u.min(axis=1) - 0.5), 0).astype(int).tolist()
        c1 = np.minimum(np.ceil(u.max(axis=1) + 0.5), self.width).astype(int).tolist()
        r0 = np.maximum(np.floor(v.min(axis=1) - 0.5), 0).astype(int).tolist()
        r1 = np.minimum(np.ceil(v.max(axis=1) + 0.5), self.height).astype(int).tolist()
        return [(a, b, c, d) if a < b and c < d else None for a, b, c, d in zip(r0, r1, c0, c1)]

    def _pixel_windows(self, corners_cam: np.ndarray) -> list[tuple[int, int, int, int] | None]:
        """
        The pixel rectangles the solids may cover, from their bounding-box corners in the camera frame.

        :param corners_cam: ``(n_solids, 8, 3)``.
        :return: per solid ``(r0, r1, c0, c1)``, or None if it cannot be in the image.
        """
        x = corners_cam[..., 0]
        in_front = x > _CLIP_M
        depth = np.maximum(x, _CLIP_M)
        windows = self._windows(
            self.cx - self.fx * corners_cam[..., 1] / depth, self.cy - self.fy * corners_cam[..., 2] / depth
        )
        n_front = in_front.sum(axis=1)
        for i in np.flatnonzero(n_front < 8).tolist():
            if n_front[i] == 0:
                windows[i] = None
                continue
            # Clip the box at a plane just in front of the camera: its part in front is the hull of the
            # corners in front and of the points where the edges cross the plane.
            corners = corners_cam[i]
            a, b = corners[_BOX_EDGES[:, 0]], corners[_BOX_EDGES[:, 1]]
            xa, xb = a[:, 0], b[:, 0]
            crossing = (xa - _CLIP_M) * (xb - _CLIP_M) < 0
            s = (_CLIP_M - xa[crossing]) / (xb[crossing] - xa[crossing])
            cut = a[crossing] + s[:, None] * (b[crossing] - a[crossing])
            points = np.concatenate([corners[in_front[i]], cut])
            d = np.maximum(points[:, 0], _CLIP_M)
            windows[i] = self._windows(
                (self.cx - self.fx * points[:, 1] / d)[None], (self.cy - self.fy * points[:, 2] / d)[None]
            )[0]
        return windows

    def _background(self, rot: np.ndarray, floor_rgb: Sequence[int], wall_rgb: Sequence[int]) -> np.ndarray:
        """The floor below the horizon and the wall above it; cached per (pitch, roll, colours)."""
        key = (rot[2, 0], rot[2, 1], rot[2, 2], tuple(floor_rgb), tuple(wall_rgb))
        image = self._backgrounds.get(key)
        if image is None:
            # The z component of each pixel's world ray is linear in the pixel coordinates, so a row is all
            # floor or all wall unless the horizon crosses it: only the crossed rows need a per-pixel test.
            plain = self._plain.get((tuple(floor_rgb), tuple(wall_rgb)))
            if plain is None:
                floor, wall = self.colour(floor_rgb), self.colour(wall_rgb)
                shape = (self.height, self.width, 3)
                plain = (np.broadcast_to(floor, shape).copy(), np.broadcast_to(wall, shape).copy(), floor, wall)
                self._plain[(tuple(floor_rgb), tuple(wall_rgb))] = plain
            floor_image, wall_image, floor, wall = plain
            row_dz = rot[2, 0] + rot[2, 2] * self._ray_z
            col_dz = rot[2, 1] * self._ray_y
            lo, hi = row_dz + col_dz.min(), row_dz + col_dz.max()
            n_wall, n_floor = int(np.count_nonzero(lo >= 0)), int(np.count_nonzero(hi < 0))
            image = np.empty((self.height, self.width, 3), dtype=np.uint8)
            if rot[2, 2] > 0 and n_wall + n_floor <= self.height:
                # An upright camera: the wall rows on top, the floor rows at the bottom, the crossed ones between.
                image[:n_wall] = wall_image[:n_wall]
                image[self.height - n_floor :] = floor_image[self.height - n_floor :]
                crossed = slice(n_wall, self.height - n_floor)
            else:
                crossed = slice(0, self.height)
            if crossed.start < crossed.stop:
                below = (row_dz[crossed, None] + col_dz[None, :]) < 0
                image[crossed] = np.stack([wall, floor])[below.view(np.uint8)]
            if len(self._backgrounds) >= _BACKGROUND_CACHE:
                self._backgrounds.pop(next(iter(self._backgrounds)))
            self._backgrounds[key] = image
        return image

    def render(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        solids: Sequence[tuple[Solid, Sequence[int]]],
        floor_rgb: Sequence[int],
        wall_rgb: Sequence[int],
    ) -> np.ndarray:
        """
        Render one RGB frame.

        :param position: ``(3,)`` the optical centre in the world.
        :param rotation: ``(3, 3)`` from :func:`camera_rotation`.
        :param solids: ``(solid, rgb)`` pairs.
        :param floor_rgb: the floor's colour (z = 0, below the horizon).
        :param wall_rgb: the colour above the horizon.
        :return: ``(height, width, 3)`` uint8, row 0 at the top.
        """
        rot = np.asarray(rotation, dtype=np.float64)
        image = self._background(rot, floor_rgb, wall_rgb).copy()
        corners = np.stack([solid.corners for solid, _ in solids]) if solids else np.zeros((0, 8, 3))
        windows = self._pixel_windows((corners - position) @ rot)
        depth, dirty = self._depth, self._dirty
        for r0, r1, c0, c1 in dirty:
            depth[r0:r1, c0:c1] = np.inf
        dirty.clear()
        for (solid, rgb), window in zip(solids, windows):
            if window is None:
                continue
            r0, r1, c0, c1 = window
            ry, rz = self._ray_y[c0:c1], self._ray_z[r0:r1]
            dirs = rot[:, 0] + rz[:, None, None] * rot[:, 2] + ry[None, :, None] * rot[:, 1]
            t, shade = solid.intersect(position, dirs)
            window_depth = depth[r0:r1, c0:c1]
            hit = t < window_depth
            if not hit.any():
                continue
            dirty.append(window)
            window_depth[hit] = t[hit]
            gained = self._gained.get(key := tuple(rgb))
            if gained is None:
                gained = self._gained[key] = np.asarray(rgb, dtype=np.float64) * self.gain
            shaded = gained * shade[hit][:, None]
            image[r0:r1, c0:c1][hit] = np.clip(np.rint(shaded), self._margin, 255 - self._margin).astype(np.uint8)
        if self._noise is not None:
            n = image.size
            start = int(self._rng.integers(0, self._noise.size - n))
            flat = image.reshape(-1)
            np.add(flat, self._noise[start : start + n], out=flat)
        return image
