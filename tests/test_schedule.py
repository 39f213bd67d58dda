"""The two-stage scoring schedule: round sizes, the stage switch, the budget, its saved state."""

from __future__ import annotations

from custom_behaviors.training.schedule import ScoringSchedule


def _schedule(budget: int = 100) -> ScoringSchedule:
    return ScoringSchedule(
        stage1_scores=5,
        stage1_every=10,
        stage2_scores=10,
        stage2_every=100,
        stage2_switch=2.5,
        budget=budget,
    )


def _rounds(schedule: ScoringSchedule, episodes: int, scores_given: int = 0) -> list[int]:
    """The round sizes asked for over `episodes` episodes, with no scores given in between."""
    return [k for k in (schedule.episode_finished(scores_given) for _ in range(episodes)) if k]


def test_stage_1_asks_for_5_of_every_10_episodes() -> None:
    schedule = _schedule()
    asked = [schedule.episode_finished(0) for _ in range(30)]
    assert [i for i, k in enumerate(asked) if k] == [9, 19, 29] and set(asked) == {0, 5}


def test_a_round_below_the_switch_stays_in_stage_1_and_one_at_it_moves_to_stage_2_for_good() -> (
    None
):
    schedule = _schedule()
    schedule.round_scored([2.0, 3.0, 2.4])  # mean 2.47 < 2.5
    assert schedule.stage == 1 and schedule.every == 10
    schedule.round_scored([2.5, 2.5])
    assert schedule.stage == 2 and schedule.every == 100
    schedule.round_scored([0.0])  # a poor round later does not move it back
    assert schedule.stage == 2
    assert _rounds(schedule, 200) == [10, 10]


def test_a_round_of_skips_only_does_not_switch() -> None:
    schedule = _schedule()
    schedule.round_scored([])
    assert schedule.stage == 1


def test_the_budget_caps_the_last_round_and_then_ends_scoring() -> None:
    schedule = _schedule(budget=12)
    assert _rounds(schedule, 10, scores_given=0) == [5]
    assert _rounds(schedule, 10, scores_given=10) == [2]  # only 2 left of 12
    assert _rounds(schedule, 50, scores_given=12) == []


def test_state_dict_round_trip_resumes_mid_round() -> None:
    schedule = _schedule()
    for _ in range(7):
        schedule.episode_finished(0)
    schedule.round_scored([9.0])
    restored = _schedule()
    restored.load_state_dict(schedule.state_dict())
    assert (restored.stage, restored.episodes_since_round) == (2, 7)
    assert _rounds(restored, 93) == [10]


def test_stage_1_ends_after_its_cap_of_scores_whatever_they_were() -> None:
    schedule = _schedule(budget=300)
    schedule.stage1_max_scores = 20
    schedule.round_scored([0.5] * 5)  # poor rounds: no switch by score
    assert _rounds(schedule, 10, scores_given=15) == [5] and schedule.stage == 1
    assert _rounds(schedule, 10, scores_given=20) == [] and schedule.stage == 2
    assert _rounds(schedule, 100, scores_given=20) == [10]


def test_no_cap_keeps_stage_1_until_the_switch() -> None:
    schedule = _schedule(budget=300)
    assert _rounds(schedule, 10, scores_given=250) == [5] and schedule.stage == 1


def _paced(budget: int = 300) -> ScoringSchedule:
    schedule = _schedule(budget)
    schedule.pacing = "budget"
    schedule.round_scored([5.0])  # into stage 2
    return schedule


def test_budget_pacing_spreads_the_scores_left_over_the_episodes_left() -> None:
    schedule = _paced()
    # 250 scores left are 25 rounds of 10 over 900 episodes: a round every 36.
    given, rounds_at = 50, []
    for n in range(1, 73):
        if schedule.episode_finished(given, episodes_left=900 - n):
            given += 10
            rounds_at.append(n)
        assert schedule.every == 36
    assert rounds_at == [36, 72]


def test_budget_pacing_stays_between_stage_1s_gap_and_stage_2s() -> None:
    schedule = _paced()
    schedule.episode_finished(50, episodes_left=50_000)  # a long run: the paper's 100 at most
    assert schedule.every == 100
    schedule.episode_finished(50, episodes_left=20)  # a short one: stage 1's 10 at least
    assert schedule.every == 10
    schedule.episode_finished(300, episodes_left=900)  # the budget is spent: no more rounds
    assert _rounds(schedule, 200, scores_given=300) == []


def test_paper_pacing_ignores_the_episodes_left() -> None:
    schedule = _schedule()
    schedule.round_scored([5.0])
    assert [schedule.episode_finished(0, episodes_left=900) for _ in range(100)].count(10) == 1
    assert schedule.every == 100


def test_budget_pacing_leaves_stage_1_alone() -> None:
    schedule = _schedule()
    schedule.pacing = "budget"
    assert _rounds(schedule, 30) == [5, 5, 5]
    schedule.episode_finished(0, episodes_left=900)
    assert schedule.every == 10
