"""Milliseconds per control tick of whole MAC runs on the simulated robots: the plain tick against the fast one.

The plain tick is the reference code of ``tests/tick_reference.py`` (the renderer and the landmark recognition as
they were before the fast paths); the fast one is the library's. Both run the same MAC runs (units that take the
grid env's shortest path, so no training is needed), interleaved in one process round by round, their order
alternating, so that a shared machine's load falls on both alike. The ratio (plain / fast, ms per tick) is what
to compare; every run's record must come out the same on both, which is checked.

Usage::

    python scripts/benchmark_tick.py [--robots peoplebot aibo minibot] [--rounds 3] [--max-steps 300]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from contextlib import nullcontext
from pathlib import Path
from unittest import mock

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the reference implementation and the oracle units live with the tests

from fake_robot import OracleUnit  # noqa: E402
from tick_reference import ReferenceRecognizer, reference_robot  # noqa: E402

import sb3_mac.mac.controller as controller_module  # noqa: E402
from mac_envs.robots import SimulatedRobot, known_profiles  # noqa: E402
from sb3_mac.mac import MACController  # noqa: E402

#: The runs of one round: (seed, landmark bearing in degrees); the bearings past the field of view start a search.
RUNS = [(seed, bearing) for seed in range(2) for bearing in (-40.0, 0.0, 25.0, 60.0)]


def timed_runs(name: str, plain: bool, max_steps: int) -> tuple[float, int, list[str]]:
    """Seconds and ticks of the :data:`RUNS` on ``name``, with the plain or the fast tick, and each run's record."""
    make = reference_robot if plain else SimulatedRobot
    patch = mock.patch.object(controller_module, "LandmarkRecognizer", ReferenceRecognizer) if plain else nullcontext()
    seconds, ticks, records = 0.0, 0, []
    with patch:
        for seed, bearing in RUNS:
            mac = MACController(OracleUnit("camera", (9, 7)), OracleUnit("navigation", (11, 11)))
            robot = make(name, landmark_bearing_deg=bearing, seed=seed)
            start = time.perf_counter()
            record = mac.run(robot, max_steps=max_steps)
            seconds += time.perf_counter() - start
            ticks += record.ticks + 1  # the last tick's image is read too
            records.append(repr(dataclasses.asdict(record)))
    return seconds, ticks, records


def compare(name: str, rounds: int, max_steps: int) -> dict[str, float]:
    """``rounds`` interleaved rounds of plain and fast runs: ms per tick of each (all rounds) and the ratios."""
    totals = {True: [0.0, 0], False: [0.0, 0]}
    ratios = []
    for r in range(rounds):
        per_round = {}
        for plain in (True, False) if r % 2 == 0 else (False, True):
            seconds, ticks, records = timed_runs(name, plain, max_steps)
            totals[plain][0] += seconds
            totals[plain][1] += ticks
            per_round[plain] = (seconds / ticks, records)
        if per_round[True][1] != per_round[False][1]:
            raise SystemExit(f"{name}: the fast tick's runs differ from the plain tick's")
        ratios.append(per_round[True][0] / per_round[False][0])
    plain_ms, fast_ms = (1e3 * totals[k][0] / totals[k][1] for k in (True, False))
    return {
        "ticks": totals[False][1] / rounds,
        "plain_ms": plain_ms,
        "fast_ms": fast_ms,
        "ratio": plain_ms / fast_ms,
        "ratio_min": min(ratios),
        "ratio_max": max(ratios),
        "ratio_median": statistics.median(ratios),
    }


#: Each benchmarked run's tick limit: short, the runs are timed, not judged.
RUN_TICKS = 300


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="*", default=None, help="profile names (default: all shipped)")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds of plain and fast (default 3)")
    parser.add_argument("--max-steps", type=int, default=RUN_TICKS, help="tick limit of each run (default %(default)s)")
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.max_steps < 1:
        parser.error(f"--rounds and --max-steps must be >= 1, got {args.rounds} and {args.max_steps}")
    print(f"{len(RUNS)} MAC runs per round, {args.rounds} rounds, plain and fast interleaved; records identical")
    print("| robot | ticks per round | plain ms/tick | fast ms/tick | plain / fast | per round: median | min | max |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.robots or list(known_profiles()):
        m = compare(name, args.rounds, args.max_steps)
        print(
            f"| {name} | {m['ticks']:.0f} | {m['plain_ms']:.3f} | {m['fast_ms']:.3f} | {m['ratio']:.2f}x "
            f"| {m['ratio_median']:.2f}x | {m['ratio_min']:.2f}x | {m['ratio_max']:.2f}x |",
            flush=True,
        )


if __name__ == "__main__":
    main()
