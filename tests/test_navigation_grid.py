"""Tests of ``NavigationGrid-v0`` against Muse & Wermter (2009), Table 2.

The expected moves are written out here from Table 2 and the env's documented
index directions (pan ``p``: pan left is ``p - 1``, pan right ``p + 1``, the
landmark is left when ``p < nx // 2``, ahead when ``p == nx // 2``, right
otherwise; tilt ``t``: tilt down is ``t + 1``, tilt up ``t - 1``), not imported
from the package, so a wrong rule table in ``mac_envs`` makes these tests fail:

| action       | left      | ahead     | right     |
|--------------|-----------|-----------|-----------|
| forward      | pan left  | tilt down | pan right |
| backward     | pan right | tilt up   | pan left  |
| rotate left  | pan right | pan right | pan right |
| rotate right | pan left  | pan left  | pan left  |
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mac_envs  # noqa: F401  (registers the ids)

ENV_ID = "mac_envs:NavigationGrid-v0"
FORWARD, BACKWARD, ROTATE_LEFT, ROTATE_RIGHT = 0, 1, 2, 3


def paper_navigation_target(node: tuple[int, int], action: int, nx: int) -> tuple[int, int]:
    """Table 2: the (pan, tilt) node after a robot action (maybe off the grid)."""
    p, t = node
    pan_left, pan_right = (p - 1, t), (p + 1, t)
    tilt_down, tilt_up = (p, t + 1), (p, t - 1)
    centre = nx // 2
    side = "left" if p < centre else ("ahead" if p == centre else "right")
    table = {
        FORWARD: {"left": pan_left, "ahead": tilt_down, "right": pan_right},
        BACKWARD: {"left": pan_right, "ahead": tilt_up, "right": pan_left},
        ROTATE_LEFT: {"left": pan_right, "ahead": pan_right, "right": pan_right},
        ROTATE_RIGHT: {"left": pan_left, "ahead": pan_left, "right": pan_left},
    }
    return table[action][side]


def make(grid=(9, 7), **kwargs):
    return gym.make(ENV_ID, grid=grid, **kwargs)


def step_from(env, start, action):
    env.reset(seed=0, options={"start": start})
    return env.step(action)


# ----------------------------------------------------------------------------- goal


@pytest.mark.parametrize(
    ("grid", "goal"),
    [
        ((5, 5), (2, 4)),
        ((9, 7), (4, 6)),
        ((11, 11), (5, 10)),
        ((17, 13), (8, 12)),
        ((21, 21), (10, 20)),
        ((33, 25), (16, 24)),
        ((3, 3), (1, 2)),
        ((10, 10), (5, 9)),
        ((6, 4), (3, 3)),
    ],
)
def test_default_goal_is_centre_column_last_row(grid, goal):
    env = make(grid)
    env.reset(seed=0)
    assert env.unwrapped.goal == goal
    assert env.unwrapped.goal_tilt == grid[1] - 1
    assert env.unwrapped.tables.nodes[env.unwrapped.tables.goal_index] == goal


@pytest.mark.parametrize("grid", [(9, 7), (10, 10), (5, 5)])
def test_goal_tilt_kwarg(grid):
    nx, ny = grid
    for goal_tilt in range(ny):
        env = make(grid, goal_tilt=goal_tilt)
        _, info = env.reset(seed=0)
        assert env.unwrapped.goal == (nx // 2, goal_tilt)
        # Reaching it terminates: from the centre column, forward is tilt +1 and backward tilt -1.
        below = (nx // 2, goal_tilt - 1) if goal_tilt > 0 else (nx // 2, goal_tilt + 1)
        env.reset(options={"start": below})
        _, reward, terminated, _, info = env.step(0 if goal_tilt > 0 else 1)
        assert (terminated, reward, info["node"]) == (True, 1.0, (nx // 2, goal_tilt))


def test_defaults():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    assert env.unwrapped.grid == (21, 21)
    assert env.unwrapped.goal == (10, 20)
    assert env.unwrapped.max_episode_steps == 4 * (21 + 21)


@pytest.mark.parametrize(
    ("goal_tilt", "pattern"),
    [
        (-1, r"0\.\.6.*got -1\b"),
        (7, r"0\.\.6.*got 7\b"),
        (100, r"0\.\.6.*got 100\b"),
        (1.5, r"0\.\.6.*got 1\.5\b"),
        ("3", r"0\.\.6.*got '3'"),
        (True, r"0\.\.6.*got True\b"),
    ],
)
def test_bad_goal_tilt(goal_tilt, pattern):
    with pytest.raises(ValueError, match=pattern):
        make((9, 7), goal_tilt=goal_tilt)


def test_goal_tilt_none_means_default():
    assert make((9, 7), goal_tilt=None).unwrapped.goal == (4, 6)


# ------------------------------------------------------------------- action effects

# 9x7 grid: pan p in 0..8 with centre column 4; tilt t in 0..6; default goal (4, 6).
# (start, action, expected node, landmark lost), written out by hand from Table 2.
LOST = True
CASES_9X7 = [
    # interior, landmark left (p = 2 < 4)
    ((2, 3), FORWARD, (1, 3), False),
    ((2, 3), BACKWARD, (3, 3), False),
    ((2, 3), ROTATE_LEFT, (3, 3), False),
    ((2, 3), ROTATE_RIGHT, (1, 3), False),
    # interior, landmark just left of centre (p = 3)
    ((3, 3), FORWARD, (2, 3), False),
    ((3, 3), BACKWARD, (4, 3), False),
    # interior, landmark ahead (p = 4)
    ((4, 3), FORWARD, (4, 4), False),
    ((4, 3), BACKWARD, (4, 2), False),
    ((4, 3), ROTATE_LEFT, (5, 3), False),
    ((4, 3), ROTATE_RIGHT, (3, 3), False),
    # interior, landmark just right of centre (p = 5)
    ((5, 3), FORWARD, (6, 3), False),
    ((5, 3), BACKWARD, (4, 3), False),
    # interior, landmark right (p = 6)
    ((6, 3), FORWARD, (7, 3), False),
    ((6, 3), BACKWARD, (5, 3), False),
    ((6, 3), ROTATE_LEFT, (7, 3), False),
    ((6, 3), ROTATE_RIGHT, (5, 3), False),
    # left edge p = 0 (landmark left)
    ((0, 3), FORWARD, (0, 3), LOST),
    ((0, 3), BACKWARD, (1, 3), False),
    ((0, 3), ROTATE_LEFT, (1, 3), False),
    ((0, 3), ROTATE_RIGHT, (0, 3), LOST),
    # right edge p = 8 (landmark right)
    ((8, 3), FORWARD, (8, 3), LOST),
    ((8, 3), BACKWARD, (7, 3), False),
    ((8, 3), ROTATE_LEFT, (8, 3), LOST),
    ((8, 3), ROTATE_RIGHT, (7, 3), False),
    # top edge t = 0
    ((4, 0), FORWARD, (4, 1), False),
    ((4, 0), BACKWARD, (4, 0), LOST),
    ((4, 0), ROTATE_LEFT, (5, 0), False),
    ((4, 0), ROTATE_RIGHT, (3, 0), False),
    ((2, 0), FORWARD, (1, 0), False),
    ((2, 0), BACKWARD, (3, 0), False),
    ((6, 0), FORWARD, (7, 0), False),
    ((6, 0), BACKWARD, (5, 0), False),
    # bottom edge t = 6 (its centre node (4, 6) is the goal)
    ((3, 6), FORWARD, (2, 6), False),
    ((3, 6), BACKWARD, (4, 6), False),
    ((3, 6), ROTATE_LEFT, (4, 6), False),
    ((3, 6), ROTATE_RIGHT, (2, 6), False),
    ((5, 6), FORWARD, (6, 6), False),
    ((5, 6), BACKWARD, (4, 6), False),
    ((5, 6), ROTATE_LEFT, (6, 6), False),
    ((5, 6), ROTATE_RIGHT, (4, 6), False),
    # corners
    ((0, 0), FORWARD, (0, 0), LOST),
    ((0, 0), BACKWARD, (1, 0), False),
    ((0, 0), ROTATE_LEFT, (1, 0), False),
    ((0, 0), ROTATE_RIGHT, (0, 0), LOST),
    ((8, 0), FORWARD, (8, 0), LOST),
    ((8, 0), BACKWARD, (7, 0), False),
    ((8, 0), ROTATE_LEFT, (8, 0), LOST),
    ((8, 0), ROTATE_RIGHT, (7, 0), False),
    ((0, 6), FORWARD, (0, 6), LOST),
    ((0, 6), BACKWARD, (1, 6), False),
    ((0, 6), ROTATE_LEFT, (1, 6), False),
    ((0, 6), ROTATE_RIGHT, (0, 6), LOST),
    ((8, 6), FORWARD, (8, 6), LOST),
    ((8, 6), BACKWARD, (7, 6), False),
    ((8, 6), ROTATE_LEFT, (8, 6), LOST),
    ((8, 6), ROTATE_RIGHT, (7, 6), False),
]

# 9x7 grid with goal_tilt=3 (goal (4, 3)): the bottom centre node is a normal start.
CASES_9X7_GOAL_TILT_3 = [
    ((4, 6), FORWARD, (4, 6), LOST),
    ((4, 6), BACKWARD, (4, 5), False),
    ((4, 6), ROTATE_LEFT, (5, 6), False),
    ((4, 6), ROTATE_RIGHT, (3, 6), False),
    ((4, 5), FORWARD, (4, 6), False),
    ((4, 4), BACKWARD, (4, 3), False),  # too close: backward moves towards the goal
]


@pytest.mark.parametrize(("start", "action", "expected", "lost"), CASES_9X7)
def test_action_effect_9x7(start, action, expected, lost):
    env = make((9, 7))
    obs, reward, terminated, _, info = step_from(env, start, action)
    assert info["node"] == expected
    assert info["landmark_lost"] is lost
    assert terminated is (expected == (4, 6))
    assert reward == (1.0 if expected == (4, 6) else 0.0)
    np.testing.assert_array_equal(obs, np.array([expected[0] / 8, expected[1] / 6], dtype=np.float32))


@pytest.mark.parametrize(("start", "action", "expected", "lost"), CASES_9X7_GOAL_TILT_3)
def test_action_effect_9x7_goal_tilt(start, action, expected, lost):
    env = make((9, 7), goal_tilt=3)
    _, reward, terminated, _, info = step_from(env, start, action)
    assert info["node"] == expected
    assert info["landmark_lost"] is lost
    assert terminated is (expected == (4, 3))
    assert reward == (1.0 if expected == (4, 3) else 0.0)


def test_hand_written_cases_agree_with_paper_rule():
    # Guards the oracle used by the exhaustive test below against the hand-written tables.
    for start, action, expected, lost in CASES_9X7 + CASES_9X7_GOAL_TILT_3:
        target = paper_navigation_target(start, action, 9)
        off = not (0 <= target[0] < 9 and 0 <= target[1] < 7)
        assert off is lost
        assert (start if off else target) == expected


@pytest.mark.parametrize(
    ("grid", "goal_tilt"),
    [((3, 3), None), ((5, 5), None), ((9, 7), None), ((9, 7), 2), ((6, 4), None), ((10, 10), 0), ((11, 11), 7)],
)
def test_action_effect_every_node(grid, goal_tilt):
    nx, ny = grid
    env = make(grid, goal_tilt=goal_tilt)
    goal = env.unwrapped.goal
    for t in range(ny):
        for p in range(nx):
            if (p, t) == goal:
                continue
            for action in range(4):
                target = paper_navigation_target((p, t), action, nx)
                off = not (0 <= target[0] < nx and 0 <= target[1] < ny)
                expected = (p, t) if off else target
                _, reward, terminated, _, info = step_from(env, (p, t), action)
                assert info["node"] == expected, ((p, t), action)
                assert info["landmark_lost"] is off, ((p, t), action)
                assert terminated is (expected == goal)
                assert reward == (1.0 if expected == goal else 0.0)


# --------------------------------------------------------------------------- goal


@pytest.mark.parametrize("grid", [(5, 5), (9, 7), (21, 21)])
def test_forward_from_far_ahead_reaches_goal(grid):
    nx, ny = grid
    env = make(grid)
    env.reset(seed=0, options={"start": (nx // 2, 0)})
    for t in range(1, ny):
        obs, reward, terminated, truncated, info = env.step(FORWARD)
        assert info["node"] == (nx // 2, t)
        assert reward == (1.0 if t == ny - 1 else 0.0)
        assert terminated is (t == ny - 1)
        assert not truncated
    np.testing.assert_array_equal(obs, np.array([(nx // 2) / (nx - 1), 1.0], dtype=np.float32))


@pytest.mark.parametrize(("grid", "goal_tilt"), [((9, 7), 3), ((9, 7), 0), ((11, 11), 8), ((5, 5), 2)])
def test_backward_from_too_close_reaches_goal(grid, goal_tilt):
    nx, ny = grid
    centre = nx // 2
    env = make(grid, goal_tilt=goal_tilt)
    for start_t in range(goal_tilt + 1, ny):
        env.reset(seed=0, options={"start": (centre, start_t)})
        for t in range(start_t - 1, goal_tilt - 1, -1):
            _, reward, terminated, truncated, info = env.step(BACKWARD)
            assert info["node"] == (centre, t)
            assert not info["landmark_lost"]
            assert reward == (1.0 if t == goal_tilt else 0.0)
            assert terminated is (t == goal_tilt)
            assert not truncated


def test_forward_when_too_close_moves_away():
    env = make((9, 7), goal_tilt=3)
    _, reward, terminated, _, info = step_from(env, (4, 4), FORWARD)
    assert info["node"] == (4, 5)
    assert reward == 0.0
    assert not terminated


def test_rotating_then_forward_reaches_goal_from_the_left():
    # Landmark to the left at the last row: rotate left (pan right) until ahead, then done.
    env = make((9, 7))
    env.reset(seed=0, options={"start": (1, 6)})
    for p in (2, 3, 4):
        _, reward, terminated, _, info = env.step(ROTATE_LEFT)
        assert info["node"] == (p, 6)
        assert terminated is (p == 4)
        assert reward == (1.0 if p == 4 else 0.0)
