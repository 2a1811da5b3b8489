"""The paper's robot tests (Tables 5-14) on the simulated robots: a command line over
:func:`sb3_mac.experiments.robot_tests.main` (see there, or ``--help``, for what it runs and writes).

    python scripts/robot_tests.py                      # the default set (docs/robot_tests.md as published)
    python scripts/robot_tests.py --quick              # a smoke run (seconds)
    python scripts/robot_tests.py --time-limit 0       # start no trial: the documents from the recorded trials

Run it from the repository's root: its default folders (``results/robot_tests``, ``docs``) are relative to
the current directory.
"""

from __future__ import annotations

import sys

from sb3_mac.experiments.robot_tests import main

if __name__ == "__main__":
    sys.exit(main())
