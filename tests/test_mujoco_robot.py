"""The MuJoCo platform (``mac_envs.mujoco_robots``): robots simulated in MuJoCo behind the same robot interface.

MuJoCo is a dependency of the robot platforms (sb3-mac's ``mujoco`` extra, which ``scripts/setup.sh`` installs):
without it these tests fail, naming the extra; they never skip. A few seconds in all.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib.metadata
import inspect
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from fake_robot import OracleUnit

from mac_envs.contract import (
    BACKWARD,
    FORWARD,
    PAN_LEFT,
    PAN_RIGHT,
    ROTATE_LEFT,
    TILT_DOWN,
    TILT_UP,
    camera_budget_ticks,
)
from mac_envs.mujoco_robots import (
    HeadlessRenderingError,
    MujocoRobot,
    Scene,
    choose_backend,
    known_mujoco_profiles,
    load_mujoco,
    load_mujoco_profile,
    mujoco_profile_from_dict,
    mujoco_profile_path,
    scene_mjcf,
)
from mac_envs.mujoco_robots import backend as backend_module
from mac_envs.mujoco_robots import robot as robot_module
from mac_envs.mujoco_robots.mjcf import hue_deg
from mac_envs.platform import GroundTruth, Robot, goal_entry_distance_cm

ROOT = Path(__file__).resolve().parents[1]
PEOPLEBOT, MINIBOT = "mujoco-peoplebot", "mujoco-minibot"
ROBOTS = (PEOPLEBOT, MINIBOT)


@pytest.fixture(scope="module")
def mujoco():
    """MuJoCo, imported with the headless backend (a failure here names the extra to install)."""
    return load_mujoco()


@pytest.fixture(scope="module")
def robots(mujoco):
    """One robot of each profile, the landmark 1.5 m ahead (shared by the tests that only read it)."""
    made = {name: MujocoRobot(name, 0.0, 1.5, seed=0) for name in ROBOTS}
    yield made
    for robot in made.values():
        robot.close()


# ------------------------------------------------------------------------------------------ installation
def test_mujoco_is_installed_in_the_pinned_range_and_imports(mujoco):
    version = tuple(int(part) for part in mujoco.__version__.split(".")[:2])
    assert (3, 14) <= version < (4, 0), mujoco.__version__
    assert importlib.metadata.version("mujoco") == mujoco.__version__
    extras = (ROOT / "pyproject.toml").read_text()
    assert 'mujoco = ["mujoco>=3.14,<4"]' in extras
    assert '-e "$_sb3_mac_root[test,mujoco,cluster]"' in (ROOT / "scripts" / "setup.sh").read_text()


def test_the_headless_backend_is_egl_else_osmesa_else_an_error_naming_what_to_install(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    tried = []

    def works(*good):
        def try_backend(name):
            tried.append(name)
            return None if name in good else f"no {name} here"

        return try_backend

    assert choose_backend(works("egl", "osmesa")) == "egl"
    assert tried == ["egl"]  # EGL first; OSMesa not tried
    tried.clear()
    assert choose_backend(works("osmesa")) == "osmesa"
    assert tried == ["egl", "osmesa"]
    with pytest.raises(HeadlessRenderingError) as error:
        choose_backend(works())
    message = str(error.value)
    for named in (
        "egl: no egl here",
        "osmesa: no osmesa here",
        "libegl1",
        "libgl1-mesa-dri",
        "libosmesa6",
        "MUJOCO_GL",
    ):
        assert named in message
    monkeypatch.setenv("MUJOCO_GL", "osmesa")  # the user's choice is used as it is, not probed
    assert choose_backend(works()) == "osmesa"
    monkeypatch.setenv("MUJOCO_GL", "vulkan")
    with pytest.raises(HeadlessRenderingError, match=r"MUJOCO_GL is 'vulkan'; expected one of egl, osmesa"):
        choose_backend(works())


def test_this_machine_renders_headless_with_the_chosen_backend(mujoco):
    chosen = backend_module.mujoco_backend()
    assert chosen in backend_module.HEADLESS_BACKENDS, chosen
    assert os.environ["MUJOCO_GL"] == chosen  # child processes inherit the choice
    assert backend_module.probe(chosen) is None


def _frame_with(backend: str) -> list:
    code = (
        "import json, sys; from mac_envs.mujoco_robots import MujocoRobot; "
        "r = MujocoRobot('mujoco-minibot', 20.0, 1.2, seed=0, pan_deg=10.0); "
        "print(json.dumps(r.read_image()[::7, ::7].tolist()))"
    )
    env = dict(os.environ, MUJOCO_GL=backend)
    env.pop("PYOPENGL_PLATFORM", None)
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


def test_frames_are_bit_identical_on_egl_and_osmesa_where_both_render(mujoco):
    if backend_module.probe("egl") is not None or backend_module.probe("osmesa") is not None:
        pytest.skip("needs both EGL and OSMesa (OSMesa is the fallback; apt-get install libosmesa6)")
    assert _frame_with("egl") == _frame_with("osmesa")  # the same Mesa rasteriser (llvmpipe) behind both


# ------------------------------------------------------------------------------------------ profiles
def test_the_two_mujoco_robots_differ_as_the_issue_asks():
    big, small = load_mujoco_profile(PEOPLEBOT), load_mujoco_profile(MINIBOT)
    assert known_mujoco_profiles() == (MINIBOT, PEOPLEBOT)
    assert big.camera.image_size == (460, 350) and small.camera.image_size == (172, 143)
    assert big.camera.height_m >= 0.9 and abs(small.camera.height_m - 0.20) <= 0.03
    assert big.body.length_m * big.body.width_m > 2 * small.body.length_m * small.body.width_m
    assert small.camera.hfov_deg < big.camera.hfov_deg and small.camera.vfov_deg < big.camera.vfov_deg
    assert small.mujoco.head.pan_speed_deg_s > big.mujoco.head.pan_speed_deg_s
    assert small.camera.slew_deg_per_s > big.camera.slew_deg_per_s
    for profile in (big, small):  # the cheap visual settings are the profile's
        assert (profile.mujoco.visual.shadowsize, profile.mujoco.visual.offsamples) == (0, 0)
        assert '<quality shadowsize="0" offsamples="0" />' in scene_mjcf(profile, Scene.around(1.5, 0.0))


#: The MJCF's physical values, pinned before any held-out run: a change to a profile's masses, friction, damping,
#: gains or torque limits fails here (and must not be made after a held-out run).
PINNED = {
    PEOPLEBOT: {
        "timestep_s": 0.002,
        "base": {"mass_kg": 18.0, "mast_mass_kg": 4.0, "ground_clearance_m": 0.04, "wheel_radius_m": 0.095,
                 "wheel_width_m": 0.05, "wheel_mass_kg": 0.8, "track_m": 0.33, "caster_radius_m": 0.04,
                 "wheel_friction": 1.0, "caster_friction": 0.02, "wheel_damping": 0.2, "wheel_armature": 0.02,
                 "wheel_kp": 450.0, "wheel_kv": 15.0, "wheel_torque_nm": 4.0, "wheel_noise_frac": 0.02},
        "head": {"pan_speed_deg_s": 90.0, "tilt_speed_deg_s": 69.0, "pan_mass_kg": 0.3, "tilt_mass_kg": 0.35,
                 "damping": 0.01, "armature": 0.002, "kp": 120.0, "kv": 1.0, "torque_nm": 2.0},
        "visual": {"shadowsize": 0, "offsamples": 0},
    },
    MINIBOT: {
        "timestep_s": 0.002,
        "base": {"mass_kg": 2.5, "mast_mass_kg": 0.15, "ground_clearance_m": 0.02, "wheel_radius_m": 0.035,
                 "wheel_width_m": 0.025, "wheel_mass_kg": 0.08, "track_m": 0.2, "caster_radius_m": 0.015,
                 "wheel_friction": 0.9, "caster_friction": 0.03, "wheel_damping": 0.005, "wheel_armature": 0.0005,
                 "wheel_kp": 16.0, "wheel_kv": 0.4, "wheel_torque_nm": 0.3, "wheel_noise_frac": 0.05},
        "head": {"pan_speed_deg_s": 200.0, "tilt_speed_deg_s": 120.0, "pan_mass_kg": 0.05, "tilt_mass_kg": 0.05,
                 "damping": 0.002, "armature": 0.0005, "kp": 80.0, "kv": 0.45, "torque_nm": 0.5},
        "visual": {"shadowsize": 0, "offsamples": 0},
    },
}  # fmt: skip


@pytest.mark.parametrize("name", ROBOTS)
def test_the_physical_values_are_pinned_and_the_compiled_model_has_them(name, robots, mujoco):
    profile = load_mujoco_profile(name)
    assert dataclasses.asdict(profile.mujoco) == PINNED[name]
    base, head = profile.mujoco.base, profile.mujoco.head
    model = robots[name].model

    def id_of(kind, item):
        return mujoco.mj_name2id(model, kind, item)

    kinds = mujoco.mjtObj
    body, geom, joint, actuator = kinds.mjOBJ_BODY, kinds.mjOBJ_GEOM, kinds.mjOBJ_JOINT, kinds.mjOBJ_ACTUATOR
    assert model.opt.timestep == PINNED[name]["timestep_s"]
    assert (model.opt.cone, model.opt.impratio) == (mujoco.mjtCone.mjCONE_ELLIPTIC, 10.0)
    masses = {b: float(model.body_mass[id_of(body, b)]) for b in ("base", "wheel_left", "pan", "tilt")}
    assert masses == pytest.approx(
        {
            "base": base.mass_kg + base.mast_mass_kg,
            "wheel_left": base.wheel_mass_kg,
            "pan": head.pan_mass_kg,
            "tilt": head.tilt_mass_kg,
        }
    )
    assert model.geom_friction[id_of(geom, "wheel_left")][0] == base.wheel_friction
    assert model.geom_friction[id_of(geom, "caster_front")][0] == base.caster_friction
    joints = (("wheel_left", base.wheel_damping, base.wheel_armature), ("pan", head.damping, head.armature),
              ("tilt", head.damping, head.armature))  # fmt: skip
    for joint_name, damping, armature in joints:
        dof = model.jnt_dofadr[id_of(joint, joint_name)]
        assert (model.dof_damping[dof], model.dof_armature[dof]) == pytest.approx((damping, armature))
    servos = (("wheel_right", base.wheel_kp, base.wheel_kv, base.wheel_torque_nm),
              ("tilt", head.kp, head.kv, head.torque_nm))  # fmt: skip
    for name_, kp, kv, torque in servos:
        a = id_of(actuator, name_)
        assert model.actuator_gainprm[a][0] == kp and tuple(model.actuator_biasprm[a][:3]) == (0.0, -kp, -kv)
        assert tuple(model.actuator_forcerange[a]) == (-torque, torque)


def _data(name: str = MINIBOT) -> dict:
    return yaml.safe_load(mujoco_profile_path(name).read_text())


def _with(data: dict, path: str, value) -> dict:
    data = json.loads(json.dumps(data))
    *keys, last = path.split(".")
    node = data
    for key in keys:
        node = node[key]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value
    return data


_DELETE = object()


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("mujoco", _DELETE, r"missing field 'mujoco' \(a section with 'timestep_s', 'base', 'head' and 'visual'"),
        ("mujoco.base.wheel_kp", _DELETE, r"missing field 'mujoco.base.wheel_kp' \(a number > 0\)"),
        ("mujoco.base.spring", 1.0, r"unknown field\(s\) \['mujoco.base.spring'\]"),
        ("mujoco.gravity", 9.8, r"unknown field\(s\) \['mujoco.gravity'\]"),
        ("mujoco.base.mass_kg", -2.0, r"field 'mujoco.base.mass_kg' must be a number > 0, got -2.0"),
        ("mujoco.base.wheel_damping", "low", r"field 'mujoco.base.wheel_damping' must be a number >= 0, got 'low'"),
        ("mujoco.base.wheel_noise_frac", 0.5, r"field 'mujoco.base.wheel_noise_frac' must be a number in \[0, 0.2\]"),
        ("mujoco.timestep_s", 0.05, r"field 'mujoco.timestep_s' must be a number of seconds in \(0, 0.01\]"),
        ("mujoco.visual.shadowsize", 0.5, r"field 'mujoco.visual.shadowsize' must be an integer >= 0, got 0.5"),
        ("mujoco.head", "fast", r"field 'mujoco.head' must be a mapping, got 'fast'"),
        ("camera.hfov_deg", 45.0, r"field 'camera.hfov_deg' must be 35.73 \(MuJoCo renders square pixels"),
        ("camera.slew_deg_per_s", 300.0, r"field 'camera.slew_deg_per_s' must be <= the head's slower setpoint speed"),
        ("camera.slew_deg_per_s", 30.0, r"field 'camera.slew_deg_per_s' must make a camera action .* a whole number"),
        ("base.tick_s", 0.105, r"field 'base.tick_s' must be a whole number of physics steps"),
        ("mujoco.base.track_m", 0.24, r"field 'mujoco.base.track_m' must leave the wheels inside the body"),
        ("mujoco.base.ground_clearance_m", 0.04, r"field 'mujoco.base.ground_clearance_m' must be below"),
        ("mujoco.base.caster_radius_m", 0.005, r"field 'mujoco.base.caster_radius_m' must lie in"),
        ("camera.height_m", 0.10, r"field 'camera.height_m' must be at least body.occluder_height_m \+ 0.04"),
        ("camera.pan_step_deg", 0.0, r"field 'camera.pan_step_deg' must be a number > 0, got 0.0"),
        ("simulator", {"noise": {}}, r"field 'simulator' belongs to our own simulator's profiles"),
    ],
)
def test_a_bad_profile_is_refused_naming_its_field(path, value, message):
    with pytest.raises(ValueError, match=message) as error:
        mujoco_profile_from_dict(_with(_data(), path, value), source="bad.yml")
    assert str(error.value).startswith("bad.yml: ")


def test_a_profile_file_is_loaded_by_name_or_path_and_its_name_is_its_files(tmp_path):
    assert load_mujoco_profile(PEOPLEBOT) == load_mujoco_profile(mujoco_profile_path(PEOPLEBOT))
    with pytest.raises(ValueError, match=r"unknown MuJoCo robot profile 'peoplebot'; known: mujoco-minibot"):
        load_mujoco_profile("peoplebot")
    copy = tmp_path / "my-robot.yml"
    copy.write_text(mujoco_profile_path(MINIBOT).read_text())
    with pytest.raises(ValueError, match=r"field 'name' is 'mujoco-minibot' but the file is named 'my-robot.yml'"):
        load_mujoco_profile(copy)
    copy.write_text(mujoco_profile_path(MINIBOT).read_text().replace("name: mujoco-minibot", "name: my-robot"))
    assert load_mujoco_profile(copy).name == "my-robot"


# ------------------------------------------------------------------------------------------ the robot
def test_the_robot_implements_the_robot_interface_and_ground_truth(robots):
    for robot in robots.values():
        assert isinstance(robot, Robot) and isinstance(robot, GroundTruth)
        width, height = robot.platform.camera.image_size
        image = robot.read_image()
        assert image.shape == (height, width, 3) and image.dtype == np.uint8


def test_bad_input_is_refused_naming_the_value(mujoco):
    robot = MujocoRobot(MINIBOT, seed=0)
    for call, what in ((robot.command_base, "base"), (robot.command_pan_tilt, "camera")):
        for bad in (4, -1, 1.5, True, "0"):
            with pytest.raises(ValueError, match=rf"{what} action must be an integer in 0..3, got {bad!r}"):
                call(bad)
    with pytest.raises(ValueError, match=r"landmark_distance_m must be a number > 0, got -1.0"):
        MujocoRobot(MINIBOT, 0.0, -1.0)
    with pytest.raises(ValueError, match=r"landmark_bearing_deg must be a finite number, got nan"):
        MujocoRobot(MINIBOT, math.nan)
    with pytest.raises(ValueError, match=r"pan_deg must be within the pan range \(-95.0, 95.0\), got 120"):
        MujocoRobot(MINIBOT, pan_deg=120)
    with pytest.raises(ValueError, match=r"the landmark overlaps the robot's body at the start"):
        MujocoRobot(MINIBOT, 0.0, 0.18)
    with pytest.raises(ValueError, match=r"landmark at \(9.00, 0.00\) m lies outside the room"):
        Scene(Scene.around(1.5, 0.0).landmark.__class__("landmark", 9.0, 0.0, 0.05, (240, 110, 20)))


def test_a_run_of_a_few_ticks_under_the_mac_controller(robots):
    from sb3_mac.mac import MACController

    for name in ROBOTS:
        robot = MujocoRobot(name, 30.0, 1.5, seed=1)
        controller = MACController(OracleUnit("camera", (20, 20)), OracleUnit("navigation", (11, 11)))
        record = controller.run(robot, max_steps=6)
        assert (record.status, record.ticks) == ("step_limit", 6)
        assert len(record.trajectory) == 7 and all(pose is not None for pose in record.trajectory.poses)
        assert record.final_distance_cm == pytest.approx(robot.distance_cm())
        assert record.goal_entry_cm == pytest.approx(
            robot.goal_entry_distance_cm(controller.mappings(robot.platform)[1].goal_tilt_boundary_deg)
        )
        assert robot.sim_time_s > 0
        robot.close()


def test_qpos_is_written_only_at_reset_and_changes_only_in_mj_step(mujoco, monkeypatch):
    robot = MujocoRobot(PEOPLEBOT, 20.0, 1.2, seed=2)
    calls = []
    step = mujoco.mj_step

    def recording_step(model, data, *args, **kwargs):
        before = (data.qpos.copy(), data.qvel.copy())
        step(model, data, *args, **kwargs)
        calls.append((before, (data.qpos.copy(), data.qvel.copy())))

    def forbidden(*args, **kwargs):
        raise AssertionError("a command reset or set the state")

    monkeypatch.setattr(mujoco, "mj_step", recording_step)
    for name in ("mj_resetData", "mj_resetDataKeyframe", "mj_setState"):
        monkeypatch.setattr(mujoco, name, forbidden)
    start = (robot.data.qpos.copy(), robot.data.qvel.copy())
    for action in (FORWARD, FORWARD, ROTATE_LEFT, BACKWARD):
        robot.command_base(action)
        robot.command_pan_tilt(PAN_LEFT)
        robot.read_image(), robot.read_pan_tilt(), robot.distance_cm(), robot.in_contact(), robot.pose
    assert len(calls) == 4 * (50 + 14)
    previous = start
    for before, after in calls:  # nothing wrote qpos or qvel between two steps
        assert np.array_equal(before[0], previous[0]) and np.array_equal(before[1], previous[1])
        previous = after
    assert np.array_equal(robot.data.qpos, previous[0]) and np.array_equal(robot.data.qvel, previous[1])
    assert not np.array_equal(previous[0], start[0])  # and the steps moved the robot
    # In the source, the state (qpos, qvel) is assigned to in the robot's reset alone.
    assert _state_writers(inspect.getsource(robot_module)) == {"_reset"}
    robot.close()


def _writes_state(target: ast.AST) -> bool:
    """Whether an assignment's target is ``....qpos``/``....qvel`` or an item or slice of one."""
    while isinstance(target, ast.Subscript):
        target = target.value
    if isinstance(target, (ast.Tuple, ast.List)):
        return any(_writes_state(element) for element in target.elts)
    return isinstance(target, ast.Attribute) and target.attr in ("qpos", "qvel", "qacc", "act")


