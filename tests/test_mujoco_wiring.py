"""The MuJoCo robots wired into the experiments: one loader and one robot factory for both simulators
(``sb3_mac.experiments.simulators``), a robot trial through ``run_trial``, the robot envs with ``platform=`` a MuJoCo
profile (fine-tuning included), ``python -m sb3_mac.drive --robots mujoco-...`` and the robot-tests document's
labels. Oracle units (``tests/fake_robot.py``) and a few ticks: seconds in all."""

from __future__ import annotations

import argparse
import re
import shutil
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from fake_robot import OracleUnit

from mac_envs.mujoco_robots import MujocoProfile, MujocoRobot, mujoco_profile_path
from mac_envs.robots import Profile, SimulatedRobot, profile_path
from sb3_mac.experiments import simulators
from sb3_mac.experiments.robot_trials import ProfileRobotFactory, TrialSpec, Unit, default_factory, run_trial
from sb3_mac.experiments.simulators import (
    MUJOCO,
    OURS,
    camera_test_robot,
    close_robot,
    load_robot_profile,
    make_robot,
    simulator_of,
)
from sb3_mac.mac.robot import Start

MINIBOT, PEOPLEBOT = "mujoco-minibot", "mujoco-peoplebot"
KNOWN = (
    "expected one of our simulator's (aibo, minibot, peoplebot) or a MuJoCo profile (mujoco-minibot, "
    "mujoco-peoplebot), or a profile file's path (.yml)"
)


def oracle(unit: Unit) -> OracleUnit:
    """A trial's ``load_model``: the shortest-path unit of the trial unit's role and grid."""
    return OracleUnit(unit.role, tuple(unit.grid))


def units(camera=(5, 5), navigation=(9, 7)) -> tuple[Unit, Unit]:
    return (
        Unit("foster_ac", "camera", camera, "oracle-camera", "oracle-camera"),
        Unit("foster_ac", "navigation", navigation, "oracle-navigation", "oracle-navigation"),
    )


def opened(robot) -> bool:
    """Whether a MuJoCo robot holds an open renderer (an OpenGL context)."""
    return robot._renderer is not None


# ------------------------------------------------------------------------------------------ the loader
def test_one_loader_knows_both_kinds_of_profile_by_name_path_and_content(tmp_path):
    assert [simulator_of(name) for name in ("peoplebot", "aibo", "minibot", PEOPLEBOT, MINIBOT)] == [OURS] * 3 + [
        MUJOCO
    ] * 2
    assert isinstance(load_robot_profile(PEOPLEBOT), MujocoProfile)
    assert isinstance(load_robot_profile("peoplebot"), Profile)
    # a file is MuJoCo's by its top-level mujoco section, wherever it lies and whatever it is called
    mine = tmp_path / "mujoco-minibot.yml"
    shutil.copyfile(mujoco_profile_path(MINIBOT), mine)
    ours = tmp_path / "minibot.yml"
    shutil.copyfile(profile_path("minibot"), ours)
    assert (simulator_of(str(mine)), simulator_of(ours)) == (MUJOCO, OURS)
    loaded = load_robot_profile(str(mine))
    assert isinstance(loaded, MujocoProfile) and loaded.source == str(mine)
    assert load_robot_profile(loaded) is loaded  # a loaded profile as it is
    assert isinstance(load_robot_profile(str(ours)), Profile)


def test_the_loader_refuses_bad_input_naming_the_value_and_what_is_expected(tmp_path):
    with pytest.raises(ValueError, match=re.escape(f"unknown robot profile 'mujoco-atlas': {KNOWN}")):
        load_robot_profile("mujoco-atlas")
    with pytest.raises(ValueError, match=r"nowhere\.yml"):
        load_robot_profile(str(tmp_path / "nowhere.yml"))
    with pytest.raises(ValueError, match=r"expected a robot profile: .* got 3"):
        simulator_of(3)
    bad = tmp_path / "mujoco-minibot.yml"
    bad.write_text(mujoco_profile_path(MINIBOT).read_text().replace("timestep_s: 0.002", "timestep_s: 0.5"))
    with pytest.raises(ValueError, match=r"mujoco-minibot.yml: field 'mujoco.timestep_s' must be"):
        load_robot_profile(str(bad))  # the MuJoCo loader's own check, naming the file and the field


