"""The committed record of finished runs: results that travel with the repository, not with a machine."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from sb3_mac.experiments import RunSpec, run_all
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import code_version
from tests.fake_results import fake_result

ROOT = Path(__file__).resolve().parents[1]


def spec(seed: int = 0, **changes) -> RunSpec:
    fields = dict(algo="foster_ac", env_id="CameraGrid-v0", seed=seed, n_timesteps=4000, env_kwargs={"grid": [3, 3]})
    return RunSpec(**{**fields, "config": "defaults", "eval_freq": 500, **changes})


def test_a_record_keeps_results_exactly_and_sorted_by_key(tmp_path):
    path = tmp_path / "data" / "runs.jsonl"
    record = RunRecord(path)
    assert len(record) == 0 and not path.exists()
    a, b = fake_result(spec(1), 1500, seconds=0.1 + 0.2), fake_result(spec(0), None, seconds=2.5)
    assert record.add([a, b, a]) == 2  # a run recorded once
    record.save()
    lines = path.read_text().splitlines()
    assert [line.split('"')[3] for line in lines] == sorted([a.spec.spec_key, b.spec.spec_key])
    again = RunRecord(path)
    assert spec(1) in again and spec(2) not in again
    kept = again.get(spec(1))
    assert kept.reused and kept.as_dict() == a.as_dict()  # floats round-trip exactly: 0.30000000000000004
    assert again.get(spec(0)).steps_to_solve is None and again.get(spec(2)) is None
    # A record of another config (the spec resolves to other hyperparameters) is not found.
    assert again.get(spec(1, hyperparams={"gamma": 0.9})) is None


def test_saving_merges_with_what_another_invocation_saved_meanwhile(tmp_path):
    path = tmp_path / "runs.jsonl"
    mine, theirs = RunRecord(path), RunRecord(path)
    mine.add([fake_result(spec(0), 1000)])
    theirs.add([fake_result(spec(1), 2000)])
    theirs.save()
    mine.save()
    merged = RunRecord(path)
    assert len(merged) == 2 and merged.get(spec(1)).steps_to_solve == 2000


def test_a_damaged_record_is_refused_with_its_file_and_line(tmp_path):
    path = tmp_path / "runs.jsonl"
    record = RunRecord(path)
    record.add([fake_result(spec(0), 1000)])
    record.save()
    path.write_text(path.read_text() + '{"key": "x", "result": {"spec": {}}}\n')
    with pytest.raises(ValueError, match=r"runs\.jsonl, line 2: expected a recorded run"):
        RunRecord(path)


def test_run_all_records_its_runs_and_reuses_them_without_their_folders(tmp_path):
    """A run trained on one machine: its folder is gone on the next, the record (committed) is not."""
    path = tmp_path / "record.jsonl"
    first = run_all([spec(0)], tmp_path / "here", workers=0, progress=False, record=RunRecord(path))
    assert first.executed == 1 and len(RunRecord(path)) == 1
    assert first.results[0].code_version == code_version() != ""  # the code it was made with travels with it
    shutil.rmtree(tmp_path / "here")
    second = run_all([spec(0)], tmp_path / "elsewhere", workers=0, progress=False, record=RunRecord(path))
    assert (second.executed, second.reused) == (0, 1)
    assert second.results[0].as_dict() == first.results[0].as_dict()
    assert not (tmp_path / "elsewhere" / spec(0).key).exists()  # nothing was trained again


def test_a_run_keeps_its_key_and_record_in_any_checkout(tmp_path):
    """A tuned run names its config file by path; the key and the record do not depend on where that lies."""
    here, there = tmp_path / "here" / "zoo_configs", tmp_path / "there" / "zoo_configs"
    for folder in (here, there):
        folder.mkdir(parents=True)
        (folder / "foster_ac.yml").write_text("CameraGrid-v0:\n  policy: PlaceCellPolicy\n  gamma: 0.9\n")
    mine, theirs = spec(config=str(here / "foster_ac.yml")), spec(config=str(there / "foster_ac.yml"))
    assert mine.key == theirs.key
    (there / "foster_ac.yml").write_text("CameraGrid-v0:\n  policy: PlaceCellPolicy\n  gamma: 0.8\n")
    assert mine.key != theirs.key  # the content still counts
    path = tmp_path / "runs.jsonl"
    record = RunRecord(path, root=tmp_path / "here")
    record.add([fake_result(mine, 1000)])
    record.save()
    assert str(tmp_path) not in path.read_text() and '"config": "zoo_configs/foster_ac.yml"' in path.read_text()
    assert RunRecord(path, root=tmp_path / "here").get(mine).spec == mine  # read back below its root


def test_code_version_is_the_checkouts_commit_and_marks_uncommitted_changes():
    """In a git checkout it is the commit (and '+dirty' exactly when tracked files differ from it), as git says."""
    version = code_version()
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True, check=True, cwd=ROOT
        )
        changed = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, cwd=ROOT
        )
    except (OSError, subprocess.CalledProcessError):
        assert re.fullmatch(r"sb3-mac \S+", version), version  # not a checkout: the package's version
        return
    assert version == f"git:{head.stdout.strip()}{'+dirty' if changed.stdout.strip() else ''}"


def one_run_record_edited(tmp_path, edit) -> RunRecord:
    """A record of one run, its line's result passed through ``edit`` (as another version would have written it)."""
    path = tmp_path / "runs.jsonl"
    record = RunRecord(path)
    record.add([fake_result(spec(0), 1000)])
    record.save()
    entry = json.loads(path.read_text())
    edit(entry["result"])
    path.write_text(json.dumps(entry) + "\n")
    return RunRecord(path)


