"""What the scoring page shows, and the rules an answer must pass before SQLite stores it.

The state lives here and in the scoring buffer, never in the browser, so a closed tab or a
refresh loses nothing. The training thread opens a round and waits; the server's thread (one
event loop) answers requests, with its own connection to the SQLite file, committing each answer
as it is given. A repeated identical answer is a no-op; a changed one is only a revision.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from typing import Any

from custom_behaviors.human.progress import rerun_view, run_progress
from custom_behaviors.human.references import Reference
from custom_behaviors.human.workers import Renderer
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer

SCORE_RULE = "a score is a number from 0 to 10 in half points (e.g. 7.5)"


class PageError(Exception):
    """A refused request: its HTTP status and a message the page shows as it is."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status, self.message = status, message


def parse_answer(body: object) -> float | None:
    """The answer in a request body: {"score": 7.5} or {"skip": true}; None is a skip."""
    if not isinstance(body, dict):
        raise PageError(422, f"send a JSON object such as {{'score': 7.5}}, got {body!r}")
    if body.get("skip") is True:
        return None
    value = body.get("score")
    if isinstance(value, bool) or not isinstance(value, Real):
        raise PageError(422, f"{SCORE_RULE}, got {value!r}")
    score = float(value)
    if not math.isfinite(score) or not 0.0 <= score <= 10.0 or score * 2 != round(score * 2):
        raise PageError(422, f"{SCORE_RULE}, got {value!r}")
    return score


