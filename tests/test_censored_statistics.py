"""Runs that never solve within the budget are censored: their steps-to-solve is only known to exceed it. What the
comparison may then say of an IQM, a median and a ratio (``sb3_mac.experiments.statistics``), against numbers
worked by hand."""

from __future__ import annotations

import numpy as np
import pytest
from rliable import metrics

from sb3_mac.experiments.statistics import iqm_is_bound, km_median, ratio_bound, restricted_mean


@pytest.mark.parametrize("runs", range(1, 13))
def test_the_iqm_is_a_bound_exactly_when_a_censored_run_is_inside_the_middle_half(runs):
    rng = np.random.default_rng(runs)
    for unsolved in range(runs + 1):
        solved = np.sort(rng.integers(100, 900, runs - unsolved)).astype(float)
        at_budget = np.concatenate([solved, np.full(unsolved, 1000.0)])
        beyond = np.concatenate([solved, np.full(unsolved, 10**6)])  # the same runs, had they gone on much longer
        moved = metrics.aggregate_iqm(at_budget[:, None]) != metrics.aggregate_iqm(beyond[:, None])
        assert iqm_is_bound(unsolved, runs) == moved, (runs, unsolved)


def test_iqm_is_bound_by_hand_and_refuses_impossible_counts():
    assert [iqm_is_bound(u, 10) for u in (0, 2, 3)] == [False, False, True]  # 10 runs: the IQM trims 2 each side
    assert [iqm_is_bound(u, 5) for u in (1, 2)] == [False, True]
    assert iqm_is_bound(1, 3)  # 3 runs trim nothing
    with pytest.raises(ValueError, match="unsolved=4, runs=3"):
        iqm_is_bound(4, 3)


def test_the_kaplan_meier_median_by_hand():
    # Every censoring at the budget: the curve is the empirical one; S = 0.8, 0.6, 0.4 after 100, 200, 300.
    assert km_median([100, 200, 300, 1000, 1000], [True, True, True, False, False]) == 300
    # 3 of 7 solved: S stays at 4/7 > 0.5, the median lies beyond the budget.
    assert km_median([50, 80, 120, 1000, 1000, 1000, 1000], [True] * 3 + [False] * 4) is None
    assert km_median([1000, 1000], [False, False]) is None
    # A run censored early leaves the risk set: S(20) = 1 - 1/2 = 0.5, so the median is 20 (the plain median of
    # the two solved runs, 25, would ignore it).
    assert km_median([10, 20, 30], [False, True, True]) == 20
    with pytest.raises(ValueError, match="one flag per run"):
        km_median([1, 2], [True])


def test_the_restricted_mean_caps_at_the_budget():
    assert restricted_mean([100, 300, 1000, 1000], 1000) == pytest.approx(600.0)
    assert restricted_mean([100, 1500], 1000) == pytest.approx(550.0)


def test_a_ratio_of_censored_iqms_says_which_way_it_bounds():
    assert ratio_bound(False, False) == "exact"
    assert ratio_bound(True, False) == "lower"  # the numerator would only grow: the ratio is at least this
    assert ratio_bound(False, True) == "upper"
    assert ratio_bound(True, True) == "none"


def test_the_iqm_is_rlibles_and_scipys_to_the_last_bit():
    """statistics.iqm is the fast path of rliable's aggregate_iqm (SciPy's trim_mean) inside every bootstrap: the same
    floats on random values, ties, integer values and every size from 1 run up, along no axis and along one."""
    from scipy import stats

    from sb3_mac.experiments.statistics import iqm

    rng = np.random.default_rng(0)
    for n in range(1, 40):
        for values in (rng.lognormal(8, 2, n), rng.integers(1, 6, n).astype(float) * 1000.0, rng.integers(0, 9, n)):
            assert iqm(values[:, None]) == metrics.aggregate_iqm(values[:, None]), (n, values)
        table = rng.lognormal(8, 2, (n, 5))
        assert np.array_equal(iqm(table, axis=0), stats.trim_mean(table, 0.25, axis=0))
    with pytest.raises(ValueError, match="no values"):
        iqm(np.array([]))


def test_the_performance_profiles_share_is_one_mean_per_tau():
    from sb3_mac.experiments.statistics import _share_at_most

    rng = np.random.default_rng(1)
    for n in (1, 2, 7, 10, 33):
        scores = np.where(rng.random((n, 1)) < 0.2, np.inf, rng.integers(1, 50, (n, 1)) * 1000.0)
        taus = np.linspace(0, 60_000, 61)
        assert np.array_equal(_share_at_most(scores, taus), np.array([np.mean(scores <= tau) for tau in taus]))


def test_the_bootstrap_cache_gives_the_same_floats_and_resamples_nothing_it_holds(tmp_path, monkeypatch):
    import json

    from rliable import library as rly

    from sb3_mac.experiments import statistics as st

    rng = np.random.default_rng(3)
    steps, other = rng.integers(1_000, 9_000, 10).astype(float), rng.integers(2_000, 9_000, 8).astype(float)
    sizes, curves = [25, 100, 400], rng.random((6, 3)) * 1e4 + 1.0

    def every_estimate():
        return (
            st.iqm_ci({"a": steps, "b": other}),
            st.iqm_ratio_ci(steps, other),
            st.median_ratio_ci(steps, other),
            st.scaling_exponent_ci(curves, sizes),
            st.scaling_exponent_difference_ci(curves, curves[::-1] + 5.0, sizes),
            {k: tuple(map(np.ndarray.tolist, v)) for k, v in st.iqm_curve_ci({"c": curves}).items()},
        )

    plain = every_estimate()
    cache = tmp_path / "bootstrap.json"
    with st.bootstrap_cache(cache):
        first = every_estimate()
    assert first == plain and len(json.loads(cache.read_text())) == 7  # one per group and estimate
    calls = []
    monkeypatch.setattr(rly, "get_interval_estimates", lambda *a, **k: calls.append(a) or 1 / 0)
    with st.bootstrap_cache(cache):
        assert every_estimate() == plain  # read back, bit for bit, with rliable never called
    assert calls == []
    with st.bootstrap_cache(cache), pytest.raises(ZeroDivisionError):
        st.iqm_ci({"a": steps + 1.0})  # other values: another key, so it resamples
    # a block keeps only the keys it used
    monkeypatch.undo()
    with st.bootstrap_cache(cache):
        st.iqm_ci({"a": steps})
    assert len(json.loads(cache.read_text())) == 1
    cache.write_text("[1, 2]")
    with pytest.raises(ValueError, match=r"bootstrap.json: not a bootstrap cache \(a list, not an object\)"):
        with st.bootstrap_cache(cache):
            pass
