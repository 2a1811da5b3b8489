"""One way to run trainings: a :class:`RunSpec` per run, :func:`run` for one, :func:`run_all` for many.

Every script that trains (``scripts/benchmark.py``, ``compare.py``, ``tune.py``,
``reproduce_paper.py``) goes through this module, so that a training means the same
everywhere:

- **Through the zoo.** A run is the RL Baselines3 Zoo's own ``ExperimentManager``
  (the engine behind ``python -m sb3_mac.train``), in this process: the zoo reads the
  hyperparameters from ``zoo_configs/<algo>.yml`` (or from SB3's defaults, or another
  file), turns schedules (``lin_0.1``), ``policy_kwargs`` strings, ``n_envs`` and
  ``n_timesteps`` into the model's arguments, builds the model, trains and saves it in
  its usual layout. Nothing of the zoo's preprocessing is written again here. The manager is
  :class:`sb3_mac.zoo.manager.MacExperimentManager`, the one ``python -m sb3_mac.train`` uses: the same
  config lookup and checks, and for the algorithms that allow it (:data:`GRID_VEC_ENV_ALGOS`) the
  training env ``mac_envs.make_grid_vec_env`` (the batched ``GridVecEnv``, a drop-in for
  ``make_vec_env`` + ``Monitor`` with identical transitions and seeded starts).
- **One definition of solved**: :func:`sb3_mac.evaluation.solved_at` over the exhaustive
  evaluations that :class:`~sb3_mac.callbacks.ExhaustiveEvalCallback` makes every
  ``eval_freq`` env steps; a run can stop once solved (:attr:`RunSpec.stop_when_solved`),
  optionally confirmed at the next check(s) (:attr:`RunSpec.confirm_checks`) and followed by checks that show
  whether it unlearns (:attr:`RunSpec.post_solve_checks`, :attr:`RunResult.unlearned`); the schedule and these
  together are the spec's :class:`~sb3_mac.evaluation.SolveRule`.
- **One writer.** A run trains in a scratch folder of its own (on the worker's machine, removed when
  it ends; one left by a killed attempt is removed by the next run on that machine) and its job returns the
  result and the folder's files (a :class:`TrainedRun`). Only the driver, the process that asked for the
  runs, writes the results folder: it moves the files into place, writes ``result.json`` and adds the run
  to the record, as each job finishes (:func:`commit`). So the workers may be on other machines (the Ray
  executor), and a worker killed mid-run leaves nothing behind.
- **Resumable.** Each run lives in ``<results>/<spec.key>/``; its ``result.json`` is written
  last, to a temporary file that is then renamed, and the folder is moved into place whole. A folder without
  it is an unfinished run and is started afresh; a finished one is reused. A failed run leaves its traceback
  in ``train.log`` and touches no other folder. The folders stay on the machine that trained them;
  :func:`run_all` can also keep every finished result in a :class:`~sb3_mac.experiments.record.RunRecord`
  (one committed text file), and reuse what it holds, so that results travel with the repository.
- **Safe beside itself.** The driver holds ``<results>/<spec.key>.lock``, locked with the OS
  (``fcntl.flock``), while the run trains, so two invocations sharing a results folder (pieces of one
  comparison run side by side) never train the same run at once: :func:`run` prints once that it
  waits, then reuses the other's result; :func:`run_all` leaves a run another invocation holds to the
  end of its round, then waits for it. The kernel lets go of a killed run's lock; a lock file
  left behind (whatever process id it names) is no obstacle.
- **Parallel**: :func:`run_all` runs the specs through an executor
  (:mod:`~sb3_mac.experiments.executor`): a pool of worker processes (2 by default), or Ray tasks
  (:mod:`~sb3_mac.experiments.ray_executor`), one training per CPU at a time, each with one torch thread.
  A run's result does not depend on the executor.

Results folder layout::

    <results>/<spec.key>/
        spec.json                      # the spec and the hyperparameters it resolved to
        train.log                      # everything the run printed (and a traceback if it failed)
        zoo/<algo>/<env>_1/            # the zoo's run folder: <env>.zip, <env>/config.yml,
                                       #   monitor.csv, exhaustive_evaluations.npz
        tb/                            # TensorBoard logs (only with tensorboard=True)
        result.json                    # the RunResult, written last and atomically (by the driver)
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import math
import os
import shutil
import socket
import sys
import tarfile
import tempfile
import time
import traceback
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import yaml

from sb3_mac.evaluation import ExhaustiveResult
from sb3_mac.experiments.code_key import library_versions
from sb3_mac.experiments.executor import Executor, executor_for
from sb3_mac.experiments.executor_options import add_executor_arguments
from sb3_mac.experiments.keyed_lines import atomic_write
from sb3_mac.experiments.learners import LEARNERS, algorithm_property
from sb3_mac.experiments.spec import (  # noqa: F401 (re-exported: the runner's names as before)
    CONFIG_SOURCES,
    DEFAULT_POLICIES,
    VEC_ENVS,
    RunResult,
    RunSpec,
    code_version,
)

if TYPE_CHECKING:
    from sb3_mac.callbacks import CheckHook, ProgressHook
    from sb3_mac.experiments.record import RunRecord

#: Algorithms whose training env can be the batched ``GridVecEnv`` (``vec_env="auto"``): those of the learners
#: (:data:`~sb3_mac.experiments.learners.LEARNERS`) with ``grid_vec_env``.
GRID_VEC_ENV_ALGOS = frozenset(
    learner.algo for learner in LEARNERS.values() if algorithm_property(learner.algo, "grid_vec_env", False)
)
RESULT_FILE = "result.json"

Item = TypeVar("Item")
Output = TypeVar("Output")


@dataclass(frozen=True)
class RunFailure:
    """A run that raised: its spec, the error and the log holding the traceback."""

    spec: RunSpec
    message: str
    log: Path


@dataclass(frozen=True)
class TrainedRun:
    """A run trained in a worker's scratch folder, on its way to the driver (:func:`train_in_scratch`).

    :param spec: the run.
    :param result: its result, None if the training raised.
    :param files: the run folder (``spec.json``, ``train.log``, the zoo's folder, TensorBoard logs) as a
        gzipped tar archive; :func:`commit` unpacks it into ``<results>/<spec.key>/``.
    :param error: ``"<type>: <message>"`` of the training's exception, "" if it finished.
    """

    spec: RunSpec
    result: RunResult | None
    files: bytes
    error: str = ""


@dataclass
class Outcome:
    """What :func:`run_all` did: the results of every finished run, how many were reused, what failed."""

    results: list[RunResult]
    failures: list[RunFailure]
    reused: int
    wall_clock: float

    @property
    def executed(self) -> int:
        return len(self.results) - self.reused


# --------------------------------------------------------------------------------------- one run
def load_result(run_dir: Path) -> RunResult | None:
    """The finished run in ``run_dir``, or None if it has not finished (or its result is unreadable)."""
    try:
        return RunResult.from_dict(json.loads((run_dir / RESULT_FILE).read_text()), reused=True)
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _train(
    spec: RunSpec,
    run_dir: Path,
    tensorboard: bool,
    on_check: CheckHook | None = None,
    on_steps: ProgressHook | None = None,
) -> RunResult:
    """Train ``spec`` in this process, in ``run_dir`` (output already redirected)."""
    import torch as th
    from stable_baselines3.common.utils import set_random_seed

    from sb3_mac.callbacks import ExhaustiveEvalCallback, RunRecorder
    from sb3_mac.zoo import register
    from sb3_mac.zoo.manager import MacExperimentManager

    register()
    set_random_seed(spec.seed)  # as the zoo's train() does before it builds the ExperimentManager
    th.set_num_threads(1)
    started = time.perf_counter()
    config = spec.config_path()
    if config is None:  # class defaults: a one-entry zoo file with only the policy
        config = run_dir / "defaults.yml"
        config.write_text(yaml.safe_dump({spec.env_id: spec.base_hyperparams()}))
    custom = dict(spec.hyperparams)
    if spec.n_envs is not None:
        custom["n_envs"] = spec.n_envs
    manager = MacExperimentManager(
        argparse.Namespace(**spec.as_dict()),
        spec.algo,
        spec.env_id,
        log_folder=str(run_dir / "zoo"),
        tensorboard_log=str(run_dir / "tb") if tensorboard else "",
        n_timesteps=spec.n_timesteps,
        eval_freq=-1,  # the exhaustive evaluation replaces the zoo's EvalCallback
        hyperparams=custom,
        env_kwargs=dict(spec.env_kwargs),
        config=str(config),
        seed=spec.seed,
        log_interval=-1,  # the zoo CLI's default: the algorithm's own log interval
        verbose=0,
        device="cpu",
    )
    manager.use_grid_vec_env = spec.vec_env == "grid" or (spec.vec_env == "auto" and spec.algo in GRID_VEC_ENV_ALGOS)
    model, saved_hyperparams = manager.setup_experiment()
    evaluator = ExhaustiveEvalCallback(
        spec.env_id,
        manager.env_kwargs,
        eval_freq=spec.eval_freq,
        coarse_eval_freq=spec.coarse_eval_freq or None,
        coarse_from=spec.coarse_eval_from,
        eval_growth=spec.eval_growth,
        max_error=spec.max_error,
        log_path=manager.save_path,
    )
    recorder = RunRecorder(
        evaluator, spec.stop_when_solved, spec.max_error, spec.confirm_checks, spec.post_solve_checks,
        spec.n_timesteps, on_check, on_steps,
    )  # fmt: skip
    manager.callbacks.append(recorder)
    manager.learn(model)  # the zoo swallows KeyboardInterrupt here: a short run is caught just below
    if model.num_timesteps < spec.n_timesteps and not recorder.stopped:
        raise RuntimeError(
            f"{spec.name}: training ended at {model.num_timesteps} of {spec.n_timesteps} env steps without being "
            "solved (interrupted?); it is not recorded as finished"
        )
    if not evaluator.history or evaluator.history[-1][0] != model.num_timesteps:
        recorder.evaluate_now()  # the final error is always that of the final model
    manager.save_trained_model(model)
    if on_steps is not None:
        on_steps(int(model.num_timesteps))
    history: Sequence[tuple[int, ExhaustiveResult]] = evaluator.history
    return RunResult(
        spec=spec,
        steps_to_solve=None,  # read from the curve just below, by the one solve rule
        wall_clock_to_solve=None,
        timesteps=tuple(int(t) for t, _ in history),
        error=tuple(float(r.error) for _, r in history),
        success_rate=tuple(float(r.success_rate) for _, r in history),
        train_wall_clock=tuple(recorder.train_clock),
        num_timesteps=int(model.num_timesteps),
        wall_clock=time.perf_counter() - started,
        hyperparams=json.loads(json.dumps(dict(saved_hyperparams), default=str)),
        model_path=os.path.relpath(f"{manager.save_path}/{manager.env_name}.zip", run_dir),
        train_cpu_time=tuple(recorder.train_cpu),
        cpu_time_to_solve=None,
        code_version=code_version(),
        code_key=spec.code_key,
        host=socket.gethostname(),
        libraries=library_versions(),
        updates_per_step=_updates_per_step(model),
    ).with_solve_rule()


def _updates_per_step(model: Any) -> float | None:
    """The learner's own count of its updates per env step (``updates_per_step``: the tabular learners' Q-table
    changes, FosterAC's critic-and-actor updates), None for a learner that keeps none (SB3's)."""
    value = getattr(model, "updates_per_step", None)
    return None if value is None or not math.isfinite(float(value)) else float(value)


def run(
    spec: RunSpec,
    results_dir: str | os.PathLike,
    tensorboard: bool = False,
    on_check: CheckHook | None = None,
    on_steps: ProgressHook | None = None,
) -> RunResult:
    """Run one training in this process, or return its result if ``results_dir`` holds it finished already.

    It trains in a scratch folder and commits the run as :func:`run_all`'s driver does (:func:`commit`),
    holding the run's lock meanwhile.

    :param spec: the run.
    :param results_dir: the results folder; the run uses ``<results_dir>/<spec.key>/``.
    :param tensorboard: also write TensorBoard logs (to the run folder's ``tb/``).
    :param on_check: called after every exhaustive check with ``(env steps, result)``; when it returns
        False training stops there (an Optuna pruner's hook). The run is then recorded as finished,
        short of its budget.
    :param on_steps: called with the env steps trained so far, every :data:`~sb3_mac.callbacks.PROGRESS_STEPS` or
        so and once at the end (a progress bar's hook; not called for a run found finished). It runs while the run's
        output goes to its ``train.log``: a bar must hold its own stream (tqdm's ``file=``), made before the call.
    :return: the result (``reused=True`` if it was found finished).
    :raises Exception: whatever the training raised; its traceback is also in the run's ``train.log``,
        and nothing is left that looks finished.
    """
    results_dir = Path(results_dir)
    finished = load_result(results_dir / spec.key)
    if finished is not None:
        return finished
    with _run_lock(results_dir / f"{spec.key}.lock"):
        finished = load_result(results_dir / spec.key)  # another process may have finished it while this one waited
        if finished is not None:
            return finished
        trained, error = _attempt(spec, tensorboard, on_check, on_steps)
        result = commit(trained, results_dir)
    if error is not None:
        raise error
    return result


def _run_lock_note(path: Path) -> str:
    """What a process waiting for ``path`` prints, once."""
    try:
        holder = path.read_text().strip()
    except OSError:
        holder = ""
    by = f" (process {holder} wrote it)" if holder.isdigit() else ""
    return f"waiting for another process's run of {path.stem}: it holds the lock {path}{by}"


@contextlib.contextmanager
def _run_lock(path: Path, wait: bool = True) -> Iterator[None]:
    """Hold ``path`` for the block, locked with the OS (``fcntl.flock``), so the kernel lets go when the holder
    ends however it ends (a kill -9 too). A process that finds it held prints once that it waits (naming the
    lock), then waits; with ``wait=False`` it raises ``BlockingIOError`` instead. What the file holds (the
    holder's process id, for people) is never read to decide: a stale file, whatever pid it names, live or
    reused, is no obstacle.

    The holder removes the file before it lets go; a waiter that then gets the removed file's lock sees that
    the path no longer names the file it locked, and locks the path afresh, so two processes never hold it."""
    import fcntl

    path.parent.mkdir(parents=True, exist_ok=True)
    noted = False
    while True:
        file = open(path, "a+")
        try:
            try:
                fcntl.flock(file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if not wait:
                    raise
                if not noted:
                    print(_run_lock_note(path), file=sys.stderr, flush=True)
                    noted = True
                fcntl.flock(file.fileno(), fcntl.LOCK_EX)
            try:
                same = os.path.samestat(os.fstat(file.fileno()), os.stat(path))
            except FileNotFoundError:
                same = False
            if not same:  # the holder removed it as it let go: lock the path's new file
                file.close()
                continue
        except BaseException:
            file.close()
            raise
        break
    try:
        file.truncate(0)
        file.write(f"{os.getpid()}\n")
        file.flush()
        yield
    finally:
        try:
            path.unlink(missing_ok=True)  # before letting go: see the docstring
        finally:
            file.close()


#: The folder below the system's temporary folder where runs train before their files go to the driver.
SCRATCH = "sb3_mac_scratch"


def scratch_root() -> Path:
    """This machine's scratch folder for runs (:data:`SCRATCH` in the system's temporary folder)."""
    return Path(tempfile.gettempdir()) / SCRATCH


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def clean_scratch(root: Path | None = None) -> list[Path]:
    """Remove the scratch folders of this machine's runs whose process is gone (an attempt killed mid-run);
    return them.

    :param root: the scratch folder (default :func:`scratch_root`).
    """
    root = root or scratch_root()
    host = socket.gethostname()
    removed = []
    for folder in root.glob(f"{host}-*-*") if root.is_dir() else ():
        pid = folder.name[len(host) + 1 :].split("-", 1)[0]
        if pid.isdigit() and not _pid_alive(int(pid)):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


@contextlib.contextmanager
def _scratch(key: str) -> Iterator[Path]:
    """A fresh scratch folder for one attempt at run ``key``, named by this machine and process
    (``<host>-<pid>-<key>-<random>``) and removed when the block ends; the folders of killed attempts are
    removed first (:func:`clean_scratch`)."""
    root = scratch_root()
    root.mkdir(parents=True, exist_ok=True)
    clean_scratch(root)
    folder = Path(tempfile.mkdtemp(prefix=f"{socket.gethostname()}-{os.getpid()}-{key}-", dir=root))
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _pack(folder: Path) -> bytes:
    """``folder``'s files as a gzipped tar archive, paths relative to it."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as archive:
        for path in sorted(folder.rglob("*")):
            archive.add(path, arcname=path.relative_to(folder).as_posix(), recursive=False)
    return buffer.getvalue()


def _unpack(files: bytes, folder: Path) -> None:
    """Unpack :func:`_pack`'s archive into ``folder`` (refusing any member outside it)."""
    with tarfile.open(fileobj=io.BytesIO(files), mode="r:gz") as archive:
        archive.extractall(folder, filter="data")


def _attempt(
    spec: RunSpec,
    tensorboard: bool,
    on_check: CheckHook | None = None,
    on_steps: ProgressHook | None = None,
) -> tuple[TrainedRun, Exception | None]:
    """Train ``spec`` in a scratch folder of this process: the :class:`TrainedRun` and the exception the training
    raised (None if it finished). An interrupt (``KeyboardInterrupt``) propagates, leaving nothing."""
    with _scratch(spec.key) as run_dir:
        (run_dir / "spec.json").write_text(
            json.dumps({"spec": spec.as_dict(), "config": spec.base_hyperparams()}, indent=1, default=str)
        )
        result, error = None, None
        with open(run_dir / "train.log", "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            try:
                result = _train(spec, run_dir, tensorboard, on_check, on_steps)
            except Exception as exc:
                traceback.print_exc(file=log)
                error = exc
            except BaseException:
                traceback.print_exc(file=log)
                raise
        files = _pack(run_dir)
    message = f"{type(error).__name__}: {error}" if error is not None else ""
    return TrainedRun(spec, result, files, message), error


def train_in_scratch(job: tuple[RunSpec, bool]) -> TrainedRun:
    """A worker's job: train ``spec`` in a scratch folder and return its result and files; it writes nothing
    else. A training that raises returns its error (its traceback in the files' ``train.log``).

    :param job: ``(spec, tensorboard)``.
    """
    spec, tensorboard = job
    return _attempt(spec, tensorboard)[0]


def check_code(trained: TrainedRun) -> None:
    """Refuse a result made by other code than the driver's: its code key (computed where it trained) must be the
    spec's here, so one round never mixes code versions.

    :raises RuntimeError: naming the host and both keys.
    """
    result = trained.result
    if result is not None and result.code_key != trained.spec.code_key:
        raise RuntimeError(
            f"{trained.spec.name}: trained on {result.host or 'another host'} by other code (code key "
            f"{result.code_key[:12]}, the driver's {trained.spec.code_key[:12]}): every worker must run the "
            "driver's checkout (and library versions); the result is not kept"
        )


def commit(trained: TrainedRun, results_dir: str | os.PathLike) -> RunResult | None:
    """The driver's write of one run: its files into ``<results_dir>/<spec.key>/``, then its ``result.json``
    (atomically, last), the whole folder moved into place at once; the caller holds the run's lock. A finished
    run already there (another invocation's) is kept and returned instead. A failed run's folder (its
    ``train.log``) replaces an unfinished one and gets no ``result.json``.

    :param trained: what the worker returned.
    :param results_dir: the results folder.
    :return: the run's result, None for a failed run.
    """
    results_dir = Path(results_dir)
    run_dir = results_dir / trained.spec.key
    existing = load_result(run_dir)
    if existing is not None:
        return existing
    result = trained.result
    if result is not None:
        result = dataclasses.replace(result, code_version=code_version())  # the key matched: the driver's code
    incoming = results_dir / f".{trained.spec.key}.incoming-{uuid.uuid4().hex[:8]}"
    try:
        _unpack(trained.files, incoming)
        if result is not None:
            atomic_write(incoming / RESULT_FILE, json.dumps(result.as_dict()))
        if run_dir.exists():  # an earlier attempt that was interrupted or failed
            shutil.rmtree(run_dir)
        os.replace(incoming, run_dir)
    finally:
        if incoming.exists():
            shutil.rmtree(incoming, ignore_errors=True)
    return result


# --------------------------------------------------------------------------------------- many runs
def map_in_workers(
    function: Callable[[Item], Output],
    items: Sequence[Item],
    workers: int | Executor = 2,
    should_stop: Callable[[], bool] | None = None,
) -> Iterator[tuple[Item, Output | BaseException]]:
    """Apply ``function`` to every item through an executor, yielding ``(item, output)`` as each finishes
    (``output`` is the exception if it raised).

    The one way this project runs jobs in parallel: trainings (:func:`run_all`), robot trials and tuning
    studies alike. ``workers`` is a :class:`~sb3_mac.experiments.executor.Executor`, or a number of local
    worker processes (a :class:`~sb3_mac.experiments.executor.LocalPool`; 0 runs in this process).
    ``function`` must be importable. Once ``should_stop()`` is True no further job starts, and the running
    ones are still yielded.
    """
    yield from executor_for(workers).map(function, items, should_stop)


def run_all(
    specs: Iterable[RunSpec],
    results_dir: str | os.PathLike,
    workers: int | Executor = 2,
    tensorboard: bool = False,
    progress: bool = True,
    record: RunRecord | None = None,
) -> Outcome:
    """Run every spec (reusing those finished in ``results_dir`` or kept in ``record``), ``workers`` at a time.

    Specs run in the order given (put the slowest first to keep the pool busy to the end).
    It prints how many finished runs it reused, and shows a progress bar.

    :param specs: the runs; duplicates are run once.
    :param results_dir: the results folder (see the module docstring for its layout).
    :param workers: an :class:`~sb3_mac.experiments.executor.Executor`, or a number of local worker
        processes (0: in this process, one after another).
    :param tensorboard: also write TensorBoard logs per run.
    :param progress: show a progress bar.
    :param record: a :class:`~sb3_mac.experiments.record.RunRecord`: runs it holds are reused, and every
        finished run is added to it; it is saved at least every :data:`RECORD_EVERY` seconds and at the end,
        also when the invocation is interrupted.
    :return: the results (in the order of ``specs``), the failures and how many runs were reused.
    """
    from tqdm import tqdm

    started = time.perf_counter()
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    specs = list(dict.fromkeys(specs))
    done = {spec: result for spec, result in zip(specs, finished_results(specs, results_dir, record)) if result}
    todo = [spec for spec in specs if spec not in done]
    print(
        f"{len(specs)} runs in {display_path(results_dir)}"
        + (f" and {display_path(record.path)}" if record is not None else "")
        + f": reusing {len(done)} finished, running {len(todo)} on {_workers_text(workers)}",
        flush=True,
    )
    failures: list[RunFailure] = []
    bar = tqdm(total=len(todo), desc="runs", unit="run", disable=not progress or not todo)
    with _recording(record, done) as keep, _Claims(results_dir) as claims:
        deferred = _run_round(todo, results_dir, workers, tensorboard, claims, done, failures, keep, bar)
        for spec in deferred:  # held by another invocation: wait for it, then reuse its result (or run it here)
            with _run_lock(results_dir / f"{spec.key}.lock"):
                finished = load_result(results_dir / spec.key)
            if finished is not None:
                done[spec] = finished
                keep(finished)
                bar.update()
            else:
                _run_round([spec], results_dir, workers, tensorboard, claims, done, failures, keep, bar)
    bar.close()
    results = [done[spec] for spec in specs if spec in done]
    return Outcome(results, failures, sum(r.reused for r in results), time.perf_counter() - started)


class _Claims:
    """The driver's locks of the runs it has sent out (:func:`_run_lock`), each held from the moment its job is
    handed to the executor until the driver has committed it; all let go when the block ends."""

    def __init__(self, results_dir: Path) -> None:
        self.results_dir = results_dir
        self.held: dict[str, contextlib.ExitStack] = {}

    def __enter__(self) -> _Claims:
        return self

    def __exit__(self, *exc) -> None:
        for key in list(self.held):
            self.release(key)

    def take(self, spec: RunSpec) -> bool:
        """Lock ``spec``'s run unless another process holds it (then False: nothing is waited for)."""
        stack = contextlib.ExitStack()
        try:
            stack.enter_context(_run_lock(self.results_dir / f"{spec.key}.lock", wait=False))
        except BlockingIOError:
            stack.close()
            return False
        self.held[spec.key] = stack
        return True

    def release(self, key: str) -> None:
        stack = self.held.pop(key, None)
        if stack is not None:
            stack.close()


def _run_round(
    todo: Sequence[RunSpec],
    results_dir: Path,
    workers: int | Executor,
    tensorboard: bool,
    claims: _Claims,
    done: dict[RunSpec, RunResult],
    failures: list[RunFailure],
    keep: Callable[[RunResult], None],
    bar,
) -> list[RunSpec]:
    """Send ``todo`` through the executor, claiming each run as it goes out and committing it as it comes back;
    return the runs another invocation held (left for the caller to wait for)."""
    deferred: list[RunSpec] = []

    def jobs() -> Iterator[tuple[RunSpec, bool]]:
        for spec in todo:
            if not claims.take(spec):
                deferred.append(spec)
                continue
            finished = load_result(results_dir / spec.key)  # finished by another invocation meanwhile
            if finished is not None:
                claims.release(spec.key)
                done[spec] = finished
                keep(finished)
                bar.update()
                continue
            yield spec, tensorboard

    for (spec, _), output in map_in_workers(train_in_scratch, jobs(), workers):
        bar.update()
        log = results_dir / spec.key / "train.log"
        try:
            if isinstance(output, BaseException):  # the job itself failed (its worker died for good)
                message = f"{type(output).__name__}: {output}"
            else:
                check_code(output)
                result = commit(output, results_dir)
                message = output.error if result is None else ""
        except RuntimeError as error:  # other code (check_code)
            message = str(error)
        finally:
            claims.release(spec.key)
        if message:
            failures.append(RunFailure(spec, message, log))
            bar.write(f"{spec.name} failed ({message}); see {display_path(log)}")
        else:
            done[spec] = result
            keep(result)
    return deferred


def _workers_text(workers: int | Executor) -> str:
    return f"{workers} worker(s)" if isinstance(workers, int) else repr(workers)


#: Seconds between two saves of a :class:`~sb3_mac.experiments.record.RunRecord` while runs finish.
RECORD_EVERY = 60.0


def finished_results(
    specs: Sequence[RunSpec],
    results_dir: str | os.PathLike,
    record: RunRecord | None = None,
    any_code: bool = False,
) -> list[RunResult | None]:
    """Each spec's finished result, from its folder in ``results_dir`` or else from ``record``; None where
    neither holds it. Nothing is trained.

    :param any_code: also take a recorded result made by other code than this (a report's reading,
        :meth:`~sb3_mac.experiments.record.RunRecord.get_any`); by default only one the runner may reuse.
    """
    results = [load_result(Path(results_dir) / spec.key) for spec in specs]
    if record is not None:
        lookup = record.get_any if any_code else record.get
        results = [result or lookup(spec) for spec, result in zip(specs, results)]
    return results


@contextlib.contextmanager
def _recording(record: RunRecord | None, done: Mapping[RunSpec, RunResult]) -> Iterator[Callable[[RunResult], None]]:
    """A ``keep(result)`` for the block that adds each finished run to ``record`` and saves it now and then;
    at the end (also on an interrupt) every result in ``done`` is added and the record saved."""
    last = time.perf_counter()

    def keep(result: RunResult) -> None:
        nonlocal last
        if record is None:
            return
        record.add([result])
        if time.perf_counter() - last >= RECORD_EVERY:
            record.save()
            last = time.perf_counter()

    try:
        yield keep
    finally:
        if record is not None:
            record.add(done.values())
            record.save()


def add_runner_arguments(parser: argparse.ArgumentParser, log_folder: str) -> None:
    """The options every script that runs trainings shares: ``--workers``, ``--executor`` and ``--address``
    (:func:`~sb3_mac.experiments.executor_options.add_executor_arguments`) and ``--log-folder``."""
    parser.add_argument("--workers", type=int, default=2, help="worker processes (0: in this process)")
    add_executor_arguments(parser)
    parser.add_argument(
        "--log-folder", type=Path, default=Path(log_folder), help="the results folder; its finished runs are reused"
    )


def display_path(path: str | os.PathLike, root: str | os.PathLike | None = None) -> str:
    """``path`` relative to ``root`` (default: the working directory) when it lies below it, for messages
    and published documents, which must not carry this machine's absolute paths."""
    try:
        return Path(path).resolve().relative_to(Path(root or Path.cwd()).resolve()).as_posix()
    except ValueError:
        return Path(path).as_posix()
