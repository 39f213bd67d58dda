"""Contact geometry: where on the hand the cap pushes, which way, how hard; the booleans from it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from custom_behaviors.contact import (
    FINGERTIP_MAX_NORMAL_ANGLE_DEG,
    back_from_tips,
    normal_angle_deg,
    normal_within,
    on_fingertips,
    summarize_contacts,
    touching,
)
from custom_behaviors.contracts import ToolState
from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import CONTACT_FIELDS, EpisodeRecord
from custom_behaviors.reference_episodes import (
    fingertip_press,
    hover,
    random_actions,
    run_episode,
    side_press,
    tip_press,
)
from custom_behaviors.sim import ContactPoint
from tests.episode_factory import tip_press_episode

FINGERS = {"panda_leftfinger", "panda_rightfinger"}


def test_a_vertical_tip_press_pushes_straight_back_on_the_fingertips(env: RobotTaskEnv) -> None:
    episode = run_episode(env, tip_press, seed=0)
    pressed = episode.is_success
    assert np.all(np.abs(back_from_tips(episode)[pressed]) < 0.002)
    assert np.all(normal_angle_deg(episode)[pressed] < 5.0)
    assert np.all(episode.contact_force[pressed] > 1.0)  # newtons: at least the cap's spring
    assert np.all(on_fingertips(episode)[pressed] == 1.0)


def test_a_side_press_pushes_across_the_fingers_well_back_from_the_tips(env: RobotTaskEnv) -> None:
    episode = run_episode(env, side_press, seed=0)
    held = episode.is_success & (np.arange(len(episode)) > np.argmax(episode.is_success) + 3)
    assert np.all(back_from_tips(episode)[held] > 0.01)
    assert np.all(normal_angle_deg(episode)[held] > 80.0)
    assert np.all(on_fingertips(episode)[held] == 0.0)


@pytest.mark.parametrize("tilt", [45.0, 60.0])
def test_a_tilted_tip_press_is_on_the_fingertips_past_the_booleans_limit(
    env: RobotTaskEnv, tilt: float
) -> None:
    episode = run_episode(env, fingertip_press(tilt), seed=1)
    pressed = episode.is_success
    assert pressed.sum() > 50
    # Pressing the cap's flat top, the normal's angle is the gripper's tilt ...
    np.testing.assert_allclose(normal_angle_deg(episode)[pressed], tilt, atol=3.0)
    # ... so the boolean, a vertical style's rule, calls it a side contact; the geometry does not.
    assert not episode.fingertip_contact[pressed].any() and episode.side_contact[pressed].all()
    assert np.all(on_fingertips(episode)[pressed] == 1.0)


@pytest.mark.parametrize("policy", [tip_press, side_press, fingertip_press(40.0)])
def test_the_booleans_are_the_documented_derivation(env: RobotTaskEnv, policy) -> None:
    episode = run_episode(env, policy, seed=2)
    fingers_only = np.array(
        [bool(links) and set(links) <= FINGERS for links in episode.touching_links]
    )
    assert fingers_only.sum() > 50
    within = normal_angle_deg(episode) < FINGERTIP_MAX_NORMAL_ANGLE_DEG
    np.testing.assert_array_equal(episode.fingertip_contact[fingers_only], within[fingers_only])
    np.testing.assert_array_equal(
        touching(episode), [bool(links) for links in episode.touching_links]
    )
    other_links = touching(episode) & ~fingers_only
    np.testing.assert_array_equal(
        episode.side_contact, touching(episode) & (~episode.fingertip_contact | other_links)
    )


@pytest.mark.parametrize("policy", [random_actions, hover])
def test_no_contact_reads_zeros_never_nan(env: RobotTaskEnv, policy) -> None:
    episode = run_episode(env, policy, seed=0)
    assert not touching(episode).any()
    for name in CONTACT_FIELDS:
        values = getattr(episode, name)
        assert values.shape[0] == len(episode) and np.all(values == 0.0)
    assert np.all(normal_angle_deg(episode) == 90.0)
    assert not on_fingertips(episode).any() and not normal_within(episode, 45.0).any()


def _point(link: int, position: list[float], normal: list[float], force: float) -> ContactPoint:
    return ContactPoint(link, 0, np.array(position), np.array(normal), force)


def test_summary_is_force_weighted_in_the_fingertip_frame_and_the_hand_makes_a_side_contact() -> (
    None
):
    # Gripper pointing down, fingers opening along world x: its axes are world y, x and -z.
    tool = ToolState(
        ee_position=np.array([0.5, 0.0, 0.11]),
        fingertip_position=np.array([0.5, 0.0, 0.1]),
        approach_axis=np.array([0.0, 0.0, -1.0]),
        gripper_x_axis=np.array([0.0, 1.0, 0.0]),
        gripper_y_axis=np.array([1.0, 0.0, 0.0]),
    )
    names = {1: "finger", 2: "hand"}
    up = [0.0, 0.0, 1.0]
    points = [_point(1, [0.5, 0.01, 0.1], up, 3.0), _point(1, [0.5, -0.01, 0.1], up, 1.0)]
    report = summarize_contacts(points, names, {1}, tool)
    assert report.fingertip_contact and not report.side_contact and report.force == 4.0
    np.testing.assert_allclose(report.point, [0.005, 0.0, 0.0], atol=1e-5)  # x is world y here
    np.testing.assert_allclose(report.normal, [0.0, 0.0, -1.0])
    with_hand = summarize_contacts(
        [*points, _point(2, [0.5, 0.0, 0.16], up, 4.0)], names, {1}, tool
    )
    assert with_hand.fingertip_contact and with_hand.side_contact
    assert with_hand.point[2] == pytest.approx(-0.03, abs=1e-4)  # 6 cm back weighs half
    nothing = summarize_contacts([], names, {1}, tool)
    assert (nothing.touching_links, nothing.fingertip_contact, nothing.side_contact) == (
        (),
        False,
        False,
    )
    assert not nothing.point.any() and not nothing.normal.any() and nothing.force == 0.0


def test_the_soft_helpers_ramp_instead_of_flipping() -> None:
    base = tip_press_episode(np.random.default_rng(0), tilt_deg=0.0)
    steps = len(base)
    backs = np.linspace(0.0, 0.012, steps)
    angles = np.radians(np.linspace(0.0, 90.0, steps))
    episode = dataclasses.replace(
        base,
        contact_point=np.column_stack([np.zeros(steps), np.zeros(steps), -backs]),
        contact_normal=np.column_stack([np.sin(angles), np.zeros(steps), -np.cos(angles)]),
        contact_force=np.full(steps, 10.0),
    )
    tips = on_fingertips(episode)
    assert np.allclose(tips[backs <= 0.005], 1.0) and np.allclose(tips[backs >= 0.010], 0.0)
    assert np.all(np.diff(tips) <= 0.0) and np.max(np.abs(np.diff(tips))) < 0.2  # no cliff
    within = normal_within(episode, 45.0, ramp_deg=10.0)
    assert within[np.argmin(np.abs(np.degrees(angles) - 45.0))] == pytest.approx(0.5, abs=0.1)
    assert np.allclose(within[np.degrees(angles) <= 40.0], 1.0)
    assert np.allclose(within[np.degrees(angles) >= 50.0], 0.0)
    with pytest.raises(ValueError, match="ramp"):
        on_fingertips(episode, ramp=0.0)


def test_records_built_without_contact_geometry_hold_zeros(env: RobotTaskEnv) -> None:
    _, info = env.reset(seed=0)
    observation, _, _, _, info = env.step(np.zeros(4, dtype=np.float32))
    bare = {key: value for key, value in info.items() if key not in CONTACT_FIELDS}
    record = EpisodeRecord.from_steps([observation] * 3, [np.zeros(4)] * 3, [bare] * 3)
    assert record.contact_point.shape == (3, 3) and record.contact_force.shape == (3,)
    assert not record.contact_normal.any()
