"""Tests of ``CameraGrid-v0`` against Muse & Wermter (2009), Fig. 9 and its rules.

The expected moves are written out here from the paper's text, not imported from
the package, so that a wrong rule table in ``mac_envs`` makes these tests fail:

- tilting the camera up adds one to the landmark's y (action 0),
- tilting the camera down subtracts one from y (action 1),
- panning the camera left adds one to x (action 2),
- panning the camera right subtracts one from x (action 3),

with the origin at the top-left node, and a move that would lose the landmark
from view not executed.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mac_envs  # noqa: F401  (registers the ids; gym.make("mac_envs:...") would too)

ENV_ID = "mac_envs:CameraGrid-v0"
TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT = 0, 1, 2, 3


def paper_camera_target(node: tuple[int, int], action: int) -> tuple[int, int]:
    """The paper's rule: where the landmark's node goes under a camera action (maybe off the grid)."""
    x, y = node
    if action == TILT_UP:
        return x, y + 1
    if action == TILT_DOWN:
        return x, y - 1
    if action == PAN_LEFT:
        return x + 1, y
    if action == PAN_RIGHT:
        return x - 1, y
    raise AssertionError(action)


def make(grid=(9, 7), **kwargs):
    return gym.make(ENV_ID, grid=grid, **kwargs)


def step_from(env, start, action):
    env.reset(seed=0, options={"start": start})
    return env.step(action)


# ----------------------------------------------------------------------------- goal


@pytest.mark.parametrize(
    ("grid", "goal"),
    [
        ((20, 20), (10, 10)),
        ((9, 7), (4, 3)),
        ((10, 10), (5, 5)),
        ((5, 5), (2, 2)),
        ((17, 13), (8, 6)),
        ((33, 25), (16, 12)),
        ((3, 3), (1, 1)),
        ((4, 6), (2, 3)),
        ((6, 3), (3, 1)),
    ],
)
def test_goal_is_centre_node(grid, goal):
    env = make(grid)
    env.reset(seed=0)
    assert env.unwrapped.goal == goal
    assert env.unwrapped.tables.nodes[env.unwrapped.tables.goal_index] == goal


def test_defaults():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    assert env.unwrapped.grid == (20, 20)
    assert env.unwrapped.goal == (10, 10)
    assert env.unwrapped.max_episode_steps == 160


# ------------------------------------------------------------------- action effects

# 9x7 grid, goal (4, 3); x in 0..8 (left to right), y in 0..6 (top to bottom).
# (start, action, expected node, landmark lost), written out by hand from the paper.
LOST = True
CASES_9X7 = [
    # interior
    ((2, 2), TILT_UP, (2, 3), False),
    ((2, 2), TILT_DOWN, (2, 1), False),
    ((2, 2), PAN_LEFT, (3, 2), False),
    ((2, 2), PAN_RIGHT, (1, 2), False),
    # left edge x = 0
    ((0, 3), TILT_UP, (0, 4), False),
    ((0, 3), TILT_DOWN, (0, 2), False),
    ((0, 3), PAN_LEFT, (1, 3), False),
    ((0, 3), PAN_RIGHT, (0, 3), LOST),
    # right edge x = 8
    ((8, 3), TILT_UP, (8, 4), False),
    ((8, 3), TILT_DOWN, (8, 2), False),
    ((8, 3), PAN_LEFT, (8, 3), LOST),
    ((8, 3), PAN_RIGHT, (7, 3), False),
    # top edge y = 0
    ((4, 0), TILT_UP, (4, 1), False),
    ((4, 0), TILT_DOWN, (4, 0), LOST),
    ((4, 0), PAN_LEFT, (5, 0), False),
    ((4, 0), PAN_RIGHT, (3, 0), False),
    # bottom edge y = 6
    ((4, 6), TILT_UP, (4, 6), LOST),
    ((4, 6), TILT_DOWN, (4, 5), False),
    ((4, 6), PAN_LEFT, (5, 6), False),
    ((4, 6), PAN_RIGHT, (3, 6), False),
    # top-left corner
    ((0, 0), TILT_UP, (0, 1), False),
    ((0, 0), TILT_DOWN, (0, 0), LOST),
    ((0, 0), PAN_LEFT, (1, 0), False),
    ((0, 0), PAN_RIGHT, (0, 0), LOST),
    # top-right corner
    ((8, 0), TILT_UP, (8, 1), False),
    ((8, 0), TILT_DOWN, (8, 0), LOST),
    ((8, 0), PAN_LEFT, (8, 0), LOST),
    ((8, 0), PAN_RIGHT, (7, 0), False),
    # bottom-left corner
    ((0, 6), TILT_UP, (0, 6), LOST),
    ((0, 6), TILT_DOWN, (0, 5), False),
    ((0, 6), PAN_LEFT, (1, 6), False),
    ((0, 6), PAN_RIGHT, (0, 6), LOST),
    # bottom-right corner
    ((8, 6), TILT_UP, (8, 6), LOST),
    ((8, 6), TILT_DOWN, (8, 5), False),
    ((8, 6), PAN_LEFT, (8, 6), LOST),
    ((8, 6), PAN_RIGHT, (7, 6), False),
]


@pytest.mark.parametrize(("start", "action", "expected", "lost"), CASES_9X7)
def test_action_effect_9x7(start, action, expected, lost):
    env = make((9, 7))
    obs, reward, terminated, truncated, info = step_from(env, start, action)
    assert info["node"] == expected
    assert info["landmark_lost"] is lost
    assert reward == 0.0
    assert not terminated
    assert not truncated
    np.testing.assert_array_equal(obs, np.array([expected[0] / 8, expected[1] / 6], dtype=np.float32))


def test_hand_written_cases_agree_with_paper_rule():
    # Guards the oracle used by the exhaustive test below against the hand-written table.
    for start, action, expected, lost in CASES_9X7:
        target = paper_camera_target(start, action)
        off = not (0 <= target[0] < 9 and 0 <= target[1] < 7)
        assert off is lost
        assert (start if off else target) == expected


@pytest.mark.parametrize("grid", [(3, 3), (5, 5), (9, 7), (10, 10), (4, 6), (7, 4)])
def test_action_effect_every_node(grid):
    nx, ny = grid
    env = make(grid)
    goal = env.unwrapped.goal
    for y in range(ny):
        for x in range(nx):
            if (x, y) == goal:
                continue
            for action in range(4):
                target = paper_camera_target((x, y), action)
                off = not (0 <= target[0] < nx and 0 <= target[1] < ny)
                expected = (x, y) if off else target
                _, reward, terminated, _, info = step_from(env, (x, y), action)
                assert info["node"] == expected, ((x, y), action)
                assert info["landmark_lost"] is off, ((x, y), action)
                assert terminated is (expected == goal)
                assert reward == (1.0 if expected == goal else 0.0)


def test_origin_is_top_left_in_rendering():
    # Tilting up moves the landmark *down* the image, panning left moves it *right*.
    env = make((5, 5), render_mode="ansi")
    env.reset(seed=0, options={"start": (0, 0)})

    def landmark_row_col(text):
        rows = [line.split() for line in text.splitlines()[1:] if line.strip()]
        hits = [(r, c) for r, row in enumerate(rows) for c, cell in enumerate(row) if cell == "L"]
        assert len(hits) == 1
        return hits[0]

    assert landmark_row_col(env.render()) == (0, 0)
    env.step(TILT_UP)
    assert landmark_row_col(env.render()) == (1, 0)
    env.step(PAN_LEFT)
    assert landmark_row_col(env.render()) == (1, 1)


# --------------------------------------------------------------------------- goal


@pytest.mark.parametrize("grid", [(9, 7), (10, 10), (20, 20)])
def test_reaching_goal_from_each_neighbour(grid):
    env = make(grid)
    gx, gy = env.unwrapped.goal
    # neighbour -> the action that moves the landmark from it onto the goal
    moves = {
        (gx, gy - 1): TILT_UP,
        (gx, gy + 1): TILT_DOWN,
        (gx - 1, gy): PAN_LEFT,
        (gx + 1, gy): PAN_RIGHT,
    }
    for start, action in moves.items():
        obs, reward, terminated, truncated, info = step_from(env, start, action)
        assert info["node"] == (gx, gy)
        assert reward == 1.0
        assert terminated
        assert not truncated
        assert not info["landmark_lost"]
        np.testing.assert_array_equal(obs, np.array([gx / (grid[0] - 1), gy / (grid[1] - 1)], dtype=np.float32))


def test_shortest_path_from_corner():
    env = make((9, 7))
    env.reset(seed=0, options={"start": (0, 0)})
    actions = [PAN_LEFT] * 4 + [TILT_UP] * 3  # (0, 0) -> (4, 0) -> (4, 3)
    for i, action in enumerate(actions):
        _, reward, terminated, truncated, info = env.step(action)
        last = i == len(actions) - 1
        assert reward == (1.0 if last else 0.0)
        assert terminated is last
        assert not truncated
    assert info["node"] == (4, 3)


def test_docstring_example():
    env = gym.make("mac_envs:CameraGrid-v0", grid=(9, 7))
    assert env.unwrapped.grid == (9, 7)
    assert env.unwrapped.goal == (4, 3)
    assert env.unwrapped.max_episode_steps == 4 * (9 + 7)
