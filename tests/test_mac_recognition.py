"""Direct tests of the landmark recognition unit (sb3_mac.mac.recognition): colour thresholds in OpenCV HSV, the
largest connected component's centroid, "not visible" as a value, and the input it accepts."""

import math

import cv2
import numpy as np
import pytest

from mac_envs.robots import SimulatedRobot
from sb3_mac.mac import Detection, LandmarkRecognizer

RED = (220, 20, 20)  # RGB; OpenCV hue 0
W, H = 120, 90


def _red():
    return LandmarkRecognizer((0, 150, 100), (10, 255, 255))


def _image(w=W, h=H, grey=80):
    return np.full((h, w, 3), grey, dtype=np.uint8)


def _hue(rgb):
    return int(cv2.cvtColor(np.array([[rgb]], dtype=np.uint8), cv2.COLOR_RGB2HSV)[0, 0, 0])


def _saturated_colours():
    """Fully saturated, bright RGB colours all round the hue circle (every OpenCV hue 0..179 at least once)."""
    colours = []
    for k in range(0, 256, 3):
        colours += [(255, k, 0), (255 - k, 255, 0), (0, 255, k), (0, 255 - k, 255), (k, 0, 255), (255, 0, 255 - k)]
    return colours


@pytest.mark.parametrize(
    "left, top, width, height",
    [(60, 20, 11, 11), (0, 0, 4, 6), (W - 7, H - 3, 7, 3), (30, 50, 10, 1), (5, 5, 1, 20), (90, 0, 30, 90)],
)
def test_the_centroid_of_a_rectangle_is_its_centre(left, top, width, height):
    image = _image()
    image[top : top + height, left : left + width] = RED
    detection = _red().detect(image)
    assert detection.visible and detection.area_px == width * height
    assert (detection.x_px, detection.y_px) == pytest.approx((left + (width - 1) / 2, top + (height - 1) / 2))
    assert detection.bbox == (left, top, width, height) and detection.image_size == (W, H)


@pytest.mark.parametrize("centre, radius", [((40, 30), 8), ((100, 70), 5), ((61, 45), 20)])
def test_the_centroid_of_a_disc_is_its_centre_to_a_pixel(centre, radius):
    image = _image()
    cv2.circle(image, centre, radius, RED, thickness=-1)
    detection = _red().detect(image)
    assert detection.visible
    assert abs(detection.x_px - centre[0]) <= 1 and abs(detection.y_px - centre[1]) <= 1
    assert detection.area_px == pytest.approx(math.pi * radius**2, rel=0.15)


def test_the_pixel_error_is_the_distance_to_the_image_centre():
    image = _image()
    image[10:13, 20:23] = RED  # centre (21, 11)
    detection = _red().detect(image)
    assert detection.pixel_error == pytest.approx(math.hypot(21 - (W - 1) / 2, 11 - (H - 1) / 2))
    full = _red().detect(np.full((H, W, 3), RED, dtype=np.uint8))
    assert full.area_px == W * H and (full.x_px, full.y_px) == pytest.approx(((W - 1) / 2, (H - 1) / 2))
    assert full.pixel_error == pytest.approx(0.0, abs=1e-9) and full.normalised == pytest.approx((0.5, 0.5))


@pytest.mark.parametrize("swap", [False, True])
def test_the_largest_component_wins_wherever_it_is(swap):
    small, large = ((5, 5, 4, 4), (70, 40, 9, 7)) if not swap else ((70, 40, 4, 4), (5, 5, 9, 7))
    image = _image()
    for left, top, width, height in (small, large):
        image[top : top + height, left : left + width] = RED
    detection = _red().detect(image)
    left, top, width, height = large
    assert detection.area_px == width * height and detection.bbox == large
    assert (detection.x_px, detection.y_px) == pytest.approx((left + (width - 1) / 2, top + (height - 1) / 2))


