"""The reproduction runs the paper's protocol by default (sb3_mac.experiments.reproduction): the paper's controller,
its trial counts, Dist over all trials, independent camera-test starts; the tilt cut's calibration; the paper's
defects counted once each."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_mac.experiments import paper
from sb3_mac.experiments import reproduction as rep
from sb3_mac.experiments.robot_trials import Unit
from sb3_mac.mac.options import PAPER


def _units(role: str, grids) -> dict:
    return {g: Unit("foster_ac", role, g, f"{role}-{g[0]}x{g[1]}.zip", f"{role}{g[0]}x{g[1]}") for g in grids}


def test_the_reproduction_defaults_are_the_paper_protocol():
    plan = rep.full_plan()
    assert plan.options == PAPER and plan.options.name == "paper"
    assert plan.camera_angles == paper.CAMERA_TEST_ANGLES == (-120, -90, -45, 0, 45, 90, 120)
    assert plan.orientations == paper.MAC_TEST_ORIENTATIONS == (-90, -45, 0, 45, 90)
    assert plan.camera_seeds == 5 and plan.mac_seeds == 5  # Tables 6-11: 5 per bearing; Tables 13-14: 25 per cell
    assert set(plan.robots) >= {"peoplebot", "aibo"}
    assert plan.drawn_tie_break is False  # the paper's selection rule

    cameras = _units("camera", paper.CAMERA_SIZES)
    navigations = _units("navigation", paper.NAVIGATION_SIZES)
    specs = rep.robot_trial_specs(plan, cameras, navigations)
    for robot in plan.robots:
        camera = [s for s in specs if s.kind == "camera" and s.profile == robot]
        assert all(s.options == PAPER for s in camera)
        for grid in paper.CAMERA_SIZES:
            for angle in plan.camera_angles:
                trials = [s for s in camera if s.camera.grid == grid and s.start.bearing_deg == angle]
                assert sorted(s.start.seed for s in trials) == [0, 1, 2, 3, 4]
        mac = [s for s in specs if s.kind == "mac" and s.profile == robot and s.options == PAPER]
        for c in paper.CAMERA_SIZES:
            for n in paper.NAVIGATION_SIZES:
                cell = [s for s in mac if s.camera.grid == c and s.navigation.grid == n]
                assert len(cell) == 25 and len({s.key for s in cell}) == 25
        # the only other controller is the reduced uniform-tilt-cut set: the paper's in every other respect
        others = {s.options for s in specs if s.options != PAPER}
        assert others == {PAPER.with_(tilt_cut="uniform")}


def test_the_command_line_defaults_are_the_paper_protocol():
    from sb3_mac.experiments.reproduce_paper import parse_args

    args = parse_args([])
    assert (args.camera_seeds, args.mac_seeds, args.drawn_tie_break) == (5, 5, False)
    assert tuple(args.robots) == rep.PAPER_ROBOTS


def test_dist_is_over_all_trials_a_landmark_out_of_view_counting_half_the_image_width():
    from sb3_mac.experiments.reproduction_report import dist_over_all_trials

    trials = [{"pixel_error": 4.0}, {"pixel_error": 6.0}, {"pixel_error": None}]  # the last never in view
    assert dist_over_all_trials(trials, 172) == pytest.approx((4 + 6 + 86) / 3)


@pytest.mark.parametrize("robot", ["peoplebot", "aibo"])
def test_no_two_camera_test_bearings_share_a_trial(robot):
    from sb3_mac.experiments.robot_envs import camera_test_robot

    starts = {}
    for bearing in (-90, -45, 45, 90):
        for seed in range(5):
            r = camera_test_robot(robot, bearing, seed)
            pan, tilt = r.read_pan_tilt()
            starts[bearing, seed] = ((round(bearing - pan, 6), round(tilt, 6)), r.read_image())
    keys = list(starts)
    for i, a in enumerate(keys):
        for b in keys[i + 1 :]:
            assert starts[a][0] != starts[b][0], f"{a} and {b} share their (offset, tilt steps) draw"
            assert not np.array_equal(starts[a][1], starts[b][1]), f"{a} and {b} share their start image"


def test_the_paper_tilt_cut_is_the_calibration_on_table_13():
    from sb3_mac.experiments.tilt_cut_calibration import STEP, calibrate
    from sb3_mac.mac.mappings import PAPER_TILT_CUT_EXPONENT

    calibration = calibrate()
    assert abs(calibration.exponent - PAPER_TILT_CUT_EXPONENT) <= STEP / 2
    table = "\n".join(calibration.markdown())
    assert "Table 13 row mean (calibration)" in table and "Table 14 row mean (test, never fitted)" in table
    by = {r.grid: r for r in calibration.rows}
    assert by[9, 7].table_13 == pytest.approx(np.mean([2.64, 2.76, 2.72, 2.52, 3.04, 2.36]))
    # the uniform cut (equal rows) has larger goal-entry distances wherever the goal row begins before contact
    assert by[9, 7].peoplebot_uniform_cut > by[9, 7].peoplebot_paper_cut


def test_the_sensitivity_table_moves_the_estimated_values_on_a_copy():
    from mac_envs.robots import load_profile
    from sb3_mac.experiments.tilt_cut_calibration import goal_entry_cm, modified_platform, sensitivity

    before = load_profile("peoplebot").platform
    moved = modified_platform("peoplebot", "camera", "forward_offset_m", 0.02)
    assert moved.camera.forward_offset_m == pytest.approx(before.camera.forward_offset_m + 0.02)
    assert load_profile("peoplebot").platform == before  # the profile is unchanged
    assert goal_entry_cm("peoplebot", (9, 7), 1.13, moved) == pytest.approx(
        goal_entry_cm("peoplebot", (9, 7), 1.13) + 2
    )
    lines = sensitivity(("aibo",))
    assert len(lines) == 2 + len(paper.NAVIGATION_SIZES) and "forward_offset_m +2 cm" in lines[0]


def test_the_papers_defects_are_counted_once_and_the_protocol_guess_apart():
    checks = paper.consistency_checks()
    defects = paper.independent_defects(checks)
    failing = [c for c in checks if c.kind == "defect" and not c.consistent]
    assert len(defects) < len(failing)
    (aibo,) = [d for d in defects if "over the 25 successful" in d]
    assert {c.table for c in defects[aibo]} == {"Table 9", "Table 10", "Table 11 vs Table 9", "Table 11 vs Table 10"}
    assert all(c.kind == "defect" for d in defects.values() for c in d)
    guesses = [c for c in checks if c.kind == "protocol guess"]
    assert len(guesses) == 12 and [c.what.split(":")[0] for c in guesses if not c.consistent] == ["33x25"]
    (fig10,) = [d for d in defects if d.startswith("Fig. 10")]
    assert all(
        c.printed.startswith(paper.FORWARD_IN_FIG_10_CAPTION[side])
        for c, side in zip(defects[fig10], ("left", "right"))
    )
    assert paper.TABLE_2["forward", "left"] == paper.FORWARD_IN_TEXT["left"] == "pan left"
    assert paper.FORWARD_IN_FIG_10_CAPTION["left"] == "pan right"
    assert len(defects) == 7
