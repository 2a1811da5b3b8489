"""Shared test set-up: keep torch to one thread (the CPU is shared; the models here are tiny), keep what
SB3 writes by default under pytest's temporary folder, and start the longest tests first."""

import pytest
import torch as th

th.set_num_threads(1)


@pytest.fixture(autouse=True, scope="session")
def sb3_logs_under_tmp(tmp_path_factory):
    """SB3's ``configure`` makes a folder ``$TMPDIR/SB3-<date and time>`` for every ``learn`` given no log folder
    (about 340 empty folders a suite run); ``SB3_LOGDIR`` puts them in one folder under pytest's temporary
    folder instead, for this process and the commands the tests start."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3_logdir")))
        yield


#: The tests that take longest on their own (``pytest -n 2 --durations=45``: 60-175 s each, the rest under 40 s).
#: They, and the ``xdist_group`` tests that one worker runs one after another (the Ray tests, about 250 s), start
#: first, so that ``-n 2`` spreads the rest around them instead of leaving one worker on them at the end.
LONGEST = (
    "test_compare_quick_runs_end_to_end",
    "test_the_earlier_tuned_population_config_no_longer_diverges_on_64x48",
    "test_robot_tests_quick_from_the_library_without_scripts",
    "test_quick_run_killed_and_restarted_gives_identical_tables",
)


def pytest_collection_modifyitems(config, items):
    """Order the collected tests: the grouped ones first, then :data:`LONGEST`, then the rest, each part in its
    collection order (the same order in every xdist worker)."""

    def rank(item) -> int:
        if item.get_closest_marker("xdist_group") is not None:
            return 0
        return 1 if item.originalname in LONGEST else 2

    items.sort(key=rank)
