"""A scripted press off vertical_drop's style: the fingertips head straight for the cap.

The tests use it as the press that does the task but not the path: gripper vertical (as
tip_vertical presses), fingertips aimed from wherever they start straight at a point below
the cap's top centre, so they reach the cap's height beside it before they are over it.
Loaded by path, as the teachers here are; not a teacher itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import PUSH, panda_tilt


def diagonal_press(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
    """Action (4,): TCP translation toward PUSH below the cap's top centre, gripper upright."""
    offset = info["button_position"] - np.array([0.0, 0.0, PUSH]) - info["fingertip_position"]
    # Scaled as a whole, not clipped per axis: clipping would finish the shorter lateral leg
    # first and so come down from above after all.
    translation = offset / max(float(np.abs(offset).max()), env.robot.max_step)
    turn = -np.clip(panda_tilt(info["approach_axis"]) / env.robot.max_tilt_step, -1.0, 1.0)
    return np.append(translation, turn).astype(np.float32)
