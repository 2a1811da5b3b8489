"""Write ``docs/platforms.md``: every robot profile value with its reason, and the numbers derived from them.

The reasons are the trailing comments of the profile files (``envs/robots/profiles/*.yml``), so the
files stay the one source; every number in the document comes from the files or the code. Also writes
``docs/platforms_frames.png``: each robot's first frame and a close-up, as its camera renders them.

Usage::

    python scripts/platforms_doc.py [--out docs/platforms.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_mac.experiments.platforms_report import document, write_frames


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/platforms.md"))
    args = parser.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(document())
    write_frames(args.out.parent / "platforms_frames.png")
    print(f"wrote {args.out} and {args.out.parent / 'platforms_frames.png'}")


if __name__ == "__main__":
    main()
