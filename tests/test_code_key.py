"""The code part of cache keys: an edited comment keeps the key, an edited line of code changes it."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

from sb3_mac.experiments import code_key as ck


@pytest.fixture
def package(tmp_path, monkeypatch):
    """A package ``keypkg`` of three modules: ``a`` imports ``b`` inside a function, ``c`` is not imported."""
    root = tmp_path / "keypkg"
    root.mkdir()
    (root / "__init__.py").write_text("")
    (root / "a.py").write_text('"""Module a."""\n\n\ndef f():\n    from keypkg import b\n\n    return b.g()\n')
    (root / "b.py").write_text("# a comment\ndef g():\n    return 1\n")
    (root / "c.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(ck, "OWN_PACKAGES", ("keypkg",))
    for cached in (ck._source_file, ck._parsed, ck.module_hash):
        cached.cache_clear()
    yield root
    for cached in (ck._source_file, ck._parsed, ck.module_hash):
        cached.cache_clear()
    for name in [m for m in sys.modules if m.startswith("keypkg")]:
        del sys.modules[name]


def _key() -> str:
    for cached in (ck._parsed, ck.module_hash):
        cached.cache_clear()
    return ck.code_key(["keypkg.a"])


def test_the_closure_follows_imports_inside_functions(package):
    assert ck.import_closure(["keypkg.a"]) == ("keypkg", "keypkg.a", "keypkg.b")


def test_comments_and_docstrings_keep_the_key_code_changes_it(package):
    before = _key()
    (package / "b.py").write_text("# another comment\ndef g():\n    '''Now with a docstring.'''\n    return 1\n")
    (package / "a.py").write_text((package / "a.py").read_text().replace("Module a.", "Module a, reworded."))
    assert _key() == before
    (package / "c.py").write_text("X = 2\n")  # not imported by a: not part of its key
    assert _key() == before
    (package / "b.py").write_text("def g():\n    return 2\n")  # what an imported module does
    assert _key() != before


def test_library_versions_are_part_of_the_key(package, monkeypatch):
    before = _key()
    monkeypatch.setattr(ck, "library_versions", lambda: {"torch": "0.0"})
    assert _key() != before


def test_bad_roots_and_lengths_are_refused(package):
    with pytest.raises(ValueError, match="'json' is not a module of keypkg"):
        ck.code_key(["json"])
    with pytest.raises(ValueError, match="length must be an integer from 8 to 64, got 4"):
        ck.code_key(["keypkg.a"], length=4)


def test_a_learner_key_covers_the_envs_and_the_evaluation():
    closure = ck.import_closure(["sb3_mac.foster_ac.foster_ac", *ck.RUN_MODULES])
    for module in ("mac_envs.grid_env", "mac_envs.contract", "sb3_mac.evaluation", "sb3_mac.place_cells"):
        assert module in closure
    assert not any(m.startswith(("sb3_mac.experiments", "sb3_mac.mac", "mac_envs.robots")) for m in closure)


def test_a_parent_package_is_hashed_but_its_own_imports_are_not_followed(package):
    """``from keypkg.b import g`` runs keypkg's __init__ (hashed) but uses b alone: what keypkg imports is not
    followed; ``from keypkg import NAME`` takes a name from the package itself, so its imports are."""
    (package / "__init__.py").write_text("from keypkg.c import X\n")
    (package / "a.py").write_text("from keypkg.b import g\n")
    ck._parsed.cache_clear()
    assert ck.import_closure(["keypkg.a"]) == ("keypkg", "keypkg.a", "keypkg.b")
    before = _key()
    (package / "c.py").write_text("X = 2\n")
    assert _key() == before  # a sibling the package re-exports is no part of a's key
    (package / "__init__.py").write_text("from keypkg.c import X\nY = 1\n")
    assert _key() != before  # the package's own code is
    (package / "a.py").write_text("from keypkg import X\n")
    ck._parsed.cache_clear()
    assert "keypkg.c" in ck.import_closure(["keypkg.a"])
    (package / "a.py").write_text("from keypkg import b\n")  # a submodule by name: the package is only its parent
    ck._parsed.cache_clear()
    assert ck.import_closure(["keypkg.a"]) == ("keypkg", "keypkg.a", "keypkg.b")


# ---------------------------------------------------------------- per-learner run keys on a copy of the tree
ROOT = Path(__file__).resolve().parents[1]
#: The runs whose keys the edits below move or keep: a zoo algorithm and the modules its hyperparameters name.
RUNS = {
    "foster_ac": ("foster_ac", ()),
    "ppo": ("ppo", ()),
    "dqn": ("dqn", ()),
    "ppo_placecells": ("ppo", ("sb3_mac.place_cells",)),
    "q_learning": ("q_learning", ()),
    "q_lambda": ("q_lambda", ()),
    "dyna_q": ("dyna_q", ()),
    "rmax": ("rmax", ()),
}


#: Parsed sources and module hashes by (module, source text), shared by the tests below: what the code key
#: computes from a module's source alone, so an edited copy is parsed and hashed again and nothing else is.
_BY_SOURCE: dict[tuple[str, str, bytes], object] = {}


def _by_source(what: str, compute):
    def cached(module: str):
        path = ck._source_file(module)
        if path is None:
            return compute(module)
        key = (what, module, path.read_bytes())
        if key not in _BY_SOURCE:
            _BY_SOURCE[key] = compute(module)
        return _BY_SOURCE[key]

    return cached


def _clear_key_caches() -> None:
    from sb3_mac.experiments import robot_trials

    for cached in (ck.run_code_key, robot_trials.trial_code_key):
        cached.cache_clear()


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A copy of ``sb3_mac/`` and ``envs/`` (``mac_envs``) that the code keys read instead of the checkout's:
    edit a file of the copy and the keys see the edit (nothing is imported from the copy)."""
    copy = tmp_path / "tree"
    for folder in ("sb3_mac", "envs"):
        shutil.copytree(ROOT / folder, copy / folder, ignore=shutil.ignore_patterns("__pycache__", "*.nbc", "*.nbi"))
    real = ck._source_file

    def source_in_copy(module: str) -> Path | None:
        path = real(module)
        if path is None or not path.resolve().is_relative_to(ROOT):  # a library's module: as it is
            return path
        return copy / path.resolve().relative_to(ROOT)

    monkeypatch.setattr(ck, "_source_file", source_in_copy)
    monkeypatch.setattr(ck, "_parsed", _by_source("parsed", ck._parsed.__wrapped__))
    monkeypatch.setattr(ck, "module_hash", _by_source("hash", ck.module_hash.__wrapped__))
    _clear_key_caches()
    yield copy
    _clear_key_caches()  # keys of the copy: never those of the checkout


