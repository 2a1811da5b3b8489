"""The MAC controller on a fake robot (tests/fake_robot.py): its logic works on any Robot."""

import math

import numpy as np
import pytest
from fake_robot import BareRobot, FakeRobot, OracleUnit, fake_profile
from gymnasium import spaces

from sb3_mac.mac import MACController
from sb3_mac.mac.options import OURS, PAPER


def controller(camera_grid=(9, 7), navigation_grid=(11, 11), **kwargs):
    return MACController(OracleUnit("camera", camera_grid), OracleUnit("navigation", navigation_grid), **kwargs)


@pytest.mark.parametrize("options", [PAPER, OURS], ids=["paper", "ours"])
@pytest.mark.parametrize("navigation_grid", [(5, 5), (11, 11)])
@pytest.mark.parametrize("bearing", [0.0, 90.0, -90.0])
def test_run_reaches_the_landmark_on_two_grid_sizes(bearing, navigation_grid, options):
    robot = FakeRobot(landmark_bearing_deg=bearing, landmark_distance_m=1.5)
    record = controller(navigation_grid=navigation_grid, options=options).run(robot)
    assert record.status == "reached"
    assert record.final_distance_cm < 150 - 30
    mapping = controller(navigation_grid=navigation_grid, options=options).mappings(robot.platform)[1]
    camera = robot.platform.camera
    if options.head_lag_correction:
        # the landmark's direction ended in the goal node, to within the goal band (1.5 steps), inside which
        # the controller reads the head's own angles
        pan, tilt = mapping.landmark_angles(*record.trajectory.pan_tilt[-1], *record.trajectory.pixels[-1])
        assert tilt <= mapping.goal_tilt_boundary_deg + 1.5 * camera.tilt_step_deg
        assert abs(pan) <= 180 / navigation_grid[0] / 2 + 1.5 * camera.pan_step_deg  # ended in the centre column
    else:  # the paper's: the head's angles are the direction, and they ended in the goal node
        assert mapping.node(*record.trajectory.pan_tilt[-1]) == mapping.goal
    assert record.search_ticks > 0 if abs(bearing) == 90 else record.search_ticks == 0
    assert len(record.trajectory) == record.ticks + 1
    assert not math.isnan(record.goal_entry_cm)


def test_never_visible_landmark_ends_not_found_after_the_search():
    robot = FakeRobot(visible=False)
    record = controller().run(robot, max_steps=100000)
    assert record.status == "not_found"
    assert 0 < record.search_ticks == record.ticks < 5000
    assert robot.commands["base"] > 0  # the search rotated the base after the pan sweeps
    assert controller().align_camera(FakeRobot(visible=False)).status == "not_found"


def test_step_limit_and_robot_without_ground_truth():
    record = controller().run(BareRobot(landmark_bearing_deg=20), max_steps=5)
    assert record.status == "step_limit" and record.ticks == 5
    assert math.isnan(record.final_distance_cm) and math.isnan(record.goal_entry_cm)
    assert record.trajectory.poses[0] is None


def test_align_camera_centres_and_never_moves_the_base():
    robot = FakeRobot(landmark_bearing_deg=30.0, pan=20.0)
    record = controller(camera_grid=(20, 20)).align_camera(robot, max_steps=500)
    assert record.success and robot.commands["base"] == 0
    cw, ch = 160 / 20, 120 / 20
    assert record.pixel_error <= math.hypot(cw / 2, ch / 2) + 1e-9  # inside the goal node


def test_align_camera_fails_past_the_pan_range():
    # Landmark at 110 deg, pan range 90 deg, half field of view 30 deg: in view, cannot be centred.
    robot = FakeRobot(landmark_bearing_deg=110.0, pan=90.0)
    record = controller().align_camera(robot, max_steps=500)
    assert record.status == "at_limit" and not record.success and robot.commands["base"] == 0
    assert record.pixel_error > 30


def test_camera_is_held_at_its_goal():
    robot = FakeRobot(landmark_bearing_deg=0.0)
    robot.tilt = -math.degrees(math.atan2(0.3, 0.9))  # landmark centred
    record = controller().align_camera(robot)
    assert record.status == "aligned" and record.ticks == 0 and robot.commands["camera"] == 0


class AlwaysUnit(OracleUnit):
    def __init__(self, role, grid, action):
        super().__init__(role, grid)
        self.action = action

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.array(self.action), None


