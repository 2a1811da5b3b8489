"""FosterAC: one update step against hand-computed weights, bootstrapping, the lost-landmark rule,
save/load, determinism, learning, callbacks, logging and bad input."""

from __future__ import annotations

import glob
import io
import math
import os
import warnings
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from dense_reference import train_by_the_equations
from gymnasium import spaces
from rl_zoo3.utils import linear_schedule
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import mac_envs  # noqa: F401  (registers the envs)
from mac_envs import CameraGridEnv
from sb3_mac import place_cells as place_cells_module
from sb3_mac.callbacks import ExhaustiveEvalCallback
from sb3_mac.evaluation import evaluate_exhaustive
from sb3_mac.foster_ac import FosterAC, population_step, winner_step
from sb3_mac.foster_ac.policies import PlaceCellPolicy
from sb3_mac.foster_ac.winner_step import STAT_STEPS

# CameraGrid actions (Fig. 9): 0 tilt up (y+1), 1 tilt down (y-1), 2 pan left (x+1), 3 pan right (x-1).
TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT = 0, 1, 2, 3
# 5x5: goal (2, 2); cell of node (x, y) is y * 5 + x.
START_NEXT_TO_GOAL, CELL_NEXT_TO_GOAL, GOAL_CELL = (1, 2), 11, 12
CORNER, CORNER_CELL, BELOW_CORNER_CELL = (0, 0), 0, 5
# A large actor weight makes the chosen action certain: P(other) ~ exp(-2 * 20) each.
SURE = 20.0

ACTOR_LR, CRITIC_LR, GAMMA = 0.3, 0.5, 0.9


def use_plain_python(monkeypatch):
    """Swap the numba-compiled functions (winner and population steps, nearest-cell rule) for their plain Python
    originals."""
    for module in (place_cells_module, winner_step, population_step):
        for name, function in vars(module).copy().items():
            if hasattr(function, "py_func"):
                monkeypatch.setattr(module, name, function.py_func)


@pytest.fixture(autouse=True, params=["jitted", "python"])
def step_implementation(request, monkeypatch):
    """Every test runs twice: with the winner and population steps compiled by numba, and as the same functions in
    plain Python (what runs where numba is not installed)."""
    if request.param == "python":
        use_plain_python(monkeypatch)
    return request.param


def camera_vec_env(n_envs=1, grid=(5, 5), **env_kwargs):
    return DummyVecEnv([lambda: CameraGridEnv(grid=grid, **env_kwargs) for _ in range(n_envs)])


def hand_model(env=None, **kwargs):
    kwargs = dict(learning_rate=ACTOR_LR, critic_learning_rate=CRITIC_LR, gamma=GAMMA, seed=0) | kwargs
    return FosterAC("PlaceCellPolicy", camera_vec_env() if env is None else env, **kwargs)


def weights(model):
    return (model.policy.critic_weights.detach().numpy().copy(), model.policy.actor_weights.detach().numpy().copy())


def set_weights(model, w, z):
    w_view, z_view = model.policy.numpy_weights()
    w_view[:] = w
    z_view[:] = z


def step_from(model, start):
    """Reset every env to ``start`` (one per env if a list) and run exactly one FosterAC step."""
    model.env.set_options([{"start": s} for s in start] if isinstance(start, list) else {"start": start})
    model.learn(total_timesteps=1)


def node_firing_5x5(node):
    """Eq. 1 by hand on the 5x5 grid with sigma = node spacing: exp(-((x-x0)^2 + (y-y0)^2) / 2), x fastest."""
    x0, y0 = node
    return np.array([math.exp(-((x - x0) ** 2 + (y - y0) ** 2) / 2) for y in range(5) for x in range(5)])


def normalised_5x5(f):
    """Normalised LMS by hand: population mode's step direction is f / sum_i f_i^2."""
    return f / sum(v * v for v in f)


def assert_weights(model, w_expected, z_expected):
    w, z = weights(model)
    np.testing.assert_allclose(w, w_expected, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(z, z_expected, rtol=1e-6, atol=1e-6)


# ----------------------------------------------------------- one update by hand


def test_one_step_winner_non_terminal():
    model = hand_model()
    w = np.zeros(25)
    w[CORNER_CELL], w[BELOW_CORNER_CELL] = 0.2, 0.5
    z = np.zeros((4, 25))
    z[TILT_UP, CORNER_CELL] = SURE
    set_weights(model, w, z)
    step_from(model, CORNER)  # tilt up: (0, 0) -> (0, 1), reward 0
    # delta = 0 + 0.9 * 0.5 - 0.2 = 0.25
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CORNER_CELL] = 0.2 + CRITIC_LR * 0.25
    z_expected[TILT_UP, CORNER_CELL] = SURE + ACTOR_LR * 0.25
    assert_weights(model, w_expected, z_expected)
    assert model.num_timesteps == 1
    np.testing.assert_allclose(model._last_obs, [[0.0, 0.25]])


def test_one_step_winner_reaching_goal_does_not_bootstrap():
    model = hand_model()
    # C(goal) must be ignored, and so must C of the observation the env was reset to (-1 everywhere else).
    w = -np.ones(25)
    w[CELL_NEXT_TO_GOAL], w[GOAL_CELL] = 0.3, 0.7
    z = np.zeros((4, 25))
    z[PAN_LEFT, CELL_NEXT_TO_GOAL] = SURE
    set_weights(model, w, z)
    step_from(model, START_NEXT_TO_GOAL)  # pan left: (1, 2) -> (2, 2), the goal, reward 1
    # delta = 1 + 0.9 * 0 - 0.3 = 0.7
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CELL_NEXT_TO_GOAL] = 0.3 + CRITIC_LR * 0.7
    z_expected[PAN_LEFT, CELL_NEXT_TO_GOAL] = SURE + ACTOR_LR * 0.7
    assert_weights(model, w_expected, z_expected)
    assert model._episode_num == 1


def test_one_step_population_mode():
    model = hand_model(policy_kwargs=dict(mode="population"))
    rng = np.random.default_rng(0)
    w = rng.uniform(-0.5, 0.5, 25)
    z = np.zeros((4, 25))
    z[TILT_UP] = SURE
    set_weights(model, w, z)
    step_from(model, CORNER)  # tilt up: (0, 0) -> (0, 1)
    f_now, f_next = node_firing_5x5((0, 0)), node_firing_5x5((0, 1))
    delta = 0.0 + GAMMA * np.dot(w, f_next) - np.dot(w, f_now)
    x = normalised_5x5(f_now)  # at the corner sum f^2 = (1 + e^-1 + e^-4 + ...)^2, about 1.87
    np.testing.assert_allclose(sum(v * v for v in f_now), sum(math.exp(-(i * i)) for i in range(5)) ** 2)
    z_expected = z.copy()
    z_expected[TILT_UP] += ACTOR_LR * delta * x
    assert abs(delta) > 0.01
    assert_weights(model, w + CRITIC_LR * delta * x, z_expected)
    # Normalised LMS moves C(p_t) by exactly eta_c delta, and a_j(p_t) by eta_a delta, whatever the grid.
    w_new, z_new = weights(model)
    np.testing.assert_allclose(np.dot(w_new, f_now) - np.dot(w, f_now), CRITIC_LR * delta, rtol=1e-5)
    np.testing.assert_allclose(np.dot(z_new[TILT_UP] - z[TILT_UP], f_now), ACTOR_LR * delta, rtol=1e-5)


