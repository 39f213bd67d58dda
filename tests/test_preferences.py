"""A teacher's answers to preference queries: segments, intent sums, BPref's imperfections."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.preferences import (
    answer_queries,
    check_preference_teacher,
    segment,
    validate_preference,
)
from custom_behaviors.teacher import ScriptedTeacher, Teacher, TeacherFailed
from custom_behaviors.teacher_models import ImperfectTeacher
from tests.episode_factory import random_wander_episode

FULL = 0.01  # metres of press depth worth an intent of 1 to the teachers below


class DepthTeacher(ScriptedTeacher):
    name = "depth"
    description = "intent is the press depth, 1 at 1 cm"

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        return np.clip(episode.press_depth / FULL, 0.0, 1.0)


class DepthScorer(Teacher):
    """Scores only: 10 x the mean depth intent; skips an episode that never moves the cap."""

    name = "depth_scorer"
    description = "scores the mean press depth"

    def score(self, episode: EpisodeRecord) -> float | None:
        mean = float(np.mean(episode.press_depth / FULL))
        return None if mean == 0 else 10 * mean


def steps(intent: list[float]) -> EpisodeRecord:
    """A record whose DepthTeacher intent is `intent`, one value a step."""
    base = random_wander_episode(np.random.default_rng(0), steps=len(intent))
    return replace(base, press_depth=np.asarray(intent) * FULL)


def answers(teacher: Teacher, pairs: list[tuple[list[float], list[float]]]) -> list:
    got: list = []
    answer_queries(
        teacher, [(steps(a), steps(b)) for a, b in pairs], lambda n, x: got.append((n, x))
    )
    assert [n for n, _ in got] == list(range(len(pairs)))  # every answer, in order
    return [x for _, x in got]


# Intent sums: P1 0.6 vs 0.5, P2 0.1 vs 0.2, P3 1.5 vs 0.9; the margin (mean return) is 3.8/6.
# Discounted by 0.5 (weights 0.25, 0.5, 1): P1 0.15 vs 0.5, P2 0.025 vs 0.2, P3 0.875 vs 0.525.
PAIRS = [
    ([0.6, 0.0, 0.0], [0.0, 0.0, 0.5]),
    ([0.1, 0.0, 0.0], [0.0, 0.0, 0.2]),
    ([0.5, 0.5, 0.5], [0.3, 0.3, 0.3]),
]


@pytest.mark.parametrize(
    "noise, expected",
    [
        ("", [0.0, 1.0, 0.0]),  # the larger intent sum wins
        ("equal:0.5", [0.5, 0.5, 0.0]),  # |diff| 0.1, 0.1 < 0.5 x 0.633; 0.6 is not
        ("skip:0.5", [0.0, None, 0.0]),  # P2's best return 0.2 <= 0.317: both poor, skipped
        ("myopic:0.5", [1.0, 1.0, 0.0]),  # the end counts most: P1 turns to b
        ("equal:0.5,mistake:1", [0.5, 0.5, 1.0]),  # every answer flipped, but equal stays
    ],
)
def test_scripted_answers_are_bpref_labels_from_intent_sums(noise: str, expected: list) -> None:
    teacher = ImperfectTeacher(DepthTeacher(), noise, seed=0) if noise else DepthTeacher()
    assert answers(teacher, PAIRS) == expected


def test_an_exact_tie_is_equal_and_prefer_agrees_with_the_round() -> None:
    assert answers(DepthTeacher(), [([0.2, 0.2], [0.4, 0.0])]) == [0.5]
    teacher = DepthTeacher()
    assert [teacher.prefer(steps(a), steps(b)) for a, b in PAIRS] == [0.0, 1.0, 0.0]


def test_a_scores_only_teacher_answers_from_its_two_scores() -> None:
    teacher = DepthScorer()
    # scores 2.0 vs 1.67 (a), 1.0 vs 1.1 (within the 0.2 band: equal), 0 -> a skip (None)
    got = answers(teacher, [([0.6, 0.0], [0.0, 0.5]), ([0.2, 0.0], [0.0, 0.22])])
    assert got == [0.0, 0.5]
    assert answers(teacher, [([0.0, 0.0], [0.3, 0.3])]) == [None]
    mistaken = ImperfectTeacher(DepthScorer(), "mistake:1", seed=0)
    assert answers(mistaken, [([0.6, 0.0], [0.0, 0.5])]) == [1.0]


def test_segments_cut_every_per_step_field() -> None:
    record = random_wander_episode(np.random.default_rng(1), steps=10)
    part = segment(record, 3, 4)
    assert len(part) == 4
    np.testing.assert_array_equal(part.observations, record.observations[3:7])
    np.testing.assert_array_equal(part.press_depth, record.press_depth[3:7])
    assert part.touching_links == record.touching_links[3:7]
    with pytest.raises(ValueError, match="not inside an episode of 10 steps"):
        segment(record, 8, 4)


@pytest.mark.parametrize("bad", [2, 0.3, "1", True, float("nan")])
def test_bad_answers_are_refused_naming_the_value(bad: object) -> None:
    with pytest.raises(UserError, match="answered the preference"):
        validate_preference("mine", bad)
    assert validate_preference("mine", 1) == 1.0 and validate_preference("mine", None) is None


class Fragile(Teacher):
    name = "fragile"
    description = "raises at its second query"

    def __init__(self) -> None:
        self.asked = 0

    def score(self, episode: EpisodeRecord) -> float:
        return 5.0

    def prefer(self, a: EpisodeRecord, b: EpisodeRecord) -> float:
        self.asked += 1
        if self.asked == 2:
            raise ZeroDivisionError("my bug")
        return 1.0


def test_a_raising_teacher_is_named_and_earlier_answers_are_committed() -> None:
    committed: list = []
    pairs = [(steps([0.1]), steps([0.2]))] * 3
    with pytest.raises(TeacherFailed, match="teacher 'fragile' raised .*ZeroDivisionError: my bug"):
        answer_queries(Fragile(), pairs, lambda n, x: committed.append((n, x)))
    assert committed == [(0, 1.0)]


def test_equal_needs_returns_so_a_scores_only_teacher_refuses_it() -> None:
    check_preference_teacher(ImperfectTeacher(DepthTeacher(), "equal:0.1", seed=0))
    with pytest.raises(UserError, match="equal:E compares segment returns"):
        check_preference_teacher(ImperfectTeacher(DepthScorer(), "equal:0.1", seed=0))
