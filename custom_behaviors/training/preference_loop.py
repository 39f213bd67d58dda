"""The PEBBLE baseline's loop: rounds of segment-pair queries instead of scores of episodes.

The same schedule and budget as scores (`ScoringSchedule`, counted in feedback items), so the
kind of feedback is the only difference; the stage switch reads a round's mean score, which
preferences do not have, so it stays in stage 1 (`--stage1-max-scores` still ends stage 1).
Nothing is asked during unsupervised pre-training; the first round comes at its end
(PEBBLE's first reward update). Each query is committed to SQLite before it is asked, each
answer as it is given; then the ensemble trains on every answered query. A round the teacher
raised in is finished first once it is fixed (`--resume`): the checkpoint written at the
failure keeps the episodes its unanswered queries cut their segments from.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.preferences import answer_queries, segment
from custom_behaviors.reward_learning.preference_buffer import PreferenceBuffer, Segment
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.segment_queries import choose_queries
from custom_behaviors.teacher import Teacher, TeacherFailed
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.rewards import LearnedReward, intent_source
from custom_behaviors.training.schedule import ScoringSchedule, episodes_left

EPISODE_POOL = 100  # B-Pref keeps its last 100 episodes to draw segments from (max_size=100)


class PreferenceLoop:
    """Preference rounds on the scoring schedule, ensemble updates after each."""

    feedback_kind = "preferences"

    def __init__(
        self,
        config: TrainConfig,
        teacher: Teacher,
        buffer: PreferenceBuffer,
        learned: LearnedReward,
        rng: np.random.Generator,
    ) -> None:
        self.config, self.teacher, self.buffer, self.learned = config, teacher, buffer, learned
        self.rng = rng
        self.episode_index = 0
        self.schedule = ScoringSchedule(
            config.stage1_scores,
            config.stage1_every,
            config.stage2_scores,
            config.stage2_every,
            stage2_switch=float("inf"),  # no scores to read: see the module docstring
            budget=config.max_feedback,
            stage1_max_scores=config.stage1_max_scores,
            pacing=config.stage2_pacing,  # stage 2 comes only by `stage1_max_scores` here
        )
        self.candidates: list[tuple[int, EpisodeRecord]] = []
        self.rounds = 0
        self.pretraining = config.pretrain_steps > 0  # the trainer ends it (`end_pretraining`)
        self.round_due = False  # the round at the end of pre-training
        # Unanswered queries of a round the teacher raised in: read from SQLite on first use.
        self._interrupted: list[tuple[int, tuple[EpisodeRecord, EpisodeRecord]]] | None = None
        self.fidelity_judge = intent_source(teacher)

    @property
    def feedback_used(self) -> int:
        return self.buffer.num_answers_given

    scores_used = 0  # DESIGN.md's metric counts scores; a preference run gives none

    def learned_return(self, record: EpisodeRecord) -> float:
        if not self.learned.trained:
            return 0.0
        return float(self.learned.model.predict_rewards(record.observations, record.actions).sum())

    def end_pretraining(self) -> None:
        """Pre-training is over: the next finished episode opens the first round."""
        self.pretraining, self.round_due = False, True

    def state_dict(self) -> dict[str, Any]:
        return {
            "episode_index": self.episode_index,
            "rng": self.rng.bit_generator.state,
            "schedule": self.schedule.state_dict(),
            "rounds": self.rounds,
            "pretraining": self.pretraining,
            "round_due": self.round_due,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.episode_index = int(state["episode_index"])
        self.rng.bit_generator.state = state["rng"]
        self.schedule.load_state_dict(state["schedule"])
        self.rounds = int(state["rounds"])
        self.pretraining, self.round_due = bool(state["pretraining"]), bool(state["round_due"])

    def next_unused_episode(self, index: int) -> int:
        """Past every episode a stored query took a segment from (they keep their numbers)."""
        last = self.buffer.last_episode()
        return index if last is None else max(index, last + 1)

    def on_episode(self, record: EpisodeRecord) -> tuple[dict[str, Any], dict[str, Any] | None]:
        """Take one finished episode. Returns its metrics, and a round's if one ran."""
        index = self.episode_index
        self.episode_index += 1
        self.candidates = [*self.candidates, (index, record)][-EPISODE_POOL:]
        metrics = {"episode": index, "learned_return": self.learned_return(record)}
        metrics["success"] = record.success
        if self.pretraining:
            return metrics, None
        left = episodes_left(self.config.total_steps, self.episode_index, len(record.actions))
        k = self.schedule.episode_finished(self.feedback_used, left)
        if self.round_due:
            self.round_due, self.schedule.episodes_since_round = False, 0
            k = min(self.config.stage1_scores, self.config.max_feedback - self.feedback_used)
        if k <= 0 and not self.interrupted_queries():
            return metrics, None
        return metrics, self.preference_round(max(k, 0))

    def interrupted_queries(self) -> list[tuple[int, tuple[EpisodeRecord, EpisodeRecord]]]:
        """Stored queries without an answer whose two episodes the loop still holds, with their
        segments: a round the teacher raised in (the checkpoint written then keeps its
        episodes). After a kill the episodes are gone, and those queries are never asked."""
        if self._interrupted is None:
            records, length = dict(self.candidates), self.config.segment_length
            self._interrupted = []
            for query_id in self.buffer.unanswered():
                (episode_a, start_a), (episode_b, start_b) = self.buffer.origins(query_id)
                if episode_a in records and episode_b in records:
                    pair = (
                        segment(records[episode_a], start_a, length),
                        segment(records[episode_b], start_b, length),
                    )
                    self._interrupted.append((query_id, pair))
        return self._interrupted

    def _arrays(self, rows: np.ndarray) -> tuple[np.ndarray, ...]:
        """(N, L, dim) states and actions of both sides of candidate rows."""
        length, out = self.config.segment_length, []
        for side in (0, 2):
            records = [self.candidates[int(r[side])][1] for r in rows]
            starts = [int(r[side + 1]) for r in rows]
            for key in ("observations", "actions"):
                out.append(
                    np.stack([getattr(e, key)[s : s + length] for e, s in zip(records, starts)])
                )
        return tuple(out)

    def preference_round(self, k: int) -> dict[str, Any]:
        """Ask k queries from the recent episodes, commit every answer, update the ensemble."""
        self.rounds += 1
        length = self.config.segment_length
        lengths = [len(record) for _, record in self.candidates]
        model = self.learned.model
        disagreement = (
            (lambda rows: model.disagreement(*self._arrays(rows)))
            if (self.learned.trained)
            else None
        )
        rows = (
            choose_queries(
                lengths, k, length, self.rng, self.config.preference_selection, disagreement
            )
            if k > 0
            else []
        )
        carried = self.interrupted_queries()
        self._interrupted = []
        ids, pairs = [query_id for query_id, _ in carried], [pair for _, pair in carried]
        for row in rows:
            sides = []
            for side in (0, 2):
                index, record = self.candidates[int(row[side])]
                start = int(row[side + 1])
                sides.append((index, start, segment(record, start, length)))
            ids.append(
                self.buffer.add_query(
                    self.rounds,
                    *(Segment(i, s, seg.observations, seg.actions) for i, s, seg in sides),
                )
            )
            pairs.append((sides[0][2], sides[1][2]))
        try:
            answer_queries(self.teacher, pairs, lambda n, answer: self._commit(ids[n], answer))
        except TeacherFailed as failure:
            raise TeacherFailed(
                f"{failure}. Every answer given before it is saved ({self.feedback_used} in "
                f"{self.buffer.path}); fix the teacher, then "
                f"`custom-behaviors train --resume {self.buffer.path.parent}`"
            ) from failure.__cause__
        answers = [events[-1].answer for events in map(self.buffer.history, ids) if events]
        metrics: dict[str, Any] = {
            "round": self.rounds,
            "queries": ids,
            "answers": answers,
            "scores_used": 0,
            "feedback_used": self.feedback_used,
            "feedback_kind": self.feedback_kind,
            "stage": self.schedule.stage,
        }
        fidelity = self.held_out_fidelity()
        if fidelity is not None:
            metrics["reward_fidelity"] = fidelity
        metrics.update(self.update_reward_model())
        return metrics

    def _commit(self, query_id: int, answer: float | None) -> None:
        self.buffer.record_answer(query_id, answer, self.teacher.name)  # validated there

    def held_out_fidelity(self) -> float | None:
        """Kendall tau between the ensemble's returns of the pool's episodes and the scripted
        teacher's noiseless scores of them (as the score loop reports it)."""
        if self.fidelity_judge is None or not self.learned.trained or len(self.candidates) < 3:
            return None
        records = [record for _, record in self.candidates[-max(self.schedule.every, 3) :]]
        returns = [self.learned_return(record) for record in records]
        return kendall_tau_b(np.array(returns), [self.fidelity_judge.score(r) for r in records])

    def update_reward_model(self) -> dict[str, float]:
        """Train the ensemble on every answered query; no-op with none."""
        answered = self.buffer.answered()
        if len(answered) < 1 or self.config.reward_updates == 0:
            return {}
        started = time.perf_counter()
        metrics = self.learned.update(answered, self.config.reward_updates, self.rng)
        metrics["reward_update_seconds"] = round(time.perf_counter() - started, 3)
        return metrics

    def close(self) -> None:
        self.buffer.close()