def test_one_factory_builds_each_simulators_robot_for_a_start_and_closes_it():
    robot = make_robot(MINIBOT, 30.0, 1.2, seed=3)
    assert isinstance(robot, MujocoRobot)
    x, y, _ = robot.world.landmark.footprint
    assert np.hypot(x, y) == pytest.approx(1.2) and np.degrees(np.arctan2(y, x)) == pytest.approx(30.0)
    robot.read_image()
    assert opened(robot)
    close_robot(robot)
    assert not opened(robot)
    ours = make_robot("minibot", 30.0, 1.2, seed=3)
    assert isinstance(ours, SimulatedRobot) and ours.world.landmark.footprint[:2] == pytest.approx((x, y))
    close_robot(ours)  # nothing to free: no error
    # the camera test's robot: the landmark 1.5 m from the pan axis, in view
    from sb3_mac.mac import LandmarkRecognizer

    camera_robot = camera_test_robot(PEOPLEBOT, 20.0, 0)
    assert isinstance(camera_robot, MujocoRobot)
    assert LandmarkRecognizer.from_profile(camera_robot.platform).detect(camera_robot.read_image()).visible
    close_robot(camera_robot)
    with pytest.raises(ValueError, match=r"landmark_xy must be a finite point"):
        make_robot(MINIBOT, landmark_xy=(float("nan"), 0.0))


# ------------------------------------------------------------------------------------------ trials
@pytest.mark.parametrize("name", [MINIBOT, PEOPLEBOT])
def test_a_mujoco_robot_trial_runs_through_run_trial_and_closes_its_robot(name):
    camera, navigation = units()
    spec = TrialSpec("mac", name, Start(20.0, 1.2, 1), camera, navigation, 12, keep_poses=True)
    assert default_factory(spec) == ProfileRobotFactory(name)
    made = []

    def factory(start):
        made.append(ProfileRobotFactory(name)(start))
        return made[-1]

    result = run_trial(spec, factory, load_model=oracle)
    (robot,) = made
    assert isinstance(robot, MujocoRobot) and not opened(robot)  # it rendered, and was closed after the trial
    assert (result.status, result.ticks) == ("step_limit", 12)
    assert result.final_distance_cm == pytest.approx(robot.distance_cm())  # MuJoCo's ground truth
    assert 0 < result.goal_entry_cm < result.final_distance_cm and result.contact is False
    assert len(result.poses) == 13 and result.landmark_xy == pytest.approx(list(robot.world.landmark.footprint[:2]))
    assert spec.describe()["profile"]["name"] == name  # the key holds the MuJoCo profile's name and file hash


def test_a_mujoco_camera_trial_aligns_the_rendered_landmark():
    camera, navigation = units(camera=(5, 5))
    from sb3_mac.experiments.robot_trials import camera_budget

    budget = camera_budget(load_robot_profile(MINIBOT))
    spec = TrialSpec("camera", MINIBOT, Start(30.0, None, 0), camera, navigation, budget)
    result = run_trial(spec, load_model=oracle)  # the default factory: the camera test's MuJoCo robot
    assert result.status == "aligned" and result.success and result.ticks < budget
    assert result.pixel_error is not None and result.pixel_error < 30


def test_a_robot_is_closed_even_when_the_trial_fails():
    camera, navigation = units()
    spec = TrialSpec("mac", MINIBOT, Start(0.0, 1.2, 0), camera, navigation, 5)
    made = []

    class Broken(OracleUnit):
        def predict(self, *args, **kwargs):
            raise RuntimeError("a unit that fails")

    def factory(start):
        made.append(ProfileRobotFactory(MINIBOT)(start))
        return made[-1]

    with pytest.raises(RuntimeError, match="a unit that fails"):
        run_trial(spec, factory, load_model=lambda unit: Broken(unit.role, tuple(unit.grid)))
    assert not opened(made[0])  # its first frame opened the renderer; the failure closed it