def test_one_step_population_mode_goal():
    model = hand_model(policy_kwargs=dict(mode="population"))
    w = np.random.default_rng(1).uniform(-0.5, 0.5, 25)
    z = np.zeros((4, 25))
    z[PAN_LEFT] = SURE
    set_weights(model, w, z)
    step_from(model, START_NEXT_TO_GOAL)
    f_now = node_firing_5x5(START_NEXT_TO_GOAL)
    delta = 1.0 - np.dot(w, f_now)
    x = normalised_5x5(f_now)
    z_expected = z.copy()
    z_expected[PAN_LEFT] += ACTOR_LR * delta * x
    assert_weights(model, w + CRITIC_LR * delta * x, z_expected)


def test_one_step_three_envs_sum_their_updates():
    model = hand_model(env=camera_vec_env(n_envs=3))
    w = np.zeros(25)
    w[CORNER_CELL], w[BELOW_CORNER_CELL] = 0.2, 0.5
    w[CELL_NEXT_TO_GOAL], w[GOAL_CELL] = 0.3, 0.7
    z = np.zeros((4, 25))
    z[TILT_UP, CORNER_CELL] = SURE
    z[PAN_LEFT, CELL_NEXT_TO_GOAL] = SURE
    set_weights(model, w, z)
    step_from(model, [CORNER, CORNER, START_NEXT_TO_GOAL])
    # envs 0 and 1: delta = 0.25 each (summed); env 2: delta = 0.7 (goal)
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CORNER_CELL] += CRITIC_LR * (0.25 + 0.25)
    w_expected[CELL_NEXT_TO_GOAL] += CRITIC_LR * 0.7
    z_expected[TILT_UP, CORNER_CELL] += ACTOR_LR * (0.25 + 0.25)
    z_expected[PAN_LEFT, CELL_NEXT_TO_GOAL] += ACTOR_LR * 0.7
    assert_weights(model, w_expected, z_expected)
    assert model.num_timesteps == 3


def test_learning_rate_schedules_follow_progress():
    # Two steps of learn(2): progress remaining is 1.0 at the first step and 0.5 at the second.
    model = hand_model(learning_rate=lambda p: ACTOR_LR * p, critic_learning_rate=lambda p: CRITIC_LR * p)
    w = np.zeros(25)
    w[CORNER_CELL], w[BELOW_CORNER_CELL], w[10] = 0.2, 0.5, 1.0  # cell 10 = node (0, 2)
    z = np.zeros((4, 25))
    z[TILT_UP, CORNER_CELL] = z[TILT_UP, BELOW_CORNER_CELL] = SURE
    set_weights(model, w, z)
    model.env.set_options({"start": CORNER})
    model.learn(total_timesteps=2)  # (0, 0) -> (0, 1) -> (0, 2)
    delta1 = GAMMA * 0.5 - 0.2
    delta2 = GAMMA * 1.0 - 0.5
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CORNER_CELL] += CRITIC_LR * 1.0 * delta1
    w_expected[BELOW_CORNER_CELL] += CRITIC_LR * 0.5 * delta2
    z_expected[TILT_UP, CORNER_CELL] += ACTOR_LR * 1.0 * delta1
    z_expected[TILT_UP, BELOW_CORNER_CELL] += ACTOR_LR * 0.5 * delta2
    assert_weights(model, w_expected, z_expected)


# ------------------------------------------------- truncation versus termination


@pytest.mark.parametrize("time_limit", ["env", "gym_wrapper"])
def test_truncation_bootstraps_from_terminal_observation(time_limit):
    if time_limit == "env":
        env = camera_vec_env(max_episode_steps=1)
    else:
        env = gym.make("CameraGrid-v0", grid=(5, 5), max_episode_steps=1)  # a TimeLimit wrapper
    model = hand_model(env=env)
    # Every cell but the start and the true next node has -1, so bootstrapping from the
    # reset observation (or not at all) gives a different delta.
    w = -np.ones(25)
    w[CORNER_CELL], w[BELOW_CORNER_CELL] = 0.2, 0.5
    z = np.zeros((4, 25))
    z[TILT_UP, CORNER_CELL] = SURE
    set_weights(model, w, z)
    step_from(model, CORNER)  # (0, 0) -> (0, 1), then the time limit truncates
    assert model._episode_num == 1
    assert not np.allclose(model._last_obs, [[0.0, 0.25]])  # the env was reset elsewhere
    # delta = 0 + 0.9 * C((0, 1)) - 0.2 = 0.25 (not -0.2 as if terminated, not -1.1 from the reset obs)
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CORNER_CELL] = 0.2 + CRITIC_LR * 0.25
    z_expected[TILT_UP, CORNER_CELL] = SURE + ACTOR_LR * 0.25
    assert_weights(model, w_expected, z_expected)


def test_truncation_population_mode_uses_terminal_observation():
    model = hand_model(env=camera_vec_env(max_episode_steps=1), policy_kwargs=dict(mode="population"))
    w = np.random.default_rng(2).uniform(-1.0, 1.0, 25)
    z = np.zeros((4, 25))
    z[TILT_UP] = SURE
    set_weights(model, w, z)
    step_from(model, CORNER)
    f_now, f_next = node_firing_5x5((0, 0)), node_firing_5x5((0, 1))
    delta = GAMMA * np.dot(w, f_next) - np.dot(w, f_now)
    x = normalised_5x5(f_now)
    z_expected = z.copy()
    z_expected[TILT_UP] += ACTOR_LR * delta * x
    assert_weights(model, w + CRITIC_LR * delta * x, z_expected)


def test_termination_on_the_last_allowed_step_does_not_bootstrap():
    model = hand_model(env=camera_vec_env(max_episode_steps=1))
    w = -np.ones(25)
    w[CELL_NEXT_TO_GOAL], w[GOAL_CELL] = 0.3, 0.7
    z = np.zeros((4, 25))
    z[PAN_LEFT, CELL_NEXT_TO_GOAL] = SURE
    set_weights(model, w, z)
    step_from(model, START_NEXT_TO_GOAL)  # reaches the goal on step 1: terminated, not truncated
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CELL_NEXT_TO_GOAL] = 0.3 + CRITIC_LR * 0.7  # delta = 1 - 0.3
    z_expected[PAN_LEFT, CELL_NEXT_TO_GOAL] = SURE + ACTOR_LR * 0.7
    assert_weights(model, w_expected, z_expected)


