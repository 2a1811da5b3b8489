"""Direct tests of the search unit (sb3_mac.mac.search, Fig. 5): the plan its docstring defines.

"Tilt level by tilt level (the current tilt first, then downwards, ... then upwards), a pan sweep over the whole
pan range at every heading of the base: a pan sweep at the current heading, then the base turns (half a turn ...)
and the camera sweeps again ... Every turn is followed by a sweep ... It stops when the landmark is seen or
``max_ticks`` actions have been spent, and always ends."
"""

import itertools
import math

import pytest
from fake_robot import FakeRobot, fake_profile

from mac_envs.robots import SimulatedRobot
from sb3_mac.mac import LandmarkRecognizer, search
from sb3_mac.mac.robot import PAN_LEFT, PAN_RIGHT


class Recording:
    """Wraps a robot: logs every command with what the robot returned and the head's angles after it."""

    def __init__(self, robot):
        self.robot = robot
        self.platform = robot.platform
        self.log = []  # (kind, action, executed, pan, tilt)
        self.images = 0

    def read_image(self):
        self.images += 1
        return self.robot.read_image()

    def read_pan_tilt(self):
        return self.robot.read_pan_tilt()

    def command_pan_tilt(self, action):
        executed = self.robot.command_pan_tilt(action)
        self.log.append(("camera", int(action), executed, *self.robot.read_pan_tilt()))
        return executed

    def command_base(self, action):
        executed = self.robot.command_base(action)
        self.log.append(("base", int(action), executed, *self.robot.read_pan_tilt()))
        return executed


def _search(robot, max_ticks=100_000):
    wrapped = Recording(robot)
    ticks = []
    result = search(wrapped, LandmarkRecognizer.from_profile(robot.platform), max_ticks, lambda *a: ticks.append(a))
    return result, wrapped.log, ticks


def _in_image(robot):
    """Ground truth: whether the fake robot draws some of its landmark square (7 x 7 px around the rounded
    projected centre) inside the image."""
    pixel = robot.landmark_pixel()
    width, height = robot.platform.camera.image_size
    if pixel is None:
        return False
    x, y = round(pixel[0]), round(pixel[1])
    return -3 <= x <= width - 1 + 3 and -3 <= y <= height - 1 + 3


@pytest.mark.parametrize("max_ticks", [0, 50])
def test_a_landmark_in_view_is_found_at_once_with_zero_ticks(max_ticks):
    robot = FakeRobot(landmark_bearing_deg=10.0)
    assert _in_image(robot)
    result, log, ticks = _search(robot, max_ticks)
    assert result.found and result.ticks == 0
    assert log == [] and ticks == [] and robot.commands == {"camera": 0, "base": 0}
    x, y = robot.landmark_pixel()
    assert result.detection.visible
    assert result.detection.x_px == pytest.approx(round(x), abs=1) and result.detection.y_px == pytest.approx(
        round(y), abs=1
    )


@pytest.mark.parametrize("bearing", [100.0, -100.0])
def test_a_landmark_beside_the_robot_is_found_by_panning_alone(bearing):
    """Within pan range + half the field of view: the camera finds it, the base never moves."""
    robot = FakeRobot(landmark_bearing_deg=bearing)
    assert not _in_image(robot)
    result, log, _ = _search(robot)
    assert result.found and result.detection.visible and _in_image(robot)
    assert robot.commands["base"] == 0 and robot.pose == (0.0, 0.0, 0.0)
    assert all(kind == "camera" for kind, *_ in log)
    pan, _ = robot.read_pan_tilt()
    assert math.copysign(1, pan) == math.copysign(1, bearing)  # pan positive = left, as the bearing
    assert abs(bearing - pan) < robot.platform.camera.hfov_deg / 2


@pytest.mark.parametrize("bearing", [180.0, -150.0])
def test_a_landmark_behind_the_robot_is_found_by_turning_the_base_after_the_sweep(bearing):
    robot = FakeRobot(landmark_bearing_deg=bearing)
    cam, base = robot.platform.camera, robot.platform.base
    result, log, _ = _search(robot)
    assert result.found and result.detection.visible and _in_image(robot)
    half_turn = math.ceil(180.0 / base.rotate_step_deg)
    assert 0 < robot.commands["base"] <= half_turn
    assert robot.pose[2] == pytest.approx(robot.commands["base"] * base.rotate_step_deg)  # all rotate-left
    first_base = next(i for i, entry in enumerate(log) if entry[0] == "base")
    sweep = log[:first_base]
    # before the base moves, the camera has swept the whole pan range: both ends within half a step
    assert max(p for *_, p, _ in sweep) >= cam.pan_range_deg[1] - cam.pan_step_deg / 2
    assert min(p for *_, p, _ in sweep) <= cam.pan_range_deg[0] + cam.pan_step_deg / 2
    # and the base only turns, in one block (the half turn), not interleaved with the camera
    assert all(kind == "base" for kind, *_ in log[first_base : first_base + robot.commands["base"]])


