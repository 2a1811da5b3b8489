"""Plug sb3-mac into the RL Baselines3 Zoo (``rl_zoo3``).

The zoo's ``train``, ``enjoy`` and ``exp_manager`` modules all look algorithms up in
one dict, ``rl_zoo3.utils.ALGOS`` (each does ``from rl_zoo3.utils import ALGOS``), and
the optimizer looks samplers up in ``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER``.
:func:`register` adds FosterAC to both, the way the zoo's docs do it for SBX::

    rl_zoo3.ALGOS["foster_ac"] = FosterAC
    rl_zoo3.train.ALGOS = rl_zoo3.ALGOS
    rl_zoo3.exp_manager.ALGOS = rl_zoo3.ALGOS

and importing this module imports ``mac_envs``, so ``CameraGrid-v0`` and
``NavigationGrid-v0`` are in Gymnasium's registry when the zoo checks ``--env``.

Our default hyperparameter files live in ``zoo_configs/<algo>.yml``;
:func:`zoo_config_dir` finds them (see its docstring for the search order).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import mac_envs  # noqa: F401  (registers CameraGrid-v0 and NavigationGrid-v0)
from mac_envs.contract import ENV_IDS

#: The zoo name of :class:`sb3_mac.foster_ac.FosterAC`.
ALGO_NAME = "foster_ac"
#: The env ids this project registers; only for these is ``zoo_configs/<algo>.yml`` the default config.
OUR_ENV_IDS = tuple(ENV_IDS.values())
#: Environment variable that points at another folder of ``<algo>.yml`` files.
CONFIG_DIR_VARIABLE = "SB3_MAC_ZOO_CONFIGS"


def register() -> None:
    """Add FosterAC to the zoo's ``ALGOS`` and its Optuna sampler to ``HYPERPARAMS_SAMPLER``.

    Idempotent. Afterwards ``rl_zoo3.ALGOS``, ``rl_zoo3.train.ALGOS``,
    ``rl_zoo3.exp_manager.ALGOS`` (and ``rl_zoo3.enjoy.ALGOS`` once that is imported)
    are one and the same dict, holding ``"foster_ac"``.
    """
    import rl_zoo3
    import rl_zoo3.exp_manager
    import rl_zoo3.hyperparams_opt
    import rl_zoo3.train
    import rl_zoo3.utils

    from sb3_mac.foster_ac import FosterAC
    from sb3_mac.zoo.hyperparams_opt import convert_foster_ac_params, sample_foster_ac_params

    algos = rl_zoo3.utils.ALGOS
    algos[ALGO_NAME] = FosterAC
    # Point every loaded zoo module that holds an ALGOS name at the shared dict (SBX's recipe;
    # they are the same object already, this keeps it so if a module was given a copy).
    for name, module in list(sys.modules.items()):
        if (name == "rl_zoo3" or name.startswith("rl_zoo3.")) and isinstance(getattr(module, "ALGOS", None), dict):
            module.ALGOS = algos
    # exp_manager imported these two dicts by name: mutate them in place, never rebind.
    rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER[ALGO_NAME] = sample_foster_ac_params
    rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER[ALGO_NAME] = convert_foster_ac_params
    assert rl_zoo3.exp_manager.HYPERPARAMS_SAMPLER is rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER
    assert rl_zoo3.exp_manager.HYPERPARAMS_CONVERTER is rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER


def zoo_config_dir() -> Path | None:
    """The folder holding our ``<algo>.yml`` files, or None if none is found.

    Searched in this order:

    1. ``$SB3_MAC_ZOO_CONFIGS``, if set (and nothing else then: None if it is not a folder);
    2. ``sb3_mac/zoo_configs/`` inside the installed package (a wheel built with the
       package-data lines given in ``docs/tuning.md``);
    3. ``zoo_configs/`` next to the ``sb3_mac`` package folder, i.e. the repository root
       (a source checkout or an editable install, ``pip install -e .``).
    """
    override = os.environ.get(CONFIG_DIR_VARIABLE)
    if override:
        return Path(override) if Path(override).is_dir() else None
    try:
        packaged = resources.files("sb3_mac") / "zoo_configs"
        if packaged.is_dir():
            return Path(str(packaged))
    except (ModuleNotFoundError, TypeError):  # pragma: no cover - exotic loaders
        pass
    checkout = Path(__file__).resolve().parents[2] / "zoo_configs"
    if checkout.is_dir():
        return checkout
    return None


def default_config(algo: str) -> Path | None:
    """Our ``<algo>.yml`` for the zoo, or None if we ship none for ``algo``."""
    folder = zoo_config_dir()
    if folder is None:
        return None
    path = folder / f"{algo}.yml"
    return path if path.is_file() else None


@contextmanager
def zoo_argv(argv: Sequence[str] | None) -> Iterator[None]:
    """Within the block, ``sys.argv`` is ``[program, *argv]`` (the zoo's scripts read only ``sys.argv``).

    :param argv: the arguments without the program name; None leaves ``sys.argv`` as it is.
    """
    saved = sys.argv
    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    try:
        yield
    finally:
        sys.argv = saved


def run_as_cli(
    main: Callable[[Sequence[str] | None], None],
    prog: str,
    errors: type[Exception] | tuple[type[Exception], ...],
    argv: Sequence[str] | None = None,
) -> None:
    """Run ``main(argv)``; an error of type ``errors`` is one ``<prog>: error: ...`` line and exit status 2.

    The way argparse reports a usage error, instead of a traceback.
    """
    try:
        main(argv)
    except errors as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        raise SystemExit(2) from None
