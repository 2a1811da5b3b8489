"""``python -m sb3_mac.train`` / ``sb3_mac.enjoy`` / ``sb3_mac.plots`` are the RL Zoo's own scripts.

Every test here runs the real command line in a subprocess on a 5x5 grid with a
small ``-n``, and checks the zoo's log layout, our default configs and the errors.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import mac_envs

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "zoo_configs"
TINY = ["--env-kwargs", "grid:(5,5)"]
RUN = "tmp/foster_ac/CameraGrid-v0_1"


def run(args: list[str], cwd: Path, timeout: float = 120, check: bool = True) -> subprocess.CompletedProcess:
    """Run ``python -m <args>`` in ``cwd``; fail with its output if ``check`` and it exits non-zero."""
    env = dict(os.environ, PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env
    )
    if check and proc.returncode != 0:
        raise AssertionError(
            f"python -m {' '.join(args)} exited {proc.returncode}\n--- stdout\n{proc.stdout[-4000:]}"
            f"\n--- stderr\n{proc.stderr[-4000:]}"
        )
    return proc


def load_yaml(path: Path):
    with open(path) as f:
        return yaml.load(f, Loader=yaml.UnsafeLoader)  # the zoo writes OrderedDicts and tuples


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """The issue's command: 2000 steps of FosterAC on a 5x5 CameraGrid with evaluations and checkpoints."""
    cwd = tmp_path_factory.mktemp("zoo")
    proc = run(
        [
            "sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0", "-n", "2000", "-f", "tmp",
            *TINY, "--seed", "1", "--eval-freq", "500", "--eval-episodes", "2", "--save-freq", "1000",
        ],
        cwd,
    )  # fmt: skip
    return cwd, proc


@pytest.mark.slow
@pytest.mark.integration
def test_train_writes_the_zoo_log_layout(trained):
    cwd, _ = trained
    run_dir = cwd / RUN
    for name in (
        "CameraGrid-v0.zip",  # final model
        "best_model.zip",  # EvalCallback's best
        "evaluations.npz",
        "rl_model_1000_steps.zip",  # CheckpointCallback
        "rl_model_2000_steps.zip",
        "monitor.csv",  # GridVecEnv's VecMonitor: one file for the training envs (the zoo's Monitor: 0.monitor.csv)
        "CameraGrid-v0/config.yml",
        "CameraGrid-v0/args.yml",
        "CameraGrid-v0/command.txt",
    ):
        assert (run_dir / name).is_file(), f"{name} missing; run folder has {sorted(os.listdir(run_dir))}"
    evaluations = np.load(run_dir / "evaluations.npz")
    np.testing.assert_array_equal(evaluations["timesteps"], [500, 1000, 1500, 2000])
    assert evaluations["results"].shape == (4, 2)  # 4 evaluations of --eval-episodes 2
    assert not (run_dir / "0.monitor.csv").exists()  # trained on the batched GridVecEnv, not make_vec_env


def manager(tmp_path: Path, env_id: str = "CameraGrid-v0", **kwargs):
    """A MacExperimentManager as the runner builds one (nothing trained or written yet)."""
    import argparse

    from sb3_mac.zoo import register
    from sb3_mac.zoo.manager import MacExperimentManager

    register()
    return MacExperimentManager(argparse.Namespace(), "ppo", env_id, log_folder=str(tmp_path), **kwargs)


def test_the_one_manager_trains_our_grid_envs_batched_unless_the_zoo_wraps_them(tmp_path):
    assert manager(tmp_path).trains_on_grid_vec_env()
    assert not manager(tmp_path).trains_on_grid_vec_env(eval_env=True)  # evaluation envs: the zoo's own
    assert not manager(tmp_path, vec_env_type="subproc").trains_on_grid_vec_env()
    assert not manager(tmp_path, "CartPole-v1").trains_on_grid_vec_env()  # not a grid simulator
    told = manager(tmp_path)
    told.use_grid_vec_env = False  # the runner's RunSpec(vec_env="dummy")
    assert not told.trains_on_grid_vec_env()
    wrapped = manager(tmp_path)
    wrapped.normalize = True
    assert not wrapped.trains_on_grid_vec_env()