def _state_writers(source: str) -> set[str]:
    """The functions of ``source`` that assign to MuJoCo's state."""
    writers = set()
    for function in ast.walk(ast.parse(source)):
        if isinstance(function, ast.FunctionDef):
            for node in ast.walk(function):
                if isinstance(node, ast.Assign):
                    targets = node.targets
                elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
                    targets = [node.target]
                else:
                    continue
                if any(_writes_state(target) for target in targets):
                    writers.add(function.name)
    return writers


def test_the_state_writer_check_sees_writes():
    source = "def a(d):\n    d.qpos[0] = 1\ndef b(d):\n    d.qvel[:] += 1\ndef c(self):\n    self._qpos_adr = 3\n"
    assert _state_writers(source) == {"a", "b"}


def test_a_commanded_forward_gives_a_spread_of_displacements(mujoco):
    for name in ROBOTS:
        robot = MujocoRobot(name, 0.0, 2.5, seed=5, distractors=False)
        step = robot.platform.base.step_m
        moves = []
        for _ in range(12):
            x = robot.pose[0]
            assert robot.command_base(FORWARD)
            moves.append(robot.pose[0] - x)
        moves = np.array(moves)
        assert moves[0] < 0.8 * step  # from rest: the servos lag their setpoints
        noise = robot.profile.mujoco.base.wheel_noise_frac  # the wheels' per-move error, and their dynamics
        assert np.std(moves[1:]) > 0.25 * noise * step and len(set(np.round(moves, 9))) == len(moves)  # none alike
        assert np.mean(moves[1:]) == pytest.approx(step, rel=0.1)
        for _ in range(8):  # the base comes to rest where the wheels' setpoints are: about 12 steps in all
            robot.command_pan_tilt(PAN_LEFT if _ % 2 else PAN_RIGHT)
        assert robot.pose[0] == pytest.approx(12 * step, rel=0.1)
        other = MujocoRobot(name, 0.0, 2.5, seed=6, distractors=False)
        for _ in range(12):
            other.command_base(FORWARD)
        assert other.pose[0] != robot.pose[0]  # another seed, other wheel errors


