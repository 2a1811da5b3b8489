"""The tabular baselines (sb3_mac.tabular): each learner's update against hand-computed numbers on a 3x3 grid,
Watkins's trace cut, Dyna-Q's planning count, R-max's exploration bound on 5x5, save/load, VecEnvs, seeding,
the node index, refusals, logging, the compiled and plain updates agreeing, and a seeded learning test."""

from __future__ import annotations

import collections
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium import spaces
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import mac_envs  # noqa: F401  (registers the envs)
from mac_envs import CameraGridEnv, NavigationGridEnv, make_grid_vec_env
from sb3_mac.evaluation import evaluate_exhaustive
from sb3_mac.tabular import ALGOS, DynaQ, NodeIndex, QLambda, QLearning, RMax, TabularPolicy, updates
from sb3_mac.tabular.updates import N_STATS

# CameraGrid actions (Fig. 9): 0 tilt up (y+1), 1 tilt down (y-1), 2 pan left (x+1), 3 pan right (x-1).
TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT = 0, 1, 2, 3
# 3x3: goal (1, 1); the state of node (x, y) is y * 3 + x. The hand-computed path: (0, 0) --pan left--> (1, 0)
# --tilt up--> (1, 1), the goal (reward 1, terminated). Tilt down at (1, 0) would leave the grid: not executed.
CORNER, NEXT, GOAL = 0, 1, 4
ALPHA, GAMMA, LAMBDA = 0.5, 0.9, 0.8
#: The table before the hand-computed steps: 0.2 everywhere but on the path, so the greedy action is unique.
Q_OTHER, Q_CORNER_RIGHT, Q_NEXT_UP = 0.2, 0.6, 0.7
LEARNERS = (
    (QLearning, {}),
    (QLambda, {}),
    (DynaQ, {"planning_steps": 10}),
    (DynaQ, {"planning_steps": 100}),
    (RMax, {}),
)
LEARNER_IDS = ["q_learning", "q_lambda", "dyna_q_10", "dyna_q_100", "rmax"]


class FixedStart(gym.Wrapper):
    """Every episode starts at ``start``."""

    def __init__(self, env: gym.Env, start: tuple[int, int]) -> None:
        super().__init__(env)
        self.start = start

    def reset(self, *, seed=None, options=None):
        return self.env.reset(seed=seed, options={"start": self.start})


def corner_env(grid=(3, 3), start=(0, 0), max_episode_steps=None, n_envs=1) -> DummyVecEnv:
    return DummyVecEnv(
        [lambda: Monitor(FixedStart(CameraGridEnv(grid=grid, max_episode_steps=max_episode_steps), start))] * n_envs
    )


class ScriptedRng:
    """Stands in for a learner's generator: ``random(shape)`` returns the next scripted rows."""

    def __init__(self, *draws) -> None:
        self.draws = [np.asarray(d, dtype=float) for d in draws]

    def random(self, shape):
        draw = self.draws.pop(0)
        assert draw.size == int(np.prod(shape)), (draw, shape)
        return draw.reshape(shape)


def preset(model) -> np.ndarray:
    q = model.policy.numpy_q()
    q[:] = Q_OTHER
    q[CORNER, PAN_LEFT], q[NEXT, TILT_UP] = Q_CORNER_RIGHT, Q_NEXT_UP
    return q


def expected_table(**entries) -> np.ndarray:
    """The 3x3 table: ``Q_OTHER`` everywhere, the two path entries as preset, then ``entries`` ((state, action))."""
    q = np.full((9, 4), Q_OTHER)
    q[CORNER, PAN_LEFT], q[NEXT, TILT_UP] = Q_CORNER_RIGHT, Q_NEXT_UP
    for name, value in entries.items():
        state, action = {"corner_right": (CORNER, PAN_LEFT), "next_up": (NEXT, TILT_UP),
                         "next_down": (NEXT, TILT_DOWN)}[name]  # fmt: skip
        q[state, action] = value
    return q


# --------------------------------------------------------------------------- hand-computed updates on 3x3
def test_q_learning_two_steps_by_hand():
    model = QLearning("TabularPolicy", corner_env(), learning_rate=ALPHA, gamma=GAMMA, exploration_final_eps=0.0)
    q = preset(model)
    model.learn(2)
    # step 1: (0,0) pan left -> (1,0), r = 0: delta = 0 + 0.9 * max Q(1, .) - Q(0, pan left) = 0.9 * 0.7 - 0.6 = 0.03
    #         Q(0, pan left) = 0.6 + 0.5 * 0.03 = 0.615
    # step 2: (1,0) tilt up -> (1,1) the goal, r = 1, terminated: delta = 1 - 0.7 = 0.3; Q(1, tilt up) = 0.7 + 0.15
    np.testing.assert_allclose(q, expected_table(corner_right=0.615, next_up=0.85), rtol=0, atol=1e-12)
    assert model.updates_per_step == 1.0


