"""The MAC controller (Fig. 5): recognition, search, the two mappings, the coupling and the two units.

It drives any :class:`~sb3_mac.mac.robot.Robot` with any two trained units that have SB3's
``predict`` (FosterAC, PPO, DQN, or a mix), reading the robot only through its four
operations and its profile.

One tick of :meth:`MACController.run`:

1. recognition finds the landmark's centre pixel; if it is not in view, the search unit
   looks for it (and the run ends ``"not_found"``/``"lost"`` if the search fails);
2. the camera mapping turns the pixel into the camera unit's node, the navigation mapping
   turns the landmark's direction into the navigation unit's node: the orientation at which
   the camera has the landmark centred, the one Table 2's simulator records. That is the
   head's pan/tilt while the camera keeps up, and, on an axis where the landmark is more than
   the camera's goal band from the image centre, the head's angle corrected by the landmark's
   pixel offset (a camera slewing a step per tick lags a turning base; uncorrected, a unit
   keeps turning past the landmark). The unit's node changes with hysteresis
   (``navigation_hysteresis`` node widths past a node's edge), so that it does not flip back
   and forth while the direction hovers at a node's edge;
3. the run ends ``"reached"`` when the landmark's direction is in the navigation unit's goal
   node (straight ahead at the lowest tilt; no hysteresis here, so the robot's goal-entry distance
   is that node's edge), or when the base refuses to drive forward into the landmark (its front is at
   the landmark);
4. the camera unit acts, unless its node is the goal: it has no "stay" action, so the
   controller holds the camera there, as the paper's camera unit stops at its goal;
5. the navigation unit acts: every tick (``coupling="concurrent"``, the paper's option i) or
   only while the landmark is within ``threshold_nodes`` camera nodes of the goal node
   (``"threshold"``, option ii);
6. the lost-landmark veto: an action that the recognition's prediction says would move the
   landmark out of the image is not executed (counted in the record).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from mac_envs.contract import DRIVE_MAX_TICKS
from sb3_mac.mac.mappings import CameraMapping, NavigationMapping
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import FORWARD, check_robot
from sb3_mac.mac.search import SEARCH_TICKS, failed_search_status, search, search_budget
from sb3_mac.mac.units import act, check_unit, unit_grid
from sb3_mac.mac.veto import LossPredictor

COUPLINGS = ("concurrent", "threshold")
#: Consecutive refused camera actions after which align_camera gives up (the unit keeps
#: asking for a move past the pan/tilt range: the landmark cannot be centred).
STUCK_TICKS = 20
#: The navigation node's hysteresis, in node widths: the unit's node stays while the landmark's direction is
#: within this much past its edges. Translating moves the direction only a little per tick (parallax), so
#: without it a unit that resolves Table 2's tie of "backward" with the rotation by backing away can flip a
#: node back and forth at a column edge (forward pushes the landmark off-centre, backward brings it back) for
#: hundreds of ticks. Measured on the full MAC test with the five gamma-0.9 33x25 units of the reproduction,
#: five orientations, camera 10x10: median ticks 485 -> 309 on the minibot and 532 -> 418 on the PeopleBot,
#: the most 3,000 (the limit; 24/25 within 2 cm of the goal-entry distance) -> 532 and 2,614 -> 743 (25/25 on both). On
#: coarse grids a node is wide and the margin costs a little: camera 5x5 x navigation 9x7, median ticks
#: 243 -> 276 (Aibo) and 284 -> 328 (minibot), every run within 2 cm either way.
NAVIGATION_HYSTERESIS = 0.3
#: The tick limit of a run when none is given: 300 s of a 10 Hz robot (the PeopleBot's and the minibot's loop).
DEFAULT_MAX_STEPS = DRIVE_MAX_TICKS


@dataclass
class Trajectory:
    """Per tick: the robot's pose (None without ground truth), pan/tilt, the landmark pixel
    (NaN when not in view), the camera and base actions executed (None: none, or vetoed), and
    the phase (``"search"`` or ``"track"``)."""

    poses: list[tuple[float, float, float] | None] = field(default_factory=list)
    pan_tilt: list[tuple[float, float]] = field(default_factory=list)
    pixels: list[tuple[float, float]] = field(default_factory=list)
    camera_actions: list[int | None] = field(default_factory=list)
    base_actions: list[int | None] = field(default_factory=list)
    phases: list[str] = field(default_factory=list)

    def append(self, robot, detection: Detection, camera_action, base_action, phase: str) -> None:
        pose = getattr(robot, "pose", None)
        self.poses.append(None if pose is None else tuple(float(v) for v in pose))
        self.pan_tilt.append(tuple(float(v) for v in robot.read_pan_tilt()))
        self.pixels.append((detection.x_px, detection.y_px))
        self.camera_actions.append(camera_action)
        self.base_actions.append(base_action)
        self.phases.append(phase)

    def __len__(self) -> int:
        return len(self.pan_tilt)


@dataclass
class MACRecord:
    """The outcome of :meth:`MACController.run`.

    :param status: ``"reached"``, ``"not_found"`` (never seen), ``"lost"`` (lost and not
        found again by the search) or ``"step_limit"``.
    :param ticks: ticks used (search ticks included).
    :param final_distance_cm: the robot's front to the landmark at the end (NaN without ground truth).
    :param goal_entry_cm: the robot's goal-entry distance for this navigation grid: the front-to-landmark
        distance at which the centred landmark first maps into the goal node (NaN without ground truth).
    :param trajectory: the :class:`Trajectory`.
    :param camera_vetoes: camera actions not executed by the lost-landmark veto.
    :param base_vetoes: base actions not executed by the veto.
    :param lost_events: times the landmark left the image while tracking.
    :param search_ticks: ticks spent searching.
    :param contact: whether the run ended with the base refusing to drive into the landmark.
    :param final_pixel_error: the landmark's distance from the image centre at the end, px.
    """

    status: str
    ticks: int
    final_distance_cm: float
    goal_entry_cm: float
    trajectory: Trajectory
    camera_vetoes: int = 0
    base_vetoes: int = 0
    lost_events: int = 0
    search_ticks: int = 0
    contact: bool = False
    final_pixel_error: float = math.nan

    @property
    def vetoes(self) -> int:
        return self.camera_vetoes + self.base_vetoes

    @property
    def excess_cm(self) -> float:
        """The final distance minus the goal-entry distance: ``final_distance_cm - goal_entry_cm``."""
        return self.final_distance_cm - self.goal_entry_cm


@dataclass
class AlignRecord:
    """The outcome of :meth:`MACController.align_camera`.

    :param status: ``"aligned"`` (the landmark in the camera unit's goal node), ``"at_limit"``
        (the unit kept asking for a move past the pan/tilt range: it cannot be centred),
        ``"not_found"``, ``"lost"`` or ``"step_limit"``.
    :param pixel_error: the landmark centre's pixel distance to the image centre at the end
        (the paper's "Dist"); NaN if not in view.
    :param ticks: camera actions commanded (refused ones included).
    :param vetoes: camera actions not executed by the lost-landmark veto.
    :param trajectory: the :class:`Trajectory`.
    """

    status: str
    pixel_error: float
    ticks: int
    vetoes: int
    trajectory: Trajectory

    @property
    def success(self) -> bool:
        return self.status == "aligned"


class MACController:
    """The Modular Actor-Critic controller (see the module docstring).

    :param camera_model: the camera unit: any model with SB3's ``predict``, trained on CameraGrid-v0.
    :param navigation_model: the navigation unit, trained on NavigationGrid-v0.
    :param coupling: ``"concurrent"`` (both units act every tick) or ``"threshold"`` (the
        navigation unit acts only while the landmark is within ``threshold_nodes`` of the goal node).
    :param camera_grid: the camera unit's grid, for a unit that keeps no record of it; default read from the unit
        (see :func:`unit_grid`). A unit's records (``mac_grid``, FosterAC's ``env_grid``) are checked: a grid
        passed here that disagrees with them is refused, naming both.
    :param navigation_grid: the navigation unit's grid, likewise.

    A unit that records its role (``mac_role``) must record the role it is given: swapped units are refused.
    :param threshold_nodes: the threshold of ``"threshold"`` coupling, in camera nodes (Chebyshev).
    :param search_ticks: the most ticks one search may spend (default: the whole search plan).
    :param default_max_steps: the tick limit when ``run``/``align_camera`` get none.
    :param navigation_deterministic: how the navigation unit picks its move each tick: ``True``, greedy
        (``predict(deterministic=True)``); ``False``, drawn from the unit's own policy
        (``predict(deterministic=False)``: for FosterAC the paper's action selection, Eq. 6 and the roulette
        wheel of Table 1, the only one the paper describes). A greedy unit repeats its move at a node for as
        long as the node lasts; in Table 2 "backward" ties with a rotation at every off-centre node, so a
        grid-trained greedy unit may back away for as long as the robot's bearing takes to change node. Drawn
        moves mix the tied actions. The camera unit is always greedy. Draws use the unit's random generator
        (torch's, for FosterAC and PPO): seed it for a reproducible run.
    :param navigation_hysteresis: how far past its edges (in node widths, ``0 <= h < 1``) the landmark's
        direction may go before the navigation unit's node changes (see :data:`NAVIGATION_HYSTERESIS`);
        0: none.
    """

    def __init__(
        self,
        camera_model: Any,
        navigation_model: Any,
        coupling: str = "concurrent",
        camera_grid: tuple[int, int] | None = None,
        navigation_grid: tuple[int, int] | None = None,
        threshold_nodes: int = 1,
        search_ticks: int = SEARCH_TICKS,
        default_max_steps: int = DEFAULT_MAX_STEPS,
        navigation_deterministic: bool = True,
        navigation_hysteresis: float = NAVIGATION_HYSTERESIS,
    ) -> None:
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling must be one of {COUPLINGS}, got {coupling!r}")
        check_unit(camera_model, "camera")
        check_unit(navigation_model, "navigation")
        if threshold_nodes < 0:
            raise ValueError(f"threshold_nodes must be >= 0, got {threshold_nodes}")
        for name, value in (("search_ticks", search_ticks), ("default_max_steps", default_max_steps)):
            if value < 1:
                raise ValueError(f"{name} must be a positive number of ticks, got {value}")
        self.camera_model = camera_model
        self.navigation_model = navigation_model
        self.coupling = coupling
        self.camera_grid = unit_grid(camera_model, "camera", camera_grid)
        self.navigation_grid = unit_grid(navigation_model, "navigation", navigation_grid)
        self.threshold_nodes = int(threshold_nodes)
        self.search_ticks = int(search_ticks)
        self.default_max_steps = int(default_max_steps)
        if not isinstance(navigation_deterministic, bool):
            raise ValueError(f"navigation_deterministic must be True or False, got {navigation_deterministic!r}")
        self.navigation_deterministic = navigation_deterministic
        if isinstance(navigation_hysteresis, bool) or not (
            isinstance(navigation_hysteresis, (int, float)) and 0 <= navigation_hysteresis < 1
        ):
            raise ValueError(
                f"navigation_hysteresis must be a number of node widths in [0, 1), got {navigation_hysteresis!r}"
            )
        self.navigation_hysteresis = float(navigation_hysteresis)

    # ----------------------------------------------------------------- helpers
    def _limit(self, max_steps: int | None) -> int:
        limit = self.default_max_steps if max_steps is None else int(max_steps)
        if limit < 1:
            raise ValueError(f"max_steps must be a positive number of ticks, got {max_steps}")
        return limit

    def mappings(self, profile) -> tuple[CameraMapping, NavigationMapping]:
        """The two mappings for a robot's profile (the only platform-specific things read)."""
        return CameraMapping.from_profile(profile, self.camera_grid), NavigationMapping.from_profile(
            profile, self.navigation_grid
        )

    def goal_entry_cm(self, robot) -> float:
        """The robot's goal-entry distance for the navigation unit's grid: the front-to-landmark distance at
        which the centred landmark first maps into the goal node (NaN if the robot cannot tell it:
        no :meth:`~mac_envs.platform.GroundTruth.goal_entry_distance_cm`)."""
        goal_entry = getattr(robot, "goal_entry_distance_cm", None)
        if goal_entry is None:
            return math.nan
        return float(goal_entry(self.mappings(robot.platform)[1].goal_tilt_boundary_deg))

    @staticmethod
    def _greedy(unit: Any, mapping, deterministic: bool = True) -> Any:
        """The unit's action per node: greedy, asked once per node (a run's units do not change), or drawn
        from the unit's policy every tick (``deterministic=False``)."""
        if not deterministic:
            return lambda node: act(unit, mapping.observation(node), deterministic=False)
        memo: dict[tuple[int, int], int] = {}

        def action(node: tuple[int, int]) -> int:
            if node not in memo:
                memo[node] = act(unit, mapping.observation(node))
            return memo[node]

        return action

    @staticmethod
    def _camera_action(camera_policy, mapping: CameraMapping, detection: Detection) -> int | None:
        node = mapping.node(detection.x_px, detection.y_px)
        if node == mapping.goal:
            return None  # no "stay" action: hold the camera at its goal
        return camera_policy(node)

    @staticmethod
    def _landmark_direction(
        camera_map: CameraMapping, navigation_map: NavigationMapping, pan: float, tilt: float, detection: Detection
    ) -> tuple[float, float]:
        """The landmark's direction ``(pan, tilt)`` for the navigation unit: the orientation at which the camera
        has the landmark centred (Table 2's).

        That is the head's own angles while the camera keeps up with the landmark. On an axis where the landmark
        is farther from the image centre than the camera's goal band is wide (1.5 steps' image shift: more than
        the head takes back in a tick), the head lags (a turning base outruns a head slewing one step per tick),
        and that axis's angle is corrected by the landmark's pixel offset
        (:meth:`NavigationMapping.landmark_angles`). Near the centre the head's angles are used as they are: they
        change only when the camera moves, so the node does not flicker with each tick's pixel noise and
        parallax at a cell edge.
        """
        (width, height), (band_x, band_y) = camera_map.image_size, camera_map.goal_band_px
        lag_x = abs(detection.x_px + 0.5 - width / 2) > band_x
        lag_y = abs(detection.y_px + 0.5 - height / 2) > band_y
        if lag_x or lag_y:
            landmark_pan, landmark_tilt = navigation_map.landmark_angles(pan, tilt, detection.x_px, detection.y_px)
            pan, tilt = (landmark_pan if lag_x else pan), (landmark_tilt if lag_y else tilt)
        return pan, tilt

    # --------------------------------------------------------------- the tests
    def align_camera(self, robot, max_steps: int | None = None) -> AlignRecord:
        """The camera test alone (Tables 5-11): centre the landmark with the camera unit; never moves the base.

        :param robot: a :class:`~sb3_mac.mac.robot.Robot`, with the landmark in view (else ``"not_found"``).
        :param max_steps: the tick budget (the script derives it from the profile's slew rate: 60 s).
        """
        check_robot(robot)
        limit = self._limit(max_steps)
        camera_map, _ = self.mappings(robot.platform)
        camera_policy = self._greedy(self.camera_model, camera_map)
        recognizer = LandmarkRecognizer.from_profile(robot.platform)
        predictor = LossPredictor(robot.platform)
        trajectory = Trajectory()
        detection = recognizer.detect(robot.read_image())
        ticks = vetoes = refused_in_a_row = 0
        status = "step_limit"
        if not detection.visible:
            status = "not_found"
        while detection.visible:
            action = self._camera_action(camera_policy, camera_map, detection)
            if action is None:
                status = "aligned"
                break
            if ticks >= limit:
                break
            if predictor.loses(detection, action, None, robot.read_pan_tilt()[1])[0]:
                vetoes += 1
                executed, done = False, None
            else:
                executed, done = bool(robot.command_pan_tilt(action)), action
            ticks += 1
            refused_in_a_row = 0 if executed else refused_in_a_row + 1
            trajectory.append(robot, detection, done if executed else None, None, "track")
            if refused_in_a_row >= STUCK_TICKS:
                status = "at_limit"
                break
            detection = recognizer.detect(robot.read_image())
            if not detection.visible:
                status = "lost"
        trajectory.append(robot, detection, None, None, "track")
        return AlignRecord(status, detection.pixel_error, ticks, vetoes, trajectory)

    def run(self, robot, max_steps: int | None = None) -> MACRecord:
        """Approach the landmark (the full MAC test, Tables 12-14).

        :param robot: a :class:`~sb3_mac.mac.robot.Robot`.
        :param max_steps: the tick limit (search ticks count); default ``default_max_steps``.
        :return: a :class:`MACRecord`.
        """
        check_robot(robot)
        limit = self._limit(max_steps)
        camera_map, navigation_map = self.mappings(robot.platform)
        camera_policy = self._greedy(self.camera_model, camera_map)
        navigation_policy = self._greedy(self.navigation_model, navigation_map, self.navigation_deterministic)
        recognizer = LandmarkRecognizer.from_profile(robot.platform)
        predictor = LossPredictor(robot.platform)
        record = MACRecord("step_limit", 0, math.nan, self.goal_entry_cm(robot), Trajectory())
        trajectory = record.trajectory

        def on_search_tick(kind: str, action: int, executed: bool, detection: Detection) -> None:
            trajectory.append(
                robot,
                detection,
                action if kind == "camera" and executed else None,
                action if kind == "base" and executed else None,
                "search",
            )

        detection = recognizer.detect(robot.read_image())
        seen = False
        navigation_node = None  # the unit's node of the last tick (its hysteresis)
        while True:
            if not detection.visible:
                ticks_left = limit - record.ticks
                result = search(robot, recognizer, search_budget(ticks_left, self.search_ticks), on_search_tick)
                record.ticks += result.ticks
                record.search_ticks += result.ticks
                detection = result.detection
                if not result.found:
                    record.status = failed_search_status(result, seen, ticks_left, self.search_ticks)
                    break
            seen = True
            pan, tilt = robot.read_pan_tilt()
            camera_node = camera_map.node(detection.x_px, detection.y_px)
            direction = self._landmark_direction(camera_map, navigation_map, pan, tilt, detection)
            navigation_node = navigation_map.sticky_node(*direction, navigation_node, self.navigation_hysteresis)
            if navigation_node == navigation_map.goal:  # no hysteresis into the goal node
                record.status = "reached"
                break
            if record.ticks >= limit:
                break
            camera_action = self._camera_action(camera_policy, camera_map, detection)
            base_action = None
            near = max(abs(camera_node[0] - camera_map.goal[0]), abs(camera_node[1] - camera_map.goal[1]))
            if self.coupling == "concurrent" or near <= self.threshold_nodes:
                base_action = navigation_policy(navigation_node)
            camera_vetoed, base_vetoed = predictor.loses(detection, camera_action, base_action, tilt)
            executed_camera = executed_base = None
            if camera_action is not None:
                if camera_vetoed:
                    record.camera_vetoes += 1
                elif robot.command_pan_tilt(camera_action):
                    executed_camera = camera_action
            contact = False
            if base_action is not None:
                if base_vetoed:
                    record.base_vetoes += 1
                elif robot.command_base(base_action):
                    executed_base = base_action
                else:
                    contact = base_action == FORWARD
            record.ticks += 1
            trajectory.append(robot, detection, executed_camera, executed_base, "track")
            if contact:
                record.status, record.contact = "reached", True
                break
            detection = recognizer.detect(robot.read_image())
            if not detection.visible:
                record.lost_events += 1
        trajectory.append(robot, detection, None, None, "track")
        record.final_pixel_error = detection.pixel_error
        distance = getattr(robot, "distance_cm", None)
        record.final_distance_cm = math.nan if distance is None else float(distance())
        return record
