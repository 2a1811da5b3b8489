"""The robot envs for fine-tuning grid-trained units on a platform ("further training on the robot").

``RobotCamera-v0`` and ``RobotNavigation-v0`` have the grid envs' spaces (``Box(0, 1, (2,))``
observations, ``Discrete(4)`` actions with the same meanings) and a ``grid`` attribute, so a
unit trained on CameraGrid-v0 / NavigationGrid-v0 is fine-tuned with
``model.set_env(env); model.learn(n)``. They are built on the MAC layer's own parts: the
recognition unit, the two mappings and the lost-landmark veto, exactly as
:class:`~sb3_mac.mac.MACController` uses them, on a robot of the profile ``platform`` from either
simulator (:func:`sb3_mac.experiments.simulators.make_robot`): our own simulator's
:class:`mac_envs.robots.SimulatedRobot` (``"peoplebot"``, ``"aibo"``, ``"minibot"``) or a
:class:`mac_envs.mujoco_robots.MujocoRobot` (``"mujoco-peoplebot"``, ``"mujoco-minibot"``), or a YAML path
of either kind. A new robot is made at every ``reset`` and the previous one closed (a MuJoCo robot's
renderer); ``close()`` frees the last.

They are an experiment, not part of the MAC layer: they build the simulators (:mod:`mac_envs.robots`,
:mod:`mac_envs.mujoco_robots`) and read their ground truth, which the MAC layer never imports (see
``ARCHITECTURE.md``). Importing this
module registers both ids, so ``gym.make("sb3_mac.experiments.robot_envs:RobotNavigation-v0", platform="aibo")``
works in a fresh interpreter.

- ``RobotCamera-v0``: the state is the landmark's pixel, mapped onto the camera unit's grid;
  an action is one pan/tilt step; reward 1 and the end on reaching the goal node. A step the
  veto predicts would lose the landmark is not executed (``info["landmark_lost"]``), as in
  CameraGrid-v0; one that loses it all the same is undone.
- ``RobotNavigation-v0``: the state is the head's pan/tilt, mapped onto the navigation unit's
  grid; reward 1 at the goal minus ``move_cost`` per base move; one step repeats the action's
  base move until the node changes (at most ``max_moves`` moves), as in NavigationGrid-v0, where
  every move changes the node by one. That is what the controller does at run time too: a greedy
  unit picks the same move while its node stays. Without it a move rarely changes the node, and
  the critic cannot tell a move that leads to a better node from one that leads to a worse.
  Between moves the camera is kept centred by the
  :class:`~sb3_mac.mac.tracking.ProportionalTracker` (a fixed rule, not a camera unit, so the
  navigation unit's env does not change while a camera unit learns; NavigationGrid-v0 likewise
  assumes the camera keeps the landmark centred). The episode ends when the pan/tilt maps into
  the goal node or when the base refuses to drive into the landmark (the controller's
  "reached"). A move the veto predicts would lose the landmark is not executed; a landmark lost
  all the same is searched for (:func:`~sb3_mac.mac.search.search`), and the episode is
  truncated if the search fails.

Both give ``info["goal_distance"]``, the robot's analogue of the grid's Manhattan distance (the
fewest moves to the goal): the camera: the pixels outside the goal band over one step's image
shift; the navigation: the rotations to face the landmark plus the steps to the robot's
goal-entry distance (ground truth of the simulation). :func:`robot_error` counts the paper's wrong moves with
it: a step is wrong when it does not bring the robot closer to the goal (and does not end the
episode there).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import register, registry

from mac_envs import ROBOT_ENV_PLACEHOLDER, check_grid, default_max_episode_steps
from mac_envs.contract import N_ACTIONS, camera_budget_ticks
from mac_envs.grid_env import check_max_episode_steps
from mac_envs.platform import wrap_deg
from sb3_mac.experiments.simulators import (  # the camera test's robot and its distance, named here too
    CAMERA_TEST_DISTANCE_M,  # noqa: F401
    camera_test_robot,
    close_robot,
    load_robot_profile,
    make_robot,
)
from sb3_mac.mac.mappings import CameraMapping, NavigationMapping
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import BACKWARD, FORWARD, PAN_LEFT, PAN_RIGHT, TILT_DOWN, TILT_UP
from sb3_mac.mac.search import search
from sb3_mac.mac.tracking import ProportionalTracker
from sb3_mac.mac.units import act
from sb3_mac.mac.veto import LossPredictor

#: The start bearings (deg) of the robot envs' fixed start states (the paper's MAC-test orientations).
START_BEARINGS = (-90.0, -45.0, 0.0, 45.0, 90.0)
_UNDO = {TILT_UP: TILT_DOWN, TILT_DOWN: TILT_UP, PAN_LEFT: PAN_RIGHT, PAN_RIGHT: PAN_LEFT}


class _RobotGridEnv(gym.Env[np.ndarray, np.int64]):
    """What both robot envs share: the profile, the spaces, seeding, the start states and rendering."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}
    role: ClassVar[str] = ""

    def __init__(
        self,
        platform: Any = "peoplebot",
        grid: tuple[int, int] = (20, 20),
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.profile = load_robot_profile(platform)  # either simulator's; an unknown name lists the known ones
        self.grid = check_grid(grid)
        self.max_episode_steps = (
            self._default_max_steps() if max_episode_steps is None else check_max_episode_steps(max_episode_steps)
        )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.observation_space = spaces.Box(low=0.0, high=1.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.recognizer = LandmarkRecognizer.from_profile(self.profile)
        self.predictor = LossPredictor(self.profile)
        self.robot = None
        self._elapsed = 0

    def _default_max_steps(self) -> int:
        raise NotImplementedError

    @property
    def goal(self) -> tuple[int, int]:
        return self.mapping.goal

    def start_states(self) -> list[tuple[float, ...]]:
        """The fixed start states :func:`robot_error` evaluates over."""
        raise NotImplementedError

    def _check_action(self, action: Any) -> int:
        if self.robot is None:
            raise RuntimeError("call reset() before step()")
        value = int(np.asarray(action).reshape(-1)[0]) if np.size(action) == 1 else -1
        if not 0 <= value <= 3:
            raise ValueError(f"action must be one of 0, 1, 2, 3 ({self.role} actions), got {action!r}")
        return value

    #: What a start state is, for messages: ``(name, check)`` per value, ``check`` None for any finite number.
    start_fields: ClassVar[tuple[tuple[str, str], ...]] = ()

    def start_option(self, options: Any) -> tuple[float, ...] | None:
        """Check ``reset``'s ``options`` before anything changes, as the grid envs do: None, or a dict whose only
        key is ``"start"``: a start state (see the class docstring) or None for a random start.

        :raises ValueError: for anything else, naming the value and what was expected."""
        if options is None:
            return None
        if not isinstance(options, Mapping):
            raise ValueError(
                f"reset options must be a dict such as {{'start': {self._start_example()}}}, or None; "
                f"got {options!r} ({type(options).__name__})"
            )
        unknown = [key for key in options if key != "start"]
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {', '.join(map(repr, unknown))}; the accepted option is 'start' "
                f"({self._start_expected()}, or None for a random start)"
            )
        start = options.get("start")
        if start is None:
            return None
        expected = self._start_expected()
        try:
            values = tuple(start.tolist() if isinstance(start, np.ndarray) else start)
        except TypeError:
            raise ValueError(f"options['start'] must be {expected}, got {start!r}") from None
        if len(values) != len(self.start_fields):
            raise ValueError(
                f"options['start'] must be {expected}: {len(self.start_fields)} values, got {len(values)}: {start!r}"
            )
        for (name, rule), value in zip(self.start_fields, values, strict=True):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
                raise ValueError(f"options['start'] must be {expected}; its {name} is {value!r}, not a finite number")
            ok = {
                "": True,
                "bearing": -180.0 <= value <= 180.0,
                "positive": value > 0,
                "integer": float(value).is_integer(),
            }[rule]
            if not ok:
                raise ValueError(f"options['start'] must be {expected}; its {name} is {value!r}")
        return tuple(float(v) for v in values)

    def _start_expected(self) -> str:
        rules = {"": "", "bearing": " in [-180, 180]", "positive": " > 0", "integer": " (an integer)"}
        names = ", ".join(f"{name}{rules[rule]}" for name, rule in self.start_fields)
        return f"a start state ({names})"

    def _start_example(self) -> tuple[float, ...]:
        raise NotImplementedError

    def _seed_for_robot(self) -> int:
        return int(self.np_random.integers(2**31 - 1))

    def render(self):
        if self.robot is None:
            raise RuntimeError("call reset() before render()")
        return self.robot.read_image()

    def _replace_robot(self, robot: Any) -> None:
        """Make ``robot`` the env's, freeing the previous one (a MuJoCo robot's renderer)."""
        previous, self.robot = self.robot, robot
        if previous is not None and previous is not robot:
            close_robot(previous)

    def close(self) -> None:
        """Free the robot (a MuJoCo robot's renderer); a later ``reset`` makes a new one."""
        if self.robot is not None:
            close_robot(self.robot)
            self.robot = None
        super().close()


class RobotCameraEnv(_RobotGridEnv):
    """``RobotCamera-v0``: CameraGrid-v0 on a robot's rendered camera (see the module docstring).

    :param platform: a profile name or path of either simulator, or a loaded profile
        (:func:`~sb3_mac.experiments.simulators.load_robot_profile`).
    :param grid: the camera unit's grid.
    :param max_episode_steps: truncation limit; default the paper's 60 s at the profile's slew rate.
    :param render_mode: ``None`` or ``"rgb_array"`` (the camera frame).

    A start state is ``(bearing_deg, pan_offset_deg, tilt_steps)``: the landmark's bearing about the
    pan axis, the camera's pan off it and its tilt steps off it; random ones are drawn as in the
    camera test; ``reset(options={"start": ...})`` fixes one.
    """

    role = "camera"
    start_fields = (("bearing_deg", "bearing"), ("pan_offset_deg", ""), ("tilt_steps", "integer"))

    def _start_example(self) -> tuple[float, ...]:
        return (30.0, 10.0, -2)

    def __init__(self, platform: Any = "peoplebot", grid=(20, 20), max_episode_steps=None, render_mode=None):
        super().__init__(platform, grid, max_episode_steps, render_mode)
        self.mapping = CameraMapping.from_profile(self.profile, self.grid)
        self._detection: Detection | None = None

    def _default_max_steps(self) -> int:
        camera = self.profile.camera
        return camera_budget_ticks(camera.slew_deg_per_s, camera.pan_step_deg, camera.tilt_step_deg)

    def start_states(self) -> list[tuple[float, ...]]:
        hfov, steps = (
            self.profile.camera.hfov_deg,
            int(0.3 * self.profile.camera.vfov_deg / self.profile.camera.tilt_step_deg),
        )
        return [(b, sign * 0.3 * hfov, -sign * steps) for b in START_BEARINGS for sign in (-1.0, 1.0)]

    def goal_distance(self, detection: Detection) -> float:
        if not detection.visible:
            return math.inf
        left, top, right, bottom = self.mapping.goal_region_px()
        x, y = detection.x_px + 0.5, detection.y_px + 0.5
        sx, sy = self.predictor.camera_shift_px
        return max(left - x, x - right, 0.0) / sx + max(top - y, y - bottom, 0.0) / sy

    def _observe(self, landmark_lost: bool) -> tuple[np.ndarray, dict[str, Any]]:
        node = self.mapping.node(self._detection.x_px, self._detection.y_px)
        info = {
            "node": node,
            "landmark_lost": landmark_lost,
            "goal_distance": self.goal_distance(self._detection),
            "pixel_error": self._detection.pixel_error,
        }
        return self.mapping.observation(node), info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        start = self.start_option(options)  # checked before anything changes
        super().reset(seed=seed)
        for _ in range(20):
            robot_seed = self._seed_for_robot()
            if start is None:
                low, high = self.profile.camera.pan_range_deg
                bearing = float(self.np_random.uniform(max(low, -90.0), min(high, 90.0)))
                self._replace_robot(camera_test_robot(self.profile, bearing, robot_seed))
            else:
                bearing, pan_offset, tilt_steps = start
                self._replace_robot(camera_test_robot(self.profile, bearing, robot_seed, int(tilt_steps), pan_offset))
            self._detection = self.recognizer.detect(self.robot.read_image())
            node = self.mapping.node(self._detection.x_px, self._detection.y_px) if self._detection.visible else None
            if node is not None and (node != self.goal or start is not None):
                break
        else:
            raise RuntimeError(f"could not place the landmark in view off the goal node for start {start}")
        self._elapsed = 0
        return self._observe(False)

    def step(self, action: Any):
        action = self._check_action(action)
        lost = self.predictor.loses(self._detection, action, None, self.robot.read_pan_tilt()[1])[0]
        if not lost and self.robot.command_pan_tilt(action):
            detection = self.recognizer.detect(self.robot.read_image())
            if not detection.visible:  # lost all the same: undo the move
                lost = True
                self.robot.command_pan_tilt(_UNDO[action])
                detection = self.recognizer.detect(self.robot.read_image())
            if detection.visible:
                self._detection = detection
        self._elapsed += 1
        obs, info = self._observe(lost)
        terminated = info["node"] == self.goal
        truncated = not terminated and self._elapsed >= self.max_episode_steps
        return obs, float(terminated), terminated, truncated, info


class RobotNavigationEnv(_RobotGridEnv):
    """``RobotNavigation-v0``: NavigationGrid-v0 on a robot of either simulator (see the module docstring).

    :param platform: a profile name or path of either simulator, or a loaded profile
        (:func:`~sb3_mac.experiments.simulators.load_robot_profile`).
    :param grid: the navigation unit's grid.
    :param camera_grid: the camera mapping's grid, whose goal node counts as "centred".
    :param max_moves: the most base moves one step repeats its action for.
    :param move_cost: subtracted from the reward per base move: the robot's time, which the grid's one
        move per node does not need (0 gives the grid's reward, 1 at the goal only).
    :param max_episode_steps: truncation limit (steps, not moves); default the grid env's ``4 * (nx + ny)``.
    :param render_mode: ``None`` or ``"rgb_array"``.

    A start state is ``(bearing_deg, distance_m)``: the landmark's bearing and distance from the body
    centre (random: bearing in [-90, 90], distance in [0.8, 2.0] m); the camera starts centred on it.
    """

    role = "navigation"
    start_fields = (("bearing_deg", "bearing"), ("distance_m", "positive"))

    def _start_example(self) -> tuple[float, ...]:
        return (45.0, 1.5)

    def __init__(
        self,
        platform: Any = "peoplebot",
        grid=(21, 21),
        camera_grid=(20, 20),
        max_moves: int = 20,
        move_cost: float = 0.01,
        max_episode_steps=None,
        render_mode=None,
    ):
        super().__init__(platform, grid, max_episode_steps, render_mode)
        if max_moves < 1:
            raise ValueError(f"max_moves must be a positive number of base moves, got {max_moves}")
        self.max_moves = int(max_moves)
        if not 0.0 <= move_cost < 1.0:
            raise ValueError(f"move_cost must be in [0, 1) (the goal's reward is 1), got {move_cost}")
        self.move_cost = float(move_cost)
        self.mapping = NavigationMapping.from_profile(self.profile, self.grid)
        self.camera_mapping = CameraMapping.from_profile(self.profile, camera_grid)
        self.tracker = ProportionalTracker(self.profile, self.camera_mapping)
        self._detection: Detection | None = None

    def _default_max_steps(self) -> int:
        return default_max_episode_steps(self.grid)

    def start_states(self) -> list[tuple[float, ...]]:
        return [(b, d) for b in START_BEARINGS for d in (1.0, 1.5)]

    def goal_distance(self) -> float:
        """The moves an ideal robot still needs (ground truth): rotations to face the landmark plus
        steps to the goal-entry distance, ``|bearing| / rotate_step + (distance - goal entry) / step``. Backing
        away adds a step; the node distance would not show it, since backward moves the pan node to the centre
        (Table 2)."""
        x, y, heading = self.robot.pose
        lx, ly, _ = self.robot.world.landmark.footprint
        bearing = wrap_deg(math.degrees(math.atan2(ly - y, lx - x)) - heading)
        base = self.profile.base
        excess_cm = max(self.robot.distance_cm() - self._goal_entry_cm, 0.0)
        return abs(bearing) / base.rotate_step_deg + excess_cm / (100.0 * base.step_m)

    def _observe(self, landmark_lost: bool, contact: bool = False) -> tuple[np.ndarray, dict[str, Any]]:
        node = self.mapping.node(*self.robot.read_pan_tilt())
        info = {
            "node": node,
            "landmark_lost": landmark_lost,
            "contact": contact,
            "goal_distance": self.goal_distance(),
            "distance_cm": float(self.robot.distance_cm()),
        }
        return self.mapping.observation(node), info

    def _find(self) -> bool:
        """Centre the camera on the landmark, searching if it is out of view; whether it is in view."""
        self._detection, _ = self.tracker.centre(self.robot)
        if not self._detection.visible:
            result = search(self.robot, self.recognizer, 5000)
            if not result.found:
                return False
            self._detection, _ = self.tracker.centre(self.robot, result.detection)
        return self._detection.visible

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        start = self.start_option(options)  # checked before anything changes
        super().reset(seed=seed)
        if start is None:
            bearing, distance = float(self.np_random.uniform(-90, 90)), float(self.np_random.uniform(0.8, 2.0))
        else:
            bearing, distance = start
        low, high = self.profile.camera.pan_range_deg
        robot = make_robot(
            self.profile, bearing, distance, self._seed_for_robot(), pan_deg=float(np.clip(bearing, low, high))
        )
        self._replace_robot(robot)  # the previous episode's robot is closed
        self._goal_entry_cm = float(self.robot.goal_entry_distance_cm(self.mapping.goal_tilt_boundary_deg))
        if not self._find():
            raise RuntimeError(f"the landmark at bearing {bearing} deg, {distance} m, cannot be found")
        self._elapsed = 0
        return self._observe(False)

    def step(self, action: Any):
        action = self._check_action(action)
        start_node = self.mapping.node(*self.robot.read_pan_tilt())
        lost = contact = False
        found = True
        moves = 0
        while moves < self.max_moves:  # repeat the move until the node changes: one grid step
            lost = self.predictor.loses(self._detection, None, action, self.robot.read_pan_tilt()[1])[1]
            if lost:
                break
            moves += 1
            contact = not self.robot.command_base(action) and action == FORWARD
            found = self._find()
            if contact or not found or self.mapping.node(*self.robot.read_pan_tilt()) != start_node:
                break
        self._elapsed += 1
        obs, info = self._observe(lost or not found, contact)
        info["moves"] = moves
        centred = found and (
            self.camera_mapping.node(self._detection.x_px, self._detection.y_px) == self.camera_mapping.goal
        )
        terminated = found and (contact or (info["node"] == self.goal and centred))
        truncated = not terminated and (not found or self._elapsed >= self.max_episode_steps)
        return obs, float(terminated) - self.move_cost * moves, terminated, truncated, info


@dataclass(frozen=True)
class RobotErrorResult:
    """The paper's Error on a robot env, over its fixed start states.

    :param error: wrong moves per start state (per greedy episode).
    :param success_rate: the fraction of episodes that reached the goal.
    :param mean_steps: mean episode length.
    :param backward_fraction: the fraction of moves that were "backward" (navigation; 0 for the camera).
    :param mean_final_distance_cm: the robot's front to the landmark at the end (navigation; NaN for the camera).
    :param n_samples: the number of start states.
    """

    error: float
    success_rate: float
    mean_steps: float
    backward_fraction: float
    mean_final_distance_cm: float
    n_samples: int

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def robot_error(model: Any, env: _RobotGridEnv, seed: int = 0, starts=None) -> RobotErrorResult:
    """Run the greedy policy once from each of ``env.start_states()`` and count the paper's wrong moves.

    A move is wrong when ``info["goal_distance"]`` does not decrease and the episode does not end at
    the goal; a move the env did not execute (the veto) is therefore wrong too, as on the grid.

    :param model: anything with SB3's ``predict``.
    :param env: a :class:`RobotCameraEnv` or :class:`RobotNavigationEnv` (unwrapped, or wrapped: it is unwrapped).
    :param seed: the seed of the first episode (episode ``k`` uses ``seed + k``).
    :param starts: the start states; default ``env.start_states()``.
    """
    env = getattr(env, "unwrapped", env)
    if not isinstance(env, _RobotGridEnv):
        raise ValueError(f"robot_error needs a RobotCamera-v0 or RobotNavigation-v0 env, got {env!r}")
    wrong = moves = backward = reached = 0
    finals = []
    starts = env.start_states() if starts is None else list(starts)
    if not starts:
        raise ValueError("robot_error needs at least one start state")
    for k, start in enumerate(starts):
        obs, info = env.reset(seed=seed + k, options={"start": start})
        while True:
            action = act(model, obs)
            before = info["goal_distance"]
            obs, _, terminated, truncated, info = env.step(action)
            moves += 1
            backward += env.role == "navigation" and action == BACKWARD
            wrong += not terminated and not info["goal_distance"] < before - 1e-9
            if terminated or truncated:
                reached += bool(terminated)
                finals.append(info.get("distance_cm", math.nan))
                break
    return RobotErrorResult(
        error=wrong / len(starts),
        success_rate=reached / len(starts),
        mean_steps=moves / len(starts),
        backward_fraction=backward / moves,
        mean_final_distance_cm=float(np.mean(finals)),
        n_samples=len(starts),
    )


for _env_id, _entry_point in (
    ("RobotCamera-v0", f"{__name__}:RobotCameraEnv"),
    ("RobotNavigation-v0", f"{__name__}:RobotNavigationEnv"),
):
    if _env_id in registry and registry[_env_id].entry_point == ROBOT_ENV_PLACEHOLDER:
        del registry[_env_id]  # mac_envs' placeholder, which names this module's id
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point)
