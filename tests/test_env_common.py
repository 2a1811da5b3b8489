"""Behaviour shared by ``CameraGrid-v0`` and ``NavigationGrid-v0``: spaces, starts,
seeding, episode ends, info, rendering, registration, checkers and argument errors."""

from __future__ import annotations

import copy
import pickle
import re
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import mac_envs

CAMERA = "mac_envs:CameraGrid-v0"
NAVIGATION = "mac_envs:NavigationGrid-v0"
ENV_IDS = [CAMERA, NAVIGATION]
ENV_CLASSES = {CAMERA: mac_envs.CameraGridEnv, NAVIGATION: mac_envs.NavigationGridEnv}

# The paper's sizes: Table 3 (camera network) and Table 4 (navigation network).
PAPER_CAMERA_GRIDS = [(5, 5), (9, 7), (10, 10), (17, 13), (20, 20), (33, 25)]
PAPER_NAVIGATION_GRIDS = [(5, 5), (9, 7), (11, 11), (17, 13), (21, 21), (33, 25)]
PAPER_CASES = [(CAMERA, g) for g in PAPER_CAMERA_GRIDS] + [(NAVIGATION, g) for g in PAPER_NAVIGATION_GRIDS]


def expected_goal(env_id, grid):
    nx, ny = grid
    return (nx // 2, ny // 2) if env_id == CAMERA else (nx // 2, ny - 1)


def expected_obs(node, grid):
    return np.array([node[0] / (grid[0] - 1), node[1] / (grid[1] - 1)], dtype=np.float32)


def make(env_id, grid=(9, 7), **kwargs):
    return gym.make(env_id, grid=grid, **kwargs)


def start_sequence(env, seed, n):
    starts = [env.reset(seed=seed)[1]["node"]]
    starts += [env.reset()[1]["node"] for _ in range(n - 1)]
    return starts


# ------------------------------------------------------------------- paper sizes


def test_package_lists_the_paper_sizes():
    assert list(mac_envs.CAMERA_GRIDS) == PAPER_CAMERA_GRIDS
    assert list(mac_envs.NAVIGATION_GRIDS) == PAPER_NAVIGATION_GRIDS


@pytest.mark.parametrize(("env_id", "grid"), PAPER_CASES)
def test_paper_sizes_construct_reset_step(env_id, grid):
    nx, ny = grid
    env = make(env_id, grid)
    assert env.observation_space == spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float32)
    assert env.action_space == spaces.Discrete(4)
    assert env.unwrapped.grid == grid
    assert env.unwrapped.goal == expected_goal(env_id, grid)

    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32
    assert obs.shape == (2,)
    assert obs in env.observation_space
    np.testing.assert_array_equal(obs, expected_obs(info["node"], grid))
    for action in range(4):
        obs, reward, terminated, truncated, info = env.step(action)
        assert obs.dtype == np.float32
        assert obs in env.observation_space
        np.testing.assert_array_equal(obs, expected_obs(info["node"], grid))
        assert isinstance(reward, float)
        if terminated or truncated:
            env.reset()

    # The observation of every node, via the fixed-start option.
    goal = env.unwrapped.goal
    for y in range(ny):
        for x in range(nx):
            if (x, y) == goal:
                continue
            obs, info = env.reset(options={"start": (x, y)})
            assert info["node"] == (x, y)
            assert obs.dtype == np.float32
            assert obs in env.observation_space
            np.testing.assert_allclose(obs, [x / (nx - 1), y / (ny - 1)], rtol=0, atol=1e-7)

    # The extreme corners map exactly onto the bounds of the box.
    np.testing.assert_array_equal(env.reset(options={"start": (0, 0)})[0], [0.0, 0.0])
    np.testing.assert_array_equal(env.reset(options={"start": (nx - 1, 0)})[0], [1.0, 0.0])
    np.testing.assert_array_equal(env.reset(options={"start": (0, ny - 1)})[0], [0.0, 1.0])
    if (nx - 1, ny - 1) != goal:
        np.testing.assert_array_equal(env.reset(options={"start": (nx - 1, ny - 1)})[0], [1.0, 1.0])


