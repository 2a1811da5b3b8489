"""sb3-mac: the Modular Actor-Critic of Muse & Wermter (2009) as a Stable-Baselines3 extension."""

import mac_envs  # noqa: F401  (registers CameraGrid-v0 and NavigationGrid-v0)

__version__ = "0.1.0"
