"""The place-cell layer (Eq. 1): the numpy ``PlaceCells`` and the SB3 ``PlaceCellExtractor``."""

from __future__ import annotations

import dataclasses
import math
import re

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import A2C, DQN, PPO
from stable_baselines3.common.env_util import make_vec_env

import mac_envs  # noqa: F401  (registers the envs)
from mac_envs import CameraGridEnv, NavigationGridEnv
from sb3_mac import place_cells as place_cells_module
from sb3_mac.evaluation import evaluate_exhaustive
from sb3_mac.place_cells import MODES, PlaceCellExtractor, PlaceCells

UNIT_BOX = spaces.Box(0.0, 1.0, (2,), np.float32)


def gaussian_by_hand(p, centres, sigma):
    """Eq. 1 written out: exp(-sum_d (p_d - s_d)^2 / (2 sigma_d^2)), (n, n_cells)."""
    diff = p[:, None, :] - centres[None, :, :]
    return np.exp(-np.sum(diff**2 / (2.0 * np.asarray(sigma) ** 2), axis=-1))


def random_points(box, n, rng):
    """Points anywhere in the box (the cells tile the box and nothing outside it)."""
    return rng.uniform(box.low, box.high, size=(n, box.shape[0]))


# ----------------------------------------------------------------- geometry


@pytest.mark.parametrize("env_class", [CameraGridEnv, NavigationGridEnv])
@pytest.mark.parametrize("grid", [(3, 3), (5, 5), (9, 7), (4, 11)])
def test_centres_sit_on_env_nodes(env_class, grid):
    env = env_class(grid=grid)
    cells = PlaceCells(env.observation_space, grid)
    nx, ny = grid
    assert cells.n_cells == nx * ny
    assert cells.centres.shape == (nx * ny, 2)
    for y in range(ny):
        for x in range(nx):
            index = y * nx + x  # row-major, x fastest
            np.testing.assert_allclose(cells.centres[index], [x / (nx - 1), y / (ny - 1)], atol=1e-12)
            obs = env.normalise((x, y))[None]
            assert cells.winner(obs)[0] == index
            one_hot = cells(obs)
            assert one_hot[0, index] == 1.0 and one_hot.sum() == 1.0


def test_centres_tile_a_general_box():
    box = spaces.Box(np.array([-1.0, 2.0, 0.0]), np.array([3.0, 5.0, 1.0]), dtype=np.float64)
    cells = PlaceCells(box, (3, 4, 2))
    assert cells.n_cells == 24
    np.testing.assert_allclose(cells.centres.min(axis=0), box.low)
    np.testing.assert_allclose(cells.centres.max(axis=0), box.high)
    # Every combination of the per-axis linspaces appears exactly once.
    axes = [np.linspace(-1, 3, 3), np.linspace(2, 5, 4), np.linspace(0, 1, 2)]
    expected = {(a, b, c) for a in axes[0] for b in axes[1] for c in axes[2]}
    assert {tuple(np.round(c, 12)) for c in cells.centres} == {tuple(np.round(e, 12)) for e in expected}
    # First dimension fastest: cells 0, 1, 2 differ only in dimension 0.
    np.testing.assert_allclose(cells.centres[:3], [[-1, 2, 0], [1, 2, 0], [3, 2, 0]])
    np.testing.assert_allclose(cells.centres[3], [-1, 3, 0])


def test_int_grid_means_every_dimension():
    assert PlaceCells(UNIT_BOX, 4).grid == (4, 4)


def test_default_sigma_is_node_spacing():
    np.testing.assert_allclose(PlaceCells(UNIT_BOX, (9, 7)).sigma, [1 / 8, 1 / 6])
    box = spaces.Box(np.array([-1.0, 0.0]), np.array([3.0, 10.0]), dtype=np.float64)
    np.testing.assert_allclose(PlaceCells(box, (5, 3)).sigma, [1.0, 5.0])