def _sweeps(log):
    """The log cut into its sweeps: ``(heading, tilt, pans)`` for each run of pan moves between base turns and
    tilt changes (heading counted in turns so far); ``pans`` begins with the pan the sweep started from (seen
    in the image of the tick before)."""
    sweeps, turns, previous, last_pan = [], 0, None, 0.0
    for kind, action, _, pan, tilt in log:
        if kind == "base":
            turns += previous != "base"  # one turn: a run of base moves
        previous = kind
        if kind == "camera" and action in (PAN_LEFT, PAN_RIGHT):
            if not sweeps or sweeps[-1][:2] != (turns, tilt):
                sweeps.append((turns, tilt, [last_pan]))
            sweeps[-1][2].append(pan)
        last_pan = pan
    return sweeps


def test_the_sweep_covers_the_tilt_range_current_tilt_first_then_down_then_up_and_stays_in_range():
    robot = FakeRobot(visible=False, tilt=-20.0)  # never seen: the whole plan runs
    cam = robot.platform.camera
    (pan_low, pan_high), (tilt_low, tilt_high) = cam.pan_range_deg, cam.tilt_range_deg
    result, log, _ = _search(robot)
    assert not result.found
    # the fake's ranges are whole numbers of steps from the start: no command is refused (none goes past a range)
    assert [entry for entry in log if not entry[2]] == []
    assert all(pan_low <= p <= pan_high and tilt_low <= t <= tilt_high for *_, p, t in log)
    # the tilt levels: the tilts at which the pan sweeps run, in order
    sweeps = _sweeps(log)
    levels = []
    for _, tilt, _ in sweeps:
        if not levels or levels[-1] != tilt:
            levels.append(tilt)
    assert levels[0] == -20.0  # the current tilt first
    lowest = levels.index(min(levels))
    assert all(a > b for a, b in itertools.pairwise(levels[: lowest + 1]))  # then downwards
    assert all(a < b for a, b in itertools.pairwise(levels[lowest:]))  # then upwards
    assert lowest > 0 and lowest < len(levels) - 1
    assert min(levels) <= tilt_low + cam.tilt_step_deg / 2 and max(levels) >= tilt_high - cam.tilt_step_deg / 2
    ordered = sorted(levels)
    assert all(b - a <= cam.vfov_deg for a, b in itertools.pairwise(ordered))  # no tilt band is skipped
    # at every level the pan runs to both ends of its range, at both headings (front, and after a half-turn)
    for level in levels:
        for heading in (0, 1):
            pans = [p for turns, t, ps in sweeps if t == level and turns % 2 == heading for p in ps]
            assert max(pans) >= pan_high - cam.pan_step_deg / 2 and min(pans) <= pan_low + cam.pan_step_deg / 2


def test_a_refused_command_at_a_range_end_ends_that_sweep_direction():
    """A range that is not a whole number of steps from the start: the step past the end is refused (the
    contract: return False, do not move), and the search turns round at once: one refused tick per sweep end."""
    robot = FakeRobot(platform=fake_profile(pan_range=(-39.5, 39.5)), visible=False)
    cam = robot.platform.camera
    result, log, _ = _search(robot)
    assert not result.found
    refused = [i for i, entry in enumerate(log) if not entry[2]]
    assert refused  # 38 + 2 > 39.5
    for i in refused:
        kind, action, _, pan, _ = log[i]
        assert kind == "camera" and action in (PAN_LEFT, PAN_RIGHT)
        assert abs(pan) + cam.pan_step_deg > cam.pan_range_deg[1]  # it was the step past the end
        assert i + 1 == len(log) or log[i + 1][:2] != ("camera", action)  # never repeated after a refusal
    assert all(cam.pan_range_deg[0] <= p <= cam.pan_range_deg[1] for *_, p, _ in log)


@pytest.mark.parametrize("max_ticks", [0, 1, 7, 300])
def test_search_stops_at_max_ticks_exactly_reporting_not_found(max_ticks):
    robot = FakeRobot(visible=False)
    result, log, ticks = _search(robot, max_ticks)
    assert not result.found and not result.detection.visible
    assert result.ticks == max_ticks == len(log) == len(ticks) == sum(robot.commands.values())


def test_max_ticks_counts_the_tick_that_finds_the_landmark():
    full, _, _ = _search(FakeRobot(landmark_bearing_deg=100.0))
    assert full.found and full.ticks > 0
    exact, _, _ = _search(FakeRobot(landmark_bearing_deg=100.0), full.ticks)
    assert exact.found and exact.ticks == full.ticks
    short, _, _ = _search(FakeRobot(landmark_bearing_deg=100.0), full.ticks - 1)
    assert not short.found and short.ticks == full.ticks - 1


