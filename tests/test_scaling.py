"""The runs of the scaling check and the comparison's scaling section: one way to build them, two readings."""

from __future__ import annotations

import dataclasses
import functools
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from fake_results import fake_result

from sb3_mac.experiments import Outcome, statistics
from sb3_mac.experiments.learner_runs import row_spec
from sb3_mac.experiments.learners import LEARNERS, is_foster_ac, parse_row
from sb3_mac.experiments.runner import RunFailure
from sb3_mac.experiments.scaling import exponent_table, exponent_verdicts, scaling_specs, seed_table, size_table
from sb3_mac.experiments.statistics import solve_values

ROOT = Path(__file__).resolve().parents[1]
ESTIMATE = re.compile(r"(-?\d+\.\d\d) \[(-?\d+\.\d\d), (-?\d+\.\d\d)\]")  # "1.00 [0.90, 1.10]"
SIZE = re.compile(r"\b\d+x\d+\b")


@pytest.fixture(autouse=True)
def few_resamples(monkeypatch):
    """Every run of a row at a size here takes the same steps, so every bootstrap resample is the data itself and
    each CI is its point, whatever the number of resamples: 50 give the same numbers as the library's 2,000 (which
    took 15-85 s a test on a loaded 2-core machine) and keep these tests in the fast tier."""
    fewer = functools.partial(statistics._interval_estimates, reps=50)
    monkeypatch.setattr(statistics, "_interval_estimates", fewer)


def _says(text: str, *facts: str) -> bool:
    """Whether ``text`` holds each of ``facts``: short fragments (names, the verdict words, counts), never a whole
    sentence, so that rewording the report's prose does not break a test while its facts are checked."""
    assert all(len(fact) <= 30 for fact in facts), [fact for fact in facts if len(fact) > 30]
    return all(fact in text for fact in facts)


def _estimates(text: str) -> list[tuple[float, float, float]]:
    """The estimates a line states, in order: each as (value, low, high)."""
    return [tuple(float(x) for x in found) for found in ESTIMATE.findall(text)]


def _sizes(text: str) -> list[str]:
    """The grid sizes a line names, in order ("10x10")."""
    return SIZE.findall(text)


def _cells(line: str) -> list[str]:
    """The cells of a Markdown table row."""
    return [cell.strip() for cell in line.strip().strip("|").split("|")]


def test_a_row_spec_is_labelled_by_its_row_and_overrides_make_a_row_of_their_own(tmp_path):
    (tmp_path / "zoo_configs").mkdir()
    entry = {"n_envs": 8, "n_timesteps": 300_000, "policy": "MlpPolicy", "learning_rate": 0.001}
    (tmp_path / "zoo_configs" / "ppo.yml").write_text(yaml.safe_dump({"CameraGrid-v0": entry}))
    ppo = LEARNERS["ppo"]

    defaults = row_spec(ppo, "defaults", "CameraGrid-v0", (5, 5), 3, 10_000, tmp_path)
    assert (defaults.label, defaults.config, defaults.n_envs, defaults.seed) == ("ppo:defaults", "defaults", 1, 3)
    tuned = row_spec(ppo, "tuned", "CameraGrid-v0", (5, 5), 3, 10_000, tmp_path)
    assert (tuned.label, tuned.n_envs, Path(tuned.config).name) == ("ppo:tuned", 8, "ppo.yml")
    assert row_spec(ppo, "tuned", "NavigationGrid-v0", (5, 5), 3, 10_000, tmp_path) is None  # no entry for the env

    changed = row_spec(ppo, "tuned", "CameraGrid-v0", (5, 5), 3, 10_000, tmp_path, {"gamma": 0.9})
    assert changed.label == "ppo:tuned+gamma=0.9" and dict(changed.hyperparams)["gamma"] == 0.9
    assert changed.key != tuned.key
    with pytest.raises(ValueError, match="'best'"):
        row_spec(ppo, "best", "CameraGrid-v0", (5, 5), 3, 10_000, tmp_path)


