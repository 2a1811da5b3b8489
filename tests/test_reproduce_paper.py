"""The reproduction (sb3_mac.experiments.reproduce_paper): the paper's numbers and their checks, the two
test-start protocols, the paper's selection rule and our tie-break, and the quick run end to end, killed (SIGKILL)
half-way and restarted, giving byte-identical tables (the protocol's defaults: test_reproduction_protocol.py)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import mac_envs  # noqa: F401  (registers the envs)
from sb3_mac.evaluation import evaluate_exhaustive, greedy_from_every_start
from sb3_mac.experiments import paper
from sb3_mac.experiments.reproduction import protocol_errors, select_best


class Constant:
    """Always the same action (a poor policy with a known, non-zero error)."""

    def __init__(self, action):
        self.action = action

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.full(len(np.atleast_2d(observation)), self.action), None


def test_paper_errors_are_counts_over_half_the_nodes_but_camera_33x25():
    fits = {
        (name, grid): paper.fitting_numerator(v, paper.half_nodes(grid))
        for name, table in paper.SIMULATED_ERROR.items()
        for grid, v in table.items()
    }
    assert fits["CameraGrid-v0", (5, 5)] == 1 and paper.half_nodes((5, 5)) == 13
    assert fits["CameraGrid-v0", (20, 20)] == 25 and paper.half_nodes((20, 20)) == 200
    assert fits["NavigationGrid-v0", (33, 25)] == 33 and paper.half_nodes((33, 25)) == 413
    assert [key for key, k in fits.items() if k is None] == [("CameraGrid-v0", (33, 25))]


def test_paper_self_checks_find_the_known_inconsistencies():
    checks = {(c.table, c.what.split(" (")[0]): c for c in paper.consistency_checks()}
    table10 = checks["Table 10", "average error from all trials"]
    assert (table10.printed, table10.consistent) == ("25.08", False)
    assert table10.computed == "17.9143; the printed value is their sum 627 / 25 = 25.0800"  # over 25, not 35
    table7 = checks["Table 7", "average error from all trials"]
    assert (table7.printed, table7.computed, table7.consistent) == ("17.9143", "17.9143", True)
    assert not checks["Table 9", "average error from all trials"].consistent  # 48.56 is not the mean of its rows
    (shared,) = [c for (table, _), c in checks.items() if table == "Table 10 vs Table 7"]
    assert shared.computed == "35/35 identical"
    assert all(c.consistent for (t, w), c in checks.items() if w.startswith("row "))  # every row Avg is right


def test_paper_protocol_is_unbiased_and_exhaustive_is_exact():
    grid = (5, 5)
    model = Constant(0)
    exhaustive = evaluate_exhaustive(model, "CameraGrid-v0", {"grid": grid})
    outcomes = greedy_from_every_start(model, "CameraGrid-v0", {"grid": grid})
    assert outcomes.wrong_moves.sum() == exhaustive.wrong_moves and len(outcomes.starts) == 24
    p = protocol_errors(model, "CameraGrid-v0", grid, draws=4000, seed=1)
    assert p.half == 13 and p.exhaustive == exhaustive.error > 0
    # Each draw is wrong moves over 13 distinct starts: a multiple of 1/13, and on average the exhaustive error.
    assert np.allclose(np.round(p.draws * 13), p.draws * 13)
    assert p.mean == pytest.approx(exhaustive.error, rel=0.03)
    assert p.interval()[0] < exhaustive.error < p.interval()[1]


def test_selection_by_the_papers_rule_takes_the_lowest_error_and_breaks_ties_by_gamma_then_seed():
    from types import SimpleNamespace

    from sb3_mac.experiments.reproduction import Network

    nets = {
        Network("CameraGrid-v0", (5, 5), 0.9, 0): SimpleNamespace(final_error=0.0, final_success_rate=1.0),
        Network("CameraGrid-v0", (5, 5), 0.6, 1): SimpleNamespace(final_error=0.0, final_success_rate=1.0),
        Network("CameraGrid-v0", (5, 5), 0.6, 0): SimpleNamespace(final_error=0.1, final_success_rate=1.0),
    }
    assert select_best(nets)["CameraGrid-v0", (5, 5)] == Network("CameraGrid-v0", (5, 5), 0.6, 1)


def test_a_higher_success_rate_wins_a_tie_on_error_before_gamma():
    from types import SimpleNamespace

    from sb3_mac.experiments.reproduction import Network, tied_at_top

    low_gamma, high_gamma = Network("CameraGrid-v0", (5, 5), 0.6, 0), Network("CameraGrid-v0", (5, 5), 0.9, 0)
    nets = {
        low_gamma: SimpleNamespace(final_error=0.0, final_success_rate=0.9),
        high_gamma: SimpleNamespace(final_error=0.0, final_success_rate=1.0),
    }
    assert select_best(nets)["CameraGrid-v0", (5, 5)] == high_gamma
    assert tied_at_top(nets)["CameraGrid-v0", (5, 5)] == [high_gamma]


def test_our_tie_break_is_an_option_breaking_ties_by_the_drawn_move_error_asking_only_the_tied_networks():
    from types import SimpleNamespace

    from sb3_mac.experiments.reproduction import Network

    tied_low, tied_high, worse = (Network("NavigationGrid-v0", (9, 7), g, 0) for g in (0.6, 0.9, 0.7))
    nets = {
        tied_low: SimpleNamespace(final_error=0.0, final_success_rate=1.0),
        tied_high: SimpleNamespace(final_error=0.0, final_success_rate=1.0),
        worse: SimpleNamespace(final_error=0.2, final_success_rate=1.0),
    }
    asked = []

    def drawn(net):
        asked.append(net)
        return {tied_low: 3.5, tied_high: 0.4}[net]

    assert select_best(nets, drawn)["NavigationGrid-v0", (9, 7)] == tied_high  # gamma 0.9: its drawn moves are sharper
    assert sorted(asked, key=lambda n: n.gamma) == [tied_low, tied_high]  # never the worse network
    assert select_best(nets)["NavigationGrid-v0", (9, 7)] == tied_low  # the paper's rule: the lower gamma


def _command(folder: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "sb3_mac.experiments.reproduce_paper",
        "--quick",
        "--workers",
        "0",
        "--log-folder",
        str(folder),
    ]


#: A quick reproduction takes about 15 s on an idle 2-core machine and up to about 50 s under a load of 4.7:
#: the deadlines below are over 3x that.
QUICK_RUN_TIMEOUT = 400


@pytest.mark.slow
@pytest.mark.integration
def test_quick_run_killed_and_restarted_gives_identical_tables(tmp_path):
    clean = subprocess.run(_command(tmp_path / "clean"), capture_output=True, text=True, timeout=QUICK_RUN_TIMEOUT)
    assert clean.returncode == 0, clean.stderr[-3000:]
    text = (tmp_path / "clean" / "RESULTS.md").read_text()
    for needle in ("## Table 3", "## Table 4", "## Tables 5-11", "## Tables 12-14", "Table 10", "25.08", "17.9143"):
        assert needle in text
    for needle in ("simulated", "## The tilt cut", "Table 13 row mean (calibration)", "independent defects"):
        assert needle in text
    assert "floor" not in text.lower() and "within 2 cm of" not in text
    assert (tmp_path / "clean" / "fig12_CameraGrid_simulated.png").stat().st_size > 1000
    trials = [json.loads(line) for line in (tmp_path / "clean" / "data" / "reproduction_trials.jsonl").open()]
    assert len(trials) == int(re.search(r"(\d+) robot trials", text).group(1)) and not any("poses" in r for r in trials)
    assert {r["options"] for r in trials} == {"paper", "paper/uniform tilt cut"}
    from sb3_mac.experiments.reproduction_report import committed_results_table

    headline = text.split("## Headline")[1].split("\n## ")[0]
    table = [line for line in headline.splitlines() if line.startswith("|")]
    assert len(table) == 2 + 6 and table == committed_results_table(tmp_path / "clean")  # both paths, one table

    folder = tmp_path / "killed"
    process = subprocess.Popen(
        _command(folder), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.monotonic() + 180
    while not list((folder / "runs").glob("*/result.json")) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert process.poll() is None, "the quick run finished before it could be killed"
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert process.returncode == -signal.SIGKILL
    assert not (folder / "tables.md").exists()
    finished = len(list((folder / "runs").glob("*/result.json")))
    assert 1 <= finished < 6  # killed half-way through the six trainings
    again = subprocess.run(_command(folder), capture_output=True, text=True, timeout=QUICK_RUN_TIMEOUT)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"reusing {finished} finished" in again.stdout
    assert (folder / "tables.md").read_bytes() == (tmp_path / "clean" / "tables.md").read_bytes()


def test_a_cut_trial_line_counts_as_unfinished(tmp_path):
    from sb3_mac.experiments.reproduction import TRIALS_FILE, run_robot_trials
    from sb3_mac.experiments.robot_trials import TRIALS_VERSION, TrialRecord

    (tmp_path / TRIALS_FILE).write_text('{"version": "' + TRIALS_VERSION + '", "key": "0123", "result": {"st')
    record = TrialRecord(tmp_path / TRIALS_FILE)
    assert len(record) == 0 and record.skipped == 1
    assert run_robot_trials([], tmp_path, workers=0) == []


def test_plan_rejects_bad_counts():
    from sb3_mac.experiments.reproduction import full_plan

    with pytest.raises(ValueError, match="mac_seeds"):
        full_plan(mac_seeds=0)


# ------------------------------------------------------------------------------------------ issue 27
@pytest.mark.parametrize(
    "args, words",
    [
        (["--mac-seeds", "0"], ["--mac-seeds", "0"]),
        (["--camera-seeds", "-1"], ["--camera-seeds", "-1"]),
        (["--max-steps", "0"], ["--max-steps", "0"]),
        (["--workers", "-1"], ["--workers", "-1"]),
        (["--quick", "--mac-seeds", "0"], ["--mac-seeds", "0"]),
        (["--quick", "--mac-seeds", "3"], ["--mac-seeds", "--quick fixes it"]),
        (["--quick", "--max-steps", "900"], ["--max-steps", "--quick fixes it"]),
        (["--quick", "--update-readme"], ["--update-readme", "--quick fixes it"]),
        (["--quick", "--robots", "minibot"], ["--robots", "--quick fixes it"]),
        (["--robots", "nosuchrobot"], ["nosuchrobot"]),
    ],
)
def test_reproduction_refuses_bad_numbers_before_any_work(capsys, args, words):
    from sb3_mac.experiments.reproduce_paper import parse_args

    with pytest.raises(SystemExit) as stopped:
        parse_args(args)
    assert stopped.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert all(word in last for word in words), last


def test_reproduction_touches_the_readme_only_when_asked(tmp_path, monkeypatch):
    from sb3_mac.experiments.reproduce_paper import parse_args, publish
    from sb3_mac.experiments.reproduction_report import README_END, README_START, README_TABLE_NOTE

    monkeypatch.chdir(tmp_path)
    readme = tmp_path / "README.md"
    before = f"# a README\n{README_START}\n| the published table |\n{README_END}\n"
    readme.write_text(before)
    headline = "- a bullet that stays in RESULTS.md\n\n| a | new |\n|---|---|\n| results | table |"
    args = parse_args(["--output", str(tmp_path / "elsewhere" / "RESULTS.md")])
    assert args.update_readme is False
    publish(args.output, "document\n", headline, args.update_readme)
    assert readme.read_text() == before and args.output.read_text() == "document\n"
    asked = parse_args(["--update-readme"])
    publish(tmp_path / "RESULTS.md", "document\n", headline, asked.update_readme)
    text = readme.read_text()
    assert "| results | table |" in text and "the published table" not in text and "a bullet" not in text
    assert f"| results | table |\n\n{README_TABLE_NOTE}\n{README_END}" in text
    assert "](docs/RESULTS.md)" in README_TABLE_NOTE and "](docs/robot_tests.md)" in README_TABLE_NOTE
    with pytest.raises(ValueError, match="no results table"):
        publish(tmp_path / "RESULTS.md", "document\n", "- bullets only", True)


def test_readme_only_rewrites_the_results_table_from_the_committed_documents_and_runs_nothing(tmp_path, monkeypatch):
    """``--readme-only``: the table from RESULTS.md's Tables 3-4 and the committed trial rows, into README.md; no
    training folder is made. A RESULTS.md without Table 3 is refused, naming it."""
    from sb3_mac.experiments.reproduce_paper import main, parse_args
    from sb3_mac.experiments.reproduction_report import README_END, README_START, committed_grid_errors

    root = Path(__file__).resolve().parents[1]
    (tmp_path / "docs" / "data").mkdir(parents=True)
    for name in ("RESULTS.md", "data/reproduction_trials.jsonl"):
        (tmp_path / "docs" / name).write_bytes((root / "docs" / name).read_bytes())
    (tmp_path / "README.md").write_text(f"# a README\n{README_START}\nold\n{README_END}\nthe rest\n")
    monkeypatch.chdir(tmp_path)
    assert main(["--readme-only"]) == 0
    text = (tmp_path / "README.md").read_text()
    table = [line for line in text.split(README_START)[1].split(README_END)[0].splitlines() if line.startswith("|")]
    assert [line.split(" | ")[0] for line in table[2:]] == [
        f"| Table {n}" + rest
        for n, rest in (
            (3, ": camera unit, on its grid"),
            (4, ": navigation unit, on its grid"),
            (8, ": camera test, peoplebot"),
            (11, ": camera test, aibo"),
            (13, ": full MAC test, peoplebot"),
            (14, ": full MAC test, aibo"),
        )
    ]
    assert "old" not in text and text.endswith(f"{README_END}\nthe rest\n") and not (tmp_path / "results").exists()
    errors = committed_grid_errors((root / "docs" / "RESULTS.md").read_text())
    assert {env: len(sizes) for env, sizes in errors.items()} == {"CameraGrid-v0": 6, "NavigationGrid-v0": 6}
    with pytest.raises(ValueError, match="Table 3"):
        committed_grid_errors("# no tables\n")
    with pytest.raises(SystemExit):
        parse_args(["--quick", "--readme-only"])


def test_robot_tests_summary_rewrites_only_results_robot_test_parts_from_the_committed_rows(tmp_path, monkeypatch):
    """``--robot-tests-summary``: RESULTS.md's headline bullet on our controller and its robot-tests section come
    from ``data/robot_tests_trials.jsonl`` (the held-out goal's verdict included); every other line is kept, nothing
    is trained; a missing rows file or a document without those parts is refused, and nothing is written."""
    from sb3_mac.experiments.reproduce_paper import main
    from sb3_mac.experiments.reproduction_report import ROBOT_TESTS_HEADING

    monkeypatch.chdir(tmp_path)
    docs = tmp_path / "docs"
    (docs / "data").mkdir(parents=True)
    results = docs / "RESULTS.md"
    before = (
        "# Results\n\n## Headline\n\n- a kept bullet\n- **Our controller** (old words)\n\n## Table 3\n\nkept table\n\n"
        f"{ROBOT_TESTS_HEADING}\n\n- an old summary line\n\n## Discussion\n\nkept discussion\n"
    )
    results.write_text(before)
    with pytest.raises(SystemExit, match=r"robot_tests_trials\.jsonl: no such file; nothing written"):
        main(["--robot-tests-summary"])
    assert results.read_text() == before
    row = {"part": "held_out", "robot": "aibo", "navigation_grid": [9, 7], "goal_entry_cm": 5.0}
    rows = [{**row, "status": "reached", "final_distance_cm": 5.5}] * 18 + [
        {**row, "status": "reached", "final_distance_cm": 1.0}
    ] * 2
    (docs / "data" / "robot_tests_trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert main(["--robot-tests-summary"]) == 0
    text = results.read_text()
    for kept in ("- a kept bullet", "kept table", "## Discussion\n\nkept discussion"):
        assert kept in text
    assert "old words" not in text and "an old summary line" not in text
    bullet = next(line for line in text.splitlines() if line.startswith("- **Our controller**"))
    assert "**not met**" in bullet and "aibo 9x7" in bullet and "(0 of 1 " in bullet
    section = text.split(ROBOT_TESTS_HEADING)[1].split("## Discussion")[0]
    assert "aibo (simulated), ours on held-out starts" in section and "9x7 18/20" in section
    assert not (tmp_path / "results").exists()  # nothing trained or run
    results.write_text("# Results without the parts\n")
    with pytest.raises(SystemExit, match="expected one headline bullet"):
        main(["--robot-tests-summary"])
    assert results.read_text() == "# Results without the parts\n"