# ------------------------------------------------------- lost-landmark penalty


@pytest.mark.parametrize("lost_penalty", [None, 0.0, 0.25])
def test_lost_landmark_penalty(lost_penalty):
    kwargs = {} if lost_penalty is None else dict(lost_penalty=lost_penalty)
    penalty = 0.1 if lost_penalty is None else lost_penalty  # the paper's 0.1 by default
    model = hand_model(**kwargs)
    w = np.zeros(25)
    w[CORNER_CELL] = 0.5
    z = np.zeros((4, 25))
    z[PAN_RIGHT, CORNER_CELL] = SURE
    set_weights(model, w, z)
    step_from(model, CORNER)  # pan right: x - 1 = -1, off the grid: not executed, stays at (0, 0)
    np.testing.assert_allclose(model._last_obs, [[0.0, 0.0]])
    # delta = 0 + 0.9 * 0.5 - 0.5 = -0.05
    w_expected, z_expected = w.copy(), z.copy()
    w_expected[CORNER_CELL] = 0.5 + CRITIC_LR * -0.05
    z_expected[PAN_RIGHT, CORNER_CELL] = SURE + ACTOR_LR * -0.05 - penalty
    assert_weights(model, w_expected, z_expected)


def test_lost_landmark_penalty_population_mode():
    model = hand_model(policy_kwargs=dict(mode="population"))
    w = np.random.default_rng(3).uniform(-0.5, 0.5, 25)
    z = np.zeros((4, 25))
    z[PAN_RIGHT] = SURE
    set_weights(model, w, z)
    step_from(model, CORNER)
    f = node_firing_5x5((0, 0))
    delta = GAMMA * np.dot(w, f) - np.dot(w, f)
    x = normalised_5x5(f)  # the penalty too lowers a_j(p_t) by exactly 0.1, as in winner mode
    z_expected = z.copy()
    z_expected[PAN_RIGHT] += ACTOR_LR * delta * x - 0.1 * x
    assert_weights(model, w + CRITIC_LR * delta * x, z_expected)


def test_lost_actions_are_learned_away():
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0).learn(3000)
    _, z = weights(model)
    # From the top-left corner (cell 0) pan right and tilt down leave the grid.
    assert z[PAN_RIGHT, 0] < 0 and z[TILT_DOWN, 0] < 0


def test_predict_uses_the_cell_the_learner_updates():
    env = gym.make("CameraGrid-v0", grid=(9, 7))
    model = FosterAC("PlaceCellPolicy", env, seed=0, policy_kwargs=dict(grid=(5, 4)))
    z = np.zeros((4, model.policy.place_cells.n_cells))
    z[np.arange(z.shape[1]) % 4, np.arange(z.shape[1])] = 1.0  # cell i prefers action i % 4
    set_weights(model, np.zeros(z.shape[1]), z)
    nodes = [(x, y) for y in range(7) for x in range(9)]
    obs = np.stack([env.unwrapped.normalise(n) for n in nodes])
    learner_cells = np.argmax(model.policy.place_cells(obs), axis=1)  # what train_step updates
    actions, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, learner_cells % 4)


# ------------------------------------------------------------- save and load


def random_obs(n=500, seed=0):
    return np.random.default_rng(seed).uniform(0.0, 1.0, size=(n, 2)).astype(np.float32)


def assert_same_parameters(a, b):
    pa, pb = a.get_parameters(), b.get_parameters()
    assert pa.keys() == pb.keys()
    for name in pa:
        assert pa[name].keys() == pb[name].keys()
        for key in pa[name]:
            assert th.equal(pa[name][key], pb[name][key]), key


@pytest.mark.parametrize("policy_kwargs", [{}, dict(mode="population", sigma=0.2, grid=(6, 6))])
def test_save_load_round_trip(tmp_path, policy_kwargs):
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    model = FosterAC("PlaceCellPolicy", env, gamma=0.7, lost_penalty=0.2, seed=0, policy_kwargs=policy_kwargs)
    model.learn(1500)
    obs = random_obs()
    actions, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "foster.zip"
    model.save(path)
    assert path.exists()

    loaded = FosterAC.load(path, env=gym.make("CameraGrid-v0", grid=(5, 5)))
    assert_same_parameters(model, loaded)
    assert loaded.policy.grid == model.policy.grid
    assert loaded.policy.mode == model.policy.mode
    assert (loaded.gamma, loaded.beta, loaded.lost_penalty) == (0.7, 2.0, 0.2)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], actions)
    values = model.policy.predict_values(th.as_tensor(obs))
    assert values.shape == (len(obs), 1)
    np.testing.assert_array_equal(loaded.policy.predict_values(th.as_tensor(obs)).numpy(), values.numpy())

    # Further learning works and changes the loaded weights.
    before = weights(loaded)
    loaded.learn(500, reset_num_timesteps=False)
    assert loaded.num_timesteps == 2000
    after = weights(loaded)
    assert not np.array_equal(before[0], after[0]) or not np.array_equal(before[1], after[1])


def test_load_without_env_then_set_env(tmp_path):
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0).learn(500)
    model.save(tmp_path / "m")
    loaded = FosterAC.load(tmp_path / "m.zip")
    assert loaded.get_env() is None
    np.testing.assert_array_equal(
        loaded.predict(random_obs(), deterministic=True)[0], model.predict(random_obs(), deterministic=True)[0]
    )
    loaded.set_env(gym.make("CameraGrid-v0", grid=(5, 5)))
    loaded.learn(200)
    assert loaded.num_timesteps == 200
    # load() also accepts an env with another number of envs.
    two = FosterAC.load(tmp_path / "m.zip", env=make_vec_env("CameraGrid-v0", n_envs=2, env_kwargs=dict(grid=(5, 5))))
    two.learn(200)
    assert two.num_timesteps == 200 and two.n_envs == 2


def test_set_env_on_trained_model():
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0).learn(300)
    model.set_env(gym.make("CameraGrid-v0", grid=(5, 5)))
    model.learn(300)
    assert model.num_timesteps == 300


def test_get_set_parameters_between_models(tmp_path):
    a = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0).learn(1500)
    b = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=1)
    b.set_parameters(a.get_parameters())
    assert_same_parameters(a, b)
    obs = random_obs()
    np.testing.assert_array_equal(b.predict(obs, deterministic=True)[0], a.predict(obs, deterministic=True)[0])
    # The learner still writes to the parameters that were loaded (the numpy views share their memory).
    b.learn(300)
    w_view, _ = b.policy.numpy_weights()
    np.testing.assert_array_equal(w_view, b.get_parameters()["policy"]["critic_weights"].numpy())
    assert not np.array_equal(w_view, a.get_parameters()["policy"]["critic_weights"].numpy())
    # From a file as well.
    a.save(tmp_path / "a.zip")
    c = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=2)
    c.set_parameters(str(tmp_path / "a.zip"))
    assert_same_parameters(a, c)