def test_explicit_sigma_is_in_node_spacings_scalar_and_per_dimension():
    # 5x5 on [0, 1]^2: one spacing is 0.25.
    np.testing.assert_allclose(PlaceCells(UNIT_BOX, (5, 5), sigma=0.3).sigma, [0.075, 0.075])
    np.testing.assert_allclose(PlaceCells(UNIT_BOX, (5, 5), sigma=[0.1, 2.0]).sigma, [0.025, 0.5])
    np.testing.assert_allclose(PlaceCells(UNIT_BOX, (5, 5), sigma=[0.1, 2.0]).sigma_spacings, [0.1, 2.0])


def test_sigma_in_spacings_means_the_same_on_every_grid():
    # A cell's activation one node away is exp(-1 / (2 sigma^2)) whatever the grid: 20x20 and 64x48 alike.
    for grid in [(20, 20), (64, 48), (3, 3)]:
        cells = PlaceCells(UNIT_BOX, grid, sigma=1.6, mode="population")
        node = cells.centres[grid[0] + 1]  # cell (1, 1)
        f = cells(node)[0]
        np.testing.assert_allclose(f[grid[0] + 2], math.exp(-1 / (2 * 1.6**2)), rtol=1e-12)  # one node along x
        np.testing.assert_allclose(f[2 * grid[0] + 1], math.exp(-1 / (2 * 1.6**2)), rtol=1e-12)  # one along y


def test_extractor_refuses_a_state_saved_with_sigma_in_observation_units():
    # An older sb3-mac saved sigma=0.2 in observation units (buffer 0.2); rebuilt, 0.2 now means 0.2 spacings.
    old = PlaceCellExtractor(UNIT_BOX, (5, 5), sigma=0.8)  # 0.8 spacings = 0.2 in observation units
    new = PlaceCellExtractor(UNIT_BOX, (5, 5), sigma=0.2)
    with pytest.raises(ValueError, match=r"sigma is now given in node spacings.*\[0\.8, 0\.8\]"):
        new.load_state_dict(old.state_dict())
    PlaceCellExtractor(UNIT_BOX, (5, 5), sigma=0.8).load_state_dict(old.state_dict())  # the suggested sigma loads


# ------------------------------------------------------------------ Eq. 1


@pytest.mark.parametrize(
    ("box", "grid", "sigma"),
    [
        (UNIT_BOX, (5, 5), None),
        (UNIT_BOX, (9, 7), None),
        (UNIT_BOX, (20, 20), None),
        (UNIT_BOX, (2, 13), 0.05),
        (UNIT_BOX, (6, 4), [2.5, 0.03]),  # in node spacings: 0.5 and 0.01 in observation units
        (spaces.Box(np.array([-1.0, 2.0, 0.0]), np.array([3.0, 5.0, 1.0]), dtype=np.float64), (3, 4, 5), None),
        (spaces.Box(-2.0, 2.0, (1,), np.float32), (7,), None),
    ],
)
def test_winner_is_argmax_of_eq1(box, grid, sigma):
    cells = PlaceCells(box, grid, sigma=sigma)
    p = random_points(box, 500, np.random.default_rng(0))
    f = gaussian_by_hand(p, cells.centres, cells.sigma)
    np.testing.assert_array_equal(cells.winner(p), np.argmax(f, axis=1))
    winner_mode = cells(p)
    np.testing.assert_array_equal(winner_mode, np.eye(cells.n_cells)[np.argmax(f, axis=1)])


def test_winner_at_exact_ties_matches_argmax_of_eq1():
    # CameraGrid 9x7 with a (5, 4) place-cell grid: node x = 3 is 0.375, exactly between centres 0.25 and 0.5.
    env = CameraGridEnv(grid=(9, 7))
    cells = PlaceCells(env.observation_space, (5, 4))
    obs = np.stack([env.normalise(n) for n in [(x, y) for y in range(7) for x in range(9)]])
    f = gaussian_by_hand(obs.astype(np.float64), cells.centres, cells.sigma)
    winners = cells.winner(obs)
    # The winner is a most active cell of Eq. 1 (up to float rounding of the centres at exact ties) ...
    np.testing.assert_allclose(f[np.arange(len(obs)), winners], f.max(axis=1), rtol=1e-12)
    # ... and an exact tie goes to the lower cell: x = 0.375 lies midway between centres 0.25 (x1) and 0.5 (x2).
    assert winners[3] == 1


