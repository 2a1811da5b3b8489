"""SimulatedRobot: images of the right shape with the landmark where geometry puts it, the grid envs' rules
(Fig. 9, Table 2) in the large, limits, collisions, visibility, the goal-entry distance, and seeding."""

import dataclasses
import math
import shutil

import numpy as np
import pytest
from matplotlib.colors import rgb_to_hsv

from mac_envs.camera_grid import CAMERA_RULES
from mac_envs.navigation_grid import AHEAD, LEFT, NAVIGATION_RULES, RIGHT
from mac_envs.robots import NoiseProfile, SimulatedRobot, load_profile, profile_path, with_noise

SHIPPED = ("peoplebot", "aibo", "minibot")
TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT = 0, 1, 2, 3
FORWARD, BACKWARD, ROTATE_LEFT, ROTATE_RIGHT = 0, 1, 2, 3


def quiet(name):
    """The profile with every noise at zero: for exact geometry."""
    profile = load_profile(name)
    return with_noise(profile, **{f.name: 0.0 for f in dataclasses.fields(NoiseProfile)})


def landmark_mask(image, profile):
    """The pixels inside the profile's OpenCV-style HSV thresholds (H 0-179, S and V 0-255)."""
    hsv = rgb_to_hsv(image.astype(np.float32) / 255) * np.array([180, 255, 255], np.float32)
    low, high = np.array(profile.landmark.hsv_low), np.array(profile.landmark.hsv_high)
    return np.all((hsv >= low) & (hsv <= high), axis=-1)


def centroid(image, profile):
    """The landmark blob's centre ``(u, v)`` in continuous pixel coordinates, or None."""
    rows, cols = np.nonzero(landmark_mask(image, profile))
    if len(rows) == 0:
        return None
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5])


@pytest.mark.parametrize("name", SHIPPED)
def test_image_has_the_profile_shape(name):
    robot = SimulatedRobot(name, seed=0)
    image = robot.read_image()
    width, height = robot.profile.camera.image_size
    assert image.shape == (height, width, 3) and image.dtype == np.uint8


@pytest.mark.parametrize("name", SHIPPED)
def test_landmark_dead_ahead_is_in_the_centre_column(name):
    robot = SimulatedRobot(quiet(name), landmark_bearing_deg=0.0, landmark_distance_m=1.2)
    width, height = robot.profile.camera.image_size
    u, v = centroid(robot.read_image(), robot.profile)
    assert u == pytest.approx(width / 2, abs=0.5)
    # The default head aims at the landmark's centre: it is in the image's centre.
    assert v == pytest.approx(height / 2, abs=0.5)


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize(
    ("bearing", "distance", "pan", "tilt_offset"),
    [
        (12.0, 1.5, 0.0, 0.0),  # towards the left edge
        (-12.0, 1.5, 0.0, 6.0),  # towards the right edge, above the centre
        (0.0, 0.45, 0.0, -8.0),  # close by, looking down at it
        (30.0, 0.8, 40.0, 0.0),  # seen with the head panned
    ],
)
def test_landmark_appears_where_geometry_says(name, bearing, distance, pan, tilt_offset):
    """The blob's centre is the projection of the landmark's centre, near the edges and from above too."""
    profile = quiet(name)
    aimed = SimulatedRobot(profile, bearing, distance, pan_deg=pan)
    tilt = min(max(aimed.read_pan_tilt()[1] + tilt_offset, profile.camera.tilt_range_deg[0]), 0.0)
    robot = SimulatedRobot(profile, bearing, distance, pan_deg=pan, tilt_deg=tilt)
    expected = np.array(robot.landmark_pixel())
    width, height = profile.camera.image_size
    margin = 0.1 * width
    assert margin < expected[0] < width - margin and 0 < expected[1] < height
    found = centroid(robot.read_image(), profile)
    assert found is not None
    assert np.abs(found - expected).max() < 1.5


@pytest.mark.parametrize("name", SHIPPED)
def test_thresholds_find_the_landmark_and_nothing_else(name):
    """With image noise: the profile's thresholds cover the ball and none of the floor, wall, distractors or body."""
    steady = load_profile(name)  # image noise on; the head's error and shake off, to compare pixels with the truth
    steady = with_noise(steady, head_deg=0.0, camera_shake_deg=0.0)
    robot = SimulatedRobot(steady, landmark_bearing_deg=0.0, landmark_distance_m=2.0, seed=1, pan_deg=0.0)
    clean = SimulatedRobot(quiet(name), landmark_bearing_deg=0.0, landmark_distance_m=2.0, pan_deg=0.0)
    profile = robot.profile
    # Ground truth: where the noise-free image differs from the noise-free image without the landmark.
    tilt = clean.read_pan_tilt()[1]
    empty = SimulatedRobot(quiet(name), 0.0, 2.0, tilt_deg=tilt, world=dataclasses.replace(clean.world, landmark=far()))
    truth = np.any(clean.read_image() != empty.read_image(), axis=-1)
    found = landmark_mask(robot.read_image(), profile)
    assert truth.sum() > 20
    assert (found & truth).sum() >= 0.95 * truth.sum()
    assert (found & ~truth).sum() == 0
    # Both distractors in view (panned towards them): still no false positives.
    for pan in (35.0, -35.0):
        robot = SimulatedRobot(name, 0.0, 2.0, seed=2, pan_deg=pan, tilt_deg=0.0)
        image = robot.read_image()
        assert not landmark_mask(image, profile).any()
        assert image.std() > 5  # the distractor is there