def test_the_runner_trains_with_the_zoo_manager_and_its_checks(tmp_path):
    """A run of the experiment runner goes through the same config checks as ``python -m sb3_mac.train``."""
    from sb3_mac.experiments.runner import RunSpec, run
    from sb3_mac.zoo.manager import ZooConfigError

    config = tmp_path / "bad.yml"
    config.write_text(HEAD.replace("1000", "64") + TINY_ENTRY + "  learning_rat: 0.3\n")
    spec = RunSpec("foster_ac", "CameraGrid-v0", seed=0, n_timesteps=64, config=str(config), eval_freq=64)
    with pytest.raises(ZooConfigError, match=r"unknown hyperparameter 'learning_rat'.*did you mean 'learning_rate'"):
        run(spec, tmp_path / "runs")


def test_the_runner_and_the_cli_find_a_config_entry_by_one_rule(tmp_path):
    from sb3_mac.experiments.runner import RunSpec
    from sb3_mac.zoo.manager import default_config_for, read_config_entry

    for algo, env_id in (("foster_ac", "CameraGrid-v0"), ("ppo", "NavigationGrid-v0")):
        spec = RunSpec(algo, env_id, seed=0, n_timesteps=1)
        assert spec.config_path() == default_config_for(algo, env_id)
        assert spec.base_hyperparams() == read_config_entry(str(spec.config_path()), env_id, algo)[1]
    config = tmp_path / "fallback.yml"
    config.write_text("default:\n  policy: MlpPolicy\n  n_timesteps: 7\n")  # no entry for the env: 'default'
    spec = RunSpec("ppo", "CameraGrid-v0", seed=0, n_timesteps=1, config=str(config))
    assert spec.base_hyperparams() == {"policy": "MlpPolicy", "n_timesteps": 7}
    config.write_text("CameraGrid-v0:\n  policy: MlpPolicy\n")
    with pytest.raises(ValueError, match=r"has no entry for --algo ppo --env NoSuch-v0"):  # also for an unknown env
        RunSpec("ppo", "NoSuch-v0", seed=0, n_timesteps=1, config=str(config)).base_hyperparams()
    with pytest.raises(ValueError, match=r"no zoo_configs/ppo\.yml is shipped for CartPole-v1"):
        RunSpec("ppo", "CartPole-v1", seed=0, n_timesteps=1).config_path()


@pytest.mark.slow
@pytest.mark.integration
def test_default_config_is_ours_when_conf_is_omitted(trained):
    cwd, proc = trained
    config_file = CONFIGS / "foster_ac.yml"
    assert f"Loading hyperparameters from: {config_file}" in proc.stdout
    args = load_yaml(cwd / RUN / "CameraGrid-v0/args.yml")
    assert args["conf_file"] == str(config_file)
    config = load_yaml(cwd / RUN / "CameraGrid-v0/config.yml")
    assert config["policy"] == "PlaceCellPolicy"
    assert config["n_envs"] == 1
    assert config["env_kwargs"] == {"grid": (5, 5)}  # --env-kwargs replaces the file's 20x20


@pytest.mark.slow
@pytest.mark.integration
def test_saved_models_load_with_fosterac(trained):
    from sb3_mac.evaluation import evaluate_exhaustive
    from sb3_mac.foster_ac import FosterAC

    cwd, _ = trained
    model = FosterAC.load(cwd / RUN / "CameraGrid-v0.zip")
    assert model.num_timesteps == 2000
    assert model.policy.grid == (5, 5)
    result = evaluate_exhaustive(model, "CameraGrid-v0", {"grid": (5, 5)})
    assert 0.0 <= result.error < 10 and result.n_samples == 24
    checkpoint = FosterAC.load(cwd / RUN / "rl_model_1000_steps.zip")
    assert checkpoint.num_timesteps == 1000


@pytest.mark.slow
@pytest.mark.integration
def test_enjoy_replays_last_and_best_model(trained, monkeypatch, capsys):
    cwd, _ = trained
    base = ["--algo", "foster_ac", "--env", "CameraGrid-v0", "-f", "tmp", *TINY, "-n", "50", "--no-render"]
    last = run(["sb3_mac.enjoy", *base], cwd)
    assert f"Loading {RUN}/CameraGrid-v0.zip" in last.stdout
    assert "Mean reward" in last.stdout
    # The same entry point in-process (one interpreter start less): --load-best picks EvalCallback's model.
    from sb3_mac.zoo.enjoy import main

    monkeypatch.chdir(cwd)
    monkeypatch.setattr(sys, "argv", ["enjoy.py"])
    main([*base, "--load-best"])
    assert f"Loading {RUN}/best_model.zip" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.integration
