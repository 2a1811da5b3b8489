"""How the MAC's units are trained (sb3_mac.experiments.unit_training.mac_unit_training): one rule for every script."""

import pytest

from sb3_mac.experiments.unit_training import (
    NAVIGATION_GAMMA,
    NAVIGATION_MIN_STEPS,
    NAVIGATION_STEPS_PER_NODE,
    UNIT_ENVS,
    mac_unit_training,
    zoo_hyperparameters,
)


def test_foster_ac_units_use_the_class_defaults_camera_until_solved_navigation_per_node():
    camera = mac_unit_training("foster_ac", "camera", (33, 25))
    assert camera["config"] == "defaults" and camera["stop_when_solved"]
    assert camera["n_timesteps"] % camera["eval_freq"] == 0
    small, large = (mac_unit_training("foster_ac", "navigation", g) for g in ((5, 5), (21, 21)))
    assert small["config"] == large["config"] == "defaults" and not large["stop_when_solved"]
    assert small["n_timesteps"] == NAVIGATION_MIN_STEPS  # the floor
    assert NAVIGATION_STEPS_PER_NODE * 21 * 21 <= large["n_timesteps"] < NAVIGATION_STEPS_PER_NODE * 21 * 21 + 10_000
    # the paper's largest gamma: gamma^d must not vanish over a large grid's paths (drawn moves far from the goal)
    assert small["hyperparams"] == large["hyperparams"] == {"gamma": NAVIGATION_GAMMA} and NAVIGATION_GAMMA == 0.9
    assert "hyperparams" not in camera
    assert camera["n_envs"] == small["n_envs"] == UNIT_ENVS  # envs stepped together: the per-step cost shared


def test_other_algorithms_use_their_zoo_config_stopped_when_solved():
    ppo = mac_unit_training("ppo", "navigation", (21, 21))
    assert ppo["config"] == "zoo" and ppo["stop_when_solved"]
    assert ppo["n_timesteps"] == int(zoo_hyperparameters("ppo", "navigation")["n_timesteps"])


def test_the_learner_table_decides_the_training_and_which_units_are_fosterac(monkeypatch):
    """No branch on the name "foster_ac": how a unit trains (Learner.paper_unit_training) and whether its units
    are FosterAC's (Learner.is_foster_ac, read per algorithm by algo_is_foster_ac) come from the learner table."""
    import dataclasses

    from sb3_mac.experiments import learners

    assert [learners.algo_is_foster_ac(a) for a in ("foster_ac", "ppo", "dqn", "a2c", "no_such_algo")] == [
        True,
        False,
        False,
        False,
        False,
    ]
    assert {(x.algo, x.paper_unit_training) for x in learners.LEARNERS.values() if x.algo in ("foster_ac", "ppo")} == {
        ("foster_ac", True),
        ("ppo", False),
    }
    # a table whose PPO entries train as the paper's units do: PPO's MAC units take the class defaults
    table = {
        k: dataclasses.replace(x, paper_unit_training=True) if x.algo == "ppo" else x
        for k, x in learners.LEARNERS.items()
    }
    monkeypatch.setattr(learners, "LEARNERS", table)
    assert mac_unit_training("ppo", "camera", (5, 5)) == mac_unit_training("foster_ac", "camera", (5, 5))


def test_bad_role_and_grid_are_refused():
    with pytest.raises(ValueError, match="role must be one of"):
        mac_unit_training("foster_ac", "gripper", (5, 5))
    with pytest.raises(ValueError):
        mac_unit_training("foster_ac", "camera", (1, 5))


def test_the_unit_hash_is_of_role_grid_and_weights_so_the_same_seed_gives_the_same_hash(tmp_path):
    from sb3_mac.experiments.unit_training import train_unit
    from sb3_mac.mac.units import file_hash, unit_hash

    settings = dict(seed=3, n_timesteps=300, config="defaults")
    first, first_path = train_unit("foster_ac", "camera", (3, 3), tmp_path / "a", **settings)
    again, again_path = train_unit("foster_ac", "camera", (3, 3), tmp_path / "b", **settings)
    other, _ = train_unit("foster_ac", "camera", (3, 3), tmp_path / "a", **{**settings, "seed": 4})
    assert (first.mac_role, first.mac_grid) == ("camera", (3, 3))
    assert first.mac_hash == again.mac_hash == unit_hash(again, "camera", (3, 3))
    assert first_path != again_path and file_hash(first_path) != "" and other.mac_hash != first.mac_hash
    assert unit_hash(first, "navigation", (3, 3)) != first.mac_hash  # the role is part of it
    assert unit_hash(first, "camera", (3, 4)) != first.mac_hash  # and the grid
    with pytest.raises(ValueError, match="role must be one of"):
        unit_hash(first, "arm", (3, 3))
    with pytest.raises(ValueError, match=r"no policy\.state_dict"):
        unit_hash(object(), "camera", (3, 3))


def test_seed_draws_makes_every_learners_drawn_actions_depend_on_the_seed_only():
    """DQN's random actions come from numpy's global generator and its action space: both are seeded, so a
    run's draws do not depend on the runs made before it in the process."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import DQN, PPO

    from sb3_mac.mac.units import seed_draws

    env = gym.make("mac_envs:CameraGrid-v0", grid=(5, 5))
    obs = np.array([0.25, 0.5], dtype=np.float32)
    dqn = DQN("MlpPolicy", env, seed=0, learning_starts=0)
    dqn.exploration_rate = 0.5  # as during training: half its actions are the action space's random samples
    for unit in (dqn, PPO("MlpPolicy", env, seed=0, n_steps=64)):

        def draws(unit=unit):
            return [int(unit.predict(obs, deterministic=False)[0]) for _ in range(40)]

        seed_draws(7, [unit])
        first = draws()
        draws()  # another run in between
        seed_draws(7, [unit])
        assert draws() == first
        assert len(set(first)) > 1  # they are draws, not one greedy action
    with pytest.raises(ValueError, match="seed must be an integer >= 0, got -1"):
        seed_draws(-1)