def test_rows_parse_or_name_the_bad_entry():
    assert parse_row("dqn_placecells:tuned") == ("dqn_placecells", "tuned")
    assert parse_row("foster_ac_population:shipped") == ("foster_ac_population", "shipped")
    for bad in ("dqn", "sac:tuned", "dqn:best"):
        with pytest.raises(ValueError, match=repr(bad)):
            parse_row(bad)


def test_fosterac_rows_are_told_by_their_learners_algorithm_with_or_without_overrides():
    assert [is_foster_ac(n) for n in ("foster_ac_winner:defaults", "foster_ac_population:tuned+gamma=0.9")] == [
        True,
        True,
    ]
    assert [is_foster_ac(n) for n in ("dqn:tuned", "ppo_placecells:defaults", "dqn_placecells:tuned+gamma=0.9")] == [
        False,
        False,
        False,
    ]
    with pytest.raises(ValueError, match="'sac:tuned'"):
        is_foster_ac("sac:tuned")


def test_scaling_specs_put_the_largest_grid_first_and_refuse_a_row_that_has_no_config(tmp_path):
    specs = scaling_specs(
        ["foster_ac_winner:defaults"], {"CameraGrid-v0": [(5, 5), (64, 48), (9, 7)]}, [0, 1], 1000, ROOT
    )
    assert [(s.grid, s.seed) for s in specs] == [
        ((64, 48), 0),
        ((64, 48), 1),
        ((9, 7), 0),
        ((9, 7), 1),
        ((5, 5), 0),
        ((5, 5), 1),
    ]
    assert all(s.label == "foster_ac_winner:defaults" for s in specs)
    with pytest.raises(ValueError, match="dqn:tuned has no config entry for CameraGrid-v0"):
        scaling_specs(["dqn:tuned"], {"CameraGrid-v0": [(5, 5)]}, [0], 1000, tmp_path)


def test_the_shipped_config_check_builds_the_runs_of_the_comparisons_scaling_section():
    """scripts/scaling_check.py's default row is a row of the comparison's scaling: the very same runs (same keys)."""
    from sb3_mac.experiments.comparison import SCALING_ROWS
    from sb3_mac.experiments.scaling import CHECK_ROWS

    assert set(CHECK_ROWS) <= set(SCALING_ROWS)
    grids = {"NavigationGrid-v0": [(21, 21)]}
    ours = scaling_specs(["foster_ac_population:shipped"], grids, [0], 300_000, ROOT)[0]
    theirs = row_spec(LEARNERS["foster_ac_population"], "shipped", "NavigationGrid-v0", (21, 21), 0, 300_000, ROOT)
    assert ours.key == theirs.key and Path(ours.config).name == "foster_ac.yml"  # the zoo's default FosterAC file
    tuned = row_spec(LEARNERS["foster_ac_population"], "tuned", "NavigationGrid-v0", (21, 21), 0, 300_000, ROOT)
    assert Path(tuned.config).name == "foster_ac_population.yml" and tuned.key != ours.key