def test_lost_landmark_veto_keeps_the_landmark_in_view():
    # A camera unit that always pans left pushes the landmark to the right edge; the veto stops it there.
    robot = FakeRobot(landmark_bearing_deg=-10.0)
    veto = PAPER.with_(veto=True)
    units = AlwaysUnit("camera", (9, 7), 2), OracleUnit("navigation", (11, 11))
    record = MACController(*units, options=veto).align_camera(robot, max_steps=200)
    assert record.vetoes >= 1 and record.status == "at_limit"
    assert record.trajectory.pixels[-1][0] > 160 - 1 - 160 / 60 * 2 * 1.1  # held at the right edge
    assert not math.isnan(record.pixel_error)  # still in view
    # the paper's protocol executes the move: the landmark leaves the image
    paper = MACController(*units).align_camera(FakeRobot(landmark_bearing_deg=-10.0), max_steps=200)
    assert paper.vetoes == 0 and paper.status == "lost" and math.isnan(paper.pixel_error)


def test_threshold_coupling_reaches_too():
    record = controller(coupling="threshold").run(FakeRobot(landmark_bearing_deg=45.0, landmark_distance_m=1.2))
    assert record.status == "reached"


def test_units_that_do_not_fit_their_role_are_refused():
    bad = OracleUnit("camera", (9, 7))
    bad.action_space = spaces.Discrete(5)
    with pytest.raises(ValueError, match=r"camera unit's action space is Discrete\(5\)"):
        MACController(bad, OracleUnit("navigation", (11, 11)))
    bad = OracleUnit("navigation", (11, 11))
    bad.observation_space = spaces.Box(0.0, 1.0, (3,), np.float32)
    with pytest.raises(ValueError, match=r"navigation unit's observation space is Box"):
        MACController(OracleUnit("camera", (9, 7)), bad)
    with pytest.raises(ValueError, match="coupling"):
        controller(coupling="sequential")
    with pytest.raises(ValueError, match="Robot interface"):
        controller().run(object())


def test_unit_grid_must_be_known():
    unit = OracleUnit("camera", (9, 7))
    del unit.mac_grid
    with pytest.raises(ValueError, match="camera_grid"):
        MACController(unit, OracleUnit("navigation", (11, 11)))
    assert MACController(unit, OracleUnit("navigation", (11, 11)), camera_grid=(9, 7)).camera_grid == (9, 7)


def test_fake_profile_is_used_not_hard_coded():
    wide = fake_profile(image_size=(320, 240))
    record = controller().align_camera(FakeRobot(wide, landmark_bearing_deg=15.0))
    assert record.success and record.trajectory.pixels[-1][0] > 100


class TieUnit(OracleUnit):
    """A navigation unit with the grid's tie (Table 2): off the centre column, "backward" (1) when greedy, the
    rotation towards the landmark when drawn; it records the ``deterministic`` flags it is asked with."""

    def __init__(self, grid):
        super().__init__("navigation", grid)
        self.flags = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.flags.append(deterministic)
        action, _ = super().predict(observation)
        if deterministic and int(action) in (2, 3):
            action = np.array(1)
        return action, None


@pytest.mark.parametrize("deterministic", [True, False])
def test_navigation_moves_greedy_or_drawn(deterministic):
    """Drawn moves (Eq. 6) are the paper's and the default; greedy ones are an option of ours."""
    unit = TieUnit((11, 11))
    options = PAPER.with_(navigation_greedy=deterministic)
    c = MACController(OracleUnit("camera", (9, 7)), unit, options=options)
    record = c.run(FakeRobot(landmark_bearing_deg=45.0, landmark_distance_m=1.2), max_steps=400)
    assert set(unit.flags) == {deterministic}
    if deterministic:  # asked once per node; it backs away instead of turning
        assert len(unit.flags) < record.ticks and record.status != "reached"
    else:  # asked every tick the navigation unit acts
        assert len(unit.flags) == record.ticks - record.search_ticks and record.status == "reached"
    with pytest.raises(ValueError, match=r"ControllerOptions\.navigation_greedy must be True or False, got 'yes'"):
        PAPER.with_(navigation_greedy="yes")
    with pytest.raises(ValueError, match=r"options must be a sb3_mac\.mac\.options\.ControllerOptions, got 'ours'"):
        MACController(OracleUnit("camera", (9, 7)), unit, options="ours")


class FrozenHead(FakeRobot):
    """A robot whose pan-tilt head refuses every command: the camera stays at pan 0, tilt -20."""

    def command_pan_tilt(self, action):
        self.commands["camera"] += 1
        return False


