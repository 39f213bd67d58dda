"""Asking again about surprising scores: which answers surprise, what the loop asks, what it
keeps, what it costs, and where it is on by default."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.reward_model import RewardModel
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import ScoringRound, Teacher
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.feedback_loop import FeedbackLoop
from custom_behaviors.training.rewards import LearnedReward
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.score_recheck import SURPRISE_MIN_POINTS, surprising
from custom_behaviors.training.summary import recheck_line
from tests.episode_factory import random_wander_episode
from tests.test_training import TINY


def _buffer(scores: list[float], predicted: list[float] | None = None):
    ids = np.arange(1, len(scores) + 1)
    returns = np.zeros(len(scores)) if predicted is None else np.asarray(predicted, float)
    return ids, np.asarray(scores, float), returns


def test_a_wild_score_among_close_ones_surprises_and_a_close_one_or_a_skip_does_not() -> None:
    rng = np.random.default_rng(0)
    early = list(0.3 + 0.2 * rng.random(20))  # early episodes: true scores within a point
    ids, scores, returns = _buffer([*early, 6.0, 0.5])
    flags = surprising(
        [(21, 6.0, 0.0), (22, 0.5, 0.0), (23, None, 0.0)], ids, scores, returns, False
    )
    assert flags == [True, False, False]


def test_the_tolerance_is_never_below_the_minimum_gap() -> None:
    # Identical scores have no spread; one SURPRISE_MIN_POINTS away still does not surprise.
    ids, scores, returns = _buffer([1.0] * 10 + [1.0 + SURPRISE_MIN_POINTS])
    assert surprising([(11, 1.0 + SURPRISE_MIN_POINTS, 0.0)], ids, scores, returns, False) == [
        False
    ]
    ids, scores, returns = _buffer([1.0] * 10 + [1.1 + SURPRISE_MIN_POINTS])
    assert surprising([(11, 1.1 + SURPRISE_MIN_POINTS, 0.0)], ids, scores, returns, False) == [True]


def test_a_trained_reward_model_says_which_high_scores_to_expect() -> None:
    # r_theta's returns order the buffer: the low half scored ~1, the high half ~8.
    predicted = [float(r) for r in range(20)]
    scores = [1.0 + 0.1 * (r % 3) if r < 10 else 8.0 + 0.1 * (r % 3) for r in range(20)]
    ids, buffer_scores, returns = _buffer([*scores, 8.0, 8.0], [*predicted, 18.5, 1.5])
    round_ = [(21, 8.0, 18.5), (22, 8.0, 1.5)]
    # An 8 where r_theta expects a high score is no surprise; on an episode it rates low it is.
    assert surprising(round_, ids, buffer_scores, returns, True) == [False, True]
    # Untrained, its returns mean nothing: both are judged against the median of the rest, a
    # high score here (11 of the 21 others are ~8).
    assert surprising(round_, ids, buffer_scores, returns, False) == [False, False]


class FirstGuessWrong(Teacher):
    """Misjudges the `wrong` first time it is asked about an episode (9.0), answers 1.0 after."""

    name = "first_guess_wrong"
    description = "a mistake on the first ask of some episodes, the truth after"

    def __init__(self, wrong: set[int], again: float | None = 1.0) -> None:
        self.wrong, self.again, self.asks = wrong, again, 0
        self.seen: list = []  # the records themselves: an id() may be reused once one is freed

    def score(self, episode):
        self.asks += 1
        if any(seen is episode for seen in self.seen):
            return self.again
        self.seen.append(episode)
        return 9.0 if (self.asks - 1) in self.wrong else 1.0


def _loop(path: Path, teacher: Teacher, **settings) -> FeedbackLoop:
    obs_dim = random_wander_episode(np.random.default_rng(0)).observations.shape[1]
    learned = LearnedReward(RewardModel(obs_dim, 4))
    config = TrainConfig(
        reward_updates=1, stage2_switch=10.0, recheck_scores="on", max_feedback=300, **settings
    )
    return FeedbackLoop(config, teacher, ScoringBuffer(path), learned, np.random.default_rng(0))


def _rounds(loop: FeedbackLoop, episodes: int) -> list[dict]:
    rng = np.random.default_rng(1)
    rounds = []
    for _ in range(episodes):
        _, scoring = loop.on_episode(random_wander_episode(rng))
        if scoring is not None:
            rounds.append(scoring)
    return rounds


def test_a_mistake_is_asked_again_and_the_second_answer_kept(tmp_path: Path) -> None:
    teacher = FirstGuessWrong(wrong={7})  # the third episode of the second round
    loop = _loop(tmp_path / "scores.sqlite", teacher)
    first, second = _rounds(loop, 20)
    assert first["rechecked"] == 0 and first["scores"] == [1.0] * 5
    assert second["rechecked"] == 1 and second["scores"] == [1.0] * 5  # the 9 is gone
    # Two answers that disagree call for a third: 7 scores in the round, 12 in all.
    assert teacher.asks == 12 and loop.scores_used == 12 and second["scores_used"] == 12
    misjudged = loop.buffer.scored().ids[7]
    assert [event.score for event in loop.buffer.history(int(misjudged))] == [9.0, 1.0, 1.0]


def test_a_skip_when_asked_again_keeps_the_first_answer(tmp_path: Path) -> None:
    teacher = FirstGuessWrong(wrong={7}, again=None)
    loop = _loop(tmp_path / "scores.sqlite", teacher)
    _, second = _rounds(loop, 20)
    assert second["rechecked"] == 1 and 9.0 in second["scores"]
    assert loop.scores_used == 10  # a skip is no score


def test_no_budget_left_means_no_recheck(tmp_path: Path) -> None:
    teacher = FirstGuessWrong(wrong={7})
    loop = _loop(tmp_path / "scores.sqlite", teacher)
    loop.schedule.budget = 10
    _, second = _rounds(loop, 20)
    assert second["rechecked"] == 0 and 9.0 in second["scores"] and loop.scores_used == 10


def test_an_interactive_teacher_is_asked_again_only_where_it_says_it_can(tmp_path: Path) -> None:
    teacher = FirstGuessWrong(wrong={7})
    teacher.interactive = True  # a plugin page of its own: it answers through score_round
    loop = _loop(tmp_path / "scores.sqlite", teacher)
    _, second = _rounds(loop, 20)
    assert second["rechecked"] == 0 and 9.0 in second["scores"] and teacher.asks == 10

    class PageOfItsOwn(FirstGuessWrong):
        interactive = True
        answers_again = True  # as the scoring page does (`--teacher human`)

        def score_round(self, scoring: ScoringRound) -> None:
            self.rounds.append(scoring.again)
            super().score_round(scoring)

    teacher = PageOfItsOwn(wrong={7})
    teacher.rounds = []
    loop = _loop(tmp_path / "again.sqlite", teacher)
    _, second = _rounds(loop, 20)
    assert second["rechecked"] == 1 and 9.0 not in second["scores"]
    assert teacher.rounds == [False, False, True, True]  # asked again, then a decider


def test_off_asks_each_episode_once(tmp_path: Path) -> None:
    teacher = FirstGuessWrong(wrong={7})
    loop = _loop(tmp_path / "scores.sqlite", teacher)
    loop.config.recheck_scores = "off"
    _, second = _rounds(loop, 20)
    assert "rechecked" not in second and 9.0 in second["scores"] and teacher.asks == 10


@pytest.mark.parametrize(
    ("noise", "expected"),
    [
        ("mistake:0.1", "on"),
        ("gauss:0.4,integer,mistake:0.1", "on"),
        ("gauss:0.8", "off"),
        ("skip:0.2", "off"),
        ("integer", "off"),
        ("", "off"),
    ],
)
def test_auto_asks_again_where_the_teacher_makes_mistakes(noise: str, expected: str) -> None:
    assert TrainConfig(teacher_noise=noise).recheck_scores == expected


def test_auto_is_off_for_a_person_preferences_and_a_reward_not_learned() -> None:
    assert TrainConfig(teacher="human", teacher_noise="mistake:0.1").recheck_scores == "off"
    assert TrainConfig(feedback="preferences", teacher_noise="mistake:0.1").recheck_scores == "off"
    assert TrainConfig(reward="true", teacher_noise="mistake:0.1").recheck_scores == "off"


def test_on_is_refused_where_nothing_can_be_asked_again() -> None:
    with pytest.raises(UserError, match="--recheck-scores on.*preferences"):
        TrainConfig(feedback="preferences", recheck_scores="on")
    # A person is asked again on the scoring page when they ask for it.
    assert TrainConfig(teacher="human", recheck_scores="on").recheck_scores == "on"


def test_a_run_written_before_rechecks_resumes_without_them() -> None:
    settings = TrainConfig(teacher_noise="mistake:0.1").to_dict()
    del settings["recheck_scores"]
    assert TrainConfig.from_dict(settings).recheck_scores == "off"


def test_the_summary_says_how_many_episodes_were_asked_again(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    args = ["train", "--teacher", "side_press", "--teacher-noise", "mistake:0.5"]
    assert main([*args, "--run-dir", str(run_dir), *TINY]) == 0
    (summary,) = RunDirectory.open(run_dir).metrics("summary")
    assert summary["episodes_scored"] == 5  # one stage-1 round in 12 episodes
    with ScoringBuffer(run_dir / "scores.sqlite") as buffer:
        assert summary["asked_again"] == buffer.num_scored_more_than_once()[1]
        assert summary["scores_used"] == buffer.num_scores_given
    assert (
        f"asked again: {summary['asked_again']} of the 5 episodes scored were surprising "
        f"(--recheck-scores); {summary['scores_used']} scores in all"
    ) in capsys.readouterr().out


def test_the_loop_counts_episodes_asked_again_and_a_run_without_rechecks_has_no_line(
    tmp_path: Path,
) -> None:
    loop = _loop(tmp_path / "scores.sqlite", FirstGuessWrong(wrong={7}))
    _rounds(loop, 20)
    assert loop.recheck_summary() == {"episodes_scored": 10, "asked_again": 1}
    assert recheck_line({"env_steps": 1000}) is None