def test_set_parameters_with_other_grid_names_both_shapes(tmp_path):
    a = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)  # 25 cells
    b = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), policy_kwargs=dict(grid=(4, 4)))
    with pytest.raises(ValueError, match=r"(?s)critic_weights.*\(25,\).*\(4, 4\).*\(16,\)"):
        b.set_parameters(a.get_parameters())
    a.save(tmp_path / "a.zip")
    with pytest.raises(ValueError, match=r"(?s)\(25,\).*\(16,\)"):
        b.set_parameters(str(tmp_path / "a.zip"))


# ------------------------------------------------------------------ determinism


def train_weights(seed, n=2000, env_id="CameraGrid-v0"):
    model = FosterAC("PlaceCellPolicy", gym.make(env_id, grid=(5, 5)), seed=seed).learn(n)
    return weights(model)


def test_same_seed_same_weights_different_seed_differs():
    w1, z1 = train_weights(3)
    w2, z2 = train_weights(3)
    assert np.array_equal(w1, w2) and np.array_equal(z1, z2)
    w3, z3 = train_weights(4)
    assert not (np.array_equal(w1, w3) and np.array_equal(z1, z3))


def test_four_envs_train_and_update():
    env = make_vec_env("CameraGrid-v0", n_envs=4, seed=0, env_kwargs=dict(grid=(5, 5)))
    model = FosterAC("PlaceCellPolicy", env, seed=0)
    assert model.n_envs == 4
    model.learn(4000)
    assert model.num_timesteps == 4000
    w, z = weights(model)
    assert np.count_nonzero(w) > 20 and np.count_nonzero(z) > 20
    assert model._episode_num > 50
    result = evaluate_exhaustive(model, gym.make("CameraGrid-v0", grid=(5, 5)))
    assert result.solved()


def test_four_envs_deterministic():
    def run():
        env = make_vec_env("CameraGrid-v0", n_envs=4, env_kwargs=dict(grid=(5, 5)))
        return weights(FosterAC("PlaceCellPolicy", env, seed=7).learn(800))

    (w1, z1), (w2, z2) = run(), run()
    assert np.array_equal(w1, w2) and np.array_equal(z1, z2)


def test_roulette_uniforms_drawn_in_blocks_are_the_per_step_stream():
    # learn() draws the wheel's uniforms in blocks; the numbers, and where the generator ends, must be those of
    # one draw per step: learning in pieces of odd sizes gives the weights of one learn() of the same length.
    def run(pieces):
        env = make_vec_env("CameraGrid-v0", n_envs=4, seed=1, env_kwargs=dict(grid=(5, 5)))
        model = FosterAC("PlaceCellPolicy", env, seed=7)
        for n in pieces:
            model.learn(n, reset_num_timesteps=False)
        return weights(model), model._rng.random()

    (w1, z1), next1 = run([1200])
    (w2, z2), next2 = run([4, 1020, 176])
    assert np.array_equal(w1, w2) and np.array_equal(z1, z2) and next1 == next2
    per_step = np.random.default_rng(7)  # one draw of n_envs numbers per step, 300 steps
    for _ in range(300):
        per_step.random(4)
    assert next1 == per_step.random()


# ------------------------------------------------------------------- learning


@pytest.mark.parametrize("env_id", ["CameraGrid-v0", "NavigationGrid-v0"])
def test_solves_9x7_with_defaults(env_id):
    model = FosterAC("PlaceCellPolicy", gym.make(env_id, grid=(9, 7)), seed=0)
    assert model.policy.grid == (9, 7)  # the env's grid by default
    assert model.policy.mode == "winner"
    untrained = evaluate_exhaustive(model, gym.make(env_id, grid=(9, 7)))
    assert not untrained.solved()
    model.learn(10_000)
    result = evaluate_exhaustive(model, gym.make(env_id, grid=(9, 7)))
    assert result.error <= 0.05
    assert result.success_rate == 1.0


# ------------------------------------------------------------------ callbacks


def test_eval_callback_stops_on_reward_threshold(tmp_path):
    stop = StopTrainingOnRewardThreshold(reward_threshold=0.99)
    eval_cb = EvalCallback(
        Monitor(gym.make("CameraGrid-v0", grid=(5, 5))),
        n_eval_episodes=5,
        eval_freq=250,
        callback_on_new_best=stop,
        best_model_save_path=str(tmp_path),
        log_path=str(tmp_path),
        verbose=0,
    )
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)
    model.learn(30_000, callback=eval_cb)
    assert model.num_timesteps < 30_000  # stopped early
    assert eval_cb.best_mean_reward >= 0.99
    assert (tmp_path / "best_model.zip").exists()
    assert (tmp_path / "evaluations.npz").exists()
    best = FosterAC.load(tmp_path / "best_model.zip")
    assert best.policy.grid == (5, 5)


def test_checkpoint_callback(tmp_path):
    checkpoint = CheckpointCallback(save_freq=200, save_path=str(tmp_path), name_prefix="foster")
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)
    model.learn(600, callback=checkpoint)
    files = sorted(os.path.basename(p) for p in glob.glob(str(tmp_path / "foster_*.zip")))
    assert files == ["foster_200_steps.zip", "foster_400_steps.zip", "foster_600_steps.zip"]
    assert FosterAC.load(tmp_path / "foster_600_steps.zip").policy.grid == (5, 5)


def test_progress_bar():
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tqdm's experimental-rich warning
        model.learn(200, progress_bar=True)
    assert model.num_timesteps == 200


def test_exhaustive_eval_callback_stops_when_solved():
    callback = ExhaustiveEvalCallback(
        "CameraGrid-v0", env_kwargs=dict(grid=(5, 5)), eval_freq=250, stop_when_solved=True
    )
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)
    model.learn(30_000, callback=CallbackList([callback]))
    assert callback.solved_at is not None
    assert model.num_timesteps == callback.solved_at < 30_000
    steps = [s for s, _ in callback.history]
    assert steps == list(range(250, callback.solved_at + 1, 250))
    assert callback.history[-1][1].solved()
    assert all(not r.solved() for _, r in callback.history[:-1])


def test_exhaustive_eval_callback_bad_freq():
    with pytest.raises(ValueError, match="eval_freq"):
        ExhaustiveEvalCallback("CameraGrid-v0", eval_freq=0)


# -------------------------------------------------------------------- logging


