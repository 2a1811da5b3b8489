"""The one solve rule and its parameters (:class:`sb3_mac.evaluation.SolveRule`): the checks' schedule, 3
consecutive solved checks, post-solve unlearning; the comparison's verdict rows under it, the other rows as they
were recorded; and the tuning of the learners a verdict reads (the comparison's budget, PPO's training envs)."""

from __future__ import annotations

import itertools

import optuna
import pytest
from fake_results import tiny

from sb3_mac.evaluation import (
    SolveRule,
    checks_after_solve,
    done_after_solve,
    first_solved_check,
    unlearned_after_solve,
)
from sb3_mac.experiments import RunSpec, comparison, run, tuning_configs, tuning_studies
from sb3_mac.experiments.learner_runs import row_spec
from sb3_mac.experiments.learners import (
    BUDGET,
    COMPARISON_RULE,
    LEARNERS,
    LEGACY_RULE,
    is_verdict_row,
    row_rule,
)
from sb3_mac.experiments.spec import rule_fields
from sb3_mac.experiments.tuning import Choice


def test_the_comparisons_schedule_is_every_250_steps_to_5000_then_spacings_growing_by_a_tenth():
    checks = COMPARISON_RULE.checks(BUDGET)
    assert checks[:20] == list(range(250, 5001, 250))
    spacings = [b - a for a, b in itertools.pairwise(checks[19:])]
    assert spacings[:4] == [275, 302, 333, 366]  # 250 * 1.1, * 1.1^2, ... rounded
    assert all(1.05 < b / a < 1.15 for a, b in itertools.pairwise(spacings[5:]))
    assert checks[-1] <= BUDGET < checks[-1] + round(spacings[-1] * 1.1) + 1
    # the legacy rule, as the comparison's runs were recorded: every 1,000 below 20,000, every 5,000 after
    legacy = LEGACY_RULE.checks(BUDGET)
    assert legacy[:20] == list(range(1000, 20_001, 1000)) and legacy[20:23] == [25_000, 30_000, 35_000]
    with pytest.raises(ValueError, match="late_growth must be a number in"):
        SolveRule(late_growth=0.9)
    with pytest.raises(ValueError, match="confirm_checks must be an integer >= 0, got -1"):
        SolveRule(confirm_checks=-1)


def test_a_run_is_checked_on_its_rules_schedule(tmp_path):
    spec = tiny(coarse_eval_from=300, eval_growth=2.0)
    result = run(spec, tmp_path)
    # 100, 200, 300, then spacings 200, 400 (the next, 800, would pass the budget): the last check is the final model
    assert result.timesteps == (100, 200, 300, 500, 900, 1500)
    assert spec.solve_rule.checks(1500) == [100, 200, 300, 500, 900]
    # a spec's rule and the rule's spec fields are one another's
    assert RunSpec(**{**tiny().as_dict(), **rule_fields(COMPARISON_RULE)}).solve_rule == COMPARISON_RULE
    # fields at their defaults are left out of the spec's dict, so runs recorded before them keep their keys
    assert not {"eval_growth", "post_solve_checks", "coarse_eval_freq"} & set(tiny().as_dict())
    assert spec.as_dict()["eval_growth"] == 2.0 and RunSpec.from_dict(spec.as_dict()) == spec
    with pytest.raises(ValueError, match=r"RunSpec.eval_growth must be a number in \[1, 10\), got 0.5"):
        tiny(eval_growth=0.5)


