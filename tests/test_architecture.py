"""The layers of ARCHITECTURE.md hold: import-linter's contracts (pyproject.toml) pass, fail on one wrong-way
import, and no two modules of sb3_mac/mac_envs import each other, directly or in a loop."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("importlinter")
grimp = pytest.importorskip("grimp")

ROOT = Path(__file__).resolve().parent.parent
#: Generous for a loaded 2-core machine: one run takes about a second.
TIMEOUT = 120


def lint_imports(cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """``lint-imports`` in ``cwd`` (reading its ``pyproject.toml``), without a cache."""
    script = Path(sys.executable).with_name("lint-imports")
    command = [str(script)] if script.exists() else [shutil.which("lint-imports") or "lint-imports"]
    return subprocess.run(
        [*command, "--no-cache", "--no-logo"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )


@pytest.mark.integration
def test_the_import_contracts_hold():
    proc = lint_imports(ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 broken" in proc.stdout


def copy_of_the_packages(tmp_path: Path) -> Path:
    """sb3_mac/, envs/ (as mac_envs/, its import name) and pyproject.toml, copied into ``tmp_path``."""
    ignore = shutil.ignore_patterns("__pycache__", "*.nbc", "*.nbi")
    shutil.copytree(ROOT / "sb3_mac", tmp_path / "sb3_mac", ignore=ignore)
    shutil.copytree(ROOT / "envs", tmp_path / "mac_envs", ignore=ignore)
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


@pytest.mark.integration
@pytest.mark.parametrize(
    ("module", "line", "broken"),
    [
        ("sb3_mac/foster_ac/equations.py", "import sb3_mac.experiments", "Layers:"),  # a unit imports experiments
        ("sb3_mac/mac/search.py", "import mac_envs.robots", "MAC layer knows nothing"),
        ("mac_envs/contract.py", "import sb3_mac.place_cells", "imports nothing of sb3_mac"),
        ("sb3_mac/experiments/record.py", "import sb3_mac.experiments.runner", "nothing of the runner"),  # a loop
    ],
)
def test_one_wrong_way_import_breaks_its_contract(tmp_path, module, line, broken):
    copy = copy_of_the_packages(tmp_path)
    path = copy / module
    text = path.read_text()
    head, sep, rest = text.partition("from __future__ import annotations\n")
    path.write_text(f"{head}{sep}{line}\n{rest}" if sep else f"{line}\n{text}")
    env = dict(os.environ, PYTHONPATH=str(copy))
    where = subprocess.run(
        [sys.executable, "-c", "import importlib.util as u; print(u.find_spec('sb3_mac').origin)"],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert Path(where.stdout.strip()).is_relative_to(copy), "the copy must be the sb3_mac that is linted"
    proc = lint_imports(copy, env)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    verdict = re.search(rf"{re.escape(broken)}[^.]*?\b(KEPT|BROKEN)\b", " ".join(proc.stdout.split()))
    assert verdict is not None and verdict.group(1) == "BROKEN", proc.stdout


def strongly_connected_components(graph: dict[str, set[str]]) -> list[set[str]]:
    """Tarjan's algorithm, iteratively: every strongly connected component of ``graph`` (node -> successors)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(graph[root]))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, successors = work[-1]
            for successor in successors:
                if successor not in index:
                    index[successor] = low[successor] = len(index)
                    stack.append(successor)
                    on_stack.add(successor)
                    work.append((successor, iter(graph.get(successor, ()))))
                    break
                if successor in on_stack:
                    low[node] = min(low[node], index[successor])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.add(member)
                        if member == node:
                            break
                    components.append(component)
    return components


def test_the_component_finder_finds_a_loop():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert sorted(map(sorted, strongly_connected_components(graph))) == [["a", "b", "c"], ["d"], ["e"]]


def test_no_two_modules_import_each_other_directly_or_in_a_loop():
    """Function-level and TYPE_CHECKING imports count, as grimp finds them."""
    graph = grimp.build_graph("sb3_mac", "mac_envs", cache_dir=None)
    edges = {module: set(graph.find_modules_directly_imported_by(module)) for module in graph.modules}
    loops = [sorted(component) for component in strongly_connected_components(edges) if len(component) > 1]
    assert loops == []
    assert "sb3_mac.experiments.spec" in edges["sb3_mac.experiments.record"]  # the graph is the real one
