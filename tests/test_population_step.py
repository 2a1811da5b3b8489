"""Population mode's compiled step (act + learn) is Eq. 1-7 over the whole Gaussian: held against the dense
equations (:mod:`sb3_mac.foster_ac.dense_step`), compiled by numba and as the plain Python functions alike, step by
step and over whole runs. The sums over the cells run in another order than numpy's matrix products, so the two
agree to rounding: the TD errors and firing rates to 1e-12 of their size, the float32 weights to one float32
rounding."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

import mac_envs  # noqa: F401  (registers the envs)
from sb3_mac.foster_ac import FosterAC, dense_step, population_step
from sb3_mac.foster_ac.winner_step import BAD_OBSERVATION, N_STATS, NON_FINITE_WEIGHT, OK
from sb3_mac.jit import AVAILABLE
from sb3_mac.place_cells import PlaceCells

GAMMA, CRITIC_LR, ACTOR_LR, LOST_PENALTY, BETA = 0.9, 0.4, 0.3, 0.1, 2.0
#: Float32 weights: the two sums may round to neighbouring float32 numbers.
WEIGHT_TOLERANCE = dict(rtol=2e-6, atol=1e-9)
NAMES = ("act", "learn", "learn_with_traces", "firing")


@pytest.fixture(params=["jitted", "python"])
def step(request):
    """The compiled functions, and their plain Python originals (``.py_func``, what runs without numba)."""
    if request.param == "python" or not AVAILABLE:
        return {name: getattr(getattr(population_step, name), "py_func", getattr(population_step, name))
                for name in NAMES}  # fmt: skip
    return {name: getattr(population_step, name) for name in NAMES}


def case(n_envs, seed, grid=(9, 7), sigma=(1.6, 1.2)):
    """A step's inputs: trained-looking float32 weights, observations on and off the nodes, every kind of ending."""
    rng = np.random.default_rng(seed)
    cells = PlaceCells(gym.spaces.Box(0.0, 1.0, (2,), np.float32), grid, sigma=sigma, mode="population")
    obs = rng.random((n_envs, 2)).astype(np.float32)
    obs[0] = cells.centres[rng.integers(cells.n_cells)]  # one exactly on a node, as the grid envs give
    arrays = dict(
        w=rng.normal(0, 0.3, cells.n_cells).astype(np.float32),
        z=rng.normal(0, 0.3, (4, cells.n_cells)).astype(np.float32),
        f_now=cells(rng.random((n_envs, 2))),
        actions=rng.integers(0, 4, n_envs),
        rewards=rng.choice([0.0, 1.0], n_envs).astype(np.float32),
        next_obs=obs,
        final_obs=rng.random((n_envs, 2)).astype(np.float32),
        use_final_obs=np.arange(n_envs) % 3 == 1,
        terminated=np.arange(n_envs) % 3 == 2,
        lost=np.arange(n_envs) % 2 == 0,
    )
    return cells, arrays


def run(function, cells, arrays, traces=None):
    """One learn call on copies; everything it wrote."""
    a = {k: v.copy() for k, v in arrays.items()}
    n_envs = len(a["actions"])
    out = dict(f_next=np.full((n_envs, cells.n_cells), np.nan), x=np.full((n_envs, cells.n_cells), np.nan),
               delta=np.full(n_envs, np.nan), stats=np.zeros(N_STATS))  # fmt: skip
    extra = () if traces is None else (GAMMA * 0.8, *(t.copy() for t in traces))
    code = function(
        a["w"], a["z"], a["f_now"], a["actions"], a["rewards"], a["next_obs"], a["final_obs"], a["use_final_obs"],
        a["terminated"], a["lost"], GAMMA, CRITIC_LR, ACTOR_LR, LOST_PENALTY, cells.centres, cells.sigma,
        cells.geometry.table, out["f_next"], out["x"], out["delta"], out["stats"], *extra,
    )  # fmt: skip
    return code, a, out, extra[1:]


