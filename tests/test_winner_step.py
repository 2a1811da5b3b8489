"""The winner-mode step (act + learn) is Eq. 1-7 with a one-hot f: held against the dense equations, bit for bit,
compiled by numba and as the plain Python functions alike."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium import spaces

from sb3_mac import place_cells as place_cells_module
from sb3_mac.foster_ac import winner_step
from sb3_mac.foster_ac.equations import (
    action_probabilities,
    actor_activations,
    actor_trace,
    actor_update,
    critic,
    critic_trace,
    critic_update,
    lost_landmark_update,
    place_cell_firing,
    sample_action,
    td_error,
    trace_update,
    winner_take_all,
)
from sb3_mac.jit import AVAILABLE
from sb3_mac.place_cells import PlaceCells

GAMMA, CRITIC_LR, ACTOR_LR, LOST_PENALTY, BETA = 0.7, 0.5, 0.3, 0.1, 2.0


@pytest.fixture(params=["jitted", "python"])
def implementation(request, monkeypatch):
    """Each test runs the numba-compiled functions and their plain Python originals (``.py_func``)."""
    if request.param == "python":
        for module in (place_cells_module, winner_step):
            for name, function in vars(module).copy().items():
                if hasattr(function, "py_func"):
                    monkeypatch.setattr(module, name, function.py_func)
    elif not AVAILABLE:  # pragma: no cover
        pytest.skip("numba is not installed: only the plain Python functions exist")
    return request.param


def one_hot(cells, n_cells):
    f = np.zeros((len(cells), n_cells))
    f[np.arange(len(cells)), cells] = 1.0
    return f


def random_case(rng, n_envs, grid=(6, 4), low=(0.0, -1.0), high=(1.0, 1.0), share_cells=False):
    box = spaces.Box(np.array(low, np.float32), np.array(high, np.float32))
    cells = PlaceCells(box, grid)
    n_cells = cells.n_cells
    # Observations inside the box: some on centres, the rest anywhere (ties between cells are tested apart).
    obs = rng.uniform(low, high, size=(n_envs, 2)).astype(np.float32)
    obs[: n_envs // 3] = cells.centres[rng.integers(0, n_cells, n_envs // 3)]
    if share_cells:
        start_cells = rng.integers(0, 2, n_envs)  # many envs in the same two cells, with the same actions
        actions = rng.integers(0, 2, n_envs)
    else:
        start_cells = rng.permutation(n_cells)[:n_envs]  # one env per cell
        actions = rng.integers(0, 4, n_envs)
    case = dict(
        w=rng.normal(size=n_cells).astype(np.float32),
        z=rng.normal(size=(4, n_cells)).astype(np.float32),
        cells=start_cells.astype(np.int64),
        actions=actions.astype(np.int64),
        rewards=rng.choice([0.0, 1.0], n_envs).astype(np.float32),
        next_obs=obs,
        final_obs=rng.uniform(low, high, size=(n_envs, 2)).astype(np.float32),
        truncated=rng.random(n_envs) < 0.3,
        terminated=rng.random(n_envs) < 0.3,
        lost=rng.random(n_envs) < 0.3,
        uniforms=rng.random(n_envs),
    )
    case["terminated"] &= ~case["truncated"]
    return cells, case


def run_learn(cells, case, critic_lr=CRITIC_LR, actor_lr=ACTOR_LR, traces=None):
    n_envs = len(case["cells"])
    out = dict(next_cells=np.empty(n_envs, np.int64), delta=np.empty(n_envs), stats=np.zeros(5))
    step, traces = (winner_step.learn, ()) if traces is None else (winner_step.learn_with_traces, traces)
    code = step(
        case["w"], case["z"], case["cells"], case["actions"], case["rewards"], case["next_obs"], case["final_obs"],
        case["truncated"], case["terminated"], case["lost"], GAMMA, critic_lr, actor_lr, LOST_PENALTY,
        cells.geometry.table, out["next_cells"], out["delta"], out["stats"], *traces,
    )  # fmt: skip
    return code, out


def run_act(z, cells, uniforms, beta=BETA):
    actions, stats = np.empty(len(cells), np.int64), np.zeros(5)
    winner_step.act(z, np.asarray(cells, np.int64), np.array([beta]), uniforms, actions, stats)
    return actions, stats[winner_step.STAT_ENTROPY]


def dense_reference(cells, case):
    """The same step by the dense equations, f = winner_take_all(Eq. 1), each env's update after the last."""
    w, z, n_cells = case["w"], case["z"], cells.n_cells
    f_now = one_hot(case["cells"], n_cells)
    f_next = winner_take_all(place_cell_firing(case["next_obs"].astype(np.float64), cells.centres, cells.sigma))
    f_final = winner_take_all(place_cell_firing(case["final_obs"].astype(np.float64), cells.centres, cells.sigma))
    f_bootstrap = np.where(case["truncated"][:, None], f_final, f_next)
    critic_now = critic(w, f_now)  # Eq. 2
    delta = td_error(case["rewards"], GAMMA, critic(w, f_bootstrap), critic_now, case["terminated"])  # Eq. 3
    g = np.eye(4)[case["actions"]]
    for i in range(len(delta)):  # Eq. 4, Eq. 7 and the lost-landmark rule
        critic_update(w, CRITIC_LR, delta[i : i + 1], f_now[i : i + 1])
        actor_update(z, ACTOR_LR, delta[i : i + 1], f_now[i : i + 1], g[i : i + 1])
        if case["lost"][i]:
            lost_landmark_update(z, LOST_PENALTY, f_now[i : i + 1], case["actions"][i : i + 1])
    stats = [len(delta), np.abs(delta).sum(), critic_now.sum(), 0.0, case["lost"].sum()]
    return dict(next_cells=np.argmax(f_next, axis=1), delta=delta), np.array(stats)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("n_envs", [1, 3, 8])
