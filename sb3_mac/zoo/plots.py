"""``python -m sb3_mac.plots COMMAND ...``: the zoo's plotting scripts, and the value map of a saved unit.

``python -m sb3_mac.plots value_map -f logs --algo foster_ac --env CameraGrid-v0`` draws the
value and policy maps (:func:`sb3_mac.plotting.draw_policy_map`) of the latest run of
``foster_ac`` on ``CameraGrid-v0`` under ``logs/`` (``--exp-id N`` for run ``N``,
``--load-best`` for its ``best_model.zip``, ``-o FILE`` for where the PNG goes; see
``python -m sb3_mac.plots value_map -h``). It finds the run as the zoo's ``enjoy`` does
(``rl_zoo3.utils.get_model_path``) and rebuilds the env with the ``env_kwargs`` the run was
trained with, so it works for any zoo algorithm (PPO, A2C, DQN, ...) on our grid envs.

``SCRIPT`` is one of the zoo's ``plot_train``, ``all_plots`` or ``plot_from_file``, and
every argument after it is the zoo's own (see ``python -m sb3_mac.plots plot_train -h``).
They read the zoo log layout that ``python -m sb3_mac.train`` writes (``*.monitor.csv``
for ``plot_train``, ``evaluations.npz`` for ``all_plots``), so the zoo's
``python -m rl_zoo3.cli plot_train ...`` works on our logs just as well.

The one addition is ``--save-figures DIR``: the zoo's scripts end in ``plt.show()``,
which shows nothing on a machine without a display; with this option every open
figure is written to ``DIR/<script>-<figure name>.png`` instead. Examples::

    python -m sb3_mac.plots plot_train -a foster_ac -e CameraGrid-v0 -f logs -w 100 --save-figures plots
    python -m sb3_mac.plots all_plots -a foster_ac ppo -e CameraGrid-v0 -f logs --no-million --save-figures plots
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

SCRIPTS = ("plot_train", "all_plots", "plot_from_file")
VALUE_MAP = "value_map"
SAVE_OPTION = "--save-figures"


def _pop_save_dir(argv: list[str]) -> str | None:
    """Remove ``--save-figures DIR`` (or ``--save-figures=DIR``) from ``argv`` and return DIR."""
    for i, token in enumerate(argv):
        if token == SAVE_OPTION:
            if i + 1 >= len(argv):
                raise SystemExit(f"sb3_mac.plots: error: {SAVE_OPTION} needs a folder")
            value = argv[i + 1]
            del argv[i : i + 2]
            return value
        if token.startswith(SAVE_OPTION + "="):
            del argv[i]
            return token.split("=", 1)[1]
    return None


def _figure_saver(script: str, folder: Path):
    """A ``plt.show`` that saves, then closes, the figures the script made: not those open before it started (an
    in-process caller's, which are neither saved nor closed)."""
    from matplotlib import pyplot as plt

    before = set(plt.get_fignums())

    def save_all(*_args, **_kwargs) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        for number in [n for n in plt.get_fignums() if n not in before]:
            figure = plt.figure(number)
            name = re.sub(r"[^A-Za-z0-9_.-]+", "_", figure.get_label() or f"figure{number}").strip("_")
            path = folder / f"{script}-{name}.png"
            figure.savefig(path, dpi=100, bbox_inches="tight")  # the shared style: nothing clipped
            print(f"Saved {path}")
            plt.close(figure)  # as after a blocking show(): the next script starts with none of its figures

    return save_all


def value_map_parser() -> argparse.ArgumentParser:
    """The arguments of ``python -m sb3_mac.plots value_map``, named as in the zoo's ``enjoy``."""
    from rl_zoo3.utils import StoreDict

    parser = argparse.ArgumentParser(
        prog="python -m sb3_mac.plots value_map",
        description="Draw the value and policy maps of a unit saved by python -m sb3_mac.train (the zoo's layout: "
        "<folder>/<algo>/<env>_<run>/<env>.zip) as a PNG.",
    )
    parser.add_argument("-f", "--folder", default="logs", help="the log folder (default: logs)")
    parser.add_argument("--algo", required=True, help="the zoo algorithm name, e.g. foster_ac, ppo, a2c, dqn")
    parser.add_argument("--env", required=True, help="the env id, CameraGrid-v0 or NavigationGrid-v0")
    parser.add_argument("--exp-id", type=int, default=0, help="the run number N of <env>_N (default 0: the latest)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--load-best", action="store_true", help="draw best_model.zip (saved by the zoo's evaluation)")
    which.add_argument("--load-checkpoint", type=int, help="draw the checkpoint rl_model_<N>_steps.zip")
    which.add_argument("--load-last-checkpoint", action="store_true", help="draw the latest checkpoint")
    parser.add_argument(
        "--env-kwargs",
        type=str,
        nargs="+",
        action=StoreDict,
        help="override the run's env kwargs (a grid other than the run's own is refused: a unit's maps are drawn "
        "on its own grid)",
    )
    parser.add_argument("-o", "--output", type=Path, help="the PNG to write (default: <run folder>/value_map.png)")
    return parser


def saved_env_kwargs(log_path: str, env_name: str) -> dict[str, Any]:
    """The env kwargs a zoo run was trained with, found as the zoo's ``enjoy`` finds them.

    ``<run>/<env>/config.yml``'s ``env_kwargs``, replaced by ``<run>/<env>/args.yml``'s
    ``env_kwargs`` (the ``--env-kwargs`` of ``train``) when those are set.
    """
    import yaml
    from rl_zoo3.utils import get_saved_hyperparams

    hyperparams, _ = get_saved_hyperparams(os.path.join(log_path, env_name))
    env_kwargs = dict(hyperparams.get("env_kwargs") or {})
    args_path = os.path.join(log_path, env_name, "args.yml")
    if os.path.isfile(args_path):
        with open(args_path) as file:
            loaded = yaml.load(file, Loader=yaml.UnsafeLoader)  # the zoo writes python tuples into it
        if loaded.get("env_kwargs") is not None:
            env_kwargs = dict(loaded["env_kwargs"])
    return env_kwargs


def model_grid(model: Any) -> tuple[tuple[int, ...], str] | None:
    """The grid a model records it was built for, and where: ``mac_grid`` (a MAC unit), FosterAC's ``env_grid``
    (the grid of its env, saved with it), or, for a model without that attribute, ``policy_kwargs["grid"]``;
    None for a model that keeps no grid (PPO, DQN, ...)."""
    candidates = [("mac_grid", getattr(model, "mac_grid", None))]
    if hasattr(model, "env_grid"):
        candidates.append(("its env_grid", model.env_grid))
    else:
        candidates.append(('its policy_kwargs["grid"]', (getattr(model, "policy_kwargs", None) or {}).get("grid")))
    for where, grid in candidates:
        if grid is not None:
            return tuple(int(v) for v in grid), where
    return None


def _grid_text(grid: Sequence[int]) -> str:
    return "x".join(str(int(v)) for v in grid)


def _check_run_grid(parser, args, model, model_path: str, log_path: str, env_name, drawn: tuple[int, ...]) -> None:
    """Refuse to draw a run's model on a grid other than the run's own (naming both): the grid its model records
    (:func:`model_grid`), else its saved env kwargs'; and a run whose model and saved config disagree."""
    import gymnasium as gym

    overrides = args.env_kwargs or {}
    saved_grid = drawn
    if "grid" in overrides:
        try:
            saved_grid = tuple(gym.make(args.env, **saved_env_kwargs(log_path, env_name)).unwrapped.grid)
        except (TypeError, ValueError):
            saved_grid = None
    recorded = model_grid(model)
    if recorded is not None and saved_grid is not None and recorded[0] != saved_grid:
        parser.error(
            f"{model_path} was built for grid {_grid_text(recorded[0])} ({recorded[1]}), but the run's config.yml "
            f"says {_grid_text(saved_grid)}: the run folder {log_path} holds another run's model"
        )
    own, where = recorded if recorded is not None else (saved_grid, "its saved env_kwargs")
    if own is not None and tuple(drawn) != tuple(own):
        asked = overrides.get("grid")
        asked_text = tuple(asked) if isinstance(asked, (list, tuple)) else asked
        parser.error(
            f"--env-kwargs grid {asked_text} is not the run's own grid {_grid_text(own)} ({where}, {log_path}); "
            "a unit's maps are drawn on the grid it was trained on: drop grid from --env-kwargs"
        )


def value_map(argv: Sequence[str]) -> Path:
    """``python -m sb3_mac.plots value_map ...``: draw a saved unit's value and policy maps; return the PNG's path.

    :raises SystemExit: with a message naming the bad value, for an unknown algorithm, a
        missing run or model, or an env that is not one of our grid envs.
    """
    parser = value_map_parser()
    args = parser.parse_args(list(argv))
    from sb3_mac.zoo import OUR_ENV_IDS, register

    register()
    import gymnasium as gym
    from huggingface_sb3 import EnvironmentName
    from rl_zoo3 import ALGOS
    from rl_zoo3.utils import get_latest_run_id, get_model_path
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from sb3_mac import plotting

    if args.algo not in ALGOS:
        parser.error(f"--algo {args.algo!r} is not a zoo algorithm; expected one of {', '.join(sorted(ALGOS))}")
    if args.env not in OUR_ENV_IDS:
        parser.error(f"--env {args.env!r} is not a grid env of ours; value maps need one of {', '.join(OUR_ENV_IDS)}")
    env_name = EnvironmentName(args.env)
    algo_folder = os.path.join(args.folder, args.algo)
    if args.exp_id == 0 and get_latest_run_id(algo_folder, env_name) == 0:
        parser.error(f"no run of {args.algo} on {args.env} in {algo_folder} (expected folders {args.env}_<N> there)")
    if args.exp_id < 0:
        parser.error(f"--exp-id must be a run number >= 1, or 0 for the latest run, got {args.exp_id}")
    try:
        name_prefix, model_path, log_path = get_model_path(
            args.exp_id, args.folder, args.algo, env_name, args.load_best,
            None if args.load_checkpoint is None else str(args.load_checkpoint), args.load_last_checkpoint,
        )  # fmt: skip
    except (AssertionError, ValueError) as error:
        hint = " (best_model.zip is saved only when training evaluates: --eval-freq > 0)" if args.load_best else ""
        parser.error(f"{error}{hint}")

    env_kwargs = saved_env_kwargs(log_path, env_name)
    env_kwargs.update(args.env_kwargs or {})
    try:
        env = gym.make(args.env, **env_kwargs)
    except (TypeError, ValueError) as error:
        parser.error(f"cannot make {args.env} with env kwargs {env_kwargs}: {error}")
    vec_normalize = os.path.join(log_path, env_name, "vecnormalize.pkl")
    drawn_on: Any = env
    if os.path.isfile(vec_normalize):  # the model saw normalised observations
        drawn_on = VecNormalize.load(vec_normalize, DummyVecEnv([lambda: env]))
        drawn_on.training = False
    # As the zoo's enjoy: schedules are not needed to predict, and may not unpickle.
    custom_objects = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    extra = {"buffer_size": 1} if args.algo in ("dqn", "qrdqn") else {}
    model = ALGOS[args.algo].load(model_path, device="cpu", custom_objects=custom_objects, **extra)
    if model.observation_space.shape != env.observation_space.shape:
        parser.error(
            f"{model_path} takes observations of shape {model.observation_space.shape}, but {args.env} with "
            f"{env_kwargs} gives {env.observation_space.shape}"
        )
    _check_run_grid(parser, args, model, model_path, log_path, env_name, tuple(env.unwrapped.grid))
    nx, ny = env.unwrapped.grid
    run = os.path.basename(log_path)
    kind = name_prefix.split(f"-{args.algo}-")[0]  # final-model, best-model, checkpoint-<N>
    title = f"{args.algo} on {args.env} {nx}x{ny} ({run}, {kind.replace('-', ' ')}, {model.num_timesteps:,} env steps)"
    try:
        figure = plotting.draw_policy_map(plotting.policy_map(model, drawn_on), title)
    except ValueError as error:
        parser.error(str(error))
    default_name = "value_map.png" if kind == "final-model" else f"value_map-{kind}.png"
    path = plotting.save_figure(figure, args.output or Path(log_path) / default_name)
    print(f"Saved {path}")
    return path


def main(argv: Sequence[str] | None = None) -> None:
    """Run one of the zoo's plotting scripts, optionally saving its figures, or ``value_map``."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    if arguments and arguments[0] == VALUE_MAP:
        value_map(arguments[1:])
        return
    if not arguments or arguments[0] not in SCRIPTS:
        raise SystemExit(
            f"usage: python -m sb3_mac.plots {{{','.join((*SCRIPTS, VALUE_MAP))}}} [arguments]\n"
            f"  {VALUE_MAP}: python -m sb3_mac.plots {VALUE_MAP} -f logs --algo foster_ac --env CameraGrid-v0\n"
            f"  the zoo's scripts: python -m sb3_mac.plots plot_train [zoo arguments] [{SAVE_OPTION} DIR]"
        )
    script = arguments.pop(0)
    save_dir = _pop_save_dir(arguments)
    if save_dir is not None:
        import matplotlib

        matplotlib.use("Agg")
    import rl_zoo3.plots
    from matplotlib import pyplot as plt

    if save_dir is not None:
        plt.show = _figure_saver(script, Path(save_dir))
    sys.argv = [script, *arguments]
    getattr(rl_zoo3.plots, script)()


if __name__ == "__main__":
    main()
