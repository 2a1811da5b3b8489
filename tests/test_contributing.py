"""CONTRIBUTING.md's example driver, run as written against a fake SDK: a real robot is one driver class."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from fake_robot import FakeRobot, OracleUnit

from mac_envs.platform import Robot, check_robot
from sb3_mac.mac import MACController
from sb3_mac.mac.options import OURS

CONTRIBUTING = Path(__file__).resolve().parents[1] / "CONTRIBUTING.md"


def _driver_class():
    blocks = re.findall(r"```python\n(.*?)```", CONTRIBUTING.read_text(), flags=re.DOTALL)
    (block,) = [b for b in blocks if "class SdkRobot" in b]
    namespace: dict = {}
    exec(compile(block, str(CONTRIBUTING), "exec"), namespace)
    return namespace["SdkRobot"]


class FakeSdk:
    """A made-up robot SDK with continuous commands, over the fake robot's geometry."""

    def __init__(self, robot: FakeRobot) -> None:
        self.robot = robot
        self.head_moves = 0

    def grab_frame(self):
        return self.robot.read_image()

    def head_angles(self):
        return self.robot.pan, self.robot.tilt

    def move_head_to(self, pan, tilt):
        self.head_moves += 1
        self.robot.pan, self.robot.tilt = pan, tilt

    def drive(self, metres):
        h = math.radians(self.robot.heading)
        x, y = self.robot.x + metres * math.cos(h), self.robot.y + metres * math.sin(h)
        if math.hypot(self.robot.landmark[0] - x, self.robot.landmark[1] - y) < self.robot.platform.body.length_m / 2:
            return False  # the bumper
        self.robot.x, self.robot.y = x, y
        return True

    def turn(self, degrees):
        self.robot.heading += degrees


@pytest.mark.parametrize("bearing", [-60.0, 0.0, 45.0])
def test_the_example_driver_drives_the_mac_to_the_landmark(bearing):
    fake = FakeRobot(landmark_bearing_deg=bearing, landmark_distance_m=1.2)
    sdk = FakeSdk(fake)
    driver = _driver_class()(sdk, fake.platform)
    assert isinstance(driver, Robot)
    check_robot(driver)
    # our controller (its goal band and head-lag correction stop the run where the centred landmark enters the goal)
    controller = MACController(OracleUnit("camera", (9, 7)), OracleUnit("navigation", (11, 11)), options=OURS)
    record = controller.run(driver, max_steps=1500)
    assert record.status == "reached"
    assert sdk.head_moves > 0
    assert math.isnan(record.final_distance_cm)  # the driver has no ground truth: no number is made up
    # the same run, tick for tick, as the fake robot driven directly through its own Robot interface
    direct = FakeRobot(landmark_bearing_deg=bearing, landmark_distance_m=1.2)
    assert controller.run(direct, max_steps=1500).ticks == record.ticks
    assert fake.distance_cm() == pytest.approx(direct.distance_cm())
    # and it ended where the centred landmark enters the navigation unit's goal node, within one base step either
    # side (goal_step_rounding stops at the step nearest it)
    goal_entry_cm = controller.goal_entry_cm(fake)
    assert abs(fake.distance_cm() - goal_entry_cm) <= 100 * fake.platform.base.step_m


def test_the_example_driver_refuses_moves_past_the_head_range():
    fake = FakeRobot(pan=90.0)
    driver = _driver_class()(FakeSdk(fake), fake.platform)
    assert driver.command_pan_tilt(2) is False  # pan left past +90
    assert fake.pan == 90.0
    assert driver.command_pan_tilt(3) is True and fake.pan == 90.0 - fake.platform.camera.pan_step_deg


def _mujoco_recipe() -> str:
    text = CONTRIBUTING.read_text()
    return text[text.index("## 2. A new MuJoCo robot") : text.index("## 3. ")]


def test_the_mujoco_recipe_names_every_field_of_the_mujoco_section():
    import dataclasses

    from mac_envs.mujoco_robots.profile import MujocoBase, MujocoHead, MujocoVisual

    named = set(re.findall(r"`([a-z_]+)`", _mujoco_recipe()))
    for section in (MujocoBase, MujocoHead, MujocoVisual):
        missing = {f.name for f in dataclasses.fields(section)} - named
        assert not missing, (section.__name__, missing)
    assert "timestep_s" in named


def test_the_mujoco_recipes_checks_run_as_written(tmp_path, monkeypatch, capsys):
    """Copy the shipped profile as the recipe says, then run its two ``python -c`` checks in that folder."""
    from mac_envs.mujoco_robots import mujoco_profile_path

    recipe = _mujoco_recipe()
    source = mujoco_profile_path("mujoco-minibot")
    assert f"`{source.relative_to(CONTRIBUTING.parent).as_posix()}`" in recipe.replace("\n", " ")
    text = source.read_text().replace("name: mujoco-minibot", "name: my-mujoco-robot")
    (tmp_path / "my-mujoco-robot.yml").write_text(text)
    monkeypatch.chdir(tmp_path)
    commands = re.findall(r'`python -c "(.*?)"`', recipe, flags=re.DOTALL)
    assert len(commands) == 2
    for command in commands:
        exec(compile(command, "CONTRIBUTING.md", "exec"), {})
    loaded, in_view = capsys.readouterr().out.splitlines()
    assert "name='my-mujoco-robot'" in loaded and "MujocoSpec(" in loaded
    assert in_view == "True"
