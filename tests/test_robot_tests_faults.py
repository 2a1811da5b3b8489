"""Issue 27, the robot tests: bad numbers are refused before any work (0 is a value, never "the default"), and a
landmark the camera can never see makes failed trials and a report that says so, not a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("mac_envs.robots")

from fake_robot import OracleUnit

from sb3_mac.experiments.robot_test_plan import plan_from_args
from sb3_mac.experiments.robot_tests import parse_args


def _plan(*args: str):
    return plan_from_args(parse_args(["--robots", "aibo", *args]))


# ------------------------------------------------------------------------------------------ arguments
@pytest.mark.parametrize(
    "args, words",
    [
        (["--seeds", "0"], ["--seeds", "0"]),
        (["--mac-seeds", "0"], ["--mac-seeds", "0"]),
        (["--quick", "--seeds", "-2"], ["--seeds", "-2"]),
        (["--fine-tune-steps", "-1"], ["--fine-tune-steps", "-1"]),
        (["--unit-seeds", "0"], ["--unit-seeds", "0"]),
        (["--comparison-seeds", "0"], ["--comparison-seeds", "0"]),
        (["--fine-tune-seeds", "0"], ["--fine-tune-seeds", "0"]),
        (["--other-seeds", "-1"], ["--other-seeds", "-1"]),
        (["--quick", "--max-steps", "0"], ["--max-steps", "0"]),
        (["--workers", "-1"], ["--workers", "-1"]),
        (["--time-limit", "-5"], ["--time-limit", "-5"]),
        (["--time-limit", "nan"], ["--time-limit", "nan"]),
    ],
)
def test_robot_tests_refuse_bad_numbers_by_name(capsys, args, words):
    with pytest.raises(SystemExit) as stopped:
        parse_args(["--robots", "aibo", *args])
    assert stopped.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert all(word in last for word in words), last


def test_robot_tests_read_zero_as_zero_and_honour_given_values_under_quick():
    assert _plan("--fine-tune-steps", "0").fine_tune_steps == 0  # no fine-tuning, not the default 1000
    assert _plan("--quick", "--fine-tune-steps", "0").fine_tune_steps == 0
    assert _plan("--quick", "--unit-seeds", "2").unit_seeds == (0, 1)
    assert _plan("--quick", "--max-steps", "500").max_steps == 500
    default, quick = _plan(), _plan("--quick")
    assert (default.seeds, default.mac_seeds, default.unit_seeds, default.fine_tune_steps) == (5, 5, (0, 1, 2), 1000)
    assert (default.comparison_seeds, default.fine_tune_seeds, default.other_seeds) == (3, 3, 3)
    assert (quick.seeds, quick.mac_seeds, quick.unit_seeds, quick.fine_tune_steps, quick.max_steps) == (
        1, 1, (0,), 12, 300
    )  # fmt: skip
    assert len(default.held_out) == 48 and _plan("--no-held-out").held_out == ()
    assert len(_plan("--quick").held_out) == 2 and _plan("--quick", "--no-held-out").held_out == ()  # quick too


# ------------------------------------------------------------------------------------------ a landmark never seen
def _blind_profile(folder: Path) -> Path:
    """aibo's profile with a landmark colour no camera sees (its own folder: the file is named after the robot)."""
    from mac_envs.robots.profile import profile_path

    text = profile_path("aibo").read_text()
    assert "hsv_low: [3, 140, 60]" in text and "hsv_high: [19, 255, 255]" in text
    text = text.replace("hsv_low: [3, 140, 60]", "hsv_low: [90, 140, 60]")
    text = text.replace("hsv_high: [19, 255, 255]", "hsv_high: [100, 255, 255]")
    path = folder / "blind" / "aibo.yml"
    path.parent.mkdir(parents=True)
    path.write_text(text)
    return path


def test_a_landmark_never_seen_makes_failed_trials_and_the_report_says_so(tmp_path):
    from sb3_mac.experiments import robot_tests_report as report
    from sb3_mac.experiments.robot_trials import FineTune, TrialSpec, Unit, run_trial
    from sb3_mac.mac.robot import Start

    blind = str(_blind_profile(tmp_path))
    camera = Unit("foster_ac", "camera", (5, 5), "/nowhere/camera.zip", "c" * 12)
    navigation = Unit("foster_ac", "navigation", (9, 7), "/nowhere/navigation.zip", "n" * 12)
    models = {"camera": OracleUnit("camera", (5, 5)), "navigation": OracleUnit("navigation", (9, 7))}
    specs = [
        TrialSpec("camera", blind, Start(0, None, 0), camera, navigation, 200),
        TrialSpec("mac", blind, Start(0, None, 0), camera, navigation, 6000),
        TrialSpec("finetune", blind, Start(0, None, 0), camera, navigation, 300, fine_tune=FineTune(12, (0,))),
    ]
    results = [run_trial(spec, load_model=lambda unit: models[unit.role]) for spec in specs]
    cam, mac, tuned = results
    assert cam.status == "not_found" and cam.success is False and cam.pixel_error is None
    assert mac.status == "not_found" and mac.final_distance_cm is not None
    assert tuned.status == "not_found" and tuned.fine_tune is None  # nothing to fine-tune on: never seen
    rows = [result.row(spec) | {"part": spec.kind} for spec, result in zip(specs, results)]
    assert rows[0]["pixel_error"] is None
    summary: list[str] = []
    lines = report.fine_tuning_section(rows, summary)
    assert any("never seen" in line and "not_found" in line for line in lines), lines
    assert any("not_found" in line for line in summary), summary
    json.dumps([r.as_dict() for r in results])  # recordable


