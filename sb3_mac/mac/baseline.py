"""The hand-coded, robot-specific baseline the paper argues against: no learning, tuned per robot.

Each tick it (1) centres the landmark with a proportional pan/tilt tracker, commanding at most
as many camera steps as the head slews in one tick (``slew_deg_per_s * tick_s / step``), and
(2) drives the base by the landmark's bearing (the head's pan): rotate towards it while
``|pan|`` exceeds ``turn_tolerance_deg``, else drive forward. It stops at contact (the base
refuses to drive into the landmark) or when the camera cannot tilt further down with the
landmark centred and ahead. The gains are the robot's own (its profile's slew rate, tick and
rotation step): the point of the baseline is that it is tuned per platform, unlike the MAC.
It returns the controller's :class:`~sb3_mac.mac.controller.MACRecord`, so it goes in the same
tables; its goal-entry distance is the robot's goal-entry distance at its lowest tilt.
"""

from __future__ import annotations

import math

from mac_envs.contract import DRIVE_MAX_TICKS
from sb3_mac.mac.controller import MACRecord, Trajectory
from sb3_mac.mac.mappings import CameraMapping
from sb3_mac.mac.robot import FORWARD, ROTATE_LEFT, ROTATE_RIGHT, check_robot
from sb3_mac.mac.search import failed_search_status, search, search_budget
from sb3_mac.mac.tracking import ProportionalTracker


class HandCodedController:
    """A proportional tracker and a bearing-driven base controller (see the module docstring).

    :param profile: the robot's profile (the tuning).
    :param turn_tolerance_deg: the pan beyond which the base turns; default 1.5 rotation steps.
    """

    def __init__(self, profile, turn_tolerance_deg: float | None = None) -> None:
        camera, base = profile.camera, profile.base
        self.profile = profile
        steps_per_tick = camera.slew_deg_per_s * base.tick_s / max(camera.pan_step_deg, camera.tilt_step_deg)
        self.mapping = CameraMapping.from_profile(profile, (5, 5), goal_band=True)  # only its goal band (centred)
        self.tracker = ProportionalTracker(profile, self.mapping, max_rounds=1)
        self.max_camera_steps = max(1, int(steps_per_tick))
        self.turn_tolerance_deg = 1.5 * base.rotate_step_deg if turn_tolerance_deg is None else turn_tolerance_deg

    def run(self, robot, max_steps: int = DRIVE_MAX_TICKS) -> MACRecord:
        check_robot(robot)
        goal_entry = getattr(robot, "goal_entry_distance_cm", None)
        low_tilt = self.profile.camera.tilt_range_deg[0]
        record = MACRecord(
            "step_limit", 0, math.nan, math.nan if goal_entry is None else goal_entry(low_tilt), Trajectory()
        )
        recognizer = self.tracker.recognizer
        detection = recognizer.detect(robot.read_image())
        seen = False
        while record.ticks < max_steps:
            if not detection.visible:
                ticks_left = max_steps - record.ticks
                result = search(robot, recognizer, search_budget(ticks_left))
                record.ticks += result.ticks
                record.search_ticks += result.ticks
                detection = result.detection
                if not result.found:
                    record.status = failed_search_status(result, seen, ticks_left)
                    break
            seen = True
            pan_steps, tilt_steps = self.tracker.steps(detection)
            scale = min(1.0, self.max_camera_steps / max(abs(pan_steps) + abs(tilt_steps), 1))
            self.tracker.command(robot, round(pan_steps * scale), round(tilt_steps * scale))
            pan, tilt = robot.read_pan_tilt()
            centred = self.mapping.node(detection.x_px, detection.y_px) == self.mapping.goal
            if centred and abs(pan) <= self.turn_tolerance_deg and tilt <= low_tilt + self.profile.camera.tilt_step_deg:
                record.status = "reached"
                break
            if abs(pan) > self.turn_tolerance_deg:
                action = ROTATE_LEFT if pan > 0 else ROTATE_RIGHT
            else:
                action = FORWARD
            executed = robot.command_base(action)
            record.ticks += 1
            record.trajectory.append(robot, detection, None, action if executed else None, "track")
            if not executed and action == FORWARD:
                record.status, record.contact = "contact", True
                break
            detection = recognizer.detect(robot.read_image())
            if not detection.visible:
                record.lost_events += 1
        record.final_pixel_error = detection.pixel_error
        distance = getattr(robot, "distance_cm", None)
        record.final_distance_cm = math.nan if distance is None else float(distance())
        return record
