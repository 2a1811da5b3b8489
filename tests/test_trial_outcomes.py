"""The outcome definitions every robot-test table reads: the two-sided tolerance, contact as its own end, and the
camera test's Dist over every trial."""

from __future__ import annotations

import math

import pytest

from sb3_mac.experiments.statistics import rate_difference_ci, solved_fraction_ci
from sb3_mac.experiments.trial_outcomes import bad_contact, camera_dist, counts, excess, on_target, reaches


def _run(status="reached", final=5.0, goal=4.0):
    return {"status": status, "final_distance_cm": final, "goal_entry_cm": goal}


def test_within_two_cm_is_two_sided():
    assert on_target(_run(final=5.9, goal=4.0)) and on_target(_run(final=2.0, goal=4.0))
    assert not on_target(_run(final=6.1, goal=4.0))  # beyond
    assert not on_target(_run(final=1.9, goal=4.0))  # far closer than the goal node begins: an overshoot
    assert excess(_run(final=1.0, goal=4.0)) == -3.0
    with pytest.raises(ValueError, match="within_cm must be a positive distance in cm, got 0"):
        on_target(_run(), within_cm=0)


def test_contact_reaches_only_where_the_goal_entry_distance_is_contact():
    bumped = _run("contact", final=0.0, goal=3.3)
    assert not reaches(bumped) and bad_contact(bumped) and not on_target(bumped)  # though |excess| is 3.3 ...
    near = _run("contact", final=0.0, goal=1.5)
    assert not reaches(near) and not on_target(near)  # ... or within 2 cm: it did not stop at its goal
    at_goal = _run("contact", final=0.0, goal=0.0)
    assert reaches(at_goal) and on_target(at_goal) and not bad_contact(at_goal)
    assert not reaches(_run("step_limit", final=4.0, goal=4.0))
    rows = [bumped, near, at_goal, _run(), _run("step_limit")]
    assert counts(rows) == {"runs": 5, "reached": 2, "on_target": 2, "contact": 3, "bad_contact": 2, "step_limit": 1}


def test_a_run_without_ground_truth_is_never_on_target():
    assert reaches(_run(final=None, goal=None)) and not on_target(_run(final=None, goal=None))


def test_camera_dist_counts_a_landmark_never_in_view_as_half_the_image_width():
    assert camera_dist({"pixel_error": 12.5, "status": "aligned"}, 460) == 12.5
    assert camera_dist({"pixel_error": None, "status": "not_found"}, 460) == 230.0
    assert camera_dist({"pixel_error": math.nan, "status": "lost"}, 172) == 86.0


def test_rate_difference_interval_is_newcombes_and_covers_zero_for_equal_rates():
    d = rate_difference_ci(45, 48, 30, 48)
    assert d.value == pytest.approx(15 / 48) and d.low < d.value < d.high
    a, b = solved_fraction_ci(45, 48), solved_fraction_ci(30, 48)
    assert d.low == pytest.approx(d.value - math.hypot(a.value - a.low, b.high - b.value))
    same = rate_difference_ci(20, 40, 20, 40)
    assert same.value == 0 and same.low < 0 < same.high and same.low == pytest.approx(-same.high)
    # Newcombe (1998), Table II, example (a): 56/70 - 48/80 = 0.2, method 10 gives [0.0524, 0.3339]
    example = rate_difference_ci(56, 70, 48, 80)
    assert (round(example.low, 4), round(example.high, 4)) == (0.0524, 0.3339)


def _held(robot, grid, n_on, n_off, bad=0):
    """Held-out rows of one cell: ``n_on`` on target, ``n_off`` reached 3 cm inside, ``bad`` contacts before it."""
    row = {"part": "held_out", "robot": robot, "navigation_grid": list(grid), "goal_entry_cm": 5.0}
    return (
        [{**row, "status": "reached", "final_distance_cm": 5.5}] * n_on
        + [{**row, "status": "reached", "final_distance_cm": 2.0}] * n_off
        + [{**row, "status": "contact", "final_distance_cm": 0.0}] * bad
    )


def test_the_held_out_goal_is_95_percent_on_target_and_no_contact_before_the_goal_per_cell():
    from sb3_mac.experiments.robot_tests_report import goal_met, held_out_goal_line

    assert goal_met(_held("aibo", (9, 7), 19, 1))  # 95% exactly
    assert not goal_met(_held("aibo", (9, 7), 18, 2))  # 90%
    assert not goal_met(_held("aibo", (9, 7), 40, 0, bad=1))  # 40/41 on target, but one contact before the goal
    assert goal_met(_held("mujoco-minibot", (9, 7), 18, 2))  # 90%: the bar in MuJoCo
    assert not goal_met(_held("mujoco-minibot", (9, 7), 17, 3)) and not goal_met(
        _held("mujoco-minibot", (9, 7), 30, 0, 1)
    )
    rows = _held("aibo", (9, 7), 20, 0) + _held("aibo", (21, 21), 18, 2) + _held("minibot", (9, 7), 30, 0, bad=1)
    line = held_out_goal_line(rows)
    failing = line.split("fails for ")[1].split(" (")[0]
    assert "**not met**" in line and failing == "aibo 21x21, minibot 9x7" and "(1 of 3 " in line
    everywhere = held_out_goal_line(_held("aibo", (9, 7), 20, 0))
    assert "not met" not in everywhere and "(1 of 1 " in everywhere
    assert held_out_goal_line([{**r, "part": "ablation"} for r in rows]) is None