# ------------------------------------------------------------------------------------------ the envs
def test_the_robot_envs_run_on_a_mujoco_profile_and_close_their_robots():
    import sb3_mac.experiments.robot_envs  # noqa: F401  (registers the ids)

    env = gym.make("RobotCamera-v0", platform=MINIBOT, grid=(5, 5))
    obs, info = env.reset(seed=0)
    first = env.unwrapped.robot
    assert isinstance(first, MujocoRobot) and env.observation_space.contains(obs)
    for action in (0, 1, 2, 3):
        obs, _, _, _, info = env.step(action)
        assert env.observation_space.contains(obs) and {"node", "goal_distance", "pixel_error"} <= set(info)
    assert env.render().shape == (143, 172, 3)
    env.reset(seed=1)
    assert env.unwrapped.robot is not first and not opened(first)  # the previous episode's robot is closed
    last = env.unwrapped.robot
    env.close()
    assert env.unwrapped.robot is None and not opened(last)

    env = gym.make("RobotNavigation-v0", platform=PEOPLEBOT, grid=(9, 7), camera_grid=(5, 5), max_moves=3)
    obs, info = env.reset(seed=0, options={"start": (30.0, 1.2)})
    first = env.unwrapped.robot
    assert isinstance(first, MujocoRobot) and info["distance_cm"] > 0
    before = info["distance_cm"]
    for _ in range(3):
        obs, _, _, _, info = env.step(0)  # forward
        assert env.observation_space.contains(obs) and 1 <= info["moves"] <= 3
    assert info["distance_cm"] < before - 5  # the MuJoCo base drove towards the landmark
    env.reset(seed=1)
    assert not opened(first)
    env.close()


def test_a_grid_unit_fine_tunes_on_a_mujoco_robot_env():
    from sb3_mac.experiments.robot_envs import RobotNavigationEnv, robot_error
    from sb3_mac.foster_ac import FosterAC

    model = FosterAC("PlaceCellPolicy", gym.make("NavigationGrid-v0", grid=(9, 7)), seed=0, device="cpu")
    env = RobotNavigationEnv(MINIBOT, grid=(9, 7), camera_grid=(5, 5), max_moves=3, max_episode_steps=4)
    model.set_env(env)
    model.learn(6)
    assert model.num_timesteps >= 6 and isinstance(env.robot, MujocoRobot)
    error = robot_error(model, env, seed=0, starts=[(0.0, 1.0)])
    assert error.n_samples == 1 and np.isfinite(error.mean_final_distance_cm)
    env.close()


# ------------------------------------------------------------------------------------------ drive
def _oracle_training(monkeypatch):
    """drive's training replaced by oracle units (with the header's grid error and hash)."""
    from sb3_mac.experiments import unit_training

    def train(algo, role, grid, folder, **kwargs):
        unit = OracleUnit(role, tuple(grid))
        unit.mac_grid_error, unit.mac_hash = 0.0, f"oracle-{role}"
        return unit, Path(folder)

    monkeypatch.setattr(unit_training, "train_unit", train)


def test_drive_drives_the_mujoco_robots_and_closes_them(tmp_path, monkeypatch, capsys):
    from sb3_mac import drive

    _oracle_training(monkeypatch)
    closed = []
    monkeypatch.setattr(simulators, "close_robot", lambda robot: (closed.append(robot), robot.close()))
    args = ["--robots", PEOPLEBOT, MINIBOT, "--bearings", "0", "--max-steps", "8", "--output", str(tmp_path)]
    assert drive.main(args) == 0
    lines = capsys.readouterr().out.splitlines()
    runs = [line for line in lines if line.startswith("mujoco-")]
    assert len(runs) == 2 and all("+0 deg" in line and "step_limit" in line for line in runs), lines
    assert any(f"{PEOPLEBOT} (0.1 s a tick), {MINIBOT} (0.1 s a tick)" in line for line in lines)
    assert [type(robot) for robot in closed] == [MujocoRobot, MujocoRobot] and not any(map(opened, closed))
    assert (tmp_path / "trajectories.png").stat().st_size > 1000