def test_q_learning_bootstraps_from_the_true_final_state_after_a_truncation():
    model = QLearning(
        "TabularPolicy", corner_env(max_episode_steps=1), learning_rate=ALPHA, gamma=GAMMA, exploration_final_eps=0.0
    )
    q = preset(model)
    model.learn(1)
    # truncated at (1,0): bootstrapped from it, 0.6 + 0.5 * (0.9 * 0.7 - 0.6) = 0.615 (from the reset corner it
    # would be 0.6 + 0.5 * (0.9 * 0.6 - 0.6) = 0.57; from nothing, 0.3)
    assert q[CORNER, PAN_LEFT] == pytest.approx(0.615, abs=1e-12)


def test_watkins_q_lambda_two_steps_by_hand():
    model = QLambda("TabularPolicy", corner_env(), learning_rate=ALPHA, gamma=GAMMA, trace_decay=LAMBDA,
                    exploration_final_eps=0.0)  # fmt: skip
    q = preset(model)
    model.learn(2)
    # step 1: a = pan left (greedy); s' = (1,0); a' = tilt up (greedy, chosen before the update)
    #         delta1 = 0.9 * 0.7 - 0.6 = 0.03; e(0, pan left) = 1; Q(0, pan left) = 0.6 + 0.5 * 0.03 * 1 = 0.615
    #         a' greedy: e *= gamma lambda = 0.72, so e(0, pan left) = 0.72
    # step 2: tilt up -> goal, r = 1: delta2 = 1 - 0.7 = 0.3; e(1, tilt up) = 1
    #         Q(1, tilt up) = 0.7 + 0.5 * 0.3 * 1 = 0.85; Q(0, pan left) = 0.615 + 0.5 * 0.3 * 0.72 = 0.723
    np.testing.assert_allclose(q, expected_table(corner_right=0.723, next_up=0.85), rtol=0, atol=1e-12)


def test_watkins_cuts_the_traces_after_an_exploratory_action():
    model = QLambda("TabularPolicy", corner_env(), learning_rate=ALPHA, gamma=GAMMA, trace_decay=LAMBDA,
                    exploration_final_eps=0.5)  # fmt: skip
    q = preset(model)
    greedy, explore_tilt_down = (0.9, 0.0, 0.0), (0.1, 0.3, 0.0)  # u0 < epsilon: random action floor(0.3 * 4) = 1
    model._rng = ScriptedRng([greedy], [explore_tilt_down], [greedy], [greedy])
    model.learn(3)
    # step 1: pan left -> (1,0); a' = tilt down, exploratory (Q 0.2 < 0.7): delta1 = 0.9 * 0.7 - 0.6 = 0.03,
    #         Q(0, pan left) = 0.615, then the cut: e = 0
    # step 2: tilt down at (1,0) is not executed: s' = (1,0), r = 0; a' = tilt up (greedy)
    #         delta2 = 0.9 * 0.7 - 0.2 = 0.43; e(1, tilt down) = 1: Q(1, tilt down) = 0.2 + 0.5 * 0.43 = 0.415
    #         (Q(0, pan left) has no trace left); e(1, tilt down) = 0.72
    # step 3: tilt up -> goal: delta3 = 1 - 0.7 = 0.3: Q(1, tilt up) = 0.85, Q(1, tilt down) = 0.415 + 0.5 * 0.3 *
    #         0.72 = 0.523. Without the cut Q(0, pan left) would be 0.615 + 0.1548 + 0.07776 = 0.84756.
    np.testing.assert_allclose(q, expected_table(corner_right=0.615, next_down=0.523, next_up=0.85), atol=1e-12)


@pytest.mark.parametrize(("replacing", "q_down"), [(True, 0.81225), (False, 0.78147)])
def test_watkins_replacing_and_accumulating_traces_by_hand(replacing, q_down):
    """A pair visited twice in a row: tilt down at (1,0) leaves the grid, is not executed, and stays greedy."""
    model = QLambda("TabularPolicy", corner_env(), learning_rate=ALPHA, gamma=GAMMA, trace_decay=LAMBDA,
                    replacing_traces=replacing, exploration_final_eps=0.0)  # fmt: skip
    q = preset(model)
    q[NEXT, TILT_DOWN] = 0.9
    model.learn(3)
    # step 1: pan left -> (1,0), a' = tilt down (0.9, greedy): delta1 = 0.9 * 0.9 - 0.6 = 0.21,
    #         Q(0, pan left) = 0.6 + 0.5 * 0.21 = 0.705; e(0, pan left) = 0.72
    # step 2: tilt down -> (1,0), r = 0, a' = tilt down: delta2 = 0.81 - 0.9 = -0.09; e(1, down) = 1
    #         Q(1, down) = 0.9 - 0.045 = 0.855; Q(0, pan left) = 0.705 - 0.5 * 0.09 * 0.72 = 0.6726; decay: 0.5184, 0.72
    # step 3: tilt down again: delta3 = 0.9 * 0.855 - 0.855 = -0.0855; e(1, down) = 1 (replacing) or 1.72
    #         (accumulating): Q(1, down) = 0.855 - 0.04275 = 0.81225 or 0.855 - 0.073530 = 0.78147;
    #         Q(0, pan left) = 0.6726 - 0.5 * 0.0855 * 0.5184 = 0.6504384 either way
    np.testing.assert_allclose(q[NEXT, TILT_DOWN], q_down, rtol=0, atol=1e-12)
    np.testing.assert_allclose(q[CORNER, PAN_LEFT], 0.6504384, rtol=0, atol=1e-12)
    others = [CORNER * 4 + PAN_LEFT, NEXT * 4 + TILT_DOWN]
    np.testing.assert_array_equal(np.delete(q.ravel(), others), np.delete(expected_table().ravel(), others))


