"""GridVecEnv: the batched VecEnv returns exactly what DummyVecEnv + Monitor return for the same envs."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import load_results
from stable_baselines3.common.vec_env import DummyVecEnv

from mac_envs import CameraGridEnv, GridVecEnv, NavigationGridEnv, make_grid_vec_env
from sb3_mac.foster_ac import FosterAC

ENV_IDS = ("CameraGrid-v0", "NavigationGrid-v0")


def run_both(env_id, grid, n_envs, seed, steps):
    """Step make_vec_env's DummyVecEnv and make_grid_vec_env with the same random actions."""
    reference = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs={"grid": grid})
    batched = make_grid_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs={"grid": grid})
    np.testing.assert_array_equal(reference.reset(), batched.reset())
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        actions = rng.integers(0, 4, size=n_envs)
        yield reference.step(actions), batched.step(actions)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("grid", [(5, 5), (9, 7)])
def test_same_transitions_as_dummy_vec_env(env_id, grid):
    seen = {"terminated": 0, "truncated": 0, "lost": 0}
    for (obs, rewards, dones, infos), (b_obs, b_rewards, b_dones, b_infos) in run_both(env_id, grid, 4, 3, 1500):
        np.testing.assert_array_equal(obs, b_obs)
        assert obs.dtype == b_obs.dtype == np.float32
        np.testing.assert_array_equal(rewards, b_rewards)
        assert rewards.dtype == b_rewards.dtype
        np.testing.assert_array_equal(dones, b_dones)
        for info, b_info in zip(infos, b_infos):
            assert info["node"] == b_info["node"]
            assert info["landmark_lost"] is b_info["landmark_lost"]
            assert info["TimeLimit.truncated"] is b_info["TimeLimit.truncated"]
            assert ("terminal_observation" in info) == ("terminal_observation" in b_info)
            if "terminal_observation" in info:
                np.testing.assert_array_equal(info["terminal_observation"], b_info["terminal_observation"])
                assert info["episode"]["r"] == b_info["episode"]["r"]
                assert info["episode"]["l"] == b_info["episode"]["l"]
                seen["truncated" if info["TimeLimit.truncated"] else "terminated"] += 1
            seen["lost"] += info["landmark_lost"]
    assert min(seen.values()) > 0, seen  # the run covered every kind of step


def test_foster_ac_learns_bit_identically_on_both():
    def train(make):
        env = make("CameraGrid-v0", n_envs=4, seed=5, env_kwargs={"grid": (9, 7)})
        model = FosterAC("PlaceCellPolicy", env, seed=5).learn(3000)
        return [p.detach().numpy().copy() for p in (model.policy.critic_weights, model.policy.actor_weights)]

    for reference, batched in zip(train(make_vec_env), train(make_grid_vec_env)):
        assert np.any(reference != 0)
        np.testing.assert_array_equal(reference, batched)


def test_ppo_trains_on_it_as_on_dummy_vec_env():
    def train(make):
        env = make("CameraGrid-v0", n_envs=2, seed=0, env_kwargs={"grid": (5, 5)})
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu").learn(256)
        assert model.num_timesteps == 256
        assert len(model.ep_info_buffer) > 0
        return [p.detach().numpy().copy() for p in model.policy.parameters()], list(model.ep_info_buffer)

    (reference, ref_episodes), (batched, episodes) = train(make_vec_env), train(make_grid_vec_env)
    for ref, new in zip(reference, batched):
        np.testing.assert_array_equal(ref, new)
    assert [(e["r"], e["l"]) for e in ref_episodes] == [(e["r"], e["l"]) for e in episodes]


def test_the_state_shows_through_get_attr_env_method_and_images():
    env = make_grid_vec_env("CameraGrid-v0", n_envs=2, seed=0, env_kwargs={"grid": (5, 5)})
    env.reset()
    _, _, _, infos = env.step(np.array([0, 0]))
    assert env.get_attr("node") == [info["node"] for info in infos]
    assert env.get_attr("grid") == [(5, 5), (5, 5)]
    # A reset through env_method moves the batched state too.
    env.env_method("reset", options={"start": (0, 0)}, indices=[1])
    _, _, _, infos = env.step(np.array([0, 3]))  # env 1: pan right at x = 0 loses the landmark
    assert infos[1]["landmark_lost"] is True
    assert infos[1]["node"] == (0, 0)
    images = env.get_images()
    assert len(images) == 2 and images[0].ndim == 3
    # The VecEnv owns the state: the env objects are never reset or stepped.
    assert [e.unwrapped.node for e in env.venv.envs] == [None, None]