def test_enjoy_refuses_a_model_on_another_grid(trained, monkeypatch, capsys):
    """The zoo's enjoy loads the model without the env; our check compares the grid the model was built for
    (its saved env_grid) with the grid of the env the zoo built (the run's env_kwargs, then --env-kwargs)."""
    from sb3_mac.zoo.enjoy import main

    cwd, _ = trained
    monkeypatch.chdir(cwd)
    monkeypatch.setattr(sys, "argv", ["enjoy.py"])
    base = ["--algo", "foster_ac", "--env", "CameraGrid-v0", "-f", "tmp", "-n", "20", "--no-render"]
    with pytest.raises(ValueError) as error:  # sb3_mac.zoo.enjoy.GridMismatchError
        main([*base, "--env-kwargs", "grid:(6,6)"])
    assert "built for an env with grid (5, 5)" in str(error.value)
    assert "the env has grid (6, 6)" in str(error.value)
    assert "Mean reward" not in capsys.readouterr().out  # refused before a step was taken
    assert sys.argv == ["enjoy.py"]
    main([*base, "--env-kwargs", "grid:(5,5)", "--load-checkpoint", "1000"])  # its own grid: accepted
    assert "Mean reward" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.integration
def test_enjoy_grid_error_is_one_line_on_the_command_line(trained, monkeypatch, capsys):
    """``python -m sb3_mac.enjoy`` runs :func:`sb3_mac.zoo.enjoy.cli` (in-process here, one interpreter start less)."""
    from sb3_mac.zoo.enjoy import cli

    cwd, _ = trained
    monkeypatch.chdir(cwd)
    monkeypatch.setattr(sys, "argv", ["enjoy.py"])
    with pytest.raises(SystemExit) as exit_:
        cli(["--algo", "foster_ac", "--env", "CameraGrid-v0", "-f", "tmp", "--env-kwargs", "grid:(6,6)", "-n", "20",
             "--no-render"])  # fmt: skip
    assert exit_.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        f"sb3_mac.enjoy: error: the model {RUN}/CameraGrid-v0.zip was built for an env with grid (5, 5), but the env "
        "has grid (6, 6); use an env with grid (5, 5), or train a new model for grid (6, 6) (--env CameraGrid-v0 "
        "with env_kwargs {'grid': (6, 6)})"
    ]


@pytest.mark.slow
@pytest.mark.integration
def test_zoo_plots_read_our_logs(trained, monkeypatch, capsys):
    """The zoo's plot_train (monitor files) and all_plots (evaluations.npz), in-process to keep it fast."""
    from matplotlib import pyplot as plt

    from sb3_mac.zoo.plots import main

    cwd, _ = trained
    monkeypatch.chdir(cwd)
    monkeypatch.setattr(sys, "argv", ["plots.py"])
    open_before = plt.figure("a caller's figure")  # an in-process caller's open figure is neither saved nor closed
    main(["plot_train", "-a", "foster_ac", "-e", "CameraGrid-v0", "-f", "tmp", "-y", "length", "-w", "10",
          "--save-figures", "plots"])  # fmt: skip
    main(["all_plots", "-a", "foster_ac", "-e", "CameraGrid-v0", "-f", "tmp", "--no-million",
          "--save-figures", "plots"])  # fmt: skip
    assert "FOSTER_AC" in capsys.readouterr().out  # the zoo's markdown results table
    figures = sorted(p.name for p in (cwd / "plots").glob("*.png"))
    assert figures == ["all_plots-Results_CameraGrid-v0.png", "plot_train-Training_Episode_Length.png"]
    assert all((cwd / "plots" / name).stat().st_size > 1000 for name in figures)
    assert plt.fignum_exists(open_before.number)
    plt.close(open_before)


