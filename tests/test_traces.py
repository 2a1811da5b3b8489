"""The traces ablation: its runs (FosterAC winner mode, gamma and lambda over the paper's settings) and its table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fake_results import fake_result

from sb3_mac.experiments import Outcome
from sb3_mac.experiments.statistics import median_ratio_ci
from sb3_mac.experiments.traces import TRACES_GAMMAS, TRACES_LAMBDAS, traces_specs, traces_table

ROOT = Path(__file__).resolve().parents[1]
TASK = ("CameraGrid-v0", (20, 20))


def test_traces_runs_are_the_papers_winner_row_with_gamma_and_lambda_set_each_pair_a_row_of_its_own():
    specs = traces_specs([TASK], range(3), 300_000, ROOT)
    assert len(specs) == len(TRACES_GAMMAS) * (1 + len(TRACES_LAMBDAS)) * 3
    pairs = {(dict(s.hyperparams)["gamma"], dict(s.hyperparams)["trace_decay"]) for s in specs}
    assert pairs == {(g, lam) for g in TRACES_GAMMAS for lam in (0.0, *TRACES_LAMBDAS)}
    assert len({s.label for s in specs}) == len(pairs)  # never grouped with each other nor with the plain defaults
    assert all(s.label.startswith("foster_ac_winner:defaults+") and s.config == "defaults" for s in specs)
    assert all("mode='winner'" in dict(s.hyperparams)["policy_kwargs"] for s in specs)
    assert {s.seed for s in specs} == {0, 1, 2} and all(s.grid == (20, 20) and s.stop_when_solved for s in specs)


def test_median_ratio_is_the_ratio_of_the_medians_with_a_ci_around_it():
    slow, fast = np.array([60_000, 62_000, 64_000, 70_000, 61_000]), np.array([30_000, 32_000, 34_000, 31_000, 90_000])
    ratio = median_ratio_ci(slow, fast)
    assert ratio.value == pytest.approx(62_000 / 32_000)
    assert ratio.low <= ratio.value <= ratio.high


def _table(steps: dict[tuple[float, float], list[int | None]]) -> str:
    """The table of made-up runs: (gamma, lambda) -> steps-to-solve of seeds 0..2 (None: unsolved)."""
    specs = traces_specs([TASK], range(3), 300_000, ROOT)
    results = []
    for spec in specs:
        params = dict(spec.hyperparams)
        if (params["gamma"], params["trace_decay"]) in steps:
            results.append(fake_result(spec, steps[(params["gamma"], params["trace_decay"])][spec.seed]))
    return traces_table(specs, Outcome(results, [], len(results), 0.0), 300_000)


def test_traces_table_gives_each_pairs_medians_their_ratio_and_the_verdict():
    g0, g1 = TRACES_GAMMAS[:2]
    lam = TRACES_LAMBDAS[0]
    text = _table(
        {
            (g0, 0.0): [20_000, 22_000, 24_000],
            (g0, lam): [25_000, 26_000, 28_000],
            (g1, 0.0): [60_000, 62_000, None],
            (g1, lam): [30_000, 32_000, 34_000],
        }
    )
    lines = text.splitlines()
    (slower,) = [line for line in lines if line.startswith(f"| CameraGrid-v0 20x20 | {g0} | {lam} |")]
    (faster,) = [line for line in lines if line.startswith(f"| CameraGrid-v0 20x20 | {g1} | {lam} |")]
    assert "| 3/3, 22,000 | 3/3, 26,000 | 0.85 [" in slower and slower.endswith("| no |")
    # The unsolved run counts as (at most) the budget: the median of 60k, 62k and it is 62k.
    assert "| 2/3, 62,000 | 3/3, 32,000 | 1.94 [" in faster and "| yes" in faster
    assert len([line for line in lines if line.startswith("| CameraGrid")]) == 2  # pairs without runs are left out
    (verdict,) = [line for line in lines if line.startswith("- CameraGrid-v0 20x20")]
    assert "largest cut is 1.94x [" in verdict and f"(gamma {g1}, lambda {lam})" in verdict
    assert "1 of the 2 pairs meet the aim" in verdict
    low = float(verdict.split("[")[1].split(",")[0])
    assert ("the CI lies above 1.5x" in verdict) == (low >= 1.5) == faster.endswith("| yes, CI above |")
    # Traces that only slow learning down fail the aim.
    only_slower = _table({(g0, 0.0): [20_000, 22_000, 24_000], (g0, lam): [25_000, 26_000, 28_000]})
    assert "no pair meets the aim" in only_slower


def test_a_cut_whose_ci_lies_above_the_aim_is_named_as_resolved():
    g, lam = TRACES_GAMMAS[-1], TRACES_LAMBDAS[-1]
    text = _table({(g, 0.0): [90_000, 91_000, 92_000], (g, lam): [30_000, 30_000, 31_000]})
    (verdict,) = [line for line in text.splitlines() if line.startswith("- CameraGrid-v0 20x20")]
    resolved = verdict.split("CI lies above 1.5x")[1]  # the pairs the verdict names after it
    assert f"gamma {g}, lambda {lam}" in resolved and "| yes, CI above |" in text
