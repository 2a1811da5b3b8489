"""The MAC layer's mappings and recognition (sb3_mac.mac.mappings / recognition)."""

import numpy as np
import pytest

from mac_envs import CameraGridEnv, NavigationGridEnv
from sb3_mac.mac import CameraMapping, LandmarkRecognizer, NavigationMapping
from sb3_mac.mac.floors import pixel_floor
from sb3_mac.mac.mappings import GOAL_BAND_STEPS, PAPER_TILT_CUT_EXPONENT, TILT_CUT_EXPONENTS


@pytest.mark.parametrize("grid", [(3, 3), (5, 5), (9, 7), (10, 10), (20, 20), (33, 25)])
@pytest.mark.parametrize("size,band", [((460, 350), (10.2, 10.2)), ((172, 143), (3.7, 4.0))])
def test_camera_mapping_is_monotone_and_its_goal_band_straddles_the_centre(grid, size, band):
    mapping = CameraMapping(size, grid, band)
    for axis in (0, 1):
        coords = np.linspace(-5, size[axis] + 5, 4 * size[axis])
        nodes = [mapping.node(*((u, 0) if axis == 0 else (0, u)))[axis] for u in coords]
        assert np.all(np.diff(nodes) >= 0) and nodes[0] == 0 and nodes[-1] == grid[axis] - 1
        assert set(nodes) == set(range(grid[axis]))  # every node has pixels
        goal_px = coords[np.asarray(nodes) == grid[axis] // 2] + 0.5
        centre = size[axis] / 2
        # the goal node is the band, centred on the image centre, whatever the grid
        assert goal_px.min() < centre < goal_px.max()
        assert goal_px.max() - goal_px.min() == pytest.approx(band[axis], abs=2 * size[axis] / len(coords))
        assert abs((goal_px.max() + goal_px.min()) / 2 - centre) < 2 * size[axis] / len(coords)
    cx, cy = (size[0] - 1) / 2, (size[1] - 1) / 2
    assert mapping.node(cx, cy) == mapping.goal == (grid[0] // 2, grid[1] // 2)
    assert mapping.node(cx + 0.51 * band[0], cy)[0] == mapping.goal[0] + 1
    assert mapping.node(cx - 0.51 * band[0], cy)[0] == mapping.goal[0] - 1


def test_camera_mapping_from_a_profile_is_the_papers_uniform_cut_and_the_band_only_when_asked():
    from fake_robot import fake_profile

    profile = fake_profile()
    width, height = profile.camera.image_size
    for grid in ((5, 5), (20, 20)):
        left, top, right, bottom = CameraMapping.from_profile(profile, grid).goal_region_px()
        assert (right - left, bottom - top) == pytest.approx((width / grid[0], height / grid[1]))  # the paper's
        if grid[0] % 2:  # odd: every node is the same cell, the paper's 40x40 px of 640x480 on 16x12
            edges = [next(x for x in np.arange(0, width, 0.25) if CameraMapping.from_profile(profile, grid).node(
                x, 0)[0] == k) for k in range(grid[0])]  # fmt: skip
            assert np.diff(edges) == pytest.approx([width / grid[0]] * (grid[0] - 1), abs=0.5)
        left, top, right, bottom = CameraMapping.from_profile(profile, grid, goal_band=True).goal_region_px()
        assert right - left == pytest.approx(GOAL_BAND_STEPS * profile.camera.pixels_per_pan_step)
        assert bottom - top == pytest.approx(GOAL_BAND_STEPS * profile.camera.pixels_per_tilt_step)
    assert 1.0 < GOAL_BAND_STEPS <= 2.0  # wider than a step (always landable), narrow (a low pixel floor)
    with pytest.raises(ValueError, match="goal_band must be True or False, got 'yes'"):
        CameraMapping.from_profile(profile, (5, 5), goal_band="yes")


def test_the_tilt_cut_is_a_power_law_from_the_lowest_tilt_and_equal_rows_at_exponent_one():
    equal = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), (9, 7), tilt_exponent=1.0)
    paper = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), (9, 7))
    assert paper.tilt_exponent == PAPER_TILT_CUT_EXPONENT and TILT_CUT_EXPONENTS["uniform"] == 1.0
    assert equal.goal_tilt_boundary_deg == pytest.approx(-90.0 + 120.0 / 7)
    assert paper.goal_tilt_boundary_deg == pytest.approx(-90.0 + 120.0 * (1 / 7) ** PAPER_TILT_CUT_EXPONENT)
    for k in range(1, 7):  # the edge between rows 7 - k and 6 - k (counted from the top), k rows from the bottom
        for mapping in (equal, paper):
            edge = -90.0 + 120.0 * (k / 7) ** mapping.tilt_exponent
            assert mapping.node(0.0, edge - 1e-6)[1] == 7 - k and mapping.node(0.0, edge + 1e-6)[1] == 6 - k
    assert paper.node(0.0, 30.0)[1] == 0 and paper.node(0.0, -90.0)[1] == 6
    with pytest.raises(ValueError, match="tilt_exponent must be a number in"):
        NavigationMapping((-100.0, 100.0), (-90.0, 30.0), (9, 7), tilt_exponent=0.0)
    with pytest.raises(ValueError, match="tilt_cut must be one of paper, uniform, got 'equal'"):
        from mac_envs.robots import load_profile

        NavigationMapping.from_profile(load_profile("peoplebot"), (9, 7), tilt_cut="equal")


