"""Table 1's step in population mode (Foster et al., 2000): every place cell fires, compiled by numba when installed.

Population mode is the paper's Eq. 1-7 with the whole Gaussian ``f`` (no winner-take-all): Eq. 2's critic and
Eq. 5's activations are sums over every cell, and Eq. 4 and 7 move every cell's weight, scaled by normalised LMS
(:func:`~sb3_mac.foster_ac.equations.normalised_lms`). Written with the dense numpy functions of
:mod:`sb3_mac.foster_ac.equations`, a step is some twenty array calls on ``n_cells`` numbers, each with its own
temporaries; here each half of the step is one loop over the cells, compiled with numba
(:func:`sb3_mac.jit.jit`; where numba does not import, the same Python functions run). Each step of
``FosterAC.learn()`` in population mode calls:

:func:`act`, before the env step -- Eq. 5 and 6 and the roulette wheel at ``p_t``:
    ``a_j = sum_k z_jk f_k``, ``P_j ∝ exp(beta a_j)``, and the first action whose cumulative probability passes the
    uniform number (:func:`~sb3_mac.foster_ac.equations.sample_action`'s rule).

:func:`learn`, after it -- for every env, all with the weights from before this step's updates:
    1. Eq. 1 at ``p_t+1`` (and at the true final observation of a truncated episode), for every cell, as the
       product of one Gaussian factor per axis (the cells sit on a regular grid);
    2. Eq. 2 and 3: ``delta = R + gamma C(p_t+1) - C(p_t)``, ``C(p_t+1) = 0`` at termination;
    3. Eq. 4 and 7 with normalised LMS, ``x = f(p_t) / sum_k f_k(p_t)^2``: ``w += eta_c sum_envs delta x`` and
       ``z_j += eta_a sum_envs g_j delta x``; with eligibility traces (``trace_decay`` lambda > 0), the replacing
       traces of :func:`~sb3_mac.foster_ac.equations.critic_trace` and
       :func:`~sb3_mac.foster_ac.equations.actor_trace` in place of ``x`` and ``g x`` (:func:`learn_with_traces`),
       cleared where an episode ended;
    4. the lost-landmark rule: ``z_j -= lost_penalty x`` where action ``j`` was not executed, env after env.

The operations are those of the dense functions, in the same order where the order is the equation's (each update
is summed over the envs first and then added, as the dense matrix products do); Eq. 1 is a product of per-axis
exponentials where the dense function takes the exponential of the sum, and the sums over the cells in Eq. 2, Eq. 5
and normalised LMS run in index order, where numpy's matrix products and ``einsum`` sum in an order of their own, so
the two agree to rounding, not bit for bit. ``tests/test_population_step.py`` holds them together (the dense step
as FosterAC ran it before, :mod:`sb3_mac.foster_ac.dense_step`), step by step and over whole runs.

Like :mod:`~sb3_mac.foster_ac.winner_step`, :func:`learn` leaves the weights as they were and returns a code other
than ``OK`` when an observation is refused (not finite, or outside the box), a TD error is not finite, or an update
would make a weight non-finite.
"""

from __future__ import annotations

import math

import numpy as np

from sb3_mac.foster_ac.winner_step import (
    BAD_OBSERVATION,
    NON_FINITE_TD_ERROR,
    NON_FINITE_WEIGHT,
    OK,
    add_stats,
    draw_action,
)
from sb3_mac.jit import jit
from sb3_mac.place_cells import LAST, STRIDE, nearest_cell

__all__ = ["act", "firing", "learn", "learn_with_traces"]


