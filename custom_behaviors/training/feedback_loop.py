"""The interactive loop: choose episodes, ask the teacher, store the scores, learn the reward.

Independent of the RL library: it sees finished episodes and returns what happened. A round's
episodes are stored in SQLite first, unanswered, then the teacher answers the round; every
answer is validated and committed before anything else uses it, so a run killed mid-round
keeps the round's episodes and `--resume` asks a person only about the unanswered ones (and a
script too, when the round ended because it raised).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reward_learning.query_selection import select_queries
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_ensemble import RewardEnsemble
from custom_behaviors.reward_learning.reward_model import RewardModel
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import RoundEpisode, ScoringRound, Teacher, TeacherFailed
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.rewards import LearnedReward, intent_source
from custom_behaviors.training.schedule import ScoringSchedule, episodes_left
from custom_behaviors.training.score_recheck import AGREE_POINTS, MAX_ASKS, surprising


class FeedbackLoop:
    """Scoring rounds on a schedule, reward-model updates after each.

    Args:
        first_episode: index the next finished episode gets (a resumed run continues).
    """

    def __init__(
        self,
        config: TrainConfig,
        teacher: Teacher,
        buffer: ScoringBuffer,
        learned: LearnedReward,
        rng: np.random.Generator,
        first_episode: int = 0,
    ) -> None:
        self.config = config
        self.teacher = teacher
        self.buffer = buffer
        self.learned = learned
        self.rng = rng
        self.episode_index = first_episode
        self.schedule = ScoringSchedule(
            config.stage1_scores,
            config.stage1_every,
            config.stage2_scores,
            config.stage2_every,
            config.stage2_switch,
            budget=config.max_feedback if config.reward == "learned" else 0,
            stage1_max_scores=config.stage1_max_scores,
            pacing=config.stage2_pacing,
        )
        self.candidates: list[tuple[int, EpisodeRecord]] = []
        self.rounds = 0  # scoring rounds so far, resumed runs included
        self._interrupted: list[RoundEpisode] | None = None  # read from SQLite on first use
        # A scripted teacher (without its noise) can score episodes nobody asked about, for free:
        # it measures how well r_theta ranks episodes it never trained on.
        self.fidelity_judge = intent_source(teacher)

    @property
    def model(self) -> RewardModel | RewardEnsemble:
        return self.learned.model

    feedback_kind = "scores"
    pretraining = False  # unsupervised pre-training is the preference loop's (PEBBLE)

    @property
    def scores_used(self) -> int:
        return self.buffer.num_scores_given

    @property
    def feedback_used(self) -> int:
        """Feedback items used (the budget's unit): here, scores."""
        return self.scores_used

    def next_unused_episode(self, index: int) -> int:
        """Past every episode in the scoring buffer: ones stored after the checkpoint keep
        their numbers, so new ones start past them."""
        stored = [self.buffer.trajectory(i).episode_index for i in range(1, len(self.buffer) + 1)]
        return max([index, *[(e or 0) + 1 for e in stored]])

    def close(self) -> None:
        self.buffer.close()

    def learned_return(self, record: EpisodeRecord) -> float:
        if not self.learned.trained:
            return 0.0
        return float(self.model.predict_rewards(record.observations, record.actions).sum())

    def state_dict(self) -> dict[str, Any]:
        """The loop's own progress for a checkpoint: scores live in SQLite, r_theta in its file."""
        return {
            "episode_index": self.episode_index,
            "rng": self.rng.bit_generator.state,
            "schedule": self.schedule.state_dict(),
            "rounds": self.rounds,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.episode_index = int(state["episode_index"])
        self.rng.bit_generator.state = state["rng"]
        self.schedule.load_state_dict(state["schedule"])
        self.rounds = int(state.get("rounds", 0))  # checkpoints before rounds were counted

    def on_episode(self, record: EpisodeRecord) -> tuple[dict[str, Any], dict[str, Any] | None]:
        """Take one finished episode. Returns its metrics, and a scoring round's if one ran."""
        index = self.episode_index
        self.episode_index += 1
        self.candidates.append((index, record))
        self.candidates = self.candidates[-self._pool_size(max_every=True) :]
        episode_metrics: dict[str, Any] = {
            "episode": index,
            "learned_return": self.learned_return(record),
            "success": record.success,
        }
        left = episodes_left(self.config.total_steps, self.episode_index, len(record.actions))
        to_score = self.schedule.episode_finished(self.scores_used, left)
        if to_score == 0 and not self.interrupted_round():
            return episode_metrics, None
        round_metrics = self.scoring_round(to_score)
        return episode_metrics, round_metrics

    def _pool_size(self, max_every: bool = False) -> int:
        """Episodes a round chooses from: those since the last round (the paper's), or, with
        `query_pool`, at least the last `query_pool` not yet answered. A wider pool gives k-means
        more varied episodes to pick from when the ones of a round are near-identical."""
        every = (
            max(self.config.stage1_every, self.config.stage2_every)
            if max_every
            else self.schedule.every
        )
        return max(every, self.config.query_pool)

    def scoring_round(self, k: int) -> dict[str, Any]:
        """Score k of the episodes since the last round, then update the reward model.

        The k are stored in the scoring buffer first, unanswered, with any a killed round left
        unanswered for an interactive teacher ahead of them; then the teacher answers them all
        at once (`Teacher.score_round`) and training waits.
        """
        pool = self.candidates[-self._pool_size() :]
        stored = self._stored_episode_indices()
        pool = [(index, record) for index, record in pool if index not in stored]
        returns = np.array([self.learned_return(record) for _, record in pool])
        fidelity = self.held_out_fidelity(returns, [record for _, record in pool])
        method = self.config.query_selection if self.learned.trained else "random"
        picks = select_queries(returns, k, self.rng, method=method) if pool else []
        episodes = [*self.interrupted_round(), *(self._store(*pool[int(p)]) for p in picks)]
        self._interrupted = []
        answers = self.ask(episodes)
        # An interactive plugin answers through a page of its own, which may not ask again.
        can_answer_again = self.teacher.answers_again or not self.teacher.interactive
        recheck = self.config.recheck_scores == "on" and can_answer_again
        rechecked = self.recheck(episodes, answers) if recheck else 0
        if rechecked:
            answers = self._current_answers(episodes)
        given = [score for score in answers if score is not None]
        if not self.config.query_pool:
            self.candidates = []  # the paper's pool: only the episodes since the last round
        self.schedule.round_scored(given)
        metrics: dict[str, Any] = {
            "round": self.rounds,
            "scored_episodes": [episode.episode_index for episode in episodes],
            "scores": given,
            "scores_used": self.scores_used,
            "feedback_used": self.feedback_used,
            "feedback_kind": self.feedback_kind,
            "stage": self.schedule.stage,
        }
        if self.config.recheck_scores == "on":
            metrics["rechecked"] = rechecked
        if fidelity is not None:
            metrics["reward_fidelity"] = fidelity
        agreement = self.score_agreement(episodes, answers)
        if agreement is not None:
            metrics["score_agreement"] = agreement
        metrics.update(self.update_reward_model())
        return metrics

    def score_examples(self, examples: Sequence[tuple[str, EpisodeRecord]]) -> dict[str, Any]:
        """Ask the teacher about scripted example episodes (group name, record) as one round,
        then update the reward model; returns the round's metrics ({} if all were answered).

        Example k is stored as episode -(k + 1), a number no training episode has, so that a
        run stopped partway through asks only about the examples left: the same episodes, as
        they are seeded. The schedule does not see this round: its mean says nothing about the
        policy, which has not acted yet.
        """
        episodes, groups = [], []
        for k, (group, record) in enumerate(examples):
            index = -(k + 1)
            if self.buffer.is_answered(index):
                continue
            trajectory = self.buffer.trajectory_of(index)
            if trajectory is None:
                metadata = {"example": group, "success": record.success}
                trajectory = self.buffer.add_trajectory(
                    record.observations, record.actions, metadata, episode_index=index
                )
            episodes.append(
                RoundEpisode(trajectory, index, record.observations, record.actions, record)
            )
            groups.append(group)
        if not episodes:
            return {}
        answers = self.ask(episodes)
        metrics: dict[str, Any] = {
            "round": self.rounds,
            "groups": groups,
            "scores": answers,
            "scores_used": self.scores_used,
            "feedback_used": self.feedback_used,
        }
        metrics.update(self.update_reward_model())
        return metrics

    def _store(self, index: int, record: EpisodeRecord) -> RoundEpisode:
        trajectory = self.buffer.add_trajectory(
            record.observations, record.actions, {"success": record.success}, episode_index=index
        )
        return RoundEpisode(trajectory, index, record.observations, record.actions, record)

    def _stored_episode_indices(self) -> set[int]:
        """Episodes already in the scoring buffer: answered, or stored by an unfinished round."""
        return {episode.episode_index for episode in self.interrupted_round()} | {
            index for index, _ in self.candidates if self.buffer.is_answered(index)
        }

    def interrupted_round(self) -> list[RoundEpisode]:
        """Episodes an unfinished round stored but left unanswered, asked again first.

        A person sees them as videos of the stored states. A script needs the whole record:
        it has it when the round ended because the teacher raised (the checkpoint written then
        keeps the round's candidates), not after a kill, whose episodes it is never asked
        about again."""
        if self._interrupted is None:
            self._interrupted = []
            records = dict(self.candidates)
            for trajectory_id in self.buffer.unanswered():
                stored = self.buffer.trajectory(trajectory_id)
                index = -1 if stored.episode_index is None else stored.episode_index
                record = None if self.teacher.interactive else records.get(index)
                if self.teacher.interactive or record is not None:
                    self._interrupted.append(
                        RoundEpisode(trajectory_id, index, stored.states, stored.actions, record)
                    )
        return self._interrupted

    def ask(self, episodes: list[RoundEpisode], again: bool = False) -> list[float | None]:
        """The teacher's answers to one round, committed as given; returns each episode's latest
        score, in the round's order (None: skipped or left unanswered). `again`: the round's
        surprising episodes asked about once more (`recheck`), each answer a revision."""
        if not again:
            self.rounds += 1
        scoring = ScoringRound(
            number=self.rounds,
            episodes=tuple(episodes),
            buffer_path=self.buffer.path,
            answer=self._commit_revision if again else self._commit_answer,
            predicted_return=self._predicted_return,
            switch_to_stage2=self.schedule.switch_to_stage2,
            again=again,
        )
        try:
            self.teacher.score_round(scoring)
        except TeacherFailed as failure:
            raise TeacherFailed(
                f"{failure}. Every score given before it is saved ({self.scores_used} in "
                f"{self.buffer.path}); fix the teacher, then "
                f"`custom-behaviors train --resume {self.buffer.path.parent}`"
            ) from failure.__cause__
        return self._current_answers(episodes)

    def _current_answers(self, episodes: list[RoundEpisode]) -> list[float | None]:
        histories = [self.buffer.history(episode.trajectory_id) for episode in episodes]
        return [events[-1].score if events else None for events in histories]

    def _commit_answer(self, episode: RoundEpisode, score: float | None) -> None:
        # The buffer validates the score (the one place that does) and commits it at once.
        self.buffer.record_score(episode.trajectory_id, score, self.teacher.name)

    def _commit_revision(self, episode: RoundEpisode, score: float | None) -> None:
        # A skip when asked again keeps the first answer: passing is not a new judgement.
        if score is not None:
            self.buffer.revise_score(episode.trajectory_id, score, self.teacher.name)

    def recheck_summary(self) -> dict[str, Any]:
        """For the run's summary: episodes scored, and how many of them were asked again (for a
        person, also those they revised of their own accord: the buffer keeps no reason)."""
        scored, again = self.buffer.num_scored_more_than_once()
        summary: dict[str, Any] = {"episodes_scored": scored, "asked_again": again}
        if self.teacher.interactive:
            summary["revisions_counted"] = True
        return summary

    def recheck(self, episodes: list[RoundEpisode], answers: list[float | None]) -> int:
        """Ask again about the round's surprising answers (`training.score_recheck`), and once
        more where the two answers disagree; the last answer is the score. Every ask is a score
        of the budget. Returns how many episodes were asked again."""
        scored = self.buffer.scored()
        predicted = np.array(
            [self._predicted_return(s, a) for s, a in zip(scored.states, scored.actions)]
        )
        returns = dict(zip(scored.ids.tolist(), predicted.tolist(), strict=True))
        judged = [
            (episode.trajectory_id, answer, returns.get(episode.trajectory_id, 0.0))
            for episode, answer in zip(episodes, answers, strict=True)
        ]
        flags = surprising(judged, scored.ids, scored.scores, predicted, self.learned.trained)
        # A script needs the episode's record to score it again (a resumed round has none); a
        # person sees the stored states as a video.
        pending = [
            e
            for e, flag in zip(episodes, flags, strict=True)
            if flag and (e.record is not None or self.teacher.interactive)
        ]
        asked = 0
        for _ in range(MAX_ASKS - 1):
            pending = pending[: max(self.schedule.budget - self.scores_used, 0)]
            if not pending:
                break
            asked = asked or len(pending)
            before = self._current_answers(pending)
            after = self.ask(pending, again=True)
            pending = [
                episode
                for episode, first, second in zip(pending, before, after, strict=True)
                if first is not None and second is not None and abs(first - second) > AGREE_POINTS
            ]
        return asked

    def _predicted_return(self, states: np.ndarray, actions: np.ndarray) -> float:
        if not self.learned.trained:
            return 0.0
        return float(self.model.predict_rewards(states, actions).sum())

    def held_out_fidelity(self, returns: np.ndarray, pool: list[EpisodeRecord]) -> float | None:
        """Reward fidelity (DESIGN.md): Kendall tau between r_theta's returns of this round's
        unscored episodes and the scripted teacher's noiseless scores of them. None without a
        scripted teacher, a trained model or 3 episodes; NaN if either side is constant."""
        if self.fidelity_judge is None or not self.learned.trained or len(pool) < 3:
            return None
        scores = [self.fidelity_judge.score(record) for record in pool]
        return kendall_tau_b(returns, scores)

    def score_agreement(
        self, episodes: list[RoundEpisode], answers: list[float | None]
    ) -> float | None:
        """Kendall tau between r_theta's returns of a round's episodes, before it learns from
        them, and the scores the teacher just gave them (`answers`, None for a skip): reward
        fidelity that needs no scripted judge, so it is there for a person and a noisy teacher
        too (then it measures against their scores, noise included). None without a trained
        model or 3 scores; NaN if either side is constant."""
        if not self.learned.trained:
            return None
        pairs = [
            (self._predicted_return(episode.states, episode.actions), score)
            for episode, score in zip(episodes, answers, strict=True)
            if score is not None
        ]
        if len(pairs) < 3:
            return None
        predicted, scores = zip(*pairs, strict=True)
        return kendall_tau_b(predicted, scores)

    def update_reward_model(self) -> dict[str, float]:
        """Train r_theta on every current score; no-op with fewer than two."""
        scored = self.buffer.scored()
        if len(scored) < 2 or self.config.reward_updates == 0:
            return {}
        started = time.perf_counter()
        metrics = self.learned.update(scored, self.config.reward_updates, self.rng)
        # The reward model's share of a run's wall time (issue 11) is read from these.
        metrics["reward_update_seconds"] = round(time.perf_counter() - started, 3)
        return metrics
