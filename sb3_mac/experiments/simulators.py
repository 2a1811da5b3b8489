"""The robots the experiments drive, from either simulator behind one loader and one factory: our own ray-cast
simulator's (:mod:`mac_envs.robots`, :class:`~mac_envs.robots.SimulatedRobot`) and MuJoCo's
(:mod:`mac_envs.mujoco_robots`, :class:`~mac_envs.mujoco_robots.MujocoRobot`).

- :func:`simulator_of` says which simulator a profile belongs to: a shipped profile by its name, a profile file by
  its content (a top-level ``mujoco:`` section is MuJoCo's, anything else ours), a loaded profile by its type.
- :func:`load_robot_profile` loads it with that simulator's own loader (:func:`mac_envs.robots.load_profile` or
  :func:`mac_envs.mujoco_robots.load_mujoco_profile`), which validates every field.
- :func:`make_robot` builds the robot of a profile for a start (the landmark's bearing and distance, the seed),
  :func:`camera_test_robot` the camera test's robot, and :func:`close_robot` frees what a robot holds (a MuJoCo
  robot's renderer; our simulator's robots hold nothing).

Both simulators implement the same platform contract (:class:`mac_envs.platform.Robot` and
:class:`~mac_envs.platform.GroundTruth`); this module is the only place in the experiments that chooses between them.
MuJoCo itself is imported only when a MuJoCo robot is built.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import TILT_DOWN, TILT_UP

#: Our own simulator's name (:mod:`mac_envs.robots`) and MuJoCo's (:mod:`mac_envs.mujoco_robots`).
OURS = "ours"
MUJOCO = "MuJoCo"
#: How the reports label a robot of each simulator.
LABELS = {OURS: "simulated", MUJOCO: "simulated in MuJoCo"}
#: The top-level section that makes a profile file MuJoCo's.
MUJOCO_SECTION = "mujoco"
#: The landmark's distance from the pan axis in the camera test (m).
CAMERA_TEST_DISTANCE_M = 1.5


def _is_path(text: str) -> bool:
    """Whether a profile argument names a file (as both simulators' loaders read it) rather than a shipped profile."""
    return text.endswith((".yml", ".yaml")) or "/" in text or "\\" in text


def known_robots() -> dict[str, tuple[str, ...]]:
    """The shipped profiles' names, per simulator: ``{"ours": (...), "MuJoCo": (...)}``."""
    from mac_envs.mujoco_robots import known_mujoco_profiles
    from mac_envs.robots import known_profiles

    return {OURS: known_profiles(), MUJOCO: known_mujoco_profiles()}


def simulator_of(profile: Any) -> str:
    """:data:`MUJOCO` for a MuJoCo profile, :data:`OURS` for one of our simulator's.

    :param profile: a shipped profile's name, a profile file's path (``.yml``/``.yaml`` or with a path separator;
        MuJoCo's if it has a top-level ``mujoco:`` section), or a loaded profile.
    :raises ValueError: for a name that is neither simulator's (listing both kinds' names), a missing or unreadable
        file, or an argument that is none of these.
    """
    from mac_envs.mujoco_robots import MujocoProfile
    from mac_envs.platform import read_yaml
    from mac_envs.robots import Profile

    if isinstance(profile, MujocoProfile):
        return MUJOCO
    if isinstance(profile, Profile):
        return OURS
    if not isinstance(profile, (str, os.PathLike)) or not str(profile):
        raise ValueError(
            f"expected a robot profile: a shipped profile's name, a .yml path or a loaded profile, got {profile!r}"
        )
    text = str(profile)
    if isinstance(profile, os.PathLike) or _is_path(text):
        data = read_yaml(Path(text))  # a missing file or a key given twice: a ValueError naming the file
        return MUJOCO if isinstance(data, dict) and MUJOCO_SECTION in data else OURS
    known = known_robots()
    for simulator, names in known.items():
        if text in names:
            return simulator
    raise ValueError(
        f"unknown robot profile {text!r}: expected one of our simulator's ({', '.join(known[OURS])}) or a MuJoCo "
        f"profile ({', '.join(known[MUJOCO])}), or a profile file's path (.yml)"
    )


def load_robot_profile(profile: Any) -> Any:
    """A robot profile of either simulator, loaded and validated by that simulator's loader
    (:func:`mac_envs.robots.load_profile` or :func:`mac_envs.mujoco_robots.load_mujoco_profile`).

    :param profile: see :func:`simulator_of`; a loaded profile is returned as it is.
    :return: a :class:`mac_envs.robots.Profile` or a :class:`mac_envs.mujoco_robots.MujocoProfile` (both expose the
        platform sections, ``name``, ``camera``, ``base``, ..., and ``source``, the file it came from).
    :raises ValueError: as :func:`simulator_of`, and for any bad field (naming the file and the field).
    """
    if simulator_of(profile) == MUJOCO:
        from mac_envs.mujoco_robots import load_mujoco_profile

        return load_mujoco_profile(profile)
    from mac_envs.robots import load_profile

    return load_profile(profile)


def robot_label(profile: Any) -> str:
    """How a report labels the robot: ``"simulated"`` (our simulator) or ``"simulated in MuJoCo"``.

    :param profile: see :func:`simulator_of`.
    """
    return LABELS[simulator_of(profile)]


def make_robot(
    profile: Any,
    bearing_deg: float = 0.0,
    distance_m: float | None = None,
    seed: int | None = 0,
    *,
    landmark_xy: tuple[float, float] | None = None,
    pan_deg: float = 0.0,
    tilt_deg: float | None = None,
) -> Any:
    """The robot of ``profile`` placed for a start: a :class:`~mac_envs.mujoco_robots.MujocoRobot` for a MuJoCo
    profile, else a :class:`~mac_envs.robots.SimulatedRobot`, at the origin heading along x with its simulator's
    default room around the landmark. Free it with :func:`close_robot`.

    :param profile: see :func:`simulator_of`.
    :param bearing_deg: the landmark's bearing from the robot, degrees, positive left.
    :param distance_m: the robot's pose to the landmark's centre, metres; None: the simulator's default (1.5 m).
    :param seed: the robot's noise seed.
    :param landmark_xy: the landmark's position instead of ``bearing_deg`` and ``distance_m`` (world metres).
    :param pan_deg: the head's initial pan.
    :param tilt_deg: its initial tilt; None aims the camera at the landmark.
    :raises ValueError: for a bad profile, or a start the robot refuses (naming the value).
    """
    loaded = load_robot_profile(profile)
    options: dict[str, Any] = {"seed": seed, "pan_deg": pan_deg, "tilt_deg": tilt_deg}
    mujoco = simulator_of(loaded) == MUJOCO
    if mujoco:
        from mac_envs.mujoco_robots import MujocoRobot as robot_class
        from mac_envs.mujoco_robots import Scene as room
    else:
        from mac_envs.robots import SimulatedRobot as robot_class
        from mac_envs.robots import World as room
    if landmark_xy is not None:
        x, y = (float(v) for v in landmark_xy)
        if not (math.isfinite(x) and math.isfinite(y)) or math.hypot(x, y) == 0:
            raise ValueError(f"landmark_xy must be a finite point (metres) other than the origin, got {landmark_xy!r}")
        options["scene" if mujoco else "world"] = room.around(x, y)
    else:
        options["landmark_bearing_deg"] = bearing_deg
        if distance_m is not None:
            options["landmark_distance_m"] = distance_m
    return robot_class(loaded, **options)


def close_robot(robot: Any) -> None:
    """Free what ``robot`` holds (a MuJoCo robot's OpenGL renderer); a robot without ``close`` holds nothing."""
    close = getattr(robot, "close", None)
    if callable(close):
        close()


def camera_test_robot(profile, bearing_deg: float, seed: int, tilt_steps: int | None = None, pan_offset=None):
    """A robot of either simulator set up for the camera test: the landmark at ``bearing_deg`` seen from the pan
    axis, 1.5 m away, the camera panned so the landmark is in view off-centre (where the pan range allows) and a
    number of tilt steps off it (both drawn from ``seed`` and ``bearing_deg`` together unless given: every
    (bearing, seed) is a start of its own, so no two bearings share their trials).

    Bearings are about the pan axis because the camera test is about the head: a camera mounted forward of
    the body centre (the Aibo's nose, 12.5 cm) sees a landmark at 90 deg from the body centre at 95 deg. The tilt
    steps are the head's own camera actions (through MuJoCo's actuators on a MuJoCo robot).

    :param profile: see :func:`simulator_of`.
    :param bearing_deg: the landmark's bearing about the pan axis, degrees, positive left.
    :param seed: the robot's noise seed and (with the bearing) the draws' seed.
    :param tilt_steps: tilt steps off the landmark (positive: up); None: drawn.
    :param pan_offset: the camera's pan off the landmark's bearing, degrees; None: drawn.
    """
    profile = load_robot_profile(profile)
    camera = profile.camera
    rng = np.random.default_rng([10_000 + int(seed), round((float(bearing_deg) + 360.0) * 1000)])
    side = np.sign(bearing_deg) if bearing_deg else rng.choice((-1.0, 1.0))
    offset = side * rng.uniform(0.15, 0.4) * camera.hfov_deg if pan_offset is None else pan_offset
    n = int(0.35 * camera.vfov_deg / camera.tilt_step_deg)
    steps = int(rng.integers(-n, n + 1)) if tilt_steps is None else int(tilt_steps)
    rad = math.radians(bearing_deg)
    landmark = (
        camera.forward_offset_m + CAMERA_TEST_DISTANCE_M * math.cos(rad),
        CAMERA_TEST_DISTANCE_M * math.sin(rad),
    )
    low, high = camera.pan_range_deg
    pan = float(np.clip(bearing_deg - offset, low, high))
    robot = make_robot(profile, seed=seed, landmark_xy=landmark, pan_deg=pan)
    for _ in range(abs(steps)):
        robot.command_pan_tilt(TILT_UP if steps > 0 else TILT_DOWN)
    return robot