def test_tensorboard_logging(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = FosterAC(
        "PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0, tensorboard_log=str(tmp_path), verbose=0
    )
    model.learn(1500, log_interval=10)
    runs = glob.glob(str(tmp_path / "FosterAC_*"))
    assert len(runs) == 1
    accumulator = EventAccumulator(runs[0], size_guidance={"scalars": 0, "images": 0})
    accumulator.Reload()
    tags = accumulator.Tags()
    for tag in (
        "rollout/ep_rew_mean",
        "rollout/ep_len_mean",
        "time/fps",
        "train/abs_td_error",
        "train/critic_value",
        "train/entropy",
        "train/lost_actions",
    ):
        assert tag in tags["scalars"], tag
    assert "train/value_and_policy" in tags["images"]
    entropy = [e.value for e in accumulator.Scalars("train/entropy")]
    assert all(0.0 <= v <= math.log(4) + 1e-6 for v in entropy)
    assert entropy[-1] < entropy[0]  # the policy sharpens
    lost = [e.value for e in accumulator.Scalars("train/lost_actions")]
    assert all(0.0 <= v <= 1.0 for v in lost)
    image = accumulator.Images("train/value_and_policy")[-1]
    assert image.width > 0 and image.height > 0


# ------------------------------------------------------------------ bad input


class TinyEnv(gym.Env):
    """A two-step env with a configurable action space and observations (NaN on demand)."""

    def __init__(
        self, action_space=None, nan_at_reset=False, nan_at_step=False, observation_space=None, outside_at_step=False
    ):
        self.observation_space = observation_space or spaces.Box(0.0, 1.0, (2,), np.float32)
        self.action_space = action_space or spaces.Discrete(4)
        self.nan_at_reset, self.nan_at_step, self.outside_at_step = nan_at_reset, nan_at_step, outside_at_step

    def _obs(self, nan, outside=False):
        if isinstance(self.observation_space, spaces.Discrete):
            return 0
        obs = np.array([np.nan if nan else 0.5, 0.5], dtype=np.float32)
        return obs * 10 + 5 if outside else obs  # the o * 10 + 5: [10, 10], outside the [0, 1] box

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._obs(self.nan_at_reset), {}

    def step(self, action):
        return self._obs(self.nan_at_step, self.outside_at_step), 0.0, False, False, {}


# FosterAC declares supported_action_spaces=(Discrete,) to SB3's BaseAlgorithm, as PPO and DQN do: SB3 then refuses
# any other action space with its own AssertionError, which names both.
def test_box_action_space_rejected_pendulum():
    with pytest.raises(AssertionError, match=r"only supports.*Discrete.*Box"):
        FosterAC("PlaceCellPolicy", "Pendulum-v1")


def test_box_action_space_rejected_tiny_env():
    box = spaces.Box(-1.0, 1.0, (2,), np.float32)
    with pytest.raises(AssertionError, match=r"only supports.*Discrete.*Box\(-1\.0, 1\.0, \(2,\)"):
        FosterAC("PlaceCellPolicy", TinyEnv(action_space=box))
    with pytest.raises(ValueError, match=r"Discrete.*Box"):
        PlaceCellPolicy(spaces.Box(0.0, 1.0, (2,), np.float32), box)


def test_non_box_observation_space_rejected():
    with pytest.raises(ValueError, match="Box"):
        FosterAC("PlaceCellPolicy", TinyEnv(observation_space=spaces.Discrete(5)))


def test_nan_observation_during_learn():
    model = FosterAC("PlaceCellPolicy", TinyEnv(nan_at_step=True), policy_kwargs=dict(grid=(3, 3)))
    with pytest.raises(ValueError, match="finite"):
        model.learn(10)


def test_nan_observation_at_reset():
    model = FosterAC("PlaceCellPolicy", TinyEnv(nan_at_reset=True), policy_kwargs=dict(grid=(3, 3)))
    with pytest.raises(ValueError, match="finite"):
        model.learn(10)


def test_nan_observation_in_predict():
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)))
    with pytest.raises(ValueError, match="finite"):
        model.predict(np.array([np.nan, 0.5], dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        model.predict(np.array([[0.5, 0.5], [0.5, np.inf]], dtype=np.float32), deterministic=True)


def test_default_grid_without_env_grid_attribute():
    model = FosterAC("PlaceCellPolicy", TinyEnv())
    assert model.policy.grid == (10, 10)
    assert model.policy.critic_weights.shape == (100,)


@pytest.mark.parametrize("sigma", [0.0, -0.5, [0.1, 0.0]])
def test_bad_sigma(sigma):
    with pytest.raises(ValueError, match="sigma"):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), policy_kwargs=dict(sigma=sigma))


def test_unknown_mode():
    with pytest.raises(ValueError, match=r"mode.*'gaussian'"):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), policy_kwargs=dict(mode="gaussian"))


@pytest.mark.parametrize("grid", [(5,), (1, 5), (5, 5, 5)])
def test_bad_grid(grid):
    with pytest.raises(ValueError, match="grid"):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), policy_kwargs=dict(grid=grid))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(gamma=1.5), "gamma"),
        (dict(gamma=-0.1), "gamma"),
        (dict(beta=float("nan")), "beta"),
        (dict(lost_penalty=-0.1), "lost_penalty"),
        (dict(lost_penalty=float("nan")), "lost_penalty"),
        (dict(learning_rate=0.0), r"learning_rate must be > 0.*got 0\.0"),
        (dict(critic_learning_rate=-1.0), r"critic_learning_rate must be > 0.*got -1\.0"),
        (dict(policy_kwargs=dict(beta=1.0)), r"beta is a FosterAC argument"),
        (dict(learning_rate=float("inf")), r"learning_rate must be > 0 and finite.*got inf"),
        (dict(learning_rate=float("nan")), r"learning_rate must be > 0 and finite.*got nan"),
        (dict(critic_learning_rate=float("inf")), r"critic_learning_rate must be > 0 and finite.*got inf"),
        (dict(learning_rate="0.1"), r"learning_rate must be a number > 0 or a schedule.*got '0\.1' of type str"),
        (dict(critic_learning_rate=None), r"critic_learning_rate must be a number > 0 or a schedule.*got None"),
    ],
)
def test_bad_hyperparameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), **kwargs)


def test_non_cpu_device_warns():
    with pytest.warns(UserWarning, match="CPU"):
        model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), device="cuda")
    assert model.device.type == "cpu"


def test_divergence_raises_a_clear_error():
    # Normalised LMS moves C(p) by eta_c delta per update: a learning rate of 10 overshoots ninefold, and blows up.
    model = FosterAC(
        "PlaceCellPolicy",
        gym.make("CameraGrid-v0", grid=(20, 20)),
        learning_rate=10.0,
        critic_learning_rate=10.0,
        policy_kwargs=dict(mode="population", sigma=10.0),
        seed=0,
    )
    with np.errstate(over="ignore", invalid="ignore"), pytest.raises(ValueError, match=r"diverged.*learning_rate"):
        model.learn(20_000)


