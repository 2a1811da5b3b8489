"""Pictures of a place-cell network's critic and greedy policy over its 2-D grid, numpy only.

FosterAC logs them to TensorBoard at every dump, so a user can watch the value
spread out from the goal and the arrows turn towards it.
"""

from __future__ import annotations

import numpy as np

#: One colour per action (tab10's first four).
ACTION_COLOURS = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40]], dtype=np.uint8)


def _upscale(image: np.ndarray, pixels: int) -> np.ndarray:
    return np.repeat(np.repeat(image, pixels, axis=0), pixels, axis=1)


def critic_map(values: np.ndarray, grid: tuple[int, int], pixels: int = 8) -> np.ndarray:
    """The critic's weights as a heat map, dark (low) to yellow (high), ``(gy*pixels, gx*pixels, 3)`` uint8.

    :param values: one value per cell, row-major with x fastest (``n_cells,``).
    :param grid: ``(gx, gy)``.
    :param pixels: pixels per cell.
    """
    gx, gy = grid
    v = np.asarray(values, dtype=np.float64).reshape(gy, gx)
    span = v.max() - v.min()
    t = (v - v.min()) / span if span > 0 else np.zeros_like(v)
    # A short dark-blue -> teal -> yellow ramp, close to viridis.
    stops = np.array([[68, 1, 84], [33, 145, 140], [253, 231, 37]], dtype=np.float64)
    position = t * (len(stops) - 1)
    lower = np.clip(np.floor(position).astype(int), 0, len(stops) - 2)
    frac = (position - lower)[..., None]
    rgb = stops[lower] * (1 - frac) + stops[lower + 1] * frac
    return _upscale(rgb.astype(np.uint8), pixels)


def greedy_action_map(actor_weights: np.ndarray, grid: tuple[int, int], pixels: int = 8) -> np.ndarray:
    """The greedy action of every cell, one colour per action (:data:`ACTION_COLOURS`), uint8 HWC.

    Cells whose actor weights are all equal (never trained) are grey.

    :param actor_weights: ``(n_actions, n_cells)``.
    :param grid: ``(gx, gy)``.
    :param pixels: pixels per cell.
    """
    gx, gy = grid
    z = np.asarray(actor_weights)
    greedy = z.argmax(axis=0)
    untrained = np.ptp(z, axis=0) == 0
    colours = np.vstack([ACTION_COLOURS, np.full((max(0, len(z) - len(ACTION_COLOURS)), 3), 0, np.uint8)])
    rgb = colours[greedy]
    rgb[untrained] = 160
    return _upscale(rgb.reshape(gy, gx, 3), pixels)


def value_and_policy_image(critic_weights: np.ndarray, actor_weights: np.ndarray, grid: tuple[int, ...]) -> np.ndarray:
    """The critic map and the greedy-action map side by side, with a white gap: uint8 HWC."""
    if len(grid) != 2:
        raise ValueError(f"value maps need a 2-D place-cell grid, got {grid}")
    pixels = max(2, 160 // max(grid))
    left = critic_map(critic_weights, grid, pixels)
    right = greedy_action_map(actor_weights, grid, pixels)
    gap = np.full((left.shape[0], pixels, 3), 255, dtype=np.uint8)
    return np.concatenate([left, gap, right], axis=1)