def test_head_lag_correction_gives_the_landmarks_direction_and_the_paper_the_heads_angles():
    """With the head stuck at pan 0 and the landmark 20 deg to the left (in view, off-centre): with the head-lag
    correction (ours) the navigation unit is given the landmark's direction (the head's angles corrected by its
    pixel offset), so it turns left; the paper's protocol gives it the head's angles, straight ahead, and it
    drives forward."""
    for correction, first in ((True, 2), (False, 0)):
        robot = FrozenHead(landmark_bearing_deg=20.0, landmark_distance_m=1.0)
        ctl = controller(navigation_grid=(11, 11), options=PAPER.with_(head_lag_correction=correction))
        mapping = ctl.mappings(robot.platform)[1]
        assert mapping.node(0.0, -20.0)[0] == mapping.goal[0]  # the head's angles: straight ahead
        record = ctl.run(robot, max_steps=50)
        moves = [a for a in record.trajectory.base_actions if a is not None]
        assert moves[:3] == [first] * 3  # rotate left towards the landmark, or forward
        assert record.trajectory.pan_tilt[-1] == (0.0, -20.0)  # the head never moved


def test_pixel_direction_reads_a_goal_row_narrower_than_a_tilt_step():
    """The PeopleBot's goal row at navigation 17x13 is narrower than its 0.7 deg tilt step (contact lies within one
    step below the row's edge), so the head's angles can step from the row above past it. The head rests 0.3 deg
    above the edge and the landmark, inside the camera's goal band, is 0.2 deg below it and a little to the side:
    with ``pixel_direction`` the landmark's tilt is read from its pixel and the node is the goal; the pan stays the
    head's inside the band. With the head-lag correction alone (no lag inside the band) and in the paper's reading
    the direction is the head's, one row above."""
    from mac_envs.platform import goal_entry_distance_cm
    from mac_envs.robots.profile import load_profile
    from sb3_mac.mac.mappings import goal_band_px
    from sb3_mac.mac.recognition import Detection

    profile = load_profile("peoplebot")
    width, height = profile.camera.image_size
    fy = (height / 2) / math.tan(math.radians(profile.camera.vfov_deg) / 2)
    edge = controller(navigation_grid=(17, 13)).mappings(profile)[1].goal_tilt_boundary_deg
    assert goal_entry_distance_cm(profile, edge - profile.camera.tilt_step_deg, 0.05, 0.05) == 0.0  # contact
    head = edge + 0.3
    y = height / 2 - 0.5 - fy * math.tan(math.radians(-0.5))  # 0.5 deg below the head's axis
    x = width / 2 - 0.5 + 0.3 * goal_band_px(profile)[0] / 2  # a little right, inside the band
    assert abs(y + 0.5 - height / 2) < goal_band_px(profile)[1] / 2  # inside the camera's goal band
    detection = Detection(True, x, y, 500, (width, height))
    for options, from_pixel in (
        (OURS, True),
        (OURS.with_(pixel_direction=False), False),
        (PAPER, False),
        (PAPER.with_(pixel_direction=True), True),
    ):
        ctl = controller(navigation_grid=(17, 13), options=options)
        mapping = ctl.mappings(profile)[1]
        landmark_tilt = mapping.landmark_angles(0.0, head, x, y)[1]
        assert landmark_tilt == pytest.approx(edge - 0.2, abs=0.01)
        pan, tilt = ctl._landmark_direction(profile, mapping, 0.0, head, detection)
        assert pan == 0.0  # the head's pan, inside the band
        assert tilt == (landmark_tilt if from_pixel else head)
        goal = mapping.goal
        assert mapping.node(pan, tilt) == (goal if from_pixel else (goal[0], goal[1] - 1)), options.name


class RecordingUnit(OracleUnit):
    """A navigation unit that records the nodes it is asked at and always drives forward."""

    def __init__(self, grid):
        super().__init__("navigation", grid)
        self.nodes = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        nx, ny = self.mac_grid
        self.nodes.append((round(float(observation[0]) * (nx - 1)), round(float(observation[1]) * (ny - 1))))
        return np.array(0), None