@pytest.mark.slow
@pytest.mark.integration
def test_ppo_runs_through_our_entry_point_on_our_env(tmp_path):
    from stable_baselines3 import PPO

    proc = run(
        ["sb3_mac.train", "--algo", "ppo", "--env", "CameraGrid-v0", "-n", "512", "-f", "tmp", *TINY, "--seed", "1",
         "--eval-freq", "-1", "--num-threads", "1", "-params", "n_steps:64", "n_epochs:1"],
        tmp_path,
    )  # fmt: skip
    assert f"Loading hyperparameters from: {CONFIGS / 'ppo.yml'}" in proc.stdout
    model = PPO.load(tmp_path / "tmp/ppo/CameraGrid-v0_1/CameraGrid-v0.zip")
    assert model.n_envs == 8 and model.num_timesteps == 512
    from sb3_mac.zoo.enjoy import saved_env_grid

    assert saved_env_grid(str(tmp_path / "tmp/ppo/CameraGrid-v0_1/CameraGrid-v0.zip")) is None  # not checked


@pytest.mark.slow
@pytest.mark.integration
def test_unknown_algo_gets_the_zoo_message(tmp_path):
    proc = run(["sb3_mac.train", "--algo", "not_an_algo", "--env", "CameraGrid-v0"], tmp_path, check=False)
    assert proc.returncode != 0
    assert "argument --algo: invalid choice: 'not_an_algo'" in proc.stderr
    assert "'foster_ac'" in proc.stderr  # listed among the choices


def test_unknown_env_gets_the_zoo_message(tmp_path, monkeypatch):
    """In-process: the zoo's ValueError (a non-zero exit from the command line) suggests the closest id."""
    from sb3_mac.zoo.train import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises(ValueError, match=r"CamraGrid-v0 not found in gym registry, you maybe meant CameraGrid-v0\?"):
        main(["--algo", "foster_ac", "--env", "CamraGrid-v0"])


@pytest.mark.slow
@pytest.mark.integration
def test_config_with_an_unknown_key_is_one_error_line(tmp_path):
    """On the command line a ZooConfigError is one ``sb3_mac.train: error: ...`` line and exit status 2."""
    (tmp_path / "bad.yml").write_text(
        "CameraGrid-v0:\n  n_timesteps: 1000\n  policy: 'PlaceCellPolicy'\n  learning_rat: 0.3\n"
    )
    proc = run(
        ["sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0", "-conf", "bad.yml", *TINY,
         "--eval-freq", "-1", "-f", "tmp"],
        tmp_path,
        check=False,
    )  # fmt: skip
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    message = lines[0]
    assert message.startswith("sb3_mac.train: error: unknown hyperparameter 'learning_rat' for --algo foster_ac")
    assert "from bad.yml (entry 'CameraGrid-v0') (did you mean 'learning_rate'?)" in message
    assert "FosterAC accepts: beta, critic_learning_rate, gamma, learning_rate" in message
    assert not (tmp_path / "tmp").exists()  # checked before anything was built or written


BASE = ["--algo", "foster_ac", "--env", "CameraGrid-v0", "--eval-freq", "-1", "-f", "tmp", "--verbose", "0"]
HEAD = "CameraGrid-v0:\n  n_timesteps: 1000\n  policy: 'PlaceCellPolicy'\n"
TINY_ENTRY = "  env_kwargs:\n    grid: [5, 5]\n"


