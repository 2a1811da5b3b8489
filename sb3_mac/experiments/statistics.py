"""Aggregate statistics over runs, from rliable (Agarwal et al., 2021) and SciPy: thin wrappers, no statistics of
our own. Inside the bootstraps the IQM is :func:`iqm`, SciPy's ``trim_mean`` arithmetic without its argument
handling (the same floats, held to rliable's by a test; a report regenerates 3.6x faster with it).

- :func:`iqm_ci`: the interquartile mean of each group with its 95% stratified-bootstrap CI;
- :func:`iqm_ratio_ci`, :func:`median_ratio_ci`: the ratio of two groups' IQMs (medians), with its CI;
- :func:`iqm_curve_ci`: the IQM over runs at each point of a learning curve, with its CI;
- :func:`performance_profile`: the fraction of runs whose value is at most ``tau``, with its CI;
- :func:`solved_fraction_ci`: the fraction of runs that solved, with its Wilson interval (scipy).
- :func:`scaling_exponent_ci`: the exponent of a power law fitted to the IQMs at several sizes, with its CI;
  :func:`scaling_exponent_difference_ci`: the difference of two such exponents, with its CI;
- :func:`solve_values`: the per-run values all of them take, steps-to-solve and time-to-solve (training CPU seconds).
- Censored runs (unsolved within the budget: their steps-to-solve is only known to exceed it):
  :func:`iqm_is_bound` (whether they move the IQM, which then is a lower bound), :func:`km_median` (the
  Kaplan-Meier median, scipy's ``ecdf``), :func:`restricted_mean` (the mean steps-to-solve capped at the budget)
  and :func:`ratio_bound` (what a ratio of two IQMs then says: exact, a lower bound, an upper bound, or nothing).

Each takes one-dimensional arrays of per-run values (one task: rliable's stratified bootstrap is
then the bootstrap over runs). Bootstraps are seeded, so a regenerated document repeats its numbers; inside
:func:`bootstrap_cache` each bootstrap is read from, or added to, a file keyed on what it depends on (the estimate,
the per-run values, the seed, the resamples, and the estimators' code and libraries: :func:`estimator_key`), so a
document regenerated from unchanged runs and code reads its CIs back.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import math
import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from sb3_mac.evaluation import censoring_check

#: Bootstrap resamples of every estimate.
REPS = 2000
#: How every bootstrap here is made, in the cache's keys (:func:`bootstrap_cache`, with this module's source and the
#: libraries' versions: :func:`estimator_key`).
BOOTSTRAP_METHOD = "rliable StratifiedIndependentBootstrap, percentile 95%, IQM trim_mean 0.25; censored v1"


class Estimate(NamedTuple):
    """A point estimate with its 95% confidence interval."""

    value: float
    low: float
    high: float


@contextlib.contextmanager
def _seeded_bootstrap(seed: int) -> Iterator[None]:
    """rliable's bootstraps draw their resamples from numpy's global generator (its ``StratifiedBootstrap``
    ignores the ``random_state`` it is given when it draws indices, and ``create_performance_profile``
    takes none): seed that generator for the block, and give the caller's state back afterwards."""
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(seed)  # noqa: NPY002
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # arch's notice about RandomState, which rliable passes
            yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


#: The bootstrap cache in use (:func:`bootstrap_cache`): key -> ``[point, ci]`` as nested lists; None: no cache.
_CACHE: dict[str, list] | None = None


