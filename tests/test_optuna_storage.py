"""``-optimize`` with FosterAC's Optuna sampler, and two workers sharing one SQLite study."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import optuna
import pytest

import mac_envs  # noqa: F401
from sb3_mac.foster_ac import FosterAC
from sb3_mac.zoo.hyperparams_opt import convert_foster_ac_params, sample_foster_ac_params

TINY = ["--env-kwargs", "grid:(5,5)"]


def worker(cwd, seed: int) -> subprocess.Popen:
    command = [
        sys.executable, "-m", "sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0", *TINY,
        "-optimize", "--n-trials", "2", "--storage", "sqlite:///x.db", "--study-name", "s", "-n", "1000",
        "--n-evaluations", "2", "--eval-episodes", "3", "--no-optim-plots", "--seed", str(seed), "-f", "logs",
    ]  # fmt: skip
    log = open(cwd / f"worker_{seed}.log", "w")
    proc = subprocess.Popen(
        command, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ, PYTHONUNBUFFERED="1")
    )
    proc.log = log  # type: ignore[attr-defined]
    return proc


@pytest.mark.slow
@pytest.mark.integration
def test_two_workers_share_one_sqlite_study(tmp_path):
    # Different seeds, or both workers' TPE samplers would propose the same random start-up trials.
    workers = {seed: worker(tmp_path, seed) for seed in (1, 2)}
    for seed, proc in workers.items():
        try:
            code = proc.wait(timeout=400)  # the whole test took 71 s on a loaded 2-core machine (load 4.7): > 3x
        finally:
            proc.log.close()
        assert code == 0, (tmp_path / f"worker_{seed}.log").read_text()[-4000:]

    study = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'x.db'}")
    states = [t.state for t in study.trials]
    assert len(states) == 4, states
    assert all(s in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED) for s in states), states
    finished = {}
    for seed in workers:
        text = (tmp_path / f"worker_{seed}.log").read_text()
        finished[seed] = {int(n) for n in re.findall(r"Trial (\d+) (?:finished|pruned)", text)}
        assert len(finished[seed]) == 2, text[-3000:]
        assert list((tmp_path / "logs" / "foster_ac").glob("report_CameraGrid-v0_2-trials-1000-tpe-median_*.csv"))
    # The zoo makes a run folder before it optimizes, and trains none in it: it is removed again.
    assert not list((tmp_path / "logs" / "foster_ac").glob("CameraGrid-v0_*"))
    # Each worker ran its own two trials of the one study.
    assert not finished[1] & finished[2]
    assert finished[1] | finished[2] == {t.number for t in study.trials}
    for trial in study.trials:
        assert {"learning_rate", "critic_learning_rate", "gamma", "beta", "trace_decay", "mode"} <= set(trial.params)
        assert ("sigma_x" in trial.params and "sigma_y" in trial.params) == (trial.params["mode"] == "population")

    # The zoo's --trial-id trains with a stored trial's hyperparameters (through our converter).
    chosen = study.trials[1]
    proc = subprocess.run(
        [sys.executable, "-m", "sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0", *TINY,
         "--storage", "sqlite:///x.db", "--study-name", "s", "--trial-id", "1", "-n", "200", "--eval-freq", "-1",
         "-f", "logs"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Loading from Optuna study..." in proc.stdout
    assert "Saving to logs/foster_ac/CameraGrid-v0_1" in proc.stdout  # the workers left no run folder behind
    model = FosterAC.load(tmp_path / "logs/foster_ac/CameraGrid-v0_1/CameraGrid-v0.zip")
    assert model.gamma == pytest.approx(chosen.params["gamma"])
    assert model.beta == pytest.approx(chosen.params["beta"])
    assert model.policy.mode == chosen.params["mode"]


def test_sampler_covers_the_space_and_builds_models():
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    modes = set()
    for _ in range(12):
        trial = study.ask()
        kwargs = sample_foster_ac_params(trial, 0, 1, {})
        assert set(kwargs) == {"learning_rate", "critic_learning_rate", "gamma", "beta", "trace_decay", "policy_kwargs"}
        assert 0 <= kwargs["trace_decay"] <= 0.95
        assert 0.01 <= kwargs["learning_rate"] <= 1 and 0.01 <= kwargs["critic_learning_rate"] <= 1
        assert 0.5 <= kwargs["gamma"] <= 0.99 and 0.5 <= kwargs["beta"] <= 10
        mode = kwargs["policy_kwargs"]["mode"]
        modes.add(mode)
        assert ("sigma" in kwargs["policy_kwargs"]) == (mode == "population")
        if mode == "population":  # one width per axis, in node spacings
            assert len(kwargs["policy_kwargs"]["sigma"]) == 2
            assert all(0.25 <= width <= 4 for width in kwargs["policy_kwargs"]["sigma"])
        model = FosterAC("PlaceCellPolicy", env, **kwargs)
        assert model.policy.mode == mode and model.gamma == kwargs["gamma"]
        if mode == "population":
            np.testing.assert_allclose(
                model.policy.features_extractor.cells.sigma_spacings, kwargs["policy_kwargs"]["sigma"]
            )
        study.tell(trial, 0.0)
    assert modes == {"winner", "population"}


def test_converter_matches_the_sampler():
    params = {
        "learning_rate": 0.3,
        "critic_learning_rate": 0.2,
        "gamma": 0.7,
        "beta": 2.0,
        "trace_decay": 0.5,
        "mode": "population",
        "sigma_x": 0.4,
        "sigma_y": 4.0,
    }
    trial = optuna.trial.FixedTrial(params)
    assert (
        sample_foster_ac_params(trial, 0, 1, {})
        == convert_foster_ac_params(params)
        == {
            "learning_rate": 0.3,
            "critic_learning_rate": 0.2,
            "gamma": 0.7,
            "beta": 2.0,
            "trace_decay": 0.5,
            "policy_kwargs": {"mode": "population", "sigma": (0.4, 4.0)},
        }
    )


def test_converter_reads_a_stored_single_sigma():
    """A trial stored before sigma was sampled per axis still converts, to one width for both axes."""
    kwargs = convert_foster_ac_params({"gamma": 0.9, "mode": "population", "sigma": 1.5})
    assert kwargs == {"gamma": 0.9, "policy_kwargs": {"mode": "population", "sigma": 1.5}}
