"""A proportional pan/tilt tracker: centre the landmark by commanding as many steps as its angular offset.

It is the centring rule of ``RobotNavigation-v0`` (which keeps the camera centred between the
navigation unit's moves, as NavigationGrid-v0 assumes the camera unit does) and the camera half
of the hand-coded baseline. It reads the robot through the :class:`~sb3_mac.mac.robot.Robot`
interface only: recognition gives the pixel, the pinhole model of the profile turns its offset
from the image centre into an angle, and ``gain`` times that angle, in whole steps, is commanded.
"""

from __future__ import annotations

import math

from sb3_mac.mac.mappings import CameraMapping
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import PAN_LEFT, PAN_RIGHT, TILT_DOWN, TILT_UP


class ProportionalTracker:
    """Centre the landmark in the camera mapping's goal node with few frames.

    :param profile: the robot's profile.
    :param mapping: the camera mapping whose goal node counts as centred.
    :param gain: the fraction of the angular offset commanded per round (1: all of it).
    :param max_rounds: the most detect-and-command rounds per :meth:`centre` call.
    """

    def __init__(self, profile, mapping: CameraMapping, gain: float = 1.0, max_rounds: int = 4) -> None:
        if not 0.0 < gain <= 2.0:
            raise ValueError(f"gain must be in (0, 2], got {gain}")
        if max_rounds < 1:
            raise ValueError(f"max_rounds must be >= 1, got {max_rounds}")
        camera = profile.camera
        self.width, self.height = (int(v) for v in camera.image_size)
        self.fx, self.fy = camera.focal_px
        self.pan_step, self.tilt_step = float(camera.pan_step_deg), float(camera.tilt_step_deg)
        self.mapping, self.gain, self.max_rounds = mapping, float(gain), int(max_rounds)
        self.recognizer = LandmarkRecognizer.from_profile(profile)

    def steps(self, detection: Detection) -> tuple[int, int]:
        """The signed ``(pan, tilt)`` steps that centre a visible landmark (positive: pan left, tilt up)."""
        dx = detection.x_px - (self.width - 1) / 2  # > 0: landmark right of centre -> pan right
        dy = detection.y_px - (self.height - 1) / 2  # > 0: below centre -> tilt down
        pan = -math.degrees(math.atan(dx / self.fx)) * self.gain / self.pan_step
        tilt = -math.degrees(math.atan(dy / self.fy)) * self.gain / self.tilt_step
        return round(pan), round(tilt)

    def centre(self, robot, detection: Detection | None = None) -> tuple[Detection, int]:
        """Centre the landmark; return the last detection and the camera actions commanded."""
        detection = self.recognizer.detect(robot.read_image()) if detection is None else detection
        commanded = 0
        for _ in range(self.max_rounds):
            if not detection.visible or self.mapping.node(detection.x_px, detection.y_px) == self.mapping.goal:
                break
            pan, tilt = self.steps(detection)
            if pan == tilt == 0:  # within half a step but outside the band: one step towards the centre
                node = self.mapping.node(detection.x_px, detection.y_px)
                if node[0] != self.mapping.goal[0]:
                    pan = -int(math.copysign(1, detection.x_px - (self.width - 1) / 2))
                else:
                    tilt = -int(math.copysign(1, detection.y_px - (self.height - 1) / 2))
            count, moved = self.command(robot, pan, tilt)
            commanded += count
            if not moved:
                break
            detection = self.recognizer.detect(robot.read_image())
        return detection, commanded

    @staticmethod
    def command(robot, pan_steps: int, tilt_steps: int) -> tuple[int, bool]:
        """Command signed pan and tilt steps (positive: left, up); return (commanded, whether any moved)."""
        commanded, moved = 0, False
        for count, positive, negative in ((pan_steps, PAN_LEFT, PAN_RIGHT), (tilt_steps, TILT_UP, TILT_DOWN)):
            for _ in range(abs(count)):
                commanded += 1
                if not robot.command_pan_tilt(positive if count > 0 else negative):
                    break
                moved = True
        return commanded, moved
