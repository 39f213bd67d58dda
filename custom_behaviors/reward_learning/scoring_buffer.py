"""The scoring buffer D: whole trajectories, the teacher's scores of them, and every revision.

One SQLite file (the training loop keeps it at RUN_DIR/scores.sqlite), self-contained: the
state and action arrays are stored as BLOBs with their dtype and shape. A person's scores are
the most expensive data in the system, so every score is committed in its own transaction as
it is given (WAL journal, synchronous=FULL): a process killed at any moment loses no
committed score and leaves no half-written row.

Scores are never overwritten: each answer is an event (trajectory, teacher, score or NULL for
a skip, time, sequence number); a trajectory's current score is its latest event.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.scoring_records import (
    FORMAT_NAME,
    FORMAT_VERSION,
    LATEST,
    SCHEMA,
    ScoredSet,
    ScoreEvent,
    Trajectory,
    as_steps,
    decode,
)
from custom_behaviors.reward_learning.sqlite_file import (
    SqliteFile,
    connect,
    run_script,
    set_pragmas,
)
from custom_behaviors.teacher import validate_score

__all__ = ["ScoreEvent", "ScoredSet", "ScoringBuffer", "Trajectory"]


class ScoringBuffer(SqliteFile):
    """The scoring buffer D in one SQLite file; a new file is created, an existing one reopened.

    Use as a context manager, or call `close()`.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise UserError(f"scoring buffer path {self.path} is a folder; give a file path")
        if not self.path.parent.is_dir():
            raise UserError(f"the folder of the scoring buffer {self.path} does not exist")
        self._conn = connect(self.path)
        try:
            tables = {r[0] for r in self._conn.execute("SELECT name FROM sqlite_master")}
            if tables:
                self._check_format(tables)
            set_pragmas(self._conn)
            if not tables:  # a new file, or one left empty by a run killed while creating it
                with self._transaction():
                    run_script(self._conn, SCHEMA)
                    self._conn.executemany(
                        "INSERT INTO meta VALUES (?, ?)",
                        [("format", FORMAT_NAME), ("version", str(FORMAT_VERSION))],
                    )
        except sqlite3.DatabaseError as error:
            self._conn.close()
            raise UserError(
                f"{self.path} is not a scoring buffer (SQLite: {error}); give the path of a new "
                f"file or of a scores.sqlite written by custom-behaviors"
            ) from None
        except BaseException:
            self._conn.close()
            raise

    def _check_format(self, tables: set[str]) -> None:
        meta = (
            dict(self._conn.execute("SELECT key, value FROM meta").fetchall())
            if "meta" in tables
            else {}
        )
        if meta.get("format") != FORMAT_NAME:
            raise UserError(
                f"{self.path} is an SQLite file but not a custom-behaviors scoring buffer "
                f"(tables: {sorted(tables)}); give the path of a new file or of a scores.sqlite"
            )
        if meta.get("version") != str(FORMAT_VERSION):
            raise UserError(
                f"{self.path} is a scoring buffer of format version {meta.get('version')}; "
                f"this custom-behaviors reads version {FORMAT_VERSION}"
            )

    # Trajectories

    def add_trajectory(
        self,
        states: np.ndarray,
        actions: np.ndarray,
        metadata: Mapping[str, Any] | None = None,
        *,
        episode_index: int | None = None,
    ) -> int:
        """Store one trajectory, committed at once; returns its id.

        states: (T, obs_dim), actions: (T, act_dim), both stored as float32. metadata: a
        JSON-serialisable dict. episode_index: the training loop's episode number, unique in
        the buffer, so a resumed run can tell which episodes were already asked about.
        """
        states = as_steps(states, "states")
        actions = as_steps(actions, "actions")
        if states.shape[0] != actions.shape[0]:
            raise ValueError(
                f"states have {states.shape[0]} steps but actions {actions.shape[0]}; "
                "a trajectory needs one action per state"
            )
        try:
            metadata_json = json.dumps(dict(metadata or {}), sort_keys=True, allow_nan=False)
        except (TypeError, ValueError) as error:
            raise ValueError(f"trajectory metadata must be JSON-serialisable: {error}") from None
        with self._transaction():
            first = self._conn.execute(
                "SELECT states_shape, actions_shape FROM trajectories ORDER BY id LIMIT 1"
            ).fetchone()
            if first is not None:
                obs_dim, act_dim = json.loads(first[0])[1], json.loads(first[1])[1]
                if (states.shape[1], actions.shape[1]) != (obs_dim, act_dim):
                    raise UserError(
                        f"{self.path} holds trajectories with obs_dim {obs_dim} and act_dim "
                        f"{act_dim}; this one has {states.shape[1]} and {actions.shape[1]}. "
                        "Use a new run folder for another robot or task."
                    )
            if episode_index is not None:
                row = self._conn.execute(
                    "SELECT id FROM trajectories WHERE episode_index = ?", (int(episode_index),)
                ).fetchone()
                if row is not None:
                    raise ValueError(f"episode {episode_index} is already trajectory {row[0]}")
            cursor = self._conn.execute(
                "INSERT INTO trajectories (episode_index, num_steps, states, states_dtype, "
                "states_shape, actions, actions_dtype, actions_shape, metadata, created_at) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    None if episode_index is None else int(episode_index),
                    states.shape[0],
                    states.tobytes(),
                    states.dtype.str,
                    json.dumps(list(states.shape)),
                    actions.tobytes(),
                    actions.dtype.str,
                    json.dumps(list(actions.shape)),
                    metadata_json,
                    time.time(),
                ),
            )
        return int(cursor.lastrowid)

    def trajectory(self, traj_id: int) -> Trajectory:
        """The stored trajectory `traj_id`, arrays exactly as written."""
        row = self._conn.execute(
            "SELECT id, states, states_dtype, states_shape, actions, actions_dtype, "
            "actions_shape, episode_index, metadata FROM trajectories WHERE id = ?",
            (int(traj_id),),
        ).fetchone()
        if row is None:
            raise self._unknown(traj_id)
        return Trajectory(
            id=row[0],
            states=decode(row[1], row[2], row[3]),
            actions=decode(row[4], row[5], row[6]),
            episode_index=row[7],
            metadata=json.loads(row[8]),
        )

    def __len__(self) -> int:
        """Number of stored trajectories, scored or not."""
        return int(self._conn.execute("SELECT COUNT(*) FROM trajectories").fetchone()[0])

    def _unknown(self, traj_id: int) -> UserError:
        return UserError(f"no trajectory with id {traj_id} in {self.path} ({len(self)} stored)")

    # Scores

    def _append_event(self, traj_id: int, score: object, teacher: str, *, revising: bool) -> None:
        if not isinstance(teacher, str) or not teacher:
            raise UserError(f"a score needs the name of the teacher who gave it, got {teacher!r}")
        value = validate_score(teacher, score)
        with self._transaction():
            if (
                self._conn.execute(
                    "SELECT 1 FROM trajectories WHERE id = ?", (int(traj_id),)
                ).fetchone()
                is None
            ):
                raise self._unknown(traj_id)
            answered = (
                self._conn.execute(
                    "SELECT 1 FROM score_events WHERE trajectory_id = ? LIMIT 1", (int(traj_id),)
                ).fetchone()
                is not None
            )
            if answered and not revising:
                raise UserError(
                    f"trajectory {traj_id} already has an answer; use revise_score to change it"
                )
            if revising and not answered:
                raise UserError(
                    f"trajectory {traj_id} has no answer to revise; use record_score first"
                )
            self._conn.execute(
                "INSERT INTO score_events (trajectory_id, teacher, score, timestamp) "
                "VALUES (?, ?, ?, ?)",
                (int(traj_id), teacher, value, time.time()),
            )

    def record_score(self, traj_id: int, score: float | None, teacher: str) -> None:
        """The first answer about `traj_id`: a score in [0, 10], or None to skip.

        Committed before this returns. A bad score raises UserError and stores nothing; so
        does a second answer (that is a revision: `revise_score`).
        """
        self._append_event(traj_id, score, teacher, revising=False)

    def revise_score(self, traj_id: int, score: float | None, teacher: str) -> None:
        """Replace the current answer about `traj_id`; the old one stays in `history`."""
        self._append_event(traj_id, score, teacher, revising=True)

    def history(self, traj_id: int) -> list[ScoreEvent]:
        """Every answer about `traj_id`, oldest first; the last one is current."""
        if (
            self._conn.execute(
                "SELECT 1 FROM trajectories WHERE id = ?", (int(traj_id),)
            ).fetchone()
            is None
        ):
            raise self._unknown(traj_id)
        rows = self._conn.execute(
            "SELECT seq, trajectory_id, teacher, score, timestamp FROM score_events "
            "WHERE trajectory_id = ? ORDER BY seq",
            (int(traj_id),),
        ).fetchall()
        return [ScoreEvent(*row) for row in rows]

    def is_answered(self, episode_index: int) -> bool:
        """Whether the trajectory of that episode has a score or a skip on record."""
        row = self._conn.execute(
            "SELECT 1 FROM trajectories t JOIN score_events e ON e.trajectory_id = t.id "
            "WHERE t.episode_index = ? LIMIT 1",
            (int(episode_index),),
        ).fetchone()
        return row is not None

    def trajectory_of(self, episode_index: int) -> int | None:
        """The id of the trajectory stored for that episode, or None."""
        row = self._conn.execute(
            "SELECT id FROM trajectories WHERE episode_index = ?", (int(episode_index),)
        ).fetchone()
        return None if row is None else int(row[0])

    def unanswered(self) -> list[int]:
        """Ids of stored trajectories with no answer yet (e.g. a run stopped mid-question)."""
        rows = self._conn.execute(
            "SELECT id FROM trajectories WHERE id NOT IN "
            "(SELECT trajectory_id FROM score_events) ORDER BY id"
        ).fetchall()
        return [row[0] for row in rows]

    @property
    def num_scores_given(self) -> int:
        """The metric 'scores used': score events that are not skips, revisions included."""
        query = "SELECT COUNT(*) FROM score_events WHERE score IS NOT NULL"
        return int(self._conn.execute(query).fetchone()[0])

    def num_scored_more_than_once(self) -> tuple[int, int]:
        """(trajectories with a score, those scored more than once: asked again or revised)."""
        counts = self._conn.execute(
            "SELECT COUNT(*), COALESCE(SUM(n > 1), 0) FROM (SELECT COUNT(*) AS n FROM "
            "score_events WHERE score IS NOT NULL GROUP BY trajectory_id)"
        ).fetchone()
        return int(counts[0]), int(counts[1])

    def scored(self) -> ScoredSet:
        """Every trajectory whose current answer is a score, by increasing id."""
        rows = self._conn.execute(
            "SELECT t.id, t.states, t.states_dtype, t.states_shape, t.actions, t.actions_dtype, "
            f"t.actions_shape, latest.score, latest.teacher FROM ({LATEST}) latest "
            "JOIN trajectories t ON t.id = latest.trajectory_id "
            "WHERE latest.score IS NOT NULL ORDER BY t.id"
        ).fetchall()
        return ScoredSet(
            ids=np.asarray([r[0] for r in rows], dtype=np.int64),
            states=[decode(r[1], r[2], r[3]) for r in rows],
            actions=[decode(r[4], r[5], r[6]) for r in rows],
            scores=np.asarray([r[7] for r in rows], dtype=np.float64),
            teachers=[r[8] for r in rows],
        )