@pytest.mark.parametrize("share_cells", [False, True])
def test_learn_is_the_dense_equations_bit_for_bit(implementation, seed, n_envs, share_cells):
    cells, case = random_case(np.random.default_rng(seed), n_envs, share_cells=share_cells)
    mine = {key: value.copy() for key, value in case.items()}
    code, out = run_learn(cells, mine)
    expected, expected_stats = dense_reference(cells, case)
    assert code == winner_step.OK
    np.testing.assert_array_equal(out["next_cells"], expected["next_cells"])
    np.testing.assert_array_equal(out["delta"], expected["delta"])
    np.testing.assert_array_equal(mine["w"], case["w"])
    np.testing.assert_array_equal(mine["z"], case["z"])
    np.testing.assert_allclose(out["stats"], expected_stats, rtol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_learn_sums_the_batch_like_the_dense_equations(implementation, seed):
    # Envs that share a cell: the dense Eq. 4 and 7 sum the batch first; the step adds env after env.
    cells, case = random_case(np.random.default_rng(seed), 8, share_cells=True)
    case["lost"][:] = False
    mine = {key: value.copy() for key, value in case.items()}
    code, out = run_learn(cells, mine)
    f_now = one_hot(case["cells"], cells.n_cells)
    critic_update(case["w"], CRITIC_LR, out["delta"], f_now)
    actor_update(case["z"], ACTOR_LR, out["delta"], f_now, np.eye(4)[case["actions"]])
    assert code == winner_step.OK
    np.testing.assert_allclose(mine["w"], case["w"], rtol=1e-6)
    np.testing.assert_allclose(mine["z"], case["z"], rtol=1e-6)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("beta", [BETA, 0.5, 7.0])
def test_act_is_eq5_eq6_and_the_roulette_wheel(implementation, seed, beta):
    rng = np.random.default_rng(seed)
    z = rng.normal(scale=2.0, size=(4, 24)).astype(np.float32)
    cells = rng.integers(0, 24, 8)
    uniforms = rng.random(8)
    actions, entropy = run_act(z, cells, uniforms, beta)
    probabilities = action_probabilities(actor_activations(z, one_hot(cells, 24)), beta)  # Eq. 5, 6
    np.testing.assert_array_equal(actions, sample_action(probabilities, uniforms))
    np.testing.assert_allclose(entropy, -(probabilities * np.log(probabilities)).sum(), rtol=1e-12)


def test_jitted_and_plain_python_are_bit_identical(monkeypatch):
    cells, case = random_case(np.random.default_rng(7), 8, share_cells=True)
    results = []
    for use_python in (False, True):
        if use_python:
            for module in (place_cells_module, winner_step):
                for name, function in vars(module).copy().items():
                    if hasattr(function, "py_func"):
                        monkeypatch.setattr(module, name, function.py_func)
        mine = {key: value.copy() for key, value in case.items()}
        code, out = run_learn(cells, mine)
        actions, entropy = run_act(mine["z"], out["next_cells"], case["uniforms"])
        results.append((code, mine["w"], mine["z"], out["delta"], out["stats"], actions, entropy))
    for jitted, python in zip(*results):
        np.testing.assert_array_equal(jitted, python)


def test_by_hand_one_env(implementation):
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
    )  # fmt: skip
    code, out = run_learn(cells, case)
    delta = 0.0 + GAMMA * 0.5 - 0.2  # Eq. 3
    assert code == winner_step.OK
    assert out["next_cells"].tolist() == [5]
    np.testing.assert_allclose(out["delta"], [delta], rtol=1e-6)
    np.testing.assert_allclose(w[4], 0.2 + CRITIC_LR * delta, rtol=1e-6)  # Eq. 4
    np.testing.assert_allclose(z[2, 4], ACTOR_LR * delta - LOST_PENALTY, rtol=1e-6)  # Eq. 7 and the lost rule
    assert out["stats"][winner_step.STAT_LOST] == 1 and out["stats"][winner_step.STAT_STEPS] == 1
    # Roulette at cell 5: P_0 = 1 / (3 + e^2) = 0.0963 < 0.2 <= P_0 + P_1, so action 1.
    actions, entropy = run_act(z, [5], np.array([0.2]))
    p = np.array([1.0, math.exp(2.0), 1.0, 1.0]) / (3.0 + math.exp(2.0))
    assert actions.tolist() == [1]
    np.testing.assert_allclose(entropy, -(p * np.log(p)).sum(), rtol=1e-12)


