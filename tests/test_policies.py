"""Action selection: random tie-breaking, ε-greedy over all actions, softmax; the draw order."""

from __future__ import annotations

import numpy as np
import pytest

from rlnav_edu.agents.policies import (
    argmax_random,
    epsilon_greedy,
    epsilon_greedy_probabilities,
    greedy_probabilities,
    softmax,
    softmax_probabilities,
)


def frequencies(draw, n_actions: int, samples: int = 20_000) -> np.ndarray:
    counts = np.bincount([draw() for _ in range(samples)], minlength=n_actions)
    return counts / samples


def test_argmax_on_a_zero_table_is_not_always_action_0():
    rng = np.random.default_rng(0)
    observed = frequencies(lambda: argmax_random(np.zeros(4), rng), 4, 8000)
    assert np.allclose(observed, 0.25, atol=0.02)


def test_argmax_among_ties_only():
    rng = np.random.default_rng(1)
    values = np.array([1.0, 3.0, -2.0, 3.0])
    observed = frequencies(lambda: argmax_random(values, rng), 4, 8000)
    assert observed[0] == observed[2] == 0.0
    assert observed[1] == pytest.approx(0.5, abs=0.02)


def test_unique_argmax_draws_no_random_number():
    rng = np.random.default_rng(2)
    before = rng.bit_generator.state
    assert argmax_random(np.array([0.0, 5.0, 1.0]), rng) == 1
    assert argmax_random([0.0, 1.0, 7.0], rng) == 2  # lists work too
    assert rng.bit_generator.state == before


def test_argmax_errors():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="NaN"):
        argmax_random(np.array([0.0, np.nan]), rng)
    with pytest.raises(ValueError, match="1-D"):
        argmax_random(np.zeros((2, 2)), rng)
    with pytest.raises(ValueError, match="empty"):
        argmax_random(np.zeros(0), rng)


def test_epsilon_greedy_explores_over_all_actions_greedy_included():
    rng = np.random.default_rng(3)
    values = np.array([0.0, 1.0, 0.0, 0.0])
    observed = frequencies(lambda: epsilon_greedy(values, 0.3, rng), 4)
    expected = epsilon_greedy_probabilities(values, 0.3)
    assert np.allclose(expected, [0.075, 0.775, 0.075, 0.075])
    assert np.allclose(observed, expected, atol=0.015)


def test_epsilon_limits():
    rng = np.random.default_rng(4)
    values = np.array([2.0, 1.0, 0.0])
    assert {epsilon_greedy(values, 0.0, rng) for _ in range(200)} == {0}
    observed = frequencies(lambda: epsilon_greedy(values, 1.0, rng), 3, 9000)
    assert np.allclose(observed, 1 / 3, atol=0.02)


def test_epsilon_greedy_draw_order_is_the_documented_contract():
    """One random() first; integers(n) to explore, else the tie-break of argmax_random."""
    values = np.array([0.0, 0.0, 1.0])
    for seed in range(50):
        rng, replay = np.random.default_rng(seed), np.random.default_rng(seed)
        action = epsilon_greedy(values, 0.4, rng)
        expected = int(replay.integers(3)) if replay.random() < 0.4 else 2
        assert action == expected
        assert rng.bit_generator.state == replay.bit_generator.state


def test_probability_vectors():
    assert np.allclose(greedy_probabilities([1.0, 4.0, 4.0]), [0.0, 0.5, 0.5])
    assert epsilon_greedy_probabilities([1.0, 4.0, 4.0], 0.3).sum() == pytest.approx(1.0)
    p = softmax_probabilities([1.0, 2.0, 3.0], temperature=1.0)
    assert np.allclose(p, np.exp([1, 2, 3]) / np.exp([1, 2, 3]).sum())
    assert np.allclose(softmax_probabilities([1000.0, 1000.0]), 0.5)  # stable
    assert np.allclose(softmax_probabilities([0.0, 1.0], temperature=1e6), 0.5, atol=1e-5)
    assert softmax_probabilities([0.0, 1.0], temperature=1e-3)[1] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="temperature"):
        softmax_probabilities([0.0], temperature=0.0)


def test_softmax_sampling_frequencies():
    rng = np.random.default_rng(5)
    values = np.array([0.0, 1.0, 2.0])
    observed = frequencies(lambda: softmax(values, 0.5, rng), 3)
    assert np.allclose(observed, softmax_probabilities(values, 0.5), atol=0.015)