def test_q_lambda_bootstraps_a_truncation_from_the_final_state_and_empties_the_traces():
    """Every episode is cut after one step at (1,0). With accumulating traces a trace carried into the next
    episode would raise the second update's step."""
    model = QLambda("TabularPolicy", corner_env(max_episode_steps=1), learning_rate=ALPHA, gamma=GAMMA,
                    trace_decay=LAMBDA, replacing_traces=False, exploration_final_eps=0.0)  # fmt: skip
    q = preset(model)
    model.learn(2)
    # step 1: Q(0, pan left) = 0.6 + 0.5 * (0.9 * 0.7 - 0.6) = 0.615 (from the reset corner it would be 0.57)
    # step 2, a new episode: delta = 0.63 - 0.615 = 0.015, e = 1: 0.615 + 0.0075 = 0.6225 (with the old trace
    #         0.72 + 1 = 1.72 it would be 0.6279)
    np.testing.assert_allclose(q, expected_table(corner_right=0.6225), rtol=0, atol=1e-12)


def test_watkins_step_cut_and_decay_directly():
    """The update function alone: a greedy next action decays the traces, an exploratory one empties them."""
    for next_greedy, trace_after, listed in ((True, GAMMA * LAMBDA, 1), (False, 0.0, 0)):
        q = np.zeros((9, 4))
        traces, traced, n_traced = np.zeros((1, 36)), np.zeros((1, 36), np.int64), np.zeros(1, np.int64)
        model = [
            np.zeros((9, 4), np.int64),
            np.zeros((9, 4)),
            np.full((9, 4), -1),
            np.zeros((9, 4), bool),
            np.zeros(9, np.int64),
            np.zeros(1, np.int64),
            np.zeros((9, 4), np.int64),
            np.zeros(9, np.int64),
        ]
        updates.watkins_step(
            q, traces, traced, n_traced, *model, np.array([CORNER]), np.array([PAN_LEFT]), np.array([0.5]),
            np.array([NEXT]), np.array([False]), np.array([False]), np.array([next_greedy]), ALPHA, GAMMA, LAMBDA,
            True, np.zeros(N_STATS),
        )  # fmt: skip
        assert q[CORNER, PAN_LEFT] == pytest.approx(ALPHA * 0.5)  # delta = 0.5 + 0.9 * 0 - 0
        assert traces[0, CORNER * 4 + PAN_LEFT] == pytest.approx(trace_after) and n_traced[0] == listed


def test_dyna_q_two_steps_by_hand():
    model = DynaQ("TabularPolicy", corner_env(), learning_rate=ALPHA, gamma=GAMMA, planning_steps=2,
                  exploration_final_eps=0.0)  # fmt: skip
    q = preset(model)
    act = (0.9, 0.0, 0.0)
    # planning draws (state u, action u) per update; at step 1 only (0, pan left) has been seen
    model._rng = ScriptedRng([act], [0.0, 0.0, 0.6, 0.9], [act], [0.75, 0.0, 0.25, 0.0])
    model.learn(2)
    # step 1: direct Q(0, pan left) = 0.6 + 0.5 * (0.9 * 0.7 - 0.6) = 0.615; the model: (0, pan left) -> (1,0), r = 0
    #         planning 1 and 2 (the only pair seen): 0.615 + 0.5 * (0.63 - 0.615) = 0.6225; + 0.5 * 0.0075 = 0.62625
    # step 2: direct Q(1, tilt up) = 0.7 + 0.5 * (1 - 0.7) = 0.85; the model: (1, tilt up) -> goal, r = 1, terminal
    #         planning 1: seen states [0, 1], floor(0.75 * 2) = 1: Q(1, tilt up) = 0.85 + 0.5 * (1 - 0.85) = 0.925
    #         planning 2: floor(0.25 * 2) = 0: Q(0, pan left) = 0.62625 + 0.5 * (0.9 * 0.925 - 0.62625) = 0.729375
    np.testing.assert_allclose(q, expected_table(corner_right=0.729375, next_up=0.925), rtol=0, atol=1e-12)
    assert model.updates_per_step == 3.0


