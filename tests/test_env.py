"""The PushButton env: presses in both styles, the gymnasium contract, determinism, bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env

import custom_behaviors  # noqa: F401  (registers the env id)
from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import INFO_FIELDS
from custom_behaviors.reference_episodes import random_actions, run_episode, side_press, tip_press


@pytest.mark.parametrize("seed", [0, 1])
def test_vertical_descent_presses_with_fingertips(env: RobotTaskEnv, seed: int) -> None:
    episode = run_episode(env, tip_press, seed)
    assert episode.success
    pressed = episode.is_success
    assert np.all(episode.fingertip_contact[pressed])
    assert not np.any(episode.side_contact)
    assert np.all(episode.approach_axis[pressed, 2] < -0.98)


@pytest.mark.parametrize("seed", [0, 1])
def test_horizontal_gripper_presses_with_its_side(env: RobotTaskEnv, seed: int) -> None:
    episode = run_episode(env, side_press, seed)
    assert episode.success
    pressed = episode.is_success
    assert np.all(episode.side_contact[pressed])
    assert not np.any(episode.fingertip_contact)
    assert np.all(np.abs(episode.approach_axis[pressed, 2]) < 0.1)


def test_info_carries_every_documented_field(env: RobotTaskEnv) -> None:
    _, info = env.reset(seed=0)
    assert set(INFO_FIELDS) <= set(info)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert set(INFO_FIELDS) <= set(info)
    assert env.observation_space.shape == (len(env.observation_labels),)


def test_button_is_sampled_in_its_region(env: RobotTaskEnv) -> None:
    places = np.array([env.reset(seed=seed)[1]["button_position"][:2] for seed in range(30)])
    assert np.all(places >= env.task.region_low) and np.all(places <= env.task.region_high)
    assert np.ptp(places[:, 0]) > 0.05 and np.ptp(places[:, 1]) > 0.1


def test_episodes_have_fixed_length_without_early_stop(env: RobotTaskEnv) -> None:
    episode = run_episode(env, tip_press, seed=3)
    assert len(episode) == env.episode_length
    assert episode.success and not episode.is_success[0]


def test_gymnasium_check_env_passes() -> None:
    environment = gym.make("custom_behaviors/PushButton-v0")
    gymnasium_check_env(environment.unwrapped, skip_render_check=False)
    environment.close()


def test_stable_baselines3_check_env_passes() -> None:
    from stable_baselines3.common.env_checker import check_env

    environment = RobotTaskEnv()
    check_env(environment, warn=True)
    environment.close()


def test_same_seed_same_trajectory() -> None:
    first, second = RobotTaskEnv(), RobotTaskEnv()
    a = run_episode(first, random_actions, seed=7)
    b = run_episode(second, random_actions, seed=7)
    np.testing.assert_array_equal(a.observations, b.observations)
    c = run_episode(first, random_actions, seed=7)  # a reused env gives it again
    np.testing.assert_array_equal(a.observations, c.observations)
    first.close()
    second.close()


def test_thousands_of_random_actions_stay_finite_and_within_limits(env: RobotTaskEnv) -> None:
    rng = np.random.default_rng(0)
    for episode in range(30):
        env.reset(seed=episode)
        for _ in range(env.episode_length):
            # Saturated actions are the hardest case for the controller.
            action = np.sign(rng.uniform(-1, 1, size=4)).astype(np.float32)
            observation, _, _, _, info = env.step(action)
            assert np.all(np.isfinite(observation))
            q = env.robot.joint_positions()
            tolerance = 1e-3  # radians: PyBullet's soft constraints allow sub-milliradian overshoot
            assert np.all(q >= env.robot.kinematics.lower_limits - tolerance)
            assert np.all(q <= env.robot.kinematics.upper_limits + tolerance)
            assert 0.0 <= info["press_depth"] <= 0.0121


def test_render_gives_an_image() -> None:
    environment = RobotTaskEnv(render_mode="rgb_array")
    environment.reset(seed=0)
    image = environment.render()
    assert image.shape == (360, 480, 3) and image.dtype == np.uint8
    assert image.std() > 5  # a scene, not a blank frame
    environment.close()


@pytest.mark.parametrize(
    "action, message",
    [
        (np.zeros(3), r"shape \(3,\); expected \(4,\)"),
        (np.array([0.0, np.nan, 0.0, 0.0]), "NaN"),
        (np.array([0.0, np.inf, 0.0, 0.0]), "infinite"),
    ],
)
def test_bad_actions_are_clear_errors(env: RobotTaskEnv, action: np.ndarray, message: str) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_full_rotation_option_has_six_dimensional_actions() -> None:
    environment = RobotTaskEnv(robot_kwargs={"rotation": "full"})
    environment.reset(seed=0)
    assert environment.action_space.shape == (6,)
    for _ in range(10):
        observation, *_ = environment.step(np.array([0, 0, 0, 0.0, 0.0, 1.0], dtype=np.float32))
    assert np.all(np.isfinite(observation))
    environment.close()