@contextlib.contextmanager
def bootstrap_cache(path: str | os.PathLike | None) -> Iterator[None]:
    """Within the block, every bootstrap of this module is read from the JSON file ``path`` where it holds one with
    the same key (the estimate's name and parameters, the per-run values' bytes and shapes, the seed and the
    resamples: :func:`_cache_key`), and added to it otherwise; the file is written once, atomically, at the end of
    the block, with only the keys the block used (an estimate no longer made leaves it). The same floats either way:
    JSON keeps every float64 exactly. ``path`` None: no cache.

    :param path: the cache file (created if missing).
    :raises ValueError: for a file that is not such a cache, naming it.
    """
    global _CACHE
    if path is None:
        yield
        return
    path = Path(path)
    try:
        original = json.loads(path.read_text()) if path.is_file() else {}
        if not isinstance(original, dict):
            raise TypeError(f"a {type(original).__name__}, not an object")
    except (OSError, ValueError, TypeError) as error:
        raise ValueError(f"{path}: not a bootstrap cache ({error}); delete it to rebuild it") from None
    stored: dict[str, list] = dict(original)
    previous, _CACHE, used = _CACHE, stored, set()
    _CACHE_USED.append(used)
    try:
        yield
    finally:
        _CACHE_USED.pop()
        kept = {key: stored[key] for key in sorted(used) if key in stored}
        _CACHE = previous
    if kept != original or not path.is_file():  # an interrupted block raised above and writes nothing
        from sb3_mac.experiments.keyed_lines import atomic_write

        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, json.dumps(kept, sort_keys=True) + "\n")


#: The keys each open :func:`bootstrap_cache` block has read or added.
_CACHE_USED: list[set[str]] = []


@functools.cache
def estimator_key() -> str:
    """What makes the estimates besides their inputs: :data:`BOOTSTRAP_METHOD`, this module's source (every
    estimator and the bootstrap around it) and the versions of the libraries that resample and estimate (rliable,
    arch, numpy, scipy). A change to any of them changes every bootstrap's key (:func:`_cache_key`)."""
    from importlib import metadata

    digest = hashlib.sha256(BOOTSTRAP_METHOD.encode() + Path(__file__).read_bytes())
    for name in ("rliable", "arch", "numpy", "scipy"):
        try:
            digest.update(f"{name}=={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name} missing".encode())
    return digest.hexdigest()


def _cache_key(kind: Sequence, scores, seed: int, reps: int) -> str:
    """A bootstrap's key: SHA-256 of the estimators (:func:`estimator_key`), its estimate's name and parameters
    (``kind``: strings and arrays), the per-run values (an array, or a list of arrays resampled each on its own),
    the seed and the resamples."""
    digest = hashlib.sha256(repr((estimator_key(), seed, reps)).encode())
    for part in (*kind, *(scores if isinstance(scores, list) else [scores])):
        if isinstance(part, str):
            digest.update(b"s" + part.encode())
        else:
            array = np.ascontiguousarray(part, dtype=np.float64)
            digest.update(b"a" + repr(array.shape).encode() + array.tobytes())
    return digest.hexdigest()[:32]


def _interval_estimates(score_dict, func, seed: int, reps: int = REPS, kind: Sequence | None = None):
    """rliable's point estimates and bootstrap CIs, one group at a time, each from a generator seeded with
    ``seed``: a group's CI depends on its own runs only, not on which other groups share the table. With ``kind``
    (the estimate's name and parameters) and a :func:`bootstrap_cache` open, each group's is read from it."""
    from rliable import library as rly

    points, cis = {}, {}
    for name, scores in score_dict.items():
        key = None if kind is None or _CACHE is None else _cache_key(kind, scores, seed, reps)
        if key is not None and key in _CACHE:
            point, ci = _CACHE[key]
            points[name], cis[name] = np.asarray(point, dtype=np.float64), np.asarray(ci, dtype=np.float64)
            _CACHE_USED[-1].add(key)
            continue
        with _seeded_bootstrap(seed):
            point, ci = rly.get_interval_estimates(
                {name: scores}, func, reps=reps, random_state=np.random.RandomState(seed)
            )
        points[name], cis[name] = point[name], ci[name]
        if key is not None:
            _CACHE[key] = [np.asarray(point[name]).tolist(), np.asarray(ci[name]).tolist()]
            _CACHE_USED[-1].add(key)
    return points, cis