def test_three_consecutive_checks_and_unlearning_after_the_solve():
    steps = [1, 2, 3, 4, 5, 6, 7, 8, 9]
    solved = [False, True, True, False, True, True, True, False, True]
    # 3 consecutive: checks 5, 6, 7; the first solved check (2) was not confirmed
    assert first_solved_check(steps, solved, confirm_checks=2) == 5
    assert first_solved_check(steps, solved, confirm_checks=1) == 2
    # after the solve's last confirming check: check 7 for the 3-check rule, check 2 for the 1-check rule
    assert checks_after_solve(steps, solved, confirm_checks=2) == 2
    assert checks_after_solve(steps, solved) == 7
    assert checks_after_solve(steps, solved, budget=4) == 2
    assert checks_after_solve(steps, solved, confirm_checks=2, budget=6) is None  # not solved within the budget
    # the 3-check rule: unsolved at check 8, the first check after the solve's confirmation
    assert unlearned_after_solve(steps, solved, 1, confirm_checks=2) is True
    # the bare rule: unsolved at check 4, the second after the solve (2): unlearned over 2 checks, not over 1
    assert unlearned_after_solve(steps, solved, 2) is True
    assert unlearned_after_solve(steps, solved, 1) is False
    # a check unsolved before the solve is not unlearning (the rule already counted it: the solve came later) ...
    early = [True, False, True, True, True, True, True]
    assert unlearned_after_solve(steps[:7], early, 2, confirm_checks=2) is False
    # ... a run that never solved by the rule has nothing to unlearn, solved checks or not ...
    assert unlearned_after_solve(steps, [False] * 9, 5) is None
    assert unlearned_after_solve(steps[:4], [True, True, False, True], 5, confirm_checks=2) is None
    # ... and a solve confirmed at the last check shows nothing either; fewer checks than asked: those made
    assert unlearned_after_solve(steps[:5], [False, False, True, True, True], 5, confirm_checks=2) is None
    assert unlearned_after_solve([1, 2, 3], [True, True, True], 5) is False
    with pytest.raises(ValueError, match="post_solve_checks must be an integer >= 1, got 0"):
        unlearned_after_solve(steps, solved, 0)
    with pytest.raises(ValueError, match="confirm_checks must be >= 0, got -1"):
        checks_after_solve(steps, solved, confirm_checks=-1)


def test_a_run_goes_on_for_its_post_solve_checks_then_stops(tmp_path):
    spec = tiny(n_timesteps=30_000, eval_freq=250, confirm_checks=2, post_solve_checks=4, stop_when_solved=True)
    result = run(spec, tmp_path)
    assert result.solved and result.num_timesteps < 30_000
    flags = [e <= 0.05 and s == 1.0 for e, s in zip(result.error, result.success_rate)]
    solve = result.timesteps.index(result.steps_to_solve)
    assert all(flags[solve : solve + 3])
    # stopped at the check where 4 checks had followed the solve's last confirming check (its second)
    assert len(result.timesteps) - 1 == solve + 2 + 4
    assert result.unlearned is (not all(flags[solve + 3 :]))
    legacy = run(tiny(n_timesteps=30_000, eval_freq=250, confirm_checks=1, stop_when_solved=True), tmp_path)
    assert legacy.unlearned is None  # not measured without post-solve checks


def test_the_verdict_rows_run_under_the_comparisons_rule_and_the_others_keep_theirs(tmp_path):
    assert is_verdict_row("foster_ac_winner", "defaults", (20, 20)) and is_verdict_row("rmax", "tuned", (64, 48))
    assert is_verdict_row("dqn", "tuned", (64, 48)) and is_verdict_row("ppo", "tuned", (33, 25))
    assert not is_verdict_row("ppo", "tuned", (64, 48))
    # a tuned row is read against its defaults on the tuning grids, under the same rule; nowhere else
    for label in ("dqn", "ppo"):
        assert is_verdict_row(label, "defaults", (20, 20)) and is_verdict_row(label, "defaults", (21, 21))
        assert not is_verdict_row(label, "defaults", (33, 25)) and not is_verdict_row(label, "defaults", (64, 48))
    assert not is_verdict_row("a2c", "tuned", (20, 20)) and not is_verdict_row("ppo_placecells", "tuned", (20, 20))
    assert not is_verdict_row("a2c", "defaults", (20, 20))
    assert not is_verdict_row("foster_ac_winner", "defaults", (20, 20), {"gamma": 0.9})  # a traces variant
    assert row_rule("ppo", "defaults", (33, 25)) == LEGACY_RULE and row_rule("q_lambda", "defaults", (5, 5)) == (
        COMPARISON_RULE
    )
    assert row_rule("ppo", "defaults", (20, 20)) == COMPARISON_RULE
    spec = row_spec(LEARNERS["a2c"], "defaults", "CameraGrid-v0", (20, 20), 0, BUDGET, tmp_path)
    assert spec.solve_rule == LEGACY_RULE and spec.confirm_checks == 1 and spec.eval_freq == 1000
    spec = row_spec(LEARNERS["q_learning"], "defaults", "CameraGrid-v0", (20, 20), 0, BUDGET, tmp_path)
    assert spec.solve_rule == COMPARISON_RULE
    # verdict rows get the main grids' seeds at 33x25 too; the others keep --seeds-elsewhere there
    settings = comparison.ComparisonSettings(
        sections=("comparison",), pairs=(("foster_ac_winner", "defaults"), ("a2c", "defaults")),
        envs=("NavigationGrid-v0:33x25",), seeds=4, seeds_elsewhere=2,
    )  # fmt: skip
    plan = comparison.plan_comparison(settings, tmp_path)
    seeds = {
        label: sum(s.label == label for s in plan.specs) for label in ("foster_ac_winner:defaults", "a2c:defaults")
    }
    assert seeds == {"foster_ac_winner:defaults": 4, "a2c:defaults": 2}


