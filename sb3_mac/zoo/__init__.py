"""Plug sb3-mac into the RL Baselines3 Zoo (``rl_zoo3``).

The zoo's ``train``, ``enjoy`` and ``exp_manager`` modules all look algorithms up in
one dict, ``rl_zoo3.utils.ALGOS`` (each does ``from rl_zoo3.utils import ALGOS``), and
the optimizer looks samplers up in ``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER``.
:func:`register` adds our algorithms (:data:`ZOO_ALGORITHMS`: FosterAC and the tabular baselines) to both,
the way the zoo's docs do it for SBX::

    rl_zoo3.ALGOS["foster_ac"] = FosterAC
    rl_zoo3.train.ALGOS = rl_zoo3.ALGOS
    rl_zoo3.exp_manager.ALGOS = rl_zoo3.ALGOS

It imports them by module name (``importlib``), not with ``import`` statements: the code key of a training run
(:mod:`sb3_mac.experiments.code_key`) hashes the import closure of the zoo manager that trains it, and that
closure must hold no learner, so that each run's key holds its own learner's module
(:func:`algorithm_module`) and editing one learner retrains its runs only.

and importing this module imports ``mac_envs``, so ``CameraGrid-v0`` and
``NavigationGrid-v0`` are in Gymnasium's registry when the zoo checks ``--env``.

Our default hyperparameter files live in ``zoo_configs/<algo>.yml``;
:func:`zoo_config_dir` finds them (see its docstring for the search order).
"""

from __future__ import annotations

import importlib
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
#: Our algorithms, zoo name -> ``"<module>:<class>"``, the module being the one that defines the class (the
#: learner's part of its runs' code key). :func:`register` imports them by name. Adding a learner of our own is
#: one entry here (and, for tuning, one in :data:`SAMPLERS`); this module is in every run's key, so adding one
#: moves every run's key once.
ZOO_ALGORITHMS: dict[str, str] = {
    ALGO_NAME: "sb3_mac.foster_ac.foster_ac:FosterAC",
    "q_learning": "sb3_mac.tabular.q_learning:QLearning",
    "q_lambda": "sb3_mac.tabular.q_lambda:QLambda",
    "dyna_q": "sb3_mac.tabular.dyna_q:DynaQ",
    "rmax": "sb3_mac.tabular.rmax:RMax",
}
#: The module of our Optuna samplers, imported by name too (a sampler is no part of a run).
SAMPLERS_MODULE = "sb3_mac.zoo.hyperparams_opt"
#: Our algorithms' samplers in :data:`SAMPLERS_MODULE`, zoo name -> ``(sampler, converter)``: the zoo's
#: ``HYPERPARAMS_SAMPLER`` and ``HYPERPARAMS_CONVERTER`` entries.
SAMPLERS: dict[str, tuple[str, str]] = {
    ALGO_NAME: ("sample_foster_ac_params", "convert_foster_ac_params"),
    "q_learning": ("sample_q_learning_params", "convert_tabular_params"),
    "q_lambda": ("sample_q_lambda_params", "convert_tabular_params"),
    "dyna_q": ("sample_dyna_q_params", "convert_tabular_params"),
    "rmax": ("sample_rmax_params", "convert_tabular_params"),
}
#: The env ids this project registers; only for these is ``zoo_configs/<algo>.yml`` the default config.
OUR_ENV_IDS = tuple(ENV_IDS.values())
#: Environment variable that points at another folder of ``<algo>.yml`` files.
CONFIG_DIR_VARIABLE = "SB3_MAC_ZOO_CONFIGS"


def algorithm_module(algo: str) -> str | None:
    """The module that defines our zoo algorithm ``algo`` (:data:`ZOO_ALGORITHMS`), e.g.
    ``"sb3_mac.tabular.rmax"``; None for any other name (the zoo's own algorithms, SB3's, have no module of ours).

    :param algo: a zoo algorithm name.
    """
    entry = ZOO_ALGORITHMS.get(algo)
    return None if entry is None else entry.partition(":")[0]


def load_algorithm(algo: str) -> type:
    """The class of our zoo algorithm ``algo``, imported by its module name (:data:`ZOO_ALGORITHMS`).

    :param algo: one of :data:`ZOO_ALGORITHMS`.
    :raises ValueError: for another name, or an entry whose class is not defined in the module it names (the
        module its runs' code key holds).
    """
    if algo not in ZOO_ALGORITHMS:
        raise ValueError(f"algo must be one of sb3-mac's zoo algorithms {sorted(ZOO_ALGORITHMS)}, got {algo!r}")
    module, _, name = ZOO_ALGORITHMS[algo].partition(":")
    cls = getattr(importlib.import_module(module), name)
    if cls.__module__ != module:
        raise ValueError(
            f"ZOO_ALGORITHMS[{algo!r}] must name the module that defines {name}, {cls.__module__!r}, got {module!r}"
        )
    return cls


def register() -> None:
    """Add our algorithms (:data:`ZOO_ALGORITHMS`: FosterAC, ``q_learning``, ``q_lambda``, ``dyna_q``, ``rmax``)
    to the zoo's ``ALGOS``, and their Optuna samplers (:data:`SAMPLERS`) to ``HYPERPARAMS_SAMPLER`` and
    ``HYPERPARAMS_CONVERTER``.

    Idempotent. Afterwards ``rl_zoo3.ALGOS``, ``rl_zoo3.train.ALGOS``,
    ``rl_zoo3.exp_manager.ALGOS`` (and ``rl_zoo3.enjoy.ALGOS`` once that is imported)
    are one and the same dict, holding ``"foster_ac"`` and the tabular baselines.
    """
    import rl_zoo3
    import rl_zoo3.exp_manager
    import rl_zoo3.hyperparams_opt
    import rl_zoo3.train
    import rl_zoo3.utils

    algos = rl_zoo3.utils.ALGOS
    for algo in ZOO_ALGORITHMS:  # by name: see the module docstring
        algos[algo] = load_algorithm(algo)
    # Point every loaded zoo module that holds an ALGOS name at the shared dict (SBX's recipe;
    # they are the same object already, this keeps it so if a module was given a copy).
    for name, module in list(sys.modules.items()):
        if (name == "rl_zoo3" or name.startswith("rl_zoo3.")) and isinstance(getattr(module, "ALGOS", None), dict):
            module.ALGOS = algos
    # exp_manager imported these two dicts by name: mutate them in place, never rebind.
    samplers = importlib.import_module(SAMPLERS_MODULE)
    for algo, (sampler, converter) in SAMPLERS.items():
        rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER[algo] = getattr(samplers, sampler)
        rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER[algo] = getattr(samplers, converter)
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
