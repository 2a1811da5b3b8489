"""sb3_mac.experiments.development_reading: our controller beside itself without an addition, on development
starts, counted by the robot tests' definitions."""

from __future__ import annotations

import pytest

from sb3_mac.experiments.development_reading import controllers, development_specs, parse_args, reading_document
from sb3_mac.experiments.robot_test_plan import UnitKey
from sb3_mac.experiments.robot_trials import Unit
from sb3_mac.experiments.start_sets import development_starts, held_out_starts
from sb3_mac.mac.options import OURS


def _units():
    units = {UnitKey("foster_ac", "camera", g, 0): Unit("foster_ac", "camera", g, f"c{g}", f"c{g[0]}") for g in
             ((5, 5), (20, 20))}  # fmt: skip
    units[UnitKey("foster_ac", "navigation", (9, 7), 0, 0.9)] = Unit("foster_ac", "navigation", (9, 7), "n", "n9")
    return units


def test_the_controllers_are_ours_and_ours_without_each_addition_asked_for():
    names = controllers(("circle_fit", "veto"))
    assert [n for n, _ in names] == ["ours", "ours without circle_fit", "ours without veto"]
    assert names[0][1] == OURS and not names[1][1].circle_fit and names[1][1].veto and not names[2][1].veto
    with pytest.raises(ValueError, match=r"must be some of our controller's .* got \['navigation_greedy'\]"):
        controllers(("navigation_greedy",))  # off in ours already


def test_the_trials_run_on_development_starts_alternating_the_cameras_never_on_held_out_ones():
    starts = development_starts(4)
    tagged = development_specs(["minibot"], _units(), [(9, 7)], starts, 100, ("circle_fit",))
    assert len(tagged) == 2 * 4 and {name for name, _ in tagged} == {"ours", "ours without circle_fit"}
    assert [spec.camera.grid for _, spec in tagged[:4]] == [(5, 5), (20, 20), (5, 5), (20, 20)]
    held = {(s.bearing_deg, s.distance_m) for s in held_out_starts()}
    assert not held & {(spec.start.bearing_deg, spec.start.distance_m) for _, spec in tagged}
    assert {spec.options.circle_fit for name, spec in tagged if name == "ours"} == {True}


def test_the_document_counts_each_controllers_runs_by_the_robot_tests_definitions():
    def row(name, status, final, goal=3.0):
        return {"robot": "minibot", "navigation_grid": (9, 7), "controller_name": name, "status": status,
                "final_distance_cm": final, "goal_entry_cm": goal}  # fmt: skip

    rows = [row("ours", "reached", 3.5), row("ours", "reached", 6.0), row("ours", "contact", 0.0)]
    rows += [row("ours without circle_fit", "step_limit", 40.0), row("ours without circle_fit", "reached", 2.0)]
    text = reading_document(rows, "cmd", 24, ("circle_fit",))
    line = next(t for t in text.splitlines() if t.startswith("| minibot"))
    assert line == "| minibot | 9x7 | 1/3 (1 contact before the goal) | 1/2 (1 step limit) |"
    assert "In all: ours 1/3 on target; ours without circle_fit 1/2 on target." in text
    assert "`cmd`" in text and "first 24 development starts" in text


def test_bad_arguments_are_refused_naming_the_value():
    with pytest.raises(SystemExit):
        parse_args(["--starts", "0"])
    with pytest.raises(SystemExit):
        parse_args(["--without", "hysteria"])