def test_the_summary_says_which_rule_a_row_ran_under_and_how_many_runs_unlearned(tmp_path):
    ours = run(
        tiny(n_timesteps=30_000, eval_freq=250, confirm_checks=2, post_solve_checks=4, stop_when_solved=True), tmp_path
    )
    old = run(tiny(n_timesteps=30_000, eval_freq=250, confirm_checks=1, stop_when_solved=True), tmp_path)
    summary = comparison.summarise({"x:defaults": [ours], "y:defaults": [old]}, 30_000, "x:defaults")
    assert summary["y:defaults"]["legacy"] and summary["y:defaults"]["unlearned"] is None
    # tiny()'s other fields are not the comparison rule's, so it reads as legacy; its unlearning is still counted
    assert summary["x:defaults"]["unlearned"] == (int(bool(ours.unlearned)), 1)
    from sb3_mac.experiments.comparison_report import rule_text

    assert rule_text({"legacy": True}) == "legacy (1 confirming check)"
    assert rule_text({"legacy": False, "unlearned": (2, 9)}) == "3 consecutive; 2/9"


def test_ppo_tunes_its_training_envs_and_its_config_keeps_the_chosen_ones():
    ppo = LEARNERS["ppo"]
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    seen = set()
    for _ in range(30):
        trial = study.ask()
        hyperparams = tuning_studies.sampled_hyperparams(ppo, None, trial)
        assert "n_envs" not in hyperparams  # not a constructor argument
        seen.add(tuning_studies.trial_n_envs(ppo, trial.params))
        study.tell(trial, 0.0)
    assert seen == {1, 4, 8}
    params = study.trials[0].params
    assert "n_envs" not in tuning_studies.sampled_hyperparams(ppo, params, None)
    settings = tuning_studies.TuningSettings(storage="sqlite://", storage_path=None, log_folder=None)
    chosen = Choice("trial", 1.0, None, 0.0, 0, params)
    entry = tuning_configs.chosen_entry(ppo, chosen, "CameraGrid-v0", (20, 20), settings)
    assert entry["n_envs"] == params["n_envs"] and entry["n_timesteps"] == BUDGET
    defaults = tuning_configs.chosen_entry(ppo, Choice("defaults", 1.0, None, 0.0), "CameraGrid-v0", (20, 20), settings)
    assert defaults["n_envs"] == 1 == tuning_studies.defaults_n_envs(ppo)  # SB3's default, the defaults row's
    assert tuning_studies.defaults_n_envs(LEARNERS["a2c"]) == 8  # A2C's envs are not tuned
    # trials are capped at the comparison's budget for a learner a verdict reads, at 100,000 (as run) otherwise
    assert settings.cap(ppo) == BUDGET and settings.cap(LEARNERS["a2c"]) == 100_000