@pytest.mark.parametrize("mode", ["winner", "population"])
def test_training_statistics_are_running_sums_without_dumps(mode):
    # With log_interval=None nothing is ever dumped; the statistics are sums, so they take no more memory.
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0, policy_kwargs=dict(mode=mode))
    model.learn(3000, log_interval=None).learn(2000, log_interval=None, reset_num_timesteps=False)
    assert model._learn_state.stats.shape == (winner_step.N_STATS,)  # running sums, one per statistic
    assert model._learn_state.stats[STAT_STEPS] == 5000


def test_the_earlier_tuned_population_config_no_longer_diverges_on_64x48(step_implementation):
    # The camera config tuned on 20x20 (population, sigma 0.0818 in observation units) on 64x48 diverged at step
    # 1,069 of seed 0 (non-finite weights): sum f^2 grew to about 30 there. The same cells (0.0818 = 5.15 and
    # 3.84 node spacings on 64x48) with normalised LMS train on, with values bounded by the reward of 1.
    model = FosterAC(
        "PlaceCellPolicy",
        gym.make("CameraGrid-v0", grid=(64, 48)),
        learning_rate=0.12520653814999466,
        critic_learning_rate=0.269388301928541,
        gamma=0.7953540542751054,
        beta=2.5578753079677288,
        policy_kwargs=dict(mode="population", sigma=[0.08179950311152079 * 63, 0.08179950311152079 * 47]),
        seed=0,
    )
    np.testing.assert_allclose(model.policy.place_cells.sigma, 0.08179950311152079)
    model.learn(1500)
    w, z = weights(model)
    assert np.all(np.isfinite(z)) and 0 < np.max(np.abs(w)) <= 1.0


def test_non_finite_weights_raise_a_clear_error_and_keep_the_weights():
    model = hand_model()
    w = np.zeros(25)
    w[BELOW_CORNER_CELL] = np.inf  # C(p_t+1) = inf: the TD error is not finite
    z = np.zeros((4, 25))
    z[TILT_UP, CORNER_CELL] = SURE
    set_weights(model, w, z)
    with np.errstate(invalid="ignore"), pytest.raises(ValueError, match=r"diverged at step 1.*learning_rate"):
        step_from(model, CORNER)
    w_after, z_after = weights(model)
    np.testing.assert_array_equal(w_after, w.astype(np.float32))
    np.testing.assert_array_equal(z_after, z.astype(np.float32))


# ------------------------------------------------- one implementation per mode


def test_each_mode_runs_its_own_step_once_per_env_step(monkeypatch):
    calls = {}
    for module in (winner_step, population_step):
        for name in ("act", "learn", "learn_with_traces"):
            function, key = getattr(module, name), f"{module.__name__.rsplit('.', 1)[1]}.{name}"
            calls[key] = 0

            def counted(*args, _function=function, _key=key):
                calls[_key] += 1
                return _function(*args)

            monkeypatch.setattr(module, name, counted)
    hand_model().learn(10)
    hand_model(policy_kwargs=dict(mode="population")).learn(7)
    hand_model(policy_kwargs=dict(mode="population"), trace_decay=0.5).learn(5)
    assert calls == {
        "winner_step.act": 10, "winner_step.learn": 10, "winner_step.learn_with_traces": 0,
        "population_step.act": 12, "population_step.learn": 7, "population_step.learn_with_traces": 5,
    }  # fmt: skip


def train_9x7(n_envs, steps, split=False, **kwargs):
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=3, env_kwargs={"grid": (9, 7)})
    model = FosterAC("PlaceCellPolicy", env, seed=3, **kwargs)
    if split:
        model.learn(steps // 2).learn(steps - steps // 2, reset_num_timesteps=False)
    else:
        model.learn(steps)
    return weights(model), model._episode_num


@pytest.mark.parametrize("n_envs", [1, 4])
def test_jitted_and_plain_python_steps_train_the_same_weights(n_envs, step_implementation, monkeypatch):
    if step_implementation == "python":
        pytest.skip("the test runs both implementations itself")
    (w_jitted, z_jitted), episodes_jitted = train_9x7(n_envs, 3000)
    use_plain_python(monkeypatch)
    (w_python, z_python), episodes_python = train_9x7(n_envs, 3000)
    assert episodes_jitted == episodes_python > 50
    np.testing.assert_array_equal(w_jitted, w_python)
    np.testing.assert_array_equal(z_jitted, z_python)


@pytest.mark.parametrize("mode", ["winner", "population"])
def test_two_learn_calls_are_one_run(mode):
    kwargs = dict(policy_kwargs=dict(mode=mode))
    (w_once, z_once), episodes_once = train_9x7(2, 2000, **kwargs)
    (w_split, z_split), episodes_split = train_9x7(2, 2000, split=True, **kwargs)
    assert episodes_once == episodes_split
    np.testing.assert_array_equal(w_once, w_split)
    np.testing.assert_array_equal(z_once, z_split)


@pytest.mark.parametrize("n_envs", [1, 3])
@pytest.mark.parametrize("trace_decay", [None, 0.0])
def test_winner_mode_trains_exactly_what_the_dense_equations_train(n_envs, trace_decay):
    # The golden run is the paper's TD(0) by the dense equations: lambda = 0 (and the default) is today's update.
    steps = 3000
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=5, env_kwargs={"grid": (9, 7)})
    kwargs = {} if trace_decay is None else dict(trace_decay=trace_decay)
    model = FosterAC("PlaceCellPolicy", env, seed=5, **kwargs).learn(steps)
    assert model.trace_decay == 0.0 and model._learn_state.traces == ()  # no trace is kept
    w_reference, z_reference = train_by_the_equations(n_envs, steps, seed=5)
    w, z = weights(model)
    assert np.count_nonzero(z) > 50
    np.testing.assert_array_equal(w, w_reference)
    np.testing.assert_array_equal(z, z_reference)