def test_pixel_floor_follows_the_goal_band_not_the_grid():
    shift = (6.8, 6.8)
    narrow = [pixel_floor(CameraMapping((460, 350), g, (10.2, 10.2)), shift) for g in ((5, 5), (20, 20))]
    assert narrow[0] == pytest.approx(narrow[1])
    # A stepping camera stops inside [-b/2, b/2] on each axis, within one step of the band's edge.
    assert 0.25 * 10.2 / 2 < narrow[0] < np.hypot(5.1, 5.1)
    uniform = pixel_floor(CameraMapping((460, 350), (5, 5)), shift)  # goal node 92 x 70 px
    assert uniform > 3 * narrow[0]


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
        mapping = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), grid)  # the paper's tilt cut
        assert mapping.goal == env.goal
        assert mapping.node(0.0, -90.0) == env.goal  # straight ahead, lowest tilt
        assert mapping.node(100.0, 30.0) == (0, 0)  # fully left (p = 0), fully up (t = 0)
        assert mapping.node(-100.0, 0.0)[0] == grid[0] - 1
        assert env.landmark_side(mapping.node(40.0, 0.0)) == "left"
        assert env.landmark_side(mapping.node(-40.0, 0.0)) == "right"
        assert mapping.node(0.0, mapping.goal_tilt_boundary_deg - 0.01)[1] == grid[1] - 1
        assert mapping.node(0.0, mapping.goal_tilt_boundary_deg + 0.01)[1] == grid[1] - 2


@pytest.mark.parametrize("robot", ["peoplebot", "aibo", "minibot"])
@pytest.mark.parametrize("pan,tilt", [(0.0, 0.0), (35.0, -20.0), (-60.0, -45.0), (80.0, 10.0)])
def test_landmark_angles_invert_the_simulated_camera(robot, pan, tilt):
    """The MAC's back-projection (profile data only) recovers the direction the simulated pinhole camera imaged:
    a point off the optical axis maps to the pan/tilt that would centre it, the centre to the head's angles."""
    from mac_envs.robots import load_profile
    from mac_envs.robots.camera import PinholeCamera, camera_rotation

    camera = load_profile(robot).camera
    mapping = NavigationMapping.from_profile(load_profile(robot), (21, 21))
    pinhole = PinholeCamera(camera.image_size, camera.hfov_deg, camera.vfov_deg)
    rotation = camera_rotation(pan, tilt)
    for true_pan, true_tilt in ((pan, tilt), (pan + 7.0, tilt - 4.0), (pan - 12.0, tilt + 9.0)):
        p, t = np.radians(true_pan), np.radians(true_tilt)
        direction = np.array([np.cos(t) * np.cos(p), np.cos(t) * np.sin(p), np.sin(t)])
        u, v = pinhole.project(rotation.T @ direction)  # world -> camera frame -> continuous pixel
        got = mapping.landmark_angles(pan, tilt, u - 0.5, v - 0.5)  # detections are in pixel-index units
        assert got == pytest.approx((true_pan, true_tilt), abs=1e-9)
    assert mapping.landmark_angles(pan, tilt, float("nan"), float("nan")) == (pan, tilt)


def test_landmark_angles_see_past_a_lagging_camera():
    """A landmark at the image's right edge with the head still at pan 0 is to the right (pan < 0) of the
    goal column, though the head's own angles alone would say straight ahead."""
    from mac_envs.robots import load_profile

    profile = load_profile("aibo")
    mapping = NavigationMapping.from_profile(profile, (9, 7))
    width, height = profile.camera.image_size
    assert mapping.node(0.0, -60.0)[0] == mapping.goal[0]
    assert mapping.node(*mapping.landmark_angles(0.0, -60.0, width - 1.0, height / 2 - 0.5))[0] > mapping.goal[0]


def test_mappings_reject_bad_input():
    with pytest.raises(ValueError, match="grid"):
        CameraMapping((100, 100), (2, 5))
    with pytest.raises(ValueError, match="tilt_range_deg"):
        NavigationMapping((-90, 90), (20, -60), (5, 5))
    with pytest.raises(ValueError, match="image_size and fov_deg go together"):
        NavigationMapping((-90, 90), (-60, 20), (5, 5), image_size=(100, 80))
    with pytest.raises(ValueError, match="fov_deg must be two angles"):
        NavigationMapping((-90, 90), (-60, 20), (5, 5), image_size=(100, 80), fov_deg=(60.0, 190.0))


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


