"""sb3-mac: the Modular Actor-Critic of Muse & Wermter (2009) as a Stable-Baselines3 extension."""

import mac_envs  # noqa: F401  (registers CameraGrid-v0 and NavigationGrid-v0)
from sb3_mac.callbacks import ExhaustiveEvalCallback
from sb3_mac.evaluation import ExhaustiveResult, evaluate_exhaustive
from sb3_mac.foster_ac import FosterAC
from sb3_mac.place_cells import PlaceCellExtractor, PlaceCells
from sb3_mac.policies import PlaceCellPolicy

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