def test_rmax_two_steps_by_hand():
    model = RMax("TabularPolicy", corner_env(), gamma=GAMMA)
    q = model.policy.numpy_q()
    assert model.v_max == pytest.approx(10.0) and np.allclose(q, 10.0)  # R_max / (1 - gamma) = 1 / 0.1
    # all four actions tie at 10: u2 picks the floor(u2 * 4)-th, pan left (0.5 -> 2) then tilt up (0.0 -> 0)
    model._rng = ScriptedRng([0.0, 0.0, 0.5], [0.0, 0.0, 0.0])
    model.learn(2)
    # step 1: (0, pan left) -> (1,0), r = 0, known (m = 1): Q = 0 + 0.9 * max Q(1, .) = 0.9 * 10 = 9
    # step 2: (1, tilt up) -> goal, r = 1, terminal: Q = 1; Q(0, pan left) stays 0.9 * max(1, 10, 10, 10) = 9
    expected = np.full((9, 4), 10.0)
    expected[CORNER, PAN_LEFT], expected[NEXT, TILT_UP] = 9.0, 1.0
    np.testing.assert_allclose(q, expected, rtol=0, atol=1e-9)
    assert model.known.sum() == 2 and model.value_iterations == 3  # at learn() and at each newly known pair


def test_value_iteration_by_hand():
    """All four actions of (1,0) known: up -> goal (r 1), down -> itself (not executed), left/right -> the
    untried corners (10 each). Gauss-Seidel: up 1; down 0.9 * 10 = 9 in sweep 1, 0.9 * 9 = 8.1 in sweep 2;
    left and right 0.9 * 10 = 9; sweep 3 changes nothing."""
    q = np.full((9, 4), 10.0)
    counts = np.zeros((9, 4), np.int64)
    counts[NEXT] = 1
    reward, next_state, terminal = np.zeros((9, 4)), np.full((9, 4), -1), np.zeros((9, 4), bool)
    reward[NEXT, TILT_UP], terminal[NEXT, TILT_UP] = 1.0, True
    next_state[NEXT] = [GOAL, NEXT, 2, 0]
    stats = np.zeros(N_STATS)
    start = q.copy()
    sweeps, change = updates.value_iteration(q, counts, reward, next_state, terminal, 1, 10.0, GAMMA, 1e-9, 100, stats)
    np.testing.assert_allclose(q[NEXT], [1.0, 8.1, 9.0, 9.0])
    assert np.all(np.delete(q, NEXT, axis=0) == 10.0)  # set to v_max as given
    assert sweeps == 3 and change == 0.0 and stats[updates.STAT_BACKUPS] == 3 * 4
    # stopped after 2 sweeps: sweep 2 still moved down from 9 to 8.1, and the result says so
    sweeps, change = updates.value_iteration(start, counts, reward, next_state, terminal, 1, 10.0, GAMMA, 1e-9, 2,
                                             np.zeros(N_STATS))  # fmt: skip
    assert sweeps == 2 and change == pytest.approx(0.9)
    np.testing.assert_allclose(start[NEXT], [1.0, 8.1, 9.0, 9.0])


def test_rmax_warns_when_value_iteration_stops_unconverged():
    model = RMax("TabularPolicy", corner_env(), gamma=GAMMA, vi_max_sweeps=1)
    # the first step's pair becomes known: its one sweep moves it from 10 to 0.9 * 10 = 9 and cannot confirm more
    with pytest.warns(RuntimeWarning, match=r"stopped at vi_max_sweeps=1 \(step 1\) with a value still changing by 1 "
                                            r"> vi_tolerance=1e-06"):  # fmt: skip
        model.learn(1)
    assert model.vi_unconverged == 1 and model.value_iterations == 2
    quiet = RMax("TabularPolicy", corner_env(), gamma=GAMMA)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quiet.learn(50)
    assert quiet.vi_unconverged == 0


def test_rmax_refuses_a_reward_above_its_r_max():
    model = RMax("TabularPolicy", corner_env(), gamma=GAMMA, r_max=0.5)
    with pytest.raises(ValueError, match=r"a reward of 1.0 at step \d+ is above r_max=0.5"):
        model.learn(200)  # the goal's reward of 1


def test_rmax_with_two_tries_to_know_a_pair_plans_only_at_the_second():
    """``known_threshold=2``: one try leaves a pair unknown (worth v_max, no planning); the second makes it known.
    Each episode is cut after one step (truncated at (1,0), not terminated), so both tries are (0, pan left)."""
    model = RMax("TabularPolicy", corner_env(max_episode_steps=1), gamma=GAMMA, known_threshold=2)
    q = model.policy.numpy_q()
    pan_left = [0.0, 0.0, 0.5]  # the four actions tie at 10: floor(0.5 * 4) = 2, pan left
    model._rng = ScriptedRng([pan_left], [pan_left])
    model.learn(1)
    assert np.all(q == model.v_max) and not model.known.any() and model.value_iterations == 1  # at learn() only
    model._rng = ScriptedRng([pan_left], [pan_left])
    model.learn(1, reset_num_timesteps=False)
    # known now: 0 + 0.9 * max Q((1,0), .) = 9, bootstrapped (a truncation); the rest stays at 10
    expected = np.full((9, 4), 10.0)
    expected[CORNER, PAN_LEFT] = 9.0
    np.testing.assert_allclose(q, expected, rtol=0, atol=1e-9)
    assert model.known.sum() == 1 and model.transition_model.counts.numpy()[CORNER, PAN_LEFT] == 2
    assert model.value_iterations == 3  # at each learn() and once the pair became known


