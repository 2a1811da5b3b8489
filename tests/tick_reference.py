"""The plain implementations of one control tick's simulated camera and landmark recognition: the code as it was
before the fast paths (``PinholeCamera.render``, ``LandmarkRecognizer.mask`` and ``detect``), kept verbatim as the
reference that ``tests/test_render_fast_path.py`` holds the fast paths exactly equal to, and that
``scripts/benchmark_tick.py`` times them against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from mac_envs.robots import SimulatedRobot
from mac_envs.robots.camera import _BACKGROUND_CACHE, _BOX_EDGES, _CLIP_M, PinholeCamera
from mac_envs.robots.world import Solid
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer


class ReferenceCamera(PinholeCamera):
    """:class:`PinholeCamera` with the plain renderer: a full depth buffer per frame; windows and backgrounds as
    they were."""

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
        h, w = self.height, self.width
        rot = np.asarray(rotation, dtype=np.float64)
        image = self._background(rot, floor_rgb, wall_rgb).copy()
        depth = None
        corners = np.stack([solid.corners for solid, _ in solids]) if solids else np.zeros((0, 8, 3))
        windows = self._pixel_windows((corners - position) @ rot)
        for (solid, rgb), window in zip(solids, windows):
            if window is None:
                continue
            r0, r1, c0, c1 = window
            ry, rz = self._ray_y[c0:c1], self._ray_z[r0:r1]
            dirs = rot[:, 0] + rz[:, None, None] * rot[:, 2] + ry[None, :, None] * rot[:, 1]
            t, shade = solid.intersect(position, dirs)
            if depth is None:
                depth = np.full((h, w), np.inf)
            window_depth = depth[r0:r1, c0:c1]
            hit = t < window_depth
            if not hit.any():
                continue
            window_depth[hit] = t[hit]
            patch = image[r0:r1, c0:c1]
            shaded = np.asarray(rgb, dtype=np.float64) * self.gain * shade[hit][:, None]
            patch[hit] = np.clip(np.rint(shaded), self._margin, 255 - self._margin).astype(np.uint8)
        if self._noise is not None:
            n = image.size
            start = int(self._rng.integers(0, self._noise.size - n))
            flat = image.reshape(-1)
            np.add(flat, self._noise[start : start + n], out=flat)
        return image


class ReferenceRecognizer(LandmarkRecognizer):
    """:class:`LandmarkRecognizer` with the plain mask (three-channel ``inRange``) and whole-frame labelling."""

    def mask(self, image: np.ndarray) -> np.ndarray:
        """The binary landmark mask (uint8, 255 = landmark colour) of an RGB image."""
        if not (
            isinstance(image, np.ndarray)
            and image.ndim == 3
            and image.shape[2] == 3
            and image.dtype == np.uint8
            and image.shape[0] > 0
            and image.shape[1] > 0
        ):
            raise ValueError(
                "image must be an (height, width, 3) uint8 RGB array, got "
                f"{type(image).__name__} {getattr(image, 'shape', None)} {getattr(image, 'dtype', None)}"
            )
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        low, high = self.hsv_low, self.hsv_high
        if low[0] <= high[0]:
            return cv2.inRange(hsv, low, high)
        upper = cv2.inRange(hsv, low, np.array([179, high[1], high[2]], dtype=np.uint8))
        lower = cv2.inRange(hsv, np.array([0, low[1], low[2]], dtype=np.uint8), high)
        return cv2.bitwise_or(upper, lower)

    def detect(self, image: np.ndarray) -> Detection:
        """The landmark's centre in ``image`` (the largest blob of the landmark colour), or not visible."""
        mask = self.mask(image)
        height, width = mask.shape
        count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if count <= 1:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        areas = stats[1:, cv2.CC_STAT_AREA]
        best = int(np.argmax(areas)) + 1
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < self.min_area_px:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        left, top, w, h = (int(v) for v in stats[best, :4])
        x, y = float(centroids[best, 0]), float(centroids[best, 1])
        # the blob touches the frame's edge: its centre is the fitted circle's with circle_fit (the fit itself is the
        # one implementation; only the labelling is the reference's)
        cropped = left == 0 or top == 0 or left + w == width or top + h == height
        if cropped and self.circle_fit:
            x, y = self._circle_centre(labels == best, (0, 0), (width, height), (x, y))
        return Detection(True, x, y, area, (width, height), (left, top, w, h), cropped=cropped)


def reference_robot(*args, **kwargs) -> SimulatedRobot:
    """A :class:`SimulatedRobot` (same arguments) whose camera renders with :class:`ReferenceCamera`: the same
    state, the same random generator."""
    robot = SimulatedRobot(*args, **kwargs)
    fast = robot.camera
    robot.camera = ReferenceCamera.__new__(ReferenceCamera)
    robot.camera.__dict__.update(fast.__dict__)
    return robot
