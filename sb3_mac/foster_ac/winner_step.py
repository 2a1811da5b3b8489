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

__all__ = ["act", "learn"]

#: Return codes of :func:`learn`.
OK, BAD_OBSERVATION, NON_FINITE_TD_ERROR, NON_FINITE_WEIGHT = 0, 1, 2, 3
#: Indices into the ``stats`` array that :func:`act` and :func:`learn` add to: env steps, |delta|,
#: C(p_t), the entropy of each action's distribution, and not-executed actions.
STAT_STEPS, STAT_ABS_TD_ERROR, STAT_CRITIC, STAT_ENTROPY, STAT_LOST = range(5)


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
    numerators = np.empty(n_actions)
    for i in range(cells.shape[0]):
        cell = cells[i]
        highest = np.float64(z[0, cell])
        for j in range(1, n_actions):
            highest = max(highest, np.float64(z[j, cell]))
        total = 0.0
        for j in range(n_actions):
            numerators[j] = math.exp((np.float64(z[j, cell]) - highest) * beta[0])  # Eq. 6, numerator (stably shifted)
            total += numerators[j]
        action, cumulative = n_actions - 1, 0.0
        for j in range(n_actions):
            probability = numerators[j] / total  # Eq. 6
            stats[STAT_ENTROPY] -= probability * math.log(max(probability, 1e-300))
            cumulative += probability
            if j < action and cumulative > uniforms[i]:  # the roulette wheel: the first to pass the number
                action = j
        actions[i] = action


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
    n_envs = cells.shape[0]
    for i in range(n_envs):  # 1. Eq. 1: the winning cell of p_t+1
        next_cells[i] = nearest_cell(next_obs[i], table)
        if next_cells[i] < 0:
            return BAD_OBSERVATION
    abs_delta, critic_now = 0.0, 0.0
    for i in range(n_envs):  # 2. Eq. 2 and 3, all with the weights before this step's updates
        critic_next = 0.0
        if not terminated[i]:
            bootstrap_cell = next_cells[i]
            if use_final_obs[i]:  # truncated: the true final observation, not the reset one
                bootstrap_cell = nearest_cell(final_obs[i], table)
                if bootstrap_cell < 0:
                    return BAD_OBSERVATION
            critic_next = np.float64(w[bootstrap_cell])
        delta[i] = np.float64(rewards[i]) + gamma * critic_next - np.float64(w[cells[i]])
        if not math.isfinite(delta[i]):
            return NON_FINITE_TD_ERROR
        abs_delta += abs(delta[i])
        critic_now += np.float64(w[cells[i]])
    old_w, old_z = np.empty(n_envs, w.dtype), np.empty(n_envs, z.dtype)
    finite, n_lost = True, 0
    for i in range(n_envs):  # 3. Eq. 4 and Eq. 7; 4. the lost-landmark rule
        cell, action = cells[i], actions[i]
        old_w[i], old_z[i] = w[cell], z[action, cell]
        # In float64 (np.float64, not float: numba keeps a float32 as float32), then stored in the weights' dtype,
        # as numpy's in-place updates of the dense equations do.
        w[cell] = np.float64(w[cell]) + critic_lr * delta[i]
        z[action, cell] = np.float64(z[action, cell]) + actor_lr * delta[i]
        if lost[i]:
            z[action, cell] = np.float64(z[action, cell]) - lost_penalty
            n_lost += 1
        finite = finite and math.isfinite(w[cell]) and math.isfinite(z[action, cell])
    if not finite:  # put every weight back, last update first
        for i in range(n_envs - 1, -1, -1):
            w[cells[i]], z[actions[i], cells[i]] = old_w[i], old_z[i]
        return NON_FINITE_WEIGHT
    stats[STAT_STEPS] += n_envs
    stats[STAT_ABS_TD_ERROR] += abs_delta
    stats[STAT_CRITIC] += critic_now
    stats[STAT_LOST] += n_lost
    return OK