def test_extractor_matches_numpy_on_env_nodes_of_a_coarser_grid():
    env = CameraGridEnv(grid=(9, 7))
    cells = PlaceCells(env.observation_space, (5, 4), mode="winner")
    extractor = PlaceCellExtractor(env.observation_space, (5, 4), mode="winner")
    obs = np.stack([env.normalise(n) for n in [(x, y) for y in range(7) for x in range(9)]])
    with th.no_grad():
        np.testing.assert_array_equal(extractor(th.as_tensor(obs)).numpy(), cells(obs))


def test_population_mode_is_eq1():
    cells = PlaceCells(UNIT_BOX, (9, 7), mode="population")
    p = random_points(UNIT_BOX, 50, np.random.default_rng(1))
    np.testing.assert_allclose(cells(p), gaussian_by_hand(p, cells.centres, cells.sigma), rtol=1e-12)


def test_population_mode_hand_value_on_node():
    # 5x5, sigma = spacing: at node (1, 2) cell (x, y) fires exp(-((x-1)^2 + (y-2)^2) / 2).
    cells = PlaceCells(UNIT_BOX, (5, 5), mode="population")
    f = cells(np.array([[0.25, 0.5]]))[0]
    assert f[2 * 5 + 1] == pytest.approx(1.0)
    assert f[2 * 5 + 2] == pytest.approx(np.exp(-0.5))
    assert f[3 * 5 + 2] == pytest.approx(np.exp(-1.0))
    assert f[0] == pytest.approx(np.exp(-2.5))


def test_winner_mode_is_default_for_place_cells():
    assert PlaceCells(UNIT_BOX, (5, 5)).mode == "winner"


def test_batch_size_changes_between_calls():
    cells = PlaceCells(UNIT_BOX, (5, 5))
    assert cells(np.zeros((3, 2))).shape == (3, 25)
    out = cells(np.array([[1.0, 1.0]]))
    assert out.shape == (1, 25) and out[0, 24] == 1.0
    assert cells(np.zeros((4, 2))).sum() == 4.0


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("sigma", [0.0, -0.1, [0.1, 0.0], [0.1, -1.0], float("nan"), float("inf")])
def test_bad_sigma(sigma):
    with pytest.raises(ValueError, match="sigma"):
        PlaceCells(UNIT_BOX, (5, 5), sigma=sigma)


@pytest.mark.parametrize("sigma", [[0.1, 0.2, 0.3], [0.1], [[0.1, 0.2]], "wide"])
def test_sigma_of_the_wrong_shape_says_what_was_expected(sigma):
    with pytest.raises(ValueError, match=r"sigma must be a number > 0 or 2 of them .*got " + re.escape(repr(sigma))):
        PlaceCells(UNIT_BOX, (5, 5), sigma=sigma)


def test_unknown_mode():
    with pytest.raises(ValueError, match=r"mode.*'softmax'"):
        PlaceCells(UNIT_BOX, (5, 5), mode="softmax")


@pytest.mark.parametrize("grid", [(5,), (5, 5, 5), (1, 5), (5, 0), 1, (2.5, 3), (True, 3), "55", None])
def test_bad_grid(grid):
    with pytest.raises(ValueError, match="grid"):
        PlaceCells(UNIT_BOX, grid)


def test_grid_of_two_is_fine():
    cells = PlaceCells(UNIT_BOX, (2, 2))
    np.testing.assert_allclose(cells.centres, [[0, 0], [1, 0], [0, 1], [1, 1]])


@pytest.mark.parametrize(
    "space",
    [
        spaces.Discrete(4),
        spaces.MultiDiscrete([3, 3]),
        spaces.Box(0.0, 1.0, (2, 2), np.float32),
        spaces.Box(-np.inf, np.inf, (2,), np.float32),
    ],
)
def test_bad_observation_space(space):
    with pytest.raises(ValueError, match="Box"):
        PlaceCells(space, 5)
    with pytest.raises(ValueError, match="Box"):
        PlaceCellExtractor(space, 5)


