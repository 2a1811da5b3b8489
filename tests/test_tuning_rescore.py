"""The tuning's second stage (``sb3_mac.experiments.tuning_rescore``): a study's best trials and its defaults, each run
again on fresh seeds at the comparison's budget as the config it would be written as, the choice made by the IQM of
those runs, kept in the study and written into the zoo config. A real FosterAC study on CameraGrid-v0 5x5."""

from __future__ import annotations

import optuna
import pytest
import yaml

from sb3_mac.experiments.learners import LEARNERS
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import load_result
from sb3_mac.experiments.tuning import RESCORED_ATTR, choice
from sb3_mac.experiments.tuning_configs import write_configs
from sb3_mac.experiments.tuning_report import rescoring_table, tuning_table
from sb3_mac.experiments.tuning_rescore import candidate_spec, candidates, rescore, score_runs
from sb3_mac.experiments.tuning_studies import TuningSettings, load_studies, tune

TASK = ("foster_ac_winner", "CameraGrid-v0:5x5")


def test_a_candidates_score_is_the_iqm_of_its_runs_with_unsolved_runs_at_the_budget():
    assert score_runs([1_000, 2_000, 3_000], 10_000) == (2_000.0, 2_000.0, 3)  # 3 runs: the IQM trims none
    assert score_runs([1_000, None, 3_000], 10_000) == pytest.approx((14_000 / 3, 14_000 / 3, 2))
    with pytest.raises(ValueError, match="top must be a positive number"):
        candidates(None, 0)


def test_rescoring_runs_the_best_trials_and_the_defaults_on_fresh_seeds_and_chooses_by_iqm(tmp_path):
    storage = tmp_path / "tuning.db"
    settings = TuningSettings(
        f"sqlite:///{storage}", storage, tmp_path, n_trials=3, n_timesteps=2_000, budget=4_000, chunk=3,
        n_startup_trials=1, seed=1000,
    )  # fmt: skip
    tune([TASK], settings, 0)
    study = load_studies([TASK], settings.storage)[TASK]
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    found = candidates(study, top=2)
    best_two = sorted(complete, key=lambda t: (t.value, t.number))[:2]
    assert [c.number for c in found[:-1]] == [t.number for t in best_two] and found[-1].source == "defaults"

    seeds = (2000, 2001)
    record = RunRecord(tmp_path / "rescore_runs.jsonl")
    kept = rescore({TASK: study}, settings, tmp_path / "rescore", workers=0, seeds=seeds, top=2, record=record)[TASK]
    assert kept["seeds"] == list(seeds) and kept["budget"] == 4_000 and len(kept["candidates"]) == len(found)
    for candidate, scored in zip(found, kept["candidates"]):
        specs = [candidate_spec(*TASK, candidate, seed, settings) for seed in seeds]
        assert {s.seed for s in specs} == set(seeds) and {s.n_timesteps for s in specs} == {4_000}
        runs = [load_result(next((tmp_path / "rescore").glob(f"*{spec.key}*"))) for spec in specs]
        assert scored["steps_to_solve"] == [r.steps_to_solve for r in runs]  # the kept numbers are the runs'
        assert (scored["iqm"], scored["restricted_mean"], scored["solved"]) == score_runs(
            scored["steps_to_solve"], 4_000
        )
    best = min(kept["candidates"], key=lambda c: (c["iqm"], c["restricted_mean"], c["source"] != "defaults"))
    assert kept["candidates"][kept["chosen"]] == best

    # The study keeps it, choice() takes it, and the zoo config written is the config that was rescored.
    study = load_studies([TASK], settings.storage)[TASK]
    # The tuning's document shows every candidate's runs, and the choice, in a table of its own.
    table = rescoring_table([TASK], {TASK: study}).splitlines()[2:]
    assert len(table) == len(found) and sum("**chosen**" in line for line in table) == 1
    for line, scored in zip(table, kept["candidates"]):
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        runs = ", ".join("unsolved" if v is None else f"{v:,}" for v in scored["steps_to_solve"])
        assert cells[4:8] == [
            runs,
            f"{scored['iqm']:,.0f}",
            f"{scored['restricted_mean']:,.0f}",
            f"{scored['solved']}/2",
        ]
    assert "**chosen**" in table[kept["chosen"]] and "by its rescoring" in tuning_table([TASK], {TASK: study})
    assert study.user_attrs[RESCORED_ATTR] == kept
    chosen = choice(study)
    assert chosen.rescored_candidate == best and chosen.source == best["source"] and chosen.number == best["number"]
    (tmp_path / "zoo_configs").mkdir()
    (path,) = write_configs({TASK: study}, settings, tmp_path)
    entry = yaml.safe_load(path.read_text())["CameraGrid-v0"]
    winner = found[kept["chosen"]]
    spec = candidate_spec(*TASK, winner, seeds[0], settings)
    written = {k: v for k, v in entry.items() if k not in ("env_kwargs", "n_envs", "n_timesteps", "policy")}
    assert {k: spec.hyperparams[k] for k in written if k != "policy_kwargs"} == {
        k: v for k, v in written.items() if k != "policy_kwargs"
    }
    assert "rescored on seeds 2000, 2001 at 4,000 env steps" in path.read_text()
    # A rescoring run again reuses every run: the outcome is the same.
    assert rescore({TASK: study}, settings, tmp_path / "rescore", workers=0, seeds=seeds, top=2)[TASK] == kept
    # So does one on another machine (a fresh folder) from the committed record alone: nothing is trained.
    elsewhere = tmp_path / "elsewhere"
    again = RunRecord(tmp_path / "rescore_runs.jsonl")
    assert len(again) == len(found) * len(seeds)
    assert rescore({TASK: study}, settings, elsewhere, workers=0, seeds=seeds, top=2, record=again)[TASK] == kept
    assert not [p for p in elsewhere.iterdir() if p.is_dir()]  # no run folder: every run came from the record
    # A trial finished after the rescoring that beats one it rescored makes it stale: the first stage's choice holds.
    first = complete[0]
    study.add_trial(optuna.trial.create_trial(params=first.params, distributions=first.distributions, value=-1.0))
    stale = choice(study)
    assert stale.rescored is None and stale.number == len(study.trials) - 1  # the new best trial, unrescored
    assert rescoring_table([TASK], {TASK: study}) == ""  # a stale rescoring is not shown as the choice
    assert LEARNERS[TASK[0]].config_path(tmp_path) == path