def test_sticky_node_keeps_a_node_within_the_margin_past_its_edges():
    """Hysteresis (a Schmitt trigger): the previous node stays while the direction is less than ``margin`` node
    widths past its edge, on each axis; past that, or with no previous node or margin 0, it is :meth:`node`."""
    mapping = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), (11, 11), tilt_exponent=1.0)  # 18.18 x 10.9 deg
    pan_cell, tilt_cell = mapping.cell_deg
    edge = -0.5 * pan_cell  # the centre column's right edge (pan is positive to the left)
    previous = mapping.node(0.0, -30.0)
    assert previous[0] == 5
    just_past = mapping.node(edge - 0.2 * pan_cell, -30.0)
    assert just_past[0] == 6  # without hysteresis: the next column
    assert mapping.sticky_node(edge - 0.2 * pan_cell, -30.0, previous, 0.3) == previous
    assert mapping.sticky_node(edge - 0.4 * pan_cell, -30.0, previous, 0.3) == (6, previous[1])
    assert mapping.sticky_node(edge - 0.2 * pan_cell, -30.0, None, 0.3) == just_past
    assert mapping.sticky_node(edge - 0.2 * pan_cell, -30.0, previous, 0.0) == just_past
    # the tilt axis on its own: row t spans [t, t + 1) row widths below the top of the range
    row_edge = 30.0 - (previous[1] + 1) * tilt_cell  # the lower edge of the previous row
    assert mapping.node(0.0, row_edge - 0.1 * tilt_cell)[1] == previous[1] + 1
    assert mapping.sticky_node(0.0, row_edge - 0.1 * tilt_cell, previous, 0.3) == previous
    assert mapping.sticky_node(0.0, row_edge - 0.35 * tilt_cell, previous, 0.3) == (5, previous[1] + 1)
    # back and forth across the edge: the node flips every time without hysteresis, never with it
    hovering = [edge + d * pan_cell for d in (0.1, -0.1, 0.15, -0.05, 0.1, -0.2)]
    plain = [mapping.node(p, -30.0)[0] for p in hovering]
    node, sticky = None, []
    for p in hovering:
        node = mapping.sticky_node(p, -30.0, node, 0.3)
        sticky.append(node[0])
    assert plain == [5, 6, 5, 6, 5, 6] and sticky == [5] * 6


def test_sticky_node_has_no_hysteresis_at_the_goal():
    """The goal node is entered as soon as the direction is in it, and a node kept on one axis and moved on the
    other is never made the goal: the result is the goal exactly when :meth:`node` is."""
    mapping = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), (11, 11))
    tilt_cell = mapping.cell_deg[1]
    goal_edge = mapping.goal_tilt_boundary_deg  # the goal row's upper edge
    above_goal = (mapping.goal[0], mapping.goal[1] - 1)
    # 0.05 rows into the goal row, from the row above: the goal, though within the margin of the previous row
    assert mapping.sticky_node(0.0, goal_edge - 0.05 * tilt_cell, above_goal, 0.3) == mapping.goal
    # from the goal row one column off, moving into the centre column 0.05 rows above the goal row: keeping the
    # row and taking the new column would make the goal; the plain node is returned instead
    beside_goal = (mapping.goal[0] + 1, mapping.goal[1])
    pan, tilt = 0.0, goal_edge + 0.05 * tilt_cell
    assert mapping.node(pan, tilt) == above_goal
    assert mapping.sticky_node(pan, tilt, beside_goal, 0.3) == above_goal


def test_sticky_node_has_no_hysteresis_in_the_goals_row():
    """Near the landmark its direction drifts out of the goal column (parallax): a direction in the goal's row is
    its own node, so the unit turns to it, instead of the centre column and the row above being kept (and the
    unit driving forward into the landmark)."""
    mapping = NavigationMapping((-100.0, 100.0), (-90.0, 30.0), (11, 11))
    pan_cell, tilt_cell = mapping.cell_deg
    above_goal = (mapping.goal[0], mapping.goal[1] - 1)
    # just past the centre column's edge (within the margin) and just into the goal row (within the margin)
    pan, tilt = -(0.5 + 0.15) * pan_cell, mapping.goal_tilt_boundary_deg - 0.02 * tilt_cell
    beside_goal = mapping.node(pan, tilt)
    assert beside_goal[1] == mapping.goal[1] and beside_goal != mapping.goal
    assert mapping.sticky_node(pan, tilt, above_goal, 0.3) == beside_goal
    # one row higher, the same pan offset is still held in the centre column (the hysteresis elsewhere)
    higher = mapping.goal_tilt_boundary_deg + 0.5 * tilt_cell
    assert mapping.sticky_node(pan, higher, above_goal, 0.3) == above_goal
