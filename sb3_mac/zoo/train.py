"""``python -m sb3_mac.train``: the RL Baselines3 Zoo's own ``train``, with FosterAC and our envs.

Every zoo flag works as documented by the zoo (``python -m sb3_mac.train -h``): the zoo's
own ``rl_zoo3.train.train`` parses the command line, and the logs have the zoo's layout
(``<log-folder>/<algo>/<env>_<run>/``). What this module adds goes through one public
extension point of the zoo, a subclass of its :class:`~rl_zoo3.exp_manager.ExperimentManager`:
:class:`~sb3_mac.zoo.manager.MacExperimentManager`, the same manager the experiment runner
trains with (its default configs, checks, batched ``GridVecEnv`` and run folders are described
in :mod:`sb3_mac.zoo.manager`). :func:`sb3_mac.zoo.register` puts ``foster_ac`` into the zoo's
``ALGOS`` and its Optuna sampler into ``HYPERPARAMS_SAMPLER``, and imports ``mac_envs``.
A :class:`~sb3_mac.zoo.manager.ZooConfigError` is one ``sb3_mac.train: error: ...`` line and
exit status 2 on the command line, like an argparse error.

The zoo's ``train()`` reads its arguments from ``sys.argv`` and builds its manager from the name
``rl_zoo3.train.ExperimentManager``; :func:`zoo_train_hooks` sets both for the duration of the
call and restores them afterwards (the same module-attribute recipe the zoo documents for
``ALGOS``).

Example::

    python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0
    python -m sb3_mac.train --algo ppo --env NavigationGrid-v0 --env-kwargs "grid:(9,7)" -tb tb
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from sb3_mac.zoo import register, run_as_cli, zoo_argv
from sb3_mac.zoo.manager import (  # noqa: F401 (re-exported: the names sb3_mac.zoo.train has always offered)
    ZOO_KEYS,
    ZOO_SUPPLIED,
    MacExperimentManager,
    ZooConfigError,
    accepted_keys,
    claim_run_folder,
    default_config_for,
    holds_nothing_of_value,
    prepare_optuna_storage,
    read_config_entry,
)


@contextmanager
def zoo_train_hooks(argv: Sequence[str] | None = None) -> Iterator[None]:
    """Within the block, the zoo's ``train()`` reads ``argv`` and builds a :class:`MacExperimentManager`.

    ``rl_zoo3.train.train`` takes no arguments: it parses ``sys.argv`` and constructs the manager
    by the module-level name ``rl_zoo3.train.ExperimentManager``. Both are set here and restored
    on exit, also when the block raises.

    :param argv: the arguments (without the program name); None keeps ``sys.argv``.
    """
    import rl_zoo3.train

    saved_manager = rl_zoo3.train.ExperimentManager
    rl_zoo3.train.ExperimentManager = MacExperimentManager
    try:
        with zoo_argv(argv):
            yield
    finally:
        rl_zoo3.train.ExperimentManager = saved_manager


def main(argv: Sequence[str] | None = None) -> None:
    """Run the zoo's ``train`` with FosterAC registered, our default configs and checks.

    :param argv: the command-line arguments (default ``sys.argv[1:]``).
    :raises ZooConfigError: the hyperparameters cannot be used (see the module docstring).
    """
    register()
    import rl_zoo3.train

    with zoo_train_hooks(argv):
        rl_zoo3.train.train()


def cli(argv: Sequence[str] | None = None) -> None:
    """:func:`main` for the command line: a :class:`ZooConfigError` is one error line and exit status 2."""
    run_as_cli(main, "sb3_mac.train", ZooConfigError, argv)


if __name__ == "__main__":
    cli()