@pytest.mark.parametrize("name", ROBOTS)
def test_the_head_moves_through_its_actuators_by_a_step_and_is_refused_at_its_limit(name, mujoco):
    robot = MujocoRobot(name, 0.0, 1.5, seed=0)
    camera = robot.platform.camera
    pan, tilt = robot.read_pan_tilt()
    before = robot.landmark_pixel()
    assert robot.command_pan_tilt(PAN_LEFT) and robot.command_pan_tilt(TILT_UP)
    now = robot.read_pan_tilt()
    assert now[0] - pan == pytest.approx(camera.pan_step_deg, rel=0.05)
    assert now[1] - tilt == pytest.approx(camera.tilt_step_deg, rel=0.05)
    after = robot.landmark_pixel()
    assert after[0] > before[0] and after[1] > before[1]  # pan left: the landmark moves right; tilt up: down (Fig. 9)
    while robot.command_pan_tilt(TILT_DOWN):
        pass
    assert robot.read_pan_tilt()[1] == pytest.approx(camera.tilt_range_deg[0], abs=0.05)
    time = robot.sim_time_s
    assert not robot.command_pan_tilt(TILT_DOWN) and robot.sim_time_s == time  # refused: nothing moves


@pytest.mark.parametrize("name", ROBOTS)
def test_the_camera_budget_of_60_s_is_60_simulated_seconds(name, mujoco):
    robot = MujocoRobot(name, 0.0, 1.5, seed=0)
    camera, profile = robot.platform.camera, robot.profile
    start = robot.sim_time_s
    for action in (PAN_LEFT, TILT_UP, PAN_RIGHT, TILT_DOWN) * 5:
        assert robot.command_pan_tilt(action)
    assert robot.sim_time_s - start == pytest.approx(20 * profile.camera_action_s)
    budget = camera_budget_ticks(camera.slew_deg_per_s, camera.pan_step_deg, camera.tilt_step_deg)
    assert budget * profile.camera_action_s == pytest.approx(60.0, abs=profile.camera_action_s)
    start = robot.sim_time_s
    robot.command_base(ROTATE_LEFT)
    assert robot.sim_time_s - start == pytest.approx(robot.platform.base.tick_s)  # a base action: the control period


