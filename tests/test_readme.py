"""The README's code blocks run as written, and what it says of its results table and of the zoo holds (issue 29).

Every fenced block of README.md carries a marker on the line before its opening fence:

- ``<!-- run -->``: this test runs the block verbatim; ``<!-- run: slow -->`` likewise, in the slow tier (the
  registered ``slow`` marker: over about 15 s on 2 cores);
- ``<!-- not run: reason -->``: the block is not run, for the reason given (the test suite itself, a server that
  never exits, hours of work). A reason that starts with "example output" marks the output of the run block
  before it: it is compared with that block's real output, numbers and hashes aside.

A block with neither marker fails :func:`test_every_block_is_marked`. Python blocks run in a subprocess with this
interpreter (the venv's python), bash blocks with ``bash -e -o pipefail``, each in its own copy of the checkout in a
temporary folder: the code (``sb3_mac``, ``envs``) and ``.venv`` are linked, everything else tracked-looking is
copied, so every relative path of the README works and everything a block writes lands in the copy. Each block
must leave the copy's files as they were (a block that rewrites a committed document fails), and may add only
files that .gitignore ignores (what it leaves would otherwise show in a user's ``git status``). A block that sources
``scripts/setup.sh`` runs only when the venv's install marker is current (otherwise sourcing it would install the
copy into the venv).
"""

from __future__ import annotations

import fnmatch
import hashlib
import inspect
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: Linked into the copy, not copied: the code (its __pycache__, numba's compiled cache among it, is the checkout's)
#: and the venv.
LINKED = ("sb3_mac", "envs", ".venv")
#: Not copied: git's folder and what .gitignore ignores (outputs and caches).
SKIPPED = {".git", "results", "logs", "runs", "tb", "build", "dist", "__pycache__", ".pytest_cache", ".ruff_cache"}
SKIPPED |= {".import_linter_cache", ".grimp_cache"}
#: A subprocess's limit, seconds (a loaded machine runs the slow blocks several times slower than an idle one).
BLOCK_TIMEOUT = 900
MARKER = re.compile(r"<!--\s*(run(?::\s*(slow))?|not run:\s*(.+?))\s*-->")


@dataclass(frozen=True)
class Block:
    """One fenced block of the README: where it starts (1-based line of the fence), its language and code, and its
    marker (``"run"``, ``"run: slow"``, ``"not run"`` or None) with the reason of a block not run."""

    line: int
    language: str
    code: str
    marker: str | None
    reason: str = ""

    @property
    def runs(self) -> bool:
        return self.marker in ("run", "run: slow")

    @property
    def is_example_output(self) -> bool:
        return self.marker == "not run" and self.reason.startswith("example output")

    @property
    def name(self) -> str:
        first = next((line for line in self.code.splitlines() if line.strip()), "")
        return f"line{self.line}-{self.language}-{re.sub(r'[^A-Za-z0-9_.-]+', '_', first)[:40]}"


def readme_blocks(text: str) -> list[Block]:
    """The README's fenced blocks, in order, each with the marker on the line before its fence (or None)."""
    lines, blocks, i = text.splitlines(), [], 0
    while i < len(lines):
        opening = re.match(r"^```(\S*)\s*$", lines[i])
        if not opening:
            i += 1
            continue
        end = next((j for j in range(i + 1, len(lines)) if lines[j].startswith("```")), None)
        assert end is not None, f"README.md line {i + 1}: a fence that is never closed"
        found = MARKER.fullmatch(lines[i - 1].strip()) if i > 0 else None
        marker, reason = None, ""
        if found:
            marker = "run: slow" if found.group(2) else ("run" if found.group(1).startswith("run") else "not run")
            reason = found.group(3) or ""
        blocks.append(Block(i + 1, opening.group(1), "\n".join(lines[i + 1 : end]) + "\n", marker, reason))
        i = end + 1
    return blocks


BLOCKS = readme_blocks(README.read_text())
RUN_BLOCKS = [b for b in BLOCKS if b.runs]


def example_output_of(block: Block) -> Block | None:
    """The example-output block that follows ``block`` before any other run block, if there is one."""
    later = [b for b in BLOCKS if b.line > block.line]
    for other in later:
        if other.runs:
            return None
        if other.is_example_output:
            return other
    return None


def masked(lines: list[str]) -> list[str]:
    """Lines with unit hashes and numbers replaced and runs of spaces made one (the seconds, and the columns'
    padding around them, differ from run to run)."""
    out = []
    for line in lines:
        line = re.sub(r"\b[0-9a-f]{12}\b", "HASH", line)
        line = re.sub(r"[+-]?\d[\d,]*(?:\.\d+)?", "N", line)
        out.append(" ".join(line.split()))
    return out