@pytest.mark.slow
def test_robot_tests_quick_on_a_robot_that_never_sees_the_landmark(tmp_path, monkeypatch):
    from sb3_mac.experiments.robot_tests import main

    blind = _blind_profile(tmp_path)
    monkeypatch.chdir(tmp_path)
    # The held-out runs and the ablation are left out: their trials would search as the full MAC test's does.
    argv = ["--quick", "--robots", str(blind), "--workers", "1", "--max-steps", "6000", "--no-held-out"]
    assert main(argv) == 0
    docs = tmp_path / "results" / "robot_tests" / "quick"
    text = (docs / "robot_tests_quick.md").read_text()
    assert "| 0 | 0/1, 86.0 (not_found) |" in text  # the camera test: not centred, Dist half the image width
    assert "on target 0/1; reached 0, not_found 1" in text  # the full MAC test: not reached, never found
    assert "never seen" in text  # fine-tuning: nothing to tune on
    assert [p.name for p in docs.iterdir() if p.is_dir()] == ["data"]  # the rows; picture names hold no path
    statuses = {json.loads(line)["result"]["status"] for line in (tmp_path / "results/robot_tests/trials.jsonl").open()}
    assert statuses == {"not_found"}


# ------------------------------------------------------------------------------------------ the default protocol
def test_the_robot_tests_default_plan_is_the_papers_protocol():
    """The default set's paper parts run the paper's protocol with the paper's trial counts; our controller runs
    only on the held-out starts (and the ablation); every camera-test trial is a start of its own."""
    from collections import Counter

    from sb3_mac.experiments.robot_envs import camera_test_robot
    from sb3_mac.experiments.robot_test_plan import trial_specs, unit_keys
    from sb3_mac.experiments.robot_trials import Unit
    from sb3_mac.mac.options import OURS, PAPER

    plan = plan_from_args(parse_args(["--robots", "aibo"]))
    units = {k: Unit(k.algo, k.role, k.grid, "/x", f"{i:012d}") for i, k in enumerate(unit_keys(plan))}
    tagged = trial_specs(plan, units)
    paper_runs = [s for part, _, s in tagged if part == "paper"]
    assert {s.options for s in paper_runs} == {PAPER} and {s.max_steps for s in paper_runs} == {1500}
    cells = Counter((s.camera.grid, s.navigation.grid) for s in paper_runs)
    assert set(cells.values()) == {25} and len(cells) == 2 * 6  # 5 orientations x 5 trials, every cell
    camera = [(name, s) for part, name, s in tagged if part == "camera"]
    assert {s.options for name, s in camera if name == "paper"} == {PAPER}
    per_bearing = Counter((name, s.camera.grid, s.start.bearing_deg) for name, s in camera)
    assert set(per_bearing.values()) == {5} and len(per_bearing) == 2 * 6 * 7
    assert {s.options for part, _, s in tagged if part == "held_out"} == {OURS}
    assert len({s.start for part, _, s in tagged if part == "held_out"}) == 48
    # No two camera-test bearings share a trial: the same seed at -90/-45 (and +45/+90) starts differently.
    for seed in range(plan.seeds):
        starts = {}
        for bearing in (-90, -45, 45, 90):
            robot = camera_test_robot("aibo", bearing, seed)
            pan, tilt = robot.read_pan_tilt()
            starts[bearing] = (round(pan - bearing, 6), round(tilt, 6))
        assert len(set(starts.values())) == 4, starts


def test_the_robot_tests_run_the_claims_first():
    """A run cut short keeps our controller's held-out runs of the first unit seed, then the paper-start tests."""
    from sb3_mac.experiments.robot_test_plan import trial_specs, unit_keys
    from sb3_mac.experiments.robot_tests import run_priority
    from sb3_mac.experiments.robot_trials import Unit

    plan = plan_from_args(parse_args(["--robots", "aibo"]))
    units = {k: Unit(k.algo, k.role, k.grid, "/x", f"{i:012d}") for i, k in enumerate(unit_keys(plan))}
    unit_of = {u.digest: k for k, u in units.items()}
    ordered = sorted(trial_specs(plan, units), key=lambda t: run_priority(t, unit_of))
    first = ordered[: 5 * 48]  # five navigation units x 48 held-out starts
    assert {part for part, _, _ in first} == {"held_out"}
    assert {unit_of[s.navigation.digest].seed for _, _, s in first} == {0}
    assert [part for part, _, _ in ordered].index("paper") == 3 * 5 * 48  # after every held-out seed
    assert ordered[-1][0] == "finetune"


def test_the_report_says_what_the_trials_cost_per_part():
    from sb3_mac.experiments.robot_tests_report import cost_section

    rows = [{"part": "held_out", "seconds": 2.0}] * 3 + [{"part": "camera", "seconds": 0.5}, {"part": "paper"}]
    lines = cost_section(rows)
    assert "| held_out | 3 | 0.1 | 2.00 |" in lines and "| camera | 1 | 0.0 | 0.50 |" in lines
    assert "| all | 4 | 0.1 | 1.62 |" in lines  # 6.5 s over 4 timed trials
    assert any("1 rows were made before" in line for line in lines) and not any("| paper |" in line for line in lines)
    assert cost_section([{"part": "camera"}]) == []  # nothing timed: no section
