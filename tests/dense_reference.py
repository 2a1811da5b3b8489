"""FosterAC's winner mode written with the dense reference equations of :mod:`sb3_mac.foster_ac.equations`, with
eligibility traces and with Dyna-style planning from a plainly written model: what the tests hold the compiled
winner step to, bit for bit. (Population mode's dense step is :mod:`sb3_mac.foster_ac.dense_step`.)"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.env_util import make_vec_env

import mac_envs  # noqa: F401  (registers the envs)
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


class PlainModel:
    """The transitions seen, written plainly: per (cell, action) the mean reward, the last next cell and whether it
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


def train_by_the_equations(n_envs, steps, seed, grid=(9, 7), trace_decay=0.0, planning_steps=0):
    """FosterAC's defaults in winner mode, written with the dense reference equations: f = winner_take_all(Eq. 1).

    With ``trace_decay`` > 0, Eq. 4 and 7 run with the dense replacing traces (Sutton & Barto 13.5) instead. With
    ``planning_steps`` n > 0, after each real step, env after env: the transition into a :class:`PlainModel`, then
    n TD(0) updates (Eq. 3, 4, 7) of drawn (cell, action) pairs, each with the weights the last one left.
    """
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=seed, env_kwargs={"grid": grid})
    space = env.observation_space
    centres = np.stack(np.meshgrid(np.linspace(0, 1, grid[0]), np.linspace(0, 1, grid[1])), axis=-1).reshape(-1, 2)
    sigma = (space.high - space.low).astype(np.float64) / (np.array(grid) - 1)

    def f_of(p):
        return winner_take_all(place_cell_firing(np.asarray(p, np.float64), centres, sigma))  # Eq. 1, Table 1

    w, z = np.zeros(len(centres), np.float32), np.zeros((4, len(centres)), np.float32)
    e_w, e_z = np.zeros((n_envs, len(centres))), np.zeros((n_envs, 4, len(centres)))
    rng = np.random.default_rng(seed)
    planning_rng, model = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0]), PlainModel()
    env.seed(seed)  # as FosterAC's set_random_seed
    f = f_of(env.reset())
    for _ in range(steps // n_envs):
        actions = sample_action(action_probabilities(actor_activations(z, f), 2.0), rng.random(n_envs))  # Eq. 5, 6
        obs, rewards, dones, infos = env.step(actions)
        truncated = np.array([info.get("TimeLimit.truncated", False) for info in infos])
        final = np.stack([info["terminal_observation"] if t else o for o, t, info in zip(obs, truncated, infos)])
        terminated, f_final = dones & ~truncated, f_of(final)
        delta = td_error(rewards, 0.7, critic(w, f_final), critic(w, f), terminated)  # Eq. 2, 3
        g = np.eye(4)[actions]
        for i in range(n_envs):  # env after env, as the winner step adds them
            one = slice(i, i + 1)
            if trace_decay == 0.0:  # the paper's TD(0)
                critic_update(w, 0.5, delta[one], f[one])  # Eq. 4
                actor_update(z, 0.5, delta[one], f[one], g[one])  # Eq. 7
            else:
                trace_update(w, 0.5, delta[one], critic_trace(e_w[one], 0.7 * trace_decay, f[one], f[one]))
                trace_update(z, 0.5, delta[one], actor_trace(e_z[one], 0.7 * trace_decay, f[one], f[one], g[one]))
            if infos[i]["landmark_lost"]:
                lost_landmark_update(z, 0.1, f[one], actions[one])
        e_w[dones], e_z[dones] = 0.0, 0.0  # an episode's end, terminated or truncated
        if planning_steps:
            uniforms = planning_rng.random((n_envs, 2 * planning_steps))
            for i in range(n_envs):
                cell, next_cell = int(np.argmax(f[i])), int(np.argmax(f_final[i]))
                model.record(cell, int(actions[i]), float(rewards[i]), next_cell, bool(terminated[i]))
                for k in range(planning_steps):
                    s, a = model.draw(uniforms[i, 2 * k], uniforms[i, 2 * k + 1])
                    r, s2, ends, _ = model.outcome[(s, a)]
                    f_s, f_s2 = np.eye(len(centres))[[s]], np.eye(len(centres))[[s2]]
                    planned = td_error(np.array([r]), 0.7, critic(w, f_s2), critic(w, f_s), np.array([ends]))
                    critic_update(w, 0.5, planned, f_s)  # Eq. 4
                    actor_update(z, 0.5, planned, f_s, np.eye(4)[[a]])  # Eq. 7
        f = f_of(obs)
    return w, z
