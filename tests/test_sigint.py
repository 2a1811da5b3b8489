"""Ctrl-C during ``python -m sb3_mac.train``: the zoo saves the model, and it loads and trains on."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import gymnasium as gym
import pytest

import mac_envs  # noqa: F401
from sb3_mac.foster_ac import FosterAC

N_TIMESTEPS = 50_000_000  # far more than the test waits for


def _default_sigint() -> None:
    # A process started in the background by a non-interactive shell inherits SIGINT as ignored;
    # Python then installs no KeyboardInterrupt handler. Give the child the default, as a terminal would.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.integration
def test_sigint_saves_a_model_that_loads_and_keeps_learning(tmp_path):
    log_path = tmp_path / "train.log"
    command = [sys.executable, "-m", "sb3_mac.train", "--algo", "foster_ac", "--env", "CameraGrid-v0",
               "--env-kwargs", "grid:(5,5)", "-n", str(N_TIMESTEPS), "--seed", "3", "--eval-freq", "-1",
               "-f", "logs"]  # fmt: skip
    with open(log_path, "w") as log:
        proc = subprocess.Popen(
            command, cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT, preexec_fn=_default_sigint,
            env=dict(os.environ, PYTHONUNBUFFERED="1"),
        )  # fmt: skip
        try:
            # FosterAC prints its first log table after 100 episodes: it is stepping.
            # A deadline: the whole test took 28 s on a loaded 2-core machine (load 4.7), 6 s on an idle one.
            deadline = time.monotonic() + 180
            while "ep_rew_mean" not in log_path.read_text():
                assert proc.poll() is None, f"training exited early ({proc.returncode}): {log_path.read_text()[-3000:]}"
                assert time.monotonic() < deadline, f"no training log after 180 s: {log_path.read_text()[-3000:]}"
                time.sleep(0.2)
            proc.send_signal(signal.SIGINT)
            code = proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    output = log_path.read_text()
    assert code == 0, output[-3000:]
    assert "Saving to logs/foster_ac/CameraGrid-v0_1" in output

    env = gym.make("CameraGrid-v0", grid=(5, 5))
    model = FosterAC.load(tmp_path / "logs/foster_ac/CameraGrid-v0_1/CameraGrid-v0.zip", env=env)
    saved_steps = model.num_timesteps
    assert 0 < saved_steps < N_TIMESTEPS
    assert model.policy.grid == (5, 5)
    model.learn(300, reset_num_timesteps=False)
    assert model.num_timesteps >= saved_steps + 300
