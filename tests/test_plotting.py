"""The pictures of sb3_mac.plotting and the ``value_map`` command, checked against the models they draw."""

from __future__ import annotations

import io
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from matplotlib.colors import LogNorm
from stable_baselines3 import DQN, PPO

from mac_envs.camera_grid import CAMERA_RULES
from sb3_mac import plotting
from sb3_mac.experiments.curves import learning_curve_bands
from sb3_mac.foster_ac import FosterAC

GRIDS = [(5, 5), (20, 20)]


def random_unit(grid, seed=0, env_id="CameraGrid-v0"):
    """A FosterAC unit with random weights: every action is greedy somewhere, some lose the landmark."""
    model = FosterAC("PlaceCellPolicy", gym.make(env_id, grid=grid), seed=seed)
    rng = np.random.default_rng(seed)
    w, z = model.policy.numpy_weights()
    w[:] = rng.uniform(-0.2, 1.0, size=w.shape)  # some values <= 0: below the log scale
    z[:] = rng.normal(size=z.shape)
    return model


def value_axes(figure):
    return next(ax for ax in figure.axes if ax.images)


def policy_axes(figure):
    return next(ax for ax in figure.axes if ax.get_legend() is not None)


@pytest.mark.parametrize("grid", GRIDS)
def test_arrows_are_the_greedy_actions_moves(grid):
    model = random_unit(grid)
    env = model.get_env()
    figure = plotting.draw_policy_map(plotting.policy_map(model, env), "test")
    nx, ny = grid
    goal = (nx // 2, ny // 2)
    drawn = plotting.quiver_arrows(figure)
    assert set(drawn) == {"tilt up", "tilt down", "pan left", "pan right"}
    names = env.get_attr("action_names")[0]
    arrows = {}
    for name, rows in drawn.items():
        for x, y, dx, dy in rows:
            arrows[int(x), int(y)] = (names.index(name), int(dx), int(dy))
    lost_marks = set()
    for line in policy_axes(figure).lines:
        if line.get_marker() == "x":
            lost_marks |= {(int(x), int(y)) for x, y in zip(line.get_xdata(), line.get_ydata())}
    expected_lost = set()
    for y in range(ny):
        for x in range(nx):
            if (x, y) == goal:
                assert (x, y) not in arrows and (x, y) not in lost_marks
                continue
            action = int(model.predict(np.array([x / (nx - 1), y / (ny - 1)], np.float32), deterministic=True)[0])
            dx, dy = CAMERA_RULES[action]  # the paper's Fig. 9 rule: where the landmark's node moves
            if 0 <= x + dx < nx and 0 <= y + dy < ny:
                assert arrows[x, y] == (action, dx, dy), (x, y)
            else:
                expected_lost.add((x, y))
                assert (x, y) not in arrows
    assert lost_marks == expected_lost and expected_lost  # random weights lose the landmark somewhere


@pytest.mark.parametrize("grid", GRIDS)
def test_value_and_policy_picture_is_readable(grid):
    model = random_unit(grid, seed=1)
    pmap = plotting.policy_map(model, model.get_env())
    figure = plotting.draw_policy_map(pmap, "test")
    image = plotting.figure_to_image(figure)
    width, height = figure.get_size_inches() * plotting.DPI
    assert image.shape == (round(height), round(width), 3) and image.dtype == np.uint8
    nx, ny = grid
    for ax in (value_axes(figure), policy_axes(figure)):
        box = ax.get_window_extent()
        assert box.width / nx >= plotting.MIN_CELL_PIXELS and box.height / ny >= plotting.MIN_CELL_PIXELS
        assert ax.get_xlabel() == "landmark x in the image (node, 0 = left)"
        assert ax.get_ylabel() == "landmark y in the image (node, 0 = top)"
        assert ax.get_ylim()[0] > ax.get_ylim()[1]  # y = 0 at the top, as in the image
    heat = value_axes(figure).images[0]
    assert isinstance(heat.norm, LogNorm) and heat.colorbar is not None
    assert "critic C(p)" in heat.colorbar.ax.get_ylabel()
    # The critic read back: C(p) = w . f(p) (winner mode: the node's own cell), NaN at the goal.
    obs = th.as_tensor(np.array(model.get_env().get_attr("tables")[0].observations))
    expected = model.policy.predict_values(obs).numpy().reshape(ny, nx)
    goal = (nx // 2, ny // 2)
    assert np.isnan(pmap.values[goal[1], goal[0]])
    mask = np.ones((ny, nx), bool)
    mask[goal[1], goal[0]] = False
    np.testing.assert_allclose(pmap.values[mask], expected[mask], rtol=1e-6)
    grey = plotting.below_scale(pmap.values, heat.norm)
    assert np.array_equal(grey, mask & (expected <= 0)) and grey.any()  # the floor is the smallest positive value
    assert "grey: <= 0" in heat.colorbar.ax.get_ylabel()
    legend = [text.get_text() for text in policy_axes(figure).get_legend().get_texts()]
    for name in ("tilt up", "tilt down", "pan left", "pan right", "loses the landmark", "goal"):
        assert any(label.startswith(name) for label in legend), (name, legend)


def test_navigation_axes_and_names():
    model = random_unit((9, 7), env_id="NavigationGrid-v0")
    figure = plotting.draw_policy_map(plotting.policy_map(model, model.get_env()))
    ax = policy_axes(figure)
    assert ax.get_xlabel() == "camera pan (node, 0 = fully left)"
    assert ax.get_ylabel() == "camera tilt (node, 0 = fully up)"
    assert set(plotting.quiver_arrows(figure)) <= {"forward", "backward", "rotate left", "rotate right"}


def test_value_scale_floor():
    norm = plotting.value_scale(np.array([1.0, 1e-3, 1e-9, 0.0, -1.0, np.nan]))
    assert norm.vmax == 1.0 and norm.vmin == pytest.approx(10.0**-plotting.VALUE_DECADES)
    values = np.array([1.0, 1e-3, 1e-9, 0.0, -1.0, np.nan])
    assert plotting.below_scale(values, norm).tolist() == [False, False, True, True, True, False]
    assert plotting.floor_text(values, norm) == "< 1e-06"
    assert plotting.value_scale(np.zeros(4)).vmax == 1.0  # untrained: everything grey


def test_sb3_models_value_functions():
    env = gym.make("CameraGrid-v0", grid=(5, 5))
    ppo = PPO("MlpPolicy", env, seed=0, n_steps=64, batch_size=64)
    pmap = plotting.policy_map(ppo, ppo.get_env())
    obs = ppo.get_env().get_attr("tables")[0].observations
    expected = ppo.policy.predict_values(th.as_tensor(np.array(obs))).detach().numpy().reshape(5, 5)
    expected[2, 2] = np.nan
    np.testing.assert_allclose(pmap.values, expected, rtol=1e-6)
    dqn = DQN("MlpPolicy", env, seed=0, buffer_size=10, learning_starts=0)
    pmap = plotting.policy_map(dqn, env)
    q = dqn.policy.q_net(th.as_tensor(np.array(obs))).detach().numpy()
    np.testing.assert_allclose(np.delete(pmap.values.ravel(), 12), np.delete(q.max(axis=1), 12), rtol=1e-6)
    assert pmap.value_label == "max over actions of Q(p, a)"
    assert np.array_equal(np.delete(pmap.actions.ravel(), 12), np.delete(q.argmax(axis=1), 12))


def test_not_a_grid_env():
    env = gym.make("CartPole-v1")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64)
    assert not plotting.is_grid_env(model.get_env())
    with pytest.raises(ValueError, match=r"grid env.*CartPoleEnv"):
        plotting.policy_map(model, env)


def test_tensorboard_image_is_the_picture(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0, tensorboard_log=str(tmp_path))
    model.learn(600, log_interval=5)
    accumulator = EventAccumulator(next(tmp_path.iterdir()).as_posix(), size_guidance={"images": 0})
    accumulator.Reload()
    image = accumulator.Images("train/value_and_policy")[0]
    expected = plotting.policy_map_image(model, model.get_env())
    assert (image.height, image.width) == expected.shape[:2]
    assert plotting.throttled_policy_map_image(model, model.get_env()) is None  # just drawn: throttled


# ---------------------------------------------------------------------------------------------- learning curves
def test_learning_curves(tmp_path):
    steps = np.arange(1000, 6001, 1000)
    runs = {
        "foster_ac": [(steps, np.zeros(6), np.ones(6)) for _ in range(3)],  # perfect from the start
        "ppo": [(steps, np.linspace(50, 5, 6) * (1 + 0.1 * i), np.linspace(0, 0.9, 6)) for i in range(4)],
        "a2c": [(np.arange(1000, 8001, 1000), np.full(8, 30.0 + i), np.zeros(8)) for i in range(2)]
        + [(steps[:4], np.full(4, 31.0), np.zeros(4))],  # one run ends early
    }
    path = tmp_path / "curves.png"
    figure = plotting.plot_learning_curves(runs, learning_curve_bands(runs, reps=100), path, "test", budget=6000)
    assert path.stat().st_size > 0
    error_ax, success_ax = figure.axes
    assert error_ax.get_yscale() == "symlog" and error_ax.get_ylim()[0] < 0 < error_ax.get_ylim()[1]
    assert "linear below 0.01" in error_ax.get_ylabel()
    assert success_ax.get_ylim()[0] < 0 and success_ax.get_ylim()[1] > 1 and "success rate" in success_ax.get_ylabel()
    legend = [t.get_text() for t in figure.legends[0].get_texts()]
    assert legend[:3] == [f"{name} (IQM of {len(r)} runs, 95% CI)" for name, r in runs.items()]
    lines = {line.get_label(): line for line in error_ax.lines}
    assert lines[legend[0]].get_ydata().tolist() == [0.0] * 6
    assert lines[legend[2]].get_xdata()[-1] == 4000  # the IQM stops where the shortest a2c run stops
    thin_ends = sorted(line.get_xdata()[-1] for line in error_ax.lines if line.get_gid() == "run")
    assert thin_ends == sorted([6000] * 7 + [8000] * 2 + [4000])  # each run ends at its own last step
    from sb3_mac.experiments.statistics import iqm_curve_ci

    point, ci = iqm_curve_ci({"ppo": np.array([r[1] for r in runs["ppo"]])}, reps=100)["ppo"]
    np.testing.assert_allclose(lines[legend[1]].get_ydata(), point)
    assert np.all(ci[0] <= point + 1e-12) and np.all(point <= ci[1] + 1e-12)


def test_iqm_is_rliables():
    from rliable import metrics

    scores = np.random.default_rng(0).random((7, 1, 5))
    expected = [metrics.aggregate_iqm(scores[..., t]) for t in range(5)]
    from sb3_mac.experiments.statistics import iqm_per_point

    np.testing.assert_allclose(iqm_per_point(scores), expected)


@pytest.mark.parametrize(
    ("curves", "message"),
    [
        ({}, "at least one learner"),
        ({"ppo": []}, "'ppo' has no runs"),
        ({"ppo": [([1, 2], [0.0], [1.0, 1.0])]}, "ppo run 0: .* one entry per evaluation"),
        ({"ppo": [([2, 1], [0.0, 0.0], [1.0, 1.0])]}, "increasing"),
        ({"ppo": [([1, 2], [0.0, -1.0], [1.0, 1.0])]}, ">= 0"),
        ({"ppo": [([1, 2], [0.0, 0.0], [1.0, 2.0])]}, r"\[0, 1\]"),
    ],
)
def test_learning_curves_bad_input(curves, message):
    with pytest.raises(ValueError, match=message):
        learning_curve_bands(curves, reps=10)
    with pytest.raises(ValueError, match=message):
        plotting.plot_learning_curves(curves, {name: () for name in curves}, None, "bad")


def test_plotting_draws_the_bands_it_is_given_and_imports_no_experiments():
    """Plotting takes plain data: the bands are drawn as given, and importing it loads nothing of the experiments."""
    steps = np.array([1.0, 2.0, 3.0])
    band = plotting.Band(steps, np.array([0.5, 0.2, 0.1]), np.array([0.4, 0.1, 0.0]), np.array([0.6, 0.3, 0.2]))
    runs = {"a": [(steps, [0.5, 0.2, 0.1], [0.0, 0.5, 1.0])]}
    figure = plotting.plot_learning_curves(runs, {"a": (band, band)}, None, "given")
    (iqm,) = [line for line in figure.axes[0].lines if line.get_label().startswith("a (IQM")]
    np.testing.assert_array_equal(iqm.get_ydata(), band.value)
    profile = plotting.plot_performance_profiles({"a": band}, {"a": (1, 2)}, None, "given")
    assert [t.get_text() for t in profile.axes[0].get_legend().get_texts()] == ["a (1/2 solved)"]
    with pytest.raises(ValueError, match="a band per learner"):
        plotting.plot_learning_curves(runs, {}, None, "no bands")
    code = "import sys, sb3_mac.plotting; print(any(m.startswith('sb3_mac.experiments') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "False"


# ---------------------------------------------------------------------------------------------- the command
@pytest.mark.slow
@pytest.mark.integration
def test_value_map_command_on_a_trained_run(tmp_path, monkeypatch, capsys):
    """The command on a run of ``python -m sb3_mac.train`` (a subprocess); the command itself in-process (fast)."""
    from PIL import Image

    from sb3_mac.zoo.plots import main

    train = [sys.executable, "-m", "sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0", "-n", "2000"]
    train += ["--env-kwargs", "grid:(5,5)", "--eval-freq", "-1", "-f", "logs", "--seed", "0"]
    subprocess.run(train, check=True, capture_output=True, cwd=tmp_path, timeout=300)  # the test: 24 s under load
    monkeypatch.chdir(tmp_path)
    main(["value_map", "-f", "logs", "--algo", "foster_ac", "--env", "CameraGrid-v0"])  # returns: exit status 0
    run = tmp_path / "logs/foster_ac/CameraGrid-v0_1"
    assert f"Saved {run.relative_to(tmp_path)}/value_map.png" in capsys.readouterr().out
    model = FosterAC.load(run / "CameraGrid-v0.zip")
    figure = plotting.draw_policy_map(plotting.policy_map(model, gym.make("CameraGrid-v0", grid=(5, 5))))
    expected = io.BytesIO()  # the same maps saved as the command saves them (bbox_inches="tight")
    figure.savefig(expected, format="png", dpi=plotting.DPI, bbox_inches="tight", pad_inches=plotting.SAVE_PAD_INCHES)
    with Image.open(run / "value_map.png") as picture, Image.open(expected) as drawn:
        # drawn on the run's 5x5 grid, not the default 20x20: the same width (the command adds a title above)
        assert picture.size[0] == drawn.size[0] and drawn.size[1] <= picture.size[1] <= 1.25 * drawn.size[1]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--algo", "nope", "--env", "CameraGrid-v0"], "--algo 'nope' is not a zoo algorithm"),
        (["--algo", "ppo", "--env", "CartPole-v1"], "'CartPole-v1' is not a grid env of ours"),
        (["--algo", "ppo", "--env", "CameraGrid-v0"], "no run of ppo on CameraGrid-v0"),
    ],
)
def test_value_map_command_errors(tmp_path, capsys, arguments, message):
    from sb3_mac.zoo.plots import main

    with pytest.raises(SystemExit) as exit_info:
        main(["value_map", "-f", str(tmp_path), *arguments])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def _zoo_run(folder, model, env_kwargs, algo="foster_ac", env_id="CameraGrid-v0"):
    """A zoo run folder as ``python -m sb3_mac.train`` lays it out: the model and its config.yml."""
    import yaml

    run = folder / algo / f"{env_id}_1"
    (run / env_id).mkdir(parents=True)
    model.save(run / f"{env_id}.zip")
    (run / env_id / "config.yml").write_text(yaml.safe_dump({"env_kwargs": env_kwargs}))
    return run


