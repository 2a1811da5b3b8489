"""The landmark recognition unit (Fig. 5): colour-threshold segmentation with OpenCV.

As the paper constrains it, the segmentation code is the same on every robot and only the
threshold values, given at construction, are per camera.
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
    """

    visible: bool
    x_px: float
    y_px: float
    area_px: int
    image_size: tuple[int, int]
    bbox: tuple[int, int, int, int] | None = None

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
    """

    def __init__(self, hsv_low: tuple[int, int, int], hsv_high: tuple[int, int, int], min_area_px: int = 3) -> None:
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

    @classmethod
    def from_profile(cls, profile) -> LandmarkRecognizer:
        """The recognizer with the thresholds of ``profile.landmark``."""
        return cls(tuple(profile.landmark.hsv_low), tuple(profile.landmark.hsv_high))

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
        count, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if count <= 1:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        areas = stats[1:, cv2.CC_STAT_AREA]
        best = int(np.argmax(areas)) + 1
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < self.min_area_px:
            return Detection(False, math.nan, math.nan, 0, (width, height))
        left, top, w, h = (int(v) for v in stats[best, :4])
        x, y = centroids[best]
        return Detection(True, float(x), float(y), area, (width, height), (left, top, w, h))
