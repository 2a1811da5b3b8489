"""The paper's two training simulators as Gymnasium environments.

Importing this package (installed as ``mac_envs``) registers ``CameraGrid-v0`` and
``NavigationGrid-v0``, so ``gym.make("mac_envs:CameraGrid-v0")`` works in a fresh
interpreter without any import first.

The robot envs ``RobotCamera-v0`` and ``RobotNavigation-v0`` are an experiment built on the MAC layer, which
this package never imports: they live in ``sb3_mac.experiments.robot_envs``, and
``gym.make("sb3_mac.experiments.robot_envs:RobotCamera-v0")`` makes one. Here the two ids hold placeholders
whose entry point raises an error naming that id (:data:`ROBOT_ENV_IDS`); importing
``sb3_mac.experiments.robot_envs`` replaces them with the envs.

:class:`GridVecEnv` and :func:`make_grid_vec_env` (a batched SB3 VecEnv of the
simulators) are imported on first use, so that ``gym.make`` does not import SB3 and torch.
"""

from gymnasium.envs.registration import register, registry

from mac_envs.camera_grid import CameraGridEnv
from mac_envs.contract import CAMERA_GRIDS, NAVIGATION_GRIDS  # the paper's sizes (Tables 3 and 4)
from mac_envs.grid_env import (
    MAX_NODES,
    GridLandmarkEnv,
    GridTables,
    check_grid,
    default_max_episode_steps,
    transition,
)
from mac_envs.navigation_grid import NavigationGridEnv

# Time limits are enforced inside the envs (their default depends on the grid), so no
# TimeLimit wrapper is registered. gym.make(..., max_episode_steps=N) still adds one.
#
# gym.make adds no PassiveEnvChecker by default (disable_env_checker=True). That wrapper checks
# the first reset and step against the spaces, which the test suite does in full with
# gymnasium's check_env; and in gymnasium 1.4 it marks the reset checked before calling it, so
# a first reset that raises (a bad start) leaves it with no data to compare the first step
# with, and every later step fails with "TypeError: cannot unpack non-iterable NoneType".
# gym.make(..., disable_env_checker=False) still adds it, with that flaw.
for _env_id, _entry_point in (
    ("CameraGrid-v0", "mac_envs.camera_grid:CameraGridEnv"),
    ("NavigationGrid-v0", "mac_envs.navigation_grid:NavigationGridEnv"),
):
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point, disable_env_checker=True)

#: The robot envs' ids, each with the ``gym.make`` id that makes it (the module that registers it).
ROBOT_ENV_IDS = {
    "RobotCamera-v0": "sb3_mac.experiments.robot_envs:RobotCamera-v0",
    "RobotNavigation-v0": "sb3_mac.experiments.robot_envs:RobotNavigation-v0",
}
#: The placeholders' entry point (each id passes itself as ``env_id``).
ROBOT_ENV_PLACEHOLDER = "mac_envs:_robot_env_elsewhere"


def _robot_env_elsewhere(*_args, env_id: str = "", **_kwargs):
    """The placeholder entry point of a robot env's id: an error that names the id that works."""
    import gymnasium as gym

    raise gym.error.NameNotFound(
        f"{env_id} is not a mac_envs env: the robot envs are built on the MAC layer (sb3_mac), which mac_envs "
        f"never imports. Make it with gym.make({ROBOT_ENV_IDS[env_id]!r}, ...), or import "
        f"sb3_mac.experiments.robot_envs first."
    )


for _env_id in ROBOT_ENV_IDS:
    if _env_id not in registry:
        register(id=_env_id, entry_point=ROBOT_ENV_PLACEHOLDER, kwargs={"env_id": _env_id}, disable_env_checker=True)

_LAZY = {"GridVecEnv", "make_grid_vec_env"}


def __getattr__(name: str):
    if name in _LAZY:
        from mac_envs import grid_vec_env

        return getattr(grid_vec_env, name)
    raise AttributeError(f"module 'mac_envs' has no attribute {name!r}")


__all__ = [
    "CAMERA_GRIDS",
    "MAX_NODES",
    "NAVIGATION_GRIDS",
    "ROBOT_ENV_IDS",
    "CameraGridEnv",
    "GridLandmarkEnv",
    "GridTables",
    "GridVecEnv",
    "NavigationGridEnv",
    "check_grid",
    "default_max_episode_steps",
    "make_grid_vec_env",
    "transition",
]
