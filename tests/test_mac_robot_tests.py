"""scripts/robot_tests.py --quick runs end to end on the simulated robots and writes its report."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mac_envs.robots")

ROOT = Path(__file__).resolve().parents[1]


def _quick(tmp_path):
    # The small quick units are cached under results/ across test runs (trained once, a few seconds).
    return subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "robot_tests.py"),
            "--quick",
            "--workers",
            "1",
            "--results",
            str(tmp_path / "results"),
            "--units",
            str(ROOT / "results" / "robot_tests" / "units_quick"),
            "--docs",
            str(tmp_path / "docs"),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )


def test_robot_tests_quick(tmp_path):
    out = _quick(tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    report = (tmp_path / "docs" / "robot_tests_quick.md").read_text()
    assert "## (a) Camera test" in report and "## (b) Full MAC test" in report
    for robot in ("peoplebot", "aibo"):
        assert f"### {robot}" in report
        assert (tmp_path / "docs" / f"robot_tests_trajectories_{robot}_quick.png").stat().st_size > 1000
    assert (tmp_path / "docs" / "robot_tests_frames_quick.png").is_file()
    # Units trained once, on the grid envs, solved there (exhaustive error printed), and the same hashes reported
    # for every robot.
    assert "unit hashes: camera5x5=" in out.stdout
    errors = [float(line.split("exhaustive grid error ")[1].split()[0]) for line in out.stdout.splitlines()
              if "exhaustive grid error" in line]  # fmt: skip
    assert len(errors) == 2 and max(errors) <= 0.05
    # The MAC test with greedy and with drawn navigation moves, both in the report.
    assert "| 9x7 | greedy |" in report and "| 9x7 | sampled |" in report
    # The camera test: centred at 0 and 90 deg on every robot, never at -120 (past the pan range).
    for line in out.stdout.splitlines():
        if " camera: " in line:
            inside, past = line.split(" camera: ")[1].split(" succeed within +-90, ")
            assert inside.split("/")[0] == inside.split("/")[1]
            assert past.startswith("0/")
    # Coupling, the hand-coded baseline and fine-tuning are measured, in the same report.
    assert "## (c) Coupling and the hand-coded baseline" in report and "| hand-coded baseline |" in report
    assert "## (d) Fine-tuning on the robot" in report and "from scratch on the robot" in report
    # A second run reuses the cached units and trials (resumable).
    again = _quick(tmp_path)
    assert again.returncode == 0 and "unit hashes" in again.stdout