# ----------------------------------------------------------------- starting state


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("start", [(0, 0), (3, 1), (8, 6), [1, 2], np.array([5, 0]), (np.int64(2), np.int64(4))])
def test_fixed_start(env_id, start):
    env = make(env_id, (9, 7))
    obs, info = env.reset(seed=0, options={"start": start})
    node = (int(start[0]), int(start[1]))
    assert info["node"] == node
    assert all(type(v) is int for v in info["node"])
    assert info["landmark_lost"] is False
    np.testing.assert_array_equal(obs, expected_obs(node, (9, 7)))
    # options without "start" (or start=None) mean a random start
    _, info = env.reset(options={})
    assert info["node"] != env.unwrapped.goal
    _, info = env.reset(options={"start": None})
    assert info["node"] != env.unwrapped.goal


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("grid", [(3, 3), (4, 4), (5, 5), (9, 7), (10, 10)])
def test_random_start_is_never_the_goal(env_id, grid):
    env = make(env_id, grid)
    goal = env.unwrapped.goal
    nodes = start_sequence(env, seed=1, n=500)
    assert goal not in nodes
    assert all(0 <= x < grid[0] and 0 <= y < grid[1] for x, y in nodes)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_starts(env_id):
    first = start_sequence(make(env_id), seed=123, n=50)
    second = start_sequence(make(env_id), seed=123, n=50)
    assert first == second
    # Re-seeding the same env replays the sequence too.
    env = make(env_id)
    start_sequence(env, seed=7, n=10)
    assert start_sequence(env, seed=123, n=50) == first


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_different_seeds_different_starts(env_id):
    sequences = [tuple(start_sequence(make(env_id), seed=seed, n=30)) for seed in range(5)]
    assert len(set(sequences)) == len(sequences)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_random_start_is_uniform_over_non_goal_nodes(env_id):
    env = make(env_id, (3, 3))
    goal = env.unwrapped.goal
    non_goal = [(x, y) for y in range(3) for x in range(3) if (x, y) != goal]
    n = 4000
    nodes = start_sequence(env, seed=2024, n=n)
    counts = {node: nodes.count(node) for node in non_goal}
    assert sum(counts.values()) == n  # nothing outside the 8 non-goal nodes
    expected = n / len(non_goal)
    chi2 = sum((c - expected) ** 2 / expected for c in counts.values())
    assert chi2 < 24.32, counts  # chi-square, 7 degrees of freedom, p = 0.001
    assert min(counts.values()) > 0.8 * expected, counts


# ----------------------------------------------------------- rewards and episode ends


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_random_rollouts_reward_only_on_goal(env_id):
    grid = (5, 5)
    env = make(env_id, grid)
    goal = env.unwrapped.goal
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=0)
    episodes = 0
    for _ in range(2000):
        before = info["node"]
        obs, reward, terminated, truncated, info = env.step(int(rng.integers(4)))
        node = info["node"]
        assert isinstance(reward, float)
        assert (reward == 1.0) is terminated is (node == goal)
        assert reward in (0.0, 1.0)
        np.testing.assert_array_equal(obs, expected_obs(node, grid))
        # A step moves exactly one node, or (landmark lost) not at all.
        moved = abs(node[0] - before[0]) + abs(node[1] - before[1])
        assert moved == (0 if info["landmark_lost"] else 1)
        if terminated or truncated:
            episodes += 1
            obs, info = env.reset()
    assert episodes > 10


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_out_of_view_action_is_not_executed(env_id):
    # At the corner (0, 0) action 3 leaves the grid in both envs (camera: pan right,
    # x - 1; navigation: rotate right, pan left, p - 1).
    env = make(env_id, (5, 5))
    obs0, _ = env.reset(seed=0, options={"start": (0, 0)})
    obs, reward, terminated, truncated, info = env.step(3)
    assert info["node"] == (0, 0)
    assert info["landmark_lost"] is True
    np.testing.assert_array_equal(obs, obs0)
    assert reward == 0.0
    assert not terminated
    assert not truncated
    # The next, valid step reports no loss.
    _, _, _, _, info = env.step(2)
    assert info["node"] == (1, 0)
    assert info["landmark_lost"] is False


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("grid", [(3, 3), (5, 5), (9, 7), (20, 20)])
def test_truncation_at_default_limit(env_id, grid):
    env = make(env_id, grid)
    limit = 4 * (grid[0] + grid[1])
    assert env.unwrapped.max_episode_steps == limit
    for _ in range(2):  # the step counter restarts on reset
        env.reset(seed=0, options={"start": (0, 0)})
        for step in range(1, limit + 1):
            _, reward, terminated, truncated, info = env.step(3)  # lost at (0, 0): never moves
            assert info["landmark_lost"]
            assert reward == 0.0
            assert not terminated
            assert truncated is (step == limit), step


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("limit", [1, 7])
def test_truncation_at_max_episode_steps_kwarg(env_id, limit):
    env = ENV_CLASSES[env_id](grid=(9, 7), max_episode_steps=limit)
    assert env.max_episode_steps == limit
    env.reset(seed=0, options={"start": (0, 0)})
    for step in range(1, limit + 1):
        _, _, terminated, truncated, _ = env.step(3)
        assert not terminated
        assert truncated is (step == limit)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_truncation_with_gym_make_max_episode_steps(env_id):
    env = gym.make(env_id, grid=(9, 7), max_episode_steps=5)
    env.reset(seed=0, options={"start": (0, 0)})
    for step in range(1, 6):
        _, _, terminated, truncated, _ = env.step(3)
        assert not terminated
        assert truncated is (step == 5)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reaching_goal_on_last_allowed_step_terminates(env_id):
    env = ENV_CLASSES[env_id](grid=(5, 5), max_episode_steps=1)
    gx, gy = env.goal
    start, action = ((gx - 1, gy), 2) if env_id == CAMERA else ((gx + 1, gy), 3)
    env.reset(seed=0, options={"start": start})
    _, reward, terminated, _, info = env.step(action)
    assert info["node"] == env.goal
    assert reward == 1.0
    assert terminated


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize(
    ("value", "pattern"),
    [(0, r"positive integer.*got 0\b"), (-3, r"positive integer.*got -3\b"), (2.5, r"positive integer.*got 2\.5")],
)
def test_bad_max_episode_steps(env_id, value, pattern):
    with pytest.raises(ValueError, match="max_episode_steps must be a " + pattern):
        ENV_CLASSES[env_id](grid=(5, 5), max_episode_steps=value)


