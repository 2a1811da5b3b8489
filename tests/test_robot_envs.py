"""RobotCamera-v0 / RobotNavigation-v0: the grid envs' spaces on a simulated robot, for fine-tuning."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("mac_envs.robots")

from mac_envs import CameraGridEnv, NavigationGridEnv
from sb3_mac.experiments.robot_envs import RobotCameraEnv, RobotNavigationEnv, robot_error
from sb3_mac.mac.robot import BACKWARD, FORWARD, PAN_LEFT, PAN_RIGHT, ROTATE_LEFT, ROTATE_RIGHT


class Constant:
    """A 'unit' that always picks one action."""

    def __init__(self, action):
        self.action = action

    def predict(self, observation, deterministic=True):
        return np.array([self.action]), None


class CameraOracle:
    """Fig. 9's optimal camera policy on the grid node (x right, y down; goal in the middle)."""

    def __init__(self, grid):
        self.grid = grid

    def predict(self, observation, deterministic=True):
        x, y = np.rint(np.asarray(observation) * (np.array(self.grid) - 1)).astype(int)
        gx, gy = self.grid[0] // 2, self.grid[1] // 2
        if x != gx:
            return np.array([PAN_RIGHT if x > gx else PAN_LEFT]), None  # pan right moves the landmark left
        return np.array([1 if y > gy else 0]), None  # tilt down moves it up


def test_robot_envs_have_the_grid_envs_spaces_and_a_grid():
    camera = gym.make("sb3_mac.experiments.robot_envs:RobotCamera-v0", platform="aibo", grid=(5, 5))
    navigation = gym.make("RobotNavigation-v0", platform="minibot", grid=(9, 7))
    for env, grid_env in ((camera, CameraGridEnv(grid=(5, 5))), (navigation, NavigationGridEnv(grid=(9, 7)))):
        assert env.observation_space == grid_env.observation_space
        assert env.action_space == grid_env.action_space
        assert env.unwrapped.grid == grid_env.grid and env.unwrapped.goal == grid_env.goal
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs) and info["goal_distance"] >= 0
    with pytest.raises(ValueError, match="peoplebot"):  # an unknown platform lists the known ones
        RobotCameraEnv("no_such_robot")
    with pytest.raises(ValueError, match="action"):
        camera.unwrapped.step(7)


@pytest.mark.parametrize("env_class", [RobotCameraEnv, RobotNavigationEnv])
def test_robot_envs_check_max_episode_steps_as_the_grid_envs_do(env_class):
    """One check (mac_envs.grid_env.check_max_episode_steps): a positive integer, numpy's too; a float such as
    2.5, a bool, zero or a negative number is refused, naming the value."""
    for bad in (2.5, 3.0, True, 0, -1, "7"):
        with pytest.raises(ValueError, match="max_episode_steps") as caught:
            env_class("aibo", grid=(5, 5), max_episode_steps=bad)
        assert repr(bad) in str(caught.value)
        with pytest.raises(ValueError, match="max_episode_steps"):
            CameraGridEnv(grid=(5, 5), max_episode_steps=bad)  # the grid envs refuse the same values
    assert env_class("aibo", grid=(5, 5), max_episode_steps=np.int64(7)).max_episode_steps == 7
    default = env_class("aibo", grid=(5, 5)).max_episode_steps
    assert isinstance(default, int) and default >= 1


def test_robot_camera_env_reaches_its_goal_with_the_optimal_grid_policy():
    env = RobotCameraEnv("aibo", grid=(5, 5), max_episode_steps=60)
    starts = env.start_states()[2:8]  # -45, 0 and 45 deg, the camera off to either side
    result = robot_error(CameraOracle((5, 5)), env, starts=starts)
    assert result.success_rate == 1.0
    assert result.error <= 0.2 * result.mean_steps  # nearly every step of the grid's optimal policy helps
    # A unit that always pans one way moves the landmark away from the goal at half the starts: wrong moves.
    assert robot_error(Constant(PAN_LEFT), env, starts=starts).error > result.error


def test_robot_navigation_env_keeps_the_camera_centred_and_follows_table_2():
    env = RobotNavigationEnv("minibot", grid=(9, 7))
    _obs, info = env.reset(seed=1, options={"start": (45.0, 1.0)})  # landmark to the left
    pan = env.robot.read_pan_tilt()[0]
    assert pan == pytest.approx(45.0, abs=6.0)  # seen from the camera, mounted forward of the body centre
    _, _, _, _, info_r = env.step(ROTATE_LEFT)  # rotating towards it: pan towards 0, by one node (Table 2)
    assert env.robot.read_pan_tilt()[0] < pan and not info_r["landmark_lost"]
    assert info_r["node"][0] == info["node"][0] + 1 and info_r["node"][1] == info["node"][1]
    assert info_r["goal_distance"] < info["goal_distance"] and info_r["moves"] > 1
    tilt = env.robot.read_pan_tilt()[1]
    _, _, _, _, info_f = env.step(FORWARD)  # forward: the camera tilts down to keep it centred
    assert env.robot.read_pan_tilt()[1] < tilt and info_f["node"] != info_r["node"]
    before = env.robot.distance_cm()
    _, _, _, _, info_b = env.step(BACKWARD)
    # Backing away: the pan node moves to the centre as Table 2 says, but the robot is farther from its goal.
    assert env.robot.distance_cm() > before and info_b["goal_distance"] > info_f["goal_distance"]
    _, _, _, _, info_rr = env.step(ROTATE_RIGHT)
    assert info_rr["node"][0] == info_b["node"][0] - 1  # rotating away: pan left, p - 1


