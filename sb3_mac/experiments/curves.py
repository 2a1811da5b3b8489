"""The bands that :mod:`sb3_mac.plotting` draws, computed from runs: learning curves' IQMs and performance
profiles, each with its 95% CI (rliable, :mod:`~sb3_mac.experiments.statistics`).

Plotting takes these as plain data (:class:`~sb3_mac.plotting.Band`), so that drawing needs nothing of the
experiments.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sb3_mac.experiments.statistics import REPS, iqm_curve_ci, performance_profile
from sb3_mac.plotting import Band, Curve, aligned_runs, checked_curve


def learning_curve_bands(
    curves: Mapping[str, Sequence[Curve]], reps: int = REPS, seed: int = 0
) -> dict[str, tuple[Band, Band]]:
    """Per learner, the IQM over its runs of the exhaustive error and of the success rate, each with its 95%
    stratified-bootstrap CI, on the runs' common steps (:func:`~sb3_mac.plotting.aligned_runs`).

    :param curves: learner name -> its runs, each ``(steps, errors, success rates)``.
    :param reps: bootstrap resamples per learner.
    :param seed: the bootstrap's seed.
    :return: learner name -> ``(error band, success-rate band)``, for :func:`~sb3_mac.plotting.plot_learning_curves`.
    :raises ValueError: on an empty mapping, a learner without runs or a malformed curve.
    """
    if not curves:
        raise ValueError("plot_learning_curves needs at least one learner, got none")
    bands = {}
    for learner, runs in curves.items():
        if len(runs) == 0:
            raise ValueError(f"learner {learner!r} has no runs")
        steps, scores = aligned_runs([checked_curve(learner, i, run) for i, run in enumerate(runs)])
        pair = []
        for column in (0, 1):
            point, ci = iqm_curve_ci({learner: scores[:, column]}, seed=seed, reps=reps)[learner]
            pair.append(Band(steps, point, ci[0], ci[1]))
        bands[learner] = (pair[0], pair[1])
    return bands


def profile_bands(
    values: Mapping[str, Sequence[float | None]], taus: Sequence[float], seed: int = 0
) -> tuple[dict[str, Band], dict[str, tuple[int, int]]]:
    """Performance profiles: per learner, the fraction of runs with a value ``<= tau`` at each ``tau``, with
    rliable's 95% CI, and its ``(runs reached, runs)``; an unsolved run (None) is never within and stays counted.

    :param values: learner name -> one value per run (None: never reached).
    :param taus: the thresholds, increasing.
    :param seed: the bootstrap's seed.
    :return: ``(bands, counts)`` for :func:`~sb3_mac.plotting.plot_performance_profiles`.
    :raises ValueError: on no learner or a learner without runs.
    """
    if not values or any(len(v) == 0 for v in values.values()):
        raise ValueError(f"plot_performance_profiles needs at least one run per learner, got {dict(values)}")
    taus = np.asarray(taus, dtype=float)
    profiles = performance_profile(values, taus, seed=seed)
    bands = {name: Band(taus, profile, ci[0], ci[1]) for name, (profile, ci) in profiles.items()}
    counts = {name: (sum(v is not None for v in runs), len(runs)) for name, runs in values.items()}
    return bands, counts