def test_env_method_reset_render_and_seeds_as_dummy_vec_env():
    def make(cls, render_mode):
        return cls([lambda: NavigationGridEnv(grid=(9, 7), render_mode=render_mode) for _ in range(3)])

    for render_mode in ("rgb_array", "ansi"):
        reference, batched = make(DummyVecEnv, render_mode), make(GridVecEnv, render_mode)
        rng = np.random.default_rng(1)
        for env in (reference, batched):
            env.seed(4)
            env.reset()
        for step in range(60):
            actions = rng.integers(0, 4, size=3)
            (obs, rewards, dones, infos), (b_obs, b_rewards, b_dones, b_infos) = (
                reference.step(actions),
                batched.step(actions),
            )
            np.testing.assert_array_equal(obs, b_obs)
            np.testing.assert_array_equal(rewards, b_rewards)
            np.testing.assert_array_equal(dones, b_dones)
            assert [i["node"] for i in infos] == [i["node"] for i in b_infos]
            assert reference.get_attr("node") == batched.get_attr("node")
            assert reference.get_attr("np_random_seed") == batched.get_attr("np_random_seed")
            if step % 20 == 5:  # a re-seeded reset of one env, and a fixed start of another
                results = [env.env_method("reset", seed=step, indices=[2]) for env in (reference, batched)]
                np.testing.assert_array_equal(results[0][0][0], results[1][0][0])
                assert results[0][0][1] == results[1][0][1]
                for env in (reference, batched):
                    env.env_method("reset", options={"start": (0, 6)}, indices=0)
            rendered = [env.env_method("render") for env in (reference, batched)]
            if render_mode == "ansi":
                assert rendered[0] == rendered[1]
            else:
                np.testing.assert_array_equal(reference.render(), batched.render())  # the tiled picture


def test_state_cannot_be_set_and_step_is_not_an_env_method():
    env = make_grid_vec_env("CameraGrid-v0", n_envs=2, seed=0, env_kwargs={"grid": (5, 5)})
    env.reset()
    for name, value in (("node", (0, 0)), ("np_random", np.random.default_rng(0)), ("grid", (9, 7))):
        with pytest.raises(ValueError, match=rf"cannot set '{name}'.*env_method\('reset', options="):
            env.set_attr(name, value)
    with pytest.raises(ValueError, match=r"call step\(\) on the VecEnv"):
        env.env_method("step", 0)
    with pytest.raises(AttributeError, match="_elapsed_steps"):
        env.get_attr("_elapsed_steps")


def test_bad_reset_options_change_no_env():
    env = make_grid_vec_env("CameraGrid-v0", n_envs=3, seed=0, env_kwargs={"grid": (5, 5)})
    env.reset()
    env.step(np.array([0, 1, 2]))
    before = env.get_attr("node")
    env.set_options([{"start": (0, 0)}, {"start": (9, 9)}, {}])
    with pytest.raises(ValueError, match=r"\(9, 9\) is off the 5x5 grid"):
        env.reset()
    assert env.get_attr("node") == before
    with pytest.raises(ValueError, match=r"reset options must be a dict.*got \[1\]"):
        env.env_method("reset", options=[1], indices=[0])
    assert env.get_attr("node") == before


def test_seeds_follow_make_vec_env():
    for seed in (0, 7):
        reference = make_vec_env("NavigationGrid-v0", n_envs=3, seed=seed, env_kwargs={"grid": (9, 7)})
        batched = make_grid_vec_env("NavigationGrid-v0", n_envs=3, seed=seed, env_kwargs={"grid": (9, 7)})
        np.testing.assert_array_equal(reference.reset(), batched.reset())


# ------------------------------------------------------------------- bad input


def test_wrapped_envs_are_refused_naming_the_wrapper():
    with pytest.raises(ValueError, match=r"Monitor would be skipped"):
        make_vec_env("CameraGrid-v0", n_envs=2, vec_env_cls=GridVecEnv)
    with pytest.raises(ValueError, match=r"TimeLimit would be skipped"):
        GridVecEnv([lambda: gym.make("CameraGrid-v0", max_episode_steps=5)])


def test_other_envs_are_refused():
    with pytest.raises(ValueError, match=r"GridLandmarkEnv.*CartPole"):
        GridVecEnv([lambda: gym.make("CartPole-v1")])


@pytest.mark.parametrize(
    "fns",
    [
        [lambda: CameraGridEnv(grid=(5, 5)), lambda: CameraGridEnv(grid=(9, 7))],
        [lambda: CameraGridEnv(grid=(5, 5)), lambda: NavigationGridEnv(grid=(5, 5))],
    ],
)
def test_different_simulators_are_refused(fns):
    with pytest.raises(ValueError, match=r"copies of one simulator.*env 1 is"):
        GridVecEnv(fns)


