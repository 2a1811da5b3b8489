"""Where our simulator and MuJoCo differ for the same controller, measured on the robots before any unit drives
them: a command line over :func:`sb3_mac.experiments.simulator_gaps.write_gaps`.

    python scripts/simulator_gaps.py                  # docs/simulator_gaps.md, .png and _near_goal.png
    python scripts/simulator_gaps.py --docs /tmp/gaps # elsewhere
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--docs", type=Path, default=ROOT / "docs", help="where the document and picture go")
    parser.add_argument("--seeds", type=int, default=8, help="noise seeds of the base actions, at least 1")
    args = parser.parse_args()
    if args.seeds < 1:
        parser.error(f"--seeds must be a positive number of seeds, got {args.seeds}")
    from sb3_mac.experiments.simulator_gaps import write_gaps

    command = "python scripts/simulator_gaps.py" + (f" --seeds {args.seeds}" if args.seeds != 8 else "")
    written = write_gaps(args.docs, command, range(args.seeds))
    for path in written.values():
        print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
