"""``scripts/install_torch.sh`` (run by ``scripts/setup.sh``) asks PyTorch's CPU index for the CPU build and falls
back to the plain name where that index is unreachable; it says which, and what was installed.

Offline and fast: ``python -m pip`` is a fake on ``PATH`` that logs its arguments (nothing is installed), the
"unreachable" index is a closed local port, the "reachable" one a ``file://`` folder, and what "was installed" is
this environment's torch.
"""

from __future__ import annotations

import functools
import http.server
import os
import shlex
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "install_torch.sh"


@pytest.fixture
def fake_pip(tmp_path: Path) -> tuple[dict[str, str], Path]:
    """An environment whose ``python`` runs this interpreter, except ``python -m pip ...``: logged, exit 0 (1 for an
    ``--index-url`` install when ``FAKE_PIP_REFUSES_THE_INDEX`` is set)."""
    bin_dir, log = tmp_path / "bin", tmp_path / "pip.log"
    bin_dir.mkdir()
    fake = bin_dir / "python"
    fake.write_text(
        "#!/bin/sh\n"
        'if [ "$1" = "-m" ] && [ "$2" = "pip" ]; then\n'
        f'  shift 2; echo "$*" >> {shlex.quote(str(log))}\n'
        '  case "$*" in *--index-url*) [ -n "${FAKE_PIP_REFUSES_THE_INDEX:-}" ] && exit 1;; esac\n'
        "  exit 0\n"
        "fi\n"
        f'exec {shlex.quote(sys.executable)} "$@"\n'
    )
    fake.chmod(0o755)
    env = {k: v for k, v in os.environ.items() if k != "SB3_MAC_TORCH"}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return env, log


@pytest.fixture
def local_index(tmp_path: Path) -> Iterator[str]:
    """A "CPU index" on a local port: an HTTP server with a ``torch/`` page."""
    (tmp_path / "index" / "torch").mkdir(parents=True)
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(tmp_path / "index"))
    handler.log_message = lambda *args: None
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()


def install(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True, timeout=120)


def test_an_unreachable_cpu_index_falls_back_to_the_plain_name_and_says_so(fake_pip):
    env, log = fake_pip
    env["SB3_MAC_TORCH_INDEX"] = "http://127.0.0.1:9/whl/cpu"  # the discard port: refused at once
    proc = install(env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert log.read_text().splitlines() == ["install --quiet torch==2.13.0"]  # no --index-url
    assert "PyTorch's CPU index (http://127.0.0.1:9/whl/cpu) is unreachable" in proc.stdout
    import torch

    assert f"installed torch {torch.__version__}, torch.version.cuda {torch.version.cuda}" in proc.stdout


def test_a_reachable_cpu_index_is_asked_for_the_cpu_build_with_a_short_timeout_and_no_retries(fake_pip, local_index):
    env, log = fake_pip
    env["SB3_MAC_TORCH_INDEX"] = local_index
    proc = install(env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (line,) = log.read_text().splitlines()
    assert line == f"install --quiet --timeout 10 --retries 0 --index-url {local_index} torch==2.13.0"
    assert "unreachable" not in proc.stdout and "installed torch " in proc.stdout


def test_a_failed_install_from_a_reachable_cpu_index_falls_back_too(fake_pip, local_index):
    env, log = fake_pip
    env["SB3_MAC_TORCH_INDEX"], env["FAKE_PIP_REFUSES_THE_INDEX"] = local_index, "1"
    proc = install(env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert log.read_text().splitlines()[1:] == ["install --quiet torch==2.13.0"]
    assert f"could not install torch==2.13.0 from {local_index}" in proc.stdout


def test_a_torch_of_ones_own_is_installed_as_given(fake_pip):
    env, log = fake_pip
    env["SB3_MAC_TORCH"] = "torch>=2.3"
    proc = install(env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert log.read_text().splitlines() == ["install --quiet torch>=2.3"]


def test_setup_says_what_it_installs_before_it_starts_and_runs_the_torch_step():
    text = (ROOT / "scripts" / "setup.sh").read_text()
    said = text.index('echo "installing PyTorch (CPU) and sb3-mac into .venv: a few minutes"')
    torch_step = text.index('bash "$_sb3_mac_root/scripts/install_torch.sh"')
    assert said < torch_step < text.index('-e "$_sb3_mac_root[test,mujoco,cluster]"')