def test_robot_error_counts_backing_away_as_wrong_moves():
    env = RobotNavigationEnv("minibot", grid=(5, 5), max_moves=5, max_episode_steps=6)
    starts = [(0.0, 1.0), (45.0, 1.5)]  # (at 90 deg backing moves sideways: hardly a step farther)
    backing = robot_error(Constant(BACKWARD), env, starts=starts)
    assert backing.backward_fraction == 1.0 and backing.success_rate == 0.0
    assert backing.error == pytest.approx(backing.mean_steps) and backing.mean_steps > 3  # every step wrong


def test_a_grid_unit_fine_tunes_on_a_robot_env_with_set_env_and_learn(tmp_path):
    from sb3_mac.foster_ac import FosterAC

    grid_env = NavigationGridEnv(grid=(5, 5))
    model = FosterAC("PlaceCellPolicy", grid_env, seed=0)
    model.learn(200)
    before = model.policy.actor_weights.detach().clone()
    model.set_env(RobotNavigationEnv("aibo", grid=(5, 5), max_moves=3, max_episode_steps=5))
    model.learn(12, reset_num_timesteps=False)
    assert model.num_timesteps == 212
    assert not np.allclose(model.policy.actor_weights.detach().numpy(), before.numpy())
    model.save(tmp_path / "tuned")
    assert FosterAC.load(tmp_path / "tuned").policy.grid == (5, 5)


def test_the_hand_coded_baseline_reaches_the_landmark():
    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.mac.baseline import HandCodedController

    robot = SimulatedRobot("minibot", landmark_bearing_deg=30.0, landmark_distance_m=0.8, seed=0)
    record = HandCodedController(load_profile("minibot")).run(robot, max_steps=400)
    # it drives on until the base touches the landmark (its lowest tilt's goal-entry distance is 1.9 cm): contact
    assert record.status == "contact" and record.contact and record.final_distance_cm < record.goal_entry_cm
    assert abs(robot.read_pan_tilt()[0]) <= 1.5 * robot.profile.base.rotate_step_deg  # facing it


def test_gym_make_of_a_robot_env_by_mac_envs_names_the_id_that_works():
    """mac_envs never imports the MAC layer, so it cannot make the robot envs: it once said only "doesn't exist".
    In a fresh interpreter its placeholders name the right id; importing the robot envs replaces them."""
    import subprocess
    import sys

    code = """
import sys
import gymnasium as gym
for env_id in ("mac_envs:RobotCamera-v0", "mac_envs:RobotNavigation-v0", "RobotCamera-v0"):
    try:
        gym.make(env_id)
    except gym.error.Error as error:
        print(type(error).__name__, error)
assert not any(name.startswith("sb3_mac") for name in sys.modules), "mac_envs imported sb3_mac"
env = gym.make("sb3_mac.experiments.robot_envs:RobotNavigation-v0", platform="minibot", grid=(5, 5))
print("made", type(env.unwrapped).__name__)
env = gym.make("mac_envs:RobotCamera-v0", platform="minibot", grid=(5, 5))  # once imported, either id works
print("made", type(env.unwrapped).__name__)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("NameNotFound RobotCamera-v0 is not a mac_envs env")
    assert "gym.make('sb3_mac.experiments.robot_envs:RobotCamera-v0', ...)" in lines[0]
    assert "gym.make('sb3_mac.experiments.robot_envs:RobotNavigation-v0', ...)" in lines[1]
    assert "sb3_mac.experiments.robot_envs:RobotCamera-v0" in lines[2]
    assert lines[3:] == ["made RobotNavigationEnv", "made RobotCameraEnv"]


@pytest.mark.parametrize(
    ("env_class", "options", "expected"),
    [
        (RobotCameraEnv, {"strat": (0.0, 5.0, 1)}, r"unknown reset option\(s\) 'strat'; the accepted option is"),
        (RobotNavigationEnv, {"start": (0.0, 1.0), "seed": 3}, r"unknown reset option\(s\) 'seed'"),
        (RobotNavigationEnv, [("start", (0.0, 1.0))], r"must be a dict such as \{'start': \(45.0, 1.5\)\}"),
        (RobotCameraEnv, {"start": (0.0, 1.0)}, r"3 values, got 2"),
        (RobotCameraEnv, {"start": (0.0, 5.0, 1.5)}, r"its tilt_steps is 1.5"),
        (RobotCameraEnv, {"start": (200.0, 5.0, 1)}, r"its bearing_deg is 200.0"),
        (RobotNavigationEnv, {"start": 45.0}, r"a start state \(bearing_deg in \[-180, 180\], distance_m > 0\)"),
        (RobotNavigationEnv, {"start": ("a", 1.0)}, r"its bearing_deg is 'a', not a finite number"),
        (RobotNavigationEnv, {"start": (45.0, -1.0)}, r"its distance_m is -1.0"),
        (RobotNavigationEnv, {"start": (45.0, float("nan"))}, r"its distance_m is nan, not a finite number"),
        (RobotNavigationEnv, {"start": (True, 1.0)}, r"its bearing_deg is True"),
    ],
)
def test_robot_env_reset_refuses_unknown_options_and_explains_a_bad_start(env_class, options, expected):
    env = env_class("minibot", grid=(5, 5))
    with pytest.raises(ValueError, match=expected):
        env.reset(seed=0, options=options)
    assert env.robot is None  # checked before anything changed
    env.reset(seed=0, options={"start": None})  # a random start
    fixed = (30.0, 10.0, -2) if env_class is RobotCameraEnv else (45.0, 1.5)
    env.reset(seed=0, options={"start": np.array(fixed)})
