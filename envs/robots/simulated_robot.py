"""``SimulatedRobot``: the simulated hardware behind the robot interface.

It implements the four operations of the MAC controller's robot interface
(``read_image``, ``read_pan_tilt``, ``command_pan_tilt``, ``command_base``) for any
profile, in the simulated :class:`~mac_envs.robots.world.World`, with the profile's
noise. A real robot (for example a ROS 2 driver) would be one more class with the same
four operations; nothing here is imported by the MAC layer.

Ground truth for evaluation (``distance_cm``, ``in_contact``, ``goal_entry_distance_cm``, ``pose``,
``landmark_visible_in_principle``, ``landmark_pixel``) is extra: a real robot need not
have it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mac_envs.contract import (  # the grid envs' own action indices
    BACKWARD,
    FORWARD,
    PAN_LEFT,
    ROTATE_LEFT,
    TILT_DOWN,
    TILT_UP,
)
from mac_envs.platform import PlatformSpec, goal_entry_distance_cm, wrap_deg
from mac_envs.robots.camera import PinholeCamera, camera_rotation
from mac_envs.robots.profile import Profile, load_profile
from mac_envs.robots.world import Box, World

#: Bisection steps of a blocked translation's contact point: the body stops within 2^-20 of the step of touching.
CONTACT_BISECTIONS = 20
#: Default distance from the robot's pose (body centre) to the landmark's centre, metres.
DEFAULT_LANDMARK_DISTANCE_M = 1.5
_EPS = 1e-9


def _check_action(action: object, what: str) -> int:
    if isinstance(action, bool) or not isinstance(action, (int, np.integer)) or not 0 <= int(action) <= 3:
        raise ValueError(f"{what} action must be an integer in 0..3, got {action!r}")
    return int(action)


class SimulatedRobot:
    """
    A simulated robot with a pan-tilt camera in a world with one coloured landmark.

    The robot starts at the origin, heading 0 (along x). The landmark's centre is at
    ``landmark_distance_m`` from the robot's pose (the body's centre), at bearing
    ``landmark_bearing_deg`` (positive = left). The head starts at ``pan_deg`` and
    ``tilt_deg``; by default pan 0 and the tilt that points the optical axis at the
    landmark's centre (clamped to the tilt range), so a landmark within the horizontal
    field of view is in the image.

    :param profile: a :class:`Profile`, a shipped profile's name, or a profile file's path.
    :param landmark_bearing_deg: the landmark's bearing at the start, degrees, positive = left.
    :param landmark_distance_m: pose-to-landmark-centre distance at the start, metres.
    :param seed: seeds every random stream (image noise, motion noise, head error, shake);
        the same seed and the same commands give the same images and motions.
    :param pan_deg: initial pan (reported and actual).
    :param tilt_deg: initial tilt; ``None`` aims at the landmark.
    :param world: the scene; by default :meth:`World.around` the landmark, with two distractors.
    :param distractors: with the default world, ``False`` leaves the distractors out.
    """

    def __init__(
        self,
        profile: Profile | str | Path,
        landmark_bearing_deg: float = 0.0,
        landmark_distance_m: float = DEFAULT_LANDMARK_DISTANCE_M,
        seed: int | None = None,
        *,
        pan_deg: float = 0.0,
        tilt_deg: float | None = None,
        world: World | None = None,
        distractors: bool = True,
    ) -> None:
        self.profile = load_profile(profile)
        cam, body = self.profile.camera, self.profile.body
        if not math.isfinite(landmark_bearing_deg):
            raise ValueError(f"landmark_bearing_deg must be a finite number, got {landmark_bearing_deg!r}")
        if not (math.isfinite(landmark_distance_m) and landmark_distance_m > 0):
            raise ValueError(f"landmark_distance_m must be a number > 0, got {landmark_distance_m!r}")
        bearing = math.radians(landmark_bearing_deg)
        if world is None:
            world = World.around(
                landmark_distance_m * math.cos(bearing), landmark_distance_m * math.sin(bearing), distractors
            )
        self.world = world
        image_seq, motion_seq, head_seq, shake_seq = np.random.SeedSequence(seed).spawn(4)
        self._motion_rng = np.random.default_rng(motion_seq)
        self._head_rng = np.random.default_rng(head_seq)
        self._shake_rng = np.random.default_rng(shake_seq)
        self.camera = PinholeCamera(
            cam.image_size,
            cam.hfov_deg,
            cam.vfov_deg,
            self.profile.simulator.colour_gain_rgb,
            self.profile.simulator.noise.image_std,
            np.random.default_rng(image_seq),
        )
        self._x, self._y, self._heading = 0.0, 0.0, 0.0
        self._pan, self._tilt = 0.0, 0.0
        self._pan_error, self._tilt_error = 0.0, 0.0
        self._solids_pose: tuple[float, float, float] | None = None
        self._solids_cache: list = []
        if self._collides(self._x, self._y, self._heading):
            raise ValueError(
                f"the landmark at {landmark_distance_m} m, bearing {landmark_bearing_deg} deg overlaps the "
                f"robot's body ({body.length_m} x {body.width_m} m); place it farther away"
            )
        lo, hi = cam.pan_range_deg
        if not lo <= pan_deg <= hi:
            raise ValueError(f"pan_deg must be within the pan range {cam.pan_range_deg}, got {pan_deg!r}")
        if tilt_deg is None:
            tilt_deg = min(max(self._landmark_elevation_deg(), cam.tilt_range_deg[0]), cam.tilt_range_deg[1])
        lo, hi = cam.tilt_range_deg
        if not lo <= tilt_deg <= hi:
            raise ValueError(f"tilt_deg must be within the tilt range {cam.tilt_range_deg}, got {tilt_deg!r}")
        self._pan, self._tilt = float(pan_deg), float(tilt_deg)

    # --- the robot interface -------------------------------------------------------------------

    def read_image(self) -> np.ndarray:
        """The camera image, ``(height, width, 3)`` uint8 RGB at the profile's resolution."""
        position, rotation = self._camera_pose(shake=True)
        return self.camera.render(position, rotation, self._solids(), self.world.floor_rgb, self.world.wall_rgb)

    def read_pan_tilt(self) -> tuple[float, float]:
        """``(pan_deg, tilt_deg)`` as the head reports them (the commanded angles)."""
        return (self._pan, self._tilt)

    def command_pan_tilt(self, action: int) -> bool:
        """
        One camera action: 0 tilt up, 1 tilt down, 2 pan left, 3 pan right, by the profile's step.

        A step past a limit is clamped to the limit; at the limit the action is refused.

        :return: ``False`` if refused (the head is at that limit; nothing moves).
        """
        action = _check_action(action, "camera")
        cam = self.profile.camera
        axis = "tilt" if action in (TILT_UP, TILT_DOWN) else "pan"
        step = getattr(cam, f"{axis}_step_deg") * (1.0 if action in (TILT_UP, PAN_LEFT) else -1.0)
        lo, hi = getattr(cam, f"{axis}_range_deg")
        now = getattr(self, f"_{axis}")
        new = min(max(now + step, lo), hi)
        if abs(new - now) < _EPS:
            return False
        setattr(self, f"_{axis}", new)
        setattr(self, f"_{axis}_error", float(self._head_rng.normal(0.0, self.profile.simulator.noise.head_deg)))
        return True

    def command_base(self, action: int) -> bool:
        """
        One base action: 0 forward, 1 backward (by ``base.step_m``), 2 rotate left, 3 rotate right
        (by ``base.rotate_step_deg``), with the profile's motion noise.

        :return: ``False`` if the move was blocked because the moved body would overlap the landmark or a
            distractor: a translation then stops where the body touches it (a rotation does not move at all).
        """
        action = _check_action(action, "base")
        base, noise = self.profile.base, self.profile.simulator.noise
        rng = self._motion_rng
        # Every action draws the same random numbers, so that one refusal does not shift later noise.
        scale, sway, drift = rng.normal(0.0, 1.0, 3)
        x, y, heading = self._x, self._y, self._heading
        if action in (FORWARD, BACKWARD):
            sign = 1.0 if action == FORWARD else -1.0
            step = sign * base.step_m * (1.0 + noise.translation_frac * scale)
            lateral = noise.gait_sway_m * sway
            h = math.radians(heading)
            x += step * math.cos(h) - lateral * math.sin(h)
            y += step * math.sin(h) + lateral * math.cos(h)
            heading += noise.heading_drift_deg * drift
        else:
            sign = 1.0 if action == ROTATE_LEFT else -1.0
            heading += sign * base.rotate_step_deg * (1.0 + noise.rotation_frac * scale)
        heading = wrap_deg(heading)
        if self._collides(x, y, heading):
            if action in (FORWARD, BACKWARD):
                self._move_to_contact(x, y, heading)
            return False
        self._x, self._y, self._heading = float(x), float(y), float(heading)
        return True

    def _move_to_contact(self, x: float, y: float, heading: float) -> None:
        """Move the body along a blocked translation up to where it touches: the largest free fraction of the
        way to ``(x, y, heading)``, by bisection (to 1e-6 of the step), as a driven base stops at its bumper."""
        x0, y0, h0 = self._x, self._y, self._heading
        turn = wrap_deg(heading - h0)
        free, blocked = 0.0, 1.0
        for _ in range(CONTACT_BISECTIONS):
            middle = (free + blocked) / 2
            if self._collides(x0 + middle * (x - x0), y0 + middle * (y - y0), h0 + middle * turn):
                blocked = middle
            else:
                free = middle
        if free > 0.0:
            self._x, self._y = float(x0 + free * (x - x0)), float(y0 + free * (y - y0))
            self._heading = float(wrap_deg(h0 + free * turn))

    # --- evaluation members (ground truth) ------------------------------------------------------

    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x_m, y_m, heading_deg)`` of the body's centre, heading counter-clockwise from x."""
        return (self._x, self._y, self._heading)

    def distance_cm(self) -> float:
        """The distance (cm) from the robot's front edge to the landmark's near surface (0 at contact)."""
        lx, ly, radius = self.world.landmark.footprint
        fx, fy = self._to_body(lx, ly, self._x, self._y, self._heading)
        half_l, half_w = self.profile.body.length_m / 2, self.profile.body.width_m / 2
        dx = fx - half_l
        dy = max(abs(fy) - half_w, 0.0)
        return 100.0 * max(math.hypot(dx, dy) - radius, 0.0)

    def in_contact(self) -> bool:
        """Whether the body touches the landmark: within the precision of a blocked move's contact point
        (:data:`CONTACT_BISECTIONS` halvings of a step)."""
        return self.distance_cm() <= 2 * 100.0 * self.profile.base.step_m * 2.0**-CONTACT_BISECTIONS

    def goal_entry_distance_cm(self, tilt_deg: float) -> float:
        """
        The front-to-landmark distance (cm) at which the landmark, centred in the image at pan 0, is seen at
        camera tilt ``tilt_deg``: :func:`mac_envs.platform.goal_entry_distance_cm` with this world's landmark
        (part of :class:`mac_envs.platform.GroundTruth`). At the tilt where the centred landmark first maps
        into the navigation unit's goal node, it is the robot's goal-entry distance for that grid.

        :param tilt_deg: the camera tilt, degrees (positive up).
        """
        landmark = self.world.landmark
        return goal_entry_distance_cm(self.platform, tilt_deg, landmark.centre[2], landmark.footprint[2])

    @property
    def platform(self) -> PlatformSpec:
        """The platform spec (the profile without its simulator section): what the MAC layer reads."""
        return self.profile.platform

    @property
    def landmark_visible_in_principle(self) -> bool:
        """Whether some pan/tilt in range (without moving the base) brings the landmark's centre into the image."""
        cam = self.profile.camera
        position, _ = self._camera_pose(shake=False)
        rel = np.asarray(self.world.landmark.centre) - position
        bearing = math.degrees(math.atan2(rel[1], rel[0])) - self._heading
        bearing = wrap_deg(bearing)
        elevation = math.degrees(math.atan2(rel[2], math.hypot(rel[0], rel[1])))
        pan_ok = cam.pan_range_deg[0] - cam.hfov_deg / 2 < bearing < cam.pan_range_deg[1] + cam.hfov_deg / 2
        tilt_ok = cam.tilt_range_deg[0] - cam.vfov_deg / 2 < elevation < cam.tilt_range_deg[1] + cam.vfov_deg / 2
        return bool(pan_ok and tilt_ok)

    def landmark_pixel(self) -> tuple[float, float] | None:
        """Where the landmark's centre projects in the image now, ``(u, v)`` (column, row; continuous), or None
        if it is behind the camera. Ground truth without shake; the projected centre, not the blob's centroid."""
        position, rotation = self._camera_pose(shake=False)
        point = (np.asarray(self.world.landmark.centre) - position) @ rotation
        uv = self.camera.project(point)
        if np.isnan(uv).any():
            return None
        return (float(uv[0]), float(uv[1]))

    # --- internals ------------------------------------------------------------------------------

    def _solids(self) -> list:
        """The ``(solid, rgb)`` pairs the camera sees: the world's, and the robot's own body where it can hide
        the floor (rebuilt only when the pose changes)."""
        pose = (self._x, self._y, self._heading)
        if self._solids_pose != pose:
            body = self.profile.body
            solids = [(self.world.landmark, self.world.landmark.rgb)]
            solids += [(d, d.rgb) for d in self.world.distractors]
            if body.occluder_height_m > 0:
                occluder = Box(*pose, body.length_m, body.width_m, body.occluder_height_m, self.world.body_rgb)
                solids.append((occluder, occluder.rgb))
            self._solids_cache, self._solids_pose = solids, pose
        return self._solids_cache

    def _landmark_elevation_deg(self) -> float:
        position, _ = self._camera_pose(shake=False)
        rel = np.asarray(self.world.landmark.centre) - position
        return math.degrees(math.atan2(rel[2], math.hypot(rel[0], rel[1])))

    def _camera_pose(self, shake: bool) -> tuple[np.ndarray, np.ndarray]:
        cam = self.profile.camera
        h = math.radians(self._heading)
        position = np.array(
            [self._x + cam.forward_offset_m * math.cos(h), self._y + cam.forward_offset_m * math.sin(h), cam.height_m]
        )
        yaw = self._heading + self._pan + self._pan_error
        pitch = self._tilt + self._tilt_error
        roll = 0.0
        shake_deg = self.profile.simulator.noise.camera_shake_deg
        if shake and shake_deg > 0:
            dyaw, dpitch, droll = self._shake_rng.normal(0.0, shake_deg, 3)
            yaw, pitch, roll = yaw + dyaw, pitch + dpitch, droll
        return position, camera_rotation(yaw, pitch, roll)

    @staticmethod
    def _to_body(px: float, py: float, x: float, y: float, heading_deg: float) -> tuple[float, float]:
        h = math.radians(heading_deg)
        dx, dy = px - x, py - y
        return (dx * math.cos(h) + dy * math.sin(h), -dx * math.sin(h) + dy * math.cos(h))

    def _collides(self, x: float, y: float, heading_deg: float) -> bool:
        """Whether the body's footprint (a rectangle) at this pose overlaps any solid's footprint (a circle)."""
        half_l, half_w = self.profile.body.length_m / 2, self.profile.body.width_m / 2
        for ox, oy, radius in self.world.obstacles:
            bx, by = self._to_body(ox, oy, x, y, heading_deg)
            dx, dy = max(abs(bx) - half_l, 0.0), max(abs(by) - half_w, 0.0)
            if dx * dx + dy * dy < radius * radius:
                return True
        return False
