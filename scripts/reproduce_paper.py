"""Reproduce Muse & Wermter (2009) end to end: a command line over
:func:`sb3_mac.experiments.reproduce_paper.main` (see there, or ``--help``, for what it trains and writes).

    python scripts/reproduce_paper.py                  # the full reproduction (writes docs/RESULTS.md, figures)
    python scripts/reproduce_paper.py --update-readme  # the same, and the README's results table
    python scripts/reproduce_paper.py --quick          # a reduced set (seconds; writes into --log-folder)
    python scripts/reproduce_paper.py --readme-only    # only the README's results table, from the committed docs

Run it from the repository's root: its default folders (``results/reproduction``, ``docs``) and the README it
updates (with ``--update-readme`` or ``--readme-only`` only) are relative to the current directory.
"""

from __future__ import annotations

import sys

from sb3_mac.experiments.reproduce_paper import main

if __name__ == "__main__":
    sys.exit(main())