def _edit(path: Path) -> None:
    path.write_text(path.read_text() + "\n_EDITED_FOR_A_TEST = 1\n")  # a change to what the module does
    _clear_key_caches()


def _keys() -> dict[str, str]:
    from sb3_mac.experiments.robot_trials import trial_code_key

    keys = {name: ck.run_code_key(algo, modules) for name, (algo, modules) in RUNS.items()}
    keys["trial_foster_ac"] = trial_code_key(("foster_ac",))
    keys["finetune_foster_ac"] = trial_code_key(("foster_ac",), "finetune")
    keys["trial_ppo"] = trial_code_key(("ppo",))
    return keys


def _moved(before: dict[str, str]) -> set[str]:
    after = _keys()
    return {name for name in before if after[name] != before[name]}


def test_the_keys_read_the_copy_and_differ_per_learner(tree):
    keys = _keys()
    assert keys["ppo"] == keys["dqn"]  # SB3's algorithms: the shared modules and the versions only
    assert len({keys[name] for name in RUNS if name != "dqn"}) == len(RUNS) - 1


def test_editing_one_tabular_learner_moves_its_own_runs_keys_only(tree):
    before = _keys()
    _edit(tree / "sb3_mac" / "tabular" / "rmax.py")
    assert _moved(before) == {"rmax"}
    before = _keys()
    _edit(tree / "sb3_mac" / "tabular" / "q_learning.py")
    # no learner imports another's module (the optimistic initial value Q(lambda) and Dyna-Q share is the base's)
    assert _moved(before) == {"q_learning"}


def test_editing_the_tabular_machinery_moves_every_tabular_key_and_foster_acs(tree):
    before = _keys()
    _edit(tree / "sb3_mac" / "tabular" / "updates.py")
    # FosterAC's planning keeps its model of the transitions and draws from it by the same functions
    assert _moved(before) == {
        "q_learning",
        "q_lambda",
        "dyna_q",
        "rmax",
        "foster_ac",
        "trial_foster_ac",
        "finetune_foster_ac",
    }
    before = _keys()
    _edit(tree / "sb3_mac" / "tabular" / "base.py")
    assert _moved(before) == {"q_learning", "q_lambda", "dyna_q", "rmax"}  # the tabular learners' own machinery


def test_editing_foster_ac_moves_its_runs_and_trials_and_no_other_learners_runs(tree):
    before = _keys()
    _edit(tree / "sb3_mac" / "foster_ac" / "foster_ac.py")
    assert _moved(before) == {"foster_ac", "trial_foster_ac", "finetune_foster_ac"}


def test_editing_the_place_cells_moves_the_learners_over_them(tree):
    before = _keys()
    _edit(tree / "sb3_mac" / "place_cells.py")
    # the tabular node index reads the place cells' grid geometry; plain PPO and DQN see no place cell, nor does a
    # robot trial of their units
    assert _moved(before) == set(before) - {"ppo", "dqn", "trial_ppo"}


#: The robot trials that do not train (every kind but the fine-tuning's).
DRIVING_TRIALS = {"trial_foster_ac", "trial_ppo"}


@pytest.mark.parametrize(
    "shared",
    ["sb3_mac/evaluation.py", "sb3_mac/callbacks.py", "sb3_mac/zoo/manager.py"],
)
def test_editing_how_units_train_moves_every_run_and_the_fine_tuning_but_no_driving_trial(tree, shared):
    """A trial that drives a robot reads its units by their weights (the unit hash is part of its key), so how
    they were trained is not its code; the fine-tuning trains, so its key moves."""
    before = _keys()
    _edit(tree / shared)
    assert _moved(before) == set(before) - DRIVING_TRIALS