def test_the_aims_are_read_on_the_ratio_cis_lower_bound_of_rows_under_the_comparisons_rule(tmp_path):
    from fake_results import fake_result

    from sb3_mac.experiments.comparison_report import AIMS, aim_outcome, aims_text
    from sb3_mac.experiments.learner_runs import learner_spec

    def runs(label, steps, seconds=1.0, rule=COMPARISON_RULE):
        specs = [
            learner_spec(LEARNERS[label], "CameraGrid-v0", (20, 20), seed, BUDGET, rule=rule) for seed in range(10)
        ]
        return [fake_result(spec, value, seconds) for spec, value in zip(specs, steps)]

    fast, slow = [1_000 + 10 * i for i in range(10)], [3_000 + 10 * i for i in range(10)]
    groups = {
        "foster_ac_winner:defaults": runs("foster_ac_winner", fast),
        "q_learning:tuned": runs("q_learning", slow),
        "q_lambda:tuned": runs("q_lambda", fast),  # as fast as ours: not "fewer" steps
        "foster_ac_planning_10:tuned": runs("foster_ac_planning_10", fast, seconds=5.0),
        "dqn:tuned": runs("dqn", slow, seconds=2.0, rule=LEGACY_RULE),
    }
    summary = comparison.summarise(groups, BUDGET, "foster_ac_winner:defaults")
    outcomes = {(aim.ours, aim.baseline): aim_outcome(summary, aim) for aim in AIMS}
    met, line = outcomes[("foster_ac_winner:defaults", "q_learning:tuned")]
    assert met is True and "IQM(q_learning:tuned) / IQM(foster_ac_winner:defaults) = 2.9" in line
    met, line = outcomes[("foster_ac_winner:defaults", "q_lambda:tuned")]
    assert met is False and "= 1.00 [" in line  # a ratio of 1: its lower bound is not above 1
    met, line = outcomes[("foster_ac_planning_10:tuned", "dqn:tuned")]
    assert met is None and "legacy rule" in line  # not read on a row recorded under the legacy rule
    met, line = outcomes[("foster_ac_planning_10:tuned", "dyna_q_10:tuned")]
    assert met is None and "dyna_q_10:tuned not run" in line
    assert aims_text(summary).count("- Aim:") == len(AIMS)
    # 3x fewer steps than tuned DQN, but more CPU per run: the aim with the CPU clause is not met
    groups["dqn:tuned"] = runs("dqn", slow, seconds=2.0)
    summary = comparison.summarise(groups, BUDGET, "foster_ac_winner:defaults")
    met, line = aim_outcome(summary, next(a for a in AIMS if a.cpu and a.ours == "foster_ac_planning_10:tuned"))
    assert met is False and "CPU per run (median) 5.0 s against 2.0 s" in line and "= 2.9" in line
    # ... and with half tuned DQN's CPU per run (read on the CI of the medians' ratio), it is met
    groups["foster_ac_planning_10:tuned"] = runs("foster_ac_planning_10", fast, seconds=1.0)
    summary = comparison.summarise(groups, BUDGET, "foster_ac_winner:defaults")
    met, line = aim_outcome(summary, next(a for a in AIMS if a.cpu and a.ours == "foster_ac_planning_10:tuned"))
    assert met is True and "a ratio of 0.50 [0.50, 0.50]" in line


def test_at_64x48_only_the_verdict_rows_run_with_ten_seeds(tmp_path):
    assert "CameraGrid-v0:64x48" in comparison.ENVS and "NavigationGrid-v0:64x48" in comparison.ENVS
    settings = comparison.ComparisonSettings(
        sections=("comparison",), envs=("CameraGrid-v0:64x48",), seeds=3, seeds_elsewhere=1,
        pairs=(("foster_ac_winner", "defaults"), ("rmax", "defaults"), ("ppo", "defaults"), ("a2c", "defaults")),
    )  # fmt: skip
    plan = comparison.plan_comparison(settings, tmp_path)
    counts = {label: sum(s.label == label for s in plan.specs) for label in {s.label for s in plan.specs}}
    assert counts == {"foster_ac_winner:defaults": 3, "rmax:defaults": 3}  # no legacy row, nor PPO, at 64x48
    assert all(s.solve_rule == COMPARISON_RULE for s in plan.specs)


def test_a_run_records_the_learners_own_updates_per_env_step_and_the_table_shows_them(tmp_path):
    from sb3_mac.experiments.comparison_report import table

    planning = run(tiny(n_timesteps=600, hyperparams={"planning_steps": 3}), tmp_path)
    dyna = run(tiny(algo="dyna_q", n_timesteps=600, hyperparams={"planning_steps": 4}), tmp_path)
    assert planning.updates_per_step == 4.0 and dyna.updates_per_step == 5.0  # 1 + n, counted by each learner
    assert RunSpec.from_dict(planning.spec.as_dict()) == planning.spec
    summary = comparison.summarise({"a:defaults": [planning], "b:defaults": [dyna]}, 600, "a:defaults")
    rows = [
        line for line in table(summary, "a:defaults").splitlines() if line.startswith("| a ") or line.startswith("| b ")
    ]
    assert [row.split("|")[-3].strip() for row in rows] == ["4.0", "5.0"]