# --------------------------------------------------------------------------- planning count, R-max's bound
@pytest.mark.parametrize("n_envs", [1, 2])
def test_dyna_q_runs_n_planning_updates_per_env_step(monkeypatch, n_envs):
    """Counted in the plain-Python step, through the one backup function every Q-learning update goes through."""
    calls = collections.Counter()
    backup = updates.q_backup.py_func if hasattr(updates.q_backup, "py_func") else updates.q_backup

    def counting_backup(*args):
        calls["backups"] += 1
        return backup(*args)

    step = updates.dyna_q_step.py_func if hasattr(updates.dyna_q_step, "py_func") else updates.dyna_q_step
    monkeypatch.setattr(updates, "q_backup", counting_backup)
    monkeypatch.setattr(updates, "record", getattr(updates.record, "py_func", updates.record))
    monkeypatch.setattr(updates, "max_value", getattr(updates.max_value, "py_func", updates.max_value))
    monkeypatch.setattr(updates, "dyna_q_step", step)
    model = DynaQ("TabularPolicy", corner_env(grid=(5, 5), n_envs=n_envs), planning_steps=7, seed=0)
    model.learn(40)
    assert model.num_timesteps == 40
    assert calls["backups"] == 40 * (1 + 7)
    assert model.updates_per_step == 8.0


def no_goal_diameter(env: gym.Env) -> int:
    """The most moves between two non-goal nodes when the goal may not be passed (it ends the episode)."""
    tables = env.unwrapped.tables
    n, goal = len(tables.nodes), tables.goal_index
    successor = np.where(tables.next_index < 0, np.arange(n)[:, None], tables.next_index)
    longest = 0
    for start in range(n):
        if start == goal:
            continue
        distance, todo = {start: 0}, collections.deque([start])
        while todo:
            node = todo.popleft()
            for nxt in successor[node]:
                if int(nxt) not in distance and nxt != goal:
                    distance[int(nxt)] = distance[node] + 1
                    todo.append(int(nxt))
        longest = max(longest, *distance.values())
    return longest


@pytest.mark.parametrize("env_class", [CameraGridEnv, NavigationGridEnv])
def test_rmax_tries_every_state_action_of_a_5x5_grid_within_its_bound(env_class):
    """The stated bound. With m = 1 on a deterministic env, the greedy policy on the optimistic model heads for the
    nearest untried state-action (worth gamma^d v_max, more than the goal's 1 while gamma^d > 1 - gamma, d < 58 at
    gamma 0.95), and the nearest is at most D moves away (D: the no-goal diameter; on any shortest path to an
    untried pair's state, the first untried pair comes no later). So each of the N = 24 x 4 non-goal state-actions
    costs at most D + 1 steps, and a truncation (every T = max_episode_steps = 40 steps) wastes at most D moves:
    steps <= N (D + 1) / (1 - D / T). (Camera: D = 8, bound 1,080; navigation: D = 7, bound 931.)"""
    probe = env_class(grid=(5, 5))
    d, t, n_pairs = no_goal_diameter(probe), probe.max_episode_steps, 24 * 4
    bound = math.ceil(n_pairs * (d + 1) / (1 - d / t))
    assert d < math.log(1 - 0.95) / math.log(0.95)
    env_id = {CameraGridEnv: "CameraGrid-v0", NavigationGridEnv: "NavigationGrid-v0"}[env_class]
    worst = 0
    for seed in range(10):
        model = RMax("TabularPolicy", make_grid_vec_env(env_id, n_envs=1, seed=seed, env_kwargs={"grid": (5, 5)}),
                     seed=seed)  # fmt: skip
        steps = 0
        goal = probe.tables.goal_index
        while True:
            model.learn(1, reset_num_timesteps=False)
            steps += 1
            tried = model.transition_model.tried
            if np.delete(tried, goal, axis=0).all():
                break
            assert steps < bound, f"seed {seed}: {int(tried.sum())} of {n_pairs} tried after {steps} steps"
        worst = max(worst, steps)
    assert worst <= bound