def test_diagonal_neighbours_are_one_component_and_a_gap_splits_them():
    """The components are 8-connected: squares touching at a corner are one blob; one pixel apart, two."""
    touching = _image()
    touching[10:14, 10:14] = RED
    touching[14:18, 14:18] = RED
    detection = _red().detect(touching)
    assert detection.area_px == 32 and detection.bbox == (10, 10, 8, 8)
    assert (detection.x_px, detection.y_px) == pytest.approx((13.5, 13.5))
    apart = _image()
    apart[10:14, 10:14] = RED
    apart[15:19, 15:20] = RED  # one pixel gap; the larger (4 x 5)
    detection = _red().detect(apart)
    assert detection.area_px == 20 and detection.bbox == (15, 15, 5, 4)


@pytest.mark.parametrize("min_area", [1, 3, 10])
def test_blobs_smaller_than_min_area_are_noise(min_area):
    recognizer = LandmarkRecognizer((0, 150, 100), (10, 255, 255), min_area_px=min_area)
    at_least = _image()
    at_least[40, 30 : 30 + min_area] = RED
    assert recognizer.detect(at_least).visible and recognizer.detect(at_least).area_px == min_area
    if min_area > 1:
        below = _image()
        below[40, 30 : 30 + min_area - 1] = RED
        below[10, 10 : 10 + min_area - 1] = RED  # two blobs, each too small: not visible (not summed)
        detection = recognizer.detect(below)
        assert not detection.visible and detection.area_px == 0


def test_the_image_is_read_as_rgb_not_bgr():
    image = _image()
    image[10:20, 10:20] = (20, 20, 220)  # blue in RGB (red if it were read as BGR)
    assert not _red().detect(image).visible
    image[50:60, 50:60] = RED
    assert _red().detect(image).bbox == (50, 50, 10, 10)


def test_a_hue_range_through_zero_wraps_for_red():
    """hsv_low H 170 > hsv_high H 10: the hue range is 170..179 and 0..10; every other hue is outside."""
    recognizer = LandmarkRecognizer((170, 100, 100), (10, 255, 255))
    seen = set()
    for rgb in _saturated_colours():
        hue = _hue(rgb)
        image = _image()
        image[30:40, 30:40] = rgb
        assert recognizer.detect(image).visible == (hue >= 170 or hue <= 10), (rgb, hue)
        seen.add(hue)
    assert {0, 5, 10, 11, 169, 170, 175, 179} <= seen  # the edges were tried
    pale = _image()
    pale[30:40, 30:40] = (255, 200, 200)  # hue 0 but saturation 55 < 100: the S bound holds in the wrap too
    assert _hue((255, 200, 200)) == 0 and not recognizer.detect(pale).visible
    dark = _image()
    dark[30:40, 30:40] = (60, 0, 0)  # hue 0 but value 60 < 100
    assert not recognizer.detect(dark).visible


def test_a_hue_range_without_wrap_is_an_interval():
    recognizer = LandmarkRecognizer((100, 100, 100), (130, 255, 255))
    for rgb in _saturated_colours():
        hue = _hue(rgb)
        image = _image()
        image[30:40, 30:40] = rgb
        assert recognizer.detect(image).visible == (100 <= hue <= 130), (rgb, hue)


def test_mask_marks_exactly_the_landmark_pixels():
    image = _image()
    image[20:25, 40:48] = RED
    mask = _red().mask(image)
    assert mask.dtype == np.uint8 and mask.shape == (H, W)
    expected = np.zeros((H, W), dtype=np.uint8)
    expected[20:25, 40:48] = 255
    np.testing.assert_array_equal(mask, expected)


@pytest.mark.parametrize("x, y", [(0, 0), (W - 1, 0), (0, H - 1), (W - 1, H - 1), (37, 61)])
def test_normalised_is_the_pixel_centre_over_the_size_within_the_unit_square(x, y):
    recognizer = LandmarkRecognizer((0, 150, 100), (10, 255, 255), min_area_px=1)
    image = _image()
    image[y, x] = RED
    detection = recognizer.detect(image)
    assert detection.visible and detection.area_px == 1
    nx, ny = detection.normalised
    assert (nx, ny) == pytest.approx(((x + 0.5) / W, (y + 0.5) / H))
    assert 0.0 <= nx <= 1.0 and 0.0 <= ny <= 1.0


