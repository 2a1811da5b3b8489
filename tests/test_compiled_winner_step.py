"""The compiled winner-mode step does what the numpy functions of Eq. 1-7 do, step by step."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from sb3_mac.foster_ac import winner_step as compiled
from sb3_mac.foster_ac.equations import (
    action_probabilities,
    actor_activations_winner,
    actor_update_winner,
    critic_update_winner,
    critic_winner,
    sample_action,
    td_error,
)
from sb3_mac.place_cells import PlaceCells

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

GAMMA, CRITIC_LR, ACTOR_LR, LOST_PENALTY, BETA = 0.7, 0.5, 0.3, 0.1, 2.0


def random_case(rng, n_envs, grid=(6, 4), low=(0.0, -1.0), high=(1.0, 1.0)):
    box = spaces.Box(np.array(low, np.float32), np.array(high, np.float32))
    cells = PlaceCells(box, grid)
    n_cells = cells.n_cells
    # Observations: some on centres, some between them, some outside the box (clamped).
    obs = rng.uniform(np.array(low) - 0.3, np.array(high) + 0.3, size=(n_envs, 2)).astype(np.float32)
    obs[: n_envs // 3] = cells.centres[rng.integers(0, n_cells, n_envs // 3)]
    case = dict(
        w=rng.normal(size=n_cells).astype(np.float32),
        z=rng.normal(size=(4, n_cells)).astype(np.float32),
        cells=rng.integers(0, n_cells, n_envs).astype(np.intp),
        actions=rng.integers(0, 4, n_envs).astype(np.int64),
        rewards=rng.choice([0.0, 1.0], n_envs).astype(np.float32),
        next_obs=obs,
        final_obs=rng.uniform(low, high, size=(n_envs, 2)).astype(np.float32),
        truncated=rng.random(n_envs) < 0.3,
        terminated=rng.random(n_envs) < 0.3,
        lost=rng.random(n_envs) < 0.3,
        uniforms=rng.random(n_envs),
        entropy=rng.random(n_envs),
    )
    case["terminated"] &= ~case["truncated"]
    return cells, case


def run_compiled(cells, case):
    n_envs = len(case["cells"])
    out = dict(
        next_cells=np.empty(n_envs, np.intp),
        next_actions=np.empty(n_envs, np.int64),
        next_entropy=np.empty(n_envs),
        delta=np.empty(n_envs),
    )
    stats = np.zeros(5)
    code = compiled.winner_step(
        case["w"], case["z"], case["cells"], case["actions"], case["rewards"], case["next_obs"], case["final_obs"],
        case["truncated"], case["terminated"], case["lost"], GAMMA, CRITIC_LR, ACTOR_LR, LOST_PENALTY, BETA,
        case["uniforms"], compiled.cell_geometry(cells), case.get("entropy", np.zeros(n_envs)), out["next_cells"],
        out["next_actions"], out["next_entropy"], out["delta"], stats,
    )  # fmt: skip
    return code, out, stats


def run_numpy(cells, case):
    """The same step with the numpy functions, as FosterAC's numpy path does it."""
    w, z = case["w"], case["z"]
    next_cells = cells.winner(case["next_obs"])
    bootstrap = np.where(case["truncated"], cells.winner(case["final_obs"]), next_cells)
    critic_now = critic_winner(w, case["cells"])
    delta = td_error(case["rewards"], GAMMA, critic_winner(w, bootstrap), critic_now, case["terminated"])
    critic_update_winner(w, CRITIC_LR, delta, case["cells"])
    actor_update_winner(z, ACTOR_LR, delta, case["cells"], case["actions"])
    lost = case["lost"]
    np.subtract.at(z, (case["actions"][lost], case["cells"][lost]), LOST_PENALTY)
    probabilities = action_probabilities(actor_activations_winner(z, next_cells), BETA)
    next_actions = sample_action(probabilities, case["uniforms"])
    next_entropy = -(probabilities * np.log(probabilities)).sum(axis=1)
    stats = [len(delta), np.abs(delta).sum(), critic_now.sum(), case["entropy"].sum(), lost.sum()]
    expected = dict(next_cells=next_cells, next_actions=next_actions, next_entropy=next_entropy, delta=delta)
    return expected, np.array(stats)


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("n_envs", [1, 3, 8])
def test_matches_the_numpy_equations(seed, n_envs):
    rng = np.random.default_rng(seed)
    cells, case = random_case(rng, n_envs)
    mine = {key: value.copy() for key, value in case.items()}
    code, out, stats = run_compiled(cells, mine)
    expected, expected_stats = run_numpy(cells, case)
    assert code == compiled.OK
    np.testing.assert_array_equal(out["next_cells"], expected["next_cells"])
    np.testing.assert_allclose(out["delta"], expected["delta"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(mine["w"], case["w"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(mine["z"], case["z"], rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(out["next_actions"], expected["next_actions"])
    np.testing.assert_allclose(out["next_entropy"], expected["next_entropy"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(stats, expected_stats, rtol=1e-6, atol=1e-6)


def test_by_hand_one_env():
    # 3x3 cells on [0, 1]^2, spacing 0.5. p_t in cell 4 (the centre), action 2, reward 0;
    # p_t+1 = (0.9, 0.4) -> nearest centre (1.0, 0.5), cell 1 * 3 + 2 = 5.
    cells = PlaceCells(spaces.Box(0.0, 1.0, (2,), np.float32), (3, 3))
    w = np.zeros(9, np.float32)
    w[4], w[5] = 0.2, 0.5
    z = np.zeros((4, 9), np.float32)
    z[1, 5] = 1.0  # at cell 5, action 1 has a = 1: P = (1, e^2, 1, 1) / (3 + e^2)
    case = dict(
        w=w, z=z, cells=np.array([4]), actions=np.array([2]), rewards=np.array([0.0], np.float32),
        next_obs=np.array([[0.9, 0.4]], np.float32), final_obs=np.zeros((1, 2), np.float32),
        truncated=np.array([False]), terminated=np.array([False]), lost=np.array([True]),
        uniforms=np.array([0.2]),
    )  # fmt: skip
    code, out, stats = run_compiled(cells, case)
    delta = 0.0 + GAMMA * 0.5 - 0.2  # Eq. 3
    assert code == compiled.OK
    assert out["next_cells"].tolist() == [5]
    np.testing.assert_allclose(out["delta"], [delta], rtol=1e-6)
    np.testing.assert_allclose(w[4], 0.2 + CRITIC_LR * delta, rtol=1e-6)  # Eq. 4
    np.testing.assert_allclose(z[2, 4], ACTOR_LR * delta - LOST_PENALTY, rtol=1e-6)  # Eq. 7 and the lost rule
    # Roulette: P_0 = 1 / (3 + e^2) = 0.0963 < 0.2 <= P_0 + P_1, so action 1.
    assert out["next_actions"].tolist() == [1]
    assert stats[compiled.STAT_LOST] == 1 and stats[compiled.STAT_STEPS] == 1


@pytest.mark.parametrize(("where", "code"), [("next_obs", compiled.NON_FINITE_OBSERVATION), ("w", None)])
def test_non_finite_input_changes_nothing(where, code):
    rng = np.random.default_rng(0)
    cells, case = random_case(rng, 4)
    case["truncated"][:] = False
    case["terminated"][:] = False
    if where == "next_obs":
        case["next_obs"][2, 1] = np.nan
    else:
        case["w"][cells.winner(case["next_obs"])[1]] = np.inf
        code = compiled.NON_FINITE_TD_ERROR
    before = {key: case[key].copy() for key in ("w", "z")}
    result, _, _ = run_compiled(cells, case)
    assert result == code
    for key, value in before.items():
        np.testing.assert_array_equal(case[key], value)


def test_ties_go_to_the_lower_cell_like_place_cells():
    cells = PlaceCells(spaces.Box(0.0, 1.0, (2,), np.float32), (5, 5))
    midpoints = np.array([[0.125, 0.375], [0.625, 0.875], [0.5, 0.125]], np.float32)
    case = dict(
        w=np.zeros(25, np.float32), z=np.zeros((4, 25), np.float32), cells=np.zeros(3, np.intp),
        actions=np.zeros(3, np.int64), rewards=np.zeros(3, np.float32), next_obs=midpoints,
        final_obs=midpoints, truncated=np.zeros(3, bool), terminated=np.zeros(3, bool), lost=np.zeros(3, bool),
        uniforms=np.full(3, 0.5),
    )  # fmt: skip
    _, out, _ = run_compiled(cells, case)
    np.testing.assert_array_equal(out["next_cells"], cells.winner(midpoints))


@pytest.mark.parametrize(("uniform", "action"), [(0.0, 0), (0.2499, 0), (0.25, 1), (0.5, 2), (0.75, 3), (0.9999, 3)])
def test_roulette_boundaries_like_sample_action(uniform, action):
    # Equal activations: P = 1/4 exactly, cumulative sums 0.25, 0.5, 0.75 exactly.
    z = np.full((4, 3), 0.7, np.float32)
    expected = sample_action(np.full((1, 4), 0.25), np.array([uniform]))
    assert expected.tolist() == [action]
    actions, entropy = compiled.first_actions(z, np.array([1]), BETA, np.array([uniform]))
    assert actions.tolist() == [action]
    np.testing.assert_allclose(entropy, [np.log(4.0)], rtol=1e-12)