# --------------------------------------------------------------------------- SB3 conventions
@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS, ids=LEARNER_IDS)
def test_save_load_round_trip(tmp_path, cls, kwargs):
    env = make_grid_vec_env("CameraGrid-v0", n_envs=1, seed=3, env_kwargs={"grid": (5, 5)})
    model = cls("TabularPolicy", env, seed=3, **kwargs)
    model.learn(300)
    model.save(tmp_path / "model.zip")
    loaded = cls.load(tmp_path / "model.zip")
    assert type(loaded) is cls and loaded.policy.grid == (5, 5)
    np.testing.assert_array_equal(loaded.policy.numpy_q(), model.policy.numpy_q())
    for name in loaded.transition_model.FIELDS:
        np.testing.assert_array_equal(getattr(loaded.transition_model, name), getattr(model.transition_model, name))
    for name in kwargs:
        assert getattr(loaded, name) == getattr(model, name)
    assert loaded._rng.bit_generator.state == model._rng.bit_generator.state
    assert loaded.updates_per_step == model.updates_per_step
    observations = CameraGridEnv(grid=(5, 5)).tables.observations
    np.testing.assert_array_equal(loaded.predict(observations, deterministic=True)[0],
                                  model.predict(observations, deterministic=True)[0])  # fmt: skip
    # and training goes on as it would have without the round trip
    for m in (model, loaded):
        m.set_env(make_grid_vec_env("CameraGrid-v0", n_envs=1, seed=5, env_kwargs={"grid": (5, 5)}))
        m.learn(200, reset_num_timesteps=False)
    np.testing.assert_array_equal(loaded.policy.numpy_q(), model.policy.numpy_q())


def test_load_and_set_env_refuse_another_grid(tmp_path):
    model = QLearning("TabularPolicy", make_grid_vec_env("CameraGrid-v0", env_kwargs={"grid": (5, 5)}))
    model.save(tmp_path / "model.zip")
    other = make_grid_vec_env("CameraGrid-v0", env_kwargs={"grid": (7, 5)})
    with pytest.raises(ValueError, match=r"grid \(5, 5\).*grid \(7, 5\)"):
        QLearning.load(tmp_path / "model.zip", env=other)
    with pytest.raises(ValueError, match=r"grid \(5, 5\)"):
        model.set_env(other)


@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS, ids=LEARNER_IDS)
@pytest.mark.parametrize("vec_env", ["dummy", "grid"])
def test_two_envs_learn_from_every_transition(cls, kwargs, vec_env):
    if vec_env == "grid":
        env = make_grid_vec_env("CameraGrid-v0", n_envs=2, seed=0, env_kwargs={"grid": (5, 5)})
    else:
        env = DummyVecEnv([lambda: Monitor(CameraGridEnv(grid=(5, 5)))] * 2)
    model = cls("TabularPolicy", env, seed=0, **kwargs)
    model.learn(400)
    assert model.n_envs == 2 and model.num_timesteps == 400
    assert int(model.transition_model.counts.sum()) == 400  # both envs' transitions, each one learned from
    assert model._totals[updates.STAT_STEPS] == 400


@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS, ids=LEARNER_IDS)
def test_seeding_reproduces_and_another_seed_differs(cls, kwargs):
    def train(seed: int):
        env = make_grid_vec_env("NavigationGrid-v0", n_envs=2, seed=seed, env_kwargs={"grid": (5, 5)})
        model = cls("TabularPolicy", env, seed=seed, **kwargs)
        model.learn(300)
        return model.policy.numpy_q().copy(), model.transition_model.counts.numpy().copy()

    (q1, c1), (q2, c2), (_, c3) = train(7), train(7), train(8)
    np.testing.assert_array_equal(q1, q2)
    np.testing.assert_array_equal(c1, c2)
    assert not np.array_equal(c1, c3)


@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS, ids=LEARNER_IDS)
def test_set_random_seed_reseeds_the_learners_own_generator(cls, kwargs):
    """Seeding a built model again (SB3's ``set_random_seed``) repeats a model built with that seed, its
    exploration and planning draws included."""

    def env():
        return make_grid_vec_env("NavigationGrid-v0", n_envs=2, seed=3, env_kwargs={"grid": (5, 5)})

    built = cls("TabularPolicy", env(), seed=3, **kwargs)
    built.learn(300)
    reseeded = cls("TabularPolicy", env(), seed=11, **kwargs)
    reseeded.learn(100)  # the generator has moved on
    reseeded = cls("TabularPolicy", env(), seed=11, **kwargs)
    reseeded.set_random_seed(3)
    reseeded.learn(300)
    np.testing.assert_array_equal(built.policy.numpy_q(), reseeded.policy.numpy_q())
    np.testing.assert_array_equal(built.transition_model.counts.numpy(), reseeded.transition_model.counts.numpy())


def test_dyna_q_without_planning_is_q_learning_bit_for_bit():
    def train(cls, **kwargs):
        model = cls("TabularPolicy", make_grid_vec_env("CameraGrid-v0", n_envs=2, seed=1, env_kwargs={"grid": (5, 5)}),
                    seed=1, **kwargs)  # fmt: skip
        model.learn(500)
        return model.policy.numpy_q()

    np.testing.assert_array_equal(train(DynaQ, planning_steps=0), train(QLearning))