@pytest.mark.parametrize("name", ROBOTS)
def test_ground_truth_comes_from_mujocos_state(name, mujoco):
    robot = MujocoRobot(name, 0.0, 0.6, seed=0, distractors=False)
    length = robot.platform.body.length_m
    assert robot.distance_cm() == pytest.approx(100 * (0.6 - length / 2 - 0.05), abs=0.05)
    assert not robot.in_contact() and robot.contacts() == []
    for _ in range(100):
        if not robot.command_base(FORWARD):
            break
    else:
        pytest.fail("the bumper never stopped the robot")
    assert robot.in_contact() and ("deck", "landmark") in robot.contacts() and robot.distance_cm() == 0.0
    assert robot.command_base(BACKWARD)  # the front bumper does not stop a move away
    assert not robot.in_contact() and robot.distance_cm() > 0.5


@pytest.mark.parametrize("name", ROBOTS)
def test_the_goal_entry_distance_is_the_platform_function_on_the_compiled_models_geometry(name, robots):
    robot = robots[name]
    geometry, platform = robot.model_geometry, robot.platform
    assert geometry == pytest.approx(
        {
            "length_m": platform.body.length_m,
            "width_m": platform.body.width_m,
            "occluder_height_m": platform.body.occluder_height_m,
            "camera_height_m": platform.camera.height_m,
            "forward_offset_m": platform.camera.forward_offset_m,
            "landmark_height_m": 0.05,
            "landmark_radius_m": 0.05,
        },
        abs=1e-9,
    )
    for tilt in (-60.0, -35.0, -20.0, -5.0):
        expected = goal_entry_distance_cm(robot.geometry_platform, tilt, 0.05, 0.05)
        assert robot.goal_entry_distance_cm(tilt) == expected
        assert expected == pytest.approx(goal_entry_distance_cm(platform, tilt, 0.05, 0.05))


