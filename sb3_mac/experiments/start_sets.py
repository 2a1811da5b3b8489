"""The start sets of the robot tests: the development starts, on which every choice of ours is made (the paper's
starts, :func:`paper_starts`, and draws like the held-out set's but from their own seed and noise seeds,
:func:`development_starts`), and a held-out set that no decision reads (:data:`HELD_OUT_STARTS`).

The held-out starts were drawn once, with :func:`draw_held_out` (``numpy.random.default_rng``
:data:`HELD_OUT_SEED`: a bearing uniform in [-110, 110] deg, a pose-to-landmark distance uniform in
[0.8, 2.5] m, a noise seed in [100000, 1000000)), and are frozen here as literals: a test holds the literals to
the draw and to their digest, so that an edit of either shows. Claims about our controller are read on them;
comparisons with the paper are made on the paper's starts.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

from sb3_mac.experiments.paper import MAC_TEST_ORIENTATIONS
from sb3_mac.mac.robot import Start

#: The seed of the one draw of the held-out starts.
HELD_OUT_SEED = 20261220
#: How many held-out starts (the same for every robot).
HELD_OUT_COUNT = 48
#: The ranges of the draw: bearing (deg), distance (m), noise seed.
HELD_OUT_BEARINGS_DEG = (-110.0, 110.0)
HELD_OUT_DISTANCES_M = (0.8, 2.5)
HELD_OUT_SEEDS = (100_000, 1_000_000)

#: The seed of the development draws (:func:`development_starts`), and their noise seeds' range: below the
#: held-out set's, so that no development start shares a noise seed with a held-out one.
DEVELOPMENT_SEED = 20261221
DEVELOPMENT_SEEDS = (10_000, 100_000)

#: The held-out starts, ``(bearing_deg, distance_m, seed)``, as :func:`draw_held_out` drew them.
HELD_OUT_STARTS: tuple[tuple[float, float, int], ...] = (
    (-99.8, 1.4, 235770), (-46.8, 1.48, 153917), (107.8, 1.75, 678538), (-83.1, 1.78, 777840),
    (12.0, 2.19, 174045), (46.8, 2.48, 441266), (82.7, 1.66, 993260), (49.5, 2.16, 914376),
    (-3.8, 1.46, 588799), (-67.3, 2.13, 911839), (6.9, 1.34, 418503), (20.6, 0.83, 780981),
    (-12.6, 0.99, 483528), (60.7, 1.69, 683745), (25.7, 1.92, 132546), (89.2, 1.29, 607787),
    (-78.6, 2.17, 282885), (10.8, 1.47, 456297), (86.4, 0.99, 189049), (-50.6, 0.83, 926904),
    (-53.9, 2.23, 907587), (12.0, 2.4, 994108), (-79.1, 1.17, 585371), (61.8, 2.34, 133472),
    (-74.6, 0.95, 347041), (-109.7, 1.93, 721952), (-51.3, 1.55, 156610), (27.9, 1.06, 477803),
    (-74.3, 2.05, 152649), (-55.0, 1.88, 243361), (-96.1, 1.66, 997995), (15.9, 1.55, 867092),
    (33.8, 1.97, 947777), (69.0, 1.88, 884313), (-67.7, 1.72, 568722), (-68.6, 1.04, 175787),
    (-12.4, 2.06, 199209), (-50.1, 1.46, 225209), (74.6, 1.34, 820990), (57.2, 1.26, 587182),
    (-68.4, 1.33, 329421), (-22.6, 0.95, 591475), (-70.7, 2.39, 698269), (51.5, 2.3, 304312),
    (-93.9, 1.37, 442270), (96.0, 2.12, 892759), (38.4, 2.22, 938707), (93.0, 1.09, 556722),
)  # fmt: skip
#: SHA-256 (16 hex digits) of :data:`HELD_OUT_STARTS` as JSON: part of what a test pins.
HELD_OUT_DIGEST = "060c8093709e3a2d"


def _draw(seed: int, count: int, noise_seeds: tuple[int, int]) -> tuple[tuple[float, float, int], ...]:
    """``count`` starts of the held-out set's ranges (bearings to 0.1 deg, distances to 1 cm), from ``seed``."""
    rng = np.random.default_rng(seed)
    bearings = np.round(rng.uniform(*HELD_OUT_BEARINGS_DEG, count), 1)
    distances = np.round(rng.uniform(*HELD_OUT_DISTANCES_M, count), 2)
    seeds = rng.integers(*noise_seeds, count)
    return tuple((float(b), float(d), int(s)) for b, d, s in zip(bearings, distances, seeds))


def draw_held_out() -> tuple[tuple[float, float, int], ...]:
    """The one draw the held-out starts come from (bearings to 0.1 deg, distances to 1 cm)."""
    return _draw(HELD_OUT_SEED, HELD_OUT_COUNT, HELD_OUT_SEEDS)


def development_starts(count: int = 24) -> list[Start]:
    """Development starts: drawn as the held-out set is (the same ranges of bearing and distance) but from
    :data:`DEVELOPMENT_SEED`, with noise seeds in :data:`DEVELOPMENT_SEEDS`, so that a choice of ours can be tried
    on starts like the held-out ones without reading them. The first ``count`` of one draw of 1,000 (a larger
    set extends a smaller one).

    :param count: how many, 1 to 1,000.
    """
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 1000:
        raise ValueError(f"count must be an integer in 1..1000, got {count!r}")
    return [Start(b, d, s) for b, d, s in _draw(DEVELOPMENT_SEED, 1000, DEVELOPMENT_SEEDS)[:count]]


def digest(starts: tuple[tuple[float, float, int], ...]) -> str:
    """SHA-256 (16 hex digits) of a start set as JSON."""
    return hashlib.sha256(json.dumps([list(s) for s in starts]).encode()).hexdigest()[:16]


def held_out_starts() -> list[Start]:
    """The held-out starts as :class:`~sb3_mac.mac.robot.Start` (bearing, distance, seed)."""
    return [Start(bearing, distance, seed) for bearing, distance, seed in HELD_OUT_STARTS]


def paper_starts(trials: int) -> list[Start]:
    """The paper's starts (Table 12's orientations at the simulator's default distance), ``trials`` noise
    seeds each (0, 1, ...): the development set.

    :param trials: trials per orientation, at least 1 (the paper's cells average 5 x 5 = 25 runs).
    """
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be a positive integer, got {trials!r}")
    return [Start(angle, None, seed) for angle in MAC_TEST_ORIENTATIONS for seed in range(trials)]