@jit(inline=True)
def _firing_row(p: np.ndarray, centres: np.ndarray, sigma: np.ndarray, table: np.ndarray, out: np.ndarray) -> None:
    """Eq. 1 at one observation into ``out``, ``(n_cells,)``: ``exp(-0.5 sum_d ((p_d - s_id) / sigma_d)^2)``, as the
    product over the axes of ``exp(-0.5 ((p_d - s_id) / sigma_d)^2)`` (the cells sit on a regular grid, so each
    axis has ``grid_d`` factors, and the product takes one multiplication per cell and axis in place of an exp).

    The centres along axis ``d`` are those of the cells ``k * stride_d`` (``table``'s ``STRIDE`` and ``LAST``
    rows); the cells are numbered with the first axis fastest, as :class:`~sb3_mac.place_cells.PlaceCellGeometry`
    numbers them.
    """
    obs_dim = centres.shape[1]
    longest = 0
    for d in range(obs_dim):
        longest = max(longest, int(table[LAST, d]) + 1)
    factors = np.empty((obs_dim, longest))
    for d in range(obs_dim):
        stride = int(table[STRIDE, d])
        for k in range(int(table[LAST, d]) + 1):
            scaled = (np.float64(p[d]) - centres[k * stride, d]) / sigma[d]
            factors[d, k] = math.exp(-0.5 * (scaled * scaled))
    index = np.zeros(obs_dim, np.int64)  # each axis's position of the current cell, the first axis fastest
    for i in range(out.shape[0]):
        value = factors[0, index[0]]
        for d in range(1, obs_dim):
            value *= factors[d, index[d]]
        out[i] = value
        for d in range(obs_dim):
            index[d] += 1
            if index[d] <= int(table[LAST, d]):
                break
            index[d] = 0


@jit
def firing(
    observations: np.ndarray, centres: np.ndarray, sigma: np.ndarray, table: np.ndarray, out: np.ndarray
) -> None:
    """Eq. 1, every cell's firing rate at each observation, into ``out``
    (:func:`~sb3_mac.place_cells.place_cell_firing`'s numbers, to rounding).

    :param observations: ``(n_envs, obs_dim)``, inside the box (the caller checks).
    :param centres: the centres ``s_i``, ``(n_cells, obs_dim)``.
    :param sigma: the width in observation units, ``(obs_dim,)``.
    :param table: the place-cell geometry, :attr:`sb3_mac.place_cells.PlaceCellGeometry.table`.
    :param out: ``(n_envs, n_cells)``.
    """
    for n in range(observations.shape[0]):
        _firing_row(observations[n], centres, sigma, table, out[n])


@jit
def act(z: np.ndarray, f: np.ndarray, beta: np.ndarray, uniforms: np.ndarray, actions: np.ndarray, stats) -> None:
    """Eq. 5, Eq. 6 and Table 1's roulette wheel at each env's firing rates.

    :param z: actor weights, ``(n_actions, n_cells)``.
    :param f: the firing rates at ``p_t``, ``(n_envs, n_cells)``.
    :param beta: the softmax inverse temperature, ``(1,)`` (a view of the policy's).
    :param uniforms: one number in ``[0, 1)`` per env.
    :param actions: out, the chosen action of each env, ``(n_envs,)`` int.
    :param stats: the running sums; the entropy of each ``P`` is added at ``STAT_ENTROPY``.
    """
    n_actions, n_cells = z.shape
    activations, numerators = np.empty(n_actions), np.empty(n_actions)
    for i in range(f.shape[0]):
        for j in range(n_actions):  # Eq. 5
            total = 0.0
            for k in range(n_cells):
                total += f[i, k] * np.float64(z[j, k])
            activations[j] = total
        actions[i] = draw_action(activations, beta, uniforms[i], numerators, stats)


@jit(inline=True)
def _critic(w: np.ndarray, f: np.ndarray) -> float:
    """Eq. 2 at one observation's firing rates: ``sum_k w_k f_k``."""
    total = 0.0
    for k in range(f.shape[0]):
        total += f[k] * np.float64(w[k])
    return total


