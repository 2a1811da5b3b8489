"""Eq. 1-7 of Muse & Wermter (2009) and Table 1's roulette wheel, each against numbers worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sb3_mac.foster_ac.equations import (
    PAPER_BETA,
    action_probabilities,
    actor_activations,
    actor_update,
    critic,
    critic_update,
    lost_landmark_update,
    place_cell_firing,
    sample_action,
    td_error,
    winner_take_all,
)

# ------------------------------------------------------------------ Eq. 1


def test_place_cell_firing_scalar_sigma():
    # ||p - s||^2 for p = (0, 0): 0, 1, 2, 4 -> exp(-d^2 / 2) with sigma = 1.
    centres = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 2.0]])
    f = place_cell_firing(np.array([[0.0, 0.0]]), centres, 1.0)
    np.testing.assert_allclose(f, [[1.0, math.exp(-0.5), math.exp(-1.0), math.exp(-2.0)]], rtol=1e-12)


def test_place_cell_firing_sigma_scales_distance():
    # sigma = 2: exp(-d^2 / 8); d^2 = 4 -> exp(-0.5).
    f = place_cell_firing(np.array([[3.0, 1.0]]), np.array([[1.0, 1.0]]), 2.0)
    np.testing.assert_allclose(f, [[math.exp(-0.5)]], rtol=1e-12)


def test_place_cell_firing_per_dimension_sigma_and_batch():
    # sigma = (1, 0.5): exp(-(dx^2 / 1 + dy^2 / 0.25) / 2).
    centres = np.array([[0.0, 0.0], [1.0, 1.0]])
    p = np.array([[1.0, 0.5], [0.0, 0.0]])
    f = place_cell_firing(p, centres, np.array([1.0, 0.5]))
    expected = [
        [math.exp(-(1.0 + 1.0) / 2), math.exp(-(0.0 + 1.0) / 2)],
        [1.0, math.exp(-(1.0 + 4.0) / 2)],
    ]
    assert f.shape == (2, 2)
    np.testing.assert_allclose(f, expected, rtol=1e-12)


def test_winner_take_all_one_hot_of_argmax():
    f = np.array([[0.1, 0.9, 0.3], [0.7, 0.2, 0.6]])
    np.testing.assert_array_equal(winner_take_all(f), [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def test_winner_take_all_tie_goes_to_first_unit():
    np.testing.assert_array_equal(winner_take_all(np.array([[0.5, 0.5, 0.1]])), [[1.0, 0.0, 0.0]])


# ------------------------------------------------------------------ Eq. 2, 3


def test_critic_weighted_sum():
    w = np.array([1.0, -2.0, 0.5])
    f = np.array([[1.0, 0.0, 0.0], [0.5, 0.25, 2.0]])
    # row 2: 0.5 - 0.5 + 1.0
    np.testing.assert_allclose(critic(w, f), [1.0, 1.0])


def test_td_error_non_terminal():
    # 0 + 0.9 * 0.5 - 0.2 = 0.25
    delta = td_error(np.array([0.0]), 0.9, np.array([0.5]), np.array([0.2]), np.array([False]))
    np.testing.assert_allclose(delta, [0.25])


def test_td_error_terminated_ignores_next_critic():
    # At the goal C(p') = 0: 1 + 0.9 * 0 - 0.3 = 0.7, not 1 + 0.9 * 5 - 0.3.
    delta = td_error(np.array([1.0]), 0.9, np.array([5.0]), np.array([0.3]), np.array([True]))
    np.testing.assert_allclose(delta, [0.7])


def test_td_error_batch_mixes_terminated_and_not():
    delta = td_error(
        np.array([1.0, 0.0, 0.0]),
        0.5,
        np.array([2.0, 2.0, -1.0]),
        np.array([0.0, 1.0, 0.0]),
        np.array([True, False, False]),
    )
    np.testing.assert_allclose(delta, [1.0, 0.0, -0.5])


# ------------------------------------------------------------------ Eq. 4


def test_critic_update_winner_changes_only_active_cell():
    w = np.array([0.1, 0.2, 0.3])
    out = critic_update(w, 0.5, np.array([0.4]), np.array([[0.0, 1.0, 0.0]]))
    assert out is w  # in place
    np.testing.assert_allclose(w, [0.1, 0.2 + 0.5 * 0.4, 0.3])


def test_critic_update_sums_over_batch():
    w = np.zeros(3)
    f = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 2.0]])
    critic_update(w, 0.1, np.array([1.0, -2.0]), f)
    # 0.1 * (1*[1, .5, 0] - 2*[0, 1, 2]) = [0.1, -0.15, -0.4]
    np.testing.assert_allclose(w, [0.1, -0.15, -0.4])


# ------------------------------------------------------------------ Eq. 5, 6


def test_actor_activations():
    z = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])  # 3 actions, 2 cells
    f = np.array([[1.0, 0.5]])
    np.testing.assert_allclose(actor_activations(z, f), [[1.0, 1.0, 1.5]])


def test_action_probabilities_paper_beta_two():
    # exp(2a) = [1, 3, 1, 1] -> [1/6, 1/2, 1/6, 1/6]
    a = np.array([[0.0, 0.5 * math.log(3.0), 0.0, 0.0]])
    assert PAPER_BETA == 2.0
    np.testing.assert_allclose(action_probabilities(a), [[1 / 6, 1 / 2, 1 / 6, 1 / 6]], rtol=1e-12)


def test_action_probabilities_values():
    a = np.array([[1.0, 0.0], [0.0, 0.0]])
    e2 = math.exp(2.0)
    np.testing.assert_allclose(action_probabilities(a, 2.0), [[e2 / (e2 + 1), 1 / (e2 + 1)], [0.5, 0.5]], rtol=1e-12)
    # beta = 1: exp(a) / sum
    e1 = math.e
    np.testing.assert_allclose(action_probabilities(a[:1], 1.0), [[e1 / (e1 + 1), 1 / (e1 + 1)]], rtol=1e-12)


def test_action_probabilities_stable_for_large_activations():
    p = action_probabilities(np.array([[1000.0, 1000.0, -1000.0]]))
    assert np.all(np.isfinite(p))
    np.testing.assert_allclose(p, [[0.5, 0.5, 0.0]], atol=1e-300)


# ------------------------------------------------------------------ Eq. 7


def test_actor_update_changes_only_chosen_action_row():
    z = np.arange(8, dtype=np.float64).reshape(4, 2)
    before = z.copy()
    g = np.array([[0.0, 0.0, 1.0, 0.0]])
    f = np.array([[0.0, 1.0]])
    out = actor_update(z, 0.5, np.array([0.2]), f, g)
    assert out is z
    expected = before.copy()
    expected[2, 1] += 0.5 * 0.2
    np.testing.assert_allclose(z, expected)
    changed = np.argwhere(z != before)
    np.testing.assert_array_equal(changed, [[2, 1]])


def test_actor_update_batch_two_actions():
    z = np.zeros((3, 2))
    g = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    f = np.array([[1.0, 0.5], [0.25, 1.0]])
    actor_update(z, 2.0, np.array([0.5, -1.0]), f, g)
    np.testing.assert_allclose(z, [[1.0, 0.5], [0.0, 0.0], [-0.5, -2.0]])


def test_actor_update_same_action_sums():
    z = np.zeros((2, 1))
    g = np.array([[0.0, 1.0], [0.0, 1.0]])
    actor_update(z, 1.0, np.array([0.25, 0.5]), np.ones((2, 1)), g)
    np.testing.assert_allclose(z, [[0.0], [0.75]])


# ------------------------------------------------------------------ roulette wheel


# Dyadic probabilities so the cumulative sums are exact: [0.125, 0.375, 0.5, 1.0].
ROULETTE_P = np.array([0.125, 0.25, 0.125, 0.5])


@pytest.mark.parametrize(
    ("u", "action"),
    [
        (0.0, 0),
        (0.124999, 0),
        (0.125, 1),  # the cumulative 0.125 no longer passes u: next action
        (0.374999, 1),
        (0.375, 2),
        (0.499999, 2),
        (0.5, 3),
        (0.999999, 3),
    ],
)
def test_sample_action_boundaries(u, action):
    assert sample_action(ROULETTE_P[None], np.array([u]))[0] == action


def test_sample_action_batched():
    p = np.tile(ROULETTE_P, (4, 1))
    np.testing.assert_array_equal(sample_action(p, np.array([0.1, 0.2, 0.45, 0.9])), [0, 1, 2, 3])


def test_sample_action_skips_zero_probability_action():
    p = np.array([[0.5, 0.0, 0.5, 0.0]])
    for u in (0.5, 0.75, 0.999999):
        assert sample_action(p, np.array([u]))[0] == 2
    assert sample_action(p, np.array([0.49]))[0] == 0


def test_sample_action_rounding_short_of_one_picks_last_action():
    # Cumulative sum 1 - 1e-12 < u: no action passes, the last one is taken (not index 4).
    p = np.array([[0.25, 0.25, 0.25, 0.25 - 1e-12]])
    assert sample_action(p, np.array([1.0 - 1e-13]))[0] == 3


def test_sample_action_frequencies_match_probabilities():
    rng = np.random.default_rng(0)
    n = 40_000
    actions = sample_action(np.tile(ROULETTE_P, (n, 1)), rng.random(n))
    freq = np.bincount(actions, minlength=4) / n
    np.testing.assert_allclose(freq, ROULETTE_P, atol=0.01)


# ------------------------------------------------------------------ the lost-landmark rule


def test_lost_landmark_update_lowers_the_not_executed_actions_weights():
    z = np.zeros((4, 3))
    # env 0 lost action 2 at firing rates (0, 1, 0.5); env 1 lost action 2 too (both count); env 2 lost action 0.
    f = np.array([[0.0, 1.0, 0.5], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    out = lost_landmark_update(z, 0.1, f, np.array([2, 2, 0]))
    assert out is z
    np.testing.assert_allclose(z, [[0.0, 0.0, -0.1], [0.0, 0.0, 0.0], [-0.1, -0.1, -0.05], [0.0, 0.0, 0.0]])


def test_lost_landmark_update_with_no_lost_env_changes_nothing():
    z = np.ones((4, 3))
    lost_landmark_update(z, 0.1, np.zeros((0, 3)), np.zeros(0, dtype=int))
    np.testing.assert_array_equal(z, np.ones((4, 3)))
