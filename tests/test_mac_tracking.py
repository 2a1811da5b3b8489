"""Direct tests of the proportional tracker (sb3_mac.mac.tracking.ProportionalTracker).

Its docstring: the pinhole model turns the landmark's offset from the image centre into an angle, and ``gain``
times that angle, in whole steps, is commanded (positive: pan left, tilt up); it stops when the landmark's pixel
is in the camera mapping's goal node. Fig. 9's signs: tilting up moves the landmark DOWN the image, panning left
moves it RIGHT, so a landmark right of centre needs a pan right and one below it a tilt down.
"""

import math

import pytest
from fake_robot import FakeRobot, fake_profile

from mac_envs.robots import SimulatedRobot
from sb3_mac.mac import CameraMapping, Detection
from sb3_mac.mac.mappings import GOAL_BAND_STEPS
from sb3_mac.mac.robot import PAN_LEFT, PAN_RIGHT, TILT_DOWN, TILT_UP
from sb3_mac.mac.tracking import ProportionalTracker

PROFILE = fake_profile()  # 160 x 120, hfov 60, vfov 45, 2 deg steps
W, H = PROFILE.camera.image_size
CX, CY = (W - 1) / 2, (H - 1) / 2
FX = (W / 2) / math.tan(math.radians(PROFILE.camera.hfov_deg) / 2)
FY = (H / 2) / math.tan(math.radians(PROFILE.camera.vfov_deg) / 2)
STEP = PROFILE.camera.pan_step_deg
assert STEP == PROFILE.camera.tilt_step_deg


def _tracker(gain=1.0, max_rounds=4, grid=(9, 9)):
    return ProportionalTracker(PROFILE, CameraMapping.from_profile(PROFILE, grid, goal_band=True), gain, max_rounds)


def _at_angles(right_deg, down_deg):
    """The pixel of a landmark ``right_deg`` right of and ``down_deg`` below the optical axis."""
    return CX + FX * math.tan(math.radians(right_deg)), CY + FY * math.tan(math.radians(down_deg))


def _robot_seeing(x, y, distance_m=1.0, **kwargs):
    """A fake robot whose landmark projects at ``(x, y)``; ``kwargs`` go to FakeRobot (pan, platform)."""
    robot = FakeRobot(**kwargs)
    bearing = math.radians(robot.pan) - math.atan((x - CX) / FX)
    offset = robot.platform.camera.forward_offset_m
    robot.landmark = (offset + distance_m * math.cos(bearing), distance_m * math.sin(bearing))
    robot.tilt = math.degrees(math.atan((y - CY) / FY) - math.atan(robot.platform.camera.height_m / distance_m))
    assert robot.landmark_pixel() == pytest.approx((x, y), abs=1e-6)
    return robot


class Recording:
    """Wraps a fake robot: logs each camera command with the landmark's true pixel before and after."""

    def __init__(self, robot):
        self.robot, self.platform = robot, robot.platform
        self.log, self.images = [], 0

    def read_image(self):
        self.images += 1
        return self.robot.read_image()

    def read_pan_tilt(self):
        return self.robot.read_pan_tilt()

    def command_pan_tilt(self, action):
        before = self.robot.landmark_pixel()
        executed = self.robot.command_pan_tilt(action)
        self.log.append((int(action), executed, before, self.robot.landmark_pixel()))
        return executed

    def command_base(self, action):
        raise AssertionError("the tracker must not move the base")


@pytest.mark.parametrize(
    "right, down, gain, steps",
    [
        (10.0, 0.0, 1.0, (-5, 0)),  # right of centre: pan right (negative), 10 deg / 2 deg
        (-10.0, 0.0, 1.0, (5, 0)),
        (0.0, 6.0, 1.0, (0, -3)),  # below centre: tilt down (negative)
        (0.0, -6.0, 1.0, (0, 3)),
        (12.0, -8.0, 0.5, (-3, 2)),  # half the angle
        (-3.0, 3.0, 2.0, (3, -3)),
    ],
)
def test_steps_are_gain_times_the_angular_offset_in_whole_steps(right, down, gain, steps):
    tracker = _tracker(gain)
    assert tracker.steps(Detection(True, *_at_angles(right, down), 49, (W, H))) == steps