@pytest.mark.parametrize("shared", ["envs/grid_env.py", "envs/contract.py"])
def test_editing_a_module_runs_and_trials_share_moves_every_key(tree, shared):
    before = _keys()
    _edit(tree / shared)
    assert _moved(before) == set(before)


@pytest.mark.parametrize(
    ("edited", "moved"),
    [
        ("sb3_mac/mac/controller.py", DRIVING_TRIALS | {"finetune_foster_ac"}),
        ("envs/robots/camera.py", DRIVING_TRIALS | {"finetune_foster_ac"}),
        ("sb3_mac/mac/units.py", DRIVING_TRIALS | {"finetune_foster_ac"}),
        ("sb3_mac/experiments/robot_fine_tune.py", {"finetune_foster_ac"}),
        ("sb3_mac/experiments/runner.py", {"finetune_foster_ac"}),
        ("sb3_mac/experiments/robot_trial_runs.py", set()),
        ("sb3_mac/experiments/robot_tests.py", set()),
    ],
)
def test_editing_the_robot_side_moves_the_trials_that_run_it_only(tree, edited, moved):
    before = _keys()
    _edit(tree / edited)
    assert _moved(before) == moved


def test_no_learner_is_in_the_shared_closure_of_the_runs():
    """The zoo registers our learners by name: the manager's closure (and so every run's shared part) holds none,
    nor the samplers; each run's key adds its own learner's module."""
    from sb3_mac.zoo import SAMPLERS_MODULE, ZOO_ALGORITHMS, algorithm_module

    shared = ck.import_closure(ck.TRAINING_MODULES)
    learners = ("sb3_mac.foster_ac", "sb3_mac.tabular", "sb3_mac.place_cells", SAMPLERS_MODULE)
    assert not [m for m in shared if m.startswith(learners)], shared
    for algo in ZOO_ALGORITHMS:
        own = algorithm_module(algo)
        assert own not in shared and own in ck.import_closure(ck.run_roots(algo))
    assert ck.run_roots("ppo") == ck.TRAINING_MODULES and ck.learner_module("ppo") is None


def test_the_trials_key_holds_what_a_trial_runs_and_no_tabular_learner():
    from sb3_mac.experiments.robot_trials import KIND_MODULES
    from sb3_mac.zoo import algorithm_module

    closure = ck.import_closure(["sb3_mac.experiments.robot_trials"])
    assert not [m for m in closure if m.startswith("sb3_mac.tabular")], closure
    for module in (
        "sb3_mac.experiments.unit_files",  # the units' loading and checks
        "sb3_mac.mac.controller",
        "sb3_mac.mac.baseline",
        "mac_envs.robots.simulated_robot",
        "mac_envs.mujoco_robots.robot",
    ):
        assert module in closure, module
    # how units are trained and how trials are scheduled are not what a trial runs
    for module in (
        "sb3_mac.experiments.runner",
        "sb3_mac.experiments.spec",
        "sb3_mac.experiments.learners",
        "sb3_mac.experiments.unit_training",
        "sb3_mac.evaluation",
        "sb3_mac.experiments.robot_trial_runs",
        "sb3_mac.experiments.robot_fine_tune",
    ):
        assert module not in closure, module
    fine_tuning = ck.import_closure(["sb3_mac.experiments.robot_trials", KIND_MODULES["finetune"]])
    assert "sb3_mac.experiments.runner" in fine_tuning and "sb3_mac.experiments.robot_envs" in fine_tuning
    with_rmax = ck.import_closure(["sb3_mac.experiments.robot_trials", algorithm_module("rmax")])
    assert "sb3_mac.tabular.rmax" in with_rmax and "sb3_mac.tabular.q_learning" not in with_rmax


def test_a_kind_module_is_what_runs_that_kind():
    """:data:`KIND_MODULES` is read both by ``run_trial`` (to run the kind) and by the key: each module it names
    has the function ``run_trial`` calls, and a kind it does not name runs in ``robot_trials`` itself."""
    import importlib

    from sb3_mac.experiments.robot_trials import KIND_MODULES, KINDS, trial_code_key

    assert set(KIND_MODULES) <= set(KINDS)
    assert callable(importlib.import_module(KIND_MODULES["finetune"]).fine_tune)
    assert trial_code_key(("foster_ac",), "camera") == trial_code_key(("foster_ac",), "mac")
    assert trial_code_key(("foster_ac",), "finetune") != trial_code_key(("foster_ac",), "mac")
    with pytest.raises(ValueError, match="kind must be one of"):
        trial_code_key(("foster_ac",), "drive")


def test_bad_algorithm_names_are_refused_by_name():
    with pytest.raises(ValueError, match=r"algo must be a zoo algorithm name \(a non-empty string\), got ''"):
        ck.run_code_key("")
    with pytest.raises(ValueError, match=r"'sb3_mac.nothing' is not a module of sb3_mac or mac_envs"):
        ck.run_code_key("ppo", ("sb3_mac.nothing",))
