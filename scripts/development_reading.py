"""Our controller beside itself with an addition switched off, on development starts (never the held-out set): a
command line over :func:`sb3_mac.experiments.development_reading.main` (``--help`` for its options).

    python scripts/development_reading.py --results results/robot_tests   # docs/development_reading.md

Run it from the repository's root, with ``--results`` the robot tests' cache: their units are reused.
"""

from __future__ import annotations

import sys

from sb3_mac.experiments.development_reading import main

if __name__ == "__main__":
    sys.exit(main())