@pytest.mark.parametrize(
    ("text", "extra", "expected"),
    [
        ("CameraGrid-v0:\n  n_timesteps: 1000\n   policy: [PlaceCellPolicy\n", [], ["is not valid YAML", "line 3"]),
        (
            "CameraGrid-v0:\n  policy: 'PlaceCellPolicy'\n",
            [],
            ["entry 'CameraGrid-v0'", "lack the required key 'n_timesteps'"],
        ),
        ("CameraGrid-v0:\n  n_timesteps: 1000\n", [], ["entry 'CameraGrid-v0'", "lack the required key 'policy'"]),
        (
            "CartPole-v1:\n  n_timesteps: 1000\n",
            [],
            ["has no entry for --algo foster_ac --env CameraGrid-v0", "'default'"],
        ),
        ("- 1\n- 2\n", [], ["must map env ids (or 'default') to hyperparameters, got a list"]),
        (
            "default:\n  n_timesteps: 1000\n  policy: 'PlaceCellPolicy'\n  gama: 0.5\n",
            [],
            ["unknown hyperparameter 'gama'", "from bad.yml (entry 'default')", "did you mean 'gamma'"],
        ),
        (HEAD + "  seed: 3\n", [], ["hyperparameter 'seed'", "from bad.yml (entry 'CameraGrid-v0')", "--seed flag"]),
        (
            HEAD,
            ["-params", "bta:3.0"],
            [
                "unknown hyperparameter 'bta'",
                "from -params (applied over bad.yml, entry 'CameraGrid-v0')",
                "did you mean 'beta'",
            ],
        ),
        (
            HEAD + TINY_ENTRY + "  gamma: 3.0\n",
            [],
            ["entry 'CameraGrid-v0'", "were rejected by FosterAC", "gamma must be in [0, 1], got 3.0"],
        ),
        (
            HEAD + "  env_kwargs:\n    grid: [1, 5]\n",
            [],
            ["CameraGrid-v0 rejected the env_kwargs {'grid': [1, 5]}", "entry 'CameraGrid-v0'"],
        ),
    ],
    ids=[
        "broken-yaml",
        "missing-n_timesteps",
        "missing-policy",
        "no-entry",
        "not-a-mapping",
        "unknown-key-in-default",
        "zoo-flag-key",
        "unknown-key-in-params",
        "rejected-value",
        "rejected-env-kwargs",
    ],
)
def test_malformed_config_errors_name_the_file(tmp_path, monkeypatch, text, extra, expected):
    """In-process (the same ``main`` as ``python -m sb3_mac.train``), to keep the suite fast."""
    from sb3_mac.zoo.train import ZooConfigError, main

    (tmp_path / "bad.yml").write_text(text)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises(ZooConfigError) as error:
        main([*BASE, "-conf", "bad.yml", *extra])
    for word in ["bad.yml", *expected]:
        assert word in str(error.value), f"{word!r} not in {error.value}"
    assert sys.argv == ["train.py"]  # restored


@pytest.mark.parametrize(
    "bad",
    [["--env-kwargs", "grid:(1,5)"], ["--env-kwargs", "gird:(5,5)"], ["-params", "gamma:3.0"]],
    ids=["env-rejects-grid", "env-rejects-key", "algo-rejects-value"],
)
def test_a_run_that_fails_at_start_up_leaves_no_run_folder(tmp_path, monkeypatch, bad):
    """The zoo creates the run folder before it builds the envs and the model; a failure there removes it,
    and the parents it created, but never an earlier run's folder."""
    from sb3_mac.zoo.train import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises((ValueError, TypeError)):  # a ZooConfigError (the type is checked above)
        main(["--algo", "foster_ac", "--env", "CameraGrid-v0", *TINY, "--eval-freq", "-1", "-f", "fresh", *bad])
    assert not (tmp_path / "fresh").exists()

    earlier = tmp_path / "logs/foster_ac/CameraGrid-v0_1"
    earlier.mkdir(parents=True)
    (earlier / "CameraGrid-v0.zip").write_bytes(b"an earlier result")
    with pytest.raises((ValueError, TypeError)):
        main(["--algo", "foster_ac", "--env", "CameraGrid-v0", *TINY, "--eval-freq", "-1", "-f", "logs", *bad])
    assert sorted(os.listdir(tmp_path / "logs/foster_ac")) == ["CameraGrid-v0_1"]
    assert (earlier / "CameraGrid-v0.zip").read_bytes() == b"an earlier result"


def test_nothing_of_value_rule(tmp_path):
    from sb3_mac.zoo.train import holds_nothing_of_value

    run_dir, params = tmp_path / "CameraGrid-v0_1", tmp_path / "CameraGrid-v0_1/CameraGrid-v0"
    params.mkdir(parents=True)
    (params / "config.yml").write_text("{}")
    (run_dir / "0.monitor.csv").write_text('#{"t_start": 0}\nr,l,t\n')
    assert holds_nothing_of_value(run_dir, params)
    (run_dir / "0.monitor.csv").write_text('#{"t_start": 0}\nr,l,t\n1.0,3,0.1\n')  # an episode
    assert not holds_nothing_of_value(run_dir, params)
    (run_dir / "0.monitor.csv").write_text('#{"t_start": 0}\nr,l,t\n')
    (run_dir / "config.yml").write_text("{}")  # not where the zoo writes its record
    assert not holds_nothing_of_value(run_dir, params)


