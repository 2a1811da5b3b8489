"""A tiny fake robot for the MAC layer's tests: a point landmark on the floor, a pinhole camera.

It implements mac_envs.platform.Robot (four operations and a platform spec) with made-up numbers,
so the controller's logic is tested on a robot other than the simulated ones.
"""

from __future__ import annotations

import math

import numpy as np

from mac_envs.platform import platform_from_dict


def fake_profile(image_size=(160, 120), hfov=60.0, vfov=45.0, pan_range=(-90.0, 90.0), tilt_range=(-60.0, 20.0)):
    """A platform spec with made-up numbers, as a real robot's driver fills one: no simulator section."""
    return platform_from_dict(
        {
            "name": "fake",
            "body": {"length_m": 0.3, "width_m": 0.2, "height_m": 0.4, "occluder_height_m": 0.0},
            "camera": {
                "image_size": list(image_size),
                "hfov_deg": hfov,
                "vfov_deg": vfov,
                "pan_range_deg": list(pan_range),
                "tilt_range_deg": list(tilt_range),
                "pan_step_deg": 2.0,
                "tilt_step_deg": 2.0,
                "slew_deg_per_s": 60.0,
                "height_m": 0.3,
                "forward_offset_m": 0.1,
            },
            "base": {"step_m": 0.02, "rotate_step_deg": 3.0, "tick_s": 0.2},
            "landmark": {"hsv_low": [0, 150, 100], "hsv_high": [10, 255, 255]},
        },
        source="fake_robot.py",
    )


class FakeRobot:
    """Landmark at ``bearing``/``distance`` from the robot; red square on a grey image."""

    def __init__(
        self, platform=None, landmark_bearing_deg=0.0, landmark_distance_m=1.0, visible=True, pan=0.0, tilt=-20.0
    ):
        self.platform = platform or fake_profile()
        b = math.radians(landmark_bearing_deg)
        self.landmark = (landmark_distance_m * math.cos(b), landmark_distance_m * math.sin(b))
        self.x = self.y = self.heading = 0.0
        self.pan, self.tilt = pan, tilt
        self.visible = visible
        self.commands = {"camera": 0, "base": 0}

    # ------------------------------------------------------------ geometry
    def _camera_position(self):
        off = self.platform.camera.forward_offset_m
        h = math.radians(self.heading)
        return self.x + off * math.cos(h), self.y + off * math.sin(h)

    def landmark_pixel(self):
        cam = self.platform.camera
        cx, cy = self._camera_position()
        dx, dy = self.landmark[0] - cx, self.landmark[1] - cy
        dist = math.hypot(dx, dy)
        bearing = math.atan2(dy, dx) - math.radians(self.heading + self.pan)
        bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
        if abs(bearing) >= math.pi / 2:
            return None
        elevation = -math.atan2(cam.height_m, dist) - math.radians(self.tilt)
        w, h = cam.image_size
        fx = (w / 2) / math.tan(math.radians(cam.hfov_deg) / 2)
        fy = (h / 2) / math.tan(math.radians(cam.vfov_deg) / 2)
        return (w - 1) / 2 - fx * math.tan(bearing), (h - 1) / 2 - fy * math.tan(elevation)

    # ---------------------------------------------------------- interface
    def read_image(self):
        w, h = self.platform.camera.image_size
        image = np.full((h, w, 3), 90, dtype=np.uint8)
        pixel = self.landmark_pixel() if self.visible else None
        if pixel is not None:
            px, py = round(pixel[0]), round(pixel[1])
            image[max(py - 3, 0) : max(py + 4, 0), max(px - 3, 0) : max(px + 4, 0)] = (220, 20, 20)
        return image

    def read_pan_tilt(self):
        return self.pan, self.tilt

    def command_pan_tilt(self, action):
        cam = self.platform.camera
        self.commands["camera"] += 1
        dp, dt = {
            0: (0, cam.tilt_step_deg),
            1: (0, -cam.tilt_step_deg),
            2: (cam.pan_step_deg, 0),
            3: (-cam.pan_step_deg, 0),
        }[int(action)]
        pan, tilt = self.pan + dp, self.tilt + dt
        if not (
            cam.pan_range_deg[0] <= pan <= cam.pan_range_deg[1]
            and cam.tilt_range_deg[0] <= tilt <= cam.tilt_range_deg[1]
        ):
            return False
        self.pan, self.tilt = pan, tilt
        return True

    def command_base(self, action):
        base = self.platform.base
        self.commands["base"] += 1
        action = int(action)
        if action in (2, 3):
            self.heading += base.rotate_step_deg if action == 2 else -base.rotate_step_deg
            return True
        step = base.step_m if action == 0 else -base.step_m
        h = math.radians(self.heading)
        x, y = self.x + step * math.cos(h), self.y + step * math.sin(h)
        if math.hypot(self.landmark[0] - x, self.landmark[1] - y) < self.platform.body.length_m / 2:
            return False
        self.x, self.y = x, y
        return True

    # ------------------------------------------------------ ground truth
    @property
    def pose(self):
        return self.x, self.y, self.heading

    def distance_cm(self):
        return 100 * (
            math.hypot(self.landmark[0] - self.x, self.landmark[1] - self.y) - self.platform.body.length_m / 2
        )

    def goal_entry_distance_cm(self, tilt_deg):
        cam = self.platform.camera
        horizontal = cam.height_m / math.tan(math.radians(-tilt_deg))
        return max(100 * (horizontal + cam.forward_offset_m - self.platform.body.length_m / 2), 0.0)


class OracleUnit:
    """A 'trained unit' stand-in with SB3's predict: the shortest-path action of the grid env."""

    def __init__(self, role, grid):
        from gymnasium import spaces

        self.role, self.mac_grid = role, grid
        self.mac_role = role  # as train_unit's units record their role
        self.observation_space = spaces.Box(0.0, 1.0, (2,), np.float32)
        self.action_space = spaces.Discrete(4)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        nx, ny = self.mac_grid
        x, y = round(float(observation[0]) * (nx - 1)), round(float(observation[1]) * (ny - 1))
        if self.role == "camera":
            gx, gy = nx // 2, ny // 2
            if x != gx:
                action = 2 if x < gx else 3  # pan left: x + 1
            else:
                action = 0 if y < gy else 1  # tilt up: y + 1
        else:
            gx, gy = nx // 2, ny - 1
            if x != gx:
                action = 2 if x < gx else 3  # landmark left (p < centre): rotate left (p + 1)
            else:
                action = 0 if y < gy else 1
        return np.array(action), None


class BareRobot(FakeRobot):
    """The fake robot without the ground-truth members (as a real robot would be)."""

    pose = None
    distance_cm = None
    goal_entry_distance_cm = None