def copy_checkout(dest: Path) -> dict[str, str]:
    """The checkout in ``dest`` (see the module docstring); returns the copied files' SHA-256 by relative path."""
    dest.mkdir(parents=True)
    for entry in sorted(ROOT.iterdir()):
        if entry.name in SKIPPED or entry.name.endswith(".egg-info"):
            continue
        target = dest / entry.name
        if entry.name in LINKED:
            target.symlink_to(entry, target_is_directory=entry.is_dir())
        elif entry.is_dir():
            shutil.copytree(entry, target, symlinks=True, ignore=shutil.ignore_patterns(*SKIPPED, "*.egg-info"))
        else:
            shutil.copy2(entry, target)
    return tree_digest(dest)


def tree_digest(folder: Path) -> dict[str, str]:
    """SHA-256 of every regular file below ``folder`` that is not below a linked entry, by relative path."""
    digests = {}
    for path in folder.rglob("*"):
        relative = path.relative_to(folder)
        if relative.parts[0] in LINKED or not path.is_file() or path.is_symlink():
            continue
        digests[relative.as_posix()] = hashlib.sha256(path.read_bytes()).hexdigest()
    return digests


def gitignore_patterns() -> list[str]:
    """The checkout's .gitignore patterns (its negations left out: they only re-include test data)."""
    lines = (ROOT / ".gitignore").read_text().splitlines()
    return [line.strip().rstrip("/") for line in lines if line.strip() and not line.startswith(("#", "!"))]


def git_ignores(path: str) -> bool:
    """Whether git ignores ``path`` (relative to the checkout): one of its parts matches a .gitignore pattern."""
    return any(fnmatch.fnmatch(part, pattern) for part in Path(path).parts for pattern in gitignore_patterns())


def setup_marker_is_current() -> bool:
    """Whether sourcing scripts/setup.sh would install nothing: its marker in .venv is newer than pyproject.toml."""
    marker = ROOT / ".venv" / ".sb3_mac_installed"
    python = ROOT / ".venv" / "bin" / "python"
    return python.exists() and marker.exists() and marker.stat().st_mtime >= (ROOT / "pyproject.toml").stat().st_mtime


def run_block(block: Block, folder: Path) -> subprocess.CompletedProcess:
    """Run ``block`` verbatim in ``folder`` (python: this interpreter on a file outside ``folder``; bash: ``bash -e
    -o pipefail``), with this venv first on PATH, as after ``source scripts/setup.sh``."""
    bin_dir = Path(sys.executable).parent
    env = {
        **os.environ,
        "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
        "VIRTUAL_ENV": str(bin_dir.parent),
    }
    if block.language == "python":
        script = folder.parent / f"block_{block.line}.py"
        script.write_text(block.code)
        command = [sys.executable, str(script)]
    else:
        command = ["bash", "-e", "-o", "pipefail", "-c", block.code]
    return subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, timeout=BLOCK_TIMEOUT)


# ------------------------------------------------------------------------------------------ the markers
def test_every_block_is_marked():
    assert BLOCKS, "no fenced block found in README.md"
    unmarked = [f"line {b.line}" for b in BLOCKS if b.marker is None]
    assert not unmarked, (
        "README.md blocks without '<!-- run -->', '<!-- run: slow -->' or '<!-- not run: reason -->' on the line "
        f"before the fence: {', '.join(unmarked)}"
    )
    for block in BLOCKS:
        if block.runs:
            assert block.language in ("python", "bash"), f"line {block.line}: a run block must be python or bash"
        else:
            assert block.reason.strip(), f"line {block.line}: 'not run' needs its reason"
    for block in (b for b in BLOCKS if b.is_example_output):
        assert any(b.runs and b.line < block.line for b in BLOCKS), f"line {block.line}: no run block before it"


def test_the_readme_gives_the_main_job_and_ci_runs_its_test_command():
    """The two commands, exactly; .ci/run runs the README's test command (it is its last line there)."""
    codes = [b.code.strip() for b in BLOCKS]
    main_job = "source scripts/setup.sh && python -m sb3_mac.drive"
    tests = "source scripts/setup.sh && python -m pytest -n 2"
    assert main_job in codes and tests in codes
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci[-1] == tests
    runs = {b.code.strip(): b for b in RUN_BLOCKS}
    assert main_job in runs and tests not in runs  # the suite does not run itself


