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

Table 1 keeps only the most active place cell ("winner", :func:`winner_take_all`): ``f``
is then a one-hot row.

Two options beyond the paper, each the paper's rule at its default:

- **Normalised LMS** (:func:`normalised_lms`): population mode uses ``f / sum_i f_i^2`` in place of
  ``f`` in Eq. 4 and 7 and the lost-landmark rule, which divides each env's step sizes by its
  total activation. A one-hot ``f`` is unchanged by it.
- **Eligibility traces** (:func:`critic_trace`, :func:`actor_trace`, :func:`trace_update`): actor-critic
  with traces (Sutton & Barto, 2nd ed., section 13.5), with ``trace_decay`` (lambda) = 0 the paper's TD(0).

These functions are the reference, dense and plain, with no speed tricks. FosterAC runs
them compiled: in winner mode for a one-hot ``f``, written out per env in
:mod:`sb3_mac.foster_ac.winner_step` (held against these functions bit for bit), and in
population mode as one loop over the cells in :mod:`sb3_mac.foster_ac.population_step`
(held against them, as :mod:`sb3_mac.foster_ac.dense_step` writes them, to rounding: its sums
over the cells run in index order, numpy's matrix products in an order of their own).
"""

from __future__ import annotations

import numpy as np

from sb3_mac.place_cells import place_cell_firing  # noqa: F401 (Eq. 1, re-exported: it belongs to the place cells)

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


def actor_activations(z: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Eq. 5: the actor units' activations, ``a_j(p) = sum_i z_ji f_i(p)``.

    :param z: actor weights, ``(n_actions, n_cells)``.
    :param f: firing rates, ``(n_envs, n_cells)``.
    :return: ``a``, ``(n_envs, n_actions)``.
    """
    return f @ z.T


def action_probabilities(a: np.ndarray, beta: float = PAPER_BETA) -> np.ndarray:
    """Eq. 6: the softmax, ``P_j = exp(beta a_j) / sum_k exp(beta a_k)``, with the paper's ``beta = 2``.

    Computed stably (the row maximum is subtracted first, which leaves ``P`` unchanged).

    :param a: actor activations, ``(n_envs, n_actions)``.
    :param beta: the inverse temperature.
    :return: ``P``, ``(n_envs, n_actions)``, rows summing to 1.
    """
    e = np.exp((a - a.max(axis=1, keepdims=True)) * beta)
    return e / e.sum(axis=1, keepdims=True)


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


def lost_landmark_update(z: np.ndarray, penalty: float, f: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The paper's lost-landmark rule: an action that would lose the landmark is not executed, and its
    weights are lowered, ``z_ji <- z_ji - penalty f_i(p_t)`` (the paper's ``penalty`` is 0.1). In place.

    :param z: actor weights, ``(n_actions, n_cells)``; modified in place and returned.
    :param penalty: how much the weight is lowered.
    :param f: firing rates at ``p_t`` of the envs whose action was not executed, ``(n_lost, n_cells)``.
    :param actions: those envs' actions, ``(n_lost,)`` int.
    :return: ``z``.
    """
    np.subtract.at(z, actions, penalty * f)  # env after env, so two envs with the same action both count
    return z


def sample_action(probabilities: np.ndarray, uniform: np.ndarray) -> np.ndarray:
    """Table 1's roulette wheel: the first action whose cumulative probability passes a uniform number.

    If rounding leaves the total just below the number, the last action is taken.

    :param probabilities: ``P`` from Eq. 6, ``(n_envs, n_actions)``.
    :param uniform: one number in ``[0, 1)`` per env, ``(n_envs,)``.
    :return: action indices, ``(n_envs,)``.
    """
    cumulative = np.cumsum(probabilities, axis=1)
    # The sums only grow: those that do not pass the number are the actions before the first that does.
    return np.sum(cumulative[:, :-1] <= uniform[:, None], axis=1)


def normalised_lms(f: np.ndarray) -> np.ndarray:
    """Normalised LMS: each env's firing rates divided by their total activation, ``f_i / sum_k f_k^2``.

    Used in place of ``f`` in Eq. 4 and 7 (and the lost-landmark rule), it divides each env's
    step sizes by ``sum_k f_k(p)^2``, so that one update moves ``C(p)`` by exactly ``eta_c delta``
    and ``a_j(p)`` by ``eta_a delta``, however many cells a state activates. Without it the change is
    ``eta delta sum_k f_k^2``, which grows with the number of cells under the Gaussian (with the width
    in observation units fixed, with the grid), and beyond 2 makes TD learning diverge. A one-hot ``f``
    (winner mode) is returned unchanged. Rows whose activation is exactly 0 give 0 (no update).

    :param f: firing rates, ``(n_envs, n_cells)``.
    :return: ``(n_envs, n_cells)``.
    """
    total = np.einsum("ni,ni->n", f, f)[:, None]
    return np.divide(f, total, out=np.zeros_like(f, dtype=np.float64), where=total > 0)


def critic_trace(e: np.ndarray, decay: float, f: np.ndarray, eligibility: np.ndarray) -> np.ndarray:
    """The critic's replacing eligibility trace, ``e_i <- decay (1 - f_i) e_i + x_i``. Updates ``e`` in place.

    ``decay`` is ``gamma * lambda``. ``x`` is what Eq. 4 multiplies by ``eta_c delta``: ``f``, or its
    :func:`normalised_lms`. For a one-hot ``f`` (winner mode) this is the replacing trace of Sutton &
    Barto (2nd ed., section 12.3, and Singh & Sutton, 1996): the current cell's trace is set to 1, every
    other cell's decays by ``gamma * lambda``. For graded ``f`` in ``[0, 1]`` the current state's
    cells are replaced in proportion to their firing, so a trace never exceeds the largest ``x``.

    :param e: one trace per env, ``(n_envs, n_cells)``; modified in place and returned.
    :param decay: ``gamma * lambda``.
    :param f: firing rates at ``p_t``, ``(n_envs, n_cells)``.
    :param eligibility: ``x``, ``(n_envs, n_cells)``.
    :return: ``e``.
    """
    e *= decay * (1.0 - f)
    e += eligibility
    return e


def actor_trace(e: np.ndarray, decay: float, f: np.ndarray, eligibility: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The actor's replacing trace, ``e_ji <- decay (1 - f_i) e_ji + g_j(t) x_i``. Updates ``e`` in place.

    Eq. 7's eligibility ``g_j(t) f_i(p_t)`` (the paper's actor rule, where Sutton & Barto's
    section 13.5 has the policy gradient), accumulated as in :func:`critic_trace`. With a one-hot
    ``f``, visiting cell ``i`` clears the traces of every action at ``i`` and sets the chosen
    action's to 1 (replacing traces with clearing, Singh & Sutton, 1996).

    :param e: one trace per env, ``(n_envs, n_actions, n_cells)``; modified in place and returned.
    :param decay: ``gamma * lambda``.
    :param f: firing rates at ``p_t``, ``(n_envs, n_cells)``.
    :param eligibility: ``x``: ``f`` or its :func:`normalised_lms`, ``(n_envs, n_cells)``.
    :param g: one-hot of the chosen actions, ``(n_envs, n_actions)``.
    :return: ``e``.
    """
    e *= decay * (1.0 - f)[:, None, :]
    e += g[:, :, None] * eligibility[:, None, :]
    return e


def trace_update(weights: np.ndarray, learning_rate: float, delta: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Eq. 4 or Eq. 7 with traces: ``weights += eta sum_envs delta e``. Updates ``weights`` in place.

    With ``lambda = 0`` the traces are Eq. 4's ``f`` and Eq. 7's ``g f``, and this is those updates.

    :param weights: ``w``, ``(n_cells,)``, or ``z``, ``(n_actions, n_cells)``; modified in place and returned.
    :param learning_rate: ``eta_c`` or ``eta_a``.
    :param delta: TD errors, ``(n_envs,)``.
    :param e: the matching traces, ``(n_envs, n_cells)`` or ``(n_envs, n_actions, n_cells)``.
    :return: ``weights``.
    """
    weights += np.tensordot(learning_rate * delta, e, axes=1)
    return weights
