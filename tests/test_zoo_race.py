"""Two ``python -m sb3_mac.train`` runs started together on one ``-f`` folder each get their own run folder.

The zoo picks ``<env>_<n>`` (the latest run number + 1) when it builds its ExperimentManager
and creates the folder a moment later, so two runs that start together can pick the same
number. To make that worst case happen every time rather than by chance, each run here
waits at its first ``mkdir`` of a run folder until the other one has got there too: both have
picked their number by then. Each run must still end in its own folder, with its own model
and monitor file.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest
import yaml

import mac_envs  # noqa: F401
from sb3_mac.foster_ac import FosterAC

N_TIMESTEPS = 2000
# Runs sb3_mac.train as `python -m` would, with a two-party barrier in front of the first run-folder mkdir.
BARRIER = r"""
import os, runpy, sys, time
barrier = os.environ["RACE_BARRIER"]
real_mkdir = os.mkdir
def mkdir(path, *args, **kwargs):
    if "CameraGrid-v0_" in os.fspath(path) and not getattr(mkdir, "done", False):
        mkdir.done = True
        open(os.path.join(barrier, str(os.getpid())), "w").close()
        deadline = time.monotonic() + 60
        while len(os.listdir(barrier)) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
    return real_mkdir(path, *args, **kwargs)
os.mkdir = mkdir  # os.makedirs calls it too
sys.argv[0] = "sb3_mac.train"
runpy.run_module("sb3_mac.train", run_name="__main__", alter_sys=True)
"""


@pytest.mark.slow
@pytest.mark.integration
def test_two_runs_started_together_get_two_run_folders(tmp_path):
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    env = dict(os.environ, PYTHONUNBUFFERED="1", RACE_BARRIER=str(barrier))
    procs = {}
    for seed in (0, 1):
        command = [sys.executable, "-c", BARRIER, "--algo", "foster_ac", "--env", "CameraGrid-v0",
                   "-n", str(N_TIMESTEPS), "--env-kwargs", "grid:(5,5)", "-f", "logs_race", "--seed", str(seed),
                   "--eval-freq", "-1", "--num-threads", "1"]  # fmt: skip
        procs[seed] = subprocess.Popen(
            command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
        )
    outputs = {}
    for seed, proc in procs.items():
        outputs[seed], _ = proc.communicate(timeout=180)
        assert proc.returncode == 0, outputs[seed][-3000:]
    assert len(os.listdir(barrier)) == 2  # both runs met at the barrier

    saved = {seed: re.search(r"Saving to (\S+)", out).group(1) for seed, out in outputs.items()}
    assert len(set(saved.values())) == 2, saved
    assert sorted(os.listdir(tmp_path / "logs_race/foster_ac")) == ["CameraGrid-v0_1", "CameraGrid-v0_2"]
    for seed, run_dir in saved.items():
        run_dir = tmp_path / run_dir
        with open(run_dir / "CameraGrid-v0/args.yml") as f:
            assert yaml.load(f, Loader=yaml.UnsafeLoader)["seed"] == seed  # the folder holds this run's record
        model = FosterAC.load(run_dir / "CameraGrid-v0.zip")
        assert model.num_timesteps == N_TIMESTEPS and model.policy.grid == (5, 5)
        lines = (run_dir / "monitor.csv").read_text().splitlines()  # GridVecEnv's VecMonitor log
        assert lines[0].startswith("#{") and lines[1] == "r,l,t", lines[:3]
        rows = [line.split(",") for line in lines[2:]]
        assert rows and all(len(row) == 3 for row in rows), lines  # one writer: no header or half-row mixed in
        assert sum(int(row[1]) for row in rows) <= N_TIMESTEPS  # only this run's episodes