@pytest.mark.parametrize("n_envs", [1, 3])
def test_winner_mode_with_traces_trains_what_the_dense_equations_with_traces_train(n_envs):
    # gamma lambda = 0.56 keeps 32 visits per env; the dense reference keeps every trace, the older ones
    # below 1e-8, so the weights agree to float32 rounding.
    steps = 3000
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=5, env_kwargs={"grid": (9, 7)})
    model = FosterAC("PlaceCellPolicy", env, seed=5, trace_decay=0.8).learn(steps)
    assert model._learn_state.traces[0].shape == (n_envs, 32)
    w_reference, z_reference = train_by_the_equations(n_envs, steps, seed=5, trace_decay=0.8)
    w_td0, _ = train_by_the_equations(n_envs, steps, seed=5)
    w, z = weights(model)
    assert np.max(np.abs(w - w_td0)) > 0.1  # traces change what is learned
    np.testing.assert_allclose(w, w_reference, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(z, z_reference, rtol=1e-6, atol=1e-6)


def test_population_mode_traces_by_hand():
    # Two steps up from the corner, gamma lambda = 0.45: the second update uses e = 0.45 (1 - f_2) x_1 + x_2.
    model = hand_model(policy_kwargs=dict(mode="population"), trace_decay=0.5)
    w = np.random.default_rng(4).uniform(-0.5, 0.5, 25)
    z = np.zeros((4, 25))
    z[TILT_UP] = SURE
    set_weights(model, w, z)
    model.env.set_options({"start": CORNER})
    model.learn(total_timesteps=2)  # (0, 0) -> (0, 1) -> (0, 2)
    f1, f2, f3 = node_firing_5x5((0, 0)), node_firing_5x5((0, 1)), node_firing_5x5((0, 2))
    x1, x2 = normalised_5x5(f1), normalised_5x5(f2)
    delta1 = GAMMA * np.dot(w, f2) - np.dot(w, f1)
    w1 = w + CRITIC_LR * delta1 * x1
    delta2 = GAMMA * np.dot(w1, f3) - np.dot(w1, f2)
    e2 = GAMMA * 0.5 * (1 - f2) * x1 + x2
    z_expected = z.copy()
    z_expected[TILT_UP] += ACTOR_LR * (delta1 * x1 + delta2 * e2)
    assert_weights(model, w1 + CRITIC_LR * delta2 * e2, z_expected)


@pytest.mark.parametrize("trace_decay", [-0.1, 1.5, "0.5", True])
def test_bad_trace_decay(trace_decay):
    with pytest.raises(ValueError, match=r"trace_decay \(lambda\) must be a number in \[0, 1\]"):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), trace_decay=trace_decay)


def test_trace_decay_too_close_to_one_for_winner_lists_says_so():
    with pytest.raises(ValueError, match="more than 10000 steps"):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), gamma=1.0, trace_decay=1.0)


# ------------------------------------------------------------ what callbacks see


class EditingRecorder(BaseCallback):
    """Records each step's locals and actions; after the first step it makes PAN_LEFT certain everywhere."""

    def __init__(self):
        super().__init__()
        self.names, self.actions = [], []

    def _on_step(self):
        self.names.append(set(self.locals))
        self.actions.append(self.locals["actions"].tolist())
        if self.n_calls == 1:
            _, z = self.model.policy.numpy_weights()
            z[:] = 0.0
            z[PAN_LEFT] = SURE
        return True


def test_callbacks_see_the_same_locals_and_their_weight_edits_act_at_the_next_step():
    recorders = {}
    for mode in ("winner", "population"):
        model = hand_model(policy_kwargs=dict(mode=mode))
        z = np.zeros((4, 25))
        z[TILT_UP] = SURE
        set_weights(model, np.zeros(25), z)
        model.env.set_options({"start": CORNER})
        recorders[mode] = EditingRecorder()
        model.learn(3, callback=recorders[mode])
        assert recorders[mode].actions == [[TILT_UP], [PAN_LEFT], [PAN_LEFT]], mode
    names = recorders["winner"].names[0]
    assert names == recorders["population"].names[0]
    assert {"actions", "new_obs", "rewards", "dones", "infos", "terminated", "truncated", "delta", "lost"} <= names


# ------------------------------------------- the robustness pass: grids, rates, boxes, files


def test_load_and_set_env_refuse_an_env_with_another_grid(tmp_path):
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(9, 7)), seed=0)
    model.save(tmp_path / "m9x7")
    both_grids = r"grid \(9, 7\).*the env has grid \(20, 20\)"
    with pytest.raises(ValueError, match=both_grids):
        FosterAC.load(tmp_path / "m9x7.zip", env=gym.make("CameraGrid-v0", grid=(20, 20)))
    loaded = FosterAC.load(tmp_path / "m9x7.zip")
    for m in (model, loaded):
        with pytest.raises(ValueError, match=both_grids):
            m.set_env(gym.make("NavigationGrid-v0", grid=(20, 20)))
    assert model.get_env().get_attr("grid")[0] == (9, 7)  # the refused env was not set
    # The model's own grid, and an env without a grid attribute (not checked), are fine.
    FosterAC.load(tmp_path / "m9x7.zip", env=gym.make("CameraGrid-v0", grid=(9, 7))).learn(50)
    loaded.set_env(gym.make("NavigationGrid-v0", grid=(9, 7)))
    loaded.set_env(TinyEnv())
    # A model with a coarser place-cell grid stays usable on the env it was built for.
    coarse = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(9, 7)), policy_kwargs=dict(grid=(5, 4)))
    coarse.save(tmp_path / "coarse")
    assert FosterAC.load(tmp_path / "coarse.zip", env=gym.make("CameraGrid-v0", grid=(9, 7))).policy.grid == (5, 4)


@pytest.mark.parametrize("mode", ["winner", "population"])
@pytest.mark.parametrize(
    ("rates", "message", "stopped_at"),
    [
        (dict(learning_rate=lambda p: float("nan")), r"learning_rate .* gave nan at progress_remaining=1\.0", 0),
        (dict(learning_rate=linear_schedule(-0.1)), r"learning_rate .* gave -0\.1 at progress_remaining=1\.0", 0),
        (dict(critic_learning_rate=lambda p: 0.0), r"critic_learning_rate .* gave 0\.0 at", 0),
        (dict(learning_rate=lambda p: 0.5 if p > 0.5 else float("inf")), r"gave inf at progress_remaining=0\.5", 250),
    ],
)
def test_schedule_values_that_are_not_finite_and_positive_stop_training(mode, rates, message, stopped_at):
    model = FosterAC("PlaceCellPolicy", TinyEnv(), seed=0, policy_kwargs=dict(grid=(3, 3), mode=mode), **rates)
    with pytest.raises(ValueError, match=message + r".*a learning rate must be finite and > 0"):
        model.learn(500)
    assert model.num_timesteps == stopped_at
    assert all(np.all(np.isfinite(a)) for a in weights(model))


@pytest.mark.parametrize("mode", ["winner", "population"])
def test_weights_that_would_become_non_finite_stop_training_and_are_kept(mode):
    # A finite rate and finite TD errors, but eta_a delta overflows the float32 actor weights at the first reward:
    # the TD error alone stays finite, so only a check of the weights sees it.
    model = FosterAC(
        "PlaceCellPolicy",
        gym.make("CameraGrid-v0", grid=(5, 5)),
        learning_rate=1e300,
        seed=0,
        policy_kwargs=dict(mode=mode),
    )
    with (
        np.errstate(over="ignore", invalid="ignore"),
        pytest.raises(ValueError, match=r"diverged at step \d+.*non-finite"),
    ):
        model.learn(5000)
    assert 0 < model.num_timesteps < 5000
    w, z = weights(model)
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(z))