def far():
    from mac_envs.robots import Sphere

    return Sphere((500.0, 0.0, 0.05), 0.05, (240, 110, 20))


# --- the grid envs' rules in the large -----------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("action", [TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT])
def test_camera_actions_move_the_landmark_as_fig_9(name, action):
    """CameraGrid-v0's rule, measured on the rendered images: tilt up -> landmark down (row +), pan left ->
    landmark right (column +), by about one step's image shift."""
    robot = SimulatedRobot(name, landmark_bearing_deg=5.0, landmark_distance_m=1.5, seed=4)
    camera = robot.profile.camera
    before = centroid(robot.read_image(), robot.profile)
    moves = 6
    for _ in range(moves):
        assert robot.command_pan_tilt(action)
    after = centroid(robot.read_image(), robot.profile)
    dx, dy = CAMERA_RULES[action]
    shift = after - before
    step_px = camera.pixels_per_tilt_step if dy else camera.pixels_per_pan_step
    assert np.sign(np.round(shift / (0.5 * moves * step_px))).tolist() == [dx, dy]
    along = shift[1] if dy else shift[0]
    assert abs(along) == pytest.approx(moves * step_px, rel=0.35)


def needed_pan_tilt(robot):
    """The head angles that would centre the landmark now (noise-free ground truth)."""
    pan, tilt = robot.read_pan_tilt()
    camera = robot.profile.camera
    u, v = robot.landmark_pixel()
    fx = (camera.image_size[0] / 2) / math.tan(math.radians(camera.hfov_deg / 2))
    fy = (camera.image_size[1] / 2) / math.tan(math.radians(camera.vfov_deg / 2))
    # Small offsets from the centre: pan left (+) for a landmark left of centre, tilt up (+) for one above it.
    return np.array([pan + math.degrees(math.atan((camera.image_size[0] / 2 - u) / fx)),
                     tilt + math.degrees(math.atan((camera.image_size[1] / 2 - v) / fy))])  # fmt: skip


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("side", [LEFT, AHEAD, RIGHT])
@pytest.mark.parametrize("action", [FORWARD, BACKWARD, ROTATE_LEFT, ROTATE_RIGHT])
def test_base_actions_change_pan_tilt_as_table_2(name, side, action):
    """NavigationGrid-v0's Table 2, on the robot: after a base action, the pan/tilt that keeps the landmark
    centred changes the way the rule says (pan left = pan angle up, tilt down = tilt angle down)."""
    bearing = {LEFT: 30.0, AHEAD: 0.0, RIGHT: -30.0}[side]
    robot = SimulatedRobot(quiet(name), landmark_bearing_deg=bearing, landmark_distance_m=1.0, pan_deg=bearing)
    before = needed_pan_tilt(robot)
    for _ in range(3):
        assert robot.command_base(action)
    change = needed_pan_tilt(robot) - before
    dp, dt = NAVIGATION_RULES[action][side]  # grid steps: pan node + = pan RIGHT, tilt node + = tilt DOWN
    expected = np.array([-dp, -dt])  # as angle changes: pan + = left, tilt + = up
    if dt:  # ahead, forward/backward: the tilt changes, the pan does not
        assert np.sign(change[1]) == expected[1] and abs(change[1]) > 0.1
        assert abs(change[0]) < 1e-6
    else:
        assert np.sign(change[0]) == expected[0] and abs(change[0]) > 0.1


# --- limits, collisions, visibility --------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
def test_pan_tilt_limits_refuse(name):
    robot = SimulatedRobot(name, seed=0)
    camera = robot.profile.camera
    for action, index, limit in (
        (PAN_LEFT, 0, camera.pan_range_deg[1]),
        (PAN_RIGHT, 0, camera.pan_range_deg[0]),
        (TILT_UP, 1, camera.tilt_range_deg[1]),
        (TILT_DOWN, 1, camera.tilt_range_deg[0]),
    ):
        span = camera.pan_range_deg if index == 0 else camera.tilt_range_deg
        n = 0
        while robot.command_pan_tilt(action):
            n += 1
            assert n <= (span[1] - span[0]) / min(camera.pan_step_deg, camera.tilt_step_deg) + 2
        assert robot.read_pan_tilt()[index] == pytest.approx(limit)
        before = robot.read_pan_tilt()
        assert robot.command_pan_tilt(action) is False
        assert robot.read_pan_tilt() == before