@pytest.mark.parametrize("right, down", [(12.0, 8.0), (-12.0, 8.0), (12.0, -8.0), (-12.0, -8.0), (20.0, 0.0)])
def test_every_command_moves_the_landmark_towards_the_centre_until_it_is_in_the_goal_node(right, down):
    tracker = _tracker()
    robot = Recording(_robot_seeing(*_at_angles(right, down)))
    detection, commanded = tracker.centre(robot)
    assert commanded == len(robot.log) == robot.robot.commands["camera"] > 0
    assert detection.visible and tracker.mapping.node(detection.x_px, detection.y_px) == tracker.mapping.goal
    for action, executed, before, after in robot.log:
        assert executed
        if action in (PAN_LEFT, PAN_RIGHT):
            assert abs(after[0] - CX) < abs(before[0] - CX) and after[1] == pytest.approx(before[1])
        else:
            assert abs(after[1] - CY) < abs(before[1] - CY)
    first_pan = next(a for a, *_ in robot.log if a in (PAN_LEFT, PAN_RIGHT))
    assert first_pan == (PAN_RIGHT if right > 0 else PAN_LEFT)  # landmark right of centre: pan right
    if down:
        first_tilt = next(a for a, *_ in robot.log if a in (TILT_UP, TILT_DOWN))
        assert first_tilt == (TILT_DOWN if down > 0 else TILT_UP)  # landmark below centre: tilt down
    # gain 1: the first round alone commands the whole offset, so one round suffices
    assert len(robot.log) == abs(round(right / STEP)) + abs(round(down / STEP))
    left, top, right_edge, bottom = tracker.mapping.goal_region_px()
    x, y = robot.robot.landmark_pixel()
    assert left <= x + 0.5 <= right_edge and top <= y + 0.5 <= bottom


@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.7])
def test_a_landmark_within_the_goal_band_gets_no_command(fraction):
    """The band is GOAL_BAND_STEPS (1.5) steps' image shift wide: within ``fraction`` of its half-width, no move."""
    tracker = _tracker()
    half_band = GOAL_BAND_STEPS * PROFILE.camera.pixels_per_pan_step / 2
    for sx, sy in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
        x, y = CX + sx * fraction * half_band, CY + sy * fraction * half_band
        robot = Recording(_robot_seeing(x, y))
        given = Detection(True, x, y, 49, (W, H))
        detection, commanded = tracker.centre(robot, given)
        assert commanded == 0 and robot.log == [] and detection is given and robot.images == 0
        detection, commanded = tracker.centre(robot)  # from its own frame
        assert commanded == 0 and robot.log == [] and detection.visible


def test_just_outside_the_goal_band_one_step_centres_it():
    tracker = _tracker()
    band_px = GOAL_BAND_STEPS * PROFILE.camera.pixels_per_pan_step
    robot = Recording(_robot_seeing(CX + 0.5 * band_px + 1.0, CY))  # 0.75 step + 1 px: rounds to one step
    detection, commanded = tracker.centre(robot)
    assert commanded == 1 and [a for a, *_ in robot.log] == [PAN_RIGHT]
    assert tracker.mapping.node(detection.x_px, detection.y_px) == tracker.mapping.goal


def test_a_narrow_goal_band_still_gets_one_step_towards_the_centre():
    """With a band narrower than a step an offset can round to zero steps outside the band: the docstring's
    rule then commands one step towards the centre."""
    mapping = CameraMapping((W, H), (9, 9), goal_band_px=(2.0, 2.0))
    tracker = ProportionalTracker(PROFILE, mapping, max_rounds=1)
    for dx, dy, action in ((2.0, 0.0, PAN_RIGHT), (-2.0, 0.0, PAN_LEFT), (0.0, 2.0, TILT_DOWN), (0.0, -2.0, TILT_UP)):
        detection = Detection(True, CX + dx, CY + dy, 49, (W, H))
        assert tracker.steps(detection) == (0, 0) and mapping.node(detection.x_px, detection.y_px) != mapping.goal
        robot = Recording(_robot_seeing(CX + dx, CY + dy))
        _, commanded = tracker.centre(robot, detection)
        assert commanded == 1 and [a for a, *_ in robot.log] == [action]