@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS, ids=LEARNER_IDS)
def test_compiled_and_plain_updates_agree(monkeypatch, cls, kwargs):
    def train():
        model = cls("TabularPolicy", make_grid_vec_env("CameraGrid-v0", n_envs=2, seed=2, env_kwargs={"grid": (5, 5)}),
                    seed=2, **kwargs)  # fmt: skip
        model.learn(300)
        return model.policy.numpy_q().copy()

    compiled = train()
    for name, value in list(vars(updates).items()):
        if hasattr(value, "py_func"):
            monkeypatch.setattr(updates, name, value.py_func)
    np.testing.assert_allclose(train(), compiled, rtol=0, atol=1e-12)


def test_predict_is_greedy_when_deterministic():
    model = QLearning("TabularPolicy", make_grid_vec_env("CameraGrid-v0", env_kwargs={"grid": (3, 3)}),
                      exploration_final_eps=1.0)  # fmt: skip
    q = model.policy.numpy_q()
    q[:] = np.random.default_rng(0).random(q.shape)
    q[5, :2] = 2.0  # a tie: the first action of largest value
    observations = CameraGridEnv(grid=(3, 3)).tables.observations
    actions, state = model.predict(observations, deterministic=True)
    assert state is None
    np.testing.assert_array_equal(actions, q.argmax(axis=1))
    assert actions[5] == 0
    single, _ = model.predict(observations[5], deterministic=True)
    assert single.shape == () and int(single) == 0
    np.random.seed(0)  # noqa: NPY002 (predict draws from numpy's global generator, as SB3's DQN)
    drawn = np.array([model.predict(observations[0])[0] for _ in range(200)])  # epsilon = 1: uniform
    assert set(drawn.tolist()) == {0, 1, 2, 3}


def test_updates_per_step():
    env = make_grid_vec_env("CameraGrid-v0", n_envs=1, seed=0, env_kwargs={"grid": (5, 5)})
    counts = {}
    for name, cls, kwargs in (("q", QLearning, {}), ("dyna", DynaQ, {"planning_steps": 10}),
                              ("lambda0", QLambda, {"trace_decay": 0.0}), ("lambda", QLambda, {}),
                              ("rmax", RMax, {})):  # fmt: skip
        model = cls("TabularPolicy", env, seed=0, **kwargs)
        assert math.isnan(model.updates_per_step)
        model.learn(500)
        counts[name] = model.updates_per_step
    assert counts["q"] == 1.0 and counts["dyna"] == 11.0 and counts["lambda0"] == 1.0
    # the traced pairs: at least the one just visited, at most the steps a trace lasts above the 1e-8 cutoff
    assert 1.0 < counts["lambda"] <= math.log(updates.TRACE_CUTOFF) / math.log(0.95 * 0.9) + 1
    assert counts["rmax"] > 1.0


class Keys(KVWriter):
    def __init__(self) -> None:
        self.keys: set[str] = set()

    def write(self, key_values, key_excluded, step=0) -> None:
        self.keys.update(key_values)


@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS[:1] + LEARNERS[-1:], ids=["q_learning", "rmax"])
def test_logger_keys(cls, kwargs):
    model = cls("TabularPolicy", make_grid_vec_env("CameraGrid-v0", env_kwargs={"grid": (5, 5)}), seed=0, **kwargs)
    writer = Keys()
    model.set_logger(Logger(folder=None, output_formats=[writer]))
    model.learn(300, log_interval=1)
    assert {"rollout/ep_rew_mean", "rollout/ep_len_mean", "time/fps", "time/total_timesteps",
            "train/updates_per_step", "train/n_updates", "train/tried_fraction"} <= writer.keys  # fmt: skip
    if cls is RMax:
        rmax_keys = {"train/known_fraction", "train/value_iterations", "train/vi_sweeps", "train/vi_unconverged"}
        assert rmax_keys <= writer.keys
    else:
        assert {"train/abs_td_error", "train/q_value", "train/learning_rate", "train/exploration_rate"} <= writer.keys


# --------------------------------------------------------------------------- observations and refusals
def test_the_node_index_is_the_envs_own_index():
    for env_class, grid in ((CameraGridEnv, (7, 5)), (NavigationGridEnv, (5, 9))):
        env = env_class(grid=grid)
        index = NodeIndex(env.observation_space, grid)
        nodes = env.tables.nodes
        states = index(env.tables.observations)
        np.testing.assert_array_equal(states, [env.tables.index_of[node] for node in nodes])
        assert index.n_states == grid[0] * grid[1]
    discrete = NodeIndex(spaces.Discrete(5, start=3))
    np.testing.assert_array_equal(discrete(np.array([3, 7, 5])), [0, 4, 2])
    with pytest.raises(ValueError, match="outside the observation space"):
        discrete(np.array([8]))
    with pytest.raises(ValueError, match="outside the observation box"):
        index(np.array([[1.5, 0.0]]))


