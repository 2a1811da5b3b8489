"""Population mode's step written with the dense reference equations of :mod:`sb3_mac.foster_ac.equations`, as
FosterAC ran it before :mod:`sb3_mac.foster_ac.population_step`: the reference that the compiled step is held to
(``tests/test_population_step.py``) and the baseline of its benchmark (``scripts/population_step_speed.py``).

:func:`act` and :func:`learn` have the signatures of :func:`sb3_mac.foster_ac.population_step.act` and
:func:`~sb3_mac.foster_ac.population_step.learn` (``learn`` with the last three arguments is
:func:`~sb3_mac.foster_ac.population_step.learn_with_traces`), so either can stand in for the other; FosterAC
never calls these.
"""

from __future__ import annotations

import numpy as np

from sb3_mac.foster_ac.equations import (
    action_probabilities,
    actor_activations,
    actor_trace,
    actor_update,
    critic,
    critic_trace,
    critic_update,
    lost_landmark_update,
    normalised_lms,
    place_cell_firing,
    sample_action,
    td_error,
    trace_update,
)
from sb3_mac.foster_ac.winner_step import (
    BAD_OBSERVATION,
    NON_FINITE_TD_ERROR,
    NON_FINITE_WEIGHT,
    OK,
    STAT_ABS_TD_ERROR,
    STAT_CRITIC,
    STAT_ENTROPY,
    STAT_LOST,
    STAT_STEPS,
)
from sb3_mac.place_cells import nearest_cell

__all__ = ["act", "learn"]


def act(
    z: np.ndarray, f: np.ndarray, beta: np.ndarray, uniforms: np.ndarray, actions: np.ndarray, stats: np.ndarray
) -> None:
    """Population mode's act by the dense equations: Eq. 5, Eq. 6 and the roulette wheel over the whole firing
    vector. The parameters are :func:`sb3_mac.foster_ac.population_step.act`'s."""
    probabilities = action_probabilities(actor_activations(z, f), float(beta[0]))
    stats[STAT_ENTROPY] -= np.sum(probabilities * np.log(np.maximum(probabilities, 1e-300)))
    actions[:] = sample_action(probabilities, uniforms)


def learn(
    w: np.ndarray, z: np.ndarray, f_now: np.ndarray, actions: np.ndarray, rewards: np.ndarray, next_obs: np.ndarray,
    final_obs: np.ndarray, use_final_obs: np.ndarray, terminated: np.ndarray, lost: np.ndarray, gamma: float,
    critic_lr: float, actor_lr: float, lost_penalty: float, centres: np.ndarray, sigma: np.ndarray,
    table: np.ndarray, f_next: np.ndarray, x: np.ndarray, delta: np.ndarray, stats: np.ndarray,
    decay: float | None = None, critic_e: np.ndarray | None = None, actor_e: np.ndarray | None = None,
) -> int:  # fmt: skip
    """Population mode's learn by the dense equations (as FosterAC ran them before the compiled step): Eq. 1 at
    ``p_t+1``, Eq. 2-4 and 7 with normalised LMS (with the dense traces when ``critic_e`` is given), the
    lost-landmark rule; all or nothing. The parameters are :func:`sb3_mac.foster_ac.population_step.learn`'s, and
    with the last three :func:`~sb3_mac.foster_ac.population_step.learn_with_traces`'.

    :return: ``OK``, or why no weight was changed.
    """
    for batch in (next_obs, final_obs[use_final_obs]):
        for p in batch:
            if nearest_cell(p, table) < 0:
                return BAD_OBSERVATION
    f_next[:] = place_cell_firing(np.asarray(next_obs, np.float64), centres, sigma)  # Eq. 1 at p_t+1
    critic_now, critic_next = critic(w, f_now), critic(w, f_next)  # Eq. 2, before the updates
    if use_final_obs.any():  # bootstrap from the true final observation, not the reset one
        final = place_cell_firing(np.asarray(final_obs[use_final_obs], np.float64), centres, sigma)
        critic_next[use_final_obs] = critic(w, final)
    delta[:] = td_error(rewards, gamma, critic_next, critic_now, terminated)  # Eq. 3
    if not np.all(np.isfinite(delta)):
        return NON_FINITE_TD_ERROR
    before = w.copy(), z.copy()
    x[:] = normalised_lms(f_now)
    g = np.eye(len(z))[actions]
    if critic_e is not None:
        trace_update(w, critic_lr, delta, critic_trace(critic_e, decay, f_now, x))  # Eq. 4 with traces
        trace_update(z, actor_lr, delta, actor_trace(actor_e, decay, f_now, x, g))  # Eq. 7 with traces
        ended = terminated | use_final_obs
        critic_e[ended], actor_e[ended] = 0.0, 0.0
    else:
        critic_update(w, critic_lr, delta, x)  # Eq. 4
        actor_update(z, actor_lr, delta, x, g)  # Eq. 7
    lost_landmark_update(z, lost_penalty, x[lost], actions[lost])
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(z))):
        w[:], z[:] = before
        return NON_FINITE_WEIGHT
    stats[[STAT_STEPS, STAT_ABS_TD_ERROR, STAT_CRITIC, STAT_LOST]] += (
        len(delta), np.abs(delta).sum(), critic_now.sum(), lost.sum(),
    )  # fmt: skip
    return OK
