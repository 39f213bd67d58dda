"""The scoring buffer D: real SQLite files, a real SIGKILL, exact round trips."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer


def _trajectory(rng: np.random.Generator, steps: int) -> tuple[np.ndarray, np.ndarray]:
    states = rng.normal(size=(steps, 26)).astype(np.float32)
    return states, rng.uniform(-1, 1, (steps, 4)).astype(np.float32)


def test_reopening_gives_back_exactly_what_was_written(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    written = [_trajectory(rng, steps) for steps in (1, 50, 100, 73)]
    path = tmp_path / "scores.sqlite"
    with ScoringBuffer(path) as buffer:
        ids = [
            buffer.add_trajectory(s, a, {"episode": n, "note": "é"}, episode_index=n)
            for n, (s, a) in enumerate(written)
        ]
        for traj_id, score in zip(ids, (0.0, 10.0, 4.5, None)):
            buffer.record_score(traj_id, score, "side_press")
    with ScoringBuffer(path) as buffer:
        assert len(buffer) == 4
        for n, traj_id in enumerate(ids):
            got = buffer.trajectory(traj_id)
            assert got.states.dtype == np.float32 and got.actions.dtype == np.float32
            np.testing.assert_array_equal(got.states, written[n][0])
            np.testing.assert_array_equal(got.actions, written[n][1])
            assert got.metadata == {"episode": n, "note": "é"} and got.episode_index == n
        scored = buffer.scored()
        np.testing.assert_array_equal(scored.ids, ids[:3])
        np.testing.assert_array_equal(scored.scores, [0.0, 10.0, 4.5])
        assert scored.teachers == ["side_press"] * 3
        for n in range(3):
            np.testing.assert_array_equal(scored.states[n], written[n][0])
            np.testing.assert_array_equal(scored.actions[n], written[n][1])
        assert buffer.num_scores_given == 3


def test_float64_input_is_stored_as_float32(tmp_path: Path) -> None:
    states = np.random.default_rng(1).normal(size=(5, 3))
    with ScoringBuffer(tmp_path / "s.sqlite") as buffer:
        got = buffer.trajectory(buffer.add_trajectory(states, np.zeros((5, 2))))
    np.testing.assert_array_equal(got.states, states.astype(np.float32))


def test_a_revision_replaces_the_score_in_training_and_keeps_history(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    with ScoringBuffer(tmp_path / "s.sqlite") as buffer:
        a, b = (buffer.add_trajectory(*_trajectory(rng, 10)) for _ in range(2))
        buffer.record_score(a, 3.0, "tip_vertical")
        buffer.record_score(b, None, "tip_vertical")  # skipped: not trained on
        np.testing.assert_array_equal(buffer.scored().ids, [a])
        buffer.revise_score(a, 8.0, "person")
        buffer.revise_score(b, 6.5, "person")
        scored = buffer.scored()
        np.testing.assert_array_equal(scored.ids, [a, b])
        np.testing.assert_array_equal(scored.scores, [8.0, 6.5])
        assert scored.teachers == ["person", "person"]
        history = buffer.history(a)
        assert [(e.teacher, e.score) for e in history] == [("tip_vertical", 3.0), ("person", 8.0)]
        assert history[0].seq < history[1].seq and history[0].timestamp <= history[1].timestamp
        assert [e.score for e in buffer.history(b)] == [None, 6.5]
        buffer.revise_score(a, None, "person")  # a revision to a skip drops it from training
        np.testing.assert_array_equal(buffer.scored().ids, [b])
        assert buffer.num_scores_given == 3  # 3.0, 8.0, 6.5; skips do not count


@pytest.mark.parametrize(
    "bad",
    [float("nan"), float("inf"), float("-inf"), -1, -0.01, 10.5, "7", True, np.bool_(False), [5]],
)
def test_bad_scores_are_refused_and_nothing_is_stored(tmp_path: Path, bad: object) -> None:
    with ScoringBuffer(tmp_path / "s.sqlite") as buffer:
        traj_id = buffer.add_trajectory(np.zeros((3, 2)), np.zeros((3, 1)))
        with pytest.raises(UserError) as error:
            buffer.record_score(traj_id, bad, "side_press")  # type: ignore[arg-type]
        message = str(error.value)
        assert "side_press" in message and repr(bad) in message and "[0, 10]" in message
        buffer.record_score(traj_id, 5.0, "side_press")
        with pytest.raises(UserError):
            buffer.revise_score(traj_id, bad, "side_press")  # type: ignore[arg-type]
        assert [e.score for e in buffer.history(traj_id)] == [5.0]
        assert buffer.num_scores_given == 1


def test_every_real_number_in_range_is_accepted(tmp_path: Path) -> None:
    with ScoringBuffer(tmp_path / "s.sqlite") as buffer:
        ids = [buffer.add_trajectory(np.zeros((2, 2)), np.zeros((2, 1))) for _ in range(5)]
        for traj_id, score in zip(ids, (0, 10, 7, np.float32(2.5), np.int64(4))):
            buffer.record_score(traj_id, score, "t")
        np.testing.assert_array_equal(buffer.scored().scores, [0.0, 10.0, 7.0, 2.5, 4.0])


def test_answers_are_checked(tmp_path: Path) -> None:
    with ScoringBuffer(tmp_path / "s.sqlite") as buffer:
        traj_id = buffer.add_trajectory(np.zeros((2, 2)), np.zeros((2, 1)), episode_index=7)
        assert not buffer.is_answered(7) and buffer.unanswered() == [traj_id]
        with pytest.raises(UserError, match="no answer to revise"):
            buffer.revise_score(traj_id, 4.0, "t")
        buffer.record_score(traj_id, None, "t")
        assert buffer.is_answered(7) and buffer.unanswered() == []
        assert not buffer.is_answered(8)
        with pytest.raises(UserError, match="already has an answer"):
            buffer.record_score(traj_id, 4.0, "t")
        with pytest.raises(UserError, match="no trajectory with id 99"):
            buffer.record_score(99, 4.0, "t")
        with pytest.raises(UserError, match="teacher"):
            buffer.revise_score(traj_id, 4.0, "")
        with pytest.raises(ValueError, match="episode 7"):
            buffer.add_trajectory(np.zeros((2, 2)), np.zeros((2, 1)), episode_index=7)
        with pytest.raises(UserError, match="obs_dim 2"):
            buffer.add_trajectory(np.zeros((2, 3)), np.zeros((2, 1)))
        with pytest.raises(ValueError, match="steps"):
            buffer.add_trajectory(np.zeros((2, 2)), np.zeros((3, 1)))
        with pytest.raises(ValueError, match="finite"):
            buffer.add_trajectory(np.full((2, 2), np.nan), np.zeros((2, 1)))
        assert len(buffer) == 1 and len(buffer.history(traj_id)) == 1


def test_a_file_that_is_not_a_scoring_buffer_is_refused_untouched(tmp_path: Path) -> None:
    text = tmp_path / "notes.sqlite"
    text.write_bytes(b"these are my notes, not a database\n" * 50)
    with pytest.raises(UserError, match="not a scoring buffer"):
        ScoringBuffer(text)
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as conn:
        conn.execute("CREATE TABLE birds (name TEXT)")
    before = other.read_bytes()
    with pytest.raises(UserError, match="not a custom-behaviors scoring buffer"):
        ScoringBuffer(other)
    assert other.read_bytes() == before
    with pytest.raises(UserError, match="folder"):
        ScoringBuffer(tmp_path)
    with pytest.raises(UserError, match="does not exist"):
        ScoringBuffer(tmp_path / "missing" / "scores.sqlite")


_CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer

    buffer = ScoringBuffer(sys.argv[1])
    rng = np.random.default_rng(0)
    episode = 0
    while True:
        states = rng.normal(size=(100, 26)).astype(np.float32)
        traj_id = buffer.add_trajectory(states, np.zeros((100, 4)), episode_index=episode)
        buffer.record_score(traj_id, (episode % 21) / 2, "child")
        print(traj_id, episode, flush=True)
        episode += 1
    """
)