@pytest.mark.parametrize("grey", [0, 80, 255])
def test_a_blank_image_is_not_visible(grey):
    detection = _red().detect(_image(grey=grey))
    assert detection == Detection(False, detection.x_px, detection.y_px, 0, (W, H), None)
    assert math.isnan(detection.x_px) and math.isnan(detection.y_px)
    assert all(math.isnan(v) for v in detection.normalised) and math.isnan(detection.pixel_error)


@pytest.mark.parametrize(
    "image",
    [
        np.zeros((H, W, 3), dtype=np.float32),
        np.zeros((H, W, 3), dtype=np.uint16),
        np.zeros((H, W), dtype=np.uint8),
        np.zeros((H, W, 4), dtype=np.uint8),
        np.zeros((H, W, 3, 1), dtype=np.uint8),
        np.zeros((H, W, 3), dtype=np.uint8).tolist(),
        None,
    ],
    ids=["float32", "uint16", "grey", "rgba", "4d", "list", "none"],
)
def test_a_bad_image_raises_a_value_error_naming_what_was_expected(image):
    with pytest.raises(ValueError, match=r"\(height, width, 3\) uint8 RGB"):
        _red().detect(image)
    with pytest.raises(ValueError, match=r"\(height, width, 3\) uint8 RGB"):
        _red().mask(image)


@pytest.mark.parametrize("shape", [(0, 0, 3), (1, 0, 3)])
def test_an_empty_image_raises_a_value_error(shape):
    with pytest.raises(ValueError, match=r"\(height, width, 3\) uint8 RGB"):
        _red().detect(np.zeros(shape, dtype=np.uint8))


@pytest.mark.parametrize(
    "low, high, match",
    [
        ((180, 150, 100), (10, 255, 255), "hsv_low must be three OpenCV HSV values"),
        ((0, 150, 100), (10, 256, 255), "hsv_high must be three OpenCV HSV values"),
        ((0, -1, 100), (10, 255, 255), "hsv_low"),
        ((0, 150), (10, 255, 255), "hsv_low"),
        ((0, 200, 100), (10, 150, 255), "higher saturation"),
        ((0, 150, 200), (10, 255, 100), "higher value"),
    ],
)
def test_bad_thresholds_raise_a_value_error_naming_the_bound(low, high, match):
    with pytest.raises(ValueError, match=match):
        LandmarkRecognizer(low, high)


def test_min_area_below_one_is_refused():
    with pytest.raises(ValueError, match="min_area_px must be >= 1"):
        LandmarkRecognizer((0, 150, 100), (10, 255, 255), min_area_px=0)


@pytest.mark.parametrize("bearing", [0.0, 15.0, -15.0])
def test_the_profiles_thresholds_find_the_simulated_ball_at_its_projected_centre(bearing):
    robot = SimulatedRobot("peoplebot", landmark_bearing_deg=bearing, seed=0)
    recognizer = LandmarkRecognizer.from_profile(robot.platform)
    assert tuple(recognizer.hsv_low) == tuple(robot.platform.landmark.hsv_low)
    assert tuple(recognizer.hsv_high) == tuple(robot.platform.landmark.hsv_high)
    detection = recognizer.detect(robot.read_image())
    u, v = robot.landmark_pixel()  # continuous coordinates: pixel index + 0.5
    assert detection.visible
    assert abs(detection.x_px + 0.5 - u) <= 1 and abs(detection.y_px + 0.5 - v) <= 1


# --- a landmark cut off by the frame's edge (circle_fit, ours) ------------------------------------------------


def _fitting():
    return LandmarkRecognizer((0, 150, 100), (10, 255, 255), circle_fit=True)


