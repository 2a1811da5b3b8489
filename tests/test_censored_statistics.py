"""Runs that never solve within the budget are censored: their steps-to-solve is only known to exceed it. What the
comparison may then say of an IQM, a median and a ratio (``sb3_mac.experiments.statistics``), against numbers
worked by hand."""

from __future__ import annotations

import numpy as np
import pytest
from rliable import metrics

from sb3_mac.experiments.statistics import (
    iqm_ci,
    iqm_is_bound,
    iqm_ratio_ci,
    km_median,
    km_median_is_bound,
    median_ratio_ci,
    ratio_bound,
    restricted_mean,
)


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
    # Exactly half solved and none after: S is 0.5 from the fifth solve to the budget; the median is at least 500
    # (splitting the flat stretch would need a solve past the budget), and says so; a later solve makes it exact.
    half = ([100, 200, 300, 400, 500] + [1000] * 5, [True] * 5 + [False] * 5)
    assert km_median(*half) == 500 and km_median_is_bound(*half)
    assert km_median([100, 200, 1000, 1500], [True, True, False, True]) == 200
    assert not km_median_is_bound([100, 200, 1000, 1500], [True, True, False, True])
    assert not km_median_is_bound([100, 200, 300, 1000, 1000], [True, True, True, False, False])
    assert not km_median_is_bound([1000, 1000], [False, False])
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
    # other estimator code (this module's source, or a library version) is another key too
    monkeypatch.setattr(st, "estimator_key", lambda: "another version of the estimators")
    with st.bootstrap_cache(cache), pytest.raises(ZeroDivisionError):
        st.iqm_ci({"a": steps})
    # a block keeps only the keys it used
    monkeypatch.undo()
    with st.bootstrap_cache(cache):
        st.iqm_ci({"a": steps})
    assert len(json.loads(cache.read_text())) == 1
    cache.write_text("[1, 2]")
    with pytest.raises(ValueError, match=r"bootstrap.json: not a bootstrap cache \(a list, not an object\)"):
        with st.bootstrap_cache(cache):
            pass


BUDGET = 300_000.0
#: A baseline that solved every run, and a row of ours that solved 9 of 10 (its last run censored at the budget).
BASELINE = [150e3, 160e3, 170e3, 180e3, 190e3, 200e3, 210e3, 220e3, 240e3, 260e3]
OURS = [40e3, 45e3, 50e3, 55e3, 60e3, 65e3, 70e3, 80e3, 90e3]
CENSORED_LAST = [False] * 9 + [True]


def test_without_censored_runs_the_ratio_ci_is_the_plain_bootstrap():
    plain = iqm_ratio_ci(BASELINE, [*OURS, 95000.0])
    assert iqm_ratio_ci(BASELINE, [*OURS, 95000.0], 0, [False] * 10, [False] * 10) == plain
    assert median_ratio_ci(BASELINE, [*OURS, 95000.0], 0, None, [False] * 10) == median_ratio_ci(
        BASELINE, [*OURS, 95000.0]
    )
    with pytest.raises(ValueError, match=r"denominator_censored: expected one censored flag per run \(10\), got 9"):
        iqm_ratio_ci(BASELINE, [*OURS, 95000.0], 0, None, [False] * 9)


@pytest.mark.parametrize("ratio_ci", [iqm_ratio_ci, median_ratio_ci])
def test_a_censored_run_cannot_narrow_the_ratio_ci_whatever_its_true_value(ratio_ci):
    """An unsolved run's true steps-to-solve is anything above the budget. The CI with it flagged censored holds
    for each such value: its lower bound is at most the plain bootstrap's with the run at that value (ours in the
    denominator), its upper bound at least (ours in the numerator); so an aim read on the lower bound cannot pass
    on where the budget happens to sit."""
    censored_den = ratio_ci(BASELINE, [*OURS, BUDGET], 0, None, CENSORED_LAST)
    censored_num = ratio_ci([*OURS, BUDGET], BASELINE, 0, CENSORED_LAST, None)
    for true in (BUDGET, 2 * BUDGET, 4 * BUDGET, 100 * BUDGET):
        assert censored_den.low <= ratio_ci(BASELINE, [*OURS, true]).low
        assert censored_num.high >= ratio_ci([*OURS, true], BASELINE).high
    # the point is the ratio with the run at the budget, as before
    assert censored_den.value == ratio_ci(BASELINE, [*OURS, BUDGET]).value
    if ratio_ci is iqm_ratio_ci:  # the plain IQM's lower bound falls as the true value grows: the budget decided it
        assert ratio_ci(BASELINE, [*OURS, 4 * BUDGET]).low < ratio_ci(BASELINE, [*OURS, BUDGET]).low