@pytest.mark.parametrize("n_envs", [1, 3, 6])
@pytest.mark.parametrize("with_traces", [False, True])
def test_learn_is_the_dense_equations(step, n_envs, with_traces):
    cells, arrays = case(n_envs, seed=n_envs)
    traces = None
    if with_traces:
        rng = np.random.default_rng(7)
        traces = (rng.random((n_envs, cells.n_cells)), rng.random((n_envs, 4, cells.n_cells)))
    fast = run(step["learn_with_traces" if with_traces else "learn"], cells, arrays, traces)
    dense = run(dense_step.learn, cells, arrays, traces)
    assert fast[0] == dense[0] == OK
    np.testing.assert_allclose(fast[2]["f_next"], dense[2]["f_next"], rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(fast[2]["delta"], dense[2]["delta"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(fast[2]["x"], dense[2]["x"], rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(fast[2]["stats"], dense[2]["stats"], rtol=1e-12, atol=0)
    for name in ("w", "z"):
        assert fast[1][name].dtype == np.float32
        np.testing.assert_allclose(fast[1][name], dense[1][name], **WEIGHT_TOLERANCE)
        assert not np.array_equal(fast[1][name], arrays[name])  # the step moved them
    for got, expected in zip(fast[3], dense[3]):  # the traces, cleared where an episode ended
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    if with_traces:
        ended = arrays["terminated"] | arrays["use_final_obs"]
        assert np.all(fast[3][0][ended] == 0) and np.all(fast[3][0][~ended] > 0)


def test_act_draws_the_dense_actions(step):
    cells, arrays = case(6, seed=11)
    rng = np.random.default_rng(3)
    beta = np.array([BETA])
    for _ in range(200):
        f, uniforms = cells(rng.random((6, 2))), rng.random(6)
        fast, dense = np.full(6, -1), np.full(6, -1)
        fast_stats, dense_stats = np.zeros(N_STATS), np.zeros(N_STATS)
        step["act"](arrays["z"], f, beta, uniforms, fast, fast_stats)
        dense_step.act(arrays["z"], f, beta, uniforms, dense, dense_stats)
        np.testing.assert_array_equal(fast, dense)
        np.testing.assert_allclose(fast_stats, dense_stats, rtol=1e-12)
    assert len(set(dense.tolist())) > 1


def test_a_refused_observation_or_a_non_finite_weight_changes_nothing(step):
    cells, arrays = case(3, seed=5)
    outside = dict(arrays, next_obs=arrays["next_obs"] + np.float32(2.0))
    code, after, _, _ = run(step["learn"], cells, outside)
    assert code == BAD_OBSERVATION
    truncated_outside = dict(arrays, final_obs=np.full_like(arrays["final_obs"], np.nan))
    assert run(step["learn"], cells, truncated_outside)[0] == BAD_OBSERVATION
    # Finite weights near float32's largest, and a TD error of 1e38: the actor's update overflows float32.
    huge = dict(arrays, w=np.zeros_like(arrays["w"]), z=np.full_like(arrays["z"], 3.4e38),
                rewards=np.full(3, 1e38, np.float32), terminated=np.ones(3, bool))  # fmt: skip
    for function in (step["learn"], dense_step.learn):
        with np.errstate(over="ignore", invalid="ignore"):
            code, after, _, _ = run(function, cells, huge)
        assert code == NON_FINITE_WEIGHT
        np.testing.assert_array_equal(after["w"], huge["w"])
        np.testing.assert_array_equal(after["z"], huge["z"])


def train(monkeypatch, dense, trace_decay=0.0, n_envs=2, steps=4000):
    if dense:
        monkeypatch.setattr(population_step, "act", dense_step.act)
        monkeypatch.setattr(population_step, "learn", dense_step.learn)
        monkeypatch.setattr(population_step, "learn_with_traces", dense_step.learn)
    env = make_vec_env("NavigationGrid-v0", n_envs=n_envs, seed=4, env_kwargs={"grid": (9, 7)})
    model = FosterAC("PlaceCellPolicy", env, seed=4, gamma=0.9, trace_decay=trace_decay,
                     policy_kwargs=dict(mode="population", sigma=(0.4, 4.0)))  # fmt: skip
    model.learn(steps)
    monkeypatch.undo()
    w, z = (t.detach().numpy().copy() for t in (model.policy.critic_weights, model.policy.actor_weights))
    return w, z, model._episode_num


@pytest.mark.parametrize("trace_decay", [0.0, 0.8])
def test_a_whole_run_takes_the_dense_runs_episodes_and_weights(monkeypatch, trace_decay):
    w_fast, z_fast, episodes_fast = train(monkeypatch, dense=False, trace_decay=trace_decay)
    w_dense, z_dense, episodes_dense = train(monkeypatch, dense=True, trace_decay=trace_decay)
    assert episodes_fast == episodes_dense > 20  # the same actions, episode after episode
    np.testing.assert_allclose(w_fast, w_dense, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(z_fast, z_dense, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("grid, sigma", [((64, 48), (0.4, 4.0)), ((5, 7), 1.0), ((4, 3, 5), (1.0, 2.5, 0.7))])
def test_eq1_as_a_product_over_the_axes_is_the_dense_firing(step, grid, sigma):
    cells = PlaceCells(gym.spaces.Box(0.0, 1.0, (len(grid),), np.float32), grid, sigma=sigma, mode="population")
    obs = np.random.default_rng(0).random((5, len(grid))).astype(np.float32)
    obs[0] = cells.centres[7]
    out = np.full((5, cells.n_cells), np.nan)
    step["firing"](obs, cells.centres, cells.sigma, cells.geometry.table, out)
    dense = cells(obs)
    np.testing.assert_allclose(out, dense, rtol=1e-13, atol=1e-300)
    assert out[0, 7] == pytest.approx(1.0, abs=1e-6) and np.count_nonzero(dense > 1e-3) > len(obs)
