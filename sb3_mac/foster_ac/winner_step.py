"""Table 1's step in winner mode: the one implementation FosterAC runs, compiled by numba when it is installed.

FosterAC's online update is a few dozen operations on arrays of ``n_envs`` numbers. In
numpy each is a separate call with a microsecond of overhead, so the learner would cost
more than stepping the paper's simulators. Here each half of the step is one loop,
compiled with numba (:func:`sb3_mac.jit.jit`); where numba does not import, the very
same Python functions run as they are. Each step of ``FosterAC.learn()`` calls:

:func:`act`, before the env step -- Eq. 5 and 6 and the roulette wheel at ``p_t``:
    ``a_j = z_jk`` at the winning cell ``k``, ``P_j ∝ exp(beta a_j)``, and the first action
    whose cumulative probability passes the uniform number.

:func:`learn`, after it -- for every env:
    1. Eq. 1, winner-take-all: the winning cell of ``p_t+1``
       (:func:`sb3_mac.place_cells.nearest_cell`, the rule every place-cell layer runs);
    2. Eq. 2 and 3: ``delta = R + gamma C(p_t+1) - C(p_t)`` with ``C(p) = w_k``; ``C(p_t+1) = 0``
       at termination, and the true final observation's cell after a truncation;
    3. Eq. 4 and 7: ``w_k += eta_c delta`` and ``z_jk += eta_a delta`` for the chosen ``j``,
       env after env (all TD errors use the weights from before this step's updates);
    4. the lost-landmark rule: ``z_jk -= lost_penalty`` where the action was not executed.

    With eligibility traces (``trace_decay`` lambda > 0), step 3 updates every recently visited
    cell ``c`` (and the action ``j`` taken there) by its replacing trace ``(gamma lambda)^a``, ``a``
    steps after the visit: ``w_c += eta_c delta (gamma lambda)^a``, ``z_jc += eta_a delta (gamma lambda)^a``,
    from a short list per env (:func:`new_traces`); an episode's end empties its env's list. That is
    :func:`learn_with_traces`; :func:`learn` (lambda = 0) touches no trace.

:func:`plan`, after :func:`learn` when ``planning_steps`` > 0 (beyond the paper) -- Dyna-style planning:
    ``planning_steps`` more TD(0) updates (Eq. 3, 4 and 7 at one cell each), of state-actions drawn from the model
    of the transitions seen (:class:`sb3_mac.tabular.model.TransitionModel`, by Dyna-Q's draw), one after the other.

These are Eq. 1-7 of :mod:`sb3_mac.foster_ac.equations` with a one-hot ``f``, written out so
that each line can be held against the paper; ``tests/test_winner_step.py`` holds them
against those dense functions, bit for bit.

Both leave the weights as they were and return a code other than :data:`OK` when an
observation is refused (not finite, or outside the box), a TD error is not finite, or an
update would make a weight non-finite.
"""

from __future__ import annotations

import math

import numpy as np

from sb3_mac.jit import jit
from sb3_mac.place_cells import nearest_cell
from sb3_mac.tabular.updates import draw_planned

__all__ = ["act", "add_stats", "draw_action", "learn", "learn_with_traces", "new_traces", "plan", "trace_length"]

#: Return codes of :func:`learn`.
OK, BAD_OBSERVATION, NON_FINITE_TD_ERROR, NON_FINITE_WEIGHT = 0, 1, 2, 3
#: Indices into the ``stats`` array that :func:`act` and :func:`learn` add to: env steps, |delta|,
#: C(p_t), the entropy of each action's distribution, and not-executed actions.
STAT_STEPS, STAT_ABS_TD_ERROR, STAT_CRITIC, STAT_ENTROPY, STAT_LOST = range(5)
#: And the planning updates FosterAC made (:func:`plan`'s, counted by the learner); the size of the ``stats`` array.
STAT_PLANNED, N_STATS = 5, 6


