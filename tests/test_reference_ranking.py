"""The reference ranking: a reward that is the teacher's intent ranks the references as the
teacher does, one that is its opposite ranks them backwards, and runs it does not fit get none."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from custom_behaviors.teacher import load_teacher
from custom_behaviors.teachers.tip_vertical import TipVertical
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.reference_ranking import ReferenceRanking, make_reference_ranking


class IntentReward:
    """r_theta as the teacher's own per-step intent (sign -1: its opposite)."""

    def __init__(self, ranking: ReferenceRanking, teacher: TipVertical, sign: float) -> None:
        # predict_rewards sees states and actions only: look the intent up by the states.
        self.intents = {
            record.observations.tobytes(): teacher.intent(record) for _, record in ranking.episodes
        }
        self.sign = sign

    def predict_rewards(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        return self.sign * self.intents[states.tobytes()]


@pytest.fixture(scope="module")
def teacher() -> TipVertical:
    return load_teacher("tip_vertical")


@pytest.fixture(scope="module")
def ranking(teacher: TipVertical) -> ReferenceRanking:
    return ReferenceRanking(teacher, episodes=1)


def test_the_teachers_own_intent_ranks_a_full_marks_group_first(
    ranking: ReferenceRanking, teacher: TipVertical
) -> None:
    metrics = ranking(IntentReward(ranking, teacher, 1.0))
    # Not 1: scores clip at 10, so several full-marks groups tie where intents do not.
    assert metrics["reference_fidelity"] > 0.8
    assert metrics["reference_first_score"] == 10.0
    assert metrics["reference_first"] in set(ranking.groups)


def test_the_opposite_reward_ranks_backwards(
    ranking: ReferenceRanking, teacher: TipVertical
) -> None:
    metrics = ranking(IntentReward(ranking, teacher, -1.0))
    assert metrics["reference_fidelity"] < -0.8
    assert metrics["reference_first_score"] < 1.0


def test_every_group_is_there_with_the_judges_scores(
    ranking: ReferenceRanking, teacher: TipVertical
) -> None:
    assert len(set(ranking.groups)) >= 15 and "hover" in ranking.groups
    record = ranking.episodes[0][1]
    assert ranking.scores[0] == teacher.score(record)


def test_no_ranking_where_it_does_not_fit(teacher: TipVertical) -> None:
    config = TrainConfig(teacher="tip_vertical")
    assert make_reference_ranking(replace(config, reference_episodes=0), teacher) is None
    assert make_reference_ranking(config, None) is None  # a person: no scripted judge
    assert (
        make_reference_ranking(TrainConfig(teacher="tip_vertical", reward="true"), teacher) is None
    )
    assert make_reference_ranking(replace(config, robot="my_arm.py:Arm"), teacher) is None