def test_every_tick_is_one_robot_command_reported_to_on_tick():
    robot = FakeRobot(landmark_bearing_deg=-150.0)
    result, log, ticks = _search(robot)
    assert result.found
    assert result.ticks == len(log) == len(ticks) == sum(robot.commands.values())
    assert [(kind, action, executed) for kind, action, executed, _ in ticks] == [entry[:3] for entry in log]
    assert sum(kind == "camera" for kind, *_ in ticks) == robot.commands["camera"]
    assert all(not detection.visible for *_, detection in ticks[:-1]) and ticks[-1][3].visible
    assert ticks[-1][3] == result.detection


def test_a_landmark_never_seen_ends_not_found_after_the_plan():
    robot = FakeRobot(platform=fake_profile(pan_range=(-40.0, 40.0)), visible=False)
    result, log, _ = _search(robot, 10**6)
    assert not result.found and 0 < result.ticks < 10**6
    assert result.ticks == len(log) == sum(robot.commands.values())
    half_turn = math.ceil(180.0 / robot.platform.base.rotate_step_deg)
    assert robot.commands["base"] >= half_turn  # the sweep again after half a turn of the base


@pytest.mark.parametrize(("pan_range", "n_headings"), [((-90.0, 90.0), 2), ((-40.0, 40.0), 4)])
def test_a_failed_search_turns_the_base_only_to_sweep_at_the_next_heading(pan_range, n_headings):
    """No wasted turn (the old plan turned the base another half-turn after its last sweep, 120 base commands
    on the fake robot, not 60): each tilt level is swept at every heading, each turn is followed by a sweep,
    and the search ends with a sweep. A narrow view (80 deg of pan + 30 of half the field) needs 4 headings."""
    from sb3_mac.mac.search import _tilt_levels, headings

    robot = FakeRobot(platform=fake_profile(pan_range=pan_range), visible=False)
    assert headings(robot.platform) == n_headings
    levels = _tilt_levels(robot.platform, robot.read_pan_tilt()[1])
    result, log, _ = _search(robot, 10**6)
    assert not result.found
    turn_steps = math.ceil(360.0 / n_headings / robot.platform.base.rotate_step_deg)
    assert robot.commands["base"] == len(levels) * (n_headings - 1) * turn_steps
    assert log[-1][0] == "camera"  # it ends with a sweep
    base_at = [i for i, entry in enumerate(log) if entry[0] == "base"]
    runs = [i for i in base_at if i + 1 < len(log) and log[i + 1][0] == "camera"]  # the last step of each turn
    assert len(runs) == len(levels) * (n_headings - 1)
    assert all(log[i + 1][1] in (PAN_LEFT, PAN_RIGHT) for i in runs)  # a turn is followed by a pan sweep


@pytest.mark.parametrize("robot_name", ["peoplebot", "aibo", "minibot"])
@pytest.mark.parametrize("bearing", [180.0, 135.0, -135.0])
def test_a_landmark_behind_a_shipped_robot_is_found_well_within_drive_s_tick_limit(robot_name, bearing):
    """The PeopleBot once swept every tilt level in front before turning: 4921 ticks for a landmark at 180 deg,
    2 m, past drive's 3,000 (mac_envs.contract.DRIVE_MAX_TICKS). Now one sweep, a half-turn, and part of a sweep."""
    from mac_envs.contract import DRIVE_MAX_TICKS

    robot = SimulatedRobot(robot_name, landmark_bearing_deg=bearing, landmark_distance_m=2.0, seed=0)
    result = search(robot, LandmarkRecognizer.from_profile(robot.platform), DRIVE_MAX_TICKS)
    assert result.found and result.ticks <= DRIVE_MAX_TICKS // 3
    assert robot.pose[2] != 0.0  # the base turned


def test_search_on_the_simulated_peoplebot_pans_to_a_landmark_out_of_view():
    robot = SimulatedRobot("peoplebot", landmark_bearing_deg=60.0, seed=0)
    cam = robot.platform.camera
    recognizer = LandmarkRecognizer.from_profile(robot.platform)
    assert not recognizer.detect(robot.read_image()).visible
    result, log, _ = _search(robot)
    assert result.found and result.ticks == len(log) > 0
    assert all(kind == "camera" and executed for kind, _, executed, *_ in log)
    assert robot.pose == (0.0, 0.0, 0.0)
    pan, tilt = robot.read_pan_tilt()
    assert 0 < pan <= cam.pan_range_deg[1] and cam.tilt_range_deg[0] <= tilt <= cam.tilt_range_deg[1]
    assert recognizer.detect(robot.read_image()).visible
