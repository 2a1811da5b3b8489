"""The compiled functions' cache is keyed on every module that compiles through ``sb3_mac.jit``: an edit to a callee
in another file (``place_cells.nearest_cell``, called by ``winner_step.learn``) gives another cache folder, so a
cached caller is never served with an old callee; other modules leave it as it is."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sb3_mac import jit

ROOT = Path(__file__).resolve().parents[1]


def test_the_cache_folder_follows_every_compiled_module_and_nothing_else(tmp_path):
    pytest.importorskip("numba")
    from numba.core import config

    assert Path(config.CACHE_DIR) == jit.cache_folder()  # numba caches where this module says
    copy = tmp_path / "sb3_mac"
    shutil.copytree(ROOT / "sb3_mac", copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = jit.jitted_sources_digest(copy)
    assert before == jit.jitted_sources_digest(ROOT / "sb3_mac")
    (copy / "experiments" / "statistics.py").write_text("# not compiled\n", encoding="utf-8")
    assert jit.jitted_sources_digest(copy) == before
    for module in ("place_cells.py", "tabular/updates.py", "foster_ac/winner_step.py", "jit.py"):
        edited = copy / module
        original = edited.read_text(encoding="utf-8")
        edited.write_text(original + "\n# an edit\n", encoding="utf-8")
        assert jit.jitted_sources_digest(copy) != before, module
        edited.write_text(original, encoding="utf-8")
    assert jit.jitted_sources_digest(copy) == before
