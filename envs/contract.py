"""The contract that platform independence rests on, defined once.

Everything that the grid simulators, the trained units, the MAC layer, every robot (simulated or
real) and the experiments must agree on lives here and nowhere else:

- the two units' **action indices** (Fig. 6 and 7 of Muse & Wermter, 2009): a trained unit's action
  goes straight through to the robot, so the camera's "tilt up" must be index 0 on the grid
  (Fig. 9) and on every robot;
- the **observation normalisation** of a node, ``(x / (nx - 1), y / (ny - 1))``;
- the paper's **grid sizes** (Tables 3 and 4) and its **gammas**;
- the two **roles** and the env id each one trains on;
- the **budgets and tick limits**: the paper's 60 s camera budget, and the named tick limits of a
  full MAC run.

This module imports nothing of the project (and nothing but numpy), so every layer may use it.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

# ------------------------------------------------------------------------------------------- actions
#: Camera action indices (``CameraGrid-v0``, Fig. 9): the landmark moves down, up, right, left in the image.
TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT = 0, 1, 2, 3
#: Base action indices (``NavigationGrid-v0``, Table 2).
FORWARD, BACKWARD, ROTATE_LEFT, ROTATE_RIGHT = 0, 1, 2, 3
#: The actions' names, by index.
CAMERA_ACTION_NAMES = ("tilt up", "tilt down", "pan left", "pan right")
BASE_ACTION_NAMES = ("forward", "backward", "rotate left", "rotate right")
#: Both units have four actions.
N_ACTIONS = 4

# ------------------------------------------------------------------------------------------- roles
#: The two units of the MAC architecture.
CAMERA, NAVIGATION = "camera", "navigation"
ROLES = (CAMERA, NAVIGATION)
#: The env each role's unit trains on.
ENV_IDS = MappingProxyType({CAMERA: "CameraGrid-v0", NAVIGATION: "NavigationGrid-v0"})

# -------------------------------------------------------------------------------------- the paper
#: The paper's camera-network sizes (Table 3) and navigation-network sizes (Table 4), ``(nx, ny)``.
CAMERA_GRIDS = ((5, 5), (9, 7), (10, 10), (17, 13), (20, 20), (33, 25))
NAVIGATION_GRIDS = ((5, 5), (9, 7), (11, 11), (17, 13), (21, 21), (33, 25))
#: The paper's gammas ("Testing of the MAC Architecture"), five networks each.
PAPER_GAMMAS = (0.6, 0.7, 0.9)

# ------------------------------------------------------------------------------ budgets and limits
#: The camera test's budget (Tables 5-11): a trial fails if the camera is not aligned within 60 s.
CAMERA_TEST_SECONDS = 60.0
#: The tick limit of one full MAC run in the robot tests and the reproduction (Tables 12-14).
ROBOT_TEST_MAX_TICKS = 1500
#: The tick limit of one full MAC run driven by ``python -m sb3_mac.drive`` and the controller's default.
DRIVE_MAX_TICKS = 3000


def camera_budget_ticks(slew_deg_per_s: float, pan_step_deg: float, tilt_step_deg: float) -> int:
    """Ticks equivalent to the paper's 60 s camera budget: as many camera steps as the head slews in 60 s.

    :param slew_deg_per_s: the head's slowest axis speed.
    :param pan_step_deg: the angle of one pan action.
    :param tilt_step_deg: the angle of one tilt action.
    :return: the tick budget, at least 1.
    """
    for name, value in (("slew_deg_per_s", slew_deg_per_s), ("pan_step_deg", pan_step_deg),
                        ("tilt_step_deg", tilt_step_deg)):  # fmt: skip
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return max(1, int(CAMERA_TEST_SECONDS * slew_deg_per_s / max(pan_step_deg, tilt_step_deg)))


# --------------------------------------------------------------------------------- normalisation
def grid_scale(grid: tuple[int, int]) -> np.ndarray:
    """The divisors of :func:`normalise_node`: ``(nx - 1, ny - 1)`` as float32 (a grid has at least 2 nodes a side)."""
    return np.array([grid[0] - 1, grid[1] - 1], dtype=np.float32)


def normalise_node(node: tuple[int, int], grid: tuple[int, int]) -> np.ndarray:
    """A node's observation as the grid envs give it, and as the MAC layer feeds the units:
    ``(x / (nx - 1), y / (ny - 1))`` as float32, in ``[0, 1]`` on the grid."""
    return (np.asarray(node, dtype=np.float32) / grid_scale(grid)).astype(np.float32)