@jit(inline=True)
def _td_errors(
    w: np.ndarray,
    f_now: np.ndarray,
    rewards: np.ndarray,
    next_obs: np.ndarray,
    final_obs: np.ndarray,
    use_final_obs: np.ndarray,
    terminated: np.ndarray,
    gamma: float,
    centres: np.ndarray,
    sigma: np.ndarray,
    table: np.ndarray,
    f_next: np.ndarray,
    x: np.ndarray,
    delta: np.ndarray,
) -> tuple[int, float, float]:
    """Steps 1 and 2, and the normalised LMS eligibility ``x`` of each env: nothing is updated yet.

    :return: ``(code, sum |delta|, sum C(p_t))``, code ``OK`` or why the step must not go on.
    """
    n_envs, n_cells = f_now.shape
    for i in range(n_envs):  # observations outside the box are refused, as the place-cell layer refuses them
        if nearest_cell(next_obs[i], table) < 0 or (use_final_obs[i] and nearest_cell(final_obs[i], table) < 0):
            return BAD_OBSERVATION, 0.0, 0.0
    abs_delta, critic_now = 0.0, 0.0
    final = np.empty(n_cells)
    for i in range(n_envs):
        _firing_row(next_obs[i], centres, sigma, table, f_next[i])  # 1. Eq. 1 at p_t+1
        now = _critic(w, f_now[i])  # 2. Eq. 2 and 3
        critic_next = 0.0
        if not terminated[i]:
            if use_final_obs[i]:  # truncated: the true final observation, not the reset one
                _firing_row(final_obs[i], centres, sigma, table, final)
                critic_next = _critic(w, final)
            else:
                critic_next = _critic(w, f_next[i])
        delta[i] = np.float64(rewards[i]) + gamma * critic_next - now
        if not math.isfinite(delta[i]):
            return NON_FINITE_TD_ERROR, 0.0, 0.0
        abs_delta += abs(delta[i])
        critic_now += now
        squares = 0.0  # normalised LMS: x = f / sum_k f_k^2 (0 where no cell fires)
        for k in range(n_cells):
            squares += f_now[i, k] * f_now[i, k]
        for k in range(n_cells):
            x[i, k] = f_now[i, k] / squares if squares > 0 else 0.0
    return OK, abs_delta, critic_now


@jit(inline=True)
def _lost_and_check(
    w: np.ndarray,
    z: np.ndarray,
    old_w: np.ndarray,
    old_z: np.ndarray,
    actions: np.ndarray,
    lost: np.ndarray,
    lost_penalty: float,
    x: np.ndarray,
) -> int:
    """Step 4, then all or nothing: the weights from before the step where one became non-finite."""
    n_actions, n_cells = z.shape
    for i in range(actions.shape[0]):  # env after env, so two envs with the same action both count
        if lost[i]:
            for k in range(n_cells):
                z[actions[i], k] = np.float64(z[actions[i], k]) - lost_penalty * x[i, k]
    for k in range(n_cells):
        finite = math.isfinite(w[k])
        for j in range(n_actions):
            finite = finite and math.isfinite(z[j, k])
        if not finite:
            w[:] = old_w
            z[:, :] = old_z
            return NON_FINITE_WEIGHT
    return OK


@jit
def learn(
    w: np.ndarray,
    z: np.ndarray,
    f_now: np.ndarray,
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
    centres: np.ndarray,
    sigma: np.ndarray,
    table: np.ndarray,
    f_next: np.ndarray,
    x: np.ndarray,
    delta: np.ndarray,
    stats: np.ndarray,
) -> int:
    """Eq. 1-4 and 7 and the lost-landmark rule, for every env, after the env step (see the module docstring).

    The paper's TD(0); :func:`learn_with_traces` is the same step with eligibility traces.

    :param w: critic weights, ``(n_cells,)``; updated in place.
    :param z: actor weights, ``(n_actions, n_cells)``; updated in place.
    :param f_now: the firing rates at ``p_t``, ``(n_envs, n_cells)``.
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
    :param lost_penalty: how much a not-executed action's weight is lowered (per unit of ``x``).
    :param centres: the centres ``s_i``, ``(n_cells, obs_dim)``.
    :param sigma: the width in observation units, ``(obs_dim,)``.
    :param table: the place-cell geometry, :attr:`sb3_mac.place_cells.PlaceCellGeometry.table` (the box check).
    :param f_next: out, the firing rates at ``p_t+1``, ``(n_envs, n_cells)``.
    :param x: out, the normalised LMS eligibility of ``f_now``, ``(n_envs, n_cells)``.
    :param delta: out, the TD errors.
    :param stats: the running sums (``STAT_*``).
    :return: ``OK``, or why nothing was changed.
    """
    sums = _td_errors(
        w, f_now, rewards, next_obs, final_obs, use_final_obs, terminated, gamma, centres, sigma, table, f_next, x,
        delta,
    )  # fmt: skip
    if sums[0] != OK:
        return int(sums[0])
    old_w, old_z = w.copy(), z.copy()
    n_actions, n_cells = z.shape
    for k in range(n_cells):  # 3. Eq. 4 and 7, each summed over the envs, then added
        critic_step = 0.0
        for i in range(actions.shape[0]):
            critic_step += (critic_lr * delta[i]) * x[i, k]
        w[k] = np.float64(w[k]) + critic_step
        for j in range(n_actions):
            actor_step, taken = 0.0, False
            for i in range(actions.shape[0]):
                if actions[i] == j:
                    actor_step += (actor_lr * delta[i]) * x[i, k]
                    taken = True
            if taken:
                z[j, k] = np.float64(z[j, k]) + actor_step
    code = _lost_and_check(w, z, old_w, old_z, actions, lost, lost_penalty, x)
    if code == OK:
        add_stats(stats, sums[1], sums[2], lost)
    return code