def test_the_exponent_is_fitted_over_the_sizes_most_runs_solved_and_seed_table_shows_every_run():
    grids = [(5, 5), (10, 10), (20, 20), (64, 48)]
    specs = scaling_specs(["foster_ac_winner:defaults"], {"CameraGrid-v0": grids}, range(5), 10**6, ROOT)
    results = []
    for spec in specs:
        nodes = spec.grid[0] * spec.grid[1]
        solved = spec.grid != (64, 48) or spec.seed == 0  # 1/5 solve 64x48: out of the fit
        results.append(fake_result(spec, int(10 * nodes**1.5) if solved else None, seconds=0.01 * nodes))
    failure = RunFailure(specs[1], "ValueError: non-finite TD error", Path("log.txt"))
    outcome = Outcome(results[:1] + results[2:], [failure], 0, 0.0)

    text, panels = exponent_table(specs, outcome, 10**6)
    row = text.splitlines()[2].split(" | ")
    assert row[3] == "5x5, 10x10, 20x20"
    assert row[4].startswith("1.50 [1.50, 1.50]") and row[5].startswith("1.00 [1.00, 1.00]")
    solved_per_size = re.findall(r"(\d+x\d+): (\d+/\d+)", row[6])
    assert solved_per_size == [("5x5", "5/5"), ("10x10", "5/5"), ("20x20", "5/5"), ("64x48", "1/4")]
    assert list(panels) == ["steps-to-solve (env steps)", "time-to-solve (CPU s)"]  # the plot's y labels, with units
    points = panels["steps-to-solve (env steps)"]["foster_ac_winner:defaults CameraGrid-v0"]
    assert [(p[0], p[2]) for p in points] == [(25, True), (100, True), (400, True), (3072, False)]
    assert np.isclose(points[0][1].value, 10 * 25**1.5, rtol=1e-6)

    sizes = size_table(specs, outcome, 10**6).splitlines()
    header = _cells(sizes[0])
    assert _says(header[0], "CameraGrid-v0", "steps-to-solve") and header[1:] == ["5x5", "10x10", "20x20", "64x48"]
    assert _cells(sizes[2]) == [
        "foster_ac_winner:defaults",
        f"{int(10 * 25**1.5):,} (5/5)",
        f"{int(10 * 100**1.5):,} (5/5)",
        f"{int(10 * 400**1.5):,} (5/5)",
        "1,000,000 (1/4)",
    ]

    lines = seed_table(specs, outcome).splitlines()
    large = next(line for line in lines if "64x48" in line)
    assert _cells(large)[4].split(", ") == [f"{int(10 * 3072**1.5):,}", ">1,000,000", ">1,000,000", ">1,000,000"]
    assert "seed 1: ValueError: non-finite TD error" in large


def test_exponent_verdicts_compare_each_pair_over_the_sizes_both_rows_resolve():
    """FosterAC grows as nodes**1.0 from 10x10 to 33x25, the baseline as nodes**0.5 up to 33x25. A pair is
    refitted over the sizes both resolve: not 64x48, which the baseline does not solve (and where FosterAC's
    point lies off its line), nor 5x5, which FosterAC solves at the first check (its rule's first check)."""
    grids = [(5, 5), (10, 10), (20, 20), (33, 25), (64, 48)]
    specs = scaling_specs(["foster_ac_winner:defaults", "dqn:tuned"], {"CameraGrid-v0": grids}, range(5), 10**8, ROOT)
    specs += scaling_specs(["ppo:tuned"], {"CameraGrid-v0": [(5, 5), (10, 10)]}, range(5), 10**8, ROOT)
    planned = scaling_specs(["a2c:tuned"], {"CameraGrid-v0": [(5, 5)]}, range(5), 10**8, ROOT)  # none finished

    def steps(spec, exponent):
        nodes = spec.grid[0] * spec.grid[1]
        if spec.label == "foster_ac_winner:defaults":
            return (
                spec.eval_freq
                if spec.grid == (5, 5)
                else int(500 * nodes**exponent) * (10 if spec.grid == (64, 48) else 1)
            )
        return int(1000 * nodes**0.5) if spec.grid != (64, 48) else None

    def verdicts(exponent):
        results = [fake_result(spec, steps(spec, exponent), seconds=0.01) for spec in specs]
        return exponent_verdicts(specs + planned, Outcome(results, [], 0, 0.0), 10**8).splitlines()

    verdict, a2c, dqn, ppo = verdicts(1.0)  # the row's verdict, then one line per baseline
    assert _says(verdict, "CameraGrid-v0", "foster_ac_winner:defaults", "not met", "1 of 3")
    assert _says(a2c, "a2c:tuned", "not readable") and _estimates(a2c) == [] and "finished" in a2c
    assert _says(dqn, "dqn:tuned", "higher", "above 0") and _sizes(dqn) == ["10x10", "20x20", "33x25"]
    assert _estimates(dqn) == [(1.0, 1.0, 1.0), (0.5, 0.5, 0.5), (0.5, 0.5, 0.5)]  # ours, theirs, the difference
    assert _says(ppo, "ppo:tuned", "not readable") and _sizes(ppo) == ["10x10"] and _estimates(ppo) == []
    alone = [s for s in specs if s.label == "foster_ac_winner:defaults"]
    results = [fake_result(spec, steps(spec, 1.0), seconds=0.01) for spec in alone]
    (only,) = exponent_verdicts(alone, Outcome(results, [], 0, 0.0), 10**8).splitlines()
    assert _says(only, "foster_ac_winner:defaults", "not readable", "no baseline") and _estimates(only) == []
    lines = verdicts(0.3)
    assert _says(lines[0], "foster_ac_winner:defaults", "not readable yet", "0 of 3") and "not met" not in lines[0]
    assert _says(lines[2], "dqn:tuned", "lower", "below 0") and _sizes(lines[2]) == ["10x10", "20x20", "33x25"]
    (ours, _, _), theirs, (difference, _, high) = _estimates(lines[2])
    assert (ours, theirs, difference) == (0.3, (0.5, 0.5, 0.5), -0.2) and high < 0


