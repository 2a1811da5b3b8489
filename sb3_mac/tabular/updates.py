"""The tabular learners' equations: one implementation each, compiled by numba when it is installed.

Every function here works on plain arrays: the Q-table ``q`` (``(n_states, n_actions)`` float64), the model of the
transitions seen so far (:class:`~sb3_mac.tabular.model.TransitionModel`'s arrays) and one vectorized env step's
batch. Where numba does not import (:mod:`sb3_mac.jit`), the very same Python functions run, more slowly
(``scripts/tabular_speed.py`` measures by how much). The transitions of one vectorized step are applied one after
another, in env order, each as one update of its own.

The equations (Sutton & Barto, *Reinforcement Learning: An Introduction*, 2nd ed., ``S&B``):

- :func:`q_backup`, one-step Q-learning (S&B eq. 6.8), for a transition ``(s, a, r, s')``:
  ``delta = r + gamma max_b Q(s', b) - Q(s, a)`` (no bootstrap, ``r - Q(s, a)``, when ``s'`` is terminal), then
  ``Q(s, a) += alpha delta``. :func:`q_learning_step`, and Dyna-Q's direct and planning updates, run it.
- :func:`record`, the model of what was seen (S&B section 8.2's deterministic model): per state-action, how often it
  was tried, the mean reward, and the last next state and termination seen.
- :func:`dyna_q_step`, Tabular Dyna-Q (S&B section 8.2, steps (d)-(f)): the direct update, the model's update, then
  ``n`` planning updates, each of a state drawn uniformly from those seen and an action drawn uniformly from those
  taken there, backed up from the model.
- :func:`watkins_step`, Watkins's Q(lambda) (S&B 1st ed., section 7.6, Fig. 7.14; 2nd ed., section 12.10):
  ``delta`` as in Q-learning, the trace of ``(s, a)`` set to 1 (replacing traces) or raised by 1 (accumulating),
  ``Q += alpha delta e`` over every traced pair, then ``e *= gamma lambda`` if the next action ``a'`` is greedy
  (ties with the maximum count as greedy) and ``e = 0`` if it is exploratory or the episode ended.
- :func:`value_iteration`, R-max's planning (Brafman & Tennenholtz, 2002): on the learned model, a state-action
  tried fewer than ``m`` times (unknown) is worth ``v_max = R_max / (1 - gamma)``; a known one
  ``r(s, a) + gamma max_b Q(s', b)`` (``r(s, a)`` when it ended the episode). Gauss-Seidel sweeps until no value
  changes by more than ``tolerance``.
- :func:`act`: epsilon-greedy, ties among the greedy actions broken at random.

Randomness comes in as uniform numbers in ``[0, 1)`` drawn by the caller from the model's own generator, so the
compiled and the plain functions make the same choices.
"""

from __future__ import annotations

import numpy as np

from sb3_mac.jit import jit

#: Indices into the ``stats`` array that the step functions add to: transitions learned from, ``|delta|`` of their
#: direct updates, ``Q(s, a)`` before them, and Q-table entries changed (every backup; see ``updates_per_step``).
STAT_STEPS, STAT_ABS_TD_ERROR, STAT_Q, STAT_BACKUPS = range(4)
N_STATS = 4
#: A Q(lambda) trace below this is dropped (its pair leaves the list of traced pairs).
TRACE_CUTOFF = 1e-8


@jit(inline=True)
def max_value(q: np.ndarray, s: int) -> float:
    """``max_b Q(s, b)``."""
    best = q[s, 0]
    for b in range(1, q.shape[1]):
        if q[s, b] > best:
            best = q[s, b]
    return best


