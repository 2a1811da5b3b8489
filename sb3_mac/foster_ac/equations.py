"""The learning rule of Muse & Wermter (2009), Eq. 1-7, as small pure functions.

Each function is one equation of the paper's "Training of the Control Networks"
section (after Foster, Morris & Dayan, 2000), so the code can be held against the
paper line by line. All of them work on numpy arrays and are batched over a leading
``n_envs`` axis where the paper has one agent:

=========  ==========================================  ==============================================
Eq.        paper                                        here
=========  ==========================================  ==============================================
1          f_i(p) = exp(-||p - s_i||^2 / 2 sigma^2)     :func:`sb3_mac.place_cells.place_cell_firing`
2          C(p) = sum_i w_i f_i(p)                      :func:`critic`
3          delta_t = R_t + gamma C(p_t+1) - C(p_t)      :func:`td_error`
4          Delta w_i ∝ delta f_i(p_t)                   :func:`critic_update`
5          a_j(p) = sum_i z_ji f_i(p)                   :func:`actor_activations`
6          P_j = exp(2 a_j) / sum_k exp(2 a_k)          :func:`action_probabilities`
7          Delta z_ji ∝ delta f_i(p_t) g_j(t)           :func:`actor_update`
=========  ==========================================  ==============================================

Shapes: ``p`` is ``(n_envs, obs_dim)``, the place-cell centres ``s`` are
``(n_cells, obs_dim)``, firing rates ``f`` are ``(n_envs, n_cells)``, the critic
weights ``w`` are ``(n_cells,)`` and the actor weights ``z`` are
``(n_actions, n_cells)``.

Table 1 keeps only the most active place cell ("winner"): ``f`` is then a one-hot
of the winning cell's index. Eq. 2, 4, 5 and 7 each have a ``*_winner`` form that
takes those indices instead of the one-hot rows; it computes exactly the same
thing without touching the other ``n_cells - 1`` zeros of each row. FosterAC's winner
mode runs all of them, fused into one numba-compiled step, in
:mod:`sb3_mac.foster_ac.winner_step` (tested against these functions).
"""

from __future__ import annotations

import functools

import numpy as np

from sb3_mac.place_cells import place_cell_firing  # Eq. 1 belongs to the place-cell layer

#: The paper's softmax inverse temperature: exp(2 a_j) in Eq. 6.
PAPER_BETA = 2.0


def winner_take_all(f: np.ndarray) -> np.ndarray:
    """Table 1, "find the State Space unit with the highest activation": a one-hot of ``argmax_i f_i``.

    :param f: firing rates, ``(n_envs, n_cells)``.
    :return: ``(n_envs, n_cells)``, 1 at each row's most active cell, 0 elsewhere.
    """
    one_hot = np.zeros_like(f)
    one_hot[np.arange(f.shape[0]), np.argmax(f, axis=1)] = 1.0
    return one_hot


