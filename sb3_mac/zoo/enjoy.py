"""``python -m sb3_mac.enjoy``: the RL Baselines3 Zoo's own ``enjoy``, with FosterAC and our envs.

Every zoo flag works (``--load-best``, ``--load-checkpoint N``, ``--load-last-checkpoint``,
``--exp-id``, ``--no-render``, ``--stochastic``, ...); the run's ``config.yml`` and
``args.yml`` supply the env_kwargs it was trained with, and ``--env-kwargs`` overrides them.
Example::

    python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0 -f logs
    python -m sb3_mac.enjoy --algo foster_ac --env CameraGrid-v0 -f logs -n 500 --no-render

One check is added: a model with a place-cell grid (FosterAC's ``policy_kwargs["grid"]``, or
a place-cell features extractor's ``grid``) is replayed only on an env whose ``grid`` is the
same. The zoo's ``enjoy`` loads the model without the env, so nothing else would notice a
9x7 model replayed on a 20x20 grid. The check reads the grid from the saved zip (SB3's
``load_from_zip_file``) and from the env the zoo built (with ``env_kwargs`` merged exactly as
the zoo merges them), before the model is loaded or the env stepped. Models without a place-cell
grid (e.g. PPO's ``MlpPolicy``) and envs without a ``grid`` attribute are not checked.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from sb3_mac.zoo import register, run_as_cli, zoo_argv

# Stand-ins for the pickled schedules, so reading a zip's data never needs their code (as the zoo's enjoy does).
_CUSTOM_OBJECTS = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}


class GridMismatchError(ValueError):
    """A model's place-cell grid differs from the grid of the env it is asked to run on."""


def saved_env_grid(model_path: str) -> tuple[int, ...] | None:
    """The grid of the env a saved FosterAC model was built for (its ``env_grid``), or None if it has none.

    :param model_path: an SB3 ``.zip``.
    """
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(model_path, custom_objects=_CUSTOM_OBJECTS, device="cpu")
    grid = (data or {}).get("env_grid")
    return None if grid is None else tuple(int(g) for g in grid)


def check_grids(model_path: str, env: Any, env_id: str, env_kwargs: dict[str, Any] | None) -> None:
    """Raise :class:`GridMismatchError` if the model was built for another grid than the env's ``grid``.

    The rule is FosterAC's own (:func:`sb3_mac.foster_ac.foster_ac.env_grid_mismatch`), applied before the
    model is loaded, because the zoo's enjoy loads it without the env.

    :param model_path: the saved model.
    :param env: the (vectorized) env it will run on.
    :param env_id: for the message.
    :param env_kwargs: for the message.
    """
    from sb3_mac.foster_ac.foster_ac import env_grid_mismatch

    reason = env_grid_mismatch(saved_env_grid(model_path), env)
    if reason is not None:
        raise GridMismatchError(f"the model {model_path} {reason} (--env {env_id} with env_kwargs {env_kwargs or {}})")


@contextmanager
def zoo_enjoy_hooks(argv: Sequence[str] | None = None) -> Iterator[None]:
    """Within the block, the zoo's ``enjoy()`` reads ``argv`` and checks the grids (:func:`check_grids`).

    ``rl_zoo3.enjoy.enjoy`` takes no arguments: it parses ``sys.argv``, finds the model with
    ``get_model_path`` and builds the env with ``create_test_env``, by those module-level names.
    All three are set here (the two functions wrapped, not replaced) and restored on exit.

    :param argv: the arguments (without the program name); None keeps ``sys.argv``.
    """
    import rl_zoo3.enjoy

    real_get_model_path: Callable = rl_zoo3.enjoy.get_model_path
    real_create_test_env: Callable = rl_zoo3.enjoy.create_test_env
    chosen: dict[str, str] = {}

    def get_model_path(*args: Any, **kwargs: Any) -> tuple[str, str, str]:
        result = real_get_model_path(*args, **kwargs)
        chosen["model_path"] = result[1]
        return result

    def create_test_env(*args: Any, **kwargs: Any):
        env = real_create_test_env(*args, **kwargs)
        if "model_path" in chosen:
            arguments = inspect.signature(real_create_test_env).bind(*args, **kwargs).arguments
            try:
                check_grids(chosen["model_path"], env, arguments["env_id"], arguments.get("env_kwargs"))
            except GridMismatchError:
                env.close()
                raise
        return env

    rl_zoo3.enjoy.get_model_path, rl_zoo3.enjoy.create_test_env = get_model_path, create_test_env
    try:
        with zoo_argv(argv):
            yield
    finally:
        rl_zoo3.enjoy.get_model_path, rl_zoo3.enjoy.create_test_env = real_get_model_path, real_create_test_env


def main(argv: Sequence[str] | None = None) -> None:
    """Run the zoo's ``enjoy`` with FosterAC registered and the grid check.

    :param argv: the command-line arguments (default ``sys.argv[1:]``).
    :raises GridMismatchError: the model's place-cell grid is not the env's grid.
    """
    register()
    import rl_zoo3
    import rl_zoo3.enjoy

    rl_zoo3.enjoy.ALGOS = rl_zoo3.ALGOS  # the same dict already; SBX's recipe keeps it explicit
    with zoo_enjoy_hooks(argv):
        rl_zoo3.enjoy.enjoy()


def cli(argv: Sequence[str] | None = None) -> None:
    """:func:`main` for the command line: a :class:`GridMismatchError` is one error line and exit status 2."""
    run_as_cli(main, "sb3_mac.enjoy", GridMismatchError, argv)


if __name__ == "__main__":
    cli()