def test_time_to_solve_is_training_cpu_time_and_a_run_without_it_is_named(tmp_path):
    spec = row_spec(LEARNERS["a2c"], "defaults", "CameraGrid-v0", (5, 5), 0, 10_000, tmp_path)
    solved, unsolved = fake_result(spec, 2_000, seconds=3.0), fake_result(spec, None, seconds=7.0)
    # The wall clock differs from the CPU time: the reading must be the CPU time's.
    solved = dataclasses.replace(solved, wall_clock_to_solve=30.0, train_wall_clock=(30.0,))
    steps, seconds = solve_values([solved, unsolved], budget=10_000)
    assert steps.tolist() == [2_000, 10_000] and seconds.tolist() == [3.0, 7.0]
    old = dataclasses.replace(solved, train_cpu_time=(), cpu_time_to_solve=None)
    with pytest.raises(ValueError, match=spec.key):
        solve_values([solved, old], budget=10_000)


def test_a_size_with_runs_still_to_finish_is_shown_but_left_out_of_the_fits():
    """dqn:tuned grows as nodes**0.5; at 33x25 only its two fastest seeds have finished. A fit over that size
    would need as many runs at every size; it is left out, and the exponent is the one of the finished sizes."""
    grids = [(5, 5), (10, 10), (20, 20), (33, 25)]
    specs = scaling_specs(["foster_ac_winner:defaults", "dqn:tuned"], {"CameraGrid-v0": grids}, range(5), 10**8, ROOT)
    results = [
        fake_result(s, int(1000 * (s.grid[0] * s.grid[1]) ** (0.5 if s.label == "dqn:tuned" else 1.0)), seconds=0.01)
        for s in specs
        if not (s.label == "dqn:tuned" and s.grid == (33, 25) and s.seed >= 2)
    ]
    outcome = Outcome(results, [], 0, 0.0)
    table, _ = exponent_table(specs, outcome, 10**8)
    dqn = next(line for line in table.splitlines() if "| dqn | tuned |" in line)
    cells = _cells(dqn)
    fitted = cells.index("5x5, 10x10, 20x20")  # the sizes of the fit, then its exponent
    assert _estimates(cells[fitted + 1]) == [(0.5, 0.5, 0.5)]
    assert "33x25: 2/2 (unfinished)" in dqn
    verdict = exponent_verdicts(specs, outcome, 10**8).splitlines()
    assert _says(verdict[1], "dqn:tuned", "higher", "above 0") and _sizes(verdict[1]) == ["5x5", "10x10", "20x20"]
    assert _estimates(verdict[1]) == [(1.0, 1.0, 1.0), (0.5, 0.5, 0.5), (0.5, 0.5, 0.5)]
    assert "(2/2)" in size_table(specs, outcome, 10**8)  # the size table shows the runs finished so far


def test_a_pair_is_refitted_over_an_unbroken_range_of_sizes():
    """FosterAC is above the first check at 5x5, at it at 10x10 and above it again from 20x20: the pair is
    fitted from 20x20 up, not over 5x5 and 20x20 with the size between left out."""
    grids = [(5, 5), (10, 10), (20, 20), (33, 25)]
    specs = scaling_specs(["foster_ac_winner:defaults", "dqn:tuned"], {"CameraGrid-v0": grids}, range(5), 10**8, ROOT)
    ours = {(5, 5): 2_000, (10, 10): None, (20, 20): 3_000, (33, 25): 6_000}  # None: at its rule's first check

    def steps(spec):
        nodes = spec.grid[0] * spec.grid[1]
        if spec.label == "foster_ac_winner:defaults":
            return ours[spec.grid] or spec.eval_freq
        return int(1000 * nodes**0.5)

    results = [fake_result(spec, steps(spec), seconds=0.01) for spec in specs]
    verdict = exponent_verdicts(specs, Outcome(results, [], 0, 0.0), 10**8).splitlines()
    assert _says(verdict[1], "dqn:tuned") and _sizes(verdict[1]) == ["20x20", "33x25"]