# --------------------------------------------------------------------------- info


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_info_and_attributes(env_id):
    grid = (9, 7)
    env = make(env_id, grid)
    goal = expected_goal(env_id, grid)
    assert env.unwrapped.grid == grid
    assert env.unwrapped.goal == goal
    _, info = env.reset(seed=3)
    # Only what changes per step is in info (SB3's VecEnvs deep-copy it every step);
    # the grid and the goal are attributes (also VecEnv.get_attr("grid")).
    assert set(info) == {"node", "landmark_lost"}
    assert info["node"] == env.unwrapped.node
    assert info["landmark_lost"] is False
    for action in range(4):
        _, _, terminated, truncated, info = env.step(action)
        assert set(info) == {"node", "landmark_lost"}
        assert isinstance(info["node"], tuple)
        assert all(type(v) is int for v in info["node"])
        assert info["node"] == env.unwrapped.node
        assert isinstance(info["landmark_lost"], bool)
        if terminated or truncated:
            env.reset()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_grid_accepts_list_and_numpy(env_id):
    for grid in ([9, 7], np.array([9, 7]), (np.int64(9), np.int32(7))):
        env = make(env_id, grid)
        assert env.unwrapped.grid == (9, 7)
        assert all(type(v) is int for v in env.unwrapped.grid)


# ----------------------------------------------------------------------- checkers


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("grid", [None, (5, 5), (9, 7)])
def test_env_checkers_pass(env_id, grid):
    kwargs = {} if grid is None else {"grid": grid}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(gym.make(env_id, **kwargs).unwrapped)
        sb3_check_env(ENV_CLASSES[env_id](**kwargs), warn=True)
        sb3_check_env(gym.make(env_id, **kwargs), warn=True)
    assert not [str(w.message) for w in caught if issubclass(w.category, UserWarning)]


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("render_mode", ["rgb_array", "ansi"])
def test_gym_env_checker_with_rendering(env_id, render_mode):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(make(env_id, (5, 5), render_mode=render_mode).unwrapped, skip_render_check=False)
    assert not [str(w.message) for w in caught if issubclass(w.category, UserWarning)]


