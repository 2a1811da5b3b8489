"""The MAC layer (platform-independent): recognition, search, mappings, coupling, the controller.

It reads a robot only through :class:`sb3_mac.mac.robot.Robot` (four operations and a
profile) and uses trained units only through ``predict``. Importing it registers the
fine-tuning envs ``RobotCamera-v0`` and ``RobotNavigation-v0`` (:mod:`sb3_mac.mac.robot_envs`),
so ``gym.make("sb3_mac.mac:RobotNavigation-v0", platform="aibo")`` works in a fresh interpreter.
"""

from gymnasium.envs.registration import register, registry

from sb3_mac.mac.controller import COUPLINGS, AlignRecord, MACController, MACRecord, Trajectory
from sb3_mac.mac.mappings import CameraMapping, NavigationMapping
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import Robot
from sb3_mac.mac.search import SearchResult, search
from sb3_mac.mac.veto import LossPredictor

for _env_id, _entry_point in (
    ("RobotCamera-v0", "sb3_mac.mac.robot_envs:RobotCameraEnv"),
    ("RobotNavigation-v0", "sb3_mac.mac.robot_envs:RobotNavigationEnv"),
):
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point)

__all__ = [
    "COUPLINGS",
    "AlignRecord",
    "CameraMapping",
    "Detection",
    "LandmarkRecognizer",
    "LossPredictor",
    "MACController",
    "MACRecord",
    "NavigationMapping",
    "Robot",
    "SearchResult",
    "Trajectory",
    "search",
]
