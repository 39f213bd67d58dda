"""Scripted presses of the button, the two styles the built-in teachers want.

They read the env's privileged info (not the observation) and steer with the env's own
action space: proportional control toward waypoints, then a push through the cap.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.robots.panda import tilt_of

# Underside of the horizontal fingers below the TCP: half the pads' 17.5 mm thickness.
FINGER_HALF_THICKNESS = 0.009
PUSH = 0.015  # metres below the cap's rest height the scripts aim for (travel is 12 mm)

Policy = Callable[[RobotTaskEnv, dict[str, Any]], np.ndarray]


def _toward(current: np.ndarray, target: np.ndarray, max_step: float) -> np.ndarray:
    return np.clip((target - current) / max_step, -1.0, 1.0)


def tip_press(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
    """Gripper vertical, fingertips above the cap, then straight down onto it."""
    button, tip = info["button_position"], info["fingertip_position"]
    above = button + np.array([0.0, 0.0, 0.04])
    aligned = np.linalg.norm((tip - above)[:2]) < 0.005
    target = button - np.array([0.0, 0.0, PUSH]) if aligned or tip[2] < above[2] - 0.01 else above
    translation = _toward(tip, target, env.robot.max_step)
    tilt = -np.clip(tilt_of(info["approach_axis"]) / env.robot.max_tilt_step, -1.0, 1.0)
    return np.append(translation, tilt).astype(np.float32)


def side_press(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
    """Gripper turned parallel to the table, its fingers' underside lowered onto the cap."""
    button, tcp = info["button_position"], info["ee_position"]
    horizontal = tilt_of(info["approach_axis"]) > np.pi / 2 - 0.05
    contact_height = button[2] + FINGER_HALF_THICKNESS
    above = np.array([button[0], button[1], contact_height + 0.04])
    aligned = horizontal and np.linalg.norm((tcp - above)[:2]) < 0.005
    target = (
        np.array([button[0], button[1], contact_height - PUSH])
        if aligned or tcp[2] < above[2] - 0.01
        else above
    )
    translation = _toward(tcp, target, env.robot.max_step)
    return np.append(translation, 1.0).astype(np.float32)


def random_actions(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
    return env.action_space.sample()


def run_episode(env: RobotTaskEnv, policy: Policy, seed: int) -> EpisodeRecord:
    """One full episode under a policy, as the record a teacher sees."""
    _, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, actions, infos = [], [], []
    truncated = False
    while not truncated:
        action = policy(env, info)
        observation, _, _, truncated, info = env.step(action)
        observations.append(observation)
        actions.append(action)
        infos.append(info)
    return EpisodeRecord.from_steps(observations, actions, infos)