def test_zoo_parses_the_arguments_and_picks_our_default(tmp_path, monkeypatch):
    """The zoo's own parser reads the command line (abbreviations included): ``--alg`` is ``--algo``, and
    with no ``-conf`` our zoo_configs/foster_ac.yml is the file the checks name."""
    from sb3_mac.zoo.train import ZooConfigError, main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises(ZooConfigError) as error:
        main(["--alg", "foster_ac", "--env", "CameraGrid-v0", *TINY, "-f", "tmp", "-params", "learning_rat:0.1"])
    assert f"applied over {CONFIGS / 'foster_ac.yml'}, entry 'CameraGrid-v0'" in str(error.value)
    (tmp_path / "mine.yml").write_text(HEAD + "  gama: 0.5\n")
    with pytest.raises(ZooConfigError, match=r"'gama'.*from mine.yml \(entry 'CameraGrid-v0'\)"):
        main(["--algo", "foster_ac", "--env", "CameraGrid-v0", "--conf", "mine.yml", *TINY, "-f", "tmp"])


def test_missing_config_folder_is_a_clear_error(monkeypatch, tmp_path):
    from sb3_mac.zoo.train import ZooConfigError, default_config_for, main

    monkeypatch.setenv("SB3_MAC_ZOO_CONFIGS", "/nonexistent/zoo_configs")
    with pytest.raises(ZooConfigError, match=r"zoo_configs folder was not found.*pass -conf FILE.*not a folder"):
        default_config_for("foster_ac", "CameraGrid-v0")
    assert default_config_for("ppo", "CartPole-v1") is None  # not our env: the folder is not needed
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises(ZooConfigError, match=r"zoo_configs folder was not found"):
        main(["--algo", "foster_ac", "--env", "CameraGrid-v0", "-f", "tmp"])
    assert not (tmp_path / "tmp").exists()


# ---------------------------------------------------------------- in-process units
def test_register_shares_one_algos_dict_across_the_zoo():
    import rl_zoo3
    import rl_zoo3.enjoy
    import rl_zoo3.exp_manager
    import rl_zoo3.hyperparams_opt
    import rl_zoo3.train
    import rl_zoo3.utils

    from sb3_mac.foster_ac import FosterAC
    from sb3_mac.zoo import register
    from sb3_mac.zoo.hyperparams_opt import sample_foster_ac_params

    register()
    register()  # idempotent
    algos = rl_zoo3.utils.ALGOS
    for module in (rl_zoo3, rl_zoo3.train, rl_zoo3.exp_manager, rl_zoo3.enjoy):
        assert module.ALGOS is algos, module.__name__
    assert algos["foster_ac"] is FosterAC
    assert algos["ppo"].__name__ == "PPO"  # the zoo's own entries are untouched
    assert rl_zoo3.exp_manager.HYPERPARAMS_SAMPLER["foster_ac"] is sample_foster_ac_params
    assert rl_zoo3.exp_manager.HYPERPARAMS_SAMPLER is rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER


def test_register_adds_our_learners_by_module_name_from_one_table(monkeypatch):
    """The zoo's table names each of our algorithms by the module that defines it (the learner's part of its runs'
    code key), with its sampler; the tabular baselines are all in it."""
    import rl_zoo3.hyperparams_opt
    import rl_zoo3.utils

    from sb3_mac import tabular, zoo
    from sb3_mac.zoo import SAMPLERS, ZOO_ALGORITHMS, algorithm_module, load_algorithm, register

    register()
    assert set(SAMPLERS) == set(ZOO_ALGORITHMS) and set(tabular.ALGOS) < set(ZOO_ALGORITHMS)
    for algo in ZOO_ALGORITHMS:
        cls = rl_zoo3.utils.ALGOS[algo]
        assert cls is load_algorithm(algo) and cls.__module__ == algorithm_module(algo), algo
        assert callable(rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER[algo])
        assert callable(rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER[algo])
    assert all(rl_zoo3.utils.ALGOS[name] is cls for name, cls in tabular.ALGOS.items())
    assert algorithm_module("ppo") is None
    with pytest.raises(ValueError, match=r"sb3-mac's zoo algorithms \[.*'rmax'\], got 'ppo'"):
        load_algorithm("ppo")
    monkeypatch.setitem(zoo.ZOO_ALGORITHMS, "foster_ac", "sb3_mac.foster_ac:FosterAC")  # a re-export
    with pytest.raises(ValueError, match=r"must name the module that defines FosterAC, 'sb3_mac.foster_ac.foster_ac'"):
        load_algorithm("foster_ac")