@pytest.mark.parametrize("actions", [[0, 4], [-1, 0], [0.0, 1.0], [0, 1, 2], "ab"])
def test_bad_actions(actions):
    env = make_grid_vec_env("CameraGrid-v0", n_envs=2, env_kwargs={"grid": (5, 5)})
    env.reset()
    with pytest.raises(ValueError, match=r"actions must be 2 integers in 0\.\.3"):
        env.step(np.asarray(actions))


@pytest.mark.parametrize("n_envs", [0, -1, 1.5, True, np.int64(0)])
def test_bad_n_envs(n_envs):
    with pytest.raises(ValueError, match=r"n_envs must be a positive integer"):
        make_grid_vec_env("CameraGrid-v0", n_envs=n_envs)


def test_time_limits_per_env_follow_set_attr_like_dummy_vec_env():
    def make(cls):
        return cls([lambda: CameraGridEnv(grid=(5, 5)) for _ in range(4)])

    reference, batched = make(DummyVecEnv), make(GridVecEnv)
    for env in (reference, batched):
        env.seed(1)
        env.reset()
        env.set_attr("max_episode_steps", 2, indices=[1, 3])
    rng = np.random.default_rng(0)
    for _ in range(40):
        actions = rng.integers(0, 4, size=4)
        (obs, _, dones, infos), (b_obs, _, b_dones, b_infos) = reference.step(actions), batched.step(actions)
        np.testing.assert_array_equal(obs, b_obs)
        np.testing.assert_array_equal(dones, b_dones)
        assert [i["TimeLimit.truncated"] for i in infos] == [i["TimeLimit.truncated"] for i in b_infos]


def test_a_new_goal_for_every_env_is_followed():
    env = GridVecEnv([lambda: CameraGridEnv(grid=(5, 5)) for _ in range(2)])
    env.reset()
    env.set_attr("goal", (0, 0))
    env.env_method("reset", options={"start": (1, 0)})
    _, rewards, dones, _ = env.step(np.array([3, 3]))  # pan right: x - 1, onto the new goal
    assert rewards.tolist() == [1.0, 1.0] and dones.tolist() == [True, True]
    with pytest.raises(ValueError, match=r"copies of one simulator.*env 1 is"):
        env.set_attr("goal", (4, 4), indices=[1])
    # The refused value is undone, and the envs go on as before.
    assert env.get_attr("goal") == [(0, 0), (0, 0)]
    with pytest.raises(ValueError, match=r"max_episode_steps must be a positive integer, got 0"):
        env.set_attr("max_episode_steps", 0, indices=[0])
    assert env.get_attr("max_episode_steps") == [40, 40]
    env.env_method("reset", options={"start": (1, 0)})
    _, rewards, dones, _ = env.step(np.array([3, 3]))
    assert rewards.tolist() == [1.0, 1.0] and dones.tolist() == [True, True]


def test_step_before_reset_is_refused():
    env = make_grid_vec_env("CameraGrid-v0", n_envs=2, env_kwargs={"grid": (5, 5)})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0, 0]))


def test_pickles():
    # The GridVecEnv itself (SB3's VecEnvWrappers such as VecMonitor do not pickle: they keep a mappingproxy).
    env = make_grid_vec_env("CameraGrid-v0", n_envs=2, seed=0, env_kwargs={"grid": (5, 5)}).venv
    env.reset()
    restored = pickle.loads(pickle.dumps(env))
    actions = np.array([0, 2])
    np.testing.assert_array_equal(env.step(actions)[0], restored.step(actions)[0])


def test_monitor_dir_is_created_and_readable(tmp_path):
    monitor_dir = tmp_path / "monitor" / "run"
    env = make_grid_vec_env(
        "CameraGrid-v0", n_envs=2, seed=0, monitor_dir=str(monitor_dir), env_kwargs={"grid": (3, 3)}
    )
    env.reset()
    for _ in range(50):
        env.step(np.array([0, 2]))
    env.close()
    assert len(load_results(str(monitor_dir))) > 0


def test_subclass_with_its_own_step_is_refused():
    class Shaped(CameraGridEnv):
        def step(self, action):
            obs, reward, terminated, truncated, info = super().step(action)
            return obs, reward - 0.01, terminated, truncated, info

    with pytest.raises(ValueError, match=r"Shaped\.step would be skipped"):
        GridVecEnv([lambda: Shaped(grid=(5, 5))])
