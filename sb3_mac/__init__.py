"""sb3-mac: the Modular Actor-Critic of Muse & Wermter (2009) as a Stable-Baselines3 extension.

The algorithm needs no env: ``import mac_envs`` registers ``CameraGrid-v0`` and
``NavigationGrid-v0`` (``gym.make("mac_envs:CameraGrid-v0")`` does it by itself).
"""

from sb3_mac.callbacks import ExhaustiveEvalCallback
from sb3_mac.evaluation import ExhaustiveResult, evaluate_exhaustive
from sb3_mac.foster_ac import FosterAC, PlaceCellPolicy
from sb3_mac.place_cells import PlaceCellExtractor, PlaceCells

__version__ = "0.1.0"

__all__ = [
    "ExhaustiveEvalCallback",
    "ExhaustiveResult",
    "FosterAC",
    "PlaceCellExtractor",
    "PlaceCellPolicy",
    "PlaceCells",
    "evaluate_exhaustive",
]