@pytest.mark.parametrize("name", SHIPPED)
def test_collision_blocks_a_forward_move_at_contact(name):
    """A forward move into the landmark is blocked (False) and the body stops where it touches, not a step short:
    then nothing more moves it forward."""
    robot = SimulatedRobot(name, landmark_bearing_deg=0.0, landmark_distance_m=0.6, seed=0)
    steps = 0
    while robot.command_base(FORWARD):
        steps += 1
        assert steps < 100
    assert 0.0 <= robot.distance_cm() < 1e-3  # at contact, within the bisection's tolerance
    pose = robot.pose
    assert robot.command_base(FORWARD) is False
    assert np.allclose(robot.pose, pose, atol=1e-6)
    assert robot.command_base(BACKWARD)
    assert robot.distance_cm() > 0.5 * 100 * robot.profile.base.step_m


def test_bad_actions_and_placements():
    robot = SimulatedRobot("peoplebot", seed=0)
    for bad in (4, -1, 1.0, True, "0"):
        with pytest.raises(ValueError, match=r"camera action must be an integer in 0\.\.3"):
            robot.command_pan_tilt(bad)
        with pytest.raises(ValueError, match=r"base action must be an integer in 0\.\.3"):
            robot.command_base(bad)
    with pytest.raises(ValueError, match="overlaps the robot's body"):
        SimulatedRobot("peoplebot", landmark_distance_m=0.2)
    with pytest.raises(ValueError, match="landmark_distance_m"):
        SimulatedRobot("peoplebot", landmark_distance_m=-1.0)
    with pytest.raises(ValueError, match=r"pan_deg must be within the pan range \(-100.0, 100.0\)"):
        SimulatedRobot("peoplebot", pan_deg=120.0)


@pytest.mark.parametrize("name", SHIPPED)
def test_landmark_behind_the_robot_is_not_visible(name):
    robot = SimulatedRobot(name, landmark_bearing_deg=180.0, landmark_distance_m=1.5, seed=0, tilt_deg=-10.0)
    assert robot.landmark_visible_in_principle is False
    assert SimulatedRobot(name, landmark_bearing_deg=90.0, seed=0).landmark_visible_in_principle
    camera = robot.profile.camera
    for pan in np.linspace(*camera.pan_range_deg, 5):  # the pan limits, halfway, and straight ahead
        robot = SimulatedRobot(name, 180.0, 1.5, seed=0, pan_deg=float(pan), tilt_deg=-10.0)
        uv = robot.landmark_pixel()
        assert uv is None or not (0 <= uv[0] < camera.image_size[0])
        assert not landmark_mask(robot.read_image()[::2, ::2], robot.profile).any()


# --- evaluation members --------------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("distance", [0.5, 1.0, 2.0])
def test_goal_entry_distance_cm_is_the_distance_at_which_the_centred_landmark_is_seen_at_that_tilt(name, distance):
    robot = SimulatedRobot(quiet(name), landmark_bearing_deg=0.0, landmark_distance_m=distance)
    tilt = robot.read_pan_tilt()[1]  # the default head aims at the landmark's centre
    assert robot.profile.camera.tilt_range_deg[0] < tilt < 0
    assert robot.goal_entry_distance_cm(tilt) == pytest.approx(robot.distance_cm(), abs=1e-6)
    lowest = robot.profile.camera.tilt_range_deg[0]
    goal_entry = robot.goal_entry_distance_cm
    assert goal_entry(lowest) <= goal_entry(tilt) < goal_entry(tilt + 5.0)
    assert goal_entry(0.0) == math.inf


@pytest.mark.parametrize("name", SHIPPED)
def test_goal_entry_distance_cm_is_the_platform_geometry_and_part_of_ground_truth(name):
    """The robot's goal-entry distance is :func:`mac_envs.platform.goal_entry_distance_cm` on its platform and
    landmark, and it is a member of the optional GroundTruth protocol: a robot without it is not one."""
    from mac_envs.platform import GroundTruth, goal_entry_distance_cm, ground_truth

    robot = SimulatedRobot(name, seed=0)
    landmark = robot.world.landmark
    low = robot.platform.camera.tilt_range_deg[0]
    for tilt in (low, low / 2, -10.0, 0.0):
        expected = goal_entry_distance_cm(robot.platform, tilt, landmark.centre[2], landmark.footprint[2])
        assert robot.goal_entry_distance_cm(tilt) == expected
    assert isinstance(robot, GroundTruth) and ground_truth(robot) is robot

    class DistanceAndContactOnly:  # the two other members, not the goal-entry distance
        def distance_cm(self):
            return 10.0

        def in_contact(self):
            return False

    class NoGroundTruth:
        platform = robot.platform

    for other in (DistanceAndContactOnly(), NoGroundTruth()):
        assert not isinstance(other, GroundTruth) and ground_truth(other) is None