# ------------------------------------------------------------------------------------------ the blocks
@pytest.mark.integration
@pytest.mark.parametrize(
    "block",
    [pytest.param(b, id=b.name, marks=[pytest.mark.slow] if b.marker == "run: slow" else []) for b in RUN_BLOCKS],
)
def test_a_marked_block_runs_as_written(block, tmp_path):
    if "scripts/setup.sh" in block.code and not setup_marker_is_current():
        pytest.skip(
            ".venv/.sb3_mac_installed is missing or older than pyproject.toml: sourcing scripts/setup.sh would "
            "install (source it once in the checkout first)"
        )
    folder = tmp_path / "checkout"
    before = copy_checkout(folder)
    done = run_block(block, folder)
    assert done.returncode == 0, (
        f"README.md line {block.line}:\n{block.code}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    after = tree_digest(folder)
    changed = sorted(path for path, digest in before.items() if after.get(path) != digest)
    assert not changed, f"README.md line {block.line} changed or removed files of the checkout: {changed}"
    unignored = sorted(path for path in after.keys() - before.keys() if not git_ignores(path))
    assert not unignored, f"README.md line {block.line} left files that git status would show: {unignored}"
    example = example_output_of(block)
    if example is not None:
        shown, real = masked(example.code.splitlines()), masked(done.stdout.splitlines())
        assert shown == real, (
            f"README.md line {example.line}: the example output is not what line {block.line} prints now (numbers "
            f"and hashes aside); paste a fresh run's output:\n{done.stdout}"
        )


# ------------------------------------------------------------------------------------------ what the README says
def test_the_results_block_is_what_the_committed_documents_give(tmp_path):
    """The README's results table is the reproduction's own, from docs/RESULTS.md and the committed trial rows
    (``python scripts/reproduce_paper.py --readme-only`` leaves README.md as it is): no number typed by hand."""
    from sb3_mac.experiments.reproduction_report import README_END, README_START, committed_results_table, update_readme

    text = README.read_text()
    assert text.count(README_START) == 1 and text.count(README_END) == 1
    copy = tmp_path / "README.md"
    copy.write_text(text)
    update_readme("\n".join(committed_results_table(ROOT / "docs")), copy)
    assert copy.read_text() == text, "README.md's results block is not what the committed documents give"
    block = text.split(README_START)[1].split(README_END)[0]
    assert len([line for line in block.splitlines() if line.startswith("| Table ")]) == 6
    assert "docs/RESULTS.md" in block and "docs/robot_tests.md" in block


def test_the_readme_says_the_zoo_default_is_population_mode_and_names_the_flag_for_drives_learner():
    text = " ".join(README.read_text().split())
    assert "zoo_configs/foster_ac.yml" in text and "population mode" in text and "winner mode" in text
    assert "-conf zoo_configs/foster_ac_paper.yml" in text
    shipped = yaml.safe_load((ROOT / "zoo_configs" / "foster_ac.yml").read_text())
    assert all("mode='population'" in entry["policy_kwargs"] for entry in shipped.values())


def test_the_paper_config_is_drives_learner_and_the_zoo_trains_drives_unit(tmp_path):
    """``-conf zoo_configs/foster_ac_paper.yml`` is FosterAC's class defaults (winner mode) with drive's grids, envs
    and budgets; a short zoo run with seed 0 gives the very unit ``train_unit`` gives with drive's settings at the
    same budget (the same unit hash)."""
    from sb3_mac import FosterAC
    from sb3_mac.experiments.unit_training import (
        PAPER_NAVIGATION_GAMMA,
        UNIT_ENVS,
        mac_unit_training,
        train_unit,
    )
    from sb3_mac.mac.units import unit_hash

    config = yaml.safe_load((ROOT / "zoo_configs" / "foster_ac_paper.yml").read_text())
    example = next(b for b in BLOCKS if b.is_example_output).code  # drive's units, as its output names them
    defaults = {k: p.default for k, p in inspect.signature(FosterAC.__init__).parameters.items()}
    for role, env_id in (("camera", "CameraGrid-v0"), ("navigation", "NavigationGrid-v0")):
        entry = config[env_id]
        assert set(entry) == {"env_kwargs", "n_envs", "n_timesteps", "policy"}  # nothing but the class defaults
        grid = tuple(entry["env_kwargs"]["grid"])
        assert f"{env_id} {grid[0]}x{grid[1]}" in example
        settings = mac_unit_training("foster_ac", role, grid, navigation_gamma=PAPER_NAVIGATION_GAMMA)
        assert settings["config"] == "defaults" and entry["n_envs"] == settings["n_envs"] == UNIT_ENVS
        budget = settings["eval_freq"] if settings["stop_when_solved"] else settings["n_timesteps"]
        assert entry["n_timesteps"] == budget  # the camera: drive's first check (the zoo cannot stop when solved)
        assert all(defaults[k] == v for k, v in settings.get("hyperparams", {}).items())

    steps, grid = 400, tuple(config["CameraGrid-v0"]["env_kwargs"]["grid"])
    command = [sys.executable, "-m", "sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0", "-conf"]
    command += [str(ROOT / "zoo_configs" / "foster_ac_paper.yml"), "-n", str(steps), "--seed", "0", "-f", "logs"]
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=BLOCK_TIMEOUT)
    assert done.returncode == 0, done.stderr[-3000:]
    zoo = FosterAC.load(tmp_path / "logs" / "foster_ac" / "CameraGrid-v0_1" / "CameraGrid-v0.zip", device="cpu")
    assert zoo.policy.mode == "winner" and zoo.n_envs == UNIT_ENVS and zoo.num_timesteps == steps
    for name in ("learning_rate", "critic_learning_rate", "gamma", "beta", "trace_decay", "lost_penalty"):
        assert getattr(zoo, name) == defaults[name], name
    settings = {**mac_unit_training("foster_ac", "camera", grid), "n_timesteps": steps}
    unit, _ = train_unit("foster_ac", "camera", grid, tmp_path / "units", seed=0, **settings)
    assert unit_hash(zoo, "camera", grid) == unit_hash(unit, "camera", grid)