@pytest.mark.parametrize(
    ("where", "code"),
    [
        ("nan_next_obs", winner_step.BAD_OBSERVATION),
        ("outside_next_obs", winner_step.BAD_OBSERVATION),
        ("outside_final_obs", winner_step.BAD_OBSERVATION),
        ("inf_critic_weight", winner_step.NON_FINITE_TD_ERROR),
        ("huge_actor_lr", winner_step.NON_FINITE_WEIGHT),
        ("huge_critic_lr", winner_step.NON_FINITE_WEIGHT),
    ],
)
def test_refused_steps_change_nothing(implementation, where, code):
    cells, case = random_case(np.random.default_rng(0), 6, share_cells=True)
    case["terminated"][:] = False
    case["truncated"][:] = False
    case["rewards"][:] = 1.0  # every TD error is far from 0
    rates = dict(critic_lr=CRITIC_LR, actor_lr=ACTOR_LR)
    if where == "nan_next_obs":
        case["next_obs"][2, 1] = np.nan
    elif where == "outside_next_obs":
        case["next_obs"][4] = case["next_obs"][4] * 10 + 5
    elif where == "outside_final_obs":
        case["truncated"][3] = True
        case["final_obs"][3, 0] = np.nextafter(np.float32(1.0), np.float32(2.0))  # just past the high bound
    elif where == "inf_critic_weight":
        case["w"][cells.winner(case["next_obs"])[1]] = np.inf
    else:  # finite rates and TD errors, but the float32 weights overflow
        rates["actor_lr" if where == "huge_actor_lr" else "critic_lr"] = 1e300
    before = {key: case[key].copy() for key in ("w", "z")}
    with np.errstate(over="ignore"):  # the plain Python step's float32 casts warn
        result, _ = run_learn(cells, case, **rates)
    assert result == code
    for key, value in before.items():
        np.testing.assert_array_equal(case[key], value)


