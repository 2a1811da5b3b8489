"""SB3 callbacks built on the exhaustive evaluation: :class:`ExhaustiveEvalCallback` checks a model on every start
node; :class:`RunRecorder` runs it for a training run, times training apart from the checks (and from the
TensorBoard pictures) and stops the run by the solve rule."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_mac.drawing_clock import drawing_clock, now
from sb3_mac.evaluation import (
    SOLVED_MAX_ERROR,
    ExhaustiveResult,
    check_growth,
    done_after_solve,
    evaluate_exhaustive,
    next_check,
)

#: Called after every exhaustive check with ``(env steps, result)``; returning False stops training.
CheckHook = Callable[[int, ExhaustiveResult], bool]
#: Called with the env steps trained so far, as training goes (e.g. to move a progress bar); its result is ignored.
ProgressHook = Callable[[int], object]
#: A :data:`ProgressHook` is called once at least this many env steps have passed since its last call.
PROGRESS_STEPS = 1000


class ExhaustiveEvalCallback(BaseCallback):
    """Every ``eval_freq`` env steps, compute the paper's error over every start node and log it.

    It logs ``eval/exhaustive_error``, ``eval/exhaustive_success_rate`` and
    ``eval/exhaustive_excess_steps``, keeps the whole curve in :attr:`history`, and
    records the env steps of the first solved check in :attr:`solved_at`: a marker for interactive use, with no
    confirming checks. The experiments' one definition of solved (a solve confirmed by the following checks,
    :class:`~sb3_mac.evaluation.SolveRule`) is :func:`sb3_mac.evaluation.solved_at` over :attr:`history`, which
    the experiment runner (``sb3_mac.experiments.runner``) reads.

    :param env: the grid env to evaluate on (an instance or an id).
    :param env_kwargs: ``gym.make`` keyword arguments when ``env`` is an id.
    :param eval_freq: evaluate every this many env steps (summed over envs).
    :param coarse_eval_freq: if given, evaluate every this many env steps once ``coarse_from`` env steps
        are reached (a long run needs fewer checks late, where steps-to-solve is resolved relatively finer).
    :param coarse_from: the env step from which ``coarse_eval_freq`` and ``eval_growth`` apply.
    :param eval_growth: from ``coarse_from`` on, each spacing is this times the one before, starting from
        ``coarse_eval_freq`` (or ``eval_freq``) (1: a fixed spacing); the schedule of
        :class:`~sb3_mac.evaluation.SolveRule` (:func:`~sb3_mac.evaluation.next_check`).
    :param max_error: the error at or below which (with every start succeeding) the grid counts as solved.
    :param stop_when_solved: stop training at the first solved check (no confirmation; the experiment runner
        stops by its solve rule instead).
    :param log_path: if given, the curve is (re)written after every evaluation to
        ``<log_path>/exhaustive_evaluations.npz`` (arrays ``timesteps``, ``error``,
        ``success_rate``, ``excess_steps``), like ``EvalCallback``'s ``evaluations.npz``.
    :param verbose: 1 to print each evaluation.
    """

    def __init__(
        self,
        env: gym.Env | str,
        env_kwargs: dict[str, Any] | None = None,
        eval_freq: int = 1000,
        coarse_eval_freq: int | None = None,
        coarse_from: int = 20_000,
        eval_growth: float = 1.0,
        max_error: float = SOLVED_MAX_ERROR,
        stop_when_solved: bool = False,
        log_path: str | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if eval_freq < 1:
            raise ValueError(f"eval_freq must be a positive number of env steps, got {eval_freq}")
        self.eval_env = gym.make(env, **(env_kwargs or {})) if isinstance(env, str) else env
        if coarse_eval_freq is not None and coarse_eval_freq < 1:
            raise ValueError(f"coarse_eval_freq must be None or a positive number of env steps, got {coarse_eval_freq}")
        self.eval_freq = int(eval_freq)
        self.coarse_eval_freq = coarse_eval_freq
        self.coarse_from = int(coarse_from)
        self.eval_growth = check_growth(eval_growth, "eval_growth")
        self._spacing = 0.0
        self.max_error = max_error
        self.stop_when_solved = stop_when_solved
        self.log_path = log_path
        self.history: list[tuple[int, ExhaustiveResult]] = []
        self.solved_at: int | None = None
        self._next_eval = 0

    def _on_training_start(self) -> None:
        self._next_eval, self._spacing = self.num_timesteps + self.eval_freq, 0.0  # a schedule of its own per learn()

    def evaluate(self) -> ExhaustiveResult:
        """Evaluate now, log and record the result."""
        result = evaluate_exhaustive(self.model, self.eval_env)
        self.history.append((self.num_timesteps, result))
        self.logger.record("eval/exhaustive_error", result.error)
        self.logger.record("eval/exhaustive_success_rate", result.success_rate)
        self.logger.record("eval/exhaustive_excess_steps", result.mean_excess_steps)
        if self.solved_at is None and result.solved(self.max_error):
            self.solved_at = self.num_timesteps
        if self.log_path is not None:
            self.save(os.path.join(self.log_path, "exhaustive_evaluations.npz"))
        if self.verbose >= 1:
            print(f"step {self.num_timesteps}: exhaustive error {result.error:.4f}, success {result.success_rate:.3f}")
        return result

    def save(self, path: str) -> None:
        """Write the curve so far to an ``.npz`` file (written to a temporary file first, then renamed)."""
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        results = [r for _, r in self.history]
        tmp = path + ".tmp.npz"
        np.savez(
            tmp,
            timesteps=np.array([t for t, _ in self.history], dtype=np.int64),
            error=np.array([r.error for r in results]),
            success_rate=np.array([r.success_rate for r in results]),
            excess_steps=np.array([r.mean_excess_steps for r in results]),
        )
        os.replace(tmp, path)

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next_eval:
            return True
        self._next_eval, self._spacing = next_check(
            self._next_eval,
            self._spacing,
            self.eval_freq,
            self.coarse_from,
            self.coarse_eval_freq or 0,
            self.eval_growth,
        )
        self.evaluate()
        return not (self.stop_when_solved and self.solved_at is not None)


class RunRecorder(BaseCallback):
    """A training run's callback: it runs ``evaluator`` (its checks), notes the training time at every check on the
    wall clock and the process's CPU clock, leaving out the checks' own time and the model's TensorBoard pictures
    (:func:`~sb3_mac.drawing_clock.drawing_clock`), and stops training once the run is done by the solve rule
    (:func:`~sb3_mac.evaluation.done_after_solve`, when ``stop_when_solved``) or ``on_check`` returns False.

    :param evaluator: the run's :class:`ExhaustiveEvalCallback` (its schedule; it must not stop training itself).
    :param stop_when_solved: stop once solved, confirmed and followed by ``post_solve_checks`` checks.
    :param max_error: the largest error that counts as solved.
    :param confirm_checks: how many following checks confirm a solve.
    :param post_solve_checks: the checks after the confirmed solve before the run stops.
    :param budget: the run's env-step budget: checks past it neither solve nor confirm.
    :param on_check: called after every check with ``(env steps, result)``; False stops training.
    :param on_steps: told the env steps trained every :data:`PROGRESS_STEPS` or so.
    """

    def __init__(
        self,
        evaluator: ExhaustiveEvalCallback,
        stop_when_solved: bool,
        max_error: float,
        confirm_checks: int,
        post_solve_checks: int,
        budget: int,
        on_check: CheckHook | None = None,
        on_steps: ProgressHook | None = None,
    ) -> None:
        super().__init__()
        if evaluator.stop_when_solved:
            raise ValueError("the evaluator must not stop training itself: the recorder stops by the solve rule")
        self.evaluator = evaluator
        self.stop_when_solved, self.max_error, self.budget = bool(stop_when_solved), float(max_error), int(budget)
        self.confirm_checks, self.post_solve_checks = int(confirm_checks), int(post_solve_checks)
        self.on_check, self.on_steps = on_check, on_steps
        #: Seconds of training at each check, ``(wall clock, CPU)``.
        self.trained: list[np.ndarray] = []
        self._start = self._evaluating = np.zeros(2)
        #: True once the solve rule (or ``on_check``) stopped training.
        self.stopped = False
        self._told = 0  # the env steps on_steps was last told

    @property
    def train_clock(self) -> list[float]:
        """Wall-clock seconds of training at each check."""
        return [float(t[0]) for t in self.trained]

    @property
    def train_cpu(self) -> list[float]:
        """CPU seconds of training at each check."""
        return [float(t[1]) for t in self.trained]

    def _init_callback(self) -> None:
        self.evaluator.init_callback(self.model)

    def _on_training_start(self) -> None:
        self.evaluator.on_training_start(self.locals, self.globals)
        self._start, self._evaluating = now() - drawing_clock(self.model), np.zeros(2)

    def evaluate_now(self) -> None:
        """One more check, outside the schedule (at the end of training)."""
        before = now()
        self.evaluator.num_timesteps = self.model.num_timesteps
        self.evaluator.evaluate()
        self._record(before)

    def _record(self, before: np.ndarray) -> None:
        """Note the training time up to the check begun at ``before`` (:func:`~sb3_mac.drawing_clock.now`), and the
        check's own."""
        self.trained.append(before - self._start - self._evaluating - drawing_clock(self.model))
        self._evaluating = self._evaluating + now() - before

    def done(self) -> bool:
        """Whether the run is done by the solve rule (:func:`~sb3_mac.evaluation.done_after_solve`)."""
        history = self.evaluator.history
        steps, flags = [t for t, _ in history], [r.solved(self.max_error) for _, r in history]
        return done_after_solve(steps, flags, self.confirm_checks, self.post_solve_checks, self.budget)

    def _on_step(self) -> bool:
        if self.on_steps is not None and self.model.num_timesteps - self._told >= PROGRESS_STEPS:
            self._told = self.model.num_timesteps
            self.on_steps(self._told)
        self.evaluator.update_locals(self.locals)
        checks, before = len(self.evaluator.history), now()
        self.evaluator.on_step()
        if len(self.evaluator.history) == checks:
            return True
        self._record(before)
        self.stopped = self.stop_when_solved and self.done()
        if not self.stopped and self.on_check is not None:
            self.stopped = not self.on_check(*self.evaluator.history[-1])
        return not self.stopped
