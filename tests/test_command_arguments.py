"""Issue 27: the experiment commands refuse bad input before any work starts, and a report command whose input
does not exist writes nothing. Every report path here is under tmp_path; docs/ is never touched."""

from __future__ import annotations

import runpy
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


class _Out:
    def __init__(self, returncode: int, stdout: str, stderr: str) -> None:
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def script(capsys, monkeypatch):
    """Run ``scripts/<name>`` in this process as ``__main__`` (the checks come before any work, so a refusal takes
    no import time of its own): its exit status and output."""

    def run(name: str, *args: str) -> _Out:
        monkeypatch.setattr(sys, "argv", [str(ROOT / "scripts" / name), *args])
        code = 0
        try:
            runpy.run_path(str(ROOT / "scripts" / name), run_name="__main__")
        except SystemExit as stopped:
            code = stopped.code if isinstance(stopped.code, int) else 1
        out = capsys.readouterr()
        return _Out(code, out.out, out.err)

    return run


def _refused(out: _Out, *words: str) -> str:
    assert out.returncode == 2, out.stdout[-2000:]
    last = out.stderr.strip().splitlines()[-1]
    assert "Traceback" not in out.stderr, out.stderr[-2000:]
    for word in words:
        assert word in last, last
    return last


def test_the_robot_tests_script_is_the_librarys_command(script):
    """scripts/robot_tests.py hands its arguments to sb3_mac.experiments.robot_tests.main (the function the quick
    set's end-to-end test runs): a bad count is refused by name, before any unit is trained."""
    _refused(script("robot_tests.py", "--quick", "--seeds", "0"), "--seeds", "0")
    _refused(script("robot_tests.py", "--robots", "no-such-robot"), "no-such-robot")


def test_the_population_step_speed_script_refuses_bad_input(script):
    """scripts/population_step_speed.py names a bad task or budget and stops before its first (timed) run."""
    _refused(script("population_step_speed.py", "--tasks", "CameraGrid-v0:20by20"), "--tasks", "20by20")
    _refused(script("population_step_speed.py", "--tasks", "NoSuchGrid-v0:5x5"), "--tasks", "NoSuchGrid-v0")
    _refused(script("population_step_speed.py", "--budget", "0"), "--budget", "got 0")


# ------------------------------------------------------------------------------------------ data loss
def test_compare_report_only_refuses_a_missing_record(script, tmp_path):
    report, record = tmp_path / "comparison.md", tmp_path / "no_such_runs.jsonl"
    report.write_text("the good document\n")
    out = script("compare.py", "--report-only", "--record", str(record), "--report", str(report),
                  "--log-folder", str(tmp_path / "logs"))  # fmt: skip
    _refused(out, "--record", str(record))
    assert report.read_text() == "the good document\n" and not record.exists()


def test_compare_status_refuses_a_missing_record(script, tmp_path):
    record = tmp_path / "typo.jsonl"
    out = script("compare.py", "--status", "--record", str(record), "--log-folder", str(tmp_path / "logs"))
    _refused(out, "--record", str(record))


def test_tune_report_only_refuses_a_missing_storage(script, tmp_path):
    output, storage = tmp_path / "tuning.md", tmp_path / "typo" / "tuning.db"
    output.write_text("the good document\n")
    out = script("tune.py", "--report-only", "--storage", str(storage), "--output", str(output),
                  "--log-folder", str(tmp_path / "logs"))  # fmt: skip
    _refused(out, "--storage", str(storage))
    assert output.read_text() == "the good document\n" and not storage.exists() and not storage.parent.exists()


# ------------------------------------------------------------------------------------------ compare
@pytest.mark.parametrize(
    "args, words",
    [
        (["--quick", "--envs", "CameraGrid-v0:0x0"], ["--envs", "0x0"]),
        (["--quick", "--budget", "-100"], ["--budget", "-100"]),
        (["--quick", "--budget", "5000"], ["--budget", "--quick fixes it"]),
        (["--quick", "--seeds", "3"], ["--seeds", "--quick fixes it"]),
        (["--quick", "--workers", "-1"], ["--workers", "-1"]),
        (["--seeds", "0", "--report-only"], ["--seeds", "0"]),
        (["--traces-seeds", "-2", "--report-only"], ["--traces-seeds", "-2"]),
        (["--budget", "0", "--report-only"], ["--budget", "0"]),
    ],
)
def test_compare_refuses_bad_numbers_before_any_work(script, tmp_path, args, words):
    out = script("compare.py", *args, "--report", str(tmp_path / "c.md"), "--log-folder", str(tmp_path / "logs"))
    _refused(out, *words)
    assert not (tmp_path / "c.md").exists() and not (tmp_path / "logs").exists()


# ------------------------------------------------------------------------------------------ tune
@pytest.mark.parametrize(
    "args, words",
    [
        (["--n-trials", "0"], ["--n-trials", "0"]),
        (["--n-timesteps", "-5"], ["--n-timesteps", "-5"]),
        (["--budget", "0"], ["--budget", "0"]),
        (["--chunk", "0"], ["--chunk", "0"]),
        (["--workers", "-2"], ["--workers", "-2"]),
        (["--min-trials", "0", "--write-configs"], ["--min-trials", "0"]),
        (["--n-startup-trials", "-1"], ["--n-startup-trials", "-1"]),
    ],
)
def test_tune_refuses_bad_numbers_before_any_work(script, tmp_path, args, words):
    storage = tmp_path / "t.db"
    out = script("tune.py", *args, "--storage", str(storage), "--output", str(tmp_path / "t.md"),
                  "--log-folder", str(tmp_path / "logs"))  # fmt: skip
    _refused(out, *words)
    assert not storage.exists() and not (tmp_path / "t.md").exists() and not (tmp_path / "logs").exists()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--n-trials", "5"], ["--n-trials", "--quick fixes it"]),
        (["--n-trials", "0"], ["--n-trials", "0"]),
        (["--envs", "CameraGrid-v0:0x0"], ["--envs", "0x0"]),
        (["--storage", "elsewhere.db"], ["--storage", "--quick fixes it"]),
    ],
)
def test_tune_quick_refuses_the_flags_it_sets_and_bad_numbers(script, tmp_path, monkeypatch, args, words):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where --quick would make its storage, were it not refused
    monkeypatch.chdir(tmp_path)
    _refused(script("tune.py", "--quick", *args), *words)
    assert list(tmp_path.iterdir()) == []