def test_ties_go_to_the_lower_cell(implementation):
    # 5x5 cells on [0, 1]^2 (spacing 0.25): each coordinate lies exactly midway between two centres.
    cells = PlaceCells(spaces.Box(0.0, 1.0, (2,), np.float32), (5, 5))
    midpoints = np.array([[0.125, 0.375], [0.625, 0.875], [0.5, 0.125]], np.float32)
    case = dict(
        w=np.zeros(25, np.float32), z=np.zeros((4, 25), np.float32), cells=np.zeros(3, np.int64),
        actions=np.zeros(3, np.int64), rewards=np.zeros(3, np.float32), next_obs=midpoints,
        final_obs=midpoints, truncated=np.zeros(3, bool), terminated=np.zeros(3, bool), lost=np.zeros(3, bool),
    )  # fmt: skip
    _, out = run_learn(cells, case)
    # (x, y) cells: (0, 1) -> 5, (2, 3) -> 17, (2, 0) -> 2
    np.testing.assert_array_equal(out["next_cells"], [5, 17, 2])


@pytest.mark.parametrize(("uniform", "action"), [(0.0, 0), (0.2499, 0), (0.25, 1), (0.5, 2), (0.75, 3), (0.9999, 3)])
def test_roulette_boundaries_like_sample_action(implementation, uniform, action):
    # Equal activations: P = 1/4 exactly, cumulative sums 0.25, 0.5, 0.75 exactly.
    z = np.full((4, 3), 0.7, np.float32)
    assert sample_action(np.full((1, 4), 0.25), np.array([uniform])).tolist() == [action]
    actions, entropy = run_act(z, [1], np.array([uniform]))
    assert actions.tolist() == [action]
    np.testing.assert_allclose(entropy, np.log(4.0), rtol=1e-12)


# ------------------------------------------------------------------ eligibility traces


def test_trace_length_keeps_every_trace_above_the_cutoff():
    # 0.5^26 = 1.5e-8 >= 1e-8 > 0.5^27 = 7.5e-9: 27 visits, ages 0 .. 26.
    assert winner_step.TRACE_CUTOFF == 1e-8
    assert winner_step.trace_length(0.5) == 27
    assert winner_step.trace_length(0.0) == 0  # lambda = 0: TD(0), no lists at all
    assert winner_step.trace_length(0.7 * 0.9) == math.floor(math.log(1e-8) / math.log(0.63)) + 1 == 40
    cells, actions, head, powers = winner_step.new_traces(3, 0.5)
    assert cells.shape == actions.shape == (3, 27) and np.all(cells == -1) and np.all(head == -1)
    np.testing.assert_allclose(powers, 0.5 ** np.arange(27), rtol=0)
    for decay in (1.0, 0.9995):
        with pytest.raises(ValueError, match=r"gamma \* trace_decay = .* more than 10000 steps"):
            winner_step.trace_length(decay)