def _runs(values: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim != 1 or len(array) == 0 or not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected a non-empty 1-D array of finite per-run values, got {values!r}")
    return array[:, None]  # (runs, 1 task), rliable's layout


def _estimate(scores, func, seed: int, kind: Sequence | None = None) -> Estimate:
    """One estimate ``func(*scores)`` (``scores``: one array of per-run values, or a list of them, each resampled
    on its own) with its 95% CI, from :func:`_interval_estimates` (``kind``: its cache key's name and parameters)."""
    points, cis = _interval_estimates({"x": scores}, func, seed, kind=kind)
    return Estimate(float(points["x"][0]), float(cis["x"][0, 0]), float(cis["x"][1, 0]))


def iqm(scores: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """rliable's ``metrics.aggregate_iqm`` (SciPy's ``trim_mean(scores, 0.25, axis=None)``), or SciPy's
    ``trim_mean(scores, 0.25, axis=axis)``: the same partition, slice and mean as SciPy's own NumPy path, so the
    same floats (``tests/test_censored_statistics.py`` holds it to both), without SciPy's argument-handling wrapper,
    which costs ten times the mean itself inside a bootstrap of 2,000 resamples.

    :param scores: the values (for ``axis=None`` any shape, raveled).
    :param axis: the axis to trim along; None: all values.
    """
    a = np.asarray(scores)
    if axis is None:
        a, axis = a.reshape(-1), 0
    n = a.shape[axis]
    if n == 0:
        raise ValueError("the IQM of no values is not defined")
    low, high = int(0.25 * n), n - int(0.25 * n)
    trimmed = np.take(np.partition(a, (low, high - 1), axis), np.arange(low, high), axis=axis)
    if not np.issubdtype(trimmed.dtype, np.floating):
        trimmed = trimmed.astype(np.float64)
    return np.mean(trimmed, axis=axis)


def iqm_ci(
    groups: Mapping[str, Sequence[float]], seed: int = 0, censored: Mapping[str, Sequence[bool]] | None = None
) -> dict[str, Estimate]:
    """The IQM of each group's per-run values, with its 95% stratified-bootstrap CI.

    :param groups: per group, its per-run values.
    :param seed: the bootstrap's seed.
    :param censored: per group, which of its runs are right-censored (their values lower bounds). For a group with
        censored runs the CI's upper bound counts them at +inf in every resample (1 over the lower bound of
        1 / IQM, :func:`_conservative_low`), so it holds whatever their true values are (inf where they decide
        it); the lower bound, with them at their values, holds already.
    """
    scores = {name: _runs(values, name) for name, values in groups.items()}
    points, cis = _interval_estimates(scores, lambda x: np.array([iqm(x)]), seed, kind=("iqm",))
    out = {name: Estimate(float(points[name][0]), float(cis[name][0, 0]), float(cis[name][1, 0])) for name in scores}
    for name, flags in (censored or {}).items():
        flags = _censored_flags(flags, scores[name], f"censored[{name!r}]")
        if flags.any():
            reciprocal_low = _conservative_low(np.ones((1, 1)), scores[name], flags, iqm, seed)
            out[name] = out[name]._replace(high=math.inf if reciprocal_low <= 0 else 1.0 / reciprocal_low)
    return out


def _censored_flags(censored: Sequence[bool] | None, runs: np.ndarray, name: str) -> np.ndarray:
    """Per run, whether its value is right-censored (only a lower bound of the true value); none if None."""
    if censored is None:
        return np.zeros(len(runs), dtype=bool)
    flags = np.asarray(censored, dtype=bool)
    if flags.shape != (len(runs),):
        raise ValueError(f"{name}: expected one censored flag per run ({len(runs)}), got {len(flags)}")
    return flags


def _censored_at_infinity(values: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """``values`` with each censored run encoded as ``-1 - value`` (the values are >= 0, so the code is < 0 and
    travels with its run through a resample); :func:`_decoded_at_infinity` reads it back as +inf."""
    return np.where(flags[:, None], -1.0 - values, values)


def _decoded_at_infinity(values: np.ndarray) -> np.ndarray:
    return np.where(values < 0, np.inf, values)


def _conservative_low(numerator: np.ndarray, denominator: np.ndarray, flags: np.ndarray, aggregate, seed: int):
    """The 95% CI's lower bound of ``aggregate(numerator) / aggregate(denominator)`` when the denominator's
    censored runs (``flags``) may be any larger: each resample counts them at +inf (the resampled ratio is then
    at most the one with their true values) and the numerator's runs at their values (at most their true values),
    so the 2.5th percentile of the resampled ratios is at most the one the true values would give."""
    kind = ("censored_ratio_low", f"{aggregate.__module__}.{aggregate.__qualname__}")
    scores = [numerator, _censored_at_infinity(denominator, flags)]
    low = _estimate(scores, lambda a, b: np.array([aggregate(a) / aggregate(_decoded_at_infinity(b))]), seed, kind)
    return low.low


def _ratio_ci(
    numerator: Sequence[float],
    denominator: Sequence[float],
    aggregate,
    seed: int,
    numerator_censored: Sequence[bool] | None = None,
    denominator_censored: Sequence[bool] | None = None,
) -> Estimate:
    num, den = _runs(numerator, "numerator"), _runs(denominator, "denominator")
    num_flags = _censored_flags(numerator_censored, num, "numerator_censored")
    den_flags = _censored_flags(denominator_censored, den, "denominator_censored")
    if not (num_flags.any() or den_flags.any()):
        kind = ("ratio", f"{aggregate.__module__}.{aggregate.__qualname__}")
        return _estimate([num, den], lambda a, b: np.array([aggregate(a) / aggregate(b)]), seed, kind)
    low = _conservative_low(num, den, den_flags, aggregate, seed)
    # the upper bound of a / b is 1 / the lower bound of b / a, with a's censored runs at +inf
    reciprocal_low = _conservative_low(den, num, num_flags, aggregate, seed)
    value = float(np.asarray(aggregate(num) / aggregate(den)))  # the point rliable's bootstrap reports
    return Estimate(value, low, math.inf if reciprocal_low <= 0 else 1.0 / reciprocal_low)


def iqm_ratio_ci(
    numerator: Sequence[float],
    denominator: Sequence[float],
    seed: int = 0,
    numerator_censored: Sequence[bool] | None = None,
    denominator_censored: Sequence[bool] | None = None,
) -> Estimate:
    """IQM(numerator) / IQM(denominator), with its 95% CI (each group resampled on its own).

    Runs flagged censored (right-censored: unsolved within the budget, their value a lower bound of their true
    one) cannot make the CI too narrow: its lower bound counts the denominator's censored runs at +inf in every
    resample, its upper bound the numerator's (:func:`_conservative_low`), so each holds whatever the censored
    runs' true values are; a bound that censored runs decide comes out 0 or inf. The point estimate counts every
    run at its value (:func:`iqm_is_bound` tells where that makes it a bound). Without censored runs this is the
    plain percentile bootstrap, the same floats.

    :param numerator: the numerator row's per-run values.
    :param denominator: the denominator row's.
    :param seed: the bootstrap's seed.
    :param numerator_censored: per numerator run, whether it is censored (None: none is).
    :param denominator_censored: per denominator run, whether it is censored (None: none is).
    """
    return _ratio_ci(numerator, denominator, iqm, seed, numerator_censored, denominator_censored)


def median_ratio_ci(
    numerator: Sequence[float],
    denominator: Sequence[float],
    seed: int = 0,
    numerator_censored: Sequence[bool] | None = None,
    denominator_censored: Sequence[bool] | None = None,
) -> Estimate:
    """median(numerator) / median(denominator), with its 95% CI (each group resampled on its own; censored runs
    as in :func:`iqm_ratio_ci`).

    The median over runs (rliable's ``aggregate_median`` is the median over tasks of per-task means).
    """
    return _ratio_ci(numerator, denominator, np.median, seed, numerator_censored, denominator_censored)


def iqm_per_point(scores: np.ndarray) -> np.ndarray:
    """rliable's ``metrics.aggregate_iqm`` at each point of ``scores`` ``(runs, tasks, points)``: ``(points,)``.

    The interquartile mean over runs and tasks (SciPy's ``trim_mean(..., 0.25)``, which rliable
    calls), as one sort for all points: the bootstrap calls it thousands of times.
    """
    flat = np.sort(scores.reshape(-1, scores.shape[-1]), axis=0)
    cut = int(0.25 * len(flat))
    return flat[cut : len(flat) - cut].mean(axis=0)


def iqm_curve_ci(
    curves: Mapping[str, np.ndarray], seed: int = 0, reps: int = REPS
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per group of curves ``(runs, points)``: the IQM at each point and its CI ``(2, points)``.

    A group of one run is its own IQM, with that run as both ends of the CI.
    """
    scores = {}
    for name, curve in curves.items():
        curve = np.asarray(curve, dtype=float)
        if curve.ndim != 2 or not np.all(np.isfinite(curve)):
            raise ValueError(f"{name}: expected finite curves of shape (runs, points), got shape {curve.shape}")
        scores[name] = curve[:, None, :]  # (runs, 1 task, points)
    single = {name: (c[0, 0].copy(), np.vstack([c[0, 0], c[0, 0]])) for name, c in scores.items() if len(c) < 2}
    several = {name: c for name, c in scores.items() if len(c) >= 2}
    points, cis = _interval_estimates(several, iqm_per_point, seed, reps, ("iqm_per_point",)) if several else ({}, {})
    return {name: single[name] if name in single else (points[name], cis[name]) for name in scores}


def _share_at_most(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """The share of ``scores`` (all runs and tasks) at most each tau, for every tau in one comparison (the share of
    0/1 values is an exact count over the number of values, so the same floats as one mean per tau)."""
    return (np.reshape(scores, (-1, 1)) <= np.asarray(taus)[None, :]).mean(axis=0)


def performance_profile(
    groups: Mapping[str, Sequence[float | None]], taus: Sequence[float], seed: int = 0
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per group: the fraction of runs whose value is ``<= tau`` for each tau, and its CI ``(2, len(taus))``.

    A value of None (an unsolved run) is never ``<= tau``: it stays in the denominator.
    """
    from rliable import library as rly

    taus = np.asarray(taus, dtype=float)
    scores = {
        name: np.array([np.inf if v is None else float(v) for v in values])[:, None] for name, values in groups.items()
    }
    with _seeded_bootstrap(seed):
        profiles, cis = rly.create_performance_profile(scores, taus, custom_profile_func=_share_at_most, reps=REPS)
    return {name: (profiles[name], cis[name]) for name in scores}


def solved_fraction_ci(solved: int, runs: int) -> Estimate:
    """The fraction ``solved / runs`` with its 95% Wilson interval."""
    from scipy import stats

    if runs < 1 or not 0 <= solved <= runs:
        raise ValueError(f"need 0 <= solved <= runs and runs >= 1, got solved={solved}, runs={runs}")
    interval = stats.binomtest(solved, runs).proportion_ci(confidence_level=0.95, method="wilson")
    return Estimate(solved / runs, float(interval.low), float(interval.high))


def _log_sizes(values: np.ndarray, sizes: Sequence[float]) -> np.ndarray:
    """``log(sizes)``, after checking ``values`` ``(runs, sizes)`` against them (finite, > 0, two sizes or more)."""
    log_sizes = np.log(np.asarray(sizes, dtype=float))
    if values.ndim != 2 or values.shape[1] != len(log_sizes) or len(set(log_sizes)) < 2:
        raise ValueError(
            f"expected values of shape (runs, sizes) for at least two different sizes, got shape {values.shape} "
            f"and sizes {list(sizes)}"
        )
    if not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ValueError(f"scaling values must be finite and > 0 to take their logarithm, got {values.tolist()}")
    return log_sizes


def _slope(scores: np.ndarray, log_sizes: np.ndarray) -> float:
    """The least-squares slope of log IQM (SciPy's ``trim_mean``, as rliable's IQM: :func:`iqm`) against log size."""
    return float(np.polyfit(log_sizes, np.log(iqm(scores, axis=0)), 1)[0])


def scaling_exponent_ci(values: np.ndarray, sizes: Sequence[float], seed: int = 0) -> Estimate:
    """The exponent ``b`` of ``IQM(values) ~ a * size**b``: the least-squares slope of log IQM against log size.

    Its 95% CI is rliable's stratified bootstrap with the sizes as tasks: the runs are resampled
    within each size, the IQM of each size recomputed and the slope refitted.

    :param values: per-run values (steps-to-solve, seconds, ...), ``(runs, sizes)``, all > 0.
    :param sizes: the size (number of nodes) of each column, at least two different ones.
    """
    values = np.asarray(values, dtype=float)
    log_sizes = _log_sizes(values, sizes)
    return _estimate(values, lambda x: np.array([_slope(x, log_sizes)]), seed, ("slope", log_sizes))


def scaling_exponent_difference_ci(
    values: np.ndarray, others: np.ndarray, sizes: Sequence[float], seed: int = 0
) -> Estimate:
    """``b(values) - b(others)``: how much larger one exponent (:func:`scaling_exponent_ci`) is than another
    over the same sizes, with its 95% CI, both sets of runs resampled, each within each size.

    Two exponents whose CIs overlap can still differ: the CI of their difference says whether they do
    (it lies above or below 0) at the 95% level, which the overlap of two CIs does not.

    :param values: one row's per-run values, ``(runs, sizes)``, all > 0.
    :param others: the other row's, ``(other runs, sizes)``.
    :param sizes: the size (number of nodes) of each column, at least two different ones.
    """
    values, others = np.asarray(values, dtype=float), np.asarray(others, dtype=float)
    log_sizes = _log_sizes(values, sizes)
    _log_sizes(others, sizes)

    def difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.array([_slope(a, log_sizes) - _slope(b, log_sizes)])

    return _estimate([values, others], difference, seed, ("slope_difference", log_sizes))


def censoring_steps(run, budget: int) -> int:
    """The fewest env steps at which an unsolved run could still have solved by its rule
    (:func:`~sb3_mac.evaluation.censoring_check` on its checks and its spec's ``confirm_checks``): the value the run is
    censored at. With the comparison's rule (3 consecutive checks) the budget of 300,000 gives 295,726, where a run
    that reached the budget without solving is counted.

    :param run: a :class:`~sb3_mac.experiments.RunResult`.
    :param budget: the env-step budget.
    """
    return censoring_check(run.timesteps, int(run.spec.confirm_checks), budget)


def solve_values(runs: Sequence, budget: int) -> tuple[np.ndarray, np.ndarray]:
    """Steps-to-solve and time-to-solve (training CPU seconds, :attr:`~sb3_mac.experiments.RunResult.train_cpu_time`)
    of each :class:`~sb3_mac.experiments.RunResult`; an unsolved run counts as the fewest env steps it could still
    have solved at (:func:`censoring_steps`, at most the budget) and its whole training time, so an estimate over
    unsolved runs is a lower bound.

    :raises ValueError: for a run recorded without CPU times (made by an older version), naming it.
    """
    for r in runs:
        if not r.train_cpu_time:
            raise ValueError(
                f"run {r.spec.key} has no CPU times (it was recorded by an older version); "
                "delete its folder to run it again"
            )
    steps = np.array([r.steps_to_solve if r.solved else censoring_steps(r, budget) for r in runs], float)
    seconds = np.array([r.cpu_time_to_solve if r.solved else r.train_cpu for r in runs], float)
    return steps, seconds


def rate_difference_ci(hits_a: int, runs_a: int, hits_b: int, runs_b: int) -> Estimate:
    """The difference of two rates ``hits_a / runs_a - hits_b / runs_b`` with its 95% interval: Newcombe's
    hybrid score interval (his method 10), built from the two rates' Wilson intervals; for independent samples.

    :param hits_a: successes of the first sample.
    :param runs_a: its size, >= 1.
    :param hits_b: successes of the second sample.
    :param runs_b: its size, >= 1.
    """
    a, b = solved_fraction_ci(hits_a, runs_a), solved_fraction_ci(hits_b, runs_b)
    d = a.value - b.value
    low = d - float(np.hypot(a.value - a.low, b.high - b.value))
    high = d + float(np.hypot(a.high - a.value, b.value - b.low))
    return Estimate(d, low, high)


def iqm_is_bound(unsolved: int, runs: int) -> bool:
    """Whether the IQM of ``runs`` values, ``unsolved`` of them censored at the budget (counted as the budget, the
    largest values), is only a lower bound: it is exact while the censored runs are all among those the IQM trims
    from the top (rliable's ``aggregate_iqm`` is scipy's ``trim_mean(0.25)``: ``int(0.25 * runs)`` each side).

    :param unsolved: the censored runs, ``0 <= unsolved <= runs``.
    :param runs: all runs, >= 1.
    """
    if not (isinstance(runs, int) and isinstance(unsolved, int) and runs >= 1 and 0 <= unsolved <= runs):
        raise ValueError(f"expected 0 <= unsolved <= runs and runs >= 1, got unsolved={unsolved!r}, runs={runs!r}")
    return unsolved > int(0.25 * runs)


def km_median(steps: Sequence[float], solved: Sequence[bool]) -> float | None:
    """The Kaplan-Meier median steps-to-solve (scipy's ``ecdf`` of right-censored data): the fewest steps by which
    half the runs are estimated to have solved, the smallest ``t`` with ``S(t) <= 0.5`` (lifelines' convention);
    None where more than half never solved (the median lies beyond the budget). An unsolved run is censored at its
    value (the budget). Where ``S`` stays at exactly 0.5 to the last run (half the runs solved, no solve after),
    the median is only bounded below by it: :func:`km_median_is_bound`.

    :param steps: per run, its steps-to-solve, or the budget for an unsolved run.
    :param solved: per run, whether it solved.
    """
    curve = _km_curve(steps, solved)
    if curve is None:
        return None
    below = np.flatnonzero(curve.probabilities <= 0.5)
    return float(curve.quantiles[below[0]]) if len(below) else None


def km_median_is_bound(steps: Sequence[float], solved: Sequence[bool]) -> bool:
    """Whether :func:`km_median` is only a lower bound: the curve reaches exactly 0.5 and no run solves after that
    (e.g. 5 of 10 runs solved, the rest censored at the budget). A median that splits the flat stretch (R's
    midpoint rule, or the sample median were every run solved) would need a solve past it, which was not seen.

    :param steps: per run, its steps-to-solve, or the budget for an unsolved run.
    :param solved: per run, whether it solved.
    """
    curve = _km_curve(steps, solved)
    if curve is None:
        return False
    lowest = float(curve.probabilities.min())  # the curve after its last solve (later censorings keep it)
    return bool(np.isclose(lowest, 0.5, rtol=0, atol=1e-12))


def _km_curve(steps: Sequence[float], solved: Sequence[bool]):
    """scipy's Kaplan-Meier survival curve of the runs (None where none solved)."""
    from scipy import stats

    values = _runs(steps, "steps")[:, 0]
    events = np.asarray(solved, dtype=bool)
    if events.shape != values.shape:
        raise ValueError(f"solved: expected one flag per run ({len(values)}), got {len(events)}")
    if not events.any():
        return None
    return stats.ecdf(stats.CensoredData.right_censored(values, ~events)).sf


def restricted_mean(steps: Sequence[float], budget: float) -> float:
    """The restricted mean steps-to-solve: the mean over runs of min(steps, budget), an unsolved run counting as its
    value (its censoring value, :func:`censoring_steps`, at most the budget: the area under the Kaplan-Meier curve
    up to the budget when every censoring is there).

    :param steps: per run, its steps-to-solve, or the budget for an unsolved run.
    :param budget: the env-step budget.
    """
    return float(np.minimum(_runs(steps, "steps")[:, 0], budget).mean())


def ratio_bound(numerator_is_bound: bool, denominator_is_bound: bool) -> str:
    """What IQM(numerator) / IQM(denominator) says when either IQM is a lower bound (:func:`iqm_is_bound`):
    ``"exact"``; ``"lower"`` (the true ratio is at least it: only the numerator is censored); ``"upper"`` (at most
    it: only the denominator); ``"none"`` (both censored: it bounds nothing)."""
    return {(False, False): "exact", (True, False): "lower", (False, True): "upper", (True, True): "none"}[
        (bool(numerator_is_bound), bool(denominator_is_bound))
    ]
