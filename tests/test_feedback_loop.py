"""The feedback loop's reward fidelity: r_theta's ranking of episodes it never trained on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.reward_learning.reward_model import RewardModel
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import Teacher, load_teacher
from custom_behaviors.teacher_models import ImperfectTeacher
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.feedback_loop import FeedbackLoop
from custom_behaviors.training.rewards import LearnedReward
from tests.episode_factory import random_wander_episode, side_press_episode, tip_press_episode


class Skipper(Teacher):
    name = "skipper"
    description = "a teacher with no per-step intent, like a person"

    def score(self, episode):
        return None


def _loop(tmp_path: Path, teacher: Teacher) -> FeedbackLoop:
    obs_dim = tip_press_episode(np.random.default_rng(0)).observations.shape[1]
    learned = LearnedReward(RewardModel(obs_dim, 4))
    learned.trained = True
    return FeedbackLoop(
        TrainConfig(),
        teacher,
        ScoringBuffer(tmp_path / "scores.sqlite"),
        learned,
        np.random.default_rng(0),
    )


def test_fidelity_is_kendall_tau_against_the_noiseless_teacher(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    pool = [
        side_press_episode(rng),
        random_wander_episode(rng),
        tip_press_episode(rng),
        random_wander_episode(rng),
    ]
    side_press = load_teacher("side_press")
    true_scores = np.array([side_press.score(episode) for episode in pool])
    assert len(set(true_scores)) == len(pool)  # distinct, so tau can reach +-1
    loop = _loop(tmp_path, ImperfectTeacher(side_press, 0.8, seed=0))
    noise_before = loop.teacher.state_dict()
    assert loop.held_out_fidelity(true_scores * 3.0 - 1.0, pool) == pytest.approx(1.0)
    assert loop.held_out_fidelity(-true_scores, pool) == pytest.approx(-1.0)
    assert loop.teacher.state_dict() == noise_before  # judged without drawing noise
    assert loop.held_out_fidelity(true_scores[:2], pool[:2]) is None  # too few to rank
    loop.learned.trained = False
    assert loop.held_out_fidelity(true_scores, pool) is None  # nothing learned yet


def test_no_fidelity_without_a_scripted_teacher(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    pool = [random_wander_episode(rng) for _ in range(4)]
    assert _loop(tmp_path, Skipper()).held_out_fidelity(np.arange(4.0), pool) is None


def _scored_rounds(tmp_path: Path, query_pool: int, episodes: int) -> list[list[int]]:
    obs_dim = tip_press_episode(np.random.default_rng(0)).observations.shape[1]
    config = TrainConfig(query_pool=query_pool, reward_updates=1)
    loop = FeedbackLoop(
        config,
        load_teacher("side_press"),
        ScoringBuffer(tmp_path / f"s{query_pool}.sqlite"),
        LearnedReward(RewardModel(obs_dim, 4)),
        np.random.default_rng(0),
    )
    rng = np.random.default_rng(1)
    rounds = []
    for _ in range(episodes):
        _, scoring = loop.on_episode(random_wander_episode(rng))
        if scoring is not None:
            rounds.append(scoring["scored_episodes"])
    return rounds


def test_the_papers_pool_is_the_episodes_since_the_last_round(tmp_path: Path) -> None:
    rounds = _scored_rounds(tmp_path, query_pool=0, episodes=40)
    assert len(rounds) == 4
    for number, picks in enumerate(rounds):
        assert len(picks) == 5 and all(10 * number <= e < 10 * (number + 1) for e in picks)


def test_a_wider_pool_offers_older_unanswered_episodes_and_never_one_twice(tmp_path: Path) -> None:
    rounds = _scored_rounds(tmp_path, query_pool=30, episodes=60)
    picks = [e for picks in rounds for e in picks]
    assert len(picks) == len(set(picks)) == 30  # 6 rounds of 5, no episode asked twice
    # Each round draws from its last 30 episodes, so some picks predate the round before it.
    assert any(e < 10 * number for number, round_picks in enumerate(rounds) for e in round_picks)
    assert all(
        10 * (number + 1) - 30 <= e < 10 * (number + 1)
        for number, p in enumerate(rounds)
        for e in p
    )


def test_score_agreement_ranks_a_rounds_predictions_against_the_scores_given(
    tmp_path: Path,
) -> None:
    loop = _loop(tmp_path, Skipper())
    rng = np.random.default_rng(5)
    episodes = [loop._store(index, random_wander_episode(rng)) for index in range(5)]
    # r_theta's return of each episode, before the round's update: here, 0, 1, 2, 3, 4.
    predicted = {id(episode.states): float(n) for n, episode in enumerate(episodes)}
    loop._predicted_return = lambda states, actions: predicted[id(states)]
    answers = [1.0, 2.5, None, 6.0, 9.0]
    assert loop.score_agreement(episodes, answers) == pytest.approx(1.0)  # the skip left out
    assert loop.score_agreement(episodes, [9.0, 6.0, 5.0, 2.5, 1.0]) == pytest.approx(-1.0)
    assert loop.score_agreement(episodes[:3], answers[:3]) is None  # 2 scores: too few to rank
    loop.learned.trained = False
    assert loop.score_agreement(episodes, answers) is None  # nothing learned yet to predict with


def test_budget_pacing_reads_the_episodes_left_from_the_step_cap(tmp_path: Path) -> None:
    rng = np.random.default_rng(6)
    steps = len(random_wander_episode(rng).actions)
    config = TrainConfig(
        stage2_pacing="budget",
        stage2_switch=0.0,  # stage 2 from the first round on
        total_steps=200 * steps,
        max_feedback=55,
        reward_updates=1,
    )
    obs_dim = random_wander_episode(rng).observations.shape[1]
    loop = FeedbackLoop(
        config,
        load_teacher("side_press"),
        ScoringBuffer(tmp_path / "paced.sqlite"),
        LearnedReward(RewardModel(obs_dim, 4)),
        np.random.default_rng(0),
    )
    rounds_after = [
        episode
        for episode in range(1, 201)
        if loop.on_episode(random_wander_episode(rng))[1] is not None
    ]
    # 5 scores after episode 10; the 50 left are 5 rounds over the 190 episodes left: every 38.
    assert rounds_after == [10, 48, 86, 124, 162, 200]
    assert loop.scores_used == 55