def dense_trace_step(cells, case, e_w, e_z, decay):
    """One step by the dense equations with replacing traces (Sutton & Barto 13.5), env after env, as reference."""
    w, z, n_cells = case["w"], case["z"], cells.n_cells
    f_now = one_hot(case["cells"], n_cells)
    f_next = winner_take_all(place_cell_firing(case["next_obs"].astype(np.float64), cells.centres, cells.sigma))
    f_final = winner_take_all(place_cell_firing(case["final_obs"].astype(np.float64), cells.centres, cells.sigma))
    f_bootstrap = np.where(case["truncated"][:, None], f_final, f_next)
    delta = td_error(case["rewards"], GAMMA, critic(w, f_bootstrap), critic(w, f_now), case["terminated"])  # Eq. 3
    g = np.eye(4)[case["actions"]]
    for i in range(len(delta)):
        one = slice(i, i + 1)
        trace_update(w, CRITIC_LR, delta[one], critic_trace(e_w[one], decay, f_now[one], f_now[one]))  # Eq. 4
        trace_update(z, ACTOR_LR, delta[one], actor_trace(e_z[one], decay, f_now[one], f_now[one], g[one]))  # Eq. 7
        if case["lost"][i]:
            lost_landmark_update(z, LOST_PENALTY, f_now[one], case["actions"][one])
    ended = case["terminated"] | case["truncated"]
    e_w[ended], e_z[ended] = 0.0, 0.0
    return delta


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n_envs", [1, 3])
def test_learn_with_traces_is_the_dense_equations_with_traces(implementation, seed, n_envs):
    # 20 steps with gamma lambda = 0.5 stay inside the 27-visit lists: the compiled step is the dense one, bit for bit.
    rng = np.random.default_rng(seed)
    decay = 0.5
    cells, first = random_case(rng, n_envs)
    w, z = first["w"].copy(), first["z"].copy()
    w_ref, z_ref = first["w"].copy(), first["z"].copy()
    traces = winner_step.new_traces(n_envs, decay)
    e_w, e_z = np.zeros((n_envs, cells.n_cells)), np.zeros((n_envs, 4, cells.n_cells))
    revisits, reach = 0, 0
    for step in range(20):
        _, case = random_case(rng, n_envs, share_cells=step % 2 == 0)
        case["terminated"] &= rng.random(n_envs) < 0.3  # some episodes end, most go on
        case["truncated"] &= rng.random(n_envs) < 0.3
        revisits += int(np.sum(traces[0] == case["cells"][:, None]))
        mine = {key: value.copy() for key, value in case.items()}
        out = dict(next_cells=np.empty(n_envs, np.int64), delta=np.empty(n_envs), stats=np.zeros(5))
        code = winner_step.learn_with_traces(
            w, z, mine["cells"], mine["actions"], mine["rewards"], mine["next_obs"], mine["final_obs"],
            mine["truncated"], mine["terminated"], mine["lost"], GAMMA, CRITIC_LR, ACTOR_LR, LOST_PENALTY,
            cells.geometry.table, out["next_cells"], out["delta"], out["stats"], *traces,
        )  # fmt: skip
        assert code == winner_step.OK
        delta = dense_trace_step(cells, case | dict(w=w_ref, z=z_ref), e_w, e_z, decay)
        np.testing.assert_array_equal(out["delta"], delta)
        np.testing.assert_array_equal(w, w_ref)
        np.testing.assert_array_equal(z, z_ref)
        reach = max(reach, np.count_nonzero(e_w))
    assert revisits > 0  # replacing traces were exercised: cells visited again while still in a list
    assert reach > 2 * n_envs  # and traces reached back more than one step


def test_learn_with_traces_drops_visits_older_than_the_list():
    # gamma lambda = 0.1: 9 visits (0.1^8 >= 1e-8 > 0.1^9); the 10th step's update misses the first visit's cell.
    cells, case = random_case(np.random.default_rng(0), 1)
    traces = winner_step.new_traces(1, 0.1)
    assert traces[0].shape == (1, 9)
    w, z = np.zeros(cells.n_cells, np.float64), np.zeros((4, cells.n_cells), np.float64)
    case.update(terminated=np.array([False]), truncated=np.array([False]), lost=np.array([False]))
    case.update(rewards=np.array([1.0]))  # delta = 1 - w[cell] + gamma C(next): never 0
    for step in range(10):
        case["cells"] = np.array([step])
        code, _ = run_learn(cells, case | dict(w=w, z=z), traces=traces)
        assert code == winner_step.OK
        first = w[0]
        if step == 8:
            assert first != 0.0
            before = first
    assert w[0] == before  # the 10th step no longer reaches cell 0, 9 steps back