@pytest.mark.parametrize("mode", ["winner", "population"])
def test_observations_outside_the_box_stop_learn(mode):
    outside = r"observation \[10\.0, 10\.0\].*outside the observation box.*low=\[0\.0, 0\.0\].*high=\[1\.0, 1\.0\]"
    model = FosterAC("PlaceCellPolicy", TinyEnv(outside_at_step=True), policy_kwargs=dict(grid=(3, 3), mode=mode))
    with pytest.raises(ValueError, match=outside):
        model.learn(10)
    assert model.num_timesteps == 1
    assert not any(np.any(a) for a in weights(model))
    with pytest.raises(ValueError, match=outside):  # at the first reset too
        model.set_env(ScaledObservations(CameraGridEnv(grid=(5, 5))))
        model.learn(10)


class ScaledObservations(gym.ObservationWrapper):
    """An env whose observations all read ``[10, 10]``, outside the ``[0, 1]`` box it declares."""

    def observation(self, observation):
        return np.full_like(observation, 10.0)


def test_observations_outside_the_box_in_predict():
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)))
    with pytest.raises(ValueError, match=r"observation \[10\.0, 7\.5\].*outside the observation box.*high=\[1\.0"):
        model.predict(np.array([0.5, 0.25], np.float32) * 10 + 5)
    with pytest.raises(ValueError, match=r"observation \[2\.0, 0\.0\] \(row 1"):
        model.policy.predict_values(th.tensor([[0.5, 0.5], [2.0, 0.0]]))
    on_the_bounds = np.array([[0.0, 0.0], [1.0, 1.0]], np.float32)  # inside, as gymnasium's Box.contains says
    assert model.predict(on_the_bounds, deterministic=True)[0].shape == (2,)


def test_load_a_ppo_model_says_it_is_not_a_foster_ac_model(tmp_path):
    PPO("MlpPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), n_steps=16, batch_size=16, device="cpu").save(
        tmp_path / "p"
    )
    with pytest.raises(ValueError, match=r"p\.zip is not a FosterAC model: its policy is ActorCriticPolicy.*PPO\.load"):
        FosterAC.load(tmp_path / "p.zip")


def damaged_copy(source, target, policy_pth):
    """``source`` with its policy.pth replaced by ``policy_pth`` (bytes), or removed (None)."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            if item.filename != "policy.pth":
                zout.writestr(item, zin.read(item.filename))
            elif policy_pth is not None:
                zout.writestr(item, policy_pth(zin.read(item.filename)))


def saved_state(**tensors):
    """A policy.pth holding ``tensors``."""
    buffer = io.BytesIO()
    th.save(tensors, buffer)
    return buffer.getvalue()


@pytest.mark.parametrize(
    ("policy_pth", "message"),
    [
        (lambda b: b[: len(b) // 2], r"d\.zip is not a readable saved model: RuntimeError"),
        (lambda b: b"x" * len(b), r"d\.zip is not a readable saved model: UnpicklingError"),
        (None, r"d\.zip has no policy\.pth"),
        (
            lambda b: saved_state(bias=th.zeros(3)),
            r"policy\.pth do not fit a PlaceCellPolicy: missing \['actor_weights',",
        ),
        (
            lambda b: saved_state(**{**th.load(io.BytesIO(b)), "critic_weights": th.zeros(3)}),
            r"policy\.pth: critic_weights have shape \(3,\) but this model's place-cell grid \(5, 5\).*needs \(25,\)",
        ),
    ],
)
def test_load_a_damaged_policy_pth_says_what_is_wrong(tmp_path, policy_pth, message):
    FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5))).save(tmp_path / "m")
    damaged_copy(tmp_path / "m.zip", tmp_path / "d.zip", policy_pth)
    with pytest.raises(ValueError, match=message):
        FosterAC.load(tmp_path / "d.zip")


def test_a_model_saved_with_sigma_in_observation_units_is_refused_with_the_sigma_that_loads_it(tmp_path):
    # Saved with 0.8 spacings (0.2 in observation units on 5x5); an older sb3-mac wrote sigma=0.2 in its
    # policy_kwargs for those very cells, which now reads as 0.2 spacings.
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    FosterAC("PlaceCellPolicy", env, policy_kwargs=dict(mode="population", sigma=0.8), seed=0).save(tmp_path / "m")
    old_kwargs = {"mode": "population", "sigma": 0.2, "grid": (5, 5)}
    with pytest.raises(ValueError, match=r"sigma is now given in node spacings.*'sigma': \[0\.8, 0\.8\]"):
        FosterAC.load(tmp_path / "m.zip", custom_objects={"policy_kwargs": old_kwargs})
    model = FosterAC.load(tmp_path / "m.zip", custom_objects={"policy_kwargs": old_kwargs | {"sigma": [0.8, 0.8]}})
    np.testing.assert_allclose(model.policy.place_cells.sigma, [0.2, 0.2])


def test_sigma_of_the_wrong_length_says_what_was_expected():
    with pytest.raises(ValueError, match=r"sigma must be a number > 0 or 2 of them .*got \[0\.1, 0\.2, 0\.3\]"):
        FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), policy_kwargs=dict(sigma=[0.1, 0.2, 0.3]))


def test_beta_has_one_owner_the_policy(tmp_path):
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), beta=3.0, seed=0)
    assert model.beta == model.policy.beta == 3.0
    assert "beta" not in vars(model) and "beta" not in model.policy_kwargs
    model.beta = 0.5  # e.g. a callback annealing the temperature
    assert model.policy.beta == 0.5
    model.save(tmp_path / "m")
    assert FosterAC.load(tmp_path / "m.zip").beta == 0.5
    with pytest.raises(ValueError, match="beta must be a finite number, got inf"):
        model.beta = float("inf")


def test_set_env_takes_another_number_of_envs(tmp_path):
    """A unit trained on 8 envs fine-tunes on one env (the robot envs are single) with set_env, saved or not;
    SB3's own set_env would refuse 1 != 8. The weights it learned are where the fine-tuning starts."""
    from mac_envs import make_grid_vec_env

    model = FosterAC("PlaceCellPolicy", make_grid_vec_env("CameraGrid-v0", n_envs=8, seed=0), seed=0)
    model.learn(2000)
    model.save(tmp_path / "unit")
    for unit in (model, FosterAC.load(tmp_path / "unit", device="cpu")):
        before = unit.policy.actor_weights.clone()
        unit.set_env(DummyVecEnv([lambda: gym.make("CameraGrid-v0")]))
        assert unit.n_envs == 1
        unit.learn(300, reset_num_timesteps=False)
        assert not th.equal(before, unit.policy.actor_weights)
        assert unit.num_timesteps >= 2300
