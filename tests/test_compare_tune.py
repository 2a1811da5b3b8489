"""The comparison and the tuning: the evaluation schedule, the pruner's hook, the learners' configs,
the objective, the scaling exponent, and ``scripts/compare.py --quick`` / ``scripts/tune.py --quick`` end to end."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pytest
import torch as th
import yaml
from fake_results import tiny
from scipy import stats

from sb3_mac.experiments import RunSpec, comparison, comparison_report, run, tuning_configs, tuning_studies
from sb3_mac.experiments.learner_runs import learner_spec
from sb3_mac.experiments.learners import LEARNERS, policy_kwargs_text, policy_kwargs_value
from sb3_mac.experiments.statistics import scaling_exponent_ci, scaling_exponent_difference_ci
from sb3_mac.place_cells import PlaceCellExtractor

ROOT = Path(__file__).resolve().parents[1]


def _says(text: str, *facts: str) -> bool:
    """Whether ``text`` holds each of ``facts``: short fragments (numbers, names, a phrase), never a whole sentence,
    so that rewording the report's prose does not break the test while its numbers are checked."""
    assert all(len(fact) < 40 for fact in facts), [fact for fact in facts if len(fact) >= 40]
    return all(fact in text for fact in facts)


def _rows(text: str) -> list[list[str]]:
    """The cells of each Markdown table row in ``text``: a row is checked by its cells, not as one long line."""
    return [[cell.strip() for cell in line.strip()[1:-1].split("|")] for line in text.splitlines() if line[:1] == "|"]


def test_coarse_schedule_checks_every_eval_freq_then_every_coarse_freq(tmp_path):
    spec = tiny(coarse_eval_freq=500, coarse_eval_from=300)
    result = run(spec, tmp_path)
    assert result.timesteps == (100, 200, 300, 800, 1300, 1500)  # the last: the final model
    # Without a coarse schedule the spec's dict (and so its results key) is what it was before the option.
    assert "coarse_eval_freq" not in tiny().as_dict() and spec.as_dict()["coarse_eval_freq"] == 500
    assert RunSpec.from_dict(spec.as_dict()) == spec and tiny().key != spec.key
    with pytest.raises(ValueError, match="coarse_eval_freq"):
        tiny(coarse_eval_freq=-1)


def test_on_check_returning_false_stops_the_run_there(tmp_path):
    seen = []
    result = run(tiny(n_timesteps=5000), tmp_path, on_check=lambda steps, r: seen.append(steps) or steps < 300)
    assert seen == [100, 200, 300] and result.num_timesteps == 300 and result.timesteps == (100, 200, 300)


def test_policy_kwargs_round_trip_through_the_zoo_string():
    kwargs = {
        "net_arch": dict(pi=[64], vf=[64]),
        "activation_fn": th.nn.Tanh,
        "features_extractor_class": PlaceCellExtractor,
    }
    kwargs["features_extractor_kwargs"] = {"grid": (20, 20), "mode": "population"}
    text = policy_kwargs_text(kwargs)
    assert "th.nn.Tanh" in text and "__import__('sb3_mac').PlaceCellExtractor" in text
    assert policy_kwargs_value(text) == kwargs
    with pytest.raises(ValueError, match="policy_kwargs"):
        policy_kwargs_value("dict(net_arch=")


def test_a_placecell_learner_follows_the_env_grid_and_keeps_the_tuned_network():
    tuned = {"policy_kwargs": "dict(net_arch=[8], features_extractor_class=__import__('sb3_mac').PlaceCellExtractor, "
             "features_extractor_kwargs=dict(grid=(20, 20), mode='population'))", "gamma": 0.9}  # fmt: skip
    spec = learner_spec(LEARNERS["dqn_placecells"], "CameraGrid-v0", (64, 48), 0, 1000, config="x.yml", base=tuned)
    kwargs = policy_kwargs_value(dict(spec.hyperparams)["policy_kwargs"])
    assert kwargs["net_arch"] == [8] and kwargs["features_extractor_kwargs"]["grid"] == (64, 48)
    assert "gamma" not in dict(spec.hyperparams)  # a config's own values come from the config file
    # the comparison's rule unless another is asked for: 3 consecutive solved checks, 5 after the solve
    assert spec.confirm_checks == 2 and spec.post_solve_checks == 5 and spec.stop_when_solved
    assert spec.eval_freq == 250 and spec.eval_growth == 1.1 and spec.coarse_eval_from == 5000
    population = learner_spec(LEARNERS["foster_ac_population"], "CameraGrid-v0", (5, 5), 0, 1000)
    assert policy_kwargs_value(dict(population.hyperparams)["policy_kwargs"]) == {"mode": "population"}


def test_the_tuning_objective_ranks_solved_trials_by_steps_and_unsolved_ones_by_error():
    from sb3_mac.experiments.tuning import score

    cap = 100_000
    solved = [score(s, 0.0, cap) for s in (2_000, 50_000, cap)]
    unsolved = [score(None, e, cap) for e in (0.06, 1.0, 50.0, 1e9)]
    assert solved == [2_000, 50_000, cap] and solved[-1] < unsolved[0]
    assert unsolved == sorted(unsolved) and unsolved[-1] < 2 * cap and unsolved[1] == 1.5 * cap


def test_scaling_exponent_is_the_power_law_slope():
    nodes = np.array([25, 100, 400, 2500])
    exact = scaling_exponent_ci(np.tile(7 * nodes**1.3, (5, 1)), nodes)
    assert exact.value == pytest.approx(1.3) and exact.low == pytest.approx(1.3) and exact.high == pytest.approx(1.3)
    noisy = 7 * nodes**1.3 * np.exp(np.random.default_rng(0).normal(0, 0.2, (5, 4)))
    estimate = scaling_exponent_ci(noisy, nodes)
    by_hand = np.polyfit(np.log(nodes), np.log(stats.trim_mean(noisy, 0.25, axis=0)), 1)[0]
    assert estimate.value == pytest.approx(by_hand) and estimate.low < estimate.value < estimate.high
    assert abs(estimate.value - 1.3) < 0.15
    with pytest.raises(ValueError, match="two different sizes"):
        scaling_exponent_ci(np.ones((5, 1)), [25])
    with pytest.raises(ValueError, match="> 0"):
        scaling_exponent_ci(np.zeros((5, 2)), [25, 100])


