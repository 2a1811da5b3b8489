"""Issue 27: the experiment commands refuse bad input before any work starts, and a report command whose input
does not exist writes nothing. Every report path here is under tmp_path; docs/ is never touched."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _script(name: str, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args], cwd=cwd, capture_output=True, text=True, timeout=600
    )


def _refused(out: subprocess.CompletedProcess, *words: str) -> str:
    assert out.returncode != 0, out.stdout[-2000:]
    last = out.stderr.strip().splitlines()[-1]
    assert "Traceback" not in out.stderr, out.stderr[-2000:]
    for word in words:
        assert word in last, last
    return last


# ------------------------------------------------------------------------------------------ data loss
def test_compare_report_only_refuses_a_missing_record(tmp_path):
    report, record = tmp_path / "comparison.md", tmp_path / "no_such_runs.jsonl"
    report.write_text("the good document\n")
    out = _script("compare.py", "--report-only", "--record", str(record), "--report", str(report),
                  "--log-folder", str(tmp_path / "logs"))  # fmt: skip
    _refused(out, "--record", str(record))
    assert report.read_text() == "the good document\n" and not record.exists()


def test_compare_status_refuses_a_missing_record(tmp_path):
    record = tmp_path / "typo.jsonl"
    out = _script("compare.py", "--status", "--record", str(record), "--log-folder", str(tmp_path / "logs"))
    _refused(out, "--record", str(record))


def test_tune_report_only_refuses_a_missing_storage(tmp_path):
    output, storage = tmp_path / "tuning.md", tmp_path / "typo" / "tuning.db"
    output.write_text("the good document\n")
    out = _script("tune.py", "--report-only", "--storage", str(storage), "--output", str(output),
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
def test_compare_refuses_bad_numbers_before_any_work(tmp_path, args, words):
    out = _script("compare.py", *args, "--report", str(tmp_path / "c.md"), "--log-folder", str(tmp_path / "logs"))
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
def test_tune_refuses_bad_numbers_before_any_work(tmp_path, args, words):
    storage = tmp_path / "t.db"
    out = _script("tune.py", *args, "--storage", str(storage), "--output", str(tmp_path / "t.md"),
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
def test_tune_quick_refuses_the_flags_it_sets_and_bad_numbers(tmp_path, monkeypatch, args, words):
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # where --quick would make its storage, were it not refused
    _refused(_script("tune.py", "--quick", *args, cwd=tmp_path), *words)
    assert list(tmp_path.iterdir()) == []