@jit
def act(q: np.ndarray, states: np.ndarray, epsilon: float, uniforms: np.ndarray, actions: np.ndarray,
        greedy: np.ndarray) -> None:  # fmt: skip
    """Epsilon-greedy actions, ties among the greedy actions broken at random.

    For env ``i``: if ``uniforms[i, 0] < epsilon``, the action is ``floor(uniforms[i, 1] * n_actions)`` (uniform over
    all actions); otherwise it is the ``floor(uniforms[i, 2] * k)``-th (in index order) of the ``k`` actions with the
    largest value. ``greedy[i]`` says whether the action has the largest value (a random action may have it too).

    :param q: the Q-table.
    :param states: ``(n_envs,)`` int64.
    :param epsilon: the exploration rate, in ``[0, 1]``.
    :param uniforms: ``(n_envs, 3)`` uniform numbers in ``[0, 1)``.
    :param actions: ``(n_envs,)`` int64, written.
    :param greedy: ``(n_envs,)`` bool, written.
    """
    n_actions = q.shape[1]
    for i in range(states.shape[0]):
        s = states[i]
        best = max_value(q, s)
        if uniforms[i, 0] < epsilon:
            a = min(int(uniforms[i, 1] * n_actions), n_actions - 1)
        else:
            ties = 0
            for b in range(n_actions):
                if q[s, b] == best:
                    ties += 1
            pick = min(int(uniforms[i, 2] * ties), ties - 1)
            a = -1
            for b in range(n_actions):
                if q[s, b] == best:
                    if pick == 0:
                        a = b
                        break
                    pick -= 1
        actions[i] = a
        greedy[i] = q[s, a] == best


@jit(inline=True)
def q_backup(q: np.ndarray, s: int, a: int, r: float, s2: int, terminal: bool, alpha: float, gamma: float) -> float:
    """One-step Q-learning (S&B eq. 6.8): ``Q(s, a) += alpha (r + gamma max_b Q(s', b) - Q(s, a))``; the TD error.

    A terminal ``s'`` (the episode terminated, not truncated) adds no bootstrap: ``delta = r - Q(s, a)``.
    """
    target = r
    if not terminal:
        target += gamma * max_value(q, s2)
    delta = target - q[s, a]
    q[s, a] += alpha * delta
    return delta


@jit(inline=True)
def record(counts: np.ndarray, reward: np.ndarray, next_state: np.ndarray, terminal: np.ndarray,
           seen_states: np.ndarray, n_seen: np.ndarray, actions_of: np.ndarray, n_actions_of: np.ndarray,
           s: int, a: int, r: float, s2: int, term: bool, freeze_at: int) -> int:  # fmt: skip
    """Add one transition to the model; return how often ``(s, a)`` has been tried now.

    The model keeps, per state-action, the number of tries, the mean reward and the last next state and
    termination seen (a deterministic model, S&B section 8.2). With ``freeze_at = m > 0`` only the first ``m`` tries
    change the reward, next state and termination (R-max's model of a known pair is fixed); with 0, every try does.
    The first visit of ``s`` appends it to ``seen_states``, the first try of ``(s, a)`` appends ``a`` to
    ``actions_of[s]`` (Dyna-Q draws its planning updates from them).
    """
    tries = counts[s, a]
    if freeze_at == 0 or tries < freeze_at:
        reward[s, a] += (r - reward[s, a]) / (tries + 1)
        next_state[s, a] = s2
        terminal[s, a] = term
    if tries == 0:
        if n_actions_of[s] == 0:
            seen_states[n_seen[0]] = s
            n_seen[0] += 1
        actions_of[s, n_actions_of[s]] = a
        n_actions_of[s] += 1
    counts[s, a] = tries + 1
    return tries + 1


@jit(inline=True)
def draw_planned(seen_states: np.ndarray, n_seen: np.ndarray, actions_of: np.ndarray, n_actions_of: np.ndarray,
                 u_state: float, u_action: float) -> tuple[int, int]:  # fmt: skip
    """The state-action of one Dyna planning update (S&B section 8.2, step (f)), from two uniform numbers: the
    state ``seen_states[floor(u_state * n_seen)]`` (of those seen, in the order first seen) and, of the actions
    taken there in the order first taken, the ``floor(u_action * n_taken)``-th. Dyna-Q and FosterAC's planning
    (:func:`sb3_mac.foster_ac.winner_step.plan`) both draw by it.
    """
    s = seen_states[min(int(u_state * n_seen[0]), n_seen[0] - 1)]
    n_taken = n_actions_of[s]
    return s, actions_of[s, min(int(u_action * n_taken), n_taken - 1)]


