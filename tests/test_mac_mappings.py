"""The MAC layer's mappings and recognition (sb3_mac.mac.mappings / recognition)."""

import numpy as np
import pytest

from mac_envs import CameraGridEnv, NavigationGridEnv
from sb3_mac.mac import CameraMapping, LandmarkRecognizer, NavigationMapping


@pytest.mark.parametrize("grid", [(5, 5), (9, 7), (10, 10), (20, 20), (33, 25)])
def test_camera_goal_node_straddles_the_image_centre(grid):
    mapping = CameraMapping((460, 350), grid)
    cw, ch = mapping.cell_px
    cx, cy = (460 - 1) / 2, (350 - 1) / 2
    assert mapping.node(cx, cy) == mapping.goal == (grid[0] // 2, grid[1] // 2)
    # The goal region extends (almost) half a cell either side of the centre, on both axes.
    for dx, dy in ((0.49 * cw, 0), (-0.49 * cw, 0), (0, 0.49 * ch), (0, -0.49 * ch)):
        assert mapping.node(cx + dx, cy + dy) == mapping.goal
    assert mapping.node(cx + 0.51 * cw, cy)[0] == mapping.goal[0] + 1
    assert mapping.node(cx - 0.51 * cw, cy)[0] == mapping.goal[0] - 1
    left, top, right, bottom = mapping.goal_region_px()
    assert left < 460 / 2 < right and top < 350 / 2 < bottom


def test_camera_mapping_is_naive_on_odd_grids_and_covers_the_image():
    mapping = CameraMapping((172, 143), (9, 7))
    xs = np.arange(172)
    assert [mapping.node(x, 0)[0] for x in xs] == [min(int((x + 0.5) / (172 / 9)), 8) for x in xs]
    assert mapping.node(0, 0) == (0, 0) and mapping.node(171, 142) == (8, 6)


def test_camera_mapping_scales_and_matches_the_grid_env_observation():
    for grid in ((5, 5), (20, 20)):
        env = CameraGridEnv(grid=grid)
        for size in ((172, 143), (640, 480)):
            mapping = CameraMapping(size, grid)
            node = mapping.node(0.8 * size[0], 0.3 * size[1])
            np.testing.assert_array_equal(mapping.observation(node), env.normalise(node))
            assert mapping.node(size[0] - 1, size[1] - 1) == (grid[0] - 1, grid[1] - 1)


def test_navigation_mapping_directions_follow_the_grid_env():
    for grid in ((5, 5), (21, 21)):
        env = NavigationGridEnv(grid=grid)
        mapping = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), grid)
        assert mapping.goal == env.goal
        assert mapping.node(0.0, -90.0) == env.goal  # straight ahead, lowest tilt
        assert mapping.node(100.0, 30.0) == (0, 0)  # fully left (p = 0), fully up (t = 0)
        assert mapping.node(-100.0, 0.0)[0] == grid[0] - 1
        assert env.landmark_side(mapping.node(40.0, 0.0)) == "left"
        assert env.landmark_side(mapping.node(-40.0, 0.0)) == "right"
        assert mapping.node(0.0, mapping.goal_tilt_boundary_deg - 0.01)[1] == grid[1] - 1
        assert mapping.node(0.0, mapping.goal_tilt_boundary_deg + 0.01)[1] == grid[1] - 2


def test_mappings_reject_bad_input():
    with pytest.raises(ValueError, match="grid"):
        CameraMapping((100, 100), (2, 5))
    with pytest.raises(ValueError, match="tilt_range_deg"):
        NavigationMapping((-90, 90), (20, -60), (5, 5))


def _image(w=120, h=90):
    return np.full((h, w, 3), 80, dtype=np.uint8)


def test_recognition_finds_the_centre_and_ignores_distractors():
    image = _image()
    image[20:31, 60:71] = (220, 20, 20)  # red landmark, centre (65, 25)
    image[60:80, 5:30] = (20, 20, 220)  # blue distractor
    image[2:4, 2:4] = (220, 20, 20)  # red speck: a smaller component
    detection = LandmarkRecognizer((0, 150, 100), (10, 255, 255)).detect(image)
    assert detection.visible and detection.area_px == 121
    assert (detection.x_px, detection.y_px) == pytest.approx((65.0, 25.0))
    assert detection.pixel_error == pytest.approx(np.hypot(65 - 59.5, 25 - 44.5))
    assert detection.normalised == pytest.approx((65.5 / 120, 25.5 / 90))


def test_recognition_not_visible_is_a_value_and_hue_wraps():
    recognizer = LandmarkRecognizer((170, 150, 100), (10, 255, 255))  # red through hue 0
    detection = recognizer.detect(_image())
    assert not detection.visible and np.isnan(detection.pixel_error)
    image = _image()
    image[10:20, 10:20] = (230, 10, 60)  # hue ~ 172
    assert recognizer.detect(image).visible


def test_recognition_rejects_bad_input():
    with pytest.raises(ValueError, match="hsv_low"):
        LandmarkRecognizer((0, 300, 0), (10, 255, 255))
    with pytest.raises(ValueError, match="uint8 RGB"):
        LandmarkRecognizer((0, 150, 100), (10, 255, 255)).detect(np.zeros((10, 10), dtype=np.uint8))