@pytest.mark.slow
def test_the_difference_of_two_exponents_has_its_own_ci():
    nodes = np.array([25, 100, 400, 2500])
    exact = scaling_exponent_difference_ci(np.tile(nodes**1.3, (5, 1)), np.tile(nodes**0.5, (3, 1)), nodes)
    assert exact == pytest.approx((0.8, 0.8, 0.8))  # rows of 5 and 3 runs: each is resampled on its own
    rng = np.random.default_rng(0)
    ours, theirs = (nodes**b * np.exp(rng.normal(0, 0.3, (5, 4))) for b in (1.0, 0.6))
    difference = scaling_exponent_difference_ci(ours, theirs, nodes)
    points = scaling_exponent_ci(ours, nodes).value - scaling_exponent_ci(theirs, nodes).value
    assert difference.value == pytest.approx(points) and difference.low < difference.value < difference.high
    assert difference.low > 0  # 0.4 apart, with this noise: the CI of the difference lies above 0
    same = scaling_exponent_difference_ci(ours, ours, nodes)
    assert same.value == pytest.approx(0.0) and same.low < 0 < same.high
    with pytest.raises(ValueError, match="two different sizes"):
        scaling_exponent_difference_ci(ours, theirs[:, :1], nodes)


def _quick(name: str, tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """``scripts/<name>.py --quick``; its temporary folders (tune's storage and runs) go under ``tmp_path``."""
    command = [sys.executable, str(ROOT / "scripts" / f"{name}.py"), "--quick", "--workers", "0", *args]
    env = dict(os.environ, TMPDIR=str(tmp_path))
    return subprocess.run(command, capture_output=True, text=True, timeout=240, env=env)


@pytest.mark.slow
@pytest.mark.integration
def test_compare_quick_runs_end_to_end(tmp_path):
    out = _quick("compare", tmp_path, "--log-folder", str(tmp_path), "--no-tensorboard")
    assert out.returncode == 0, out.stderr[-3000:]
    report = out.stdout
    assert "## CameraGrid-v0 5x5" in report and "## Scaling with the grid" in report
    assert "| foster_ac_winner | defaults | 2/2 " in report  # FosterAC solves 5x5 within 3,000 steps
    assert "| foster_ac_population | tuned |" in report and "| a2c | defaults |" in report
    assert any(row[:3] == ["CameraGrid-v0", "foster_ac_winner", "defaults"] for row in _rows(report))
    assert "## Eligibility traces" in report and "| CameraGrid-v0 5x5 | 0.9 | 0.8 | 1/1, " in report
    assert "## Place-cell width and scaling" in report
    wider = [row for row in _rows(report) if row[:2] == ["CameraGrid-v0", "foster_ac_population"]]
    assert any(_says(row[2], "shipped+", "mode='population'", "sigma=3.2") for row in wider)
    # Every run here was made now, with this checkout's code, and the report says so: one code version, counted.
    version = r"git:[0-9a-f]{12}(?:\+dirty)?|sb3-mac [^\s:]+"
    made_with = re.findall(rf"({version}): (\d+)", report)
    assert len(made_with) == 1 and int(made_with[0][1]) > 0 and "not kept" not in report, made_with

    # Its comparison section on a local Ray instance of 2 CPUs: every run's result equal to the local pool's, bit for
    # bit (one section: test_ray_executor.py holds the executor itself to the local pool on its own runs).
    command = [sys.executable, str(ROOT / "scripts" / "compare.py"), "--quick", "--no-tensorboard", "--executor", "ray",
               "--sections", "comparison"]  # fmt: skip
    on_ray = subprocess.run(
        [*command, "--workers", "2", "--log-folder", str(tmp_path / "ray")], capture_output=True, text=True, timeout=400
    )
    assert on_ray.returncode == 0, on_ray.stderr[-3000:]
    assert "on RayExecutor(a local instance of 2 CPU(s))" in on_ray.stdout
    local, ray = _results(tmp_path / "quick"), _results(tmp_path / "ray" / "quick")
    assert len(local) >= 20 and len(ray) >= 6 and ray.keys() < local.keys()
    for key, result in ray.items():
        assert [result[name] for name in CURVE] == [local[key][name] for name in CURVE], key


#: What a run's result holds that the executor must not change: steps-to-solve and the whole curve.
CURVE = ("steps_to_solve", "timesteps", "error", "success_rate", "num_timesteps", "code_key")


def _results(folder: Path) -> dict[str, dict]:
    """Every finished run's ``result.json`` in a results folder, by run key."""
    return {path.parent.name: json.loads(path.read_text()) for path in folder.glob("*/result.json")}


@pytest.mark.slow
@pytest.mark.integration
def test_tune_quick_runs_two_trials_and_reports_them(tmp_path):
    out = _quick("tune", tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    (row,) = [line for line in out.stdout.splitlines() if line.startswith("| a2c | CameraGrid-v0:5x5 | 2 (")]
    assert row.split(" | ")[-2] != "not run"  # the study scored the defaults too


def test_grid_and_task_entries_parse_or_name_the_bad_text():
    from sb3_mac.experiments.learners import parse_grid, parse_task

    assert parse_grid("64x48") == (64, 48)
    assert parse_task("NavigationGrid-v0:21X21") == ("NavigationGrid-v0", (21, 21))
    with pytest.raises(ValueError, match=r"NXxNY.*'64-48'"):
        parse_grid("64-48")
    with pytest.raises(ValueError, match=r"at least 2 nodes per axis.*'1x5'"):
        parse_grid("1x5")
    with pytest.raises(ValueError, match=r"CameraGrid-v0:20x20, got 'CameraGrid-v0'"):
        parse_task("CameraGrid-v0")
    with pytest.raises(ValueError, match=r"'Camera' is not a registered env"):
        parse_task("Camera:5x5")


def _settings(tmp_path: Path) -> tuning_studies.TuningSettings:
    """What write_configs reads of a tuning: 2 trials per study suffice, a 100,000-step cap, a 300,000 budget."""
    path = tmp_path / "t.db"
    return tuning_studies.TuningSettings(f"sqlite:///{path}", path, tmp_path, n_timesteps=100_000, min_trials=2)


def _study_with(values: list[tuple[float, int | None, float]]) -> optuna.Study:
    """An in-memory A2C study whose complete trials have these (score, steps-to-solve, final error)."""
    study = optuna.create_study(direction="minimize")
    for k, (value, steps, error) in enumerate(values):
        study.add_trial(
            optuna.trial.create_trial(
                params={"gamma": 0.9 + k / 100},
                distributions={"gamma": optuna.distributions.FloatDistribution(0.5, 0.999)},
                value=value,
                user_attrs={"steps_to_solve": steps, "final_error": error},
            )
        )
    return study


def test_write_configs_writes_the_best_trial_and_says_when_none_solved(tmp_path, monkeypatch):
    monkeypatch.setattr(tuning_configs, "sampled_hyperparams", lambda learner, params, trial: dict(params))
    args = _settings(tmp_path)
    studies = {
        ("a2c", "CameraGrid-v0:20x20"): _study_with([(40_000, 40_000, 0.0), (12_000, 12_000, 0.0)]),
        ("a2c", "NavigationGrid-v0:21x21"): _study_with([(150_000, None, 1.0), (140_000, None, 0.6)]),
    }
    (tmp_path / "zoo_configs").mkdir()
    [path] = tuning_configs.write_configs(studies, args, root=tmp_path)
    entries = yaml.safe_load(path.read_text())
    assert entries["CameraGrid-v0"]["gamma"] == 0.91 and entries["NavigationGrid-v0"]["gamma"] == 0.91
    assert entries["NavigationGrid-v0"]["n_timesteps"] == 300_000
    text = path.read_text()
    assert _says(text, "score 12,000", "solved in 12,000")
    assert _says(text, "no trial solved within 100,000", "came closest", "(final error 0.600)")


def test_a2c_tunes_over_a_space_that_holds_its_default_n_steps():
    """The zoo's A2C space starts n_steps at 32; A2C's tuning widens it down to SB3's default, 5, in a study of
    its own."""
    a2c = LEARNERS["a2c"]
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    seen = set()
    for _ in range(40):
        trial = study.ask()
        seen.add(tuning_studies.sampled_hyperparams(a2c, None, trial)["n_steps"])
        study.tell(trial, 0.0)
    assert 5 in seen and min(seen) == 5 and max(seen) <= 2048
    assert study.trials[0].distributions["n_steps"].choices[0] == 5
    assert LEARNERS["a2c"].study_name("CameraGrid-v0", (20, 20)).endswith("-steps-to-solve-widened")
    # a learner a verdict reads is tuned under the full-budget protocol, in studies of their own
    assert LEARNERS["ppo"].study_name("CameraGrid-v0", (20, 20)).endswith("-steps-to-solve-full-budget")
    assert LEARNERS["ppo_placecells"].study_name("CameraGrid-v0", (20, 20)).endswith("-steps-to-solve")


def test_every_learner_has_a_sampler_whose_params_its_class_takes_and_converts_back():
    """No learner of the table is missing from the zoo's HYPERPARAMS_SAMPLER (tune.py would stop on a KeyError);
    a stored trial's params convert back to what was sampled; what a learner fixes is never sampled."""
    import inspect

    from rl_zoo3 import ALGOS

    from sb3_mac.zoo.hyperparams_opt import KNOWN_THRESHOLDS, TABULAR_EPSILONS

    for learner in LEARNERS.values():
        study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
        for _ in range(5):
            trial = study.ask()
            sampled = tuning_studies.sampled_hyperparams(learner, None, trial)
            arguments = inspect.signature(ALGOS[learner.algo].__init__).parameters
            assert set(sampled) - {"policy_kwargs", "n_envs"} <= set(arguments), learner.label
            assert tuning_studies.sampled_hyperparams(learner, trial.params, None) == sampled, learner.label
            assert not set(learner.fixed) & set(trial.params) - {"policy_kwargs"}, learner.label
            study.tell(trial, 0.0)
    rmax = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    seen = set()
    for _ in range(30):
        trial = rmax.ask()
        seen.add(tuning_studies.sampled_hyperparams(LEARNERS["rmax"], None, trial)["known_threshold"])
        rmax.tell(trial, 0.0)
    assert seen == set(KNOWN_THRESHOLDS) == {1, 2, 3}
    q = tuning_studies.sampled_hyperparams(
        LEARNERS["q_learning"], {"learning_rate": 1.0, "epsilon": 0.0, "gamma": 0.9}, None
    )
    assert q == {"learning_rate": 1.0, "exploration_final_eps": 0.0, "gamma": 0.9} and 0.1 in TABULAR_EPSILONS


def test_each_dyna_q_row_fixes_its_planning_steps_over_the_sampled_params():
    sampled = {"learning_rate": 0.5, "exploration_final_eps": 0.1, "gamma": 0.95}
    for label, n in (("dyna_q_10", 10), ("dyna_q_100", 100)):
        run = learner_spec(LEARNERS[label], "CameraGrid-v0", (5, 5), 0, 1000, base=sampled)
        assert dict(run.hyperparams) == {**sampled, "planning_steps": n} and run.algo == "dyna_q"


def test_verdicts_weigh_the_aim_and_say_why_a_tuned_row_trails_its_defaults():
    from sb3_mac.experiments.statistics import Estimate

    # each learner's trials are capped by its tuning protocol: the comparison's budget for PPO (a verdict reads
    # its tuned row), 100,000 as it was for A2C
    ppo_cap, a2c_cap = (LEARNERS[label].tuning_protocol.cap for label in ("ppo", "a2c"))
    assert (ppo_cap, a2c_cap) == (300_000, 100_000)

    verdicts = comparison_report.verdicts

    def row(value, low, high, solved=10, ratio=None):
        """A summary row; ``ratio``: its IQM over the reference's (4,000) with that ratio's CI ``(low, high)``."""
        bound = solved < 8  # of 10 runs, the IQM trims 2 from the top: 3 unsolved make it a lower bound
        runs = np.linspace(low, high, 10)
        runs[solved:] = max(high, 300_000)  # the unsolved runs, at the budget
        return {
            "steps": Estimate(value, low, high),
            "steps_values": runs,
            "steps_bound": bound,
            "n": 10,
            "solved": solved,
            "time_to_solve": Estimate(2.0, 1.0, 3.0),
            "ratio": None if ratio is None else Estimate(value / 4_000, *ratio),
            "ratio_bound": "lower" if bound else "exact",
        }

    summary = {
        "foster_ac_population:tuned": row(4_000, 3_000, 5_000),
        "dqn:tuned": row(13_000, 11_000, 15_000, ratio=(3.05, 3.6)),
        "dqn:defaults": row(40_000, 30_000, 50_000),
        "ppo:tuned": row(2 * ppo_cap, ppo_cap, 3 * ppo_cap, solved=4),
        "ppo:defaults": row(1.5 * ppo_cap, ppo_cap, 2 * ppo_cap),
        "a2c:tuned": row(60_000, 50_000, 70_000),
        "a2c:defaults": row(50_000, 40_000, 60_000),
    }
    text = verdicts(summary, "foster_ac_population:tuned")
    lines = text.splitlines()
    # DQN is the best tuned baseline: 13,000 / 4,000 = 3.25x, its CI's lower bound 3.05, so the aim is met.
    assert "dqn:tuned" in lines[0] and "3.25x" in lines[0] and "is met" in lines[0]
    assert "the ratio of its IQM to foster_ac_population:tuned's is 3.25 [3.05, 3.60]" in lines[0]
    # A tuned row behind its defaults is named; the tuning cap is the reason only where the defaults need more.
    (ppo,) = [line for line in lines if line.startswith("- ppo:")]
    (a2c,) = [line for line in lines if line.startswith("- a2c:")]
    assert f"({ppo_cap:,})" in ppo and "tuning trial" in ppo
    assert "60,000 against 50,000" in a2c and "tuning trial" not in a2c
    assert "its tuning has not found a config" in a2c
    # Each tuned row against its defaults, read on the ratio's CI: DQN's tuned runs all solve before its defaults'.
    (dqn,) = [line for line in lines if line.startswith("- dqn:")]
    assert _says(dqn, "IQM(defaults) / IQM(tuned) = ", "is ahead of its defaults") and "needs more" not in dqn
    assert _says(a2c, "= 0.83 [", "is behind its defaults")  # every tuned run 10,000 behind its defaults' run
    spread = {**summary, "a2c:tuned": row(52_000, 20_000, 90_000)}  # far more spread: no longer told apart
    (a2c_spread,) = [line for line in verdicts(spread, "x").splitlines() if line.startswith("- a2c:")]
    assert _says(a2c_spread, "the CI holds 1", "needs more env steps")
    assert _says(ppo, "= < 0.89", "is behind its defaults")  # 4 of 10 tuned runs solved: bounded above, below 1
    # On a size the configs were not tuned on, the tuned row behind its defaults is a config that does not carry over.
    elsewhere = verdicts(summary, "foster_ac_population:tuned", tuned_here=False).splitlines()
    (a2c_elsewhere,) = [line for line in elsewhere if line.startswith("- a2c:")]
    assert _says(a2c_elsewhere, "tuned on another size", "does not carry over")
    assert "its tuning has not found" not in a2c_elsewhere
    # With the tuning seed's outcomes, the line says how the two did there, where the choice was made.
    tuning = {"a2c:tuned": comparison.TuningSeed(45_000, None, True), "ppo:tuned": comparison.TuningSeed(12_000)}
    lines = verdicts(summary, "foster_ac_population:tuned", tuning).splitlines()
    (a2c,) = [line for line in lines if line.startswith("- a2c:")]
    assert _says(a2c, "tuning seed (1000)", "solved in 45,000", "(on its 8")
    assert f"did not solve within {a2c_cap:,}" in a2c
    (ppo,) = [line for line in lines if line.startswith("- ppo:")]
    assert "On the tuning seed" not in ppo  # its study never ran the defaults
    # Rescored, the evidence is the rescoring's, where the defaults were a candidate: not the tuning seed's.
    tuning["a2c:tuned"] = comparison.TuningSeed(
        45_000, None, True, rescored=(40_000.0, 3, 3), candidates=(("trial 4", 40_000.0), ("defaults", 41_000.0))
    )
    (a2c,) = [line for line in verdicts(summary, "x", tuning).splitlines() if line.startswith("- a2c:")]
    assert _says(a2c, "In the rescoring", "trial 4: 40,000, defaults: 41,000") and "tuning seed" not in a2c
    assert not any("close the gap" in line for line in lines)  # the aim is met
    # A ratio whose CI reaches below 3x fails the aim whatever its point; the gap is then the CI alone.
    summary["dqn:tuned"] = row(13_000, 4_500, 15_000, ratio=(2.4, 3.9))
    lines = verdicts(summary, "foster_ac_population:tuned").splitlines()
    assert "is not met" in lines[0]
    assert _says(lines[1], "3x apart already", "CI reaches down to 2.40")
    # A censored baseline: its IQM is a lower bound, so is the ratio; the aim still reads its CI's lower bound.
    summary["dqn:tuned"] = row(13_000, 11_000, 15_000, solved=7, ratio=(3.1, 3.5))
    first = verdicts(summary, "foster_ac_population:tuned").splitlines()[0]
    assert _says(first, "ratio of its IQM", "is > 3.10", "is met") and "IQM is a lower bound: 3 of" in first
    # A censored reference can meet no aim: its own IQM is only a lower bound.
    summary["dqn:tuned"] = row(13_000, 11_000, 15_000, ratio=(3.05, 3.6))
    censored = {**summary, "foster_ac_population:tuned": {**row(4_000, 3_000, 5_000, solved=7), "ratio": None}}
    censored["dqn:tuned"] = {**censored["dqn:tuned"], "ratio_bound": "upper"}
    lines = verdicts(censored, "foster_ac_population:tuned").splitlines()
    assert _says(lines[0], "is < 3.60", "is not met") and _says(lines[1], "only a lower bound", "no ratio to it")
    # Short of 3x: the IQM FosterAC would need, the best baseline's replay, and the tuning seed's room.
    summary["dqn:tuned"] = {**row(9_000, 6_000, 12_000, ratio=(1.6, 3.0)), "replay": 1024.0}
    tuning = {"foster_ac_population:tuned": comparison.TuningSeed(1_000)}
    (gap,) = [line for line in verdicts(summary, "foster_ac_population:tuned", tuning).splitlines() if "gap" in line]
    assert _says(gap, "fall to 3,000", "(1.3x fewer", "its 4,000)")
    assert _says(gap, "dqn:tuned samples 1,024", "replay buffer per env step")
    assert _says(gap, "tuning seed (1000) in 1,000", "4.0x fewer than its IQM")
    # A baseline ahead of FosterAC is said to be ahead, by its own factor, with the ratio's CI.
    summary["dqn:tuned"] = row(1_000, 800, 1_200, ratio=(0.2, 0.3))
    first = verdicts(summary, "foster_ac_population:tuned").splitlines()[0]
    assert _says(first, "it needs 4.00x fewer env steps", "than foster_ac_population:tuned")
    assert "is 0.25 [0.20, 0.30]" in first and "is not met" in first
    assert _says(first, "In training CPU time", "solves in 2.0 s (IQM)", "dqn:tuned's 2.0 s.")
    assert not any("Of the FosterAC rows" in line for line in verdicts(summary, "foster_ac_population:tuned"))
    # Another FosterAC row ahead of the reference is shown against the best baseline; the aim stays the reference's.
    summary["dqn:tuned"] = row(9_000, 6_000, 12_000, ratio=(1.6, 3.0))
    summary["foster_ac_population:defaults"] = row(2_500, 2_000, 3_000)
    lines = verdicts(summary, "foster_ac_population:tuned").splitlines()
    (fewest,) = [line for line in lines if "Of the FosterAC rows" in line]
    assert _says(fewest, "foster_ac_population:defaults", "the fewest env steps", "(IQM 2,500 [2,000, 3,000])")
    assert _says(fewest, "3.60x fewer env steps than dqn:tuned", "CIs that do not overlap")
    assert "is not met" in lines[0]  # 9,000 / 4,000 = 2.25x: the reference's verdict is unchanged
    # A tuned baseline with runs still to finish is left out of the best baseline, and said to be; a verdict on
    # an unfinished row says it is provisional.
    summary["dqn_placecells:tuned"] = {**row(1_000, 800, 1_200), "n": 5, "planned": 10}
    summary["a2c:defaults"] = {**row(50_000, 40_000, 60_000), "n": 4, "planned": 10}
    summary["foster_ac_population:tuned"] = {**row(4_000, 3_000, 5_000, solved=9), "planned": 12}
    summary["dqn:tuned"] = row(9_000, 6_000, 12_000, ratio=(1.6, 3.0))
    lines = verdicts(summary, "foster_ac_population:tuned").splitlines()
    assert lines[0].startswith("- The best tuned baseline")
    assert _says(lines[0], "is dqn:tuned", "(steps-to-solve IQM 9,000)")
    assert _says(lines[0], "1 of foster_ac_population:tuned's runs", "did not solve", "so it is exact")
    assert _says(lines[0], "Provisional:", "has 10 of its 12 runs finished")
    (left_out,) = [line for line in lines if line.startswith("- dqn_placecells:tuned is left out")]
    assert "(5 of 10; IQM so far 1,000)" in left_out
    (a2c,) = [line for line in lines if line.startswith("- a2c:")]
    assert _says(a2c, "Provisional: 4 of 10 runs", "of a2c:defaults", "have finished.")
    assert any(_says(line, "Of the FosterAC rows", "foster_ac_population:defaults") for line in lines)
    summary["foster_ac_population:defaults"] = {**summary["foster_ac_population:defaults"], "planned": 11}
    lines = verdicts(summary, "foster_ac_population:tuned").splitlines()
    assert not any("Of the FosterAC rows" in line for line in lines)  # nor is an unfinished FosterAC row picked
    # With one run there is no CI to give; an unfinished row says so in its runs column.
    shown = comparison_report.table(
        {
            "dqn_placecells:tuned": {
                **summary["dqn_placecells:tuned"],
                "n": 1,
                "solved": 1,
                "ratio": None,
                "wilson": Estimate(1, 0.2, 1),
                "final": Estimate(0, 0, 0),
                "wall_median": 1.0,
                "fps_median": 1.0,
                "km_median": 1_000.0,
                "restricted_mean": 1_000.0,
            }
        },
        "x",
    ).splitlines()[2]
    assert _says(shown, "| 1/1 [0.20, 1.00], of 10 planned", "| 1,000 (one run, no CI) |", "| 2.0 (one run, no CI) |")
    assert "| 1,000 / 1,000 |" in shown  # the Kaplan-Meier median and the restricted mean


def test_the_table_prints_a_censored_row_as_a_bound_with_its_kaplan_meier_median():
    """Runs that never solved are censored at the budget: a row whose IQM they move prints "> x", and so does its
    ratio to the reference (the lower bound of the ratio's CI); summarised from real run results."""
    from sb3_mac.experiments.comparison import summarise
    from sb3_mac.experiments.runner import RunResult

    def runs(steps: list[int | None]) -> list[RunResult]:
        spec = RunSpec(algo="foster_ac", env_id="CameraGrid-v0", env_kwargs={"grid": [5, 5]}, seed=0, n_timesteps=1_000)
        return [
            RunResult(spec, s, 0.1 if s else None, (1_000,), (0.0 if s else 1.0,), (1.0,), (0.5,), 1_000, 1.0,
                      train_cpu_time=(1.0,), cpu_time_to_solve=0.5 if s else None)
            for s in steps
        ]  # fmt: skip

    groups = {
        "foster_ac_winner:defaults": runs([100, 120, 140, 160, 180, 200, 220, 240]),
        "a2c:defaults": runs([300, 500, None, None, None, None, None, None]),
        "dqn:defaults": runs([100, 200, 300, 400, None, None, None, None]),  # half: the median is only a bound
    }
    summary = summarise(groups, 1_000, "foster_ac_winner:defaults")
    ours, a2c = summary["foster_ac_winner:defaults"], summary["a2c:defaults"]
    assert not ours["steps_bound"] and a2c["steps_bound"] and a2c["ratio_bound"] == "lower"
    assert a2c["km_median"] is None and a2c["restricted_mean"] == pytest.approx((300 + 500 + 6 * 1_000) / 8)
    assert ours["km_median"] == 160 and ours["restricted_mean"] == pytest.approx(170.0)
    shown = comparison_report.table(summary, "foster_ac_winner:defaults").splitlines()[3]
    assert _says(shown, f"| > {a2c['steps'].value:,.0f} (censored) |", "| beyond the budget / 850 |")
    assert f"| > {a2c['ratio'].low:.2f} |" in shown
    assert not comparison_report.aim_met(a2c, 1_000.0) and comparison_report.aim_met(a2c, a2c["ratio"].low)
    half = next(line for line in comparison_report.table(summary, "foster_ac_winner:defaults").splitlines()
                if line.startswith("| dqn "))  # fmt: skip
    assert summary["dqn:defaults"]["km_bound"] and "| ≥ 400 / 625 |" in half, half
    assert not ours["km_bound"] and not a2c["km_bound"]


@pytest.mark.integration
def test_compare_refuses_a_seed_count_below_one_by_name():
    command = [sys.executable, str(ROOT / "scripts" / "compare.py"), "--report-only", "--traces-seeds", "0"]
    out = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "--traces-seeds must be a positive number of seeds, got 0" in out.stderr


def test_tuned_rows_are_set_against_their_tuning_seed_from_the_study(tmp_path):
    """The tuning-seed table reads each tuned row's best trial from the storage: solved, unsolved, or absent."""
    from sb3_mac.experiments.statistics import Estimate
    from sb3_mac.experiments.tuning import DEFAULTS_ATTR, RESCORED_ATTR

    storage = f"sqlite:///{tmp_path / 'tuning.db'}"
    grid = (20, 20)
    for label, values in (("dqn", [(7_000, 7_000, 0.0), (5_000, 5_000, 0.0)]), ("ppo", [(140_000, None, 0.6)])):
        study = optuna.create_study(
            study_name=LEARNERS[label].study_name("CameraGrid-v0", grid), storage=storage, direction="minimize"
        )
        for trial in _study_with(values).trials:
            study.add_trial(trial)
    names = ["dqn:tuned", "dqn:defaults", "ppo:tuned", "a2c:tuned"]
    steps = comparison.tuning_seed_steps(names, "CameraGrid-v0", grid, tmp_path / "tuning.db")
    # the best trial; a2c has no study; defaults aren't tuned
    assert steps == {
        "dqn:tuned": comparison.TuningSeed(5_000, trials=((1, 5_000.0), (0, 7_000.0))),  # its best trials, best first
        "ppo:tuned": comparison.TuningSeed(None, trials=((0, 140_000.0),)),
    }
    assert comparison.tuning_seed_steps(names, "CameraGrid-v0", grid, tmp_path / "missing.db") == {}
    assert not (tmp_path / "missing.db").exists()
    summary = {name: {"steps": Estimate(v, v, v)} for name, v in (("dqn:tuned", 8_500), ("ppo:tuned", 20_000))}
    lines = comparison_report.tuning_seed_table(summary, steps).splitlines()
    assert "| dqn:tuned | 5,000 | not rescored | 8,500 | 1.7x |" in lines
    assert ["ppo:tuned", "unsolved within 300,000", "not rescored", "20,000", "-"] in _rows("\n".join(lines))  # cap
    assert comparison_report.tuning_seed_table(summary, {}) == ""
    assert "best trials" not in "\n".join(lines)  # 1.7x: within 2x of the tuning score, no trials listed
    summary["dqn:tuned"] = {"steps": Estimate(12_000, 12_000, 12_000)}  # 2.4x: the study's trials are shown
    far = comparison_report.tuning_seed_table(summary, steps).splitlines()[-1]
    assert (
        far == "- dqn:tuned: its IQM is 2.4x its tuning score; its study's best trials: trial 1: 5,000, trial 0: 7,000."
    )
    # The study's defaults outcome comes along with its choice.
    optuna.load_study(study_name=LEARNERS["dqn"].study_name("CameraGrid-v0", grid), storage=storage).set_user_attr(
        DEFAULTS_ATTR, {"score": 150_000.0, "steps_to_solve": None, "final_error": 0.6}
    )
    again = comparison.tuning_seed_steps(names, "CameraGrid-v0", grid, tmp_path / "tuning.db")
    assert again["dqn:tuned"] == comparison.TuningSeed(5_000, None, True, ((1, 5_000.0), (0, 7_000.0)))
    # Rescored, the choice's score is its rescoring IQM (it chose trial 0 there), and the factor is read against it.
    candidates = [
        {"source": "trial", "number": 1, "iqm": 9_000.0, "solved": 3, "steps_to_solve": [8_000, 9_000, 10_000]},
        {"source": "trial", "number": 0, "iqm": 6_000.0, "solved": 3, "steps_to_solve": [5_000, 6_000, 7_000]},
        {"source": "defaults", "number": None, "iqm": 300_000.0, "solved": 0, "steps_to_solve": [None] * 3},
    ]
    optuna.load_study(study_name=LEARNERS["dqn"].study_name("CameraGrid-v0", grid), storage=storage).set_user_attr(
        RESCORED_ATTR, {"seeds": [2000, 2001, 2002], "budget": 300_000, "candidates": candidates, "chosen": 1}
    )
    rescored = comparison.tuning_seed_steps(names, "CameraGrid-v0", grid, tmp_path / "tuning.db")["dqn:tuned"]
    assert rescored.chosen == 7_000 and rescored.rescored == (6_000.0, 3, 3) and rescored.score == 6_000.0
    assert rescored.candidates == (("trial 1", 9_000.0), ("trial 0", 6_000.0), ("defaults", 300_000.0))
    summary["dqn:tuned"] = {"steps": Estimate(9_000, 9_000, 9_000)}  # 1.5x its rescored IQM (1.3x its seed's 7,000)
    text = comparison_report.tuning_seed_table(summary, {"dqn:tuned": rescored})
    assert "| dqn:tuned | 7,000 | 6,000 (3/3) | 9,000 | 1.5x |" in text.splitlines() and "best trials" not in text
    summary["dqn:tuned"] = {"steps": Estimate(15_000, 15_000, 15_000)}  # 2.5x: trials and candidates are shown
    assert comparison_report.tuning_seed_table(summary, {"dqn:tuned": rescored}).splitlines()[-1] == (
        "- dqn:tuned: its IQM is 2.5x its tuning score; its study's best trials: trial 1: 5,000, trial 0: 7,000; "
        "rescored: trial 1: 9,000, trial 0: 6,000, defaults: 300,000."
    )


def test_a_study_chooses_its_defaults_only_where_they_scored_lower():
    from sb3_mac.experiments.tuning import DEFAULTS_ATTR, choice

    study = _study_with([(40_000, 40_000, 0.0), (12_000, 12_000, 0.0)])
    assert choice(study).source == "trial" and choice(study).number == 1  # no defaults run: the best trial
    study.set_user_attr(DEFAULTS_ATTR, {"score": 12_000.0, "steps_to_solve": 12_000, "final_error": 0.0})
    assert choice(study).source == "trial"  # a tie keeps the trial
    study.set_user_attr(DEFAULTS_ATTR, {"score": 9_000.0, "steps_to_solve": 9_000, "final_error": 0.0})
    chosen = choice(study)
    assert (chosen.source, chosen.steps_to_solve, chosen.best_trial, chosen.params) == (
        "defaults",
        9_000,
        (1, 12_000),
        {},
    )
    empty = optuna.create_study()
    assert choice(empty) is None
    empty.set_user_attr(DEFAULTS_ATTR, {"score": 150_000.0, "steps_to_solve": None, "final_error": 0.6})
    assert choice(empty).source == "defaults" and choice(empty).best_trial is None


def test_write_configs_writes_the_defaults_when_they_beat_every_trial(tmp_path, monkeypatch):
    from sb3_mac.experiments.tuning import DEFAULTS_ATTR

    monkeypatch.setattr(tuning_configs, "sampled_hyperparams", lambda learner, params, trial: dict(params))
    args = _settings(tmp_path)
    study = _study_with([(40_000, 40_000, 0.0), (12_000, 12_000, 0.0)])
    study.set_user_attr(DEFAULTS_ATTR, {"score": 9_000.0, "steps_to_solve": 9_000, "final_error": 0.0})
    (tmp_path / "zoo_configs").mkdir()
    [path] = tuning_configs.write_configs({("dqn", "CameraGrid-v0:20x20"): study}, args, root=tmp_path)
    entry = yaml.safe_load(path.read_text())["CameraGrid-v0"]
    # DQN's default exploration (10% of a 100,000-step trial) ends at the same env step under 300,000.
    assert entry == {
        "env_kwargs": {"grid": [20, 20]}, "n_envs": 1, "n_timesteps": 300_000, "policy": "MlpPolicy",
        "exploration_fraction": pytest.approx(0.1 / 3),
    }  # fmt: skip
    text = path.read_text()
    assert _says(text, "the constructor's defaults", "scored as a trial of study")
    assert _says(text, "its best trial, 1, scored 12,000", "score 9,000: solved in 9,000")


def test_replay_samples_per_step_follows_the_off_policy_arguments_and_their_defaults():
    from sb3_mac.experiments.learners import replay_samples_per_step

    assert replay_samples_per_step("dqn", {}) == 32 * 1 / 4  # SB3's DQN defaults: batch 32, one step every 4
    assert replay_samples_per_step("dqn", {"batch_size": 1024, "gradient_steps": 3, "train_freq": 6}) == 512
    assert replay_samples_per_step("dqn", {"train_freq": [2, "step"], "gradient_steps": -1, "n_envs": 4}) == 32
    assert replay_samples_per_step("dqn", {"train_freq": [1, "episode"]}) is None
    assert replay_samples_per_step("ppo", {"batch_size": 64}) is None


def test_status_counts_finished_runs_per_row_and_estimates_the_rest():
    from fake_results import fake_result

    specs = [tiny(seed=seed, label="a:tuned") for seed in range(3)] + [tiny(seed=0, label="b:tuned")]
    found = [fake_result(specs[0], 500, seconds=120.0), fake_result(specs[1], 500, seconds=240.0), None, None]
    text = comparison.status_table(specs, found)
    rows = _rows(text)
    assert ["CameraGrid-v0", "3x3", "a:tuned", "2/3", "6.0", "3.0"] in rows  # one more run at the mean, 3 min
    assert ["CameraGrid-v0", "3x3", "b:tuned", "0/1", "0.0", "?"] in rows
    assert _says(text, "2 of 4 runs finished", "6 worker-minutes taken", "about 3 worker-minutes and 1 runs")


def test_the_full_run_time_is_read_against_its_aim_of_90_minutes_on_2_cores():
    from tests.fake_results import fake_result

    def result(label, seed, minutes):
        spec = RunSpec(
            "dqn", "CameraGrid-v0", seed, 1000, env_kwargs={"grid": [20, 20]}, config="defaults", label=label
        )
        return fake_result(spec, 1000, seconds=60 * minutes)

    quick = [result("dqn:defaults", seed, 30) for seed in range(4)] + [result("ppo:tuned", 0, 10)]
    text = comparison.full_run_time(quick, planned=5)  # 130 worker-minutes: 65 min on 2 cores
    assert text.startswith("The aim of the whole comparison")
    assert _says(text, "within 90 min on 2 cores is met", "the 5 of 5 planned")
    assert "take 65 min on 2 cores" in text
    costs = ("What costs most: dqn:defaults", "CameraGrid-v0 20x20, 120 worker-minutes", "over 4 runs; ppo:tuned")
    assert _says(text, *costs)
    slow = [*quick, result("a2c:tuned", 0, 60)]  # 190 worker-minutes: 95 min
    assert _says(comparison.full_run_time(slow, 6), "is not met", "the 6 of 6 planned runs", "take 95 min")
    unfinished = comparison.full_run_time(quick, planned=7)  # within 90 min so far, but 2 runs are still to run
    assert "is not met" in unfinished and "and the rest take more" in unfinished


def test_factors_are_rounded_down_so_a_3x_aim_missed_never_reads_3_00x():
    times = comparison_report.times
    assert times(2.996) == "2.99x" and times(3.0) == "3.00x" and times(0.29) == "0.29x"
    assert times(13_000 / 4_000) == "3.25x"


def test_one_table_entry_defines_a_learner_for_the_runner_the_tuning_and_the_comparison(monkeypatch):
    import dataclasses

    from sb3_mac.experiments import learners
    from sb3_mac.experiments.runner import DEFAULT_POLICIES, GRID_VEC_ENV_ALGOS

    table = learners.LEARNERS
    assert {learner.algo for learner in table.values() if learner.grid_vec_env} == GRID_VEC_ENV_ALGOS
    assert all(DEFAULT_POLICIES[learner.algo] == learner.policy for learner in table.values())
    assert sorted(learners.TUNING_ORDER) == sorted(table)
    orders = [table[label].tuning_order for label in learners.TUNING_ORDER]
    assert orders == sorted(orders)
    assert [learners.is_foster_ac(f"{label}:defaults") for label in table] == [
        learner.is_foster_ac for learner in table.values()
    ]
    # The slowest learner per env step starts first: the cost of its entry, times the grid's nodes.
    costly = max(table.values(), key=lambda learner: learner.cost)
    cheap = min(table.values(), key=lambda learner: learner.cost)
    specs = [learner_spec(learner, "CameraGrid-v0", (5, 5), 0, 1000, label=f"{learner.label}:defaults")
             for learner in (cheap, costly)]  # fmt: skip
    assert comparison.run_order(specs[1]) < comparison.run_order(specs[0])
    # ... but the runs on the main grids, where the aims are read, come before every other size.
    main = learner_spec(cheap, "NavigationGrid-v0", (21, 21), 0, 1000, label=f"{cheap.label}:defaults")
    large = learner_spec(costly, "NavigationGrid-v0", (64, 48), 0, 1000, label=f"{costly.label}:defaults")
    assert comparison.run_order(main) < comparison.run_order(large)
    # ... and the verdict rows' runs (the comparison's rule) before every legacy row's, its main grids first
    legacy_main, legacy_large = (
        learner_spec(costly, "NavigationGrid-v0", grid, 0, 1000, label=f"{costly.label}:defaults",
                     rule=learners.LEGACY_RULE)
        for grid in ((21, 21), (64, 48))
    )  # fmt: skip
    assert large.solve_rule == learners.COMPARISON_RULE and legacy_main.solve_rule == learners.LEGACY_RULE
    assert comparison.run_order(large) < comparison.run_order(legacy_main) < comparison.run_order(legacy_large)
    # Learners of one algorithm must agree on what the runner reads per algorithm.
    odd = dataclasses.replace(table["ppo"], label="ppo_odd", policy="CnnPolicy")
    monkeypatch.setitem(learners.LEARNERS, "ppo_odd", odd)
    with pytest.raises(ValueError, match=r"'ppo' must agree on 'policy'"):
        learners.algorithm_property("ppo", "policy", "MlpPolicy")
    assert learners.algorithm_property("no_such_algo", "policy", "MlpPolicy") == "MlpPolicy"


def test_the_gap_names_the_tuning_score_that_chose_the_reference_rows_config():
    """Where FosterAC's tuned IQM is 2x or more the score that chose its config, the gap says so, against its
    rescored IQM where its study was rescored (fresh seeds), else against the tuning seed's steps-to-solve."""
    from sb3_mac.experiments.statistics import Estimate

    ours = {"steps": Estimate(40_000, 30_000, 50_000)}
    best = {"steps": Estimate(30_000, 25_000, 35_000), "ratio": Estimate(0.75, 0.5, 1.0)}
    seed_only = comparison.TuningSeed(10_000)
    text = comparison_report.gap("foster_ac_winner:tuned", ours, "dqn:tuned", best, seed_only)
    assert "solved its tuning seed (1000) in 10,000 env steps, 4.0x fewer than its IQM here" in text
    rescored = comparison.TuningSeed(10_000, rescored=(16_000.0, 3, 3))
    text = comparison_report.gap("foster_ac_winner:tuned", ours, "dqn:tuned", best, rescored)
    assert "an IQM of 16,000 env steps on the rescoring's fresh seeds, 2.5x fewer than here" in text
    assert "tuning seed" not in text
    close = comparison.TuningSeed(10_000, rescored=(25_000.0, 3, 3))  # 1.6x: the choice carries over
    assert "leaves room" not in comparison_report.gap("foster_ac_winner:tuned", ours, "dqn:tuned", best, close)


def test_a_verdict_row_without_its_tuned_entry_is_named_apart(tmp_path):
    """A checkout without tuned configs: every tuned row is missing, and the verdict rows among them are named
    apart, which a full run refuses to start without (scripts/compare.py); A2C's tuned row reads no verdict."""
    from sb3_mac.experiments.comparison import ComparisonSettings, plan_comparison

    settings = ComparisonSettings(sections=("comparison",), envs=("CameraGrid-v0:20x20",))
    plan = plan_comparison(settings, tmp_path)
    assert "dyna_q_10:tuned on CameraGrid-v0 20x20" in plan.missing_verdict_rows
    assert "dqn:tuned on CameraGrid-v0 20x20" in plan.missing_verdict_rows
    assert not any(entry.startswith("a2c:") for entry in plan.missing_verdict_rows)
    assert any(entry.startswith("a2c:tuned on CameraGrid-v0 20x20") for entry in plan.missing)
    complete = plan_comparison(settings, ROOT)
    assert set(complete.missing_verdict_rows) < set(plan.missing_verdict_rows)