@pytest.mark.parametrize("hysteresis", [0.0, 0.3])
def test_navigation_node_has_hysteresis_but_the_goal_does_not(monkeypatch, hysteresis):
    """The landmark's direction hovers at the centre column's edge, then drops just into the goal row: with
    hysteresis the unit's node stays put instead of flipping every tick, and the run is "reached" as soon as
    the direction is in the goal node (no margin there: the robot's goal-entry distance is the goal node's edge)."""
    unit = RecordingUnit((11, 11))
    ctl = MACController(  # drawn moves (the paper's): the unit is asked every tick (greedy: once per node)
        OracleUnit("camera", (9, 7)), unit, options=PAPER.with_(hysteresis=bool(hysteresis))
    )
    mapping = ctl.mappings(FakeRobot().platform)[1]
    pan_cell, tilt_cell = mapping.cell_deg
    edge, goal_edge = -0.5 * pan_cell, mapping.goal_tilt_boundary_deg
    directions = [(edge + d * pan_cell, -30.0) for d in (0.1, -0.1, 0.1, -0.1, 0.1, -0.1)]
    directions.append((0.0, goal_edge - 0.05 * tilt_cell))  # 0.05 rows into the goal row
    ticks = iter(directions)
    monkeypatch.setattr(MACController, "_landmark_direction", lambda *args: next(ticks))
    record = ctl.run(FakeRobot(landmark_bearing_deg=0.0, landmark_distance_m=1.5), max_steps=50)
    columns = [node[0] for node in unit.nodes]
    assert columns == ([5] * 6 if hysteresis else [5, 6, 5, 6, 5, 6])
    assert record.status == "reached" and record.ticks == 6