def test_distance_is_front_to_near_surface():
    robot = SimulatedRobot("peoplebot", landmark_bearing_deg=0.0, landmark_distance_m=1.0, seed=0)
    # pose to centre 1.0 m, front at 0.25 m, ball radius 0.05 m
    assert robot.distance_cm() == pytest.approx(70.0)
    assert robot.pose == (0.0, 0.0, 0.0)


def test_the_body_hides_the_landmark_and_bounds_the_goal_entry_distance(tmp_path):
    """A robot whose camera sits far behind a high deck: close by, the deck hides the landmark, and the
    goal-entry distance is bounded below by that distance."""
    quiet_minibot = quiet("minibot")
    platform = dataclasses.replace(
        quiet_minibot.platform,
        body=dataclasses.replace(quiet_minibot.body, occluder_height_m=0.12),
        camera=dataclasses.replace(quiet_minibot.camera, forward_offset_m=0.0),
    )
    profile = dataclasses.replace(quiet_minibot, platform=platform)
    robot = SimulatedRobot(profile, landmark_distance_m=1.0)
    # d_hidden = (h_c - h_l) (L/2 - f) / (h_c - h_o) = 0.10 * 0.15 / 0.03 = 0.5 m from the camera
    hidden_cm = 100 * (0.5 + 0.0 - 0.15 - 0.05)
    assert robot.goal_entry_distance_cm(-40.0) == pytest.approx(hidden_cm)
    near = SimulatedRobot(profile, landmark_distance_m=0.4, tilt_deg=-40.0)  # the landmark 0.4 m away
    assert near.landmark_pixel() is not None
    assert not landmark_mask(near.read_image(), profile).any()
    seen = SimulatedRobot(profile, landmark_distance_m=0.7)
    assert landmark_mask(seen.read_image(), profile).any()


# --- seeding and a new robot from its file -------------------------------------------------------


def run(robot, n=12):
    images = []
    for i in range(n):
        robot.command_base([FORWARD, ROTATE_LEFT, FORWARD, ROTATE_RIGHT][i % 4])
        robot.command_pan_tilt([PAN_LEFT, TILT_DOWN, PAN_RIGHT, TILT_UP][i % 4])
        images.append(robot.read_image())
    return images, robot.pose, robot.read_pan_tilt()


@pytest.mark.parametrize("name", SHIPPED)
def test_same_seed_same_images_and_motions(name):
    a = run(SimulatedRobot(name, 20.0, seed=7))
    b = run(SimulatedRobot(name, 20.0, seed=7))
    c = run(SimulatedRobot(name, 20.0, seed=8))
    assert all(np.array_equal(x, y) for x, y in zip(a[0], b[0])) and a[1:] == b[1:]
    assert not np.array_equal(a[0][-1], c[0][-1])
    if load_profile(name).simulator.noise.translation_frac > 0:
        assert a[1] != c[1]


def test_motion_noise_follows_the_profile():
    """The PeopleBot rolls: its moves are close to the nominal step; the Aibo walks: sway and drift."""
    for name, tolerance in (("peoplebot", 0.1), ("aibo", 0.5)):
        robot = SimulatedRobot(name, landmark_distance_m=5.0, seed=3)
        for _ in range(20):
            assert robot.command_base(FORWARD)
        x, y, heading = robot.pose
        nominal = 20 * robot.profile.base.step_m
        assert x == pytest.approx(nominal, rel=tolerance)
        if name == "peoplebot":
            assert y == 0.0 and heading == 0.0
        else:
            assert y != 0.0 and heading != 0.0


def test_a_new_robot_from_its_profile_file_alone(tmp_path):
    path = tmp_path / "newbot.yml"
    shutil.copy(profile_path("minibot"), path)
    path.write_text(path.read_text().replace("name: minibot", "name: newbot"))
    robot = SimulatedRobot(str(path), landmark_bearing_deg=10.0, seed=0, pan_deg=10.0)
    assert robot.profile.name == "newbot" and robot.profile.source == str(path)
    image = robot.read_image()
    assert image.shape == (240, 320, 3)
    assert centroid(image, robot.profile) is not None
    assert robot.command_pan_tilt(PAN_LEFT) and robot.command_base(FORWARD)