@pytest.mark.parametrize("mode", ["winner", "population"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_observations(mode, bad):
    cells = PlaceCells(UNIT_BOX, (5, 5), mode=mode)
    with pytest.raises(ValueError, match="finite"):
        cells(np.array([[0.5, 0.5], [bad, 0.5]]))


@pytest.mark.parametrize("mode", MODES)
def test_observations_outside_the_box_are_refused_not_clamped(mode):
    # The example: o * 10 + 5 would all land in the corner cell if clamped.
    observations = np.array([[0.5, 0.5], [0.0, 0.25]], np.float32) * 10 + 5
    cells = PlaceCells(UNIT_BOX, (5, 5), mode=mode)
    extractor = PlaceCellExtractor(UNIT_BOX, (5, 5), mode=mode)
    expected = r"observation \[10\.0, 10\.0\].*outside the observation box.*low=\[0\.0, 0\.0\].*high=\[1\.0, 1\.0\]"
    with pytest.raises(ValueError, match=expected):
        cells(observations)
    with pytest.raises(ValueError, match=expected):
        cells.winner(observations)
    with pytest.raises(ValueError, match=expected), th.no_grad():
        extractor(th.as_tensor(observations))
    with pytest.raises(ValueError, match=r"\[0\.5, 1\.25\] \(row 1"):
        cells(np.array([[0.5, 0.5], [0.5, 1.25]]))


def test_observations_on_the_float32_bounds_are_inside():
    # Bounds that float32 cannot hold exactly (0.1, 0.7, ...): an observation of the box's dtype on them is inside.
    box = spaces.Box(np.array([0.1, -0.3], np.float32), np.array([0.7, 1.3], np.float32))
    cells = PlaceCells(box, (4, 3))
    on_bounds = np.array([box.low, box.high, [box.low[0], box.high[1]]], dtype=np.float32)
    assert all(box.contains(o) for o in on_bounds)
    np.testing.assert_array_equal(cells.winner(on_bounds), [0, 11, 8])
    just_outside = [np.nextafter(box.low, np.float32(-1.0)), np.nextafter(box.high, np.float32(2.0))]
    for observation in just_outside:
        assert not box.contains(observation)
        with pytest.raises(ValueError, match="outside the observation box"):
            cells.winner(observation)


def test_one_frozen_geometry_for_the_numpy_and_torch_layers():
    extractor = PlaceCellExtractor(UNIT_BOX, (9, 7), mode="winner")
    geometry = extractor.geometry
    assert geometry is extractor.cells.geometry
    assert geometry.grid == (9, 7) and geometry.n_cells == 63
    np.testing.assert_allclose(geometry.spacing, [1 / 8, 1 / 6])
    np.testing.assert_array_equal(geometry.strides, [1, 9])
    np.testing.assert_array_equal(geometry.centres, extractor.cells.centres)
    for name in ("low", "high", "spacing", "strides", "centres", "table"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(geometry, name)[0] = 0.5
    with pytest.raises(dataclasses.FrozenInstanceError):
        geometry.grid = (3, 3)


def test_the_nearest_cell_rule_compiled_and_in_plain_python_agree():
    box = spaces.Box(-2.0, 3.0, (3,), np.float32)
    cells = PlaceCells(box, (4, 7, 5))
    p = random_points(box, 400, np.random.default_rng(3))
    p = np.concatenate([p, cells.centres, box.low[None], box.high[None]]).astype(np.float32)
    table = cells.geometry.table
    python = [place_cells_module.nearest_cell.py_func(row, table) for row in p]
    np.testing.assert_array_equal(cells.winner(p), python)
    assert place_cells_module.nearest_cell.py_func(np.array([np.nan, 0.0, 0.0]), table) == -1


def test_extractor_bad_arguments():
    with pytest.raises(ValueError, match="sigma"):
        PlaceCellExtractor(UNIT_BOX, (5, 5), sigma=0.0)
    with pytest.raises(ValueError, match="mode"):
        PlaceCellExtractor(UNIT_BOX, (5, 5), mode="nope")
    with pytest.raises(ValueError, match="grid"):
        PlaceCellExtractor(UNIT_BOX, (5, 5, 5))


# -------------------------------------------------------- PlaceCellExtractor


@pytest.mark.parametrize("mode", ["winner", "population"])
@pytest.mark.parametrize("grid", [(5, 5), (9, 7), (3, 12)])
def test_extractor_matches_numpy(mode, grid):
    cells = PlaceCells(UNIT_BOX, grid, mode=mode)
    extractor = PlaceCellExtractor(UNIT_BOX, grid, mode=mode)
    assert extractor.features_dim == cells.n_cells == grid[0] * grid[1]
    p = random_points(UNIT_BOX, 300, np.random.default_rng(2)).astype(np.float32)
    with th.no_grad():
        out = extractor(th.as_tensor(p)).numpy()
    assert out.shape == (300, cells.n_cells)
    np.testing.assert_allclose(out, cells(p), atol=1e-5)


def test_extractor_defaults_and_buffers():
    extractor = PlaceCellExtractor(UNIT_BOX)
    assert extractor.mode == "population" and extractor.grid == (10, 10) and extractor.features_dim == 100
    assert sum(p.numel() for p in extractor.parameters()) == 0
    state = extractor.state_dict()
    assert set(state) == {"centres", "sigma"}
    np.testing.assert_allclose(state["sigma"].numpy(), [1 / 9, 1 / 9], rtol=1e-6)


def ppo_with_place_cells(mode, seed, env):
    return PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=64,
        n_epochs=4,
        learning_rate=3e-3,
        seed=seed,
        device="cpu",
        policy_kwargs=dict(
            features_extractor_class=PlaceCellExtractor,
            features_extractor_kwargs=dict(grid=(5, 5), mode=mode),
            net_arch=[],
        ),
    )


@pytest.mark.parametrize(("mode", "budget"), [("population", 4096), ("winner", 8192)])
def test_ppo_learns_camera_grid_with_place_cells(mode, budget):
    env = make_vec_env("CameraGrid-v0", n_envs=4, seed=0, env_kwargs=dict(grid=(5, 5)))
    model = ppo_with_place_cells(mode, 0, env)
    assert model.policy.features_extractor.features_dim == 25
    eval_env = gym.make("CameraGrid-v0", grid=(5, 5))
    untrained = evaluate_exhaustive(model, eval_env)
    assert untrained.error > 10.0 and untrained.success_rate < 0.5
    model.learn(budget)
    trained = evaluate_exhaustive(model, eval_env)
    if mode == "population":
        assert trained.success_rate == 1.0
        assert trained.error <= 0.1
    else:  # one-hot features learn more slowly; still far better than untrained
        assert trained.success_rate >= 0.9
        assert trained.error <= untrained.error / 5


@pytest.mark.parametrize("mode", ["winner", "population"])
def test_a2c_and_dqn_run_with_place_cells(mode):
    policy_kwargs = dict(
        features_extractor_class=PlaceCellExtractor, features_extractor_kwargs=dict(grid=(5, 5), mode=mode)
    )
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    a2c = A2C("MlpPolicy", env, n_steps=8, seed=0, device="cpu", policy_kwargs=policy_kwargs).learn(200)
    assert a2c.num_timesteps == 200
    assert a2c.policy.features_extractor.features_dim == 25
    dqn = DQN(
        "MlpPolicy",
        env,
        learning_starts=50,
        buffer_size=500,
        train_freq=4,
        target_update_interval=50,
        seed=0,
        device="cpu",
        policy_kwargs=policy_kwargs,
    ).learn(300)
    assert dqn.num_timesteps == 300
    assert isinstance(dqn.q_net.features_extractor, PlaceCellExtractor)
    obs = np.array([[0.0, 0.0], [1.0, 0.5]], dtype=np.float32)
    for model in (a2c, dqn):
        actions, _ = model.predict(obs, deterministic=True)
        assert actions.shape == (2,) and np.all((actions >= 0) & (actions < 4))
