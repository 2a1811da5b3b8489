"""The bounds of the robot tests: the best a MAC run can do, given the geometry and the grids.

- The goal-entry distance (cm) is the robot's (a run's excess is its final distance minus it):
  :meth:`MACController.goal_entry_cm` asks the robot (``robot.goal_entry_distance_cm(tilt)``,
  :func:`mac_envs.platform.goal_entry_distance_cm`) at the tilt where the centred landmark first maps into
  the navigation unit's goal row, :attr:`NavigationMapping.goal_tilt_boundary_deg`.
- The pixel floor (:func:`pixel_floor`) is the camera test's: the camera unit stops as soon as
  the landmark's centre is inside the goal node, so the mean final pixel error is set by the
  goal node's region in the mapping (:meth:`CameraMapping.goal_region_px`: the paper's uniform cut's
  cell, which shrinks with the grid, or our goal band, 1.5 steps' image shift wide whatever the grid) and by
  how far one pan/tilt step shifts the image.
"""

from __future__ import annotations

import numpy as np

from sb3_mac.mac.mappings import CameraMapping


def pixel_floor(mapping: CameraMapping, shift_px: tuple[float, float], samples: int = 4000, seed: int = 0) -> float:
    """The mean pixel error at which an ideal camera unit stops.

    The landmark starts uniformly over the image; along each axis it moves by whole steps of
    ``shift_px`` towards the centre until its centre is inside the goal node, and stays where
    it is if it starts inside. The figure is the mean distance from the image centre then.

    :param mapping: the camera mapping (image size and grid).
    :param shift_px: the image shift ``(dx, dy)`` of one pan and one tilt step.
    """
    rng = np.random.default_rng(seed)
    width, height = mapping.image_size
    left, top, right, bottom = mapping.goal_region_px()
    offsets = []
    for size, half, shift in ((width, (right - left) / 2, shift_px[0]), (height, (bottom - top) / 2, shift_px[1])):
        start = rng.uniform(-size / 2, size / 2, samples)
        outside = np.abs(start) > half
        # whole steps needed to get inside [-half, half]
        steps = np.ceil((np.abs(start) - half) / shift)
        final = np.where(outside, np.sign(start) * (np.abs(start) - steps * shift), start)
        offsets.append(final)
    return float(np.mean(np.hypot(*offsets)))