@jit
def q_learning_step(q: np.ndarray, counts: np.ndarray, reward: np.ndarray, next_state: np.ndarray,
                    terminal: np.ndarray, seen_states: np.ndarray, n_seen: np.ndarray, actions_of: np.ndarray,
                    n_actions_of: np.ndarray, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
                    next_states: np.ndarray, terminated: np.ndarray, alpha: float, gamma: float,
                    stats: np.ndarray) -> None:  # fmt: skip
    """One-step Q-learning of one vectorized step: :func:`record` and :func:`q_backup` for each env in turn."""
    for i in range(states.shape[0]):
        s, a, s2, term = states[i], actions[i], next_states[i], terminated[i]
        record(counts, reward, next_state, terminal, seen_states, n_seen, actions_of, n_actions_of,
               s, a, rewards[i], s2, term, 0)  # fmt: skip
        stats[STAT_Q] += q[s, a]
        delta = q_backup(q, s, a, rewards[i], s2, term, alpha, gamma)
        stats[STAT_STEPS] += 1
        stats[STAT_ABS_TD_ERROR] += abs(delta)
        stats[STAT_BACKUPS] += 1


@jit
def dyna_q_step(q: np.ndarray, counts: np.ndarray, reward: np.ndarray, next_state: np.ndarray,
                terminal: np.ndarray, seen_states: np.ndarray, n_seen: np.ndarray, actions_of: np.ndarray,
                n_actions_of: np.ndarray, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
                next_states: np.ndarray, terminated: np.ndarray, alpha: float, gamma: float, planning_steps: int,
                uniforms: np.ndarray, stats: np.ndarray) -> None:  # fmt: skip
    """Tabular Dyna-Q (S&B section 8.2) for each env in turn: (d) the direct update, (e) the model's, (f) planning.

    :param planning_steps: ``n``, the planning updates after each transition.
    :param uniforms: ``(n_envs, 2 n)`` uniform numbers: planning update ``k`` of env ``i`` backs up the state
        ``seen_states[floor(uniforms[i, 2k] * n_seen)]`` and, of the actions taken there, the
        ``floor(uniforms[i, 2k + 1] * n_actions_of[s])``-th in the order they were first taken.
    """
    for i in range(states.shape[0]):
        s, a, s2, term = states[i], actions[i], next_states[i], terminated[i]
        stats[STAT_Q] += q[s, a]
        delta = q_backup(q, s, a, rewards[i], s2, term, alpha, gamma)
        record(counts, reward, next_state, terminal, seen_states, n_seen, actions_of, n_actions_of,
               s, a, rewards[i], s2, term, 0)  # fmt: skip
        stats[STAT_STEPS] += 1
        stats[STAT_ABS_TD_ERROR] += abs(delta)
        for k in range(planning_steps):
            ps, pa = draw_planned(
                seen_states, n_seen, actions_of, n_actions_of, uniforms[i, 2 * k], uniforms[i, 2 * k + 1]
            )
            q_backup(q, ps, pa, reward[ps, pa], next_state[ps, pa], terminal[ps, pa], alpha, gamma)
        stats[STAT_BACKUPS] += 1 + planning_steps


