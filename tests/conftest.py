"""Shared test set-up: keep torch to one thread (the CPU is shared; the models here are tiny), and keep what
SB3 writes by default under pytest's temporary folder."""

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