def test_a_run_recorded_before_runs_kept_their_code_version_reads_as_unknown(tmp_path):
    record = one_run_record_edited(tmp_path, lambda result: result.pop("code_version"))
    assert record.get(spec(0)).code_version == ""


def test_a_record_written_by_a_newer_version_is_still_read(tmp_path):
    """A record travels across checkouts: a field that a newer version keeps is left out here, not refused."""
    record = one_run_record_edited(tmp_path, lambda result: result.update(kept_by_a_newer_version=[1, 2, 3]))
    assert record.get(spec(0)).steps_to_solve == 1000


def test_only_a_run_made_by_the_same_code_is_reused_but_reports_read_every_recorded_run(tmp_path):
    import dataclasses

    path = tmp_path / "runs.jsonl"
    record = RunRecord(path)
    same = fake_result(spec(0), 1000)
    older = dataclasses.replace(fake_result(spec(1), 2000), code_key="0" * 12)  # made by other code
    unknown = dataclasses.replace(fake_result(spec(2), 3000), code_key="")  # recorded before code keys
    record.add([same, older, unknown])
    record.save()
    again = RunRecord(path)
    assert again.get(spec(0)).steps_to_solve == 1000 and spec(0) in again
    assert again.get(spec(1)) is None and spec(1) not in again and again.get(spec(2)) is None  # trained again
    assert again.get_any(spec(1)).steps_to_solve == 2000 and again.get_any(spec(2)).steps_to_solve == 3000
    # the run made again by today's code replaces the older one
    assert again.add([fake_result(spec(1), 1500)]) == 1
    again.save()
    assert RunRecord(path).get(spec(1)).steps_to_solve == 1500 and len(RunRecord(path)) == 3


def test_the_run_key_holds_the_code_key_of_its_own_learner():
    from sb3_mac.experiments.code_key import run_code_key

    run = spec(0)
    assert run.key == f"{run.spec_key}-{run.code_key[:8]}" and len(run.code_key) == 12
    assert run.spec_key != spec(1).spec_key and run.code_key == spec(1).code_key
    assert run.code_key == run_code_key("foster_ac") and run.code_modules() == ()
    tabular, sb3 = spec(0, algo="q_learning"), spec(0, algo="ppo")
    assert len({run.code_key, tabular.code_key, sb3.code_key}) == 3
    assert spec(0, algo="dqn").code_key == sb3.code_key == run_code_key("ppo")  # SB3's: the shared modules only


def test_a_run_over_our_classes_holds_their_modules_in_its_key():
    """An SB3 policy over the place-cell extractor (the ``*_placecells`` rows) is made by our extractor's code."""
    from sb3_mac.experiments.code_key import run_code_key

    extractor = "dict(features_extractor_class=__import__('sb3_mac').PlaceCellExtractor)"
    over_cells = spec(0, algo="ppo", hyperparams={"policy_kwargs": extractor})
    assert over_cells.code_modules() == ("sb3_mac.place_cells",)
    assert over_cells.code_key == run_code_key("ppo", ("sb3_mac.place_cells",)) != spec(0, algo="ppo").code_key
    assert spec(0, algo="ppo", hyperparams={"policy_kwargs": "dict(net_arch=[64])"}).code_modules() == ()
    wrapped = spec(0, algo="ppo", hyperparams={"callback": ["sb3_mac.callbacks.ExhaustiveEvalCallback"]})
    assert wrapped.code_modules() == ("sb3_mac.callbacks",)
    with pytest.raises(ValueError, match=r"policy_kwargs 'dict\(' is not a Python expression"):
        spec(0, algo="ppo", hyperparams={"policy_kwargs": "dict("}).code_modules()


def test_a_run_recorded_under_the_one_training_key_or_another_learners_is_trained_again(tmp_path):
    """Records made when every run had one code key (``training_code_key()``) hold a key no run has now: they are
    read as made by other code (trained again, never a crash) and stay readable for reports."""
    import dataclasses

    path = tmp_path / "runs.jsonl"
    tabular = spec(0, algo="q_learning")
    older = dataclasses.replace(fake_result(tabular, 2000), code_key="790183d9b904")  # every run's one key before
    under_fosters = dataclasses.replace(fake_result(spec(1, algo="rmax"), 3000), code_key=spec(1).code_key)
    record = RunRecord(path)
    record.add([older, under_fosters])
    record.save()
    again = RunRecord(path)
    assert again.get(tabular) is None and again.get(spec(1, algo="rmax")) is None
    assert again.get_any(tabular).steps_to_solve == 2000 and again.get_any(spec(1, algo="rmax")).steps_to_solve == 3000
    assert again.add([fake_result(tabular, 1500)]) == 1 and again.get(tabular).steps_to_solve == 1500