@pytest.mark.parametrize(
    ("algo", "env_id", "expected"),
    [
        ("foster_ac", "CameraGrid-v0", "foster_ac.yml"),
        ("dqn", "NavigationGrid-v0", "dqn.yml"),
        ("a2c", "CameraGrid-v0", "a2c.yml"),
        ("ppo", "CameraGrid-v0", "ppo.yml"),
        ("ppo", "CartPole-v1", None),  # not our env: the zoo's own file
        ("sac", "CameraGrid-v0", None),  # we ship no sac.yml
    ],
)
def test_default_config_for(algo, env_id, expected):
    from sb3_mac.zoo.train import default_config_for

    result = default_config_for(algo, env_id)
    assert result == (None if expected is None else CONFIGS / expected)


def test_zoo_keys_match_the_installed_zoo():
    """ZOO_KEYS are the keys the installed ExperimentManager removes before it calls the constructor."""
    import inspect
    import re

    import rl_zoo3.exp_manager

    from sb3_mac.zoo.train import ZOO_KEYS

    source = inspect.getsource(rl_zoo3.exp_manager.ExperimentManager)
    deleted = set(re.findall(r'del hyperparams\["(\w+)"\]', source))
    assert deleted - {"policy", "policy_kwargs"} == ZOO_KEYS  # those two are constructor arguments


def test_claim_run_folder_takes_the_next_free_number(tmp_path):
    from sb3_mac.zoo.train import claim_run_folder

    log_path = str(tmp_path / "foster_ac")
    assert claim_run_folder(log_path, "CameraGrid-v0") == f"{log_path}/CameraGrid-v0_1"
    assert claim_run_folder(log_path, "CameraGrid-v0") == f"{log_path}/CameraGrid-v0_2"
    os.mkdir(f"{log_path}/CameraGrid-v0_7")
    assert claim_run_folder(log_path, "CameraGrid-v0") == f"{log_path}/CameraGrid-v0_8"
    assert claim_run_folder(log_path, "CameraGrid-v0", "_abc") == f"{log_path}/CameraGrid-v0_9_abc"


def test_hooks_are_restored_after_a_failure(tmp_path, monkeypatch):
    import rl_zoo3.train

    from sb3_mac.zoo.train import ZooConfigError, main

    before = rl_zoo3.train.ExperimentManager
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises(ZooConfigError):
        main(["--algo", "foster_ac", "--env", "CameraGrid-v0", "-conf", "missing.yml"])
    assert rl_zoo3.train.ExperimentManager is before
    assert sys.argv == ["train.py"]


def test_shipped_configs_cover_both_envs():
    import inspect

    from stable_baselines3 import A2C, DQN, PPO

    from sb3_mac.foster_ac import FosterAC

    zoo_keys = {"n_timesteps", "n_envs", "policy", "env_kwargs", "normalize", "env_wrapper", "callback", "frame_stack"}
    for algo, cls in {"foster_ac": FosterAC, "ppo": PPO, "a2c": A2C, "dqn": DQN}.items():
        config = yaml.safe_load((CONFIGS / f"{algo}.yml").read_text())
        assert set(config) == {"CameraGrid-v0", "NavigationGrid-v0"}, algo
        accepted = set(inspect.signature(cls.__init__).parameters) | zoo_keys
        for env_id, entry in config.items():
            assert set(entry) <= accepted, (algo, env_id, set(entry) - accepted)
            assert entry["policy"] == ("PlaceCellPolicy" if algo == "foster_ac" else "MlpPolicy")
            assert entry["env_kwargs"]["grid"] == ([20, 20] if env_id == "CameraGrid-v0" else [21, 21])
        if algo == "foster_ac":
            assert all(entry["n_envs"] == 1 for entry in config.values())


