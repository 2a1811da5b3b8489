"""``evaluate_exhaustive``: the paper's "Error" (wrong moves per test sample) over every start node."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO

import mac_envs  # noqa: F401  (registers the envs)
from mac_envs import CameraGridEnv, NavigationGridEnv
from sb3_mac.evaluation import ExhaustiveResult, drawn_move_error, evaluate_exhaustive, manhattan

# CameraGrid: 0 tilt up (y+1), 1 tilt down (y-1), 2 pan left (x+1), 3 pan right (x-1).
# NavigationGrid: 0 forward, 1 backward, 2 rotate left (p+1), 3 rotate right (p-1);
# when the landmark is ahead, forward is t+1 and backward t-1.


class NodePolicy:
    """A model with SB3's ``predict`` that maps each observation's grid node to an action."""

    def __init__(self, grid, choose):
        self.scale = np.array([grid[0] - 1, grid[1] - 1], dtype=np.float64)
        self.choose = choose
        self.calls = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.calls += 1
        nodes = np.rint(np.asarray(observation, dtype=np.float64).reshape(-1, 2) * self.scale).astype(int)
        return np.array([self.choose(int(x), int(y)) for x, y in nodes]), None


def camera_oracle(grid):
    gx, gy = grid[0] // 2, grid[1] // 2

    def choose(x, y):
        if x < gx:
            return 2
        if x > gx:
            return 3
        return 0 if y < gy else 1

    return NodePolicy(grid, choose)


def navigation_oracle(grid, goal_tilt):
    centre = grid[0] // 2

    def choose(p, t):
        if p < centre:
            return 2  # rotate left: pan right, p + 1
        if p > centre:
            return 3  # rotate right: pan left, p - 1
        return 0 if t < goal_tilt else 1  # forward tilts down, backward tilts up

    return NodePolicy(grid, choose)


GRIDS = [(3, 3), (5, 5), (9, 7), (4, 6), (10, 10)]


@pytest.mark.parametrize("grid", GRIDS)
def test_camera_oracle_is_perfect(grid):
    result = evaluate_exhaustive(camera_oracle(grid), CameraGridEnv(grid=grid))
    assert result == ExhaustiveResult(
        error=0.0, success_rate=1.0, mean_excess_steps=0.0, n_samples=grid[0] * grid[1] - 1, wrong_moves=0
    )
    assert result.solved()


@pytest.mark.parametrize("grid", GRIDS)
def test_navigation_oracle_is_perfect(grid):
    result = evaluate_exhaustive(navigation_oracle(grid, grid[1] - 1), NavigationGridEnv(grid=grid))
    assert (result.error, result.success_rate, result.mean_excess_steps, result.wrong_moves) == (0.0, 1.0, 0.0, 0)
    assert result.n_samples == grid[0] * grid[1] - 1


def test_navigation_oracle_with_goal_tilt_inside_the_grid():
    # goal_tilt = 2 on 7x7: the rows below it are "too close", backward is right there.
    result = evaluate_exhaustive(
        navigation_oracle((7, 7), 2), "NavigationGrid-v0", env_kwargs=dict(grid=(7, 7), goal_tilt=2)
    )
    assert (result.error, result.success_rate, result.mean_excess_steps) == (0.0, 1.0, 0.0)
    assert result.n_samples == 48


def test_all_starts_run_side_by_side():
    policy = camera_oracle((9, 7))
    evaluate_exhaustive(policy, CameraGridEnv(grid=(9, 7)), deterministic=False)
    # The longest shortest path on 9x7 (goal (4, 3)) is 4 + 3 = 7 steps: drawn moves, one batched predict per step.
    assert policy.calls == 7
    greedy = camera_oracle((9, 7))
    assert evaluate_exhaustive(greedy, CameraGridEnv(grid=(9, 7))).error == 0.0
    assert greedy.calls == 1  # greedy: one predict over every node


def constant(grid, action):
    return NodePolicy(grid, lambda x, y: action)


@pytest.mark.parametrize(("max_episode_steps", "wrong"), [(None, 166), (24, 166), (5, 33), (1, 5)])
def test_constant_policy_on_3x3_by_hand(max_episode_steps, wrong):
    # 3x3 camera grid, goal (1, 1), default limit 4 * (3 + 3) = 24; always pan left (x + 1).
    # (0,0) and (0,2): one good move to x=1, one wrong move to x=2, then lost until the limit (L - 1 wrong).
    # (1,0), (1,2): wrong to x=2, then lost (L wrong). (2,0), (2,1), (2,2): lost every step (L wrong).
    # (0,1): one good move onto the goal, the only success, with 0 excess steps.
    # L = 24: 2 * 23 + 5 * 24 = 166; L = 5: 2 * 4 + 5 * 5 = 33; L = 1: 0 + 5 = 5.
    result = evaluate_exhaustive(constant((3, 3), 2), CameraGridEnv(grid=(3, 3)), max_episode_steps=max_episode_steps)
    assert result.wrong_moves == wrong
    assert result.error == pytest.approx(wrong / 8)
    assert result.success_rate == pytest.approx(1 / 8)
    assert result.mean_excess_steps == 0.0
    assert result.n_samples == 8
    assert not result.solved()


def test_policy_that_is_always_lost():
    # Every non-goal node of 3x3 is on the edge; always push off the grid: nothing ever moves.
    def choose(x, y):
        if x == 0:
            return 3
        if x == 2:
            return 2
        return 1 if y == 0 else 0

    result = evaluate_exhaustive(NodePolicy((3, 3), choose), CameraGridEnv(grid=(3, 3)), max_episode_steps=3)
    assert result.wrong_moves == 8 * 3
    assert result.error == 3.0
    assert result.success_rate == 0.0
    assert math.isnan(result.mean_excess_steps)


def test_one_detour_by_hand():
    # 5x5 (goal (2, 2)): the oracle, except at (0, 2) it tilts up to (0, 3) (one wrong move), then
    # pans right twice and tilts down: 4 steps for a shortest path of 2. No other start passes (0, 2).
    oracle = camera_oracle((5, 5)).choose
    policy = NodePolicy((5, 5), lambda x, y: 0 if (x, y) == (0, 2) else oracle(x, y))
    result = evaluate_exhaustive(policy, CameraGridEnv(grid=(5, 5)))
    assert result.wrong_moves == 1
    assert result.error == pytest.approx(1 / 24)
    assert result.success_rate == 1.0
    assert result.mean_excess_steps == pytest.approx(2 / 24)
    assert result.solved(max_error=0.05) and not result.solved(max_error=0.01)


@pytest.mark.parametrize("env_id", ["CameraGrid-v0", "NavigationGrid-v0"])
@pytest.mark.parametrize("grid", [(3, 3), (5, 5), (9, 7), (6, 4)])
def test_n_samples_is_every_non_goal_node(env_id, grid):
    result = evaluate_exhaustive(constant(grid, 0), env_id, env_kwargs=dict(grid=grid), max_episode_steps=1)
    assert result.n_samples == grid[0] * grid[1] - 1


def test_works_with_a_ppo_model():
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, seed=0, device="cpu")
    result = evaluate_exhaustive(model, env)
    assert result.n_samples == 24
    assert 0.0 <= result.success_rate <= 1.0
    assert 0.0 <= result.error <= 40.0  # at most one wrong move per step, 4 * (5 + 5) steps
    assert evaluate_exhaustive(model, env) == result  # greedy: no sampling noise
    as_dict = result.as_dict()
    assert set(as_dict) == {"error", "success_rate", "mean_excess_steps", "n_samples", "wrong_moves"}


def test_leaves_the_given_env_alone():
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    env.reset(options={"start": (4, 4)})
    evaluate_exhaustive(camera_oracle((5, 5)), env)
    assert env.unwrapped.node == (4, 4)


def test_rejects_non_grid_env():
    with pytest.raises(ValueError, match="grid"):
        evaluate_exhaustive(constant((3, 3), 0), gym.make("CartPole-v1"))


def test_manhattan():
    assert manhattan((0, 0), (2, 3)) == 5
    assert manhattan((4, 1), (1, 4)) == 6


@pytest.mark.parametrize("env_id, grid", [("CameraGrid-v0", (9, 7)), ("NavigationGrid-v0", (6, 5))])
def test_batched_rollouts_are_the_per_env_rollouts(env_id, grid):
    """On the simulators every start steps through the batched transition; the per-env path is its reference."""
    from sb3_mac.evaluation import _rollouts_by_env, _rollouts_by_tables, _steps_by_tables

    env = gym.make(env_id, grid=grid).unwrapped
    assert _steps_by_tables(env)
    rng = np.random.default_rng(0)
    table = rng.integers(0, 4, size=grid)  # a fixed, mostly wrong, policy: long episodes, lost landmarks, time limits
    policy = NodePolicy(grid, lambda x, y: int(table[x, y]))
    starts = env.unwrapped.non_goal_nodes()
    for limit in (3, env.max_episode_steps):
        batched, per_env = _rollouts_by_tables(policy, env, starts, limit), _rollouts_by_env(policy, env, starts, limit)
        np.testing.assert_array_equal(batched[0], per_env[0])  # each start's wrong moves
        assert batched[0].sum() > 0
        np.testing.assert_array_equal(batched[1], per_env[1])
        np.testing.assert_array_equal(batched[2], per_env[2])
    oracle = camera_oracle(grid) if env_id == "CameraGrid-v0" else navigation_oracle(grid, grid[1] - 1)
    assert _rollouts_by_tables(oracle, env, starts, env.max_episode_steps)[1].all()
    with pytest.raises(ValueError):
        evaluate_exhaustive(NodePolicy(grid, lambda x, y: 7), env)


@pytest.mark.parametrize("env_id", ["CameraGrid-v0", "NavigationGrid-v0"])
def test_a_greedy_evaluation_reads_the_policy_once_per_node_and_matches_the_per_env_rollouts(env_id):
    """Each node has one observation, so the greedy policy is one predict over every node; a real SB3 policy's
    episodes through it are those of the per-env path, which predicts at every step."""
    from sb3_mac.evaluation import _rollouts_by_env, _rollouts_by_tables

    env = gym.make(env_id, grid=(7, 6)).unwrapped
    model = PPO("MlpPolicy", env, seed=3, device="cpu")  # untrained: an arbitrary policy with long episodes
    starts = env.non_goal_nodes()
    batched, per_env = _rollouts_by_tables(model, env, starts, 12), _rollouts_by_env(model, env, starts, 12)
    for a, b in zip(batched, per_env):
        np.testing.assert_array_equal(a, b)
    counting = NodePolicy((7, 6), lambda x, y: 0)
    _rollouts_by_tables(counting, env, starts, 12)
    assert counting.calls == 1
    _rollouts_by_tables(counting, env, starts, 12, deterministic=False)  # drawn actions: one predict per step
    assert counting.calls > 2


def test_drawn_moves_are_scored_with_the_models_own_draws():
    """``deterministic=False`` asks ``predict`` for drawn actions: a model that is greedy-perfect but draws a wrong
    move at one node scores 0 greedy and, drawn, exactly what a policy with that wrong move scores."""
    grid = (5, 5)
    oracle = camera_oracle(grid).choose

    def detour(x, y):
        return 0 if (x, y) == (0, 2) else oracle(x, y)

    class DrawsWrongAtOneNode(NodePolicy):
        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            self.choose = oracle if deterministic else detour
            return super().predict(observation, state, episode_start, deterministic)

    model = DrawsWrongAtOneNode(grid, oracle)
    assert evaluate_exhaustive(model, CameraGridEnv(grid=grid)).error == 0.0
    drawn = evaluate_exhaustive(model, CameraGridEnv(grid=grid), deterministic=False)
    assert drawn == evaluate_exhaustive(NodePolicy(grid, detour), CameraGridEnv(grid=grid))
    assert drawn.error > 0


def test_drawn_error_of_fosterac_is_seeded_and_above_its_greedy_error():
    """FosterAC's Eq. 6 keeps some probability on the other moves, so after a short training its drawn moves make
    more wrong moves than its greedy ones; the same torch seed gives the same drawn error."""
    import torch as th

    from sb3_mac.foster_ac import FosterAC

    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)
    model.learn(3000)
    greedy = evaluate_exhaustive(model, "CameraGrid-v0", {"grid": (5, 5)})
    errors = [drawn_move_error(model, "CameraGrid-v0", {"grid": (5, 5)}, seed=7) for _ in range(2)]
    th.manual_seed(7)
    assert errors[0] == errors[1] == evaluate_exhaustive(model, CameraGridEnv(grid=(5, 5)), deterministic=False).error
    assert errors[0] > greedy.error