@jit
def act(z: np.ndarray, cells: np.ndarray, beta: np.ndarray, uniforms: np.ndarray, actions: np.ndarray, stats) -> None:
    """Eq. 5, Eq. 6 and Table 1's roulette wheel at each env's winning cell.

    :param z: actor weights, ``(n_actions, n_cells)``.
    :param cells: the winning cell at ``p_t`` of each env, ``(n_envs,)``.
    :param beta: the softmax inverse temperature, ``(1,)`` (a view of the policy's).
    :param uniforms: one number in ``[0, 1)`` per env.
    :param actions: out, the chosen action of each env, ``(n_envs,)`` int.
    :param stats: ``(5,)`` running sums; the entropy of each ``P`` is added at ``STAT_ENTROPY``.
    """
    n_actions = z.shape[0]
    activations, numerators = np.empty(n_actions), np.empty(n_actions)
    for i in range(cells.shape[0]):
        for j in range(n_actions):  # Eq. 5 with a one-hot f: the winning cell's weights
            activations[j] = np.float64(z[j, cells[i]])
        actions[i] = draw_action(activations, beta, uniforms[i], numerators, stats)


@jit(inline=True)
def draw_action(
    activations: np.ndarray, beta: np.ndarray, uniform: float, numerators: np.ndarray, stats: np.ndarray
) -> int:
    """Eq. 6 and Table 1's roulette wheel for one env's actor activations (both modes' ``act`` draw by it).

    :param activations: ``a_j``, ``(n_actions,)`` float64.
    :param beta: the softmax inverse temperature, ``(1,)``.
    :param uniform: a number in ``[0, 1)``.
    :param numerators: scratch, ``(n_actions,)``.
    :param stats: the running sums; the entropy of ``P`` is added at ``STAT_ENTROPY``.
    :return: the first action whose cumulative probability passes ``uniform`` (the last one if rounding leaves the
        total below it).
    """
    n_actions = activations.shape[0]
    highest = activations[0]
    for j in range(1, n_actions):
        highest = max(highest, activations[j])
    total = 0.0
    for j in range(n_actions):
        numerators[j] = math.exp((activations[j] - highest) * beta[0])  # Eq. 6, numerator (stably shifted)
        total += numerators[j]
    action, cumulative = n_actions - 1, 0.0
    for j in range(n_actions):
        probability = numerators[j] / total  # Eq. 6
        stats[STAT_ENTROPY] -= probability * math.log(max(probability, 1e-300))
        cumulative += probability
        if j < action and cumulative > uniform:  # the roulette wheel: the first to pass the number
            action = j
    return action


@jit
def learn(
    w: np.ndarray,
    z: np.ndarray,
    cells: np.ndarray,
    actions: np.ndarray,
    rewards: np.ndarray,
    next_obs: np.ndarray,
    final_obs: np.ndarray,
    use_final_obs: np.ndarray,
    terminated: np.ndarray,
    lost: np.ndarray,
    gamma: float,
    critic_lr: float,
    actor_lr: float,
    lost_penalty: float,
    table: np.ndarray,
    next_cells: np.ndarray,
    delta: np.ndarray,
    stats: np.ndarray,
) -> int:
    """Eq. 1-4 and 7 and the lost-landmark rule, for every env, after the env step (see the module docstring).

    The paper's TD(0); :func:`learn_with_traces` is the same step with eligibility traces.

    :param w: critic weights, ``(n_cells,)``; updated in place.
    :param z: actor weights, ``(n_actions, n_cells)``; updated in place.
    :param cells: the winning cell at ``p_t`` of each env, ``(n_envs,)``.
    :param actions: the action each env took.
    :param rewards: ``R_t``.
    :param next_obs: ``p_t+1``, ``(n_envs, obs_dim)``.
    :param final_obs: the true final observation where ``use_final_obs`` (a truncated episode).
    :param use_final_obs: bool, ``(n_envs,)``.
    :param terminated: bool, ``(n_envs,)``: ``C(p_t+1) = 0`` there.
    :param lost: bool, ``(n_envs,)``: the action was not executed.
    :param gamma: the discount factor of Eq. 3.
    :param critic_lr: ``eta_c`` of Eq. 4.
    :param actor_lr: ``eta_a`` of Eq. 7.
    :param lost_penalty: how much a not-executed action's weight is lowered.
    :param table: the place-cell geometry, :attr:`sb3_mac.place_cells.PlaceCellGeometry.table`.
    :param next_cells: out, the winning cell at ``p_t+1`` of each env.
    :param delta: out, the TD errors.
    :param stats: ``(5,)`` running sums (``STAT_*``).
    :return: :data:`OK`, or why nothing was changed.
    """
    sums = _td_errors(
        w, cells, rewards, next_obs, final_obs, use_final_obs, terminated, gamma, table, next_cells, delta
    )  # fmt: skip
    if sums[0] != OK:
        return int(sums[0])
    code = _update_cells(w, z, cells, actions, lost, critic_lr, actor_lr, lost_penalty, delta)
    if code == OK:
        add_stats(stats, sums[1], sums[2], lost)
    return code


