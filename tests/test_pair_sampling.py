"""Pair sampling: priority P(i) proportional to s^beta, uniform other side, PEBBLE entropy."""

import numpy as np
import pytest

from custom_behaviors.reward_learning.pair_sampling import (
    bradley_terry_entropy,
    priority_probabilities,
    sample_pairs,
)


def test_priority_probabilities_are_s_to_the_beta() -> None:
    scores = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(priority_probabilities(scores), scores**3 / 100.0)
    np.testing.assert_allclose(priority_probabilities(scores, beta=1.0), scores / 10.0)


def test_floor_gives_a_zero_score_a_small_weight() -> None:
    p = priority_probabilities(np.array([0.0, 1.0]))
    np.testing.assert_allclose(p, np.array([0.1**3, 1.0]) / (0.1**3 + 1.0))
    np.testing.assert_allclose(priority_probabilities(np.zeros(4)), 0.25)  # no division by 0
    with pytest.raises(ValueError, match="floor"):
        priority_probabilities(np.zeros(4), floor=0.0)


def test_priority_side_follows_s_to_the_beta_empirically() -> None:
    scores = np.array([1.0, 2.0, 3.0, 4.0, 6.0])
    n_draws = 200_000
    pairs = sample_pairs(scores, n_draws, np.random.default_rng(0), "priority")
    freq = np.bincount(pairs[:, 0], minlength=5) / n_draws
    p = priority_probabilities(scores)
    # Within 5 standard errors of a multinomial frequency.
    np.testing.assert_array_less(np.abs(freq - p), 5 * np.sqrt(p * (1 - p) / n_draws) + 1e-12)


def test_other_side_is_uniform_over_the_rest() -> None:
    scores = np.array([1.0, 2.0, 3.0, 9.0])
    pairs = sample_pairs(scores, 100_000, np.random.default_rng(1), "priority")
    others = pairs[pairs[:, 0] == 3, 1]
    freq = np.bincount(others, minlength=4) / others.size
    assert freq[3] == 0.0
    np.testing.assert_allclose(freq[:3], 1 / 3, atol=0.01)


def test_a_zero_score_is_still_drawn_by_priority() -> None:
    scores = np.array([0.0, 0.5, 1.0])  # P(0) = 0.001 / 1.126, about 1 in 1100
    pairs = sample_pairs(scores, 100_000, np.random.default_rng(2), "priority")
    assert np.count_nonzero(pairs[:, 0] == 0) > 0


@pytest.mark.parametrize("method", ["uniform", "priority", "entropy"])
def test_pairs_never_pair_a_trajectory_with_itself(method: str) -> None:
    scores = np.array([0.0, 3.0, 3.0, 10.0, 7.5])
    returns = np.array([0.0, 1.0, 1.5, 9.0, 4.0])
    pairs = sample_pairs(
        scores, 5000, np.random.default_rng(3), method, predict_returns=lambda idx: returns[idx]
    )
    assert pairs.shape == (5000, 2)
    assert np.all(pairs[:, 0] != pairs[:, 1])
    assert pairs.min() >= 0 and pairs.max() < 5


def test_uniform_covers_every_ordered_pair_evenly() -> None:
    pairs = sample_pairs(np.ones(4), 120_000, np.random.default_rng(4), "uniform")
    counts = np.bincount(pairs[:, 0] * 4 + pairs[:, 1], minlength=16).reshape(4, 4)
    assert np.all(np.diag(counts) == 0)
    off = counts[~np.eye(4, dtype=bool)] / 120_000
    np.testing.assert_allclose(off, 1 / 12, atol=0.005)


def test_same_seed_same_pairs() -> None:
    scores = np.linspace(0, 10, 9)
    a = sample_pairs(scores, 256, np.random.default_rng(5))
    b = sample_pairs(scores, 256, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


def test_entropy_keeps_the_pairs_the_model_is_least_sure_of() -> None:
    returns = np.array([0.0, 0.0, 10.0, 20.0, 40.0])  # only 0 vs 1 is a near coin flip
    calls: list[np.ndarray] = []

    def predict(indices: np.ndarray) -> np.ndarray:
        calls.append(indices)
        return returns[indices]

    rng = np.random.default_rng(6)
    pairs = sample_pairs(np.ones(5), 4, rng, "entropy", predict_returns=predict)
    assert calls, "the reward model was never asked"
    assert {frozenset(p) for p in pairs.tolist()} == {frozenset((0, 1))}
    uniform = sample_pairs(np.ones(5), 400, np.random.default_rng(6), "uniform")
    chosen = sample_pairs(np.ones(5), 40, rng, "entropy", predict_returns=predict)

    def h(p: np.ndarray) -> float:
        return bradley_terry_entropy(returns[p[:, 0]], returns[p[:, 1]]).mean()

    assert h(chosen) > h(uniform)


def test_bradley_terry_entropy_values() -> None:
    np.testing.assert_allclose(bradley_terry_entropy(np.zeros(1), np.zeros(1)), np.log(2))
    far = bradley_terry_entropy(np.zeros(2), np.array([1e4, -1e4]))
    assert np.all(np.isfinite(far)) and np.all(far < 1e-12)


def test_misuse_is_refused() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        sample_pairs(np.ones(1), 4, np.random.default_rng(0))
    with pytest.raises(ValueError, match="predict_returns"):
        sample_pairs(np.ones(3), 4, np.random.default_rng(0), "entropy")
    with pytest.raises(ValueError, match="unknown pair sampling"):
        sample_pairs(np.ones(3), 4, np.random.default_rng(0), "greedy")  # type: ignore[arg-type]