def parse_id(body: dict[str, Any], key: str) -> int:
    value = body.get(key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise PageError(422, f"{key!r} must be a whole number, got {value!r}")
    return value


@dataclass
class OpenRound:
    number: int
    trajectory_ids: list[int]
    episode_index: dict[int, int]
    references: dict[int, list[Reference]]
    switch_to_stage2: Callable[[], None]
    done: threading.Event = field(default_factory=threading.Event)
    # A round asked again (`--recheck-scores`): its episodes were answered before, and each
    # counts as answered here once it has more answers than `answers_before` or was passed.
    again: bool = False
    answers_before: dict[int, int] = field(default_factory=dict)
    passed: set[int] = field(default_factory=set)  # skipped when asked again: the first stands


def _answer_json(score: float | None) -> dict[str, Any]:
    return {"skip": True} if score is None else {"score": score}


class PageState:
    """One run's page. `open_round` and `round_done` from the training thread, the rest from
    the server's thread."""

    def __init__(self, run_dir: Path, teacher: str, renderer: Renderer, host: str) -> None:
        self.run_dir, self.teacher, self.renderer, self.host = run_dir, teacher, renderer, host
        self._lock = threading.Lock()
        self._round: OpenRound | None = None
        self._local = threading.local()  # a connection per thread: SQLite's own rule
        self._episode_index: dict[int, int | None] = {}
        self.stage = 1
        self.last_answered: int | None = None
        self.eval_videos: list[str] = []
        self.render_waits: list[dict[str, float | bool | None]] = []  # per round: videos, s

    # The training thread

    def open_round(self, scoring: OpenRound) -> None:
        with self._lock:
            self._round = scoring

    def round_done(self) -> threading.Event:
        assert self._round is not None
        return self._round.done

    # The server's thread

    @property
    def db(self) -> ScoringBuffer:
        """The server thread's own connection to the run's scoring buffer."""
        if getattr(self._local, "db", None) is None:
            self._local.db = ScoringBuffer(self.run_dir / "scores.sqlite")
        return self._local.db

    def _known(self, trajectory_id: int) -> bool:
        return 1 <= trajectory_id <= len(self.db)

    def _current(self, trajectory_id: int) -> tuple[bool, float | None]:
        events = self.db.history(trajectory_id)
        return (bool(events), events[-1].score if events else None)

    def submit(self, body: dict[str, Any]) -> dict[str, Any]:
        """The open round's answer about one of its episodes; idempotent."""
        answer = parse_answer(body)
        trajectory_id, number = parse_id(body, "trajectory_id"), parse_id(body, "round")
        with self._lock:
            scoring = self._round
        if scoring is None or scoring.number != number:
            now = "no round is open" if scoring is None else f"round {scoring.number} is open"
            raise PageError(
                409, f"round {number} is over ({now}); reload, or revise it from the list"
            )
        if trajectory_id not in scoring.trajectory_ids:
            if self._known(trajectory_id):
                raise PageError(409, f"episode {trajectory_id} is not in round {number}; revise it")
            raise PageError(404, f"no episode with id {trajectory_id} in this run")
        if self._answered_in(scoring, trajectory_id):
            current = self._current(trajectory_id)[1]
            repeat = answer is None if trajectory_id in scoring.passed else current == answer
            if repeat:
                return {"stored": False, "message": "already stored"}
            raise PageError(
                409, f"episode {trajectory_id} is already answered ({current}); use Revise"
            )
        if not scoring.again:
            self.db.record_score(trajectory_id, answer, self.teacher)  # (so the round was open)
        elif answer is None:
            scoring.passed.add(trajectory_id)  # passing is not a new judgement
        else:
            # A repeat of the first answer is stored too: it is a judgement made again.
            self.db.revise_score(trajectory_id, answer, self.teacher)
        self.last_answered = trajectory_id
        self._close_if_answered(scoring)
        return {"stored": True}

    def _close_if_answered(self, scoring: OpenRound | None) -> None:
        if scoring is None:
            return
        if all(self._answered_in(scoring, t) for t in scoring.trajectory_ids):
            scoring.done.set()  # training goes on

    def _answered_in(self, scoring: OpenRound, trajectory_id: int) -> bool:
        """Whether the open round has its answer about the episode."""
        if not scoring.again:
            return self._current(trajectory_id)[0]
        before = scoring.answers_before.get(trajectory_id, 0)
        return trajectory_id in scoring.passed or len(self.db.history(trajectory_id)) > before

    def revise(self, body: dict[str, Any]) -> dict[str, Any]:
        """A new answer about an episode answered before; every revision stays in history."""
        answer = parse_answer(body)
        trajectory_id = parse_id(body, "trajectory_id")
        if not self._known(trajectory_id):
            raise PageError(404, f"no episode with id {trajectory_id} in this run")
        answered, current = self._current(trajectory_id)
        if not answered:
            raise PageError(409, f"episode {trajectory_id} has no answer yet; score it first")
        if current == answer:
            return {"stored": False, "message": "already stored"}
        self.db.revise_score(trajectory_id, answer, self.teacher)
        self.last_answered = trajectory_id
        with self._lock:
            scoring = self._round
        self._close_if_answered(scoring)  # a round asked again takes a revision from the list
        return {"stored": True}

    def switch_stage(self) -> dict[str, Any]:
        with self._lock:
            scoring = self._round
        if scoring is None:
            raise PageError(409, "the schedule can be switched once the first round is open")
        scoring.switch_to_stage2()
        self.stage = 2
        return {"stage": 2}

    def _answers_before(self, scoring: OpenRound, trajectory_id: int) -> list[float | None]:
        events = self.db.history(trajectory_id)[: scoring.answers_before.get(trajectory_id, 0)]
        return [event.score for event in events]

    def _video(self, name: str) -> str | None:
        return f"/videos/{name}.mp4" if self.renderer.ready(name) else None

    def _index(self, trajectory_id: int) -> int | None:
        if trajectory_id not in self._episode_index:
            self._episode_index[trajectory_id] = self.db.trajectory(trajectory_id).episode_index
        return self._episode_index[trajectory_id]

    def snapshot(self) -> dict[str, Any]:
        """Everything the page draws, as JSON."""
        with self._lock:
            scoring = self._round
        answers = {t: self._current(t) for t in range(1, len(self.db) + 1)}
        shown = None
        if scoring is not None:
            shown = {
                "number": scoring.number,
                "waiting": not scoring.done.is_set(),
                "again": scoring.again,
                "episodes": [
                    {
                        "trajectory_id": t,
                        "episode_index": scoring.episode_index[t],
                        "video": self._video(f"traj_{t}"),
                        "render_error": self.renderer.error(f"traj_{t}"),
                        "answer": (
                            _answer_json(answers[t][1]) if self._answered_in(scoring, t) else None
                        ),
                        # Asked again: its answers when the round opened, oldest first.
                        "earlier_answers": [
                            _answer_json(score) for score in self._answers_before(scoring, t)
                        ],
                        "references": [
                            {**vars(r), "video": self._video(f"traj_{r.trajectory_id}")}
                            for r in scoring.references.get(t, [])
                        ],
                    }
                    for t in scoring.trajectory_ids
                ],
            }
        scored = [
            {
                "trajectory_id": t,
                "episode_index": self._index(t),
                **_answer_json(current),
                "video": self._video(f"traj_{t}"),
            }
            for t, (answered, current) in sorted(answers.items(), reverse=True)
            if answered
        ]
        return {
            "round": shown,
            "scored": scored,
            "last_answered": self.last_answered,
            "progress": run_progress(self.run_dir, self.db.num_scores_given, self.stage),
            "eval_videos": [v for v in (self._video(n) for n in self.eval_videos) if v],
            "rerun": rerun_view(self.run_dir, self.host),
            "render_waits": self.render_waits[-5:],
        }