def test_a_landmark_not_in_view_gets_no_command():
    tracker = _tracker()
    robot = Recording(FakeRobot(visible=False))
    detection, commanded = tracker.centre(robot)
    assert not detection.visible and commanded == 0 and robot.log == []


def test_past_the_pan_range_it_stops_after_the_refused_command():
    """At the pan limit (90 deg) with the landmark further left: the pan left is refused, nothing moved, stop."""
    robot = Recording(_robot_seeing(*_at_angles(-10.0, 0.0), pan=90.0))
    detection, commanded = _tracker().centre(robot)
    assert commanded == 1 and robot.log[0][:2] == (PAN_LEFT, False)
    assert robot.robot.read_pan_tilt()[0] == 90.0 and detection.visible


def test_max_rounds_bounds_the_detect_and_command_rounds():
    tracker = _tracker(gain=0.2, max_rounds=2)  # a fifth of 20 deg: 2 steps per round
    robot = Recording(_robot_seeing(*_at_angles(20.0, 0.0)))
    detection, commanded = tracker.centre(robot)
    assert robot.images <= 1 + 2
    assert commanded == len(robot.log) == robot.robot.commands["camera"]
    assert 0 < commanded < round(20.0 / STEP)
    assert tracker.mapping.node(detection.x_px, detection.y_px) != tracker.mapping.goal  # not yet centred


def test_command_sends_signed_steps_and_reports_refusals():
    robot = FakeRobot(pan=0.0, tilt=-20.0)
    assert ProportionalTracker.command(robot, 3, -2) == (5, True)  # 3 pan left, 2 tilt down
    assert robot.read_pan_tilt() == (3 * STEP, -20.0 - 2 * STEP)
    assert ProportionalTracker.command(robot, 0, 0) == (0, False)
    robot = FakeRobot(pan=90.0, tilt=20.0)  # both at their upper limits
    assert ProportionalTracker.command(robot, 4, 4) == (2, False)  # one refused step per axis, then that axis stops
    assert robot.read_pan_tilt() == (90.0, 20.0)
    assert ProportionalTracker.command(robot, 2, -1) == (2, True)  # 1 refused pan (the axis stops), 1 tilt: moved
    assert robot.read_pan_tilt() == (90.0, 20.0 - STEP)


@pytest.mark.parametrize("gain", [0.0, -0.5, 2.01])
def test_a_gain_outside_zero_to_two_is_refused(gain):
    with pytest.raises(ValueError, match=r"gain must be in \(0, 2\]"):
        _tracker(gain)


@pytest.mark.parametrize("max_rounds", [0, -1])
def test_max_rounds_below_one_is_refused(max_rounds):
    with pytest.raises(ValueError, match="max_rounds must be >= 1"):
        _tracker(max_rounds=max_rounds)


@pytest.mark.parametrize("bearing", [8.0, -8.0])
def test_the_tracker_centres_the_landmark_on_the_simulated_peoplebot(bearing):
    robot = SimulatedRobot("peoplebot", landmark_bearing_deg=bearing, seed=0)
    mapping = CameraMapping.from_profile(robot.platform, (9, 9))
    tracker = ProportionalTracker(robot.platform, mapping)
    start = tracker.recognizer.detect(robot.read_image())
    assert start.visible and mapping.node(start.x_px, start.y_px) != mapping.goal
    detection, commanded = tracker.centre(robot)
    assert commanded > 0 and detection.visible and detection.pixel_error < start.pixel_error
    assert mapping.node(detection.x_px, detection.y_px) == mapping.goal
    pan, _ = robot.read_pan_tilt()
    assert math.copysign(1, pan) == math.copysign(1, bearing)  # a landmark on the left: pan left (positive)
    left, top, right, bottom = mapping.goal_region_px()
    u, v = robot.landmark_pixel()  # continuous coordinates, pixel centres at + 0.5
    assert left - 1 <= u <= right + 1 and top - 1 <= v <= bottom + 1
