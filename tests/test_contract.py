"""The contract that platform independence rests on is defined once, in mac_envs.contract.

The action indices, the paper's grid sizes, the roles and their env ids, the camera budget and the named tick
limits: the library and the scripts import them from there. A second literal definition anywhere is a copy
that can drift, so this test reads every source file and fails on one.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import mac_envs
from mac_envs import contract

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(p for folder in ("sb3_mac", "envs", "scripts") for p in (ROOT / folder).rglob("*.py"))
CONTRACT_FILE = ROOT / "envs" / "contract.py"

#: Names that only the contract may bind to a literal value.
NAMES = {
    "TILT_UP", "TILT_DOWN", "PAN_LEFT", "PAN_RIGHT", "FORWARD", "BACKWARD", "ROTATE_LEFT", "ROTATE_RIGHT",
    "CAMERA_ACTION_NAMES", "BASE_ACTION_NAMES", "ROLES", "ENV_IDS", "CAMERA_GRIDS", "NAVIGATION_GRIDS",
    "CAMERA_SIZES", "NAVIGATION_SIZES", "PAPER_GAMMAS", "GAMMAS", "CAMERA_TEST_SECONDS", "PAPER_SECONDS",
    "ROBOT_TEST_MAX_TICKS", "DRIVE_MAX_TICKS", "DEFAULT_MAX_STEPS", "MAC_MAX_STEPS",
}  # fmt: skip
#: Literal values that only the contract may write.
VALUES = {
    contract.CAMERA_GRIDS: "the paper's camera sizes",
    contract.NAVIGATION_GRIDS: "the paper's navigation sizes",
    contract.CAMERA_ACTION_NAMES: "the camera actions' names",
    contract.BASE_ACTION_NAMES: "the base actions' names",
}


def _literal(node: ast.AST):
    try:
        return ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return None


def _frozen(value):
    """A literal as a hashable value (lists as tuples), or None if it has a mapping or a set in it."""
    if isinstance(value, (list, tuple)):
        items = tuple(_frozen(v) for v in value)
        return None if any(i is None for i in items) and None not in value else items
    return value if isinstance(value, (int, float, str, bool)) else None


def _is_literal(node: ast.AST) -> bool:
    return _literal(node) is not None or (isinstance(node, ast.Tuple) and all(_is_literal(e) for e in node.elts))


def _copies(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        targets: list[ast.AST] = []
        value = None
        if isinstance(node, ast.Assign):
            targets, value = node.targets, node.value
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            targets, value = [node.target], node.value
        for target in targets:
            names = target.elts if isinstance(target, ast.Tuple) else [target]
            for name in names:
                if isinstance(name, ast.Name) and name.id in NAMES and _is_literal(value):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} binds {name.id} to a literal")
        if isinstance(node, (ast.Tuple, ast.List)):
            value = _frozen(_literal(node))
            if value in VALUES:
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} writes {VALUES[value]} again")
        if isinstance(node, ast.Dict):
            value = _literal(node)
            if (
                isinstance(value, dict)
                and {"camera", "navigation"} <= set(value)
                and set(value.values()) == set(contract.ENV_IDS.values())
            ):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} maps the roles to their env ids again")
        if isinstance(node, ast.Call) and any(
            isinstance(a, ast.Constant) and str(a.value) in ("--max-steps", "--max-ticks") for a in node.args
        ):
            for keyword in node.keywords:
                value = keyword.value.value if isinstance(keyword.value, ast.Constant) else None
                if keyword.arg == "default" and isinstance(value, (int, float)) and not isinstance(value, bool):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} writes a tick limit as a literal")
    return found


def test_the_sources_are_read():
    assert CONTRACT_FILE in SOURCES and len(SOURCES) > 50


@pytest.mark.parametrize("path", [p for p in SOURCES if p != CONTRACT_FILE], ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_defines_the_contract_again(path):
    assert _copies(path) == []


def test_the_checker_finds_a_copy(tmp_path):
    """The check can fail: each kind of copy is found in a module that makes it."""
    bad = tmp_path / "bad.py"
    bad.write_text(
        "TILT_UP, TILT_DOWN, PAN_LEFT, PAN_RIGHT = 0, 1, 2, 3\n"
        "SIZES = ((5, 5), (9, 7), (10, 10), (17, 13), (20, 20), (33, 25))\n"
        "IDS = {'camera': 'CameraGrid-v0', 'navigation': 'NavigationGrid-v0'}\n"
        "DEFAULT_MAX_STEPS = 3000\n"
        "parser.add_argument('--max-steps', type=int, default=1500)\n"
    )
    found = _copies_in(bad)
    assert len(found) == 8, found  # four action names, the sizes, the ids, a named limit, a flag's limit


def _copies_in(path: Path) -> list[str]:
    global ROOT
    saved, ROOT = ROOT, path.parent
    try:
        return _copies(path)
    finally:
        ROOT = saved


def test_the_consumers_hold_the_contract_objects():
    from sb3_mac.experiments import paper
    from sb3_mac.mac import robot, units

    assert mac_envs.CAMERA_GRIDS is contract.CAMERA_GRIDS and mac_envs.NAVIGATION_GRIDS is contract.NAVIGATION_GRIDS
    assert paper.CAMERA_SIZES is contract.CAMERA_GRIDS and paper.GAMMAS is contract.PAPER_GAMMAS
    assert units.ROLES is contract.ROLES
    assert robot.CAMERA_ACTION_NAMES is contract.CAMERA_ACTION_NAMES
    assert (contract.TILT_UP, contract.TILT_DOWN, contract.PAN_LEFT, contract.PAN_RIGHT) == (0, 1, 2, 3)
    assert (contract.FORWARD, contract.BACKWARD, contract.ROTATE_LEFT, contract.ROTATE_RIGHT) == (0, 1, 2, 3)


def test_camera_budget_is_the_papers_60_seconds_of_head_slew():
    assert contract.camera_budget_ticks(90.0, 0.9, 0.9) == 6000  # 60 s x 90 deg/s / 0.9 deg per step
    assert contract.camera_budget_ticks(100.0, 0.9, 1.8) == 3333  # the slower (coarser) axis counts
    with pytest.raises(ValueError, match="slew_deg_per_s must be a finite number > 0, got 0"):
        contract.camera_budget_ticks(0, 0.9, 0.9)


def test_normalisation_is_the_grid_envs_observation():
    import gymnasium as gym

    env = gym.make("mac_envs:CameraGrid-v0", grid=(9, 7))
    for node in [(0, 0), (8, 6), (3, 5)]:
        assert (env.unwrapped.normalise(node) == contract.normalise_node(node, (9, 7))).all()
