"""A local Ray instance that ends with the process that started it, however that process ends.

``ray.init()`` without an address starts Ray's processes as children of the driver; when the driver is killed
(``kill -9``, which runs no clean-up), some of them (Ray's agents, workers that are busy) outlive it. So the Ray
executor starts its local instance here instead: :func:`start` launches a small keeper process in a session of its
own, which runs ``ray start --head --block`` on the loopback (127.0.0.1, no dashboard, no usage statistics, token
authentication with a token of its own: :data:`AUTH_ENV`) and watches the driver. When the driver is gone, or asks
it to stop (:meth:`LocalInstance.stop`), the keeper kills its whole session (every Ray process of the instance,
itself last). Terminal interrupts (Ctrl-C) reach only the driver, which cancels its tasks and then stops the
instance.

Run as a script, it is the keeper: ``python sb3_mac/experiments/ray_local.py --driver PID --num-cpus N --port PORT
--object-store-memory BYTES`` (it needs only the standard library and Ray's CLI).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

#: Seconds between the keeper's looks at whether the driver is still there.
POLL = 0.5
#: Seconds the driver waits for the local instance to accept it.
START_TIMEOUT = 120.0
#: What the keeper prints once ``ray start`` has come up.
READY = "sb3-mac: ray head ready"
#: The environment variables of Ray's token authentication (Ray 2.52 and later; on by default from 2.59 for a local
#: instance and from 2.61 for every cluster, when ``ray start`` refuses to start without a token). Each local instance
#: gets a random token of its own, in the environment of its processes and of its driver only; a Ray before 2.52
#: ignores both variables.
AUTH_ENV = ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN")


@dataclass
class LocalInstance:
    """A running local instance: its address and its keeper process.

    :param address: ``"127.0.0.1:<port>"``, for ``ray.init(address=...)``.
    :param keeper: the keeper process (the leader of the instance's session).
    :param auth: the instance's token authentication, :data:`AUTH_ENV` -> value: the driver's environment while it
        is connected (:func:`auth_environment`).
    """

    address: str
    keeper: subprocess.Popen
    auth: dict[str, str]

    def stop(self) -> None:
        """End every process of the instance (the keeper kills its session) and wait for the keeper."""
        if self.keeper.poll() is None:
            self.keeper.send_signal(signal.SIGTERM)
            try:
                self.keeper.wait(timeout=30)
            except subprocess.TimeoutExpired:  # pragma: no cover (the keeper ignores nothing)
                self.keeper.kill()
                self.keeper.wait()


def free_port() -> int:
    """A TCP port on the loopback that nothing listens on now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start(num_cpus: int, object_store_memory: int) -> LocalInstance:
    """Start a local instance of ``num_cpus`` CPUs, kept by a process that ends it with this one.

    :param num_cpus: the instance's CPUs (tasks at once).
    :param object_store_memory: its object store, in bytes.
    :raises RuntimeError: if the instance did not come up (with the keeper's output).
    """
    port = free_port()
    command = [  # the file itself, not the module: the keeper imports nothing of this project
        sys.executable,
        str(Path(__file__).resolve()),
        "--driver",
        str(os.getpid()),
        "--num-cpus",
        str(num_cpus),
        "--port",
        str(port),
        "--object-store-memory",
        str(object_store_memory),
    ]
    auth = dict(zip(AUTH_ENV, ("token", secrets.token_hex(32))))
    env = dict(os.environ, RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0", RAY_USAGE_STATS_ENABLED="0", **auth)
    keeper = subprocess.Popen(
        command, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    lines = []
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        line = keeper.stdout.readline()
        if not line:
            break
        lines.append(line)
        if line.strip() == READY:
            _drain(keeper)
            return LocalInstance(f"127.0.0.1:{port}", keeper, auth)
    keeper.kill()
    output = "".join(lines[-20:])
    raise RuntimeError(f"the local Ray instance did not start (port {port}):\n{output}")


@contextlib.contextmanager
def auth_environment(instance: LocalInstance) -> Iterator[None]:
    """This process's environment holds the instance's token authentication (:data:`AUTH_ENV`) inside the block,
    and what it held before after it.

    :param instance: the local instance.
    """
    before = {name: os.environ.get(name) for name in AUTH_ENV}
    os.environ.update(instance.auth)
    try:
        yield
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _drain(process: subprocess.Popen) -> None:
    """Read a child's further output in the background, so that it never blocks on a full pipe."""
    import threading

    def read() -> None:
        for _ in process.stdout:
            pass

    threading.Thread(target=read, name="ray-output", daemon=True).start()


def session_members(session: int) -> list[int]:
    """The processes of ``session`` (Linux: read from ``/proc``; elsewhere its process group's leader only)."""
    members = []
    proc = Path("/proc")
    if not proc.is_dir():  # pragma: no cover (not Linux)
        return [session]
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()  # after "pid (comm) ": state ppid pgrp session ...
        if int(fields[3]) == session:
            members.append(int(entry.name))
    return members


def kill_session(session: int) -> None:
    """SIGKILL every process of ``session`` (Ray puts its workers in process groups of their own, so a group
    kill is not enough), this process last."""
    me = os.getpid()
    for pid in session_members(session):
        if pid != me:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
    with contextlib.suppress(ProcessLookupError):
        os.killpg(session, signal.SIGKILL)
    os._exit(0)


def _ray_command() -> list[str]:
    """``ray`` (the console script beside this Python), or Python running Ray's CLI."""
    script = Path(sys.executable).with_name("ray")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "ray.scripts.scripts"]


def keep(driver: int, num_cpus: int, port: int, object_store_memory: int) -> None:
    """The keeper: run ``ray start --head --block`` in this session, then end the session once ``driver`` is gone,
    ``ray start`` has ended, or this process is asked to stop (SIGTERM)."""
    session = os.getsid(0)

    def end(*_: object) -> None:
        kill_session(session)  # every process of the instance, this one last

    signal.signal(signal.SIGTERM, end)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # interrupts are the driver's to handle
    head = subprocess.Popen(
        [
            *_ray_command(),
            "start",
            "--head",
            "--block",
            f"--port={port}",
            f"--ray-client-server-port={free_port()}",  # not the fixed defaults: two instances may run side by side
            f"--dashboard-port={free_port()}",
            f"--dashboard-agent-listen-port={free_port()}",
            f"--num-cpus={num_cpus}",
            "--num-gpus=0",
            "--node-ip-address=127.0.0.1",
            "--include-dashboard=false",
            "--dashboard-host=127.0.0.1",
            "--disable-usage-stats",
            f"--object-store-memory={object_store_memory}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    for line in head.stdout:
        print(line, end="", flush=True)
        if "Ray runtime started" in line:
            print(READY, flush=True)
            break
    _drain(head)
    while head.poll() is None:
        try:
            os.kill(driver, 0)
        except ProcessLookupError:
            break
        if os.getppid() != driver:  # re-parented: the driver is gone (its pid may be reused)
            break
        time.sleep(POLL)
    end()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Keep a local Ray instance for as long as its driver lives.")
    parser.add_argument("--driver", type=int, required=True)
    parser.add_argument("--num-cpus", type=int, required=True)
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--object-store-memory", type=int, required=True)
    args = parser.parse_args(argv)
    keep(args.driver, args.num_cpus, args.port, args.object_store_memory)


if __name__ == "__main__":
    main()
