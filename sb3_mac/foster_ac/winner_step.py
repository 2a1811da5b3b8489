"""Table 1's whole step in winner mode, compiled with numba: one call per environment step.

FosterAC's online update is a few dozen operations on arrays of ``n_envs`` numbers. In
numpy each is a separate call with a microsecond of overhead, so the learner would cost
more than stepping the paper's simulators. Here the same arithmetic is one compiled
loop. It is the winner-mode special case of the functions in :mod:`sb3_mac.foster_ac.equations`
(``tests/test_winner_step.py`` checks it against them), written out so that
each line can still be held against the paper:

1. Eq. 1, winner-take-all: the winning cell of ``p_t+1`` (the nearest centre per axis,
   as :meth:`sb3_mac.place_cells.PlaceCells.winner`).
2. Eq. 2 and 3: ``delta = R + gamma C(p_t+1) - C(p_t)`` with ``C(p) = w_k``; ``C(p_t+1) = 0``
   at termination, and the true final observation's cell after a truncation.
3. Eq. 4 and 7: ``w_k += eta_c delta`` and ``z_jk += eta_a delta`` for the chosen ``j``,
   summed over envs (all TD errors use the weights from before this step's updates).
4. The lost-landmark rule: ``z_jk -= lost_penalty`` where the action was not executed.
5. Eq. 5 and 6 and the roulette wheel, for the *next* step: ``a_j = z_jk'`` at the new
   cell with the updated weights, ``P_j ∝ exp(beta a_j)``, and the first action whose
   cumulative probability passes the uniform number, exactly as the next iteration of
   Table 1 would compute them.

``numba`` is a dependency of sb3-mac; if it cannot be imported, :data:`AVAILABLE` is
False and FosterAC runs the same step with the numpy functions.
"""

from __future__ import annotations

import math

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - exercised only where numba is missing
    njit = None

#: Whether the compiled step can be used.
AVAILABLE = njit is not None

#: Return codes of :func:`winner_step`.
OK, NON_FINITE_OBSERVATION, NON_FINITE_TD_ERROR = 0, 1, 2
#: Indices into the ``stats`` array that :func:`winner_step` accumulates.
STAT_STEPS, STAT_ABS_TD_ERROR, STAT_CRITIC, STAT_ENTROPY, STAT_LOST = range(5)


def cell_geometry(place_cells) -> np.ndarray:
    """The place-cell grid as :func:`winner_step` reads it: rows ``1 / spacing``, offset, last index, stride.

    :param place_cells: a :class:`sb3_mac.place_cells.PlaceCells`.
    :return: ``(4, obs_dim)`` float64.
    """
    return np.stack(
        [place_cells._inv_spacing, place_cells._offset, place_cells._max_index, place_cells._strides]
    ).astype(np.float64)


def _winner_cell(p, geometry):  # pragma: no cover - compiled
    """Eq. 1 + winner-take-all for one observation: ceil(x / spacing - 0.5) per axis (ties go down), clamped.

    The same arithmetic as :meth:`sb3_mac.place_cells.PlaceCells.winner`; -1 if ``p`` is not finite.
    """
    index = 0.0
    for d in range(p.shape[0]):
        x = p[d]
        if not math.isfinite(x):
            return -1
        nearest = np.ceil(x * geometry[0, d] - geometry[1, d])
        nearest = min(max(nearest, 0.0), geometry[2, d])
        index += nearest * geometry[3, d]
    return int(index)


def _choose_action(z, cell, beta, uniform):  # pragma: no cover - compiled
    """Eq. 5, Eq. 6 and Table 1's roulette wheel at one cell; returns (action, entropy of P)."""
    n_actions = z.shape[0]
    highest = z[0, cell]
    for j in range(1, n_actions):
        highest = max(highest, z[j, cell])
    numerators = np.empty(n_actions)
    total = 0.0
    for j in range(n_actions):
        numerators[j] = math.exp(beta * (z[j, cell] - highest))  # Eq. 6, numerator (stably shifted)
        total += numerators[j]
    action, cumulative, entropy, chosen = n_actions - 1, 0.0, 0.0, False
    for j in range(n_actions):
        probability = numerators[j] / total
        entropy -= probability * math.log(max(probability, 1e-300))
        cumulative += probability
        if not chosen and j < n_actions - 1 and cumulative > uniform:
            action, chosen = j, True
    return action, entropy


