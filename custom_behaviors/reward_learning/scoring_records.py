"""The scoring buffer's file format: its SQLite schema, and the records it hands out.

Kept apart from `scoring_buffer` (the reading and writing) so that code which only passes
trajectories and scores around, such as the reward model, need not know about SQLite.
"""

from __future__ import annotations

import json
from typing import Any, NamedTuple

import numpy as np

FORMAT_NAME = "custom-behaviors scoring buffer"
FORMAT_VERSION = 1

SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE trajectories (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    episode_index INTEGER UNIQUE,
    num_steps INTEGER NOT NULL,
    states BLOB NOT NULL, states_dtype TEXT NOT NULL, states_shape TEXT NOT NULL,
    actions BLOB NOT NULL, actions_dtype TEXT NOT NULL, actions_shape TEXT NOT NULL,
    metadata TEXT NOT NULL,
    created_at REAL NOT NULL
);
CREATE TABLE score_events (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    trajectory_id INTEGER NOT NULL REFERENCES trajectories(id),
    teacher TEXT NOT NULL,
    score REAL CHECK (score IS NULL OR (score >= 0.0 AND score <= 10.0)),
    timestamp REAL NOT NULL
);
CREATE INDEX score_events_by_trajectory ON score_events (trajectory_id, seq);
"""

# The latest event of each trajectory that has one.
LATEST = """
SELECT e.trajectory_id, e.teacher, e.score FROM score_events e
WHERE e.seq = (SELECT MAX(seq) FROM score_events WHERE trajectory_id = e.trajectory_id)
"""


class Trajectory(NamedTuple):
    """One stored trajectory of T steps."""

    id: int
    states: np.ndarray  # (T, obs_dim) float32
    actions: np.ndarray  # (T, act_dim) float32
    episode_index: int | None
    metadata: dict[str, Any]


class ScoreEvent(NamedTuple):
    """One answer of a teacher about one trajectory."""

    seq: int  # order of all events in this buffer, increasing
    trajectory_id: int
    teacher: str
    score: float | None  # 0-10, None for a skip
    timestamp: float  # seconds since the Unix epoch


class ScoredSet(NamedTuple):
    """The trajectories whose current answer is a score (skipped and unscored left out)."""

    ids: np.ndarray  # (N,) int64 trajectory ids, increasing
    states: list[np.ndarray]  # N arrays (T_n, obs_dim) float32
    actions: list[np.ndarray]  # N arrays (T_n, act_dim) float32
    scores: np.ndarray  # (N,) float64, current score on 0-10
    teachers: list[str]  # N names, the teacher who gave each current score

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    def select(self, index: np.ndarray, scores: np.ndarray | None = None) -> ScoredSet:
        """The trajectories at `index`, in that order; `scores`, if given, replaces the scores
        (one per trajectory of this set, indexed the same way)."""
        index = np.asarray(index, dtype=np.int64)
        return ScoredSet(
            ids=self.ids[index],
            states=[self.states[i] for i in index],
            actions=[self.actions[i] for i in index],
            scores=(self.scores if scores is None else np.asarray(scores, np.float64))[index],
            teachers=[self.teachers[i] for i in index],
        )


def as_steps(array: np.ndarray, name: str) -> np.ndarray:
    out = np.ascontiguousarray(array, dtype=np.float32)
    if out.ndim != 2 or out.shape[0] < 1:
        raise ValueError(f"{name} must have shape (T, dim) with T >= 1, got {out.shape}")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite; it holds NaN or inf")
    return out


def decode(blob: bytes, dtype: str, shape: str) -> np.ndarray:
    return np.frombuffer(blob, dtype=np.dtype(dtype)).reshape(json.loads(shape)).copy()
