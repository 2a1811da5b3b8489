"""The platform layer: robot profiles as data and the simulated robot (installed as ``mac_envs.robots``).

- :func:`load_profile` reads one robot's YAML profile (``"peoplebot"``, ``"aibo"``, ``"minibot"``, or a
  path to a new robot's file) into frozen dataclasses, validated.
- :class:`SimulatedRobot` is the simulated hardware behind the MAC controller's robot interface
  (``read_image``, ``read_pan_tilt``, ``command_pan_tilt``, ``command_base``): a ray-cast pinhole camera
  on a pan-tilt head, a base with the profile's motion noise, and a world with one coloured landmark.

Nothing here imports ``sb3_mac``.
"""

from mac_envs.robots.camera import PinholeCamera, camera_rotation
from mac_envs.robots.profile import (
    NoiseProfile,
    Profile,
    SimulatorProfile,
    known_profiles,
    load_profile,
    profile_from_dict,
    profile_path,
    resolve_profile_path,
    with_noise,
)
from mac_envs.robots.simulated_robot import DEFAULT_LANDMARK_DISTANCE_M, SimulatedRobot
from mac_envs.robots.world import LANDMARK_RADIUS_M, LANDMARK_RGB, Box, Cylinder, Sphere, World

__all__ = [
    "DEFAULT_LANDMARK_DISTANCE_M",
    "LANDMARK_RADIUS_M",
    "LANDMARK_RGB",
    "Box",
    "Cylinder",
    "NoiseProfile",
    "PinholeCamera",
    "Profile",
    "SimulatedRobot",
    "SimulatorProfile",
    "Sphere",
    "World",
    "camera_rotation",
    "known_profiles",
    "load_profile",
    "profile_from_dict",
    "profile_path",
    "resolve_profile_path",
    "with_noise",
]