@jit
def plan(
    w: np.ndarray,
    z: np.ndarray,
    reward: np.ndarray,
    next_state: np.ndarray,
    terminal: np.ndarray,
    seen_states: np.ndarray,
    n_seen: np.ndarray,
    actions_of: np.ndarray,
    n_actions_of: np.ndarray,
    uniforms: np.ndarray,
    gamma: float,
    critic_lr: float,
    actor_lr: float,
) -> int:
    """Dyna-style planning in winner mode: one TD(0) update (Eq. 3, 4 and 7, as :func:`learn` makes them) per pair
    of ``uniforms``, each of a cell and action drawn from the model (:func:`~sb3_mac.tabular.updates.draw_planned`),
    with the model's reward, next cell and termination, one after the other (each with the weights the last left).

    :param w: critic weights, ``(n_cells,)``; updated in place.
    :param z: actor weights, ``(n_actions, n_cells)``; updated in place.
    :param reward: the model's mean reward per cell and action (:class:`~sb3_mac.tabular.model.TransitionModel`).
    :param next_state: the next cell each cell and action last led to.
    :param terminal: whether that transition terminated the episode.
    :param seen_states: the cells seen, in the order first seen; ``n_seen[0]`` of them.
    :param n_seen: ``(1,)``.
    :param actions_of: per cell, the actions taken there in the order first taken.
    :param n_actions_of: per cell, how many.
    :param uniforms: ``(2 planning_steps,)`` uniform numbers, a pair per update.
    :param gamma: the discount factor.
    :param critic_lr: ``eta_c``.
    :param actor_lr: ``eta_a``.
    :return: :data:`OK`, or why the last update was not made (the earlier ones are kept).
    """
    for k in range(uniforms.shape[0] // 2):
        cell, action = draw_planned(seen_states, n_seen, actions_of, n_actions_of, uniforms[2 * k], uniforms[2 * k + 1])
        critic_next = 0.0 if terminal[cell, action] else np.float64(w[next_state[cell, action]])
        delta = np.float64(reward[cell, action]) + gamma * critic_next - np.float64(w[cell])
        if not math.isfinite(delta):
            return NON_FINITE_TD_ERROR
        old_w, old_z = w[cell], z[action, cell]
        w[cell] = np.float64(w[cell]) + critic_lr * delta  # Eq. 4, stored in the weights' dtype as in learn
        z[action, cell] = np.float64(z[action, cell]) + actor_lr * delta  # Eq. 7
        if not (math.isfinite(w[cell]) and math.isfinite(z[action, cell])):
            w[cell], z[action, cell] = old_w, old_z
            return NON_FINITE_WEIGHT
    return OK


@jit
def learn_with_traces(
    w: np.ndarray, z: np.ndarray, cells: np.ndarray, actions: np.ndarray, rewards: np.ndarray, next_obs: np.ndarray,
    final_obs: np.ndarray, use_final_obs: np.ndarray, terminated: np.ndarray, lost: np.ndarray, gamma: float,
    critic_lr: float, actor_lr: float, lost_penalty: float, table: np.ndarray, next_cells: np.ndarray,
    delta: np.ndarray, stats: np.ndarray,
    trace_cells: np.ndarray, trace_actions: np.ndarray, trace_head: np.ndarray, trace_powers: np.ndarray,
) -> int:  # fmt: skip
    """:func:`learn` with eligibility traces (``trace_decay`` lambda > 0); the first 18 arguments are :func:`learn`'s.

    :param trace_cells: each env's recent cells (see :func:`new_traces`), ``(n_envs, K)``, ``-1`` for none.
    :param trace_actions: the action taken at each of those visits, ``(n_envs, K)``.
    :param trace_head: the slot of each env's newest visit, ``(n_envs,)``.
    :param trace_powers: ``(gamma lambda)^a`` for the ages ``a = 0 .. K - 1``, ``(K,)``.
    :return: :data:`OK`, or why no weight was changed.
    """
    sums = _td_errors(
        w, cells, rewards, next_obs, final_obs, use_final_obs, terminated, gamma, table, next_cells, delta
    )  # fmt: skip
    if sums[0] != OK:
        return int(sums[0])
    code = _update_traces(
        w, z, cells, actions, lost, critic_lr, actor_lr, lost_penalty, delta,
        trace_cells, trace_actions, trace_head, trace_powers,
    )  # fmt: skip
    if code == OK:
        for i in range(cells.shape[0]):  # an episode that ended leaves no trace in the next
            if terminated[i] or use_final_obs[i]:
                trace_cells[i, :] = -1
        add_stats(stats, sums[1], sums[2], lost)
    return code


@jit(inline=True)
def add_stats(stats: np.ndarray, abs_delta: float, critic_now: float, lost: np.ndarray) -> None:
    """Add a good step's numbers to the running sums: env steps, sum |delta|, sum C(p_t), not-executed actions."""
    n_lost = 0
    for i in range(lost.shape[0]):
        n_lost += 1 if lost[i] else 0
    stats[STAT_STEPS] += lost.shape[0]
    stats[STAT_ABS_TD_ERROR] += abs_delta
    stats[STAT_CRITIC] += critic_now
    stats[STAT_LOST] += n_lost


@jit(inline=True)
def _td_errors(
    w: np.ndarray,
    cells: np.ndarray,
    rewards: np.ndarray,
    next_obs: np.ndarray,
    final_obs: np.ndarray,
    use_final_obs: np.ndarray,
    terminated: np.ndarray,
    gamma: float,
    table: np.ndarray,
    next_cells: np.ndarray,
    delta: np.ndarray,
) -> tuple[int, float, float]:
    """Steps 1 and 2: the winning cells of ``p_t+1`` and the TD errors, with the weights before any update.

    :return: ``(code, sum |delta|, sum C(p_t))``, code :data:`OK` or why the step must not go on.
    """
    n_envs = cells.shape[0]
    for i in range(n_envs):  # 1. Eq. 1: the winning cell of p_t+1
        next_cells[i] = nearest_cell(next_obs[i], table)
        if next_cells[i] < 0:
            return BAD_OBSERVATION, 0.0, 0.0
    abs_delta, critic_now = 0.0, 0.0
    for i in range(n_envs):  # 2. Eq. 2 and 3, all with the weights before this step's updates
        critic_next = 0.0
        if not terminated[i]:
            bootstrap_cell = next_cells[i]
            if use_final_obs[i]:  # truncated: the true final observation, not the reset one
                bootstrap_cell = nearest_cell(final_obs[i], table)
                if bootstrap_cell < 0:
                    return BAD_OBSERVATION, 0.0, 0.0
            critic_next = np.float64(w[bootstrap_cell])
        delta[i] = np.float64(rewards[i]) + gamma * critic_next - np.float64(w[cells[i]])
        if not math.isfinite(delta[i]):
            return NON_FINITE_TD_ERROR, 0.0, 0.0
        abs_delta += abs(delta[i])
        critic_now += np.float64(w[cells[i]])
    return OK, abs_delta, critic_now


@jit(inline=True)
def _update_cells(
    w: np.ndarray,
    z: np.ndarray,
    cells: np.ndarray,
    actions: np.ndarray,
    lost: np.ndarray,
    critic_lr: float,
    actor_lr: float,
    lost_penalty: float,
    delta: np.ndarray,
) -> int:
    """Steps 3 and 4 for TD(0): Eq. 4 and 7 at each env's cell, and the lost-landmark rule; all or nothing."""
    n_envs = cells.shape[0]
    old_w, old_z = np.empty(n_envs, w.dtype), np.empty(n_envs, z.dtype)
    finite = True
    for i in range(n_envs):  # 3. Eq. 4 and Eq. 7; 4. the lost-landmark rule
        cell, action = cells[i], actions[i]
        old_w[i], old_z[i] = w[cell], z[action, cell]
        # In float64 (np.float64, not float: numba keeps a float32 as float32), then stored in the weights' dtype,
        # as numpy's in-place updates of the dense equations do.
        w[cell] = np.float64(w[cell]) + critic_lr * delta[i]
        z[action, cell] = np.float64(z[action, cell]) + actor_lr * delta[i]
        if lost[i]:
            z[action, cell] = np.float64(z[action, cell]) - lost_penalty
        finite = finite and math.isfinite(w[cell]) and math.isfinite(z[action, cell])
    if not finite:  # put every weight back, last update first
        for i in range(n_envs - 1, -1, -1):
            w[cells[i]], z[actions[i], cells[i]] = old_w[i], old_z[i]
        return NON_FINITE_WEIGHT
    return OK


@jit(inline=True)
def _update_traces(
    w: np.ndarray, z: np.ndarray, cells: np.ndarray, actions: np.ndarray, lost: np.ndarray, critic_lr: float,
    actor_lr: float, lost_penalty: float, delta: np.ndarray,
    trace_cells: np.ndarray, trace_actions: np.ndarray, trace_head: np.ndarray, trace_powers: np.ndarray,
) -> int:  # fmt: skip
    """Steps 3 and 4 with eligibility traces (see :func:`new_traces`); all or nothing.

    Env after env: the replacing trace (the visit to ``cells[i]`` replaces any older one of that cell, with
    any action), then ``w_c += eta_c delta (gamma lambda)^a`` and ``z_jc += eta_a delta (gamma lambda)^a``
    for every visit ``(c, j)`` of age ``a`` in the env's list, and the lost-landmark rule at ``p_t``.
    """
    n_envs, n_slots = trace_cells.shape
    touched = np.empty(n_envs * n_slots + n_envs, np.int64)  # (i * n_slots + slot), to put back
    old_w, old_z = np.empty(touched.shape[0], w.dtype), np.empty(touched.shape[0], z.dtype)
    n_touched, finite = 0, True
    for i in range(n_envs):
        cell, head = cells[i], trace_head[i] + 1
        if head == n_slots:
            head = 0
        for slot in range(n_slots):  # replacing: the older visit of this cell leaves the list
            if trace_cells[i, slot] == cell:
                trace_cells[i, slot] = -1
        trace_cells[i, head], trace_actions[i, head], trace_head[i] = cell, actions[i], head
        for slot in range(n_slots):
            c = trace_cells[i, slot]
            if c < 0:
                continue
            age = head - slot
            if age < 0:
                age += n_slots
            j = trace_actions[i, slot]
            touched[n_touched], old_w[n_touched], old_z[n_touched] = c * z.shape[0] + j, w[c], z[j, c]
            n_touched += 1
            w[c] = np.float64(w[c]) + critic_lr * delta[i] * trace_powers[age]  # Eq. 4 with the trace
            z[j, c] = np.float64(z[j, c]) + actor_lr * delta[i] * trace_powers[age]  # Eq. 7 with the trace
            finite = finite and math.isfinite(w[c]) and math.isfinite(z[j, c])
        if lost[i]:
            j = actions[i]
            touched[n_touched], old_w[n_touched], old_z[n_touched] = cell * z.shape[0] + j, w[cell], z[j, cell]
            n_touched += 1
            z[j, cell] = np.float64(z[j, cell]) - lost_penalty
            finite = finite and math.isfinite(z[j, cell])
    if not finite:  # put every weight back, last update first (the traces' new visits stay: training stops)
        for k in range(n_touched - 1, -1, -1):
            c, j = touched[k] // z.shape[0], touched[k] % z.shape[0]
            w[c], z[j, c] = old_w[k], old_z[k]
        return NON_FINITE_WEIGHT
    return OK


#: Traces below this are dropped from the compiled step's lists of recent visits: ``(gamma lambda)^K < 1e-8``
#: for a visit ``K`` steps old, under float32's resolution (1.2e-7) of the weight an update of size 1 changes.
TRACE_CUTOFF = 1e-8
#: The longest list of recent visits a compiled step keeps per env.
MAX_TRACE_LENGTH = 10_000


def trace_length(decay: float, cutoff: float = TRACE_CUTOFF) -> int:
    """How many recent visits a trace list keeps: every age ``a`` with ``decay^a >= cutoff``; 0 for ``decay = 0``.

    :param decay: ``gamma * lambda``, in ``[0, 1]``.
    :param cutoff: the smallest trace kept.
    :raises ValueError: if ``decay`` is so close to 1 that more than :data:`MAX_TRACE_LENGTH` visits stay above it.
    """
    if not 0.0 <= decay <= 1.0:
        raise ValueError(f"gamma * trace_decay must be in [0, 1], got {decay!r}")
    if decay == 0.0:
        return 0
    length = math.inf if decay == 1.0 else math.floor(math.log(cutoff) / math.log(decay)) + 1
    if length > MAX_TRACE_LENGTH:
        raise ValueError(
            f"gamma * trace_decay = {decay!r} keeps a trace above {cutoff} for more than {MAX_TRACE_LENGTH} steps: "
            f"winner mode's trace lists need gamma * trace_decay <= {cutoff ** (1 / MAX_TRACE_LENGTH):.5f}"
        )
    return int(length)


def new_traces(n_envs: int, decay: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Empty eligibility traces for :func:`learn`: ``(trace_cells, trace_actions, trace_head, trace_powers)``.

    With a one-hot ``f`` the replacing trace of a cell last visited ``a`` steps ago (and not since) is
    ``(gamma lambda)^a``, and 0 for every other cell, so each env keeps a ring of its ``K`` most recent
    visits ``(cell, action)`` (:func:`trace_length`, ``-1`` marks an empty slot) instead of ``n_cells``
    traces. A revisit removes the older visit of the cell (replacing, with clearing of the other
    actions' traces: :func:`sb3_mac.foster_ac.equations.actor_trace`); a visit older than ``K`` steps falls
    out of the ring. ``decay = 0`` (lambda = 0) gives ``K = 0``; FosterAC then runs :func:`learn`, TD(0),
    which has no trace arguments at all.

    :param n_envs: the number of envs.
    :param decay: ``gamma * lambda``.
    """
    length = trace_length(decay)
    powers = np.empty(length)
    power = 1.0
    for age in range(length):  # by repeated multiplication, as the dense trace decays
        powers[age], power = power, power * decay
    cells = np.full((n_envs, length), -1, dtype=np.int64)
    return cells, np.zeros((n_envs, length), dtype=np.int64), np.full(n_envs, -1, dtype=np.int64), powers