# ------------------------------------------------------------------- registration


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gym_make_in_fresh_interpreter(env_id, tmp_path):
    code = (
        "import sys\n"
        "import gymnasium as gym\n"
        "assert 'mac_envs' not in sys.modules\n"
        f"env = gym.make({env_id!r}, grid=(5, 5))\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, reward, terminated, truncated, info = env.step(0)\n"
        "print(type(env.unwrapped).__name__, env.unwrapped.grid, obs.dtype)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 0, result.stderr
    expected_class = "CameraGridEnv" if env_id == CAMERA else "NavigationGridEnv"
    assert result.stdout.split() == [expected_class, "(5,", "5)", "float32"]


# ---------------------------------------------------------------------- rendering


def _centre_pixel(image, node, grid):
    h, w = image.shape[:2]
    x, y = node
    return image[int((y + 0.5) * h / grid[1]), int((x + 0.5) * w / grid[0])]


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("grid", [(5, 5), (9, 7)])
def test_render_rgb_array(env_id, grid):
    nx, ny = grid
    env = make(env_id, grid, render_mode="rgb_array")
    env.reset(seed=0, options={"start": (0, 0)})
    goal = env.unwrapped.goal
    image = env.render()
    assert isinstance(image, np.ndarray)
    assert image.dtype == np.uint8
    assert image.ndim == 3
    assert image.shape[2] == 3
    assert image.shape[0] >= ny and image.shape[1] >= nx

    empty = (nx - 1, 0)  # neither the landmark nor the goal in both envs
    background = _centre_pixel(image, empty, grid)
    landmark = _centre_pixel(image, (0, 0), grid)
    goal_pixel = _centre_pixel(image, goal, grid)
    assert not np.array_equal(landmark, background)
    assert not np.array_equal(goal_pixel, background)
    assert not np.array_equal(landmark, goal_pixel)

    # After a move the landmark is drawn at its new node and gone from the old one.
    _, _, _, _, info = env.step(2 if env_id == CAMERA else 1)  # camera: pan left; nav: backward (p + 1)
    assert info["node"] == (1, 0)
    image = env.render()
    np.testing.assert_array_equal(_centre_pixel(image, (0, 0), grid), background)
    np.testing.assert_array_equal(_centre_pixel(image, (1, 0), grid), landmark)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_ansi(env_id):
    grid = (9, 7)
    env = make(env_id, grid, render_mode="ansi")
    env.reset(seed=0, options={"start": (2, 1)})
    goal = env.unwrapped.goal
    text = env.render()
    assert isinstance(text, str)
    rows = [line.split() for line in text.splitlines() if len(line.split()) == grid[0]]
    assert len(rows) == grid[1]
    cells = {(x, y): cell for y, row in enumerate(rows) for x, cell in enumerate(row)}
    assert cells[(2, 1)] == "L"
    assert cells[goal] == "G"
    assert sum(cell == "L" for cell in cells.values()) == 1
    assert {cell for node, cell in cells.items() if node not in ((2, 1), goal)} == {"."}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_none(env_id):
    env = make(env_id, (5, 5))
    env.reset(seed=0)
    assert env.unwrapped.render() is None


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("render_mode", ["human", "bogus", "RGB_ARRAY"])
def test_invalid_render_mode(env_id, render_mode):
    pattern = rf"render_mode.*'rgb_array'.*'ansi'.*got '{render_mode}'"
    with pytest.raises(ValueError, match=pattern):
        ENV_CLASSES[env_id](grid=(5, 5), render_mode=render_mode)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_invalid_render_mode_through_gym_make(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gym.make warns about the unknown mode first
        with pytest.raises(ValueError, match=r"render_mode.*'rgb_array'.*'ansi'.*got 'bogus'"):
            gym.make(env_id, render_mode="bogus")


# --------------------------------------------------------------------- bad input


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize(
    ("grid", "pattern"),
    [
        ((2, 5), r"nx must be an integer >= 3, got 2\b"),
        ((5, 2), r"ny must be an integer >= 3, got 2\b"),
        ((0, 0), r"nx must be an integer >= 3, got 0\b"),
        ((-5, 5), r"nx must be an integer >= 3, got -5\b"),
        ((5, -1), r"ny must be an integer >= 3, got -1\b"),
        ((5.5, 5), r"nx must be an integer >= 3, got 5\.5\b"),
        ((5, 5.0), r"ny must be an integer >= 3, got 5\.0\b"),
        (("5", 5), r"nx must be an integer >= 3, got '5'"),
        ((True, 5), r"nx must be an integer >= 3, got True\b"),
        ((5,), r"pair \(nx, ny\) of integers >= 3, got \(5,\)"),
        ((5, 5, 5), r"pair \(nx, ny\) of integers >= 3, got \(5, 5, 5\)"),
        ((), r"pair \(nx, ny\) of integers >= 3, got \(\)"),
        (5, r"pair \(nx, ny\) of integers >= 3, got 5\b"),
        (None, r"pair \(nx, ny\) of integers >= 3, got None\b"),
    ],
)
def test_bad_grid(env_id, grid, pattern):
    with pytest.raises(ValueError, match=pattern):
        gym.make(env_id, grid=grid)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize(
    ("action", "pattern"),
    [
        (4, r"got 4\b"),
        (-1, r"got -1\b"),
        (100, r"got 100\b"),
        (1.5, r"got 1\.5\b"),
        (np.float64(2.0), r"got .*2\.0"),
        ("1", r"got '1'"),
        (None, r"got None\b"),
        (True, r"got True\b"),
        (np.array([1, 2]), r"got array\(\[1, 2\]\)"),
    ],
)
def test_bad_action(env_id, action, pattern):
    env = make(env_id, (5, 5)).unwrapped
    env.reset(seed=0, options={"start": (1, 1)})
    with pytest.raises(ValueError, match=r"action must be an integer in 0\.\.3, " + pattern):
        env.step(action)
    # The rejected action changed nothing.
    _, _, _, _, info = env.step(2)
    assert info["node"] != (1, 1)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("action", [np.int64(2), np.int32(2), np.uint8(2), np.array(2), np.array([2])])
def test_numpy_actions_accepted(env_id, action):
    env = make(env_id, (5, 5))
    env.reset(seed=0, options={"start": (1, 1)})
    reference = make(env_id, (5, 5))
    reference.reset(seed=0, options={"start": (1, 1)})
    _, _, _, _, expected = reference.step(2)
    _, _, _, _, info = env.step(action)
    assert info["node"] == expected["node"]


VALID_RANGE_5X5 = r"0 <= (x|pan) <= 4, 0 <= (y|tilt) <= 4"


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("start", [(5, 0), (0, 5), (-1, 0), (0, -1), (7, 9)])
def test_start_off_grid(env_id, start):
    env = make(env_id, (5, 5))
    with pytest.raises(ValueError, match=re.escape(str(start)) + r" is off the 5x5 grid.*" + VALID_RANGE_5X5):
        env.reset(seed=0, options={"start": start})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_start_on_goal(env_id):
    env = make(env_id, (5, 5))
    goal = expected_goal(env_id, (5, 5))
    with pytest.raises(ValueError, match=re.escape(f"{goal} is the goal") + ".*" + VALID_RANGE_5X5):
        env.reset(seed=0, options={"start": goal})
    with pytest.raises(ValueError, match=re.escape(f"{goal} is the goal")):
        env.reset(seed=0, options={"start": list(goal)})


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("start", [(1.5, 0), (1, 2.0), (1, 2, 3), (1,), (True, 1), "ab", 3, np.array([1.0, 0.0])])
def test_start_malformed(env_id, start):
    env = make(env_id, (5, 5))
    with pytest.raises(ValueError, match=VALID_RANGE_5X5 + r".*got " + re.escape(repr(start))):
        env.reset(seed=0, options={"start": start})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_tables_are_built_once_per_simulator_and_shared(env_id):
    first, second = make(env_id, (9, 7)).unwrapped, make(env_id, (9, 7)).unwrapped
    assert first.tables is second.tables
    assert copy.deepcopy(first).tables is first.tables
    first.reset(seed=0, options={"start": (2, 3)})
    restored = pickle.loads(pickle.dumps(first))
    assert restored.tables is first.tables
    assert restored.step(0)[4] == first.step(0)[4]  # same node and landmark_lost from the same state
    assert make(env_id, (7, 9)).unwrapped.tables is not first.tables


# ------------------------------------------------------- robustness: size, options, failed resets


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("grid", [(10**6, 10**6), (513, 512), (3, 100_000)])
def test_grids_too_large_for_memory_are_refused_at_construction(env_id, grid):
    nodes = f"{grid[0] * grid[1]:,}"
    pattern = rf"grid {grid[0]}x{grid[1]} has {nodes} nodes, more than the 262,144 .*nx \* ny <= 262,144"
    with pytest.raises(ValueError, match=pattern):
        gym.make(env_id, grid=grid)
    with pytest.raises(ValueError, match=pattern):
        mac_envs.check_grid(grid)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_largest_grids_accepted_and_scaling_sizes_work(env_id):
    assert mac_envs.MAX_NODES == 512 * 512
    assert mac_envs.check_grid((512, 512)) == (512, 512)
    for grid in [(64, 48), (300, 200)]:
        env = make(env_id, grid)
        _, info = env.reset(seed=0, options={"start": (0, 0)})
        _, _, _, _, info = env.step(2 if env_id == CAMERA else 1)  # x + 1 (camera: pan left; nav: backward)
        assert info["node"] == (1, 0)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("options", [[1], "start", 3, (("start", (0, 0)),)])
def test_reset_options_must_be_a_dict(env_id, options):
    env = make(env_id, (5, 5))
    pattern = r"reset options must be a dict such as \{'start': \(x, y\)\}, or None; got " + re.escape(repr(options))
    with pytest.raises(ValueError, match=pattern):
        env.reset(options=options)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_unknown_reset_options_are_refused_naming_the_accepted_one(env_id):
    env = make(env_id, (5, 5))
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) 'strat'; the accepted option is 'start'"):
        env.reset(options={"strat": (0, 0)})


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("bad", [{"options": {"start": (9, 9)}}, {"options": [1]}, {"seed": -1}])
def test_after_a_failed_first_reset_a_good_reset_and_steps_work(env_id, bad):
    # Through gym.make's default wrappers; compared with an env whose first reset succeeded.
    env, reference = make(env_id, (5, 5)), make(env_id, (5, 5))
    with pytest.raises((ValueError, gym.error.Error)):
        env.reset(**bad)
    assert env.reset(seed=3)[1] == reference.reset(seed=3)[1]
    rng = np.random.default_rng(0)
    for _ in range(100):
        action = int(rng.integers(4))
        obs, reward, terminated, truncated, info = env.step(action)
        expected = reference.step(action)
        np.testing.assert_array_equal(obs, expected[0])
        assert (reward, terminated, truncated, info) == expected[1:]
        if terminated or truncated:
            assert env.reset()[1] == reference.reset()[1]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_step_after_a_failed_first_reset_is_refused(env_id):
    env = make(env_id, (5, 5))  # gym.make's OrderEnforcing counts the failed reset as a reset
    with pytest.raises(ValueError, match="off the 5x5 grid"):
        env.reset(options={"start": (9, 9)})
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(0)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_failed_reset_changes_nothing(env_id):
    # Neither the episode in progress (node, step count) nor the generator (a seed given with bad options).
    env, reference = ENV_CLASSES[env_id](grid=(5, 5), max_episode_steps=3), ENV_CLASSES[env_id](grid=(5, 5))
    env.reset(seed=1, options={"start": (0, 0)})
    reference.reset(seed=1, options={"start": (0, 0)})
    env.step(3)
    with pytest.raises(ValueError, match="off the 5x5 grid"):
        env.reset(seed=99, options={"start": (7, 7)})
    assert env.node == (0, 0)
    _, _, _, truncated, _ = env.step(3)
    assert not truncated
    assert env.step(3)[3] is True  # the third step of the same episode
    assert [env.reset()[1]["node"] for _ in range(20)] == [reference.reset()[1]["node"] for _ in range(20)]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_step_and_render_before_reset_are_refused(env_id):
    env = ENV_CLASSES[env_id](grid=(5, 5), render_mode="ansi")
    assert env.node is None
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(0)
    with pytest.raises(RuntimeError, match=r"call reset\(\) before render\(\)"):
        env.render()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_one_transition_for_one_env_and_for_a_batch(env_id):
    # Every (node, action) at once through the arrays, against one at a time through the lists.
    tables = make(env_id, (9, 7)).unwrapped.tables
    n_nodes = len(tables.nodes)
    index, action = np.repeat(np.arange(n_nodes), 4), np.tile(np.arange(4), n_nodes)
    elapsed, limit = index % 5, np.full(index.shape, 4)
    batched = mac_envs.transition(tables.batched, index, action, elapsed, limit)
    for k in range(len(index)):
        scalar = mac_envs.transition(tables.scalar, int(index[k]), int(action[k]), int(elapsed[k]), 4)
        assert [type(v) for v in scalar] == [int, np.ndarray, float, bool, bool, bool, int]
        np.testing.assert_array_equal(scalar[1], batched[1][k])
        assert scalar[:1] + scalar[2:] == tuple(part[k].item() for part in batched[:1] + batched[2:])
        lost = tables.next_index[index[k], action[k]] < 0
        assert scalar[0] == (index[k] if lost else tables.next_index[index[k], action[k]])
        assert scalar[5] is bool(lost)
        assert scalar[3] is (scalar[0] == tables.goal_index) and scalar[2] == float(scalar[3])
        assert scalar[4] is (int(elapsed[k]) + 1 >= 4 and not scalar[3])
