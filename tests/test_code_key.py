"""The code part of cache keys: an edited comment keeps the key, an edited line of code changes it."""

from __future__ import annotations

import sys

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