class SpaceEnv(gym.Env):
    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space | None = None) -> None:
        self.observation_space, self.action_space = observation_space, action_space or spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


@pytest.mark.parametrize(
    ("space", "named"),
    [
        (spaces.MultiDiscrete([3, 4]), "MultiDiscrete"),
        (spaces.Box(0, 255, (8, 8, 3), np.uint8), "Box"),
        (spaces.Box(-np.inf, np.inf, (2,)), "Box"),
        (spaces.Dict({"a": spaces.Discrete(2)}), "Dict"),
    ],
)
def test_other_observation_spaces_are_refused_by_name(space, named):
    with pytest.raises(ValueError, match=rf"tabular learners need .* got .*{named}"):
        QLearning("TabularPolicy", DummyVecEnv([lambda: SpaceEnv(space)]))


def test_a_box_without_a_grid_is_refused_and_works_with_one():
    env = DummyVecEnv([lambda: SpaceEnv(spaces.Box(0.0, 1.0, (2,)))])
    with pytest.raises(ValueError, match=r"needs the grid .*policy_kwargs=dict\(grid="):
        QLearning("TabularPolicy", env)
    model = QLearning("TabularPolicy", env, policy_kwargs={"grid": (4, 3)})
    assert model.policy.n_states == 12
    model.learn(20)


def test_bad_arguments_are_refused():
    env = make_grid_vec_env("CameraGrid-v0", env_kwargs={"grid": (3, 3)})
    for kwargs, message in (({"learning_rate": 0.0}, "learning_rate"), ({"learning_rate": 1.5}, "learning_rate"),
                            ({"gamma": 1.2}, "gamma"), ({"initial_q": math.nan}, "initial_q"),
                            ({"exploration_final_eps": -0.1}, "exploration_final_eps"),
                            ({"policy_kwargs": {"initial_value": 3.0}}, "initial_q")):  # fmt: skip
        with pytest.raises(ValueError, match=message):
            QLearning("TabularPolicy", env, **kwargs)
    with pytest.raises(ValueError, match="planning_steps"):
        DynaQ("TabularPolicy", env, planning_steps=-1)
    with pytest.raises(ValueError, match="trace_decay"):
        QLambda("TabularPolicy", env, trace_decay=1.5)
    with pytest.raises(ValueError, match=r"gamma must be in \[0.0, 1.0\)"):
        RMax("TabularPolicy", env, gamma=1.0)
    with pytest.raises(ValueError, match="known_threshold"):
        RMax("TabularPolicy", env, known_threshold=0)
    with pytest.raises(AssertionError, match="Discrete"):
        QLearning("TabularPolicy", DummyVecEnv([lambda: SpaceEnv(spaces.Discrete(3), spaces.Box(-1, 1, (1,)))]))


def test_rmax_solves_a_discrete_env():
    """FrozenLake without slipping: Discrete(16) observations, holes end the episode with nothing."""
    env = gym.make("FrozenLake-v1", is_slippery=False)
    model = RMax("TabularPolicy", env, seed=0)
    model.learn(1_000)
    obs, _ = env.reset(seed=0)
    for _ in range(20):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(int(action))
        if terminated or truncated:
            break
    assert reward == 1.0


# --------------------------------------------------------------------------- configs and learning
def test_the_zoo_configs_fit_the_classes():
    from sb3_mac.zoo import zoo_config_dir
    from sb3_mac.zoo.manager import ZOO_KEYS, accepted_keys

    for name, cls in ALGOS.items():
        config = yaml.safe_load((zoo_config_dir() / f"{name}.yml").read_text())
        accepted, required, _ = accepted_keys(cls)
        assert set(config) == {"CameraGrid-v0", "NavigationGrid-v0"}
        for env_id, entry in config.items():
            assert set(entry) <= accepted | ZOO_KEYS and required <= set(entry), (name, env_id)
            kwargs = {k: v for k, v in entry.items() if k not in ZOO_KEYS and k != "policy"}
            model = cls(entry["policy"], make_grid_vec_env(env_id, env_kwargs={"grid": tuple(entry["env_kwargs"]
                        ["grid"])}), **kwargs)  # fmt: skip
            assert isinstance(model.policy, TabularPolicy)


@pytest.mark.parametrize(("cls", "kwargs"), LEARNERS, ids=LEARNER_IDS)
@pytest.mark.parametrize("env_id", ["CameraGrid-v0", "NavigationGrid-v0"])
def test_each_learner_solves_a_5x5_grid_quickly(cls, kwargs, env_id):
    """With the class defaults and seed 0, in 2,000 env steps (each needed 250-1,750 over seeds 0-4)."""
    env = make_grid_vec_env(env_id, n_envs=1, seed=0, env_kwargs={"grid": (5, 5)})
    model = cls("TabularPolicy", env, seed=0, **kwargs)
    model.learn(2_000)
    result = evaluate_exhaustive(model, env_id, {"grid": (5, 5)})
    assert result.solved(), result
