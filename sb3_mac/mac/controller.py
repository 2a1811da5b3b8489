"""The MAC controller (Fig. 5): recognition, search, the two mappings, the coupling and the two units.

It drives any :class:`~sb3_mac.mac.robot.Robot` with any two trained units that have SB3's
``predict`` (FosterAC, PPO, DQN, or a mix), reading the robot only through its four
operations and its profile.

One tick of :meth:`MACController.run`:

1. recognition finds the landmark's centre pixel; if it is not in view, the search unit
   looks for it (and the run ends ``"not_found"``/``"lost"`` if the search fails);
2. the camera mapping turns the pixel into the camera unit's node, the navigation mapping
   turns the landmark's direction into the navigation unit's node: the orientation at which
   the camera has the landmark centred, the one Table 2's simulator records, read as the head's
   pan/tilt (the paper's). With ``head_lag_correction`` (ours), on an axis where the landmark is more
   than :data:`~sb3_mac.mac.mappings.GOAL_BAND_STEPS` steps' image shift from the image centre, the
   head's angle is corrected by the landmark's pixel offset (a camera slewing a step per tick lags a
   turning base; uncorrected, a unit keeps turning past the landmark); with ``pixel_direction`` (ours), the tilt
   everywhere, so that it is continuous rather than the head's whole steps. With ``hysteresis``
   (ours), the unit's node changes only :data:`NAVIGATION_HYSTERESIS` node widths past a node's edge, so that it does
   not flip back and forth while the direction hovers at a node's edge; not in the goal's row, where a
   landmark drifting out of the goal column is turned to at once
   (:meth:`~sb3_mac.mac.mappings.NavigationMapping.sticky_node`);
3. the run ends ``"reached"`` when the landmark's direction is in the navigation unit's goal
   node (straight ahead at the lowest tilt; no hysteresis here, so the robot's goal-entry distance
   is that node's edge), with ``goal_step_rounding`` (ours) also one forward step before it where that step
   would overshoot the node's edge by more than the landmark is short of it, or ``"contact"`` when the
   base refuses to drive forward into the landmark (its front is at the landmark): a run of its own, which
   reaches the goal only where the goal-entry distance is itself contact;
4. the camera unit acts, unless its node is the goal: it has no "stay" action, so the
   controller holds the camera there, as the paper's camera unit stops at its goal;
5. the navigation unit acts: every tick (``coupling="concurrent"``, the paper's option i) or
   only while the landmark is within ``threshold_nodes`` camera nodes of the goal node
   (``"threshold"``, option ii); with ``base_waits_for_camera`` (ours), only once the camera has caught up
   with the landmark (in its goal node, or its last action refused or vetoed);
6. with ``veto`` (ours), an action that the recognition's prediction says would move the landmark out of
   the image is not executed (counted in the record); with ``circle_fit`` (ours), recognition centres a landmark
   cut off by the image's edge by a fitted circle (:class:`~sb3_mac.mac.recognition.LandmarkRecognizer`).

Which of our additions are on is a :class:`~sb3_mac.mac.options.ControllerOptions` (default
:data:`~sb3_mac.mac.options.PAPER`: none, both units' moves drawn by Eq. 6, the paper's cuts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from mac_envs.contract import DRIVE_MAX_TICKS
from sb3_mac.mac.mappings import CameraMapping, NavigationMapping, goal_band_px
from sb3_mac.mac.options import PAPER, ControllerOptions
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import FORWARD, check_robot
from sb3_mac.mac.search import SEARCH_TICKS, failed_search_status, search, search_budget
from sb3_mac.mac.units import act, check_unit, unit_grid
from sb3_mac.mac.veto import LossPredictor

COUPLINGS = ("concurrent", "threshold")
#: Consecutive refused camera actions after which align_camera gives up (the unit keeps
#: asking for a move past the pan/tilt range: the landmark cannot be centred).
STUCK_TICKS = 20
#: The navigation node's hysteresis where it is on (``ControllerOptions.hysteresis``), in node widths: the unit's
#: node stays while the landmark's direction is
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

    :param status: ``"reached"`` (the landmark's direction in the goal node), ``"contact"`` (the base
        refused to drive forward into the landmark), ``"not_found"`` (never seen), ``"lost"`` (lost and not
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
    :param contact: whether the run ended with the base refusing to drive into the landmark (status
        ``"contact"``).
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
    :param options: which of our additions are on (:class:`~sb3_mac.mac.options.ControllerOptions`); default
        :data:`~sb3_mac.mac.options.PAPER`, the paper's protocol. A unit's moves are drawn from its own policy
        (``predict(deterministic=False)``: for FosterAC the paper's action selection, Eq. 6 and the roulette
        wheel of Table 1) unless the options make it greedy. Draws use the unit's random generator (torch's,
        for FosterAC and PPO): seed it for a reproducible run.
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
        options: ControllerOptions = PAPER,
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
        if not isinstance(options, ControllerOptions):
            raise ValueError(f"options must be a sb3_mac.mac.options.ControllerOptions, got {options!r}")
        self.camera_model = camera_model
        self.navigation_model = navigation_model
        self.coupling = coupling
        self.camera_grid = unit_grid(camera_model, "camera", camera_grid)
        self.navigation_grid = unit_grid(navigation_model, "navigation", navigation_grid)
        self.threshold_nodes = int(threshold_nodes)
        self.search_ticks = int(search_ticks)
        self.default_max_steps = int(default_max_steps)
        self.options = options
        self.navigation_hysteresis = NAVIGATION_HYSTERESIS if options.hysteresis else 0.0

    # ----------------------------------------------------------------- helpers
    def _limit(self, max_steps: int | None) -> int:
        limit = self.default_max_steps if max_steps is None else int(max_steps)
        if limit < 1:
            raise ValueError(f"max_steps must be a positive number of ticks, got {max_steps}")
        return limit

    def mappings(self, profile) -> tuple[CameraMapping, NavigationMapping]:
        """The two mappings for a robot's profile (the only platform-specific things read), with the options'
        goal band and tilt cut."""
        return (
            CameraMapping.from_profile(profile, self.camera_grid, goal_band=self.options.goal_band),
            NavigationMapping.from_profile(profile, self.navigation_grid, tilt_cut=self.options.tilt_cut),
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
    def _policy(unit: Any, mapping, greedy: bool) -> Any:
        """The unit's action per node: greedy, asked once per node (a run's units do not change), or drawn
        from the unit's policy every tick (``greedy=False``: Eq. 6 for FosterAC)."""
        if not greedy:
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

    def _landmark_direction(
        self, profile, navigation_map: NavigationMapping, pan: float, tilt: float, detection: Detection
    ) -> tuple[float, float]:
        """The landmark's direction ``(pan, tilt)`` for the navigation unit: the orientation at which the camera
        has the landmark centred (Table 2's).

        That is the head's own angles (the paper's reading). With ``head_lag_correction``, on an axis where the
        landmark is farther from the image centre than :data:`~sb3_mac.mac.mappings.GOAL_BAND_STEPS` steps' image
        shift (more than the head takes back in a tick), the head lags (a turning base outruns a head slewing one
        step per tick), and that axis's angle is corrected by the landmark's pixel offset
        (:meth:`NavigationMapping.landmark_angles`); nearer the centre the head's angles are used as they are.
        With ``pixel_direction``, the tilt is corrected everywhere, inside the band too: it is then continuous,
        not the head's whole steps, so a goal row narrower than a tilt step is not stepped over. The pan keeps the
        head's steps inside the band: near the landmark one rotation of the base turns its direction by more than a
        fine grid's column (the camera sits ahead of the axis the base turns about), and a continuous pan would
        turn the robot back and forth across the goal column.
        """
        lag_x = lag_y = False
        if self.options.head_lag_correction:
            (width, height), (band_x, band_y) = profile.camera.image_size, goal_band_px(profile)
            lag_x = abs(detection.x_px + 0.5 - width / 2) > band_x
            lag_y = abs(detection.y_px + 0.5 - height / 2) > band_y
        correct_tilt = lag_y or self.options.pixel_direction
        if lag_x or correct_tilt:
            landmark_pan, landmark_tilt = navigation_map.landmark_angles(pan, tilt, detection.x_px, detection.y_px)
            pan, tilt = (landmark_pan if lag_x else pan), (landmark_tilt if correct_tilt else tilt)
        return pan, tilt

    @staticmethod
    def _rounds_into_goal(navigation_map: NavigationMapping, profile, direction, node) -> bool:
        """Whether one forward step would carry the landmark's direction farther past the goal row's edge than it
        is now short of it (``goal_step_rounding``), by the veto's floor model (a landmark on the floor seen from
        the camera's height); only at the goal column's node one row above the goal row.

        Ties go to stopping: the step is taken only where it is nearer by more than one pixel of tilt's worth of
        floor distance at this depression (the estimate's resolution). Stopping short costs at most that much
        excess; a step too far can end in contact where the goal row is shallow, and the floor model's own error
        lies on the side of stepping (it reads a landmark whose centre is above the floor as farther than it is).
        """
        if node != (navigation_map.goal[0], navigation_map.goal[1] - 1):
            return False
        depression, edge = -direction[1], -navigation_map.goal_tilt_boundary_deg
        if not 0 < depression < edge:
            return False
        camera = profile.camera
        height, step = float(camera.height_m), float(profile.base.step_m)
        short_m = height / math.tan(math.radians(depression)) - height / math.tan(math.radians(edge))
        pixel_m = height / math.sin(math.radians(depression)) ** 2 * math.atan(1.0 / camera.focal_px[1])
        return short_m < step / 2 + pixel_m

    # --------------------------------------------------------------- the tests
    def align_camera(self, robot, max_steps: int | None = None) -> AlignRecord:
        """The camera test alone (Tables 5-11): centre the landmark with the camera unit; never moves the base.

        :param robot: a :class:`~sb3_mac.mac.robot.Robot`, with the landmark in view (else ``"not_found"``).
        :param max_steps: the tick budget (the script derives it from the profile's slew rate: 60 s).
        """
        check_robot(robot)
        limit = self._limit(max_steps)
        camera_map, _ = self.mappings(robot.platform)
        camera_policy = self._policy(self.camera_model, camera_map, self.options.camera_greedy)
        recognizer = LandmarkRecognizer.from_profile(robot.platform, circle_fit=self.options.circle_fit)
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
            if self.options.veto and predictor.loses(detection, action, None, robot.read_pan_tilt()[1])[0]:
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
        camera_policy = self._policy(self.camera_model, camera_map, self.options.camera_greedy)
        navigation_policy = self._policy(self.navigation_model, navigation_map, self.options.navigation_greedy)
        recognizer = LandmarkRecognizer.from_profile(robot.platform, circle_fit=self.options.circle_fit)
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
        camera_stuck = False  # the camera's last action was refused or vetoed (base_waits_for_camera)
        options = self.options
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
            direction = self._landmark_direction(robot.platform, navigation_map, pan, tilt, detection)
            navigation_node = navigation_map.sticky_node(*direction, navigation_node, self.navigation_hysteresis)
            if navigation_node == navigation_map.goal:  # no hysteresis into the goal node
                record.status = "reached"
                break
            camera_action = self._camera_action(camera_policy, camera_map, detection)
            caught_up = camera_action is None or camera_stuck
            if (
                options.goal_step_rounding
                and caught_up
                and self._rounds_into_goal(navigation_map, robot.platform, direction, navigation_node)
            ):
                record.status = "reached"
                break
            if record.ticks >= limit:
                break
            base_action = None
            near = max(abs(camera_node[0] - camera_map.goal[0]), abs(camera_node[1] - camera_map.goal[1]))
            if (self.coupling == "concurrent" or near <= self.threshold_nodes) and (
                caught_up or not options.base_waits_for_camera
            ):
                base_action = navigation_policy(navigation_node)
            camera_vetoed, base_vetoed = (
                predictor.loses(detection, camera_action, base_action, tilt) if options.veto else (False, False)
            )
            executed_camera = executed_base = None
            camera_stuck = False
            if camera_action is not None:
                if camera_vetoed:
                    record.camera_vetoes += 1
                    camera_stuck = True
                elif robot.command_pan_tilt(camera_action):
                    executed_camera = camera_action
                else:
                    camera_stuck = True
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
                record.status, record.contact = "contact", True
                break
            detection = recognizer.detect(robot.read_image())
            if not detection.visible:
                record.lost_events += 1
        trajectory.append(robot, detection, None, None, "track")
        record.final_pixel_error = detection.pixel_error
        distance = getattr(robot, "distance_cm", None)
        record.final_distance_cm = math.nan if distance is None else float(distance())
        return record