@jit
def watkins_step(q: np.ndarray, traces: np.ndarray, traced: np.ndarray, n_traced: np.ndarray, counts: np.ndarray,
                 reward: np.ndarray, next_state: np.ndarray, terminal: np.ndarray, seen_states: np.ndarray,
                 n_seen: np.ndarray, actions_of: np.ndarray, n_actions_of: np.ndarray, states: np.ndarray,
                 actions: np.ndarray, rewards: np.ndarray, next_states: np.ndarray, terminated: np.ndarray,
                 ended: np.ndarray, next_greedy: np.ndarray, alpha: float, gamma: float, trace_decay: float,
                 replacing: bool, stats: np.ndarray) -> None:  # fmt: skip
    """Watkins's Q(lambda) (S&B 1st ed., Fig. 7.14) for each env in turn, with its own traces.

    :param traces: ``(n_envs, n_states * n_actions)``: each env's trace ``e`` of pair ``s * n_actions + a``.
    :param traced: ``(n_envs, n_states * n_actions)`` int64: the pairs with a trace, ``n_traced[i]`` of them.
    :param n_traced: ``(n_envs,)`` int64.
    :param ended: ``(n_envs,)``: the episode ended (terminated or truncated): the traces are emptied.
    :param next_greedy: ``(n_envs,)``: whether the next action, chosen before this update, is greedy; if not,
        the traces are emptied (the cut after an exploratory action).
    :param trace_decay: lambda.
    :param replacing: replacing traces (``e = 1`` on a visit) or accumulating (``e += 1``).
    """
    n_actions = q.shape[1]
    decay = gamma * trace_decay
    for i in range(states.shape[0]):
        s, a, s2, term = states[i], actions[i], next_states[i], terminated[i]
        record(counts, reward, next_state, terminal, seen_states, n_seen, actions_of, n_actions_of,
               s, a, rewards[i], s2, term, 0)  # fmt: skip
        target = rewards[i]
        if not term:
            target += gamma * max_value(q, s2)
        stats[STAT_Q] += q[s, a]
        delta = target - q[s, a]
        key = s * n_actions + a
        if traces[i, key] == 0.0:
            traced[i, n_traced[i]] = key
            n_traced[i] += 1
        traces[i, key] = 1.0 if replacing else traces[i, key] + 1.0
        step = alpha * delta
        for j in range(n_traced[i]):
            k = traced[i, j]
            q[k // n_actions, k % n_actions] += step * traces[i, k]
        stats[STAT_STEPS] += 1
        stats[STAT_ABS_TD_ERROR] += abs(delta)
        stats[STAT_BACKUPS] += n_traced[i]
        if ended[i] or not next_greedy[i]:
            for j in range(n_traced[i]):
                traces[i, traced[i, j]] = 0.0
            n_traced[i] = 0
        else:
            kept = 0
            for j in range(n_traced[i]):
                k = traced[i, j]
                traces[i, k] *= decay
                if traces[i, k] >= TRACE_CUTOFF:
                    traced[i, kept] = k
                    kept += 1
                else:
                    traces[i, k] = 0.0
            n_traced[i] = kept


@jit
def rmax_record(counts: np.ndarray, reward: np.ndarray, next_state: np.ndarray, terminal: np.ndarray,
                seen_states: np.ndarray, n_seen: np.ndarray, actions_of: np.ndarray, n_actions_of: np.ndarray,
                states: np.ndarray, actions: np.ndarray, rewards: np.ndarray, next_states: np.ndarray,
                terminated: np.ndarray, known_threshold: int, stats: np.ndarray) -> int:  # fmt: skip
    """R-max's model update of one vectorized step: :func:`record`, frozen at ``known_threshold`` tries; returns how
    many state-actions became known (reached ``known_threshold`` tries) in it."""
    became_known = 0
    for i in range(states.shape[0]):
        tries = record(counts, reward, next_state, terminal, seen_states, n_seen, actions_of, n_actions_of,
                       states[i], actions[i], rewards[i], next_states[i], terminated[i], known_threshold)  # fmt: skip
        if tries == known_threshold:
            became_known += 1
        stats[STAT_STEPS] += 1
    return became_known


@jit
def value_iteration(q: np.ndarray, counts: np.ndarray, reward: np.ndarray, next_state: np.ndarray,
                    terminal: np.ndarray, known_threshold: int, v_max: float, gamma: float, tolerance: float,
                    max_sweeps: int, stats: np.ndarray) -> int:  # fmt: skip
    """R-max's Q on the learned model, by Gauss-Seidel sweeps in index order from the current ``q``.

    Unknown pairs (``counts < known_threshold``) are set to ``v_max``; a known pair to
    ``r(s, a) + gamma max_b Q(s', b)`` (``r(s, a)`` if it ended the episode). Sweeps stop once no value changed by
    more than ``tolerance``, or after ``max_sweeps``.

    :return: the sweeps run and the largest change of a value in the last one (above ``tolerance``: the sweeps
        stopped at ``max_sweeps`` before converging).
    """
    n_states, n_actions = q.shape
    sweeps = 0
    while sweeps < max_sweeps:
        sweeps += 1
        change = 0.0
        backups = 0
        for s in range(n_states):
            for a in range(n_actions):
                if counts[s, a] < known_threshold:
                    value = v_max
                else:
                    value = reward[s, a]
                    if not terminal[s, a]:
                        value += gamma * max_value(q, next_state[s, a])
                    backups += 1
                difference = abs(value - q[s, a])
                if difference > change:
                    change = difference
                q[s, a] = value
        stats[STAT_BACKUPS] += backups
        if change <= tolerance:
            break
    return sweeps, change