def test_a_ratio_against_a_row_that_never_solved_is_only_a_bound():
    never = [BUDGET] * 10
    # the baseline never solved: the ratio is at least its lower bound, and has no upper bound
    ahead = iqm_ratio_ci(never, [*OURS, 95000.0], 0, [True] * 10, None)
    assert ahead.high == np.inf and 0 < ahead.low <= ahead.value
    # ours never solved: no lower bound, and the upper bound holds
    behind = iqm_ratio_ci(BASELINE, never, 0, None, [True] * 10)
    assert behind.low == 0.0 and behind.high >= iqm_ratio_ci(BASELINE, [10 * BUDGET] * 10).high


def test_a_censored_rows_iqm_ci_has_an_upper_bound_that_holds():
    rows = {"ours": [*OURS, BUDGET], "never": [BUDGET] * 6 + [1e3] * 4}
    censored = iqm_ci(rows, censored={"ours": CENSORED_LAST, "never": [True] * 6 + [False] * 4})
    plain = iqm_ci(rows)
    assert censored["ours"][:2] == plain["ours"][:2]  # the point and the lower bound hold as they are
    for true in (BUDGET, 10 * BUDGET):
        assert censored["ours"].high >= iqm_ci({"x": [*OURS, true]})["x"].high
    assert censored["never"].high == np.inf  # the censored runs fill the middle half: no upper bound


def test_an_unsolved_run_is_censored_at_the_fewest_steps_it_could_still_solve_at():
    from types import SimpleNamespace

    from sb3_mac.evaluation import first_solved_check
    from sb3_mac.experiments.learners import COMPARISON_RULE
    from sb3_mac.experiments.statistics import censoring_steps

    def run(timesteps, confirm):
        return SimpleNamespace(timesteps=list(timesteps), spec=SimpleNamespace(confirm_checks=confirm))

    schedule = COMPARISON_RULE.checks(300_000)
    # a run checked once more at the budget: a solve starting at 295,726 would be confirmed only past it
    assert censoring_steps(run([*schedule, 300_000], 2), 300_000) == 295_726
    assert censoring_steps(run(schedule, 2), 300_000) == 269_046  # no check at the budget itself
    assert censoring_steps(run([*schedule[:-1], 294_912, 300_032], 1), 300_000) == 294_912  # a check past it
    assert censoring_steps(run(schedule, 0), 300_000) == 300_000  # no confirmation: the budget
    assert censoring_steps(run([250, 500], 2), 300_000) == 300_000  # too few checks to place it
    # it is a lower bound: however the run would have gone on, its solve cannot start earlier
    rng = np.random.default_rng(0)
    steps = [*schedule, 300_000]
    for _ in range(200):
        flags = list(rng.random(len(steps)) < 0.7)
        if first_solved_check(steps, flags, 2, 300_000) is not None:
            continue
        later = [*steps, 330_000, 360_000]  # two more checks past the budget, both solved
        solve = first_solved_check(later, [*flags, True, True], 2)
        assert solve >= censoring_steps(run(steps, 2), 300_000)
    # and the bound is tight: a run whose checks from there on are all solved solves exactly there
    cut = steps.index(295_726)
    flags = [False] * cut + [True] * (len(steps) - cut)
    assert first_solved_check(steps, flags, 2, 300_000) is None
    assert first_solved_check([*steps, 330_000], [*flags, True], 2) == censoring_steps(run(steps, 2), 300_000)
    with pytest.raises(ValueError, match="confirm_checks must be >= 0, got -1"):
        censoring_steps(run(steps, -1), 300_000)


def test_an_aim_is_read_only_on_a_ci_and_only_on_one_that_censoring_cannot_narrow():
    from sb3_mac.experiments.comparison_report import Aim, aim_outcome

    def row(values, censored):
        return {"n": len(values), "planned": len(values), "legacy": False, "steps_values": np.asarray(values),
                "steps_censored": np.asarray(censored), "steps_bound": iqm_is_bound(sum(censored), len(values)),
                "cpu_median": 1.0, "steps": iqm_ci({"x": values})["x"]}  # fmt: skip

    aim = Aim("ours", "base", 1.0, strict=True)
    one = {"ours": row([1_000.0], [False]), "base": row([1_010.0], [False])}
    met, line = aim_outcome(one, aim)
    assert met is None and "fewer than 2 runs" in line  # one run each: no CI, so no verdict
    # 9 of 10 of ours solved: at the budget its last run would let the aim pass; as a censored run it cannot
    summary = {"ours": row([*OURS, BUDGET], CENSORED_LAST), "base": row(BASELINE, [False] * 10)}
    assert aim_outcome({**summary, "ours": row([*OURS, BUDGET], [False] * 10)}, aim)[0] is True
    met, line = aim_outcome(summary, aim)
    assert met is False and "**not met**" in line
