"""``MujocoRobot``: a robot simulated in MuJoCo behind the MAC controller's robot interface.

It implements :class:`mac_envs.platform.Robot` (``platform``, ``read_image``, ``read_pan_tilt``,
``command_pan_tilt``, ``command_base``) and :class:`mac_envs.platform.GroundTruth` for any MuJoCo profile
(:mod:`mac_envs.mujoco_robots.profile`), in the room of :class:`~mac_envs.mujoco_robots.mjcf.Scene`:

- The base and the head move only through MuJoCo's actuators: an action moves the setpoints of the
  ``position`` actuators (wheels, pan, tilt) and steps the physics (``mujoco.mj_step``) for the action's time.
  ``qpos`` is written at reset only (:meth:`MujocoRobot._reset`), so inertia, the wheels' contact and friction
  and the servos' lag make every move's displacement differ.
- A base action lasts ``base.tick_s`` simulated seconds; a camera action ``profile.camera_action_s``, so the
  camera budget of the paper's 60 s is 60 simulated seconds (:attr:`MujocoRobot.sim_time_s` counts them).
- The camera image is rendered by MuJoCo (``mujoco.Renderer``) from the ``eye`` camera, headless
  (:mod:`mac_envs.mujoco_robots.backend`).
- The pan/tilt the head reports are its joints' ``jointpos`` sensors; a move past a limit is clamped to the
  limit, and at the limit it is refused.
- A base action stops when a bumper (a ``touch`` sensor on the deck's front or back half, or either for a
  turn) feels a contact, and returns False: the wheels' setpoints are held where the wheels are.
- Ground truth comes from MuJoCo's state: ``distance_cm`` is ``mujoco.mj_geomDistance`` between the deck and
  the landmark, ``in_contact`` MuJoCo's contacts between the robot and the landmark. The goal-entry distance is
  :func:`mac_envs.platform.goal_entry_distance_cm` on the geometry read from the compiled model at reset
  (:attr:`MujocoRobot.model_geometry`), the same function as every other robot's.

Nothing here imports ``sb3_mac``.
"""

from __future__ import annotations

import atexit
import dataclasses
import math
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import BACKWARD, FORWARD, PAN_LEFT, ROTATE_LEFT, TILT_DOWN, TILT_UP
from mac_envs.mujoco_robots.backend import HeadlessRenderingError, load_mujoco
from mac_envs.mujoco_robots.mjcf import Scene, scene_mjcf
from mac_envs.mujoco_robots.profile import MujocoProfile, load_mujoco_profile
from mac_envs.platform import PlatformSpec, goal_entry_distance_cm

#: Default distance from the robot's pose (body centre) to the landmark's centre, metres (our simulator's).
DEFAULT_LANDMARK_DISTANCE_M = 1.5
#: Simulated seconds the robot settles on its wheels after reset (counted before :attr:`MujocoRobot.sim_time_s`).
SETTLE_S = 0.3
#: The deck and the landmark touch when MuJoCo has a contact between them or they are at most this far apart.
CONTACT_TOLERANCE_M = 0.002
#: The generated model's geometry must match the profile's to this many metres (else the generator is wrong).
GEOMETRY_TOLERANCE_M = 0.001
_EPS = 1e-9
#: The robots with an open renderer, closed at exit before MuJoCo's OpenGL module is torn down (else each
#: renderer's finaliser fails on a half-gone EGL module).
_OPEN: weakref.WeakSet = weakref.WeakSet()
_CLOSE_AT_EXIT: list[bool] = []


def _close_all() -> None:
    for robot in list(_OPEN):
        robot.close()


def _check_action(action: object, what: str) -> int:
    if isinstance(action, bool) or not isinstance(action, (int, np.integer)) or not 0 <= int(action) <= 3:
        raise ValueError(f"{what} action must be an integer in 0..3, got {action!r}")
    return int(action)


