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
    written = write_gaps(tmp_path, "cmd", range(1))
    assert written["picture"].stat().st_size > 10_000 and "cmd" in written["document"].read_text()
