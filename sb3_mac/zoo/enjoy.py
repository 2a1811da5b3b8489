"""``python -m sb3_mac.enjoy``: the RL Baselines3 Zoo's own ``enjoy``, with FosterAC and our envs.

Every zoo flag works (``--load-best``, ``--load-checkpoint N``, ``--load-last-checkpoint``,
``--exp-id``, ``--no-render``, ``--stochastic``, ...); the run's ``config.yml`` and
``args.yml`` supply the env_kwargs it was trained with. Example::

    python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0 -f logs
    python -m sb3_mac.enjoy --algo foster_ac --env CameraGrid-v0 -f logs -n 500 --no-render
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from sb3_mac.zoo import register


def main(argv: Sequence[str] | None = None) -> None:
    """Run the zoo's ``enjoy`` with FosterAC registered."""
    register()
    import rl_zoo3
    import rl_zoo3.enjoy

    rl_zoo3.enjoy.ALGOS = rl_zoo3.ALGOS  # the same dict already; SBX's recipe keeps it explicit
    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    rl_zoo3.enjoy.enjoy()


if __name__ == "__main__":
    main()
