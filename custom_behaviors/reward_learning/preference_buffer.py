"""Preference queries and every answer to them, in the scoring buffer's SQLite file.

`--feedback preferences` keeps its queries beside the scores, in RUN/scores.sqlite, with the
same guarantees: a query (its two segments' states and actions, where they came from) is
committed before the teacher is asked, each answer in its own transaction as it is given (WAL
journal, synchronous=FULL), and answers are events, never overwritten: a query's current
answer is its latest event, revisions and skips stay in its history.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from custom_behaviors.errors import UserError
from custom_behaviors.preferences import validate_preference
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.reward_learning.scoring_records import as_steps, decode
from custom_behaviors.reward_learning.sqlite_file import (
    SqliteFile,
    connect,
    run_script,
    set_pragmas,
)

SCHEMA = """
CREATE TABLE IF NOT EXISTS preference_queries (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    round INTEGER NOT NULL,
    episode_a INTEGER NOT NULL, start_a INTEGER NOT NULL,
    episode_b INTEGER NOT NULL, start_b INTEGER NOT NULL,
    states_a BLOB NOT NULL, actions_a BLOB NOT NULL,
    states_b BLOB NOT NULL, actions_b BLOB NOT NULL,
    shapes TEXT NOT NULL,
    created_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS preference_events (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    query_id INTEGER NOT NULL REFERENCES preference_queries(id),
    teacher TEXT NOT NULL,
    answer REAL CHECK (answer IS NULL OR answer IN (0.0, 0.5, 1.0)),
    timestamp REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS preference_events_by_query ON preference_events (query_id, seq);
"""

LATEST = """
SELECT e.query_id, e.answer FROM preference_events e
WHERE e.seq = (SELECT MAX(seq) FROM preference_events WHERE query_id = e.query_id)
"""


class Segment(NamedTuple):
    """One side of a query: steps [start, start + L) of a training episode."""

    episode_index: int
    start: int
    states: np.ndarray  # (L, obs_dim) float32
    actions: np.ndarray  # (L, act_dim) float32


class PreferenceEvent(NamedTuple):
    seq: int
    query_id: int
    teacher: str
    answer: float | None  # 0 (a), 0.5 (equal), 1 (b); None for a skip
    timestamp: float


class PreferenceSet(NamedTuple):
    """The queries whose current answer is not a skip: what the reward ensemble trains on."""

    ids: np.ndarray  # (N,) query ids, increasing
    states_a: np.ndarray  # (N, L, obs_dim)
    actions_a: np.ndarray  # (N, L, act_dim)
    states_b: np.ndarray
    actions_b: np.ndarray
    labels: np.ndarray  # (N,) probability that b is preferred: 0, 0.5 or 1

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    @property
    def states(self) -> list[np.ndarray]:
        """Every segment's states, a sides first (for the reward scaling's statistics)."""
        return [*self.states_a, *self.states_b]

    @property
    def actions(self) -> list[np.ndarray]:
        return [*self.actions_a, *self.actions_b]


class PreferenceBuffer(SqliteFile):
    """Preference queries in the scoring buffer's file (made or checked by ScoringBuffer)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        ScoringBuffer(self.path).close()  # creates the file, or refuses one that is not ours
        self._conn = connect(self.path)
        try:
            set_pragmas(self._conn)
            with self._transaction():
                run_script(self._conn, SCHEMA)
        except BaseException:
            self._conn.close()
            raise

    def add_query(self, round_number: int, a: Segment, b: Segment) -> int:
        """Store one query, committed at once, unanswered; returns its id."""
        arrays = [as_steps(x, name) for x, name in ((a.states, "states"), (a.actions, "actions"))]
        arrays += [as_steps(x, name) for x, name in ((b.states, "states"), (b.actions, "actions"))]
        if arrays[0].shape != arrays[2].shape or arrays[1].shape != arrays[3].shape:
            raise ValueError("the two segments of a query must have the same shapes")
        shapes = json.dumps({"states": list(arrays[0].shape), "actions": list(arrays[1].shape)})
        with self._transaction():
            cursor = self._conn.execute(
                "INSERT INTO preference_queries (round, episode_a, start_a, episode_b, start_b, "
                "states_a, actions_a, states_b, actions_b, shapes, created_at) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    int(round_number),
                    int(a.episode_index),
                    int(a.start),
                    int(b.episode_index),
                    int(b.start),
                    *(x.tobytes() for x in arrays),
                    shapes,
                    time.time(),
                ),
            )
        return int(cursor.lastrowid)

    def _append(self, query_id: int, answer: object, teacher: str, *, revising: bool) -> None:
        if not isinstance(teacher, str) or not teacher:
            raise UserError(f"an answer needs the name of the teacher who gave it, got {teacher!r}")
        value = validate_preference(teacher, answer)
        with self._transaction():
            known = self._conn.execute(
                "SELECT 1 FROM preference_queries WHERE id = ?", (int(query_id),)
            ).fetchone()
            if known is None:
                raise UserError(f"no preference query with id {query_id} in {self.path}")
            answered = self._conn.execute(
                "SELECT 1 FROM preference_events WHERE query_id = ? LIMIT 1", (int(query_id),)
            ).fetchone()
            if bool(answered) != revising:
                raise UserError(
                    f"preference query {query_id} "
                    + ("has no answer to revise" if revising else "already has an answer")
                )
            self._conn.execute(
                "INSERT INTO preference_events (query_id, teacher, answer, timestamp) "
                "VALUES (?, ?, ?, ?)",
                (int(query_id), teacher, value, time.time()),
            )

    def record_answer(self, query_id: int, answer: float | None, teacher: str) -> None:
        """The first answer to a query, committed before this returns; a bad one stores nothing."""
        self._append(query_id, answer, teacher, revising=False)

    def revise_answer(self, query_id: int, answer: float | None, teacher: str) -> None:
        """Replace a query's current answer; the old one stays in `history`."""
        self._append(query_id, answer, teacher, revising=True)

    def history(self, query_id: int) -> list[PreferenceEvent]:
        rows = self._conn.execute(
            "SELECT seq, query_id, teacher, answer, timestamp FROM preference_events "
            "WHERE query_id = ? ORDER BY seq",
            (int(query_id),),
        ).fetchall()
        return [PreferenceEvent(*row) for row in rows]

    def unanswered(self) -> list[int]:
        """Ids of queries with no answer yet (a run stopped mid-round)."""
        rows = self._conn.execute(
            "SELECT id FROM preference_queries WHERE id NOT IN "
            "(SELECT query_id FROM preference_events) ORDER BY id"
        ).fetchall()
        return [row[0] for row in rows]

    def origins(self, query_id: int) -> tuple[tuple[int, int], tuple[int, int]]:
        """Where a query's two segments came from: (episode index, start step) of a, then b."""
        row = self._conn.execute(
            "SELECT episode_a, start_a, episode_b, start_b FROM preference_queries WHERE id = ?",
            (int(query_id),),
        ).fetchone()
        if row is None:
            raise UserError(f"no preference query with id {query_id} in {self.path}")
        return (int(row[0]), int(row[1])), (int(row[2]), int(row[3]))

    def __len__(self) -> int:
        return int(self._conn.execute("SELECT COUNT(*) FROM preference_queries").fetchone()[0])

    @property
    def num_answers_given(self) -> int:
        """Feedback used: answers that are not skips, revisions included (as scores count)."""
        query = "SELECT COUNT(*) FROM preference_events WHERE answer IS NOT NULL"
        return int(self._conn.execute(query).fetchone()[0])

    def last_episode(self) -> int | None:
        """The latest training episode any stored query took a segment from."""
        row = self._conn.execute(
            "SELECT MAX(MAX(episode_a, episode_b)) FROM preference_queries"
        ).fetchone()
        return row[0]

    def answered(self) -> PreferenceSet:
        """Every query whose current answer is 0, 0.5 or 1, by increasing id."""
        rows = self._conn.execute(
            "SELECT q.id, q.states_a, q.actions_a, q.states_b, q.actions_b, q.shapes, "
            f"latest.answer FROM ({LATEST}) latest JOIN preference_queries q "
            "ON q.id = latest.query_id WHERE latest.answer IS NOT NULL ORDER BY q.id"
        ).fetchall()
        sides: list[list[np.ndarray]] = [[], [], [], []]
        for row in rows:
            shapes = json.loads(row[5])
            for side, blob in enumerate(row[1:5]):
                shape = shapes["states" if side % 2 == 0 else "actions"]
                sides[side].append(decode(blob, "<f4", json.dumps(shape)))
        stack = [np.stack(side) if side else np.zeros((0, 0, 0), np.float32) for side in sides]
        return PreferenceSet(
            np.asarray([row[0] for row in rows], dtype=np.int64),
            *stack,
            np.asarray([row[6] for row in rows], dtype=np.float64),
        )
