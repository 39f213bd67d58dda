"""The noisy teacher of the robustness studies, and Kendall's tau-b."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import kendalltau

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.noisy_teacher import NoisyTeacher, kendall_tau_b
from custom_behaviors.teacher import Teacher
from custom_behaviors.teachers.side_press import SidePress
from tests.episode_factory import random_wander_episode, side_press_episode, tip_press_episode


class Fixed(Teacher):
    """Gives the same score, or skips, whatever the episode."""

    name = "fixed"
    description = "always the same score"

    def __init__(self, value: float | None) -> None:
        self.value = value

    def score(self, episode: EpisodeRecord) -> float | None:
        return self.value


EPISODE = random_wander_episode(np.random.default_rng(0))


def _noisy_scores(true: np.ndarray, variance: float, seed: int) -> np.ndarray:
    noisy = NoisyTeacher(Fixed(0.0), variance, seed=seed)
    return np.array([noisy.perturb(score) for score in true])


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise() -> None:
    rng = np.random.default_rng(1)
    episodes = [side_press_episode(rng) for _ in range(3)] + [
        tip_press_episode(rng) for _ in range(3)
    ]
    noisy = NoisyTeacher(SidePress(), 0.8, seed=7)
    first = [noisy.score(e) for e in episodes]
    again = NoisyTeacher(SidePress(), 0.8, seed=7)
    assert [again.score(e) for e in episodes] == first
    other = NoisyTeacher(SidePress(), 0.8, seed=8)
    assert [other.score(e) for e in episodes] != first


def test_noisy_scores_are_half_points_within_0_10_and_spread_by_the_variance() -> None:
    true = np.full(4000, 5.3)
    noisy = _noisy_scores(true, variance=0.8, seed=0)
    assert np.all(noisy * 2 == np.round(noisy * 2))
    assert noisy.mean() == pytest.approx(5.3, abs=0.05)
    # Rounding to 0.5 adds uniform variance 0.5^2 / 12 to the Gaussian's.
    assert noisy.var() == pytest.approx(0.8 + 0.25 / 12, rel=0.08)


@pytest.mark.parametrize("true_score", [0.0, 10.0])
def test_noisy_scores_are_clipped_to_0_10(true_score: float) -> None:
    noisy = _noisy_scores(np.full(500, true_score), variance=4.0, seed=0)
    assert noisy.min() >= 0.0 and noisy.max() <= 10.0
    assert np.mean(noisy == true_score) > 0.4  # about half the draws land beyond the end


def test_zero_variance_only_rounds() -> None:
    noisy = NoisyTeacher(Fixed(7.3), 0.0, seed=0)
    assert noisy.score(EPISODE) == 7.5


def test_a_skip_stays_a_skip() -> None:
    assert NoisyTeacher(Fixed(None), 0.8, seed=0).score(EPISODE) is None


def test_its_name_says_it_is_noisy_and_satisfied_is_the_wrapped_teachers() -> None:
    noisy = NoisyTeacher(SidePress(), 0.8, seed=0)
    assert noisy.name == "side_press+noise0.8"
    assert "noise variance 0.8" in noisy.description
    side = side_press_episode(np.random.default_rng(2))
    assert noisy.satisfied(side) and not noisy.satisfied(
        tip_press_episode(np.random.default_rng(2))
    )


@pytest.mark.parametrize("variance", [-0.1, float("nan"), float("inf"), "0.4", True])
def test_a_bad_variance_is_a_user_error(variance: object) -> None:
    with pytest.raises(UserError, match=r"variance.*'side_press'.*0\.4 and 0\.8"):
        NoisyTeacher(SidePress(), variance, seed=0)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("variance", "spread", "low", "high"),
    [
        # True scores spread uniformly over 0-10 (measured means over 10 seeds: 0.88, 0.83).
        (0.4, 10.0, 0.85, 0.91),
        (0.8, 10.0, 0.80, 0.86),
        # Over 0-5, as when most episodes score low, tau falls to about the paper's figures
        # (0.8 and 0.65; measured means 0.77, 0.68): tau depends on the spread of true scores.
        (0.4, 5.0, 0.73, 0.80),
        (0.8, 5.0, 0.64, 0.72),
    ],
)
def test_kendall_tau_between_noisy_and_true_scores(
    variance: float, spread: float, low: float, high: float
) -> None:
    true = np.random.default_rng(100).uniform(0.0, spread, 2000)
    tau = kendall_tau_b(true, _noisy_scores(true, variance, seed=0))
    assert low <= tau <= high


def test_more_noise_keeps_less_of_the_ranking() -> None:
    true = np.random.default_rng(101).uniform(0.0, 10.0, 2000)
    taus = [
        kendall_tau_b(true, _noisy_scores(true, variance, seed=1))
        for variance in (0.0, 0.4, 0.8, 2.0)
    ]
    assert taus == sorted(taus, reverse=True) and taus[0] > 0.95  # rounding alone makes ties


def test_kendall_tau_b_extremes_and_ties() -> None:
    assert kendall_tau_b([1, 2, 3, 4], [10, 20, 30, 40]) == pytest.approx(1.0)
    assert kendall_tau_b([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    a, b = [1, 2, 2, 3, 4, 4], [1, 1, 2, 3, 3, 5]
    assert kendall_tau_b(a, b) == pytest.approx(kendalltau(a, b, variant="b").statistic)
    assert kendall_tau_b(a, b) != pytest.approx(kendalltau(a, b, variant="c").statistic)


def test_kendall_tau_b_needs_equal_lengths() -> None:
    with pytest.raises(ValueError, match="equal length"):
        kendall_tau_b([1, 2, 3], [1, 2])