def test_exponents_show_no_negative_zero_and_ties_are_not_called_lower():
    from sb3_mac.experiments.scaling import _shown
    from sb3_mac.experiments.statistics import Estimate

    assert _shown(Estimate(-2.9e-16, -0.001, 0.004)) == "0.00 [0.00, 0.00]"
    grids = [(10, 10), (20, 20), (33, 25)]
    specs = scaling_specs(["foster_ac_winner:defaults", "dqn:tuned"], {"CameraGrid-v0": grids}, range(5), 10**8, ROOT)
    scale = {"foster_ac_winner:defaults": 2000, "dqn:tuned": 3000}  # the same exponent, 0.5, at other heights
    results = [fake_result(s, int(scale[s.label] * (s.grid[0] * s.grid[1]) ** 0.5), seconds=0.01) for s in specs]
    verdict = exponent_verdicts(specs, Outcome(results, [], 0, 0.0), 10**8).splitlines()
    assert _estimates(verdict[1])[:2] == [(0.5, 0.5, 0.5), (0.5, 0.5, 0.5)]
    assert _says(verdict[1], "the same to two decimals") and not _says(verdict[1], "lower")
    assert _says(verdict[0], "foster_ac_winner:defaults: met", "0 of 1")


def test_post_hoc_rows_are_said_to_be_at_most_the_baselines_not_to_meet_the_aim():
    grids = [(10, 10), (20, 20), (33, 25)]
    rows = ["foster_ac_winner:defaults", "foster_ac_population:shipped", "dqn:tuned"]
    specs = scaling_specs(rows, {"CameraGrid-v0": grids}, range(5), 10**8, ROOT)
    exponent = {"foster_ac_winner:defaults": 0.3, "foster_ac_population:shipped": 0.8, "dqn:tuned": 0.5}
    results = [fake_result(s, int(2000 * (s.grid[0] * s.grid[1]) ** exponent[s.label]), seconds=0.01) for s in specs]
    outcome = Outcome(results, [], 0, 0.0)
    chosen = exponent_verdicts(specs, outcome, 10**8, rows=["foster_ac_winner:defaults"], post_hoc=True).splitlines()
    assert _says(chosen[0], "foster_ac_winner:defaults", "at most every baseline's", "post hoc", "0 of 1")
    assert not _says(chosen[0], ": met")  # post hoc: never the aim's verdict
    assert not any("foster_ac_population:shipped:" in line for line in chosen)  # only the rows asked for
    above = exponent_verdicts(specs, outcome, 10**8, rows=["foster_ac_population:shipped"], post_hoc=True)
    first = above.splitlines()[0]
    assert _says(first, "foster_ac_population:shipped", "above a baseline's", "post hoc", "1 of 1")


