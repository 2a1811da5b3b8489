"""sb3_mac.experiments.simulator_gaps: the two simulators' base actions and recognition, measured on the robots
(a few actions and starts: seconds)."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_mac.experiments.simulator_gaps import (
    PAIRS,
    base_motion,
    first_action_share,
    gaps_document,
    recognition_errors,
    write_gaps,
)


def test_our_simulator_moves_as_commanded_and_mujocos_first_action_from_rest_lags():
    ours, mujoco = base_motion("peoplebot", range(3), 3), base_motion("mujoco-peoplebot", range(3), 3)
    assert ours.forward_m.shape == (3, 3) == mujoco.rotate_deg.shape
    forward, rotate = first_action_share(ours)
    assert abs(forward - 1) < 0.05 and abs(rotate - 1) < 0.05  # the commanded step with 2 % noise, either way
    forward, rotate = first_action_share(mujoco)
    assert 0.3 < forward < 0.9 and 0.3 < rotate < 0.9  # inertia: short of the step, yet moving
    assert abs(mujoco.forward_m[:, 1:].mean() / mujoco.step_m - 1) < 0.1  # the next actions catch up
    # with no more base actions, ours stands still and MuJoCo's base rolls on towards its last setpoint
    assert ours.coast_m.shape == (3,) and np.all(ours.coast_m == 0.0)
    assert np.all((0.001 < mujoco.coast_m) & (mujoco.coast_m < mujoco.step_m))
    with pytest.raises(ValueError, match="actions must be a positive number"):
        base_motion("peoplebot", range(1), 0)


def test_recognition_finds_the_landmark_centre_within_a_pixel_in_both_simulators():
    for robot in ("minibot", "mujoco-minibot"):
        rows = recognition_errors(robot, distances=(1.0,), bearings=(0.0, 10.0), seeds=(0,))
        assert [r["found"] for r in rows] == [True, True]
        assert all(0 <= r["error_px"] < 1.0 for r in rows), rows


def test_the_document_reads_each_pair_from_its_numbers(tmp_path, monkeypatch):
    from sb3_mac.experiments import simulator_gaps

    robots = [robot for pair in PAIRS for robot in pair]
    motions = [base_motion(robot, range(2), 2) for robot in robots]
    found, missed = {"found": True, "error_px": 0.25, "distance_m": 1.0}, {"found": False, "error_px": np.nan}
    recognition = {robot: [found, {**missed, "distance_m": 2.0}] for robot in robots}
    text = gaps_document(motions, recognition, "python scripts/simulator_gaps.py", "simulator_gaps.png")
    for robot in robots:
        assert f"| {robot} |" in text
    assert "| mujoco-minibot | simulated in MuJoCo | 1/2 | 0.2 | 0.2 | 0.2 |" in text
    assert text.count("- mujoco-") == 2 and "within 0.2 px" in text  # 0.25 shown to one decimal
    monkeypatch.setattr(simulator_gaps, "recognition_errors", lambda robot: recognition[robot])
    near = {robot: simulator_gaps.near_goal_recognition(robot, (2.0,), (0.0, 6.0)) for robot in robots}
    monkeypatch.setattr(simulator_gaps, "near_goal_recognition", lambda robot: near[robot])
    written = write_gaps(tmp_path, "cmd", range(1))
    assert written["picture"].stat().st_size > 10_000 and "cmd" in written["document"].read_text()
    assert written["near_goal_picture"].stat().st_size > 10_000
    text = written["document"].read_text()
    assert "## Near the goal" in text and "(simulator_gaps_near_goal.png)" in text
    row = next(line for line in text.splitlines() if line.startswith("| mujoco-minibot | simulated in MuJoCo | 3.6 |"))
    centroid, circle = (float(v) for v in row.split("|")[4].split(":")[1].split("/"))
    assert centroid == pytest.approx(max(r["centroid_px"] for r in near["mujoco-minibot"]["rows"]), abs=0.05)
    assert circle < centroid


def test_near_the_goal_the_cropped_balls_centroid_is_off_and_its_circle_is_not():
    from sb3_mac.experiments.simulator_gaps import clipped_frame, near_goal_recognition

    near = near_goal_recognition("mujoco-minibot", (2.0,), (0.0, 6.0))
    assert near["goal_entry_cm"] == pytest.approx(3.6, abs=0.05)  # tests/test_mujoco_robot.py pins it too
    aimed, above = near["rows"]
    assert abs(aimed["front_cm"] - 2.0) < 0.01 and aimed["rows_share"] > 0.9  # the ball fills the frame
    assert above["cropped"] and above["centroid_px"] > 5.0 and above["circle_px"] < 2.5
    assert aimed["centroid_px"] < 1.5  # aimed, the frame cuts it about evenly: the centroid is near the centre
    ours = near_goal_recognition("minibot", (4.0,), (6.0,))["rows"][0]
    assert not ours["cropped"] and ours["circle_px"] == ours["centroid_px"]  # nothing to fit: the paper's centre
    frames = clipped_frame("mujoco-minibot", 6.0, 2.3)
    assert 0.15 < frames["default_near_m"] < 0.25  # 1 % of the room's extent
    ring, whole = (
        np.all(np.abs(f.astype(int) - f[0, 0].astype(int)) < 40, axis=2) for f in (frames["default"], frames["ours"])
    )
    assert ring[frames["default"].shape[0] // 2, frames["default"].shape[1] // 2]  # the ball's middle shows the wall
    assert not whole[whole.shape[0] // 2, whole.shape[1] // 2]  # with our plane it shows the ball
