"""The Ray executor: the runner's jobs as Ray tasks, on a local Ray instance or a cluster (``--executor ray``).

It is an :class:`~sb3_mac.experiments.executor.Executor` like the local pool, and nothing else changes: the
commands ask the runner for results, the runner asks its executor, and the driver (the process that runs the
command) stays the one writer of every result file and record (see :mod:`sb3_mac.experiments.runner`). A job
returns its result (and, for a training, its run folder's files) to the driver; it writes nothing outside its
own scratch folder.

- **Where.** ``address=None`` starts a local Ray instance of ``workers`` CPUs on the loopback (node address
  127.0.0.1, no dashboard, usage statistics off, token authentication with a random token of its own:
  :data:`~sb3_mac.experiments.ray_local.AUTH_ENV`); ``"auto"`` or ``"ray://host:port"`` joins a cluster, with
  the cluster's token where it has one (Ray reads it from ``RAY_AUTH_TOKEN`` or ``~/.ray/auth_token``).
- **The code** reaches the workers through Ray's runtime environment: the checkout that holds ``sb3_mac`` is
  the job's ``working_dir`` (results, virtual environments and version control left out, :data:`EXCLUDES`),
  and each task imports this project from that copy (``mac_envs`` from its ``envs/``), so every node runs the
  driver's code. The runner checks it: a result made by other code (another code key) is refused.
- **One CPU a task**, single-threaded torch and OpenMP (``OMP_NUM_THREADS=1`` and
  :func:`~sb3_mac.experiments.executor.single_thread`), so a result does not depend on the executor.
- **Failures.** A task whose worker process dies (killed, out of memory, a node lost) is retried by Ray, up to
  :data:`MAX_RETRIES` times; a job that raises is not retried, and its exception is yielded, as the local
  pool does. Closing the generator (Ctrl-C on the driver) cancels every task not yet finished (each is interrupted
  in its worker).

``ray`` is an optional dependency (``pip install -e .[cluster]``); without it, constructing a
:class:`RayExecutor` raises an error that names the extra.
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import importlib.util
import os
import pickle
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from sb3_mac.experiments.executor import Item, Job, Results, StopAsking, next_items, single_thread

#: How often Ray runs a task again whose worker process died before it finished.
MAX_RETRIES = 3
#: What the job's ``working_dir`` leaves out: results, caches, virtual environments, version control, documents.
EXCLUDES = [
    ".git",
    ".venv",
    "venv",
    "results",
    "logs",
    "docs",
    "**/__pycache__",
    "*.egg-info",
    ".pytest_cache",
    ".ruff_cache",
    "*.zip",
]
#: Environment variables of every task: one thread for OpenMP and BLAS, and no usage statistics.
TASK_ENV = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "RAY_USAGE_STATS_ENABLED": "0",
}
#: Object store of a local instance (bytes): results and run folders are small.
LOCAL_OBJECT_STORE = 256 * 1024**2


#: Set before Ray is imported for a local instance: Ray then takes the loopback (127.0.0.1) as the node's address
#: (its default on Linux is the address other machines reach), so a local instance listens on no outside port.
LOOPBACK_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0"}


def require_ray(local: bool = False):
    """The ``ray`` module.

    :param local: the caller starts a local instance: Ray is kept on the loopback (:data:`LOOPBACK_ENV`, which
        takes effect where this process has not imported Ray yet).
    :raises ModuleNotFoundError: naming the extra to install, when Ray is not installed.
    """
    for name, value in (LOOPBACK_ENV if local else {"RAY_USAGE_STATS_ENABLED": "0"}).items():
        os.environ.setdefault(name, value)
    try:
        import ray
    except ModuleNotFoundError as error:  # pragma: no cover (the README's set-up installs the extra)
        raise ModuleNotFoundError(
            "--executor ray needs Ray, the 'cluster' extra: pip install -e '.[cluster]' (or pip install 'ray')"
        ) from error
    if local:  # Ray read the variable when it was first imported, which may have been before this call
        from ray._private import ray_constants

        ray_constants.ENABLE_RAY_CLUSTER = False
    return ray


def checkout_root() -> Path | None:
    """The checkout that holds this ``sb3_mac`` (its ``pyproject.toml`` beside it), or None for an installed copy
    (whose workers must then have the same version installed)."""
    import sb3_mac

    root = Path(sb3_mac.__file__).resolve().parents[1]
    return root if (root / "pyproject.toml").is_file() and (root / "envs" / "__init__.py").is_file() else None


def use_shipped_code() -> None:
    """In a task: import ``mac_envs`` from the shipped copy's ``envs/`` (the working directory), so that every
    module of this project comes from the driver's code (``sb3_mac`` is found there first on ``sys.path``).
    Does nothing where there is no shipped copy, or ``mac_envs`` is imported already."""
    envs = Path.cwd() / "envs" / "__init__.py"
    if "mac_envs" in sys.modules or not envs.is_file() or not (Path.cwd() / "sb3_mac").is_dir():
        return
    spec = importlib.util.spec_from_file_location("mac_envs", envs, submodule_search_locations=[str(envs.parent)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["mac_envs"] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules["mac_envs"]
        raise


def run_task(function_name: str, initializer_name: str | None, payload: bytes) -> Any:
    """A Ray task's body: the shipped code first (:func:`use_shipped_code`), the initializer, then
    ``function(item)``. The function and the item travel by name and as pickled bytes, so nothing of this project
    is imported before :func:`use_shipped_code` has run.

    :param function_name: ``"module:qualname"`` of the job.
    :param initializer_name: ``"module:qualname"`` of a function run first, or None.
    :param payload: the pickled item.
    """
    use_shipped_code()
    if initializer_name is not None:
        resolve(initializer_name)()
    return resolve(function_name)(pickle.loads(payload))


def name_of(function: Callable) -> str:
    """``"module:qualname"`` of an importable function.

    :raises ValueError: for a function that cannot be imported by name (a lambda, a local function).
    """
    module, qualname = getattr(function, "__module__", None), getattr(function, "__qualname__", "")
    if not module or "<" in qualname or module == "__main__":
        raise ValueError(f"a Ray job must be an importable module-level function, got {function!r}")
    return f"{module}:{qualname}"


def resolve(name: str) -> Callable:
    """The function ``"module:qualname"`` names."""
    module, _, qualname = name.partition(":")
    found: Any = importlib.import_module(module)
    for part in qualname.split("."):
        found = getattr(found, part)
    return found


class RayExecutor:
    """Runs the runner's jobs as Ray tasks (see the module docstring).

    :param workers: CPUs of the local instance this starts (with ``address=None``), at least 1; with a cluster
        address, the cluster's CPUs are used and this is ignored.
    :param address: None to start a local instance, ``"auto"`` or ``"ray://host:port"`` to join a cluster.
    :param initializer: run in a task before its job (default :func:`single_thread`), importable by name.
    :param max_retries: how often a task whose worker died is run again.
    """

    def __init__(
        self,
        workers: int = 2,
        address: str | None = None,
        initializer: Callable[[], None] | None = single_thread,
        max_retries: int = MAX_RETRIES,
    ) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1 (Ray's CPUs), got {workers!r}")
        if address is not None and (not isinstance(address, str) or not address.strip()):
            raise ValueError(f"address must be 'auto', 'ray://host:port' or None (a local instance), got {address!r}")
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
            raise ValueError(f"max_retries must be an integer >= 0, got {max_retries!r}")
        require_ray(local=address is None)
        self.workers = workers
        self.address = address
        self.initializer = initializer
        self.max_retries = max_retries
        self._started = False
        self._instance = None  # the local instance this started (ray_local.LocalInstance)
        self._auth = contextlib.ExitStack()  # this process's environment holds its token while it runs

    def __repr__(self) -> str:
        where = f"address={self.address!r}" if self.address else f"a local instance of {self.workers} CPU(s)"
        return f"RayExecutor({where})"

    def connect(self) -> None:
        """Join the cluster, or start the local instance (:mod:`~sb3_mac.experiments.ray_local`, which ends with
        this process however it ends), unless this process is connected already."""
        ray = require_ray(local=self.address is None)
        if ray.is_initialized():
            return
        runtime_env: dict[str, Any] = {"env_vars": dict(TASK_ENV)}
        root = checkout_root()
        if root is not None:
            runtime_env.update(working_dir=str(root), excludes=list(EXCLUDES))
        address = self.address
        if address is None:
            from sb3_mac.experiments import ray_local

            self._instance = ray_local.start(self.workers, LOCAL_OBJECT_STORE)
            self._auth.enter_context(ray_local.auth_environment(self._instance))  # its token, until it stops
            address = self._instance.address
        try:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=False, configure_logging=False)
        except BaseException:
            self._stop_instance()
            raise
        self._started = True
        atexit.register(self.shutdown)

    def shutdown(self) -> None:
        """Leave the cluster (and stop the local instance) that :meth:`connect` joined or started."""
        ray = require_ray(local=self.address is None)
        if self._started and ray.is_initialized():
            ray.shutdown()
        self._started = False
        self._stop_instance()

    def _stop_instance(self) -> None:
        if self._instance is not None:
            self._instance.stop()
            self._instance = None
        self._auth.close()

    def capacity(self) -> int:
        """How many tasks run at once: the local instance's CPUs, or the cluster's (joining it first)."""
        if self.address is None:
            return self.workers
        self.connect()
        return max(int(require_ray().cluster_resources().get("CPU", 1)), 1)

    def map(self, function: Job, items: Iterable[Item], should_stop: StopAsking = None) -> Results:
        """See :meth:`~sb3_mac.experiments.executor.Executor.map`: at most :meth:`capacity` tasks are out at
        once, plus one waiting (so that no CPU idles while the driver handles a finished task); closing the generator
        cancels those not yet finished."""
        ray = require_ray()
        from ray.exceptions import RayTaskError

        stop = should_stop or (lambda: False)
        function_name = name_of(function)
        initializer_name = name_of(self.initializer) if self.initializer is not None else None
        self.connect()
        # The task's body travels by value, so a worker imports nothing of this project before the shipped code
        # is in place (:func:`use_shipped_code`).
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
        task = ray.remote(num_cpus=1, max_retries=self.max_retries, retry_exceptions=False)(run_task)
        source, capacity = iter(items), self.capacity()
        running: dict[Any, Item] = {}
        try:
            while True:
                for item in next_items(source, capacity + 1 - len(running), stop):
                    running[task.remote(function_name, initializer_name, pickle.dumps(item))] = item
                if not running:
                    return
                (ready,), _ = ray.wait(list(running), num_returns=1)
                item = running.pop(ready)
                try:
                    output = ray.get(ready)
                except RayTaskError as error:  # the job raised: its own exception, as the local pool yields it
                    output = getattr(error, "cause", None) or error.as_instanceof_cause()
                except Exception as error:  # the task failed for good (its worker died more than max_retries)
                    output = error
                yield item, output
        finally:
            if running:  # the caller stopped early (Ctrl-C): nothing more may run for it
                self._cancel(ray, list(running))

    def _cancel(self, ray, refs: list) -> None:
        """End the tasks ``refs``: a local instance is stopped whole (its tasks die with it); on a cluster each task
        is cancelled (interrupted in its worker). Not ``ray.cancel(force=True)`` while connected to a local instance:
        with replies on their way it aborts the driver (Ray 2.61's task manager: "Tried to complete task that was
        not pending")."""
        if self._instance is not None:
            self.shutdown()
            return
        for ref in refs:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=False)
