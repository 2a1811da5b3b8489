"""The paper's "Error" (Tables 3-4), computed exhaustively over every start node.

Muse & Wermter report each trained network's *wrong moves per test sample*. Here a
test sample is one greedy episode from one non-goal start node, and every non-goal
node is a sample, so the figure has no sampling noise. A move is *wrong* when it does
not bring the landmark closer to the goal in Manhattan distance on the grid; a move
that the env did not execute (``info["landmark_lost"]``) leaves the distance as it
was and is therefore wrong too.

It works with any model that has SB3's ``predict`` (FosterAC, PPO, A2C, DQN, ...) and
any env with the ``mac_envs`` grid interface (``grid``, ``goal``, ``non_goal_nodes()``
and ``reset(options={"start": node})``).

``deterministic=False`` counts the same wrong moves with the model's own *drawn* actions
(``predict(deterministic=False)``; for FosterAC the Eq. 6 softmax with Table 1's roulette
wheel, the only action selection the paper describes) instead of its greedy ones. The greedy
error can be 0 while the drawn moves are still close to uniform far from the goal, where the
actor has learnt little; the drawn-move error measures that. Seed the model's generators
(``torch.manual_seed``; ``numpy.random.seed`` for DQN's epsilon) before the call to repeat it.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

#: The error at or below which (with every start succeeding) a policy counts as solving its grid.
SOLVED_MAX_ERROR = 0.05


class Predictor(Protocol):
    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ): ...


@dataclass(frozen=True)
class ExhaustiveResult:
    """The outcome of :func:`evaluate_exhaustive`.

    :param error: wrong moves per sample, the paper's "Error" (0 is optimal).
    :param success_rate: the fraction of starts whose greedy episode reached the goal.
    :param mean_excess_steps: mean of (steps taken - shortest path) over the successful
        episodes; NaN if none succeeded.
    :param n_samples: the number of start nodes (every non-goal node).
    :param wrong_moves: the total number of wrong moves.
    """

    error: float
    success_rate: float
    mean_excess_steps: float
    n_samples: int
    wrong_moves: int

    def solved(self, max_error: float = SOLVED_MAX_ERROR) -> bool:
        """Whether the policy counts as solving the grid (:func:`is_solved`)."""
        return is_solved(self.error, self.success_rate, max_error)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def is_solved(error: float, success_rate: float, max_error: float = SOLVED_MAX_ERROR) -> bool:
    """Whether a check counts as solving the grid: ``error <= max_error`` and every start reaches the goal."""
    return error <= max_error and success_rate == 1.0


def solved_at(
    history: Sequence[tuple[int, ExhaustiveResult]],
    max_error: float = SOLVED_MAX_ERROR,
    confirm_checks: int = 0,
    budget: int | None = None,
) -> int | None:
    """The env step at which a run solved its grid, from its evaluation curve; None if it did not.

    That is the step of the first check that is solved (:meth:`ExhaustiveResult.solved`) and is
    followed by ``confirm_checks`` further checks that are all solved too (:func:`first_solved_check`).
    With ``confirm_checks=0`` it is simply the first solved check; with 1, a solve must be confirmed at
    the next check, so a policy that is solved once by chance and then unlearns does not count.

    :param history: ``(env steps, result)`` of each check, in the order they were made.
    :param max_error: the largest error that counts as solved.
    :param confirm_checks: how many following checks must also be solved.
    :param budget: if given, the checks after this many env steps are left out, to solve and to confirm.
    :return: the env steps of the solving check, or None.
    """
    return first_solved_check(
        [steps for steps, _ in history], [result.solved(max_error) for _, result in history], confirm_checks, budget
    )


def first_solved_check(
    steps: Sequence[int], solved: Sequence[bool], confirm_checks: int = 0, budget: int | None = None
) -> int | None:
    """The env steps of the first solved check followed by ``confirm_checks`` solved checks, or None.

    The rule of :func:`solved_at`, on each check's env steps and whether it was solved (:func:`is_solved`).
    With a ``budget``, checks after it count for nothing: a learner that collects whole rollouts trains a
    little past its budget (PPO: to the end of its last rollout) and is checked there once more, a check that
    a learner stopping at the budget never gets, so it can neither solve nor confirm a solve.
    """
    if confirm_checks < 0:
        raise ValueError(f"confirm_checks must be >= 0, got {confirm_checks}")
    flags = _within(steps, solved, budget)  # the checks within the budget are the first len(flags)
    start = _solve_index(flags, confirm_checks)
    return None if start is None else steps[start]


def _within(steps: Sequence[int], solved: Sequence[bool], budget: int | None) -> list[bool]:
    if len(steps) != len(solved):
        raise ValueError(f"expected one solved flag per check, got {len(solved)} flags for {len(steps)} checks")
    return [bool(ok) for t, ok in zip(steps, solved) if budget is None or t <= budget]


def _solve_index(flags: Sequence[bool], confirm_checks: int) -> int | None:
    """The index of the first solved check that the next ``confirm_checks`` confirm (the rule of
    :func:`first_solved_check`), or None."""
    for i in range(len(flags) - confirm_checks):
        if all(flags[i : i + confirm_checks + 1]):
            return i
    return None


def censoring_check(steps: Sequence[int], confirm_checks: int, budget: int) -> int:
    """The fewest env steps at which a run that did not solve by the rule (:func:`first_solved_check`) could still
    have solved: the first of its checks within ``budget`` that too few checks follow, within the budget, to confirm
    a solve (a solve that began there would be confirmed past the budget; every earlier start was seen and failed);
    the budget where the rule needs no confirmation or the run made too few checks. Its steps-to-solve under a larger
    budget is at least this, so it is the value an unsolved run is censored at.

    :param steps: each check's env steps, in order.
    :param confirm_checks: how many following checks confirm a solve (the rule's).
    :param budget: the env-step budget; checks after it count for nothing.
    """
    if confirm_checks < 0:
        raise ValueError(f"confirm_checks must be >= 0, got {confirm_checks}")
    within = [int(t) for t in steps if t <= budget]
    if confirm_checks == 0 or len(within) <= confirm_checks:
        return int(budget)
    return within[len(within) - confirm_checks]  # the first start that _solve_index cannot try


def checks_after_solve(
    steps: Sequence[int], solved: Sequence[bool], confirm_checks: int = 0, budget: int | None = None
) -> int | None:
    """How many checks followed the solve's last confirming check (within ``budget``, as
    :func:`first_solved_check` reads them): the checks that can show post-solve unlearning. None if the run did not
    solve by the rule.

    :param steps: each check's env steps.
    :param solved: whether each check was solved (:func:`is_solved`).
    :param confirm_checks: how many following checks confirm a solve.
    :param budget: checks after this many env steps count for nothing.
    """
    if confirm_checks < 0:
        raise ValueError(f"confirm_checks must be >= 0, got {confirm_checks}")
    flags = _within(steps, solved, budget)
    start = _solve_index(flags, confirm_checks)
    return None if start is None else len(flags) - (start + confirm_checks) - 1


def done_after_solve(
    steps: Sequence[int], solved: Sequence[bool], confirm_checks: int, post_solve_checks: int, budget: int | None
) -> bool:
    """Whether a run that stops once solved is done: solved by the rule (:func:`first_solved_check`) and followed,
    within ``budget``, by ``post_solve_checks`` checks after the solve's last confirming check
    (:func:`checks_after_solve`).

    :param steps: each check's env steps.
    :param solved: whether each check was solved (:func:`is_solved`).
    :param confirm_checks: how many following checks confirm a solve.
    :param post_solve_checks: the checks after the confirmed solve that the run makes before it stops (>= 0).
    :param budget: checks after this many env steps count for nothing.
    """
    if isinstance(post_solve_checks, bool) or not isinstance(post_solve_checks, int) or post_solve_checks < 0:
        raise ValueError(f"post_solve_checks must be an integer >= 0, got {post_solve_checks!r}")
    after = checks_after_solve(steps, solved, confirm_checks, budget)
    return after is not None and after >= post_solve_checks


def unlearned_after_solve(
    steps: Sequence[int],
    solved: Sequence[bool],
    post_solve_checks: int,
    budget: int | None = None,
    confirm_checks: int = 0,
) -> bool | None:
    """Post-solve unlearning: whether one of the ``post_solve_checks`` checks after the solve (the checks that
    follow its last confirming check; as many of them as the run made within ``budget``) is unsolved. None where
    there is nothing to read: the run did not solve by the rule, or no check followed its confirmation. A check
    unsolved before the solve is not unlearning: the rule has already counted it (the solve comes later).

    :param steps: each check's env steps.
    :param solved: whether each check was solved (:func:`is_solved`).
    :param post_solve_checks: how many checks after the solve are read (> 0).
    :param budget: checks after this many env steps count for nothing.
    :param confirm_checks: how many following checks confirm a solve (the rule's).
    """
    if isinstance(post_solve_checks, bool) or not isinstance(post_solve_checks, int) or post_solve_checks < 1:
        raise ValueError(f"post_solve_checks must be an integer >= 1, got {post_solve_checks!r}")
    if confirm_checks < 0:
        raise ValueError(f"confirm_checks must be >= 0, got {confirm_checks}")
    flags = _within(steps, solved, budget)
    start = _solve_index(flags, confirm_checks)
    if start is None:
        return None
    after = flags[start + confirm_checks + 1 : start + confirm_checks + 1 + post_solve_checks]
    return None if not after else not all(after)


def check_growth(value: object, what: str) -> float:
    """``value`` as a schedule's growth factor, a number in ``[1, 10)``; a ValueError naming ``what`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 1.0 <= value < 10.0:
        raise ValueError(f"{what} must be a number in [1, 10), got {value!r}")
    return float(value)


def next_check(check: int, spacing: float, eval_freq: int, late_from: int, late_freq: int, late_growth: float):
    """The check after the one at ``check`` env steps, on the schedule of :class:`SolveRule`: every ``eval_freq``
    env steps before ``late_from``; from there on every ``late_freq`` (``eval_freq`` if 0), each spacing
    ``late_growth`` times the one before (1: a fixed spacing).

    :param check: the env steps this check was scheduled at.
    :param spacing: the late spacing used last (0 before the first).
    :return: ``(next check, the late spacing it used, or 0 before late_from)``.
    """
    if check < late_from:
        return check + eval_freq, 0.0
    spacing = spacing * late_growth if spacing else float(late_freq or eval_freq) * late_growth
    return check + max(1, round(spacing)), spacing


@dataclass(frozen=True)
class SolveRule:
    """The one solve rule's parameters: when a run is checked (every non-goal start, :func:`evaluate_exhaustive`)
    and when it counts as solved.

    Solved: the first check at or below ``max_error`` (every start reaching the goal) that the next
    ``confirm_checks`` checks confirm (:func:`first_solved_check`). A run that stops once solved goes on for
    ``post_solve_checks`` checks after the solve's last confirming check (:func:`unlearned_after_solve` reads
    them).

    :param eval_freq: the spacing of the checks, in env steps, before ``late_from``.
    :param late_from: the env step from which ``late_freq`` and ``late_growth`` apply.
    :param late_freq: the first late spacing before growth (0: ``eval_freq``).
    :param late_growth: each late spacing is this times the one before (1: every ``late_freq``).
    :param confirm_checks: how many following checks must confirm a solve.
    :param post_solve_checks: the checks a run makes after its solve is confirmed, before it stops (0: it stops
        once solved and confirmed).
    :param max_error: the largest error that counts as solved.
    """

    eval_freq: int = 1_000
    late_from: int = 20_000
    late_freq: int = 0
    late_growth: float = 1.0
    confirm_checks: int = 0
    post_solve_checks: int = 0
    max_error: float = SOLVED_MAX_ERROR

    def __post_init__(self) -> None:
        for name in ("eval_freq", "late_from", "late_freq", "confirm_checks", "post_solve_checks"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < (1 if name == "eval_freq" else 0):
                raise ValueError(
                    f"SolveRule.{name} must be an integer >= {1 if name == 'eval_freq' else 0}, got {value!r}"
                )
        check_growth(self.late_growth, "SolveRule.late_growth")
        if not 0 <= self.max_error:
            raise ValueError(f"SolveRule.max_error must be >= 0, got {self.max_error!r}")

    def describe(self) -> str:
        """The rule in words, for documents."""
        late = self.late_freq or self.eval_freq
        if self.late_growth == 1.0:
            schedule = f"a check every {self.eval_freq:,} env steps below {self.late_from:,} and every {late:,} after"
        else:
            first = "" if late == self.eval_freq else f" from {late:,}"
            schedule = (
                f"a check every {self.eval_freq:,} env steps up to {self.late_from:,}, then at spacings growing"
                f"{first} by {self.late_growth:g}x per check"
            )
        solved = f"error <= {self.max_error:g}, every start reaching the goal"
        if self.confirm_checks == 0:
            rule = f"solved at the first solved check ({solved})"
        elif self.confirm_checks == 1:
            rule = f"solved at the first solved check ({solved}) that the next check confirms"
        else:
            rule = f"solved at the first of {self.confirm_checks + 1} consecutive solved checks ({solved})"
        after = (
            f"; a run goes on for {self.post_solve_checks} checks after the solve's last confirming check (post-solve"
            " unlearning: one of them unsolved)"
            if self.post_solve_checks
            else ""
        )
        return f"{schedule}; {rule}{after}"

    def checks(self, budget: int) -> list[int]:
        """The env steps of every scheduled check up to ``budget`` (a run's last check is at its end anyway)."""
        steps, check, spacing = [], self.eval_freq, 0.0
        while check <= budget:
            steps.append(check)
            check, spacing = next_check(
                check, spacing, self.eval_freq, self.late_from, self.late_freq, self.late_growth
            )
        return steps


def manhattan(a: tuple[int, int], b: tuple[int, int]) -> int:
    """Manhattan distance between two grid nodes."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


@dataclass(frozen=True)
class StartOutcomes:
    """Every start's greedy episode, from :func:`greedy_from_every_start`.

    :param starts: the start nodes (every non-goal node, in the env's order).
    :param wrong_moves: the wrong moves of each start's episode.
    :param steps: the steps each episode took.
    :param reached: whether each episode reached the goal.
    :param shortest: each start's Manhattan distance to the goal (the shortest path).
    """

    starts: tuple[tuple[int, int], ...]
    wrong_moves: np.ndarray
    steps: np.ndarray
    reached: np.ndarray
    shortest: np.ndarray

    def summary(self) -> ExhaustiveResult:
        """The paper's error over all these starts, and the success rate and excess steps."""
        excess = (self.steps - self.shortest)[self.reached]
        return ExhaustiveResult(
            error=int(self.wrong_moves.sum()) / len(self.starts),
            success_rate=float(self.reached.mean()),
            mean_excess_steps=float(excess.mean()) if len(excess) else float("nan"),
            n_samples=len(self.starts),
            wrong_moves=int(self.wrong_moves.sum()),
        )


def greedy_from_every_start(
    model: Predictor,
    env: gym.Env | str,
    env_kwargs: dict[str, Any] | None = None,
    max_episode_steps: int | None = None,
    deterministic: bool = True,
) -> StartOutcomes:
    """Run the greedy (or drawn, ``deterministic=False``) policy from every non-goal start node; each start's
    wrong moves, steps and outcome.

    All starts run side by side, with one batched ``model.predict`` per step; on the grid
    simulators (``CameraGrid-v0``, ``NavigationGrid-v0``) one call of their batched
    ``transition`` steps them all, on any other grid env each start steps its own copy. A test
    protocol that samples start nodes (the paper's: about half of the nodes) is a subset of these outcomes.

    :param model: anything with SB3's ``predict(obs, deterministic=True)``.
    :param env: a ``mac_envs`` grid env (wrapped or not), or its id.
    :param env_kwargs: keyword arguments for ``gym.make`` when ``env`` is an id.
    :param max_episode_steps: the step limit per episode; default the env's own.
    :param deterministic: greedy actions (the paper's test); False: the model's drawn actions (see the module).
    """
    template = (gym.make(env, **(env_kwargs or {})) if isinstance(env, str) else env).unwrapped
    for attribute in ("grid", "goal", "non_goal_nodes"):
        if not hasattr(template, attribute):
            raise ValueError(f"evaluate_exhaustive needs a mac_envs grid env with `{attribute}`, got {template!r}")
    starts = template.non_goal_nodes()
    goal = template.goal
    limit = int(max_episode_steps or template.max_episode_steps)
    if _steps_by_tables(template):
        wrong, reached, steps = _rollouts_by_tables(model, template, starts, limit, deterministic)
    else:
        wrong, reached, steps = _rollouts_by_env(model, template, starts, limit, deterministic)
    shortest = np.array([manhattan(s, goal) for s in starts])
    return StartOutcomes(tuple(tuple(s) for s in starts), wrong, steps, reached, shortest)


def evaluate_exhaustive(
    model: Predictor,
    env: gym.Env | str,
    env_kwargs: dict[str, Any] | None = None,
    max_episode_steps: int | None = None,
    deterministic: bool = True,
) -> ExhaustiveResult:
    """Run the greedy policy from every non-goal start node and count wrong moves: the outcomes of
    :func:`greedy_from_every_start` (same parameters), summarised.

    :return: the paper's error, the success rate and the mean excess steps.
    """
    return greedy_from_every_start(model, env, env_kwargs, max_episode_steps, deterministic).summary()


def drawn_move_error(
    model: Predictor, env: gym.Env | str, env_kwargs: dict[str, Any] | None = None, seed: int = 0
) -> float:
    """The exhaustive error with the model's own drawn moves (:func:`evaluate_exhaustive` with
    ``deterministic=False``; see the module), repeatable: torch's and numpy's global generators (what FosterAC,
    PPO and DQN's epsilon draw from) are seeded with ``seed`` first.

    :param model: anything with SB3's ``predict``.
    :param env: a ``mac_envs`` grid env, or its id.
    :param env_kwargs: keyword arguments for ``gym.make`` when ``env`` is an id.
    :param seed: the draws' seed.
    """
    import torch as th

    th.manual_seed(seed)
    np.random.seed(seed)  # noqa: NPY002 (SB3's DQN draws its epsilon from the legacy global generator)
    return evaluate_exhaustive(model, env, env_kwargs, deterministic=False).error


def _steps_by_tables(env: Any) -> bool:
    """Whether ``env`` (unwrapped) is a grid simulator whose step is the rule tables' :func:`transition`."""
    from mac_envs.grid_env import GridLandmarkEnv  # not at import time: sb3_mac does not import the envs

    return isinstance(env, GridLandmarkEnv) and all(
        getattr(type(env), method) is getattr(GridLandmarkEnv, method) for method in ("step", "reset")
    )


def _episodes(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The tally of ``n`` episodes at their start: running, reached the goal, steps taken, wrong moves (per start)."""
    return np.ones(n, dtype=bool), np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)


def _actions(
    model: Predictor, obs: np.ndarray, active: np.ndarray, deterministic: bool
) -> tuple[np.ndarray, np.ndarray] | None:
    """The starts whose episodes still run and their actions (greedy or drawn), in one ``predict``; None once all
    have ended."""
    live = np.flatnonzero(active)
    if len(live) == 0:
        return None
    actions, _ = model.predict(obs[live], deterministic=deterministic)
    return live, np.asarray(actions).reshape(len(live), -1)[:, 0]


def _rollouts_by_tables(
    model: Predictor, env: Any, starts: Sequence[tuple[int, int]], limit: int, deterministic: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every start's greedy episode at once, through the simulator's batched :func:`transition`.

    The same episodes as :func:`_rollouts_by_env` (which steps a copy of the env per start, and
    which the tests hold this against), with one ``transition`` call per step for all starts.
    Each node of the simulator has one observation, so a greedy policy (a model's ``predict`` with
    ``deterministic=True``, which SB3's policies and FosterAC compute from the observation alone) is
    one action per node: it is read once, in one ``predict`` over every node, and the episodes
    follow it. Drawn actions (``deterministic=False``) are predicted at every step.

    :return: each start's wrong moves, whether each start reached the goal, and each start's steps.
    """
    from mac_envs.grid_env import transition

    tables = env.tables
    index = np.array([tables.index_of[tuple(s)] for s in starts], dtype=np.int64)
    distance = np.abs(np.asarray(tables.nodes) - np.asarray(env.goal)).sum(axis=1)
    obs = tables.observations[index].copy()
    elapsed = np.zeros(len(starts), dtype=np.int64)
    active, reached, steps, wrong = _episodes(len(starts))
    greedy = None
    if deterministic:  # the greedy action at every node
        every = np.ones(len(tables.nodes), dtype=bool)
        greedy = _actions(model, np.asarray(tables.observations), every, deterministic=True)[1]
    for _ in range(limit):
        if greedy is not None:
            live = np.flatnonzero(active)
            chosen = (live, greedy[index[live]]) if len(live) else None
        else:
            chosen = _actions(model, obs, active, deterministic)
        if chosen is None:
            break
        live, actions = chosen[0], chosen[1].astype(np.int64)  # int(action), as env.step gets it
        for bad in actions[(actions < 0) | (actions >= tables.batched.n_actions)][:1]:
            env._check_action(int(bad))  # raises the env's own error for an action it refuses
        after, new_obs, _, terminated, truncated, _, elapsed[live] = transition(
            tables.batched, index[live], actions, elapsed[live], env.max_episode_steps
        )
        wrong[live] += distance[after] >= distance[index[live]]
        index[live], obs[live] = after, new_obs
        steps[live] += 1
        done = terminated | truncated | (steps[live] >= limit)
        active[live[done]] = False
        reached[live[done]] = terminated[done]
    return wrong, reached, steps


def _rollouts_by_env(
    model: Predictor, template: Any, starts: Sequence[tuple[int, int]], limit: int, deterministic: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every start's greedy episode, each on its own copy of the env, one batched ``predict`` per step."""
    goal = template.goal
    envs = [copy.deepcopy(template) for _ in starts]
    obs = np.stack([e.reset(options={"start": s})[0] for e, s in zip(envs, starts)])
    nodes = list(starts)
    active, reached, steps, wrong = _episodes(len(envs))
    for _ in range(limit):
        if (chosen := _actions(model, obs, active, deterministic)) is None:
            break
        for k, action in zip(*chosen):
            new_obs, _, terminated, truncated, info = envs[k].step(int(action))
            wrong[k] += manhattan(info["node"], goal) >= manhattan(nodes[k], goal)
            nodes[k], obs[k] = info["node"], new_obs
            steps[k] += 1
            if terminated or truncated or steps[k] >= limit:
                active[k], reached[k] = False, terminated
    return wrong, reached, steps
