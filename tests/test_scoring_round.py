"""The round contract: a round is stored before it is asked, answered as a whole, and a killed
round is asked again on resume, only about its unanswered episodes, of a person only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from custom_behaviors.reward_learning.reward_model import RewardModel
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import ScoringRound, Teacher
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.feedback_loop import FeedbackLoop
from custom_behaviors.training.rewards import LearnedReward
from tests.episode_factory import random_wander_episode


class Counter(Teacher):
    name = "counter"
    description = "scores 1, 2, 3, ... in the order it is asked"

    def __init__(self) -> None:
        self.asked = 0

    def score(self, episode):
        self.asked += 1
        return float(self.asked)


class Person(Teacher):
    """Answers through its own connection to the SQLite file, as the page's server does."""

    name = "person"
    description = "answers a round from another connection; stops after `answers` answers"
    interactive = True

    def __init__(self, answers: int = 99, switch: bool = False) -> None:
        self.answers, self.switch = answers, switch
        self.rounds: list[ScoringRound] = []

    def score(self, episode):
        return None  # a person cannot judge an episode alone

    def score_round(self, scoring: ScoringRound) -> None:
        self.rounds.append(scoring)
        with ScoringBuffer(scoring.buffer_path) as own:
            for episode in scoring.episodes[: self.answers]:
                assert own.unanswered().count(episode.trajectory_id) == 1  # stored, unanswered
                own.record_score(episode.trajectory_id, 4.0, self.name)
                own.revise_score(episode.trajectory_id, 6.5, self.name)  # the latest counts
        if self.switch:
            scoring.switch_to_stage2()


def _loop(path: Path, teacher: Teacher) -> FeedbackLoop:
    obs_dim = random_wander_episode(np.random.default_rng(0)).observations.shape[1]
    learned = LearnedReward(RewardModel(obs_dim, 4))
    config = TrainConfig(reward_updates=1, stage2_switch=10.0)
    return FeedbackLoop(config, teacher, ScoringBuffer(path), learned, np.random.default_rng(0))


def _episodes(loop: FeedbackLoop, count: int, seed: int = 1) -> list[dict]:
    rng = np.random.default_rng(seed)
    rounds = []
    for _ in range(count):
        _, scoring = loop.on_episode(random_wander_episode(rng))
        if scoring is not None:
            rounds.append(scoring)
    return rounds


def test_a_script_is_asked_each_episode_in_order_and_its_scores_are_the_rounds(
    tmp_path: Path,
) -> None:
    loop = _loop(tmp_path / "scores.sqlite", Counter())
    (scoring,) = _episodes(loop, 10)
    assert scoring["scores"] == [1.0, 2.0, 3.0, 4.0, 5.0] and scoring["round"] == 1
    assert loop.buffer.unanswered() == [] and len(loop.buffer) == 5


def test_a_person_answers_a_whole_round_from_another_connection(tmp_path: Path) -> None:
    person = Person(switch=True)
    loop = _loop(tmp_path / "scores.sqlite", person)
    (scoring,) = _episodes(loop, 10)
    assert scoring["scores"] == [6.5] * 5  # each episode's latest revision
    assert scoring["stage"] == 2 and loop.schedule.stage == 2  # the person moved the schedule
    (asked,) = person.rounds
    assert [e.episode_index for e in asked.episodes] == scoring["scored_episodes"]
    assert all(e.record is not None and e.states.shape[0] == 100 for e in asked.episodes)
    # r_theta, updated after the round, rates a stored trajectory from its states
    assert np.isfinite(asked.predicted_return(asked.episodes[0].states, asked.episodes[0].actions))


def test_a_killed_round_is_asked_again_of_a_person_only_for_its_unanswered_episodes(
    tmp_path: Path,
) -> None:
    path = tmp_path / "scores.sqlite"
    first = _loop(path, Person(answers=2))
    _episodes(first, 10)  # the person answered 2 of 5, then the process "died"
    left = first.buffer.unanswered()
    assert len(left) == 3
    state = first.state_dict()
    first.buffer.close()

    script = _loop(path, Counter())  # a script never sees them: it needs the whole record
    script.load_state_dict(state)
    assert _episodes(script, 1, seed=2) == [] and script.teacher.asked == 0
    script.buffer.close()

    person = Person()
    resumed = _loop(path, person)
    resumed.load_state_dict(state)
    (scoring,) = _episodes(resumed, 1, seed=2)  # asked at once, not at the next round
    (asked,) = person.rounds
    assert [e.trajectory_id for e in asked.episodes] == left and asked.number == 2
    assert all(e.record is None and e.states.shape[0] == 100 for e in asked.episodes)
    assert scoring["scores"] == [6.5] * 3 and resumed.buffer.unanswered() == []
    assert _episodes(resumed, 8, seed=3) == []  # then the schedule goes on as it was