def critic(w: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Eq. 2: the critic's firing rate, ``C(p) = sum_i w_i f_i(p)``.

    :param w: critic weights, ``(n_cells,)``.
    :param f: firing rates, ``(n_envs, n_cells)``.
    :return: ``C(p)``, ``(n_envs,)``.
    """
    return f @ w


def critic_winner(w: np.ndarray, winners: np.ndarray) -> np.ndarray:
    """Eq. 2 for one-hot firing: ``C(p) = w_k`` where ``k`` is the winning cell.

    :param w: critic weights, ``(n_cells,)``.
    :param winners: the winning cell of each env, ``(n_envs,)`` int.
    :return: ``C(p)``, ``(n_envs,)``, float64 (as the dense form gives with float64 firing rates).
    """
    return w[winners].astype(np.float64)


def td_error(
    reward: np.ndarray, gamma: float, critic_next: np.ndarray, critic_now: np.ndarray, terminated: np.ndarray
) -> np.ndarray:
    """Eq. 3: the TD error, ``delta_t = R_t + gamma C(p_t+1) - C(p_t)``.

    ``C(p_t+1)`` is taken as 0 where the episode terminated at the goal ("no more
    moves are made"). A truncated episode did not terminate: the caller passes the
    critic of the true final observation and ``terminated=False``.

    :param reward: ``R_t``, ``(n_envs,)``.
    :param gamma: the discount factor.
    :param critic_next: ``C(p_t+1)``, ``(n_envs,)``.
    :param critic_now: ``C(p_t)``, ``(n_envs,)``.
    :param terminated: whether ``p_t+1`` is terminal, ``(n_envs,)`` bool.
    :return: ``delta``, ``(n_envs,)``.
    """
    return reward + gamma * np.where(terminated, 0.0, critic_next) - critic_now


def critic_update(w: np.ndarray, learning_rate: float, delta: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Eq. 4: ``w_i <- w_i + eta_c delta f_i(p_t)``, summed over the batch. Updates ``w`` in place.

    :param w: critic weights, ``(n_cells,)``; modified in place and returned.
    :param learning_rate: ``eta_c``, the proportionality constant of Eq. 4.
    :param delta: TD errors, ``(n_envs,)``.
    :param f: firing rates at ``p_t``, ``(n_envs, n_cells)``.
    :return: ``w``.
    """
    w += (learning_rate * delta) @ f
    return w


def critic_update_winner(w: np.ndarray, learning_rate: float, delta: np.ndarray, winners: np.ndarray) -> np.ndarray:
    """Eq. 4 for one-hot firing: ``w_k <- w_k + eta_c delta``, summed over envs that share a cell. In place.

    :param w: critic weights, ``(n_cells,)``; modified in place and returned.
    :param learning_rate: ``eta_c``.
    :param delta: TD errors, ``(n_envs,)``.
    :param winners: the winning cell at ``p_t`` of each env, ``(n_envs,)`` int.
    :return: ``w``.
    """
    np.add.at(w, winners, learning_rate * delta)
    return w


def actor_activations(z: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Eq. 5: the actor units' activations, ``a_j(p) = sum_i z_ji f_i(p)``.

    :param z: actor weights, ``(n_actions, n_cells)``.
    :param f: firing rates, ``(n_envs, n_cells)``.
    :return: ``a``, ``(n_envs, n_actions)``.
    """
    return f @ z.T


def actor_activations_winner(z: np.ndarray, winners: np.ndarray) -> np.ndarray:
    """Eq. 5 for one-hot firing: ``a_j(p) = z_jk`` where ``k`` is the winning cell.

    :param z: actor weights, ``(n_actions, n_cells)``.
    :param winners: the winning cell of each env, ``(n_envs,)`` int.
    :return: ``a``, ``(n_envs, n_actions)``, float64.
    """
    return z.T[winners].astype(np.float64)


def action_probabilities(a: np.ndarray, beta: float = PAPER_BETA) -> np.ndarray:
    """Eq. 6: the softmax, ``P_j = exp(beta a_j) / sum_k exp(beta a_k)``, with the paper's ``beta = 2``.

    Computed stably (the row maximum is subtracted first, which leaves ``P`` unchanged).

    :param a: actor activations, ``(n_envs, n_actions)``.
    :param beta: the inverse temperature.
    :return: ``P``, ``(n_envs, n_actions)``, rows summing to 1.
    """
    # np.<ufunc>.reduce rather than the .max()/.sum() methods: the same result with less
    # Python overhead, which matters at one call per environment step.
    e = np.subtract(a, np.maximum.reduce(a, axis=1, keepdims=True), dtype=np.float64)
    np.multiply(e, beta, out=e)
    np.exp(e, out=e)
    return np.divide(e, np.add.reduce(e, axis=1, keepdims=True), out=e)


def actor_update(z: np.ndarray, learning_rate: float, delta: np.ndarray, f: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Eq. 7: ``z_ji <- z_ji + eta_a delta f_i(p_t) g_j(t)``, summed over the batch. Updates ``z`` in place.

    ``g_j(t)`` is 1 for the action taken and 0 for the others, so only the chosen
    action's weights change.

    :param z: actor weights, ``(n_actions, n_cells)``; modified in place and returned.
    :param learning_rate: ``eta_a``, the proportionality constant of Eq. 7.
    :param delta: TD errors, ``(n_envs,)``.
    :param f: firing rates at ``p_t``, ``(n_envs, n_cells)``.
    :param g: one-hot of the chosen actions, ``(n_envs, n_actions)``.
    :return: ``z``.
    """
    z += (g * (learning_rate * delta)[:, None]).T @ f
    return z


def actor_update_winner(
    z: np.ndarray, learning_rate: float, delta: np.ndarray, winners: np.ndarray, actions: np.ndarray
) -> np.ndarray:
    """Eq. 7 for one-hot firing and one-hot ``g``: ``z_jk <- z_jk + eta_a delta`` for the chosen ``j``. In place.

    :param z: actor weights, ``(n_actions, n_cells)``; modified in place and returned.
    :param learning_rate: ``eta_a``.
    :param delta: TD errors, ``(n_envs,)``.
    :param winners: the winning cell at ``p_t`` of each env, ``(n_envs,)`` int.
    :param actions: the chosen action ``j`` of each env, ``(n_envs,)`` int.
    :return: ``z``.
    """
    np.add.at(z, (actions, winners), learning_rate * delta)
    return z


def sample_action(probabilities: np.ndarray, uniform: np.ndarray) -> np.ndarray:
    """Table 1's roulette wheel: the first action whose cumulative probability passes a uniform number.

    :param probabilities: ``P`` from Eq. 6, ``(n_envs, n_actions)``.
    :param uniform: one number in ``[0, 1)`` per env, ``(n_envs,)``.
    :return: action indices, ``(n_envs,)``.
    """
    # The number of cumulative sums at or below the uniform number, over all actions but the
    # last, is the index of the first action whose cumulative sum passes it (and never more
    # than the last action, even when rounding leaves the total just below 1). The cumulative
    # sums are one small matmul with an upper-triangular matrix of ones (faster than cumsum here).
    cumulative = probabilities @ _partial_sums(probabilities.shape[1])
    return np.add.reduce(cumulative <= uniform[:, None], axis=1, dtype=np.intp)


@functools.cache
def _partial_sums(n_actions: int) -> np.ndarray:
    """``(n_actions, n_actions - 1)``: column ``j`` sums actions ``0..j``."""
    matrix = np.triu(np.ones((n_actions, n_actions - 1)))
    matrix.flags.writeable = False
    return matrix
