"""Imperfect teachers (gauss, integer, mistake, myopic, skip) and Kendall's tau-b."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.stats import kendalltau

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.teacher import ScriptedTeacher, Teacher
from custom_behaviors.teacher_models import Imperfection, ImperfectTeacher, parse_imperfections
from custom_behaviors.teachers.side_press import SidePress
from custom_behaviors.training.config import TrainConfig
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
    noisy = ImperfectTeacher(Fixed(0.0), f"gauss:{variance}", seed=seed)
    return np.array([noisy.apply(Imperfection("gauss", variance), score) for score in true])


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise() -> None:
    rng = np.random.default_rng(1)
    episodes = [side_press_episode(rng) for _ in range(3)] + [
        tip_press_episode(rng) for _ in range(3)
    ]
    noisy = ImperfectTeacher(SidePress(), 0.8, seed=7)
    first = [noisy.score(e) for e in episodes]
    again = ImperfectTeacher(SidePress(), 0.8, seed=7)
    assert [again.score(e) for e in episodes] == first
    other = ImperfectTeacher(SidePress(), 0.8, seed=8)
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
    noisy = ImperfectTeacher(Fixed(7.3), "gauss:0", seed=0)
    assert noisy.score(EPISODE) == 7.5


def test_a_skip_stays_a_skip() -> None:
    for spec in ("gauss:0.8", "integer", "mistake:1", "skip:0"):
        assert ImperfectTeacher(Fixed(None), spec, seed=0).score(EPISODE) is None


def test_its_name_says_it_is_noisy_and_satisfied_is_the_wrapped_teachers() -> None:
    noisy = ImperfectTeacher(SidePress(), 0.8, seed=0)
    assert noisy.name == "side_press+gauss:0.8"
    assert "(gauss:0.8)" in noisy.description
    side = side_press_episode(np.random.default_rng(2))
    assert noisy.satisfied(side) and not noisy.satisfied(
        tip_press_episode(np.random.default_rng(2))
    )


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("gauss:-0.1", "gauss:-0.1 is out of range; expected a variance >= 0"),
        ("gauss:nan", "gauss:nan is out of range"),
        ("-0.4", "gauss:-0.4 is out of range"),
        ("gauss:inf", "gauss:inf is out of range"),
        ("gauss", "gauss needs a variance >= 0"),
        ("mistake:1.5", "mistake:1.5 is out of range; expected a probability in 0-1"),
        ("skip:often", "skip needs a probability in 0-1"),
        ("myopic:0", "myopic:0 is out of range; expected a discount in (0, 1]"),
        ("integer:2", "integer takes no number"),
        ("gaus:0.8", "unknown imperfection 'gaus'; expected gauss, integer, mistake, myopic, skip"),
        ("integer,myopic:0.9", "myopic rescores the episode, so it comes first"),
        (True, "expected a spec such as"),
    ],
)
def test_a_bad_spec_is_a_user_error_naming_the_part(spec: object, message: str) -> None:
    with pytest.raises(UserError, match=re.escape(message)):
        parse_imperfections(spec)  # type: ignore[arg-type]
    with pytest.raises(UserError, match=re.escape(message)):
        TrainConfig(teacher_noise=spec)  # type: ignore[arg-type]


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


class Given(ScriptedTeacher):
    """A scripted teacher whose per-step intent is whatever it is given."""

    name = "given"
    description = "intent as given"

    def __init__(self, intent: np.ndarray) -> None:
        self.values = intent

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        return self.values


def test_specs_have_one_spelling_and_a_bare_number_is_gauss() -> None:
    assert TrainConfig(teacher_noise=0.8).teacher_noise == "gauss:0.8"
    assert TrainConfig(teacher_noise="0.8").teacher_noise == "gauss:0.8"
    assert TrainConfig(teacher_noise=0.0).teacher_noise == ""
    assert (
        TrainConfig(teacher_noise=" gauss:0.40, integer ,mistake:0.1").teacher_noise
        == "gauss:0.4,integer,mistake:0.1"
    )
    assert (
        TrainConfig.from_dict({"teacher_noise": 0.8}).teacher_noise == "gauss:0.8"
    )  # old run configs


def test_integer_scores_are_whole_points_rounded_half_to_even() -> None:
    teacher = ImperfectTeacher(Fixed(0.0), "integer", seed=0)
    step = Imperfection("integer")
    assert [teacher.apply(step, s) for s in (0.0, 0.49, 0.5, 6.5, 7.5, 9.7, 10.0)] == [
        0,
        0,
        0,
        6,
        8,
        10,
        10,
    ]
    true = np.random.default_rng(3).uniform(0, 10, 4000)
    rounded = np.array([teacher.apply(step, s) for s in true])
    assert np.all(rounded == np.round(rounded)) and rounded.mean() == pytest.approx(
        true.mean(), abs=0.03
    )


def test_gauss_then_integer_gives_whole_points() -> None:
    teacher = ImperfectTeacher(Fixed(6.3), "gauss:0.4,integer", seed=0)
    scores = np.array([teacher.score(EPISODE) for _ in range(2000)])
    assert np.all(scores == np.round(scores)) and scores.mean() == pytest.approx(6.3, abs=0.1)


def test_mistakes_replace_about_e_of_the_scores_by_uniform_draws() -> None:
    teacher = ImperfectTeacher(Fixed(5.25), "mistake:0.1", seed=0)
    scores = np.array([teacher.score(EPISODE) for _ in range(8000)])
    wrong = scores[scores != 5.25]
    assert len(wrong) / len(scores) == pytest.approx(0.1, abs=0.01)  # binomial sd 0.0034
    assert wrong.min() >= 0 and wrong.max() <= 10
    assert wrong.mean() == pytest.approx(5.0, abs=0.3) and wrong.var() == pytest.approx(
        100 / 12, rel=0.12
    )


def test_skips_are_about_p_of_the_answers() -> None:
    teacher = ImperfectTeacher(Fixed(4.0), "skip:0.3", seed=0)
    answers = [teacher.score(EPISODE) for _ in range(5000)]
    assert sum(a is None for a in answers) / len(answers) == pytest.approx(0.3, abs=0.02)
    assert {a for a in answers if a is not None} == {4.0}


def test_myopic_weighs_the_end_of_the_episode_most() -> None:
    steps = len(EPISODE)
    rising, falling = np.linspace(0, 1, steps), np.linspace(1, 0, steps)
    plain = Given(rising).score(EPISODE)
    assert ImperfectTeacher(Given(rising), "myopic:1", seed=0).score(EPISODE) == pytest.approx(
        plain
    )
    late = ImperfectTeacher(Given(rising), "myopic:0.9", seed=0).score(EPISODE)
    early = ImperfectTeacher(Given(falling), "myopic:0.9", seed=0).score(EPISODE)
    assert late > plain > early
    # Hand-computed: weights 0.9^(T-1-t) on the last steps of the rising ramp.
    weights = 0.9 ** np.arange(steps - 1, -1, -1)
    expected = min(10.0, 10 * float(weights @ rising / weights.sum()) / Given.full_marks_intent)
    assert late == pytest.approx(expected)


def test_myopic_needs_a_scripted_teacher() -> None:
    with pytest.raises(
        UserError, match="myopic rescores the per-step intent; teacher 'fixed' has none"
    ):
        ImperfectTeacher(Fixed(1.0), "myopic:0.9", seed=0)


@pytest.mark.parametrize(
    "spec", ["gauss:0.8", "mistake:0.5", "skip:0.5", "gauss:0.4,integer,mistake:0.2,skip:0.1"]
)
def test_every_model_is_deterministic_by_seed_and_resumes_from_its_state(spec: str) -> None:
    episodes = [side_press_episode(np.random.default_rng(i)) for i in range(4)]
    teacher = ImperfectTeacher(SidePress(), spec, seed=5)
    first = [teacher.score(e) for e in episodes * 5]
    state = teacher.state_dict()
    rest = [teacher.score(e) for e in episodes * 5]
    again = ImperfectTeacher(SidePress(), spec, seed=5)
    assert [again.score(e) for e in episodes * 5] == first
    resumed = ImperfectTeacher(SidePress(), spec, seed=99)
    resumed.load_state_dict(state)
    assert [resumed.score(e) for e in episodes * 5] == rest
    other = ImperfectTeacher(SidePress(), spec, seed=6)
    assert [other.score(e) for e in episodes * 5] != first


def test_an_exact_score_replayed_gets_the_imperfections_its_episode_would() -> None:
    # benchmarks/score_replay.py puts scores already given through a model: the same draws as
    # scoring the episodes themselves, and myopic, which needs the episode, is refused.
    rng = np.random.default_rng(0)
    makers = (side_press_episode, tip_press_episode, random_wander_episode)
    episodes = [make(rng) for make in makers]
    spec = "gauss:0.4,integer,mistake:0.2,skip:0.2"
    scorer = ImperfectTeacher(SidePress(), spec, seed=3)
    scored = [scorer.score(e) for e in episodes * 4]
    replayer = ImperfectTeacher(SidePress(), spec, seed=3)
    assert [replayer.imperfect(SidePress().score(e)) for e in episodes * 4] == scored
    with pytest.raises(UserError, match="myopic needs the episode"):
        ImperfectTeacher(SidePress(), "myopic:0.9,gauss:0.8", seed=0).imperfect(5.0)