def test_the_tiered_run_reuses_a_legacy_row_made_by_other_code_and_reruns_a_verdict_row(tmp_path, monkeypatch):
    import dataclasses

    from fake_results import fake_result

    from sb3_mac.experiments.record import RunRecord

    legacy = RunSpec(**{**tiny().as_dict(), **rule_fields(LEGACY_RULE), "stop_when_solved": True})
    verdict = RunSpec(
        **{**tiny(seed=1, n_timesteps=500).as_dict(), **rule_fields(COMPARISON_RULE), "stop_when_solved": True}
    )
    record = RunRecord(tmp_path / "runs.jsonl")
    for spec in (legacy, verdict):  # both recorded by other code
        record.add([dataclasses.replace(fake_result(spec, 700), code_key="made-by-older-code")])
    ran = []
    real = comparison.run_all
    monkeypatch.setattr(comparison, "run_all", lambda specs, *a, **k: ran.extend(specs) or real(specs, *a, **k))
    reusable = comparison.reusable_results([legacy, verdict], tmp_path / "runs", record)
    assert [r is not None for r in reusable] == [True, False]  # what --status reports is what the round does
    assert "To run: 1 runs of verdict rows (the comparison's solve rule) and 0 of legacy rows." in (
        comparison.status_table([legacy, verdict], reusable)
    )
    outcome = comparison.run_planned(comparison.Plan([legacy, verdict], []), tmp_path / "runs", record, 0, False)
    assert ran == [verdict]  # the verdict row reruns under today's code; the legacy row runs once, ever
    by_spec = {r.spec: r for r in outcome.results}
    assert by_spec[legacy].code_key == "made-by-older-code" and by_spec[verdict].code_key == verdict.code_key
    assert outcome.reused == 1 and not outcome.failures


def test_the_round_costs_read_the_verdict_runs_a_change_to_one_learner_reruns_from_the_record():
    """Summed from the record: the verdict rows' worker-hours against 12, and per learner module the runs a change
    to it reruns (by the import closure the run key hashes), their minutes on 2 cores against 90. Legacy rows are in
    neither; until every verdict run is recorded, no aim is read."""
    from fake_results import fake_result

    def verdict(algo, seed, minutes):
        spec = RunSpec(**{**tiny(algo=algo, seed=seed).as_dict(), **rule_fields(COMPARISON_RULE)})
        return fake_result(spec, 500, seconds=60 * minutes)

    q = [verdict("q_learning", seed, 50) for seed in range(3)]  # 150 worker-min: 75 min on 2 cores
    f = [verdict("foster_ac", seed, 200) for seed in range(2)]  # 400 worker-min: 200 min on 2 cores
    legacy = fake_result(RunSpec(**{**tiny(seed=9).as_dict(), **rule_fields(LEGACY_RULE)}), 500, seconds=36_000)
    results = [*q, *f, legacy]
    assert comparison.reruns_after([r.spec for r in results], "sb3_mac.tabular.q_learning") == [True] * 3 + [False] * 3
    text = comparison.round_costs(results, [r.spec for r in results])
    assert "9.2 worker-hours over 5 of their 5 planned runs (aim <= 12 worker-hours: met)" in text
    assert "`sb3_mac.tabular.q_learning` reruns 3 runs: 75 min on 2 cores (aim <= 90 min: met)" in text
    assert "`sb3_mac.foster_ac.foster_ac` reruns 2 runs: 200 min on 2 cores (aim <= 90 min: not met)" in text
    unfinished = comparison.round_costs(results[1:], [r.spec for r in results])
    assert (
        "over 4 of their 5 planned runs (aim <= 12 worker-hours: not read yet; the rest are still to run)" in unfinished
    )


def test_a_run_is_done_after_its_confirmed_solve_and_its_post_solve_checks_within_the_budget():
    steps = [100 * (i + 1) for i in range(10)]
    solved = [False, True, False, True, True, True, True, True, False, True]  # solved at 400 (3 in a row)
    # the confirming checks are 500 and 600; after them 700, 800, 900, 1000
    assert [done_after_solve(steps[:n], solved[:n], 2, 2, None) for n in range(6, 11)] == [
        False, False, True, True, True
    ]  # fmt: skip
    assert not done_after_solve(steps, solved, 2, 5, None)  # only 4 checks follow the confirmation
    assert done_after_solve(steps, solved, 2, 4, None)
    assert not done_after_solve(steps, solved, 2, 4, 900)  # the check at 1,000 is past the budget
    assert done_after_solve(steps[:6], solved[:6], 2, 0, None)  # no post-solve checks: done once confirmed
    assert not done_after_solve(steps[:5], solved[:5], 2, 0, None)  # not yet confirmed
    with pytest.raises(ValueError, match="post_solve_checks must be an integer >= 0, got -1"):
        done_after_solve(steps, solved, 2, -1, None)
