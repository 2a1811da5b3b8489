"""The MuJoCo platform: robots simulated in a physics engine that nobody here wrote, behind the same robot
interface (:class:`mac_envs.platform.Robot`) as our own simulator's (installed as ``mac_envs.mujoco_robots``).

- :func:`load_mujoco_profile` reads a MuJoCo robot's YAML profile (``"mujoco-peoplebot"``, ``"mujoco-minibot"``
  or a path): the platform sections every robot has, plus a ``mujoco`` section with the MJCF's physical values.
- :func:`scene_mjcf` generates the MJCF of the robot in its room (:class:`Scene`).
- :class:`MujocoRobot` drives it through MuJoCo's actuators and renders its camera with MuJoCo, headless
  (:func:`load_mujoco` picks EGL, else OSMesa).

Independent of our simulator (``mac_envs.robots``): only the platform contract and the action indices are shared.
``mujoco`` itself is imported on first use (sb3-mac's ``mujoco`` extra installs it). Nothing here imports ``sb3_mac``.
"""

from mac_envs.mujoco_robots.backend import HEADLESS_BACKENDS, HeadlessRenderingError, choose_backend, load_mujoco
from mac_envs.mujoco_robots.mjcf import Scene, scene_mjcf
from mac_envs.mujoco_robots.profile import (
    MujocoProfile,
    known_mujoco_profiles,
    load_mujoco_profile,
    mujoco_profile_from_dict,
    mujoco_profile_path,
)
from mac_envs.mujoco_robots.robot import DEFAULT_LANDMARK_DISTANCE_M, MujocoRobot

__all__ = [
    "DEFAULT_LANDMARK_DISTANCE_M",
    "HEADLESS_BACKENDS",
    "HeadlessRenderingError",
    "MujocoProfile",
    "MujocoRobot",
    "Scene",
    "choose_backend",
    "known_mujoco_profiles",
    "load_mujoco",
    "load_mujoco_profile",
    "mujoco_profile_from_dict",
    "mujoco_profile_path",
    "scene_mjcf",
]
