"""The MAC layer (platform-independent): recognition, search, mappings, coupling, the controller.

It reads a robot only through :class:`sb3_mac.mac.robot.Robot` (four operations and a
profile) and uses trained units only through ``predict``. The fine-tuning envs on a simulated robot,
``RobotCamera-v0`` and ``RobotNavigation-v0``, are an experiment: :mod:`sb3_mac.experiments.robot_envs`.
"""

from sb3_mac.mac.controller import COUPLINGS, AlignRecord, MACController, MACRecord, Trajectory
from sb3_mac.mac.mappings import CameraMapping, NavigationMapping
from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import Robot
from sb3_mac.mac.search import SearchResult, search
from sb3_mac.mac.veto import LossPredictor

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
