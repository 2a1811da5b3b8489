"""SB3 callbacks built on the exhaustive evaluation."""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_mac.evaluation import SOLVED_MAX_ERROR, ExhaustiveResult, check_growth, evaluate_exhaustive, next_check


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
