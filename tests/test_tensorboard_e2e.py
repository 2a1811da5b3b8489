"""End to end: ``python -m sb3_mac.train ... -tb DIR`` and a real TensorBoard server over DIR.

Three short runs (FosterAC with two seeds, PPO) log into one ``-tb`` folder; a
``tensorboard`` server on 127.0.0.1 must list them as three runs and serve FosterAC's
scalars (``rollout/ep_rew_mean``, ``train/abs_td_error``) and its value/policy image.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

TINY = ["--env-kwargs", "grid:(5,5)"]
RUNS = {"CameraGrid-v0/FosterAC_1", "CameraGrid-v0/FosterAC_2", "CameraGrid-v0/PPO_1"}
FOSTER_TAGS = {
    "rollout/ep_rew_mean",
    "rollout/ep_len_mean",
    "train/abs_td_error",
    "train/critic_value",
    "train/entropy",
}
TIMEOUT = 180.0  # for tensorboard to show every run: a deadline, so a larger one costs nothing when it does

# Never go through a proxy for 127.0.0.1, whatever the environment says.
_OPENER = urllib.request.build_opener(urllib.request.ProxyHandler({}))


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get_json(port: int, path: str):
    with _OPENER.open(f"http://127.0.0.1:{port}{path}", timeout=5) as response:
        return json.loads(response.read().decode())


def train(cwd: Path, algo: str, seed: int, *extra: str) -> None:
    """Run one short training with ``-tb tb``; fail with its output if it fails."""
    command = [sys.executable, "-m", "sb3_mac.train", "--algo", algo, "--env", "CameraGrid-v0", *TINY, "--seed",
               str(seed), "--eval-freq", "-1", "-f", "logs", "-tb", "tb", "--num-threads", "1", *extra]  # fmt: skip
    proc = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"{command} exited {proc.returncode}: {proc.stdout[-2000:]}{proc.stderr[-2000:]}"


@pytest.mark.slow
@pytest.mark.integration
def test_tensorboard_serves_several_algos_and_seeds_as_runs(tmp_path):
    # Two FosterAC seeds (runs FosterAC_1 and FosterAC_2 of one env folder) and a PPO run, in one -tb folder.
    train(tmp_path, "foster_ac", 1, "-n", "2000")
    train(tmp_path, "foster_ac", 2, "-n", "2000")
    train(tmp_path, "ppo", 1, "-n", "512", "-params", "n_steps:64", "n_epochs:1")
    assert {f"CameraGrid-v0/{p.name}" for p in (tmp_path / "tb" / "CameraGrid-v0").iterdir()} == RUNS

    port = free_port()
    server_log = open(tmp_path / "tensorboard.log", "w")
    server = subprocess.Popen(
        [sys.executable, "-m", "tensorboard.main", "--logdir", str(tmp_path / "tb"), "--host", "127.0.0.1",
         "--port", str(port), "--reload_interval", "1"],
        stdout=server_log,
        stderr=subprocess.STDOUT,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )  # fmt: skip
    try:
        deadline, runs, tags, last_error = time.monotonic() + TIMEOUT, [], {}, None
        while time.monotonic() < deadline:
            assert server.poll() is None, (
                f"tensorboard exited {server.returncode}: {(tmp_path / 'tensorboard.log').read_text()}"
            )
            try:
                runs = get_json(port, "/data/runs")
                tags = get_json(port, "/data/plugin/scalars/tags")
            except OSError as error:  # not listening yet
                last_error = error
                time.sleep(0.5)
                continue
            if set(runs) >= RUNS and all(
                FOSTER_TAGS <= set(tags.get(f"CameraGrid-v0/FosterAC_{s}", {})) for s in (1, 2)
            ):
                break
            time.sleep(0.5)
        else:
            raise AssertionError(
                f"after {TIMEOUT} s tensorboard showed runs {runs} and tags {tags} (last error {last_error}); "
                f"its log: {(tmp_path / 'tensorboard.log').read_text()[-2000:]}"
            )
        assert set(runs) == RUNS
        assert "rollout/ep_rew_mean" in tags["CameraGrid-v0/PPO_1"]
        assert "train/abs_td_error" not in tags["CameraGrid-v0/PPO_1"]

        query = urllib.parse.urlencode({"run": "CameraGrid-v0/FosterAC_1", "tag": "train/abs_td_error"})
        points = get_json(port, f"/data/plugin/scalars/scalars?{query}")  # [[wall_time, step, value], ...]
        assert len(points) >= 2
        steps = [step for _, step, _ in points]
        assert steps == sorted(steps) and 0 < steps[-1] <= 2000
        assert all(value >= 0 for _, _, value in points)  # the mean |delta|

        images = get_json(port, "/data/plugin/images/tags")
        assert "train/value_and_policy" in images["CameraGrid-v0/FosterAC_1"]
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=10)
        server_log.close()