def test_local_slopes_and_the_ratio_at_the_largest_grid():
    """FosterAC grows as nodes**1.0, tuned DQN as nodes**0.5 and does not solve 64x48 in 3 of 5 runs: the local
    slopes read 1.00 and 0.50 between each pair of sizes, and into 64x48, where DQN's IQM is only a lower bound,
    its slope is ">=" and the ratio over it "> x" (at least that many times fewer env steps for FosterAC)."""
    from sb3_mac.experiments.scaling import largest_size_ratios, local_slopes_table

    grids = [(10, 10), (20, 20), (64, 48)]
    specs = scaling_specs(["foster_ac_winner:defaults", "dqn:tuned"], {"CameraGrid-v0": grids}, range(5), 10**6, ROOT)

    def steps(spec):
        nodes = spec.grid[0] * spec.grid[1]
        if spec.label == "foster_ac_winner:defaults":
            return 100 * nodes
        return None if spec.grid == (64, 48) and spec.seed < 3 else int(1000 * nodes**0.5)

    outcome = Outcome([fake_result(spec, steps(spec), seconds=0.01) for spec in specs], [], 0, 0.0)
    lines = local_slopes_table(specs, outcome, 10**6).splitlines()
    ours = next(line for line in lines if line.startswith("| foster_ac_winner:defaults"))
    dqn = next(line for line in lines if line.startswith("| dqn:tuned"))
    assert _says(ours, "10x10 to 20x20: 1.00", "20x20 to 64x48: 1.00")
    assert _says(dqn, "10x10 to 20x20: 0.50", "20x20 to 64x48: >= ")
    (ratio,) = largest_size_ratios(specs, outcome, 10**6)
    assert _says(ratio, "CameraGrid-v0 64x48", "IQM(dqn:tuned) /", "foster_ac_winner:defaults", "= > ")
    low = float(ratio.split("= > ")[1].rstrip("."))
    assert 0 < low <= 10**6 / (100 * 3072) + 1e-9  # at most the budget over FosterAC's steps there


def test_the_ratio_at_the_largest_grid_reads_the_comparisons_ten_seeds_there():
    """The scaling rows have 5 seeds at 64x48; the comparison's verdict rows there have 10 (and rows the scaling
    section leaves out, as FosterAC with planning): the ratios read both, each spec once. Tuned DQN solves seeds
    0-4 only, so with its 10 runs its IQM is a lower bound and every ratio over it "> x"; with 5, an exact one."""
    from sb3_mac.experiments.comparison_report import scaling_section

    grids = {"CameraGrid-v0": [(20, 20), (64, 48)]}
    five = scaling_specs(["foster_ac_winner:defaults", "dqn:tuned"], grids, range(5), 10**6, ROOT)
    ten = scaling_specs(
        ["foster_ac_winner:defaults", "foster_ac_planning_10:defaults", "dqn:tuned"],
        {"CameraGrid-v0": [(64, 48)]}, range(10), 10**6, ROOT,
    )  # fmt: skip

    def steps(spec):
        if spec.label == "dqn:tuned":
            return None if spec.grid == (64, 48) and spec.seed >= 5 else 50_000
        return 10_000

    everything = list(dict.fromkeys([*five, *ten]))
    outcome = Outcome([fake_result(spec, steps(spec), seconds=0.01) for spec in everything], [], 0, 0.0)
    alone = scaling_section(five, outcome, 10**6, None)
    assert "IQM(dqn:tuned) / IQM(foster_ac_winner:defaults) = 5.00" in alone and "planning" not in alone
    both = scaling_section(five, outcome, 10**6, None, largest=[s for s in ten if s not in five])
    assert "IQM(dqn:tuned) / IQM(foster_ac_winner:defaults) = > " in both
    assert "IQM(dqn:tuned) / IQM(foster_ac_planning_10:defaults) = > " in both


def test_a_local_slope_between_sizes_under_different_solve_rules_says_so():
    """Tuned PPO is a verdict row (the comparison's rule) up to 33x25 and a legacy row above: the slope from
    33x25 to 48x36 mixes the two rules, and the table says so; the slopes within one rule do not."""
    from sb3_mac.experiments.scaling import local_slopes_table

    grids = {"CameraGrid-v0": [(20, 20), (33, 25), (48, 36)]}
    specs = scaling_specs(["ppo:tuned"], grids, range(3), 10**6, ROOT)
    assert len({s.solve_rule for s in specs if s.grid != (48, 36)}) == 1
    assert {s.solve_rule for s in specs if s.grid == (48, 36)} != {s.solve_rule for s in specs if s.grid == (33, 25)}
    outcome = Outcome([fake_result(spec, 100 * spec.grid[0] * spec.grid[1], seconds=0.01) for spec in specs], [], 0, 0)
    (line,) = [row for row in local_slopes_table(specs, outcome, 10**6).splitlines() if row.startswith("| ppo")]
    assert "20x20 to 33x25: 1.00;" in line and "33x25 to 48x36: 1.00 (the two sizes' solve rules differ)" in line