@jit
def learn_with_traces(
    w: np.ndarray, z: np.ndarray, f_now: np.ndarray, actions: np.ndarray, rewards: np.ndarray, next_obs: np.ndarray,
    final_obs: np.ndarray, use_final_obs: np.ndarray, terminated: np.ndarray, lost: np.ndarray, gamma: float,
    critic_lr: float, actor_lr: float, lost_penalty: float, centres: np.ndarray, sigma: np.ndarray,
    table: np.ndarray, f_next: np.ndarray, x: np.ndarray, delta: np.ndarray, stats: np.ndarray,
    decay: float, critic_e: np.ndarray, actor_e: np.ndarray,
) -> int:  # fmt: skip
    """:func:`learn` with eligibility traces (``trace_decay`` lambda > 0); the first 21 arguments are :func:`learn`'s.

    :param decay: ``gamma * lambda``.
    :param critic_e: the critic's traces, ``(n_envs, n_cells)``; updated in place, cleared where an episode ended.
    :param actor_e: the actor's traces, ``(n_envs, n_actions, n_cells)``; the same.
    :return: ``OK``, or why no weight was changed (the traces are updated by then).
    """
    sums = _td_errors(
        w, f_now, rewards, next_obs, final_obs, use_final_obs, terminated, gamma, centres, sigma, table, f_next, x,
        delta,
    )  # fmt: skip
    if sums[0] != OK:
        return int(sums[0])
    old_w, old_z = w.copy(), z.copy()
    n_envs = actions.shape[0]
    n_actions, n_cells = z.shape
    for i in range(n_envs):  # the replacing traces: e <- decay (1 - f) e + x, and the actor's with g x
        for k in range(n_cells):
            kept = decay * (1.0 - f_now[i, k])
            critic_e[i, k] = critic_e[i, k] * kept + x[i, k]
            for j in range(n_actions):
                actor_e[i, j, k] = actor_e[i, j, k] * kept
                if actions[i] == j:
                    actor_e[i, j, k] = actor_e[i, j, k] + x[i, k]
    for k in range(n_cells):  # 3. Eq. 4 and 7 with traces, each summed over the envs, then added
        critic_step = 0.0
        for i in range(n_envs):
            critic_step += (critic_lr * delta[i]) * critic_e[i, k]
        w[k] = np.float64(w[k]) + critic_step
        for j in range(n_actions):
            actor_step = 0.0
            for i in range(n_envs):
                actor_step += (actor_lr * delta[i]) * actor_e[i, j, k]
            z[j, k] = np.float64(z[j, k]) + actor_step
    for i in range(n_envs):  # an episode that ended leaves no trace in the next
        if terminated[i] or use_final_obs[i]:
            critic_e[i, :] = 0.0
            actor_e[i, :, :] = 0.0
    code = _lost_and_check(w, z, old_w, old_z, actions, lost, lost_penalty, x)
    if code == OK:
        add_stats(stats, sums[1], sums[2], lost)
    return code