def _winner_step(
    w,
    z,
    cells,
    actions,
    rewards,
    next_obs,
    final_obs,
    use_final_obs,
    terminated,
    lost,
    gamma,
    critic_lr,
    actor_lr,
    lost_penalty,
    beta,
    uniforms,
    geometry,
    entropy,
    next_cells,
    next_actions,
    next_entropy,
    delta,
    stats,
):  # pragma: no cover - compiled
    """One step of Table 1 for every env (see the module docstring).

    Inputs, per env: the winning cell ``cells`` and action ``actions`` at ``p_t``, ``rewards``,
    ``next_obs`` (``p_t+1``), ``final_obs`` with ``use_final_obs`` (the true final observation
    of a truncated episode), ``terminated``, ``lost`` (the action was not executed) and
    ``uniforms`` (the next roulette wheel's numbers); the scalars of Eq. 3-7; the cell
    ``geometry`` (:func:`cell_geometry`); and ``entropy``, the entropy of the distribution
    each of this step's actions was drawn from. Outputs: ``next_cells``, ``next_actions``
    and ``next_entropy`` (for ``p_t+1``), ``delta`` and the running ``stats`` sums. ``w`` and ``z`` are updated in
    place, unless an observation or a TD error is not finite: then the return code says
    which, and the weights are unchanged.
    """
    n_envs = cells.shape[0]
    for i in range(n_envs):  # 1. Eq. 1: the winning cell of p_t+1
        next_cells[i] = _winner_cell(next_obs[i], geometry)
        if next_cells[i] < 0:
            return NON_FINITE_OBSERVATION
    for i in range(n_envs):  # 2. Eq. 2 and 3, all with the weights before this step's updates
        critic_next = 0.0
        if not terminated[i]:
            bootstrap_cell = next_cells[i]
            if use_final_obs[i]:  # truncated: the true final observation, not the reset one
                bootstrap_cell = _winner_cell(final_obs[i], geometry)
                if bootstrap_cell < 0:
                    return NON_FINITE_OBSERVATION
            critic_next = w[bootstrap_cell]
        critic_now = w[cells[i]]
        delta[i] = rewards[i] + gamma * critic_next - critic_now
        if not math.isfinite(delta[i]):
            return NON_FINITE_TD_ERROR
        stats[STAT_ABS_TD_ERROR] += abs(delta[i])
        stats[STAT_CRITIC] += critic_now
        stats[STAT_ENTROPY] += entropy[i]
    for i in range(n_envs):  # 3. Eq. 4 and Eq. 7; 4. the lost-landmark rule
        w[cells[i]] += critic_lr * delta[i]
        z[actions[i], cells[i]] += actor_lr * delta[i]
        if lost[i]:
            z[actions[i], cells[i]] -= lost_penalty
            stats[STAT_LOST] += 1.0
    for i in range(n_envs):  # 5. Eq. 5, 6 and the roulette wheel for the next step
        next_actions[i], next_entropy[i] = _choose_action(z, next_cells[i], beta, uniforms[i])
    stats[STAT_STEPS] += n_envs
    return OK


if AVAILABLE:
    _winner_cell = njit(cache=True, nogil=True)(_winner_cell)
    _choose_action = njit(cache=True, nogil=True)(_choose_action)
    winner_step = njit(cache=True, nogil=True)(_winner_step)
else:  # pragma: no cover
    winner_step = None


def first_actions(z: np.ndarray, cells: np.ndarray, beta: float, uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The actions of the first step of a ``learn()`` (before any :func:`winner_step`), with the
    same compiled rule, and the entropies of the distributions they were drawn from."""
    chosen = [_choose_action(z, cell, beta, u) for cell, u in zip(cells, uniforms)]
    return np.array([c[0] for c in chosen], dtype=np.int64), np.array([c[1] for c in chosen], dtype=np.float64)
