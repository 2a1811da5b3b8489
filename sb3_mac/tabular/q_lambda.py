"""``QLambda``: Watkins's Q(lambda) (Watkins, 1989) on the node index, traces cut after exploratory actions."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import GymEnv, Schedule

from sb3_mac.tabular import updates
from sb3_mac.tabular.base import (
    OPTIMISTIC_Q,
    LearnState,
    TabularAlgorithm,
    Transitions,
    checked_number,
    shared_arguments,
)
from sb3_mac.tabular.policies import TabularPolicy


class QLambda(TabularAlgorithm):
    """
    Watkins's Q(lambda): Q-learning with eligibility traces that are cut after every exploratory action.

    As in Sutton & Barto, 1st ed., Fig. 7.14 (2nd ed., section 12.10), at every step, in every env:

    1. take ``a`` (chosen at the previous step), observe ``r``, ``s'``;
    2. choose ``a'`` epsilon-greedily at ``s'`` from the table as it is before this step's update (ties broken at
       random); ``a'`` is *greedy* if ``Q(s', a')`` equals ``max_b Q(s', b)`` (a tie counts as greedy);
    3. ``delta = r + gamma max_b Q(s', b) - Q(s, a)`` (``r - Q(s, a)`` when ``s'`` is terminal);
    4. ``e(s, a) = 1`` (replacing traces, the default) or ``e(s, a) += 1`` (accumulating, ``replacing_traces=False``);
    5. ``Q += alpha delta e`` for every traced pair;
    6. ``e *= gamma lambda`` if ``a'`` is greedy, else ``e = 0`` (**the cut**: the traces of a greedy policy do not
       carry credit across an exploratory action); at an episode's end ``e = 0`` too.

    Each env has its own traces; they are empty at the start of each ``learn()``. A trace below
    :data:`~sb3_mac.tabular.updates.TRACE_CUTOFF` (1e-8) is dropped. With ``n_envs > 1``, every env's ``a'`` is
    chosen before any env's update of that step. ``trace_decay = 0`` gives one-step Q-learning's update, with the
    next action chosen before it (Fig. 7.14; Q-learning chooses after its update, which differs where a move does
    not change the state). The table starts at the optimistic ``initial_q`` =
    :data:`~sb3_mac.tabular.base.OPTIMISTIC_Q` = 1. Each step updates every traced pair: :attr:`updates_per_step`
    is the mean number of traced pairs.

    :param trace_decay: ``lambda`` in ``[0, 1]``.
    :param replacing_traces: replacing traces (``e(s, a) = 1`` on a visit) or accumulating ones (``+= 1``).

    The other parameters, and their defaults, are :class:`~sb3_mac.tabular.base.TabularAlgorithm`'s.
    """

    def __init__(
        self,
        policy: str | type[TabularPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 0.5,
        gamma: float = 0.95,
        trace_decay: float = 0.9,
        replacing_traces: bool = True,
        initial_q: float = OPTIMISTIC_Q,
        exploration_initial_eps: float = 0.1,
        exploration_final_eps: float = 0.1,
        exploration_fraction: float = 0.0,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        self.trace_decay = checked_number("trace_decay", trace_decay, 0.0, 1.0)
        if not isinstance(replacing_traces, (bool, np.bool_)):
            raise ValueError(f"replacing_traces must be True or False, got {replacing_traces!r}")
        self.replacing_traces = bool(replacing_traces)
        super().__init__(**shared_arguments(locals()))

    def _new_extra(self, n_envs: int) -> dict[str, Any]:
        """Each env's traces (dense, with the list of traced pairs) and the next actions, chosen at each update."""
        n_pairs = self.policy.n_states * self.policy.n_actions
        return {
            "traces": np.zeros((n_envs, n_pairs)),
            "traced": np.zeros((n_envs, n_pairs), dtype=np.int64),
            "n_traced": np.zeros(n_envs, dtype=np.int64),
            "next_actions": None,
        }

    def _choose_actions(self, state: LearnState) -> np.ndarray:
        """The actions chosen at the previous step's update (step 2); epsilon-greedy at the first step."""
        chosen = state.extra["next_actions"]
        return super()._choose_actions(state) if chosen is None else chosen

    def _learn_step(self, state: LearnState, step: Transitions) -> None:
        extra, n_envs = state.extra, len(step.actions)
        next_actions, next_greedy = np.zeros(n_envs, dtype=np.int64), np.zeros(n_envs, dtype=bool)
        # Step 2: a' at the state each env is in now (a new start after an episode's end, where the traces are
        # emptied whatever a' is), from the table before this step's update.
        updates.act(state.q, step.new_states, self.exploration_rate, self._rng.random((n_envs, 3)), next_actions,
                    next_greedy)  # fmt: skip
        updates.watkins_step(
            state.q, extra["traces"], extra["traced"], extra["n_traced"], *state.model, step.states, step.actions,
            step.rewards, step.next_states, step.terminated, step.dones, next_greedy, self._alpha(), self.gamma,
            self.trace_decay, self.replacing_traces, state.stats,
        )  # fmt: skip
        extra["next_actions"] = next_actions

    def _record_train_logs(self) -> None:
        super()._record_train_logs()
        self.logger.record("train/trace_decay", self.trace_decay)
