"""The lost-landmark veto at run time: predict where an action moves the landmark in the image.

The paper's training rule does not execute an action that would lose the landmark from view;
the controller applies the same rule on the robot. The prediction is a pinhole-camera
estimate from the profile (fields of view, step angles, camera height), the same code for
every robot:

- a pan step shifts the landmark horizontally by ``f tan(pan_step)`` pixels (pan left: to the
  right), a tilt step vertically by ``f tan(tilt_step)`` (tilt up: down the image);
- a rotation of the base shifts it horizontally like a pan by ``rotate_step``;
- a forward/backward step changes the landmark's depression angle, seen from a camera
  ``height_m`` above the floor, for a landmark on the floor (the landmark's own height makes
  the real shift smaller, so the estimate errs on the side of vetoing).

An action is vetoed when the predicted centre falls outside the image.
"""

from __future__ import annotations

import math

from sb3_mac.mac.recognition import Detection
from sb3_mac.mac.robot import BACKWARD, FORWARD, PAN_LEFT, PAN_RIGHT, ROTATE_LEFT, ROTATE_RIGHT, TILT_DOWN, TILT_UP


class LossPredictor:
    """Predicts the landmark's pixel after one camera or base action (see the module docstring).

    :param profile: the robot's profile (camera and base blocks).
    """

    def __init__(self, profile) -> None:
        camera, base = profile.camera, profile.base
        self.width, self.height = (int(v) for v in camera.image_size)
        self.fx, self.fy = camera.focal_px
        self.pan_step = math.radians(camera.pan_step_deg)
        self.tilt_step = math.radians(camera.tilt_step_deg)
        self._camera_shift_px = (float(camera.pixels_per_pan_step), float(camera.pixels_per_tilt_step))
        self.rotate_step = math.radians(base.rotate_step_deg)
        self.step_m = float(base.step_m)
        self.camera_height_m = float(camera.height_m)

    @property
    def camera_shift_px(self) -> tuple[float, float]:
        """The image shift ``(dx, dy)`` of one pan and one tilt step, in pixels (at the image centre)."""
        return self._camera_shift_px

    def after_camera(self, x: float, y: float, action: int) -> tuple[float, float]:
        dx, dy = self.camera_shift_px
        moves = {
            TILT_UP: (x, y + dy),
            TILT_DOWN: (x, y - dy),
            PAN_LEFT: (x + dx, y),
            PAN_RIGHT: (x - dx, y),
        }
        if int(action) not in moves:
            raise ValueError(f"camera action must be 0..3, got {action}")
        return moves[int(action)]

    def after_base(self, x: float, y: float, action: int, tilt_deg: float) -> tuple[float, float]:
        action = int(action)
        if action in (ROTATE_LEFT, ROTATE_RIGHT):
            sign = 1.0 if action == ROTATE_LEFT else -1.0
            return x + sign * self.fx * math.tan(self.rotate_step), y
        if action not in (FORWARD, BACKWARD):
            raise ValueError(f"base action must be 0..3, got {action}")
        below_axis = math.atan((y - (self.height - 1) / 2) / self.fy)
        depression = below_axis - math.radians(tilt_deg)
        if depression <= 1e-3:
            return x, y  # at or above the horizon: a step hardly moves it
        distance = self.camera_height_m / math.tan(depression)
        distance += -self.step_m if action == FORWARD else self.step_m
        new_depression = math.pi / 2 if distance <= 1e-3 else math.atan(self.camera_height_m / distance)
        new_below_axis = new_depression + math.radians(tilt_deg)
        if new_below_axis >= math.pi / 2 - 1e-3:
            return x, math.inf
        return x, (self.height - 1) / 2 + self.fy * math.tan(new_below_axis)

    def in_view(self, x: float, y: float) -> bool:
        return 0.0 <= x <= self.width - 1 and 0.0 <= y <= self.height - 1

    def loses(
        self, detection: Detection, camera_action: int | None, base_action: int | None, tilt_deg: float
    ) -> tuple[bool, bool]:
        """Whether ``camera_action``, and then ``base_action``, are predicted to lose the landmark.

        :return: ``(camera_vetoed, base_vetoed)``; the base prediction starts from the camera's
            predicted pixel when the camera action is not vetoed.
        """
        x, y = detection.x_px, detection.y_px
        camera_vetoed = base_vetoed = False
        if camera_action is not None:
            nx, ny = self.after_camera(x, y, camera_action)
            camera_vetoed = not self.in_view(nx, ny)
            if not camera_vetoed:
                x, y = nx, ny
                tilt_deg += {TILT_UP: 1, TILT_DOWN: -1}.get(int(camera_action), 0) * math.degrees(self.tilt_step)
        if base_action is not None:
            base_vetoed = not self.in_view(*self.after_base(x, y, base_action, tilt_deg))
        return camera_vetoed, base_vetoed
