"""The landmark recognition unit (Fig. 5): colour-threshold segmentation with OpenCV.

As the paper constrains it, the segmentation code is the same on every robot and only the
threshold values, given at construction, are per camera.

The landmark's centre is the largest blob's centroid (the paper's "centre point of the landmark"). Where the blob
touches the frame's edge, the frame cuts the landmark off and the centroid of what is left lies inside the true
centre, toward the middle of the image: a camera that centres it stops short, and a camera that is already past
the landmark's centre turns back. Near the landmark, where the ball fills the image (a low, narrow camera at its
goal-entry distance), every offset crops it and pulls the centroid off the ball's centre (measured in
docs/simulator_gaps.md, "Near the goal"). With ``circle_fit`` (ours,
:class:`~sb3_mac.mac.options.ControllerOptions`), a cropped blob's centre is the centre of the circle fitted to its
outline's points inside the frame (:func:`fit_circle`), as the landmark is a ball; an uncropped blob keeps its
centroid exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Detection:
    """What recognition saw in one frame. "Not visible" is a value (``visible=False``), not an exception.

    :param visible: whether a landmark blob was found.
    :param x_px: the blob's centre column (pixel index units; NaN when not visible).
    :param y_px: the blob's centre row (NaN when not visible).
    :param area_px: the blob's area in pixels (0 when not visible).
    :param image_size: ``(width, height)`` of the frame.
    :param bbox: ``(left, top, width, height)`` of the blob, or None.
    :param cropped: whether the blob touches the frame's edge (the landmark may be cut off there).
    """

    visible: bool
    x_px: float
    y_px: float
    area_px: int
    image_size: tuple[int, int]
    bbox: tuple[int, int, int, int] | None = None
    cropped: bool = False

    @property
    def normalised(self) -> tuple[float, float]:
        """The centre as ``(x / width, y / height)`` in ``[0, 1]`` (NaN when not visible)."""
        width, height = self.image_size
        return (self.x_px + 0.5) / width, (self.y_px + 0.5) / height

    @property
    def pixel_error(self) -> float:
        """Pixel distance from the blob's centre to the image's centre (the paper's "Dist"); NaN if not visible."""
        if not self.visible:
            return math.nan
        width, height = self.image_size
        return math.hypot(self.x_px - (width - 1) / 2, self.y_px - (height - 1) / 2)


#: The fewest outline points inside the frame that :func:`fit_circle` is given for a cropped blob; with fewer, the
#: blob keeps its centroid (a few pixels of arc do not fix a circle).
CIRCLE_FIT_MIN_POINTS = 12


def fit_circle(points: np.ndarray) -> tuple[float, float, float] | None:
    """The least-squares circle through 2-D points: Kåsa's algebraic fit, ``x² + y² = 2 a x + 2 b y + c`` solved
    for ``(a, b, c)`` by linear least squares, centre ``(a, b)``, radius ``sqrt(c + a² + b²)``. It needs no starting
    guess and is exact for points on a circle; on an arc it is unbiased for noise that is small against the
    radius.

    :param points: ``(n, 2)`` array of ``(x, y)``.
    :return: ``(x_centre, y_centre, radius)``, or None if the points do not fix a circle (fewer than 3, all on a
        line, or a non-finite solution).
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points must be an (n, 2) array, got shape {points.shape}")
    if len(points) < 3:
        return None
    # Centred on the mean for conditioning; the solution is shifted back.
    mean = points.mean(axis=0)
    x, y = (points - mean).T
    design = np.column_stack([2.0 * x, 2.0 * y, np.ones(len(x))])
    solution, _, rank, _ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    if rank < 3:
        return None
    a, b, c = (float(v) for v in solution)
    squared = c + a * a + b * b
    if not (math.isfinite(squared) and squared > 0.0):
        return None
    return (a + float(mean[0]), b + float(mean[1]), math.sqrt(squared))


def _touches_edge(left: int, top: int, w: int, h: int, width: int, height: int) -> bool:
    return left == 0 or top == 0 or left + w == width or top + h == height


def _check_hsv(name: str, value: tuple[int, int, int]) -> np.ndarray:
    array = np.asarray(value)
    if array.shape != (3,) or not np.all((array >= 0) & (array <= np.array([179, 255, 255]))):
        raise ValueError(f"{name} must be three OpenCV HSV values (H 0-179, S 0-255, V 0-255), got {value!r}")
    return array.astype(np.uint8)


class LandmarkRecognizer:
    """Find the landmark by colour: ``cv2.inRange`` in HSV, then the largest connected component.

    :param hsv_low: lower OpenCV HSV bound ``(H 0-179, S, V)``.
    :param hsv_high: upper bound. If ``hsv_low`` has the larger hue, the hue range wraps
        through 0 (for reds: e.g. low H 170, high H 10).
    :param min_area_px: blobs smaller than this are noise ("not visible").
    :param circle_fit: a blob cut off by the frame's edge is centred by :func:`fit_circle` on its outline inside
        the frame instead of by its centroid (ours; see the module docstring).
    """

    def __init__(
        self,
        hsv_low: tuple[int, int, int],
        hsv_high: tuple[int, int, int],
        min_area_px: int = 3,
        circle_fit: bool = False,
    ) -> None:
        self.hsv_low = _check_hsv("hsv_low", hsv_low)
        self.hsv_high = _check_hsv("hsv_high", hsv_high)
        for channel, name in ((1, "saturation"), (2, "value")):
            if self.hsv_low[channel] > self.hsv_high[channel]:
                raise ValueError(
                    f"hsv_low {tuple(hsv_low)} has a higher {name} than hsv_high {tuple(hsv_high)}; "
                    "expected low <= high"
                )
        if min_area_px < 1:
            raise ValueError(f"min_area_px must be >= 1, got {min_area_px}")
        self.min_area_px = int(min_area_px)
        if not isinstance(circle_fit, bool):
            raise ValueError(f"circle_fit must be True or False, got {circle_fit!r}")
        self.circle_fit = circle_fit
        self._bounds_key: tuple | None = None
        self._bounds: list[tuple[np.ndarray, np.ndarray]] = []

    @classmethod
    def from_profile(cls, profile, circle_fit: bool = False) -> LandmarkRecognizer:
        """The recognizer with the thresholds of ``profile.landmark``.

        :param profile: a platform spec or profile.
        :param circle_fit: see the class.
        """
        return cls(tuple(profile.landmark.hsv_low), tuple(profile.landmark.hsv_high), circle_fit=circle_fit)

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
        height, width = hsv.shape[:2]
        mask = None
        for low, high in self._channel_bounds(height, width):
            # Each channel against its own bound in one single-channel pass (OpenCV's three-channel inRange is
            # several times slower), then a pixel is in only if all three channels are: 255 in every channel.
            channels = cv2.inRange(hsv.reshape(height, width * 3), low, high).reshape(height, width, 3)
            _, inside = cv2.threshold(cv2.cvtColor(channels, cv2.COLOR_RGB2GRAY), 254, 255, cv2.THRESH_BINARY)
            mask = inside if mask is None else cv2.bitwise_or(mask, inside)
        return mask

    def _channel_bounds(self, height: int, width: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """The HSV intervals (one, or two for a hue range through 0) as per-element bounds of a
        ``(height, width * 3)`` view of the HSV image; kept per image size and thresholds.

        The grey of a pixel whose three channels are each 0 or 255 is 255 only when all three are 255
        (OpenCV's integer weights sum to 2^14; two channels give at most 226): a threshold at 254 reads it
        as the three-channel ``inRange``.
        """
        low, high = self.hsv_low, self.hsv_high
        key = (height, width, low.tobytes(), high.tobytes())
        if self._bounds_key != key:
            if low[0] <= high[0]:
                intervals = [(low, high)]
            else:
                intervals = [(low, np.array([179, high[1], high[2]])), (np.array([0, low[1], low[2]]), high)]
            self._bounds = [
                tuple(np.tile(np.asarray(b, dtype=np.uint8), (height, width)) for b in interval)
                for interval in intervals
            ]
            self._bounds_key = key
        return self._bounds

    def detect(self, image: np.ndarray) -> Detection:
        """The landmark's centre in ``image`` (the largest blob of the landmark colour), or not visible.

        The components are labelled only inside the rectangle that holds every mask pixel: labelling the
        whole frame costs about a millisecond even when it is empty. The result is the whole frame's: the
        components, their areas and boxes are the same; the centroid is the whole frame's exactly (the
        rectangle's pixel-coordinate sums are integers, shifted by the rectangle's corner before dividing,
        as OpenCV divides them); a tie for the largest blob is settled on the whole frame, in its label order.
        """
        mask = self.mask(image)
        height, width = mask.shape
        left, top, w, h = cv2.boundingRect(mask)
        if w == 0 or h == 0:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        _, labels, stats, centroids = cv2.connectedComponentsWithStats(
            mask[top : top + h, left : left + w], connectivity=8
        )
        areas = stats[1:, cv2.CC_STAT_AREA]
        best = int(np.argmax(areas)) + 1
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < self.min_area_px:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        if np.count_nonzero(areas == area) > 1:
            return self._detect_in_frame(mask)
        x0, y0, bw, bh = (int(v) for v in stats[best, :4])
        # The rectangle's centroid is sum / area, correctly rounded: sum is recovered exactly (far below 2^52).
        sum_x = round(float(centroids[best, 0]) * area) + left * area
        sum_y = round(float(centroids[best, 1]) * area) + top * area
        box = (x0 + left, y0 + top, bw, bh)
        if not _touches_edge(*box, width, height):
            return Detection(True, sum_x / area, sum_y / area, area, (width, height), box)
        centre = (sum_x / area, sum_y / area)
        if self.circle_fit:
            centre = self._circle_centre(labels == best, (left, top), (width, height), centre)
        return Detection(True, centre[0], centre[1], area, (width, height), box, cropped=True)

    @staticmethod
    def _circle_centre(
        blob: np.ndarray, corner: tuple[int, int], size: tuple[int, int], centroid: tuple[float, float]
    ) -> tuple[float, float]:
        """A cropped blob's centre: :func:`fit_circle` on its outline's pixels that are not on the frame's edge
        (in frame pixel indices), clamped into the frame; the centroid where fewer than
        :data:`CIRCLE_FIT_MIN_POINTS` such pixels remain or they fix no circle.

        :param blob: the blob's pixels (bool) in a rectangle of the frame whose top-left pixel is ``corner``.
        :param size: the frame's ``(width, height)``.
        :param centroid: the blob's centroid (frame pixel indices).
        """
        contours, _ = cv2.findContours(blob.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        outline = np.concatenate([c[:, 0, :] for c in contours]).astype(float) + corner
        width, height = size
        x, y = outline[:, 0], outline[:, 1]
        inside = outline[(x > 0) & (x < width - 1) & (y > 0) & (y < height - 1)]
        circle = fit_circle(inside) if len(inside) >= CIRCLE_FIT_MIN_POINTS else None
        if circle is None:
            return centroid
        return (min(max(circle[0], 0.0), width - 1.0), min(max(circle[1], 0.0), height - 1.0))

    def _detect_in_frame(self, mask: np.ndarray) -> Detection:
        """:meth:`detect` on the whole frame's mask (the components labelled in the frame's order)."""
        height, width = mask.shape
        count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if count <= 1:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        areas = stats[1:, cv2.CC_STAT_AREA]
        best = int(np.argmax(areas)) + 1
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < self.min_area_px:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        box = tuple(int(v) for v in stats[best, :4])
        centre = (float(centroids[best, 0]), float(centroids[best, 1]))
        if not _touches_edge(*box, width, height):
            return Detection(True, centre[0], centre[1], area, (width, height), box)
        if self.circle_fit:
            centre = self._circle_centre(labels == best, (0, 0), (width, height), centre)
        return Detection(True, centre[0], centre[1], area, (width, height), box, cropped=True)