@pytest.mark.parametrize("name", ROBOTS)
def test_the_rendered_landmark_is_recognised_where_it_projects_and_the_near_hue_crate_is_not(name, mujoco):
    import cv2

    from sb3_mac.mac import LandmarkRecognizer

    recognizer = LandmarkRecognizer.from_profile(load_mujoco_profile(name))
    robot = MujocoRobot(name, 15.0, 1.5, seed=0, pan_deg=10.0)
    detection = recognizer.detect(robot.read_image())
    u, v = robot.landmark_pixel()
    assert detection.visible and math.hypot(detection.x_px + 0.5 - u, detection.y_px + 0.5 - v) < 1.0
    image = cv2.cvtColor(robot.read_image(), cv2.COLOR_RGB2HSV)
    ball = recognizer.mask(robot.read_image()) > 0
    assert len(np.unique(image[..., 2][ball])) > 20  # shaded: the ball's colour is not one flat value
    # The crate: its hue within 20 deg of the ball's (as drawn and as rendered), yet not the landmark's colour.
    scene = Scene.around(1.5, 0.0)
    (crate,) = scene.near_hue
    assert abs(hue_deg(crate.rgb) - hue_deg(scene.landmark.rgb)) <= 20
    landmark_behind, crate_ahead = dataclasses.replace(scene.landmark, x=-1.5), dataclasses.replace(crate, x=1.4, y=0.0)
    behind = Scene(landmark_behind, (crate_ahead,), scene.room_half_m)
    robot = MujocoRobot(name, scene=behind, seed=0, tilt_deg=-10.0 if name == MINIBOT else -30.0)
    frame = robot.read_image()
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    crate_pixels = (hsv[..., 1] > 150) & (hsv[..., 2] > 60)
    assert crate_pixels.sum() > 30
    rendered = 2.0 * np.median(hsv[..., 0][crate_pixels])
    assert abs(rendered - 2.0 * np.median(image[..., 0][ball])) <= 20
    assert not recognizer.detect(frame).visible
    robot.close()