def test_a_trial_is_prunable_only_after_its_first_update():
    """The pruner sees no check before a trial's first update (PPO/A2C: one rollout of n_steps x n_envs; DQN:
    learning_starts), whatever the study's warm-up; before it the error is the initial policy's."""
    from sb3_mac.experiments.tuning_studies import first_update, objective

    assert first_update("ppo", {}, 8) == 2048 * 8 and first_update("ppo", {"n_steps": 64}, 8) == 512
    assert first_update("a2c", {}, 8) == 40 and first_update("dqn", {}, 1) == 100
    assert first_update("dqn", {"learning_starts": 0, "train_freq": 16}, 1) == 16
    assert first_update("foster_ac", {}, 1) == 1 and first_update("q_learning", {"learning_rate": 0.5}, 1) == 1

    settings = TuningSettings("sqlite:///:memory:", None, None, n_timesteps=3_000, n_warmup_steps=0)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.RandomSampler(seed=3))
    study.enqueue_trial({"n_steps": 128})  # one rollout: 128 x 8 envs = 1,024 env steps, so checks at 1,000 and below
    study.optimize(lambda trial: objective(trial, LEARNERS["a2c"], "CameraGrid-v0", (5, 5), settings), n_trials=1)
    (trial,) = study.trials
    assert trial.user_attrs["prunable_from"] == 1_024
    assert trial.intermediate_values and min(trial.intermediate_values) > 1_024, trial.intermediate_values


def test_the_tuning_plans_every_chunk_at_once_so_no_worker_waits_for_another_studys_slow_chunk(tmp_path):
    """Round-robin over the studies, every round planned up front from the storage: an existing study's shares sum
    to the trials it lacks, a new study gets one job (it runs the defaults first) and is planned again after, and
    a study's jobs have indices of their own (samplers seeded apart where two run at once)."""
    from sb3_mac.experiments.tuning_studies import DEFAULTS_ATTR, chunk_jobs

    settings = TuningSettings(f"sqlite:///{tmp_path / 's.db'}", tmp_path / "s.db", tmp_path, n_trials=8, chunk=2)
    old, new = ("a2c", "CameraGrid-v0:5x5"), ("ppo", "CameraGrid-v0:5x5")
    study = optuna.create_study(study_name=LEARNERS["a2c"].study_name("CameraGrid-v0", (5, 5)),
                                storage=settings.storage)  # fmt: skip
    study.set_user_attr(DEFAULTS_ATTR, {"score": 1.0})
    study.add_trial(optuna.trial.create_trial(value=3.0))  # 1 of 8 finished: 7 lacking
    jobs = [(label, share, index) for label, _, share, _, index in chunk_jobs([old, new], settings, 2, None)]
    assert jobs == [("a2c", 2, 0), ("ppo", 0, 0), ("a2c", 2, 1), ("a2c", 2, 2), ("a2c", 1, 3)]  # ppo: defaults only
    next_round = chunk_jobs([old, new], settings, 2)  # the next round alone: as a round was planned before
    assert [(label, share) for label, _, share, *_ in next_round] == [("a2c", 2), ("ppo", 0)]
    # Handed out lazily: once every planned chunk is out, a new study whose defaults ran since is planned in full.
    from sb3_mac.experiments.tuning_studies import _jobs

    lazy = _jobs([old, new], settings, 2)
    first = [next(lazy) for _ in jobs]
    assert [(label, share) for label, _, share, *_ in first] == [(label, share) for label, share, _ in jobs]
    ppo = optuna.create_study(study_name=LEARNERS["ppo"].study_name("CameraGrid-v0", (5, 5)),
                              storage=settings.storage)  # fmt: skip
    ppo.set_user_attr(DEFAULTS_ATTR, {"score": 1.0})  # as its defaults-only job would have left it
    rest = [(label, share, index) for label, _, share, _, index in lazy]
    assert rest == [("ppo", 2, 0), ("ppo", 2, 1), ("ppo", 2, 2), ("ppo", 2, 3)]  # 8 trials, chunks of 2
