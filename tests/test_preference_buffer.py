"""Preference queries in the scoring buffer's file: round trips, history, refusals."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.preference_buffer import PreferenceBuffer, Segment
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer


def _segment(rng: np.random.Generator, episode: int, start: int) -> Segment:
    return Segment(
        episode,
        start,
        rng.normal(size=(5, 26)).astype(np.float32),
        rng.uniform(-1, 1, (5, 4)).astype(np.float32),
    )


def test_queries_and_answers_round_trip_beside_the_scores(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    path = tmp_path / "scores.sqlite"
    with ScoringBuffer(path) as scores:
        scored = scores.add_trajectory(*_segment(rng, 0, 0)[2:], episode_index=0)
        scores.record_score(scored, 4.0, "side_press")
    sides = [(_segment(rng, 3, 10), _segment(rng, 7, 40)) for _ in range(4)]
    with PreferenceBuffer(path) as buffer:
        ids = [buffer.add_query(1, a, b) for a, b in sides]
        for query_id, answer in zip(ids, (0.0, 1.0, 0.5, None)):
            buffer.record_answer(query_id, answer, "side_press")
    with PreferenceBuffer(path) as buffer, ScoringBuffer(path) as scores:
        assert scores.num_scores_given == 1  # the scores are untouched
        answered = buffer.answered()
        np.testing.assert_array_equal(answered.ids, ids[:3])
        np.testing.assert_array_equal(answered.labels, [0.0, 1.0, 0.5])
        for n in range(3):
            np.testing.assert_array_equal(answered.states_a[n], sides[n][0].states)
            np.testing.assert_array_equal(answered.actions_b[n], sides[n][1].actions)
        assert len(answered.states) == 6  # both sides, for the reward scaling
        assert buffer.num_answers_given == 3  # the skip does not count
        assert buffer.last_episode() == 7 and len(buffer) == 4


def test_a_revision_keeps_the_history_and_unanswered_are_listed(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    with PreferenceBuffer(tmp_path / "s.sqlite") as buffer:
        first, second = (
            buffer.add_query(1, _segment(rng, 0, 0), _segment(rng, 1, 0)) for _ in "ab"
        )
        assert buffer.unanswered() == [first, second]
        buffer.record_answer(first, 0.0, "tip_vertical")
        buffer.revise_answer(first, 1.0, "person")
        assert [(e.teacher, e.answer) for e in buffer.history(first)] == [
            ("tip_vertical", 0.0),
            ("person", 1.0),
        ]
        np.testing.assert_array_equal(buffer.answered().labels, [1.0])
        assert buffer.unanswered() == [second] and buffer.num_answers_given == 2
        with pytest.raises(UserError, match="already has an answer"):
            buffer.record_answer(first, 0.5, "person")
        with pytest.raises(UserError, match="has no answer to revise"):
            buffer.revise_answer(second, 0.5, "person")


@pytest.mark.parametrize("bad", [0.7, 2, "b", float("nan")])
def test_a_bad_answer_is_refused_and_nothing_is_stored(tmp_path: Path, bad: object) -> None:
    rng = np.random.default_rng(2)
    with PreferenceBuffer(tmp_path / "s.sqlite") as buffer:
        query = buffer.add_query(1, _segment(rng, 0, 0), _segment(rng, 1, 0))
        with pytest.raises(UserError, match=f"answered the preference {bad!r}"):
            buffer.record_answer(query, bad, "mine")
        assert buffer.history(query) == [] and buffer.unanswered() == [query]


def test_a_file_that_is_not_a_scoring_buffer_is_refused_untouched(tmp_path: Path) -> None:
    path = tmp_path / "other.sqlite"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE mine (x)")
    with pytest.raises(UserError, match="not a custom-behaviors scoring buffer"):
        PreferenceBuffer(path)
    with sqlite3.connect(path) as db:
        assert [r[0] for r in db.execute("SELECT name FROM sqlite_master")] == ["mine"]