@pytest.mark.parametrize(
    "centre, radius",
    [
        ((-10, 45), 30),  # two thirds cut off at the left edge: centre outside the frame
        ((60, 95), 25),  # the lower part below the bottom edge
        ((60, 50), 52),  # taller than the frame: cut at the top and (more) at the bottom
        ((118, 2), 20),  # a corner: cut at the right and at the top
    ],
)
def test_a_cropped_disc_is_centred_by_its_circle_and_its_centroid_is_pulled_inward(centre, radius):
    image = _image()
    cv2.circle(image, centre, radius, RED, thickness=-1)
    plain, fitted = _red().detect(image), _fitting().detect(image)
    assert plain.cropped and fitted.cropped
    assert (plain.area_px, plain.bbox) == (fitted.area_px, fitted.bbox)  # the same blob, only its centre differs
    expected = (min(max(centre[0], 0), W - 1), min(max(centre[1], 0), H - 1))  # clamped into the frame
    # to a pixel and a half: the fit reads the rasterised outline's pixel centres
    assert abs(fitted.x_px - expected[0]) <= 1.5 and abs(fitted.y_px - expected[1]) <= 1.5
    # the centroid of what is left lies inside the true centre, more than two pixels off
    assert math.hypot(plain.x_px - centre[0], plain.y_px - centre[1]) > 2.0
    assert math.hypot(plain.x_px - expected[0], plain.y_px - expected[1]) > math.hypot(
        fitted.x_px - expected[0], fitted.y_px - expected[1]
    )


@pytest.mark.parametrize("centre, radius", [((40, 30), 8), ((61, 45), 20), ((30, 30), 29)])
def test_a_disc_inside_the_frame_keeps_its_centroid_exactly_with_circle_fit(centre, radius):
    image = _image()
    cv2.circle(image, centre, radius, RED, thickness=-1)
    plain, fitted = _red().detect(image), _fitting().detect(image)
    assert not plain.cropped and plain == fitted  # the paper's centroid, bit for bit


def test_a_sliver_at_the_edge_keeps_its_centroid_too_few_points_fix_no_circle():
    image = _image()
    image[40:44, 0:2] = RED  # 8 pixels at the left edge: an outline of fewer than CIRCLE_FIT_MIN_POINTS inside
    plain, fitted = _red().detect(image), _fitting().detect(image)
    assert plain.cropped and (fitted.x_px, fitted.y_px) == (plain.x_px, plain.y_px)


def test_circle_fit_takes_the_largest_blob_only_and_both_labelling_paths_agree():
    image = _image()
    cv2.circle(image, (-5, 45), 30, RED, thickness=-1)  # the largest, cropped
    cv2.circle(image, (90, 20), 6, RED, thickness=-1)  # a smaller one elsewhere, whose outline must not count
    fitted = _fitting().detect(image)
    assert abs(fitted.x_px - 0) <= 1.0 and abs(fitted.y_px - 45) <= 1.0
    whole = _fitting()._detect_in_frame(_fitting().mask(image))  # the path that labels the whole frame
    assert (whole.x_px, whole.y_px) == pytest.approx((fitted.x_px, fitted.y_px), abs=1e-9)
    assert (whole.bbox, whole.cropped) == (fitted.bbox, fitted.cropped)


def test_fit_circle_is_exact_on_a_circle_and_refuses_points_that_fix_none():
    from sb3_mac.mac.recognition import fit_circle

    angles = np.linspace(0.3, 2.0, 9)  # a short arc only
    x, y, r = fit_circle(np.column_stack([3.0 + 7.5 * np.cos(angles), -2.0 + 7.5 * np.sin(angles)]))
    assert (x, y, r) == pytest.approx((3.0, -2.0, 7.5), abs=1e-9)
    assert fit_circle(np.array([[0.0, 0.0], [1.0, 1.0]])) is None  # two points
    assert fit_circle(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])) is None  # a line
    with pytest.raises(ValueError, match=r"points must be an \(n, 2\) array, got shape \(3,\)"):
        fit_circle(np.zeros(3))
    with pytest.raises(ValueError, match="circle_fit must be True or False, got 1"):
        LandmarkRecognizer((0, 150, 100), (10, 255, 255), circle_fit=1)