def _finite(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return float(value)


class MujocoRobot:
    """A wheeled robot with a pan/tilt camera, simulated in MuJoCo, in a room with one orange landmark ball.

    The robot starts at the origin heading along x, the landmark's centre ``landmark_distance_m`` from the
    robot's pose at bearing ``landmark_bearing_deg`` (positive left), as our simulator's
    :class:`mac_envs.robots.SimulatedRobot`. The head starts at ``pan_deg`` and ``tilt_deg`` (by default the tilt
    that points the camera at the landmark's centre, clamped to the tilt range).

    :param profile: a :class:`~mac_envs.mujoco_robots.profile.MujocoProfile`, a shipped profile's name or a path.
    :param landmark_bearing_deg: the landmark's bearing at the start, degrees, positive left.
    :param landmark_distance_m: pose-to-landmark-centre distance at the start, metres.
    :param seed: seeds the wheels' per-move error; the same seed and commands give the same run.
    :param pan_deg: the initial pan.
    :param tilt_deg: the initial tilt; None aims at the landmark.
    :param scene: the room; by default :meth:`Scene.around` the landmark.
    :param distractors: with the default scene, False leaves the distractors out.
    """

    def __init__(
        self,
        profile: MujocoProfile | str | Path,
        landmark_bearing_deg: float = 0.0,
        landmark_distance_m: float = DEFAULT_LANDMARK_DISTANCE_M,
        seed: int | None = None,
        *,
        pan_deg: float = 0.0,
        tilt_deg: float | None = None,
        scene: Scene | None = None,
        distractors: bool = True,
    ) -> None:
        self.profile = load_mujoco_profile(profile)
        bearing = math.radians(_finite(landmark_bearing_deg, "landmark_bearing_deg"))
        distance = _finite(landmark_distance_m, "landmark_distance_m")
        if distance <= 0:
            raise ValueError(f"landmark_distance_m must be a number > 0, got {landmark_distance_m!r}")
        if scene is None:
            scene = Scene.around(distance * math.cos(bearing), distance * math.sin(bearing), distractors)
        elif not isinstance(scene, Scene):
            raise ValueError(f"scene must be a mac_envs.mujoco_robots.Scene, got {scene!r}")
        #: The room (``world.landmark.footprint`` as our simulator's ``world``).
        self.world = scene
        self._mujoco = mujoco = load_mujoco()
        #: The MJCF the model was compiled from.
        self.mjcf = scene_mjcf(self.profile, scene)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self._ids()
        (motion,) = np.random.SeedSequence(seed).spawn(1)
        self._motion_rng = np.random.default_rng(motion)
        self._renderer: Any = None
        self._time0 = 0.0
        cam = self.profile.camera
        if not cam.pan_range_deg[0] <= _finite(pan_deg, "pan_deg") <= cam.pan_range_deg[1]:
            raise ValueError(f"pan_deg must be within the pan range {cam.pan_range_deg}, got {pan_deg!r}")
        if tilt_deg is not None and not cam.tilt_range_deg[0] <= _finite(tilt_deg, "tilt_deg") <= cam.tilt_range_deg[1]:
            raise ValueError(f"tilt_deg must be within the tilt range {cam.tilt_range_deg}, got {tilt_deg!r}")
        self._reset(float(pan_deg), tilt_deg)

    # --- set-up ---------------------------------------------------------------------------------

    def _ids(self) -> None:
        """The model's indices of what the robot reads and drives."""
        mujoco, model = self._mujoco, self.model

        def named(kind: Any, name: str) -> int:
            index = mujoco.mj_name2id(model, kind, name)
            if index < 0:
                raise RuntimeError(f"the generated MJCF has no {kind.name} {name!r}")  # pragma: no cover
            return int(index)

        obj = mujoco.mjtObj
        self._base_body = named(obj.mjOBJ_BODY, "base")
        self._base_qpos = int(model.jnt_qposadr[named(obj.mjOBJ_JOINT, "base")])
        self._wheel_qpos = [int(model.jnt_qposadr[named(obj.mjOBJ_JOINT, f"wheel_{s}")]) for s in ("left", "right")]
        self._head_qpos = [int(model.jnt_qposadr[named(obj.mjOBJ_JOINT, axis)]) for axis in ("pan", "tilt")]
        self._wheel_ctrl = [named(obj.mjOBJ_ACTUATOR, f"wheel_{s}") for s in ("left", "right")]
        self._head_ctrl = [named(obj.mjOBJ_ACTUATOR, axis) for axis in ("pan", "tilt")]
        self._head_sensor = [int(model.sensor_adr[named(obj.mjOBJ_SENSOR, axis)]) for axis in ("pan", "tilt")]
        self._bumper = {
            side: int(model.sensor_adr[named(obj.mjOBJ_SENSOR, f"bumper_{side}")]) for side in ("front", "back")
        }
        self._deck = named(obj.mjOBJ_GEOM, "deck")
        self._landmark = named(obj.mjOBJ_GEOM, "landmark")
        self._camera = named(obj.mjOBJ_CAMERA, "eye")
        roots = model.body_rootid[model.geom_bodyid]
        self._robot_geoms = frozenset(int(g) for g in np.flatnonzero(roots == self._base_body))
        names = [d.name for d in self.world.distractors] + [f"wall_{w}" for w in ("front", "back", "left", "right")]
        self._obstacles = [self._landmark] + [named(obj.mjOBJ_GEOM, name) for name in names]

    def _reset(self, pan_deg: float, tilt_deg: float | None) -> None:
        """The one place that writes ``qpos``: the robot's start pose and head angles. Then the model's geometry is
        read and checked, and the robot settles on its wheels for :data:`SETTLE_S` (through ``mj_step``)."""
        mujoco, model, data = self._mujoco, self.model, self.data
        mujoco.mj_resetData(model, data)
        data.qpos[self._base_qpos : self._base_qpos + 7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        data.qpos[self._head_qpos[0]] = math.radians(pan_deg)
        mujoco.mj_forward(model, data)  # the camera's position (it does not depend on the tilt)
        if tilt_deg is None:
            low, high = self.profile.camera.tilt_range_deg
            tilt_deg = min(max(self._landmark_elevation_deg(), low), high)
        data.qpos[self._head_qpos[1]] = math.radians(tilt_deg)
        mujoco.mj_forward(model, data)
        self.model_geometry = self._measure_geometry()
        for obstacle in self._obstacles:
            if mujoco.mj_geomDistance(model, data, self._deck, obstacle, 1.0, None) <= 0.0:
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, obstacle)
                raise ValueError(f"the {name} overlaps the robot's body at the start; place the landmark farther away")
        self._wheel_target = np.array([data.qpos[i] for i in self._wheel_qpos], dtype=float)
        self._head_target = np.array([data.qpos[i] for i in self._head_qpos], dtype=float)
        data.ctrl[self._wheel_ctrl] = self._wheel_target
        data.ctrl[self._head_ctrl] = self._head_target
        self._run(np.tile(self._wheel_target, (self.profile.steps(SETTLE_S), 1)), None, ())
        self._time0 = float(data.time)

    def _measure_geometry(self) -> dict[str, float]:
        """The robot's geometry as the compiled model has it at the start pose: the deck's length, width and top,
        the camera's height and forward offset, and the landmark's centre height and radius (metres). Checked
        against the profile's values."""
        model, data = self.model, self.data
        deck_size, deck_pos = model.geom_size[self._deck], data.geom_xpos[self._deck]
        base_pos = data.xpos[self._base_body]
        camera = data.cam_xpos[self._camera]
        geometry = {
            "length_m": 2.0 * float(deck_size[0]),
            "width_m": 2.0 * float(deck_size[1]),
            "occluder_height_m": float(deck_pos[2] + deck_size[2]),
            "camera_height_m": float(camera[2]),
            "forward_offset_m": float(camera[0] - base_pos[0]),
            "landmark_height_m": float(data.geom_xpos[self._landmark][2]),
            "landmark_radius_m": float(model.geom_size[self._landmark][0]),
        }
        body, cam = self.profile.body, self.profile.camera
        stated = {
            "length_m": body.length_m,
            "width_m": body.width_m,
            "occluder_height_m": body.occluder_height_m,
            "camera_height_m": cam.height_m,
            "forward_offset_m": cam.forward_offset_m,
            "landmark_radius_m": self.world.landmark.radius,
        }
        wrong = {k: (geometry[k], v) for k, v in stated.items() if abs(geometry[k] - v) > GEOMETRY_TOLERANCE_M}
        if wrong:  # pragma: no cover - the generator's own error
            raise RuntimeError(f"the generated model's geometry differs from the profile's: {wrong}")
        return geometry

    # --- the robot interface --------------------------------------------------------------------

    @property
    def platform(self) -> PlatformSpec:
        """The platform spec (the profile without its ``mujoco`` section): what the MAC layer reads."""
        return self.profile.platform

    def read_image(self) -> np.ndarray:
        """The camera image, ``(height, width, 3)`` uint8 RGB at the profile's resolution, rendered by MuJoCo."""
        if self._renderer is None:
            width, height = self.profile.camera.image_size
            try:
                self._renderer = self._mujoco.Renderer(self.model, height, width)
            except Exception as error:
                raise HeadlessRenderingError(
                    f"MuJoCo could not open its renderer ({type(error).__name__}: {error}); see "
                    f"mac_envs.mujoco_robots.backend for what it needs"
                ) from error
            if not _CLOSE_AT_EXIT:
                # MuJoCo's EGL registers its display's termination with its first context: close ours before it
                # (exit handlers run last registered, first).
                atexit.register(_close_all)
                _CLOSE_AT_EXIT.append(True)
            _OPEN.add(self)
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render()

    def read_pan_tilt(self) -> tuple[float, float]:
        """``(pan_deg, tilt_deg)`` as the head's joint sensors read them."""
        pan, tilt = (float(self.data.sensordata[i]) for i in self._head_sensor)
        return (math.degrees(pan), math.degrees(tilt))

    def command_pan_tilt(self, action: int) -> bool:
        """One camera action (0 tilt up, 1 tilt down, 2 pan left, 3 pan right) by the profile's step: the axis's
        setpoint moves at its speed, then holds, for :attr:`MujocoProfile.camera_action_s` simulated seconds.

        :return: False if refused (the head is at that limit; nothing moves and no time passes).
        """
        action = _check_action(action, "camera")
        cam, head = self.profile.camera, self.profile.mujoco.head
        axis = 1 if action in (TILT_UP, TILT_DOWN) else 0
        name = ("pan", "tilt")[axis]
        sign = 1.0 if action in (TILT_UP, PAN_LEFT) else -1.0
        low, high = (math.radians(v) for v in getattr(cam, f"{name}_range_deg"))
        now = float(self._head_target[axis])
        new = min(max(now + sign * math.radians(getattr(cam, f"{name}_step_deg")), low), high)
        if abs(new - now) < _EPS:
            return False
        speed = math.radians(getattr(head, f"{name}_speed_deg_s"))
        steps = self.profile.steps(self.profile.camera_action_s)
        ramp = min(steps, max(1, math.ceil(abs(new - now) / speed / self.profile.mujoco.timestep_s - 1e-9)))
        fraction = np.minimum(np.arange(1, steps + 1) / ramp, 1.0)
        head_path = np.tile(self._head_target, (steps, 1))
        head_path[:, axis] = now + (new - now) * fraction
        self._head_target[axis] = new
        self._run(np.tile(self._wheel_target, (steps, 1)), head_path, ())
        return True

    def command_base(self, action: int) -> bool:
        """One base action (0 forward, 1 backward by ``base.step_m``, 2 rotate left, 3 rotate right by
        ``base.rotate_step_deg``): the wheels' setpoints advance at the action's speed for ``base.tick_s``
        simulated seconds, each wheel's turn off by the profile's ``wheel_noise_frac``.

        :return: False if a bumper felt a contact (the front one moving forward, the back one backward, either
            turning): the wheels stopped where they were.
        """
        action = _check_action(action, "base")
        base, wheels = self.profile.base, self.profile.mujoco.base
        errors = self._motion_rng.normal(0.0, 1.0, 2)  # every action draws the same numbers
        if action in (FORWARD, BACKWARD):
            turn = np.full(2, (1.0 if action == FORWARD else -1.0) * base.step_m / wheels.wheel_radius_m)
            bumpers: tuple[str, ...] = ("front",) if action == FORWARD else ("back",)
        else:
            arc = math.radians(base.rotate_step_deg) * wheels.track_m / 2 / wheels.wheel_radius_m
            turn = (1.0 if action == ROTATE_LEFT else -1.0) * np.array([-arc, arc])
            bumpers = ("front", "back")
        turn = turn * (1.0 + wheels.wheel_noise_frac * errors)
        steps = self.profile.steps(base.tick_s)
        path = self._wheel_target + np.outer(np.arange(1, steps + 1) / steps, turn)
        return self._run(path, None, bumpers)

    # --- stepping -------------------------------------------------------------------------------

    def _run(self, wheel_path: np.ndarray, head_path: np.ndarray | None, bumpers: tuple[str, ...]) -> bool:
        """Step the physics once per row of the setpoints' paths (``(steps, 2)`` wheel angles and head angles,
        radians; None holds the head); stop the wheels where they are if one of ``bumpers`` feels a contact.

        :return: False if a bumper stopped the wheels.
        """
        mujoco, model, data = self._mujoco, self.model, self.data
        steps = len(wheel_path)
        path = np.empty((steps, model.nu))
        path[:, self._wheel_ctrl] = wheel_path
        path[:, self._head_ctrl] = self._head_target if head_path is None else head_path
        sensors = [self._bumper[side] for side in bumpers]
        ctrl, sensordata, step = data.ctrl, data.sensordata, mujoco.mj_step
        free = True
        self._wheel_target = np.array(wheel_path[-1], dtype=float)
        for k in range(steps):
            ctrl[:] = path[k]
            step(model, data)
            if sensors and any(sensordata[s] > 0.0 for s in sensors):
                # The bumper: hold the wheels where they are for the rest of the action.
                self._wheel_target = np.array([data.qpos[i] for i in self._wheel_qpos], dtype=float)
                path[k + 1 :, self._wheel_ctrl] = self._wheel_target
                sensors, free = [], False
        ctrl[self._head_ctrl] = self._head_target
        mujoco.mj_forward(model, data)  # positions, contacts and sensors of the state the steps reached
        return free

    # --- ground truth and the robot's state -----------------------------------------------------

    @property
    def sim_time_s(self) -> float:
        """Simulated seconds since the robot was ready (after it settled)."""
        return float(self.data.time) - self._time0

    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x_m, y_m, heading_deg)`` of the base's pose (the centre of its footprint), heading counter-clockwise
        from x."""
        q = self.data.qpos
        x, y = float(q[self._base_qpos]), float(q[self._base_qpos + 1])
        w, qx, qy, qz = (float(v) for v in q[self._base_qpos + 3 : self._base_qpos + 7])
        heading = math.degrees(math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)))
        return (x, y, heading)

    def distance_cm(self) -> float:
        """The distance (cm) from the robot's front (its deck) to the landmark's surface, from MuJoCo's
        ``mj_geomDistance`` (0 at contact)."""
        distance = self._mujoco.mj_geomDistance(self.model, self.data, self._deck, self._landmark, 10.0, None)
        return 100.0 * max(float(distance), 0.0)

    def contacts(self) -> list[tuple[str, str]]:
        """MuJoCo's current contacts of the robot with anything but the floor, as ``(robot geom, other geom)``."""
        mujoco, model, data = self._mujoco, self.model, self.data
        found = []
        for g1, g2 in data.contact.geom[: data.ncon]:
            for mine, other in ((int(g1), int(g2)), (int(g2), int(g1))):
                if mine in self._robot_geoms and other not in self._robot_geoms:
                    other_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, other)
                    if other_name != "floor":
                        found.append((mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, mine), other_name))
        return found

    def in_contact(self) -> bool:
        """Whether the robot touches the landmark: MuJoCo has a contact between them, or the deck is within
        :data:`CONTACT_TOLERANCE_M` of it."""
        if any(other == "landmark" for _, other in self.contacts()):
            return True
        return self.distance_cm() <= 100.0 * CONTACT_TOLERANCE_M

    def goal_entry_distance_cm(self, tilt_deg: float) -> float:
        """The front-to-landmark distance (cm) at which the landmark, centred at pan 0, is seen at camera tilt
        ``tilt_deg``: :func:`mac_envs.platform.goal_entry_distance_cm` on the compiled model's geometry
        (:attr:`geometry_platform`) and its landmark, as for every other robot."""
        geometry = self.model_geometry
        return goal_entry_distance_cm(
            self.geometry_platform, tilt_deg, geometry["landmark_height_m"], geometry["landmark_radius_m"]
        )

    @property
    def geometry_platform(self) -> PlatformSpec:
        """The platform spec with the body's and the camera's geometry as the compiled model has it."""
        geometry, platform = self.model_geometry, self.profile.platform
        body = dataclasses.replace(
            platform.body,
            length_m=geometry["length_m"],
            width_m=geometry["width_m"],
            occluder_height_m=geometry["occluder_height_m"],
        )
        camera = dataclasses.replace(
            platform.camera, height_m=geometry["camera_height_m"], forward_offset_m=geometry["forward_offset_m"]
        )
        return dataclasses.replace(platform, body=body, camera=camera)

    def landmark_pixel(self) -> tuple[float, float] | None:
        """Where the landmark's centre projects in the image now, ``(u, v)`` (column, row; continuous), or None if
        it is behind the camera."""
        width, height = self.profile.camera.image_size
        rotation = self.data.cam_xmat[self._camera].reshape(3, 3)
        local = rotation.T @ (np.asarray(self.world.landmark.centre) - self.data.cam_xpos[self._camera])
        if local[2] >= 0:
            return None
        focal = (height / 2) / math.tan(math.radians(float(self.model.cam_fovy[self._camera])) / 2)
        return (width / 2 + focal * local[0] / -local[2], height / 2 - focal * local[1] / -local[2])

    def _landmark_elevation_deg(self) -> float:
        camera = self.data.cam_xpos[self._camera]
        rel = np.asarray(self.world.landmark.centre) - camera
        return math.degrees(math.atan2(rel[2], math.hypot(rel[0], rel[1])))

    # --- resources ------------------------------------------------------------------------------

    def close(self) -> None:
        """Free the renderer's OpenGL context (the robot can still step; a later image opens a new one)."""
        renderer, self._renderer = self._renderer, None
        _OPEN.discard(self)
        if renderer is not None:
            renderer.close()

    def __enter__(self) -> MujocoRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # the interpreter may be shutting down
            pass
