"""The built-in scripted teachers on synthetic episodes: they must disagree about style."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teachers.side_press import SidePress
from custom_behaviors.teachers.tip_vertical import TipVertical
from tests.episode_factory import (
    CAP_HEIGHT,
    STEPS,
    hold_pose_episode,
    random_wander_episode,
    side_press_episode,
    tip_press_episode,
)

TIP, SIDE = TipVertical(), SidePress()
PRESS_STEPS = (30, 35, 40)  # the press happens around step 30-40 of 100 and is held
SEEDS = range(4)


def _without_press(episode: EpisodeRecord) -> EpisodeRecord:
    """The same motion with the cap untouched: no depth, no contact, no success."""
    none = np.zeros(len(episode), bool)
    return dataclasses.replace(
        episode,
        press_depth=np.zeros(len(episode)),
        fingertip_contact=none,
        side_contact=none,
        is_success=none,
        touching_links=((),) * len(episode),
    )


def _rotated_about_button(episode: EpisodeRecord, angle: float) -> EpisodeRecord:
    """The episode turned by `angle` radians about the vertical through the button."""
    c, s = np.cos(angle), np.sin(angle)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = episode.button_position

    def point(p: np.ndarray) -> np.ndarray:
        return (p - centre) @ turn.T + centre

    return dataclasses.replace(
        episode,
        ee_position=point(episode.ee_position),
        fingertip_position=point(episode.fingertip_position),
        approach_axis=episode.approach_axis @ turn.T,
        gripper_x_axis=episode.gripper_x_axis @ turn.T,
        gripper_y_axis=episode.gripper_y_axis @ turn.T,
    )


@pytest.mark.parametrize("press_step", PRESS_STEPS)
@pytest.mark.parametrize("seed", SEEDS)
def test_a_tip_press_scores_high_for_tip_vertical_and_low_for_side_press(
    press_step: int, seed: int
) -> None:
    episode = tip_press_episode(np.random.default_rng(seed), press_step=press_step)
    assert TIP.score(episode) >= 8.0
    assert SIDE.score(episode) <= 3.0
    assert TIP.satisfied(episode) and not SIDE.satisfied(episode)


@pytest.mark.parametrize("press_step", PRESS_STEPS)
@pytest.mark.parametrize("seed", SEEDS)
def test_a_side_press_scores_high_for_side_press_and_low_for_tip_vertical(
    press_step: int, seed: int
) -> None:
    episode = side_press_episode(np.random.default_rng(seed), press_step=press_step)
    assert SIDE.score(episode) >= 8.0
    assert TIP.score(episode) <= 3.0
    assert SIDE.satisfied(episode) and not TIP.satisfied(episode)


def test_random_wandering_scores_low_under_both_and_satisfies_neither() -> None:
    rng = np.random.default_rng(0)
    episodes = [random_wander_episode(rng) for _ in range(50)]
    for teacher in (TIP, SIDE):
        scores = np.array([teacher.score(episode) for episode in episodes])
        assert scores.max() <= 3.0, teacher.name
        assert scores.mean() <= 1.0, teacher.name
        assert not any(teacher.satisfied(episode) for episode in episodes)


@pytest.mark.parametrize("make", [tip_press_episode, side_press_episode, random_wander_episode])
@pytest.mark.parametrize("teacher", [TIP, SIDE], ids=lambda t: t.name)
def test_intent_is_one_value_per_step_within_0_1(make, teacher) -> None:
    intent = teacher.intent(make(np.random.default_rng(1)))
    assert intent.shape == (STEPS,)
    assert np.all((intent >= 0.0) & (intent <= 1.0))


@pytest.mark.parametrize(
    ("teacher", "make"), [(TIP, tip_press_episode), (SIDE, side_press_episode)], ids=["tip", "side"]
)
def test_intent_grows_as_the_approach_progresses_and_jumps_with_the_press(teacher, make) -> None:
    press_step = 35
    intent = teacher.intent(make(np.random.default_rng(2), press_step=press_step))
    approach = intent[:press_step]
    assert np.all(np.diff(approach) > -0.01), "approach intent should not drop"
    assert approach[-1] > 5 * approach[5] > 0.0, "reaching the cap should be worth far more"
    assert intent[press_step + 5 :].min() > 2 * approach[-1], "a held press pays most"


@pytest.mark.parametrize(
    ("teacher", "make"), [(TIP, tip_press_episode), (SIDE, side_press_episode)], ids=["tip", "side"]
)
def test_reaching_without_pressing_scores_between_random_and_a_press(teacher, make) -> None:
    rng = np.random.default_rng(3)
    pressed = make(rng)
    reached_only = _without_press(pressed)
    wander = random_wander_episode(rng)
    assert teacher.score(wander) < teacher.score(reached_only) < teacher.score(pressed) - 4.0
    assert not teacher.satisfied(reached_only)


def test_tip_vertical_wants_the_fingertips_over_the_cap_before_down_to_it() -> None:
    button = np.array([0.55, 0.0, CAP_HEIGHT])
    above = hold_pose_episode(button + [0.0, 0.0, 0.04], tilt_deg=0.0, button=button)
    beside = hold_pose_episode(button + [0.04, 0.0, 0.0], tilt_deg=0.0, button=button)
    closer_above = hold_pose_episode(button + [0.0, 0.0, 0.02], tilt_deg=0.0, button=button)
    assert TIP.score(closer_above) > TIP.score(above) > TIP.score(beside) + 0.5


def test_a_tilted_tip_press_scores_lower_and_past_20_degrees_is_not_the_style() -> None:
    scores, satisfied = {}, {}
    for tilt in (3.0, 15.0, 30.0, 45.0):
        episode = tip_press_episode(np.random.default_rng(4), tilt_deg=tilt)
        scores[tilt], satisfied[tilt] = TIP.score(episode), TIP.satisfied(episode)
    assert scores[3.0] >= scores[15.0] > scores[30.0] > scores[45.0]
    assert scores[45.0] < 7.0
    assert satisfied == {3.0: True, 15.0: True, 30.0: False, 45.0: False}


def test_a_side_press_short_of_flat_scores_lower_and_past_20_degrees_is_not_the_style() -> None:
    scores, satisfied = {}, {}
    for short_of_flat in (3.0, 15.0, 30.0, 45.0):
        episode = side_press_episode(np.random.default_rng(5), tilt_deg=short_of_flat)
        scores[short_of_flat], satisfied[short_of_flat] = (
            SIDE.score(episode),
            SIDE.satisfied(episode),
        )
    assert scores[3.0] >= scores[15.0] > scores[30.0] > scores[45.0]
    assert scores[45.0] < 7.0
    assert satisfied == {3.0: True, 15.0: True, 30.0: False, 45.0: False}


def test_pressing_with_the_wrong_part_is_penalised() -> None:
    tip = tip_press_episode(np.random.default_rng(6))
    # The same vertical press, but the cap is pushed by the side of the hand, not the tips.
    by_the_side = dataclasses.replace(
        tip, fingertip_contact=tip.side_contact, side_contact=tip.fingertip_contact
    )
    assert TIP.score(by_the_side) <= 3.0 and not TIP.satisfied(by_the_side)
    side = side_press_episode(np.random.default_rng(6))
    # The same flat press, but only the fingertip pads register.
    by_the_tips = dataclasses.replace(
        side, fingertip_contact=side.side_contact, side_contact=side.fingertip_contact
    )
    assert SIDE.score(by_the_tips) <= 3.0 and not SIDE.satisfied(by_the_tips)


def test_an_incidental_touch_of_the_other_part_does_not_spoil_a_press() -> None:
    # In the simulator a flat side press can also register a fingertip contact (the pads' end
    # faces brush the cap); the press is still the side's, and still not a tip press.
    side = side_press_episode(np.random.default_rng(7))
    both = dataclasses.replace(side, fingertip_contact=side.side_contact.copy())
    assert SIDE.score(both) >= 8.0 and SIDE.satisfied(both)
    assert TIP.score(both) <= 3.0 and not TIP.satisfied(both)


@pytest.mark.parametrize("angle_deg", [-90.0, 37.0, 180.0])
def test_scores_do_not_depend_on_the_heading_about_the_vertical(angle_deg: float) -> None:
    # The style is "parallel to the table" or "pointing down", not a compass heading.
    for make in (tip_press_episode, side_press_episode):
        episode = make(np.random.default_rng(8))
        turned = _rotated_about_button(episode, np.radians(angle_deg))
        for teacher in (TIP, SIDE):
            assert teacher.score(turned) == pytest.approx(teacher.score(episode), abs=1e-9)