@pytest.mark.parametrize("algo", ["foster_ac", "ppo"])
def test_value_map_refuses_a_grid_other_than_the_runs_own(tmp_path, capsys, algo):
    """``--env-kwargs grid:(9,9)`` on a 5x5 run: refused, naming both (the run's grid from the model's own
    record, FosterAC's ``env_grid``, or else from the run's saved config); the run's own grid is drawn."""
    from sb3_mac.zoo.plots import main

    env = gym.make("CameraGrid-v0", grid=(5, 5))
    model = random_unit((5, 5)) if algo == "foster_ac" else PPO("MlpPolicy", env, n_steps=64, seed=0)
    run = _zoo_run(tmp_path, model, {"grid": [5, 5]}, algo)
    base = ["value_map", "-f", str(tmp_path), "--algo", algo, "--env", "CameraGrid-v0"]
    with pytest.raises(SystemExit) as exit_info:
        main([*base, "--env-kwargs", "grid:(9,9)", "-o", str(tmp_path / "nine.png")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "--env-kwargs grid (9, 9) is not the run's own grid 5x5" in err and str(run) in err
    assert not (tmp_path / "nine.png").exists()
    main([*base, "--env-kwargs", "grid:(5,5)", "-o", str(tmp_path / "five.png")])  # the run's own: drawn
    assert (tmp_path / "five.png").exists()


def test_value_map_refuses_a_run_whose_model_and_config_disagree(tmp_path, capsys):
    from sb3_mac.zoo.plots import main

    run = _zoo_run(tmp_path, random_unit((5, 5)), {"grid": [9, 9]})  # a 5x5 model filed in a 9x9 run
    with pytest.raises(SystemExit) as exit_info:
        main(["value_map", "-f", str(tmp_path), "--algo", "foster_ac", "--env", "CameraGrid-v0"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "was built for grid 5x5 (its env_grid), but the run's config.yml says 9x9" in err and str(run) in err