@pytest.mark.slow
def test_a_sigkill_mid_series_loses_no_committed_score(tmp_path: Path) -> None:
    path = tmp_path / "scores.sqlite"
    reported: list[tuple[int, int]] = []
    with subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(path)], stdout=subprocess.PIPE, text=True
    ) as child:
        assert child.stdout is not None
        try:
            deadline = time.monotonic() + 30
            while len(reported) < 40 and time.monotonic() < deadline:
                line = child.stdout.readline()
                if not line:
                    break
                traj_id, episode = line.split()
                reported.append((int(traj_id), int(episode)))
        finally:
            os.kill(child.pid, signal.SIGKILL)  # while it is writing the next ones
        # Lines it printed before the kill were committed too; a cut-off last line was not.
        for line in child.stdout.read().splitlines(keepends=True):
            if line.endswith("\n"):
                traj_id, episode = line.split()
                reported.append((int(traj_id), int(episode)))
    assert child.returncode == -signal.SIGKILL
    assert len(reported) >= 40, "the child did not get going"

    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    with ScoringBuffer(path) as buffer:
        for traj_id, episode in reported:
            assert buffer.is_answered(episode)
            assert [(e.teacher, e.score) for e in buffer.history(traj_id)] == [
                ("child", (episode % 21) / 2)
            ]
        # Every row is whole: each trajectory decodes, each score is one of the child's.
        for traj_id in range(1, len(buffer) + 1):
            got = buffer.trajectory(traj_id)
            assert got.states.shape == (100, 26) and got.actions.shape == (100, 4)
        assert len(buffer.unanswered()) <= 1  # at most the one added just before the kill
        assert buffer.num_scores_given == len(buffer) - len(buffer.unanswered())
        scored = buffer.scored()
        assert len(scored) >= len(reported)
        # The reopened buffer keeps working.
        new_id = buffer.add_trajectory(np.zeros((3, 26)), np.zeros((3, 4)))
        buffer.record_score(new_id, 1.0, "after")
        assert buffer.num_scores_given == len(scored) + 1


def test_a_scored_set_selects_trajectories_in_order_with_scores_kept_or_replaced() -> None:
    from custom_behaviors.reward_learning.scoring_records import ScoredSet

    states = [np.full((2, 3), i, np.float32) for i in range(4)]
    actions = [np.full((2, 1), -i, np.float32) for i in range(4)]
    scored = ScoredSet(np.arange(10, 14), states, actions, np.array([1.0, 2, 3, 4]), list("abcd"))
    picked = scored.select(np.array([3, 1]))
    assert picked.ids.tolist() == [13, 11] and picked.scores.tolist() == [4.0, 2.0]
    assert [s[0, 0] for s in picked.states] == [3, 1]
    assert [a[0, 0] for a in picked.actions] == [-3, -1]
    assert picked.teachers == ["d", "b"]
    noisy = scored.select(np.array([0, 2]), scores=np.array([9.0, 8, 7, 6]))
    assert noisy.scores.tolist() == [9.0, 7.0] and scored.scores.tolist() == [1.0, 2, 3, 4]
