"""FosterAC's planning option (``planning_steps``, Dyna-style, beyond the paper): the compiled winner step with
planning is the dense equations with planning, bit for bit; 0 is the paper's learner; the model is saved with the
policy; both modes learn with it."""

from __future__ import annotations

import numpy as np
import pytest
from dense_reference import train_by_the_equations
from stable_baselines3.common.env_util import make_vec_env

import mac_envs  # noqa: F401  (registers the envs)
from sb3_mac.foster_ac import FosterAC


@pytest.mark.parametrize("n_envs", [1, 3])
def test_winner_mode_with_planning_trains_exactly_what_the_dense_equations_with_planning_train(n_envs):
    steps, n = 2100, 5  # a multiple of 3: the reference runs whole steps of every env
    env = make_vec_env("CameraGrid-v0", n_envs=n_envs, seed=5, env_kwargs={"grid": (9, 7)})
    model = FosterAC("PlaceCellPolicy", env, seed=5, planning_steps=n).learn(steps)
    w_reference, z_reference = train_by_the_equations(n_envs, steps, 5, planning_steps=n)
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
