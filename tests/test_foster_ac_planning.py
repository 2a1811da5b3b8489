"""FosterAC's planning option (``planning_steps``, Dyna-style, beyond the paper): the compiled winner step with
planning is the dense equations with planning, bit for bit; 0 is the paper's learner; the model is saved with the
policy; both modes learn with it."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

import mac_envs  # noqa: F401  (registers the envs)
from sb3_mac.foster_ac import FosterAC
from sb3_mac.foster_ac.equations import (
    action_probabilities,
    actor_activations,
    actor_update,
    critic,
    critic_update,
    lost_landmark_update,
    sample_action,
    td_error,
    winner_take_all,
)
from sb3_mac.place_cells import place_cell_firing


class PlainModel:
    """The transitions seen, written plainly: per (cell, action) the last next cell, the mean reward and whether it
    terminated; the cells in the order first seen, and per cell the actions in the order first taken."""

    def __init__(self) -> None:
        self.outcome: dict[tuple[int, int], tuple[float, int, bool, int]] = {}
        self.cells: list[int] = []
        self.actions: dict[int, list[int]] = {}

    def record(self, s: int, a: int, r: float, s2: int, terminated: bool) -> None:
        reward, _, _, tries = self.outcome.get((s, a), (0.0, -1, False, 0))
        self.outcome[(s, a)] = (reward + (r - reward) / (tries + 1), s2, terminated, tries + 1)
        if s not in self.actions:
            self.cells.append(s)
            self.actions[s] = []
        if a not in self.actions[s]:
            self.actions[s].append(a)

    def draw(self, u_state: float, u_action: float) -> tuple[int, int]:
        s = self.cells[min(int(u_state * len(self.cells)), len(self.cells) - 1)]
        taken = self.actions[s]
        return s, taken[min(int(u_action * len(taken)), len(taken) - 1)]


def train_with_planning_by_the_equations(n_envs: int, steps: int, seed: int, planning_steps: int, grid=(9, 7)):
    """FosterAC's defaults in winner mode with ``planning_steps``, by the dense equations and :class:`PlainModel`:
    after each real step (as the paper's), env after env, the transition into the model and then
    ``planning_steps`` TD(0) updates of drawn (cell, action) pairs, each with the weights the last one left."""
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=seed, env_kwargs={"grid": grid})
    space = env.observation_space
    centres = np.stack(np.meshgrid(np.linspace(0, 1, grid[0]), np.linspace(0, 1, grid[1])), axis=-1).reshape(-1, 2)
    sigma = (space.high - space.low).astype(np.float64) / (np.array(grid) - 1)

    def f_of(p):
        return winner_take_all(place_cell_firing(np.asarray(p, np.float64), centres, sigma))  # Eq. 1, Table 1

    w, z = np.zeros(len(centres), np.float32), np.zeros((4, len(centres)), np.float32)
    rng = np.random.default_rng(seed)
    planning_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    model = PlainModel()
    env.seed(seed)
    f = f_of(env.reset())
    for _ in range(steps // n_envs):
        actions = sample_action(action_probabilities(actor_activations(z, f), 2.0), rng.random(n_envs))  # Eq. 5, 6
        obs, rewards, dones, infos = env.step(actions)
        truncated = np.array([info.get("TimeLimit.truncated", False) for info in infos])
        final = np.stack([info["terminal_observation"] if t else o for o, t, info in zip(obs, truncated, infos)])
        terminated = dones & ~truncated
        f_final = f_of(final)
        delta = td_error(rewards, 0.7, critic(w, f_final), critic(w, f), terminated)  # Eq. 2, 3
        g = np.eye(4)[actions]
        for i in range(n_envs):
            one = slice(i, i + 1)
            critic_update(w, 0.5, delta[one], f[one])  # Eq. 4
            actor_update(z, 0.5, delta[one], f[one], g[one])  # Eq. 7
            if infos[i]["landmark_lost"]:
                lost_landmark_update(z, 0.1, f[one], actions[one])
        uniforms = planning_rng.random((n_envs, 2 * planning_steps))
        for i in range(n_envs):
            model.record(
                int(np.argmax(f[i])),
                int(actions[i]),
                float(rewards[i]),
                int(np.argmax(f_final[i])),
                bool(terminated[i]),
            )
            for k in range(planning_steps):
                s, a = model.draw(uniforms[i, 2 * k], uniforms[i, 2 * k + 1])
                r, s2, ends, _ = model.outcome[(s, a)]
                f_s, f_s2 = np.eye(len(centres))[[s]], np.eye(len(centres))[[s2]]
                planned = td_error(np.array([r]), 0.7, critic(w, f_s2), critic(w, f_s), np.array([ends]))  # Eq. 3
                critic_update(w, 0.5, planned, f_s)  # Eq. 4
                actor_update(z, 0.5, planned, f_s, np.eye(4)[[a]])  # Eq. 7
        f = f_of(obs)
    return w, z


@pytest.mark.parametrize("n_envs", [1, 3])
def test_winner_mode_with_planning_trains_exactly_what_the_dense_equations_with_planning_train(n_envs):
    steps, n = 2100, 5  # a multiple of 3: the reference runs whole steps of every env
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=5, env_kwargs={"grid": (9, 7)})
    model = FosterAC("PlaceCellPolicy", env, seed=5, planning_steps=n).learn(steps)
    w_reference, z_reference = train_with_planning_by_the_equations(n_envs, steps, 5, n)
    w, z = (t.detach().numpy() for t in (model.policy.critic_weights, model.policy.actor_weights))
    paper = FosterAC(
        "PlaceCellPolicy", make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=5, env_kwargs={"grid": (9, 7)}), seed=5
    ).learn(steps)
    assert np.max(np.abs(w - paper.policy.critic_weights.detach().numpy())) > 0.1  # planning changes what is learned
    np.testing.assert_array_equal(w, w_reference)
    np.testing.assert_array_equal(z, z_reference)
    # the model holds what was seen: every transition of the run, once per step and env
    assert int(model.policy.transition_model.counts.sum()) == steps // n_envs * n_envs
    assert model.updates_per_step == 1 + n
    with pytest.raises(ValueError, match="planning_steps must be an integer >= 0, got -1"):
        FosterAC("PlaceCellPolicy", env, planning_steps=-1)


def test_no_planning_is_the_paper_learner_and_its_policy_has_no_model():
    env = make_vec_env("CameraGrid-v0", n_envs=1, seed=2, env_kwargs={"grid": (5, 5)})
    model = FosterAC("PlaceCellPolicy", env, seed=2).learn(500)
    assert model.planning_steps == 0 and model.updates_per_step == 1
    assert not any(name.startswith("transition_model") for name in model.policy.state_dict())


def test_the_model_is_saved_and_loaded_with_the_policy_and_learning_goes_on(tmp_path):
    env = make_vec_env("CameraGrid-v0", n_envs=2, seed=3, env_kwargs={"grid": (5, 5)})
    model = FosterAC("PlaceCellPolicy", env, seed=3, planning_steps=4).learn(600)
    model.save(tmp_path / "planning")
    loaded = FosterAC.load(tmp_path / "planning.zip", env=env)
    seen = model.policy.transition_model
    assert loaded.planning_steps == 4
    for name in ("counts", "next_state", "seen_states", "n_seen"):
        np.testing.assert_array_equal(getattr(loaded.policy.transition_model, name), getattr(seen, name))
    loaded.learn(200, reset_num_timesteps=False)
    assert int(loaded.policy.transition_model.counts.sum()) == 800


def test_planning_with_a_small_actor_rate_solves_in_fewer_steps_and_with_the_papers_rate_overshoots():
    """Replayed actor updates add up while the critic is still wrong: at the paper's eta_a = 0.5, ten planning
    updates per step push the actor past what the later TD errors undo within the run; at 0.05 it solves sooner
    than without planning."""
    from sb3_mac.callbacks import ExhaustiveEvalCallback

    def solved_at(planning_steps, learning_rate, mode="winner", grid=(9, 7)):
        env = make_vec_env("CameraGrid-v0", n_envs=1, seed=4, env_kwargs={"grid": grid})
        check = ExhaustiveEvalCallback("CameraGrid-v0", {"grid": grid}, eval_freq=250, stop_when_solved=True)
        kwargs = dict(
            planning_steps=planning_steps, gamma=0.9, learning_rate=learning_rate, policy_kwargs={"mode": mode}
        )
        FosterAC("PlaceCellPolicy", env, seed=4, **kwargs).learn(6000, callback=check)
        return check.solved_at

    assert solved_at(10, 0.05) < solved_at(0, 0.05) <= 1000
    assert solved_at(10, 0.5) is None and solved_at(0, 0.5) is not None
    assert solved_at(10, 0.5, "population", (7, 5)) is not None  # normalised LMS: population mode at the paper's rates