@pytest.mark.parametrize(
    ("robots", "message"),
    [
        (["mujoco-atlas"], f"--robots: unknown robot profile 'mujoco-atlas': {KNOWN}"),
        (["peoplebot", "mujoco-peoplebot", "nosuchbot"], f"--robots: unknown robot profile 'nosuchbot': {KNOWN}"),
    ],
)
def test_drive_refuses_an_unknown_robot_before_any_training_naming_both_kinds(
    tmp_path, monkeypatch, capsys, robots, message
):
    from sb3_mac import drive
    from sb3_mac.experiments import unit_training

    def no_training(*args, **kwargs):
        raise AssertionError("trained before checking the arguments")

    monkeypatch.setattr(unit_training, "train_unit", no_training)
    with pytest.raises(SystemExit) as exit_info:
        drive.main(["--robots", *robots, "--output", str(tmp_path)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "units").exists()


def test_drive_accepts_the_mujoco_robots_names_and_files(tmp_path, monkeypatch):
    import argparse

    from sb3_mac import drive

    mine = tmp_path / "mujoco-minibot.yml"
    shutil.copyfile(mujoco_profile_path(MINIBOT), mine)
    args = SimpleNamespace(
        robots=[PEOPLEBOT, str(mine), "aibo"],
        algo="foster_ac",
        camera_grid=(20, 20),
        navigation_grid=(11, 11),
        bearings=[0.0],
        max_steps=10,
        controller="paper",
        seed=0,
    )
    profiles = drive.check_arguments(argparse.ArgumentParser(), args)
    assert [type(p) for p in profiles] == [MujocoProfile, MujocoProfile, Profile]
    assert [p.name for p in profiles] == [PEOPLEBOT, MINIBOT, "aibo"]


# ------------------------------------------------------------------------------------------ the document
def test_the_robot_tests_document_labels_the_mujoco_robots_simulated_in_mujoco(tmp_path):
    from sb3_mac.experiments import robot_tests_report as report
    from sb3_mac.experiments.robot_test_plan import plan_from_args
    from sb3_mac.experiments.robot_tests import parse_args

    plan = plan_from_args(parse_args(["--quick", "--robots", "peoplebot", MINIBOT]))
    assert plan.robots == ("peoplebot", MINIBOT)
    text = report.write_report(tmp_path, plan, [], {})["text"]
    assert f"### {MINIBOT} (simulated in MuJoCo): 172x143 px" in text
    assert "### peoplebot (simulated): 460x350 px" in text
    assert f"{MINIBOT} **simulated in MuJoCo** (`mac_envs.mujoco_robots`" in text
    assert (report.robot_cell(MINIBOT), report.robot_cell("peoplebot")) == (
        f"{MINIBOT} (simulated in MuJoCo)",
        "peoplebot",
    )
    with pytest.raises(SystemExit):  # the command line refuses it by name (tests/test_command_arguments.py) ...
        parse_args(["--quick", "--robots", "mujoco-atlas"])
    with pytest.raises(ValueError, match=r"unknown robot profile 'mujoco-atlas'"):  # ... and so does the plan
        plan_from_args(argparse.Namespace(**{**vars(parse_args(["--quick"])), "robots": ["mujoco-atlas"]}))


def test_a_robot_in_mujoco_runs_the_camera_test_the_paper_starts_and_the_held_out_starts_only(tmp_path):
    """The same units drive both simulators' robots; a MuJoCo robot's trials are those of parts (a)-(c), with the
    counts of our simulator's robots, and the document says which parts ran where."""
    from collections import Counter

    from sb3_mac.experiments import robot_tests_report as report
    from sb3_mac.experiments.robot_test_plan import (
        MUJOCO_PARTS,
        PARTS,
        plan_from_args,
        robot_parts,
        trial_specs,
        unit_keys,
    )
    from sb3_mac.experiments.robot_tests import parse_args
    from sb3_mac.experiments.robot_trials import Unit

    assert robot_parts(MINIBOT) == MUJOCO_PARTS == ("camera", "paper", "held_out") and robot_parts("aibo") == PARTS
    plan = plan_from_args(parse_args(["--robots", "aibo", MINIBOT]))
    units = {k: Unit(k.algo, k.role, k.grid, "/x", f"{i:012d}") for i, k in enumerate(unit_keys(plan))}
    tagged = trial_specs(plan, units)
    per_robot = {robot: Counter(part for part, _, s in tagged if s.profile == robot) for robot in plan.robots}
    assert set(per_robot["aibo"]) == set(PARTS) and set(per_robot[MINIBOT]) == set(MUJOCO_PARTS)
    assert all(per_robot[MINIBOT][part] == per_robot["aibo"][part] for part in MUJOCO_PARTS), per_robot
    assert per_robot[MINIBOT] == {"camera": 2 * 6 * 7 * 5, "paper": 2 * 6 * 25, "held_out": 3 * 5 * 48}
    used = {s.camera.digest for _, _, s in tagged if s.profile == MINIBOT}
    assert used <= {s.camera.digest for _, _, s in tagged if s.profile == "aibo"}  # the same unit files
    text = report.write_report(tmp_path, plan, [], {})["text"]
    assert "The robots in MuJoCo run parts (a), (b), (c) with the same unit files" in text
    ablation = text.split("## (d) Ablation")[1].split("\n## ")[0]
    assert "### aibo (simulated)" in ablation and MINIBOT not in ablation
    # A plan of MuJoCo robots alone has no section for the parts none of them runs.
    alone = report.write_report(tmp_path, plan_from_args(parse_args(["--robots", MINIBOT])), [], {})["text"]
    assert "## (c) Our controller on held-out" in alone
    assert not any(f"## ({part})" in alone for part in "deg")


# ------------------------------------------------------------------------------------------ pictures
def test_the_frame_keeper_keeps_evenly_spaced_frames_and_the_last():
    from sb3_mac.experiments.run_pictures import FrameKeeper

    class Counter:
        platform = "p"

        def __init__(self):
            self.n = 0

        def read_image(self):
            self.n += 1
            return np.full((2, 2, 3), self.n, dtype=np.uint8)

    keeper = FrameKeeper(Counter(), cap=4)
    for _ in range(11):
        keeper.read_image()
    assert keeper.platform == "p" and keeper.count == 11
    assert [index for index, _ in keeper.frames()] == [0, 4, 8, 10]  # every 4th frame, then the last
    assert [int(frame[0, 0, 0]) for _, frame in keeper.frames()] == [1, 5, 9, 11]
    with pytest.raises(ValueError, match=r"cap must be an integer >= 2 \(frames\), got 1"):
        FrameKeeper(Counter(), cap=1)


def test_a_mujoco_runs_pictures_a_frame_strip_a_trajectory_plot_and_a_gif(tmp_path):
    import imageio.v3 as iio

    from sb3_mac.experiments import run_pictures
    from sb3_mac.mac.options import OURS

    oracles = {"camera": OracleUnit("camera", (9, 7)), "navigation": OracleUnit("navigation", (11, 11))}
    for role, unit in oracles.items():
        unit.mac_hash = f"oracle-{role}"
    runs = run_pictures.drive_runs([MINIBOT], [0.0, 30.0], oracles, OURS, max_steps=15, frames_of=(MINIBOT, 30.0))
    assert [(run.robot, run.bearing, run.record.ticks, bool(run.frames)) for run in runs] == [
        (MINIBOT, 0.0, 15, False),
        (MINIBOT, 30.0, 15, True),
    ]
    shown = runs[1]
    assert shown.simulator == "simulated in MuJoCo" and shown.frames[-1][0] == shown.frame_count - 1
    assert shown.frames[0][1].shape == (143, 172, 3)  # MuJoCo's render at the profile's image size
    paths = run_pictures.draw(runs, tmp_path / "pictures", "ours", "mujoco_run")
    assert all(path.stat().st_size > 1000 for path in paths.values())
    gif = iio.imread(paths["gif"], index=None)
    # the GIF writer merges identical frames in a row (the head at rest), so a few may be one
    assert 2 <= gif.shape[0] <= min(run_pictures.GIF_FRAMES, len(shown.frames)) and gif.shape[2] <= 240
    page = run_pictures.page(runs, paths, oracles, "python scripts/draw_run_pictures.py", "oracles", "ours", 0, 15)
    assert "| mujoco-minibot | simulated in MuJoCo | +30 deg | step_limit | 15 |" in page
    assert "![run](pictures/mujoco_run.gif)" in page and "oracle-camera" in page
