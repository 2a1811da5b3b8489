"""The fast paths of one control tick are the plain implementations, bit for bit: the simulated camera's images
(``PinholeCamera.render``), the landmark masks and detections (``LandmarkRecognizer``) and whole MAC runs, against
the reference code in ``tests/tick_reference.py``, on all three shipped profiles and several seeds."""

import dataclasses
import itertools

import numpy as np
import pytest
from fake_robot import OracleUnit
from tick_reference import ReferenceRecognizer, reference_robot

import sb3_mac.mac.controller as controller_module
from mac_envs.robots import SimulatedRobot, load_profile
from sb3_mac.mac import LandmarkRecognizer, MACController

SHIPPED = ("peoplebot", "aibo", "minibot")


def _same_detection(a, b):
    # repr round-trips floats exactly; NaN (not visible) compares by its repr too.
    return repr(a) == repr(b)


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_images_and_detections_equal_the_reference_under_random_commands(name, seed):
    rng = np.random.default_rng(100 + seed)
    bearing, distance = float(rng.uniform(-15, 15)), float(rng.uniform(0.6, 2.5))  # in view at the start
    fast = SimulatedRobot(name, bearing, distance, seed=seed)
    plain = reference_robot(name, bearing, distance, seed=seed)
    fast_rec, plain_rec = LandmarkRecognizer.from_profile(fast.profile), ReferenceRecognizer.from_profile(fast.profile)
    visible = 0
    for _ in range(120):
        image = fast.read_image()
        assert np.array_equal(image, plain.read_image())
        detection = fast_rec.detect(image)
        assert _same_detection(detection, plain_rec.detect(image))
        visible += detection.visible
        camera_action, base_action = (int(a) for a in rng.integers(0, 4, 2))
        assert fast.command_pan_tilt(camera_action) == plain.command_pan_tilt(camera_action)
        assert fast.command_base(base_action) == plain.command_base(base_action)
        assert fast.pose == plain.pose and fast.read_pan_tilt() == plain.read_pan_tilt()
    assert fast.camera._rng.bit_generator.state == plain.camera._rng.bit_generator.state
    assert visible > 0


def _run(name, seed, bearing, reference, monkeypatch):
    with monkeypatch.context() as patch:
        if reference:
            patch.setattr(controller_module, "LandmarkRecognizer", ReferenceRecognizer)
        robot = (reference_robot if reference else SimulatedRobot)(name, landmark_bearing_deg=bearing, seed=seed)
        mac = MACController(OracleUnit("camera", (9, 7)), OracleUnit("navigation", (11, 11)))
        return mac.run(robot, max_steps=150), robot


@pytest.mark.parametrize("name", SHIPPED)
def test_mac_runs_equal_the_reference(name, monkeypatch):
    """Whole runs (search, tracking, vetoes, contact): the same records, tick for tick, on several seeds."""
    for seed, bearing in [(0, 0.0), (1, 35.0), (2, -60.0)]:
        fast, fast_robot = _run(name, seed, bearing, False, monkeypatch)
        plain, plain_robot = _run(name, seed, bearing, True, monkeypatch)
        assert fast.ticks > 0
        assert repr(dataclasses.asdict(fast)) == repr(dataclasses.asdict(plain))
        assert fast_robot.pose == plain_robot.pose


def _random_images(rng, count, max_side):
    for _ in range(count):
        h, w = (int(v) for v in rng.integers(1, max_side, 2))
        yield rng.integers(0, 256, (h, w, 3), dtype=np.uint8)


def _random_thresholds(rng):
    low, high = rng.integers(0, [180, 256, 256]), rng.integers(0, [180, 256, 256])
    low[1:], high[1:] = np.minimum(low[1:], high[1:]), np.maximum(low[1:], high[1:])
    return tuple(int(v) for v in low), tuple(int(v) for v in high)  # hue may wrap through 0


def test_masks_equal_the_reference_for_any_thresholds_sizes_and_views():
    rng = np.random.default_rng(7)
    tiny = (rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for h, w in itertools.product(range(1, 6), repeat=2))
    for image in itertools.chain(tiny, _random_images(rng, 200, 90)):
        low, high = _random_thresholds(rng)
        fast, plain = LandmarkRecognizer(low, high), ReferenceRecognizer(low, high)
        assert np.array_equal(fast.mask(image), plain.mask(image))
        if image.shape[1] > 1:
            view = image[::2, 1::2]  # not contiguous
            assert np.array_equal(fast.mask(view), plain.mask(view))
        assert _same_detection(fast.detect(image), plain.detect(image))


@pytest.mark.parametrize("circle_fit", [False, True])
def test_detections_equal_the_reference_on_scattered_blobs_and_ties(circle_fit):
    """Many blobs of few pixels (ties for the largest are common), anywhere in frames of any size; with
    ``circle_fit``, discs cut off by the frame's edge among them."""
    import cv2

    rng = np.random.default_rng(3)
    orange = (240, 110, 20)
    cropped = 0
    for _ in range(1500):
        h, w = (int(v) for v in rng.integers(1, 70, 2))
        image = np.zeros((h, w, 3), np.uint8)
        image[rng.random((h, w)) < rng.uniform(0, 0.3)] = orange
        if circle_fit and rng.random() < 0.5:  # a disc somewhere near or across the frame's edge
            centre = (int(rng.integers(-10, w + 10)), int(rng.integers(-10, h + 10)))
            cv2.circle(image, centre, int(rng.integers(3, 40)), orange, thickness=-1)
        min_area = int(rng.integers(1, 4))
        fast = LandmarkRecognizer((4, 150, 70), (20, 255, 255), min_area, circle_fit=circle_fit)
        plain = ReferenceRecognizer((4, 150, 70), (20, 255, 255), min_area, circle_fit=circle_fit)
        detection = fast.detect(image)
        assert _same_detection(detection, plain.detect(image))
        cropped += detection.cropped
    assert cropped > 100  # the edge case is exercised


def test_the_grey_of_three_in_range_flags_is_255_only_when_all_three_are():
    """The mask's reading of the per-channel flags: OpenCV's grey of every 0/255 triple."""
    import cv2

    triples = np.array([list(itertools.product((0, 255), repeat=3))], dtype=np.uint8)
    grey = cv2.cvtColor(triples, cv2.COLOR_RGB2GRAY)[0]
    assert grey[-1] == 255 and grey[:-1].max() < 255


def test_the_depth_buffer_is_clean_between_frames():
    """A frame's hits do not leak into the next frame through the kept depth buffer."""
    robot = SimulatedRobot(load_profile("peoplebot"), 0.0, 1.5, seed=0)
    robot.read_image()
    assert robot.camera._dirty and np.isinf(robot.camera._depth).sum() < robot.camera._depth.size
    robot.camera.render(np.zeros(3), np.eye(3), [], (10, 10, 10), (200, 200, 200))
    assert np.isinf(robot.camera._depth).all()
