"""The reference episodes do what their groups say: tilts, speeds, forces, a hover off the cap."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from custom_behaviors.contact import touching
from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import (
    HARD_PUSH,
    HOVER_HEIGHT,
    LATE_START_FRACTION,
    LIGHT_PUSH,
    REFERENCE_GROUPS,
    SLOW_SPEED,
    Policy,
    brief,
    fingertip_press,
    flat_press,
    hover,
    late,
    panda_tilt,
    reference_episodes,
    run_episode,
    side_press,
    tip_press,
)

TRAVEL = 0.012  # m: the cap's travel (tasks/push_button.py)


@pytest.mark.parametrize("tilt", [30.0, 75.0])
def test_a_tilted_press_presses_at_its_tilt(env: RobotTaskEnv, tilt: float) -> None:
    episode = run_episode(env, fingertip_press(tilt), seed=0)
    assert episode.is_success.sum() > 50
    tilts = np.degrees([panda_tilt(axis) for axis in episode.approach_axis[episode.is_success]])
    np.testing.assert_allclose(tilts, tilt, atol=2.5)


def test_light_normal_and_hard_presses_push_harder_in_that_order(env: RobotTaskEnv) -> None:
    light, normal, hard = (
        run_episode(env, policy, seed=1)
        for policy in (fingertip_press(push=LIGHT_PUSH), tip_press, fingertip_press(push=HARD_PUSH))
    )
    assert light.success and normal.success and hard.success
    assert light.press_depth[-1] < TRAVEL - 0.001  # held short of the stop ...
    assert np.median(light.contact_force[light.is_success]) < 10.0  # ... at about the spring's 4 N
    assert np.median(normal.contact_force[normal.is_success]) > 20.0
    assert np.median(hard.contact_force[hard.is_success]) > 100.0


def test_a_light_side_press_is_a_side_press_as_light_as_the_light_tip_press(
    env: RobotTaskEnv,
) -> None:
    light, flat = (
        run_episode(env, policy, seed=1) for policy in (flat_press(LIGHT_PUSH), side_press)
    )
    tip = run_episode(env, fingertip_press(push=LIGHT_PUSH), seed=1)
    assert light.success and light.side_contact.any() and not light.fingertip_contact.any()
    assert light.press_depth[-1] < TRAVEL - 0.001
    forces = [np.median(e.contact_force[e.is_success]) for e in (light, tip, flat)]
    assert forces[0] < 10.0 and abs(forces[0] - forces[1]) < 1.0 and forces[2] > 20.0


def test_a_slow_press_presses_later(env: RobotTaskEnv) -> None:
    slow = run_episode(env, fingertip_press(speed=SLOW_SPEED), seed=2)
    normal = run_episode(env, tip_press, seed=2)
    assert slow.success and np.argmax(slow.is_success) > 2 * np.argmax(normal.is_success)


@pytest.mark.parametrize("policy", [tip_press, side_press], ids=["tip", "side"])
def test_a_late_press_holds_still_then_presses(env: RobotTaskEnv, policy: Policy) -> None:
    episode = run_episode(env, late(policy), seed=4)
    start = int(LATE_START_FRACTION * env.episode_length)
    # Still for the first `start` steps (the arm settles by a hair under zero actions) ...
    assert np.ptp(episode.fingertip_position[:start], axis=0).max() < 0.005
    # ... then a press, later than the same press from the start.
    pressed = np.flatnonzero(episode.is_success)
    assert pressed.size > 0 and pressed[0] > start
    assert pressed[0] - start <= np.argmax(run_episode(env, policy, seed=4).is_success) + 2


def test_a_brief_press_presses_then_lifts_to_a_hover(env: RobotTaskEnv) -> None:
    episode = run_episode(env, brief(tip_press), seed=4)
    assert episode.success and episode.is_success.sum() < 5
    assert not touching(episode)[-20:].any()
    height = episode.fingertip_position[-10:, 2] - episode.button_position[-10:, 2]
    np.testing.assert_allclose(height, HOVER_HEIGHT, atol=0.005)
    again = run_episode(env, brief(tip_press), seed=4)  # the same policy object twice, too
    policy = brief(tip_press)
    first, second = (run_episode(env, policy, seed=4) for _ in range(2))
    np.testing.assert_array_equal(first.observations, again.observations)
    np.testing.assert_array_equal(second.observations, again.observations)


def test_the_hover_stays_above_the_cap_and_never_touches(env: RobotTaskEnv) -> None:
    episode = run_episode(env, hover, seed=3)
    assert not touching(episode).any() and not episode.success
    height = episode.fingertip_position[-20:, 2] - episode.button_position[-20:, 2]
    np.testing.assert_allclose(height, HOVER_HEIGHT, atol=0.005)


def test_a_group_gets_its_minimum_of_differently_seeded_episodes(env: RobotTaskEnv) -> None:
    assert REFERENCE_GROUPS[0].name == "random" and REFERENCE_GROUPS[0].min_episodes >= 10
    random_group = dataclasses.replace(REFERENCE_GROUPS[0], min_episodes=3)
    episodes = [episode for _, episode in reference_episodes(env, [random_group], 1, seed=5)]
    assert len(episodes) == 3
    assert not np.array_equal(episodes[0].observations, episodes[1].observations)
    assert len({group.name for group in REFERENCE_GROUPS}) == len(REFERENCE_GROUPS)