def test_the_options_name_what_is_on_and_parse_back():
    from sb3_mac.mac.options import ADDITIONS, OURS_ADDITIONS, ablation, options_named

    assert PAPER.additions == () and OURS.additions == OURS_ADDITIONS and PAPER.name == "paper" and OURS.name == "ours"
    assert set(ADDITIONS) - set(OURS_ADDITIONS) == {"navigation_greedy"}  # measured, and left off
    assert [o.name for o in ablation()] == ["paper", *(f"paper+{a}" for a in ADDITIONS), "ours"]
    assert options_named("ours+navigation_greedy").additions == ADDITIONS
    for options in (*ablation(), PAPER.with_(tilt_cut="uniform"), OURS.with_(tilt_cut="uniform", veto=False)):
        assert options_named(options.name) == options
    assert controller(options=OURS).navigation_hysteresis == 0.3 and controller().navigation_hysteresis == 0.0
    for bad, match in (("paper+band", "additions from goal_band"), ("greedy", "expected 'paper', 'ours'"),
                       ("paper/equal tilt cut", "cut of")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            options_named(bad)


@pytest.mark.parametrize("max_steps", [40, 100000])
def test_the_baseline_and_the_controller_end_a_failed_search_by_one_rule(max_steps):
    """A search cut short by the run's tick limit ends in "step_limit"; one that ran its whole plan, in
    "not_found": the hand-coded baseline reads the same rule as the MAC controller."""
    from sb3_mac.mac.baseline import HandCodedController

    mac = controller().run(FakeRobot(visible=False), max_steps=max_steps)
    baseline_robot = FakeRobot(visible=False)
    baseline = HandCodedController(baseline_robot.platform).run(baseline_robot, max_steps=max_steps)
    expected = "step_limit" if max_steps == 40 else "not_found"
    assert mac.status == baseline.status == expected
    assert mac.ticks == baseline.ticks == (40 if max_steps == 40 else mac.search_ticks)


def test_swapped_units_are_refused_by_their_recorded_roles():
    camera, navigation = OracleUnit("camera", (9, 7)), OracleUnit("navigation", (11, 11))
    with pytest.raises(ValueError, match=r"the camera unit \(the first argument\) is a navigation unit"):
        MACController(navigation, camera)
    with pytest.raises(ValueError, match=r"the navigation unit \(the second argument\) is a camera unit"):
        MACController(OracleUnit("camera", (9, 7)), OracleUnit("camera", (11, 11)))
    unrecorded = OracleUnit("navigation", (11, 11))
    del unrecorded.mac_role  # a unit without a record of its role: its spaces are all there is to check
    assert MACController(camera, unrecorded).navigation_grid == (11, 11)


def test_a_passed_grid_that_disagrees_with_the_units_own_is_refused_naming_both():
    camera, navigation = OracleUnit("camera", (9, 7)), OracleUnit("navigation", (11, 11))
    with pytest.raises(ValueError, match=r"navigation_grid=\(5, 5\).*records 11x11 \(mac_grid\)"):
        MACController(camera, navigation, navigation_grid=(5, 5))
    with pytest.raises(ValueError, match=r"camera_grid=\(9, 9\).*records 9x7 \(mac_grid\)"):
        MACController(camera, navigation, camera_grid=(9, 9))
    agreed = MACController(camera, navigation, camera_grid=[9, 7], navigation_grid=(11, 11))
    assert (agreed.camera_grid, agreed.navigation_grid) == ((9, 7), (11, 11))


def test_a_units_own_records_of_its_grid_must_agree():
    """FosterAC records the grid of the env it was built for (``env_grid``); a ``mac_grid`` set to another one
    (a 5x5 unit filed as 11x11) is refused, naming both; a unit with only FosterAC's record needs no grid."""
    navigation = OracleUnit("navigation", (11, 11))
    navigation.env_grid = (5, 5)
    with pytest.raises(ValueError, match=r"navigation unit records two grids: 11x11 \(mac_grid\) and 5x5 \(env_grid\)"):
        MACController(OracleUnit("camera", (9, 7)), navigation)
    del navigation.mac_grid
    assert MACController(OracleUnit("camera", (9, 7)), navigation).navigation_grid == (5, 5)
    with pytest.raises(ValueError, match=r"navigation_grid=\(11, 11\).*records 5x5 \(env_grid\)"):
        MACController(OracleUnit("camera", (9, 7)), navigation, navigation_grid=(11, 11))


def test_base_waits_for_camera_holds_the_base_until_the_camera_has_caught_up():
    """The landmark starts off-centre: the paper's controller moves the base on the first tick, with
    base_waits_for_camera the camera centres the landmark first; with the head refusing every command
    (caught up as far as it can be) the base moves at once either way."""
    first_base_tick = {}
    for waits in (False, True):
        ctl = controller(options=PAPER.with_(base_waits_for_camera=waits))
        record = ctl.run(FakeRobot(landmark_bearing_deg=12.0, landmark_distance_m=1.5, pan=0.0), max_steps=60)
        moves = record.trajectory.base_actions
        first_base_tick[waits] = next(i for i, a in enumerate(moves) if a is not None)
        if waits:  # no base move while the camera still had a move to make
            camera_moves = [i for i, a in enumerate(record.trajectory.camera_actions) if a is not None]
            assert camera_moves and first_base_tick[waits] > camera_moves[0]
    assert first_base_tick[False] == 0 and first_base_tick[True] > 0
    frozen = controller(options=PAPER.with_(base_waits_for_camera=True))
    record = frozen.run(FrozenHead(landmark_bearing_deg=12.0, landmark_distance_m=1.0), max_steps=20)
    assert record.trajectory.base_actions[1] is not None  # refused on tick 0: stuck, so caught up


def test_goal_step_rounding_ends_one_step_early_only_where_that_step_overshoots_more():
    from sb3_mac.mac.mappings import NavigationMapping

    profile = fake_profile()
    mapping = NavigationMapping((-90.0, 90.0), (-80.0, 30.0), (11, 11))
    edge = -mapping.goal_tilt_boundary_deg  # depression of the goal row's edge
    height, step = profile.camera.height_m, profile.base.step_m
    at_edge = height / math.tan(math.radians(edge))
    node = (mapping.goal[0], mapping.goal[1] - 1)

    def depression(short_m: float) -> float:  # the depression at which the landmark is short_m short of the edge
        return math.degrees(math.atan(height / (at_edge + short_m)))

    def pixel_m(short_m: float) -> float:  # one pixel of tilt's floor distance there (ties go to stopping)
        fy = (profile.camera.image_size[1] / 2) / math.tan(math.radians(profile.camera.vfov_deg) / 2)
        return height / math.sin(math.radians(depression(short_m))) ** 2 * math.atan(1 / fy)

    rounds = MACController._rounds_into_goal
    assert rounds(mapping, profile, (0.0, -depression(0.4 * step)), node)  # the step overshoots by 0.6: stop
    tie = 0.5 * step + 0.9 * pixel_m(0.5 * step)  # the step is nearer, but by less than a pixel's worth: stop
    assert rounds(mapping, profile, (0.0, -depression(tie)), node)
    far = 0.5 * step + 1.1 * pixel_m(0.5 * step)  # nearer by more than that: drive on
    assert not rounds(mapping, profile, (0.0, -depression(far)), node)
    assert not rounds(mapping, profile, (0.0, -depression(0.8 * step)), node)  # it overshoots by 0.2: drive on
    assert not rounds(mapping, profile, (0.0, -depression(0.1 * step)), (node[0] + 1, node[1]))  # another column
    assert not rounds(mapping, profile, (0.0, -depression(0.1 * step)), (node[0], node[1] - 1))  # two rows above