def _train_shipped(tmp_path, monkeypatch, env_id, grid, steps):
    """``python -m sb3_mac.train --algo foster_ac --env <env_id> --env-kwargs "grid:(nx,ny)" -n <steps>`` (seed 0,
    the shipped zoo config) in ``tmp_path``; the saved model."""
    from sb3_mac.foster_ac import FosterAC
    from sb3_mac.zoo.train import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py"])
    main(["--algo", "foster_ac", "--env", env_id, "--env-kwargs", f"grid:({grid[0]},{grid[1]})", "-n", str(steps),
          "--seed", "0", "--eval-freq", "-1", "-f", "logs", "--verbose", "0"])  # fmt: skip
    return FosterAC.load(tmp_path / f"logs/foster_ac/{env_id}_1/{env_id}.zip")


def test_shipped_config_on_64x48_does_not_diverge(tmp_path, monkeypatch):
    """``python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0 --env-kwargs "grid:(64,48)"`` stopped with a
    non-finite TD error after about 1,000-4,000 steps with the earlier config; the shipped config trains on."""
    model = _train_shipped(tmp_path, monkeypatch, "CameraGrid-v0", (64, 48), 1500)
    assert model.num_timesteps == 1500 and model.policy.grid == (64, 48)
    w, z = model.policy.numpy_weights()
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(z))
    assert np.max(np.abs(w)) <= 1.0 + 1e-6  # a value is a discounted reward of at most 1: no blow-up


def test_shipped_navigation_config_resolves_the_centre_column(tmp_path, monkeypatch):
    """NavigationGrid-v0 changes the tilt only at the centre pan column (Table 2: forward tilts down only with the
    landmark ahead), so the greedy policy must go forward there and nowhere beside it. With the camera's cells (1.6
    spacings wide on both axes, a neighbour firing at 0.82) and gamma 0.95, the greedy policy went forward in the
    columns beside the centre too, moving away from it: 21x21 was unsolved after 10,000 steps (error about 78,
    about 5% of the starts reaching the goal; 64x48 was unsolved after 75,000). The shipped cells, narrow in pan
    and wide in tilt, with gamma 0.98, solve 21x21 within those 10,000 steps."""
    from sb3_mac.evaluation import evaluate_exhaustive

    model = _train_shipped(tmp_path, monkeypatch, "NavigationGrid-v0", (21, 21), 10_000)
    env = mac_envs.NavigationGridEnv(grid=(21, 21))
    nx, ny = env.grid
    centre = nx // 2
    observations = np.array([env.normalise((p, t)) for t in range(ny) for p in range(nx)])
    greedy = model.predict(observations, deterministic=True)[0].reshape(ny, nx)
    forward = np.flatnonzero((greedy == mac_envs.navigation_grid.FORWARD).any(axis=0))
    assert set(forward) <= {centre}, f"greedy forward in pan columns {forward.tolist()}, expected only {centre}"
    result = evaluate_exhaustive(model, env)
    assert result.solved(), result


def test_a_config_entry_is_read_fresh_after_an_edit_and_each_reader_gets_its_own_copy(tmp_path):
    """The parse is cached by content: a caller that changes its entry changes no one else's, and an edit of the
    file (same size, at once) is seen by the next read."""
    from sb3_mac.zoo.manager import find_config_entry

    path = tmp_path / "ppo.yml"
    path.write_text("CameraGrid-v0:\n  n_envs: 4\n  policy_kwargs: {net_arch: [64]}\n")
    name, entry = find_config_entry(path, "CameraGrid-v0", "ppo")
    assert name == "CameraGrid-v0" and entry == {"n_envs": 4, "policy_kwargs": {"net_arch": [64]}}
    entry["policy_kwargs"]["net_arch"].append(8)
    assert find_config_entry(path, "CameraGrid-v0", "ppo")[1]["policy_kwargs"] == {"net_arch": [64]}
    path.write_text("CameraGrid-v0:\n  n_envs: 8\n  policy_kwargs: {net_arch: [64]}\n")
    assert find_config_entry(path, "CameraGrid-v0", "ppo")[1]["n_envs"] == 8
