"""The robot tests in the library: trial keys that cover every input, the trial record, a trial on a robot
without ground truth, and the library's entry point run end to end (quick set) with no scripts/ folder."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

pytest.importorskip("mac_envs.robots")

from fake_robot import BareRobot, OracleUnit

from sb3_mac.experiments.formatting import NOT_AVAILABLE, fmt
from sb3_mac.experiments.robot_trials import (
    TRIALS_VERSION,
    TrialRecord,
    TrialResult,
    TrialSpec,
    Unit,
    run_trial,
)
from sb3_mac.mac.options import OURS, PAPER
from sb3_mac.mac.robot import Start


def _units(camera_digest="c" * 12, navigation_digest="n" * 12, path="/nowhere/unit.zip"):
    return (
        Unit("foster_ac", "camera", (5, 5), path, camera_digest),
        Unit("foster_ac", "navigation", (9, 7), path, navigation_digest),
    )


def _spec(profile="aibo", max_steps=300, units=None, **extra) -> TrialSpec:
    camera, navigation = units or _units()
    return TrialSpec("mac", profile, Start(45, None, 0), camera, navigation, max_steps, **extra)


def _shipped(name: str) -> Path:
    from mac_envs.robots.profile import profile_path

    return profile_path(name)


# ------------------------------------------------------------------------------------------ the key
def test_trial_key_changes_with_every_input():
    base = _spec()
    assert base.key == _spec().key and hash(base) == hash(_spec())
    changed = {
        "max_steps": _spec(max_steps=1500),
        "camera unit hash": _spec(units=_units(camera_digest="d" * 12)),
        "navigation unit hash": _spec(units=_units(navigation_digest="m" * 12)),
        "profile": _spec(profile="peoplebot"),
        "options": _spec(options=PAPER.with_(veto=True)),
        "all options": _spec(options=OURS),
        "tilt cut": _spec(options=PAPER.with_(tilt_cut="uniform")),
        "coupling": _spec(coupling="threshold"),
        "start seed": replace(base, start=Start(45, None, 1)),
        "start bearing": replace(base, start=Start(0, None, 0)),
        "start distance": replace(base, start=Start(45, 1.2, 0)),
        "controller": replace(base, kind="baseline"),
        "poses kept": _spec(keep_poses=True),
    }
    keys = {name: spec.key for name, spec in changed.items()}
    assert base.key not in keys.values(), [name for name, key in keys.items() if key == base.key]
    assert len(set(keys.values())) == len(keys)
    # Where a unit file lies is not an input (the same file, moved, is the same unit).
    assert _spec(units=_units(path="/elsewhere/unit.zip")).key == base.key
    assert TRIALS_VERSION in json.dumps(base.describe())


def test_trial_key_follows_the_profile_file_content(tmp_path):
    shipped = _shipped("aibo")
    copy = tmp_path / "aibo.yml"
    copy.write_text(shipped.read_text())
    assert _spec(str(copy)).key == _spec("aibo").key  # the same name and content: the same robot
    edited = tmp_path / "edited" / "aibo.yml"
    edited.parent.mkdir()
    edited.write_text(shipped.read_text() + "\n# an edit that changes no value still changes the file\n")
    assert _spec(str(edited)).key != _spec("aibo").key
    # A landmark colour no camera sees, edited in place: the key follows the file as it is now.
    before = _spec(str(copy)).key
    text = copy.read_text()
    assert "hsv_low: [3, 140, 60]" in text
    text = text.replace("hsv_low: [3, 140, 60]", "hsv_low: [90, 140, 60]")
    copy.write_text(text.replace("hsv_high: [19, 255, 255]", "hsv_high: [100, 255, 255]"))
    assert _spec(str(copy)).key not in (before, _spec(str(edited)).key)


@pytest.mark.slow
def test_trial_key_is_stable_across_processes():
    code = (
        "from sb3_mac.experiments.robot_trials import TrialSpec, Unit; from sb3_mac.mac.robot import Start; "
        "c = Unit('foster_ac', 'camera', (5, 5), '/x', 'c' * 12); n = Unit('foster_ac', 'navigation', (9, 7), '/y', "
        "'n' * 12); print(TrialSpec('mac', 'aibo', Start(45, None, 0), c, n, 300).key)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    assert out.stdout == _spec().key + "\n"


@pytest.mark.parametrize(
    "change, expected",
    [
        (dict(kind="drive"), "kind"),
        (dict(max_steps=0), "max_steps"),
        (dict(options="ours"), "TrialSpec.options must be a sb3_mac.mac.options.ControllerOptions, got 'ours'"),
        (dict(profile="no_such_robot"), "no_such_robot"),
    ],
)
def test_trial_spec_rejects_bad_input(change, expected):
    with pytest.raises(ValueError, match=expected):
        replace(_spec(), **change)


# ------------------------------------------------------------------------------------------ the record
def test_trial_record_keeps_results_and_skips_cut_and_old_lines(tmp_path):
    path = tmp_path / "trials.jsonl"
    spec = _spec()
    result = TrialResult(spec.key, status="reached", ticks=12, final_distance_cm=3.5, goal_entry_cm=2.0)
    TrialRecord(path).add(spec, result)
    with open(path, "a") as file:
        file.write(json.dumps({"key": "v6-hysteresis/mac/aibo", "status": "reached"}) + "\n")  # older code's line
        file.write('{"version": "' + TRIALS_VERSION + '", "key": "abc", "result": {"key": "ab')  # cut short
    record = TrialRecord(path)
    assert record.skipped == 2 and len(record) == 1
    assert record.get(spec) == result and _spec(max_steps=301) not in record


def test_run_trials_reuses_the_record_and_starts_nothing_after_the_deadline(tmp_path):
    from sb3_mac.experiments.robot_trial_runs import run_trials

    record = TrialRecord(tmp_path / "trials.jsonl")
    kept, other = _spec(), _spec(max_steps=301)  # their unit files do not exist: running either would fail
    record.add(kept, TrialResult(kept.key, status="reached", ticks=3, final_distance_cm=1.0, goal_entry_cm=0.5))
    done = run_trials([kept, other], record, workers=0, deadline=0.0, progress=False)
    assert list(done) == [kept] and done[kept].ticks == 3
    assert len((tmp_path / "trials.jsonl").read_text().splitlines()) == 1


# ------------------------------------------------------------------------------------------ no ground truth
def test_a_trial_on_a_robot_without_ground_truth_reports_not_available():
    from sb3_mac.experiments.robot_tests_report import _mac_cells
    from sb3_mac.experiments.trial_outcomes import on_target, reaches

    spec = _spec("minibot", max_steps=200)
    models = {"camera": OracleUnit("camera", (5, 5)), "navigation": OracleUnit("navigation", (9, 7))}
    result = run_trial(spec, lambda start: BareRobot(landmark_bearing_deg=start.bearing_deg), lambda u: models[u.role])
    assert result.status == "reached" and result.ticks > 0
    assert result.final_distance_cm is None and result.goal_entry_cm is None and result.contact is None
    row = result.row(spec)
    assert row["options"] == "paper" and reaches(row) and not on_target(row)  # no distance: never "within 2 cm"
    cell = _mac_cells([row])
    assert cell.startswith(f"{NOT_AVAILABLE} / {NOT_AVAILABLE}, on target 0/1; reached 1")  # no number made up
    assert fmt(row["final_distance_cm"]) == NOT_AVAILABLE


# ------------------------------------------------------------------------------------------ end to end
def _quick(folder: Path) -> subprocess.CompletedProcess:
    # The library's entry point, from a folder with no scripts/: every default path is below it.
    code = "import sys; from sb3_mac.experiments.robot_tests import main; sys.exit(main(['--quick', '--workers', '1']))"
    return subprocess.run([sys.executable, "-c", code], cwd=folder, capture_output=True, text=True, timeout=900)


@pytest.mark.slow
@pytest.mark.integration
def test_robot_tests_quick_from_the_library_without_scripts(tmp_path):
    assert not (tmp_path / "scripts").exists()
    out = _quick(tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    results = tmp_path / "results" / "robot_tests"
    docs = results / "quick"
    report = (docs / "robot_tests_quick.md").read_text()
    sections = ("(a) Camera test", "(b) Full MAC test on the paper's starts", "(c) Our controller on held-out",
                "(d) Ablation", "(e) Coupling and the hand-coded baseline", "(f) Fine-tuning on the robot")  # fmt: skip
    for section in sections:
        assert f"## {section}" in report, section
    for robot in ("peoplebot", "aibo", "minibot"):
        assert f"### {robot} (simulated)" in report
        assert (docs / f"robot_tests_trajectories_{robot}_quick.png").stat().st_size > 1000
    assert (docs / "robot_tests_frames_quick.png").is_file()
    errors = [float(line.split("exhaustive grid error ")[1].split()[0]) for line in out.stdout.splitlines()
              if "exhaustive grid error" in line]  # fmt: skip
    assert len(errors) == 3 and max(errors) <= 0.05  # camera 5x5, navigation 9x7 at gamma 0.7 and 0.9
    assert "| paper+veto | lost-landmark veto |" in report and "| ours | all of the above |" in report
    assert "| peoplebot | hand-coded baseline |" in report
    rows = [json.loads(line) for line in (docs / "data" / "robot_tests_trials.jsonl").read_text().splitlines()]
    assert {r["part"] for r in rows} == {"camera", "paper", "held_out", "ablation", "baseline", "finetune"}
    assert all("poses" not in r for r in rows) and {r["options"] for r in rows if r["part"] == "paper"} == {"paper"}
    trials = (results / "trials.jsonl").read_text().splitlines()
    assert trials and all(json.loads(line)["version"] == TRIALS_VERSION for line in trials)
    # A second run reuses the units and every trial: the record gains no line, the report is the same.
    again = _quick(tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    assert (results / "trials.jsonl").read_text().splitlines() == trials
    assert (docs / "robot_tests_quick.md").read_text() == report


def test_every_ablation_row_is_described_by_words_of_its_own():
    """Each row of the ablation (every addition, the gamma-0.9 units, the tie-break) has its own description, so
    no row can be printed with another's words (circle_fit once showed the tie-break's)."""
    from sb3_mac.experiments.robot_test_plan import ablation_controllers
    from sb3_mac.experiments.robot_tests_report import ADDITION_WORDS

    added = [name.removeprefix("paper+") for name, _, _ in ablation_controllers() if name.startswith("paper+")]
    added.append("drawn_move_tie_break")
    assert sorted(ADDITION_WORDS) == sorted(added)
    assert len(set(ADDITION_WORDS.values())) == len(ADDITION_WORDS)