@pytest.mark.parametrize("name", ROBOTS)
def test_the_landmark_at_the_robots_front_is_rendered_whole_not_cut_by_the_near_clipping_plane(name, mujoco):
    import cv2

    from sb3_mac.mac import LandmarkRecognizer

    profile = load_mujoco_profile(name)
    robot = MujocoRobot(name, 0.0, 1.0, seed=0)
    front_offset_m = 1.0 - robot.distance_cm() / 100.0  # pose to landmark centre, less the front's gap
    robot.close()
    # The ball 5 mm from the front, the head aimed at it, in a large room: its nearest point is about as close to
    # the lens as any landmark gets. A near plane beyond it (MuJoCo's default, 1 % of the room's extent: 20 cm
    # here) cuts the low camera's view of its near side away and leaves a ring.
    ball = dataclasses.replace(Scene.around(1.0, 0.0).landmark, x=front_offset_m + 0.005)
    robot = MujocoRobot(name, scene=Scene(ball, (), 5.0), seed=0)
    near = robot.model.vis.map.znear * robot.model.stat.extent
    assert near == pytest.approx(0.005, rel=1e-3)
    mask = (LandmarkRecognizer.from_profile(profile).mask(robot.read_image()) > 0).astype(np.uint8)
    far, room = robot.model.vis.map.zfar * robot.model.stat.extent, robot.world.room_half_m
    robot.close()
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = cv2.drawContours(np.zeros_like(mask), contours, -1, 1, thickness=-1)
    assert mask.sum() > 1000 and mask.sum() >= 0.98 * filled.sum()  # a filled disc (what the frame shows), no ring
    assert far > 2 * math.sqrt(2) * room  # and the far corner of the room is drawn


def test_the_rendering_benchmark_measures_ours_and_mujocos_robots_side_by_side(mujoco):
    from sb3_mac.experiments.rendering_benchmark import measure, rendering_document, results_table, simulator_of

    results = measure(["aibo", MINIBOT], frames=3, repeats=1)
    assert [(m.robot, m.simulator, m.image_size) for m in results] == [
        ("aibo", "ours", (172, 143)),
        (MINIBOT, "MuJoCo", (172, 143)),
    ]
    assert all(min(m.rendering + m.recognition + m.stepping) > 0 for m in results)
    table = results_table(results)
    assert table[-1].startswith(f"| {MINIBOT} | MuJoCo | 172x143 |") and "(vs aibo)" in table[-1]
    assert ">= 200, rendering + recognition" in table[-1]
    document = rendering_document(results, "python scripts/benchmark_rendering.py", 3, 1)
    assert "OpenGL renderer" in document and f"mujoco: {mujoco.__version__}" in document
    with pytest.raises(ValueError, match=r"unknown robot profile 'atlas': expected one of our simulator's \(aibo"):
        simulator_of("atlas")
