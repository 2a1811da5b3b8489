"""``python -m sb3_mac.plots SCRIPT [zoo args] [--save-figures DIR]``: the zoo's plotting scripts.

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

import re
import sys
from collections.abc import Sequence
from pathlib import Path

SCRIPTS = ("plot_train", "all_plots", "plot_from_file")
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
    from matplotlib import pyplot as plt

    def save_all(*_args, **_kwargs) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        for number in plt.get_fignums():
            figure = plt.figure(number)
            name = re.sub(r"[^A-Za-z0-9_.-]+", "_", figure.get_label() or f"figure{number}").strip("_")
            path = folder / f"{script}-{name}.png"
            figure.savefig(path, dpi=100)
            print(f"Saved {path}")
        plt.close("all")  # as after a blocking show(): the next script starts with no figure

    return save_all


def main(argv: Sequence[str] | None = None) -> None:
    """Run one of the zoo's plotting scripts, optionally saving its figures."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    if not arguments or arguments[0] not in SCRIPTS:
        raise SystemExit(f"usage: python -m sb3_mac.plots {{{','.join(SCRIPTS)}}} [zoo arguments] [{SAVE_OPTION} DIR]")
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
